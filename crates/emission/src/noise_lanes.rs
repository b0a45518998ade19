//! Eight points of periodic fBm at once (AVX2), bit for bit the f32 reference
//! [`Perlin::fbm_periodic_x_f32`].
//!
//! The re-shade of an animation frame (`reshade`) evaluates nothing but the disk's
//! turbulence at cached sample points, so the noise is its whole cost. This is the same
//! Perlin 2002 noise as `noise.rs`, written on 8-wide vectors: `floor`, the lattice
//! indices `& 255`, the permutation lookups as 32-bit gathers from the table widened
//! to i32, the gradients with Perlin's own selects (`u = h < 8 ? x : y`,
//! `v = h < 4 ? y : h ∈ {12, 14} ? x : z`, signs from bits 0 and 1 — the same values
//! as the `GRADIENTS` table, with the zero component's `+ 0` exact), the quintic fade
//! and the lerps in the reference's order, no fused multiply-add. So every lane equals
//! the scalar f32 function exactly (tested), and a render farm with and without AVX2
//! makes identical frames: without AVX2 the scalar f32 reference runs instead.

use crate::noise::{Perlin, OCTAVE_OFFSET};

/// Points per call.
pub const LANES: usize = 8;

/// The sum of octaves [`LaneNoise`] evaluates: the arguments of
/// [`Perlin::fbm_periodic_x_f32`] after the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fbm {
    /// Period of x in lattice cells at the first octave.
    pub period: i32,
    pub octaves: u32,
    /// Frequency ratio of successive octaves.
    pub lacunarity: f32,
    /// Amplitude ratio of successive octaves.
    pub gain: f32,
}

/// The permutation widened for gathers, and whether the CPU can run the vector code.
#[derive(Clone, Debug)]
pub struct LaneNoise {
    perlin: Perlin,
    perm: [i32; 256],
    avx2: bool,
}

impl LaneNoise {
    pub fn new(perlin: &Perlin) -> LaneNoise {
        let mut perm = [0i32; 256];
        for (d, s) in perm.iter_mut().zip(perlin.permutation()) {
            *d = *s as i32;
        }
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        LaneNoise {
            perlin: perlin.clone(),
            perm,
            avx2,
        }
    }

    /// The field these lanes evaluate (its f64 and f32 references).
    pub fn perlin(&self) -> &Perlin {
        &self.perlin
    }

    /// Whether the vector path runs on this CPU.
    pub fn vectorised(&self) -> bool {
        self.avx2
    }

    /// `fbm_periodic_x_f32` of the points `(x[i], y[i], z[i])`.
    pub fn fbm_periodic_x(&self, p: &[[f32; LANES]; 3], fbm: Fbm) -> [f32; LANES] {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected at run time.
            return unsafe { self.fbm_avx2(p, fbm) };
        }
        self.fbm_scalar(p, fbm)
    }

    /// The f32 reference, lane by lane.
    pub fn fbm_scalar(&self, p: &[[f32; LANES]; 3], fbm: Fbm) -> [f32; LANES] {
        let mut out = [0.0f32; LANES];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.perlin.fbm_periodic_x_f32(
                [p[0][i], p[1][i], p[2][i]],
                fbm.period,
                fbm.octaves,
                fbm.lacunarity,
                fbm.gain,
            );
        }
        out
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fbm_avx2(&self, p: &[[f32; LANES]; 3], fbm: Fbm) -> [f32; LANES] {
        use std::arch::x86_64::*;
        let Fbm {
            period,
            octaves,
            lacunarity,
            gain,
        } = fbm;
        let px = _mm256_loadu_ps(p[0].as_ptr());
        let py = _mm256_loadu_ps(p[1].as_ptr());
        let pz = _mm256_loadu_ps(p[2].as_ptr());
        let mut sum = _mm256_setzero_ps();
        let mut norm: f32 = 0.0;
        let mut amp: f32 = 1.0;
        let mut freq: f32 = 1.0;
        let base = self.perm.as_ptr();
        let m255 = _mm256_set1_epi32(255);
        let one_i = _mm256_set1_epi32(1);
        let one = _mm256_set1_ps(1.0);
        let sign = _mm256_set1_ps(-0.0);
        let gather = |idx: __m256i| _mm256_i32gather_epi32::<4>(base, _mm256_and_si256(idx, m255));
        let fade = |t: __m256| {
            // t*t*t*(t*(t*6 − 15) + 10)
            let inner = _mm256_add_ps(
                _mm256_mul_ps(
                    t,
                    _mm256_sub_ps(_mm256_mul_ps(t, _mm256_set1_ps(6.0)), _mm256_set1_ps(15.0)),
                ),
                _mm256_set1_ps(10.0),
            );
            _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(t, t), t), inner)
        };
        let lerp = |t: __m256, a: __m256, b: __m256| {
            _mm256_add_ps(a, _mm256_mul_ps(t, _mm256_sub_ps(b, a)))
        };
        let grad = |h: __m256i, x: __m256, y: __m256, z: __m256| {
            let h = _mm256_and_si256(h, _mm256_set1_epi32(15));
            let lt8 = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(8), h));
            let lt4 = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(4), h));
            let is12or14 = _mm256_castsi256_ps(_mm256_or_si256(
                _mm256_cmpeq_epi32(h, _mm256_set1_epi32(12)),
                _mm256_cmpeq_epi32(h, _mm256_set1_epi32(14)),
            ));
            let u = _mm256_blendv_ps(y, x, lt8);
            let v = _mm256_blendv_ps(_mm256_blendv_ps(z, x, is12or14), y, lt4);
            let b1 = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(h, one_i), one_i));
            let two = _mm256_set1_epi32(2);
            let b2 = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(h, two), two));
            let u = _mm256_xor_ps(u, _mm256_and_ps(b1, sign));
            let v = _mm256_xor_ps(v, _mm256_and_ps(b2, sign));
            _mm256_add_ps(u, v)
        };
        for i in 0..octaves {
            let s = i as f32;
            let f = _mm256_set1_ps(freq);
            let qx = _mm256_add_ps(_mm256_mul_ps(px, f), _mm256_set1_ps(s * OCTAVE_OFFSET[0]));
            let qy = _mm256_add_ps(_mm256_mul_ps(py, f), _mm256_set1_ps(s * OCTAVE_OFFSET[1]));
            let qz = _mm256_add_ps(_mm256_mul_ps(pz, f), _mm256_set1_ps(s * OCTAVE_OFFSET[2]));
            // In f64 so large periods × frequencies round to the right integer (as the reference).
            let octave_period = ((period as f64 * freq as f64).round() as i64).max(1);
            let fx0 = _mm256_floor_ps(qx);
            let fy0 = _mm256_floor_ps(qy);
            let fz0 = _mm256_floor_ps(qz);
            let (x, y, z) = (
                _mm256_sub_ps(qx, fx0),
                _mm256_sub_ps(qy, fy0),
                _mm256_sub_ps(qz, fz0),
            );
            // x lattice index modulo the period (rem_euclid), in exact integer arithmetic.
            let ix = _mm256_cvttps_epi32(fx0);
            let x0 = if octave_period < (1 << 24) {
                let per = _mm256_set1_ps(octave_period as f32);
                let q = _mm256_floor_ps(_mm256_div_ps(fx0, per));
                let mut r = _mm256_sub_epi32(
                    ix,
                    _mm256_mullo_epi32(
                        _mm256_cvttps_epi32(q),
                        _mm256_set1_epi32(octave_period as i32),
                    ),
                );
                // Rounding of the quotient can leave r one period off: fix it up.
                let per_i = _mm256_set1_epi32(octave_period as i32);
                let neg = _mm256_cmpgt_epi32(_mm256_setzero_si256(), r);
                r = _mm256_add_epi32(r, _mm256_and_si256(neg, per_i));
                let big = _mm256_cmpgt_epi32(r, _mm256_sub_epi32(per_i, one_i));
                _mm256_sub_epi32(r, _mm256_and_si256(big, per_i))
            } else {
                let mut lanes = [0i32; LANES];
                _mm256_storeu_si256(lanes.as_mut_ptr() as *mut __m256i, ix);
                for l in lanes.iter_mut() {
                    *l = (*l as i64).rem_euclid(octave_period) as i32;
                }
                _mm256_loadu_si256(lanes.as_ptr() as *const __m256i)
            };
            let x1 = _mm256_add_epi32(x0, one_i);
            let wrap = _mm256_cmpeq_epi32(
                x1,
                _mm256_set1_epi32(octave_period.min(i32::MAX as i64) as i32),
            );
            let x1 = _mm256_andnot_si256(wrap, x1);
            let yi = _mm256_and_si256(_mm256_cvttps_epi32(fy0), m255);
            let zi = _mm256_and_si256(_mm256_cvttps_epi32(fz0), m255);
            let (u, v, w) = (fade(x), fade(y), fade(z));
            let a = _mm256_add_epi32(gather(x0), yi);
            let aa = _mm256_add_epi32(gather(a), zi);
            let ab = _mm256_add_epi32(gather(_mm256_add_epi32(a, one_i)), zi);
            let b = _mm256_add_epi32(gather(x1), yi);
            let ba = _mm256_add_epi32(gather(b), zi);
            let bb = _mm256_add_epi32(gather(_mm256_add_epi32(b, one_i)), zi);
            let (x1f, y1f, z1f) = (
                _mm256_sub_ps(x, one),
                _mm256_sub_ps(y, one),
                _mm256_sub_ps(z, one),
            );
            let n = lerp(
                w,
                lerp(
                    v,
                    lerp(u, grad(gather(aa), x, y, z), grad(gather(ba), x1f, y, z)),
                    lerp(
                        u,
                        grad(gather(ab), x, y1f, z),
                        grad(gather(bb), x1f, y1f, z),
                    ),
                ),
                lerp(
                    v,
                    lerp(
                        u,
                        grad(gather(_mm256_add_epi32(aa, one_i)), x, y, z1f),
                        grad(gather(_mm256_add_epi32(ba, one_i)), x1f, y, z1f),
                    ),
                    lerp(
                        u,
                        grad(gather(_mm256_add_epi32(ab, one_i)), x, y1f, z1f),
                        grad(gather(_mm256_add_epi32(bb, one_i)), x1f, y1f, z1f),
                    ),
                ),
            );
            sum = _mm256_add_ps(sum, _mm256_mul_ps(_mm256_set1_ps(amp), n));
            norm += amp.abs();
            freq *= lacunarity;
            amp *= gain;
        }
        let out = if norm > 0.0 {
            _mm256_div_ps(sum, _mm256_set1_ps(norm))
        } else {
            _mm256_setzero_ps()
        };
        let mut r = [0.0f32; LANES];
        _mm256_storeu_ps(r.as_mut_ptr(), out);
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_equal_the_f32_reference_bit_for_bit() {
        let perlin = Perlin::new(7);
        let lanes = LaneNoise::new(&perlin);
        if !lanes.vectorised() {
            eprintln!("SKIPPED: no AVX2 on this CPU (the scalar reference runs instead)");
        }
        let mut state = 12345u32;
        let mut rnd = || {
            state = state.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        for case in 0..400 {
            let mut p = [[0.0f32; LANES]; 3];
            for l in 0..LANES {
                p[0][l] = rnd() * 48.0 * if case % 7 == 0 { 3.0 } else { 1.0 };
                p[1][l] = (rnd() - 0.3) * 60.0;
                p[2][l] = (rnd() - 0.5) * 8.0;
            }
            let (period, octaves, lac) =
                [(48, 6, 2.0), (24, 5, 3.0), (1, 3, 4.0), (7, 1, 2.0)][case % 4];
            let fbm = Fbm {
                period,
                octaves,
                lacunarity: lac,
                gain: 0.5,
            };
            let a = lanes.fbm_periodic_x(&p, fbm);
            let b = lanes.fbm_scalar(&p, fbm);
            assert_eq!(
                a.map(f32::to_bits),
                b.map(f32::to_bits),
                "case {case}: {p:?}"
            );
        }
    }
}
