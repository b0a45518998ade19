//! End-to-end tests of the `gargantua` binary: output format and exit codes.

mod common;
use common::*;

#[test]
fn trace_prints_the_report_as_json() {
    let o = gargantua(&[
        "trace",
        "--set",
        "spacetime.kind=kerr",
        "--set",
        "spacetime.spin=0.9",
        "--alpha",
        "3",
        "--beta",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["fate"], "horizon");
    for key in [
        "steps",
        "final_position",
        "min_radius",
        "hamiltonian",
        "conserved",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    for key in ["x", "y", "z", "r", "theta", "phi"] {
        assert!(v["final_position"][key].is_number(), "final_position.{key}");
    }
    for q in ["energy", "angular_momentum", "carter"] {
        assert!(
            v["conserved"][q]["relative_drift"].as_f64().unwrap() < 1e-6,
            "{q}"
        );
    }
    assert_eq!(
        v["conserved"]["angular_momentum"]["start"], -3.0,
        "λ = −α sin i"
    );

    let o = gargantua(&[
        "trace",
        "--set",
        "spacetime.kind=schwarzschild",
        "--alpha",
        "-10",
        "--beta",
        "0",
        "--path",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["fate"], "escaped");
    let defl = v["deflection"].as_f64().unwrap();
    assert!((defl - 0.59039579).abs() < 1e-6, "deflection {defl}");
    assert!(v["escape_direction"]["theta"].is_number() && v["escape_direction"]["phi"].is_number());
    let path = v["path"].as_array().unwrap();
    assert_eq!(path.len(), v["steps"].as_u64().unwrap() as usize + 1);
}

#[test]
fn bad_keys_and_values_exit_with_code_2_and_name_the_problem() {
    for (args, needle) in [
        (vec!["trace", "--set", "spacetime.spn=0.9"], "spacetime.spn"),
        (
            vec!["trace", "--set", "spacetime.kind=kerrr"],
            "did you mean `kerr`",
        ),
        (
            vec!["trace", "--set", "camera.inclination=-5"],
            "camera.inclination",
        ),
        (
            vec!["trace", "--set", "camera.distance=1"],
            "inside the outer horizon",
        ),
        (vec!["trace", "--set", "spacetime.spin"], "KEY=VALUE"),
        (vec!["trace", "--alpha", "nan"], "finite"),
        (
            vec!["trace", "no-such-scene.toml"],
            "cannot read scene file",
        ),
    ] {
        let o = gargantua(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}");
        assert!(o.stdout.is_empty(), "no partial output on error");
    }
}

#[test]
fn help_explains_the_commands() {
    let o = gargantua(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("trace") && text.contains("geodesics"),
        "{text}"
    );
}

#[test]
fn every_preset_renders_small_without_nan() {
    let o = gargantua(&["presets"]);
    assert!(o.status.success());
    let list = String::from_utf8_lossy(&o.stdout).to_string();
    let names: Vec<&str> = list
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(names.len() >= 19, "{list}");
    assert!(names.contains(&"interstellar"));
    let dir = fresh_dir("cli", "presets");
    for name in names {
        let png = dir.join(format!("{name}.png"));
        let stats = dir.join(format!("{name}.json"));
        let o = gargantua_sized(
            "render",
            &[name, "-q", "--stats", &s(&stats)],
            (64, 36),
            &png,
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        assert_eq!(v["nan_pixels"], 0, "{name}");
        // One ray per pixel, and max_spp more for each pixel adaptive sampling refined.
        let refined = v["refined_pixels"].as_u64().unwrap();
        assert_eq!(
            v["rays"].as_u64().unwrap(),
            64 * 36 + refined * v["refined_spp"].as_u64().unwrap(),
            "{name}"
        );
        assert!(refined < 64 * 36 / 2, "{name}: {refined} pixels refined");
        assert!(
            v["fates"].get("max_steps").is_none() && v["fates"].get("error").is_none(),
            "{name}: {}",
            v["fates"]
        );
        let img = std::fs::read(&png).unwrap();
        assert_eq!(&img[1..4], b"PNG", "{name}");
    }
}

#[test]
fn bad_scene_files_exit_2_and_keep_the_old_output() {
    let dir = fresh_dir("cli", "bad");
    let out = dir.join("keep.png");
    std::fs::write(&out, b"previous image").unwrap();
    for (text, needle) in [
        ("[camera\ndistance = 3", "line 1"),
        (
            "[camera]\ndistanse = 30\n",
            "did you mean `camera.distance`",
        ),
        ("[disk]\ntemperature = 5\n", "disk.temperature"),
        ("[camera]\ndistance = nan\n", "camera.distance"),
        ("[image]\nwidth = 0\n", "image.width"),
        ("[image]\nwidth = 1000000000\n", "image.width"),
        ("[image]\nwidth = 60000\nheight = 60000\n", "GiB"),
        (
            "[sky]\nkind = \"image\"\nimage = \"/no/such/sky.png\"\n",
            "cannot read the sky image",
        ),
    ] {
        let scene = dir.join("bad.toml");
        std::fs::write(&scene, text).unwrap();
        let o = gargantua(&[
            "render",
            scene.to_str().unwrap(),
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{text:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{text:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"previous image",
            "output clobbered by {text:?}"
        );
    }
    let o = gargantua(&["render", "interstelar", "-q", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("did you mean `interstellar`") && stderr(&o).contains("presets:"),
        "{}",
        stderr(&o)
    );
    let o = gargantua_sized("render", &["-q"], (8, 8), "/no/such/dir/x.png");
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("does not exist"));
    let o = gargantua_sized("render", &["-q"], (8, 8), dir.join("x.jpg"));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(".png, .exr or .fits"), "{}", stderr(&o));
}

#[test]
fn resolved_scene_renders_identically_and_exr_has_the_channels() {
    let dir = fresh_dir("cli", "roundtrip");
    let o = gargantua(&["scene", "kerr-6000k", "--set", "disk.noise.seed=5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let resolved = dir.join("resolved.toml");
    std::fs::write(&resolved, &o.stdout).unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    for key in [
        "[spacetime]",
        "spin = 0.9",
        "[disk.noise]",
        "[post.bloom]",
        "[image]",
        "[sky.second]",
    ] {
        assert!(text.contains(key), "resolved scene lacks {key}:\n{text}");
    }
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let small = ["--width", "48", "--height", "27", "-q"];
    let mut args = vec![
        "render",
        "kerr-6000k",
        "--set",
        "disk.noise.seed=5",
        "-o",
        a.to_str().unwrap(),
    ];
    args.extend(small);
    assert!(gargantua(&args).status.success());
    let mut args = vec![
        "render",
        resolved.to_str().unwrap(),
        "-o",
        b.to_str().unwrap(),
    ];
    args.extend(small);
    assert!(gargantua(&args).status.success());
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "resolved scene renders differently"
    );

    let exr = dir.join("c.exr");
    let mut args = vec!["render", "luminet", "-o", exr.to_str().unwrap()];
    args.extend(small);
    let o = gargantua(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&exr).unwrap();
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");
    for ch in ["bolometric", "redshift", "radius"] {
        assert!(
            bytes.windows(ch.len()).any(|w| w == ch.as_bytes()),
            "EXR lacks channel {ch}"
        );
    }
}

#[test]
fn near_extremal_ray_escapes_from_its_turning_point_with_and_without_the_disk() {
    // Issue 12, item 5: at a = 0.99998 the equatorial ray with λ = 2.0306747 (α = −λ at
    // i = 90°) turns at r = 1.0300 and escapes. Its turning point is the largest root of
    // R(r)/r = r³ + (a² − λ²) r + 2(λ − a)² (E = 1, η = 0, M = 1) below the camera,
    // found here by a scan down from 1000 M and bisection. The ray with λ = 2 has no
    // root and falls in; with the disk it ends at the disk's inner edge (the ISCO).
    let (a, lambda) = (0.99998_f64, 2.0306747_f64);
    let f = |r: f64| r.powi(3) + (a * a - lambda * lambda) * r + 2.0 * (lambda - a).powi(2);
    let mut hi = 1000.0;
    while f(hi * (1.0 - 1e-5)) > 0.0 {
        hi *= 1.0 - 1e-5;
    }
    let mut lo = hi * (1.0 - 1e-5);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    assert!((hi - 1.0300).abs() < 1e-4, "turning point {hi}");
    let trace = |alpha: f64, disk: bool| -> serde_json::Value {
        let o = gargantua(&[
            "trace",
            "--set",
            "spacetime.kind=kerr",
            "--set",
            "spacetime.spin=0.99998",
            "--set",
            &format!("disk.enabled={disk}"),
            "--alpha",
            &alpha.to_string(),
            "--beta",
            "0",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    for disk in [false, true] {
        let v = trace(-lambda, disk);
        assert_eq!(v["fate"], "escaped", "disk {disk}: {v}");
        let r_min = v["min_radius"].as_f64().unwrap();
        assert!(
            (r_min - hi).abs() < 1e-6,
            "disk {disk}: min_radius {r_min}, root {hi}"
        );
        let v = trace(-2.0, disk);
        assert_eq!(v["fate"], "horizon", "disk {disk}: {v}");
        let r_end = v["final_position"]["r"].as_f64().unwrap();
        if disk {
            // Ended once inside the disk's inner edge, the prograde ISCO (1.0447 M).
            assert!(r_end < 1.0448 && r_end > 1.04, "ends at r = {r_end}");
        } else {
            assert_eq!(v["steps"], 0, "certain at launch");
        }
    }
}

#[test]
fn trace_reports_disk_crossings_with_the_keplerian_redshift() {
    // Schwarzschild, camera far away at inclination 80°: the ray at α = 8, β = −2 crosses
    // the disk's mid-plane once inside the disk; g there is √(1 − 3/r)/(1 − λ r^{−3/2})
    // with λ = −α sin i (physics-values.md), for gas on prograde Keplerian orbits.
    let o = gargantua(&[
        "trace",
        "--set",
        "spacetime.kind=schwarzschild",
        "--set",
        "camera.inclination=80",
        "--set",
        "camera.distance=1e6",
        "--alpha",
        "8",
        "--beta",
        "-2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let crossings = v["disk_crossings"].as_array().unwrap();
    assert_eq!(crossings.len(), 1, "{crossings:?}");
    let r = crossings[0]["radius"].as_f64().unwrap();
    let g = crossings[0]["redshift"].as_f64().unwrap();
    let lambda = -8.0 * 80f64.to_radians().sin();
    let expected = (1.0 - 3.0 / r).sqrt() / (1.0 - lambda * r.powf(-1.5));
    assert!(
        (g - expected).abs() < 1e-5,
        "g = {g}, analytic {expected} at r = {r}"
    );
}

/// Waits until the checkpoint holds at least one tile (its header is 28 bytes).
fn wait_for_tiles(checkpoint: &std::path::Path) {
    for _ in 0..600 {
        if std::fs::metadata(checkpoint)
            .map(|m| m.len() > 28 + 1000)
            .unwrap_or(false)
        {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("no tile reached {}", checkpoint.display());
}

const LONG: [&str; 8] = [
    "render",
    "kerr-6000k",
    "--width",
    "160",
    "--height",
    "96",
    "--spp",
    "9",
];

/// The arguments of `LONG` rendered quietly into `out`.
fn long_render(out: &std::path::Path) -> Vec<&str> {
    let mut args = LONG.to_vec();
    args.extend(["-q", "-o", out.to_str().unwrap()]);
    args
}

/// Renders the uninterrupted reference of `LONG` into `dir`; returns its path, the path
/// the interrupted render writes, and that render's checkpoint.
fn reference_render(
    dir: &std::path::Path,
) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let reference = dir.join("ref.png");
    assert!(gargantua(&long_render(&reference)).status.success());
    (
        reference,
        dir.join("out.png"),
        dir.join("out.png.checkpoint"),
    )
}

#[test]
fn a_render_killed_with_sigkill_resumes_to_the_identical_image() {
    let dir = fresh_dir("cli", "kill9");
    let (reference, out, checkpoint) = reference_render(&dir);
    let mut args = long_render(&out);
    let mut child = spawn(&args);
    wait_for_tiles(&checkpoint);
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    let _ = child.wait();
    assert!(!out.exists(), "no partial output after kill -9");
    assert!(checkpoint.exists());

    // Without --resume the checkpoint is not thrown away silently.
    let o = gargantua(&args);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("--resume"));

    args.push("--resume");
    let o = gargantua(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&reference).unwrap(),
        "resumed image differs"
    );
    assert!(
        !checkpoint.exists(),
        "checkpoint removed after a finished render"
    );
}

#[test]
fn ctrl_c_stops_cleanly_and_keeps_the_work_for_resume() {
    let dir = fresh_dir("cli", "sigint");
    let (reference, out, checkpoint) = reference_render(&dir);
    let mut args = long_render(&out);
    let child = spawn(&args);
    wait_for_tiles(&checkpoint);
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    assert_exit(&o, 130);
    assert!(stderr(&o).contains("--resume"));
    assert!(checkpoint.exists() && !out.exists());
    args.push("--resume");
    assert!(gargantua(&args).status.success());
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&reference).unwrap()
    );
}

#[test]
fn killing_a_render_at_any_moment_never_clobbers_the_existing_output() {
    let dir = fresh_dir("cli", "clobber");
    let out = dir.join("keep.png");
    // An earlier, complete picture of another scene.
    let o = gargantua_sized("render", &["luminet", "-q"], (64, 36), &out);
    assert!(o.status.success());
    let old = std::fs::read(&out).unwrap();
    let checkpoint = dir.join("keep.png.checkpoint");
    // Kill a new render at spread-out moments, the last ones around the final write.
    for delay_ms in [50u64, 200, 400, 600, 700, 750, 800, 850, 900, 1000] {
        let _ = std::fs::remove_file(&checkpoint);
        let mut child = spawn(&[
            "render",
            "kerr-6000k",
            "--width",
            "200",
            "--height",
            "112",
            "--spp",
            "1",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        let now = std::fs::read(&out).unwrap();
        if now != old {
            // The rename happened: it must be the complete new picture.
            let img = image::load_from_memory(&now).expect("a complete PNG");
            assert_eq!((img.width(), img.height()), (200, 112));
        }
    }
    let _ = std::fs::remove_file(&checkpoint);
}
