//! The two cross-faded copies of the disk's turbulence, so that a pattern turning with
//! the gas never winds up (see [`Crossfade`]).

use scene::CrossfadeBlend;

/// Rotation and the two cross-faded noise copies.
///
/// Copy 1 runs on the clock t₁ = t − floor(kt)/k and copy 2 on t₂ = t − (floor(kt − ½) + ½)/k,
/// both in [0, 1/k): each jumps back by 1/k once a period, copy 1 where frac(kt) = 0 and
/// copy 2 where frac(kt) = ½, exactly where its weight is zero, so neither pattern winds up
/// by more than 1/k of rotation and no jump is seen. The weights (`disk.crossfade_blend =
/// "equal-power"`, the default) are w₁ = sin(π frac(kt)) and w₂ = |cos(π frac(kt))|: for two
/// uncorrelated fields of variance σ² the blend w₁N₁ + w₂N₂ has variance (w₁² + w₂²)σ² = σ²
/// at every t, so the turbulence's contrast does not pulse. The seed's `"linear"` blend,
/// w₁ = sin², w₂ = cos² (summing to one, so the variance dips to σ²/2 at mid-fade: a pulse
/// of the contrast at rate 2k) with copy 2 on t − floor(kt − ½)/k (in [½/k, 3/(2k))), is
/// kept bit for bit for comparison.
#[derive(Clone, Copy, Debug)]
pub struct Crossfade {
    /// Weight and pattern time of each copy.
    pub copies: [(f64, f64); 2],
}

impl Crossfade {
    pub(super) fn new(t: f64, k: f64, rotate: bool, blend: CrossfadeBlend) -> Self {
        if !rotate {
            return Crossfade {
                copies: [(1.0, 0.0), (0.0, 0.0)],
            };
        }
        let kt = k * t;
        let frac = kt - kt.floor();
        let phase = std::f64::consts::PI * frac;
        let t1 = t - kt.floor() / k;
        match blend {
            CrossfadeBlend::EqualPower => Crossfade {
                copies: [
                    (phase.sin(), t1),
                    (phase.cos().abs(), t - ((kt - 0.5).floor() + 0.5) / k),
                ],
            },
            CrossfadeBlend::Linear => {
                let w1 = phase.sin().powi(2);
                Crossfade {
                    copies: [(w1, t1), (1.0 - w1, t - (kt - 0.5).floor() / k)],
                }
            }
        }
    }

    /// The largest w₁ + w₂ at any time: √2 at mid-fade for the equal-power blend, 1 for
    /// the linear one (and without rotation). |Σ w N| ≤ this × max |N| bounds the
    /// turbulence at every time, light-travel time included.
    pub(super) fn max_weight_sum(rotate: bool, blend: CrossfadeBlend) -> f64 {
        if rotate && blend == CrossfadeBlend::EqualPower {
            std::f64::consts::SQRT_2
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emitters::VolumeDisk;
    use scene::Scene;

    /// The disk of `disk-turning`'s kind (noise on) in Kerr a = 0.9, with `blend`.
    fn disk(blend: CrossfadeBlend) -> VolumeDisk {
        let mut scene = Scene::default();
        scene.disk.crossfade_blend = blend;
        scene.disk.noise.octaves = 6;
        scene.disk.noise.scale_r = 6.0;
        scene.disk.noise.cells_phi = 48;
        let st = scene.build_spacetime().unwrap();
        VolumeDisk::new(&scene, &st).0
    }

    /// Standard deviation of the blended noise Σ w N = ln(turbulence)/contrast over a
    /// fixed set of 6000 points in the disk, at t.
    fn blended_sigma(disk: &VolumeDisk, t: f64) -> f64 {
        let nf = disk.noise.as_ref().unwrap();
        let fade = Crossfade::new(t, disk.crossfade_rate, true, disk.crossfade_blend);
        let (mut s1, mut s2, n) = (0.0, 0.0, 6000);
        for i in 0..n {
            // A low-discrepancy spread over r in [3, 20], all azimuths, |z| < H.
            let (a, b, c) = (
                (i as f64 * 0.618_034) % 1.0,
                (i as f64 * 0.754_877_7) % 1.0,
                (i as f64 * 0.569_840_3) % 1.0,
            );
            let r = 3.0 * (20.0f64 / 3.0).powf(a);
            let phi = std::f64::consts::TAU * b;
            let z = (2.0 * c - 1.0) * disk.height(r);
            let omega = 1.0 / (r.powf(1.5) + 0.9);
            let v = disk.turbulence(r, phi, z, omega, &fade).ln() / nf.contrast;
            s1 += v;
            s2 += v * v;
        }
        let mean = s1 / n as f64;
        (s2 / n as f64 - mean * mean).sqrt()
    }

    /// (min, max) of the blended noise's standard deviation over one period 1/k.
    fn spread(blend: CrossfadeBlend) -> (f64, f64) {
        let d = disk(blend);
        let period = 1.0 / d.crossfade_rate;
        let sigmas: Vec<f64> = (0..32)
            .map(|j| blended_sigma(&d, 100.0 * period + period * j as f64 / 32.0))
            .collect();
        let min = sigmas.iter().cloned().fold(f64::MAX, f64::min);
        let max = sigmas.iter().cloned().fold(0.0, f64::max);
        (min, max)
    }

    #[test]
    fn equal_power_blend_keeps_the_contrast_constant_over_a_period() {
        let (min, max) = spread(CrossfadeBlend::EqualPower);
        eprintln!(
            "equal-power: σ from {min:.4} to {max:.4} ({:.1} %)",
            100.0 * (max / min - 1.0)
        );
        assert!(max / min - 1.0 < 0.05, "σ from {min} to {max}");
        // The seed's linear blend dips to ≈ 1/√2 of it at mid-fade.
        let (lmin, lmax) = spread(CrossfadeBlend::Linear);
        eprintln!(
            "linear: σ from {lmin:.4} to {lmax:.4} ({:.1} %)",
            100.0 * (lmax / lmin - 1.0)
        );
        assert!(lmax / lmin > 1.25, "σ from {lmin} to {lmax}");
        assert!((lmin / min - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.06);
    }

    #[test]
    fn weights_and_clocks() {
        let k = 0.05;
        for blend in [CrossfadeBlend::EqualPower, CrossfadeBlend::Linear] {
            let mut last = Crossfade::new(-7.3, k, true, blend);
            for i in 1..=4000 {
                let t = 60.0 * i as f64 / 4000.0 - 7.3;
                let f = Crossfade::new(t, k, true, blend);
                let [(w1, t1), (w2, t2)] = f.copies;
                match blend {
                    CrossfadeBlend::EqualPower => {
                        assert!((w1 * w1 + w2 * w2 - 1.0).abs() < 1e-12);
                        assert!((0.0..1.0 / k + 1e-9).contains(&t1), "{t1}");
                        assert!((0.0..1.0 / k + 1e-9).contains(&t2), "{t2}");
                    }
                    CrossfadeBlend::Linear => {
                        assert!((w1 + w2 - 1.0).abs() < 1e-12);
                        assert!((0.5 / k - 1e-9..1.5 / k + 1e-9).contains(&t2), "{t2}");
                    }
                }
                assert!(w1 >= 0.0 && w2 >= 0.0);
                // A clock only jumps where its copy's weight is zero.
                for c in 0..2 {
                    let (w, clock) = f.copies[c];
                    if (clock - last.copies[c].1).abs() > 1.0 {
                        assert!(w < 0.01 && last.copies[c].0 < 0.01, "copy {c} at t = {t}");
                    }
                }
                last = f;
            }
        }
    }
}
