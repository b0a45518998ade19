//! Carter-constant drift and rays per second against the integrator tolerance: the data
//! behind the default tolerance. `cargo run --release -p spacetime --example tolerance_scan`
use rand::{RngExt, SeedableRng};
use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::{trace_many, NullObserver, Spacetime, TraceOptions};
use std::f64::consts::PI;

fn main() {
    let st = Spacetime::kerr(1.0, 0.9);
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261212);
    let rays: Vec<_> = (0..1000)
        .map(|_| {
            let cam = CameraPlacement {
                distance: 1000.0,
                inclination: rng.random_range(0.0..PI),
                azimuth: rng.random_range(0.0..2.0 * PI),
            };
            let (a, b) = (rng.random_range(-12.0..12.0), rng.random_range(-12.0..12.0));
            bardeen_ray(&st, &cam, a, b).expect("launch")
        })
        .collect();
    println!("| tolerance | median Q drift | max Q drift | steps/ray | rays/s |");
    println!("|---|---|---|---|---|");
    for tol in [1e-11, 1e-10, 2e-10, 3e-10, 5e-10, 1e-9] {
        let opts = TraceOptions {
            tolerance: tol,
            ..Default::default()
        };
        let mut obs: Vec<NullObserver> = (0..rays.len()).map(|_| NullObserver).collect();
        let t = std::time::Instant::now();
        let res = trace_many(&st, &rays, &opts, &mut obs);
        let dt = t.elapsed().as_secs_f64();
        let mut d: Vec<f64> = res
            .iter()
            .map(|r| {
                let q0 = st.conserved(&r.start.pos, &r.start.p, 1.0).carter.unwrap();
                let q1 = st
                    .conserved(&r.end.pos, &r.end.p, r.end.sheet)
                    .carter
                    .unwrap();
                (q1 - q0).abs() / q0.abs().max(1.0)
            })
            .collect();
        d.sort_by(f64::total_cmp);
        let steps: usize = res.iter().map(|r| r.steps).sum();
        println!(
            "| {tol:e} | {:.2e} | {:.2e} | {:.0} | {:.0} |",
            d[500],
            d[999],
            steps as f64 / 1000.0,
            1000.0 / dt
        );
    }
}
