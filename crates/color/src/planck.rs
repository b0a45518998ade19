//! Planck's law in SI units (CODATA 2018 values, which are exact since the 2019 SI).

/// Planck constant h, J s (exact).
pub const PLANCK_H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum c, m s⁻¹ (exact).
pub const SPEED_OF_LIGHT_C: f64 = 299_792_458.0;
/// Boltzmann constant k_B, J K⁻¹ (exact).
pub const BOLTZMANN_K: f64 = 1.380_649e-23;
/// Stefan–Boltzmann constant σ = 2π⁵k⁴ / (15 h³ c²), W m⁻² K⁻⁴ (CODATA 2018:
/// 5.670374419e-8; exact to the digits shown).
pub const STEFAN_BOLTZMANN_SIGMA: f64 = 5.670_374_419e-8;
/// First radiation constant for spectral radiance, c₁L = 2 h c², W m² sr⁻¹.
pub const C1L: f64 = 2.0 * PLANCK_H * SPEED_OF_LIGHT_C * SPEED_OF_LIGHT_C;
/// Second radiation constant c₂ = h c / k_B, m K.
pub const C2: f64 = PLANCK_H * SPEED_OF_LIGHT_C / BOLTZMANN_K;

/// Planck's law, spectral radiance per unit wavelength:
///
/// B_λ(λ, T) = 2 h c² / λ⁵ · 1 / (exp(h c / (λ k_B T)) − 1)      [W sr⁻¹ m⁻³]
///
/// `lambda_m` in metres, `temperature_k` in kelvin. Uses `exp_m1`, so the
/// Rayleigh–Jeans limit (λT ≫ c₂) is accurate; underflows to 0 for λT ≪ c₂. Returns 0
/// for non-positive λ or T.
#[inline]
pub fn planck_radiance(lambda_m: f64, temperature_k: f64) -> f64 {
    if !(lambda_m > 0.0 && temperature_k > 0.0) {
        return 0.0;
    }
    let l5 = lambda_m * lambda_m * lambda_m * lambda_m * lambda_m;
    C1L / (l5 * (C2 / (lambda_m * temperature_k)).exp_m1())
}

/// [`planck_radiance`] with the wavelength in nanometres; the result is still
/// W sr⁻¹ m⁻³ (per metre of wavelength).
#[inline]
pub fn planck_radiance_nm(lambda_nm: f64, temperature_k: f64) -> f64 {
    planck_radiance(lambda_nm * 1e-9, temperature_k)
}

/// Total (bolometric) radiance of a blackbody, ∫₀^∞ B_λ dλ = σ T⁴ / π  [W sr⁻¹ m⁻²].
#[inline]
pub fn total_radiance(temperature_k: f64) -> f64 {
    let t2 = temperature_k * temperature_k;
    STEFAN_BOLTZMANN_SIGMA * t2 * t2 / std::f64::consts::PI
}

/// Wien's displacement law: wavelength of the peak of B_λ, λ_max = b / T with
/// b = 2.897771955e-3 m K (CODATA 2018).
#[inline]
pub fn wien_peak_m(temperature_k: f64) -> f64 {
    2.897_771_955e-3 / temperature_k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_value_500nm_5778k() {
        let b = planck_radiance(500e-9, 5778.0);
        assert!((b / 2.637567e13 - 1.0).abs() < 2e-7, "B = {b:e}");
        assert!((planck_radiance_nm(500.0, 5778.0) / b - 1.0).abs() < 1e-15);
    }

    #[test]
    fn stefan_boltzmann_consistent_with_constants() {
        let pi = std::f64::consts::PI;
        let sigma = 2.0 * pi.powi(5) * BOLTZMANN_K.powi(4)
            / (15.0 * PLANCK_H.powi(3) * SPEED_OF_LIGHT_C.powi(2));
        assert!((sigma / STEFAN_BOLTZMANN_SIGMA - 1.0).abs() < 1e-9);
    }

    #[test]
    fn integral_is_sigma_t4_over_pi() {
        // ∫ B_λ dλ in x = c₂/(λT): integrate in ln λ with a fine midpoint rule.
        for &t in &[300.0, 5778.0, 1e5] {
            let (a, b) = ((1e-9f64).ln(), (1.0f64).ln());
            let n = 200_000;
            let h = (b - a) / n as f64;
            let sum: f64 = (0..n)
                .map(|i| {
                    let l = (a + (i as f64 + 0.5) * h).exp();
                    planck_radiance(l, t) * l
                })
                .sum::<f64>()
                * h;
            assert!((sum / total_radiance(t) - 1.0).abs() < 1e-6, "T = {t}");
        }
    }

    #[test]
    fn wien_peak_is_maximum() {
        let t = 5778.0;
        let lp = wien_peak_m(t);
        let b0 = planck_radiance(lp, t);
        assert!(b0 > planck_radiance(lp * 1.001, t));
        assert!(b0 > planck_radiance(lp * 0.999, t));
    }

    #[test]
    fn limits() {
        assert_eq!(planck_radiance(500e-9, 0.0), 0.0);
        assert_eq!(planck_radiance(0.0, 5000.0), 0.0);
        assert_eq!(planck_radiance(360e-9, 10.0), 0.0); // underflow, not NaN
                                                        // Rayleigh–Jeans: B → 2 c k T / λ⁴ for λT ≫ c₂.
        let (l, t) = (1.0f64, 1e4);
        let rj = 2.0 * SPEED_OF_LIGHT_C * BOLTZMANN_K * t / l.powi(4);
        assert!((planck_radiance(l, t) / rj - 1.0).abs() < 1e-6);
    }
}
