//! The GPU frame source on a real device (lavapipe in CI): its full-resolution picture
//! matches the CPU source's, a new request supersedes the one in flight, the compiled
//! renderer is re-used for a changed scene and rebuilt for a new size, and a custom
//! metric falls back to the CPU with the reason in the name. Without an adapter the
//! tests say they were skipped, unless GARGANTUA_REQUIRE_GPU=1, where they fail.

mod common;

use std::time::{Duration, Instant};
use viewer::backend::{
    CpuProgressive, DisplayFrame, FrameRequest, FrameSource, PreviewSettings, Stage,
};
use viewer::GpuSource;

fn gpu() -> Option<gpu::Gpu> {
    match gpu::Gpu::new() {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("GARGANTUA_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("GARGANTUA_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED: no GPU adapter ({e}); set GARGANTUA_REQUIRE_GPU=1 to fail instead");
            None
        }
    }
}

fn scene(width: u32, height: u32, spp: u32) -> scene::Scene {
    let (mut s, _) = viewer::load_scene_source("interstellar").unwrap();
    s.image.width = width;
    s.image.height = height;
    s.image.spp = spp;
    s
}

/// Frames until one of generation `generation` (and `stage`) arrives.
fn wait_for(
    source: &mut dyn FrameSource,
    generation: u64,
    stage: Stage,
    limit: Duration,
) -> Vec<DisplayFrame> {
    let start = Instant::now();
    let mut frames = Vec::new();
    while start.elapsed() < limit {
        if let Some(f) = source.take_frame() {
            let done = f.generation == generation && f.stage == stage;
            frames.push(f);
            if done {
                return frames;
            }
        }
        if let Some(e) = source.progress().error {
            panic!("the source failed: {e}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no {stage:?} frame of request {generation} within {limit:?}");
}

fn luma(rgb8: &[u8], w: usize, x: usize, y: usize) -> f64 {
    let i = 3 * (y * w + x);
    0.2126 * rgb8[i] as f64 + 0.7152 * rgb8[i + 1] as f64 + 0.0722 * rgb8[i + 2] as f64
}

#[test]
fn gpu_frames_match_the_cpu_and_supersede() {
    let Some(device) = gpu() else { return };
    let (w, h) = (64usize, 36usize);
    let mut source = GpuSource::new(device, Box::new(|| {}));
    assert!(source.name().starts_with("GPU: "), "{}", source.name());

    // 1. Full resolution at the scene's spp, the same picture as the CPU source's last
    //    stage (both sample the same jittered points).
    let g = source.request(FrameRequest {
        scene: scene(w as u32, h as u32, 4),
        interacting: false,
    });
    let frames = wait_for(&mut source, g, Stage::Full, Duration::from_secs(300));
    let gpu_frame = frames.last().unwrap();
    assert_eq!(
        (gpu_frame.width, gpu_frame.height, gpu_frame.spp),
        (w, h, 4)
    );
    eprintln!(
        "GPU frame {w}×{h}, 4 spp: {:.3} s (first frame, shaders compiled)",
        gpu_frame.seconds
    );
    let mut cpu = CpuProgressive::new(PreviewSettings::default(), Box::new(|| {}));
    let cg = cpu.request(FrameRequest {
        scene: scene(w as u32, h as u32, 4),
        interacting: false,
    });
    let cpu_frames = wait_for(&mut cpu, cg, Stage::Supersampled, Duration::from_secs(300));
    let cpu_frame = cpu_frames.last().unwrap();
    assert_eq!((cpu_frame.width, cpu_frame.height), (w, h));
    let diff = common::mean_abs_diff(&gpu_frame.rgb8, &cpu_frame.rgb8);
    eprintln!("mean |Δ| GPU − CPU source: {diff:.3} of 255");
    assert!(
        diff < 2.0,
        "mean |Δ| {diff} of 255 between the GPU and CPU pictures"
    );
    // The black hole: a dark centre, a bright disk.
    let img = &gpu_frame.rgb8;
    // The shadow sits just above the middle row (the disk's near side crosses it).
    let centre = luma(img, w, w / 2, h * 25 / 54);
    let brightest = (0..w).map(|x| luma(img, w, x, h / 2)).fold(0.0, f64::max);
    assert!(centre < 20.0, "centre luma {centre}");
    assert!(brightest > 150.0, "brightest luma {brightest}");

    // 2. A new request supersedes: of two requests sent at once only the second is
    //    shown, and the compiled renderer is re-used (same size, another camera).
    let mut moved = scene(w as u32, h as u32, 4);
    moved.camera.inclination += 10.0;
    let stale = source.request(FrameRequest {
        scene: scene(w as u32, h as u32, 4),
        interacting: false,
    });
    let newest = source.request(FrameRequest {
        scene: moved,
        interacting: false,
    });
    let frames = wait_for(&mut source, newest, Stage::Full, Duration::from_secs(300));
    assert!(
        frames.iter().all(|f| f.generation != stale),
        "a superseded request's frame was delivered"
    );
    let moved_frame = frames.last().unwrap();
    assert!(
        common::mean_abs_diff(&moved_frame.rgb8, &gpu_frame.rgb8) > 1.0,
        "the newest request's picture is the old one"
    );
    assert_eq!(
        source.renderers_built(),
        1,
        "the renderer was rebuilt for a camera move"
    );
    eprintln!(
        "GPU frame {w}×{h}, 4 spp, renderer re-used: {:.3} s",
        moved_frame.seconds
    );

    // 3. A new size rebuilds.
    let g = source.request(FrameRequest {
        scene: scene(48, 27, 1),
        interacting: false,
    });
    let frames = wait_for(&mut source, g, Stage::Full, Duration::from_secs(300));
    let f = frames.last().unwrap();
    assert_eq!((f.width, f.height, f.spp), (48, 27, 1));
    assert_eq!(source.renderers_built(), 2);
}

#[test]
fn custom_metrics_fall_back_to_the_cpu_with_the_reason() {
    let Some(device) = gpu() else { return };
    let mut source = GpuSource::new(device, Box::new(|| {}));
    let text = include_str!("../../../scenes/custom-schwarzschild.toml");
    let mut s = scene::Scene::from_toml_with_overrides(
        text,
        "custom-schwarzschild",
        &["image.width=32".into(), "image.height=18".into()],
    )
    .expect("custom scene");
    s.image.spp = 1;
    let g = source.request(FrameRequest {
        scene: s,
        interacting: false,
    });
    // The CPU source's first (preview) picture is enough: it came through the fallback.
    let frames = wait_for(&mut source, g, Stage::Preview, Duration::from_secs(300));
    assert_eq!(frames.last().unwrap().generation, g);
    let name = source.name();
    assert!(
        name.starts_with("CPU") && name.contains("custom"),
        "the name should say the CPU renders and why: {name}"
    );
}

#[test]
fn fast_encoding_matches_the_exact_one() {
    let (w, h) = (64, 64);
    let film: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let x = i as f32 / (w * h) as f32;
            [
                x * x * x,
                1.2 - x,
                if i % 97 == 0 {
                    f32::NAN
                } else {
                    (7.0 * x).fract()
                },
            ]
        })
        .collect();
    let fast = viewer::gpu_source::display_to_srgb8(&film, w);
    let exact = render::display::to_srgb8(&film, scene::ToneMapKind::None);
    assert_eq!(fast.len(), exact.len());
    let off: Vec<i32> = fast
        .iter()
        .zip(&exact)
        .map(|(&a, &b)| (a as i32 - b as i32).abs())
        .filter(|&d| d > 0)
        .collect();
    assert!(
        off.iter().all(|&d| d == 1),
        "a byte off by more than one level"
    );
    assert!(
        off.len() * 200 < fast.len(),
        "{} of {} bytes differ",
        off.len(),
        fast.len()
    );
}
