//! `gargantua animate`: a scene's `[animation]` rendered frame by frame.
//!
//! Frame k is the still scene at t_k = time.t + speed · k / fps with every keyframed
//! key evaluated there (`scene::Scene::frame`), so frame k is exactly what
//! `gargantua render` draws for `gargantua scene SCENE --frame k`.
//!
//! Outputs: a numbered PNG or EXR sequence (`frames/%04d.png`), an animated GIF or APNG
//! (pure-Rust encoders), or a video (.mp4 .mov .mkv .webm) through `ffmpeg` on the PATH.
//! A GIF, APNG or video is assembled from PNG frames kept in `OUT.frames/` until it is
//! written. Every frame is written atomically, so an existing frame file is complete:
//! a rerun skips it (resume), and a killed job loses at most the frames in flight.
//!
//! Shards: `--shard K/N` renders frames K, K + N, K + 2N, ... (frames are independent
//! and deterministic), or K and N come from `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`
//! and `SLURM_ARRAY_TASK_COUNT`, or from `JOB_COMPLETION_INDEX` (Kubernetes Indexed
//! Jobs) and `GARGANTUA_SHARD_COUNT`. A shard of several never assembles; `--assemble`
//! joins the frames once all shards are done.
//!
//! Speed: when the frames differ only in shading-only keys (see `render::reshade`),
//! every ray is traced once and each frame re-shaded from the cache; the choice depends
//! only on the scene and `--cache`, never on which frames are left, so all shards and
//! reruns make identical frames.

use crate::render_cmd::Backend;
use crate::Failure;
use clap::Args;
use media::movie::{frame_path, frames_dir_pattern, manifest_path, parse_pattern};
use media::output::{write_atomically, write_frame, Format, ImageMetadata};
use render::reshade::{check_shading_only, CacheError, ShadingCache};
use render::Renderer;
use scene::Scene;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Args)]
pub struct AnimateArgs {
    /// Scene file (TOML) with an [animation] section, or a preset (e.g. `orbit`,
    /// `fly-in`), or an APNG Gargantua wrote (the animation it carries); default: the
    /// `orbit` preset. Optional with --assemble.
    pub scene: Option<String>,
    /// Output: a numbered sequence `frames/%04d.png` or `.exr` (`%d`, `%0Nd`), an
    /// animated `.gif` or `.apng`, or a video `.mp4` `.mov` `.mkv` `.webm` (needs ffmpeg).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Number of frames (animation.frames).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of video (animation.fps); frame k is at t = time.t + speed·k/fps.
    #[arg(long)]
    pub fps: Option<f64>,
    /// Override a scene key, e.g. --set animation.speed=20 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Image width in pixels (image.width).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (image.height).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel of the first pass (image.spp); full renders then refine edges adaptively (image.adaptive, image.max_spp), re-shaded frames keep uniform samples.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Render only frames K, K+N, K+2N, ... (K from 0). Default: from SLURM_ARRAY_TASK_ID
    /// and SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX and GARGANTUA_SHARD_COUNT,
    /// else every frame.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Join finished frames into the GIF/APNG/video OUTPUT instead of rendering: from
    /// OUTPUT.frames/ (what a sharded render to OUTPUT leaves), or from the sequence
    /// PATTERN given here.
    #[arg(long, value_name = "PATTERN", num_args = 0..=1, default_missing_value = "")]
    pub assemble: Option<String>,
    /// Ray cache for a fixed camera: auto (when the frames differ only in shading-only
    /// keys), on (an error if they do not), off (every frame rendered in full).
    #[arg(long, default_value = "auto", value_parser = ["auto", "on", "off"])]
    pub cache: String,
    /// Error budget of the ray cache: gas samples are dropped while they change a ray's
    /// light by at most this fraction in all (0 keeps every sample: the re-shade is then
    /// the full render to f32 rounding).
    #[arg(long, default_value_t = 1e-3, value_name = "FRACTION")]
    pub cache_tolerance: f64,
    /// Largest ray cache in GiB; beyond it (auto) frames are rendered in full.
    #[arg(long, default_value_t = 4.0, value_name = "GIB")]
    pub cache_memory: f64,
    /// Where frames are rendered: `cpu` (f64, all cores, with the ray cache when the
    /// camera is fixed), `gpu` (wgpu compute shaders in f32, any adapter including
    /// software ones such as lavapipe: the shaders are compiled once and each frame's
    /// scene uploaded into them; the ray cache is a CPU path, so every frame is rendered
    /// in full on the device; an error with --cache on or a custom metric) or `auto` (the
    /// GPU if a hardware adapter exists, the scene is supported and --cache is not `on`,
    /// else the CPU). CPU and GPU frames agree to the cross-check's thresholds, not bit
    /// for bit: resume and shard one animation on one back end.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: crate::render_cmd::Backend,
    /// Keep OUTPUT.frames/ after the GIF/APNG/video is written.
    #[arg(long)]
    pub keep_frames: bool,
    /// No progress bar or summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What the output path asks for.
#[derive(Clone, Debug, PartialEq)]
enum Output {
    /// Numbered frames: the pattern and the image format.
    Sequence(String, Format),
    Gif,
    Apng,
    /// ffmpeg container name.
    Video(&'static str),
}

fn output_kind(path: &Path) -> Result<Output, Failure> {
    let text = path.to_string_lossy().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if text.contains('%') {
        parse_pattern(&text).map_err(Failure::input)?;
        let format = match ext.as_str() {
            "png" => Format::Png,
            "exr" => Format::Exr,
            _ => {
                return Err(Failure::input(format!(
                "--output {text}: a frame sequence must end in .png or .exr, e.g. frames/%04d.png"
            )))
            }
        };
        return Ok(Output::Sequence(text, format));
    }
    Ok(match ext.as_str() {
        "gif" => Output::Gif,
        "apng" => Output::Apng,
        "mp4" | "m4v" => Output::Video("mp4"),
        "mov" => Output::Video("mov"),
        "mkv" => Output::Video("matroska"),
        "webm" => Output::Video("webm"),
        "png" | "exr" => {
            return Err(Failure::input(format!(
                "--output {text}: a single .{ext} cannot hold an animation: use a numbered sequence such as frames/%04d.{ext}, or .apng for an animated PNG"
            )))
        }
        _ => {
            return Err(Failure::input(format!(
                "--output {text}: unknown animation format; use frames/%04d.png, frames/%04d.exr, .gif, .apng, .mp4, .mov, .mkv or .webm"
            )))
        }
    })
}

/// Which frames this process renders: (K, N).
fn shard(arg: Option<&str>) -> Result<(u32, u32), Failure> {
    let env = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
    let num = |name: &str, v: &str| -> Result<u32, Failure> {
        v.trim()
            .parse::<u32>()
            .map_err(|_| Failure::input(format!("{name} = `{v}` is not a whole number ≥ 0")))
    };
    let (k, n, source) = if let Some(a) = arg {
        let (k, n) = a.split_once('/').ok_or_else(|| {
            Failure::input(format!(
                "--shard `{a}`: expected K/N, e.g. --shard 0/4 (frames 0, 4, 8, ...)"
            ))
        })?;
        (num("--shard K", k)?, num("--shard N", n)?, "--shard")
    } else if let Some(id) = env("SLURM_ARRAY_TASK_ID") {
        let count = env("SLURM_ARRAY_TASK_COUNT").ok_or_else(|| {
            Failure::input(
                "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not: give --shard K/N",
            )
        })?;
        let min = match env("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        (
            id.checked_sub(min).ok_or_else(|| {
                Failure::input("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")
            })?,
            num("SLURM_ARRAY_TASK_COUNT", &count)?,
            "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT",
        )
    } else if let Some(idx) = env("JOB_COMPLETION_INDEX") {
        let count = env("GARGANTUA_SHARD_COUNT").ok_or_else(|| {
            Failure::input(
                "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but GARGANTUA_SHARD_COUNT is not: set it to the Job's completions, or give --shard K/N",
            )
        })?;
        (
            num("JOB_COMPLETION_INDEX", &idx)?,
            num("GARGANTUA_SHARD_COUNT", &count)?,
            "JOB_COMPLETION_INDEX/GARGANTUA_SHARD_COUNT",
        )
    } else {
        return Ok((0, 1));
    };
    if n == 0 || k >= n {
        return Err(Failure::input(format!(
            "{source}: shard {k} of {n} does not exist; K must be 0 to N − 1 and N ≥ 1"
        )));
    }
    Ok((k, n))
}

/// Loads the scene of an animation with the command-line settings applied.
fn load_scene(args: &AnimateArgs) -> Result<Scene, Failure> {
    let (text, origin) =
        crate::render_cmd::scene_source(Some(args.scene.as_deref().unwrap_or("orbit")))?;
    let mut table = scene::parse_table(&text, &origin)?;
    let mut overrides = args.overrides.clone();
    for (key, v) in [
        ("image.width", args.width),
        ("image.height", args.height),
        ("image.spp", args.spp),
        ("animation.frames", args.frames),
    ] {
        if let Some(v) = v {
            overrides.push(format!("{key}={v}"));
        }
    }
    if let Some(fps) = args.fps {
        overrides.push(format!("animation.fps={fps:?}"));
    }
    let notes = scene::apply_overrides(&mut table, &origin, &overrides)?;
    crate::render_cmd::say_notes(&notes);
    if args.frames.is_some() {
        // --frames replaces a length given as a duration.
        if let Some(toml::Value::Table(a)) = table.get_mut("animation") {
            a.remove("duration");
        }
    }
    Ok(Scene::from_table(table)?)
}

/// Every frame's still scene, validated (an invalid keyed value names frame and key).
pub fn frame_scenes(scene: &Scene) -> Result<Vec<Scene>, Failure> {
    let count = frame_count(scene)?;
    (0..count).map(|k| Ok(scene.frame(k)?)).collect()
}

fn frame_count(scene: &Scene) -> Result<u32, Failure> {
    scene
        .animation
        .as_ref()
        .and_then(|a| a.frame_count())
        .ok_or_else(|| {
            Failure::input(
                "the scene does not say how many frames: give --frames N, or animation.frames (or animation.duration in seconds) in the scene",
            )
        })
}

/// `gargantua scene --frame K`: the still scene of frame K.
pub fn frame_scene(scene: &Scene, k: u32) -> Result<Scene, Failure> {
    let count = frame_count(scene)?;
    if k >= count {
        return Err(Failure::input(format!(
            "--frame {k}: the animation has frames 0 to {}",
            count - 1
        )));
    }
    Ok(scene.frame(k)?)
}

fn no_ffmpeg(frames: &str) -> Failure {
    Failure::runtime(format!(
        "ffmpeg was not found on the PATH, so no video can be written: install it (e.g. apt-get install ffmpeg), or write .gif, .apng or a frame sequence instead; the frames are kept as {frames}"
    ))
}

/// Whether a frame file on disk is complete and of the right size (frames are written
/// atomically, so this only fails for files made by something else or another render).
fn existing_frame_ok(path: &Path, width: usize, height: usize) -> Result<bool, Failure> {
    if !path.is_file() {
        return Ok(false);
    }
    let size = media::movie::frame_size(path);
    match size {
        Ok((w, h)) if (w, h) == (width, height) => Ok(true),
        Ok((w, h)) => Err(Failure::input(format!(
            "{} exists but is {w} × {h}, not {width} × {height}: it belongs to another render; remove the old frames or choose another --output",
            path.display()
        ))),
        Err(e) => Err(Failure::input(format!(
            "{} exists but cannot be read ({e}); remove it and rerun to render it again",
            path.display()
        ))),
    }
}

/// The manifest beside a frame sequence: the resolved animation scene, so a rerun with
/// another scene does not silently keep stale frames.
fn check_manifest(pattern: &str, scene: &Scene) -> Result<(), Failure> {
    let first = frame_path(pattern, 0);
    let dir = media::output::directory_of(&first).to_path_buf();
    std::fs::create_dir_all(&dir).map_err(|e| {
        Failure::runtime(format!(
            "cannot create the directory {}: {e}",
            dir.display()
        ))
    })?;
    let manifest = manifest_path(pattern).map_err(Failure::input)?;
    let text = scene.resolved().to_toml();
    if let Ok(old) = std::fs::read_to_string(&manifest) {
        if old != text {
            return Err(Failure::input(format!(
                "the frames {pattern} were rendered from another scene or size (see {}): remove them (and that file) or choose another --output",
                manifest.display()
            )));
        }
        return Ok(());
    }
    write_atomically(&manifest, |tmp| {
        std::fs::write(tmp, &text).map_err(|e| e.to_string())
    })
    .map_err(Failure::runtime)
}

fn progress_bar(show: bool, len: u64, what: &str) -> Option<indicatif::ProgressBar> {
    show.then(|| {
        let b = indicatif::ProgressBar::new(len);
        b.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} {{msg}} {{elapsed}} elapsed, ETA {{eta}}"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    })
}

pub fn run(args: &AnimateArgs) -> Result<(), Failure> {
    let kind = output_kind(&args.output)?;
    if let Some(from) = &args.assemble {
        return assemble_command(args, &kind, from);
    }
    let scene = load_scene(args)?;
    let mut frames = frame_scenes(&scene)?;
    let count = frames.len() as u32;
    let (k0, n) = shard(args.shard.as_deref())?;
    let pattern = match &kind {
        Output::Sequence(p, _) => p.clone(),
        _ => frames_dir_pattern(&args.output),
    };
    if matches!(kind, Output::Video(_)) && n == 1 && !media::movie::ffmpeg_available() {
        return Err(no_ffmpeg(&pattern));
    }
    if let Output::Video(_) | Output::Gif | Output::Apng = kind {
        media::output::check_output_directory(&args.output).map_err(Failure::input)?;
    }
    check_manifest(&pattern, &scene)?;
    let (width, height) = (scene.image.width as usize, scene.image.height as usize);
    // What the emitters cannot do as asked (the same in every frame), said once.
    if let Some(first) = frames.first() {
        let spacetime = first
            .build_spacetime()
            .map_err(|e| Failure::input(e.to_string()))?;
        let emitters =
            emission::emitters::Emitters::new(first, &spacetime).map_err(Failure::input)?;
        crate::render_cmd::say_notes(&emitters.notes);
    }

    // Which frames are left (resume: complete frames on disk are kept).
    let mine: Vec<u32> = (k0..count).step_by(n as usize).collect();
    let mut todo = Vec::new();
    for &k in &mine {
        if !existing_frame_ok(&frame_path(&pattern, k), width, height)? {
            todo.push(k);
        }
    }
    let skipped = mine.len() - todo.len();

    // Ray cache or full renders: decided from the scene alone (see the module docs).
    let shading_only = check_shading_only(&frames);
    let use_cache = match (args.cache.as_str(), &shading_only) {
        ("off", _) => false,
        ("on", Err(why)) => {
            return Err(Failure::input(format!(
                "--cache on: the frames cannot share one ray cache: {why}"
            )))
        }
        ("on", Ok(())) => true,
        (_, r) => r.is_ok() && count >= 2,
    };
    if !(0.0..=0.1).contains(&args.cache_tolerance) {
        return Err(Failure::input(format!(
            "--cache-tolerance must be between 0 and 0.1 (a fraction of each ray's light), got {}",
            args.cache_tolerance
        )));
    }
    if !(args.cache_memory > 0.0 && args.cache_memory.is_finite()) {
        return Err(Failure::input(format!(
            "--cache-memory must be a positive number of GiB, got {}",
            args.cache_memory
        )));
    }
    // The GPU renders every frame in full (no ray cache on the device): built once from
    // the first frame left, then each frame's scene uploaded into the same pipelines.
    let backend = match (args.backend, args.cache.as_str()) {
        (Backend::Gpu, "on") => {
            return Err(Failure::input(
                "--backend gpu renders every frame in full on the device; the ray cache (--cache on) is a CPU path: use --backend cpu, or --cache auto/off",
            ))
        }
        (Backend::Auto, "on") => Backend::Cpu,
        (b, _) => b,
    };
    let mut gpu_renderer = match todo.first() {
        Some(&k) if backend != Backend::Cpu => {
            let first = Renderer::new(&frames[k as usize])
                .map_err(|e| Failure::input(format!("frame {k}: {e}")))?;
            crate::render_cmd::choose_backend(
                &first,
                &crate::render_cmd::RenderRequest {
                    backend,
                    output: &args.output,
                    stats: None,
                    quiet: args.quiet,
                    resume: false,
                },
            )?
        }
        _ => None,
    };
    let use_cache = use_cache && gpu_renderer.is_none();
    let show = !args.quiet && std::io::stderr().is_terminal();
    static STOP: AtomicBool = AtomicBool::new(false);
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
    let start = Instant::now();
    let mut cache = None;
    if use_cache && !todo.is_empty() {
        let mut cache_note;
        let min_opacity = frames
            .iter()
            .map(|f| f.disk.opacity)
            .fold(f64::INFINITY, f64::min);
        let bar = progress_bar(show, height as u64, "tracing rays once");
        let t = Instant::now();
        let budget = (args.cache_memory * (1u64 << 30) as f64) as usize;
        match ShadingCache::build(
            &frames[0],
            min_opacity,
            args.cache_tolerance,
            budget,
            &|| !STOP.load(Ordering::Relaxed),
            &|d| {
                if let Some(b) = &bar {
                    b.set_position(d as u64);
                }
            },
        ) {
            Ok(c) => {
                cache_note = format!(
                    "ray cache: {:.1} s to trace, {:.1} MB ({:.0} bytes/pixel, {:.1} gas samples/pixel)",
                    t.elapsed().as_secs_f64(),
                    c.bytes as f64 / 1e6,
                    c.bytes as f64 / (width * height) as f64,
                    c.samples as f64 / (width * height) as f64
                );
                if render::adaptive::Refinement::of(&frames[0]).is_some() {
                    cache_note.push_str(&format!(
                        "; the cache samples each pixel uniformly ({} spp): image.adaptive refines full renders only (--cache off)",
                        frames[0].image.spp
                    ));
                    // The frames carry the scene they are: rendering one again from
                    // its file gives the same bytes.
                    for f in frames.iter_mut() {
                        f.image.adaptive = false;
                    }
                }
                cache = Some(c);
            }
            Err(CacheError::Interrupted) => return Err(interrupted(0, todo.len())),
            Err(e @ CacheError::TooLarge { .. }) if args.cache == "auto" => {
                cache_note = format!("no ray cache ({e}): every frame rendered in full");
            }
            Err(e) => return Err(Failure::input(format!("ray cache: {e}"))),
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        if !args.quiet {
            eprintln!("{cache_note}");
        }
    }

    let bar = progress_bar(show, todo.len() as u64, "frames");
    let mut frame_seconds = Vec::new();
    for (i, &k) in todo.iter().enumerate() {
        if STOP.load(Ordering::Relaxed) {
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            return Err(interrupted(i, todo.len()));
        }
        let t = Instant::now();
        let scene_k = &frames[k as usize];
        if let Some(b) = &bar {
            b.set_message(format!("(frame {k})"));
        }
        if let Some((r, device)) = &mut gpu_renderer {
            gpu_frame(
                r,
                device,
                scene_k,
                k,
                &frame_path(&pattern, k),
                &STOP,
                i,
                todo.len(),
            )?;
            frame_seconds.push(t.elapsed().as_secs_f64());
            if let Some(b) = &bar {
                b.set_position(i as u64 + 1);
            }
            continue;
        }
        let frame = match &cache {
            Some(c) => c
                .shade(scene_k)
                .map_err(|e| Failure::runtime(format!("frame {k}: {e}")))?,
            None => {
                let renderer = Renderer::new(scene_k)
                    .map_err(|e| Failure::input(format!("frame {k}: {e}")))?;
                renderer.render(&|_| {})
            }
        };
        if frame.stats.nan_pixels > 0 && !args.quiet {
            eprintln!(
                "warning: frame {k}: {} non-finite pixels were set to 0",
                frame.stats.nan_pixels
            );
        }
        // A frame re-shaded from the ray cache is the full render to the cache's error
        // budget, not bit for bit: the metadata says which it is.
        let backend = if cache.is_some() {
            format!("cpu, ray cache (tolerance {})", args.cache_tolerance)
        } else {
            "cpu".to_string()
        };
        let meta = ImageMetadata::new(scene_k, backend);
        write_frame(frame, &scene_k.post, &meta, &frame_path(&pattern, k))
            .map_err(Failure::runtime)?;
        frame_seconds.push(t.elapsed().as_secs_f64());
        if let Some(b) = &bar {
            b.set_position(i as u64 + 1);
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !args.quiet {
        let mean = frame_seconds.iter().sum::<f64>() / frame_seconds.len().max(1) as f64;
        eprintln!(
            "rendered {} frame(s) of {count} ({} already complete{}) in {:.1} s, {:.2} s per frame{}: {pattern}",
            todo.len(),
            skipped,
            if n > 1 {
                format!(", shard {k0}/{n}")
            } else {
                String::new()
            },
            start.elapsed().as_secs_f64(),
            mean,
            if cache.is_some() {
                " (re-shaded from the ray cache)"
            } else if gpu_renderer.is_some() {
                " on the GPU"
            } else {
                ""
            },
        );
    }
    match kind {
        Output::Sequence(..) => Ok(()),
        _ if n > 1 => {
            if !args.quiet {
                eprintln!(
                    "shard {k0}/{n} done; when every shard is, join the frames with: gargantua animate {} -o {} --assemble",
                    args.scene.as_deref().unwrap_or("orbit"),
                    args.output.display()
                );
            }
            Ok(())
        }
        _ => {
            let fps = scene.animation.as_ref().map_or(30.0, |a| a.fps);
            let animation = scene.resolved().to_toml();
            assemble(
                &kind,
                &pattern,
                count,
                fps,
                Some(animation),
                &args.output,
                args.quiet,
            )?;
            if !args.keep_frames {
                remove_frames(&pattern, count);
            }
            Ok(())
        }
    }
}

/// Renders frame `k` on the device and writes it as `gargantua render --backend gpu`
/// does (post-processing on the device, the same encoders), so frame k is that still.
/// The scene is uploaded into the compiled renderer; a frame whose tables changed shape
/// (e.g. a keyed disk edge) gets a new renderer.
#[allow(clippy::too_many_arguments)]
fn gpu_frame(
    r: &mut gpu::GpuRenderer,
    device: &str,
    scene_k: &Scene,
    k: u32,
    path: &Path,
    stop: &AtomicBool,
    done: usize,
    total: usize,
) -> Result<(), Failure> {
    let failed = |e: gpu::GpuError| Failure::runtime(format!("frame {k}: GPU render failed: {e}"));
    let cpu = Renderer::new(scene_k).map_err(|e| Failure::input(format!("frame {k}: {e}")))?;
    match r.update(&cpu) {
        Ok(()) => {}
        Err(gpu::GpuError::Unsupported(_)) => {
            let device = gpu::Gpu::new().map_err(failed)?;
            *r = gpu::GpuRenderer::new(&device, &cpu).map_err(failed)?;
        }
        Err(e) => return Err(failed(e)),
    }
    let mut frame = match r.render(stop, &|_| {}).map_err(failed)? {
        gpu::Outcome::Complete(f) => f,
        gpu::Outcome::Interrupted { .. } => return Err(interrupted(done, total)),
    };
    if frame.stats.nan_pixels > 0 {
        eprintln!(
            "warning: frame {k}: {} non-finite pixels were set to 0",
            frame.stats.nan_pixels
        );
    }
    let post = r
        .post(&scene_k.post, Some(&frame.bolometric), true)
        .map_err(failed)?
        .ok_or_else(|| failed(gpu::GpuError::Device("nothing read back".into())))?;
    frame.rgb = post.rgb;
    let meta = ImageMetadata::new(scene_k, format!("gpu: {device}"));
    media::output::write_processed(
        &frame,
        Some(&post.display),
        scene_k.post.tone_map,
        &meta,
        path,
    )
    .map_err(Failure::runtime)
}

fn interrupted(done: usize, total: usize) -> Failure {
    Failure {
        code: 130,
        message: format!(
            "interrupted after {done} of {total} frames; the finished frames are kept: run the same command again to continue"
        ),
    }
}

fn remove_frames(pattern: &str, count: u32) {
    for k in 0..count {
        let _ = std::fs::remove_file(frame_path(pattern, k));
    }
    let first = frame_path(pattern, 0);
    if let Some(dir) = first.parent() {
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if name.starts_with(".gargantua-animation-") && name.ends_with(".toml") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
        let _ = std::fs::remove_dir(dir);
    }
}

/// `--assemble [PATTERN]`.
fn assemble_command(args: &AnimateArgs, kind: &Output, from: &str) -> Result<(), Failure> {
    if let Output::Sequence(..) = kind {
        return Err(Failure::input(
            "--assemble writes a .gif, .apng or video; the output is a frame sequence already",
        ));
    }
    let default_dir = from.is_empty();
    let pattern = if default_dir {
        frames_dir_pattern(&args.output)
    } else {
        parse_pattern(from).map_err(Failure::input)?;
        if !from.to_ascii_lowercase().ends_with(".png") {
            return Err(Failure::input(format!(
                "--assemble {from}: frames to assemble must be PNG (render them with -o frames/%04d.png)"
            )));
        }
        from.to_string()
    };
    // The animation an APNG carries: the scene given, else the manifest the render left
    // beside the frames.
    let mut animation = manifest_path(&pattern)
        .map_err(Failure::input)
        .ok()
        .and_then(|m| std::fs::read_to_string(m).ok());
    let (count, fps) = if args.scene.is_some() || args.frames.is_some() {
        let scene = load_scene(args)?;
        let count = frame_count(&scene)?;
        animation = Some(scene.resolved().to_toml());
        (count, scene.animation.as_ref().map_or(30.0, |a| a.fps))
    } else {
        let mut c = 0;
        while frame_path(&pattern, c).is_file() {
            c += 1;
        }
        (c, args.fps.unwrap_or(30.0))
    };
    if count == 0 {
        return Err(Failure::input(format!(
            "--assemble: no frames found at {pattern}"
        )));
    }
    let missing: Vec<u32> = (0..count)
        .filter(|&k| !frame_path(&pattern, k).is_file())
        .collect();
    if let Some(first) = missing.first() {
        return Err(Failure::input(format!(
            "--assemble: {} of {count} frames are missing (the first is {}); finish every shard first",
            missing.len(),
            frame_path(&pattern, *first).display()
        )));
    }
    if let Output::Video(_) = kind {
        if !media::movie::ffmpeg_available() {
            return Err(no_ffmpeg(&pattern));
        }
    }
    assemble(
        kind,
        &pattern,
        count,
        fps,
        animation,
        &args.output,
        args.quiet,
    )?;
    if default_dir && !args.keep_frames {
        remove_frames(&pattern, count);
    }
    Ok(())
}

/// Joins PNG frames 0..count into a GIF, APNG or video. An APNG carries `animation` (the
/// resolved animation scene, so `gargantua animate` of it renders it again) and the back
/// end frame 0 was rendered on, as its frames carry theirs.
fn assemble(
    kind: &Output,
    pattern: &str,
    count: u32,
    fps: f64,
    animation: Option<String>,
    output: &Path,
    quiet: bool,
) -> Result<(), Failure> {
    let t = Instant::now();
    let fail = |e: String| Failure::runtime(format!("cannot write {}: {e}", output.display()));
    let path = |k| frame_path(pattern, k);
    let frames = media::movie::Frames { count, path: &path };
    match kind {
        Output::Gif => media::movie::write_gif(&frames, fps, output).map_err(fail)?,
        Output::Apng => media::movie::write_apng(&frames, fps, animation, output).map_err(fail)?,
        Output::Video(container) => {
            media::movie::write_video(pattern, container, fps, output).map_err(fail)?
        }
        Output::Sequence(..) => {}
    }
    if !quiet {
        eprintln!(
            "wrote {} ({count} frames at {fps} fps) in {:.1} s",
            output.display(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns() {
        assert!(matches!(
            output_kind(Path::new("a/%03d.exr")),
            Ok(Output::Sequence(_, Format::Exr))
        ));
        assert_eq!(
            output_kind(Path::new("m.mp4")).ok(),
            Some(Output::Video("mp4"))
        );
        assert!(output_kind(Path::new("m.png")).is_err());
    }
}
