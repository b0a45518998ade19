//! # viewer — the interactive window (`gargantua view`)
//!
//! Depends on everything that makes a picture (`scene`, `emission`, `render`, `media`
//! for saving, `gpu`) and eframe; only the command line depends on it.
//!
//! An eframe/egui window that edits the scene description and nothing else: every
//! change goes through the scene crate's validation, and the picture comes from a
//! [`backend::FrameSource`] working on its own threads, so the interface never waits
//! for a render.
//!
//! Invariants:
//! - The window shows the last *valid* scene; an invalid edit shows its validation
//!   message (naming the key) and leaves the picture alone.
//! - "Save scene" writes the resolved scene, which `gargantua render` reads back into the
//!   same scene (tested), so it renders the same picture.
//! - A new request cancels the work of the previous one (generation counter checked per
//!   row); frames of stale requests are never shown.
//!
//! Modules: [`backend`] (frame sources, the progressive CPU back end), [`gpu_source`]
//! (full-resolution frames on the GPU back end), [`panel`] (the
//! parameter panel), [`hints`] (why a scene rendered as asked may surprise), [`app`]
//! (the window: picture, shortcuts, dialogs, status bar).

pub mod app;
pub mod backend;
pub mod gpu_source;
pub mod hints;
pub mod panel;

pub use app::ViewerApp;
pub use backend::{CpuProgressive, FrameSource, PreviewSettings};
pub use gpu_source::GpuSource;

use scene::Scene;
use std::path::Path;
use std::sync::atomic::AtomicUsize;

/// Environment variable read by [`run`]: `KEY=VALUE` assignments separated by `;`,
/// applied (as `--set` would) once the first picture is on screen; the window then also
/// logs every request and picture to stderr. The end-to-end test uses it to change a
/// parameter in the running window, the way a user would with the panel.
pub const TEST_SET_ENV: &str = "GARGANTUA_VIEW_TEST_SET";

/// Options of the window beyond the scene.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// The picture size follows the window (otherwise the scene's image size is kept and
    /// the picture scaled to fit).
    pub fit_to_window: bool,
    /// Inner size of the window in points.
    pub window_size: [f32; 2],
    /// Start with the animation playing.
    pub play: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            fit_to_window: true,
            window_size: [1280.0, 760.0],
            play: false,
        }
    }
}

/// Opens the window on `scene` (from `origin`, shown in the panel) with the CPU back
/// end and returns when it is closed.
pub fn run(scene: Scene, origin: String, options: ViewOptions) -> Result<(), String> {
    run_with(scene, origin, options, |ctx| {
        Box::new(CpuProgressive::new(
            PreviewSettings::default(),
            Box::new(move || ctx.request_repaint()),
        ))
    })
}

/// Like [`run`] with another frame source (e.g. a GPU back end): `make_source` gets the
/// window's egui context, whose `request_repaint` the source calls when a frame is ready.
pub fn run_with(
    scene: Scene,
    origin: String,
    options: ViewOptions,
    make_source: impl FnOnce(egui::Context) -> Box<dyn FrameSource> + 'static,
) -> Result<(), String> {
    let deferred: Vec<String> = std::env::var(TEST_SET_ENV)
        .ok()
        .map(|v| {
            v.split(';')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        })
        .unwrap_or_default();
    let log = std::env::var_os(TEST_SET_ENV).is_some();
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(options.window_size)
            .with_title(format!("Gargantua — {origin}")),
        ..Default::default()
    };
    eframe::run_native(
        "gargantua",
        native,
        Box::new(move |cc| {
            let source = make_source(cc.egui_ctx.clone());
            let mut app = ViewerApp::new(scene, origin, source)
                .with_deferred_sets(deferred, log);
            app.fit_to_window = options.fit_to_window;
            app.playing = options.play;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| {
        format!(
            "cannot open the window: {e} (a display is needed: on a machine without one, run under `xvfb-run`)"
        )
    })
}

/// A scene file, or else a preset name: the scene and where it came from.
pub fn load_scene_source(arg: &str) -> Result<(Scene, String), String> {
    let arg = arg.trim();
    let path = Path::new(arg);
    let (text, origin) = if path.is_file() {
        // A scene file, or the scene a PNG/EXR written by Gargantua carries.
        (
            media::output::read_scene_text(path)?,
            path.display().to_string(),
        )
    } else if let Some(text) = scene::presets::find(arg) {
        (text.to_string(), format!("preset {arg}"))
    } else {
        let names: Vec<&str> = scene::presets::PRESETS.iter().map(|(n, _)| *n).collect();
        return Err(format!(
            "`{arg}` is neither a scene file nor a preset; presets: {}",
            names.join(", ")
        ));
    };
    let scene = Scene::from_toml_with_overrides(&text, &origin, &[])
        .map_err(|e| format!("error in scene {origin}: {e}"))?;
    Ok((scene, origin))
}

/// The text "Save scene" writes: a comment, then the resolved scene.
pub fn scene_file_text(scene: &Scene, origin: &str) -> String {
    format!(
        "# Saved by `gargantua view` (from {origin}); `gargantua render` this file to draw it.\n{}",
        scene.resolved().to_toml()
    )
}

/// Writes the scene as TOML (atomically: an existing file is replaced only when the new
/// one is complete).
pub fn save_scene(scene: &Scene, origin: &str, path: &Path) -> Result<(), String> {
    if path.extension().and_then(|e| e.to_str()) != Some("toml") {
        return Err(format!(
            "cannot save the scene as {}: use a .toml file name",
            path.display()
        ));
    }
    let text = scene_file_text(scene, origin);
    media::output::write_atomically(path, |tmp| {
        std::fs::write(tmp, &text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    })
}

/// Renders `scene` at full quality and writes it (PNG or EXR by extension, atomically,
/// carrying the resolved scene like `gargantua render`'s files, so the same scene gives
/// the same bytes), counting finished rows in `rows_done`; gives up without writing when
/// `keep_going` turns false. Returns a one-line summary.
pub fn render_to_file(
    scene: &Scene,
    path: &Path,
    rows_done: &AtomicUsize,
    keep_going: &(dyn Fn() -> bool + Sync),
) -> Result<String, String> {
    let start = std::time::Instant::now();
    let renderer = render::Renderer::new(scene)?;
    let frame = backend::render_cancellable(&renderer, keep_going, rows_done)
        .ok_or_else(|| format!("saving {} was cancelled; nothing written", path.display()))?;
    let (w, h, spp) = (frame.width, frame.height, frame.stats.spp);
    let meta = media::output::ImageMetadata::new(scene, "cpu");
    media::output::write_frame(frame, &scene.post, &meta, path)?;
    Ok(format!(
        "saved {} ({w} × {h}, {spp} spp) in {:.1} s",
        path.display(),
        start.elapsed().as_secs_f64()
    ))
}
