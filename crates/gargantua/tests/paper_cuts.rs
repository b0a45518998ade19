//! What a newcomer meets first (issue 17): `--set spacetime.kind=...` on a preset with
//! parameters of another kind, and `disk_crossings` of a ray in the equatorial plane.

mod common;
use common::*;

/// Schwarzschild on a preset with a spin, pictures of one sample a pixel on the CPU.
const SCHWARZSCHILD_1_SPP_CPU: [&str; 6] = [
    "--set",
    "spacetime.kind=schwarzschild",
    "--spp",
    "1",
    "--backend",
    "cpu",
];

const NOTE: &str = "note: `spacetime.spin` (0.9, from preset interstellar) does not apply to spacetime.kind = \"schwarzschild\"; left out";

#[test]
fn schwarzschild_on_the_default_preset_leaves_out_its_spin_saying_so_once() {
    let dir = fresh_dir("paper-cuts", "render");
    let out = dir.join("schwarzschild.png");
    let o = gargantua_sized("render", &SCHWARZSCHILD_1_SPP_CPU, (32, 18), &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches(NOTE).count(), 1, "{}", stderr(&o));
    // The image carries the scene without the spin.
    let o = gargantua(&["scene", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("kind = \"schwarzschild\"") && !text.contains("spin"),
        "{text}"
    );
    assert!(
        !stderr(&o).contains("note"),
        "nothing left to leave out: {}",
        stderr(&o)
    );

    // `scene` loads scenes the same way.
    let o = gargantua(&["scene", "--set", "spacetime.kind=schwarzschild"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches(NOTE).count(), 1, "{}", stderr(&o));
}

#[test]
fn an_animation_leaves_out_the_presets_spin_once_for_all_frames() {
    let dir = fresh_dir("paper-cuts", "animate");
    let pattern = dir.join("%04d.png");
    let mut args = vec!["orbit", "--frames", "2", "-q"];
    args.extend(SCHWARZSCHILD_1_SPP_CPU);
    let o = gargantua_sized("animate", &args, (16, 9), &pattern);
    assert!(o.status.success(), "{}", stderr(&o));
    let note = "note: `spacetime.spin` (0.9, from preset orbit) does not apply to spacetime.kind = \"schwarzschild\"; left out";
    assert_eq!(stderr(&o).matches(note).count(), 1, "{}", stderr(&o));
    assert!(dir.join("0001.png").is_file());
}

#[test]
fn a_spin_set_explicitly_with_schwarzschild_is_still_an_error() {
    let o = gargantua(&[
        "scene",
        "--set",
        "spacetime.kind=schwarzschild",
        "--set",
        "spacetime.spin=0.5",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("`spacetime.spin`: does not apply to spacetime.kind = \"schwarzschild\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn trace_of_a_scene_file_leaves_out_what_the_chosen_kind_does_not_use() {
    let o = gargantua(&[
        "trace",
        "scenes/interstellar.toml",
        "--set",
        "spacetime.kind=reissner-nordstrom",
        "--alpha",
        "8",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "note: `spacetime.spin` (0.9, from scenes/interstellar.toml) does not apply to spacetime.kind = \"reissner-nordstrom\"; left out"
        ),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["spacetime"]["kind"], "reissner-nordstrom");
}

fn crossings(alpha: f64, beta: f64) -> Vec<serde_json::Value> {
    let o = gargantua(&[
        "trace",
        "--set",
        "spacetime.spin=0.99998",
        "--alpha",
        &alpha.to_string(),
        "--beta",
        &beta.to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["disk_crossings"].as_array().unwrap().clone()
}

#[test]
fn a_ray_in_the_equatorial_plane_never_crosses_the_disk() {
    // The camera at inclination 90° (the default), β = 0: the ray stays in the plane, its
    // z only rounding (~10⁻¹⁶ of r). At α = −2.03 it circles the near-extremal hole
    // inside the disk's radii before it falls in, and a crossing at r = 1.457 used to
    // be reported.
    for alpha in [-2.03, -2.0306, -2.5, -3.0, 2.5, 4.0, 6.0, 9.0] {
        let c = crossings(alpha, 0.0);
        assert!(c.is_empty(), "α = {alpha}: {c:?}");
    }
    // Off the plane the crossings are there: a ray from above crosses once on its way
    // in at least.
    let c = crossings(-2.5, 0.3);
    assert!(!c.is_empty(), "β = 0.3 crosses the disk");
}
