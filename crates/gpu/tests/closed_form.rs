//! The shader's closed-form Kerr rays (`kerr_rays.wgsl`, f32) against the CPU's
//! (`spacetime::kerr_rays`, f64): ray by ray through the probe (fate, escape direction,
//! equatorial crossings, and which rays the shader hands to its integrator), and as
//! pictures (a thin disk with stars, `integrator.method = "auto"` on both back ends).
//!
//! Without an adapter the tests print that they were skipped, unless
//! GARGANTUA_REQUIRE_GPU=1, where they fail.

mod common;
use common::{compare, gpu};
use gpu::{Gpu, GpuRenderer, Outcome};
use render::Renderer;
use scene::Scene;
use spacetime::kerr_rays::{AnalyticFate, KerrRay};
use std::sync::atomic::AtomicBool;

/// The interstellar preset with a thin disk, and `extra` overrides.
fn thin_scene(extra: &[String]) -> Scene {
    let text = scene::presets::find("interstellar").expect("preset");
    let mut o: Vec<String> = vec!["disk.model=thin".into()];
    o.extend(extra.iter().cloned());
    Scene::from_toml_with_overrides(text, "preset", &o).expect("scene")
}

/// Angle between two directions.
fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let c = (0..3).map(|i| cross[i] * cross[i]).sum::<f64>().sqrt();
    c.atan2(dot)
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Over spins, inclinations (a camera in the plane among them) and camera distances, a
/// 48 × 48 grid of pixels that spans
/// the shadow, the photon ring and the sky around: the rays the shader keeps end as the
/// CPU's do, escape within the f32 accuracy recorded here, and cross the plane as often
/// and (the first time, within 100 M) where the CPU's do; and it keeps all but a few per
/// cent.
#[test]
fn shader_closed_form_rays_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let mut total = 0usize;
    let mut kept = 0usize;
    let mut fate_mismatch = 0usize;
    let mut crossing_mismatch = 0usize;
    let mut dir_err = Vec::new();
    let mut cross_err = Vec::new();
    for spin in [0.0, 0.5, 0.9, 0.998] {
        for (inclination, distance, fov) in [
            (84.0, 70.0, 40.0),
            (45.0, 1000.0, 2.5),
            (5.0, 70.0, 40.0),
            (90.0, 20.0, 100.0),
        ] {
            let scene = thin_scene(&[
                format!("spacetime.spin={spin}"),
                format!("camera.inclination={inclination}"),
                format!("camera.distance={distance}"),
                format!("camera.fov={fov}"),
                "image.width=48".into(),
                "image.height=48".into(),
            ]);
            let cpu = Renderer::new(&scene).expect("renderer");
            let kn = match &cpu.spacetime {
                spacetime::Spacetime::KerrNewman(kn) => *kn,
                _ => unreachable!("Kerr"),
            };
            let mut states = Vec::new();
            let mut rays = Vec::new();
            for py in 0..48 {
                for px in 0..48 {
                    let Some(s) = cpu
                        .camera
                        .ray(&cpu.spacetime, px as f64 + 0.5, py as f64 + 0.5)
                    else {
                        continue;
                    };
                    let Ok(ray) = KerrRay::new(&kn, &s) else {
                        continue;
                    };
                    let f = |v: f64| v as f32;
                    states.push((
                        [f(s.pos[1]), f(s.pos[2]), f(s.pos[3])],
                        [f(s.p[1]), f(s.p[2]), f(s.p[3])],
                        f(s.p[0]),
                    ));
                    rays.push(ray);
                }
            }
            let got = gpu::probe::closed_form_rays(&gpu, &cpu, &states).expect("probe");
            let mut case_kept = 0;
            let mut case_worst = 0.0f64;
            for (g, c) in got.iter().zip(&rays) {
                total += 1;
                if !g.ok {
                    continue;
                }
                kept += 1;
                case_kept += 1;
                let cpu_dir = match c.fate {
                    AnalyticFate::Escaped { direction, .. } => Some(direction),
                    AnalyticFate::Horizon => None,
                };
                if g.escapes != cpu_dir.is_some() {
                    fate_mismatch += 1;
                    continue;
                }
                if let Some(d) = cpu_dir {
                    let e = angle(d, g.direction.map(|v| v as f64));
                    case_worst = case_worst.max(e);
                    dir_err.push(e);
                }
                // A crossing at the launch itself (a camera in the plane) is no crossing
                // to the renderers (the shader skips it as the CPU's driver does).
                let r_cam = kn.radius(c.start.pos[1], c.start.pos[2], c.start.pos[3], 1.0);
                let mut crossings = c.crossings();
                if crossings
                    .first()
                    .is_some_and(|x| (x.radius - r_cam).abs() < 1e-6 * r_cam)
                {
                    crossings.remove(0);
                }
                if crossings.len() != g.crossings as usize {
                    if crossing_mismatch < 5 {
                        eprintln!(
                            "crossings: CPU {:?}, GPU {} (first at {}), {:?}, s_end {} vs {}",
                            crossings.iter().map(|c| c.radius).collect::<Vec<_>>(),
                            g.crossings,
                            g.first_crossing,
                            c.case,
                            c.mino_end,
                            g.mino_end
                        );
                    }
                    crossing_mismatch += 1;
                } else if let Some(first) = crossings.first().filter(|c| c.radius < 100.0) {
                    // Within 100 M, where disks are (farther out r = r₃ + r₄₃/(1 − n sn²)
                    // loses digits in f32 as 1 − n sn² → 0).
                    cross_err.push((g.first_crossing as f64 - first.radius).abs() / first.radius);
                }
            }
            eprintln!(
                "a = {spin}, i = {inclination}°, r = {distance}: {case_kept} of {} rays kept, worst escape direction {case_worst:.2e} rad",
                rays.len()
            );
        }
    }
    let fallback = 1.0 - kept as f64 / total as f64;
    let dir_median = percentile(&mut dir_err, 0.5);
    let dir_p99 = percentile(&mut dir_err, 0.99);
    let dir_max = percentile(&mut dir_err, 1.0);
    let cross_p99 = percentile(&mut cross_err, 0.99);
    let cross_max = percentile(&mut cross_err, 1.0);
    eprintln!(
        "{total} rays: {:.2} % integrated instead; of the rest {fate_mismatch} end otherwise, {crossing_mismatch} cross the plane a different number of times; escape direction median {dir_median:.2e}, p99 {dir_p99:.2e}, max {dir_max:.2e} rad; first crossing radius p99 {cross_p99:.2e}, max {cross_max:.2e} (relative)",
        100.0 * fallback
    );
    assert!(fallback < 0.05, "integrated: {fallback}");
    assert!(
        fate_mismatch * 1000 <= kept,
        "fates: {fate_mismatch} of {kept}"
    );
    assert!(
        crossing_mismatch * 200 <= kept,
        "crossings: {crossing_mismatch} of {kept}"
    );
    assert!(
        dir_p99 < 1e-3 && dir_max < 1e-2,
        "directions: p99 {dir_p99}, max {dir_max}"
    );
    assert!(
        cross_p99 < 1e-3 && cross_max < 1e-2,
        "crossing radii: p99 {cross_p99}, max {cross_max}"
    );
}

/// The shader's closed-form states (`cf_state`, what its volume disk samples between) at
/// Mino times along rays through the default scene's gas, against the CPU's exact points
/// (f64): over spins and three cameras, a 24 × 24 grid of pixels, six times per ray within
/// r ≤ 40 M. In root cases 1 and 2 (every ray with a turning point, and those that fall
/// in past a real root pair) the position is within 3 × 10⁻⁵ of r, the momentum of |k|
/// and t̄ − t̄₀ (`cf_time`) of max(1 M, |t̄ − t̄₀|) (99th percentiles; position and
/// momentum at most 3 × 10⁻³); in cases 3 and 4 the radius is worse by
/// far, which is why `cf_volume` hands those rays to the integrator. The accuracy reached
/// is printed and recorded in docs/physics.md.
#[test]
fn shader_closed_form_states_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let text = scene::presets::find("interstellar").expect("preset");
    let (mut pos_err, mut mom_err, mut plunging) = (Vec::new(), Vec::new(), Vec::new());
    let mut time_err = Vec::new();
    let mut missing = 0usize;
    for spin in [0.0, 0.5, 0.9, 0.998] {
        for (inclination, distance, fov) in
            [(84.0, 70.0, 30.0), (60.0, 25.0, 70.0), (60.0, 160.0, 13.0)]
        {
            let o = [
                format!("spacetime.spin={spin}"),
                format!("camera.inclination={inclination}"),
                format!("camera.distance={distance}"),
                format!("camera.fov={fov}"),
                "image.width=24".into(),
                "image.height=24".into(),
            ];
            let scene = Scene::from_toml_with_overrides(text, "preset", &o).expect("scene");
            let cpu = Renderer::new(&scene).expect("renderer");
            let kn = match &cpu.spacetime {
                spacetime::Spacetime::KerrNewman(kn) => *kn,
                _ => unreachable!("Kerr"),
            };
            let mut probes = Vec::new();
            let mut want = Vec::new();
            let mut cases = Vec::new();
            for py in 0..24 {
                for px in 0..24 {
                    let Some(st) = cpu
                        .camera
                        .ray(&cpu.spacetime, px as f64 + 0.5, py as f64 + 0.5)
                    else {
                        continue;
                    };
                    let Ok(ray) = KerrRay::new(&kn, &st) else {
                        continue;
                    };
                    let f = |v: f64| v as f32;
                    for n in 0..6 {
                        let s = ray.mino_end * (n as f64 + 0.5) / 6.0;
                        let p = ray.point_positional(s);
                        if !(p.r < 40.0 && p.r > ray.r_plus + 0.5 && p.sin_theta > 0.01) {
                            continue;
                        }
                        let exact = ray.state(&kn, &p);
                        let t_exact = ray.point(s).t - st.pos[0];
                        probes.push((
                            [f(st.pos[1]), f(st.pos[2]), f(st.pos[3])],
                            [f(st.p[1]), f(st.p[2]), f(st.p[3])],
                            f(st.p[0]),
                            f(s),
                        ));
                        want.push((exact, t_exact));
                        cases.push(ray.case.number());
                    }
                }
            }
            let got = gpu::probe::closed_form_states(&gpu, &cpu, &probes).expect("probe");
            for ((g, (c, t_exact)), case) in got.iter().zip(&want).zip(&cases) {
                let Some((x, k, t)) = g else {
                    missing += 1;
                    continue;
                };
                let d = |a: &[f32; 3], b: &[f64]| {
                    (0..3)
                        .map(|i| (a[i] as f64 - b[i]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                };
                let r = (c.pos[1].powi(2) + c.pos[2].powi(2) + c.pos[3].powi(2)).sqrt();
                let kn_ = (c.p[1].powi(2) + c.p[2].powi(2) + c.p[3].powi(2)).sqrt();
                if *case >= 3 {
                    plunging.push(d(x, &c.pos[1..4]) / r);
                    continue;
                }
                pos_err.push(d(x, &c.pos[1..4]) / r);
                time_err.push((*t as f64 - t_exact).abs() / t_exact.abs().max(1.0));
                mom_err.push(d(k, &c.p[1..4]) / kn_);
            }
        }
    }
    let n = pos_err.len();
    let (p50, p99, pmax) = (
        percentile(&mut pos_err, 0.5),
        percentile(&mut pos_err, 0.99),
        percentile(&mut pos_err, 1.0),
    );
    let (k50, k99, kmax) = (
        percentile(&mut mom_err, 0.5),
        percentile(&mut mom_err, 0.99),
        percentile(&mut mom_err, 1.0),
    );
    let (t50, t99) = (
        percentile(&mut time_err, 0.5),
        percentile(&mut time_err, 0.99),
    );
    eprintln!(
        "t̄ − t̄₀ (light-travel time): error over max(1, |t̄ − t̄₀|) median {t50:.1e}, p99 {t99:.1e}"
    );
    let n3 = plunging.len();
    let (q50, q99) = (
        percentile(&mut plunging, 0.5),
        percentile(&mut plunging, 0.99),
    );
    eprintln!(
        "root cases 1, 2: {n} states ({missing} without a closed form in f32): position/r median {p50:.1e} p99 {p99:.1e} max {pmax:.1e}; momentum median {k50:.1e} p99 {k99:.1e} max {kmax:.1e}; cases 3, 4 (integrated by cf_volume): {n3} states, position/r median {q50:.1e} p99 {q99:.1e}"
    );
    assert!(n > 2000, "{n} states compared");
    assert!(
        missing * 20 < n,
        "{missing} of {n} states not in closed form"
    );
    assert!(
        p99 < 3e-5 && k99 < 3e-5,
        "position p99 {p99}, momentum p99 {k99}"
    );
    assert!(
        pmax < 3e-3 && kmax < 3e-3,
        "position max {pmax}, momentum max {kmax}"
    );
    assert!(t99 < 3e-5, "t̄ p99 {t99}");
    // Why cf_volume integrates root cases 3 and 4: their radius in f32 strays by 10⁻³.
    assert!(
        n3 > 100 && q99 > 10.0 * p99,
        "cases 3, 4: {n3} states, p99 {q99}"
    );
}

fn render(gpu: &Gpu, cpu: &Renderer) -> render::renderer::Frame {
    let r = GpuRenderer::new(gpu, cpu).expect("GPU renderer");
    match r.render(&AtomicBool::new(false), &|_| {}).expect("render") {
        Outcome::Complete(f) => f,
        Outcome::Interrupted { .. } => unreachable!("never stopped"),
    }
}

/// With GARGANTUA_CROSSCHECK_DIR=DIR, the frames side by side (linear, clamped) as
/// DIR/closed-form-NAME.png, to look at.
fn save(name: &str, frames: &[&render::renderer::Frame]) {
    let Ok(dir) = std::env::var("GARGANTUA_CROSSCHECK_DIR") else {
        return;
    };
    let (w, h) = (frames[0].width as u32, frames[0].height as u32);
    let img = image::RgbImage::from_fn(w * frames.len() as u32, h, |x, y| {
        let f = frames[(x / w) as usize];
        let c = f.rgb[(y * w + x % w) as usize];
        image::Rgb(c.map(|v| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8))
    });
    img.save(std::path::Path::new(&dir).join(format!("closed-form-{name}.png")))
        .unwrap();
}

/// The thin-disk picture in closed form on the GPU (what `auto` picks) against the
/// CPU's closed form, within the tolerances of the preset cross-check, and against the
/// GPU's own integrator; the closed form is seen to run (one "step" per crossing).
#[test]
fn closed_form_pictures_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    // The disk alone (black sky), and the disk with the preset's stars.
    for (spin, sky) in [("0.9", "black"), ("0.0", "black"), ("0.9", "stars")] {
        let base: Vec<String> = vec![
            format!("spacetime.spin={spin}"),
            format!("sky.kind={sky}"),
            "image.width=96".into(),
            "image.height=54".into(),
            "image.spp=4".into(),
            "image.adaptive=false".into(),
        ];
        let cpu = Renderer::new(&thin_scene(&base)).expect("renderer");
        assert!(
            gpu::scene_data::closed_form(&cpu),
            "auto follows Kerr in closed form"
        );
        let cpu_frame = cpu.render(&|_| {});
        let gpu_frame = render(&gpu, &cpu);
        let mut numerical = base.clone();
        numerical.push("integrator.method=numerical".into());
        let gpu_numerical = render(&gpu, &Renderer::new(&thin_scene(&numerical)).unwrap());
        let rays = (96 * 54 * 4) as f64;
        let steps = gpu_frame.stats.steps as f64 / rays;
        let steps_numerical = gpu_numerical.stats.steps as f64 / rays;
        let c = compare(&cpu_frame.rgb, &gpu_frame.rgb);
        let (mean, p99) = (c.mean_rel, c.p99_rel);
        let n = compare(&gpu_numerical.rgb, &gpu_frame.rgb);
        let (mean_n, p99_n) = (n.mean_rel, n.p99_rel);
        eprintln!(
            "a = {spin}, {sky} sky: GPU closed form vs CPU closed form: mean {:.3} %, p99 {:.3} %; vs GPU integrator: mean {:.3} %, p99 {:.3} %; {steps:.2} crossings per ray against {steps_numerical:.1} steps",
            100.0 * mean,
            100.0 * p99,
            100.0 * mean_n,
            100.0 * p99_n
        );
        assert!(
            mean < 0.01 && p99 < 0.05,
            "against the CPU: mean {mean}, p99 {p99}"
        );
        assert!(
            steps < 5.0 && steps_numerical > 10.0,
            "steps {steps} vs {steps_numerical}"
        );
    }
}

/// The volume-disk presets in closed form on the GPU (`cf_volume`, what `auto` picks),
/// two of them with light-travel time, against the CPU's closed form, within the preset
/// cross-check's tolerances (mean |Δ| < 1 %, 99th percentile < 5 % of the mean
/// brightness); the GPU's own integrator is measured beside it, and the closed form is
/// seen to run (fewer states per ray than the integrator's steps).
#[test]
fn volume_pictures_in_closed_form_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    for (name, light_travel) in [
        ("interstellar", false),
        ("kerr-6000k", false),
        ("kerr-noise-fine", false),
        ("kerr-orbiting-ship", false),
        ("kerr-dive", false),
        // Light-travel time: t̄ integrated along the closed-form ray (cf_t_integral).
        ("interstellar", true),
        ("kerr-orbiting-ship", true),
    ] {
        let text = scene::presets::find(name).expect("preset");
        // 4 samples per pixel (1 with light-travel time): beyond that a software
        // rasteriser integrates the volume (`scene_data::volume_fits`).
        let spp = if light_travel { 1 } else { 4 };
        // A uniform sky: point stars move by the f32 error of escape directions (see
        // `moving_cameras_in_closed_form_match_the_cpu`); the gas is what is compared.
        let base: Vec<String> = vec![
            "image.width=96".into(),
            "image.height=54".into(),
            format!("image.spp={spp}"),
            "image.adaptive=false".into(),
            "sky.kind=uniform".into(),
            "sky.brightness=0.05".into(),
            format!("effects.light_travel_time={light_travel}"),
        ];
        let label = if light_travel {
            format!("{name}, light-travel time")
        } else {
            name.to_string()
        };
        let scene = Scene::from_toml_with_overrides(text, name, &base).expect("scene");
        let cpu = Renderer::new(&scene).expect("renderer");
        assert!(
            gpu::scene_data::closed_form(&cpu),
            "{label}: auto follows the volume in closed form"
        );
        let cpu_frame = cpu.render(&|_| {});
        let gpu_frame = render(&gpu, &cpu);
        let mut numerical = base.clone();
        numerical.push("integrator.method=numerical".into());
        let scene_n = Scene::from_toml_with_overrides(text, name, &numerical).expect("scene");
        let cpu_n = Renderer::new(&scene_n).unwrap();
        let gpu_numerical = render(&gpu, &cpu_n);
        // The CPU's own spread: its closed form against its integrator.
        let spread = compare(&cpu_n.render(&|_| {}).rgb, &cpu_frame.rgb);
        let rays = (96 * 54 * spp) as f64;
        let steps = gpu_frame.stats.steps as f64 / rays;
        let steps_numerical = gpu_numerical.stats.steps as f64 / rays;
        let c = compare(&cpu_frame.rgb, &gpu_frame.rgb);
        let n = compare(&gpu_numerical.rgb, &gpu_frame.rgb);
        save(
            &label.replace(", ", "-").replace(' ', "-"),
            &[&cpu_frame, &gpu_frame, &gpu_numerical],
        );
        eprintln!(
            "{label:36} GPU closed form vs CPU closed form: mean {:.3} %, p99 {:.3} %; vs GPU integrator: mean {:.3} %, p99 {:.3} %; CPU closed form vs CPU integrator: mean {:.3} %, p99 {:.3} %; {steps:.1} states per ray against {steps_numerical:.1} steps",
            100.0 * c.mean_rel,
            100.0 * c.p99_rel,
            100.0 * n.mean_rel,
            100.0 * n.p99_rel,
            100.0 * spread.mean_rel,
            100.0 * spread.p99_rel
        );
        assert_eq!(gpu_frame.stats.nan_pixels, 0, "{label}: NaN pixels");
        // Within the cross-check's tolerances, or (the fine noise, whose per-pixel
        // differences are where along the ray its eight octaves are sampled) within the
        // CPU's own spread between its two ways of following the ray.
        let (mean_limit, p99_limit) = (0.01f64.max(spread.mean_rel), 0.05f64.max(spread.p99_rel));
        assert!(
            c.mean_rel < mean_limit && c.p99_rel < p99_limit,
            "{label} against the CPU: mean {}, p99 {} (limits {mean_limit}, {p99_limit})",
            c.mean_rel,
            c.p99_rel
        );
        assert!(
            steps < steps_numerical,
            "{label}: {steps} states vs {steps_numerical} steps"
        );
    }
}

/// Moving cameras in closed form on both back ends: a retrograde orbit at 20 M looking
/// along its motion, and an explicit velocity (any tetrad launches the closed form). The
/// sky is uniform, shifted per ray by the camera's motion: sub-pixel stars seen by a
/// camera this close move by the f32 error of directions that graze the photon shell
/// (up to 3 × 10⁻³ rad here, against 10⁻⁵ for the distant camera above).
#[test]
fn moving_cameras_in_closed_form_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    for camera in [
        "observer = \"orbit\"\norbit = \"retrograde\"\ndistance = 20\ninclination = 90\nfov = 100\ntarget = [0.0, -20.0, 0.0]",
        "observer = \"velocity\"\nvelocity = [-0.6, 0.1, 0.4]\ndistance = 25\ninclination = 70\nfov = 60",
    ] {
        let text = format!(
            "[spacetime]\nkind = \"kerr\"\nspin = 0.9\n\n[camera]\n{camera}\n\n\
             [disk]\nmodel = \"thin\"\ntemperature = 7000\nouter = 14\n\n\
             [sky]\nkind = \"uniform\"\nbrightness = 0.3\n\n\
             [effects]\nbeaming = true\ncolor_shift = true\n\n\
             [image]\nwidth = 96\nheight = 54\nspp = 4\nadaptive = false\n"
        );
        let scene = Scene::from_toml_with_overrides(&text, "moving", &[]).expect("scene");
        let cpu = Renderer::new(&scene).expect("renderer");
        assert!(gpu::scene_data::closed_form(&cpu));
        let cpu_frame = cpu.render(&|_| {});
        let gpu_frame = render(&gpu, &cpu);
        let c = compare(&cpu_frame.rgb, &gpu_frame.rgb);
        let (mean, p99) = (c.mean_rel, c.p99_rel);
        save("moving", &[&cpu_frame, &gpu_frame]);
        let steps = gpu_frame.stats.steps as f64 / (96.0 * 54.0 * 4.0);
        eprintln!(
            "{}: mean {:.5} %, p99 {:.5} %, {steps:.2} crossings per ray",
            camera.lines().next().unwrap(),
            100.0 * mean,
            100.0 * p99
        );
        assert!(mean < 0.01 && p99 < 0.05, "mean {mean}, p99 {p99}");
    }
}

/// A camera at 2.5 M, among the spherical photon orbits, looking out past the shadow: many of
/// its rays start below their turning point (r₀ < r₄), which neither closed form follows
/// — both back ends integrate those and follow the rest in closed form, and the pictures
/// (the disk, the sky and the shadow's edge between them) agree as the others do.
#[test]
fn rays_without_a_closed_form_are_integrated_on_both_back_ends() {
    let Some(gpu) = gpu() else { return };
    let o: Vec<String> = [
        "camera.distance=2.5",
        "camera.inclination=80",
        "camera.fov=90",
        "camera.target=[10.0, 6.0, 0.0]",
        "sky.kind=uniform",
        "sky.brightness=0.05",
        "image.width=96",
        "image.height=54",
        "image.spp=4",
        "image.adaptive=false",
    ]
    .map(String::from)
    .to_vec();
    let cpu = Renderer::new(&thin_scene(&o)).expect("renderer");
    let kn = match &cpu.spacetime {
        spacetime::Spacetime::KerrNewman(kn) => *kn,
        _ => unreachable!("Kerr"),
    };
    let mut without = 0;
    let mut rays = 0;
    for py in 0..54 {
        for px in 0..96 {
            if let Some(s) = cpu
                .camera
                .ray(&cpu.spacetime, px as f64 + 0.5, py as f64 + 0.5)
            {
                rays += 1;
                without += KerrRay::new(&kn, &s).is_err() as usize;
            }
        }
    }
    let cpu_frame = cpu.render(&|_| {});
    let gpu_frame = render(&gpu, &cpu);
    save("inside", &[&cpu_frame, &gpu_frame]);
    let c = compare(&cpu_frame.rgb, &gpu_frame.rgb);
    let steps = gpu_frame.stats.steps as f64 / (96.0 * 54.0 * 4.0);
    eprintln!(
        "{without} of {rays} pixel-centre rays have no closed form; GPU vs CPU: mean {:.3} %, p99 {:.3} %; {steps:.2} steps or crossings per ray",
        100.0 * c.mean_rel,
        100.0 * c.p99_rel
    );
    assert!(
        without * 10 > rays,
        "the scene should need the integrator: {without} of {rays}"
    );
    assert!(
        c.mean_rel < 0.01 && c.p99_rel < 0.05,
        "mean {}, p99 {}",
        c.mean_rel,
        c.p99_rel
    );
}
