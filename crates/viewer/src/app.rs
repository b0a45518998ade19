//! The window: picture, side panel, status bar, shortcuts, dialogs.
//!
//! State: `scene` is the last valid scene (what the picture shows and what "Save scene"
//! writes); `edit` is what the panel shows. Every edit is validated; a valid one becomes
//! `scene` and is sent to the frame source, an invalid one leaves the picture as it was,
//! shows the validation message (naming the key) in the status bar and says on the
//! picture that it shows the last valid scene.
//!
//! Layout: one line of menus and buttons at the top (what does not fit is cut off, the
//! status text last, so it never wraps onto a second line), the resizable side panel
//! (its default width follows the window), and a status bar of two fixed lines at the
//! bottom — messages, saving progress, the validation message; the renderer's notes
//! and hints. Nothing appears or disappears above the panel or the picture, so the
//! layout never moves while one types.

use crate::backend::{DisplayFrame, FrameRequest, FrameSource, Progress, Stage};
use crate::panel::{scene_panel, PanelResponse};
use crate::{load_scene_source, save_scene};
use egui::{Color32, Key, Label, Pos2, Rect, RichText, Sense, TextureHandle, TextureOptions, Vec2};
use scene::{CameraSection, DiskSection, Scene, SpacetimeSection};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Degrees of orbit per point of mouse drag.
const DEGREES_PER_POINT: f64 = 0.3;
/// Points a drag moves before it is decided whether it turns the azimuth, the
/// inclination or both.
const DRAG_DECIDE_POINTS: f32 = 6.0;
/// Seconds without input after which an interactive preview is refined.
const SETTLE_SECONDS: f64 = 0.2;
/// Height of the status bar (two lines of text).
const STATUS_HEIGHT: f32 = 44.0;
const ERROR_RED: Color32 = Color32::from_rgb(255, 110, 90);
const NOTE_YELLOW: Color32 = Color32::from_rgb(235, 200, 110);
const OK_GREEN: Color32 = Color32::from_rgb(140, 220, 140);

/// What a drag of the picture moves. A drag that starts (nearly) horizontal keeps the
/// inclination: an azimuth change is a re-shade of the ray cache (`render::reshade`),
/// while an inclination change re-traces every ray, so a hand's small vertical wobble
/// must not turn a cheap drag into an expensive one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DragAxes {
    /// Not yet decided: the motion so far (applied once decided).
    Undecided(Vec2),
    Azimuth,
    Inclination,
    Both,
}

impl DragAxes {
    /// Takes a drag's motion `d`: the part that moves the camera (none while undecided).
    pub fn take(&mut self, d: Vec2) -> Vec2 {
        match *self {
            DragAxes::Undecided(sum) => {
                let sum = sum + d;
                if sum.length() < DRAG_DECIDE_POINTS {
                    *self = DragAxes::Undecided(sum);
                    return Vec2::ZERO;
                }
                *self = if sum.x.abs() >= 3.0 * sum.y.abs() {
                    DragAxes::Azimuth
                } else if sum.y.abs() >= 3.0 * sum.x.abs() {
                    DragAxes::Inclination
                } else {
                    DragAxes::Both
                };
                self.take(sum)
            }
            DragAxes::Azimuth => Vec2::new(d.x, 0.0),
            DragAxes::Inclination => Vec2::new(0.0, d.y),
            DragAxes::Both => d,
        }
    }
}

/// The picture on screen and how it was made.
#[derive(Clone, Debug)]
pub struct Shown {
    pub width: usize,
    pub height: usize,
    pub stage: Stage,
    pub spp: u32,
    pub seconds: f64,
    pub generation: u64,
}

/// Frames per second of pictures arriving, over the last two seconds.
#[derive(Default)]
struct FpsMeter {
    arrivals: VecDeque<Instant>,
}

impl FpsMeter {
    fn tick(&mut self, now: Instant) {
        self.arrivals.push_back(now);
        self.trim(now);
    }
    fn trim(&mut self, now: Instant) {
        while self
            .arrivals
            .front()
            .is_some_and(|t| now.duration_since(*t) > Duration::from_secs(2))
        {
            self.arrivals.pop_front();
        }
    }
    fn fps(&mut self, now: Instant) -> Option<f64> {
        self.trim(now);
        let (first, last) = (self.arrivals.front()?, self.arrivals.back()?);
        let span = last.duration_since(*first).as_secs_f64();
        (self.arrivals.len() >= 3 && span > 0.0).then(|| (self.arrivals.len() - 1) as f64 / span)
    }
}

/// The dialogs (plain path fields: no system file chooser is needed, so the window
/// works the same on any desktop and under Xvfb).
#[derive(Clone, Debug, PartialEq)]
pub enum Dialog {
    SaveImage {
        path: String,
        width: u32,
        height: u32,
        spp: u32,
    },
    SaveScene {
        path: String,
    },
    OpenScene {
        path: String,
    },
}

/// A full-quality render to a file, running on its own thread.
struct SaveJob {
    path: PathBuf,
    rows_done: Arc<AtomicUsize>,
    rows_total: usize,
    cancel: Arc<AtomicBool>,
    result: Arc<Mutex<Option<Result<String, String>>>>,
    started: Instant,
}

/// The viewer's state.
pub struct ViewerApp {
    /// The last valid scene: what is rendered and saved.
    pub scene: Scene,
    /// What the panel shows (may be invalid).
    pub edit: Scene,
    /// The validation message of `edit`, if it is invalid.
    pub error: Option<String>,
    /// Where the scene came from ("preset interstellar", a path).
    pub origin: String,
    /// Frame requests sent to the source so far.
    pub requests: u64,
    /// The picture size follows the window (image.width/height = the picture area).
    pub fit_to_window: bool,
    pub playing: bool,
    /// Animation speed in M of coordinate time per second.
    pub speed: f64,
    pub help: bool,
    pub dialog: Option<Dialog>,
    /// The last message of a save or open, or a refused typed value, and whether it is
    /// an error (shown in the status bar).
    pub message: Option<(String, bool)>,
    /// Why the open dialog could not do what was asked (shown in the dialog).
    pub dialog_error: Option<String>,
    pub shown: Option<Shown>,
    /// The renderer's notes on the picture shown (`Emitters::notes`).
    pub notes: Vec<String>,
    /// Hints about the current scene ([`crate::hints`]).
    pub hints: Vec<String>,
    /// Still pictures get the final supersampled pass (View menu).
    pub final_pass: bool,
    source: Box<dyn FrameSource>,
    source_name: String,
    home_camera: CameraSection,
    texture: Option<TextureHandle>,
    fps: FpsMeter,
    save: Option<SaveJob>,
    /// An interactive (preview-only) request is waiting to be refined.
    refine_pending: bool,
    last_input: Instant,
    last_tick: Option<Instant>,
    /// `--set` assignments applied once the first picture is on screen (testing hook,
    /// see [`crate::TEST_SET_ENV`]), and whether frames are logged to stderr.
    deferred_sets: Vec<String>,
    log_frames: bool,
    /// `message` came from the panel (a refused value): a valid edit clears it.
    panel_message: bool,
    /// The sections the hints were computed for.
    hints_for: Option<(SpacetimeSection, DiskSection)>,
    /// The Presets menu was open last frame (a new opening starts at the top).
    presets_open: bool,
    /// What the drag in progress moves.
    drag: DragAxes,
}

impl ViewerApp {
    pub fn new(scene: Scene, origin: String, source: Box<dyn FrameSource>) -> Self {
        let source_name = source.name();
        let mut app = ViewerApp {
            edit: scene.clone(),
            home_camera: scene.camera.clone(),
            scene,
            error: None,
            origin,
            requests: 0,
            fit_to_window: true,
            playing: false,
            speed: 20.0,
            help: false,
            dialog: None,
            message: None,
            dialog_error: None,
            shown: None,
            notes: Vec::new(),
            hints: Vec::new(),
            final_pass: true,
            source,
            source_name,
            texture: None,
            fps: FpsMeter::default(),
            save: None,
            refine_pending: false,
            last_input: Instant::now(),
            last_tick: None,
            deferred_sets: Vec::new(),
            log_frames: false,
            panel_message: false,
            hints_for: None,
            presets_open: false,
            drag: DragAxes::Undecided(Vec2::ZERO),
        };
        app.request(false);
        app
    }

    /// Applies `assignments` (KEY=VALUE, as `--set`) after the first picture, logging
    /// every picture to stderr (used by the end-to-end test).
    pub fn with_deferred_sets(mut self, assignments: Vec<String>, log_frames: bool) -> Self {
        self.deferred_sets = assignments;
        self.log_frames = log_frames;
        self
    }

    fn request(&mut self, interacting: bool) {
        self.update_hints();
        let generation = self.source.request(FrameRequest {
            scene: self.scene.clone(),
            interacting,
        });
        self.requests += 1;
        self.refine_pending = interacting;
        if self.log_frames {
            eprintln!(
                "viewer: request {generation} ({})",
                if interacting { "interactive" } else { "refine" }
            );
        }
    }

    /// The hints of the scene, recomputed when its spacetime or disk changed.
    fn update_hints(&mut self) {
        let key = (self.scene.spacetime.clone(), self.scene.disk.clone());
        if self.hints_for.as_ref() != Some(&key) {
            self.hints = crate::hints::scene_hints(&self.scene);
            self.hints_for = Some(key);
        }
    }

    /// Turns the final supersampled pass of still pictures on or off (View menu).
    pub fn set_final_pass(&mut self, on: bool) {
        self.final_pass = on;
        self.source.set_final_pass(on);
        self.request(false);
    }

    /// Validates `edit`; a valid scene that differs from the current one is rendered.
    pub fn apply_edit(&mut self, interacting: bool) {
        match self.edit.validate() {
            Ok(()) => {
                self.error = None;
                if self.panel_message {
                    self.message = None;
                    self.panel_message = false;
                }
                if self.edit != self.scene {
                    self.scene = self.edit.clone();
                    self.request(interacting);
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
        if interacting {
            self.last_input = Instant::now();
        }
    }

    /// Replaces the whole scene (Open scene, presets).
    pub fn set_scene(&mut self, scene: Scene, origin: String) {
        let (w, h) = (self.scene.image.width, self.scene.image.height);
        self.edit = scene;
        if self.fit_to_window {
            self.edit.image.width = w;
            self.edit.image.height = h;
        }
        self.home_camera = self.edit.camera.clone();
        self.origin = origin;
        self.apply_edit(false);
    }

    /// Applies one `KEY=VALUE` assignment to the edited scene, as `--set` does.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), String> {
        let mut table =
            scene::parse_table(&self.edit.to_toml(), "viewer").map_err(|e| e.to_string())?;
        scene::apply_override(&mut table, assignment).map_err(|e| e.to_string())?;
        let scene = Scene::from_table(table).map_err(|e| e.to_string())?;
        self.edit = scene;
        self.apply_edit(false);
        Ok(())
    }

    pub fn reset_view(&mut self) {
        self.edit.camera = self.home_camera.clone();
        self.apply_edit(false);
    }

    pub fn open_save_image(&mut self) {
        self.dialog_error = None;
        let ext = if self.origin.ends_with(".toml") {
            std::path::Path::new(&self.origin)
                .with_extension("png")
                .display()
                .to_string()
        } else {
            "gargantua.png".into()
        };
        self.dialog = Some(Dialog::SaveImage {
            path: ext,
            width: self.scene.image.width,
            height: self.scene.image.height,
            spp: self.scene.image.spp.max(4),
        });
    }

    fn take_frames(&mut self, ctx: &egui::Context) {
        if let Some(frame) = self.source.take_frame() {
            self.show_frame(ctx, frame);
        }
    }

    fn show_frame(&mut self, ctx: &egui::Context, frame: DisplayFrame) {
        let image = egui::ColorImage::from_rgb([frame.width, frame.height], &frame.rgb8);
        match &mut self.texture {
            Some(t) => t.set(image, TextureOptions::LINEAR),
            None => self.texture = Some(ctx.load_texture("picture", image, TextureOptions::LINEAR)),
        }
        self.fps.tick(Instant::now());
        if self.log_frames {
            eprintln!(
                "viewer: frame {} {}x{} {} spp {} in {:.3} s",
                frame.generation,
                frame.width,
                frame.height,
                frame.stage.name(),
                frame.spp,
                frame.seconds
            );
        }
        self.shown = Some(Shown {
            width: frame.width,
            height: frame.height,
            stage: frame.stage,
            spp: frame.spp,
            seconds: frame.seconds,
            generation: frame.generation,
        });
        self.notes = frame.notes;
        if !self.deferred_sets.is_empty() {
            for a in std::mem::take(&mut self.deferred_sets) {
                match self.apply_assignment(&a) {
                    Ok(()) => eprintln!("viewer: applied --set {a}"),
                    Err(e) => eprintln!("viewer: cannot apply --set {a}: {e}"),
                }
            }
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, r, s, h, esc) = ctx.input(|i| {
            (
                i.key_pressed(Key::Space),
                i.key_pressed(Key::R),
                i.key_pressed(Key::S),
                i.key_pressed(Key::H) || i.key_pressed(Key::F1),
                i.key_pressed(Key::Escape),
            )
        });
        if space {
            self.toggle_play();
        }
        if r {
            self.reset_view();
        }
        if s {
            self.open_save_image();
        }
        if h {
            self.help = !self.help;
        }
        if esc {
            self.help = false;
            self.dialog = None;
        }
    }

    pub fn toggle_play(&mut self) {
        self.playing = !self.playing;
        self.last_tick = None;
        if !self.playing {
            // Refine the paused frame.
            self.refine_pending = true;
            self.last_input = Instant::now() - Duration::from_secs(1);
        }
    }

    fn animate(&mut self, ctx: &egui::Context) {
        if !self.playing {
            return;
        }
        let now = Instant::now();
        if let Some(last) = self.last_tick {
            let dt = now.duration_since(last).as_secs_f64().min(0.25);
            self.edit.time.t += self.speed * dt;
            self.apply_edit(true);
        }
        self.last_tick = Some(now);
        // The next step of the animation is asked for when the source delivers a
        // picture (its callback repaints the window), not on a timer: painting as fast
        // as possible would take the CPU from the renderer (with software OpenGL every
        // paint of the window costs CPU time). The timer only keeps a stalled source
        // from stopping the clock.
        ctx.request_repaint_after(Duration::from_millis(250));
    }

    /// Once input has stopped, the preview is refined to the full picture.
    fn settle(&mut self, ctx: &egui::Context, pointer_down: bool) {
        if !self.refine_pending || self.playing || self.error.is_some() {
            return;
        }
        let quiet = self.last_input.elapsed().as_secs_f64();
        if !pointer_down && quiet >= SETTLE_SECONDS {
            self.request(false);
        } else {
            ctx.request_repaint_after(Duration::from_secs_f64(SETTLE_SECONDS));
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        // One line: what does not fit is cut off (the status text truncates first)
        // rather than wrapped onto a second line.
        ui.horizontal(|ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open scene…").clicked() {
                    self.dialog = Some(Dialog::OpenScene {
                        path: String::new(),
                    });
                    self.dialog_error = None;
                    ui.close();
                }
                if ui.button("Save scene…").clicked() {
                    self.dialog = Some(Dialog::SaveScene {
                        path: "scene.toml".into(),
                    });
                    self.dialog_error = None;
                    ui.close();
                }
                if ui.button("Save image…  (S)").clicked() {
                    self.open_save_image();
                    ui.close();
                }
            });
            ui.menu_button("View", |ui| {
                if ui
                    .checkbox(&mut self.fit_to_window, "fit the picture to the window")
                    .on_hover_text(
                        "the picture size (image.width × image.height) follows the window",
                    )
                    .changed()
                {
                    self.apply_edit(false);
                }
                let mut final_pass = self.final_pass;
                let spp = if self.scene.image.spp > 1 {
                    self.scene.image.spp
                } else {
                    crate::backend::PreviewSettings::default().refine_spp
                };
                if ui
                    .checkbox(
                        &mut final_pass,
                        format!("final supersampled pass ({spp} spp, CPU)"),
                    )
                    .on_hover_text(
                        "once nothing moves, the CPU back end refines the full-size picture \
                         with this many samples per pixel (slow on few cores); Save image \
                         always uses its own spp",
                    )
                    .changed()
                {
                    self.set_final_pass(final_pass);
                }
            });
            let presets = ui.menu_button("Presets", |ui| {
                // A new opening starts at the top, so a click lands where the list shows.
                let mut area = egui::ScrollArea::vertical().max_height(480.0);
                if !self.presets_open {
                    area = area.vertical_scroll_offset(0.0);
                }
                self.presets_open = true;
                area.show(ui, |ui| {
                    for (name, text) in scene::presets::PRESETS {
                        let r = ui
                            .button(*name)
                            .on_hover_text(scene::presets::description(text));
                        if r.clicked() {
                            match load_scene_source(name) {
                                Ok((s, origin)) => self.set_scene(s, origin),
                                Err(e) => self.message = Some((e, true)),
                            }
                            ui.close();
                        }
                    }
                });
            });
            if presets.inner.is_none() {
                self.presets_open = false;
            }
            let play = if self.playing { "pause" } else { "play" };
            if ui.button(play).on_hover_text("space").clicked() {
                self.toggle_play();
            }
            ui.add(
                egui::DragValue::new(&mut self.speed)
                    .range(0.0..=1000.0)
                    .prefix("speed ")
                    .suffix(" M/s"),
            );
            if ui.button("reset view").on_hover_text("R").clicked() {
                self.reset_view();
            }
            if ui.button("help").on_hover_text("H or F1").clicked() {
                self.help = !self.help;
            }
            ui.separator();
            let now = Instant::now();
            let p: Progress = self.source.progress();
            if let Some(stage) = p.stage {
                if p.rows_total > 0 && stage >= Stage::Half {
                    let done = p.rows_done as f32 / p.rows_total as f32;
                    let left = p
                        .seconds_left(now)
                        .map_or(String::new(), |s| format!(" · {} left", format_seconds(s)));
                    ui.add(
                        egui::ProgressBar::new(done)
                            .desired_width(230.0)
                            .text(format!("{} {:.0} %{left}", stage.name(), 100.0 * done)),
                    );
                }
                ui.ctx().request_repaint_after(Duration::from_millis(200));
            }
            let fps = self
                .fps
                .fps(now)
                .map_or("–".to_string(), |f| format!("{f:.1}"));
            // The name is asked for every paint: a GPU source says when it hands a scene
            // (a custom metric) to the CPU, and why.
            self.source_name = self.source.name();
            let mut status = format!("{} · {fps} fps", self.source_name);
            if let Some(s) = &self.shown {
                status += &format!(
                    " · {} {}×{}, {} spp, {:.0} ms",
                    s.stage.name(),
                    s.width,
                    s.height,
                    s.spp,
                    s.seconds * 1e3
                );
            }
            ui.add(Label::new(status).truncate());
        });
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) -> PanelResponse {
        ui.add(Label::new(RichText::new(&self.origin).weak()).truncate());
        ui.separator();
        egui::ScrollArea::vertical()
            .show(ui, |ui| scene_panel(ui, &mut self.edit))
            .inner
    }

    /// The status bar: two lines of fixed height. First the saving progress, or the
    /// panel's validation message, or the last message; then the renderer's error or
    /// notes on the picture and the hints about the scene.
    fn status_bar(&mut self, ui: &mut egui::Ui) {
        let line = |ui: &mut egui::Ui, text: RichText| {
            ui.add(Label::new(text).truncate().selectable(false));
        };
        ui.vertical(|ui| {
            if !self.save_progress(ui) {
                match (&self.error, &self.message) {
                    (_, Some((m, false))) => line(ui, RichText::new(m).color(OK_GREEN)),
                    (_, Some((m, true))) => line(ui, RichText::new(m).color(ERROR_RED)),
                    (Some(e), None) => {
                        line(ui, RichText::new(format!("Error: {e}")).color(ERROR_RED))
                    }
                    (None, None) => line(ui, RichText::new(" ")),
                }
            }
            if let Some(e) = self.source.progress().error {
                line(ui, RichText::new(format!("Error: {e}")).color(ERROR_RED));
            } else if !self.notes.is_empty() || !self.hints.is_empty() {
                let all: Vec<&str> = self
                    .notes
                    .iter()
                    .chain(&self.hints)
                    .map(String::as_str)
                    .collect();
                line(ui, RichText::new(all.join(" · ")).color(NOTE_YELLOW));
            } else {
                line(ui, RichText::new(" "));
            }
        });
    }

    /// The progress of a save in the status bar's first line; false when none runs.
    fn save_progress(&mut self, ui: &mut egui::Ui) -> bool {
        let Some(job) = &self.save else { return false };
        let result = job.result.lock().unwrap().take();
        match result {
            Some(Ok(m)) => {
                self.message = Some((m, false));
                self.panel_message = false;
                self.save = None;
                false
            }
            Some(Err(e)) => {
                self.message = Some((e, true));
                self.panel_message = false;
                self.save = None;
                false
            }
            None => {
                let done = job.rows_done.load(Ordering::Relaxed);
                let elapsed = job.started.elapsed().as_secs_f64();
                let left = if done >= 2 {
                    let s = elapsed * (job.rows_total.saturating_sub(done)) as f64 / done as f64;
                    format!(", {} left", format_seconds(s))
                } else {
                    String::new()
                };
                ui.horizontal(|ui| {
                    if ui.button("cancel").clicked() {
                        job.cancel.store(true, Ordering::Relaxed);
                    }
                    ui.add(
                        egui::ProgressBar::new(done as f32 / job.rows_total.max(1) as f32)
                            .desired_width(ui.available_width().min(420.0))
                            .text(format!(
                                "saving {}: {done}/{} rows, {:.0} s{left}",
                                job.path.display(),
                                job.rows_total,
                                elapsed
                            )),
                    );
                });
                ui.ctx().request_repaint_after(Duration::from_millis(200));
                true
            }
        }
    }

    /// The picture: fitted to the area with the scene's aspect ratio; drag orbits the
    /// camera, the wheel changes the distance.
    fn picture(&mut self, ui: &mut egui::Ui) {
        let area = ui.available_rect_before_wrap();
        ui.painter().rect_filled(area, 0.0, Color32::BLACK);
        if self.fit_to_window {
            let ppp = ui.ctx().pixels_per_point();
            let w = ((area.width() * ppp).round() as u32).max(16);
            let h = ((area.height() * ppp).round() as u32).max(16);
            if (w, h) != (self.edit.image.width, self.edit.image.height) {
                self.edit.image.width = w;
                self.edit.image.height = h;
                self.apply_edit(ui.ctx().input(|i| i.pointer.any_down()));
            }
        }
        let aspect = self.scene.image.width as f32 / self.scene.image.height.max(1) as f32;
        let size = if area.width() / area.height().max(1.0) > aspect {
            Vec2::new(area.height() * aspect, area.height())
        } else {
            Vec2::new(area.width(), area.width() / aspect)
        };
        let rect = Rect::from_center_size(area.center(), size);
        let response = ui.allocate_rect(area, Sense::click_and_drag());
        if let Some(t) = &self.texture {
            ui.painter().image(
                t.id(),
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        if response.drag_started() {
            self.drag = DragAxes::Undecided(Vec2::ZERO);
        }
        if response.dragged() {
            let d = self.drag.take(response.drag_delta());
            if d != Vec2::ZERO {
                let c = &mut self.edit.camera;
                c.azimuth = wrap_degrees(c.azimuth - d.x as f64 * DEGREES_PER_POINT);
                if d.y != 0.0 {
                    c.inclination =
                        (c.inclination - d.y as f64 * DEGREES_PER_POINT).clamp(0.5, 179.5);
                }
                self.apply_edit(true);
            }
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y) as f64;
            if scroll != 0.0 {
                let c = &mut self.edit.camera;
                let min = self
                    .scene
                    .build_spacetime()
                    .ok()
                    .and_then(|s| s.horizons().first().copied())
                    .map_or(0.5, |r| 1.05 * r.max(0.5));
                c.distance = (c.distance * (-scroll * 0.002).exp()).clamp(min, 1e12);
                self.apply_edit(true);
            }
        }
        if let Some(e) = &self.error {
            // The panel holds a value the scene refuses: the picture is of the last valid
            // scene, and says so.
            let band = Rect::from_min_size(area.min, Vec2::new(area.width(), 24.0));
            ui.painter()
                .rect_filled(band, 0.0, Color32::from_black_alpha(200));
            ui.put(
                band.shrink2(Vec2::new(8.0, 2.0)),
                Label::new(
                    RichText::new(format!("Showing the last valid scene — the panel's {e}"))
                        .color(ERROR_RED),
                )
                .truncate()
                .selectable(false),
            );
        }
        if self.help {
            help_overlay(ui, area);
        }
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        let Some(dialog) = self.dialog.clone() else {
            // Closed (Esc, the close button, or done): its error goes with it.
            self.dialog_error = None;
            return;
        };
        let mut open = true;
        let mut next = Some(dialog.clone());
        let title = match &dialog {
            Dialog::SaveImage { .. } => "Save image",
            Dialog::SaveScene { .. } => "Save scene",
            Dialog::OpenScene { .. } => "Open scene",
        };
        egui::Window::new(title)
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                let error = self.dialog_error.clone();
                self.dialog_body(ui, &mut next);
                if let Some(e) = error.or_else(|| self.dialog_error.clone()) {
                    ui.add(Label::new(RichText::new(e).color(ERROR_RED)).wrap());
                }
            });
        // Errors are shown where the user is looking: in the dialog, under its buttons.
        self.dialog = if open { next } else { None };
        if self.dialog.is_none() {
            self.dialog_error = None;
        }
    }

    fn dialog_body(&mut self, ui: &mut egui::Ui, next: &mut Option<Dialog>) {
        match next.as_mut() {
            Some(Dialog::SaveImage {
                path,
                width,
                height,
                spp,
            }) => {
                ui.horizontal(|ui| {
                    ui.label("file (.png, .exr, or .fits for [formula])");
                    ui.text_edit_singleline(path);
                });
                ui.horizontal(|ui| {
                    ui.add(
                        egui::DragValue::new(width)
                            .range(1..=65536)
                            .suffix(" px wide"),
                    );
                    ui.add(
                        egui::DragValue::new(height)
                            .range(1..=65536)
                            .suffix(" px high"),
                    );
                    ui.add(egui::DragValue::new(spp).range(1..=4096).suffix(" spp"));
                });
                ui.label(
                    "PNG: tone-mapped 8-bit sRGB; EXR: linear RGB + bolometric, redshift, radius",
                );
                if ui.button("Save").clicked() {
                    let (p, w, h, n) = (path.clone(), *width, *height, *spp);
                    match self.start_save_image(&p, w, h, n) {
                        Ok(()) => *next = None,
                        Err(e) => self.dialog_failed(e),
                    }
                }
            }
            Some(Dialog::SaveScene { path }) => {
                ui.horizontal(|ui| {
                    ui.label("file (.toml)");
                    ui.text_edit_singleline(path);
                });
                ui.label("`gargantua render FILE` draws the same picture");
                if ui.button("Save").clicked() {
                    match save_scene(&self.scene, &self.origin, std::path::Path::new(path)) {
                        Ok(()) => {
                            self.message = Some((format!("saved scene {path}"), false));
                            self.panel_message = false;
                            *next = None;
                        }
                        Err(e) => self.dialog_failed(e),
                    }
                }
            }
            Some(Dialog::OpenScene { path }) => {
                ui.horizontal(|ui| {
                    ui.label("scene file or preset");
                    ui.text_edit_singleline(path);
                });
                if ui.button("Open").clicked() {
                    match load_scene_source(path) {
                        Ok((s, origin)) => {
                            self.set_scene(s, origin);
                            self.message = None;
                            *next = None;
                        }
                        Err(e) => self.dialog_failed(e),
                    }
                }
            }
            None => {}
        }
    }

    /// A dialog's action failed: say why in the dialog (and in the status bar).
    fn dialog_failed(&mut self, e: String) {
        self.dialog_error = Some(e.clone());
        self.message = Some((e, true));
        self.panel_message = false;
    }

    /// Starts rendering the current scene to `path` at the given size on a thread.
    pub fn start_save_image(
        &mut self,
        path: &str,
        width: u32,
        height: u32,
        spp: u32,
    ) -> Result<(), String> {
        if self.save.is_some() {
            return Err("an image is being saved already; wait or cancel it".into());
        }
        let path = PathBuf::from(path.trim());
        let format = media::output::Format::from_path(&path)?;
        if format == media::output::Format::Fits
            && !self.scene.formula.as_ref().is_some_and(|f| f.enabled)
        {
            return Err(format!(
                "cannot write {}: a FITS image holds I_ν in physical units, and this scene has no emitter in them (add [formula] with [source], e.g. the gold-1 preset)",
                path.display()
            ));
        }
        let mut scene = self.scene.clone();
        scene.image.width = width;
        scene.image.height = height;
        scene.image.spp = spp;
        scene.validate().map_err(|e| e.to_string())?;
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        if !dir.is_dir() {
            return Err(format!(
                "cannot write {}: the directory {} does not exist",
                path.display(),
                dir.display()
            ));
        }
        let job = SaveJob {
            path: path.clone(),
            rows_done: Arc::new(AtomicUsize::new(0)),
            rows_total: height as usize,
            cancel: Arc::new(AtomicBool::new(false)),
            result: Arc::new(Mutex::new(None)),
            started: Instant::now(),
        };
        let (rows, cancel, result) = (
            job.rows_done.clone(),
            job.cancel.clone(),
            job.result.clone(),
        );
        std::thread::Builder::new()
            .name("save-image".into())
            .spawn(move || {
                let r = crate::render_to_file(&scene, &path, &rows, &|| {
                    !cancel.load(Ordering::Relaxed)
                });
                *result.lock().unwrap() = Some(r);
            })
            .map_err(|e| format!("cannot start the render: {e}"))?;
        self.save = Some(job);
        Ok(())
    }

    /// Draws the whole window into `ui` (also what the tests drive).
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_frames(&ctx);
        self.shortcuts(&ctx);
        egui::Panel::top("bar").show(ui, |ui| self.top_bar(ui));
        egui::Panel::bottom("status")
            .exact_size(STATUS_HEIGHT)
            .show(ui, |ui| self.status_bar(ui));
        // The panel starts at a quarter of the window (280–520 points) and can be dragged
        // wider or narrower; its rows wrap their labels to whatever width it has.
        let width = ctx.content_rect().width();
        let panel = egui::Panel::left("parameters")
            .default_size((0.27 * width).clamp(280.0, 520.0))
            .size_range(220.0..=(0.6 * width).max(240.0))
            .resizable(true)
            .show(ui, |ui| self.side_panel(ui))
            .inner;
        if let Some(why) = panel.refused {
            self.message = Some((why, true));
            self.panel_message = true;
        }
        if panel.changed {
            self.apply_edit(panel.dragging);
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.picture(ui));
        self.dialogs(&ctx);
        self.animate(&ctx);
        let pointer_down = ctx.input(|i| i.pointer.any_down());
        self.settle(&ctx, pointer_down);
    }
}

/// "12 s", "3 min 5 s".
fn format_seconds(s: f64) -> String {
    if s < 60.0 {
        format!("{:.0} s", s.max(0.0))
    } else {
        format!("{} min {:.0} s", (s / 60.0).floor(), s % 60.0)
    }
}

fn wrap_degrees(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

fn help_overlay(ui: &mut egui::Ui, area: Rect) {
    let lines = [
        ("drag", "orbit the camera (a level drag: azimuth only)"),
        ("wheel", "camera distance"),
        ("space", "play / pause time (the disk turns)"),
        ("R", "reset the view to the scene's camera"),
        ("S", "save the image (PNG or EXR, any size)"),
        ("H, F1", "this help"),
        ("Esc", "close help and dialogs"),
    ];
    let rect = Rect::from_center_size(area.center(), Vec2::new(420.0, 210.0));
    ui.painter()
        .rect_filled(rect, 8.0, Color32::from_black_alpha(210));
    let mut y = rect.top() + 18.0;
    for (key, what) in lines {
        ui.painter().text(
            Pos2::new(rect.left() + 20.0, y),
            egui::Align2::LEFT_TOP,
            key,
            egui::FontId::proportional(16.0),
            Color32::from_rgb(255, 200, 120),
        );
        ui.painter().text(
            Pos2::new(rect.left() + 100.0, y),
            egui::Align2::LEFT_TOP,
            what,
            egui::FontId::proportional(16.0),
            Color32::WHITE,
        );
        y += 26.0;
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

#[cfg(test)]
mod drag_tests {
    use super::*;

    #[test]
    fn a_level_drag_turns_the_azimuth_only() {
        let mut d = DragAxes::Undecided(Vec2::ZERO);
        // The first points are held until the drag's direction is clear…
        assert_eq!(d.take(Vec2::new(3.0, 0.4)), Vec2::ZERO);
        // …then applied, with the vertical wobble dropped for the rest of the drag.
        assert_eq!(d.take(Vec2::new(4.0, 0.5)), Vec2::new(7.0, 0.0));
        assert_eq!(d, DragAxes::Azimuth);
        assert_eq!(d.take(Vec2::new(2.0, -1.5)), Vec2::new(2.0, 0.0));

        let mut d = DragAxes::Undecided(Vec2::ZERO);
        assert_eq!(d.take(Vec2::new(0.5, -8.0)), Vec2::new(0.0, -8.0));
        assert_eq!(d, DragAxes::Inclination);

        let mut d = DragAxes::Undecided(Vec2::ZERO);
        assert_eq!(d.take(Vec2::new(5.0, 5.0)), Vec2::new(5.0, 5.0));
        assert_eq!(d, DragAxes::Both);
    }
}
