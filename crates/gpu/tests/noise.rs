//! The shader's Perlin noise against the CPU's (emission::noise), at the coordinates the
//! disk uses: the f32 reference must agree to rounding, the f64 one to ~10⁻⁵.

mod common;
use emission::noise::Perlin;

#[test]
fn shader_noise_matches_the_cpu() {
    let Some(gpu) = common::gpu() else { return };
    let perlin = Perlin::new(7);
    let mut state = 12345u32;
    let mut next = || emission::noise::pcg32_next(&mut state) as f32 / u32::MAX as f32;
    for (period, octaves, range) in [(48, 6, 48.0f32), (160, 8, 160.0), (7, 3, 7.0)] {
        let points: Vec<[f32; 4]> = (0..4096)
            .map(|_| {
                [
                    next() * range,
                    next() * 90.0 - 10.0,
                    next() * 6.0 - 3.0,
                    period as f32,
                ]
            })
            .collect();
        let got = gpu::probe::fbm_periodic_x(
            &gpu,
            &perlin.permutation_packed_u32(),
            &points,
            octaves,
            2.0,
            0.5,
        )
        .expect("probe");
        let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
        for (p, g) in points.iter().zip(&got) {
            let r32 = perlin.fbm_periodic_x_f32([p[0], p[1], p[2]], period, octaves, 2.0, 0.5);
            let r64 = perlin.fbm_periodic_x(
                [p[0] as f64, p[1] as f64, p[2] as f64],
                period,
                octaves,
                2.0,
                0.5,
            );
            worst32 = worst32.max((*g as f64 - r32 as f64).abs());
            worst64 = worst64.max((*g as f64 - r64).abs());
        }
        eprintln!("period {period}, {octaves} octaves: |GPU − CPU f32| ≤ {worst32:.2e}, |GPU − CPU f64| ≤ {worst64:.2e}");
        assert!(worst32 < 1e-5, "f32 reference: {worst32}");
        assert!(worst64 < 1e-4, "f64: {worst64}");
    }
}
