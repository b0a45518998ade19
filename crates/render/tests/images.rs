//! Images tested by measurable properties against analytic results.

use render::Renderer;
use scene::Scene;

fn scene(text: &str, overrides: &[&str]) -> Scene {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_with_overrides(text, "test", &o).expect("scene")
}

#[test]
fn schwarzschild_shadow_diameter_in_pixels() {
    // Uniform white sky, no disk: the shadow is the set of captured rays. Its angular
    // radius seen by a static observer at distance D is arcsin(√27 M √(1 − 2M/D) / D)
    // (Synge 1966); on a pinhole screen its diameter is 2 tan(ψ)/(pixel scale).
    for d in [20.0_f64, 60.0] {
        let fov: f64 = if d < 30.0 { 60.0 } else { 25.0 };
        let s = scene(
            "",
            &[
                "spacetime.kind=schwarzschild",
                &format!("camera.distance={d}"),
                &format!("camera.fov={fov}"),
                "image.width=512",
                "image.height=512",
                "disk.enabled=false",
                "sky.kind=uniform",
                "post.bloom.enabled=false",
            ],
        );
        let r = Renderer::new(&s).unwrap();
        let row = r.render_row(256).0;
        let dark = row.iter().filter(|p| p[1] < 0.5).count() as f64;
        let psi = (27f64.sqrt() * (1.0 - 2.0 / d).sqrt() / d).asin();
        let scale = 2.0 * (fov.to_radians() / 2.0).tan() / 512.0;
        let expected = 2.0 * psi.tan() / scale;
        assert!(
            (dark - expected).abs() <= 1.0,
            "D = {d}: {dark} dark pixels, expected {expected:.2}"
        );
    }
}

/// Redshift of a Keplerian emitter at radius r for a photon of λ = L_z/E (M = 1):
/// g = √(1 − 3/r + 2a r^{−3/2}) / (1 + (a − λ) r^{−3/2}) (physics-values.md).
fn g_analytic(r: f64, a: f64, lambda: f64) -> f64 {
    (1.0 - 3.0 / r + 2.0 * a * r.powf(-1.5)).sqrt() / (1.0 + (a - lambda) * r.powf(-1.5))
}

#[test]
fn beaming_ratio_and_redshift_match_the_keplerian_formula() {
    // A thin disk seen nearly edge-on from far away; at the probe radius r = 10 on the
    // approaching (left) and receding (right) sides, the bolometric intensities differ
    // by (g_L/g_R)⁴ with g from the analytic formula for that pixel's λ = −α sin i.
    let d = 1000.0;
    let fov = 2.0_f64;
    let (w, h) = (400u32, 100u32);
    let inc = 86.0_f64;
    let s = scene(
        "",
        &[
            "spacetime.kind=schwarzschild",
            &format!("camera.distance={d}"),
            &format!("camera.inclination={inc}"),
            &format!("camera.fov={fov}"),
            &format!("image.width={w}"),
            &format!("image.height={h}"),
            "disk.model=\"thin\"",
            "disk.outer=20",
            "sky.kind=black",
        ],
    );
    let frame = Renderer::new(&s).unwrap().render(&|_| {});
    let scale = 2.0 * (fov.to_radians() / 2.0).tan() / h as f64;
    let probe = 10.0;
    // Nearest pixel to the probe radius on each side of the primary image (near β = 0).
    let mut best = [None::<(f64, usize)>; 2];
    for y in 0..h as usize {
        for x in 0..w as usize {
            let i = y * w as usize + x;
            let r = frame.radius[i] as f64;
            if frame.bolometric[i] <= 0.0 || (r - probe).abs() > 0.3 {
                continue;
            }
            let side = usize::from(x as f64 + 0.5 > w as f64 / 2.0);
            let score = (r - probe).abs() + 0.01 * (y as f64 - h as f64 / 2.0).abs();
            if best[side].is_none_or(|(s0, _)| score < s0) {
                best[side] = Some((score, i));
            }
        }
    }
    let (Some((_, il)), Some((_, ir))) = (best[0], best[1]) else {
        panic!("probe radius not found on both sides")
    };
    let lambda_of = |i: usize| {
        let x = (i % w as usize) as f64 + 0.5;
        let alpha = (x - w as f64 / 2.0) * scale * d;
        -alpha * inc.to_radians().sin()
    };
    for i in [il, ir] {
        let g = g_analytic(frame.radius[i] as f64, 0.0, lambda_of(i));
        let got = frame.redshift[i] as f64;
        assert!(
            (got - g).abs() < 0.01 * g,
            "pixel {i}: traced g = {got}, analytic {g}"
        );
    }
    // Same radius on both sides → same F(r); the ratio is the beaming alone. Correct the
    // small difference in the radii actually hit with the Page–Thorne flux.
    let disk = emission::thin_disk::ThinDisk::new(0.0, None).unwrap();
    let ratio = (frame.bolometric[il] as f64 / disk.flux(frame.radius[il] as f64))
        / (frame.bolometric[ir] as f64 / disk.flux(frame.radius[ir] as f64));
    let gl = g_analytic(frame.radius[il] as f64, 0.0, lambda_of(il));
    let gr = g_analytic(frame.radius[ir] as f64, 0.0, lambda_of(ir));
    let expected = (gl / gr).powi(4);
    assert!(
        ratio > 1.5,
        "the approaching (left) side must be brighter: ratio {ratio}"
    );
    assert!(
        (ratio / expected - 1.0).abs() < 0.05,
        "brightness ratio {ratio}, g⁴ ratio {expected}"
    );
}

#[test]
fn without_beaming_and_colour_shift_the_disk_is_left_right_symmetric() {
    let s = scene(
        "",
        &[
            "spacetime.kind=schwarzschild",
            "camera.distance=50",
            "camera.inclination=80",
            "camera.fov=30",
            "image.width=160",
            "image.height=90",
            "disk.noise.enabled=false",
            "effects.beaming=false",
            "effects.color_shift=false",
            "sky.kind=black",
        ],
    );
    let frame = Renderer::new(&s).unwrap().render(&|_| {});
    let (w, h) = (frame.width, frame.height);
    let (mut diff, mut total) = (0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            let a = frame.rgb[y * w + x];
            let b = frame.rgb[y * w + (w - 1 - x)];
            for k in 0..3 {
                diff += (a[k] - b[k]).abs() as f64;
                total += a[k] as f64;
            }
        }
    }
    assert!(total > 0.0, "the disk is visible");
    assert!(
        diff / total < 0.01,
        "left–right asymmetry {:.4}",
        diff / total
    );
    // And with beaming on, it is not.
    let s2 = scene(&s.to_toml(), &["effects.beaming=true"]);
    let f2 = Renderer::new(&s2).unwrap().render(&|_| {});
    let left: f64 = (0..h)
        .flat_map(|y| (0..w / 2).map(move |x| (y, x)))
        .map(|(y, x)| f2.rgb[y * w + x][1] as f64)
        .sum();
    let right: f64 = (0..h)
        .flat_map(|y| (w / 2..w).map(move |x| (y, x)))
        .map(|(y, x)| f2.rgb[y * w + x][1] as f64)
        .sum();
    assert!(
        left > 1.5 * right,
        "approaching side on the left: {left} vs {right}"
    );
}

#[test]
fn cross_faded_noise_hides_the_phase_jumps() {
    // Rendering at t and t + ε straddling a phase jump of one copy gives nearly the same
    // picture (the copy that jumps has weight 0 there), with either blend; copy 1 jumps at
    // kt = 1, copy 2 at kt = ½ (equal-power) or 1.5 (the seed's linear blend).
    let k = 0.004;
    let base = [
        "spacetime.kind=kerr",
        "camera.distance=40",
        "camera.inclination=70",
        "image.width=96",
        "image.height=54",
        "sky.kind=black",
    ];
    for (blend, t_jump) in [
        ("equal-power", 1.0 / k),
        ("equal-power", 0.5 / k),
        ("linear", 1.0 / k),
        ("linear", 1.5 / k),
    ] {
        let mk = |t: f64| {
            let mut o: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            o.push(format!("time.t={t}"));
            o.push(format!("disk.crossfade_rate={k}"));
            o.push(format!("disk.crossfade_blend={blend}"));
            let refs: Vec<&str> = o.iter().map(|s| s.as_str()).collect();
            Renderer::new(&scene("", &refs)).unwrap().render(&|_| {})
        };
        let (a, b) = (mk(t_jump - 1e-6), mk(t_jump + 1e-6));
        let (mut diff, mut total) = (0.0, 0.0);
        for (p, q) in a.rgb.iter().zip(&b.rgb) {
            for c in 0..3 {
                diff += (p[c] - q[c]).abs() as f64;
                total += p[c] as f64;
            }
        }
        assert!(total > 0.0);
        assert!(
            diff / total < 1e-3,
            "{blend}: picture jumps by {:.2e} at the phase reset t = {t_jump}",
            diff / total
        );
    }
}

#[test]
fn equirectangular_sky_image_is_looked_up_by_direction() {
    // Flat space, camera on the +x axis looking at the centre: the pixel at the image
    // centre sees the sky in direction −x, i.e. longitude φ = π (the middle of the
    // second half of the map). A map red in φ ∈ [π/2, 3π/2) and blue elsewhere shows red.
    let dir = std::env::temp_dir().join(format!("gargantua-sky-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sky.png");
    let (w, h) = (64u32, 32u32);
    let img = image::RgbImage::from_fn(w, h, |x, _| {
        let phi = (x as f64 + 0.5) / w as f64 * std::f64::consts::TAU;
        if (std::f64::consts::FRAC_PI_2..3.0 * std::f64::consts::FRAC_PI_2).contains(&phi) {
            image::Rgb([255, 0, 0])
        } else {
            image::Rgb([0, 0, 255])
        }
    });
    img.save(&path).unwrap();
    let s = scene(
        &format!("[sky]\nkind = \"image\"\nimage = \"{}\"\n", path.display()),
        &[
            "spacetime.kind=flat",
            "camera.distance=10",
            "disk.enabled=false",
            "image.width=9",
            "image.height=9",
        ],
    );
    let row = Renderer::new(&s).unwrap().render_row(4).0;
    let c = row[4];
    assert!(c[0] > 0.9 && c[2] < 0.05, "centre pixel {c:?}");
}

/// Bardeen's critical curve (the shadow's edge) of Kerr (M = 1) seen from inclination
/// `inc`, as points (α, β). Photon-orbit radius r ∈ [r_pro, r_retro] parametrises the
/// curve (Bardeen 1973; physics-values.md): λ(r) = −(r³ − 3r² + a²r + a²)/(a(r − 1)),
/// η(r) = r³(4a² − r(r − 3)²)/(a²(r − 1)²), α = −λ/sin i, β = ±√(η + a² cos² i − λ² cot² i).
fn critical_curve(a: f64, inc: f64) -> Vec<(f64, f64)> {
    let (si, ci) = inc.sin_cos();
    let r_pro = 2.0 * (1.0 + ((2.0 / 3.0) * (-a).acos()).cos());
    let r_ret = 2.0 * (1.0 + ((2.0 / 3.0) * a.acos()).cos());
    let n = 200_000;
    let mut points = Vec::new();
    for k in 0..=n {
        let r = r_pro + (r_ret - r_pro) * k as f64 / n as f64;
        let lambda = -(r * r * r - 3.0 * r * r + a * a * r + a * a) / (a * (r - 1.0));
        let eta = r * r * r * (4.0 * a * a - r * (r - 3.0).powi(2)) / (a * a * (r - 1.0).powi(2));
        let b2 = eta + a * a * ci * ci - (lambda * ci / si).powi(2);
        if b2 >= 0.0 {
            points.push((-lambda / si, b2.sqrt()));
            points.push((-lambda / si, -b2.sqrt()));
        }
    }
    points
}

#[test]
fn kerr_shadow_edges_fall_on_bardeens_critical_curve() {
    // The camera's default line of sight is its inward radial direction, so for a
    // distant camera a pixel's offset × D is Bardeen's (α, β) at any spin: the rendered
    // shadow of Kerr a = 0.9 lies where the critical curve says, not a·sin i to the side
    // (where a camera aimed at the Kerr–Schild origin puts it: 26 px at i = 90°).
    let (a, d, fov, n) = (0.9_f64, 1000.0_f64, 1.0_f64, 512usize);
    let scale = 2.0 * (fov.to_radians() / 2.0).tan() / n as f64;
    for inc_deg in [90.0_f64, 17.0] {
        let s = scene(
            "",
            &[
                "spacetime.kind=kerr",
                &format!("spacetime.spin={a}"),
                &format!("camera.distance={d}"),
                &format!("camera.inclination={inc_deg}"),
                &format!("camera.fov={fov}"),
                &format!("image.width={n}"),
                &format!("image.height={n}"),
                "image.spp=1",
                "image.adaptive=false",
                "disk.enabled=false",
                "sky.kind=uniform",
                "post.bloom.enabled=false",
            ],
        );
        // The curve in pixel coordinates (x right, y down, pixel centres at k + ½).
        let curve: Vec<(f64, f64)> = critical_curve(a, inc_deg.to_radians())
            .into_iter()
            .map(|(al, be)| {
                (
                    al / (scale * d) + n as f64 / 2.0,
                    n as f64 / 2.0 - be / (scale * d),
                )
            })
            .collect();
        let distance = |x: f64, y: f64| {
            curve
                .iter()
                .map(|(cx, cy)| (cx - x).hypot(cy - y))
                .fold(f64::INFINITY, f64::min)
        };
        let r = Renderer::new(&s).unwrap();
        let (mut worst, mut rows) = (0.0_f64, 0);
        for y in (64..=448).step_by(32) {
            let row = r.render_row(y).0;
            let dark: Vec<usize> = (0..n).filter(|&x| row[x][1] < 0.5).collect();
            let (Some(&first), Some(&last)) = (dark.first(), dark.last()) else {
                continue;
            };
            assert_eq!(
                last - first + 1,
                dark.len(),
                "row {y}: the shadow is one run"
            );
            rows += 1;
            // Edges half-way between the last bright and the first dark pixel centres.
            let yc = y as f64 + 0.5;
            for x in [first as f64, last as f64 + 1.0] {
                let e = distance(x, yc);
                assert!(
                    e <= 1.0,
                    "i = {inc_deg}°, row {y}: shadow edge at x = {x} is {e:.2} px from the \
                     critical curve"
                );
                worst = worst.max(e);
            }
        }
        assert!(
            rows >= 9,
            "i = {inc_deg}°: only {rows} rows cross the shadow"
        );
        eprintln!(
            "i = {inc_deg}°: {rows} rows, shadow edges within {worst:.2} px of the critical curve"
        );
    }
}

#[test]
fn doppler_brightness_of_a_thin_disk_is_that_of_the_blackbody_at_gt() {
    // Kerr a = 0.9 seen at i = 75°, a thin Novikov–Thorne disk peaking at 6500 K. Each
    // pixel shows the blackbody at g T(r), T(r) = 6500 K (F(r)/F_max)^{1/4}: its luminance
    // relative to the 6500 K blackbody is Y(gT)/Y(6500 K), computed here by the exact
    // CIE integral (`color::blackbody::luminance`, which the colour crate's tests check
    // against the shifted spectrum g³B_{ν/g}(T) integrated from its definition). On the
    // approaching and receding sides at r ≈ 8 this differs from the seed's g⁴ law by a
    // factor of about 1.9 in their ratio; `effects.shift_law = "bolometric"` keeps that law.
    let (a, d, fov, w, h) = (0.9_f64, 1000.0_f64, 2.6_f64, 320u32, 160u32);
    let t_peak = 6500.0;
    let render = |law: &str| {
        let s = scene(
            "",
            &[
                "spacetime.kind=kerr",
                &format!("spacetime.spin={a}"),
                &format!("camera.distance={d}"),
                "camera.inclination=75",
                &format!("camera.fov={fov}"),
                &format!("image.width={w}"),
                &format!("image.height={h}"),
                "image.spp=1",
                "image.adaptive=false",
                "disk.model=\"thin\"",
                "disk.outer=20",
                &format!("disk.temperature={t_peak}"),
                "disk.brightness=1",
                &format!("effects.shift_law=\"{law}\""),
                "sky.kind=black",
            ],
        );
        Renderer::new(&s).unwrap().render(&|_| {})
    };
    let thin = emission::thin_disk::ThinDisk::new(a, None).unwrap();
    let temperature = |r: f64| t_peak * (thin.flux(r) / thin.max_flux()).powf(0.25);
    let y_of = |c: [f32; 3]| {
        let m = color::srgb::LINEAR_SRGB_TO_XYZ[1];
        m[0] * c[0] as f64 + m[1] * c[1] as f64 + m[2] * c[2] as f64
    };
    let frame = render("spectral");
    // The pixels nearest r = 8 with the largest and the smallest g.
    let (mut hi, mut lo) = (None::<usize>, None::<usize>);
    for i in 0..frame.radius.len() {
        if (frame.radius[i] - 8.0).abs() > 0.05 || frame.bolometric[i] <= 0.0 {
            continue;
        }
        let g = frame.redshift[i];
        if hi.is_none_or(|j| g > frame.redshift[j]) {
            hi = Some(i);
        }
        if lo.is_none_or(|j| g < frame.redshift[j]) {
            lo = Some(i);
        }
    }
    let (hi, lo) = (hi.unwrap(), lo.unwrap());
    let y_ref = color::blackbody::luminance(t_peak);
    for i in 0..frame.radius.len() {
        if frame.bolometric[i] <= 0.0 || frame.radius[i] > 19.0 {
            continue;
        }
        let (g, r) = (frame.redshift[i] as f64, frame.radius[i] as f64);
        let expected = color::blackbody::luminance(g * temperature(r)) / y_ref;
        let got = y_of(frame.rgb[i]);
        assert!(
            (got / expected - 1.0).abs() < 2e-3,
            "pixel {i} (r = {r:.3}, g = {g:.4}): luminance {got:.5e}, blackbody at gT {expected:.5e}"
        );
    }
    let (g_hi, g_lo) = (frame.redshift[hi] as f64, frame.redshift[lo] as f64);
    let ratio = y_of(frame.rgb[hi]) / y_of(frame.rgb[lo]);
    let bolometric = render("bolometric");
    let ratio_bol = y_of(bolometric.rgb[hi]) / y_of(bolometric.rgb[lo]);
    let g4 = (g_hi / g_lo).powi(4)
        * (thin.flux(frame.radius[hi] as f64) / thin.flux(frame.radius[lo] as f64));
    eprintln!(
        "r ≈ 8: g = {g_hi:.3} and {g_lo:.3}; luminance ratio {ratio:.2} (spectral), \
         {ratio_bol:.2} (bolometric law; g⁴F ratio {g4:.2})"
    );
    assert!((ratio_bol / g4 - 1.0).abs() < 2e-3, "{ratio_bol} vs {g4}");
    assert!(ratio > 1.5 * ratio_bol, "{ratio} vs {ratio_bol}");
}

#[test]
fn thin_disk_in_reissner_nordstrom_radiates_its_own_page_thorne_flux() {
    // Q = 0.5: every disk pixel's bolometric intensity is g⁴F(r)/π with F the
    // Page–Thorne flux of Reissner–Nordström's own circular orbits (the table is tested
    // against the closed-form orbits in `page_thorne`), from its ISCO 5.6066 M. The
    // Shakura–Sunyaev shape the renderer used before varied against it by 2.1× between
    // r = 7.3 and 22.4.
    let s = scene(
        "[spacetime]\nkind = \"reissner-nordstrom\"\ncharge = 0.5\n",
        &[
            "camera.distance=1000",
            "camera.inclination=75",
            "camera.fov=3",
            "image.width=160",
            "image.height=80",
            "image.spp=1",
            "image.adaptive=false",
            "disk.model=\"thin\"",
            "disk.outer=25",
            "sky.kind=black",
        ],
    );
    let renderer = Renderer::new(&s).unwrap();
    assert!(
        renderer.emitters.notes.is_empty(),
        "{:?}",
        renderer.emitters.notes
    );
    let frame = renderer.render(&|_| {});
    let isco = renderer
        .spacetime
        .isco(spacetime::Direction::Prograde)
        .unwrap();
    let table = emission::page_thorne::PageThorneTable::new(
        |r| renderer.spacetime.equatorial(r),
        spacetime::Direction::Prograde,
        isco,
        25.0,
    )
    .unwrap();
    let (mut n, mut worst, mut r_span) = (0, 0.0_f64, (f64::INFINITY, 0.0_f64));
    for i in 0..frame.radius.len() {
        let (r, g) = (frame.radius[i] as f64, frame.redshift[i] as f64);
        if frame.bolometric[i] <= 0.0 || r < isco + 0.5 || r > 24.0 {
            continue;
        }
        let expected = g.powi(4) * table.flux(r) / std::f64::consts::PI;
        worst = worst.max((frame.bolometric[i] as f64 / expected - 1.0).abs());
        r_span = (r_span.0.min(r), r_span.1.max(r));
        n += 1;
    }
    eprintln!(
        "{n} pixels, r = {:.2}…{:.2}: bolometric / (g⁴F/π) − 1 within {worst:.2e}",
        r_span.0, r_span.1
    );
    assert!(
        n > 1000 && r_span.0 < 7.3 && r_span.1 > 22.4,
        "{n} {r_span:?}"
    );
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn no_page_thorne_flux_is_said_and_the_shape_named() {
    // Negative mass has no circular orbits: the renderer says so and what it uses.
    let s = scene(
        "",
        &[
            "spacetime.kind=schwarzschild",
            "spacetime.mass=-1",
            "disk.model=\"thin\"",
            "image.width=16",
            "image.height=8",
        ],
    );
    let renderer = Renderer::new(&s).unwrap();
    // Both for the flux and for the inner edge.
    let notes = &renderer.emitters.notes;
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(
        notes[0].contains("no innermost stable circular orbit") && notes[0].contains("r = 6"),
        "{notes:?}"
    );
    assert!(
        notes[1].contains("no circular equatorial geodesic")
            && notes[1].contains("Shakura–Sunyaev"),
        "{notes:?}"
    );
}
