//! Naked and barely naked Kerr on the GPU, ray for ray against the CPU: one sample per
//! pixel, adaptive sampling off, so each pixel's fate bits are its ray's fate.
//!
//! A barely naked hole's backward rays wind through its throat at r ≈ M, where
//! |k| ~ 1/Δ_min (a = 1.001: Δ_min = 2 × 10⁻³ M²) and the Kerr–Schild azimuth turns
//! ~π/√Δ_min radians a passage: thousands of steps a ray. On a software rasteriser such
//! rays are suspended and resumed across dispatches (`GpuRenderer::trace_share`); before
//! that, 11 324 of the 58 000 rays at a = 1.0001, 160 × 90, vanished into llvmpipe's loop
//! guard and were counted as errors.

mod common;
use common::{compare, gpu};
use gpu::{GpuRenderer, Outcome};
use render::Renderer;
use scene::Scene;
use spacetime::FateKind;
use std::sync::atomic::AtomicBool;

/// (fates of the CPU, fates of the GPU) per pixel, and the two back ends' counts.
fn fates(
    gpu: &gpu::Gpu,
    text: &str,
    overrides: &[&str],
) -> (
    Vec<u8>,
    Vec<u8>,
    render::FateCounts,
    render::FateCounts,
    common::Comparison,
) {
    let cpu = renderer(text, overrides);
    let mut cpu_fates = Vec::new();
    let mut cpu_counts = render::FateCounts::default();
    for y in 0..cpu.height() {
        let row = cpu.first_pass_row(y);
        cpu_fates.extend(row.fates);
        cpu_counts.add(&row.stats.fates);
    }
    let r = GpuRenderer::new(gpu, &cpu).expect("gpu renderer");
    let Outcome::Complete(frame) = r.render(&AtomicBool::new(false), &|_| {}).expect("render")
    else {
        unreachable!()
    };
    let picture = compare(&cpu.render(&|_| {}).rgb, &frame.rgb);
    (
        cpu_fates,
        r.pixel_fates().expect("fates"),
        cpu_counts,
        frame.stats.fates,
        picture,
    )
}

/// The CPU's fates at half its picture tolerance: how sensitive the rays' ends are to
/// the discretisation itself.
fn cpu_fates_at_half_tolerance(text: &str, overrides: &[&str]) -> Vec<u8> {
    let mut o: Vec<&str> = overrides.to_vec();
    o.push("image.tolerance=5e-7");
    fates_cpu_only(text, &o)
}

fn fates_cpu_only(text: &str, overrides: &[&str]) -> Vec<u8> {
    let cpu = renderer(text, overrides);
    (0..cpu.height())
        .flat_map(|y| cpu.first_pass_row(y).fates)
        .collect()
}

/// The CPU renderer of a scene at the test's size, one sample a pixel, no refinement.
fn renderer(text: &str, overrides: &[&str]) -> Renderer {
    let mut o: Vec<String> = vec![
        "image.width=64".into(),
        "image.height=36".into(),
        "image.spp=1".into(),
        "image.adaptive=false".into(),
    ];
    o.extend(overrides.iter().map(|s| s.to_string()));
    let s = Scene::from_toml_with_overrides(text, "test", &o).expect("scene");
    Renderer::new(&s).expect("renderer")
}

/// No ray in `error` or `max_steps` on either back end; the share of rays whose fate
/// differs between them at most `floor` or twice the CPU's own spread (its fates at half
/// the tolerance against its fates); the pictures within the cross-check's bounds (mean
/// |Δ| below 1 % of the CPU's mean, p99 below 5 %).
fn check(gpu: &gpu::Gpu, name: &str, text: &str, overrides: &[&str], floor: f64) {
    let (c, g, cc, gc, picture) = fates(gpu, text, overrides);
    let differ = |a: &[u8], b: &[u8]| {
        a.iter().zip(b).filter(|(x, y)| x != y).count() as f64 / a.len() as f64
    };
    let share = differ(&c, &g);
    let spread = differ(&c, &cpu_fates_at_half_tolerance(text, overrides));
    eprintln!(
        "{name}: CPU {cc:?}, GPU {gc:?}; fates differ for {:.2} % of the rays (the CPU at half its tolerance: {:.2} %); picture mean |Δ| {:.3} %, p99 {:.3} %",
        100.0 * share,
        100.0 * spread,
        100.0 * picture.mean_rel,
        100.0 * picture.p99_rel
    );
    assert!(
        picture.mean_rel < 0.01 && picture.p99_rel < 0.05,
        "{name}: pictures differ by mean {:.3} %, p99 {:.3} %",
        100.0 * picture.mean_rel,
        100.0 * picture.p99_rel
    );
    for kind in [FateKind::Error, FateKind::MaxSteps] {
        assert_eq!(cc[kind], 0, "{name}: CPU rays in `{}`", kind.name());
        assert_eq!(gc[kind], 0, "{name}: GPU rays in `{}`", kind.name());
    }
    assert!(
        share <= floor.max(2.0 * spread),
        "{name}: {:.2} % of rays end differently (CPU spread {:.2} %)",
        100.0 * share,
        100.0 * spread
    );
}

#[test]
fn naked_kerr_fates_ray_for_ray() {
    let Some(gpu) = gpu() else { return };
    // f32 against f64 where rays graze the photon shells or pass near the ring: a few
    // rays in a thousand may end differently; the throat sweep below is the hard case.
    let preset = scene::presets::find("naked-singularity").unwrap();
    check(&gpu, "naked-singularity", preset, &[], 0.005);
    // A camera at 1.2 M, inside the photon region by the ring: 38 % of its rays are bound
    // between two turning points for ever and end `trapped` (before the GPU knew the
    // fate, they ran to max_steps). Uniform skies: sub-pixel stars seen from this close
    // move by the f32 error of the escape directions (physics.md, "On the GPU").
    let inside = [
        "camera.distance=1.2",
        "camera.fov=90",
        "disk.enabled=false",
        "sky.kind=uniform",
        "sky.second.kind=uniform",
    ];
    check(&gpu, "naked-singularity from 1.2 M", preset, &inside, 0.005);
    // Barely naked from 30 M with the default disk. From Δ_min = 2 × 10⁻³ M² (a = 1.001)
    // on the GPU is within the CPU's own spread; below it f32 cannot hold the throat
    // (gpu::scene_data::NAKED_THROAT_F32) and the back end refuses the scene, naming why,
    // so that `--backend auto` renders it on the CPU.
    for spin in ["1.001", "1.01", "1.1"] {
        let a = format!("spacetime.spin={spin}");
        let o = ["spacetime.kind=kerr", a.as_str(), "camera.distance=30"];
        check(&gpu, &format!("a = {spin}"), "", &o, 0.005);
    }
    let s = Scene::from_toml_with_overrides(
        "",
        "test",
        &[
            "spacetime.kind=kerr".into(),
            "spacetime.spin=1.0001".into(),
            "camera.distance=30".into(),
        ],
    )
    .unwrap();
    let cpu = Renderer::new(&s).unwrap();
    let why = gpu::scene_data::unsupported(&cpu).expect("a = 1.0001 is refused");
    assert!(why.contains("barely naked") && why.contains("CPU"), "{why}");
    assert!(matches!(
        GpuRenderer::new(&gpu, &cpu),
        Err(gpu::GpuError::Unsupported(_))
    ));
}
