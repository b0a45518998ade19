//! The sweep: 200 random *valid* scenes, across every spacetime kind and the extremes
//! of its parameters, each rendered small; none may produce a non-finite pixel, nor a
//! ray that ran out of steps or failed.
//!
//! Scenes are `--set` lists (what a user could type), generated from a fixed seed so a
//! failure is reproducible: the failure message prints the list. A generated scene that
//! fails validation is a bug of this generator, not of the renderer.
//!
//! `cargo test --release -p render --test sweep -- --nocapture` prints one line per kind.

use std::collections::BTreeMap;
use std::time::Instant;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use render::{Frame, Renderer};
use scene::Scene;
use spacetime::FateKind;

const SEED: u64 = 20_261_212;
const SCENES: usize = 200;
const WIDTH: u32 = 64;
const HEIGHT: u32 = 36;

/// Every kind but `custom` (compiled expressions on dual numbers: too slow for a sweep).
const KINDS: [&str; 6] = [
    "flat",
    "schwarzschild",
    "kerr",
    "reissner-nordstrom",
    "kerr-newman",
    "ellis-wormhole",
];

/// One generated scene.
#[derive(Clone, Debug)]
struct Case {
    kind: &'static str,
    sets: Vec<String>,
    /// What it covers, for the coverage check (e.g. "naked", "camera r+×1.02").
    tags: Vec<&'static str>,
}

impl Case {
    fn set(&mut self, key: &str, value: impl std::fmt::Display) {
        self.sets.push(format!("{key}={value}"));
    }
    fn tag(&mut self, t: &'static str) {
        self.tags.push(t);
    }
    /// The scene as a command line, for failure messages.
    fn command_line(&self) -> String {
        self.sets
            .iter()
            .map(|s| format!("--set '{s}'"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

fn load(sets: &[String]) -> Result<Scene, scene::SceneError> {
    Scene::from_toml_with_overrides("", "sweep", sets)
}

/// `{:?}` of an f64 round-trips exactly and is always a TOML float (`1.0`, `1e-7`).
fn f(x: f64) -> String {
    format!("{x:?}")
}

fn pick<T: Copy>(rng: &mut StdRng, xs: &[T]) -> T {
    xs[rng.random_range(0..xs.len())]
}

fn log_uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo.ln()..hi.ln())).exp()
}

/// The j-th of a kind's scenes takes `forced[j]` while there are any (so every extreme
/// is covered whatever the seed), then a random extreme with probability `p_extreme`,
/// else `random()`.
fn extreme_or<T: Copy>(
    rng: &mut StdRng,
    j: usize,
    forced: &[T],
    p_extreme: f64,
    random: impl FnOnce(&mut StdRng) -> T,
) -> T {
    if j < forced.len() {
        forced[j]
    } else if rng.random_bool(p_extreme) {
        pick(rng, forced)
    } else {
        random(rng)
    }
}

/// Generates the i-th scene; `j` is its index among scenes of the same kind.
fn generate(rng: &mut StdRng, i: usize) -> Case {
    let kind = KINDS[i % KINDS.len()];
    let j = i / KINDS.len();
    let mut c = Case {
        kind,
        sets: Vec::new(),
        tags: Vec::new(),
    };
    c.set("spacetime.kind", kind);
    c.set("image.width", WIDTH);
    c.set("image.height", HEIGHT);

    // --- spacetime -------------------------------------------------------------------
    let has_mass = !matches!(kind, "flat" | "ellis-wormhole");
    // Scene 1 of each massive kind has M = −1, then one in five.
    let mass = if has_mass && (j == 1 || (j > 1 && rng.random_bool(0.2))) {
        -1.0
    } else {
        1.0
    };
    if has_mass {
        c.set("spacetime.mass", f(mass));
        if mass < 0.0 {
            c.tag("negative mass");
        }
    }
    let (mut spin, mut charge) = (0.0_f64, 0.0_f64);
    match kind {
        "kerr" => {
            // j = 1 is the negative-mass one: give it the forced spin of j = 0 shifted.
            // 0.99998: near-extremal (prograde photon orbit 10⁻³ M above r+); 1.0001:
            // barely naked (Δ_min = 2 × 10⁻⁴ M² at r = M), traced through r ≈ M.
            const SPINS: [f64; 12] = [
                1.0, 0.9, -1.0, 1.5, -1.5, 0.0, 0.998, -0.998, 1.01, -1.2, 0.99998, 1.0001,
            ];
            spin = extreme_or(rng, j, &SPINS, 0.25, |r| r.random_range(-1.5..=1.5));
            c.set("spacetime.spin", f(spin));
        }
        "reissner-nordstrom" => {
            const CHARGES: [f64; 10] = [1.0, 0.5, -1.0, 1.5, 0.0, 0.999, 1.01, -1.3, -1.5, 1.0001];
            charge = extreme_or(rng, j, &CHARGES, 0.25, |r| r.random_range(-1.5..=1.5));
            c.set("spacetime.charge", f(charge));
        }
        "kerr-newman" => {
            // a² + Q² = M² exactly (in floating point some of these land a hair either
            // side, which is itself an edge worth sweeping: within rounding they count
            // as extremal), barely naked (0.6, 0.8001: a² + Q² − M² = 1.6 × 10⁻⁴), and
            // beyond.
            const PAIRS: [(f64, f64); 13] = [
                (0.6, 0.8),
                (0.5, 0.5),
                (0.8, -0.6),
                (-0.6, 0.8),
                (0.5, 0.866_025_403_784_438_6),
                (0.0, 1.0),
                (1.0, 0.0),
                (-1.0, 0.0),
                (0.9, 0.6),
                (1.2, 0.5),
                (-1.5, 1.5),
                (0.3, -1.2),
                (0.6, 0.8001),
            ];
            (spin, charge) = extreme_or(rng, j, &PAIRS, 0.2, |r| {
                if r.random_bool(0.3) {
                    // On the extremal circle a² + Q² = 1.
                    let a: f64 = r.random_range(-1.0..=1.0);
                    let q = (1.0 - a * a).sqrt();
                    (a, if r.random_bool(0.5) { q } else { -q })
                } else {
                    (r.random_range(-1.5..=1.5), r.random_range(-1.5..=1.5))
                }
            });
            c.set("spacetime.spin", f(spin));
            c.set("spacetime.charge", f(charge));
        }
        "ellis-wormhole" => {
            let b = extreme_or(rng, j, &[1.0, 0.5, 2.0], 0.2, |r| r.random_range(0.3..3.0));
            c.set("spacetime.throat", f(b));
        }
        _ => {}
    }
    if has_mass {
        let disc = mass * mass - spin * spin - charge * charge;
        if spin.abs() == mass.abs() && charge == 0.0 || (disc.abs() < 1e-12 && mass > 0.0) {
            c.tag("extremal");
        }
        if mass > 0.0 && disc < 0.0 {
            c.tag("naked");
        }
        // Within 10⁻³ M² of extremality, either side, but not extremal within rounding.
        if mass > 0.0 && disc > 1e-12 && disc < 1e-3 {
            c.tag("near-extremal");
        }
        if mass > 0.0 && disc < -1e-12 && disc > -1e-3 {
            c.tag("barely naked");
        }
        if spin.abs() > 1.0 {
            c.tag("|a| > M");
        }
    }

    // The outer horizon as the library computes it (validation uses the same).
    let st = load(&c.sets)
        .unwrap_or_else(|e| panic!("generator bug: {}: {e}", c.command_line()))
        .build_spacetime()
        .unwrap();
    let r_plus = st.horizons().first().copied().filter(|&r| r > 0.0);
    let isco = st.isco(spacetime::Direction::Prograde).is_some();

    // --- camera ----------------------------------------------------------------------
    let distance = match r_plus {
        Some(rh) => {
            // Forced: r+ × 1.02, r+ + 0.05, 1000 M; then also at random.
            let which = extreme_or(rng, j, &[0u8, 1, 2], 0.3, |_| 3u8);
            match which {
                0 => {
                    c.tag("camera r+×1.02");
                    rh * 1.02
                }
                1 => {
                    c.tag("camera r+ + 0.05");
                    rh + 0.05
                }
                2 => {
                    c.tag("camera 1000 M");
                    1000.0
                }
                _ => log_uniform(rng, rh * 1.1, 1000.0),
            }
        }
        None if kind == "ellis-wormhole" => {
            // Proper distance from the throat; negative is the far side.
            let d = extreme_or(rng, j, &[1000.0, -1000.0, 0.5, -3.0], 0.2, |r| {
                let d = log_uniform(r, 0.2, 1000.0);
                if r.random_bool(0.5) {
                    d
                } else {
                    -d
                }
            });
            if d < 0.0 {
                c.tag("far side");
            }
            if d.abs() == 1000.0 {
                c.tag("camera 1000 M");
            }
            d
        }
        None => {
            let d = extreme_or(rng, j.saturating_sub(2), &[1000.0, 3.0], 0.2, |r| {
                log_uniform(r, 1.5, 1000.0)
            });
            if d == 1000.0 {
                c.tag("camera 1000 M");
            }
            d
        }
    };
    c.set("camera.distance", f(distance));
    let inclination = extreme_or(rng, (j + 3) % 7, &[0.0, 180.0, 90.0], 0.3, |r| {
        r.random_range(0.0..=180.0)
    });
    match inclination {
        0.0 => c.tag("inclination 0"),
        180.0 => c.tag("inclination 180"),
        90.0 => c.tag("inclination 90"),
        _ => {}
    }
    c.set("camera.inclination", f(inclination));
    if rng.random_bool(0.3) {
        c.set("camera.azimuth", f(rng.random_range(0.0..360.0)));
    }
    c.set("camera.fov", f(rng.random_range(5.0..=120.0)));

    // --- time ------------------------------------------------------------------------
    let t = extreme_or(rng, (j + 5) % 6, &[1e6, 1e9], 0.3, |r| {
        if r.random_bool(0.5) {
            0.0
        } else {
            r.random_range(-1000.0..1000.0)
        }
    });
    if t == 1e6 {
        c.tag("t = 1e6");
    }
    if t == 1e9 {
        c.tag("t = 1e9");
    }
    c.set("time.t", f(t));

    // --- disk ------------------------------------------------------------------------
    if rng.random_bool(0.75) {
        c.set("disk.enabled", true);
        let model = pick(rng, &["volume", "thin"]);
        c.tag(if model == "thin" {
            "thin disk"
        } else {
            "volume disk"
        });
        c.set("disk.model", model);
        let prograde = rng.random_bool(0.7);
        c.set("disk.prograde", prograde);
        // The gas's own keys only for the volume disk (the thin disk refuses them); the
        // draws are made either way, so every other key keeps its random stream.
        let volume = model == "volume";
        let noise = rng.random_bool(0.6);
        if volume {
            c.set("disk.noise.enabled", noise);
            if noise {
                c.tag("noise");
            }
        }
        let inner = if rng.random_bool(0.5) {
            if !isco {
                // Falls back to 6 × scale by itself (emitters::inner_radius).
                c.tag("isco fallback");
            }
            c.set("disk.inner", "isco");
            // A retrograde ISCO reaches 9 M; keep the outer edge beyond any of them.
            12.0
        } else {
            let lo = r_plus.map_or(0.3, |rh| rh * 1.05);
            let r_in = rng.random_range(lo..15.0);
            c.set("disk.inner", f(r_in));
            c.tag("explicit inner");
            r_in
        };
        c.set("disk.outer", f(inner + rng.random_range(3.0..30.0)));
        if rng.random_bool(0.3) {
            let thickness = rng.random_range(0.005..0.3);
            if volume {
                c.set("disk.thickness", f(thickness));
            }
        }
        c.set("disk.temperature", f(log_uniform(rng, 1500.0, 1e5)));
    } else {
        c.set("disk.enabled", false);
        c.tag("no disk");
    }

    // --- sky, effects, sampling ------------------------------------------------------
    let sky = pick(rng, &["black", "stars", "uniform"]);
    c.set("sky.kind", sky);
    c.set("effects.beaming", rng.random_bool(0.5));
    c.set("effects.color_shift", rng.random_bool(0.5));
    c.set("effects.gravitational_redshift", rng.random_bool(0.5));
    let spp = pick(rng, &[1u32, 4]);
    c.set("image.spp", spp);
    c
}

/// Configurations with a known bug, left out of the sweep (each has an `#[ignore]`
/// reproducer below). Returns the bug's description. Remove a rule when its bug is fixed.
fn known_bug(_case: &Case) -> Option<&'static str> {
    // None at present: bug 2 (barely naked) and bug 3 (extremal spinning) are fixed (see
    // their reproducers below, which are ordinary tests).
    None
}

/// Work-arounds for known bugs (none at present: bug 1, the wormhole with a thin disk, is
/// fixed and its reproducer is an ordinary test).
fn work_around(_case: &Case) -> Option<Vec<String>> {
    None
}

/// Everything wrong with one frame, or None.
fn problems(frame: &Frame) -> Option<String> {
    let count = |v: &mut dyn Iterator<Item = f32>| v.filter(|x| !x.is_finite()).count();
    let rgb = count(&mut frame.rgb.iter().flatten().copied());
    let bol = count(&mut frame.bolometric.iter().copied());
    let g = count(&mut frame.redshift.iter().copied());
    let r = count(&mut frame.radius.iter().copied());
    let fates = &frame.stats.fates;
    let bad_rays = fates[FateKind::MaxSteps] + fates[FateKind::Error];
    if rgb + bol + g + r == 0 && frame.stats.nan_pixels == 0 && bad_rays == 0 {
        return None;
    }
    Some(format!(
        "non-finite pixels: rgb {rgb}, bolometric {bol}, redshift {g}, radius {r}; nan_pixels {}; fates {fates:?}",
        frame.stats.nan_pixels
    ))
}

fn render(sets: &[String]) -> Frame {
    let scene = load(sets).unwrap_or_else(|e| panic!("invalid scene: {e}"));
    Renderer::new(&scene)
        .unwrap_or_else(|e| panic!("Renderer::new: {e}"))
        .render(&|_| {})
}

#[derive(Default)]
struct KindSummary {
    scenes: usize,
    rays: u64,
    steps: u64,
    seconds: f64,
    excluded: usize,
    substituted: usize,
}

#[test]
fn two_hundred_random_scenes_render_without_nan_or_step_limit() {
    let mut rng = StdRng::seed_from_u64(SEED);
    let cases: Vec<Case> = (0..SCENES).map(|i| generate(&mut rng, i)).collect();
    assert_eq!(cases.len(), SCENES);

    // Coverage: each of these must occur at least once.
    let mut tags: BTreeMap<&str, usize> = BTreeMap::new();
    for c in &cases {
        for t in &c.tags {
            *tags.entry(t).or_insert(0) += 1;
        }
    }
    for needed in [
        "negative mass",
        "naked",
        "near-extremal",
        "barely naked",
        "|a| > M",
        "extremal",
        "camera r+×1.02",
        "camera r+ + 0.05",
        "camera 1000 M",
        "far side",
        "inclination 0",
        "inclination 90",
        "inclination 180",
        "t = 1e6",
        "t = 1e9",
        "thin disk",
        "volume disk",
        "no disk",
        "noise",
        "isco fallback",
        "explicit inner",
    ] {
        assert!(
            tags.contains_key(needed),
            "the sweep never covers {needed:?}: {tags:?}"
        );
    }

    // SWEEP_VERBOSE=1: a line per scene; SWEEP_ONLY=i: render only scene i.
    let verbose = std::env::var_os("SWEEP_VERBOSE").is_some();
    let only: Option<usize> = std::env::var("SWEEP_ONLY")
        .ok()
        .and_then(|v| v.parse().ok());
    let start = Instant::now();
    let mut summary: BTreeMap<&str, KindSummary> = BTreeMap::new();
    let mut failures = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let s = summary.entry(case.kind).or_default();
        if let Some(bug) = known_bug(case) {
            println!(
                "scene {i} skipped (known bug: {bug}): {}",
                case.command_line()
            );
            s.excluded += 1;
            continue;
        }
        if only.is_some_and(|o| o != i) {
            continue;
        }
        let sets = match work_around(case) {
            Some(sets) => {
                s.substituted += 1;
                sets
            }
            None => case.sets.clone(),
        };
        let t0 = Instant::now();
        let frame = render(&sets);
        s.seconds += t0.elapsed().as_secs_f64();
        if verbose {
            println!(
                "scene {i:3} {:>18} {:6.2} s {:6.1} steps/ray {:?}: {}",
                case.kind,
                t0.elapsed().as_secs_f64(),
                frame.stats.steps as f64 / frame.stats.rays.max(1) as f64,
                frame.stats.fates,
                case.command_line()
            );
        }
        s.scenes += 1;
        s.rays += frame.stats.rays;
        s.steps += frame.stats.steps;
        if let Some(p) = problems(&frame) {
            failures.push(format!(
                "scene {i} [{}]: {p}\n    {}",
                case.kind,
                case.command_line()
            ));
        }
    }
    for (kind, s) in &summary {
        println!(
            "{kind:>20}: {:3} scenes ({} skipped, {} with the bug-1 work-around), {:8} rays, {:7.1} steps/ray, {:5.1} s",
            s.scenes,
            s.excluded,
            s.substituted,
            s.rays,
            s.steps as f64 / s.rays.max(1) as f64,
            s.seconds
        );
    }
    println!(
        "sweep: {SCENES} scenes at {WIDTH} × {HEIGHT} in {:.1} s; coverage {tags:?}",
        start.elapsed().as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{} of {SCENES} scenes rendered badly:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// --- Reproducers of the bugs the sweep found (run with `-- --ignored`). ---------------

fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

fn assert_clean(list: &[&str]) {
    let frame = render(&sets(list));
    if let Some(p) = problems(&frame) {
        panic!("{p}\n    scene: {list:?}");
    }
}

/// Bug 1. Ellis wormhole with a thin disk: every ray that passes through the throat ends
/// as max_steps (200 000 steps, ~40 ms a ray). Found as sweep scene 11; fates at 2 × 2:
/// {"max_steps": 4}; the same with the volume disk, or with the camera on our side
/// looking past the throat, escapes in ~10 steps. Fails for camera.distance = −1000,
/// −30, −3, −0.5 and 0.5, and 30 with fov 5 (rays through the throat). Likely cause:
/// `PixelObserver::max_step` (render/src/emitters.rs) caps steps near the thin disk by
/// the Euclidean |x| of the isotropic chart, and on the far side (R < b₀) that |x| is
/// always < 1.5 r_out + 2, with |p| as the speed, which grows as 1/R² there. Fixed:
/// emitters no longer limit steps on the far side of the throat (or the r < 0 sheet).
#[test]
fn bug_ellis_wormhole_thin_disk_rays_through_the_throat_hit_max_steps() {
    assert_clean(&[
        "spacetime.kind=ellis-wormhole",
        "camera.distance=-1000.0",
        "disk.model=thin",
        "image.width=2",
        "image.height=2",
    ]);
}

/// Bug 2. Barely naked (0 < a² + Q² − M² ≲ 1e-3 M²): no horizon ends the rays, and
/// backward rays that reach r ≈ M stall there (t → −∞, |H| grows to ~1e8 at
/// tolerance 5e-10): fates "error" (step size underflow) in pictures, max_steps in
/// `gargantua trace`. Found as sweep scenes 22 and 118 (a = ∓0.6, Q = 0.8, whose
/// a² + Q² is 1 + 1.1e-16 in floating point). At 64 × 36, camera at 3 M, no disk:
/// KN a = −0.6, Q = 0.8 → {"error": 32, "escaped": 2272} (also Q = 0.8000001; Q = 0.79
/// and 0.81 are clean); Kerr a = 1.0001 → {"error": 14}, a = 1 + 2e-16 → {"error": 6}
/// (a = 1.001 clean); RN Q = 1 + 2e-16 → all 2304 rays "error", 22 000 steps a ray
/// (Q = 1.0000001 clean). First hidden by a band (inward rays within 0.05 M of r = M
/// ended as captured); fixed (issue 12, item 5) by tracing them: the integrator
/// projects states that drift off the null cone back onto it (the stall was a spurious
/// trapped orbit of a state no longer null) and holds L_z and Q to their own scale
/// where |k| ≫ E; parameters within rounding of extremality (a = 0.6, Q = 0.8; Q = 1 +
/// 2e-16) count as extremal. Now: Kerr a = 1.0001 all escaped, ≤ 3 × 10³ steps a ray
/// (pixel centres); KN 0.6/0.8001 ≤ 7 × 10³.
#[test]
fn bug_barely_naked_rays_stall_at_r_equal_m() {
    for extra in [
        [
            "spacetime.kind=kerr-newman",
            "spacetime.spin=-0.6",
            "spacetime.charge=0.8",
        ],
        [
            "spacetime.kind=kerr",
            "spacetime.spin=1.0001",
            "spacetime.mass=1.0",
        ],
        [
            "spacetime.kind=reissner-nordstrom",
            "spacetime.charge=1.0000000000000002",
            "spacetime.mass=1.0",
        ],
        [
            "spacetime.kind=kerr-newman",
            "spacetime.spin=0.6",
            "spacetime.charge=0.8001",
        ],
        [
            "spacetime.kind=reissner-nordstrom",
            "spacetime.charge=1.0001",
            "spacetime.mass=1.0",
        ],
    ] {
        let mut list = extra.to_vec();
        list.extend([
            "camera.distance=3.0",
            "disk.enabled=false",
            "image.width=64",
            "image.height=36",
        ]);
        assert_clean(&list);
    }
}

/// Bug 3. Exactly extremal and spinning (a² + Q² = M² with a ≠ 0): the prograde photon
/// orbit coincides with the degenerate horizon, so rays grazing it approach r+
/// asymptotically; a few run to max_steps and the mean cost is ~10× that of a = 0.999.
/// Found as sweep scenes 40 and 112. Kerr a = 1, camera 27.83 M edge-on, fov 17°, no
/// disk, spp 4 at 64 × 36: {"escaped": 4327, "horizon": 4888, "max_steps": 1}, 1292
/// steps a ray (a = 0.999: clean, 130). KN a = −0.52167, Q = 0.85315 (a² + Q² =
/// 1 − 1.1e-16), camera 1.2356 M on the axis, thin disk: {"horizon": 2300,
/// "max_steps": 4}. First hidden by a band (inward rays within 0.05 M of r+ ended as
/// captured, which also captured escaping rays: issue 12, item 5); now each ray's
/// radial potential decides exactly, and only at an exactly degenerate horizon are
/// turning points within 10⁻³ M of r+ treated as absent (`DEGENERATE_THROAT`: such rays
/// wind ~2a/(r_t − M) rad before coming back). The third scene is sweep scene 4 after
/// that change (camera at r+ × 1.02 in the extremal KN 0.6/0.8; its axis camera also
/// exposed Carter's Q computed from z/r ≈ ±1, now from x² + y²).
#[test]
fn bug_extremal_spinning_rays_grazing_the_horizon_hit_max_steps() {
    assert_clean(&[
        "spacetime.kind=kerr",
        "spacetime.spin=1.0",
        "camera.distance=27.831078922503725",
        "camera.inclination=90.0",
        "camera.fov=17.0967368795689",
        "disk.enabled=false",
        "image.spp=4",
        "image.width=64",
        "image.height=36",
    ]);
    assert_clean(&[
        "spacetime.kind=kerr-newman",
        "spacetime.spin=-0.5216712517622857",
        "spacetime.charge=0.8531465906189686",
        "camera.distance=1.235630433104593",
        "camera.inclination=0.0",
        "disk.model=thin",
        "image.width=64",
        "image.height=36",
    ]);
    assert_clean(&[
        "spacetime.kind=kerr-newman",
        "spacetime.spin=0.6",
        "spacetime.charge=0.8",
        "camera.distance=1.02",
        "camera.inclination=86.82056449462615",
        "camera.fov=33.25485942735436",
        "disk.enabled=false",
        "image.width=32",
        "image.height=18",
    ]);
}

/// Issue 12, item 5: a = 1.0001 is a naked singularity, not a hole: with either disk,
/// seen from 30 M, every ray escapes (to either sky), is absorbed or meets the ring;
/// none ends at a (non-existent) horizon, out of steps or in an error.
#[test]
fn barely_naked_kerr_renders_as_a_naked_singularity() {
    for model in ["thin", "volume"] {
        let list = [
            "spacetime.kind=kerr",
            "spacetime.spin=1.0001",
            "camera.distance=30.0",
            "camera.inclination=85.0",
            "camera.fov=12.0",
            &format!("disk.model={model}"),
            "disk.inner=2.0",
            "image.width=48",
            "image.height=27",
        ];
        let frame = render(&sets(&list));
        if let Some(p) = problems(&frame) {
            panic!("{p}\n    scene: {list:?}");
        }
        let fates = &frame.stats.fates;
        assert_eq!(fates[FateKind::Horizon], 0, "{model}: {fates:?}");
    }
}
