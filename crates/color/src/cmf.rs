//! CIE 1931 2° colour-matching functions: the official table (linearly interpolated) and
//! the Wyman–Sloan–Shirley multi-lobe analytic fit.

use crate::cie1931::CIE_1931_2DEG;

/// First wavelength of [`CIE_1931_2DEG`], nm.
pub const LAMBDA_MIN_NM: f64 = 360.0;
/// Last wavelength of [`CIE_1931_2DEG`], nm.
pub const LAMBDA_MAX_NM: f64 = 830.0;
/// Spacing of [`CIE_1931_2DEG`], nm.
pub const TABLE_STEP_NM: f64 = 1.0;

/// CIE 1931 2° (x̄, ȳ, z̄) at `lambda_nm`, linearly interpolated in the 1 nm table;
/// zero outside 360–830 nm.
pub fn cmf_table(lambda_nm: f64) -> [f64; 3] {
    if !(LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&lambda_nm) {
        return [0.0; 3];
    }
    let s = (lambda_nm - LAMBDA_MIN_NM) / TABLE_STEP_NM;
    let i = (s.floor() as usize).min(CIE_1931_2DEG.len() - 2);
    let f = s - i as f64;
    let (a, b) = (&CIE_1931_2DEG[i], &CIE_1931_2DEG[i + 1]);
    [
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
        a[3] + f * (b[3] - a[3]),
    ]
}

/// Piecewise Gaussian g(λ; μ, σ₁, σ₂) = exp(−½ (λ − μ)² / σ²), σ = σ₁ for λ < μ, else σ₂.
#[inline]
fn lobe(lambda: f64, mu: f64, sigma_lo: f64, sigma_hi: f64) -> f64 {
    let t = (lambda - mu) / if lambda < mu { sigma_lo } else { sigma_hi };
    (-0.5 * t * t).exp()
}

/// Wyman, Sloan & Shirley, "Simple Analytic Approximations to the CIE XYZ Color
/// Matching Functions", JCGT 2(2), 2013 — the multi-lobe piecewise-Gaussian fit (their
/// eq. 2) to the CIE 1931 2° observer:
///
/// ```text
/// x̄ = 1.056 g(λ; 599.8, 37.9, 31.0) + 0.362 g(λ; 442.0, 16.0, 26.7) − 0.065 g(λ; 501.1, 20.4, 26.2)
/// ȳ = 0.821 g(λ; 568.8, 46.9, 40.5) + 0.286 g(λ; 530.9, 16.3, 31.1)
/// z̄ = 1.217 g(λ; 437.0, 11.8, 36.0) + 0.681 g(λ; 459.0, 26.0, 13.8)
/// ```
///
/// λ in nm. Defined for all λ (it decays smoothly instead of stopping at 360/830 nm).
/// Accuracy against the 1 nm table (measured in the tests): max |Δ| = 0.0148 for x̄ (at
/// 631 nm), 0.0076 for ȳ (528 nm), 0.0238 for z̄ (425 nm) (peaks ≈ 1.06, 1, 1.78);
/// Planckian chromaticity within max(|Δx|, |Δy|) = 1.03e-3 at 3000 K, < 1e-3 above
/// ≈ 3030 K, < 2e-4 above 6000 K; ≈ 1e-2 at 1000 K.
pub fn cmf_wss(lambda_nm: f64) -> [f64; 3] {
    let l = lambda_nm;
    let x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
        - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    [x, y, z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_shape_and_known_rows() {
        assert_eq!(CIE_1931_2DEG.len(), 471);
        for (i, row) in CIE_1931_2DEG.iter().enumerate() {
            assert_eq!(row[0], LAMBDA_MIN_NM + i as f64);
            assert!(row[1] >= 0.0 && row[2] >= 0.0 && row[3] >= 0.0);
        }
        // Well-known CIE 1931 5 nm values.
        assert_eq!(cmf_table(555.0), [0.5120501, 1.0, 0.005749999]);
        assert_eq!(cmf_table(600.0), [1.0622, 0.631, 0.0008]);
        assert_eq!(cmf_table(450.0), [0.33620, 0.038, 1.77211]);
        // ȳ peaks at 555 nm with value 1.
        let peak = CIE_1931_2DEG
            .iter()
            .max_by(|a, b| a[2].total_cmp(&b[2]))
            .unwrap();
        assert_eq!(peak[0], 555.0);
    }

    #[test]
    fn table_interpolation_and_range() {
        assert_eq!(cmf_table(359.9), [0.0; 3]);
        assert_eq!(cmf_table(830.1), [0.0; 3]);
        assert_eq!(cmf_table(f64::NAN), [0.0; 3]);
        let a = cmf_table(500.0);
        let b = cmf_table(501.0);
        let m = cmf_table(500.5);
        for k in 0..3 {
            assert!((m[k] - 0.5 * (a[k] + b[k])).abs() < 1e-15);
        }
        assert_eq!(cmf_table(830.0)[1], 4.5181e-07);
    }

    #[test]
    fn wss_fit_matches_table() {
        let mut max = [0.0f64; 3];
        for row in CIE_1931_2DEG.iter() {
            let f = cmf_wss(row[0]);
            for k in 0..3 {
                max[k] = max[k].max((f[k] - row[k + 1]).abs());
            }
        }
        // Measured 0.0148, 0.0076, 0.0238 (see cmf_wss docs).
        assert!(max[0] < 0.016, "x̄ max |Δ| = {}", max[0]);
        assert!(max[1] < 0.008, "ȳ max |Δ| = {}", max[1]);
        assert!(max[2] < 0.025, "z̄ max |Δ| = {}", max[2]);
    }
}
