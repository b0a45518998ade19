//! Legendre elliptic integrals of any real amplitude and Jacobi elliptic functions, in
//! the parameter convention m = k² (DLMF §19.2, §22.2), for the closed-form Kerr rays of
//! `kerr_rays` (which uses this module; this one uses nothing of it).
//!
//! The integrals are Carlson's symmetric forms from the `ellip` crate (duplication
//! algorithms, Carlson 1995; DLMF §19.36), which stay accurate where the Legendre forms
//! lose digits (m → 1, n sin²φ → 1):
//!   F(φ|m) = s R_F(c², Δ², 1),
//!   D(φ|m) = ∫₀^φ sin²θ dθ/√(1 − m sin²θ) = (s³/3) R_D(c², Δ², 1),
//!   Π(n; φ|m) = F(φ|m) + (n/3) s³ R_J(c², Δ², 1, 1 − n s²),
//! with s = sin φ, c = cos φ, Δ² = 1 − m s² (DLMF 19.25.5, 19.25.13, 19.25.14; E = F − mD).
//! Callers pass sin φ, cos φ and the complementary parameter m_c = 1 − m, each computed
//! without cancellation, so Δ² = c² + m_c s² never cancels either. An amplitude outside
//! [−π/2, π/2] is reduced with the quasi-periodicity f(φ + jπ) = f(φ) + 2j f(π/2)
//! (DLMF 19.2.10).
//!
//! The Jacobi functions (sn, cn, dn, am) come from the arithmetic–geometric mean and
//! descending Landen transformation (Abramowitz & Stegun 16.4; DLMF 22.20(ii)), after
//! reducing the argument to [−K, K] with the period 4K of sn, cn (am(u + 2K) =
//! am(u) + π); a negative parameter is first mapped to 0 < μ < 1 by the imaginary-modulus
//! transformation (A&S 16.10.1–4): with μ = −m/(1 − m) and v = u√(1 − m),
//! sn(u|m) = √(1 − μ) sd(v|μ), cn(u|m) = cd(v|μ), dn(u|m) = nd(v|μ). No crate on
//! crates.io in use here provides them (`ellip` has none); they are checked against
//! F(am(u|m)|m) = u in the tests.

use std::f64::consts::PI;

// A NaN argument is answered at once (the duplication loops would run to their limit).
fn rf(x: f64, y: f64, z: f64) -> f64 {
    if (x + y + z).is_nan() {
        return f64::NAN;
    }
    ellip::elliprf(x, y, z).unwrap_or(f64::NAN)
}
fn rd(x: f64, y: f64, z: f64) -> f64 {
    if (x + y + z).is_nan() {
        return f64::NAN;
    }
    ellip::elliprd(x, y, z).unwrap_or(f64::NAN)
}
fn rj(x: f64, y: f64, z: f64, p: f64) -> f64 {
    if (x + y + z + p).is_nan() {
        return f64::NAN;
    }
    ellip::elliprj(x, y, z, p).unwrap_or(f64::NAN)
}

/// An elliptic parameter m with its complement m_c = 1 − m (each given accurately).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameter {
    pub m: f64,
    pub mc: f64,
}

impl Parameter {
    pub fn new(m: f64) -> Parameter {
        Parameter { m, mc: 1.0 - m }
    }
    /// K(m) = R_F(0, m_c, 1).
    pub fn k(&self) -> f64 {
        rf(0.0, self.mc, 1.0)
    }
    /// D(m) = R_D(0, m_c, 1)/3 (so E = K − mD).
    pub fn d(&self) -> f64 {
        rd(0.0, self.mc, 1.0) / 3.0
    }
    /// Π(n|m) = K + (n/3) R_J(0, m_c, 1, 1 − n), given 1 − n (Cauchy principal value for n > 1).
    pub fn pi(&self, n: f64, one_minus_n: f64) -> f64 {
        self.k() + n / 3.0 * rj(0.0, self.mc, 1.0, one_minus_n)
    }
}

/// An amplitude φ given as (j, sin φ_r, cos φ_r) with φ = jπ + φ_r, φ_r ∈ [−π/2, π/2]:
/// the integrals are then exact functions of the sine and cosine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Amplitude {
    pub turns: f64,
    pub sin: f64,
    pub cos: f64,
}

impl Amplitude {
    /// From an angle.
    pub fn from_angle(phi: f64) -> Amplitude {
        let turns = (phi / PI).round();
        let (s, c) = (phi - turns * PI).sin_cos();
        Amplitude {
            turns,
            sin: s,
            cos: c,
        }
    }
    /// From (sin φ, cos φ) of φ ∈ [0, π] (cos may be negative): reduced to φ_r ∈ [−π/2, π/2].
    pub fn from_sin_cos(s: f64, c: f64) -> Amplitude {
        if c >= 0.0 {
            Amplitude {
                turns: 0.0,
                sin: s,
                cos: c,
            }
        } else {
            // φ = π + φ_r, φ_r = φ − π: sin φ_r = −s, cos φ_r = −c.
            Amplitude {
                turns: 1.0,
                sin: -s,
                cos: -c,
            }
        }
    }
    /// The angle φ.
    pub fn angle(&self) -> f64 {
        self.turns * PI + self.sin.atan2(self.cos)
    }
}

/// Δ² = 1 − m sin²φ = cos²φ + m_c sin²φ.
fn delta2(a: &Amplitude, p: &Parameter) -> f64 {
    let s2 = a.sin * a.sin;
    if p.m <= 0.5 {
        1.0 - p.m * s2
    } else {
        a.cos * a.cos + p.mc * s2
    }
}

/// F(φ|m).
pub fn f(a: &Amplitude, p: &Parameter) -> f64 {
    let reduced = a.sin * rf(a.cos * a.cos, delta2(a, p), 1.0);
    if a.turns != 0.0 {
        reduced + 2.0 * a.turns * p.k()
    } else {
        reduced
    }
}

/// D(φ|m) = (F − E)/m = ∫₀^φ sin²θ/√(1 − m sin²θ) dθ.
pub fn d(a: &Amplitude, p: &Parameter) -> f64 {
    let s3 = a.sin * a.sin * a.sin;
    let reduced = s3 / 3.0 * rd(a.cos * a.cos, delta2(a, p), 1.0);
    if a.turns != 0.0 {
        reduced + 2.0 * a.turns * p.d()
    } else {
        reduced
    }
}

/// E(φ|m) = F − m D.
pub fn e(a: &Amplitude, p: &Parameter) -> f64 {
    f(a, p) - p.m * d(a, p)
}

/// Π(n; φ|m) = ∫₀^φ dθ/((1 − n sin²θ)√(1 − m sin²θ)), for 1 − n sin²θ > 0 on the way
/// (or its principal value). `one_minus_n` = 1 − n, given accurately.
pub fn pi(n: f64, one_minus_n: f64, a: &Amplitude, p: &Parameter) -> f64 {
    let s2 = a.sin * a.sin;
    let s3 = s2 * a.sin;
    // 1 − n s² = c² + (1 − n) s², accurate when n ≈ 1.
    let q = if n <= 0.5 {
        1.0 - n * s2
    } else {
        a.cos * a.cos + one_minus_n * s2
    };
    let reduced = a.sin * rf(a.cos * a.cos, delta2(a, p), 1.0)
        + n / 3.0 * s3 * rj(a.cos * a.cos, delta2(a, p), 1.0, q);
    if a.turns != 0.0 {
        reduced + 2.0 * a.turns * p.pi(n, one_minus_n)
    } else {
        reduced
    }
}

/// The reduced part (φ_r ∈ [−π/2, π/2]) of F, D and Π at one amplitude, sharing one R_F:
/// callers that need several integrals at the same amplitude add `turns` × the
/// complete integrals they keep.
#[derive(Clone, Copy, Debug)]
pub struct Reduced {
    pub s: f64,
    pub c2: f64,
    pub d2: f64,
    pub rf: f64,
}

impl Reduced {
    pub fn new(a: &Amplitude, p: &Parameter) -> Reduced {
        let c2 = a.cos * a.cos;
        let d2 = delta2(a, p);
        Reduced {
            s: a.sin,
            c2,
            d2,
            rf: rf(c2, d2, 1.0),
        }
    }
    /// F(φ_r|m).
    pub fn f(&self) -> f64 {
        self.s * self.rf
    }
    /// D(φ_r|m).
    pub fn d(&self) -> f64 {
        self.s * self.s * self.s / 3.0 * rd(self.c2, self.d2, 1.0)
    }
    /// Π(n; φ_r|m), given 1 − n.
    pub fn pi(&self, n: f64, one_minus_n: f64) -> f64 {
        let s2 = self.s * self.s;
        let q = if n <= 0.5 {
            1.0 - n * s2
        } else {
            self.c2 + one_minus_n * s2
        };
        self.s * self.rf + n / 3.0 * s2 * self.s * rj(self.c2, self.d2, 1.0, q)
    }
}

/// Jacobi functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobi {
    pub sn: f64,
    pub cn: f64,
    pub dn: f64,
    /// am(u|m) as a reduced amplitude (for the integrals above).
    pub am: Amplitude,
}

/// sn, cn, dn and am of u for 0 ≤ m ≤ 1 with |u| ≤ K(m) (A&S 16.4.2–3).
fn jacobi_reduced(u: f64, p: &Parameter) -> (f64, f64, f64) {
    if p.m == 0.0 {
        let (s, c) = u.sin_cos();
        return (s, c, 1.0);
    }
    if p.mc <= 0.0 {
        let t = u.tanh();
        let sech = 1.0 / u.cosh();
        return (t, sech, sech);
    }
    const N: usize = 16;
    let mut a = [0.0; N + 1];
    let mut c = [0.0; N + 1];
    a[0] = 1.0;
    let mut b = p.mc.sqrt();
    c[0] = p.m.sqrt();
    let mut n = 0;
    while n < N && c[n].abs() > 1e-16 * a[n] {
        let an = 0.5 * (a[n] + b);
        c[n + 1] = 0.5 * (a[n] - b);
        b = (a[n] * b).sqrt();
        a[n + 1] = an;
        n += 1;
    }
    let mut phi = (1u64 << n) as f64 * a[n] * u;
    for j in (1..=n).rev() {
        phi = 0.5 * (phi + (c[j] / a[j] * phi.sin()).clamp(-1.0, 1.0).asin());
    }
    let (s, cphi) = phi.sin_cos();
    // dn = √(1 − m sn²) = √(m_c + m cn²): both terms ≥ 0, so no cancellation where dn is
    // small (m → 1 near u = K, which the imaginary-modulus map of m ≪ 0 reaches; there
    // A&S 16.4.3's cos φ₀/cos(φ₁ − φ₀) lost 10⁻¹² relative, and sn = √(1 − μ) sd with it).
    let dn = (p.mc + p.m * cphi * cphi).sqrt();
    (s, cphi, dn)
}

/// sn, cn, dn, am of real u for any m ≤ 1 (argument reduced by the period, negative m by
/// the imaginary-modulus transformation; see the module docs). `k` = K(m).
pub fn jacobi(u: f64, p: &Parameter, k: f64) -> Jacobi {
    // k = ∞ (a caller whose argument never leaves [−K, K]): no reduction.
    let turns = if k.is_finite() {
        (u / (2.0 * k)).round()
    } else {
        0.0
    };
    let ur = if turns != 0.0 { u - 2.0 * k * turns } else { u };
    let (sn, cn, dn) = if p.m >= 0.0 {
        jacobi_reduced(ur, p)
    } else {
        // μ = −m/(1 − m), 1 − μ = 1/(1 − m), v = u√(1 − m).
        let mu = Parameter {
            m: -p.m / p.mc,
            mc: 1.0 / p.mc,
        };
        let (s, c, d) = jacobi_reduced(ur * p.mc.sqrt(), &mu);
        ((mu.mc).sqrt() * s / d, c / d, 1.0 / d)
    };
    // am(u) = π·turns + am(u_r), am(u_r) ∈ [−π/2, π/2]: cn ≥ 0 there.
    let am = Amplitude {
        turns,
        sin: sn,
        cos: cn.abs(),
    };
    // On the period 4K sn and cn change sign with every odd turn.
    let sign = if (turns as i64) % 2 == 0 { 1.0 } else { -1.0 };
    Jacobi {
        sn: sign * sn,
        cn: sign * cn,
        dn,
        am,
    }
}

/// sn, cn, dn of u + v from their values at u and at v (the addition theorem, DLMF
/// 22.8.1–3), valid for every real m: with D = 1 − m sn²u sn²v,
/// sn(u + v) = (sn u cn v dn v + sn v cn u dn u)/D, cn(u + v) = (cn u cn v − sn u sn v
/// dn u dn v)/D, dn(u + v) = (dn u dn v − m sn u sn v cn u cn v)/D.
pub fn jacobi_add(u: [f64; 3], v: [f64; 3], m: f64) -> [f64; 3] {
    let [s1, c1, d1] = u;
    let [s2, c2, d2] = v;
    let inv = 1.0 / (1.0 - m * s1 * s1 * s2 * s2);
    [
        (s1 * c2 * d2 + s2 * c1 * d1) * inv,
        (c1 * c2 - s1 * s2 * d1 * d2) * inv,
        (d1 * d2 - m * s1 * s2 * c1 * c2) * inv,
    ]
}

/// The Maclaurin series of sn, cn and dn (u|m) in u, for short steps of a Jacobi argument
/// ([`jacobi_add`] then moves a known point by them): a handful of multiplications where
/// [`jacobi`]'s AGM takes sines and arcsines at every level.
///
/// The coefficients follow from sn′ = cn dn, cn′ = −sn dn, dn′ = −m sn cn (DLMF 22.13.1–3)
/// term by term. The series converge within the nearest pole of sn, at |u| = K′(m) ≥ π/2
/// for 0 ≤ m < 1 and, through the imaginary-modulus map, at |u| ≥ (π/2)/√(1 − m) for
/// m < 0; [`Self::reach`] is a fifth of that bound, where the first term left out is below
/// 5⁻²⁴ ≈ 10⁻¹⁷ of the sum (checked against [`jacobi`] in the tests).
#[derive(Clone, Copy, Debug)]
pub struct JacobiSeries {
    m: f64,
    /// Coefficients of u^(2j+1) in sn, of u^(2j) in cn and dn.
    sn: [f64; SERIES_TERMS],
    cn: [f64; SERIES_TERMS],
    dn: [f64; SERIES_TERMS],
    /// The largest |u| the series is used for.
    pub reach: f64,
}

const SERIES_TERMS: usize = 12;

/// [`JacobiSeries::step`] takes steps of up to 2^this times the reach.
pub const MAX_SERIES_HALVINGS: u32 = 3;

impl JacobiSeries {
    pub fn new(m: f64) -> JacobiSeries {
        const N: usize = 2 * SERIES_TERMS;
        let (mut a, mut b, mut e) = ([0.0; N], [0.0; N], [0.0; N]);
        b[0] = 1.0;
        e[0] = 1.0;
        // sn is odd and cn, dn even: for even k only the sn term is new, for odd k the
        // cn and dn terms, each a sum over the non-zero coefficients.
        for k in 0..N - 1 {
            let inv = 1.0 / (k + 1) as f64;
            if k % 2 == 0 {
                let ce: f64 = (0..=k).step_by(2).map(|i| b[i] * e[k - i]).sum();
                a[k + 1] = ce * inv;
            } else {
                let ae: f64 = (1..=k).step_by(2).map(|i| a[i] * e[k - i]).sum();
                let ab: f64 = (1..=k).step_by(2).map(|i| a[i] * b[k - i]).sum();
                b[k + 1] = -ae * inv;
                e[k + 1] = -m * ab * inv;
            }
        }
        JacobiSeries {
            m,
            sn: std::array::from_fn(|j| a[2 * j + 1]),
            cn: std::array::from_fn(|j| b[2 * j]),
            dn: std::array::from_fn(|j| e[2 * j]),
            reach: 0.2 * 0.5 * PI / (1.0 - m).max(1.0).sqrt(),
        }
    }

    /// [sn, cn, dn](u|m) for |u| ≤ [`Self::reach`].
    pub fn eval(&self, u: f64) -> [f64; 3] {
        let u2 = u * u;
        let (mut s, mut c, mut d) = (0.0, 0.0, 0.0);
        for j in (0..SERIES_TERMS).rev() {
            s = s * u2 + self.sn[j];
            c = c * u2 + self.cn[j];
            d = d * u2 + self.dn[j];
        }
        [s * u, c, d]
    }

    /// [sn, cn, dn] at u + h from their values at u, or `None` if |h| is beyond
    /// 2^[`MAX_SERIES_HALVINGS`] times [`Self::reach`] (a step of more than the reach is the
    /// series at h/2ʲ, doubled j times by the addition theorem).
    pub fn step(&self, at: [f64; 3], h: f64) -> Option<[f64; 3]> {
        let ratio = h.abs() / self.reach;
        if !(ratio <= (1 << MAX_SERIES_HALVINGS) as f64) {
            return None;
        }
        // The fewest halvings that bring h within the reach.
        let halvings = if ratio <= 1.0 {
            0
        } else {
            ratio.log2().ceil() as u32
        };
        let mut v = self.eval(h / (1 << halvings) as f64);
        for _ in 0..halvings {
            v = jacobi_add(v, v, self.m);
        }
        Some(jacobi_add(at, v, self.m))
    }
}

/// Quarter period K for a parameter (convenience).
pub fn quarter_period(p: &Parameter) -> f64 {
    p.k()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amplitude_inverts_f_for_positive_and_negative_parameters() {
        for &m in &[0.0, 0.3, 0.9, 0.999999, -0.5, -7.0, -300.0] {
            let p = Parameter::new(m);
            let k = p.k();
            for i in -20..=20 {
                let u = i as f64 * 0.37 * k;
                let j = jacobi(u, &p, k);
                let back = f(&j.am, &p);
                assert!(
                    (back - u).abs() < 1e-13 * (1.0 + u.abs()),
                    "m {m} u {u}: {back}"
                );
                let unit = j.sn * j.sn + j.cn * j.cn - 1.0;
                assert!(unit.abs() < 1e-13, "m {m} u {u}: sn² + cn² − 1 = {unit:e}");
                assert!((j.dn * j.dn - (1.0 - m * j.sn * j.sn)).abs() < 1e-12 * (1.0 + m.abs()));
                let phi = j.am.angle();
                assert!((phi.sin() - j.sn).abs() < 1e-12 && (phi.cos() - j.cn).abs() < 1e-12);
            }
        }
    }

    /// Across the quarter period of a strongly negative parameter, where the
    /// imaginary-modulus map's dn(v|μ) is small (rays with η ≪ a² have m_θ ≪ 0): against
    /// mpmath's `ellipfun` at 40 digits.
    #[test]
    fn jacobi_at_a_strongly_negative_parameter_matches_mpmath() {
        let p = Parameter::new(-300.0);
        let k = p.k();
        for (u, want) in [
            (
                0.735,
                [
                    -0.999_708_752_168_359_1,
                    0.024_133_189_552_614_74,
                    17.344_315_401_554_63,
                ],
            ),
            (
                0.73,
                [
                    -0.998_043_251_033_426,
                    -0.062_527_346_550_368_27,
                    17.315_516_142_466_3,
                ],
            ),
        ] {
            let j = jacobi(u, &p, k);
            for (got, w) in [j.sn, j.cn, j.dn].iter().zip(want) {
                assert!(
                    (got - w).abs() < 1e-14 * w.abs().max(1.0),
                    "u {u}: {got} vs {w}"
                );
            }
        }
    }

    #[test]
    fn series_and_addition_agree_with_the_agm() {
        let mut worst: f64 = 0.0;
        for &m in &[0.0, 0.3, 0.9, 0.999999, 1.0 - 1e-12, -0.5, -7.0, -300.0] {
            let p = Parameter::new(m);
            let k = p.k();
            let series = JacobiSeries::new(m);
            let mut moved_worst: f64 = 0.0;
            for i in -40..=40 {
                let h_series = i as f64 / 40.0 * series.reach;
                let got = series.eval(h_series);
                let j = jacobi(h_series, &p, k);
                for (g, w) in got.iter().zip([j.sn, j.cn, j.dn]) {
                    worst = worst.max((g - w).abs());
                }
                let h = i as f64 / 10.0 * series.reach;
                // Moving a point of the period by h.
                for &u in &[0.3 * k, -1.7 * k, 3.2 * k] {
                    let at = jacobi(u, &p, k);
                    let moved = series.step([at.sn, at.cn, at.dn], h).unwrap();
                    let want = jacobi(u + h, &p, k);
                    for (g, w) in moved.iter().zip([want.sn, want.cn, want.dn]) {
                        moved_worst = moved_worst.max((g - w).abs());
                    }
                }
            }
            // The reference is the AGM at arguments up to 3.2 K + 4 reach, itself good to
            // a few units of 10⁻¹⁵ there (for m = −300, across the quarter period where
            // the imaginary-modulus map's dn is small, within 2.8 × 10⁻¹⁵ of mpmath at 40
            // digits); from u = 0, below, the series with up to three doublings, each of
            // which at most doubles an error.
            assert!(
                moved_worst < 1e-13,
                "m {m}: moved by the addition theorem {moved_worst:e}"
            );
            for i in 0..=80 {
                let h = i as f64 / 10.0 * series.reach;
                let moved = series.step([0.0, 1.0, 1.0], h).unwrap();
                let want = jacobi(h, &p, k);
                for (g, w) in moved.iter().zip([want.sn, want.cn, want.dn]) {
                    assert!((g - w).abs() < 1e-13, "m {m}, h {h}: {g} vs {w}");
                }
            }
            assert!(series.step([0.0, 1.0, 1.0], 8.01 * series.reach).is_none());
        }
        assert!(worst < 2e-15, "series against the AGM: {worst:e}");
    }

    fn quad(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        // Composite Simpson, fine enough for smooth test integrands.
        let n = 20000;
        let h = (b - a) / n as f64;
        let mut s = g(a) + g(b);
        for i in 1..n {
            s += g(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn integrals_match_quadrature_beyond_a_quarter_period() {
        for &m in &[0.2, -3.0, 0.97] {
            let p = Parameter::new(m);
            for &n in &[0.4, -2.0, 0.999] {
                for &phi in &[0.3, 1.4, 2.9, 5.0, -1.2] {
                    let a = Amplitude::from_angle(phi);
                    let want_f = quad(|t| 1.0 / (1.0 - m * t.sin().powi(2)).sqrt(), 0.0, phi);
                    let want_d = quad(
                        |t| t.sin().powi(2) / (1.0 - m * t.sin().powi(2)).sqrt(),
                        0.0,
                        phi,
                    );
                    let want_pi = quad(
                        |t| {
                            1.0 / ((1.0 - n * t.sin().powi(2)) * (1.0 - m * t.sin().powi(2)).sqrt())
                        },
                        0.0,
                        phi,
                    );
                    assert!((f(&a, &p) - want_f).abs() < 1e-9, "F {m} {phi}");
                    assert!((d(&a, &p) - want_d).abs() < 1e-9, "D {m} {phi}");
                    let got = pi(n, 1.0 - n, &a, &p);
                    assert!(
                        (got - want_pi).abs() < 1e-8 * want_pi.abs().max(1.0),
                        "Π {n} {m} {phi}: {got} {want_pi}"
                    );
                }
            }
        }
    }
}
