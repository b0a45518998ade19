//! Moving observers against analytic results: orthonormal boosted frames, the rain
//! (free-fall) frame against the boosted ZAMO frame and against its closed forms,
//! special-relativistic aberration and Doppler factor far from the hole, and which rays
//! a camera inside (or just outside) the Schwarzschild horizon sees coming from the sky.
//!
//! Conventions: an observer moves with speed β along the unit vector v̂ of a reference
//! frame (static). A source seen in direction ŝ (unit vector from the observer towards
//! it) at angle θ from v̂ in the reference frame is seen by the moving observer at θ′ with
//!   cos θ′ = (cos θ + β) / (1 + β cos θ)       (towards the direction of motion),
//! and the photon's frequency is multiplied by the Doppler factor
//!   D = ν′/ν = γ (1 + β cos θ) = 1 / (γ (1 − β cos θ′)).

use spacetime::launch::{ray_from_tetrad, CameraPlacement};
use spacetime::linalg::{self, quad, Mat4, Vec4};
use spacetime::observer::{
    boost, rain_covariant, rain_position, relative_velocity, zamo_tetrad, Motion, ObserverKind,
    ReferenceFrame, Tetrad,
};
use spacetime::orbits::Direction;
use spacetime::{trace, Fate, NullObserver, Spacetime, TraceOptions};

fn placement(distance: f64, inclination_deg: f64, azimuth_deg: f64) -> CameraPlacement {
    CameraPlacement {
        distance,
        inclination: inclination_deg.to_radians(),
        azimuth: azimuth_deg.to_radians(),
    }
}

fn assert_orthonormal(g: &Mat4, t: &Tetrad, tol: f64, what: &str) {
    let legs = [t.u, t.e_r, t.e_theta, t.e_phi];
    for (i, a) in legs.iter().enumerate() {
        for (j, b) in legs.iter().enumerate() {
            let want = match (i, j) {
                (0, 0) => -1.0,
                _ if i == j => 1.0,
                _ => 0.0,
            };
            let got = quad(g, a, b);
            assert!(
                (got - want).abs() <= tol,
                "{what}: g(e_{i}, e_{j}) = {got}, want {want}"
            );
        }
    }
    assert!(t.u[0] > 0.0, "{what}: u must be future-directed");
}

fn frame_of(st: &Spacetime, cam: &CameraPlacement, motion: Motion) -> (Vec4, f64, Tetrad) {
    cam.observer(st, motion).expect("observer")
}

#[test]
fn boosted_frames_are_orthonormal_to_1e_12() {
    let kerr = Spacetime::kerr(1.0, 0.9);
    let schw = Spacetime::schwarzschild(1.0);
    let kn = Spacetime::KerrNewman(spacetime::kerr_newman::KerrNewman {
        mass: 1.0,
        spin: 0.5,
        charge: 0.5,
    });
    // One case a line: spacetime, camera, motion, the observer it must give.
    #[rustfmt::skip]
    let cases: Vec<(&Spacetime, CameraPlacement, Motion, ObserverKind)> = vec![
        (&kerr, placement(10.0, 90.0, 0.0), Motion::Orbit(Direction::Prograde), ObserverKind::Orbit),
        (&kerr, placement(10.0, 90.0, 30.0), Motion::Orbit(Direction::Retrograde), ObserverKind::Orbit),
        // Inside the ergosphere (r < 2 on the equator): the reference is the ZAMO.
        (&kerr, placement(1.8, 90.0, 0.0), Motion::Orbit(Direction::Prograde), ObserverKind::Orbit),
        (&kerr, placement(5.0, 60.0, 10.0), Motion::Zamo, ObserverKind::Zamo),
        (&kerr, placement(30.0, 60.0, 10.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&kerr, placement(1.7, 60.0, 10.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&kerr, placement(1.2, 60.0, 10.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&kerr, placement(0.7, 20.0, 10.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&schw, placement(1.0, 90.0, 0.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&kn, placement(1.5, 45.0, 0.0), Motion::FreeFall, ObserverKind::FreeFall),
        (&kerr, placement(10.0, 70.0, 0.0), Motion::Velocity { frame: ReferenceFrame::Static, v: [0.3, -0.4, 0.5] }, ObserverKind::Moving),
        (&kerr, placement(1.9, 90.0, 0.0), Motion::Velocity { frame: ReferenceFrame::Zamo, v: [-0.6, 0.1, 0.7] }, ObserverKind::Moving),
        (&kerr, placement(10.0, 70.0, 0.0), Motion::FourVelocity([2.0, 0.3, -0.5, 0.2]), ObserverKind::Moving),
        (&Spacetime::Flat, placement(10.0, 70.0, 0.0), Motion::Velocity { frame: ReferenceFrame::Static, v: [0.0, 0.0, 0.999] }, ObserverKind::Moving),
    ];
    for (st, cam, motion, kind) in cases {
        let (pos, sheet, t) = frame_of(st, &cam, motion);
        assert_eq!(t.kind, kind, "{motion:?}");
        assert_orthonormal(
            &st.g_cov(&pos, sheet),
            &t,
            1e-12,
            &format!("{motion:?} at r = {}", cam.distance),
        );
    }
}

#[test]
fn a_zero_boost_is_the_reference_frame_and_boosts_compose_with_relative_velocity() {
    let st = Spacetime::kerr(1.0, 0.9);
    let (pos, sheet, zamo) = frame_of(&st, &placement(5.0, 60.0, 0.0), Motion::Zamo);
    let same = boost(&zamo, [0.0; 3], ObserverKind::Zamo);
    for (a, b) in [
        (same.u, zamo.u),
        (same.e_r, zamo.e_r),
        (same.e_phi, zamo.e_phi),
    ] {
        for mu in 0..4 {
            assert_eq!(a[mu], b[mu]);
        }
    }
    // The 3-velocity read back from a boosted frame is the one put in.
    let g = st.g_cov(&pos, sheet);
    let v = [0.2, -0.5, 0.6];
    let moved = boost(&zamo, v, ObserverKind::Moving);
    let back = relative_velocity(&g, &zamo, &moved.u);
    for i in 0..3 {
        assert!((back[i] - v[i]).abs() < 1e-13, "{back:?} vs {v:?}");
    }
}

#[test]
fn free_fall_frame_is_the_boosted_zamo_frame_outside_the_horizon() {
    for st in [Spacetime::schwarzschild(1.0), Spacetime::kerr(1.0, 0.9)] {
        for (r, inc) in [(30.0, 60.0), (5.0, 90.0), (2.1, 35.0)] {
            let cam = placement(r, inc, 20.0);
            let (pos, sheet, rain) = frame_of(&st, &cam, Motion::FreeFall);
            let zamo = zamo_tetrad(&st, &pos, sheet, cam.safe_inclination(), cam.azimuth).unwrap();
            let g = st.g_cov(&pos, sheet);
            let v = relative_velocity(&g, &zamo, &rain.u);
            // Radial relative to the ZAMO (L_z = 0 and u_θ = 0), inwards, at
            // β = √(2Mr(r² + a²)) / (r² + a²) ... in Schwarzschild exactly √(2M/r).
            assert!(v[1].abs() < 1e-12 && v[2].abs() < 1e-12, "{v:?}");
            assert!(v[0] < 0.0);
            if let Spacetime::KerrNewman(kn) = &st {
                if kn.spin == 0.0 {
                    assert!(
                        (v[0] + (2.0 / r as f64).sqrt()).abs() < 1e-12,
                        "β = {}",
                        -v[0]
                    );
                }
            }
            let boosted = boost(&zamo, v, ObserverKind::FreeFall);
            for (a, b, leg) in [
                (rain.u, boosted.u, "u"),
                (rain.e_r, boosted.e_r, "e_r"),
                (rain.e_theta, boosted.e_theta, "e_θ"),
                (rain.e_phi, boosted.e_phi, "e_φ"),
            ] {
                for mu in 0..4 {
                    assert!(
                        (a[mu] - b[mu]).abs() < 1e-10 * (1.0 + b[mu].abs()),
                        "{leg}[{mu}] at r = {r}: {} vs {}",
                        a[mu],
                        b[mu]
                    );
                }
            }
        }
    }
}

#[test]
fn rain_observer_has_unit_energy_no_angular_momentum_and_the_closed_form_proper_time() {
    let kerr = spacetime::kerr_newman::KerrNewman {
        mass: 1.0,
        spin: 0.9,
        charge: 0.0,
    };
    let st = Spacetime::KerrNewman(kerr);
    for (r, inc) in [(50.0, 30.0), (3.0, 90.0), (1.0, 70.0)] {
        let (pos, sheet) = placement(r, inc, 40.0).position(&st);
        let u_cov = rain_covariant(&kerr, &pos).unwrap();
        let u = linalg::mat_vec(&st.g_con(&pos, sheet), &u_cov);
        assert!(
            (linalg::dot(&u, &u_cov) + 1.0).abs() < 1e-13,
            "u·u at r = {r}"
        );
        assert_eq!(-u_cov[0], 1.0, "E = −u_t");
        let lz = pos[1] * u_cov[2] - pos[2] * u_cov[1];
        assert!(lz.abs() < 1e-13, "L_z = {lz}");
        // Carter: u_θ = u_μ ∂x^μ/∂θ = 0, so θ stays fixed.
        let j = kerr.jacobian_ks_from_bl(r, inc.to_radians(), 40f64.to_radians());
        let u_theta: f64 = (0..4).map(|m| u_cov[m] * j[m][2]).sum();
        assert!(u_theta.abs() < 1e-13, "u_θ = {u_theta}");
    }
    // Schwarzschild: τ = (2/3)(r0^{3/2} − r^{3/2}) / √(2M), no azimuth change.
    let schw = spacetime::kerr_newman::KerrNewman {
        mass: 1.0,
        spin: 0.0,
        charge: 0.0,
    };
    for tau in [0.0, 10.0, 50.0, 77.0] {
        let (r, dphi) = rain_position(&schw, 30.0, 1.0, tau, 0.01).unwrap();
        let want = (30f64.powf(1.5) - 1.5 * tau * 2f64.sqrt()).powf(2.0 / 3.0);
        assert!((r - want).abs() < 1e-9, "τ = {tau}: r = {r}, want {want}");
        assert_eq!(dphi, 0.0);
    }
    let total = rain_position(&schw, 30.0, 1.0, 1e3, 0.01).unwrap_err();
    let want = 2.0 / 3.0 * (30f64.powf(1.5) - 0.01f64.powf(1.5)) / 2f64.sqrt();
    assert!((total - want).abs() < 1e-8, "{total} vs {want}");
}

/// Source direction ŝ_i = g(k, e_i) / g(k, u) of a backward ray k in a frame.
fn source_direction(g: &Mat4, frame: &Tetrad, k: &Vec4) -> [f64; 3] {
    // k is covariant: k_μ e^μ = −p·e = E ŝ·e for a photon from direction ŝ.
    let _ = g;
    let e = linalg::dot(k, &frame.u);
    [
        linalg::dot(k, &frame.e_r) / e,
        linalg::dot(k, &frame.e_theta) / e,
        linalg::dot(k, &frame.e_phi) / e,
    ]
}

#[test]
fn moving_camera_far_away_sees_special_relativistic_aberration_and_doppler_factor() {
    // Flat space (exact) and Schwarzschild at 10⁵ M (lensing of order 4M/r ≈ 4·10⁻⁵).
    for (st, r, tol) in [
        (Spacetime::Flat, 100.0, 1e-12),
        (Spacetime::schwarzschild(1.0), 1e5, 1e-8),
    ] {
        let cam = placement(r, 90.0, 0.0);
        for (beta, vhat) in [
            (0.5, [0.0, 0.0, 1.0]),
            (0.9, [0.6, 0.0, -0.8]),
            (0.99, [0.0, 1.0, 0.0]),
        ] {
            let v = [beta * vhat[0], beta * vhat[1], beta * vhat[2]];
            let motion = Motion::Velocity {
                frame: ReferenceFrame::Static,
                v,
            };
            let (pos, sheet, moving) = frame_of(&st, &cam, motion);
            let (_, _, rest) = frame_of(&st, &cam, Motion::Static);
            let g = st.g_cov(&pos, sheet);
            let gamma = 1.0 / (1.0 - beta * beta).sqrt();
            for i in 0..40 {
                // Pixel directions spread over the sphere (a Fibonacci spiral).
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 40.0;
                let ph = 2.399963 * i as f64;
                let s = (1.0 - z * z).sqrt();
                let n = [s * ph.cos(), s * ph.sin(), z];
                let ray = ray_from_tetrad(&st, pos, sheet, &moving, n).unwrap();
                let seen = source_direction(&g, &moving, &ray.p);
                let cos_prime = linalg::dot3(&seen, &vhat);
                let at_rest = source_direction(&g, &rest, &ray.p);
                let cos_rest = linalg::dot3(&at_rest, &vhat);
                let want = (cos_rest + beta) / (1.0 + beta * cos_rest);
                assert!(
                    (cos_prime - want).abs() < tol,
                    "β = {beta}: cos θ′ = {cos_prime}, want {want}"
                );
                let doppler = linalg::dot(&ray.p, &moving.u) / linalg::dot(&ray.p, &rest.u);
                let want_d = 1.0 / (gamma * (1.0 - beta * cos_prime));
                assert!(
                    (doppler - want_d).abs() < tol * want_d,
                    "D = {doppler}, want {want_d}"
                );
            }
        }
    }
}

#[test]
fn escaping_directions_of_a_distant_moving_camera_follow_the_aberration_formula() {
    // Through the whole pipeline (launch, integration, asymptotic sky direction): a
    // camera at 10⁵ M moving at β = 0.8 along +z sees the sky point ŝ at θ′ from +z.
    let st = Spacetime::schwarzschild(1.0);
    let cam = placement(1e5, 90.0, 0.0);
    let beta: f64 = 0.8;
    // Static legs at (x, 0, 0): e_r = +x, e_θ = −z, e_φ = +y; motion along +z = −e_θ.
    let motion = Motion::Velocity {
        frame: ReferenceFrame::Static,
        v: [0.0, -beta, 0.0],
    };
    let (pos, sheet, moving) = frame_of(&st, &cam, motion);
    let opts = TraceOptions {
        tolerance: 1e-10,
        ..Default::default()
    };
    for i in 0..24 {
        // Directions pointing away from the hole (n_r > 0.3), so that lensing is tiny.
        let a = i as f64 * std::f64::consts::TAU / 24.0;
        let n = linalg::normalize3(&[1.0, 1.2 * a.cos(), 1.2 * a.sin()]);
        let ray = ray_from_tetrad(&st, pos, sheet, &moving, n).unwrap();
        let res = trace(&st, ray, &opts, &mut NullObserver);
        let Fate::Escaped { direction, .. } = res.fate else {
            panic!("ray {i} did not escape: {:?}", res.fate)
        };
        let cos_sky = direction[2]; // angle from +z on the sky at infinity
        let cos_prime = -n[1]; // +z = −e_θ in the camera's frame
        let want = (cos_sky + beta) / (1.0 + beta * cos_sky);
        assert!(
            (cos_prime - want).abs() < 1e-4,
            "ray {i}: cos θ′ = {cos_prime}, want {want}"
        );
    }
}

/// Fate of the backward ray along tetrad direction n.
fn fate(st: &Spacetime, pos: Vec4, sheet: f64, t: &Tetrad, n: [f64; 3]) -> (Fate, f64, f64) {
    let ray = ray_from_tetrad(st, pos, sheet, t, n).unwrap();
    let energy = ray.p[0]; // E = k_t
    let lz = -(pos[1] * ray.p[2] - pos[2] * ray.p[1]); // L_z = −(x k_y − y k_x)
    let opts = TraceOptions {
        tolerance: 1e-9,
        escape_radius: Some(1e3),
        ..Default::default()
    };
    (trace(st, ray, &opts, &mut NullObserver).fate, energy, lz)
}

#[test]
fn a_camera_falling_through_the_schwarzschild_horizon_sees_exactly_the_rays_from_infinity() {
    // Equatorial rays (no θ momentum: L = |L_z|, impact parameter b = L/E). A photon
    // reaches a camera at r < 3M from the sky iff it came from outside (E > 0; inside the
    // horizon every photon from our exterior has E > 0, those with E ≤ 0 came from the
    // other exterior through the other branch of the past horizon) moving inwards, with
    // b < b_c = 3√3: then nothing turned it back. Everything else came from a past
    // horizon and is black. Checked in and outside the horizon.
    let st = Spacetime::schwarzschild(1.0);
    let b_c = 27f64.sqrt();
    for r in [2.8, 2.2, 2.0 + 1e-3, 1.9, 1.5, 1.0, 0.4] {
        let cam = placement(r, 90.0, 0.0);
        let (pos, sheet, t) = frame_of(&st, &cam, Motion::FreeFall);
        let (mut escaped, mut checked) = (0, 0);
        for i in 0..181 {
            let a = (i as f64 * 2.0).to_radians();
            let n = [a.cos(), 0.0, a.sin()]; // in the equatorial plane (e_r, e_φ)
            let (f, energy, lz) = fate(&st, pos, sheet, &t, n);
            let b = lz.abs() / energy;
            if energy > 0.0 && (b - b_c).abs() < 1e-3 {
                continue; // the critical ray itself winds about r = 3M
            }
            // Backward ray moving outwards = photon moving inwards (from outside).
            let g_con = st.g_con(&pos, sheet);
            let vel = linalg::mat_vec(&g_con, &[ray_k(&st, pos, sheet, &t, n)][0]);
            let outward = pos[1] * vel[1] + pos[2] * vel[2] + pos[3] * vel[3] > 0.0;
            let from_sky = energy > 0.0 && b < b_c && (outward || r < 2.0);
            let got = matches!(f, Fate::Escaped { .. });
            assert!(
                matches!(f, Fate::Escaped { .. } | Fate::Horizon),
                "r = {r}, direction {i}: fate {f:?}"
            );
            assert_eq!(
                got, from_sky,
                "r = {r}, direction {i}: E = {energy}, b = {b}, fate {f:?}"
            );
            escaped += usize::from(got);
            checked += 1;
        }
        assert!(
            escaped > 0 && escaped < checked,
            "r = {r}: {escaped} of {checked} escaped"
        );
    }
}

fn ray_k(st: &Spacetime, pos: Vec4, sheet: f64, t: &Tetrad, n: [f64; 3]) -> Vec4 {
    ray_from_tetrad(st, pos, sheet, t, n).unwrap().p
}

#[test]
fn the_kerr_dive_keeps_rendering_rays_inside_the_horizon() {
    // Between the horizons of Kerr a = 0.9 every backward ray must end as escaped or at
    // a horizon, never as an integration error or out of steps.
    let st = Spacetime::kerr(1.0, 0.9);
    for r in [1.43, 1.2, 0.8, 0.6] {
        let cam = placement(r, 80.0, 0.0);
        let (pos, sheet, t) = frame_of(&st, &cam, Motion::FreeFall);
        let mut escaped = 0;
        for i in 0..200 {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 200.0;
            let ph = 2.399963 * i as f64;
            let s = (1.0 - z * z).sqrt();
            let (f, _, _) = fate(&st, pos, sheet, &t, [s * ph.cos(), s * ph.sin(), z]);
            assert!(
                matches!(f, Fate::Escaped { .. } | Fate::Horizon),
                "r = {r}, ray {i}: {f:?}"
            );
            escaped += usize::from(matches!(f, Fate::Escaped { .. }));
        }
        // The sky is still seen from inside, over a part of the view.
        assert!(
            escaped > 20 && escaped < 180,
            "r = {r}: {escaped} of 200 escaped"
        );
    }
}

/// Kerr's radial potential per E² (M = 1; Bardeen 1973), independent of the library:
/// R = r⁴ + (a² − λ² − η) r² + 2(η + (λ − a)²) r − a²η.
fn kerr_radial(a: f64, lambda: f64, eta: f64, r: f64) -> f64 {
    r.powi(4) + (a * a - lambda * lambda - eta) * r * r + 2.0 * (eta + (lambda - a).powi(2)) * r
        - a * a * eta
}

#[test]
fn inside_a_kerr_horizon_the_sign_of_p_at_r_plus_decides_where_a_ray_goes() {
    // Between the horizons every backward ray moves to larger r. Followed to the end
    // (capture_inside = 0), a ray with P(r+) = (r+² + a²)E − aL_z < 0 must approach r+
    // only asymptotically, from the other branch of the past boundary: dt/dr there grows
    // like 1/(r+ − r) (≳ 300 at the margin r+ − 0.01). One with P(r+) > 0 crosses r+
    // and then escapes exactly when its radial potential has no root above r+.
    let a = 0.9;
    let st = Spacetime::kerr(1.0, a);
    let Spacetime::KerrNewman(kn) = &st else {
        unreachable!()
    };
    let (rp, rm) = (1.0 + (1.0 - a * a).sqrt(), 1.0 - (1.0 - a * a).sqrt());
    let opts = TraceOptions {
        tolerance: 1e-9,
        escape_radius: Some(1e3),
        capture_inside: 0.0,
        ..Default::default()
    };
    let mut counts = [0usize; 3];
    for r in [1.4, 1.2, 0.8, 0.6] {
        assert!(r > rm && r < rp);
        let (pos, sheet, t) = frame_of(&st, &placement(r, 80.0, 0.0), Motion::FreeFall);
        for i in 0..120 {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 120.0;
            let ph = 2.399963 * i as f64;
            let s = (1.0 - z * z).sqrt();
            let ray =
                ray_from_tetrad(&st, pos, sheet, &t, [s * ph.cos(), s * ph.sin(), z]).unwrap();
            let energy = ray.p[0];
            let lz = -(pos[1] * ray.p[2] - pos[2] * ray.p[1]);
            let carter = kn.carter_constant(&pos, &ray.p, sheet);
            let p_plus = (rp * rp + a * a) * energy - a * lz;
            let (lambda, eta) = (lz / energy, carter / (energy * energy));
            // Skip rays near the boundaries of the classes (P ≈ 0, or R with a double root).
            let grid: Vec<f64> = (0..4000)
                .map(|j| rp * (1.0 + 1e-6) * 1.002f64.powi(j))
                .collect();
            let r_min = grid
                .iter()
                .map(|&x| kerr_radial(a, lambda, eta, x) / (x * x + a * a).powi(2))
                .fold(f64::INFINITY, f64::min);
            if p_plus.abs() < 1e-3 || r_min.abs() < 1e-4 {
                continue;
            }
            let res = trace(&st, ray, &opts, &mut NullObserver);
            let what = format!("r = {r}, ray {i}: P(r+) = {p_plus:.4}, fate {:?}", res.fate);
            if p_plus < 0.0 {
                assert_eq!(res.fate, Fate::Horizon, "{what}");
                let (v, _, _) = st.hamilton(&res.end.pos, &res.end.p, res.end.sheet);
                let r_end = st.radius(&res.end.pos, res.end.sheet);
                let rdot = kn.radial_velocity(&res.end.pos, &v, r_end);
                assert!(
                    r_end < rp && r_end > rp - 0.011,
                    "{what}: ends at r = {r_end}"
                );
                assert!(
                    v[0].abs() > 300.0 * rdot.abs(),
                    "{what}: dt/dr = {}",
                    v[0] / rdot
                );
                counts[0] += 1;
            } else if r_min > 0.0 {
                assert!(matches!(res.fate, Fate::Escaped { .. }), "{what}");
                counts[1] += 1;
            } else {
                // Out through r+, back from its turning point, and into the hole.
                assert_eq!(res.fate, Fate::Horizon, "{what}");
                let r_end = st.radius(&res.end.pos, res.end.sheet);
                assert!(
                    r_end > rp && r_end < rp + 0.011,
                    "{what}: ends at r = {r_end}"
                );
                counts[2] += 1;
            }
        }
    }
    assert!(counts.iter().all(|&c| c > 5), "classes seen: {counts:?}");
}

#[test]
fn orbits_inside_the_photon_orbit_and_static_cameras_inside_the_horizon_are_refused() {
    let st = Spacetime::kerr(1.0, 0.9);
    let err = placement(1.5, 90.0, 0.0)
        .observer(&st, Motion::Orbit(Direction::Prograde))
        .unwrap_err();
    assert!(
        err.0.contains("photon orbit") || err.0.contains("timelike"),
        "{}",
        err.0
    );
    let err = placement(1.2, 90.0, 0.0)
        .observer(&st, Motion::Static)
        .unwrap_err();
    assert!(err.0.contains("horizon"), "{}", err.0);
    let err = placement(10.0, 60.0, 0.0)
        .observer(&st, Motion::Orbit(Direction::Prograde))
        .unwrap_err();
    assert!(err.0.contains("equatorial"), "{}", err.0);
    let err = placement(10.0, 90.0, 0.0)
        .observer(&st, Motion::FourVelocity([1.0, 0.0, 2.0, 0.0]))
        .unwrap_err();
    assert!(err.0.contains("not timelike"), "{}", err.0);
    let err = placement(10.0, 90.0, 0.0)
        .observer(&st, Motion::FourVelocity([-1.0, 0.0, 0.1, 0.0]))
        .unwrap_err();
    assert!(err.0.contains("past"), "{}", err.0);
}
