//! Pictures taken by moving cameras, against analytic results: the orbiting observer's
//! redshift of disk light (two circular equatorial orbits), the Doppler-shifted and
//! aberrated star field of a camera moving through flat space, and the shear that
//! light-travel time puts into the turning disk pattern.
//!
//! Sign conventions as in `crates/spacetime/tests/observers.rs`: a camera moving at β
//! sees a sky source at angle θ from its velocity (measured at rest) at θ′ with
//! cos θ′ = (cos θ + β)/(1 + β cos θ), shifted by D = 1/(γ(1 − β cos θ′)).

use emission::sky::Sky;
use render::Renderer;
use scene::{Scene, ShiftLaw};
use spacetime::linalg::{self, Vec4};
use spacetime::observer::Tetrad;

/// The tests compare pixels with the ray through their centre: one sample, no adaptive
/// refinement.
fn scene(text: &str, overrides: &[&str]) -> Scene {
    let mut o: Vec<String> = vec!["image.adaptive=false".into()];
    o.extend(overrides.iter().map(|s| s.to_string()));
    Scene::from_toml_with_overrides(text, "test", &o).expect("scene")
}

/// u^t of the prograde Keplerian orbit of Kerr (M = 1) at r (Bardeen et al. 1972):
/// u^t = (r^{3/2} + a) / (r^{3/4} √(r^{3/2} − 3 r^{1/2} + 2a)).
fn u_t(r: f64, a: f64) -> f64 {
    (r.powf(1.5) + a) / (r.powf(0.75) * (r.powf(1.5) - 3.0 * r.sqrt() + 2.0 * a).sqrt())
}

fn omega(r: f64, a: f64) -> f64 {
    1.0 / (r.powf(1.5) + a)
}

#[test]
fn orbiting_camera_sees_the_disk_redshift_of_two_circular_orbits() {
    // Light from gas on the circular orbit r_em to a camera on the circular orbit r_obs,
    // photon impact parameter b = L/E: g = u^t_obs (1 − b Ω_obs) / (u^t_em (1 − b Ω_em)).
    for (kind, spin, r_obs) in [("schwarzschild", 0.0, 10.0), ("kerr", 0.9, 10.0)] {
        let mut sets = vec![
            format!("spacetime.kind={kind}"),
            "camera.observer=orbit".into(),
            format!("camera.distance={r_obs}"),
            "camera.inclination=90".into(),
            "camera.fov=70".into(),
            "image.width=64".into(),
            "image.height=36".into(),
            "disk.model=thin".into(),
            "disk.outer=8".into(),
            "sky.kind=black".into(),
        ];
        if kind == "kerr" {
            sets.push(format!("spacetime.spin={spin}"));
        }
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let sc = scene("", &sets);
        let renderer = Renderer::new(&sc).unwrap();
        let frame = renderer.render(&|_| {});
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for y in 0..frame.height {
            for x in 0..frame.width {
                let i = y * frame.width + x;
                let r_em = frame.radius[i] as f64;
                if r_em <= 0.0 {
                    continue;
                }
                let ray = renderer
                    .camera
                    .ray(&renderer.spacetime, x as f64 + 0.5, y as f64 + 0.5)
                    .unwrap();
                // Backward k = −p with k_t = E = 1: L = p_φ = −(x k_y − y k_x).
                let b = -(ray.pos[1] * ray.p[2] - ray.pos[2] * ray.p[1]) / ray.p[0];
                let want = u_t(r_obs, spin) * (1.0 - b * omega(r_obs, spin))
                    / (u_t(r_em, spin) * (1.0 - b * omega(r_em, spin)));
                let got = frame.redshift[i] as f64;
                let rel = (got - want).abs() / want;
                worst = worst.max(rel);
                // The disk crossing is found on the cubic Hermite interpolant of the step
                // (a straight chord cost up to 4 × 10⁻⁴ near the ISCO); the motion's share
                // of g is ~40 %.
                assert!(
                    rel < 5e-5,
                    "{kind} pixel ({x}, {y}): g = {got}, want {want} (r_em = {r_em}, b = {b})"
                );
                checked += 1;
            }
        }
        assert!(checked > 30, "{kind}: only {checked} pixels saw the disk");
        eprintln!("{kind}: {checked} disk pixels, worst relative error of g {worst:.2e}");
    }
}

/// Source direction ŝ_i = g(k, e_i)/g(k, u) of backward ray k in a frame.
fn source_direction(g: &spacetime::linalg::Mat4, t: &Tetrad, k: &Vec4) -> [f64; 3] {
    // k is covariant: k_μ e^μ = −p·e = E ŝ·e for a photon from direction ŝ.
    let _ = g;
    let e = linalg::dot(k, &t.u);
    [
        linalg::dot(k, &t.e_r) / e,
        linalg::dot(k, &t.e_theta) / e,
        linalg::dot(k, &t.e_phi) / e,
    ]
}

#[test]
fn moving_camera_sees_stars_aberrated_and_doppler_shifted() {
    // Flat space, camera moving at β = 0.6 towards the target (−e_r). Every pixel must be
    // the star field at rest, looked up at the analytically de-aberrated direction, with
    // colour temperature × D and intensity × D⁴.
    let beta: f64 = 0.6;
    let gamma = 1.0 / (1.0 - beta * beta).sqrt();
    let sc = scene(
        "",
        &[
            "spacetime.kind=flat",
            "camera.distance=50",
            "camera.observer=velocity",
            "camera.velocity=[-0.6, 0.0, 0.0]",
            "camera.fov=120",
            "image.width=64",
            "image.height=36",
            "disk.enabled=false",
            "sky.kind=stars",
            // Stars small against the cells of the star field (each cell's star is
            // summed with its neighbours' only).
            "sky.star_density=5",
            "sky.star_size=0.1",
            "post.bloom.enabled=false",
        ],
    );
    let renderer = Renderer::new(&sc).unwrap();
    let frame = renderer.render(&|_| {});
    let sky = Sky::new(&sc.sky.home).unwrap();
    let st = &renderer.spacetime;
    let cam = &renderer.camera;
    let g = st.g_cov(&cam.pos, cam.sheet);
    // The static frame at (50, 0, 0): e_r = +x, e_θ = −z, e_φ = +y; v̂ = −e_r.
    let vhat = [-1.0, 0.0, 0.0];
    let (mut lit, mut ahead, mut behind) = (0, 0.0, 0.0);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let ray = cam.ray(st, x as f64 + 0.5, y as f64 + 0.5).unwrap();
            let n = source_direction(&g, &cam.tetrad, &ray.p);
            let cos_p = linalg::dot3(&n, &vhat);
            let cos_rest = (cos_p - beta) / (1.0 - beta * cos_p);
            let sin_rest = (1.0 - cos_rest * cos_rest).max(0.0).sqrt();
            let perp = [n[0] - cos_p * vhat[0], n[1], n[2]];
            let pn = linalg::norm3(&perp).max(1e-300);
            let s = [
                cos_rest * vhat[0] + sin_rest * perp[0] / pn,
                sin_rest * perp[1] / pn,
                sin_rest * perp[2] / pn,
            ];
            let cart = [s[0], s[2], -s[1]]; // (e_r, e_φ, −e_θ) → (x, y, z)
            let d = 1.0 / (gamma * (1.0 - beta * cos_p));
            let want = sky.radiance_shifted(cart, d, d, ShiftLaw::Spectral);
            let got = frame.rgb[y * frame.width + x];
            for k in 0..3 {
                let w = want[k];
                assert!(
                    (got[k] as f64 - w).abs() <= 1e-4 * w.abs() + 1e-6,
                    "pixel ({x}, {y}) channel {k}: {} vs {w} (D = {d})",
                    got[k]
                );
            }
            let lum = want[0] + want[1] + want[2];
            if lum > 1e-3 {
                lit += 1;
            }
            if cos_p > 0.9 {
                ahead += lum;
            } else if cos_p < 0.5 {
                behind += lum;
            }
        }
    }
    assert!(lit > 50, "only {lit} pixels show stars");
    assert!(ahead > 0.0 && behind > 0.0);
}

#[test]
fn doppler_shifted_stars_have_their_colour_temperature_multiplied_by_d() {
    // A star's colour seen with shift D is the blackbody colour of D·T: find T from the
    // unshifted colour's chromaticity, then compare.
    // Sparse stars (one per ~20 deg², σ = 0.3°): each direction sees one star only.
    let sc = scene(
        "",
        &[
            "sky.kind=stars",
            "sky.star_density=0.05",
            "sky.star_size=0.3",
        ],
    );
    let sky = Sky::new(&sc.sky.home).unwrap();
    let table = color::BlackbodyTable::shared();
    let chroma = |c: [f64; 3]| {
        let s = c[0] + c[1] + c[2];
        [c[0] / s, c[2] / s]
    };
    let temperature_of = |c: [f64; 3]| {
        let want = chroma(c);
        let mut best = (f64::INFINITY, 0.0);
        for i in 0..4000 {
            let t = 1000.0 * (60.0f64).powf(i as f64 / 3999.0);
            let l = table.lookup(t);
            let got = chroma([l[0] as f64, l[1] as f64, l[2] as f64]);
            let e = (got[0] - want[0]).hypot(got[1] - want[1]);
            if e < best.0 {
                best = (e, t);
            }
        }
        best.1
    };
    let mut found = 0;
    for i in 0..20000 {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
        let ph = 2.399963 * i as f64;
        let s = (1.0 - z * z).sqrt();
        let d = [s * ph.cos(), s * ph.sin(), z];
        let rest = sky.radiance_shifted(d, 1.0, 1.0, ShiftLaw::Spectral);
        if rest[1] < 1e-3 {
            continue;
        }
        let t = temperature_of(rest);
        // Shifted temperatures stay within 3200–15 000 K, where the sRGB colours are
        // inside the gamut (no clipped channel) and chromaticity fixes T well.
        if !(4000.0..=12000.0).contains(&t) {
            continue;
        }
        for dop in [0.8, 1.25] {
            let seen = sky.radiance_shifted(d, dop, dop, ShiftLaw::Spectral);
            let t_seen = temperature_of(seen);
            assert!(
                (t_seen / (dop * t) - 1.0).abs() < 0.01,
                "T = {t}: seen with D = {dop} as {t_seen}, want {}",
                dop * t
            );
            // Intensity × Y(DT)/Y(T) (the light of the blackbody at DT; exact CIE
            // integrals), or × D⁴ under the bolometric law (the colours are of unit
            // luminance).
            let only_intensity = sky.radiance_shifted(d, 1.0, dop, ShiftLaw::Spectral);
            let y = color::blackbody::luminance;
            assert!((only_intensity[1] / rest[1] / (y(dop * t) / y(t)) - 1.0).abs() < 2e-3);
            let only_intensity = sky.radiance_shifted(d, 1.0, dop, ShiftLaw::Bolometric);
            assert!((only_intensity[1] / rest[1] - dop.powi(4)).abs() < 1e-9);
        }
        found += 1;
        if found > 20 {
            break;
        }
    }
    assert!(found > 5, "found only {found} single-star directions");
}

fn disk_scene(t: f64, light_travel_time: bool) -> Scene {
    let sets = [
        "spacetime.kind=kerr".to_string(),
        "camera.distance=60".into(),
        "camera.inclination=75".into(),
        "camera.fov=22".into(),
        "image.width=96".into(),
        "image.height=54".into(),
        "sky.kind=black".into(),
        "disk.outer=14".into(),
        "disk.outer_falloff=1".into(),
        "disk.noise.contrast=3".into(),
        // A slow cross-fade: the picture is periodic in t with period 1/k, which must
        // be much longer than the delays searched for.
        "disk.crossfade_rate=0.001".into(),
        format!("time.t={t}"),
        format!("effects.light_travel_time={light_travel_time}"),
    ];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    scene("", &sets)
}

/// Coordinate time (relative to the camera's) at which a pixel's centre ray first
/// crosses the disk plane between r = 4 and 16.
struct PlaneCrossing(Option<f64>);
impl spacetime::StepObserver for PlaneCrossing {
    fn accept(&mut self, from: &spacetime::RayState, to: &spacetime::RayState, _: f64) -> bool {
        let (z0, z1) = (from.pos[3], to.pos[3]);
        if self.0.is_none() && z0 * z1 <= 0.0 && z0 != z1 {
            let s = z0 / (z0 - z1);
            let p: Vec<f64> = (0..4)
                .map(|m| from.pos[m] + s * (to.pos[m] - from.pos[m]))
                .collect();
            let r = (p[1] * p[1] + p[2] * p[2]).sqrt();
            if (4.0..16.0).contains(&r) {
                self.0 = Some(p[0] - 0.0);
                return false;
            }
        }
        true
    }
}

#[test]
fn light_travel_time_shears_the_disk_pattern_between_near_and_far_side() {
    // With light-travel time the picture at camera time T shows each part of the disk as
    // it was when its light left: the far side earlier than the near side. For each side
    // find the frame time T − D + s at which the picture without light-travel time
    // matches it best; s must be the mean delay of that side's rays (traced: the
    // coordinate time at their disk crossing, plus D), and s_near − s_far ≈ 2 r sin i.
    let t_cam = 300.0;
    let distance = 60.0;
    let sc = disk_scene(t_cam, true);
    let renderer = Renderer::new(&sc).unwrap();
    let delayed = renderer.render(&|_| {});
    let (w, h) = (delayed.width, delayed.height);
    // Pixels grouped by the traced delay of their light: the direct image of the near
    // side (light left later than from the centre) and of the far side (earlier).
    let mut sides: [Vec<(usize, f64)>; 2] = [Vec::new(), Vec::new()];
    let opts = spacetime::TraceOptions {
        tolerance: 1e-8,
        // The crossing is looked for down to r = 4: rays that fall in end inside it.
        capture_inside: 4.0,
        ..Default::default()
    };
    for i in 0..w * h {
        let (x, y) = (i % w, i / w);
        if !(6.0..14.0).contains(&delayed.radius[i]) {
            continue;
        }
        let ray = renderer
            .camera
            .ray(&renderer.spacetime, x as f64 + 0.5, y as f64 + 0.5)
            .unwrap();
        let mut crossing = PlaneCrossing(None);
        spacetime::trace(&renderer.spacetime, ray, &opts, &mut crossing);
        if let Some(t) = crossing.0 {
            let delay = t - ray.pos[0] + distance;
            if delay > 2.0 && y > h / 2 {
                sides[0].push((i, delay));
            } else if delay < -12.0 && y < h / 2 {
                sides[1].push((i, delay));
            }
        }
    }
    let expected: Vec<f64> = sides
        .iter()
        .map(|p| {
            assert!(p.len() > 40, "too few disk pixels on one side: {}", p.len());
            p.iter().map(|(_, s)| s).sum::<f64>() / p.len() as f64
        })
        .collect();
    let mut best = [(f64::INFINITY, 0.0); 2];
    for step in -30..=30 {
        let shift = step as f64 * 1.5;
        let frame = Renderer::new(&disk_scene(t_cam - distance + shift, false))
            .unwrap()
            .render(&|_| {});
        for (s, pixels) in sides.iter().enumerate() {
            // Each pixel's error relative to its brightness, so that every pixel's delay
            // counts alike (as in the mean delay it is compared with), not mostly the
            // brightest pixels'.
            let err: f64 = pixels
                .iter()
                .map(|&(i, _)| {
                    let (a, b) = (delayed.rgb[i], frame.rgb[i]);
                    let d2: f64 = (0..3).map(|k| (a[k] as f64 - b[k] as f64).powi(2)).sum();
                    let n2: f64 = (0..3)
                        .map(|k| (a[k] as f64).powi(2) + (b[k] as f64).powi(2))
                        .sum();
                    d2 / n2.max(1e-30)
                })
                .sum();
            if err < best[s].0 {
                best[s] = (err, shift);
            }
        }
    }
    eprintln!(
        "best frame-time offsets: near {:+.1} M (rays: {:+.1} M), far {:+.1} M (rays: {:+.1} M); shear {:.1} M",
        best[0].1, expected[0], best[1].1, expected[1], best[0].1 - best[1].1
    );
    for s in 0..2 {
        assert!(
            (best[s].1 - expected[s]).abs() < 4.0,
            "side {s}: best offset {} M, rays say {} M",
            best[s].1,
            expected[s]
        );
    }
    assert!(best[0].1 - best[1].1 > 15.0, "no shear: {best:?}");
}
