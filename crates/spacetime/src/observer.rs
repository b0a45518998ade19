//! Observer tetrads: an orthonormal frame (e_0 = u, e_r, e_θ, e_φ) at a point, for the
//! camera.
//!
//! The observer is static (u ∝ ∂_t, the Killing vector of time translation) where ∂_t is
//! timelike; inside an ergosphere it is the zero-angular-momentum observer (ZAMO,
//! Bardeen, Press & Teukolsky 1972), u ∝ ∂_t + ω ∂_φ with ω = −g(∂_t, ∂_φ)/g(∂_φ, ∂_φ),
//! built from the same two Killing vectors in any coordinates (∂_φ = x ∂_y − y ∂_x).
//! The spatial legs come from Gram–Schmidt (with the metric) applied to the coordinate
//! directions of r, θ, φ: Boyer–Lindquist ones for the Kerr–Newman family (so that the
//! static frame is the usual Boyer–Lindquist one and image coordinates agree with
//! Bardeen's), flat spherical ones otherwise.
//!
//! Moving observers ([`Motion`], [`observer_tetrad`]) get the frame of the static
//! observer (ZAMO in an ergosphere, or the ZAMO when asked for) carried over by a pure
//! Lorentz boost ([`boost`]; Misner, Thorne & Wheeler 1973, eq. 2.45): with the observer's
//! 3-velocity v measured in that frame, γ = (1 − v²)^{−1/2},
//!   u' = γ (e_0 + v^i e_i),   e_j' = e_j + γ v_j e_0 + (γ − 1) v_j v^i e_i / v²,
//! which is orthonormal again and reduces to the reference frame as v → 0 (no rotation of
//! the picture). The motions:
//! - circular equatorial geodesics, u = u^t (ξ_t + Ω ξ_φ) with the Keplerian Ω
//!   (Bardeen, Press & Teukolsky 1972, eq. 2.16), prograde or retrograde;
//! - radial free fall from rest at infinity (the "rain" observers; Doran 2000 for Kerr):
//!   E = 1, L_z = 0, Carter Q = 0, so θ stays constant and, in ingoing Kerr–Schild
//!   spheroidal coordinates, u_μ dx^μ = −dt + u_r dr with
//!   u_r = −√(2Mr − Q²) / (√(2Mr − Q²) + √(r² + a²)), regular through the horizon
//!   ([`rain_covariant`]). Its frame keeps e_θ ∝ ∂_θ and e_φ ∝ ∂_φ (it moves radially
//!   relative to the ZAMO, whose e_θ and e_φ a radial boost leaves alone), with e_r the
//!   remaining unit vector: exactly the boosted ZAMO frame outside the horizon, and
//!   defined inside it too, where no static observer or ZAMO exists;
//! - an explicit 3-velocity relative to the static frame or the ZAMO, or an explicit
//!   4-velocity in the Kerr–Schild chart (normalised; it must be timelike and
//!   future-directed).

use crate::linalg::{quad, Mat4, Vec4};
use crate::orbits::Direction;
use crate::Spacetime;

/// Which observer a tetrad belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverKind {
    Static,
    Zamo,
    /// On a circular equatorial geodesic.
    Orbit,
    /// Falling radially from rest at infinity.
    FreeFall,
    /// Any other boosted observer (explicit velocity).
    Moving,
}

/// Which frame a 3-velocity is measured in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The static observer (u ∝ ∂_t); it must exist at the point.
    Static,
    /// The zero-angular-momentum observer.
    Zamo,
}

/// The camera observer's state of motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// Static, or the ZAMO where static is impossible (inside an ergosphere).
    Static,
    /// The zero-angular-momentum observer.
    Zamo,
    /// A circular equatorial (Keplerian) geodesic through the point.
    Orbit(Direction),
    /// Radial free fall from rest at infinity (E = 1, L_z = 0, Q = 0).
    FreeFall,
    /// 3-velocity (units of c, |v| < 1) along the reference frame's (e_r, e_θ, e_φ).
    Velocity { frame: ReferenceFrame, v: [f64; 3] },
    /// Contravariant 4-velocity components (t, x, y, z) in the spacetime's Cartesian
    /// chart, any positive scale (normalised here).
    FourVelocity(Vec4),
}

/// An orthonormal frame: contravariant components in the spacetime's Cartesian chart.
#[derive(Clone, Copy, Debug)]
pub struct Tetrad {
    pub kind: ObserverKind,
    /// e_0 = the observer's 4-velocity u^μ.
    pub u: Vec4,
    /// Outward radial leg.
    pub e_r: Vec4,
    /// Leg towards increasing θ (away from the +z axis).
    pub e_theta: Vec4,
    /// Leg towards increasing φ.
    pub e_phi: Vec4,
}

/// Why no tetrad exists at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct NoObserver {
    pub reason: String,
}

impl std::fmt::Display for NoObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}
impl std::error::Error for NoObserver {}

/// Coordinate direction vectors (∂_r, ∂_θ, ∂_φ) at `pos`; `theta`, `phi` are the angles
/// of the point (passed in so that the axis, where φ is undefined, still gets a frame).
pub fn coordinate_directions(
    spacetime: &Spacetime,
    pos: &Vec4,
    sheet: f64,
    theta: f64,
    phi: f64,
) -> [Vec4; 3] {
    if let Spacetime::KerrNewman(kn) = spacetime {
        let r = kn.radius(pos[1], pos[2], pos[3], sheet);
        let j = kn.jacobian_ks_from_bl(r, theta, phi);
        let col = |c: usize| [j[0][c], j[1][c], j[2][c], j[3][c]];
        return [col(1), col(2), col(3)];
    }
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    [
        [0.0, st * cp, st * sp, ct],
        [0.0, ct * cp, ct * sp, -st],
        [0.0, -sp, cp, 0.0],
    ]
}

fn scaled(v: &Vec4, s: f64) -> Vec4 {
    [v[0] * s, v[1] * s, v[2] * s, v[3] * s]
}

fn sub_projection(v: &Vec4, e: &Vec4, g: &Mat4, sign: f64) -> Vec4 {
    // v − sign·g(v, e) e, where sign = g(e, e) = ±1 for a unit vector.
    let c = sign * quad(g, v, e);
    [
        v[0] - c * e[0],
        v[1] - c * e[1],
        v[2] - c * e[2],
        v[3] - c * e[3],
    ]
}

/// The camera's local frame at `pos` (angles `theta`, `phi` of the point).
pub fn local_tetrad(
    spacetime: &Spacetime,
    pos: &Vec4,
    sheet: f64,
    theta: f64,
    phi: f64,
) -> Result<Tetrad, NoObserver> {
    let g = spacetime.g_cov(pos, sheet);
    if g.iter().flatten().any(|v| !v.is_finite()) {
        return Err(NoObserver {
            reason: "the metric is not finite at the camera".into(),
        });
    }
    let xi_t: Vec4 = [1.0, 0.0, 0.0, 0.0];
    let xi_phi: Vec4 = [0.0, -pos[2], pos[1], 0.0];
    let g_tt = g[0][0];
    let (kind, u_raw) = if g_tt < -1e-12 {
        (ObserverKind::Static, xi_t)
    } else {
        let g_pp = quad(&g, &xi_phi, &xi_phi);
        let g_tp = quad(&g, &xi_t, &xi_phi);
        if g_pp <= 0.0 {
            return Err(NoObserver {
                reason:
                    "no static or zero-angular-momentum observer exists here (g_tt ≥ 0 on the axis)"
                        .into(),
            });
        }
        let omega = -g_tp / g_pp;
        let v = [1.0, omega * xi_phi[1], omega * xi_phi[2], 0.0];
        (ObserverKind::Zamo, v)
    };
    unit_frame(
        &g,
        kind,
        &u_raw,
        coordinate_directions(spacetime, pos, sheet, theta, phi),
        || inside_horizon_reason(spacetime, pos, sheet, "static or zero-angular-momentum"),
    )
}

/// The frame of the observer moving along `u_raw` (normalised here), its legs from the
/// coordinate directions `dirs`; `inside` says why there is none where `u_raw` is not
/// timelike.
fn unit_frame(
    g: &Mat4,
    kind: ObserverKind,
    u_raw: &Vec4,
    dirs: [Vec4; 3],
    inside: impl FnOnce() -> String,
) -> Result<Tetrad, NoObserver> {
    let n2 = quad(g, u_raw, u_raw);
    if !(n2 < 0.0) {
        return Err(NoObserver { reason: inside() });
    }
    let u = scaled(u_raw, 1.0 / (-n2).sqrt());
    let [e_r, e_theta, e_phi] = legs_from(g, &u, dirs)?;
    Ok(Tetrad {
        kind,
        u,
        e_r,
        e_theta,
        e_phi,
    })
}

/// Orthonormal legs (e_r, e_θ, e_φ) orthogonal to the unit timelike `u`, by Gram–Schmidt
/// of the coordinate directions (r first).
fn legs_from(g: &Mat4, u: &Vec4, dirs: [Vec4; 3]) -> Result<[Vec4; 3], NoObserver> {
    let mut legs = [[0.0; 4]; 3];
    for (k, raw) in dirs.iter().enumerate() {
        let mut v = sub_projection(raw, u, g, -1.0);
        for leg in legs.iter().take(k) {
            v = sub_projection(&v, leg, g, 1.0);
        }
        let n = quad(g, &v, &v);
        if !(n > 0.0) {
            return Err(NoObserver {
                reason: "the camera's coordinate directions are degenerate here".into(),
            });
        }
        legs[k] = scaled(&v, 1.0 / n.sqrt());
    }
    Ok(legs)
}

/// The zero-angular-momentum observer's frame at `pos` (on the axis: the static one),
/// outside any horizon.
pub fn zamo_tetrad(
    spacetime: &Spacetime,
    pos: &Vec4,
    sheet: f64,
    theta: f64,
    phi: f64,
) -> Result<Tetrad, NoObserver> {
    let g = spacetime.g_cov(pos, sheet);
    let xi_phi: Vec4 = [0.0, -pos[2], pos[1], 0.0];
    let g_pp = quad(&g, &xi_phi, &xi_phi);
    let g_tp = quad(&g, &[1.0, 0.0, 0.0, 0.0], &xi_phi);
    let omega = if g_pp > 1e-300 { -g_tp / g_pp } else { 0.0 };
    let u_raw = [1.0, omega * xi_phi[1], omega * xi_phi[2], 0.0];
    unit_frame(
        &g,
        ObserverKind::Zamo,
        &u_raw,
        coordinate_directions(spacetime, pos, sheet, theta, phi),
        || inside_horizon_reason(spacetime, pos, sheet, "zero-angular-momentum"),
    )
}

fn inside_horizon_reason(spacetime: &Spacetime, pos: &Vec4, sheet: f64, who: &str) -> String {
    let r = spacetime.radius(pos, sheet);
    let horizon = spacetime
        .horizons()
        .first()
        .map(|h| format!(" (the outer horizon is at r = {h:.6})"))
        .unwrap_or_default();
    format!("the camera at r = {r:.6} is inside a horizon{horizon}: no {who} observer exists there")
}

/// The pure Lorentz boost of `frame` to an observer moving with 3-velocity `v` (units
/// of c) along the frame's (e_r, e_θ, e_φ) (MTW eq. 2.45); exact for any orthonormal
/// frame, so no metric is needed.
pub fn boost(frame: &Tetrad, v: [f64; 3], kind: ObserverKind) -> Tetrad {
    let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let gamma = 1.0 / (1.0 - v2).sqrt();
    let legs = [frame.e_r, frame.e_theta, frame.e_phi];
    let mut u = scaled(&frame.u, gamma);
    for (vi, e) in v.iter().zip(&legs) {
        for mu in 0..4 {
            u[mu] += gamma * vi * e[mu];
        }
    }
    // (γ − 1)/v², written as γ²/(γ + 1) so that it stays exact as v → 0.
    let c = gamma * gamma / (gamma + 1.0);
    let mut new_legs = legs;
    for (j, leg) in new_legs.iter_mut().enumerate() {
        for mu in 0..4 {
            let along: f64 = v.iter().zip(&legs).map(|(vi, e)| vi * e[mu]).sum();
            leg[mu] += gamma * v[j] * frame.u[mu] + c * v[j] * along;
        }
    }
    Tetrad {
        kind,
        u,
        e_r: new_legs[0],
        e_theta: new_legs[1],
        e_phi: new_legs[2],
    }
}

/// The 3-velocity of the observer `u` measured in `frame`: v^i = g(u, e_i) / γ with
/// γ = −g(u, e_0).
pub fn relative_velocity(g: &Mat4, frame: &Tetrad, u: &Vec4) -> [f64; 3] {
    let gamma = -quad(g, u, &frame.u);
    [
        quad(g, u, &frame.e_r) / gamma,
        quad(g, u, &frame.e_theta) / gamma,
        quad(g, u, &frame.e_phi) / gamma,
    ]
}

/// Covariant 4-velocity of the rain observer (radial free fall from rest at infinity:
/// E = 1, L_z = 0, Q = 0) of a Kerr–Newman spacetime at Cartesian Kerr–Schild `pos`
/// (home sheet, M > 0, 2Mr > Q²). In ingoing Kerr–Schild spheroidal coordinates the
/// Boyer–Lindquist u = −dt + (−√R/Δ) dr, R = (r² + a²)(2Mr − Q²), becomes
/// u = −dt + u_r dr with u_r = (2Mr − Q² − √R)/Δ = −A/(A + B), A = √(2Mr − Q²),
/// B = √(r² + a²) (Δ = B² − A²), and dr = (r x dx + r y dy + (r² + a²) z/r dz)/Σ.
pub fn rain_covariant(kn: &crate::kerr_newman::KerrNewman, pos: &Vec4) -> Result<Vec4, NoObserver> {
    let (m, a, q) = (kn.mass, kn.spin, kn.charge);
    let (x, y, z) = (pos[1], pos[2], pos[3]);
    let r = kn.radius(x, y, z, 1.0);
    let a2 = 2.0 * m * r - q * q;
    if !(m > 0.0) || !(r > 0.0) || !(a2 > 0.0) {
        return Err(NoObserver {
            reason: format!(
                "no observer falling from rest at infinity reaches r = {r:.6} (it needs 2Mr > Q² and M > 0: gravity must attract there)"
            ),
        });
    }
    let big_a = a2.sqrt();
    let big_b = (r * r + a * a).sqrt();
    let u_r = -big_a / (big_a + big_b);
    let sigma = r * r + a * a * z * z / (r * r);
    let dr = [
        r * x / sigma,
        r * y / sigma,
        (r * r + a * a) * z / (r * sigma),
    ];
    Ok([-1.0, u_r * dr[0], u_r * dr[1], u_r * dr[2]])
}

/// The rain observer's frame: u from [`rain_covariant`], e_θ ∝ ∂_θ, e_φ ∝ ∂_φ (both
/// orthogonal to u since u_θ = u_φ = 0), e_r the remaining unit vector, pointing
/// outwards. Outside the horizon this is the boosted ZAMO frame (tested); it is regular
/// through the horizon.
pub fn free_fall_tetrad(
    spacetime: &Spacetime,
    pos: &Vec4,
    sheet: f64,
    theta: f64,
    phi: f64,
) -> Result<Tetrad, NoObserver> {
    let g = spacetime.g_cov(pos, sheet);
    let (u, dirs) = match spacetime {
        Spacetime::KerrNewman(kn) if kn.mass != 0.0 => {
            if sheet < 0.0 {
                return Err(NoObserver {
                    reason: "no free-fall observer from rest at infinity on the r < 0 sheet"
                        .into(),
                });
            }
            let u_cov = rain_covariant(kn, pos)?;
            let u = crate::linalg::mat_vec(&spacetime.g_con(pos, sheet), &u_cov);
            let r = kn.radius(pos[1], pos[2], pos[3], sheet);
            let j = kn.jacobian_ks_from_bl(r, theta, phi);
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            // ∂_r at fixed Kerr–Schild t and φ̃ (spacelike everywhere), ∂_θ, ∂_φ.
            let d_r = [0.0, st * cp, st * sp, ct];
            let col = |c: usize| [j[0][c], j[1][c], j[2][c], j[3][c]];
            (u, [d_r, col(2), col(3)])
        }
        Spacetime::Flat | Spacetime::Ellis(_) => {
            // No gravity at infinity-rest: the free-falling observer from rest at
            // infinity stays at rest (g_tt = −1 everywhere in both).
            let t = local_tetrad(spacetime, pos, sheet, theta, phi)?;
            return Ok(Tetrad {
                kind: ObserverKind::FreeFall,
                ..t
            });
        }
        _ => {
            return Err(NoObserver {
                reason: format!(
                    "free fall from rest at infinity is available for the Kerr–Newman family, flat space and the Ellis wormhole, not for spacetime \"{}\"",
                    spacetime.name()
                ),
            })
        }
    };
    let n2 = quad(&g, &u, &u);
    if !(n2 < 0.0) || !(u[0] > 0.0) {
        return Err(NoObserver {
            reason: "the free-fall 4-velocity is not timelike and future-directed here".into(),
        });
    }
    let u = scaled(&u, 1.0 / (-n2).sqrt());
    // θ and φ legs first (exact coordinate directions), then r as the complement.
    let [e_theta, e_phi, e_r] = legs_from(&g, &u, [dirs[1], dirs[2], dirs[0]])?;
    Ok(Tetrad {
        kind: ObserverKind::FreeFall,
        u,
        e_r,
        e_theta,
        e_phi,
    })
}

/// The frame of an observer with the given motion at `pos` (angles `theta`, `phi`).
pub fn observer_tetrad(
    spacetime: &Spacetime,
    pos: &Vec4,
    sheet: f64,
    theta: f64,
    phi: f64,
    motion: Motion,
) -> Result<Tetrad, NoObserver> {
    let g = spacetime.g_cov(pos, sheet);
    match motion {
        Motion::Static => local_tetrad(spacetime, pos, sheet, theta, phi),
        Motion::Zamo => zamo_tetrad(spacetime, pos, sheet, theta, phi),
        Motion::FreeFall => free_fall_tetrad(spacetime, pos, sheet, theta, phi),
        Motion::Orbit(direction) => {
            let r = spacetime.radius(pos, sheet);
            if pos[3].abs() > 1e-9 * r.abs().max(1.0) {
                return Err(NoObserver {
                    reason: "circular orbits are equatorial: the camera must be at inclination 90°"
                        .into(),
                });
            }
            let omega = spacetime
                .keplerian_omega(r, direction)
                .ok_or_else(|| NoObserver {
                    reason: format!("no circular geodesic exists at r = {r:.6} in this spacetime"),
                })?;
            let u_raw = [1.0, -omega * pos[2], omega * pos[1], 0.0];
            let n2 = quad(&g, &u_raw, &u_raw);
            if !(n2 < 0.0) {
                return Err(NoObserver {
                    reason: format!(
                        "the circular orbit at r = {r:.6} is not timelike (it is inside the photon orbit)"
                    ),
                });
            }
            let u = scaled(&u_raw, 1.0 / (-n2).sqrt());
            let frame = local_tetrad(spacetime, pos, sheet, theta, phi)?;
            let v = relative_velocity(&g, &frame, &u);
            Ok(boost(&frame, v, ObserverKind::Orbit))
        }
        Motion::Velocity { frame, v } => {
            let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if !(v2 < 1.0) || v.iter().any(|c| !c.is_finite()) {
                return Err(NoObserver {
                    reason: format!(
                        "the speed must be below c (|v| < 1), got |v| = {:.9}",
                        v2.sqrt()
                    ),
                });
            }
            let reference = match frame {
                ReferenceFrame::Zamo => zamo_tetrad(spacetime, pos, sheet, theta, phi)?,
                ReferenceFrame::Static => {
                    let t = local_tetrad(spacetime, pos, sheet, theta, phi)?;
                    if t.kind != ObserverKind::Static {
                        return Err(NoObserver {
                            reason: "no static observer exists here (inside the ergosphere): measure the velocity against the ZAMO".into(),
                        });
                    }
                    t
                }
            };
            Ok(boost(&reference, v, ObserverKind::Moving))
        }
        Motion::FourVelocity(u_raw) => {
            if u_raw.iter().any(|c| !c.is_finite()) {
                return Err(NoObserver {
                    reason: "the 4-velocity components must be finite".into(),
                });
            }
            let n2 = quad(&g, &u_raw, &u_raw);
            if !(n2 < 0.0) {
                return Err(NoObserver {
                    reason: format!(
                        "the 4-velocity is not timelike (g(u, u) = {n2:.6e} ≥ 0): no observer moves at or faster than light"
                    ),
                });
            }
            if !(u_raw[0] > 0.0) {
                return Err(NoObserver {
                    reason:
                        "the 4-velocity points to the past (u^t ≤ 0): give a future-directed one"
                            .into(),
                });
            }
            let u = scaled(&u_raw, 1.0 / (-n2).sqrt());
            let frame = local_tetrad(spacetime, pos, sheet, theta, phi)?;
            let v = relative_velocity(&g, &frame, &u);
            Ok(boost(&frame, v, ObserverKind::Moving))
        }
    }
}

/// Where the rain observer through radius `r0` (polar angle `theta`) is after proper time
/// `tau` ≥ 0: its radius and the change of its Kerr–Schild azimuth φ̃. Along the
/// worldline dτ/dr = −Σ/√((r² + a²)(2Mr − Q²)) and dφ̃/dr = a/(B(A + B)) (see
/// [`rain_covariant`]; both regular through the horizon). `None` if the observer reaches
/// `r_min` before `tau`; the second value is then the proper time it takes to get there.
pub fn rain_position(
    kn: &crate::kerr_newman::KerrNewman,
    r0: f64,
    theta: f64,
    tau: f64,
    r_min: f64,
) -> Result<(f64, f64), f64> {
    let (m, a, q) = (kn.mass, kn.spin, kn.charge);
    let cos2 = theta.cos().powi(2);
    // Integrands in s = √r (dr = 2s ds), which removes the 1/√r of Kerr at r → 0.
    let dtau_ds = |s: f64| {
        let r = s * s;
        let sigma = r * r + a * a * cos2;
        2.0 * s * sigma / ((r * r + a * a) * (2.0 * m * r - q * q)).max(1e-300).sqrt()
    };
    let dphi_ds = |s: f64| {
        let r = s * s;
        let big_a = (2.0 * m * r - q * q).max(0.0).sqrt();
        let big_b = (r * r + a * a).sqrt();
        2.0 * s * a / (big_b * (big_a + big_b))
    };
    let tau_to = |r: f64| simpson(&dtau_ds, r.sqrt(), r0.sqrt(), 2048);
    let total = tau_to(r_min);
    if tau > total {
        return Err(total);
    }
    // τ(r) decreases monotonically in r: bisection.
    let (mut lo, mut hi) = (r_min, r0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if tau_to(mid) > tau {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * r0 {
            break;
        }
    }
    let r = 0.5 * (lo + hi);
    Ok((r, -simpson(&dphi_ds, r.sqrt(), r0.sqrt(), 2048)))
}

/// Composite Simpson rule with n (even) intervals.
fn simpson(f: &impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    if b <= a {
        return 0.0;
    }
    let h = (b - a) / n as f64;
    let mut sum = f(a) + f(b);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(a + h * i as f64);
    }
    sum * h / 3.0
}
