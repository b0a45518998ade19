//! `gargantua trace` with the integrator reports the ray's own extrema, not those of its
//! step points: the closest approach is the largest root of the radial potential
//! R(r) = [(r² + a²)E − aL]² − Δ[Q + (L − aE)²] (Carter 1968; Chandrasekhar, *The
//! Mathematical Theory of Black Holes*, §63), and the disk crossings are the closed
//! form's; and an equatorial ray costs what its neighbours cost (no step cap near the
//! plane).

use scene::Scene;
use serde_json::Value;

fn scene(spin: f64, inclination: f64, method: &str) -> Scene {
    Scene::from_toml_with_overrides(
        "",
        "test",
        &[
            "spacetime.kind=kerr".into(),
            format!("spacetime.spin={spin}"),
            format!("camera.inclination={inclination}"),
            format!("integrator.method={method}"),
        ],
    )
    .expect("scene")
}

fn trace(s: &Scene, alpha: f64, beta: f64) -> Value {
    gargantua::trace::report(s, alpha, beta, false).expect("trace")
}

/// The largest root of R(r) (unit mass) below `r_max`, by bisection from a bracket
/// found scanning down from r_max; written out here rather than taken from the
/// spacetime crate, which the trace itself uses.
fn turning_point(a: f64, e: f64, l: f64, q: f64, r_max: f64) -> f64 {
    let big_r = |r: f64| {
        let delta = r * r - 2.0 * r + a * a;
        ((r * r + a * a) * e - a * l).powi(2) - delta * (q + (l - a * e).powi(2))
    };
    let mut hi = r_max;
    assert!(big_r(hi) > 0.0);
    let mut lo = hi;
    while big_r(lo) > 0.0 {
        hi = lo;
        lo *= 0.999;
        assert!(lo > 1.0, "no turning point outside the horizon");
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if big_r(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_closest_approach_is_the_turning_point() {
    let mut worst: f64 = 0.0;
    for (spin, inclination, alpha, beta) in [
        (0.5, 17.0, -6.2, 4.4),
        (0.5, 17.0, 6.0, -2.0),
        (0.0, 60.0, 5.5, 1.0),
        (0.9, 80.0, -6.0, 0.5),
        (0.9, 80.0, 7.0, 3.0),
        (0.99, 45.0, -3.0, 6.0),
        (-0.7, 30.0, 8.0, 0.0),
    ] {
        let report = trace(&scene(spin, inclination, "numerical"), alpha, beta);
        assert_eq!(report["fate"], "escaped", "{report}");
        let c = &report["conserved"];
        let (e, l, q) = (
            c["energy"]["start"].as_f64().unwrap(),
            c["angular_momentum"]["start"].as_f64().unwrap(),
            c["carter"]["start"].as_f64().unwrap(),
        );
        let expected = turning_point(spin, e, l, q, 1000.0);
        let got = report["min_radius"].as_f64().unwrap();
        let rel = (got / expected - 1.0).abs();
        eprintln!("a = {spin}, i = {inclination}, (α, β) = ({alpha}, {beta}): min_radius {got} root {expected} (rel {rel:.1e})");
        assert!(
            rel < 1e-8,
            "min_radius {got} vs the root of R(r) {expected}"
        );
        worst = worst.max(rel);
    }
    eprintln!("worst relative error {worst:.1e}");
}

#[test]
fn disk_crossings_are_the_closed_forms() {
    for (spin, inclination, alpha, beta) in [
        (0.9, 80.0, -6.0, 0.01),
        (0.9, 80.0, -6.0, 0.5),
        (0.9, 80.0, -6.0, 2.0),
        (0.5, 60.0, 5.0, -1.0),
    ] {
        let numerical = trace(&scene(spin, inclination, "numerical"), alpha, beta);
        let analytic = trace(&scene(spin, inclination, "analytic"), alpha, beta);
        let radii = |r: &Value| -> Vec<(f64, f64)> {
            r["disk_crossings"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| {
                    (
                        c["radius"].as_f64().unwrap(),
                        c["redshift"].as_f64().unwrap(),
                    )
                })
                .collect()
        };
        let (n, a) = (radii(&numerical), radii(&analytic));
        assert!(!a.is_empty() && n.len() == a.len(), "{n:?} vs {a:?}");
        for ((rn, gn), (ra, ga)) in n.iter().zip(&a) {
            assert!((rn / ra - 1.0).abs() < 1e-8, "radius {rn} vs {ra}");
            assert!((gn / ga - 1.0).abs() < 1e-8, "redshift {gn} vs {ga}");
        }
    }
}

#[test]
fn an_equatorial_ray_costs_what_its_neighbours_cost() {
    let s = scene(0.9, 90.0, "numerical");
    let steps = |beta: f64| trace(&s, -6.0, beta)["steps"].as_u64().unwrap() as f64;
    let (plane, near, off) = (steps(0.0), steps(0.01), steps(0.5));
    eprintln!("steps at β = 0, 0.01, 0.5: {plane} {near} {off}");
    assert!(
        plane < 3.0 * off && near < 3.0 * off,
        "{plane} {near} vs {off}"
    );
}
