//! Closed-form Kerr rays (`integrator.method = "analytic"`) against the numerical
//! integrator, picture by picture: every preset whose spacetime the closed form covers
//! (Kerr or Schwarzschild, M > 0, |a| < M) rendered both ways must agree within 0.5/255
//! on average over the 8-bit sRGB channels, after the same post-processing.

use render::display::to_srgb8;
use render::post::post_process;
use render::Renderer;
use scene::Scene;

const W: u32 = 96;
const H: u32 = 64;

fn image(text: &str, method: &str) -> Option<(Vec<u8>, render::Stats)> {
    let o: Vec<String> = vec![
        format!("image.width={W}"),
        format!("image.height={H}"),
        "image.spp=1".into(),
        format!("integrator.method={method}"),
        // The picture's default escape radius (twice the camera distance, at least 50 M)
        // leaves the integrator's sky directions off by O(M/r²) — the spin's part of the
        // bending ahead is not corrected for —, 10⁻³ rad for a camera at 4 M: stars move
        // by a tenth of a pixel. The reference goes out to 10⁵ M (the closed form's sky
        // direction is exact whatever the radius).
        "integrator.escape_radius=1e5".into(),
    ];
    let scene = Scene::from_toml_with_overrides(text, "preset", &o).ok()?;
    let r = Renderer::new(&scene).ok()?;
    let mut frame = r.render(&|_| {});
    let stats = frame.stats.clone();
    post_process(&mut frame, &scene.post);
    Some((to_srgb8(&frame.rgb, scene.post.tone_map), stats))
}

#[test]
fn analytic_renders_equal_numerical_ones_on_every_kerr_preset() {
    let mut compared = 0;
    let mut report = Vec::new();
    for &(name, text) in scene::presets::PRESETS {
        // `analytic` is refused (integrator.method) where the closed form does not apply.
        let Some((a, _)) = image(text, "analytic") else {
            continue;
        };
        let (n, _) = image(text, "numerical").expect("numerical render");
        let mean = a
            .iter()
            .zip(&n)
            .map(|(x, y)| (*x as f64 - *y as f64).abs())
            .sum::<f64>()
            / a.len() as f64;
        let off = a
            .iter()
            .zip(&n)
            .filter(|(x, y)| x.abs_diff(**y) > 8)
            .count();
        report.push(format!(
            "{name}: mean {mean:.3}/255, {off} channels off by > 8"
        ));
        assert!(
            mean <= 0.5,
            "{name}: analytic and numerical differ by {mean:.3}/255 on average"
        );
        compared += 1;
    }
    println!("{}", report.join("\n"));
    assert!(compared >= 10, "only {compared} presets compared");
}

#[test]
fn analytic_is_refused_outside_kerr() {
    let text = "[spacetime]\nkind = \"kerr-newman\"\n[integrator]\nmethod = \"analytic\"\n";
    let err = Scene::from_toml_with_overrides(text, "test", &[]).unwrap_err();
    assert!(err.to_string().contains("integrator.method"), "{err}");
}

/// `auto` follows every Kerr preset in closed form — the thin disk, the sky, the volume
/// disk and the `[formula]` plasma —; outside Kerr it integrates.
#[test]
fn auto_takes_the_closed_form_for_every_kerr_preset() {
    use spacetime::kerr_rays::Method;
    let (mut analytic, mut volume, mut formula) = (0, 0, 0);
    for &(name, text) in scene::presets::PRESETS {
        let scene = Scene::from_toml_with_overrides(text, name, &[]).unwrap();
        let renderer = Renderer::new(&scene).unwrap();
        let kerr = spacetime::kerr_rays::applies(&renderer.spacetime);
        let e = &renderer.emitters;
        assert_eq!(renderer.method(), Method::Auto, "{name}");
        let closed = renderer.method().uses_closed_form(&renderer.spacetime);
        assert_eq!(closed, kerr, "{name}");
        analytic += closed as usize;
        volume += (closed && e.volume.is_some()) as usize;
        formula += (closed && e.formula.is_some()) as usize;
    }
    assert!(
        analytic >= 15 && volume >= 8 && formula == 5,
        "{analytic} presets in closed form, {volume} with a volume, {formula} with the plasma"
    );
    // The default scene, volume or thin, is followed in closed form.
    let text = scene::presets::find("interstellar").unwrap();
    for o in [vec![], vec!["disk.model=thin".to_string()]] {
        let renderer = Renderer::new(&Scene::from_toml_with_overrides(text, "t", &o).unwrap());
        let renderer = renderer.unwrap();
        assert!(renderer.method().uses_closed_form(&renderer.spacetime));
    }
}
