//! What the GPU test binaries share.

#![allow(dead_code)] // each test binary uses its own part

use gpu::Gpu;

/// The first adapter wgpu finds, or None with a line saying the test was skipped — a
/// failure instead where GARGANTUA_REQUIRE_GPU=1 (CI, with lavapipe installed).
pub fn gpu() -> Option<Gpu> {
    match Gpu::new() {
        Ok(g) => {
            eprintln!("GPU: {}", g.describe());
            Some(g)
        }
        Err(e) => {
            if std::env::var("GARGANTUA_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("GARGANTUA_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED (no GPU adapter): {e}");
            None
        }
    }
}

/// Mean of the three channels.
pub fn luminance(c: [f32; 3]) -> f64 {
    (c[0] as f64 + c[1] as f64 + c[2] as f64) / 3.0
}

/// Mean and 99th percentile of the per-pixel |a − b| (mean over channels), relative to
/// the first picture's mean brightness.
pub struct Comparison {
    pub mean_rel: f64,
    pub p99_rel: f64,
}

pub fn compare(cpu: &[[f32; 3]], gpu: &[[f32; 3]]) -> Comparison {
    let mean = cpu.iter().map(|&c| luminance(c)).sum::<f64>() / cpu.len() as f64;
    let mut diffs: Vec<f64> = cpu
        .iter()
        .zip(gpu)
        .map(|(a, b)| {
            (0..3)
                .map(|k| (a[k] as f64 - b[k] as f64).abs())
                .sum::<f64>()
                / 3.0
        })
        .collect();
    let mean_diff = diffs.iter().sum::<f64>() / diffs.len() as f64;
    diffs.sort_by(f64::total_cmp);
    let p99 = diffs[(diffs.len() as f64 * 0.99) as usize];
    let m = mean.max(1e-30);
    Comparison {
        mean_rel: mean_diff / m,
        p99_rel: p99 / m,
    }
}
