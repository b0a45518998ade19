//! `gargantua render`, `gargantua scene`, `gargantua presets`.

use crate::Failure;
use render::output::{write_frame, Format};
use render::Renderer;
use scene::Scene;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use scene::presets::{description, DEFAULT_PRESET, PRESETS};

/// Resolves a scene argument: an existing file, else a preset name, else an error that
/// lists the presets. `None` means the default preset.
pub fn scene_source(arg: Option<&str>) -> Result<(String, String), Failure> {
    let name = arg.unwrap_or(DEFAULT_PRESET);
    let path = Path::new(name);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Failure::input(format!("cannot read scene file {}: {e}", path.display()))
        })?;
        return Ok((text, path.display().to_string()));
    }
    if let Some((_, text)) = PRESETS.iter().find(|(n, _)| *n == name) {
        return Ok((text.to_string(), format!("preset {name}")));
    }
    let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
    let hint = scene::did_you_mean(name, names.iter().copied())
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    Err(Failure::input(format!(
        "`{name}` is neither a scene file nor a preset{hint}; presets: {}",
        names.join(", ")
    )))
}

/// Loads a scene argument with overrides.
pub fn load(arg: Option<&str>, overrides: &[String]) -> Result<Scene, Failure> {
    let (text, origin) = scene_source(arg)?;
    Ok(Scene::from_toml_with_overrides(&text, &origin, overrides)?)
}

pub fn presets() {
    let width = PRESETS.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (name, text) in PRESETS {
        println!("{name:width$}  {}", description(text));
    }
}

pub fn print_scene(scene: &Scene) {
    print!("{}", scene.resolved().to_toml());
}

/// Options of `render` beyond the scene.
pub struct RenderRequest<'a> {
    pub output: &'a Path,
    pub stats: Option<&'a Path>,
    pub quiet: bool,
    /// Continue from the checkpoint of an interrupted render.
    pub resume: bool,
}

pub fn render(scene: &Scene, req: &RenderRequest) -> Result<(), Failure> {
    Format::from_path(req.output).map_err(Failure::input)?;
    let dir = req
        .output
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "cannot write {}: the directory {} does not exist",
            req.output.display(),
            dir.display()
        )));
    }
    let renderer = Renderer::new(scene).map_err(Failure::input)?;
    let checkpoint = render::tiles::checkpoint_path(req.output);
    if checkpoint.exists() && !req.resume {
        return Err(Failure::input(format!(
            "{} holds the tiles of an interrupted render of {}: add --resume to continue it, or delete the file to start over",
            checkpoint.display(),
            req.output.display()
        )));
    }
    let scene_hash =
        render::tiles::fnv1a(scene.resolved().to_toml().as_bytes(), 0xcbf2_9ce4_8422_2325);
    let height = renderer.height();
    let show = !req.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        let b = indicatif::ProgressBar::new(height as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} rows, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        Some(b)
    } else {
        None
    };
    // Ctrl-C stops between tiles and keeps the checkpoint; a second Ctrl-C is not caught
    // twice (the handler only raises the flag).
    static STOP: AtomicBool = AtomicBool::new(false);
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
    let start = Instant::now();
    let outcome = render::tiles::render_tiled(
        &renderer,
        scene_hash,
        &checkpoint,
        req.resume,
        &STOP,
        &|done| {
            if let Some(b) = &bar {
                b.set_position(done as u64);
            }
        },
    )
    .map_err(Failure::input)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let frame = match outcome {
        render::tiles::Outcome::Complete(frame) => frame,
        render::tiles::Outcome::Interrupted { done, total } => {
            return Err(Failure {
                code: 130,
                message: format!(
                    "interrupted after {done} of {total} tiles; {} keeps them: run the same command with --resume to finish",
                    checkpoint.display()
                ),
            });
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (width, height, st) = (frame.width, frame.height, frame.stats.clone());
    write_frame(frame, &scene.post, req.output).map_err(Failure::runtime)?;
    // The picture is safely in place: the checkpoint has done its job.
    let _ = std::fs::remove_file(&checkpoint);
    let st = &st;
    if let Some(path) = req.stats {
        let json = serde_json::json!({
            "width": width, "height": height, "spp": st.spp,
            "rays": st.rays, "steps_total": st.steps,
            "steps_mean": if st.rays > 0 { st.steps as f64 / st.rays as f64 } else { 0.0 },
            "seconds": seconds, "rays_per_second": st.rays as f64 / seconds.max(1e-9),
            "nan_pixels": st.nan_pixels, "fates": st.fates,
        });
        let text =
            serde_json::to_string_pretty(&json).map_err(|e| Failure::runtime(e.to_string()))?;
        render::output::write_atomically(path, |tmp| {
            std::fs::write(tmp, &text).map_err(|e| e.to_string())
        })
        .map_err(Failure::runtime)?;
    }
    if !req.quiet {
        eprintln!(
            "wrote {} ({} × {}, {} spp) in {:.1} s: {} rays, {:.0} rays/s, {:.1} steps/ray",
            req.output.display(),
            width,
            height,
            st.spp,
            seconds,
            st.rays,
            st.rays as f64 / seconds.max(1e-9),
            st.steps as f64 / st.rays.max(1) as f64
        );
    }
    Ok(())
}
