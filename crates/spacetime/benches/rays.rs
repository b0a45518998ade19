//! Rays per second per core: a 128 × 128 grid of Kerr rays (a = 0.9, camera at r = 1000,
//! inclination 60°, image plane ±15 M, no disk), at the default tolerance.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::{trace, NullObserver, Spacetime, TraceOptions};

const N: usize = 128;

fn grid(st: &Spacetime, cam: &CameraPlacement, n: usize) -> usize {
    let opts = TraceOptions::default();
    let mut steps = 0;
    for j in 0..n {
        for i in 0..n {
            let alpha = -15.0 + 30.0 * (i as f64 + 0.5) / n as f64;
            let beta = -15.0 + 30.0 * (j as f64 + 0.5) / n as f64;
            let ray = bardeen_ray(st, cam, alpha, beta).expect("launch");
            steps += trace(st, ray, &opts, &mut NullObserver).steps;
        }
    }
    steps
}

fn kerr_grid(c: &mut Criterion) {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = CameraPlacement {
        distance: 1000.0,
        inclination: 60f64.to_radians(),
        azimuth: 0.0,
    };
    let mut group = c.benchmark_group("kerr_a0.9_i60_r1000");
    group.sample_size(10);
    group.throughput(Throughput::Elements((N * N) as u64));
    group.bench_function("128x128_rays_one_core", |b| b.iter(|| grid(&st, &cam, N)));
    group.finish();
}

criterion_group!(benches, kerr_grid);
criterion_main!(benches);
