//! Tests against analytic values (../shared/reference/physics-values.md and closed forms
//! in the literature), never against the code's own output.

use rand::{RngExt, SeedableRng};
use spacetime::kerr_newman::KerrNewman;
use spacetime::launch::{bardeen_ray, screen_ray, CameraPlacement};
use spacetime::linalg::{self, angle_between, spatial};
use spacetime::observer::{local_tetrad, ObserverKind};
use spacetime::orbits::{self, Direction};
use spacetime::{trace, Fate, NullObserver, RayResult, Spacetime, TraceOptions};
use std::f64::consts::{FRAC_PI_2, PI};

fn rng() -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(20261212)
}

fn kn(mass: f64, spin: f64, charge: f64) -> KerrNewman {
    KerrNewman { mass, spin, charge }
}

fn camera(distance: f64, inclination_deg: f64) -> CameraPlacement {
    CameraPlacement {
        distance,
        inclination: inclination_deg.to_radians(),
        azimuth: 0.0,
    }
}

fn trace_bardeen(
    st: &Spacetime,
    cam: &CameraPlacement,
    alpha: f64,
    beta: f64,
    opts: &TraceOptions,
) -> RayResult {
    let ray = bardeen_ray(st, cam, alpha, beta).expect("launch");
    trace(st, ray, opts, &mut NullObserver)
}

fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (±{tol})"
    );
}

// --- Horizons, photon orbits, ISCO (table in physics-values.md) ---------------------

const KERR_TABLE: [(f64, f64, f64, f64, f64, f64, f64, f64); 4] = [
    // a, r+, r−, r_ph pro, r_ph retro, isco pro, isco retro, Ω(isco pro)
    (0.0, 2.0, 0.0, 3.0, 3.0, 6.0, 6.0, 0.068041),
    (
        0.5, 1.866025, 0.133975, 2.347296, 3.532089, 4.233003, 7.554585, 0.108588,
    ),
    (
        0.9, 1.435890, 0.564110, 1.557855, 3.910268, 2.320883, 8.717352, 0.225442,
    ),
    (
        0.998, 1.063214, 0.936786, 1.073909, 3.998222, 1.236971, 8.994374, 0.421275,
    ),
];

#[test]
fn kerr_horizons_photon_orbits_and_isco_match_the_table() {
    for (a, rp, rm, ph_pro, ph_retro, isco_pro, isco_retro, omega) in KERR_TABLE {
        let st = Spacetime::kerr(1.0, a);
        let h = st.horizons();
        assert_close(h[0], rp, 1e-6, "r+");
        assert_close(h[1], rm, 1e-6, "r−");
        assert_close(
            st.photon_orbit(Direction::Prograde).unwrap(),
            ph_pro,
            1e-6,
            "photon pro",
        );
        assert_close(
            st.photon_orbit(Direction::Retrograde).unwrap(),
            ph_retro,
            1e-6,
            "photon retro",
        );
        let ip = st.isco(Direction::Prograde).unwrap();
        assert_close(ip, isco_pro, 1e-6, "isco pro");
        assert_close(
            st.isco(Direction::Retrograde).unwrap(),
            isco_retro,
            1e-6,
            "isco retro",
        );
        assert_close(
            st.keplerian_omega(ip, Direction::Prograde).unwrap(),
            omega,
            1e-6,
            "Ω(isco)",
        );
    }
}

#[test]
fn general_circular_orbit_machinery_reproduces_kerr_closed_forms() {
    // The numerical photon-orbit/ISCO search used for Kerr–Newman and custom metrics,
    // run on Kerr, against the table.
    for (a, rp, _, ph_pro, ph_retro, isco_pro, isco_retro, omega) in KERR_TABLE {
        let k = kn(1.0, a, 0.0);
        let r_min = rp * (1.0 + 1e-9);
        let eq = |r| k.equatorial(r);
        assert_close(
            orbits::photon_orbit(eq, Direction::Prograde, r_min..1e3).unwrap(),
            ph_pro,
            1e-6,
            "photon pro",
        );
        assert_close(
            orbits::photon_orbit(eq, Direction::Retrograde, r_min..1e3).unwrap(),
            ph_retro,
            1e-6,
            "photon retro",
        );
        assert_close(
            orbits::isco(eq, Direction::Prograde, ph_pro..1e3).unwrap(),
            isco_pro,
            1e-5,
            "isco pro",
        );
        assert_close(
            orbits::isco(eq, Direction::Retrograde, ph_retro..1e3).unwrap(),
            isco_retro,
            1e-5,
            "isco retro",
        );
        let om = k.equatorial(isco_pro).omega(Direction::Prograde).unwrap();
        assert_close(om, omega, 1e-6, "Ω");
    }
}

#[test]
fn overspun_kerr_keeps_only_the_retrograde_photon_orbit() {
    let st = Spacetime::kerr(1.0, 2.0);
    assert!(st.horizons().is_empty());
    assert_close(
        st.photon_orbit(Direction::Retrograde).unwrap(),
        4.821640,
        1e-6,
        "a = 2 retro",
    );
}

#[test]
fn reissner_nordstrom_values() {
    for q in [0.3_f64, 0.8, 1.0] {
        let st = Spacetime::KerrNewman(kn(1.0, 0.0, q));
        let h = st.horizons();
        assert_close(h[0], 1.0 + (1.0 - q * q).sqrt(), 1e-12, "r+");
        let rph = (3.0 + (9.0 - 8.0 * q * q).sqrt()) / 2.0;
        assert_close(
            st.photon_orbit(Direction::Prograde).unwrap(),
            rph,
            1e-8,
            "RN photon sphere",
        );
    }
    let extremal = Spacetime::KerrNewman(kn(1.0, 0.0, 1.0));
    assert_close(
        extremal.photon_orbit(Direction::Prograde).unwrap(),
        2.0,
        1e-8,
        "Q = 1 photon sphere",
    );
    assert_close(
        extremal.isco(Direction::Prograde).unwrap(),
        4.0,
        1e-5,
        "Q = 1 ISCO",
    );
}

#[test]
fn negative_mass_has_no_horizon_orbit_or_isco() {
    let st = Spacetime::kerr(-1.0, 0.5);
    assert!(
        st.horizons().iter().all(|h| *h < 0.0),
        "horizons of M < 0 lie on the r < 0 sheet"
    );
    assert!(st.photon_orbit(Direction::Prograde).is_none());
    assert!(st.isco(Direction::Prograde).is_none());
    assert!(st.keplerian_omega(10.0, Direction::Prograde).is_none());
}

// --- Metric identities -----------------------------------------------------------

fn random_spacetimes() -> Vec<Spacetime> {
    vec![
        Spacetime::kerr(1.0, 0.9),
        Spacetime::KerrNewman(kn(1.0, -0.6, 0.7)),
        Spacetime::KerrNewman(kn(-1.3, 1.5, 0.4)),
        Spacetime::schwarzschild(2.0),
        Spacetime::Ellis(spacetime::ellis::EllisWormhole { throat: 1.3 }),
        Spacetime::Flat,
    ]
}

#[test]
fn metric_times_inverse_is_identity_at_random_points() {
    let mut rng = rng();
    for st in random_spacetimes() {
        for _ in 0..200 {
            let pos = [
                0.0,
                rng.random_range(-20.0..20.0),
                rng.random_range(-20.0..20.0),
                rng.random_range(-20.0..20.0),
            ];
            for sheet in [1.0, -1.0] {
                let id = linalg::mat_mul(&st.g_cov(&pos, sheet), &st.g_con(&pos, sheet));
                for (i, row) in id.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        let e = if i == j { 1.0 } else { 0.0 };
                        assert!(
                            (v - e).abs() < 1e-12,
                            "{} at {pos:?}: g·g⁻¹[{i}][{j}] = {v}",
                            st.name()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn hamilton_equations_match_finite_differences_of_the_hamiltonian() {
    // dx^μ/dλ = ∂H/∂p_μ and dp_i/dλ = −∂H/∂x^i, with H computed from g^{μν} directly.
    let mut rng = rng();
    for st in random_spacetimes() {
        for _ in 0..200 {
            let pos = [
                0.0,
                rng.random_range(-15.0..15.0),
                rng.random_range(-15.0..15.0),
                rng.random_range(-15.0..15.0),
            ];
            if linalg::norm3(&spatial(&pos)) < 2.0 {
                continue;
            }
            let p = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            let ham = |x: &[f64; 4], q: &[f64; 4]| 0.5 * linalg::quad(&st.g_con(x, 1.0), q, q);
            let (dx, dp, h) = st.hamilton(&pos, &p, 1.0);
            if let Spacetime::KerrNewman(kn) = &st {
                // The velocity alone (the closed form's observers) is Hamilton's dx/dλ.
                let v = kn.velocity(&pos, &p, 1.0);
                for i in 0..4 {
                    assert!(
                        (v[i] - dx[i]).abs() < 1e-14 * (1.0 + dx[i].abs()),
                        "velocity[{i}]"
                    );
                }
            }
            assert!((h - ham(&pos, &p)).abs() < 1e-12);
            let eps = 1e-6;
            for i in 0..4 {
                let (mut xp, mut xm) = (pos, pos);
                xp[i] += eps;
                xm[i] -= eps;
                let dh_dx = (ham(&xp, &p) - ham(&xm, &p)) / (2.0 * eps);
                assert!(
                    (dp[i] + dh_dx).abs() < 1e-7 * (1.0 + dh_dx.abs()),
                    "{} dp[{i}] = {} vs −∂H/∂x = {}",
                    st.name(),
                    dp[i],
                    -dh_dx
                );
                let (mut pp, mut pm) = (p, p);
                pp[i] += eps;
                pm[i] -= eps;
                let dh_dp = (ham(&pos, &pp) - ham(&pos, &pm)) / (2.0 * eps);
                assert!(
                    (dx[i] - dh_dp).abs() < 1e-7 * (1.0 + dh_dp.abs()),
                    "{} dx[{i}]",
                    st.name()
                );
            }
        }
    }
}

#[test]
fn kerr_schild_test_point() {
    let k = kn(1.0, 0.9, 0.0);
    let (f, l, r) = k.f_and_l(3.0, 4.0, 5.0, 1.0);
    assert_close(r, 7.042604652030, 1e-11, "r");
    assert_close(f, 0.281667228132, 1e-11, "f");
    assert_close(l[0], 0.490550636054, 1e-11, "l_x");
    assert_close(l[1], 0.505282435033, 1e-11, "l_y");
    assert_close(l[2], 0.709964600747, 1e-11, "l_z");
    let g = k.g_cov(&[0.0, 3.0, 4.0, 5.0], 1.0);
    assert_close(g[0][0], -0.718332771868, 1e-11, "g_tt");
}

#[test]
fn tetrads_are_orthonormal_static_and_zamo() {
    let st = Spacetime::kerr(1.0, 0.9);
    // r = 1000 (static) and r = 1.8 in the equatorial ergoregion (ZAMO: static impossible).
    for (r, kind) in [(1000.0, ObserverKind::Static), (1.8, ObserverKind::Zamo)] {
        let cam = camera(r, 90.0);
        let (pos, sheet) = cam.position(&st);
        let t = local_tetrad(&st, &pos, sheet, FRAC_PI_2, 0.0).unwrap();
        assert_eq!(t.kind, kind);
        let g = st.g_cov(&pos, sheet);
        let legs = [t.u, t.e_r, t.e_theta, t.e_phi];
        for (i, a) in legs.iter().enumerate() {
            for (j, b) in legs.iter().enumerate() {
                let want = if i != j {
                    0.0
                } else if i == 0 {
                    -1.0
                } else {
                    1.0
                };
                assert_close(linalg::quad(&g, a, b), want, 1e-12, "g(e_a, e_b)");
            }
        }
    }
    // Inside the horizon no tetrad: a clear error that names the horizon.
    let (pos, sheet) = camera(1.0, 90.0).position(&st);
    let err = local_tetrad(&st, &pos, sheet, FRAC_PI_2, 0.0).unwrap_err();
    assert!(err.reason.contains("horizon"), "{}", err.reason);
}

// --- Traced rays against analytic results ----------------------------------------

fn captured(st: &Spacetime, cam: &CameraPlacement, alpha: f64, beta: f64) -> bool {
    let r = trace_bardeen(st, cam, alpha, beta, &TraceOptions::default());
    match r.fate {
        Fate::Horizon => true,
        Fate::Escaped { .. } => false,
        other => panic!("unexpected fate {other:?} at α = {alpha}"),
    }
}

/// Bisection for the edge between captured (at `inside`) and escaping (at `outside`).
fn edge(st: &Spacetime, cam: &CameraPlacement, mut inside: f64, mut outside: f64, tol: f64) -> f64 {
    assert!(captured(st, cam, inside, 0.0) && !captured(st, cam, outside, 0.0));
    while (outside - inside).abs() > tol {
        let mid = 0.5 * (inside + outside);
        if captured(st, cam, mid, 0.0) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    0.5 * (inside + outside)
}

#[test]
fn schwarzschild_critical_impact_parameter() {
    let st = Spacetime::schwarzschild(1.0);
    let cam = camera(1000.0, 90.0);
    let b = edge(&st, &cam, 5.0, 5.5, 2e-6);
    assert_close(b, 3.0 * 3f64.sqrt(), 1e-5, "b_c");
}

/// Every radius of the API is in the coordinate of `Spacetime::radius`; converted to a
/// circumference radius and divided by √(−g_tt), the photon orbit gives the textbook
/// critical impact parameter in each spacetime: 3√3 M (Schwarzschild), 4 M (extremal
/// Reissner–Nordström), b₀ (the Ellis throat, where ℓ = 0 and g_tt = −1).
#[test]
fn photon_orbit_radii_share_one_radial_coordinate() {
    let cases = [
        (Spacetime::schwarzschild(1.0), 3.0 * 3f64.sqrt()),
        (Spacetime::KerrNewman(kn(1.0, 0.0, 1.0)), 4.0),
        (
            Spacetime::Ellis(spacetime::ellis::EllisWormhole { throat: 1.3 }),
            1.3,
        ),
    ];
    for (st, b_c) in cases {
        let r = st.photon_orbit(Direction::Prograde).unwrap();
        let g_tt = st.equatorial(r).map_or(-1.0, |m| m.g_tt);
        assert_close(
            st.circumference_radius(r) / (-g_tt).sqrt(),
            b_c,
            1e-9,
            st.name(),
        );
        // The point at that radius on the x axis measures the same radius.
        let x = match &st {
            Spacetime::Ellis(e) => e.isotropic_radius(r),
            _ => r,
        };
        assert_close(st.radius(&[0.0, x, 0.0, 0.0], 1.0), r, 1e-12, st.name());
    }
}

#[test]
fn reissner_nordstrom_extremal_critical_impact_parameter() {
    // Q = 1: photon sphere r = 2, b_c = r²/√(r² − 2r + Q²) = 4.
    let st = Spacetime::KerrNewman(kn(1.0, 0.0, 1.0));
    let b = edge(&st, &camera(1000.0, 90.0), 3.8, 4.2, 2e-6);
    assert_close(b, 4.0, 1e-5, "RN b_c");
}

fn deflection(st: &Spacetime, cam: &CameraPlacement, alpha: f64) -> f64 {
    let ray = bardeen_ray(st, cam, alpha, 0.0).unwrap();
    let r = trace(st, ray, &TraceOptions::default(), &mut NullObserver);
    let Fate::Escaped { direction: d, .. } = r.fate else {
        panic!("not escaped: {:?}", r.fate)
    };
    let (dx0, _, _) = st.hamilton(&ray.pos, &ray.p, 1.0);
    let v0 = spatial(&dx0);
    let future = st.sky_direction(&ray.pos, &[0.0, -v0[0], -v0[1], -v0[2]], 1.0, 1);
    angle_between(&future, &[-d[0], -d[1], -d[2]])
}

#[test]
fn schwarzschild_light_deflection_at_b_10() {
    let st = Spacetime::schwarzschild(1.0);
    // From far away, and from the usual camera distance (the asymptotic corrections of
    // both ends must then account for the 10⁻⁵ rad of bending beyond r = 1000).
    for d in [1e6, 1e3] {
        assert_close(
            deflection(&st, &camera(d, 90.0), 10.0),
            0.59039579,
            1e-6,
            "deflection",
        );
    }
    // Weak field: 4/b + (15π/4)/b² + (128/3)/b³ at b = 1000 (next term ~1e-10).
    let b = 1000.0;
    let series = 4.0 / b + 15.0 * PI / 4.0 / (b * b) + 128.0 / 3.0 / (b * b * b);
    assert_close(
        deflection(&st, &camera(1e7, 90.0), b),
        series,
        1e-9,
        "weak-field deflection",
    );
}

#[test]
fn kerr_edge_on_shadow_width() {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = camera(1000.0, 90.0);
    // Bardeen's critical curve crosses β = 0 at α = −2.844421 and 6.832319.
    let left = edge(&st, &cam, 0.0, -3.2, 2e-5);
    let right = edge(&st, &cam, 3.0, 7.2, 2e-5);
    assert_close(left, -2.844421, 1e-4, "left edge");
    assert_close(right, 6.832319, 1e-4, "right edge");
    assert_close(right - left, 9.676741, 1e-4, "width");
}

#[test]
fn conservation_over_1000_random_rays_from_r_1000() {
    let st = Spacetime::kerr(1.0, 0.9);
    let mut rng = rng();
    let opts = TraceOptions::default();
    let mut drifts = Vec::new();
    let mut fates = std::collections::BTreeMap::new();
    for _ in 0..1000 {
        let cam = CameraPlacement {
            distance: 1000.0,
            inclination: rng.random_range(0.0..PI),
            azimuth: rng.random_range(0.0..2.0 * PI),
        };
        let (alpha, beta) = (rng.random_range(-12.0..12.0), rng.random_range(-12.0..12.0));
        let r = trace_bardeen(&st, &cam, alpha, beta, &opts);
        *fates.entry(r.fate.name()).or_insert(0) += 1;
        let q0 = st.conserved(&r.start.pos, &r.start.p, 1.0).carter.unwrap();
        let q1 = st
            .conserved(&r.end.pos, &r.end.p, r.end.sheet)
            .carter
            .unwrap();
        drifts.push((q1 - q0).abs() / q0.abs().max(1.0));
        let e1 = st.conserved(&r.end.pos, &r.end.p, r.end.sheet).energy;
        assert_eq!(e1, -1.0, "E = −p_t is exact in a stationary metric");
    }
    drifts.sort_by(f64::total_cmp);
    let (median, max) = (drifts[500], drifts[999]);
    println!("Carter Q drift: median {median:.2e}, max {max:.2e}, fates {fates:?}");
    assert!(median < 1e-9, "median drift {median:e}");
    assert!(max < 1e-6, "max drift {max:e}");
    assert!(
        fates.get("horizon").copied().unwrap_or(0) > 50
            && fates.get("escaped").copied().unwrap_or(0) > 500
    );
}

#[test]
fn bardeen_and_screen_rays_agree_far_away() {
    // The two launch conventions (constants of motion vs the camera's tetrad) describe
    // the same ray up to O(M/D) (the static observer's local energy and lengths differ
    // from the asymptotic ones by factors 1 + O(M/D)): this pins down the orientation of
    // α and β.
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = camera(1e8, 60.0);
    for (alpha, beta) in [(8.0, 0.0), (0.0, 8.0), (-7.0, 5.0), (12.0, -9.0)] {
        let opts = TraceOptions::default();
        let a = trace(
            &st,
            bardeen_ray(&st, &cam, alpha, beta).unwrap(),
            &opts,
            &mut NullObserver,
        );
        let b = trace(
            &st,
            screen_ray(&st, &cam, alpha, beta).unwrap(),
            &opts,
            &mut NullObserver,
        );
        match (a.fate, b.fate) {
            (Fate::Escaped { direction: da, .. }, Fate::Escaped { direction: db, .. }) => {
                assert!(
                    angle_between(&da, &db) < 1e-6,
                    "α={alpha} β={beta}: {}",
                    angle_between(&da, &db)
                );
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn prograde_side_is_on_the_left() {
    // a > 0, edge-on: photons on the left (α < 0, λ > 0) co-rotate and get closer; the
    // shadow is shifted right. A ray at α = −3 escapes, one at α = +3 is captured.
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = camera(1000.0, 90.0);
    assert!(!captured(&st, &cam, -3.0, 0.0));
    assert!(captured(&st, &cam, 3.0, 0.0));
}

#[test]
fn rays_through_the_ring_continue_on_the_negative_sheet() {
    // a = 1.5 > M: no horizon. Down the axis (inclination 0, α = β = 0) the ray crosses
    // the disk r = 0 at its centre and ends in the r < 0 sheet's sky, never NaN.
    let st = Spacetime::kerr(1.0, 1.5);
    let r = trace_bardeen(
        &st,
        &camera(1000.0, 0.0),
        0.0,
        0.0,
        &TraceOptions::default(),
    );
    match r.fate {
        Fate::Escaped {
            universe,
            direction,
        } => {
            assert_eq!(universe, -1);
            assert!(direction.iter().all(|v| v.is_finite()));
            assert!(
                direction[2] < -0.99,
                "continues down the axis: {direction:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    // A fan of rays across the naked ring: all end cleanly, some on each sheet.
    let mut sheets = [0, 0];
    for i in 0..200 {
        let alpha = -4.0 + 8.0 * i as f64 / 199.0;
        let r = trace_bardeen(
            &st,
            &camera(1000.0, 30.0),
            alpha,
            0.3,
            &TraceOptions::default(),
        );
        match r.fate {
            Fate::Escaped { universe, .. } => sheets[usize::from(universe < 0)] += 1,
            Fate::Singularity => {}
            other => panic!("α = {alpha}: {other:?}"),
        }
        assert!(r
            .end
            .pos
            .iter()
            .chain(r.end.p.iter())
            .all(|v| v.is_finite()));
    }
    assert!(sheets[0] > 0 && sheets[1] > 0, "{sheets:?}");
}

#[test]
fn negative_mass_repels_and_its_centre_is_a_singularity() {
    let st = Spacetime::schwarzschild(-1.0);
    // Repulsion: the ray bends away, by the weak-field 4|M|/b to first order.
    // The deflection has the size of the attractive one with M → −M:
    // 4M/b + (15π/4)M²/b² + (128/3)M³/b³ + (3465π/64)M⁴/b⁴ + (3584/5)M⁵/b⁵ with M → −M
    // (next term ~10⁻¹¹ at b = 200).
    let b: f64 = 200.0;
    let cam = camera(1e6, 90.0);
    let defl = deflection(&st, &cam, b);
    let series = 4.0 / b - 15.0 * PI / 4.0 / b.powi(2) + 128.0 / 3.0 / b.powi(3)
        - 3465.0 * PI / 64.0 / b.powi(4)
        + 3584.0 / 5.0 / b.powi(5);
    assert_close(defl, series, 1e-9, "repulsive deflection");
    // ... and it bends away: the backward ray leaves (D, 0, 0) towards −x passing the
    // centre on the +y side (α > 0 is e_φ = +y), and repulsion turns it further to +y.
    let ray = bardeen_ray(&st, &cam, b, 0.0).unwrap();
    let r = trace(&st, ray, &TraceOptions::default(), &mut NullObserver);
    let Fate::Escaped { direction, .. } = r.fate else {
        panic!()
    };
    assert!(
        direction[1] > 1e-2,
        "bent away from the centre: {direction:?}"
    );
    assert!(r.min_radius > b);
    let radial = trace_bardeen(
        &st,
        &camera(1000.0, 90.0),
        0.0,
        0.0,
        &TraceOptions::default(),
    );
    assert_eq!(radial.fate, Fate::Singularity);
}

#[test]
fn ellis_wormhole_passes_rays_to_the_other_side() {
    let st = Spacetime::Ellis(spacetime::ellis::EllisWormhole { throat: 1.0 });
    let cam = camera(100.0, 90.0);
    let opts = TraceOptions::default();
    // Straight through the throat: the far sky. Directions there are labelled by the
    // angles (θ, φ) carried through the throat (ℓ → −ℓ), so a radial ray that entered
    // along the +x axis leaves along +x of the far side.
    let r = trace(
        &st,
        screen_ray(&st, &cam, 0.0, 0.0).unwrap(),
        &opts,
        &mut NullObserver,
    );
    match r.fate {
        Fate::Escaped {
            universe: -1,
            direction,
        } => assert!(angle_between(&direction, &[1.0, 0.0, 0.0]) < 1e-9),
        other => panic!("{other:?}"),
    }
    // The throat is a photon sphere of radius b₀: rays with impact parameter above b₀
    // turn back before it and stay on our side; below b₀ they pass through.
    let far = trace(
        &st,
        screen_ray(&st, &cam, 2.0, 0.0).unwrap(),
        &opts,
        &mut NullObserver,
    );
    assert!(
        matches!(far.fate, Fate::Escaped { universe: 1, .. }),
        "{:?}",
        far.fate
    );
    let near = trace(
        &st,
        screen_ray(&st, &cam, 0.5, 0.0).unwrap(),
        &opts,
        &mut NullObserver,
    );
    assert!(
        matches!(near.fate, Fate::Escaped { universe: -1, .. }),
        "{:?}",
        near.fate
    );
}

/// Bardeen's critical curve at β = 0 for an edge-on observer: the photon-orbit radius
/// where η(r) = 0, i.e. 4a² = r(r − 3)², and α = −λ(r) with
/// λ(r) = −(r³ − 3r² + a²r + a²)/(a(r − 1)) (physics-values.md).
fn critical_alpha(a: f64, prograde: bool) -> f64 {
    let f = |r: f64| r * (r - 3.0).powi(2) - 4.0 * a * a;
    let (mut lo, mut hi) = if prograde {
        (1.0 + 1e-12, 3.0)
    } else {
        (3.0, 4.0 + 1e-9)
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(lo) < 0.0) == (f(mid) < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = 0.5 * (lo + hi);
    (r.powi(3) - 3.0 * r * r + a * a * r + a * a) / (a * (r - 1.0))
}

#[test]
fn high_spin_shadow_edges_match_bardeen() {
    // Near-extremal holes: the capture shortcuts near the horizon must not eat rays that
    // turn just outside it (the prograde edge is where those rays are).
    for a in [0.99, 0.998] {
        let st = Spacetime::kerr(1.0, a);
        let cam = camera(1000.0, 90.0);
        let (left, right) = (critical_alpha(a, true), critical_alpha(a, false));
        let l = edge(&st, &cam, 0.0, left - 0.4, 2e-5);
        let r = edge(&st, &cam, 3.0, right + 0.4, 2e-5);
        assert_close(l, left, 1e-4, "prograde edge");
        assert_close(r, right, 1e-4, "retrograde edge");
    }
}

// --- Capture at (nearly) degenerate horizons, against the radial potential -------------

/// Kerr's radial potential per E², R(r) = r⁴ + (a² − λ² − η) r² + 2(η + (λ − a)²) r − a²η
/// (M = 1; Bardeen 1973; Gralla & Lupsasca 2020), written out here
/// independently of the library.
fn kerr_radial(a: f64, lambda: f64, eta: f64, r: f64) -> f64 {
    r.powi(4) + (a * a - lambda * lambda - eta) * r * r + 2.0 * (eta + (lambda - a).powi(2)) * r
        - a * a * eta
}

/// The largest root of R below `from` and above `floor` (where a ray launched at `from`
/// moving inwards turns), by a fine scan down and bisection; `None` if R > 0 throughout.
fn turning_point(a: f64, lambda: f64, eta: f64, from: f64, floor: f64) -> Option<f64> {
    let f = |r: f64| kerr_radial(a, lambda, eta, r);
    let mut hi = from;
    while hi > floor {
        let lo = (hi * (1.0 - 1e-4)).max(floor);
        if f(lo) <= 0.0 {
            let (mut lo, mut hi) = (lo, hi);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(mid) <= 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(hi);
        }
        if lo == floor {
            break;
        }
        hi = lo;
    }
    None
}

fn kerr_horizon(a: f64) -> f64 {
    1.0 + (1.0 - a * a).sqrt()
}

/// Bardeen's critical curve (M = 1): the spherical photon orbit at r has
/// λ(r) = −(r³ − 3r² + a²r + a²)/(a(r − 1)), η(r) = r³(4a² − r(r − 3)²)/(a²(r − 1)²);
/// seen at inclination i, α = −λ/sin i and β = √(η + a² cos² i − λ² cot² i).
fn critical_point(a: f64, r: f64, inclination: f64) -> Option<(f64, f64)> {
    let lambda = -(r.powi(3) - 3.0 * r * r + a * a * r + a * a) / (a * (r - 1.0));
    let eta = r.powi(3) * (4.0 * a * a - r * (r - 3.0).powi(2)) / (a * a * (r - 1.0).powi(2));
    let (s, c) = inclination.sin_cos();
    let beta2 = eta + a * a * c * c - lambda * lambda * (c / s).powi(2);
    (beta2 > 0.0).then(|| (-lambda / s, beta2.sqrt()))
}

#[test]
fn near_extremal_equatorial_ray_turns_at_the_root_of_the_radial_potential() {
    // Issue 12, item 5: at a = 0.99998 the ray with λ = 2.0306747 turns at r = 1.0300
    // (the largest root of R) and escapes, with or without capture shortcuts.
    let a = 0.99998;
    let lambda = 2.0306747;
    let st = Spacetime::kerr(1.0, a);
    let turn = turning_point(a, lambda, 0.0, 1000.0, kerr_horizon(a)).expect("a turning point");
    assert_close(turn, 1.0300, 1e-4, "turning point");
    for capture_inside in [f64::INFINITY, 0.0] {
        let opts = TraceOptions {
            capture_inside,
            ..Default::default()
        };
        let r = trace_bardeen(&st, &camera(1000.0, 90.0), -lambda, 0.0, &opts);
        assert!(matches!(r.fate, Fate::Escaped { .. }), "{:?}", r.fate);
        assert_close(r.min_radius, turn, 1e-6, "min_radius");
        assert!(r.steps < 10_000, "{} steps", r.steps);
    }
    // Rays with smaller λ have no turning point and fall in: at once by default, and
    // followed down to the horizon's margin when asked to.
    for lambda in [2.0, 1.5] {
        assert_eq!(turning_point(a, lambda, 0.0, 1000.0, kerr_horizon(a)), None);
        for capture_inside in [f64::INFINITY, 0.0] {
            let opts = TraceOptions {
                capture_inside,
                ..Default::default()
            };
            let r = trace_bardeen(&st, &camera(1000.0, 90.0), -lambda, 0.0, &opts);
            assert_eq!(r.fate, Fate::Horizon, "λ = {lambda}");
            if capture_inside == 0.0 {
                assert!(r.min_radius < kerr_horizon(a) + 0.0101, "{}", r.min_radius);
                assert!(r.steps < 20_000, "{} steps", r.steps);
            }
        }
    }
}

#[test]
fn near_extremal_shadow_edge_matches_bardeen_all_round() {
    // a = 0.99998 (prograde photon orbit 10⁻³ M above the horizon): points just inside
    // Bardeen's critical curve fall in — also when followed to the horizon — and points
    // just outside escape, along the whole curve including its flat prograde part
    // (λ ≈ 2, the near-horizon rays).
    let a = 0.99998;
    let st = Spacetime::kerr(1.0, a);
    let rp = 2.0 * (1.0 + ((2.0 / 3.0) * (-a).acos()).cos());
    let rr = 2.0 * (1.0 + ((2.0 / 3.0) * a.acos()).cos());
    let opts = TraceOptions {
        tolerance: 1e-9,
        ..Default::default()
    };
    let follow = TraceOptions {
        capture_inside: 0.0,
        ..opts
    };
    let mut checked = 0;
    for inclination_deg in [90.0, 60.0] {
        let inc = f64::to_radians(inclination_deg);
        let cam = camera(1000.0, inclination_deg);
        // A point inside the shadow: the centre line α = 2a/sin i (the orbit at r = 3).
        let centre = 2.0 * a / inc.sin();
        for s in [0.0005, 0.003, 0.02, 0.08, 0.2, 0.4, 0.6, 0.8, 0.95, 0.999] {
            let r = rp + s * (rr - rp);
            let Some((alpha, beta)) = critical_point(a, r, inc) else {
                continue;
            };
            for (factor, inside) in [(0.998, true), (1.002, false)] {
                let (al, be) = (centre + factor * (alpha - centre), factor * beta);
                let res = trace_bardeen(&st, &cam, al, be, &opts);
                let what =
                    format!("i = {inclination_deg}°, orbit r = {r:.5}, α = {al:.5}, β = {be:.5}");
                if inside {
                    assert_eq!(res.fate, Fate::Horizon, "{what}");
                    let deep = trace_bardeen(&st, &cam, al, be, &follow);
                    assert_eq!(deep.fate, Fate::Horizon, "{what}, followed");
                    assert!(
                        deep.min_radius < kerr_horizon(a) + 0.0101,
                        "{what}: followed to {}",
                        deep.min_radius
                    );
                } else {
                    assert!(
                        matches!(res.fate, Fate::Escaped { .. }),
                        "{what}: {:?}",
                        res.fate
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 30, "{checked} points");
}

#[test]
fn barely_naked_kerr_is_traced_through_r_equal_m() {
    // a = 1.0001: no horizon, Δ_min = a² − M² = 2 × 10⁻⁴ M² at r = M, where a backward
    // ray passing inwards is blueshifted to |k| ~ 1/Δ_min in these coordinates. Every ray
    // must reach the turning point of its radial potential — above M, or below it after
    // passing r ≈ M — and come back out; vortical rays (η < 0, no root at all) reach the
    // ring's disk r = 0 and pass to the other sheet.
    let a = 1.0001;
    let st = Spacetime::kerr(1.0, a);
    let opts = TraceOptions::default();
    for (inclination, alpha, beta) in [
        (90.0, -2.0306747, 0.0),
        (90.0, -1.99, 0.0),
        (90.0, -2.0, 0.5),
        (90.0, -1.9, 0.2),
        (90.0, -1.5, 1.0),
        (90.0, -1.0, -0.3),
        (60.0, -2.0, 0.5),
    ] {
        let i = f64::to_radians(inclination);
        let lambda = -alpha * i.sin();
        let eta = beta * beta + (alpha * alpha - a * a) * i.cos().powi(2);
        let turn = turning_point(a, lambda, eta, 1000.0, 1e-9).expect("a turning point");
        let r = trace_bardeen(&st, &camera(1000.0, inclination), alpha, beta, &opts);
        let what = format!("i = {inclination}°, α = {alpha}, β = {beta}: {:?}", r.fate);
        assert!(
            matches!(r.fate, Fate::Escaped { universe: 1, .. }),
            "{what}"
        );
        // To 10⁻⁵: crossing r ≈ M costs the constants ~tol/Δ_min of relative accuracy.
        assert_close(r.min_radius, turn, 1e-5, &what);
    }
    for (alpha, beta) in [(0.2, 0.1), (-0.5, 0.2)] {
        let i = f64::to_radians(60.0);
        let (lambda, eta) = (
            -alpha * i.sin(),
            beta * beta + (alpha * alpha - a * a) * 0.25,
        );
        assert!(eta < 0.0);
        assert_eq!(turning_point(a, lambda, eta, 1000.0, 1e-9), None);
        let ray = bardeen_ray(&st, &camera(1000.0, 60.0), alpha, beta).unwrap();
        let mut sheets = SheetWatch(false);
        let r = trace(&st, ray, &opts, &mut sheets);
        assert!(
            sheets.0 && !matches!(r.fate, Fate::Horizon | Fate::MaxSteps | Fate::Error(_)),
            "α = {alpha}, β = {beta}: {:?}, min r {}, other sheet {}",
            r.fate,
            r.min_radius,
            sheets.0
        );
    }
}

/// Whether a ray ever was on the r < 0 sheet.
struct SheetWatch(bool);
impl spacetime::StepObserver for SheetWatch {
    fn accept(&mut self, _: &spacetime::RayState, to: &spacetime::RayState, _: f64) -> bool {
        self.0 |= to.sheet < 0.0;
        true
    }
}
