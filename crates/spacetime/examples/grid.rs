//! Traces the benchmark grid once (128 × 128 Kerr rays) and prints rays per second;
//! handy under a profiler: `cargo run --release -p spacetime --example grid`.
use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::{trace_many, NullObserver, Spacetime, TraceOptions};

fn main() {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = CameraPlacement {
        distance: 1000.0,
        inclination: 60f64.to_radians(),
        azimuth: 0.0,
    };
    let n = 128;
    let rays: Vec<_> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let alpha = -15.0 + 30.0 * (i as f64 + 0.5) / n as f64;
            let beta = -15.0 + 30.0 * (j as f64 + 0.5) / n as f64;
            bardeen_ray(&st, &cam, alpha, beta).expect("launch")
        })
        .collect();
    let mut obs: Vec<NullObserver> = (0..rays.len()).map(|_| NullObserver).collect();
    let t = std::time::Instant::now();
    let results = trace_many(&st, &rays, &TraceOptions::default(), &mut obs);
    let dt = t.elapsed().as_secs_f64();
    let steps: usize = results.iter().map(|r| r.steps).sum();
    let rejected: usize = results.iter().map(|r| r.rejected).sum();
    println!(
        "rejected steps per ray: {:.1}",
        rejected as f64 / rays.len() as f64
    );
    println!(
        "{} rays in {dt:.3} s: {:.0} rays/s, {:.1} steps/ray",
        rays.len(),
        rays.len() as f64 / dt,
        steps as f64 / rays.len() as f64
    );
}
