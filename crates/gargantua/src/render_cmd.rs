//! `gargantua render`, `gargantua scene`, `gargantua presets`.

use crate::Failure;
use media::output::{write_frame, Format, ImageMetadata};
use render::Renderer;
use scene::Scene;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use scene::presets::{description, DEFAULT_PRESET, PRESETS};

pub use gargantua::scene_source;

/// Loads a scene argument with overrides; says on stderr what of the scene an override's
/// choice of spacetime kind left out.
pub fn load(arg: Option<&str>, overrides: &[String]) -> Result<Scene, Failure> {
    let (scene, notes) = gargantua::load_scene(arg, overrides)?;
    say_notes(&notes);
    Ok(scene)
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

pub use gargantua::Backend;

/// Options of `render` beyond the scene.
pub struct RenderRequest<'a> {
    pub backend: Backend,
    pub output: &'a Path,
    pub stats: Option<&'a Path>,
    pub quiet: bool,
    /// Continue from the checkpoint of an interrupted render.
    pub resume: bool,
}

pub fn render(scene: &Scene, req: &RenderRequest) -> Result<(), Failure> {
    Format::from_path(req.output).map_err(Failure::input)?;
    media::output::check_output_directory(req.output).map_err(Failure::input)?;
    let renderer = Renderer::new(scene).map_err(Failure::input)?;
    if Format::from_path(req.output) == Ok(Format::Fits) && renderer.physical_scale().is_none() {
        return Err(Failure::input(format!(
            "cannot write {}: a FITS image holds I_ν in physical units, and this scene has no emitter in them (add [formula] with [source], e.g. the gold-1 preset)",
            req.output.display()
        )));
    }
    say_notes(&renderer.emitters.notes);
    let checkpoint = render::tiles::checkpoint_path(req.output);
    if checkpoint.exists() && !req.resume {
        return Err(Failure::input(format!(
            "{} holds the tiles of an interrupted render of {}: add --resume to continue it, or delete the file to start over",
            checkpoint.display(),
            req.output.display()
        )));
    }
    let gpu_renderer = choose_backend(&renderer, req)?;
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
    if let Some((gpu_renderer, device)) = gpu_renderer {
        return render_on_gpu(
            &gpu_renderer,
            &device,
            scene,
            req,
            bar,
            &STOP,
            start,
            &renderer.emitters.notes,
        );
    }
    let scene_hash =
        render::tiles::fnv1a(scene.resolved().to_toml().as_bytes(), 0xcbf2_9ce4_8422_2325);
    // The film keeps only the channels the output needs (a PNG: 12 bytes per pixel).
    let format = Format::from_path(req.output).map_err(Failure::input)?;
    let channels = media::output::channels_for(format, &scene.post);
    let outcome = render::tiles::render_tiled_with(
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
        channels,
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
    let flux = frame.intensity.as_ref().map(|p| p.flux_jy());
    let meta = ImageMetadata::new(scene, "cpu");
    write_frame(frame, &scene.post, &meta, req.output).map_err(Failure::runtime)?;
    // The picture is safely in place: the checkpoint has done its job.
    let _ = std::fs::remove_file(&checkpoint);
    report(
        req,
        width,
        height,
        &st,
        seconds,
        "cpu",
        None,
        &renderer.emitters.notes,
        flux,
    )
}

/// Decides the back end; `Some` with a ready GPU renderer when it is the GPU.
pub(crate) fn choose_backend(
    renderer: &Renderer,
    req: &RenderRequest,
) -> Result<Option<(gpu::GpuRenderer, String)>, Failure> {
    let say = |m: String| {
        if !req.quiet {
            eprintln!("{m}");
        }
    };
    gargantua::choose_backend(renderer, req.backend, req.resume, &say)
}

#[allow(clippy::too_many_arguments)]
fn render_on_gpu(
    r: &gpu::GpuRenderer,
    device: &str,
    scene: &Scene,
    req: &RenderRequest,
    bar: Option<indicatif::ProgressBar>,
    stop: &AtomicBool,
    start: Instant,
    notes: &[String],
) -> Result<(), Failure> {
    let gpu_failure = |e: gpu::GpuError| Failure::runtime(format!("GPU render failed: {e}"));
    let outcome = r
        .render(stop, &|done| {
            if let Some(b) = &bar {
                b.set_position(done as u64);
            }
        })
        .map_err(gpu_failure)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut frame = match outcome {
        gpu::Outcome::Complete(frame) => frame,
        gpu::Outcome::Interrupted { done, total } => {
            return Err(Failure {
                code: 130,
                message: format!(
                    "interrupted after {done} of {total} rows; the GPU back end keeps no checkpoint, nothing was written"
                ),
            });
        }
    };
    // Exposure, bloom and tone mapping on the device, on the film it still holds.
    let post = r
        .post(&scene.post, Some(&frame.bolometric), true)
        .map_err(gpu_failure)?
        .expect("read back");
    let seconds = start.elapsed().as_secs_f64();
    frame.rgb = post.rgb;
    let meta = ImageMetadata::new(scene, format!("gpu: {device}"));
    media::output::write_processed(
        &frame,
        Some(&post.display),
        scene.post.tone_map,
        &meta,
        req.output,
    )
    .map_err(Failure::runtime)?;
    report(
        req,
        frame.width,
        frame.height,
        &frame.stats,
        seconds,
        "gpu",
        Some(device),
        notes,
        frame.intensity.as_ref().map(|p| p.flux_jy()),
    )
}

/// Says on stderr, once per command, what the renderer could not do as the scene asks
/// and what it does instead (also with --quiet: these change the picture).
pub(crate) fn say_notes(notes: &[String]) {
    for n in notes {
        eprintln!("note: {n}");
    }
}

/// The --stats file and the summary line.
#[allow(clippy::too_many_arguments)]
fn report(
    req: &RenderRequest,
    width: usize,
    height: usize,
    st: &render::Stats,
    seconds: f64,
    backend: &str,
    device: Option<&str>,
    notes: &[String],
    flux_jy: Option<f64>,
) -> Result<(), Failure> {
    if let Some(path) = req.stats {
        let mut json = gargantua::stats_json(backend, device, width, height, st, seconds, notes);
        if let Some(f) = flux_jy {
            // Σ I_ν ΔΩ over the picture, Jy (an emitter in physical units: [formula]).
            json["flux_jy"] = serde_json::json!(f);
        }
        let text =
            serde_json::to_string_pretty(&json).map_err(|e| Failure::runtime(e.to_string()))?;
        media::output::write_atomically(path, |tmp| {
            std::fs::write(tmp, &text).map_err(|e| e.to_string())
        })
        .map_err(Failure::runtime)?;
    }
    if !req.quiet {
        eprintln!(
            "wrote {} ({} × {}, {} spp) in {:.1} s on the {backend}: {} rays, {:.0} rays/s, {:.1} steps/ray",
            req.output.display(),
            width,
            height,
            st.spp,
            seconds,
            st.rays,
            st.rays as f64 / seconds.max(1e-9),
            st.steps as f64 / st.rays.max(1) as f64
        );
        if let Some(f) = flux_jy {
            eprintln!("total flux density {f:.6} Jy");
        }
    }
    Ok(())
}
