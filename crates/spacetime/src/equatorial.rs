//! Light in the equatorial plane z = 0: the impact parameters of the circular photon
//! orbits, and rays launched there with given constants of motion.
//!
//! Conventions: the photon's energy E = −p_t and angular momentum L_z = x p_y − y p_x
//! (p the covariant momentum, future-directed); its impact parameter is b = L_z/E,
//! positive for a photon going round counter-clockwise (towards +φ). Prograde is the
//! sense of the frame dragging, as in [`Direction`].

use crate::launch::LaunchError;
use crate::linalg::{self, Vec4};
use crate::{Direction, RayState, Spacetime};

/// Impact parameter b = L_z/E of the circular equatorial photon orbit of the given
/// sense, `None` where the spacetime has none (flat space, negative mass, the prograde
/// orbit of a naked Kerr singularity).
///
/// A circular null orbit at radius r has the angular velocity Ω that makes it null,
/// g_tt + 2 g_tφ Ω + g_φφ Ω² = 0 (of the two roots, the one of the requested sense,
/// which is where the geodesic Ω± of Bardeen, Press & Teukolsky 1972, eq. 2.14, ends at
/// the photon orbit); then E ∝ −(g_tt + g_tφ Ω) and L_z ∝ g_tφ + g_φφ Ω, the covariant
/// components of the tangent ∂_t + Ω ∂_φ. The Ellis wormhole's photon sphere is its
/// throat, of area radius b₀, where g_tt = −1 and g_φφ = b₀²: b = ±b₀.
pub fn critical_impact_parameter(spacetime: &Spacetime, direction: Direction) -> Option<f64> {
    if let Spacetime::Ellis(e) = spacetime {
        return Some(match direction {
            Direction::Prograde => e.throat,
            Direction::Retrograde => -e.throat,
        });
    }
    let r = spacetime
        .photon_orbit(direction)
        .filter(|r| r.is_finite() && *r > 0.0)?;
    let eq = spacetime.equatorial(r)?;
    let disc = eq.g_tphi * eq.g_tphi - eq.g_tt * eq.g_phiphi;
    if !(disc >= 0.0) || eq.g_phiphi == 0.0 {
        return None;
    }
    let geodesic = eq.omega(direction)?;
    let roots = [
        (-eq.g_tphi + disc.sqrt()) / eq.g_phiphi,
        (-eq.g_tphi - disc.sqrt()) / eq.g_phiphi,
    ];
    let omega = if (roots[0] - geodesic).abs() < (roots[1] - geodesic).abs() {
        roots[0]
    } else {
        roots[1]
    };
    let energy = -(eq.g_tt + eq.g_tphi * omega);
    let angular_momentum = eq.g_tphi + eq.g_phiphi * omega;
    let b = angular_momentum / energy;
    (b.is_finite() && energy > 0.0).then_some(b)
}

/// The null ray at the equatorial event `pos` (z = 0) with energy E = 1, angular
/// momentum `angular_momentum` and no vertical momentum, of the two such rays the one
/// whose coordinate velocity points most along `heading` (x, y).
///
/// E and L_z fix p_t = −1 and x p_y − y p_x = L_z, leaving one unknown p_x; the null
/// condition g^{μν} p_μ p_ν = 0 is quadratic in it. The camera launchers of
/// [`crate::launch`] fix a direction in a local frame instead, which sets E and L_z
/// only approximately; a fan of rays of exact impact parameter b = L_z needs this one.
pub fn ray_with_angular_momentum(
    spacetime: &Spacetime,
    pos: Vec4,
    sheet: f64,
    angular_momentum: f64,
    heading: [f64; 2],
) -> Result<RayState, LaunchError> {
    let (x, y) = (pos[1], pos[2]);
    if pos[3] != 0.0 || x == 0.0 {
        return Err(LaunchError(
            "an equatorial ray needs a start with z = 0 and x ≠ 0".into(),
        ));
    }
    let g = spacetime.g_con(&pos, sheet);
    // p_y from x p_y − y p_x = L_z.
    let momentum = |px: f64| [-1.0, px, (angular_momentum + y * px) / x, 0.0];
    let norm = |px: f64| {
        let p = momentum(px);
        linalg::quad(&g, &p, &p)
    };
    // N(p_x) = A p_x² + B p_x + C, read off from three samples.
    let (n0, n1, nm) = (norm(0.0), norm(1.0), norm(-1.0));
    let (a, b, c) = (0.5 * (n1 + nm) - n0, 0.5 * (n1 - nm), n0);
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) || a == 0.0 {
        return Err(LaunchError("no real solution of the null condition".into()));
    }
    // The cancellation-free pair of roots (Numerical Recipes, § 5.6).
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let roots = [q / a, if q != 0.0 { c / q } else { -b / (2.0 * a) }];
    let (p, velocity) = roots
        .iter()
        .map(|&px| (momentum(px), linalg::mat_vec(&g, &momentum(px))))
        .filter(|(p, _)| p.iter().all(|v| v.is_finite()))
        .max_by(|u, v| {
            let along = |w: &Vec4| w[1] * heading[0] + w[2] * heading[1];
            along(&u.1).total_cmp(&along(&v.1))
        })
        .ok_or_else(|| LaunchError("the metric is not finite at the start".into()))?;
    if !(velocity[1] * heading[0] + velocity[2] * heading[1] > 0.0 && velocity[0] > 0.0) {
        return Err(LaunchError("no future-directed ray moves that way".into()));
    }
    Ok(RayState { pos, p, sheet })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ellis::EllisWormhole;
    use crate::kerr_newman::KerrNewman;

    fn kerr_newman(spin: f64, charge: f64) -> Spacetime {
        Spacetime::KerrNewman(KerrNewman {
            mass: 1.0,
            spin,
            charge,
        })
    }

    fn close(got: Option<f64>, want: f64, tol: f64) {
        let got = got.expect("a critical impact parameter");
        assert!((got - want).abs() < tol, "got {got}, want {want}");
    }

    #[test]
    fn schwarzschild_is_3_sqrt_3() {
        let st = Spacetime::schwarzschild(1.0);
        close(
            critical_impact_parameter(&st, Direction::Prograde),
            5.196152,
            1e-6,
        );
        close(
            critical_impact_parameter(&st, Direction::Retrograde),
            -5.196152,
            1e-6,
        );
        // In units of M: b_c = 3√3 M.
        let heavy = Spacetime::schwarzschild(2.5);
        close(
            critical_impact_parameter(&heavy, Direction::Prograde),
            2.5 * 27f64.sqrt(),
            1e-9,
        );
    }

    #[test]
    fn kerr_matches_bardeen_1972() {
        // Bardeen, Press & Teukolsky (1972): the prograde/retrograde equatorial photon
        // orbits have b = −a ± 6M cos[⅓ arccos(∓a/M)].
        for a in [0.5, 0.9, 0.998, -0.7] {
            let st = Spacetime::kerr(1.0, a);
            for (d, s) in [(Direction::Prograde, 1.0), (Direction::Retrograde, -1.0)] {
                // For a < 0 the prograde orbit turns clockwise: the formulae with |a|,
                // mirrored.
                let m = a.abs();
                let b = -m + s * 6.0 * ((1.0 / 3.0) * (-s * m).acos()).cos();
                let b = if a < 0.0 { -b } else { b };
                close(critical_impact_parameter(&st, d), b, 1e-8);
            }
        }
        // The table of reference values (a = 0.9: r = 1.557855 / 3.910268).
        let st = Spacetime::kerr(1.0, 0.9);
        assert!((st.photon_orbit(Direction::Prograde).unwrap() - 1.557855).abs() < 1e-6);
        assert!((st.photon_orbit(Direction::Retrograde).unwrap() - 3.910268).abs() < 1e-6);
        // Extremal limits of the same formula: b = 2M prograde, −7M retrograde.
        let st = Spacetime::kerr(1.0, 1.0 - 1e-12);
        close(
            critical_impact_parameter(&st, Direction::Retrograde),
            -7.0,
            1e-5,
        );
    }

    #[test]
    fn reissner_nordstrom_photon_sphere() {
        // r = (3M + √(9M² − 8Q²))/2, b_c = r²/√(r² − 2Mr + Q²); Q = M: r = 2, b = 4.
        for q in [0.3, 0.8, 1.0] {
            let st = kerr_newman(0.0, q);
            let r = 0.5 * (3.0 + (9.0 - 8.0 * q * q as f64).sqrt());
            let b = r * r / (r * r - 2.0 * r + q * q).sqrt();
            assert!((st.photon_orbit(Direction::Prograde).unwrap() - r).abs() < 1e-7);
            close(critical_impact_parameter(&st, Direction::Prograde), b, 1e-6);
            close(
                critical_impact_parameter(&st, Direction::Retrograde),
                -b,
                1e-6,
            );
        }
        close(
            critical_impact_parameter(&kerr_newman(0.0, 1.0), Direction::Prograde),
            4.0,
            1e-6,
        );
    }

    #[test]
    fn ellis_throat_flat_space_and_naked_kerr() {
        let st = Spacetime::Ellis(EllisWormhole { throat: 1.5 });
        assert_eq!(
            critical_impact_parameter(&st, Direction::Prograde),
            Some(1.5)
        );
        assert_eq!(
            critical_impact_parameter(&st, Direction::Retrograde),
            Some(-1.5)
        );
        assert_eq!(
            critical_impact_parameter(&Spacetime::Flat, Direction::Prograde),
            None
        );
        // a = 2: no prograde orbit; the retrograde one at r = 2[1 + cosh(⅔ arccosh 2)].
        let naked = Spacetime::kerr(1.0, 2.0);
        assert_eq!(critical_impact_parameter(&naked, Direction::Prograde), None);
        let r = naked.photon_orbit(Direction::Retrograde).unwrap();
        assert!((r - 4.821640).abs() < 1e-6, "{r}");
        // Its impact parameter from Bardeen's (1973) λ(r) of the spherical photon orbits,
        // λ = −(r³ − 3r² + a²r + a²)/(a(r − 1)) (M = 1), at the equatorial one.
        let a = 2.0;
        let lambda = -(r.powi(3) - 3.0 * r * r + a * a * r + a * a) / (a * (r - 1.0));
        close(
            critical_impact_parameter(&naked, Direction::Retrograde),
            lambda,
            1e-6,
        );
    }

    #[test]
    fn launched_rays_are_null_with_exact_constants() {
        for (st, pos) in [
            (Spacetime::kerr(1.0, 0.9), [0.0, -25.0, 3.0, 0.0]),
            (kerr_newman(0.5, 0.5), [0.0, -30.0, -6.0, 0.0]),
            (
                Spacetime::Ellis(EllisWormhole { throat: 1.0 }),
                [0.0, -20.0, 2.0, 0.0],
            ),
        ] {
            for heading in [[1.0, 0.0], [-1.0, 0.0]] {
                let s = ray_with_angular_momentum(&st, pos, 1.0, -3.0, heading).unwrap();
                let c = st.conserved(&s.pos, &s.p, s.sheet);
                assert!((c.energy - 1.0).abs() < 1e-12, "E = {}", c.energy);
                assert!((c.angular_momentum + 3.0).abs() < 1e-12);
                let (velocity, _, h) = st.hamilton(&s.pos, &s.p, s.sheet);
                assert!(h.abs() < 1e-12, "H = {h}");
                assert!(velocity[1] * heading[0] > 0.0 && velocity[0] > 0.0);
            }
        }
    }

    #[test]
    fn flat_space_ray_is_the_straight_line_of_its_impact_parameter() {
        // In flat space L_z = x p_y − y p_x with |p| = E = 1 moving along +x: p = (1, 0),
        // so L_z = −y: the ray at height y has b = −y.
        let from_height_4 = |l_z| {
            ray_with_angular_momentum(
                &Spacetime::Flat,
                [0.0, -10.0, 4.0, 0.0],
                1.0,
                l_z,
                [1.0, 0.0],
            )
        };
        let s = from_height_4(-4.0).unwrap();
        assert!(
            (s.p[1] - 1.0).abs() < 1e-12 && s.p[2].abs() < 1e-12,
            "{:?}",
            s.p
        );
        let e = from_height_4(-20.0);
        assert!(e.is_err(), "|L_z| > |r| E cannot be null here");
        assert!(ray_with_angular_momentum(
            &Spacetime::Flat,
            [0.0, 1.0, 0.0, 0.5],
            1.0,
            0.0,
            [1.0, 0.0]
        )
        .is_err());
    }
}
