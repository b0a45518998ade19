//! Adaptive anti-aliasing against a many-sample reference: renders a preset (default
//! `interstellar`, the default scene) at one sample per pixel, with adaptive refinement,
//! and with N uniform samples, and prints a table of time and error.
//!
//! The error is that of the displayed picture: exposure and bloom (`post`), the tone map
//! and the sRGB transfer applied, without the 8-bit dither; mean and RMS absolute
//! difference in 8-bit levels over every channel of every pixel.
//!
//! ```text
//! cargo run --release -p render --example adaptive_error -- [PRESET] [WIDTH] [HEIGHT] [REF_SPP] [key=value ...]
//! ```

use render::Renderer;
use scene::Scene;
use std::time::Instant;

fn displayed(scene: &Scene, mut frame: render::Frame) -> Vec<[f32; 3]> {
    render::post::post_process(&mut frame, &scene.post);
    // `post_process` applied the exposure; the display curve only remains.
    let curve = render::display::tone_curve(scene.post.tone_map);
    frame
        .rgb
        .iter()
        .map(|c| render::display::displayed(c.map(|v| v as f64), curve).map(|v| v as f32))
        .collect()
}

fn error(a: &[[f32; 3]], b: &[[f32; 3]]) -> (f64, f64) {
    let (mut sum, mut sq) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        for k in 0..3 {
            let d = 255.0 * (x[k] - y[k]).abs() as f64;
            sum += d;
            sq += d * d;
        }
    }
    let n = 3.0 * a.len() as f64;
    (sum / n, (sq / n).sqrt())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = args
        .first()
        .cloned()
        .unwrap_or_else(|| "interstellar".into());
    let width: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(640);
    let height: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(360);
    let ref_spp: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(64);
    let extra: Vec<String> = args.iter().skip(4).cloned().collect();
    let text = scene::presets::find(&preset).expect("a preset name");
    let scene_with = |sets: &[String]| {
        let mut o = vec![
            format!("image.width={width}"),
            format!("image.height={height}"),
        ];
        o.extend(extra.iter().cloned());
        o.extend(sets.iter().cloned());
        Scene::from_toml_with_overrides(text, &preset, &o).expect("scene")
    };
    let run = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = scene_with(&sets);
        let r = Renderer::new(&s).expect("renderer");
        let t = Instant::now();
        let f = r.render(&|_| {});
        let seconds = t.elapsed().as_secs_f64();
        let (rays, refined) = (f.stats.rays, f.stats.refined);
        (displayed(&s, f), seconds, rays, refined)
    };
    // GARGANTUA_REFERENCE=FILE keeps the reference (raw f32) between runs that vary the
    // adaptive keys: it is the expensive part.
    let spp = format!("image.spp={ref_spp}");
    let kept = std::env::var("GARGANTUA_REFERENCE").ok();
    let from_file = kept
        .as_ref()
        .and_then(|p| std::fs::read(p).ok())
        .and_then(|b| {
            (b.len() == (width * height) as usize * 12).then(|| {
                b.chunks_exact(12)
                    .map(|c| {
                        std::array::from_fn(|k| {
                            f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap())
                        })
                    })
                    .collect::<Vec<[f32; 3]>>()
            })
        });
    let (reference, t_ref) = match from_file {
        Some(r) => (r, f64::NAN),
        None => {
            eprintln!("reference: {ref_spp} uniform samples per pixel ...");
            let (r, t, _, _) = run(&[&spp, "image.adaptive=false"]);
            if let Some(p) = &kept {
                let bytes: Vec<u8> = r.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
                std::fs::write(p, bytes).expect("write the reference");
            }
            (r, t)
        }
    };
    let (plain, t1, rays1, _) = run(&["image.spp=1", "image.adaptive=false"]);
    let (adaptive, ta, raysa, refined) = run(&["image.spp=1"]);
    let (e1, r1) = error(&plain, &reference);
    let (ea, ra) = error(&adaptive, &reference);
    let pixels = (width * height) as f64;
    println!(
        "{preset} {width} × {height}, {} threads; reference {ref_spp} spp uniform in {t_ref:.1} s",
        rayon::current_num_threads()
    );
    println!("| sampling | s | rays | mean abs error (levels) | RMS (levels) |");
    println!("| --- | --- | --- | --- | --- |");
    println!("| 1 spp | {t1:.2} | {rays1} | {e1:.3} | {r1:.3} |");
    println!(
        "| adaptive ({:.1} % of pixels refined) | {ta:.2} ({:.2}×) | {raysa} | {ea:.3} ({:.2} of 1 spp's) | {ra:.3} ({:.2}) |",
        100.0 * refined as f64 / pixels,
        ta / t1,
        ea / e1,
        ra / r1
    );
}
