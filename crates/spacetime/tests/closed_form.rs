//! The closed-form Kerr rays (`spacetime::kerr_rays`) against their own differential
//! equations and against the numerical integrator.

use rand::{RngExt, SeedableRng};
use spacetime::kerr_newman::KerrNewman;
use spacetime::kerr_rays::{AnalyticFate, KerrRay, RootCase};
use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::linalg::{angle_between, Vec4};
use spacetime::{trace, Fate, RayState, Spacetime, StepObserver, TraceOptions};

fn kerr(a: f64) -> (KerrNewman, Spacetime) {
    let kn = KerrNewman {
        mass: 1.0,
        spin: a,
        charge: 0.0,
    };
    (kn, Spacetime::KerrNewman(kn))
}

fn camera(distance: f64, inclination: f64) -> CameraPlacement {
    CameraPlacement {
        distance,
        inclination,
        azimuth: 0.3,
    }
}

/// Records every accepted state with steps capped near the plane and near the hole,
/// so that the cubic Hermite interpolants between states resolve crossings and the
/// periapsis to ~10⁻¹⁰ M.
struct Recorder {
    states: Vec<(RayState, f64)>,
}

impl StepObserver for Recorder {
    fn max_step(&mut self, state: &RayState, velocity: &Vec4) -> f64 {
        let x = &state.pos;
        let r = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
        let v = (velocity[1].powi(2) + velocity[2].powi(2) + velocity[3].powi(2)).sqrt();
        if r < 3000.0 {
            x[3].abs().max(0.004 * r).min(0.01 * r) / v
        } else {
            f64::INFINITY
        }
    }
    fn accept(&mut self, from: &RayState, to: &RayState, h: f64) -> bool {
        if self.states.is_empty() {
            self.states.push((*from, 0.0));
        }
        self.states.push((*to, h));
        true
    }
}

fn hermite(st: &Spacetime, a: &RayState, b: &RayState, h: f64, s: f64) -> Vec4 {
    let (d0, _, _) = st.hamilton(&a.pos, &a.p, 1.0);
    let (d1, _, _) = st.hamilton(&b.pos, &b.p, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let bas = [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ];
    std::array::from_fn(|m| {
        bas[0] * a.pos[m] + bas[1] * h * d0[m] + bas[2] * b.pos[m] + bas[3] * h * d1[m]
    })
}

struct Numerical {
    fate: Fate,
    crossings: Vec<f64>,
    min_radius: f64,
}

fn numerical(kn: &KerrNewman, st: &Spacetime, start: RayState, tolerance: f64) -> Numerical {
    // Followed to the horizon's margin (not stopped once capture is certain), and out to
    // 10⁶ M, where the spin's share of the bending still ahead (~4aM/r², which the
    // integrator's asymptotic correction leaves out) is below 10⁻¹¹ rad.
    let r_plus = kn.horizons()[0];
    let opts = TraceOptions {
        tolerance,
        escape_radius: Some(1e6),
        capture_inside: r_plus,
        ..Default::default()
    };
    let mut rec = Recorder { states: Vec::new() };
    let res = trace(st, start, &opts, &mut rec);
    let r_of = |p: &Vec4| kn.radius(p[1], p[2], p[3], 1.0);
    let mut crossings = Vec::new();
    let mut min_radius = kn.radius(start.pos[1], start.pos[2], start.pos[3], 1.0);
    for w in rec.states.windows(2) {
        let ((a, _), (b, h)) = (&w[0], &w[1]);
        if (a.pos[3] > 0.0) != (b.pos[3] > 0.0) {
            // Bisection on the Hermite interpolant of z.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if (hermite(st, a, b, *h, mid)[3] > 0.0) == (a.pos[3] > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            crossings.push(r_of(&hermite(st, a, b, *h, 0.5 * (lo + hi))));
        }
        min_radius = min_radius.min(r_of(&b.pos));
    }
    // Refine the minimum on the interpolants next to the smallest state.
    if let Some(i) = (1..rec.states.len())
        .min_by(|&i, &j| r_of(&rec.states[i].0.pos).total_cmp(&r_of(&rec.states[j].0.pos)))
    {
        for k in [i, i + 1] {
            if k == 0 || k >= rec.states.len() {
                continue;
            }
            let ((a, _), (b, h)) = (&rec.states[k - 1], &rec.states[k]);
            // Golden-section search of r on [0, 1].
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            let g = 0.618_033_988_749_895;
            for _ in 0..80 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if r_of(&hermite(st, a, b, *h, m1)) < r_of(&hermite(st, a, b, *h, m2)) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            min_radius = min_radius.min(r_of(&hermite(st, a, b, *h, 0.5 * (lo + hi))));
        }
    }
    Numerical {
        fate: res.fate,
        crossings,
        min_radius,
    }
}

/// A point of the critical curve (the shadow's edge) at inclination i for photon-orbit
/// radius r (Bardeen 1973; physics-values.md), or None where β² < 0.
fn critical(a: f64, r: f64, inc: f64) -> Option<(f64, f64)> {
    let (lambda, eta) = if a == 0.0 {
        // The circle of radius √27: λ, η of a point on it chosen by r ∈ [3 − 1, 3 + 1].
        let b2 = 27.0;
        let l = (r - 3.0) * 27f64.sqrt();
        (l, b2 - l * l)
    } else {
        (
            -(r * r * r - 3.0 * r * r + a * a * r + a * a) / (a * (r - 1.0)),
            r * r * r * (4.0 * a * a - r * (r - 3.0).powi(2)) / (a * a * (r - 1.0).powi(2)),
        )
    };
    let (s, c) = inc.sin_cos();
    let beta2 = eta + a * a * c * c - lambda * lambda * c * c / (s * s);
    (beta2 >= 0.0).then(|| (-lambda / s, beta2.sqrt()))
}

fn photon_orbits(a: f64) -> (f64, f64) {
    if a == 0.0 {
        return (2.0, 4.0);
    }
    let f = |s: f64| 2.0 * (1.0 + ((2.0 / 3.0) * (s * a).acos()).cos());
    (f(-1.0), f(1.0))
}

#[derive(Default, Debug)]
struct Tally {
    rays: usize,
    fallback: usize,
    escaped: usize,
    captured: usize,
    turning: usize,
    max_direction: f64,
    max_crossing: f64,
    max_min_radius: f64,
    max_half_orbits: usize,
    /// Rays that needed the integrator at 10⁻¹³ to agree within 10⁻⁸.
    refined: usize,
    /// Rays where the integrator's own error exceeds 10⁻⁹ (see `compare`).
    reference_limited: usize,
    max_reference_limited: f64,
}

/// The largest difference between the closed form and one numerical run: escape
/// direction (rad), crossing radii and periapsis (M); the fates and crossing counts must match.
fn differences(
    kn: &KerrNewman,
    cf: &KerrRay,
    num: &Numerical,
    cam: &CameraPlacement,
    what: &str,
) -> [f64; 3] {
    let mut out = [0.0; 3];
    match (&cf.fate, &num.fate) {
        (AnalyticFate::Escaped { direction, .. }, Fate::Escaped { direction: d, .. }) => {
            out[0] = angle_between(direction, d)
        }
        (AnalyticFate::Horizon, Fate::Horizon) => {}
        (a, b) => panic!("{what}: closed form {a:?}, integrator {b:?}"),
    }
    // Crossings beyond the integrator's horizon margin (it stops at r₊ + 10⁻² M), and
    // none at the camera (edge-on it sits within rounding of the plane).
    let floor = kn.horizons()[0] + 0.011;
    let keep = |r: &f64| *r > floor && *r < 0.99 * cam.distance;
    let mine: Vec<f64> = cf
        .crossings()
        .iter()
        .map(|c| c.radius)
        .filter(keep)
        .collect();
    let theirs: Vec<f64> = num.crossings.iter().copied().filter(keep).collect();
    assert_eq!(
        mine.len(),
        theirs.len(),
        "{what}: crossings {mine:?} vs {theirs:?}"
    );
    // In M out to 50 M (where disks are); beyond, in units of r/50: there the crossings
    // are ever more grazing and the radius ever more sensitive to the ray's direction.
    for (x, y) in mine.iter().zip(&theirs) {
        out[1] = out[1].max((x - y).abs() / (x / 50.0).max(1.0));
    }
    if cf.mino_turn.is_some() {
        out[2] = (cf.min_radius() - num.min_radius).abs();
    }
    out
}

/// Compares one image-plane ray. The integrator at tolerance 10⁻¹² must agree within
/// 10⁻⁸ (rad, M). Where it does not, it is rerun at 10⁻¹³: if its two answers agree
/// within 10⁻⁹ the reference is trusted and must agree within 10⁻⁸. Otherwise — rays
/// that circle the photon shell, along which the integrator's drift of the constants
/// (≈10⁻¹⁰, not lowered by a tighter tolerance) is amplified orbit by orbit — the
/// reference is limited by its own error: such rays are counted (`reference_limited`),
/// must agree within 10⁻⁵ or have halved their distance to the closed form, and may be at most a few per cent of the rays. (For one such
/// ray, a = 0, the closed form's crossing radii agree with a 30-digit quadrature of
/// ∫dr/√R to 10⁻¹³ M where the integrator is 1.6 × 10⁻⁸ M off; see docs/physics.md.)
fn compare(
    kn: &KerrNewman,
    st: &Spacetime,
    cam: &CameraPlacement,
    (alpha, beta): (f64, f64),
    t: &mut Tally,
) {
    let Ok(ray) = bardeen_ray(st, cam, alpha, beta) else {
        return;
    };
    t.rays += 1;
    let cf = match KerrRay::new(kn, &ray) {
        Ok(cf) => cf,
        Err(_) => {
            t.fallback += 1;
            return;
        }
    };
    let what = format!(
        "a {} i {} α {alpha} β {beta} ({:?})",
        kn.spin, cam.inclination, cf.case
    );
    let num = numerical(kn, st, ray, 1e-12);
    let mut d = differences(kn, &cf, &num, cam, &what);
    if d.iter().any(|e| *e >= 1e-8) {
        let fine = numerical(kn, st, ray, 1e-13);
        let d2 = differences(kn, &cf, &fine, cam, &what);
        let trusted = (0..3).all(|k| (d[k] - d2[k]).abs() < 1e-9);
        for k in 0..3 {
            // Untrusted: within 10⁻⁵, or at least converging (halved) towards the closed form.
            let ok = if trusted {
                d2[k] < 1e-8
            } else {
                d2[k] < 1e-5 || 2.0 * d2[k] < d[k]
            };
            assert!(
                ok,
                "{what}: quantity {k} off by {:e} at 10⁻¹², {:e} at 10⁻¹³",
                d[k], d2[k]
            );
        }
        if trusted {
            t.refined += 1;
            d = d2;
        } else {
            t.reference_limited += 1;
            t.max_reference_limited = t
                .max_reference_limited
                .max(d2.iter().copied().fold(0.0, f64::max));
            d = [0.0; 3];
        }
    }
    match cf.fate {
        AnalyticFate::Escaped { .. } => t.escaped += 1,
        AnalyticFate::Horizon => t.captured += 1,
    }
    if cf.mino_turn.is_some() {
        t.turning += 1;
    }
    t.max_half_orbits = t.max_half_orbits.max(cf.crossings().len());
    t.max_direction = t.max_direction.max(d[0]);
    t.max_crossing = t.max_crossing.max(d[1]);
    t.max_min_radius = t.max_min_radius.max(d[2]);
}

/// 10⁴ random rays: a ∈ {0, 0.5, 0.9, 0.998}, inclinations from 0.5° to edge-on, image
/// points from 0.5 to 1.6 times the shadow's radius along random directions of its
/// edge, and one in eight within 10⁻³–10⁻⁵ (relative) of the edge, which circle the
/// hole several times.
#[test]
fn ten_thousand_rays_agree_with_the_integrator() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261216);
    let mut tally = Tally::default();
    let per_spin: usize = std::env::var("CF_PER_SPIN")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2500);
    for &a in &[0.0, 0.5, 0.9, 0.998] {
        let (kn, st) = kerr(a);
        let (r_lo, r_hi) = photon_orbits(a);
        let mut done = 0;
        while done < per_spin {
            let inc: f64 = if rng.random_range(0.0..1.0) < 0.1 {
                std::f64::consts::FRAC_PI_2
            } else {
                rng.random_range(0.5f64.to_radians()..std::f64::consts::FRAC_PI_2)
            };
            let r: f64 = rng.random_range(r_lo..r_hi);
            let Some((ac, bc)) = critical(a, r, inc) else {
                continue;
            };
            let bc = if rng.random_range(0.0..1.0) < 0.5 {
                -bc
            } else {
                bc
            };
            let scale = if rng.random_range(0.0..1.0) < 0.125 {
                let e = 10f64.powf(rng.random_range(-5.0..-3.0));
                1.0 + if rng.random_range(0.0..1.0) < 0.5 {
                    e
                } else {
                    -e
                }
            } else {
                rng.random_range(0.5..1.6)
            };
            let cam = camera(1000.0, inc);
            compare(&kn, &st, &cam, (ac * scale, bc * scale), &mut tally);
            done += 1;
        }
    }
    println!("{tally:?}");
    assert!(
        tally.fallback * 50 < tally.rays,
        "too many rays without a closed form: {tally:?}"
    );
    assert!(tally.reference_limited * 25 < tally.rays, "{tally:?}");
}

/// Near-extremal spin a = 0.99998: rays near the prograde edge of the shadow (which turn
/// within 0.1 M of the horizon) and across it, edge-on and at 60°.
#[test]
fn near_extremal_rays_agree_with_the_integrator() {
    let a = 0.99998;
    let (kn, st) = kerr(a);
    let (r_lo, r_hi) = photon_orbits(a);
    let mut tally = Tally::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(99998);
    for &inc in &[60f64.to_radians(), 89.9f64.to_radians()] {
        let cam = camera(1000.0, inc);
        for _ in 0..150 {
            let r = r_lo + (r_hi - r_lo) * rng.random_range(0.0f64..1.0).powi(3);
            let Some((ac, bc)) = critical(a, r, inc) else {
                continue;
            };
            let scale = 1.0 + 10f64.powf(rng.random_range(-4.0..-1.0));
            compare(&kn, &st, &cam, (ac * scale, bc * scale), &mut tally);
            compare(&kn, &st, &cam, (ac * 0.9, -bc * 0.9), &mut tally);
        }
    }
    println!("{tally:?}");
    assert!(tally.turning > 100 && tally.fallback == 0, "{tally:?}");
    assert!(tally.reference_limited * 2 < tally.rays, "{tally:?}");
}

/// r(s), θ(s), φ(s), t(s) and the affine parameter of the closed form satisfy the
/// equations of motion (central differences in Mino time), in every root case.
#[test]
fn closed_form_solves_the_equations_of_motion() {
    let mut seen = std::collections::BTreeSet::new();
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut tries = 0;
    while seen.len() < 3 && tries < 20000 {
        tries += 1;
        let a: f64 = rng.random_range(0.0..0.99);
        let (kn, st) = kerr(a);
        let inc: f64 = rng.random_range(0.02..1.5);
        let cam = camera(rng.random_range(20.0..2000.0), inc);
        let w = if tries % 2 == 0 { 7.0 } else { 1.5 };
        let (al, be) = (rng.random_range(-w..w), rng.random_range(-w..w));
        let Ok(ray) = bardeen_ray(&st, &cam, al, be) else {
            continue;
        };
        let Ok(cf) = KerrRay::new(&kn, &ray) else {
            continue;
        };
        if !seen.insert(cf.case.number()) && tries > 50 {
            continue;
        }
        let (l, e) = (cf.lambda, cf.eta);
        let s_end = cf.mino_end.min(50.0);
        for k in 1..20 {
            let s = s_end * k as f64 / 20.0;
            let h = 1e-5 * s_end;
            let (p, pm, pp) = (cf.point(s), cf.point(s - h), cf.point(s + h));
            let r = p.r;
            let big_r = cf.rpot(r);
            assert!(
                (p.dr * p.dr - big_r).abs() < 1e-8 * (1.0 + big_r.abs()),
                "R: {} vs {big_r}",
                p.dr * p.dr
            );
            let d = |x: f64, y: f64| (y - x) / (2.0 * h);
            let dr_fd = d(pm.r, pp.r);
            assert!(
                (dr_fd - p.dr).abs() < 1e-5 * (1.0 + p.dr.abs()),
                "{:?} dr/ds {dr_fd} vs {}",
                cf.case,
                p.dr
            );
            let (ct, st2) = (p.cos_theta, p.sin_theta * p.sin_theta);
            let theta = e + a * a * ct * ct - l * l * ct * ct / st2;
            assert!(
                (p.dtheta * p.dtheta - theta).abs() < 1e-8 * (1.0 + theta),
                "Θ"
            );
            let delta = r * r - 2.0 * r + a * a;
            let dphi = -(a * (2.0 * r - a * l) / delta + l / st2);
            let dt = -((r * r + a * a) * (r * r + a * a - a * l) / delta + a * (l - a * st2));
            let mut dphi_fd = d(pm.phi, pp.phi);
            // φ̃ = φ + ∫a/Δ dr: its derivative picks up (a/Δ) dr/ds; t̄ likewise (2r/Δ) dr/ds.
            dphi_fd -= a / delta * p.dr;
            let dt_fd = d(pm.t, pp.t) - 2.0 * r / delta * p.dr;
            let sigma = r * r + a * a * ct * ct;
            let daff_fd = d(pm.affine, pp.affine) * cf.energy;
            let tol = |x: f64| 1e-5 * (1.0 + x.abs());
            assert!(
                (dphi_fd - dphi).abs() < tol(dphi),
                "{:?} dφ/ds {dphi_fd} vs {dphi}",
                cf.case
            );
            assert!(
                (dt_fd - dt).abs() < tol(dt),
                "{:?} dt/ds {dt_fd} vs {dt}",
                cf.case
            );
            assert!(
                (daff_fd - sigma).abs() < tol(sigma),
                "{:?} dλ/ds {daff_fd} vs {sigma}",
                cf.case
            );
        }
    }
    assert_eq!(seen.len(), 3, "cases met: {seen:?}");
    let _ = RootCase::One;
}

/// The Kerr–Schild states of the closed form are null, and their momentum raised is the
/// velocity of their positions: dx^μ/dλ (central differences in the affine parameter).
#[test]
fn closed_form_states_move_with_their_momentum() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut checked = 0;
    while checked < 200 {
        let a: f64 = rng.random_range(0.0..0.99);
        let (kn, st) = kerr(a);
        let cam = camera(rng.random_range(20.0..200.0), rng.random_range(0.05..1.5));
        let Ok(ray) = bardeen_ray(
            &st,
            &cam,
            rng.random_range(-9.0..9.0),
            rng.random_range(-9.0..9.0),
        ) else {
            continue;
        };
        let Ok(cf) = KerrRay::new(&kn, &ray) else {
            continue;
        };
        let s = cf.mino_end.min(30.0) * rng.random_range(0.05..0.95);
        let h = 1e-6;
        let (p, pm, pp) = (cf.point(s), cf.point(s - h), cf.point(s + h));
        let (x, xm, xp) = (cf.state(&kn, &p), cf.state(&kn, &pm), cf.state(&kn, &pp));
        let (dx, _, ham) = st.hamilton(&x.pos, &x.p, 1.0);
        let dl = pp.affine - pm.affine;
        let k2 = x.p.iter().map(|v| v * v).sum::<f64>();
        assert!(ham.abs() < 1e-9 * k2.max(1.0), "H = {ham:e} at r {}", p.r);
        for m in 0..4 {
            let fd = (xp.pos[m] - xm.pos[m]) / dl;
            assert!(
                (fd - dx[m]).abs() < 1e-5 * (1.0 + dx[m].abs()),
                "{:?} dx^{m}/dλ {fd} vs {} at r {}",
                cf.case,
                dx[m],
                p.r
            );
        }
        checked += 1;
    }
}
