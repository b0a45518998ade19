//! Keyframes: interpolation against closed forms, frame scenes, validation.

use scene::{Interpolation, Scene, Track};

fn track(times: &[f64], values: &[f64], interpolation: Interpolation) -> Track {
    Track {
        key: "camera.azimuth".into(),
        times: times.to_vec(),
        values: values.to_vec(),
        interpolation: vec![interpolation; times.len()],
        integer: false,
    }
}

#[test]
fn linear_and_smooth_interpolation() {
    let lin = track(&[0.0, 10.0], &[0.0, 360.0], Interpolation::Linear);
    assert_eq!(lin.value_at(2.5), 90.0);
    assert_eq!(lin.value_at(-1.0), 0.0, "held before the first key");
    assert_eq!(lin.value_at(11.0), 360.0, "held after the last key");
    // Two smooth keys: smoothstep v0 + (v1 − v0)(3s² − 2s³).
    let sm = track(&[2.0, 6.0], &[10.0, 30.0], Interpolation::Smooth);
    for i in 0..=40 {
        let t = 2.0 + 4.0 * i as f64 / 40.0;
        let s = (t - 2.0) / 4.0;
        let want = 10.0 + 20.0 * (3.0 * s * s - 2.0 * s * s * s);
        assert!((sm.value_at(t) - want).abs() < 1e-12, "t = {t}");
    }
    // Keys are hit exactly.
    let many = track(
        &[0.0, 1.0, 3.0, 4.0],
        &[0.0, 0.9, 0.95, 0.99],
        Interpolation::Smooth,
    );
    for (t, v) in [(0.0, 0.0), (1.0, 0.9), (3.0, 0.95), (4.0, 0.99)] {
        assert_eq!(many.value_at(t), v);
    }
    // Monotone data stay monotone and never overshoot (a spin-up never passes 0.99).
    let mut last = f64::NEG_INFINITY;
    for i in 0..=4000 {
        let v = many.value_at(4.0 * i as f64 / 4000.0);
        assert!(v >= last - 1e-15 && v <= 0.99, "{v}");
        last = v;
    }
    // At an interior extremum the slope is 0: no overshoot past the peak.
    let peak = track(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0], Interpolation::Smooth);
    for i in 0..=200 {
        assert!(peak.value_at(2.0 * i as f64 / 200.0) <= 1.0);
    }
}

// The keys as an array of inline tables, one keyframe a line (the same TOML as
// `[[animation.keys]]` sections).
const SCENE: &str = r#"
[animation]
fps = 10
duration = 0.5
speed = 4
keys = [
    { key = "camera.azimuth", time = 0, value = 0 },
    { key = "camera.azimuth", time = 2, value = 90 },
    { key = "disk.noise.octaves", time = 0, value = 1 },
    { key = "disk.noise.octaves", time = 2, value = 6 },
    { key = "integrator.escape_radius", time = 0, value = 5000 },
]
"#;

#[test]
fn frames_evaluate_the_keys_at_their_time() {
    let scene = Scene::from_toml_with_overrides(SCENE, "test", &[]).unwrap();
    let a = scene.animation.as_ref().unwrap();
    assert_eq!(a.frame_count(), Some(5));
    for k in 0..5u32 {
        let f = scene.frame(k).unwrap();
        assert!(f.animation.is_none());
        let t = 4.0 * k as f64 / 10.0;
        assert_eq!(f.time.t, t);
        assert!((f.camera.azimuth - 45.0 * t).abs() < 1e-12);
        assert_eq!(f.disk.noise.octaves, (1.0 + 2.5 * t).round() as u32);
        assert_eq!(f.integrator.escape_radius, Some(5000.0));
    }
    // The resolved scene, with its animation, reads back as itself.
    let text = scene.resolved().to_toml();
    let back = Scene::from_toml_with_overrides(&text, "resolved", &[]).unwrap();
    assert_eq!(back, scene.resolved());
    assert!(text.contains("[[animation.keys]]"));
}

#[test]
fn invalid_animations_name_the_key() {
    for (text, key, needle) in [
        ("[animation]\nfps = 0", "animation.fps", "between"),
        (
            "[animation]\nframes = 3\nduration = 1",
            "animation.duration",
            "not both",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"image.width\"\ntime = 0\nvalue = 8",
            "animation.keys[0].key",
            "same size",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"camera.fovv\"\ntime = 0\nvalue = 8",
            "animation.keys[0].key",
            "did you mean `camera.fov`",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"disk.model\"\ntime = 0\nvalue = 8",
            "animation.keys[0].key",
            "not a numeric key",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = inf\nvalue = 8",
            "animation.keys[0].time",
            "finite",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = 1\nvalue = 8\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = 0.5\nvalue = 9",
            "animation.keys[1].time",
            "increasing",
        ),
        (
            "[animation]\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = 1\nvalue = 8\nease = 2",
            "animation.keys[0].ease",
            "unknown key",
        ),
    ] {
        let e = Scene::from_toml_with_overrides(text, "test", &[]).unwrap_err();
        assert_eq!(e.key, key, "{text}: {e}");
        assert!(e.to_string().contains(needle), "{text}: {e}");
    }
    // A keyed value out of range is found in the frame that has it.
    let s = Scene::from_toml_with_overrides(
        "[animation]\nframes = 3\nfps = 1\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = 0\nvalue = 30\n[[animation.keys]]\nkey = \"camera.fov\"\ntime = 2\nvalue = 270",
        "test",
        &[],
    )
    .unwrap();
    assert!(s.frame(0).is_ok());
    let e = s.frame(2).unwrap_err();
    assert_eq!(e.key, "camera.fov");
    assert!(e.message.contains("frame 2"), "{e}");
}
