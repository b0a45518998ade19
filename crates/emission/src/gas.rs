//! How the disk's gas moves, and the photon energy it measures.
//!
//! Outside the innermost stable circular orbit the gas is on circular equatorial
//! geodesics, u = u^t (ξ_t + Ω ξ_φ) with the Keplerian Ω(r) of the spacetime
//! (ξ_t = ∂_t, ξ_φ = x ∂_y − y ∂_x, the Killing vectors). Inside the ISCO no circular orbit
//! is stable and the gas falls: it follows the plunging geodesic that leaves the ISCO with
//! the ISCO's specific energy and angular momentum (Cunningham 1975, ApJ 202, 788), which
//! it keeps since both are conserved:
//!
//!   u·ξ_t = −E_isco,  u·ξ_φ = L_isco,  u·u = −1,  u·∇r < 0 (infalling), u^θ = 0.
//!
//! Written as u = A ξ_t + B ξ_φ + C ∇r (∇r is orthogonal to both Killing vectors, since r
//! does not change along them), the first two conditions are a 2 × 2 system in the
//! Killing block G = [[g(ξ_t, ξ_t), g(ξ_t, ξ_φ)], [g(ξ_t, ξ_φ), g(ξ_φ, ξ_φ)]]:
//! G (A, B) = (−E, L); then u·u = −A E + B L + C² g^{rr} = −1 fixes C = −√((−1 + AE − BL)/g^{rr})
//! (g^{rr} = ∇r·∇r). (A, B) are the Boyer–Lindquist u^t and u^φ (the BL chart is block
//! diagonal), so the gas turns at dφ/dt = B/A. At the ISCO C = 0 and u is the circular
//! orbit's: velocity and redshift are continuous there. The same construction holds in any
//! stationary axisymmetric spacetime whose ISCO exists; it needs only the metric at the
//! point, so off the plane (a thick disk) the gas at radius r moves with the equatorial
//! plunge's E and L at that point (where rounding off the plane leaves no room for C, it
//! keeps C = 0, normalised).
//!
//! Where a spacetime has no ISCO (negative mass, flat space, the wormhole: no stable
//! circular geodesics at all), the gas is on the circular orbit where one exists and at
//! rest with the local zero-angular-momentum observer where none does.

use spacetime::linalg::Vec4;
use spacetime::{Direction, Spacetime};

/// The plunge inside the ISCO: its radius and the circular orbit's E and L there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plunge {
    pub r_isco: f64,
    pub energy: f64,
    pub angular_momentum: f64,
}

/// How the gas of a disk in `direction` moves (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct GasMotion {
    pub direction: Direction,
    pub plunge: Option<Plunge>,
}

/// The Killing block at a point: g(ξ_t, ξ_t), g(ξ_t, ξ_φ), g(ξ_φ, ξ_φ) from g_μν in
/// Cartesian components, with ξ_φ = (0, −y, x, 0).
fn killing_block(g: &[[f64; 4]; 4], pos: &Vec4) -> (f64, f64, f64) {
    let (x, y) = (pos[1], pos[2]);
    (
        g[0][0],
        -y * g[0][1] + x * g[0][2],
        y * y * g[1][1] - 2.0 * x * y * g[1][2] + x * x * g[2][2],
    )
}

/// ∇r: the Cartesian gradient of the spacetime's radial coordinate. Kerr–Newman's
/// spheroidal r solves r⁴ − (R² − a²) r² − a² z² = 0, so
/// ∂r/∂x = x r/(2r² − R² + a²) (likewise y), ∂r/∂z = z (r² + a²)/(r (2r² − R² + a²));
/// elsewhere r = |x|.
pub fn radius_gradient(spacetime: &Spacetime, pos: &Vec4, r: f64) -> [f64; 3] {
    let (x, y, z) = (pos[1], pos[2], pos[3]);
    match spacetime {
        Spacetime::KerrNewman(kn) if kn.spin != 0.0 => {
            let a2 = kn.spin * kn.spin;
            let d = 2.0 * r * r - (x * x + y * y + z * z) + a2;
            [x * r / d, y * r / d, z * (r * r + a2) / (r * d)]
        }
        _ => {
            let n = (x * x + y * y + z * z).sqrt();
            [x / n, y / n, z / n]
        }
    }
}

impl GasMotion {
    /// The motion of a disk's gas in `direction`: circular outside the ISCO, plunging
    /// inside it where the spacetime has one.
    pub fn new(spacetime: &Spacetime, direction: Direction) -> GasMotion {
        let plunge = spacetime.isco(direction).and_then(|r_isco| {
            let (energy, angular_momentum) = spacetime
                .equatorial(r_isco)?
                .energy_angular_momentum(direction)?;
            Some(Plunge {
                r_isco,
                energy,
                angular_momentum,
            })
        });
        GasMotion { direction, plunge }
    }

    /// The plunge, if the gas at radius r is inside the ISCO.
    #[inline]
    fn plunging(&self, r: f64) -> Option<&Plunge> {
        self.plunge.as_ref().filter(|p| r < p.r_isco)
    }

    /// dφ/dt of the gas at radius r in the equatorial plane (the rotation of the disk's
    /// pattern): Keplerian outside the ISCO, B/A of the plunge inside; 0 where the gas
    /// has no orbit.
    pub fn omega(&self, spacetime: &Spacetime, r: f64) -> f64 {
        if let Some(p) = self.plunging(r) {
            if let Some(eq) = spacetime.equatorial(r) {
                let (a, b) = solve_killing(eq.g_tt, eq.g_tphi, eq.g_phiphi, p);
                if a != 0.0 && (b / a).is_finite() {
                    return b / a;
                }
            }
        }
        spacetime.keplerian_omega(r, self.direction).unwrap_or(0.0)
    }

    /// The gas 4-velocity u^μ (Cartesian chart components) at `pos`, radius r; `None`
    /// where no timelike motion of the model exists there.
    pub fn velocity(&self, spacetime: &Spacetime, pos: &Vec4, sheet: f64, r: f64) -> Option<Vec4> {
        let g = spacetime.g_cov(pos, sheet);
        self.velocity_with(spacetime, &g, pos, sheet, r)
    }

    /// [`Self::velocity`] with g_μν at `pos` already at hand.
    fn velocity_with(
        &self,
        spacetime: &Spacetime,
        g: &[[f64; 4]; 4],
        pos: &Vec4,
        sheet: f64,
        r: f64,
    ) -> Option<Vec4> {
        let (g_tt, g_tp, g_pp) = killing_block(g, pos);
        let xi_phi = [0.0, -pos[2], pos[1], 0.0];
        let combine = |a: f64, b: f64, c: f64, grad_up: &Vec4| -> Vec4 {
            std::array::from_fn(|m| a * f64::from(m == 0) + b * xi_phi[m] + c * grad_up[m])
        };
        if let Some(p) = self.plunging(r) {
            let (a, b) = solve_killing(g_tt, g_tp, g_pp, p);
            let g_con = spacetime.g_con(pos, sheet);
            let dr = radius_gradient(spacetime, pos, r);
            let grad_up: Vec4 = std::array::from_fn(|m| {
                g_con[m][1] * dr[0] + g_con[m][2] * dr[1] + g_con[m][3] * dr[2]
            });
            let g_rr = grad_up[1] * dr[0] + grad_up[2] * dr[1] + grad_up[3] * dr[2];
            let killing_norm = -a * p.energy + b * p.angular_momentum;
            let c2 = (-1.0 - killing_norm) / g_rr;
            return if c2 >= 0.0 && g_rr > 0.0 {
                Some(combine(a, b, -c2.sqrt(), &grad_up))
            } else if killing_norm < 0.0 {
                let s = 1.0 / (-killing_norm).sqrt();
                Some(combine(a * s, b * s, 0.0, &grad_up))
            } else {
                None
            };
        }
        let omega = spacetime
            .keplerian_omega(r, self.direction)
            .unwrap_or_else(|| if g_pp > 1e-300 { -g_tp / g_pp } else { 0.0 });
        let n2 = -(g_tt + 2.0 * omega * g_tp + omega * omega * g_pp);
        (n2 > 0.0).then(|| {
            let ut = 1.0 / n2.sqrt();
            combine(ut, ut * omega, 0.0, &[0.0; 4])
        })
    }

    /// (E_gas = k·u_gas, E_local = k·u_zamo) for the backward covariant momentum k at
    /// `pos` (radius r), where the gas outside the ISCO turns at `omega` (its Keplerian
    /// Ω, passed in: the caller has it, from a table); `None` where even the local
    /// zero-angular-momentum observer is not timelike. Gas whose motion is not timelike
    /// there counts as at rest with that observer.
    pub fn photon_energies(
        &self,
        spacetime: &Spacetime,
        pos: &Vec4,
        k: &Vec4,
        sheet: f64,
        r: f64,
        omega: f64,
    ) -> Option<(f64, f64)> {
        let g = spacetime.g_cov(pos, sheet);
        let (g_tt, g_tp, g_pp) = killing_block(&g, pos);
        let k_phi = pos[1] * k[2] - pos[2] * k[1];
        let circular = |om: f64| {
            let n2 = -(g_tt + 2.0 * om * g_tp + om * om * g_pp);
            (n2 > 0.0).then(|| (k[0] + om * k_phi) / n2.sqrt())
        };
        let omega_zamo = if g_pp > 1e-300 { -g_tp / g_pp } else { 0.0 };
        let e_local = circular(omega_zamo)?;
        let e_gas = if self.plunging(r).is_some() {
            self.velocity_with(spacetime, &g, pos, sheet, r)
                .map(|u| k.iter().zip(u.iter()).map(|(a, b)| a * b).sum())
        } else {
            circular(omega)
        };
        Some((e_gas.unwrap_or(e_local), e_local))
    }
}

/// (A, B) with G (A, B) = (−E, L): the Killing components of the plunging velocity.
#[inline]
fn solve_killing(g_tt: f64, g_tp: f64, g_pp: f64, p: &Plunge) -> (f64, f64) {
    let det = g_tt * g_pp - g_tp * g_tp;
    (
        (-p.energy * g_pp - p.angular_momentum * g_tp) / det,
        (p.angular_momentum * g_tt + p.energy * g_tp) / det,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(g: &[[f64; 4]; 4], a: &Vec4, b: &Vec4) -> f64 {
        (0..4)
            .flat_map(|m| (0..4).map(move |n| (m, n)))
            .map(|(m, n)| g[m][n] * a[m] * b[n])
            .sum()
    }

    #[test]
    fn plunging_gas_keeps_the_isco_energy_and_follows_the_radial_equation() {
        // Equatorial timelike geodesics of Kerr: r⁴ (dr/dτ)² = [E(r² + a²) − aL]²
        // − Δ[r² + (L − aE)²], with E, L of the ISCO (Bardeen, Press & Teukolsky 1972);
        // for a = 0 it is Cunningham's (dr/dτ)² = (6/r − 1)³/9.
        for a in [0.0, 0.5, 0.9, -0.9] {
            let st = Spacetime::kerr(1.0, a);
            let motion = GasMotion::new(&st, Direction::Prograde);
            let p = motion.plunge.unwrap();
            for frac in [0.99, 0.9, 0.7, 0.5] {
                let r = p.r_isco * frac;
                if r <= st.horizons()[0] * 1.01 {
                    continue;
                }
                let Spacetime::KerrNewman(kn) = &st else {
                    unreachable!()
                };
                // A point in the plane at radius r (Kerr–Schild x + iy = (r + ia) e^{iφ}).
                let phi = 0.7_f64;
                let pos = [
                    0.0,
                    r * phi.cos() - a * phi.sin(),
                    r * phi.sin() + a * phi.cos(),
                    0.0,
                ];
                assert!((kn.radius(pos[1], pos[2], 0.0, 1.0) - r).abs() < 1e-12);
                let u = motion.velocity(&st, &pos, 1.0, r).unwrap();
                let g = st.g_cov(&pos, 1.0);
                let xi_t = [1.0, 0.0, 0.0, 0.0];
                let xi_phi = [0.0, -pos[2], pos[1], 0.0];
                assert!((dot(&g, &u, &u) + 1.0).abs() < 1e-12, "u·u at r = {r}");
                assert!((dot(&g, &u, &xi_t) + p.energy).abs() < 1e-12);
                assert!((dot(&g, &u, &xi_phi) - p.angular_momentum).abs() < 1e-12);
                let grad = radius_gradient(&st, &pos, r);
                let rdot = u[1] * grad[0] + u[2] * grad[1] + u[3] * grad[2];
                let delta = r * r - 2.0 * r + a * a;
                let (e, l) = (p.energy, p.angular_momentum);
                let big_r =
                    (e * (r * r + a * a) - a * l).powi(2) - delta * (r * r + (l - a * e).powi(2));
                let expected = -(big_r.max(0.0)).sqrt() / (r * r);
                assert!(
                    (rdot - expected).abs() < 1e-10,
                    "a = {a}, r = {r}: dr/dτ = {rdot}, geodesic {expected}"
                );
                if a == 0.0 {
                    let cunningham = -((6.0 / r - 1.0).powi(3) / 9.0).sqrt();
                    assert!((rdot - cunningham).abs() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn velocity_and_redshift_are_continuous_at_the_isco() {
        let st = Spacetime::kerr(1.0, 0.9);
        let motion = GasMotion::new(&st, Direction::Prograde);
        let p = motion.plunge.unwrap();
        let a = 0.9;
        let at = |r: f64| {
            let pos = [0.0, r, a, 0.0];
            motion.velocity(&st, &pos, 1.0, r).unwrap()
        };
        for eps in [1e-4, 1e-6] {
            let (inside, outside) = (at(p.r_isco * (1.0 - eps)), at(p.r_isco * (1.0 + eps)));
            let jump = (0..4)
                .map(|m| (inside[m] - outside[m]).abs())
                .fold(0.0, f64::max);
            // The radial velocity grows as √(r_isco − r) (double root of the potential).
            assert!(jump < 20.0 * eps.sqrt(), "ε = {eps}: jump {jump:.3e}");
        }
        let om_in = motion.omega(&st, p.r_isco * (1.0 - 1e-7));
        let om_out = motion.omega(&st, p.r_isco * (1.0 + 1e-7));
        assert!((om_in / om_out - 1.0).abs() < 1e-5, "{om_in} vs {om_out}");
    }
}
