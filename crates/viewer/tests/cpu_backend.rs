//! The progressive CPU back end on real scenes: stages arrive in order, a new request
//! cancels the old one, and the window shows what the back end renders.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use viewer::backend::{CpuProgressive, FrameRequest, FrameSource, PreviewSettings, Stage};

fn scene(width: u32, height: u32) -> scene::Scene {
    let (mut s, _) = viewer::load_scene_source("interstellar").unwrap();
    s.image.width = width;
    s.image.height = height;
    s
}

/// Waits for frames until one of `stage` arrives (or the time runs out).
fn wait_for(
    source: &mut CpuProgressive,
    stage: Stage,
    limit: Duration,
) -> Vec<viewer::backend::DisplayFrame> {
    let start = Instant::now();
    let mut frames = Vec::new();
    while start.elapsed() < limit {
        if let Some(f) = source.take_frame() {
            let done = f.stage == stage;
            frames.push(f);
            if done {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    frames
}

#[test]
fn stages_arrive_in_order_and_show_the_black_hole() {
    let woken = Arc::new(AtomicUsize::new(0));
    let w = woken.clone();
    let mut source = CpuProgressive::new(
        PreviewSettings {
            min_height: 18,
            max_height: 18,
            ..Default::default()
        },
        Box::new(move || {
            w.fetch_add(1, Ordering::Relaxed);
        }),
    );
    let generation = source.request(FrameRequest {
        scene: scene(96, 54),
        interacting: false,
    });
    // The frames are taken as they come, so some may be superseded before they are
    // seen; the last must be the supersampled one.
    let frames = wait_for(&mut source, Stage::Supersampled, Duration::from_secs(120));
    let last = frames.last().expect("frames");
    assert_eq!(last.stage, Stage::Supersampled);
    assert_eq!((last.width, last.height, last.spp), (96, 54, 4));
    assert!(frames.windows(2).all(|w| w[0].stage < w[1].stage));
    assert!(frames.iter().all(|f| f.generation == generation));
    assert!(woken.load(Ordering::Relaxed) >= frames.len());
    assert_eq!(last.stats.nan_pixels, 0);
    // The picture: dark at the shadow in the middle, bright disk beside it.
    let luma = |x: usize, y: usize| {
        let i = 3 * (y * last.width + x);
        last.rgb8[i..i + 3].iter().map(|&v| v as u32).sum::<u32>() / 3
    };
    assert!(luma(48, 25) < 40, "centre {}", luma(48, 25));
    let brightest = (0..96).map(|x| luma(x, 27)).max().unwrap();
    assert!(brightest > 150, "disk {brightest}");
}

#[test]
fn a_new_request_cancels_the_old_one() {
    let mut source = CpuProgressive::new(PreviewSettings::default(), Box::new(|| {}));
    // A picture that would take many minutes…
    let mut big = scene(1920, 1080);
    big.image.spp = 64;
    let old = source.request(FrameRequest {
        scene: big,
        interacting: false,
    });
    std::thread::sleep(Duration::from_millis(300));
    // …is abandoned for a small one, which arrives complete.
    let new = source.request(FrameRequest {
        scene: scene(64, 36),
        interacting: false,
    });
    assert!(new > old);
    let frames = wait_for(&mut source, Stage::Supersampled, Duration::from_secs(120));
    assert_eq!(frames.last().map(|f| f.stage), Some(Stage::Supersampled));
    // Only a preview of the old request may still arrive (it is finished, not
    // cancelled); none of its refinement stages does.
    assert!(
        frames
            .iter()
            .all(|f| f.generation == new || f.stage == Stage::Preview),
        "no stale refinement"
    );
    assert_eq!(frames.last().unwrap().generation, new);
    assert!(source.progress().stage.is_none(), "idle afterwards");
}

#[test]
fn an_interactive_request_stops_after_the_preview() {
    let mut source = CpuProgressive::new(PreviewSettings::default(), Box::new(|| {}));
    let mut s = scene(1280, 720);
    s.camera.azimuth = 30.0;
    source.request(FrameRequest {
        scene: s,
        interacting: true,
    });
    let frames = wait_for(&mut source, Stage::Preview, Duration::from_secs(60));
    let f = frames.last().expect("a preview");
    assert_eq!(f.stage, Stage::Preview);
    assert!(f.height >= 90 && f.width >= 160, "{}x{}", f.width, f.height);
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        source.take_frame().is_none(),
        "no refinement while interacting"
    );
    assert!(source.progress().stage.is_none());
}

#[test]
fn save_image_writes_png_and_exr() {
    let dir = std::env::temp_dir().join(format!("viewer-image-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = scene(48, 27);
    for name in ["a.png", "a.exr"] {
        let rows = AtomicUsize::new(0);
        let path = dir.join(name);
        let msg = viewer::render_to_file(&s, &path, &rows, &|| true).unwrap();
        assert!(msg.contains("48 × 27"), "{msg}");
        assert_eq!(rows.load(Ordering::Relaxed), 27);
        assert!(std::fs::metadata(&path).unwrap().len() > 100);
    }
    let png = image::open(dir.join("a.png")).unwrap();
    assert_eq!((png.width(), png.height()), (48, 27));
    // The files carry the scene: Open scene of a saved image is that scene again.
    for name in ["a.png", "a.exr"] {
        let (opened, _) = viewer::load_scene_source(&dir.join(name).display().to_string()).unwrap();
        assert_eq!(
            opened.resolved().to_toml(),
            s.resolved().to_toml(),
            "{name}"
        );
    }
    // Cancelled: nothing written, an existing file untouched.
    let rows = AtomicUsize::new(0);
    let err = viewer::render_to_file(&s, &dir.join("a.png"), &rows, &|| false).unwrap_err();
    assert!(err.contains("cancelled"), "{err}");
    assert_eq!(image::open(dir.join("a.png")).unwrap().width(), 48);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_preview_looks_like_the_full_accuracy_picture() {
    use viewer::backend::{stage_renderer, to_display, StagePlan};
    let s = scene(160, 90);
    let settings = PreviewSettings::default();
    let picture = |stage| {
        let plan = StagePlan {
            stage,
            width: 160,
            height: 90,
            spp: 1,
        };
        let r = stage_renderer(&s, &plan, &settings).unwrap();
        let frame = r.render(&|_| {});
        let steps = frame.stats.steps as f64 / frame.stats.rays as f64;
        (to_display(frame, &s).0, steps)
    };
    let (preview, preview_steps) = picture(Stage::Preview);
    let (full, full_steps) = picture(Stage::Full);
    let diff: f64 = preview
        .iter()
        .zip(&full)
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / full.len() as f64;
    eprintln!(
        "mean |preview − full| = {diff:.2} / 255; steps/ray {preview_steps:.1} vs {full_steps:.1}"
    );
    assert!(diff < 2.0, "mean difference {diff} of 255");
    assert!(
        preview_steps < 0.6 * full_steps,
        "{preview_steps} vs {full_steps}"
    );
}

#[test]
fn a_stream_of_interactive_requests_still_shows_pictures() {
    // Requests arrive every 5 ms, far faster than previews render (as when dragging):
    // previews must still come, each of a recent request.
    let mut source = CpuProgressive::new(PreviewSettings::default(), Box::new(|| {}));
    let mut s = scene(320, 180);
    let mut shown = Vec::new();
    let mut last = 0;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(4) && shown.len() < 3 {
        s.camera.azimuth += 0.5;
        last = source.request(FrameRequest {
            scene: s.clone(),
            interacting: true,
        });
        if let Some(f) = source.take_frame() {
            shown.push((f.generation, last));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        shown.len() >= 3,
        "only {} pictures while dragging",
        shown.len()
    );
    assert!(last > 10);
    // Each picture answers a request made while the previous picture was rendering.
    assert!(shown.windows(2).all(|w| w[1].0 > w[0].0), "{shown:?}");
}

#[test]
fn without_the_final_pass_refinement_stops_at_full_size_and_says_the_time_left() {
    let mut source = CpuProgressive::new(
        PreviewSettings {
            min_height: 18,
            max_height: 18,
            ..Default::default()
        },
        Box::new(|| {}),
    );
    source.set_final_pass(false);
    // Negative mass has no ISCO: the renderer notes where the disk starts instead, and
    // the frame carries the note.
    let mut s = scene(96, 54);
    s.spacetime.mass = Some(-1.0);
    let generation = source.request(FrameRequest {
        scene: s,
        interacting: false,
    });
    let frames = wait_for(&mut source, Stage::Full, Duration::from_secs(120));
    let last = frames.last().expect("frames");
    assert_eq!((last.stage, last.generation), (Stage::Full, generation));
    assert!(
        last.notes
            .iter()
            .any(|n| n.contains("no innermost stable circular orbit")),
        "{:?}",
        last.notes
    );
    std::thread::sleep(Duration::from_millis(500));
    assert!(source.take_frame().is_none(), "no supersampled stage");
    assert!(source.progress().stage.is_none(), "idle");

    // Time left: elapsed × rows left / rows done.
    let now = Instant::now();
    let p = viewer::backend::Progress {
        stage: Some(Stage::Supersampled),
        rows_done: 30,
        rows_total: 120,
        started: Some(now - Duration::from_secs(10)),
        error: None,
    };
    let left = p.seconds_left(now).unwrap();
    assert!((left - 30.0).abs() < 1e-6, "{left}");
    let none = viewer::backend::Progress { rows_done: 0, ..p };
    assert!(none.seconds_left(now).is_none());
}

/// The picture `gargantua render` would give at one uniform sample per pixel.
fn rendered(s: &scene::Scene) -> Vec<u8> {
    let frame = render::Renderer::new(s)
        .unwrap()
        .without_refinement()
        .render(&|_| {});
    viewer::backend::to_display(frame, s).0
}

/// A CPU back end with `reshade_budget_seconds` and no final pass, and the full-size
/// picture of `still` it has traced into its ray cache.
fn still_picture(
    still: &scene::Scene,
    reshade_budget_seconds: f64,
) -> (CpuProgressive, viewer::backend::DisplayFrame) {
    let mut source = CpuProgressive::new(
        PreviewSettings {
            min_height: 18,
            max_height: 18,
            reshade_budget_seconds,
            ..Default::default()
        },
        Box::new(|| {}),
    );
    source.set_final_pass(false);
    source.request(FrameRequest {
        scene: still.clone(),
        interacting: false,
    });
    let frames = wait_for(&mut source, Stage::Full, Duration::from_secs(120));
    let first = frames.last().expect("a full-size picture").clone();
    assert_eq!(first.stage, Stage::Full);
    (source, first)
}

#[test]
fn an_azimuth_drag_and_the_clock_are_re_shaded_from_the_last_picture() {
    let still = scene(128, 72);
    // Whole frames however busy the machine (the step is the other test's).
    let (mut source, first) = still_picture(&still, 60.0);

    // A level drag: the camera turned by 40°, shaded from the rays traced for the still
    // picture, at full size, and equal to a render of the turned scene.
    let mut turned = still.clone();
    turned.camera.azimuth += 40.0;
    let g = source.request(FrameRequest {
        scene: turned.clone(),
        interacting: true,
    });
    let frames = wait_for(&mut source, Stage::Reshaded, Duration::from_secs(60));
    let f = frames.last().expect("a re-shaded frame");
    assert_eq!((f.stage, f.generation), (Stage::Reshaded, g));
    assert_eq!((f.width, f.height), (128, 72));
    let want = rendered(&turned);
    let off = common::mean_abs_diff(&f.rgb8, &want);
    let moved = common::mean_abs_diff(&first.rgb8, &want);
    eprintln!("turned 40°: re-shade vs render {off:.4} levels, vs the unturned {moved:.2}");
    assert!(off < 0.3, "re-shade vs render: {off} levels");
    assert!(
        moved > 10.0 * off.max(0.05),
        "the turn shows: {moved} levels"
    );

    // The clock: the disk's pattern turns, the rays do not.
    let mut later = turned.clone();
    later.time.t += 60.0;
    source.request(FrameRequest {
        scene: later.clone(),
        interacting: true,
    });
    let f = wait_for(&mut source, Stage::Reshaded, Duration::from_secs(60))
        .pop()
        .expect("a re-shaded frame");
    let off = common::mean_abs_diff(&f.rgb8, &rendered(&later));
    eprintln!("t + 60: re-shade vs render {off:.4} levels");
    assert!(off < 0.3, "re-shade at t + 60 vs render: {off} levels");

    // The inclination moves the rays: a preview is traced.
    let mut tilted = turned.clone();
    tilted.camera.inclination -= 5.0;
    source.request(FrameRequest {
        scene: tilted,
        interacting: true,
    });
    let frames = wait_for(&mut source, Stage::Preview, Duration::from_secs(60));
    assert!(frames.iter().all(|f| f.stage != Stage::Reshaded));
    assert_eq!(frames.last().map(|f| f.stage), Some(Stage::Preview));
}

#[test]
fn an_interactive_re_shade_keeps_within_its_time_budget() {
    // A budget no whole frame meets: the re-shade shades every k-th pixel. The scene asks
    // for 4 spp: the cache (and the re-shade) has the full-size stage's one.
    let mut still = scene(160, 90);
    still.image.spp = 4;
    let (mut source, full) = still_picture(&still, 1e-4);
    let mut turned = still;
    turned.camera.azimuth -= 25.0;
    source.request(FrameRequest {
        scene: turned,
        interacting: true,
    });
    let f = wait_for(&mut source, Stage::Reshaded, Duration::from_secs(60))
        .pop()
        .expect("a re-shaded frame");
    assert_eq!(f.spp, 1);
    // Every k-th pixel of each row and column, for some k > 1.
    assert!(
        (2..=160usize).any(|k| (f.width, f.height) == (160usize.div_ceil(k), 90usize.div_ceil(k))),
        "decimated: {}x{}",
        f.width,
        f.height
    );
    assert!(
        f.seconds < full.seconds,
        "{} s against {} s",
        f.seconds,
        full.seconds
    );
}
