//! Frame rates of the CPU back end's re-shade (docs/BENCHMARKS.md):
//!
//!   cargo run --release -p viewer --example reshade_fps [PRESET] [--size WxH] [--frames N]
//!
//! 1. A still request at WxH (default 640×360) without the final pass: the full-size
//!    picture, traced into the ray cache (the time to build it).
//! 2. Dragging level: N interactive requests, the azimuth 1.5° further each time, each
//!    waiting for its frame; with the back end's own time budget (every k-th pixel when a
//!    whole frame would take longer than 0.1 s) and with whole frames only.
//! 3. Playing: N interactive requests, the clock 2 M further each time, whole frames.

mod common;

use std::time::{Duration, Instant};
use viewer::backend::{CpuProgressive, FrameRequest, FrameSource, PreviewSettings, Stage};

fn wait(
    source: &mut CpuProgressive,
    generation: u64,
    stage: Stage,
) -> viewer::backend::DisplayFrame {
    loop {
        if let Some(f) = source.take_frame() {
            if f.generation == generation && f.stage == stage {
                return f;
            }
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// `frames` interactive requests made by `change(scene, i)`: frames per second and the
/// sizes shown.
fn run(
    source: &mut CpuProgressive,
    scene: &scene::Scene,
    frames: usize,
    change: impl Fn(&mut scene::Scene, usize),
) -> (f64, (usize, usize)) {
    let start = Instant::now();
    let mut size = (0, 0);
    for i in 1..=frames {
        let mut s = scene.clone();
        change(&mut s, i);
        let g = source.request(FrameRequest {
            scene: s,
            interacting: true,
        });
        let f = wait(source, g, Stage::Reshaded);
        size = (f.width, f.height);
    }
    (frames as f64 / start.elapsed().as_secs_f64(), size)
}

fn main() -> Result<(), String> {
    let (preset, scene, frames) = common::scene_from_args((640, 360), 20)?;
    let (w, h) = (scene.image.width, scene.image.height);
    for (label, budget) in [("time budget 0.1 s", 0.1), ("whole frames", f64::INFINITY)] {
        let mut source = CpuProgressive::new(
            PreviewSettings {
                reshade_budget_seconds: budget,
                ..Default::default()
            },
            Box::new(|| {}),
        );
        source.set_final_pass(false);
        let t = Instant::now();
        let g = source.request(FrameRequest {
            scene: scene.clone(),
            interacting: false,
        });
        wait(&mut source, g, Stage::Full);
        let build = t.elapsed().as_secs_f64();
        let (fps, (fw, fh)) = run(&mut source, &scene, frames, |s, i| {
            s.camera.azimuth += 1.5 * i as f64
        });
        println!(
            "{preset} {w}×{h}, {label}: still picture (ray cache) {build:.2} s; dragging level {fps:.1} fps at {fw}×{fh}"
        );
        if budget.is_infinite() {
            let (fps, (fw, fh)) = run(&mut source, &scene, frames, |s, i| {
                s.time.t += 2.0 * i as f64
            });
            println!("{preset} {w}×{h}, {label}: playing {fps:.1} fps at {fw}×{fh}");
        }
    }
    Ok(())
}
