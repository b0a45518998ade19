//! The Novikov–Thorne thin accretion disk: radiated flux and temperature profile.
//!
//! A geometrically thin, optically thick disk of gas on circular equatorial geodesics of
//! a Kerr hole, with zero torque at its inner edge, radiates from each face the flux
//! (Page & Thorne 1974, ApJ 191, 499, eq. 11b; Novikov & Thorne 1973)
//!
//!   F(r) = −Ṁ/(4π e^{ν+ψ+μ}) · Ω_,r/(E − ΩL)² · ∫_{r_in}^r (E − ΩL) L_,r dr,
//!
//! where E, L, Ω are the specific energy, angular momentum and angular velocity of the
//! circular orbit at r, and e^{ν+ψ+μ} = r is the equatorial volume element of Kerr in
//! Page & Thorne's (t, r, z, φ) coordinates. For Kerr the integral has the closed form
//! (Page & Thorne eq. 15n; also Agol & Krolik 2000, ApJ 528, 161, eq. 4 with zero
//! torque), with x = √(r/M), x₀ = √(r_in/M) and x₁, x₂, x₃ the roots of x³ − 3x + 2a = 0,
//!
//!   F = 3Ṁ/(8π M²) · 1/(x⁴ (x³ − 3x + 2a)) · [x − x₀ − (3/2) a ln(x/x₀)
//!        − Σ_i 3(x_i − a)²/(x_i (x_i − x_j)(x_i − x_k)) ln((x − x_i)/(x₀ − x_i))].
//!
//! (Page & Thorne write F = Ṁ f/(4π r) with f = (3/2M) [..]/(x²(x³ − 3x + 2a)); the
//! overall 1/x⁴ = 1/(r x²) collects both.) The roots are x₁ = 2 cos(⅓ arccos a − π/3),
//! x₂ = 2 cos(⅓ arccos a + π/3), x₃ = −2 cos(⅓ arccos a); x₁² is the prograde photon
//! orbit, so x > x₀ > x₁ keeps every logarithm real.
//!
//! Units: G = c = M = 1 and Ṁ = 1, so F is in units of Ṁ c⁶/(G² M²) and r in G M/c².
//! A negative spin describes a retrograde disk (the hole spins against the gas): all
//! formulae hold with signed a. At large r, F → 3Ṁ/(8π r³)(1 − √(r_in/r)), the
//! Newtonian (Shakura & Sunyaev 1973) law, which [`shakura_sunyaev_profile`] offers as a
//! shape on its own (for spacetimes without a Kerr ISCO).
//!
//! The inner edge defaults to the ISCO of Bardeen, Press & Teukolsky 1972 (ApJ 178, 347,
//! eq. 2.21), see [`isco_radius`].

use std::f64::consts::PI;

/// Radius of the innermost stable circular equatorial orbit of Kerr (units of M), from
/// Bardeen, Press & Teukolsky 1972 eq. 2.21:
///
///   r = 3 + Z₂ − sign(a) √((3 − Z₁)(3 + Z₁ + 2Z₂)),
///   Z₁ = 1 + (1 − a²)^{1/3} [(1 + a)^{1/3} + (1 − a)^{1/3}],  Z₂ = √(3a² + Z₁²).
///
/// a > 0 is a prograde orbit, a < 0 a retrograde one (6 for a = 0, 1 for a = 1, 9 for
/// a = −1). Requires |a| ≤ 1; returns NaN otherwise.
pub fn isco_radius(spin: f64) -> f64 {
    if spin.is_nan() || spin.abs() > 1.0 {
        return f64::NAN;
    }
    let a = spin;
    let z1 = 1.0 + (1.0 - a * a).cbrt() * ((1.0 + a).cbrt() + (1.0 - a).cbrt());
    let z2 = (3.0 * a * a + z1 * z1).sqrt();
    // (3 − Z₁) can round to a hair below zero at |a| = 1.
    3.0 + z2 - a.signum() * ((3.0 - z1).max(0.0) * (3.0 + z1 + 2.0 * z2)).sqrt()
}

/// The Newtonian (Shakura & Sunyaev 1973) flux shape r⁻³ (1 − √(r_in/r)), unnormalised:
/// F = 3GMṀ/(8π r³) (1 − √(r_in/r)) with zero torque at r_in, the large-r limit of
/// Page–Thorne. Negative inside r_in (callers clamp or cut there).
pub fn shakura_sunyaev_shape(r: f64, r_in: f64) -> f64 {
    r.powi(-3) * (1.0 - (r_in / r).sqrt())
}

/// Radius of the Shakura–Sunyaev flux maximum:
/// d/dr [r⁻³(1 − √(r_in/r))] = 0 ⇔ 3 = (7/2)√(r_in/r) ⇔ r = 49 r_in/36.
pub fn shakura_sunyaev_peak_radius(r_in: f64) -> f64 {
    49.0 / 36.0 * r_in
}

/// The Shakura–Sunyaev flux F/F_max: 1 at [`shakura_sunyaev_peak_radius`], zero at and
/// inside r_in.
pub fn shakura_sunyaev_flux(r: f64, r_in: f64) -> f64 {
    if r <= r_in {
        0.0
    } else {
        shakura_sunyaev_shape(r, r_in)
            / shakura_sunyaev_shape(shakura_sunyaev_peak_radius(r_in), r_in)
    }
}

/// Shape of the Newtonian (Shakura–Sunyaev) effective temperature,
/// T ∝ [r⁻³ (1 − √(r_in/r))]^{1/4}, normalised to 1 at its peak r = 49 r_in/36; zero
/// inside r_in. Any length unit, as long as r and r_in share it.
pub fn shakura_sunyaev_profile(r: f64, r_in: f64) -> f64 {
    if r.is_nan() || r_in.is_nan() || r <= r_in || r_in <= 0.0 {
        return 0.0;
    }
    shakura_sunyaev_flux(r, r_in).powf(0.25)
}

/// A Novikov–Thorne disk around a Kerr hole of mass M = 1, from `r_in` outwards.
///
/// Construction validates the parameters and caches the roots of x³ − 3x + 2a and the
/// flux maximum, so [`ThinDisk::flux`] costs four logarithms.
#[derive(Clone, Debug, PartialEq)]
pub struct ThinDisk {
    spin: f64,
    r_in: f64,
    /// √r_in.
    x_in: f64,
    /// Roots of x³ − 3x + 2a = 0.
    roots: [f64; 3],
    /// 3(x_i − a)²/(x_i (x_i − x_j)(x_i − x_k)), the weights of the logarithms.
    weights: [f64; 3],
    /// ln(x₀ − x_i), so each flux call takes one logarithm per root.
    log_inner: [f64; 3],
    peak_radius: f64,
    max_flux: f64,
}

impl ThinDisk {
    /// A disk around a hole of spin `spin` (units of M; negative = retrograde disk),
    /// with inner edge `r_in` (units of M), by default the ISCO ([`isco_radius`]).
    ///
    /// Errors if |spin| ≥ 1 (the closed form's roots merge at |a| = 1, and there is no
    /// horizon beyond) or if `r_in` lies inside the ISCO (no stable circular orbits, the
    /// flux would turn negative) or is not finite.
    pub fn new(spin: f64, r_in: Option<f64>) -> Result<Self, String> {
        if spin.is_nan() || spin.abs() >= 1.0 {
            return Err(format!(
                "thin disk spin must satisfy |spin| < 1 (a Kerr black hole), got {spin}; \
                 use shakura_sunyaev_profile for other spacetimes"
            ));
        }
        let isco = isco_radius(spin);
        let r_in = r_in.unwrap_or(isco);
        if !(r_in.is_finite() && r_in >= isco * (1.0 - 1e-12)) {
            return Err(format!(
                "thin disk inner radius must be finite and at least the ISCO \
                 (r_isco = {isco:.6} for spin {spin}), got {r_in}"
            ));
        }
        let a = spin;
        let third = a.acos() / 3.0;
        let roots = [
            2.0 * (third - PI / 3.0).cos(),
            2.0 * (third + PI / 3.0).cos(),
            -2.0 * third.cos(),
        ];
        let x_in = r_in.sqrt();
        let mut weights = [0.0; 3];
        let mut log_inner = [0.0; 3];
        for i in 0..3 {
            let (xi, xj, xk) = (roots[i], roots[(i + 1) % 3], roots[(i + 2) % 3]);
            // For a = 0 the middle root is exactly 0 and its weight 3(x−a)²/x → 3x → 0.
            weights[i] = if xi == 0.0 {
                0.0
            } else {
                3.0 * (xi - a).powi(2) / (xi * (xi - xj) * (xi - xk))
            };
            log_inner[i] = (x_in - xi).ln();
        }
        let mut disk = ThinDisk {
            spin,
            r_in,
            x_in,
            roots,
            weights,
            log_inner,
            peak_radius: r_in,
            max_flux: 0.0,
        };
        (disk.peak_radius, disk.max_flux) = disk.find_peak();
        Ok(disk)
    }

    /// Spin a of the hole (units of M); negative for a retrograde disk.
    pub fn spin(&self) -> f64 {
        self.spin
    }

    /// Inner edge of the disk (units of M).
    pub fn r_in(&self) -> f64 {
        self.r_in
    }

    /// Flux radiated from each face at Boyer–Lindquist radius r, in units of
    /// Ṁ c⁶/(G² M²) with Ṁ = 1 (Page & Thorne eq. 15n). Zero at and inside r_in, never
    /// negative (round-off just outside r_in is clamped).
    pub fn flux(&self, r: f64) -> f64 {
        if !r.is_finite() || r <= self.r_in {
            return 0.0;
        }
        let a = self.spin;
        let x = r.sqrt();
        let mut bracket = x - self.x_in - 1.5 * a * (x / self.x_in).ln();
        for i in 0..3 {
            bracket -= self.weights[i] * ((x - self.roots[i]).ln() - self.log_inner[i]);
        }
        let x4 = r * r;
        let flux = 3.0 / (8.0 * PI) * bracket / (x4 * (x * r - 3.0 * x + 2.0 * a));
        flux.max(0.0)
    }

    /// Effective-temperature shape (F(r)/F_max)^{1/4}: 1 at [`ThinDisk::peak_radius`],
    /// 0 at and inside r_in, dimensionless. Multiply by a peak temperature in kelvin.
    pub fn temperature_profile(&self, r: f64) -> f64 {
        (self.flux(r) / self.max_flux).powf(0.25)
    }

    /// Radius (units of M) where the flux, and so the temperature, peaks
    /// (9.5509 for a = 0 with the ISCO as inner edge).
    pub fn peak_radius(&self) -> f64 {
        self.peak_radius
    }

    /// The flux at [`ThinDisk::peak_radius`], units of Ṁ c⁶/(G² M²).
    pub fn max_flux(&self) -> f64 {
        self.max_flux
    }

    /// Effective temperature σT⁴ = F in kelvin for a hole of `mass_solar` solar masses
    /// accreting `accretion_rate_kg_per_s`: F is converted with Ṁ c⁶/(G M)².
    pub fn effective_temperature_kelvin(
        &self,
        r: f64,
        mass_solar: f64,
        accretion_rate_kg_per_s: f64,
    ) -> f64 {
        const SPEED_OF_LIGHT: f64 = 299_792_458.0; // m s⁻¹, exact
        const GM_SUN: f64 = 1.327_124_4e20; // m³ s⁻², IAU 2015 nominal
        const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8; // W m⁻² K⁻⁴, CODATA 2018
        let gm = GM_SUN * mass_solar;
        let unit = accretion_rate_kg_per_s * SPEED_OF_LIGHT.powi(6) / (gm * gm); // W m⁻²
        (self.flux(r) * unit / STEFAN_BOLTZMANN).powf(0.25)
    }

    /// Locates the flux maximum: a logarithmic scan of [r_in, 100 r_in] (the peak sits
    /// at 1.3–2 r_in for every spin), then golden-section search in ln r.
    fn find_peak(&self) -> (f64, f64) {
        let samples = 400;
        let (lo_log, hi_log) = (self.r_in.ln(), (100.0 * self.r_in).ln());
        let step = (hi_log - lo_log) / samples as f64;
        let at = |i: usize| (lo_log + step * i as f64).exp();
        let mut best_i = 0;
        let mut best = 0.0;
        for i in 1..=samples {
            let f = self.flux(at(i));
            if f > best {
                best = f;
                best_i = i;
            }
        }
        let lo = lo_log + step * best_i.saturating_sub(1) as f64;
        let hi = lo_log + step * (best_i + 1).min(samples) as f64;
        let g = |u: f64| self.flux(u.exp());
        let u = spacetime::orbits::golden_section_minimum(|u| -g(u), lo, hi);
        let peak = g(u).max(best);
        (u.exp(), peak)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrature::GaussLegendre;
    use num_dual::{Dual64, DualNum};

    /// (E, L, Ω) of the circular equatorial Kerr orbit at r (Bardeen, Press & Teukolsky
    /// 1972 eqs. 2.12–2.13, upper signs, signed a), with their r-derivatives.
    /// Forward-mode dual numbers give exact first derivatives of the orbit functions for
    /// the integral form of the flux, so the check does not lean on finite differences.
    fn orbit(r: f64, a: f64) -> (Dual64, Dual64, Dual64) {
        let c = Dual64::from_re;
        let r = Dual64::from_re(r).derivative();
        let a = c(a);
        let r12 = r.sqrt();
        let r32 = r * r12;
        let root = (r32 - c(3.0) * r12 + c(2.0) * a).sqrt();
        let denom = r.powf(0.75) * root;
        let e = (r32 - c(2.0) * r12 + a) / denom;
        let l = (r * r - c(2.0) * a * r12 + a * a) / denom;
        let omega = c(1.0) / (r32 + a);
        (e, l, omega)
    }

    /// Page & Thorne eq. 11b integrated numerically from the orbit functions.
    fn flux_by_integral(a: f64, r_in: f64, r: f64) -> f64 {
        let integral = GaussLegendre::new(16).integrate_panels(r_in, r, 200, |s| {
            let (e, l, omega) = orbit(s, a);
            (e.re - omega.re * l.re) * l.eps
        });
        let (e, l, omega) = orbit(r, a);
        let redshift = e.re - omega.re * l.re;
        -omega.eps / (redshift * redshift) * integral / (4.0 * PI * r)
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn isco_matches_reference_table() {
        // physics-values.md: prograde / retrograde ISCO and Ω(ISCO).
        let table = [
            (0.0, 6.0, 6.0, 0.068041),
            (0.5, 4.233003, 7.554585, 0.108588),
            (0.9, 2.320883, 8.717352, 0.225442),
            (0.998, 1.236971, 8.994374, 0.421275),
        ];
        for (a, prograde, retrograde, omega) in table {
            assert!((isco_radius(a) - prograde).abs() < 1e-6, "a = {a}");
            assert!((isco_radius(-a) - retrograde).abs() < 1e-6, "a = {a}");
            let r = isco_radius(a);
            assert!((1.0 / (r.powf(1.5) + a) - omega).abs() < 1e-6, "a = {a}");
            // The ISCO is where E(r) is smallest.
            let e = |s: f64| orbit(s, a).0;
            assert!(e(r).eps.abs() < 1e-6, "a = {a}: dE/dr = {}", e(r).eps);
        }
        assert!((isco_radius(1.0) - 1.0).abs() < 1e-12);
        assert!((isco_radius(-1.0) - 9.0).abs() < 1e-12);
        assert!(isco_radius(1.5).is_nan());
    }

    #[test]
    fn schwarzschild_flux_matches_reference_values() {
        let disk = ThinDisk::new(0.0, None).unwrap();
        assert_eq!(disk.r_in(), 6.0);
        assert!(
            relative(disk.flux(9.0), 1.346312e-5) < 1e-6,
            "{}",
            disk.flux(9.0)
        );
        assert!(
            relative(disk.flux(12.0), 1.168421e-5) < 1e-6,
            "{}",
            disk.flux(12.0)
        );
        assert!(
            (disk.peak_radius() - 9.55).abs() < 0.01,
            "{}",
            disk.peak_radius()
        );
        assert!((disk.max_flux() - disk.flux(disk.peak_radius())).abs() < 1e-18);
    }

    #[test]
    fn flux_vanishes_at_inner_edge_and_is_positive_outside() {
        for a in [0.0, 0.5, 0.9, 0.998, 0.9999, -0.5, -0.9, -0.998] {
            let disk = ThinDisk::new(a, None).unwrap();
            let r_in = disk.r_in();
            assert_eq!(disk.flux(r_in), 0.0);
            assert_eq!(disk.flux(0.5 * r_in), 0.0);
            assert_eq!(disk.flux(f64::INFINITY), 0.0);
            assert_eq!(disk.flux(f64::NAN), 0.0);
            // Just outside the edge F grows from zero.
            assert!(disk.flux(r_in * (1.0 + 1e-6)) < 1e-6 * disk.max_flux());
            for i in 1..2000 {
                let r = r_in * (1.0 + 0.01 * i as f64).powi(2);
                let f = disk.flux(r);
                assert!(f > 0.0 && f.is_finite(), "a = {a}, r = {r}: {f}");
                assert!(f <= disk.max_flux() * (1.0 + 1e-12), "a = {a}, r = {r}");
            }
        }
    }

    #[test]
    fn closed_form_matches_page_thorne_integral() {
        for a in [0.0, 0.5, 0.9, 0.998, -0.5, -0.9, -0.998] {
            let disk = ThinDisk::new(a, None).unwrap();
            let r_in = disk.r_in();
            for factor in [1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0] {
                let r = r_in * factor;
                let closed = disk.flux(r);
                let integral = flux_by_integral(a, r_in, r);
                assert!(
                    relative(closed, integral) < 1e-8,
                    "a = {a}, r = {r}: closed {closed:e}, integral {integral:e}"
                );
            }
        }
        // Also with an inner edge outside the ISCO (zero torque there instead).
        let disk = ThinDisk::new(0.9, Some(5.0)).unwrap();
        for r in [5.5, 8.0, 20.0] {
            assert!(relative(disk.flux(r), flux_by_integral(0.9, 5.0, r)) < 1e-8);
        }
    }

    #[test]
    fn luminosity_equals_binding_energy_at_the_inner_edge() {
        // Both faces radiate ∫ 4π r E F dr = Ṁ (1 − E_in) as seen from infinity
        // (Page & Thorne's energy conservation with zero torque at r_in).
        for a in [0.0, 0.9, 0.998, -0.9] {
            let disk = ThinDisk::new(a, None).unwrap();
            let (lo, hi) = (disk.r_in().ln(), (disk.r_in() * 1e8).ln());
            let emitted = GaussLegendre::new(16).integrate_panels(lo, hi, 2000, |u| {
                let r = u.exp();
                4.0 * PI * r * orbit(r, a).0.re * disk.flux(r) * r
            }) + 1.5 / (disk.r_in() * 1e8); // Newtonian tail, ∫ 3/(2r²) dr
            let binding = 1.0 - orbit(disk.r_in(), a).0.re;
            assert!(
                relative(emitted, binding) < 1e-6,
                "a = {a}: {emitted} vs {binding}"
            );
        }
    }

    #[test]
    fn flux_tends_to_newtonian_law_far_out() {
        // F → 3Ṁ/(8π r³)(1 − C/√r): the leading law is Newtonian, while the relativistic
        // zero-torque condition shifts the constant C away from √r_in, so the relative
        // difference from the Shakura–Sunyaev law falls off like 1/√r (≈ 1.5/√r at a = 0).
        for a in [0.0, 0.9, -0.9] {
            let disk = ThinDisk::new(a, None).unwrap();
            for r in [1e4_f64, 1e6, 1e8] {
                let newtonian = 3.0 / (8.0 * PI * r.powi(3)) * (1.0 - (disk.r_in() / r).sqrt());
                let difference = relative(disk.flux(r), newtonian);
                assert!(
                    difference < 3.0 / r.sqrt(),
                    "a = {a}, r = {r}: {difference}"
                );
            }
        }
    }

    #[test]
    fn temperature_profile_peaks_at_one() {
        for a in [0.0, 0.9, -0.9] {
            let disk = ThinDisk::new(a, None).unwrap();
            let peak = disk.peak_radius();
            assert!((disk.temperature_profile(peak) - 1.0).abs() < 1e-12);
            assert!(disk.temperature_profile(peak * 0.99) < 1.0);
            assert!(disk.temperature_profile(peak * 1.01) < 1.0);
            assert_eq!(disk.temperature_profile(disk.r_in()), 0.0);
            // The peak is a stationary point of F.
            let h = 1e-4 * peak;
            let slope = (disk.flux(peak + h) - disk.flux(peak - h)) / (2.0 * h);
            assert!(slope.abs() < 1e-6 * disk.max_flux(), "a = {a}");
        }
        // Spinning up moves the peak inwards.
        let peaks: Vec<f64> = [-0.9, 0.0, 0.5, 0.9, 0.998]
            .iter()
            .map(|&a| ThinDisk::new(a, None).unwrap().peak_radius())
            .collect();
        assert!(peaks.windows(2).all(|w| w[1] < w[0]), "{peaks:?}");
    }

    #[test]
    fn shakura_sunyaev_peaks_at_49_over_36_r_in() {
        for r_in in [1.0, 6.0, 2.5] {
            let expected = 49.0 * r_in / 36.0;
            assert!((shakura_sunyaev_profile(expected, r_in) - 1.0).abs() < 1e-15);
            let best = (1..200_000)
                .map(|i| r_in * (1.0 + i as f64 * 1e-5))
                .max_by(|&p, &q| {
                    shakura_sunyaev_profile(p, r_in).total_cmp(&shakura_sunyaev_profile(q, r_in))
                })
                .unwrap();
            assert!(
                (best - expected).abs() < 1e-4 * r_in,
                "{best} vs {expected}"
            );
            assert_eq!(shakura_sunyaev_profile(r_in, r_in), 0.0);
            assert_eq!(shakura_sunyaev_profile(0.5 * r_in, r_in), 0.0);
            assert!(shakura_sunyaev_profile(1e3 * r_in, r_in) < 1.0);
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(ThinDisk::new(1.0, None).unwrap_err().contains("|spin| < 1"));
        assert!(ThinDisk::new(-1.2, None).is_err());
        assert!(ThinDisk::new(f64::NAN, None).is_err());
        let e = ThinDisk::new(0.0, Some(5.0)).unwrap_err();
        assert!(
            e.contains("at least the ISCO") && e.contains("6.000000"),
            "{e}"
        );
        assert!(ThinDisk::new(0.0, Some(f64::INFINITY)).is_err());
        let disk = ThinDisk::new(0.0, Some(10.0)).unwrap();
        assert_eq!(disk.flux(10.0), 0.0);
        assert!(disk.flux(11.0) > 0.0);
        assert_eq!(disk.spin(), 0.0);
    }

    #[test]
    fn effective_temperature_scales_with_mass_and_accretion_rate() {
        let disk = ThinDisk::new(0.0, None).unwrap();
        let r = disk.peak_radius();
        let t = disk.effective_temperature_kelvin(r, 10.0, 1e15);
        // 10 M_sun at ~1.6e-3 Eddington: a few million kelvin (X-ray binaries).
        assert!(t > 1e6 && t < 1e8, "{t}");
        let heavier = disk.effective_temperature_kelvin(r, 40.0, 1e15);
        assert!(relative(heavier, t / 2.0) < 1e-12);
        let faster = disk.effective_temperature_kelvin(r, 10.0, 16e15);
        assert!(relative(faster, 2.0 * t) < 1e-12);
    }
}
