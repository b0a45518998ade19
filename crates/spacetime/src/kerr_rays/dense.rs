//! Dense states along a closed-form ray: the closely spaced points a volume emitter
//! samples, each from the one before it at a fraction of the cost of a fresh exact point.
//!
//! An exact point ([`KerrRay::point_from`]) evaluates two Jacobi functions by the AGM
//! (sines and arcsines at every level) and three to five Carlson R_J for φ, t and the
//! affine parameter, about 0.6 µs. A volume sampled every few tenths of M asks for that
//! about thirty times per ray, where an integrator step costs a third as much. Between
//! close points:
//!
//! - r and θ stay exact: the Jacobi functions of the radial and polar phases move by the
//!   addition theorem with the Maclaurin series of the step ([`JacobiSeries`]; a step of
//!   up to eight times its reach is the series at a half, quarter or eighth, doubled), to
//!   about 10⁻¹² relative over a chain (measured, against exact points).
//! - φ̃, t̄ and the affine parameter are integrals over s of known functions f of r, r′,
//!   cos θ and (cos θ)′ (below), whose first and second derivatives in s follow from
//!   r″ = R′(r)/2, r‴ = R″(r) r′/2 and (cos θ)″ = cos θ (a² − η − λ² − 2a² cos²θ) (from
//!   r′² = R(r) and (cos θ)′² = (1 − cos²θ)(η + a² cos²θ) − λ² cos²θ). A step's
//!   increment is the two-point Hermite rule of degree 5:
//!   ∫f = h(f₀ + f₁)/2 + h²(f₀′ − f₁′)/10 + h³(f₀″ + f₁″)/120 − h⁷f⁽⁶⁾/100800.
//!   Its difference from the degree-3 rule h(f₀ + f₁)/2 + h²(f₀′ − f₁′)/12 estimates that
//!   rule's error (h⁵f⁽⁴⁾/720), of which the degree-5 rule's is the fraction ≈ 0.2 (h/L)²
//!   on the functions' scale L (for λ/sin²θ, L is about sin θ in the polar phase, so on
//!   the longest steps that fraction is not small). A step whose difference exceeds
//!   [`DIFFERENCE_LIMIT`] is halved, each half with a point of its own from the series
//!   (one more Jacobi step, no R_J), down to [`MAX_HALVINGS`] levels. Without time the
//!   affine parameter is integrated alongside φ̃ on φ̃'s halvings (it weighs the
//!   emitters' samples), and an exact point, which has none of its own then, takes the
//!   last one's plus one Hermite step. Measured over 800 chains sampled like a volume
//!   (affine steps of 0.05 to 2 M, at most r/20): r within 1.4 × 10⁻¹² relative and cos θ
//!   within 3.9 × 10⁻¹⁵ of the exact points, φ̃ within 10⁻⁹ rad (1.3 × 10⁻⁸ on a chain
//!   that ends near the horizon, at r = 1.9 M), t̄ within 1.9 × 10⁻¹², the affine
//!   parameter 6 × 10⁻¹⁰ relative.
//!
//! Anything else — a step beyond the series' reach, r moving by more than half its
//! distance to the horizon, sin²θ by more than half itself, a step still above the limit
//! after the halvings, or every [`RESEED_EVERY`]-th point — gets an exact point, which
//! restarts the chain, so errors cannot pile up along it.
//!
//! The rates (Kerr–Schild φ̃ = φ + ∫a/Δ dr, t̄ = t + ∫2Mr/Δ dr; see the module docs for the
//! Boyer–Lindquist ones), with ′ = d/ds and R(r) the radial potential:
//!   φ̃′ = a(r′ − 2Mr + aλ)/Δ − λ/(1 − cos²θ),
//!   t̄′ = [2Mr r′ − (r² + a²)(r² + a² − aλ)]/Δ + a² − aλ − a² cos²θ,
//!   affine′ = (r² + a² cos²θ)/E.

use super::{KerrRay, Point, RadialBase};
use crate::elliptic::JacobiSeries;

/// The largest difference between the degree-5 and degree-3 Hermite rules on a chained
/// step (in rad, or M for t̄ and the affine parameter).
pub const DIFFERENCE_LIMIT: f64 = 1e-8;

/// How often a chained step may be halved to meet [`DIFFERENCE_LIMIT`].
pub const MAX_HALVINGS: u32 = 4;

/// An exact point at least this often along a chain.
pub const RESEED_EVERY: u32 = 32;

/// The largest relative difference between the degree-5 and degree-3 Hermite rules on a
/// chained step's affine increment where it is the only one checked (no φ̃, no t̄): the
/// affine parameter weighs an emitter's samples, which needs it to far better than the
/// 10⁻⁴ to which the samples themselves converge, not to 10⁻⁸.
pub const AFFINE_LIMIT: f64 = 1e-5;

/// What a chain follows besides r, θ and the affine parameter.
#[derive(Clone, Copy, Debug)]
struct Follow {
    /// t̄ (otherwise left at the launch's).
    time: bool,
    /// φ̃ (`false`: [`KerrRay::dense_without_azimuth`]).
    azimuth: bool,
}

/// A dense-state chain along one ray ([`KerrRay::dense`]).
#[derive(Clone, Debug)]
pub struct Dense {
    /// The series of the radial and the polar phase, made at the first chained step (most
    /// rays of a picture never take one).
    series: Option<(JacobiSeries, JacobiSeries)>,
    follow: Follow,
    last: Option<Link>,
    /// Points from the chain and exact points (counted for the tests).
    pub chained: u64,
    pub exact: u64,
}

/// The chain's last point with what the next step needs.
#[derive(Clone, Copy, Debug)]
struct Link {
    s: f64,
    knot: Knot,
    point: Point,
    since_exact: u32,
}

/// [φ̃, t̄, affine] rates f and f′, f″ (the t̄ entries 0 without time).
type Rates = [[f64; 3]; 3];

/// What a step of the chain needs at each of its ends: [sn, cn, dn] of the radial and
/// the polar phase, and the rates there.
#[derive(Clone, Copy, Debug)]
struct Knot {
    radial: [f64; 3],
    polar: [f64; 3],
    rate: Rates,
}

/// r, dr/ds and θ (cos, sin, dθ/ds) at a chained point.
#[derive(Clone, Copy, Debug)]
struct Geometry {
    r: f64,
    dr: f64,
    cos_theta: f64,
    sin_theta: f64,
    dtheta: f64,
}

impl KerrRay {
    /// A chain of dense states; `with_time` also follows t̄ (otherwise it stays at the
    /// launch's, as in [`Self::point_positional`]). The affine parameter is followed
    /// either way (from 0 at the chain's first point without time).
    pub fn dense(&self, with_time: bool) -> Dense {
        Dense {
            series: None,
            follow: Follow {
                time: with_time,
                azimuth: true,
            },
            last: None,
            chained: 0,
            exact: 0,
        }
    }

    /// A chain of dense states for an observer whose response is the same at every
    /// azimuth (`StepObserver::axisymmetric`): r, θ and the affine parameter only, φ̃ and
    /// t̄ left at the launch's, so that every state is the ray's own turned about the
    /// axis. Its exact points take the two Jacobi functions and no elliptic integral, and
    /// its steps may near the horizon (the affine rate Σ/E has no 1/Δ).
    pub fn dense_without_azimuth(&self) -> Dense {
        Dense {
            follow: Follow {
                time: false,
                azimuth: false,
            },
            ..self.dense(false)
        }
    }

    /// The point at Mino time `s` (after the chain's last one): from the last point where
    /// that is safe, else exact. `base` is the radial parts of cases 3, 4 as for
    /// [`Self::point_from`], kept up to date by exact points.
    pub fn dense_point(&self, dense: &mut Dense, s: f64, base: &mut Option<RadialBase>) -> Point {
        if dense.last.is_some() && dense.series.is_none() {
            dense.series = Some(self.series());
        }
        if let Some(link) = dense.last.and_then(|l| self.chained_link(dense, &l, s)) {
            dense.chained += 1;
            dense.last = Some(link);
            return link.point;
        }
        dense.exact += 1;
        let (point, radial, polar) = if !dense.follow.azimuth {
            let (point, jf, jr) = self.point_at_launch_azimuth(s);
            (point, [jr.sn, jr.cn, jr.dn], [jf.sn, jf.cn, jf.dn])
        } else if dense.follow.time {
            let (p, b, radial, polar) = self.point_with_phases(s, *base);
            *base = Some(b);
            (p, radial, polar)
        } else {
            let (p, b, radial, polar) = self.point_positional_with_phases(s, *base);
            if b.is_some() {
                *base = b;
            }
            (p, radial, polar)
        };
        let rate = self.rates_at(
            point.r,
            point.dr,
            point.cos_theta,
            -point.sin_theta * point.dtheta,
            dense.follow,
        );
        let mut point = point;
        if !dense.follow.time {
            // A positional point has no affine parameter of its own: it is the last one's
            // plus the Hermite rule's step (affine′ = Σ/E is smooth; the emitters weigh
            // their samples by it). In one step: an exact point follows a long jump
            // between events, the first point of a ray, or a step the chain could not
            // take; the first two are where the observer found nothing to sample, the
            // last are short.
            let (affine0, rate0, s0) = match &dense.last {
                Some(last) => (last.point.affine, last.knot.rate[2], last.s),
                None => (0.0, self.launch_rates(dense.follow)[2], 0.0),
            };
            point.affine = affine0 + hermite5(rate0, rate[2], s - s0).0;
        }
        dense.last = Some(Link {
            s,
            knot: Knot {
                radial,
                polar,
                rate,
            },
            point,
            since_exact: 0,
        });
        point
    }

    /// The rates at the launch (s = 0) without time: two Jacobi evaluations, no elliptic
    /// integral.
    fn launch_rates(&self, follow: Follow) -> Rates {
        let (r, dr, polar, cos_theta, _, _) = self.radius_and_polar(0.0);
        let (_, _, dc, _) = self.polar_from([polar.sn, polar.cn, polar.dn]);
        self.rates_at(r, dr, cos_theta, dc, follow)
    }

    /// The Maclaurin series of the radial and the polar phase.
    fn series(&self) -> (JacobiSeries, JacobiSeries) {
        (
            JacobiSeries::new(self.radial_parameter().0.m),
            JacobiSeries::new(self.apar.m),
        )
    }

    /// The step from `last` to `s` by the addition theorem and the Hermite rule, or
    /// `None` where it is not safe (see the module docs).
    fn chained_link(&self, dense: &Dense, last: &Link, s: f64) -> Option<Link> {
        if last.since_exact + 1 >= RESEED_EVERY {
            return None;
        }
        let h = s - last.s;
        let series = dense.series.as_ref()?;
        let follow = dense.follow;
        let (end, geometry) = self.knot(series, &last.knot, h, follow)?;
        let Geometry {
            r,
            dr,
            cos_theta,
            sin_theta: st,
            dtheta,
        } = geometry;
        let p0 = &last.point;
        // Neither near the horizon (the rates go as 1/Δ) nor near the axis (1/sin²θ) may
        // a step cover much of the distance to them.
        let near = (r.min(p0.r) - self.r_plus).max(0.0);
        let sin2 = (st * st).min(p0.sin_theta * p0.sin_theta);
        let (d_r, d_sin2) = (
            (r - p0.r).abs(),
            (st * st - p0.sin_theta * p0.sin_theta).abs(),
        );
        if follow.azimuth && !(d_r <= 0.5 * near && d_sin2 <= 0.5 * sin2) {
            return None;
        }
        let step = self.hermite(series, &last.knot, &end, h, follow, 0)?;
        let point = Point {
            r,
            theta: cos_theta.clamp(-1.0, 1.0).acos(),
            phi: p0.phi + step[0],
            t: p0.t + step[1],
            affine: p0.affine + step[2],
            dr,
            dtheta,
            cos_theta,
            sin_theta: st,
        };
        Some(Link {
            s,
            knot: end,
            point,
            since_exact: last.since_exact + 1,
        })
    }

    /// The point h (in s) after the knot `from`: its phases by the addition theorem, its
    /// rates, and r, θ there; `None` beyond the series' reach.
    fn knot(
        &self,
        series: &(JacobiSeries, JacobiSeries),
        from: &Knot,
        h: f64,
        follow: Follow,
    ) -> Option<(Knot, Geometry)> {
        let radial = series.0.step(from.radial, self.c * h)?;
        let polar = series.1.step(from.polar, self.omega * h)?;
        let (r, dr) = self.radius_from(radial);
        let (cos_theta, sin_theta, dc, dtheta) = self.polar_from(polar);
        let rate = self.rates_at(r, dr, cos_theta, dc, follow);
        let geometry = Geometry {
            r,
            dr,
            cos_theta,
            sin_theta,
            dtheta,
        };
        Some((
            Knot {
                radial,
                polar,
                rate,
            },
            geometry,
        ))
    }

    /// The increments of [φ̃, t̄, affine] from `a` to `b`, h apart, by the degree-5 Hermite
    /// rule where its difference from the degree-3 rule is within [`DIFFERENCE_LIMIT`]
    /// (for φ̃, and for t̄ and the affine parameter `with_time`; without time the affine
    /// parameter rides along on φ̃'s halvings: it weighs the emitters' samples and needs
    /// no more, and checking its own difference at 10⁻⁸ per unit would halve half the
    /// steps again); else the two halves, each so (a point in the middle costs one more
    /// [`Self::knot`]), down to [`MAX_HALVINGS`] levels.
    fn hermite(
        &self,
        series: &(JacobiSeries, JacobiSeries),
        a: &Knot,
        b: &Knot,
        h: f64,
        follow: Follow,
        depth: u32,
    ) -> Option<[f64; 3]> {
        // The limit on each increment's difference: all with time, φ̃ without, the affine
        // parameter without φ̃ (to [`AFFINE_LIMIT`]); ∞ for those not checked.
        let (d, unchecked) = (DIFFERENCE_LIMIT, f64::INFINITY);
        let limits = match (follow.time, follow.azimuth) {
            (true, _) => [d, d, d],
            (false, true) => [d, unchecked, unchecked],
            (false, false) => [unchecked, unchecked, AFFINE_LIMIT],
        };
        let mut step = [0.0; 3];
        let mut fine = true;
        for (i, step) in step.iter_mut().enumerate() {
            let (increment, difference) = hermite5(a.rate[i], b.rate[i], h);
            // Absolute for φ̃ (whose steps are below a radian), relative beyond a unit
            // step (t̄ and the affine parameter grow by up to r² per unit of s).
            if limits[i] < unchecked {
                fine &= difference.abs() <= limits[i] * increment.abs().max(1.0);
            }
            *step = increment;
        }
        if fine {
            return Some(step);
        }
        if depth >= MAX_HALVINGS {
            return None;
        }
        let (mid, _) = self.knot(series, a, 0.5 * h, follow)?;
        let first = self.hermite(series, a, &mid, 0.5 * h, follow, depth + 1)?;
        let second = self.hermite(series, &mid, b, 0.5 * h, follow, depth + 1)?;
        Some(std::array::from_fn(|i| first[i] + second[i]))
    }

    /// The rates at (r, r′, cos θ, (cos θ)′) with their first and second derivatives in
    /// s (module docs); φ̃ and t̄ only where followed (0 otherwise).
    fn rates_at(&self, r: f64, dr: f64, c: f64, dc: f64, follow: Follow) -> Rates {
        let (a, m, l, eta) = (self.spin, self.mass, self.lambda, self.eta);
        // R = r⁴ + A r² + B r + C: r″ = R′/2, r‴ = R″ r′/2.
        let big_a = a * a - eta - l * l;
        let big_b = 2.0 * m * (eta + (l - a) * (l - a));
        let ddr = 0.5 * ((4.0 * r * r + 2.0 * big_a) * r + big_b);
        let dddr = 0.5 * (12.0 * r * r + 2.0 * big_a) * dr;
        let ddc = c * (a * a - eta - l * l - 2.0 * a * a * c * c);
        // Δ and its derivatives in s.
        let delta = [
            r * r - 2.0 * m * r + a * a,
            2.0 * (r - m) * dr,
            2.0 * dr * dr + 2.0 * (r - m) * ddr,
        ];
        // −λ/S, S = 1 − cos²θ.
        let big_s = [1.0 - c * c, -2.0 * c * dc, -2.0 * (dc * dc + c * ddc)];
        let inv_s = 1.0 / big_s[0];
        let polar = [
            -l * inv_s,
            l * big_s[1] * inv_s * inv_s,
            l * (big_s[2] - 2.0 * big_s[1] * big_s[1] * inv_s) * inv_s * inv_s,
        ];
        let phi_radial = over_delta(
            [
                a * (dr - 2.0 * m * r + a * l),
                a * (ddr - 2.0 * m * dr),
                a * (dddr - 2.0 * m * ddr),
            ],
            delta,
        );
        let phi = if follow.azimuth {
            std::array::from_fn(|k| phi_radial[k] + polar[k])
        } else {
            [0.0; 3]
        };
        // a² cos²θ and its derivatives; the affine rate Σ/E.
        let cos2 = [
            a * a * c * c,
            2.0 * a * a * c * dc,
            2.0 * a * a * (dc * dc + c * ddc),
        ];
        let inv_e = 1.0 / self.energy;
        let affine = [
            (r * r + cos2[0]) * inv_e,
            (2.0 * r * dr + cos2[1]) * inv_e,
            (2.0 * (dr * dr + r * ddr) + cos2[2]) * inv_e,
        ];
        if !follow.time {
            return [phi, [0.0; 3], affine];
        }
        // P = (r² + a²)(r² + a² − aλ) and its r-derivatives; Q = 2Mr r′.
        let ra = r * r + a * a;
        let pp = [
            ra * (ra - a * l),
            2.0 * r * (2.0 * ra - a * l),
            12.0 * r * r + 4.0 * a * a - 2.0 * a * l,
        ];
        let t_radial = over_delta(
            [
                2.0 * m * r * dr - pp[0],
                2.0 * m * (dr * dr + r * ddr) - pp[1] * dr,
                2.0 * m * (3.0 * dr * ddr + r * dddr) - pp[2] * dr * dr - pp[1] * ddr,
            ],
            delta,
        );
        let t = [
            t_radial[0] + a * a - a * l - cos2[0],
            t_radial[1] - cos2[1],
            t_radial[2] - cos2[2],
        ];
        [phi, t, affine]
    }
}

/// The degree-5 Hermite rule's increment over h from the rates [f, f′, f″] at its ends,
/// and its difference from the degree-3 rule, h²(f₀′ − f₁′)/60 + h³(f₀″ + f₁″)/120.
fn hermite5(a: [f64; 3], b: [f64; 3], h: f64) -> (f64, f64) {
    let slopes = h * h * (a[1] - b[1]);
    let curvatures = h * h * h * (a[2] + b[2]);
    (
        0.5 * h * (a[0] + b[0]) + slopes / 10.0 + curvatures / 120.0,
        slopes / 60.0 + curvatures / 120.0,
    )
}

/// U/Δ and its first two derivatives from those of U and Δ (the quotient rule twice).
fn over_delta(u: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let inv = 1.0 / d[0];
    let g = u[0] * inv;
    let g1 = (u[1] - g * d[1]) * inv;
    let g2 = (u[2] - 2.0 * g1 * d[1] - g * d[2]) * inv;
    [g, g1, g2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kerr_newman::KerrNewman;
    use crate::launch::{bardeen_ray, CameraPlacement};
    use crate::Spacetime;
    use rand::{RngExt, SeedableRng};

    /// Rays of every kind over spins, inclinations and distances, with their Kerr hole.
    fn rays(seed: u64, count: usize) -> Vec<(KerrNewman, KerrRay)> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut out = Vec::new();
        while out.len() < count {
            let kn = KerrNewman {
                mass: 1.0,
                spin: [0.0, 0.5, 0.9, 0.998][out.len() % 4],
                charge: 0.0,
            };
            let st = Spacetime::KerrNewman(kn);
            let cam = CameraPlacement {
                distance: rng.random_range(15.0..100.0),
                inclination: rng.random_range(0.05..1.55),
                azimuth: 0.3,
            };
            let w = if out.len() % 3 == 0 { 3.0 } else { 12.0 };
            let (al, be) = (rng.random_range(-w..w), rng.random_range(-w..w));
            let Ok(start) = bardeen_ray(&st, &cam, al, be) else {
                continue;
            };
            if let Ok(ray) = KerrRay::new(&kn, &start) {
                out.push((kn, ray));
            }
        }
        out
    }

    /// The rates are the derivatives of the exact φ̃, t̄ and affine parameter, and their
    /// own first and second derivatives are those of the rates (five-point central
    /// differences: a step of 10⁻⁴ of the Mino range keeps both the truncation and the
    /// AGM's rounding, divided by the step, below 10⁻⁹).
    #[test]
    fn rates_are_the_derivatives_of_the_exact_point() {
        let mut checked = 0;
        for (_, ray) in rays(3, 200) {
            let s_end = ray.mino_end.min(20.0);
            for k in 1..8 {
                let s = s_end * k as f64 / 8.0;
                let h = 1e-4 * s_end;
                let at = |s: f64| {
                    let p = ray.point(s);
                    let d = -p.sin_theta * p.dtheta;
                    let f = ray.rates_at(
                        p.r,
                        p.dr,
                        p.cos_theta,
                        d,
                        Follow {
                            time: true,
                            azimuth: true,
                        },
                    );
                    (p, f)
                };
                let (p, f) = at(s);
                if p.r - ray.r_plus < 0.5 || p.sin_theta < 0.2 {
                    continue;
                }
                let around: Vec<_> = [-2.0, -1.0, 1.0, 2.0]
                    .iter()
                    .map(|j| at(s + j * h))
                    .collect();
                let stencil = |v: [f64; 4]| (v[0] - 8.0 * v[1] + 8.0 * v[2] - v[3]) / (12.0 * h);
                for i in 0..3 {
                    let exact = |p: &Point| [p.phi, p.t, p.affine][i];
                    let fd = [
                        stencil(std::array::from_fn(|j| exact(&around[j].0))),
                        stencil(std::array::from_fn(|j| around[j].1[i][0])),
                        stencil(std::array::from_fn(|j| around[j].1[i][1])),
                    ];
                    for d in 0..3 {
                        let scale = 1.0 + f[i][d].abs();
                        assert!(
                            (fd[d] - f[i][d]).abs() < 1e-6 * scale,
                            "{:?} quantity {i}, derivative {}: {} vs {} at r {}",
                            ray.case,
                            d + 1,
                            fd[d],
                            f[i][d],
                            p.r
                        );
                    }
                }
                checked += 1;
            }
        }
        assert!(checked > 500, "{checked} points");
    }

    /// Chained points against exact ones along rays sampled as a volume samples them
    /// (affine steps of 0.05 to 2 M, at most r/20 as the renderer's chords near the hole):
    /// r and cos θ to rounding, φ̃, t̄ and the affine parameter to the error the
    /// difference limit allows; and most points chained.
    #[test]
    fn chained_points_match_exact_points() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let mut worst = [0.0f64; 5];
        let (mut chained, mut exact) = (0, 0);
        for (_, ray) in rays(4, 400) {
            for with_time in [false, true] {
                let mut dense = ray.dense(with_time);
                let mut base = None;
                let s_end = ray.mino_end.min(40.0);
                let mut s = 0.0;
                let mut r = ray.r0;
                loop {
                    // Within the sampled radius the renderer's chords are at most r/20.
                    let step: f64 = rng.random_range(0.05..2.0f64).min(0.05 * r);
                    s += step / (r * r);
                    if s >= s_end {
                        break;
                    }
                    let p = ray.dense_point(&mut dense, s, &mut base);
                    // The positional chain follows the affine parameter too (not t̄).
                    let want = ray.point(s);
                    let want = if with_time {
                        want
                    } else {
                        Point {
                            t: ray.point_positional(s).t,
                            ..want
                        }
                    };
                    r = p.r;
                    if want.r - ray.r_plus < 1e-3 || want.r > 2.0 * ray.r0 + 50.0 {
                        break;
                    }
                    let errors = [
                        (p.r - want.r).abs() / want.r,
                        (p.cos_theta - want.cos_theta).abs(),
                        (p.phi - want.phi).abs(),
                        (p.t - want.t).abs() / (1.0 + want.t.abs()),
                        (p.affine - want.affine).abs() / (1.0 + want.affine.abs()),
                    ];
                    for (w, e) in worst.iter_mut().zip(errors) {
                        *w = w.max(e);
                    }
                }
                chained += dense.chained;
                exact += dense.exact;
            }
        }
        eprintln!("chained {chained}, exact {exact}; worst r {:e}, cos θ {:e}, φ̃ {:e}, t̄ {:e}, affine {:e}", worst[0], worst[1], worst[2], worst[3], worst[4]);
        // Measured: r 1.4 × 10⁻¹², cos θ 3.9 × 10⁻¹⁵, φ̃ 1.3 × 10⁻⁸ (a chain ending near the
        // horizon, r = 1.9 M; 10⁻⁹ elsewhere), t̄ 1.9 × 10⁻¹², the affine parameter 6 × 10⁻¹⁰.
        assert!(worst[0] < 1e-11 && worst[1] < 1e-13, "r, cos θ: {worst:?}");
        assert!(
            worst[2] < 3e-8 && worst[3] < 1e-11 && worst[4] < 3e-9,
            "φ̃, t̄, affine: {worst:?}"
        );
        assert!(chained > 3 * exact, "chained {chained}, exact {exact}");
    }

    /// The chain without azimuth (`dense_without_azimuth`, for observers that read no φ̃)
    /// against exact points along rays stepped as the `[formula]` plasma steps them in
    /// closed form (affine steps of a quarter of r) and on down to 10⁻² M from the
    /// horizon, where the chain with φ̃ restarts at every point: r and cos θ to rounding,
    /// the affine parameter to what [`AFFINE_LIMIT`] allows; φ̃ and t̄ stay at the
    /// launch's; and most points chained, near the horizon too.
    #[test]
    fn the_chain_without_azimuth_follows_r_theta_and_the_affine_parameter() {
        let mut worst = [0.0f64; 4];
        let (mut chained, mut exact, mut near) = (0, 0, 0);
        for (_, ray) in rays(11, 300) {
            let mut dense = ray.dense_without_azimuth();
            let mut base = None;
            let mut s = 0.0;
            let mut r = ray.r0;
            let mut last: Option<(f64, f64)> = None;
            loop {
                s += 0.25 * r / (r * r);
                if s >= ray.mino_end.min(40.0) {
                    break;
                }
                let before = (dense.chained, dense.exact);
                let p = ray.dense_point(&mut dense, s, &mut base);
                let want = ray.point(s);
                r = p.r;
                if want.r - ray.r_plus < 1e-2 || want.r > 2.0 * ray.r0 + 50.0 {
                    break;
                }
                assert_eq!((p.phi, p.t), (ray.phi0, ray.t0));
                // The affine increment between two states is what weighs a chord's samples.
                let increment = last.map_or(0.0, |(got, exact)| {
                    ((p.affine - got) - (want.affine - exact)).abs() / (want.affine - exact).abs()
                });
                last = Some((p.affine, want.affine));
                let errors = [
                    (p.r - want.r).abs() / want.r,
                    (p.cos_theta - want.cos_theta).abs(),
                    (p.affine - want.affine).abs() / (1.0 + want.affine.abs()),
                    increment,
                ];
                for (w, e) in worst.iter_mut().zip(errors) {
                    *w = w.max(e);
                }
                if want.r - ray.r_plus < 0.5 && dense.chained > before.0 {
                    near += 1;
                }
            }
            chained += dense.chained;
            exact += dense.exact;
        }
        eprintln!("chained {chained}, exact {exact}, chained near the horizon {near}; worst r {:e}, cos θ {:e}, affine {:e}, its increments {:e}", worst[0], worst[1], worst[2], worst[3]);
        // Measured: r 1.6 × 10⁻¹², cos θ 5 × 10⁻¹⁵, the affine parameter 6.0 × 10⁻⁶ (summed
        // over a chain), its increments 2.9 × 10⁻⁵ at worst: far below the 2 × 10⁻⁴ to which the
        // plasma's samples converge.
        assert!(worst[0] < 1e-11 && worst[1] < 1e-13, "r, cos θ: {worst:?}");
        assert!(worst[2] < 2e-5 && worst[3] < 5e-5, "affine: {worst:?}");
        assert!(chained > 3 * exact, "chained {chained}, exact {exact}");
        assert!(
            near > 100,
            "{near} points chained within 0.5 M of the horizon"
        );
    }
}
