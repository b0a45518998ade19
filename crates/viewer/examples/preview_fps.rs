//! Frame rates of the CPU back end as the window sees them (docs/BENCHMARKS.md):
//!
//!   cargo run --release -p viewer --example preview_fps [PRESET] [--size WxH] [--frames N]
//!
//! 1. Dragging: N interactive requests in a row, the azimuth 1.5° further each time (as a
//!    mouse drag does), each waiting for its preview; prints frames per second and the
//!    preview size the back end settled on.
//! 2. The same preview size at full accuracy (what a preview would cost without the
//!    preview settings).
//! 3. Refinement: one still request at WxH (default 960×540), the time until each stage
//!    (half, full, supersampled) is on screen.

mod common;

use std::time::{Duration, Instant};
use viewer::backend::{
    plan_stages, stage_renderer, CpuProgressive, FrameRequest, FrameSource, PreviewSettings, Stage,
    StagePlan,
};

/// CPU seconds (user + system, all threads) this process has used: on a busy machine
/// the wall clock measures the other processes too, CPU time only ours.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are the 14th and
    // 15th fields of the line, in clock ticks (100 per second on Linux).
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

fn main() -> Result<(), String> {
    let (preset, mut scene, frames) = common::scene_from_args((960, 540), 40)?;
    let (width, height) = (scene.image.width, scene.image.height);
    let settings = PreviewSettings::default();
    let mut source = CpuProgressive::new(settings.clone(), Box::new(|| {}));

    // 1. Dragging.
    let wait = |source: &mut CpuProgressive, generation: u64, stage: Stage| loop {
        if let Some(f) = source.take_frame() {
            if f.generation == generation && f.stage == stage {
                return f;
            }
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let mut sizes = Vec::new();
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    for i in 0..frames {
        scene.camera.azimuth = 1.5 * i as f64;
        let g = source.request(FrameRequest {
            scene: scene.clone(),
            interacting: true,
        });
        let f = wait(&mut source, g, Stage::Preview);
        sizes.push((f.width, f.height));
    }
    let seconds = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let (pw, ph) = *sizes.last().unwrap();
    let min = sizes.iter().map(|s| s.1).min().unwrap();
    println!(
        "{preset}: dragging {frames} frames in {seconds:.2} s = {:.1} fps; preview {pw}×{ph} at the end (smallest {min} rows)",
        frames as f64 / seconds
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "  CPU time {:.0} ms per preview frame: {:.1} fps on {cores} otherwise idle cores",
        cpu / frames as f64 * 1e3,
        cores as f64 * frames as f64 / cpu
    );

    // 2. The same size at full accuracy.
    let plan = StagePlan {
        stage: Stage::Full,
        width: pw,
        height: ph,
        spp: 1,
    };
    let t = Instant::now();
    let cpu0 = cpu_seconds();
    let n = 5;
    for _ in 0..n {
        let r = stage_renderer(&scene, &plan, &settings)?;
        let _ = r.render(&|_| {});
    }
    let full = t.elapsed().as_secs_f64() / n as f64;
    let full_cpu = (cpu_seconds() - cpu0) / n as f64;
    println!(
        "  {pw}×{ph} at full accuracy: {:.0} ms/frame = {:.1} fps; CPU time {:.0} ms per frame",
        full * 1e3,
        1.0 / full,
        full_cpu * 1e3
    );

    // 3. Refinement when still.
    scene.camera.azimuth = 0.0;
    let stages = plan_stages(width as usize, height as usize, 1, ph, &settings, false);
    let t = Instant::now();
    let cpu_still = cpu_seconds();
    let g = source.request(FrameRequest {
        scene: scene.clone(),
        interacting: false,
    });
    let mut line = format!("  still at {width}×{height}:");
    let mut seen = Vec::new();
    while seen.last() != Some(&Stage::Supersampled) {
        if let Some(f) = source.take_frame() {
            if f.generation == g {
                line.push_str(&format!(
                    " {} {}×{} {} spp at {:.1} s;",
                    f.stage.name(),
                    f.width,
                    f.height,
                    f.spp,
                    t.elapsed().as_secs_f64()
                ));
                seen.push(f.stage);
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    println!(
        "{line} ({} stages, CPU time {:.1} s)",
        stages.len(),
        cpu_seconds() - cpu_still
    );
    Ok(())
}
