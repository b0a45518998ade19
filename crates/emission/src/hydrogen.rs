//! Hydrogen-atom orbitals: the flat-space volume test of the renderer.
//!
//! The emitter is the probability density |ψ_nlm(r, θ, φ)|² of the non-relativistic
//! hydrogen atom, with lengths in units of the Bohr radius a₀ (the renderer scales it to
//! scene units) and densities in a₀⁻³. Because the density is known in closed form and
//! integrates to exactly 1, a flat-space render of it checks the volume integrator
//! (emission, absorption, step control) without any curved-spacetime physics in the way.
//!
//! # Formulae and conventions
//!
//! ψ_nlm = R_nl(r) Y_lm(θ, φ) with (e.g. Griffiths, *Introduction to Quantum Mechanics*,
//! eq. 4.89; Bethe & Salpeter 1957, §3)
//!
//!   R_nl(r) = √[(2/n)³ (n−l−1)! / (2n (n+l)!)] e^{−ρ/2} ρ^l L^{(2l+1)}_{n−l−1}(ρ),
//!   ρ = 2r/n,
//!
//! where L^{(α)}_k is the generalised (associated) Laguerre polynomial in the **modern
//! convention** (Abramowitz & Stegun 22.2.12, DLMF 18.5.12): L^{(α)}_k(0) = C(k+α, k),
//! no extra n! factors. With that convention the normalisation above gives ∫|ψ|² d³x = 1
//! (older texts, e.g. Schiff, use L with an extra (n+l)! factor and a different prefactor).
//! L is evaluated with the three-term recurrence (A&S 22.7.12)
//!
//!   (k+1) L_{k+1} = (2k+1+α−x) L_k − (k+α) L_{k−1},  L_0 = 1,  L_1 = 1+α−x,
//!
//! which is stable in the forward direction for the small orders used here.
//!
//! Y_lm = K_lm P_l^m(cos θ) e^{imφ} for m ≥ 0, K_lm = √[(2l+1)/(4π) (l−m)!/(l+m)!],
//! Y_{l,−m} = (−1)^m Y*_lm. The associated Legendre function **includes the
//! Condon–Shortley phase** (−1)^m, P_m^m(x) = (−1)^m (2m−1)!! (1−x²)^{m/2} (A&S 8.6.18
//! differs by this sign; DLMF 14.7.10 and most physics texts agree with ours), and is
//! raised in l with the standard stable recurrence (Numerical Recipes §6.7)
//!
//!   (l−m) P_l^m = (2l−1) x P_{l−1}^m − (l+m−1) P_{l−2}^m,  P_{m+1}^m = (2m+1) x P_m^m.
//!
//! # Complex and real orbitals
//!
//! The complex eigenstates have |Y_lm|² independent of φ: every |m| gives a solid of
//! revolution about z (a torus for 3d with m = ±2). The textbook lobes (d_xy, d_x²−y²,
//! p_x, …) are the *real* orbitals, the combinations
//!
//!   m > 0: √2 (−1)^m Re Y_l|m| = √2 K P_l^|m|(cos θ) (−1)^m cos(|m|φ),
//!   m < 0: √2 (−1)^m Im Y_l|m| = √2 K P_l^|m|(cos θ) (−1)^m sin(|m|φ),
//!   m = 0: Y_l0,
//!
//! whose (−1)^m cancels the Condon–Shortley phase so that, e.g., the real 2p with m = +1
//! is +√(3/4π) x/r (positive lobe on +x). [`OrbitalKind`] selects between them; both are
//! normalised, and the mean of the real densities for +m and −m equals the complex one.
//!
//! Limits: 1 ≤ n ≤ 12 (the normalisation uses factorials up to 23!, and higher shells are
//! too large to be a useful test scene), 0 ≤ l < n, |m| ≤ l.

use crate::quadrature::GaussLegendre;
use std::f64::consts::PI;

/// Largest principal quantum number accepted by [`Orbital::new`].
pub const MAX_PRINCIPAL: u32 = 12;

/// Fraction of the probability that [`Orbital::extent`] encloses.
pub const EXTENT_FRACTION: f64 = 0.999;

/// Which angular functions to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OrbitalKind {
    /// Complex eigenstates Y_lm ∝ e^{imφ}: |ψ|² is axially symmetric about z.
    Complex,
    /// Real orbitals (cos(mφ) for m > 0, sin(|m|φ) for m < 0): the textbook lobes.
    Real,
}

/// One hydrogen orbital |n, l, m⟩, lengths in Bohr radii.
///
/// Construct with [`Orbital::new`], which validates the quantum numbers and precomputes
/// the normalisation, the bounding radius and the peak density once, so that
/// [`Orbital::density`] (called per volume sample) is a few dozen flops.
#[derive(Clone, Debug, PartialEq)]
pub struct Orbital {
    n: u32,
    l: u32,
    m: i32,
    kind: OrbitalKind,
    /// √[(2/n)³ (n−l−1)!/(2n (n+l)!)], the radial normalisation.
    radial_norm: f64,
    /// K_l|m|² (times 2 for real orbitals with m ≠ 0): the angular normalisation of |Y|².
    angular_norm2: f64,
    /// Radius enclosing [`EXTENT_FRACTION`] of the probability (a₀).
    extent: f64,
    /// max over space of |ψ|² (a₀⁻³).
    max_density: f64,
}

impl Orbital {
    /// Validates the quantum numbers: 1 ≤ n ≤ 12, 0 ≤ l < n, −l ≤ m ≤ l.
    ///
    /// The error message says which range was violated, e.g.
    /// `"l must be in 0..n (n = 3), got l = 3"`.
    pub fn new(n: u32, l: u32, m: i32, kind: OrbitalKind) -> Result<Self, String> {
        if !(1..=MAX_PRINCIPAL).contains(&n) {
            return Err(format!("n must be in 1..={MAX_PRINCIPAL}, got n = {n}"));
        }
        if l >= n {
            return Err(format!("l must be in 0..n (n = {n}), got l = {l}"));
        }
        if m.unsigned_abs() > l {
            return Err(format!("m must be in -l..=l (l = {l}), got m = {m}"));
        }
        let mu = m.unsigned_abs();
        // (n−l−1)!/(n+l)! = 1/∏_{j=n−l}^{n+l} j: a product of 2l+1 factors, no overflow.
        let radial_ratio = 1.0 / product(n - l, n + l);
        let nf = n as f64;
        let radial_norm = ((2.0 / nf).powi(3) * radial_ratio / (2.0 * nf)).sqrt();
        // (l−m)!/(l+m)! = 1/∏_{j=l−m+1}^{l+m} j.
        let k2 = (2 * l + 1) as f64 / (4.0 * PI) / product(l - mu + 1, l + mu);
        let angular_norm2 = match kind {
            OrbitalKind::Real if m != 0 => 2.0 * k2,
            _ => k2,
        };
        let mut orbital = Orbital {
            n,
            l,
            m,
            kind,
            radial_norm,
            angular_norm2,
            extent: 0.0,
            max_density: 0.0,
        };
        orbital.extent = orbital.radius_containing(EXTENT_FRACTION);
        orbital.max_density = orbital.max_radial_density() * orbital.max_angular_density();
        Ok(orbital)
    }

    /// Principal quantum number n.
    pub fn n(&self) -> u32 {
        self.n
    }

    /// Orbital angular momentum l.
    pub fn l(&self) -> u32 {
        self.l
    }

    /// Magnetic quantum number m (for real orbitals: the sign picks cos or sin).
    pub fn m(&self) -> i32 {
        self.m
    }

    /// Complex or real angular functions.
    pub fn kind(&self) -> OrbitalKind {
        self.kind
    }

    /// (radial normalisation √[(2/n)³ (n−l−1)!/(2n (n+l)!)], angular normalisation of
    /// |Y|²): the constants [`Orbital::density`] multiplies by, for other back ends.
    pub fn normalisation(&self) -> (f64, f64) {
        (self.radial_norm, self.angular_norm2)
    }

    /// The radial function R_nl(r) (a₀^{−3/2}), r in a₀. Zero for r = ∞.
    pub fn radial_wavefunction(&self, r: f64) -> f64 {
        let rho = 2.0 * r / self.n as f64;
        let decay = (-0.5 * rho).exp();
        if decay == 0.0 {
            // Far outside: avoids 0·∞ from ρ^l for huge or infinite r.
            return 0.0;
        }
        let k = self.n - self.l - 1;
        let alpha = (2 * self.l + 1) as f64;
        self.radial_norm * decay * rho.powi(self.l as i32) * laguerre(k, alpha, rho)
    }

    /// Radial probability density P(r) = r² R_nl(r)² (a₀⁻¹): ∫₀^∞ P dr = 1.
    pub fn radial_probability(&self, r: f64) -> f64 {
        let radial = self.radial_wavefunction(r);
        r * r * radial * radial
    }

    /// Probability density |ψ|² (a₀⁻³) at a Cartesian point in a₀, z the quantisation
    /// axis. Finite everywhere: the origin and the z axis need no special care from the
    /// caller (there sin θ = 0 and φ is taken as 0).
    pub fn density(&self, x: [f64; 3]) -> f64 {
        let radial = {
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            self.radial_wavefunction(r)
        };
        if radial == 0.0 {
            return 0.0;
        }
        let y = self.angular_factor(x);
        radial * radial * y * y * self.angular_norm2
    }

    /// The wavefunction ψ (a₀^{−3/2}) as (real part, imaginary part). For
    /// [`OrbitalKind::Real`] the imaginary part is 0 and the sign of the real part tells
    /// the lobes apart (for two-tone renders). `re² + im²` equals [`Orbital::density`].
    pub fn wavefunction(&self, x: [f64; 3]) -> (f64, f64) {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let radial = self.radial_wavefunction(r);
        let amplitude = radial * self.angular_norm2.sqrt() * self.angular_factor(x);
        match self.kind {
            OrbitalKind::Real => {
                // √2 (−1)^m P cos|m|φ or sin|m|φ; angular_factor already holds the trig part.
                let sign = if self.m.unsigned_abs() % 2 == 1 {
                    -1.0
                } else {
                    1.0
                };
                (sign * amplitude, 0.0)
            }
            OrbitalKind::Complex => {
                // Y_lm = K P_l^|m| e^{i|m|φ} for m ≥ 0 and (−1)^|m| K P_l^|m| e^{−i|m|φ} for
                // m < 0 (Y_{l,−m} = (−1)^m Y*_lm).
                let (cos_phi, sin_phi) = azimuth(x);
                let mu = self.m.unsigned_abs();
                let (c, s) = multiple_angle(cos_phi, sin_phi, mu);
                if self.m >= 0 {
                    (amplitude * c, amplitude * s)
                } else {
                    let sign = if mu % 2 == 1 { -1.0 } else { 1.0 };
                    (sign * amplitude * c, -sign * amplitude * s)
                }
            }
        }
    }

    /// Radius (a₀) of the sphere about the nucleus that holds [`EXTENT_FRACTION`] (99.9 %)
    /// of the probability: the renderer's bounding sphere.
    pub fn extent(&self) -> f64 {
        self.extent
    }

    /// Radius (a₀) of the sphere holding `fraction` of the probability, from the
    /// cumulative radial distribution (the angular part integrates to 1 for every
    /// orbital). `fraction` is clamped to [0, 1 − 1e−12].
    pub fn radius_containing(&self, fraction: f64) -> f64 {
        let target = fraction.clamp(0.0, 1.0 - 1e-12);
        if target == 0.0 {
            return 0.0;
        }
        // Panels of 1/4 a₀: R_nl varies on the scale a₀ near the nucleus whatever n is,
        // and 8-point Gauss–Legendre on such a panel is exact to ~1e−15.
        let rule = GaussLegendre::new(8);
        let panel = 0.25;
        let limit = 100.0 * (self.n * self.n) as f64 + 100.0;
        let mut cumulative = 0.0;
        let mut a = 0.0;
        while a < limit {
            let b = a + panel;
            let piece = rule.integrate(a, b, |r| self.radial_probability(r));
            if cumulative + piece >= target {
                // Bisect inside the panel for the crossing.
                let (mut lo, mut hi) = (a, b);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    let partial = rule.integrate(a, mid, |r| self.radial_probability(r));
                    if cumulative + partial >= target {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return 0.5 * (lo + hi);
            }
            cumulative += piece;
            a = b;
        }
        limit
    }

    /// The largest value of |ψ|² over space (a₀⁻³), for normalising brightness.
    ///
    /// ψ separates, so the maximum is max_r R² · max_{θ,φ} |Y|², each found by a dense
    /// scan refined by golden-section search: the "estimate" is accurate to ~1e−9
    /// relative and never below any value [`Orbital::density`] returns by more than that.
    pub fn max_density_estimate(&self) -> f64 {
        self.max_density
    }

    /// The angular amplitude without its normalisation: P_l^|m|(cos θ), times cos|m|φ
    /// (m > 0) or sin|m|φ (m < 0) for real orbitals. Squared and multiplied by
    /// `angular_norm2` this is |Y|².
    fn angular_factor(&self, x: [f64; 3]) -> f64 {
        let s2 = x[0] * x[0] + x[1] * x[1];
        let r = (s2 + x[2] * x[2]).sqrt();
        // At the origin the direction is undefined; any choice works because ρ^l = 0 there
        // for l > 0 and Y_00 is constant.
        let (cos_theta, sin_theta) = if r > 0.0 {
            (x[2] / r, s2.sqrt() / r)
        } else {
            (1.0, 0.0)
        };
        let mu = self.m.unsigned_abs();
        let p = legendre_cos_sin(self.l, mu, cos_theta, sin_theta);
        match self.kind {
            OrbitalKind::Real if self.m != 0 => {
                let (cos_phi, sin_phi) = azimuth(x);
                let (c, s) = multiple_angle(cos_phi, sin_phi, mu);
                p * if self.m > 0 { c } else { s }
            }
            _ => p,
        }
    }

    /// max_r R_nl(r)² (a₀⁻³). R² decays like e^{−2r/n} beyond the outermost lobe, so the
    /// maximum lies well inside the 99.9 % radius.
    fn max_radial_density(&self) -> f64 {
        let f = |r: f64| {
            let radial = self.radial_wavefunction(r);
            radial * radial
        };
        maximise_on_grid(f, 0.0, self.extent, 4000)
    }

    /// max over directions of |Y|² (a₀⁰ · sr⁻¹); |cos|m|φ| and |sin|m|φ| reach 1.
    fn max_angular_density(&self) -> f64 {
        let mu = self.m.unsigned_abs();
        let l = self.l;
        let f = |c: f64| {
            let s = (1.0 - c * c).max(0.0).sqrt();
            let p = legendre_cos_sin(l, mu, c, s);
            p * p
        };
        maximise_on_grid(f, -1.0, 1.0, 2001) * self.angular_norm2
    }
}

/// Generalised Laguerre polynomial L^{(α)}_k(x), modern convention (L^{(α)}_k(0) =
/// C(k+α, k), e.g. L^{(α)}_1 = 1 + α − x), by the three-term recurrence A&S 22.7.12.
pub fn laguerre(k: u32, alpha: f64, x: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    let mut previous = 1.0;
    let mut current = 1.0 + alpha - x;
    for j in 1..k {
        let jf = j as f64;
        let next = ((2.0 * jf + 1.0 + alpha - x) * current - (jf + alpha) * previous) / (jf + 1.0);
        previous = current;
        current = next;
    }
    current
}

/// Associated Legendre function P_l^m(x) for |x| ≤ 1 **with** the Condon–Shortley phase
/// (−1)^m, e.g. P_1^1(x) = −√(1−x²). Returns 0 for m > l.
pub fn associated_legendre(l: u32, m: u32, x: f64) -> f64 {
    let sin = (1.0 - x * x).max(0.0).sqrt();
    legendre_cos_sin(l, m, x, sin)
}

/// P_l^m from cos θ and sin θ separately: near the poles sin θ = s/r is more accurate
/// than √(1 − cos²θ).
fn legendre_cos_sin(l: u32, m: u32, cos: f64, sin: f64) -> f64 {
    if m > l {
        return 0.0;
    }
    // P_m^m = (−1)^m (2m−1)!! sin^m θ.
    let mut p_mm = 1.0;
    for i in 1..=m {
        p_mm *= -((2 * i - 1) as f64) * sin;
    }
    if l == m {
        return p_mm;
    }
    // P_{m+1}^m = (2m+1) cos θ P_m^m, then raise l.
    let mut p_prev = p_mm;
    let mut p_cur = (2 * m + 1) as f64 * cos * p_mm;
    for degree in (m + 2)..=l {
        let p_next = ((2 * degree - 1) as f64 * cos * p_cur - (degree + m - 1) as f64 * p_prev)
            / (degree - m) as f64;
        p_prev = p_cur;
        p_cur = p_next;
    }
    p_cur
}

/// (cos φ, sin φ) of a point; (1, 0) on the z axis, where every m ≠ 0 term vanishes.
fn azimuth(x: [f64; 3]) -> (f64, f64) {
    let s = (x[0] * x[0] + x[1] * x[1]).sqrt();
    if s > 0.0 {
        (x[0] / s, x[1] / s)
    } else {
        (1.0, 0.0)
    }
}

/// (cos mφ, sin mφ) from (cos φ, sin φ) by complex multiplication: no trig per sample.
fn multiple_angle(cos_phi: f64, sin_phi: f64, m: u32) -> (f64, f64) {
    let (mut c, mut s) = (1.0, 0.0);
    for _ in 0..m {
        (c, s) = (c * cos_phi - s * sin_phi, c * sin_phi + s * cos_phi);
    }
    (c, s)
}

/// ∏_{j=from}^{to} j as f64 (1 for an empty range).
fn product(from: u32, to: u32) -> f64 {
    (from..=to).map(|j| j as f64).product()
}

/// Maximum of a smooth function on [a, b]: scan `samples` points, then refine the best
/// bracket by golden-section search (the function is unimodal on one grid cell pair).
fn maximise_on_grid(f: impl Fn(f64) -> f64, a: f64, b: f64, samples: usize) -> f64 {
    let h = (b - a) / (samples - 1) as f64;
    let (mut best_i, mut best) = (0, f(a));
    for i in 1..samples {
        let v = f(a + h * i as f64);
        if v > best {
            best = v;
            best_i = i;
        }
    }
    let lo = a + h * best_i.saturating_sub(1) as f64;
    let hi = (a + h * (best_i + 1) as f64).min(b);
    let x = spacetime::orbits::golden_section_minimum(|x| -f(x), lo, hi);
    best.max(f(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spread of states: s, p, d, f, high n, both signs of m, both kinds.
    fn sample_states() -> Vec<(u32, u32, i32)> {
        vec![
            (1, 0, 0),
            (2, 0, 0),
            (2, 1, 0),
            (2, 1, 1),
            (3, 2, 2),
            (3, 2, 1),
            (3, 2, -2),
            (4, 3, -1),
            (5, 2, 0),
            (6, 5, 5),
            (8, 3, 2),
        ]
    }

    /// ∫ f d³x over the ball of radius `r_max` in spherical coordinates: Gauss–Legendre in
    /// r (panels) and cos θ, trapezoid in φ (exact for trigonometric polynomials).
    fn integrate_3d(f: impl Fn([f64; 3]) -> f64, r_max: f64) -> f64 {
        let radial_rule = GaussLegendre::new(8);
        let polar_rule = GaussLegendre::new(24);
        let azimuths = 32;
        let panels = (r_max / 0.5).ceil() as usize;
        let width = r_max / panels as f64;
        let mut total = 0.0;
        for panel in 0..panels {
            let a = panel as f64 * width;
            total += radial_rule.integrate(a, a + width, |r| {
                let angular: f64 = polar_rule
                    .nodes
                    .iter()
                    .zip(&polar_rule.weights)
                    .map(|(&c, &w)| {
                        let s = (1.0 - c * c).sqrt();
                        let ring: f64 = (0..azimuths)
                            .map(|k| {
                                let phi = 2.0 * PI * (k as f64 + 0.5) / azimuths as f64;
                                f([r * s * phi.cos(), r * s * phi.sin(), r * c])
                            })
                            .sum();
                        w * ring * 2.0 * PI / azimuths as f64
                    })
                    .sum();
                r * r * angular
            });
        }
        total
    }

    #[test]
    fn normalisation_by_3d_quadrature() {
        for (n, l, m) in sample_states() {
            for kind in [OrbitalKind::Complex, OrbitalKind::Real] {
                let orbital = Orbital::new(n, l, m, kind).unwrap();
                let r_max = orbital.radius_containing(1.0 - 1e-12);
                let norm = integrate_3d(|x| orbital.density(x), r_max);
                assert!(
                    (norm - 1.0).abs() < 1e-4,
                    "({n},{l},{m}) {kind:?}: ∫|ψ|² = {norm}"
                );
            }
        }
    }

    #[test]
    fn ground_state_density_at_origin_is_one_over_pi() {
        let orbital = Orbital::new(1, 0, 0, OrbitalKind::Complex).unwrap();
        let rho0 = orbital.density([0.0; 3]);
        assert!((rho0 - 1.0 / PI).abs() < 1e-15, "{rho0}");
        // And the closed form e^{−2r}/π elsewhere.
        let x = [0.3, -0.4, 1.2];
        let r = 1.3f64;
        assert!((orbital.density(x) - (-2.0 * r).exp() / PI).abs() < 1e-15);
        // The peak of |ψ|² is at the nucleus.
        assert!((orbital.max_density_estimate() - 1.0 / PI).abs() < 1e-12);
    }

    #[test]
    fn radial_node_count_is_n_minus_l_minus_one() {
        for n in 1..=MAX_PRINCIPAL {
            for l in 0..n {
                let orbital = Orbital::new(n, l, 0, OrbitalKind::Complex).unwrap();
                let r_max = orbital.extent() * 1.5;
                let steps = 20_000;
                let mut sign_changes = 0;
                let mut previous = orbital.radial_wavefunction(1e-6);
                for i in 1..=steps {
                    let value = orbital.radial_wavefunction(r_max * i as f64 / steps as f64);
                    if value * previous < 0.0 {
                        sign_changes += 1;
                    }
                    if value != 0.0 {
                        previous = value;
                    }
                }
                assert_eq!(sign_changes, n - l - 1, "n = {n}, l = {l}");
            }
        }
    }

    #[test]
    fn two_p_z_vanishes_in_the_equatorial_plane() {
        for kind in [OrbitalKind::Real, OrbitalKind::Complex] {
            let orbital = Orbital::new(2, 1, 0, kind).unwrap();
            for &(x, y) in &[(1.0, 0.0), (0.3, -2.0), (-4.0, 5.0), (0.0, 0.0)] {
                assert_eq!(orbital.density([x, y, 0.0]), 0.0);
            }
            // ... and is r² cos²θ e^{−r}/(32π) off it.
            let p = [0.5, 0.7, 1.1];
            let r2: f64 = p.iter().map(|v| v * v).sum();
            let expected = p[2] * p[2] * (-r2.sqrt()).exp() / (32.0 * PI);
            assert!((orbital.density(p) - expected).abs() < 1e-16);
        }
    }

    #[test]
    fn mean_radius_matches_closed_form() {
        let rule = GaussLegendre::new(8);
        for (n, l) in [
            (1, 0),
            (2, 0),
            (2, 1),
            (3, 2),
            (4, 1),
            (6, 3),
            (10, 9),
            (12, 0),
        ] {
            let orbital = Orbital::new(n, l, 0, OrbitalKind::Complex).unwrap();
            let r_max = orbital.radius_containing(1.0 - 1e-12) * 1.5;
            let panels = (r_max / 0.25).ceil() as usize;
            let mean =
                rule.integrate_panels(0.0, r_max, panels, |r| r * orbital.radial_probability(r));
            let expected = (3.0 * (n * n) as f64 - (l * (l + 1)) as f64) / 2.0;
            assert!(
                (mean - expected).abs() < 1e-8 * expected,
                "n = {n}, l = {l}: <r> = {mean}, expected {expected}"
            );
        }
    }

    #[test]
    fn laguerre_matches_closed_forms() {
        for &alpha in &[0.0, 1.0, 3.0, 5.0, 2.5] {
            for i in 0..=40 {
                let x = i as f64 * 0.5;
                let closed = [
                    1.0,
                    1.0 + alpha - x,
                    x * x / 2.0 - (alpha + 2.0) * x + (alpha + 2.0) * (alpha + 1.0) / 2.0,
                    -x.powi(3) / 6.0 + (alpha + 3.0) * x * x / 2.0
                        - (alpha + 2.0) * (alpha + 3.0) * x / 2.0
                        + (alpha + 1.0) * (alpha + 2.0) * (alpha + 3.0) / 6.0,
                ];
                for (k, &expected) in closed.iter().enumerate() {
                    let value = laguerre(k as u32, alpha, x);
                    assert!(
                        (value - expected).abs() < 1e-12 * (1.0 + expected.abs()),
                        "L_{k}^({alpha})({x}) = {value}, expected {expected}"
                    );
                }
            }
        }
        // Modern normalisation: L_k^(α)(0) = C(k+α, k).
        assert!((laguerre(4, 3.0, 0.0) - 35.0).abs() < 1e-12);
    }

    #[test]
    fn legendre_matches_closed_forms_with_condon_shortley_phase() {
        for i in 0..=40 {
            let x = -1.0 + i as f64 * 0.05;
            let s = (1.0 - x * x).max(0.0).sqrt();
            let cases = [
                (0, 0, 1.0),
                (1, 0, x),
                (1, 1, -s),
                (2, 0, 0.5 * (3.0 * x * x - 1.0)),
                (2, 1, -3.0 * x * s),
                (2, 2, 3.0 * s * s),
                (3, 0, 0.5 * (5.0 * x.powi(3) - 3.0 * x)),
                (3, 1, -1.5 * (5.0 * x * x - 1.0) * s),
                (3, 2, 15.0 * x * s * s),
                (3, 3, -15.0 * s.powi(3)),
                (4, 0, (35.0 * x.powi(4) - 30.0 * x * x + 3.0) / 8.0),
            ];
            for (l, m, expected) in cases {
                let value = associated_legendre(l, m, x);
                assert!(
                    (value - expected).abs() < 1e-12,
                    "P_{l}^{m}({x}) = {value}, expected {expected}"
                );
            }
        }
        assert_eq!(associated_legendre(2, 3, 0.5), 0.0);
    }

    #[test]
    fn invalid_quantum_numbers_are_rejected_with_the_allowed_range() {
        let e = Orbital::new(3, 3, 0, OrbitalKind::Real).unwrap_err();
        assert!(e.contains("l must be in 0..n (n = 3)"), "{e}");
        let e = Orbital::new(0, 0, 0, OrbitalKind::Real).unwrap_err();
        assert!(e.contains("n must be in 1..=12"), "{e}");
        let e = Orbital::new(13, 0, 0, OrbitalKind::Real).unwrap_err();
        assert!(e.contains("n must be in 1..=12"), "{e}");
        let e = Orbital::new(3, 1, -2, OrbitalKind::Complex).unwrap_err();
        assert!(e.contains("m must be in -l..=l (l = 1)"), "{e}");
        assert!(Orbital::new(12, 11, -11, OrbitalKind::Real).is_ok());
    }

    #[test]
    fn finite_at_origin_on_axes_and_far_away() {
        let points = [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [0.0, 0.0, -7.5],
            [1e-300, 0.0, 0.0],
            [0.0, 3.0, 0.0],
            [1e200, 0.0, 0.0],
            [f64::INFINITY, 0.0, 1.0],
        ];
        for n in 1..=MAX_PRINCIPAL {
            for l in 0..n {
                for m in -(l as i32)..=(l as i32) {
                    for kind in [OrbitalKind::Complex, OrbitalKind::Real] {
                        let orbital = Orbital::new(n, l, m, kind).unwrap();
                        for p in points {
                            let d = orbital.density(p);
                            assert!(
                                d.is_finite() && d >= 0.0,
                                "({n},{l},{m}) {kind:?} {p:?}: {d}"
                            );
                        }
                        assert!(orbital.extent().is_finite() && orbital.extent() > 0.0);
                        assert!(orbital.max_density_estimate() > 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn real_orbitals_have_textbook_lobes() {
        // 3d, m = +2 ∝ (x² − y²): zero on the diagonals, lobes on the axes.
        let d_x2y2 = Orbital::new(3, 2, 2, OrbitalKind::Real).unwrap();
        assert!(d_x2y2.density([3.0, 3.0, 0.0]) < 1e-20);
        assert!(d_x2y2.density([4.0, 0.0, 0.0]) > 1e-5);
        // 3d, m = −2 ∝ xy: zero on the axes, lobes on the diagonals.
        let d_xy = Orbital::new(3, 2, -2, OrbitalKind::Real).unwrap();
        assert!(d_xy.density([4.0, 0.0, 0.0]) < 1e-20);
        assert!(d_xy.density([3.0, 3.0, 0.0]) > 1e-5);
        // 3d, m = +1 ∝ xz: zero in the z = 0 plane and the x = 0 plane.
        let d_xz = Orbital::new(3, 2, 1, OrbitalKind::Real).unwrap();
        assert!(d_xz.density([3.0, 1.0, 0.0]) < 1e-20);
        assert!(d_xz.density([0.0, 2.0, 3.0]) < 1e-20);
        assert!(d_xz.density([3.0, 0.0, 3.0]) > 1e-5);
        // The complex |3,2,±2⟩ is a torus: the same density at every azimuth.
        let complex = Orbital::new(3, 2, 2, OrbitalKind::Complex).unwrap();
        let a = complex.density([4.0, 0.0, 1.0]);
        let b = complex.density([4.0 / 2f64.sqrt(), 4.0 / 2f64.sqrt(), 1.0]);
        assert!((a - b).abs() < 1e-15 * a.max(1e-300));
        // 2p, m = +1 real is +√(3/4π) x/r · R_21: positive lobe on +x.
        let p_x = Orbital::new(2, 1, 1, OrbitalKind::Real).unwrap();
        assert!(p_x.wavefunction([1.0, 0.0, 0.0]).0 > 0.0);
        assert!(p_x.wavefunction([-1.0, 0.0, 0.0]).0 < 0.0);
    }

    #[test]
    fn real_pair_averages_to_complex_density_and_wavefunction_squares_to_density() {
        let p = [1.3, -2.1, 0.7];
        for (n, l) in [(3, 2), (4, 3), (5, 1)] {
            for m in 1..=(l as i32) {
                let plus = Orbital::new(n, l, m, OrbitalKind::Real).unwrap().density(p);
                let minus = Orbital::new(n, l, -m, OrbitalKind::Real)
                    .unwrap()
                    .density(p);
                for sign in [1, -1] {
                    let complex = Orbital::new(n, l, sign * m, OrbitalKind::Complex).unwrap();
                    let c = complex.density(p);
                    assert!(
                        (0.5 * (plus + minus) - c).abs() < 1e-14 * c,
                        "({n},{l},{m})"
                    );
                    let (re, im) = complex.wavefunction(p);
                    assert!((re * re + im * im - c).abs() < 1e-14 * c);
                }
                let real = Orbital::new(n, l, m, OrbitalKind::Real).unwrap();
                let (re, im) = real.wavefunction(p);
                assert_eq!(im, 0.0);
                assert!((re * re - plus).abs() < 1e-14 * plus);
            }
        }
    }

    #[test]
    fn complex_wavefunction_follows_conjugation_rule() {
        // Y_{l,−m} = (−1)^m Y*_lm, R real: ψ_{n,l,−m} = (−1)^m ψ*_{n,l,m}.
        let p = [0.4, 1.7, -0.9];
        for m in 1..=3i32 {
            let (a_re, a_im) = Orbital::new(4, 3, m, OrbitalKind::Complex)
                .unwrap()
                .wavefunction(p);
            let (b_re, b_im) = Orbital::new(4, 3, -m, OrbitalKind::Complex)
                .unwrap()
                .wavefunction(p);
            let sign = if m % 2 == 1 { -1.0 } else { 1.0 };
            assert!((b_re - sign * a_re).abs() < 1e-15);
            assert!((b_im + sign * a_im).abs() < 1e-15);
        }
    }

    #[test]
    fn extent_holds_the_stated_fraction() {
        let rule = GaussLegendre::new(16);
        for (n, l) in [(1, 0), (2, 1), (3, 2), (5, 0), (12, 11)] {
            let orbital = Orbital::new(n, l, 0, OrbitalKind::Real).unwrap();
            let radius = orbital.extent();
            let inside =
                rule.integrate_panels(0.0, radius, 4000, |r| orbital.radial_probability(r));
            assert!(
                (inside - EXTENT_FRACTION).abs() < 1e-10,
                "n = {n}, l = {l}: {inside}"
            );
        }
        // 1s: P(<R) = 1 − e^{−2R}(1 + 2R + 2R²); solve for 0.999 independently.
        let one_s = Orbital::new(1, 0, 0, OrbitalKind::Complex).unwrap();
        let r = one_s.extent();
        let enclosed = 1.0 - (-2.0 * r).exp() * (1.0 + 2.0 * r + 2.0 * r * r);
        assert!((enclosed - 0.999).abs() < 1e-12, "{r}: {enclosed}");
        // Larger shells are larger.
        let sizes: Vec<f64> = (1..=MAX_PRINCIPAL)
            .map(|n| Orbital::new(n, 0, 0, OrbitalKind::Real).unwrap().extent())
            .collect();
        assert!(sizes.windows(2).all(|w| w[1] > w[0]), "{sizes:?}");
    }

    #[test]
    fn max_density_bounds_every_sample() {
        for (n, l, m) in sample_states() {
            for kind in [OrbitalKind::Complex, OrbitalKind::Real] {
                let orbital = Orbital::new(n, l, m, kind).unwrap();
                let peak = orbital.max_density_estimate();
                let radius = orbital.extent();
                let mut largest: f64 = 0.0;
                // A deterministic scatter of points (a Weyl sequence) in the bounding cube.
                for i in 0..200_000u64 {
                    let u = [0.754877666, 0.569840291, 0.424931198]
                        .map(|g: f64| ((i as f64 * g).fract() * 2.0 - 1.0) * radius);
                    largest = largest.max(orbital.density(u));
                }
                assert!(largest <= peak * (1.0 + 1e-9), "({n},{l},{m}) {kind:?}");
                assert!(
                    largest > 0.5 * peak,
                    "({n},{l},{m}) {kind:?}: {largest} vs {peak}"
                );
            }
        }
    }
}
