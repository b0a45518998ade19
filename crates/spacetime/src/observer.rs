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

use crate::linalg::{quad, Mat4, Vec4};
use crate::Spacetime;

/// Which observer a tetrad belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverKind {
    Static,
    Zamo,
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
    let n2 = quad(&g, &u_raw, &u_raw);
    if !(n2 < 0.0) {
        let r = spacetime.radius(pos, sheet);
        let horizon = spacetime
            .horizons()
            .first()
            .map(|h| format!(" (the outer horizon is at r = {h:.6})"))
            .unwrap_or_default();
        return Err(NoObserver {
            reason: format!(
                "the camera at r = {r:.6} is inside a horizon{horizon}: no static or zero-angular-momentum observer exists there"
            ),
        });
    }
    let u = scaled(&u_raw, 1.0 / (-n2).sqrt());
    let [dr, dth, dph] = coordinate_directions(spacetime, pos, sheet, theta, phi);
    let mut legs = [[0.0; 4]; 3];
    for (k, raw) in [dr, dth, dph].iter().enumerate() {
        // Gram–Schmidt: remove the components along u (g(u,u) = −1) and earlier legs.
        let mut v = sub_projection(raw, &u, &g, -1.0);
        for leg in legs.iter().take(k) {
            v = sub_projection(&v, leg, &g, 1.0);
        }
        let n = quad(&g, &v, &v);
        if !(n > 0.0) {
            return Err(NoObserver {
                reason: "the camera's coordinate directions are degenerate here".into(),
            });
        }
        legs[k] = scaled(&v, 1.0 / n.sqrt());
    }
    Ok(Tetrad {
        kind,
        u,
        e_r: legs[0],
        e_theta: legs[1],
        e_phi: legs[2],
    })
}
