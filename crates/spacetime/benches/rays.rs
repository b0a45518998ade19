//! Rays per second per core: a 128 × 128 grid of Kerr rays (a = 0.9, camera at r = 1000,
//! inclination 60°, image plane ±15 M, no disk), at the default tolerance; each ray ends
//! at the horizon or escapes. One thread, so the figure is per core.
//!
//! `cargo bench -p spacetime --bench rays`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::{trace, trace_many, NullObserver, RayState, Spacetime, TraceOptions};

const N: usize = 128;

fn grid_rays(st: &Spacetime, cam: &CameraPlacement) -> Vec<RayState> {
    let mut rays = Vec::with_capacity(N * N);
    for j in 0..N {
        for i in 0..N {
            let alpha = -15.0 + 30.0 * (i as f64 + 0.5) / N as f64;
            let beta = -15.0 + 30.0 * (j as f64 + 0.5) / N as f64;
            rays.push(bardeen_ray(st, cam, alpha, beta).expect("launch"));
        }
    }
    rays
}

fn kerr_grid(c: &mut Criterion) {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = CameraPlacement {
        distance: 1000.0,
        inclination: 60f64.to_radians(),
        azimuth: 0.0,
    };
    let rays = grid_rays(&st, &cam);
    let opts = TraceOptions::default();
    let mut group = c.benchmark_group("kerr_a0.9_i60_r1000_128x128");
    group.sample_size(10);
    group.throughput(Throughput::Elements((N * N) as u64));
    group.bench_function("interleaved_lanes", |b| {
        b.iter(|| {
            let mut obs: Vec<NullObserver> = (0..rays.len()).map(|_| NullObserver).collect();
            trace_many(&st, &rays, &opts, &mut obs)
                .iter()
                .map(|r| r.steps)
                .sum::<usize>()
        })
    });
    group.bench_function("one_ray_at_a_time", |b| {
        b.iter(|| {
            rays.iter()
                .map(|r| trace(&st, *r, &opts, &mut NullObserver).steps)
                .sum::<usize>()
        })
    });
    group.finish();
}

criterion_group!(benches, kerr_grid);
criterion_main!(benches);
