//! Circular equatorial orbits of stationary, axisymmetric, reflection-symmetric
//! spacetimes, from the equatorial metric functions alone.
//!
//! For a metric whose equatorial plane has ds² = g_tt dt² + 2 g_tφ dt dφ + g_φφ dφ² + …,
//! a circular geodesic has angular velocity (Bardeen, Press & Teukolsky 1972, eq. 2.14
//! in general form)
//!   Ω± = [−g_tφ' ± √(g_tφ'² − g_tt' g_φφ')] / g_φφ'          (' = d/dr),
//! energy and angular momentum per unit mass
//!   E = −(g_tt + g_tφ Ω)/N,  L = (g_tφ + g_φφ Ω)/N,  N = √(−(g_tt + 2 g_tφ Ω + g_φφ Ω²)).
//! A circular photon orbit is where the same Ω makes the orbit null (N = 0); the ISCO is
//! where E(r) is smallest (dE/dr = 0 from outside). These general formulae serve every
//! built-in spacetime and user-defined ones; Kerr's closed forms are in [`kerr`] and the
//! tests check one against the other.

use std::ops::Range;

/// Equatorial metric functions and their radial derivatives at one radius.
#[derive(Clone, Copy, Debug)]
pub struct EquatorialMetric {
    pub g_tt: f64,
    pub g_tphi: f64,
    pub g_phiphi: f64,
    pub d_g_tt: f64,
    pub d_g_tphi: f64,
    pub d_g_phiphi: f64,
    /// g^{rr} = ∇r·∇r: the same in every chart that differs by t → t + f(r),
    /// φ → φ + h(r) (Boyer–Lindquist and Kerr–Schild alike); 1/g_rr where g_tr = g_rφ = 0.
    pub g_rr_con: f64,
}

/// Direction of an orbit relative to the spin (for a = 0 both give the same radius).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Prograde,
    Retrograde,
}

impl EquatorialMetric {
    /// Angular velocity dφ/dt of the circular geodesic, `None` where none exists
    /// (repulsive gravity, or the discriminant is negative).
    /// Prograde means Ω has the sign of the frame dragging (of +φ when there is none).
    pub fn omega(&self, direction: Direction) -> Option<f64> {
        let disc = self.d_g_tphi * self.d_g_tphi - self.d_g_tt * self.d_g_phiphi;
        if !(disc >= 0.0) || self.d_g_phiphi == 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let plus = (-self.d_g_tphi + s) / self.d_g_phiphi;
        let minus = (-self.d_g_tphi - s) / self.d_g_phiphi;
        // With g_tφ < 0 (dragging towards +φ) the + root is the prograde one; when the
        // dragging is reversed (a < 0) the roles swap.
        let prograde_is_plus = self.g_tphi <= 0.0;
        let om = match (direction, prograde_is_plus) {
            (Direction::Prograde, true) | (Direction::Retrograde, false) => plus,
            _ => minus,
        };
        if self.d_g_tt == 0.0 && self.d_g_tphi == 0.0 {
            return None; // no force: no circular geodesics
        }
        om.is_finite().then_some(om)
    }

    /// −(g_tt + 2 g_tφ Ω + g_φφ Ω²): positive for a timelike orbit, zero for a null one.
    pub fn norm_squared(&self, om: f64) -> f64 {
        -(self.g_tt + 2.0 * self.g_tphi * om + self.g_phiphi * om * om)
    }

    /// √(−g) of the equatorial (t, r, φ) block, e^{ν+ψ+μ} of Page & Thorne (1974, eq. 5):
    /// √(−(g_tt g_φφ − g_tφ²)/g^{rr}); r for Kerr and Reissner–Nordström.
    pub fn volume_element(&self) -> f64 {
        (-(self.g_tt * self.g_phiphi - self.g_tphi * self.g_tphi) / self.g_rr_con).sqrt()
    }

    /// Specific energy and angular momentum of the circular geodesic, `None` where it
    /// is not timelike.
    pub fn energy_angular_momentum(&self, direction: Direction) -> Option<(f64, f64)> {
        let om = self.omega(direction)?;
        let n2 = self.norm_squared(om);
        if !(n2 > 0.0) {
            return None;
        }
        let n = n2.sqrt();
        Some((
            -(self.g_tt + self.g_tphi * om) / n,
            (self.g_tphi + self.g_phiphi * om) / n,
        ))
    }
}

/// Outermost radius in (r_min, r_max) where `f` changes sign, refined by bisection to
/// full precision. Scans logarithmically from r_max inwards.
pub fn outermost_root(f: impl Fn(f64) -> Option<f64>, r_min: f64, r_max: f64) -> Option<f64> {
    let n = 4000;
    let ratio = (r_min / r_max).powf(1.0 / n as f64);
    let mut r_hi = r_max;
    let mut f_hi = f(r_hi)?;
    for _ in 0..n {
        let r_lo = r_hi * ratio;
        let Some(f_lo) = f(r_lo) else {
            return None;
        };
        if f_lo == 0.0 {
            return Some(r_lo);
        }
        if (f_lo < 0.0) != (f_hi < 0.0) {
            return Some(bisect(&f, r_lo, r_hi, f_lo));
        }
        r_hi = r_lo;
        f_hi = f_lo;
    }
    None
}

fn bisect(f: &impl Fn(f64) -> Option<f64>, mut lo: f64, mut hi: f64, f_lo: f64) -> f64 {
    let lo_negative = f_lo < 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        match f(mid) {
            Some(v) if (v < 0.0) == lo_negative => lo = mid,
            _ => hi = mid,
        }
    }
    0.5 * (lo + hi)
}

/// The circular photon orbit: outermost radius where the circular geodesic becomes null.
/// `metric(r)` gives the equatorial functions; it is looked for in `radii`, whose start
/// is just outside the horizon or the singularity.
pub fn photon_orbit(
    metric: impl Fn(f64) -> EquatorialMetric,
    direction: Direction,
    radii: Range<f64>,
) -> Option<f64> {
    outermost_root(
        |r| {
            let m = metric(r);
            let om = m.omega(direction)?;
            Some(m.norm_squared(om))
        },
        radii.start,
        radii.end,
    )
}

/// The innermost stable circular orbit: where dE/dr = 0 outside the photon orbit.
/// dE/dr comes from a central difference of the exact E(r) (the metric derivatives
/// themselves are exact); the root is refined by bisection.
pub fn isco(
    metric: impl Fn(f64) -> EquatorialMetric,
    direction: Direction,
    radii: Range<f64>,
) -> Option<f64> {
    let energy = |r: f64| metric(r).energy_angular_momentum(direction).map(|(e, _)| e);
    outermost_root(
        |r| {
            let h = 1e-5 * r;
            let (ep, em) = (energy(r + h)?, energy(r - h)?);
            Some(ep - em)
        },
        radii.start,
        radii.end,
    )
    .map(|r0| {
        // Refine the minimum of E with golden-section search around the bracket found.
        golden_section_minimum(
            |r| energy(r).unwrap_or(f64::INFINITY),
            r0 * 0.995,
            r0 * 1.005,
        )
    })
}

/// The minimum of a unimodal `f` on [a, b] by golden-section search, to ~10⁻¹³ of |b|
/// (at most 200 evaluations). For a maximum, pass −f.
pub fn golden_section_minimum(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() < 1e-13 * b.abs() {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// Closed forms for Kerr (Q = 0, M > 0), in units of M.
pub mod kerr {
    use super::Direction;

    /// Equatorial circular photon orbit, r = 2M[1 + cos(⅔ arccos(∓a/M))] (Bardeen et al.
    /// 1972, eq. 2.18) for |a| ≤ M; for |a| > M only the retrograde orbit survives outside
    /// the ring, r = 2M[1 + cosh(⅔ arccosh(|a|/M))].
    pub fn photon_orbit(mass: f64, spin: f64, direction: Direction) -> Option<f64> {
        let chi = spin / mass;
        let s = match direction {
            Direction::Prograde => -chi.abs(),
            Direction::Retrograde => chi.abs(),
        };
        if s.abs() <= 1.0 {
            Some(2.0 * mass * (1.0 + ((2.0 / 3.0) * s.acos()).cos()))
        } else if s > 1.0 {
            Some(2.0 * mass * (1.0 + ((2.0 / 3.0) * s.acosh()).cosh()))
        } else {
            None
        }
    }

    /// ISCO (Bardeen, Press & Teukolsky 1972, eq. 2.21), |a| ≤ M.
    pub fn isco(mass: f64, spin: f64, direction: Direction) -> Option<f64> {
        let chi = (spin / mass).abs();
        if chi > 1.0 {
            return None;
        }
        let z1 = 1.0 + (1.0 - chi * chi).cbrt() * ((1.0 + chi).cbrt() + (1.0 - chi).cbrt());
        let z2 = (3.0 * chi * chi + z1 * z1).sqrt();
        let root = ((3.0 - z1) * (3.0 + z1 + 2.0 * z2)).sqrt();
        Some(
            mass * match direction {
                Direction::Prograde => 3.0 + z2 - root,
                Direction::Retrograde => 3.0 + z2 + root,
            },
        )
    }

    /// Keplerian angular velocity Ω = ±√M/(r^{3/2} ± a√M) (Bardeen et al. 1972, eq. 2.16).
    pub fn omega(mass: f64, spin: f64, r: f64, direction: Direction) -> f64 {
        let sm = mass.sqrt();
        let sign = if spin >= 0.0 { 1.0 } else { -1.0 };
        let r32 = r * r.sqrt();
        match direction {
            Direction::Prograde => sign * sm / (r32 + spin.abs() * sm),
            Direction::Retrograde => -sign * sm / (r32 - spin.abs() * sm),
        }
    }
}
