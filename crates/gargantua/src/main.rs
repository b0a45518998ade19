//! `gargantua` — command-line interface of the Gargantua black hole renderer.
//!
//! Exit codes: 0 success, 1 a run-time failure (e.g. an output that cannot be written),
//! 2 bad input (scene file, `--set`, arguments) with a message naming the problem.

mod animate;
mod geodesics;
mod render_cmd;

use gargantua::trace;
use gargantua::Failure;

use clap::{Args, Parser, Subcommand};
use scene::{Scene, SceneError};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gargantua",
    version,
    about = "Renders black holes as general relativity says they look.",
    long_about = "Gargantua traces light along null geodesics of a chosen spacetime \
(Schwarzschild, Kerr, Reissner–Nordström, Kerr–Newman, negative mass, naked \
singularities, the Ellis wormhole, or a metric you type in).\n\n\
Units are geometric (G = c = 1): lengths in units of the mass M, angles in degrees.\n\
Scene keys can come from a TOML file and be overridden with --set KEY=VALUE, e.g.\n  \
gargantua trace --set spacetime.kind=kerr --set spacetime.spin=0.9 --alpha 3 --beta 0"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Trace one light ray backwards from the camera and print a JSON report.
    Trace(TraceArgs),
    /// Draw a fan of light rays in the equatorial plane (PNG or SVG).
    Geodesics(GeodesicsArgs),
    /// Render a scene file or preset to PNG (8-bit sRGB) or EXR (linear float channels);
    /// the file carries its scene, so `render IMAGE` renders it again.
    Render(RenderArgs),
    /// Print the fully resolved scene (every default filled in) as TOML, also the one an
    /// image written by Gargantua carries.
    Scene(ScenePrintArgs),
    /// List the built-in presets.
    Presets,
    /// Render a scene's [animation] (time and keyframed keys) to a frame sequence, GIF,
    /// APNG or video; resumable, shardable over a render farm.
    Animate(animate::AnimateArgs),

    /// Open the interactive window: the picture, every scene parameter live, presets.
    #[command(
        long_about = "Opens a window on a scene file or preset. The side panel holds every scene key \
(units in the labels). On the CPU back end the picture renders progressively: a small preview at \
once, then full size and supersampling when nothing moves; on the GPU back end every frame is \
full size (--backend). The status bar shows the back end and the frame rate.\n\n\
Mouse: drag orbits the camera, the wheel changes the distance. Keys: space play/pause \
(animates time.t), R reset view, S save image, H or F1 help.\n\n\
Needs a display (X11); on a machine without one: xvfb-run gargantua view"
    )]
    View(ViewArgs),
}

#[derive(Args)]
struct ViewArgs {
    /// Scene file (TOML), an image Gargantua wrote (PNG/EXR: the scene it carries) or a
    /// preset name; default: the `interstellar` preset.
    scene: Option<String>,
    /// Override a scene key before opening (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Keep the scene's image.width × image.height (scaled to fit) instead of making the
    /// picture as large as the window.
    #[arg(long)]
    no_fit: bool,
    /// Start with the animation playing (time.t advancing; space pauses).
    #[arg(long)]
    play: bool,
    /// Window size in points, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x760")]
    window: String,
    /// Where frames are rendered: `cpu` (progressive: a small preview at once, then full
    /// size and supersampling), `gpu` (every frame at full size and the scene's spp on
    /// the device, any adapter including software ones such as lavapipe; an error if
    /// there is none) or `auto` (the GPU if a hardware adapter exists, else the CPU).
    /// Scenes the GPU cannot render (custom metrics) fall back to the CPU, and the window
    /// says why.
    #[arg(long, value_enum, default_value = "auto")]
    backend: render_cmd::Backend,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML), preset name (see `gargantua presets`), or a PNG/EXR that
    /// Gargantua wrote: it carries its scene, so this renders it again (`--set`,
    /// `--width` ... apply on top); default: the `interstellar` preset.
    scene: Option<String>,
    /// Override a scene key, e.g. --set disk.temperature=9000 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Output image: .png (tone-mapped sRGB) or .exr (linear RGB + bolometric, redshift, radius).
    #[arg(short, long, default_value = "gargantua.png")]
    output: PathBuf,
    /// Image width in pixels (image.width).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (image.height).
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel of the first pass (image.spp); adaptive anti-aliasing then refines edges, the photon ring and stars to image.max_spp (default 16; --set image.adaptive=false for uniform sampling).
    #[arg(long)]
    spp: Option<u32>,
    /// Write render statistics (rays, steps, fates, seconds, nan_pixels) as JSON.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
    /// No progress bar or summary.
    #[arg(long, short)]
    quiet: bool,
    /// Continue an interrupted render from its checkpoint (OUTPUT.checkpoint), e.g. after
    /// Ctrl-C or a crash; the result is bit-identical to an uninterrupted render. CPU back
    /// end only: the GPU renders the whole picture in one go and keeps no checkpoint.
    #[arg(long)]
    resume: bool,
    /// Where to render: `cpu` (f64, all cores, checkpointed tiles), `gpu` (wgpu compute
    /// shaders in f32, any adapter including software ones such as lavapipe; an error if
    /// there is none or the scene has a custom metric) or `auto` (the GPU if a hardware
    /// adapter exists and the scene is supported, else the CPU; says which and why).
    #[arg(long, value_enum, default_value = "auto")]
    backend: render_cmd::Backend,
}

#[derive(Args)]
struct ScenePrintArgs {
    /// Scene file, preset name, or a PNG/EXR that Gargantua wrote (prints the scene it
    /// carries); default: the `interstellar` preset.
    scene: Option<String>,
    /// Override a scene key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Print the still scene of frame K of the scene's [animation] instead (renders
    /// exactly as that frame).
    #[arg(long, value_name = "K")]
    frame: Option<u32>,
}

/// Options shared by every command that reads a scene.
#[derive(Args, Clone)]
struct SceneArgs {
    /// Scene file (TOML), or a PNG/EXR that Gargantua wrote (the scene it carries).
    /// Without one, every key takes its default.
    scene: Option<PathBuf>,
    /// Override a scene key, e.g. --set spacetime.spin=0.9 (repeatable; VALUE is TOML,
    /// a bare word is a string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl SceneArgs {
    fn load(&self) -> Result<Scene, SceneError> {
        let (text, origin) = match &self.scene {
            Some(path) => (
                media::output::read_scene_text(path).map_err(|e| SceneError::new("", e))?,
                path.display().to_string(),
            ),
            None => (String::new(), "(defaults)".to_string()),
        };
        let (scene, notes) = Scene::from_toml_with_notes(&text, &origin, &self.overrides)?;
        render_cmd::say_notes(&notes);
        Ok(scene)
    }
}

#[derive(Args)]
struct TraceArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Image-plane coordinate α in units of M (to the right). Kerr–Newman family: Bardeen's
    /// α, fixing λ = L_z/E = −α sin i; other spacetimes: screen position at the camera's distance.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    alpha: f64,
    /// Image-plane coordinate β in units of M (up); Kerr–Newman: η = β² + (α² − a²) cos² i.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    beta: f64,
    /// Also print the points along the ray (t, x, y, z after every accepted step); a ray
    /// that falls in is then followed down to the horizon instead of ending as soon as
    /// its capture is certain.
    #[arg(long)]
    path: bool,
}

#[derive(Args)]
struct GeodesicsArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output file, .png or .svg.
    #[arg(short, long, default_value = "rays.png")]
    output: PathBuf,
    /// Number of rays in the fan (1..=2000).
    #[arg(long, default_value_t = 41)]
    rays: usize,
    /// Half-width of the plotted square, in M.
    #[arg(long, default_value_t = 20.0)]
    extent: f64,
    /// Impact parameters span ±this, in M.
    #[arg(long, default_value_t = 12.0)]
    max_impact: f64,
    /// Image width in pixels (100..=8000).
    #[arg(long, default_value_t = 1200)]
    width: u32,
    /// Image height in pixels (100..=8000).
    #[arg(long, default_value_t = 1200)]
    height: u32,
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Trace(args) => {
            let scene = args.scene.load()?;
            trace::run(&scene, args.alpha, args.beta, args.path)
        }
        Command::Render(args) => {
            let mut overrides = args.overrides.clone();
            for (key, v) in [
                ("image.width", args.width),
                ("image.height", args.height),
                ("image.spp", args.spp),
            ] {
                if let Some(v) = v {
                    overrides.push(format!("{key}={v}"));
                }
            }
            let scene = render_cmd::load(args.scene.as_deref(), &overrides)?;
            render_cmd::render(
                &scene,
                &render_cmd::RenderRequest {
                    output: &args.output,
                    stats: args.stats.as_deref(),
                    quiet: args.quiet,
                    resume: args.resume,
                    backend: args.backend,
                },
            )
        }
        Command::Scene(args) => {
            let mut scene = render_cmd::load(args.scene.as_deref(), &args.overrides)?;
            if let Some(k) = args.frame {
                scene = animate::frame_scene(&scene, k)?;
            }
            render_cmd::print_scene(&scene);
            Ok(())
        }
        Command::Animate(args) => animate::run(&args),

        Command::View(args) => {
            let scene = render_cmd::load(args.scene.as_deref(), &args.overrides)?;
            let origin = match args.scene.as_deref() {
                Some(s) if std::path::Path::new(s).is_file() => s.to_string(),
                Some(s) => format!("preset {s}"),
                None => format!("preset {}", render_cmd::DEFAULT_PRESET),
            };
            let window = args
                .window
                .split_once('x')
                .and_then(|(w, h)| Some([w.trim().parse::<f32>().ok()?, h.trim().parse::<f32>().ok()?]))
                .filter(|[w, h]| (200.0..=16384.0).contains(w) && (150.0..=16384.0).contains(h))
                .ok_or_else(|| {
                    Failure::input(format!(
                        "--window `{}`: expected WIDTHxHEIGHT in points, e.g. 1280x760 (200x150 at least)",
                        args.window
                    ))
                })?;
            let options = viewer::ViewOptions {
                fit_to_window: !args.no_fit,
                window_size: window,
                play: args.play,
            };
            match view_device(args.backend)? {
                Some(device) => viewer::run_with(scene, origin, options, move |ctx| {
                    Box::new(viewer::GpuSource::new(
                        device,
                        Box::new(move || ctx.request_repaint()),
                    ))
                }),
                None => viewer::run(scene, origin, options),
            }
            .map_err(Failure::runtime)
        }
        Command::Presets => {
            render_cmd::presets();
            Ok(())
        }
        Command::Geodesics(args) => {
            let scene = args.scene.load()?;
            let spacetime = scene.build_spacetime()?;
            let options = geodesics::GeodesicsOptions {
                rays: args.rays,
                extent: args.extent,
                max_impact: args.max_impact,
                width: args.width,
                height: args.height,
            };
            let summary = geodesics::draw(&spacetime, &scene.caption(), &options, &args.output)
                .map_err(Failure::input)?;
            eprintln!(
                "wrote {}: {} rays, {} captured, {} escaped, {} other",
                args.output.display(),
                summary.rays,
                summary.captured,
                summary.escaped,
                summary.other
            );
            Ok(())
        }
    }
}

/// The device `gargantua view --backend` renders on: `None` for the CPU. `auto` takes a
/// hardware adapter only (on a software one the progressive CPU source is faster to
/// interact with).
fn view_device(backend: render_cmd::Backend) -> Result<Option<gpu::Gpu>, Failure> {
    match backend {
        render_cmd::Backend::Cpu => Ok(None),
        render_cmd::Backend::Gpu => gpu::Gpu::new().map(Some).map_err(|e| {
            Failure::runtime(format!("--backend gpu: {e}; use --backend cpu or auto"))
        }),
        render_cmd::Backend::Auto => match gpu::Gpu::new() {
            Ok(d) if d.info.device_type != gpu::wgpu::DeviceType::Cpu => {
                eprintln!("backend auto: the GPU, {}", d.describe());
                Ok(Some(d))
            }
            Ok(d) => {
                eprintln!(
                    "backend auto: the CPU (the only adapter, {}, is a software renderer; --backend gpu uses it anyway)",
                    d.describe()
                );
                Ok(None)
            }
            Err(e) => {
                eprintln!("backend auto: the CPU ({e})");
                Ok(None)
            }
        },
    }
}

fn main() -> ExitCode {
    // A bug must still read as a message, not a backtrace; the checkpoint of a render in
    // progress stays on disk for --resume.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("gargantua: internal error ({info}); any render checkpoint is kept: rerun with --resume");
    }));
    // Without a desktop session (no XDG_RUNTIME_DIR), Mesa's Vulkan device-select layer
    // prints "error: XDG_RUNTIME_DIR is invalid" twice whenever an adapter is probed,
    // which `--backend auto` does on every render. The layer only orders devices, so it
    // is switched off then. This runs first, while the process has a single thread
    // (setting the environment later, with threads running, would not be safe).
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("gargantua: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
