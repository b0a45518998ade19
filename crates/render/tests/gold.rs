//! The EHT code comparison's analytic problems (Gold et al. 2020, ApJ 897, 148,
//! "Verification of radiative transfer schemes for the EHT", appendix C): each preset
//! `gold-1` … `gold-5` rendered at 128² (pixel centres) must give the paper's total flux
//! within 2 %, as the codes of the comparison do.

use render::Renderer;
use scene::Scene;

/// Total fluxes in Jy of problems 1–5 at 230 GHz: Gold et al. (2020), Table 2, the
/// reference ("exact") values the codes' fluxes are compared with — as ipole's test of the
/// same problems quotes them (tests/analytic/analytic_test.py, "published values").
const PUBLISHED_JY: [f64; 5] = [1.6465, 1.4360, 0.4418, 0.2710, 0.0255];

fn renderer(problem: usize, overrides: &[String]) -> Renderer {
    let text = scene::presets::find(&format!("gold-{problem}")).expect("preset");
    let s = Scene::from_toml_with_overrides(text, "test", overrides).expect("scene");
    Renderer::new(&s).expect("renderer")
}

fn flux(r: &Renderer) -> f64 {
    let frame = r.render(&|_| {});
    assert_eq!(frame.stats.nan_pixels, 0);
    frame.intensity.expect("an I_ν plane").flux_jy()
}

#[test]
fn the_five_problems_give_the_published_total_fluxes_within_two_per_cent() {
    let mut report = Vec::new();
    for (i, published) in PUBLISHED_JY.iter().enumerate() {
        let r = renderer(i + 1, &[]);
        assert_eq!((r.width(), r.height(), r.spp()), (128, 128, 1));
        let f = flux(&r);
        let rel = f / published - 1.0;
        report.push(format!(
            "gold-{}: {f:.5} Jy, published {published} Jy, {:+.2} %",
            i + 1,
            100.0 * rel
        ));
        eprintln!("{}", report.last().unwrap());
        assert!(rel.abs() < 0.02, "{}", report.join("\n"));
    }
}

/// The sampling is converged: halving every sub-step length changes no flux by more than
/// 0.1 % (the tolerance of the comparison is 2 %).
#[test]
fn fluxes_are_converged_in_the_sampling() {
    for problem in 1..=5 {
        let base = flux(&renderer(problem, &[]));
        let mut fine = renderer(problem, &["image.tolerance=1e-8".into()]);
        let f = fine.emitters.formula.as_mut().unwrap();
        f.sampling = f.sampling.scaled(0.5);
        let refined = flux(&fine);
        let rel = base / refined - 1.0;
        eprintln!(
            "gold-{problem}: {base:.6} Jy, finer sampling {refined:.6} Jy ({:+.3} %)",
            100.0 * rel
        );
        assert!(rel.abs() < 1e-3, "gold-{problem}: {base} against {refined}");
    }
}

/// The picture, I_ν per pixel, and its flux.
fn picture(r: &Renderer) -> (Vec<f32>, f64) {
    let frame = r.render(&|_| {});
    assert_eq!(frame.stats.nan_pixels, 0);
    let plane = frame.intensity.expect("an I_ν plane");
    let flux = plane.flux_jy();
    (plane.values, flux)
}

/// `auto` follows the plasma in closed form (exact states, samples between them on
/// Hermite polynomials of r and cos θ) and gives each problem's picture as the
/// integrator does at tolerance 10⁻¹⁰: every pixel within 3.5 × 10⁻³ of the brightest
/// and the flux within 10⁻³ (measured: pixels 0.39–3.1 × 10⁻³, fluxes 1.3–6.3 × 10⁻⁴;
/// the integrator at its default 10⁻⁶, 3.0–8.1 × 10⁻³ and 1.2–7.0 × 10⁻⁴, both mostly
/// the samples' own placement).
#[test]
fn the_closed_form_gives_the_tightly_integrated_pictures() {
    let mut report = Vec::new();
    let mut failed = false;
    for problem in 1..=5 {
        let closed = renderer(problem, &[]);
        assert!(closed.method().uses_closed_form(&closed.spacetime));
        let reference = renderer(
            problem,
            &[
                "integrator.method=numerical".into(),
                "image.tolerance=1e-10".into(),
            ],
        );
        let (a, flux_a) = picture(&closed);
        let (b, flux_b) = picture(&reference);
        let brightest = b.iter().fold(0.0f32, |m, v| m.max(*v)) as f64;
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x as f64 - *y as f64).abs())
            .fold(0.0, f64::max)
            / brightest;
        let rel = flux_a / flux_b - 1.0;
        report.push(format!(
            "gold-{problem}: pixels within {worst:.2e} of the brightest, flux {rel:+.2e}"
        ));
        failed |= !(worst < 3.5e-3 && rel.abs() < 1e-3);
    }
    println!("{}", report.join("\n"));
    assert!(!failed, "{}", report.join("\n"));
}

/// Optically thick (problem 5) and thin (problem 3) gas through the same integrator: with
/// A = 0 the flux is the emission alone; absorbing gas (problems 4, 5) dims it.
#[test]
fn absorption_dims_and_thin_gas_adds_its_emission() {
    let thin = flux(&renderer(3, &[]));
    let absorbing = flux(&renderer(3, &["formula.A=1e5".into()]));
    assert!(absorbing < thin, "{absorbing} ≥ {thin}");
    // Twice the emissivity doubles the light of optically thin gas exactly.
    let doubled = flux(&renderer(3, &["formula.cn0=6e-18".into()]));
    assert!((doubled / thin - 2.0).abs() < 1e-9, "{doubled} / {thin}");
}

/// Rays that never reach the plasma cost nothing extra: aimed 70–80 M beside the hole
/// (the gas has n/n₀ < 10⁻⁶ beyond 52.6 M), gold-2's rays take exactly the steps they
/// take with the plasma switched off, and carry no light.
#[test]
fn rays_that_miss_the_plasma_take_the_steps_they_take_without_it() {
    // The camera sits at azimuth 0 (y = 0): a target on the y axis is beside the hole in
    // the picture; ±5 M around it at 1000 M.
    let aside = [
        "camera.target=[0, 75, 0]".to_string(),
        "camera.fov=0.5729".to_string(),
        "image.width=32".to_string(),
        "image.height=32".to_string(),
        // Both integrated: `auto` would follow the plasma-free scene in closed form.
        "integrator.method=numerical".to_string(),
    ];
    let with = renderer(2, &aside);
    let mut without_args = aside.to_vec();
    without_args.extend(["formula.enabled=false".into(), "post.channel=color".into()]);
    let without = renderer(2, &without_args);
    assert!(without.emitters.formula.is_none());
    let a = with.render(&|_| {});
    let b = without.render(&|_| {});
    assert_eq!(a.stats.rays, 32 * 32);
    assert_eq!(
        a.stats.steps, b.stats.steps,
        "steps with and without the plasma"
    );
    assert_eq!(a.stats.fates, b.stats.fates);
    let plane = a.intensity.expect("an I_ν plane");
    assert!(plane.values.iter().all(|&v| v == 0.0));
}
