//! The window driven as a user would (egui_kittest: clicks, keys, accessibility
//! actions on the real widgets), with a frame source that records what it is asked for.

use egui::accesskit::Role;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use scene::Scene;
use std::sync::{Arc, Mutex};
use viewer::backend::{DisplayFrame, FrameRequest, FrameSource, Progress, Stage};
use viewer::ViewerApp;

/// Records requests; answers each with a small grey picture so the window has
/// something to show.
#[derive(Clone, Default)]
struct Recorder {
    requests: Arc<Mutex<Vec<FrameRequest>>>,
    pending: Arc<Mutex<Option<DisplayFrame>>>,
    /// The renderer's notes the next frames carry.
    notes: Arc<Mutex<Vec<String>>>,
}

impl FrameSource for Recorder {
    fn name(&self) -> String {
        "recorder".into()
    }
    fn request(&mut self, request: FrameRequest) -> u64 {
        let mut r = self.requests.lock().unwrap();
        r.push(request);
        let generation = r.len() as u64;
        *self.pending.lock().unwrap() = Some(DisplayFrame {
            width: 16,
            height: 9,
            rgb8: vec![40; 16 * 9 * 3],
            generation,
            stage: Stage::Full,
            spp: 1,
            seconds: 0.0,
            stats: Default::default(),
            notes: self.notes.lock().unwrap().clone(),
        });
        generation
    }
    fn take_frame(&mut self) -> Option<DisplayFrame> {
        self.pending.lock().unwrap().take()
    }
    fn progress(&self) -> Progress {
        Progress::default()
    }
}

impl Recorder {
    /// How many frames the window has asked for.
    fn count(&self) -> usize {
        self.requests.lock().unwrap().len()
    }

    /// The newest request.
    fn last(&self) -> FrameRequest {
        self.requests.lock().unwrap().last().unwrap().clone()
    }
}

fn small_scene() -> Scene {
    let (mut scene, _) = viewer::load_scene_source("interstellar").unwrap();
    scene.image.width = 64;
    scene.image.height = 36;
    scene
}

fn harness(recorder: &Recorder) -> Harness<'static, ViewerApp> {
    harness_sized(recorder, [1400.0, 3200.0])
}

/// A recorder and the window drawing from it, at the default size.
fn recorded_window() -> (Recorder, Harness<'static, ViewerApp>) {
    let recorder = Recorder::default();
    let h = harness(&recorder);
    (recorder, h)
}

fn harness_sized(recorder: &Recorder, size: [f32; 2]) -> Harness<'static, ViewerApp> {
    let mut app = ViewerApp::new(
        small_scene(),
        "preset interstellar".into(),
        Box::new(recorder.clone()),
    );
    app.fit_to_window = false;
    let mut h = Harness::builder()
        .with_size(size)
        .build_ui_state(|ui, app: &mut ViewerApp| app.show(ui), app);
    h.run_steps(3);
    h
}

/// Clicks the number field of `label` and types `text` one key at a time (a frame
/// after each), without pressing Enter.
fn type_into(h: &mut Harness<'static, ViewerApp>, label: &str, text: &str) {
    h.get_by_role_and_label(Role::SpinButton, label).click();
    h.run_steps(2);
    for c in text.chars() {
        h.event(egui::Event::Text(c.to_string()));
        h.run_steps(1);
    }
}

/// Types `text` into the number field of `label` (see `type_into`) and presses Enter.
fn type_and_enter(h: &mut Harness<'static, ViewerApp>, label: &str, text: &str) {
    type_into(h, label, text);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

/// Moves the slider of `label` to `value`.
fn slide(h: &mut Harness<'static, ViewerApp>, label: &str, value: f64) {
    h.get_by_role_and_label(Role::Slider, label)
        .set_value_accesskit(value);
    h.run_steps(3);
}

/// Opens the combo box `label` and picks `option`.
fn choose(h: &mut Harness<'static, ViewerApp>, label: &str, option: &str) {
    h.get_by_role_and_label(Role::ComboBox, label).click();
    h.run_steps(2);
    h.get_by_label(option).click();
    h.run_steps(3);
}

/// Opens `dialog` and presses its button `button`.
fn press_in_dialog(h: &mut Harness<'static, ViewerApp>, dialog: viewer::app::Dialog, button: &str) {
    h.state_mut().dialog = Some(dialog);
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, button).click();
    h.run_steps(2);
}

/// Fills the Save image dialog with `path` at 40 × 24, 1 spp, and presses Save.
fn press_save_image(h: &mut Harness<'static, ViewerApp>, path: &std::path::Path) {
    let dialog = viewer::app::Dialog::SaveImage {
        path: path.display().to_string(),
        width: 40,
        height: 24,
        spp: 1,
    };
    press_in_dialog(h, dialog, "Save");
}

#[test]
fn moving_a_slider_changes_the_scene_and_requests_a_frame() {
    let (recorder, mut h) = recorded_window();
    let before = recorder.count();
    assert_eq!(before, 1, "the window asks for its first picture at once");
    assert!(h.state().shown.is_some(), "the first picture is on screen");

    slide(&mut h, "temperature (K)", 9000.0);

    assert_eq!(h.state().edit.disk.temperature, 9000.0);
    assert_eq!(h.state().scene.disk.temperature, 9000.0);
    assert_eq!(recorder.count(), before + 1, "one new frame is requested");
    assert_eq!(recorder.last().scene.disk.temperature, 9000.0);
    assert_eq!(h.state().requests, recorder.count() as u64);
}

#[test]
fn an_invalid_value_shows_the_message_and_renders_nothing() {
    let (recorder, mut h) = recorded_window();
    // Kerr a = 0.9 has its outer horizon at r+ = 1.436 M: a camera at 1 M is inside.
    slide(&mut h, "distance (M)", 1.0);
    let error = h.state().error.clone().expect("a validation message");
    assert!(error.contains("camera.distance"), "{error}");
    assert!(error.contains("horizon"), "{error}");
    // The message is in the status bar and on the picture, which says it is stale.
    assert_eq!(
        h.query_all_by_label_contains("inside the outer horizon")
            .count(),
        2
    );
    assert!(h
        .query_by_label_contains("Showing the last valid scene")
        .is_some());
    assert_eq!(recorder.count(), 1, "no frame requested");
    assert_eq!(
        h.state().scene.camera.distance,
        70.0,
        "the shown scene is kept"
    );

    // Back to a valid value: the message goes and a frame is requested.
    slide(&mut h, "distance (M)", 40.0);
    assert!(h.state().error.is_none());
    assert_eq!(h.state().scene.camera.distance, 40.0);
    assert_eq!(recorder.count(), 2);
}

#[test]
fn switching_the_spacetime_kind_keeps_the_scene_valid() {
    let mut h = harness(&Recorder::default());
    choose(&mut h, "kind", "Kerr–Newman");
    let st = &h.state().scene.spacetime;
    assert_eq!(st.kind, scene::SpacetimeKind::KerrNewman);
    assert_eq!(st.spin, Some(0.9), "the spin carries over");
    assert_eq!(st.charge, Some(0.5), "the charge takes its default");
    assert!(h.state().error.is_none());
    // Schwarzschild has no spin: the key is dropped rather than rejected.
    choose(&mut h, "kind", "Schwarzschild");
    let st = &h.state().scene.spacetime;
    assert_eq!(st.kind, scene::SpacetimeKind::Schwarzschild);
    assert_eq!((st.spin, st.charge), (None, None));
    assert!(h.state().error.is_none());
}

/// The thin disk refuses the volume disk's own keys: switching to it puts them back at
/// their defaults (and hides their sliders), switching back restores the preset's.
#[test]
fn switching_the_disk_model_keeps_the_scene_valid_and_loses_nothing() {
    let mut h = harness(&Recorder::default());
    let volume = h.state().scene.disk.clone();
    assert!(
        !volume.volume_only_changes().is_empty(),
        "interstellar's gas has its own keys"
    );
    choose(&mut h, "model", "thin (opaque plane)");
    let d = &h.state().scene.disk;
    assert_eq!(d.model, scene::DiskModel::Thin);
    assert!(
        d.volume_only_changes().is_empty(),
        "{:?}",
        d.volume_only_changes()
    );
    assert_eq!((d.outer, d.temperature), (volume.outer, volume.temperature));
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert!(
        h.query_by_label("thickness H/r").is_none(),
        "a slider the thin disk refuses"
    );
    choose(&mut h, "model", "volume (emitting gas)");
    assert_eq!(h.state().scene.disk, volume);
    assert!(h.state().error.is_none());
}

/// Only `kind = "image"` reads a sky file: away from it the path is kept aside, and
/// comes back with the kind.
#[test]
fn switching_the_sky_away_from_an_image_keeps_the_scene_valid() {
    let mut h = harness(&Recorder::default());
    let file = std::env::temp_dir().join("gargantua-panel-sky.png");
    image::RgbImage::new(8, 4).save(&file).unwrap();
    let path = file.to_string_lossy().into_owned();
    {
        let sky = &mut h.state_mut().edit.sky.home;
        sky.kind = scene::SkyKind::Image;
        sky.image = Some(path.clone());
    }
    h.run_steps(3);
    h.get_by_label("Sky").click();
    h.run_steps(3);
    choose(&mut h, "sky kind", "black");
    assert_eq!(h.state().scene.sky.home.image, None);
    assert!(h.state().scene.validate().is_ok());
    choose(&mut h, "sky kind", "image (equirectangular)");
    assert_eq!(h.state().scene.sky.home.image, Some(path));
}

#[test]
fn dragging_the_picture_orbits_then_refines() {
    let (recorder, mut h) = recorded_window();
    let (az, inc) = (
        h.state().scene.camera.azimuth,
        h.state().scene.camera.inclination,
    );
    // The picture is right of the 330-point panel.
    let start = egui::pos2(900.0, 1600.0);
    h.drag_at(start);
    h.run_steps(1);
    for i in 1..=5 {
        h.hover_at(start + egui::vec2(10.0 * i as f32, -4.0 * i as f32));
        h.run_steps(1);
    }
    let last = recorder.last();
    assert!(last.interacting, "frames while dragging are previews");
    assert!((last.scene.camera.azimuth - (az - 50.0 * 0.3)).abs() < 1e-6);
    assert!((last.scene.camera.inclination - (inc + 20.0 * 0.3)).abs() < 1e-6);
    h.drop_at(start + egui::vec2(50.0, -20.0));
    h.run_steps(1);
    std::thread::sleep(std::time::Duration::from_millis(300));
    h.run_steps(2);
    assert!(!recorder.last().interacting, "refined once still");

    // R puts the camera back.
    h.key_press(egui::Key::R);
    h.run_steps(2);
    assert_eq!(h.state().scene.camera.azimuth, az);
    assert_eq!(h.state().scene.camera.inclination, inc);
}

#[test]
fn keyboard_shortcuts() {
    let (recorder, mut h) = recorded_window();
    h.key_press(egui::Key::H);
    h.run_steps(1);
    assert!(h.state().help);
    h.key_press(egui::Key::F1);
    h.run_steps(1);
    assert!(!h.state().help);
    h.key_press(egui::Key::S);
    h.run_steps(1);
    assert!(matches!(
        h.state().dialog,
        Some(viewer::app::Dialog::SaveImage { .. })
    ));
    h.key_press(egui::Key::Escape);
    h.run_steps(1);
    assert!(h.state().dialog.is_none());

    // Space plays: time advances and frames are requested as previews.
    let t0 = h.state().scene.time.t;
    h.key_press(egui::Key::Space);
    for _ in 0..5 {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(h.state().playing);
    assert!(h.state().scene.time.t > t0, "time runs while playing");
    assert!(recorder.last().interacting);
    h.key_press(egui::Key::Space);
    h.run_steps(2);
    assert!(!h.state().playing);
    assert!(!recorder.last().interacting, "the paused frame is refined");
}

#[test]
fn save_scene_dialog_writes_a_file_that_reads_back_as_the_same_scene() {
    let mut h = harness(&Recorder::default());
    h.get_by_role_and_label(Role::Slider, "spin a (M; |a| > M naked)")
        .set_value_accesskit(0.5);
    slide(&mut h, "exposure (stops)", -4.25);
    let dir = std::env::temp_dir().join(format!("viewer-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("saved.toml");
    let save = viewer::app::Dialog::SaveScene {
        path: path.display().to_string(),
    };
    press_in_dialog(&mut h, save, "Save");
    assert!(h.state().dialog.is_none(), "{:?}", h.state().message);

    let text = std::fs::read_to_string(&path).unwrap();
    let back = Scene::from_toml_with_overrides(&text, "saved", &[]).unwrap();
    let shown = h.state().scene.clone();
    assert_eq!(back, shown.resolved());
    assert_eq!(back.spacetime.spin, Some(0.5));
    assert_eq!(back.post.exposure, -4.25);
    // The same scene renders the same pixels.
    let a = render::Renderer::new(&shown).unwrap().render(&|_| {});
    let b = render::Renderer::new(&back).unwrap().render(&|_| {});
    assert_eq!(a.rgb, b.rgb);

    // Open scene reads it back into the window.
    let open = viewer::app::Dialog::OpenScene {
        path: path.display().to_string(),
    };
    press_in_dialog(&mut h, open, "Open");
    assert_eq!(h.state().scene, back);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_preset_round_trips_through_save_scene() {
    for (name, _) in scene::presets::PRESETS {
        let (scene, origin) = viewer::load_scene_source(name).unwrap();
        let text = viewer::scene_file_text(&scene, &origin);
        let back = Scene::from_toml_with_overrides(&text, name, &[]).unwrap();
        assert_eq!(back, scene.resolved(), "{name}");
        assert_eq!(back.resolved(), back, "{name}: resolving is idempotent");
    }
}

#[test]
fn save_image_dialog_renders_the_file_with_progress() {
    let mut h = harness(&Recorder::default());
    let dir = std::env::temp_dir().join(format!("viewer-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shot.png");
    h.key_press(egui::Key::S);
    h.run_steps(1);
    press_save_image(&mut h, &path);
    assert!(h.state().dialog.is_none(), "{:?}", h.state().message);
    let start = std::time::Instant::now();
    while h.state().message.is_none() && start.elapsed().as_secs() < 60 {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (message, is_error) = h.state().message.clone().expect("a message");
    assert!(!is_error, "{message}");
    assert!(message.contains("40 × 24"), "{message}");
    let png = image::open(&path).unwrap();
    assert_eq!((png.width(), png.height()), (40, 24));

    // A bad file name is refused with a message, and nothing starts.
    press_save_image(&mut h, &dir.join("shot.jpg"));
    let (message, is_error) = h.state().message.clone().unwrap();
    assert!(
        is_error && message.contains(".png, .exr or .fits"),
        "{message}"
    );
    assert!(
        h.state().dialog.is_some(),
        "the dialog stays open to fix the name"
    );
    // FITS holds I_ν in physical units: refused at once for a scene without them.
    press_save_image(&mut h, &dir.join("shot.fits"));
    let (message, is_error) = h.state().message.clone().unwrap();
    assert!(
        is_error && message.contains("FITS image holds I_ν"),
        "{message}"
    );
    assert!(!dir.join("shot.fits").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_typed_value_is_applied_on_enter_with_one_frame_request() {
    let (recorder, mut h) = recorded_window();
    assert_eq!(recorder.count(), 1);
    let before = h.state().scene.disk.temperature;
    assert_eq!(before, 13500.0);
    // Key by key: nothing is applied, nothing rendered, no message while typing.
    type_into(&mut h, "temperature (K)", "3000");
    assert_eq!(h.state().edit.disk.temperature, before);
    assert_eq!(h.state().scene.disk.temperature, before);
    assert!(h.state().error.is_none() && h.state().message.is_none());
    assert_eq!(recorder.count(), 1, "no frame while typing");
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(h.state().edit.disk.temperature, 3000.0);
    assert_eq!(h.state().scene.disk.temperature, 3000.0);
    assert_eq!(recorder.count(), 2, "exactly one frame request");
    assert_eq!(recorder.last().scene.disk.temperature, 3000.0);
    assert!(h.state().error.is_none());

    // Leaving the field (a click elsewhere) applies a value too.
    type_into(&mut h, "field of view (° vertical)", "14");
    assert_eq!(recorder.count(), 2);
    h.get_by_role_and_label(Role::SpinButton, "temperature (K)")
        .click();
    h.run_steps(3);
    assert_eq!(h.state().scene.camera.fov, 14.0);
    assert_eq!(recorder.count(), 3);
}

#[test]
fn an_invalid_typed_value_marks_the_picture_as_the_last_valid_scene() {
    let (recorder, mut h) = recorded_window();
    let fov = h.state().scene.camera.fov;
    type_and_enter(&mut h, "field of view (° vertical)", "500");
    assert_eq!(
        h.state().edit.camera.fov,
        500.0,
        "the panel shows what was typed"
    );
    assert_eq!(
        h.state().scene.camera.fov,
        fov,
        "the picture keeps the valid scene"
    );
    let error = h.state().error.clone().expect("a validation message");
    assert!(error.contains("camera.fov"), "{error}");
    assert_eq!(recorder.count(), 1, "nothing rendered");
    let banner = h.get_by_label_contains("Showing the last valid scene");
    assert!(banner.value().unwrap().contains("camera.fov"));
    // The banner lies on the picture, right of the panel.
    assert!(banner.rect().left() > 250.0, "{:?}", banner.rect());

    // A valid value: the banner goes, one frame is asked for.
    type_and_enter(&mut h, "field of view (° vertical)", "14");
    assert!(h.state().error.is_none());
    assert_eq!(h.state().scene.camera.fov, 14.0);
    assert!(h
        .query_by_label_contains("Showing the last valid scene")
        .is_none());
    assert_eq!(recorder.count(), 2);
}

#[test]
fn text_that_is_not_a_number_is_refused_with_the_reason() {
    let (recorder, mut h) = recorded_window();
    type_and_enter(&mut h, "temperature (K)", "abc");
    let (message, is_error) = h.state().message.clone().expect("a message");
    assert!(is_error);
    assert!(
        message.contains("temperature (K)") && message.contains("“abc” is not a number"),
        "{message}"
    );
    assert!(message.contains("it stays 13500"), "{message}");
    assert_eq!(h.state().scene.disk.temperature, 13500.0);
    assert_eq!(recorder.count(), 1);
    // The field shows the value again, and the message is in the status bar.
    assert_eq!(
        h.get_by_role_and_label(Role::SpinButton, "temperature (K)")
            .value()
            .as_deref(),
        Some("13500")
    );
    assert!(h.query_by_label_contains("“abc” is not a number").is_some());
    // A valid value afterwards clears it.
    type_and_enter(&mut h, "temperature (K)", "9000");
    assert!(h.state().message.is_none());
    assert_eq!(h.state().scene.disk.temperature, 9000.0);
}

#[test]
fn messages_never_move_the_layout() {
    let recorder = Recorder::default();
    let mut h = harness_sized(&recorder, [1400.0, 800.0]);
    let rect = |h: &Harness<'static, ViewerApp>, label: &str| {
        h.get_by_role_and_label(Role::SpinButton, label).rect()
    };
    let before = rect(&h, "distance (M)");
    // An error, a refused value, a note: all in the status bar or on the picture.
    slide(&mut h, "distance (M)", 1.0);
    assert!(h.state().error.is_some());
    assert_eq!(rect(&h, "distance (M)"), before);
    type_and_enter(&mut h, "field of view (° vertical)", "abc");
    assert!(h.state().message.is_some());
    assert_eq!(rect(&h, "distance (M)"), before);
    *recorder.notes.lock().unwrap() = vec!["a note from the renderer".into()];
    slide(&mut h, "distance (M)", 40.0);
    assert!(h
        .query_by_label_contains("a note from the renderer")
        .is_some());
    assert_eq!(rect(&h, "distance (M)"), before);
    // The status bar is at the bottom of the window, below the panel.
    let note = h.get_by_label_contains("a note from the renderer").rect();
    assert!(note.top() > 740.0, "{note:?}");
}

#[test]
fn the_renderers_notes_and_the_scenes_hints_are_in_the_status_bar() {
    let recorder = Recorder::default();
    *recorder.notes.lock().unwrap() =
        vec!["disk.inner = \"isco\": this spacetime has no innermost stable circular orbit".into()];
    let mut h = harness(&recorder);
    slide(&mut h, "exposure (stops)", -4.0);
    assert!(h
        .query_by_label_contains("no innermost stable circular orbit")
        .is_some());
    // Spin 1.3 (typed: the slider stops at 1) with the Novikov–Thorne profile: the faint
    // disk is explained.
    *recorder.notes.lock().unwrap() = Vec::new();
    type_into(&mut h, "spin a (M; |a| > M naked)", "1.3");
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    choose(&mut h, "temperature profile", "Novikov–Thorne");
    assert_eq!(h.state().scene.spacetime.spin, Some(1.3));
    let hint = h.get_by_label_contains("no horizon").value().unwrap();
    assert!(hint.contains("Novikov–Thorne temperature peaks"), "{hint}");
}

#[test]
fn sliders_fit_their_keys() {
    let h = harness(&Recorder::default());
    let range = |label: &str| {
        let n = h
            .get_by_role_and_label(Role::Slider, label)
            .accesskit_node();
        (
            n.min_numeric_value().unwrap(),
            n.max_numeric_value().unwrap(),
            n.numeric_value_step(),
        )
    };
    // Spin: 0 to M in steps of 0.001 (30 points of a 150-point rail are 0.2 M, not 1).
    assert_eq!(range("spin a (M; |a| > M naked)"), (0.0, 1.0, Some(0.001)));
    assert_eq!(
        range("inclination (° from spin axis)"),
        (0.0, 180.0, Some(0.1))
    );
    // Keys that span decades have logarithmic rails and no fixed step.
    let (lo, hi, step) = range("temperature (K)");
    assert_eq!((lo, hi, step), (1000.0, 1e5, None));
    let rail = h
        .get_by_role_and_label(Role::Slider, "spin a (M; |a| > M naked)")
        .rect();
    assert!(rail.width() > 100.0, "spin rail {rail:?}");
}

#[test]
fn the_window_fits_900_by_560() {
    let recorder = Recorder::default();
    let h = harness_sized(&recorder, [900.0, 560.0]);
    // One line of menus and status at the top: the panel starts right below it.
    let file = h.get_by_role_and_label(Role::Button, "File").rect();
    let help = h.get_by_role_and_label(Role::Button, "help").rect();
    assert!((file.top() - help.top()).abs() < 1.0, "{file:?} {help:?}");
    let kind = h.get_by_role_and_label(Role::ComboBox, "kind").rect();
    assert!(kind.top() < file.bottom() + 70.0, "bar wrapped: {kind:?}");
    // The panel: 280 points at this size (a quarter of the window, at least 280), its
    // labels above slider and field, everything inside it, none clipped; the rails
    // long (0.006 M of spin a point).
    for label in [
        "inclination (° from spin axis)",
        "spin a (M; |a| > M naked)",
        "field of view (° vertical)",
    ] {
        let r = h.get_by_role_and_label(Role::Label, label).rect();
        assert!(r.right() <= 282.0, "{label}: {r:?}");
        let field = h.get_by_role_and_label(Role::SpinButton, label).rect();
        assert!(
            field.right() <= 282.0 && field.top() >= r.bottom() - 1.0,
            "{label}: {field:?} {r:?}"
        );
        let rail = h.get_by_role_and_label(Role::Slider, label).rect();
        assert!(rail.width() > 150.0, "{label}: {rail:?}");
    }
    // Wider windows get a wider panel, with slider, field and label on one line.
    let wide = harness_sized(&recorder, [1800.0, 900.0]);
    let label = "inclination (° from spin axis)";
    let r = wide.get_by_role_and_label(Role::Label, label).rect();
    assert!(
        r.right() > 400.0 && r.right() <= 0.27 * 1800.0 + 2.0,
        "{r:?}"
    );
    let field = wide.get_by_role_and_label(Role::SpinButton, label).rect();
    assert!(field.right() <= r.left() + 1.0, "{field:?} {r:?}");
}

#[test]
fn a_wormhole_has_no_spin_axis_and_no_mass_unit() {
    let mut h = harness(&Recorder::default());
    choose(&mut h, "kind", "Ellis wormhole");
    assert_eq!(
        h.state().scene.spacetime.kind,
        scene::SpacetimeKind::EllisWormhole
    );
    assert!(h
        .query_by_role_and_label(Role::Slider, "inclination (° from z axis)")
        .is_some());
    assert!(h
        .query_by_role_and_label(Role::Slider, "distance (length unit)")
        .is_some());
    assert!(h.query_by_label_contains("spin axis").is_none());
    assert!(h.query_by_label_contains("(M)").is_none());
}

#[test]
fn the_presets_menu_opens_at_the_top() {
    let mut h = harness(&Recorder::default());
    let first = scene::presets::PRESETS[0].0;
    h.get_by_role_and_label(Role::Button, "Presets").click();
    h.run_steps(2);
    let top = h.get_by_role_and_label(Role::Button, first).rect();
    let last = scene::presets::PRESETS.last().unwrap().0;
    h.get_by_role_and_label(Role::Button, last).scroll_to_me();
    h.run_steps(3);
    let scrolled = h.get_by_role_and_label(Role::Button, first).rect();
    assert!(scrolled.top() < top.top() - 50.0, "{top:?} {scrolled:?}");
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    h.get_by_role_and_label(Role::Button, "Presets").click();
    h.run_steps(3);
    let again = h.get_by_role_and_label(Role::Button, first).rect();
    assert_eq!(again.top(), top.top());
}

#[test]
fn a_save_error_is_shown_in_the_dialog() {
    let mut h = harness(&Recorder::default());
    let save = viewer::app::Dialog::SaveScene {
        path: "/no/such/dir/scene.png".into(),
    };
    press_in_dialog(&mut h, save, "Save");
    let error = h
        .state()
        .dialog_error
        .clone()
        .expect("an error in the dialog");
    assert!(error.contains(".toml"), "{error}");
    assert!(h.state().dialog.is_some(), "the dialog stays open");
    // In the dialog: under its Save button (the status bar has it too).
    let save = h.get_by_role_and_label(Role::Button, "Save").rect();
    let shown: Vec<egui::Rect> = h
        .get_all_by_label_contains("use a .toml file name")
        .map(|n| n.rect())
        .collect();
    assert!(
        shown
            .iter()
            .any(|r| r.top() >= save.bottom() - 1.0 && r.top() < save.bottom() + 60.0),
        "{save:?} {shown:?}"
    );
    // Closing the dialog clears it.
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(h.state().dialog_error.is_none());
}

#[test]
fn the_final_supersampled_pass_can_be_turned_off() {
    let (recorder, mut h) = recorded_window();
    assert!(h.state().final_pass);
    h.get_by_role_and_label(Role::Button, "View").click();
    h.run_steps(2);
    h.get_by_label_contains("final supersampled pass").click();
    h.run_steps(2);
    assert!(!h.state().final_pass);
    assert_eq!(recorder.count(), 2, "the picture is asked for again");
    assert!(!recorder.last().interacting);
}
