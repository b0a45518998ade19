//! The library half of the `gargantua` command line: what the command line and the
//! Python module (`crates/python`) share, so that both read scenes, choose back ends and
//! report traced rays with the same code and the same messages.
//! It may depend on every crate of the workspace; none depends on it but the Python
//! module.
//!
//! - [`scene_source`], [`load_scene`]: a scene argument (a scene file, an image that
//!   Gargantua wrote, or a preset name) and `--set` overrides to a validated scene.
//! - [`Backend`], [`choose_backend`]: `--backend cpu|gpu|auto`.
//! - [`trace::report`]: the JSON report of `gargantua trace`; [`stats_json`]: the
//!   statistics `render --stats` writes.
//!
//! The command line itself (argument parsing, progress bars, the window, figures,
//! animations) is the binary, built with the default `cli` feature; without it this
//! library needs only the physics, the scene and the two renderers.

pub mod trace;

use media::output::Format;
use render::Renderer;
use scene::presets::{DEFAULT_PRESET, PRESETS};
use scene::{Scene, SceneError};
use std::path::Path;

/// A failure with its exit code: 2 for bad input (a message naming the problem), 1 for a
/// run-time failure, 130 for an interrupted render.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Self {
        Failure {
            code: 2,
            message: format!("error in scene: {e}"),
        }
    }
}

impl Failure {
    pub fn input(message: impl Into<String>) -> Self {
        Failure {
            code: 2,
            message: message.into(),
        }
    }
    pub fn runtime(message: impl Into<String>) -> Self {
        Failure {
            code: 1,
            message: message.into(),
        }
    }
}

/// Resolves a scene argument: an existing file (a scene TOML, or a PNG or EXR that
/// Gargantua wrote: the scene it carries), else a preset name, else an error that lists
/// the presets. `None` means the default preset. Returns the text and where it came from
/// (for messages).
pub fn scene_source(arg: Option<&str>) -> Result<(String, String), Failure> {
    let name = arg.unwrap_or(DEFAULT_PRESET);
    let path = Path::new(name);
    if path.is_file() {
        let text = media::output::read_scene_text(path).map_err(Failure::input)?;
        return Ok((text, path.display().to_string()));
    }
    if Format::from_path(path).is_ok() {
        return Err(Failure::input(format!(
            "cannot read the image {}: there is no such file",
            path.display()
        )));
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

/// Loads a scene argument ([`scene_source`]) with `--set` overrides; the notes say what
/// of the scene was left out because an override chose a spacetime kind that does not
/// use it ([`scene::apply_overrides`]); the command line prints them once, on stderr.
pub fn load_scene(
    arg: Option<&str>,
    overrides: &[String],
) -> Result<(Scene, Vec<String>), Failure> {
    let (text, origin) = scene_source(arg)?;
    Ok(Scene::from_toml_with_notes(&text, &origin, overrides)?)
}

/// The statistics of a render, as `render --stats FILE.json` writes them: back end and
/// device, size, spp, rays, steps (total and per ray), seconds, rays per second, pixels
/// that came out non-finite, ray fates, and the renderer's notes.
pub fn stats_json(
    backend: &str,
    device: Option<&str>,
    width: usize,
    height: usize,
    st: &render::Stats,
    seconds: f64,
    notes: &[String],
) -> serde_json::Value {
    serde_json::json!({
        "backend": backend, "device": device,
        "width": width, "height": height, "spp": st.spp,
        "rays": st.rays, "steps_total": st.steps,
        "steps_mean": if st.rays > 0 { st.steps as f64 / st.rays as f64 } else { 0.0 },
        "seconds": seconds, "rays_per_second": st.rays as f64 / seconds.max(1e-9),
        "nan_pixels": st.nan_pixels, "fates": fates_json(&st.fates), "notes": notes,
        "refined_pixels": st.refined, "refined_spp": st.refined_spp,
    })
}

/// The fates met, as a JSON object from name to count (kinds no ray met are left out).
fn fates_json(fates: &render::FateCounts) -> serde_json::Value {
    fates
        .met()
        .map(|(kind, n)| (kind.name().to_string(), serde_json::Value::from(n)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// Which back end renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Backend {
    Cpu,
    Gpu,
    Auto,
}

/// Decides the back end: `Some` with a ready GPU renderer and the device's description
/// when it is the GPU. `resume` (continuing a CPU checkpoint) rules the GPU out; `say`
/// receives the sentences saying which back end `auto` took and why.
pub fn choose_backend(
    renderer: &Renderer,
    backend: Backend,
    resume: bool,
    say: &dyn Fn(String),
) -> Result<Option<(gpu::GpuRenderer, String)>, Failure> {
    match backend {
        Backend::Cpu => Ok(None),
        Backend::Gpu => {
            if resume {
                return Err(Failure::input(
                    "--resume continues a checkpointed CPU render; the GPU back end keeps no checkpoints (use --backend cpu)",
                ));
            }
            let device = gpu::Gpu::new().map_err(|e| {
                Failure::runtime(format!("--backend gpu: {e}; use --backend cpu or auto"))
            })?;
            let r = gpu::GpuRenderer::new(&device, renderer).map_err(|e| match e {
                gpu::GpuError::Unsupported(_) => {
                    Failure::input(format!("--backend gpu: {e}; use --backend cpu or auto"))
                }
                _ => Failure::runtime(format!("--backend gpu: {e}")),
            })?;
            say(format!("rendering on the GPU: {}", device.describe()));
            Ok(Some((r, device.describe())))
        }
        Backend::Auto => {
            if resume {
                say("backend auto: the CPU (--resume continues a CPU checkpoint)".into());
                return Ok(None);
            }
            // A scene the GPU cannot render goes to the CPU before any adapter is opened.
            if let Some(why) = gpu::scene_data::unsupported(renderer) {
                say(format!(
                    "backend auto: the CPU ({})",
                    gpu::GpuError::Unsupported(why)
                ));
                return Ok(None);
            }
            let device = match gpu::Gpu::new() {
                Ok(d) => d,
                Err(e) => {
                    say(format!("backend auto: the CPU ({e})"));
                    return Ok(None);
                }
            };
            if device.info.device_type == gpu::wgpu::DeviceType::Cpu {
                say(format!(
                    "backend auto: the CPU (the only adapter, {}, is a software renderer; --backend gpu uses it anyway)",
                    device.describe()
                ));
                return Ok(None);
            }
            match gpu::GpuRenderer::new(&device, renderer) {
                Ok(r) => {
                    say(format!("backend auto: the GPU, {}", device.describe()));
                    Ok(Some((r, device.describe())))
                }
                Err(e) => {
                    say(format!("backend auto: the CPU ({e})"));
                    Ok(None)
                }
            }
        }
    }
}
