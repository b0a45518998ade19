//! GPU against CPU on every preset (scenes/*.toml) at 96 × 54, 4 samples per pixel (16
//! for the presets in [`SUPERSAMPLED`]):
//! - linear RGB film: mean |GPU − CPU| below 1 % of the CPU's mean brightness, and the
//!   99th percentile of the per-pixel difference below 5 % of it;
//! - the shadow: the same scene with a uniform white sky and no emitters, the dark
//!   centre's four edges (along the centre row and column) within one pixel;
//! - post-processing (exposure, bloom, tone map) of the same film within 1 %.
//!
//! Without an adapter the tests print that they were skipped, unless
//! GARGANTUA_REQUIRE_GPU=1, where they fail. With GARGANTUA_CROSSCHECK_DIR=DIR the
//! pictures are written there (cpu-NAME.png, gpu-NAME.png) to look at side by side;
//! GARGANTUA_CROSSCHECK_ONLY=NAME,… picks cases, GARGANTUA_CROSSCHECK_WORST lists the
//! worst pixels, GARGANTUA_CROSSCHECK_SPREAD measures the CPU against itself at half the
//! tolerance (how sensitive the picture is to the discretisation).

mod common;
use common::{compare, gpu, luminance, Comparison};
use gpu::{Gpu, GpuError, GpuRenderer, Outcome};
use render::renderer::Frame;
use render::Renderer;
use scene::Scene;
use std::sync::atomic::AtomicBool;

const W: u32 = 96;
const H: u32 = 54;

fn presets() -> Vec<(String, String)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes");
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
        .expect("scenes directory")
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| {
                (
                    p.file_stem().unwrap().to_string_lossy().into_owned(),
                    std::fs::read_to_string(&p).unwrap(),
                )
            })
        })
        .collect();
    out.sort();
    assert!(out.len() >= 20, "presets found: {}", out.len());
    out
}

/// The scene of a case at the cross-check's size, 4 uniform samples per pixel: adaptive
/// refinement is off, since the two back ends' first passes differ at f32 rounding and a
/// pixel near the refinement threshold can then be refined on one and not the other
/// (`adaptive_sampling_matches_the_cpu` checks the refinement itself).
fn scene(text: &str, extra: &[&str]) -> Scene {
    let mut o: Vec<String> = vec![
        format!("image.width={W}"),
        format!("image.height={H}"),
        "image.spp=4".into(),
        "image.adaptive=false".into(),
        // Both back ends integrate: the closed forms are compared in tests/closed_form.rs
        // (the integrator's O(aM/r²) sky directions at the picture's escape radius
        // differ from the exact ones by enough to move point stars).
        "integrator.method=numerical".into(),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    Scene::from_toml_with_overrides(text, "preset", &o).expect("scene")
}

fn gpu_frame(gpu: &Gpu, cpu: &Renderer) -> Result<Frame, GpuError> {
    let r = GpuRenderer::new(gpu, cpu)?;
    match r.render(&AtomicBool::new(false), &|_| {})? {
        Outcome::Complete(f) => Ok(f),
        Outcome::Interrupted { .. } => unreachable!("never stopped"),
    }
}

/// Edges of the dark run through the centre: (left, right, top, bottom) pixel indices of
/// the first bright pixel outward, or None when the centre is bright.
fn shadow_edges(img: &[[f32; 3]]) -> Option<[i64; 4]> {
    let (w, h) = (W as i64, H as i64);
    let dark = |x: i64, y: i64| img[(y * w + x) as usize][1] < 0.5;
    let (cx, cy) = (w / 2, h / 2);
    if !dark(cx, cy) {
        return None;
    }
    let walk = |dx: i64, dy: i64| {
        let (mut x, mut y) = (cx, cy);
        while x >= 0 && y >= 0 && x < w && y < h && dark(x, y) {
            x += dx;
            y += dy;
        }
        if dx != 0 {
            x
        } else {
            y
        }
    };
    Some([walk(-1, 0), walk(1, 0), walk(0, -1), walk(0, 1)])
}

fn save(dir: &str, name: &str, frame: &Frame, scene: &scene::Scene, backend: &str) {
    let path = std::path::Path::new(dir).join(format!("{name}.png"));
    let meta = media::output::ImageMetadata::new(scene, backend);
    media::output::write_frame(frame.clone(), &scene.post, &meta, &path).expect("png");
}

/// Presets whose detail is at the pixel scale at 96 × 54, with the samples per pixel
/// their picture needs to converge. `kerr-noise-fine` has 8 octaves of noise finer than a
/// pixel: at 4 spp each pixel is a handful of samples of that pattern, and sample
/// positions that differ by ~10⁻⁴ M (the integrators' tolerance, not f32 rounding) give
/// per-pixel differences of 1–2 % over the whole disk (p99 5.8 %; the CPU against itself
/// at half the tolerance: p99 7.7 %, `fine_noise_within_the_cpus_own_spread`). At 16 spp
/// the pixels average the pattern: mean 0.38 %, p99 3.7 %. `kerr-orbiting-ship-animation`
/// (fine turbulence seen from 10 M through a 100° field, with light-travel time) is as
/// sensitive: the CPU against itself at half the tolerance differs by a mean of 3.7 %
/// (p99 37 %), and at 4 spp the GPU's f32 rounding alone moved its mean difference from
/// 0.35 % to 1.35 % when unrelated shader code changed how llvmpipe compiled the step; at
/// 16 spp: 0.31 %, p99 2.2 %.
const SUPERSAMPLED: &[(&str, u32)] = &[
    ("kerr-noise-fine", 16),
    ("kerr-orbiting-ship-animation", 16),
];

#[test]
fn every_preset_matches_the_cpu() {
    crosscheck(&|_| true);
}

fn crosscheck(select: &dyn Fn(&str) -> bool) {
    let Some(gpu) = gpu() else { return };
    let mut failures = Vec::new();
    let only = std::env::var("GARGANTUA_CROSSCHECK_ONLY").ok();
    for (name, text) in presets() {
        if !select(&name) {
            continue;
        }
        if let Some(o) = &only {
            if !o.split(',').any(|n| n == name) {
                continue;
            }
        }
        let spp = SUPERSAMPLED
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, spp)| format!("image.spp={spp}"));
        let extra: Vec<&str> = spp.iter().map(String::as_str).collect();
        if let Err(f) = check_case(&gpu, &name, &text, &extra) {
            failures.push(f);
        }
    }
    assert!(
        failures.is_empty(),
        "GPU differs from CPU:\n{}",
        failures.join("\n")
    );
}

/// What [`check_case`] measured.
struct CaseResult {
    film: Comparison,
    /// The CPU's film, to compare with variants of the case.
    cpu_rgb: Vec<[f32; 3]>,
}

/// One scene (a preset's text with overrides) on both back ends: the thresholds of the
/// module docs, the physical channels and the shadow edges. Ok(None) for a custom metric
/// (CPU only); Err(what differs).
fn check_case(
    gpu: &Gpu,
    name: &str,
    text: &str,
    extra: &[&str],
) -> Result<Option<CaseResult>, String> {
    let dir = std::env::var("GARGANTUA_CROSSCHECK_DIR").ok();
    let mut failures = Vec::new();
    let s = scene(text, extra);
    let cpu = Renderer::new(&s).expect("cpu renderer");
    let g = match gpu_frame(gpu, &cpu) {
        Ok(f) => f,
        Err(GpuError::Unsupported(why)) => {
            assert!(
                matches!(cpu.spacetime, spacetime::Spacetime::Custom(_))
                    || cpu.emitters.formula.is_some(),
                "{name}: only custom metrics and the [formula] plasma may be unsupported, got: {why}"
            );
            eprintln!("{name:28} CPU only ({why})");
            return Ok(None);
        }
        Err(e) => panic!("{name}: {e}"),
    };
    let c = cpu.render(&|_| {});
    if std::env::var("GARGANTUA_CROSSCHECK_SPREAD").is_ok() {
        let m = compare(&c.rgb, &cpu_at_half_tolerance(text, extra));
        eprintln!(
            "{name:28} CPU vs CPU at half the tolerance: mean {:.3} %  p99 {:.3} %",
            100.0 * m.mean_rel,
            100.0 * m.p99_rel
        );
    }
    assert_eq!(g.stats.nan_pixels, 0, "{name}: NaN pixels on the GPU");
    assert!(g.rgb.iter().flatten().all(|v| v.is_finite()));
    let cmp = compare(&c.rgb, &g.rgb);
    // The physical channels (EXR): bolometric intensity and the emission-weighted
    // redshift and radius, as grey images.
    let grey = |v: &[f32]| v.iter().map(|&x| [x; 3]).collect::<Vec<_>>();
    let channels = [
        (
            "bolometric",
            compare(&grey(&c.bolometric), &grey(&g.bolometric)),
        ),
        ("redshift", compare(&grey(&c.redshift), &grey(&g.redshift))),
        ("radius", compare(&grey(&c.radius), &grey(&g.radius))),
    ];
    for (channel, m) in &channels {
        if m.mean_rel >= 0.01 {
            failures.push(format!(
                "{name}: {channel} channel mean |Δ| {:.3} %",
                100.0 * m.mean_rel
            ));
        }
    }
    if std::env::var("GARGANTUA_CROSSCHECK_WORST").is_ok() {
        let mut idx: Vec<usize> = (0..c.rgb.len()).collect();
        idx.sort_by(|&a, &b| {
            let d = |i: usize| (luminance(c.rgb[i]) - luminance(g.rgb[i])).abs();
            d(b).total_cmp(&d(a))
        });
        for &i in &idx[..8] {
            eprintln!(
                "  worst ({}, {}): cpu {:?} gpu {:?} r cpu {} gpu {}",
                i % W as usize,
                i / W as usize,
                c.rgb[i],
                g.rgb[i],
                c.radius[i],
                g.radius[i]
            );
        }
        eprintln!("  fates cpu {:?} gpu {:?}", c.stats.fates, g.stats.fates);
    }
    // The shadow under a uniform sky, without emitters.
    // (A sky file of the case is not the uniform sky's.)
    let mut bare_overrides: Vec<&str> = extra
        .iter()
        .copied()
        .filter(|o| !o.starts_with("sky.image="))
        .collect();
    bare_overrides.extend([
        "sky.kind=uniform",
        "sky.brightness=1",
        "disk.enabled=false",
        "orbital.enabled=false",
    ]);
    let bare = scene(text, &bare_overrides);
    let cpu_bare = Renderer::new(&bare).expect("cpu renderer");
    let edges_cpu = shadow_edges(&cpu_bare.render(&|_| {}).rgb);
    let edges_gpu = shadow_edges(&gpu_frame(gpu, &cpu_bare).expect("gpu").rgb);
    let edge_error = match (edges_cpu, edges_gpu) {
        (Some(a), Some(b)) => (0..4).map(|i| (a[i] - b[i]).abs()).max().unwrap(),
        (None, None) => 0,
        _ => 99,
    };
    eprintln!(
        "{name:28} mean |Δ| {:6.3} %  p99 {:6.3} %  channels (bol, g, r) {:.3} {:.3} {:.3} %  shadow edges {:?} vs {:?}  steps/ray cpu {:.0} gpu {:.0}",
        100.0 * cmp.mean_rel,
        100.0 * cmp.p99_rel,
        100.0 * channels[0].1.mean_rel,
        100.0 * channels[1].1.mean_rel,
        100.0 * channels[2].1.mean_rel,
        edges_cpu,
        edges_gpu,
        c.stats.steps as f64 / c.stats.rays.max(1) as f64,
        g.stats.steps as f64 / g.stats.rays.max(1) as f64,
    );
    if let Some(d) = &dir {
        save(d, &format!("cpu-{name}"), &c, &s, "cpu");
        save(d, &format!("gpu-{name}"), &g, &s, "gpu");
    }
    if cmp.mean_rel >= 0.01 || cmp.p99_rel >= 0.05 || edge_error > 1 {
        failures.push(format!(
            "{name}: mean {:.3} %, p99 {:.3} %, edge error {edge_error} px",
            100.0 * cmp.mean_rel,
            100.0 * cmp.p99_rel
        ));
    }
    if failures.is_empty() {
        Ok(Some(CaseResult {
            film: cmp,
            cpu_rgb: c.rgb,
        }))
    } else {
        Err(failures.join("\n"))
    }
}

/// The CPU's film of a case at half its tolerance (the picture's sensitivity to the
/// discretisation).
fn cpu_at_half_tolerance(text: &str, extra: &[&str]) -> Vec<[f32; 3]> {
    let s = scene(text, extra);
    let mut tighter: Vec<String> = extra.iter().map(|e| e.to_string()).collect();
    tighter.push(format!("image.tolerance={}", 0.5 * s.image.tolerance));
    Renderer::new(&scene(
        text,
        &tighter.iter().map(String::as_str).collect::<Vec<_>>(),
    ))
    .unwrap()
    .render(&|_| {})
    .rgb
}

fn preset(name: &str) -> String {
    presets()
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("preset {name}"))
        .1
}

/// A Kerr a = 0.9 scene for the observer cases: thin disk, star sky, beaming and colour
/// shift on; `camera` is the body of its [camera] table.
fn observer_scene(camera: &str) -> String {
    format!(
        "[spacetime]\nkind = \"kerr\"\nspin = 0.9\n\n[camera]\n{camera}\n\n\
         [disk]\nmodel = \"thin\"\ntemperature = 7000\nouter = 14\n\n\
         [sky]\nkind = \"stars\"\nstar_density = 3.0\nbrightness = 3.0\n\n\
         [effects]\nbeaming = true\ncolor_shift = true\n"
    )
}

/// The moving observers beyond the presets (kerr-orbiting-ship and kerr-dive are presets,
/// so [`every_preset_matches_the_cpu`] covers them): a ZAMO inside the ergoregion, a
/// retrograde orbit, an explicit velocity (with the Doppler-only shift, a uniform and an
/// image sky), the free-falling camera inside the horizon, and light-travel time for a
/// static and an orbiting camera. Same thresholds as the presets.
#[test]
fn moving_observers_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    // A small equirectangular sky: a smooth colour gradient (so the shift, not the
    // bilinear lookup of sharp edges, dominates the picture).
    let dir = std::env::temp_dir().join(format!("gargantua-gpu-sky-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sky_path = dir.join("sky.png");
    image::RgbImage::from_fn(64, 32, |x, y| {
        image::Rgb([
            (60 + 3 * x) as u8,
            (40 + 5 * y) as u8,
            (200 - 2 * x - 2 * y) as u8,
        ])
    })
    .save(&sky_path)
    .unwrap();
    let sky_image = format!("sky.image={}", sky_path.display());
    // Inside the ergoregion (r_E = 1.97 at this inclination), looking outwards.
    let zamo = observer_scene(
        "observer = \"zamo\"\ndistance = 1.95\ninclination = 75\nfov = 100\n\
         target = [6.0, 0.0, 0.0]",
    );
    let retrograde = observer_scene(
        "observer = \"orbit\"\norbit = \"retrograde\"\ndistance = 10\ninclination = 90\n\
         fov = 100\ntarget = [0.0, -10.0, 0.0]",
    );
    let velocity = observer_scene(
        "observer = \"velocity\"\nvelocity = [-0.6, 0.1, 0.4]\ndistance = 25\n\
         inclination = 70\nfov = 60",
    );
    let dive = preset("kerr-dive");
    let noise = preset("kerr-noise-coarse");
    let ship = preset("kerr-orbiting-ship");
    let cases: Vec<(&str, &str, Vec<String>)> = vec![
        ("zamo-ergoregion", &zamo, vec![]),
        ("orbit-retrograde", &retrograde, vec![]),
        (
            "velocity-doppler-only",
            &velocity,
            vec![
                "effects.gravitational_redshift=false".into(),
                "sky.kind=image".into(),
                sky_image.clone(),
            ],
        ),
        (
            "velocity-uniform-sky",
            &velocity,
            vec!["sky.kind=uniform".into(), "sky.brightness=0.5".into()],
        ),
        (
            "velocity-image-sky",
            &velocity,
            vec!["sky.kind=image".into(), sky_image.clone()],
        ),
        (
            "free-fall-inside-horizon",
            &dive,
            vec![
                "camera.distance=30".into(),
                "camera.proper_time=76.5".into(),
            ],
        ),
        (
            "light-travel-time",
            &noise,
            vec!["effects.light_travel_time=true".into(), "time.t=40".into()],
        ),
        (
            // The seed's linear cross-fade (sin², cos²; copy 2 on t − floor(kt − ½)/k),
            // rebuilt per sample by the shader's other branch.
            "light-travel-time-linear-blend",
            &noise,
            vec![
                "effects.light_travel_time=true".into(),
                "time.t=40".into(),
                "disk.crossfade_blend=linear".into(),
            ],
        ),
        (
            "orbit-light-travel-time",
            &ship,
            // Black sky: the case is about the disk seen at its retarded time from a
            // moving camera (the stars are covered by the velocity cases), and the star
            // field's f32 spread would swamp the disk's share of the picture.
            vec![
                "effects.light_travel_time=true".into(),
                "time.t=300".into(),
                "sky.kind=black".into(),
            ],
        ),
    ];
    let mut failures = Vec::new();
    let only = std::env::var("GARGANTUA_CROSSCHECK_ONLY").ok();
    for (name, text, extra) in &cases {
        if let Some(o) = &only {
            if !o.split(',').any(|n| n == *name) {
                continue;
            }
        }
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        match check_case(&gpu, name, text, &extra) {
            Ok(Some(result)) => {
                // Light-travel time must change the picture, or the case tests nothing.
                if name.contains("light-travel") {
                    let without: Vec<&str> = extra
                        .iter()
                        .copied()
                        .filter(|o| !o.starts_with("effects.light_travel_time"))
                        .collect();
                    let plain = Renderer::new(&scene(text, &without))
                        .unwrap()
                        .render(&|_| {});
                    let shear = compare(&plain.rgb, &result.cpu_rgb);
                    eprintln!(
                        "{name:28} light-travel time changes the CPU film by mean {:.3} % (GPU vs CPU {:.3} %)",
                        100.0 * shear.mean_rel,
                        100.0 * result.film.mean_rel
                    );
                    assert!(
                        shear.mean_rel > 5.0 * result.film.mean_rel.max(1e-3),
                        "{name}: light-travel time changes the picture by only {:.3} %",
                        100.0 * shear.mean_rel
                    );
                }
            }
            Ok(None) => panic!("{name}: not rendered on the GPU"),
            Err(f) => failures.push(f),
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        failures.is_empty(),
        "GPU differs from CPU:\n{}",
        failures.join("\n")
    );
}

/// Two moving-observer scenes whose pictures are more sensitive to the discretisation
/// than the thresholds allow, so that no two integrations of them can meet them: the
/// velocity camera's point-like stars ahead (aberration shrinks a star of σ = 0.03° to
/// σ/g, and 11 steps a ray at tolerance 10⁻⁶ leave sky directions uncertain by a fair
/// fraction of that), and the free-falling camera 0.03 M above the inner horizon
/// (τ = 76.75 of the dive's 76.78, where a few disk pixels are blueshifted by g ~ 30,
/// g⁴ ~ 10⁶, and dominate the mean). In both the GPU differs from the CPU less than the
/// CPU differs from itself at half the tolerance.
#[test]
fn ill_conditioned_observers_within_the_cpus_own_spread() {
    let Some(gpu) = gpu() else { return };
    let velocity = observer_scene(
        "observer = \"velocity\"\nvelocity = [-0.6, 0.1, 0.4]\ndistance = 25\n\
         inclination = 70\nfov = 60",
    );
    let dive = preset("kerr-dive");
    let cases: [(&str, &str, &[&str]); 2] = [
        ("velocity-point-stars", &velocity, &[]),
        (
            "free-fall-at-the-inner-horizon",
            &dive,
            &["camera.distance=30", "camera.proper_time=76.75"],
        ),
    ];
    for (name, text, extra) in cases {
        let reference = Renderer::new(&scene(text, extra)).unwrap();
        let cpu = reference.render(&|_| {});
        let gpu_film = gpu_frame(&gpu, &reference).unwrap();
        let gpu_vs_cpu = compare(&cpu.rgb, &gpu_film.rgb);
        let cpu_vs_cpu = compare(&cpu.rgb, &cpu_at_half_tolerance(text, extra));
        eprintln!(
            "{name}: GPU vs CPU mean {:.3} % p99 {:.3} %; CPU vs CPU at half the tolerance mean {:.3} % p99 {:.3} %",
            100.0 * gpu_vs_cpu.mean_rel,
            100.0 * gpu_vs_cpu.p99_rel,
            100.0 * cpu_vs_cpu.mean_rel,
            100.0 * cpu_vs_cpu.p99_rel
        );
        assert_eq!(gpu_film.stats.nan_pixels, 0);
        // Fates: at most one ray in a thousand ends differently.
        let fates_differ: u64 = cpu
            .stats
            .fates
            .met()
            .map(|(k, v)| v.abs_diff(gpu_film.stats.fates[k]))
            .sum();
        assert!(
            fates_differ * 1000 <= cpu.stats.rays,
            "{name}: fates cpu {:?} gpu {:?}",
            cpu.stats.fates,
            gpu_film.stats.fates
        );
        assert!(gpu_vs_cpu.mean_rel <= cpu_vs_cpu.mean_rel, "{name} mean");
        assert!(gpu_vs_cpu.p99_rel <= cpu_vs_cpu.p99_rel, "{name} p99");
    }
}

#[test]
fn post_processing_matches_the_cpu() {
    let Some(gpu) = gpu() else { return };
    for (name, text) in presets() {
        if !["interstellar", "schwarzschild-orange-bloom", "luminet"].contains(&name.as_str()) {
            continue;
        }
        let s = scene(&text, &[]);
        let cpu = Renderer::new(&s).unwrap();
        let r = GpuRenderer::new(&gpu, &cpu).unwrap();
        let Outcome::Complete(film) = r.render(&AtomicBool::new(false), &|_| {}).unwrap() else {
            unreachable!()
        };
        let out = r
            .post(&s.post, Some(&film.bolometric), true)
            .unwrap()
            .unwrap();
        let mut expected = film.clone();
        render::post::post_process(&mut expected, &s.post);
        let lin = compare(&expected.rgb, &out.rgb);
        let curve = render::display::tone_curve(s.post.tone_map);
        let display: Vec<[f32; 3]> = expected
            .rgb
            .iter()
            .map(|c| {
                curve
                    .apply([c[0] as f64, c[1] as f64, c[2] as f64], 1.0)
                    .map(|v| v as f32)
            })
            .collect();
        let disp = compare(&display, &out.display);
        eprintln!(
            "{name}: post linear mean {:.4} % p99 {:.4} %, display mean {:.4} % p99 {:.4} %",
            100.0 * lin.mean_rel,
            100.0 * lin.p99_rel,
            100.0 * disp.mean_rel,
            100.0 * disp.p99_rel
        );
        assert!(lin.mean_rel < 1e-3 && lin.p99_rel < 1e-2, "{name} linear");
        assert!(
            disp.mean_rel < 1e-3 && disp.p99_rel < 1e-2,
            "{name} display"
        );
    }
}

/// At 4 spp, `kerr-noise-fine` (see [`SUPERSAMPLED`]) differs from the CPU less than the
/// CPU differs from itself when its tolerance is halved: what remains at 4 spp is the
/// sampling of pixel-scale noise, not a GPU error.
#[test]
fn fine_noise_within_the_cpus_own_spread() {
    let Some(gpu) = gpu() else { return };
    let text = presets()
        .into_iter()
        .find(|(n, _)| n == "kerr-noise-fine")
        .expect("preset")
        .1;
    let reference = Renderer::new(&scene(&text, &[])).unwrap();
    let cpu = reference.render(&|_| {});
    let gpu_film = gpu_frame(&gpu, &reference).unwrap();
    let tighter = Renderer::new(&scene(&text, &["image.tolerance=5e-7"]))
        .unwrap()
        .render(&|_| {});
    let gpu_vs_cpu = compare(&cpu.rgb, &gpu_film.rgb);
    let cpu_vs_cpu = compare(&cpu.rgb, &tighter.rgb);
    eprintln!(
        "kerr-noise-fine: GPU vs CPU mean {:.3} % p99 {:.3} %; CPU vs CPU at half the tolerance mean {:.3} % p99 {:.3} %",
        100.0 * gpu_vs_cpu.mean_rel,
        100.0 * gpu_vs_cpu.p99_rel,
        100.0 * cpu_vs_cpu.mean_rel,
        100.0 * cpu_vs_cpu.p99_rel
    );
    assert!(gpu_vs_cpu.mean_rel < 0.01);
    assert!(gpu_vs_cpu.mean_rel <= cpu_vs_cpu.mean_rel);
    assert!(gpu_vs_cpu.p99_rel <= cpu_vs_cpu.p99_rel);
}

/// Re-uploading a changed scene (the disk's rotation at another time) gives the same film
/// as a renderer built for that scene from scratch, and a different one from before.
#[test]
fn update_matches_a_fresh_renderer() {
    let Some(gpu) = gpu() else { return };
    let text = presets()
        .into_iter()
        .find(|(n, _)| n == "kerr-noise-coarse")
        .expect("preset")
        .1;
    let at = |t: f64| Renderer::new(&scene(&text, &[&format!("time.t={t}")])).unwrap();
    let film = |r: &GpuRenderer| match r.render(&AtomicBool::new(false), &|_| {}).unwrap() {
        Outcome::Complete(f) => f.rgb,
        Outcome::Interrupted { .. } => unreachable!(),
    };
    let r = GpuRenderer::new(&gpu, &at(0.0)).unwrap();
    let before = film(&r);
    r.update(&at(30.0)).unwrap();
    let updated = film(&r);
    let fresh = film(&GpuRenderer::new(&gpu, &at(30.0)).unwrap());
    assert_eq!(
        updated, fresh,
        "update and a fresh renderer agree bit for bit"
    );
    assert!(
        compare(&before, &updated).mean_rel > 1e-3,
        "the disk turned"
    );
}

/// An orbiting-ship animation frame by frame (camera.azimuth is the ship's phase, with
/// time.t = azimuth·(r^{3/2} + a) and light-travel time, as docs/scenes.md describes):
/// `update` moves the boosted camera and the retarded pattern exactly as a fresh renderer.
#[test]
fn update_moves_an_orbiting_camera() {
    let Some(gpu) = gpu() else { return };
    let text = preset("kerr-orbiting-ship");
    let period_factor = 10f64.powf(1.5) + 0.9;
    let at = |azimuth: f64| {
        let t = azimuth.to_radians() * period_factor;
        Renderer::new(&scene(
            &text,
            &[
                &format!("camera.azimuth={azimuth}"),
                &format!("time.t={t}"),
                "effects.light_travel_time=true",
            ],
        ))
        .unwrap()
    };
    let film = |r: &GpuRenderer| match r.render(&AtomicBool::new(false), &|_| {}).unwrap() {
        Outcome::Complete(f) => f.rgb,
        Outcome::Interrupted { .. } => unreachable!(),
    };
    let r = GpuRenderer::new(&gpu, &at(0.0)).unwrap();
    let before = film(&r);
    let next = at(20.0);
    r.update(&next).unwrap();
    let updated = film(&r);
    let fresh = film(&GpuRenderer::new(&gpu, &next).unwrap());
    assert_eq!(
        updated, fresh,
        "update and a fresh renderer agree bit for bit"
    );
    // Against the CPU, printed only: this preset's point stars ahead of the ship are
    // sharper than the discretisation (see ill_conditioned_observers_within_the_cpus_own_spread).
    let cpu = compare(&next.render(&|_| {}).rgb, &updated);
    eprintln!(
        "orbiting ship at azimuth 20°: GPU vs CPU mean {:.3} %, p99 {:.3} %",
        100.0 * cpu.mean_rel,
        100.0 * cpu.p99_rel
    );
    assert!(compare(&before, &updated).mean_rel > 1e-2, "the ship moved");
}

/// Gas inside the ISCO plunges with the ISCO's energy and angular momentum on both back
/// ends: Kerr a = 0.9 with the disk reaching in to r = 1.5 (ISCO 2.32, horizon 1.44), a
/// volume disk and a thin one (whose Page–Thorne flux does not exist inside the ISCO: it
/// falls back to the Shakura–Sunyaev shape, which does not vanish there).
#[test]
fn plunging_gas_matches_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let base = "[spacetime]\nkind = \"kerr\"\nspin = 0.9\n\n[camera]\ndistance = 40\n\
                inclination = 70\nfov = 16\n\n[disk]\ninner = 1.5\ninner_falloff = 0.1\n\
                outer = 8\ntemperature = 9000\ntemperature_profile = \"uniform\"\n";
    let mut failures = Vec::new();
    for (name, extra) in [
        ("plunge-volume", vec![]),
        (
            "plunge-thin",
            vec![
                "disk.model=\"thin\"",
                "disk.temperature_profile=\"shakura-sunyaev\"",
            ],
        ),
    ] {
        if let Err(e) = check_case(&gpu, name, base, &extra) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Adaptive anti-aliasing on both back ends: the default scene at one sample per pixel,
/// refined to 16 where the first pass calls for it. The GPU picks its pixels from its own
/// first pass by the same rule (`render::adaptive`), so the two sets agree but for pixels
/// within f32 rounding of the threshold; the pictures then agree as closely as without
/// refinement, and both are closer to a 16-spp rendering than their first passes are.
#[test]
fn adaptive_sampling_matches_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let text = scene::presets::find("interstellar")
        .expect("preset")
        .to_string();
    let adaptive = scene(&text, &["image.spp=1", "image.adaptive=true"]);
    let cpu = Renderer::new(&adaptive).unwrap();
    assert!(cpu.refinement().is_some());
    let c = cpu.render(&|_| {});
    let g = gpu_frame(&gpu, &cpu).expect("GPU render");
    let (rc, rg) = (c.stats.refined as f64, g.stats.refined as f64);
    eprintln!(
        "refined pixels: CPU {rc}, GPU {rg} of {} ({} spp each)",
        W * H,
        c.stats.refined_spp
    );
    assert!(
        rc > 0.02 * (W * H) as f64,
        "the default scene has edges to refine"
    );
    assert!(
        (rc - rg).abs() <= 0.05 * rc,
        "the back ends refine different pixel counts: {rc} vs {rg}"
    );
    assert_eq!(g.stats.refined_spp, 16);
    let both = compare(&c.rgb, &g.rgb);
    eprintln!("adaptive GPU vs CPU: mean {:.3} %", 100.0 * both.mean_rel);
    assert!(both.mean_rel < 1e-2, "mean {:.3} %", 100.0 * both.mean_rel);
    // Both refined pictures are nearer to a uniform 16-spp one than the first pass is.
    let reference = Renderer::new(&scene(&text, &["image.spp=16"]))
        .unwrap()
        .render(&|_| {});
    let first = Renderer::new(&scene(&text, &["image.spp=1"]))
        .unwrap()
        .render(&|_| {});
    let (e1, ec, eg) = (
        compare(&reference.rgb, &first.rgb).mean_rel,
        compare(&reference.rgb, &c.rgb).mean_rel,
        compare(&reference.rgb, &g.rgb).mean_rel,
    );
    eprintln!(
        "against 16 spp: first pass {:.3} %, CPU adaptive {:.3} %, GPU adaptive {:.3} %",
        100.0 * e1,
        100.0 * ec,
        100.0 * eg
    );
    assert!(ec < 0.8 * e1 && eg < 0.8 * e1);
}

/// Both back ends' displayed picture (post-processing and the tone curve, 0–1 per
/// channel, before sRGB encoding) of a film.
fn display(film: &Frame, post: &scene::PostSection) -> Vec<[f32; 3]> {
    let mut f = film.clone();
    render::post::post_process(&mut f, post);
    let curve = render::display::tone_curve(post.tone_map);
    f.rgb
        .iter()
        .map(|c| {
            curve
                .apply([c[0] as f64, c[1] as f64, c[2] as f64], 1.0)
                .map(|v| v.clamp(0.0, 1.0) as f32)
        })
        .collect()
}

/// Every preset as a new user renders it, at its own defaults (adaptive sampling on, the
/// preset's spp and method) but the size, on both back ends: no ray of either ends in
/// `error` or `max_steps`, and the GPU's picture is the CPU's within the cross-check's
/// bounds at its defaults: mean |Δ| of the linear film ≤ 2 % of the CPU's mean, and the
/// 99th percentile of |Δ| of the displayed picture ≤ 0.1 of full scale. (The first pass
/// decides which pixels are refined from f32 and f64 films that differ at rounding,
/// so a pixel near the threshold may be refined on one back end only: the bounds are
/// wider than the uniform cross-check's.)
#[test]
fn every_preset_at_its_defaults_matches_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let only = std::env::var("GARGANTUA_CROSSCHECK_ONLY").ok();
    let mut failures = Vec::new();
    for (name, text) in presets() {
        if let Some(o) = &only {
            if !o.split(',').any(|n| n == name) {
                continue;
            }
        }
        let s = Scene::from_toml_with_overrides(
            &text,
            "preset",
            &[format!("image.width={W}"), format!("image.height={H}")],
        )
        .expect("scene");
        let cpu = Renderer::new(&s).expect("cpu renderer");
        let g = match gpu_frame(&gpu, &cpu) {
            Ok(f) => f,
            Err(GpuError::Unsupported(why)) => {
                eprintln!("{name:28} CPU only ({why})");
                continue;
            }
            Err(e) => panic!("{name}: {e}"),
        };
        let c = cpu.render(&|_| {});
        use spacetime::FateKind;
        for (backend, stats) in [("CPU", &c.stats), ("GPU", &g.stats)] {
            for kind in [FateKind::Error, FateKind::MaxSteps] {
                if stats.fates[kind] > 0 {
                    failures.push(format!(
                        "{name}: {} rays end in `{}` on the {backend} (fates {:?})",
                        stats.fates[kind],
                        kind.name(),
                        stats.fates
                    ));
                }
            }
        }
        let film = compare(&c.rgb, &g.rgb);
        let (dc, dg) = (display(&c, &s.post), display(&g, &s.post));
        let mut diffs: Vec<f32> = dc
            .iter()
            .zip(&dg)
            .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max))
            .collect();
        diffs.sort_by(f32::total_cmp);
        let p99 = diffs[(diffs.len() as f64 * 0.99) as usize];
        eprintln!(
            "{name:28} defaults: film mean |Δ| {:6.3} %  display p99 {:.4}  refined CPU {} GPU {}",
            100.0 * film.mean_rel,
            p99,
            c.stats.refined,
            g.stats.refined
        );
        if film.mean_rel > 0.02 || p99 > 0.1 {
            failures.push(format!(
                "{name}: film mean {:.3} %, display p99 {p99:.4}",
                100.0 * film.mean_rel
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
