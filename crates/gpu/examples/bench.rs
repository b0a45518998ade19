//! Frames per second of the GPU back end, and the cost split: geodesics (the scene with
//! its emitters switched off), the disk (full trace minus geodesics) and post-processing
//! (exposure, bloom, tone map). Frames are timed to completion on the device, without
//! read-back (a viewer would display the film where it is).
//!
//! `cargo run --release -p gpu --example bench -- [SCENE.toml] [--width W] [--height H]
//!  [--frames N] [--cpu]`; `bench/gpu.sh` runs it at 1920 × 1080 on the default preset.

use gpu::{Gpu, GpuRenderer};
use render::Renderer;
use scene::Scene;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/interstellar.toml"
    )
    .to_string();
    let (mut width, mut height, mut frames, mut cpu) = (1920u32, 1080u32, 3usize, false);
    while let Some(a) = args.next() {
        let mut num = |name: &str| -> u64 {
            args.next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{name} needs a number"))
        };
        match a.as_str() {
            "--width" => width = num("--width") as u32,
            "--height" => height = num("--height") as u32,
            "--frames" => frames = num("--frames").max(1) as usize,
            "--cpu" => cpu = true,
            _ => path = a,
        }
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let size = vec![
        format!("image.width={width}"),
        format!("image.height={height}"),
        "image.spp=1".to_string(),
    ];
    let full = Scene::from_toml_with_overrides(&text, &path, &size).expect("scene");
    let mut bare_overrides = size.clone();
    bare_overrides.push("disk.enabled=false".into());
    bare_overrides.push("orbital.enabled=false".into());
    let bare = Scene::from_toml_with_overrides(&text, &path, &bare_overrides).expect("scene");
    let gpu = Gpu::new().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    println!("device: {}", gpu.describe());
    println!("scene: {path}, {width} × {height}, 1 spp, {frames} timed frame(s) after one warm-up");
    let time = |scene: &Scene| {
        let cpu_side = Renderer::new(scene).expect("renderer");
        let r = GpuRenderer::new(&gpu, &cpu_side).expect("gpu renderer");
        r.time_frame(&scene.post).expect("warm-up");
        let (mut trace, mut post) = (0.0, 0.0);
        for _ in 0..frames {
            let t = r.time_frame(&scene.post).expect("frame");
            trace += t.trace;
            post += t.post;
        }
        (trace / frames as f64, post / frames as f64)
    };
    let (trace_full, post_full) = time(&full);
    let (trace_bare, _) = time(&bare);
    let frame = trace_full + post_full;
    println!();
    println!("| part | ms per frame | share |");
    println!("| --- | --- | --- |");
    let row =
        |name: &str, s: f64| println!("| {name} | {:.1} | {:.0} % |", 1e3 * s, 100.0 * s / frame);
    row("geodesics (scene without emitters)", trace_bare);
    row(
        "disk (full trace − geodesics)",
        (trace_full - trace_bare).max(0.0),
    );
    row("bloom + exposure + tone map", post_full);
    println!(
        "| **frame** | **{:.1}** | **{:.2} fps** |",
        1e3 * frame,
        1.0 / frame
    );
    if cpu {
        let r = Renderer::new(&full).expect("renderer");
        let t0 = Instant::now();
        let mut f = r.render(&|_| {});
        render::post::post_process(&mut f, &full.post);
        let s = t0.elapsed().as_secs_f64();
        println!(
            "| CPU back end, same frame ({} threads) | {:.1} | {:.3} fps |",
            rayon::current_num_threads(),
            1e3 * s,
            1.0 / s
        );
    }
}
