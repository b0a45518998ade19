//! The crossing test of the disk's mid-plane z = 0 (`emitters::midplane_crossing`): thin
//! disks and `gargantua trace`'s `disk_crossings` both use it. A ray lying in the plane
//! (z ≡ 0 up to rounding) never crosses it; a real crossing counts once.

use emission::emitters::{midplane_crossing, MIDPLANE_ROUNDING};
use render::Renderer;
use scene::Scene;
use spacetime::{RayState, Spacetime};

fn state(x: f64, y: f64, z: f64) -> RayState {
    RayState {
        pos: [0.0, x, y, z],
        p: [1.0, -1.0, 0.0, -z.signum()],
        sheet: 1.0,
    }
}

/// The straight step of flat space from a to b in unit affine parameter (dx/dλ = p
/// spatially), so the cubic Hermite interpolant the crossing is found on is the chord.
fn straight(a: [f64; 3], b: [f64; 3]) -> (RayState, RayState) {
    let v = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let at = |x: [f64; 3], t: f64| RayState {
        pos: [t, x[0], x[1], x[2]],
        p: [-speed, v[0], v[1], v[2]],
        sheet: 1.0,
    };
    (at(a, 0.0), at(b, speed))
}

fn schwarzschild() -> Spacetime {
    Scene::from_toml_with_overrides("", "test", &["spacetime.kind=schwarzschild".into()])
        .unwrap()
        .build_spacetime()
        .unwrap()
}

#[test]
fn rounding_level_changes_of_sign_are_not_crossings() {
    let st = schwarzschild();
    // What an equatorial ray carries: z of order 10⁻¹⁶ of its distance, either sign.
    for (z0, z1) in [
        (6e-17, -5e-17),
        (-4.9e-17, 1e-18),
        (1e-16, 0.0),
        (0.0, -1e-16),
    ] {
        let (a, b) = (state(1.5, 0.2, z0 * 1.5), state(1.45, 0.3, z1 * 1.45));
        assert!(midplane_crossing(&st, &a, &b, 0.1).is_none(), "{z0} → {z1}");
        assert!(midplane_crossing(&st, &b, &a, 0.1).is_none(), "{z1} → {z0}");
    }
    // Far from the centre the same relative size is larger in absolute terms.
    let (a, b) = (state(1e4, 0.0, 5e-13), state(1e4 - 1.0, 0.0, -4e-13));
    assert!(midplane_crossing(&st, &a, &b, 1.0).is_none());
}

#[test]
fn real_crossings_are_found_once_and_interpolated() {
    let flat = Spacetime::Flat;
    let (a, b) = straight([10.0, 0.0, 0.3], [10.0, 1.0, -0.1]);
    let (pos, _, r) = midplane_crossing(&flat, &a, &b, 1.0).expect("crosses");
    assert!(
        (pos[2] - 0.75).abs() < 1e-12 && pos[3].abs() < 1e-15,
        "{pos:?}"
    );
    assert!((r - 10.0f64.hypot(0.75)).abs() < 1e-9, "r = {r}");
    let (b2, a2) = straight([10.0, 1.0, -0.1], [10.0, 0.0, 0.3]);
    assert!(
        midplane_crossing(&flat, &b2, &a2, 1.0).is_some(),
        "from below as well"
    );
    // Small, but well above rounding: still a crossing.
    let h = 1e3 * MIDPLANE_ROUNDING * 10.0;
    let (a, b) = straight([10.0, 0.0, h], [10.0, 0.0, -h]);
    assert!(midplane_crossing(&flat, &a, &b, 1.0).is_some());
    // A step ending exactly on the plane and the next one leaving it: one crossing.
    for (z0, z2) in [(0.2, -0.2), (-0.2, 0.2)] {
        let (a, b) = straight([10.0, 0.0, z0], [10.0, 0.5, 0.0]);
        let (b2, c) = straight([10.0, 0.5, 0.0], [10.0, 1.0, z2]);
        let n = [
            midplane_crossing(&flat, &a, &b, 1.0),
            midplane_crossing(&flat, &b2, &c, 1.0),
        ]
        .iter()
        .filter(|c| c.is_some())
        .count();
        assert_eq!(n, 1, "{z0} → 0 → {z2}");
    }
    // The r < 0 sheet has no disk.
    let st = schwarzschild();
    let mut c = state(0.5, 0.0, -0.1);
    c.sheet = -1.0;
    assert!(midplane_crossing(&st, &state(0.5, 0.0, 0.1), &c, 0.1).is_none());
}

#[test]
fn a_thin_disk_seen_exactly_edge_on_has_no_area() {
    // The middle row of three (one sample: the pixel centre, β = 0) from a camera in the
    // plane: every ray lies in the plane, so none may hit the disk, not even those that
    // circle the near-extremal hole inside the disk's radii (α from −2.9 to 2.9 M in
    // steps of 0.058 M; before the fix, α ≈ −2.03 found the disk at r = 1.46).
    let s = Scene::from_toml_with_overrides(
        "",
        "test",
        &[
            "spacetime.spin=0.99998",
            "camera.inclination=90",
            "disk.model=thin",
            "sky.kind=black",
            "camera.fov=0.01",
            "image.width=101",
            "image.height=3",
            "image.spp=1",
            "image.adaptive=false",
        ]
        .map(String::from),
    )
    .unwrap();
    let renderer = Renderer::new(&s).unwrap();
    let (rgb, channels, stats) = renderer.render_row(1);
    let lit: Vec<usize> = (0..rgb.len())
        .filter(|&x| rgb[x].iter().any(|c| *c != 0.0) || channels[x][2] != 0.0)
        .collect();
    assert!(
        lit.is_empty(),
        "pixels lit by the disk: {lit:?} ({stats:?})"
    );
}
