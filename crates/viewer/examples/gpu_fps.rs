//! Frame rates of the GPU frame source as the window sees them (docs/BENCHMARKS.md):
//!
//!   cargo run --release -p viewer --example gpu_fps [PRESET] [--size WxH] [--frames N]
//!
//! 1. The first frame at WxH (default 640×360) and the scene's spp: building the
//!    renderer (compiling the shaders) and one frame.
//! 2. Dragging: N interactive requests in a row, the azimuth 1.5° further each time (as a
//!    mouse drag does), each waiting for its full-resolution frame (the renderer is
//!    re-used: only the uploads change); prints frames per second.
//! 3. Playing: N requests with `time.t` advancing, the disk turning.

mod common;

use std::time::{Duration, Instant};
use viewer::backend::{FrameRequest, FrameSource};
use viewer::GpuSource;

fn main() -> Result<(), String> {
    let (preset, mut scene, frames) = common::scene_from_args((640, 360), 20)?;
    let (width, height) = (scene.image.width, scene.image.height);
    // The host's share of every request: the CPU renderer whose tables are uploaded.
    let t = Instant::now();
    let n = 5;
    for _ in 0..n {
        let _ = render::Renderer::new(&scene)?;
    }
    println!(
        "host preparation (render::Renderer::new) {:.1} ms per request",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    // And the 8-bit encoding of the read-back picture (serial as `to_srgb8`, and the
    // source's rows-in-parallel version).
    let film = vec![[0.3f32, 0.2, 0.1]; (width * height) as usize];
    let t = Instant::now();
    let _ = render::display::to_srgb8(&film, scene::ToneMapKind::None);
    let serial = t.elapsed().as_secs_f64();
    let _ = viewer::gpu_source::display_to_srgb8(&film, width as usize); // warm-up
    let t = Instant::now();
    for _ in 0..n {
        let _ = viewer::gpu_source::display_to_srgb8(&film, width as usize);
    }
    println!(
        "host encoding {width}×{height}: {:.1} ms exact (to_srgb8), {:.1} ms the source's (table, rows in parallel)",
        serial * 1e3,
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    let device = gpu::Gpu::new().map_err(|e| e.to_string())?;
    let mut source = GpuSource::new(device, Box::new(|| {}));
    println!("{}", source.name());
    let wait = |source: &mut GpuSource, generation: u64| loop {
        if let Some(f) = source.take_frame() {
            if f.generation == generation {
                return f;
            }
        }
        if let Some(e) = source.progress().error {
            panic!("{e}");
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let t = Instant::now();
    let g = source.request(FrameRequest {
        scene: scene.clone(),
        interacting: false,
    });
    let f = wait(&mut source, g);
    println!(
        "{preset} {width}×{height}, {} spp: first frame (with the shader compile) {:.2} s",
        f.spp,
        t.elapsed().as_secs_f64()
    );
    for (what, step) in [("dragging", 0), ("playing", 1)] {
        let start = Instant::now();
        let mut per_frame = Vec::new();
        for i in 0..frames {
            if step == 0 {
                scene.camera.azimuth = 1.5 * (i + 1) as f64;
            } else {
                scene.time.t += 0.5;
            }
            let g = source.request(FrameRequest {
                scene: scene.clone(),
                interacting: true,
            });
            per_frame.push(wait(&mut source, g).seconds);
        }
        let seconds = start.elapsed().as_secs_f64();
        per_frame.sort_by(f64::total_cmp);
        println!(
            "  {what}: {frames} frames in {seconds:.2} s = {:.2} fps (median {:.0} ms per frame in the source)",
            frames as f64 / seconds,
            per_frame[frames / 2] * 1e3
        );
    }
    println!("  renderers built: {}", source.renderers_built());
    Ok(())
}
