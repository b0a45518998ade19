//! End-to-end tests of the `gargantua` binary: output format and exit codes.

use std::process::{Command, Output};

fn gargantua(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gargantua"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("run gargantua")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn trace_prints_the_report_as_json() {
    let o = gargantua(&["trace", "--set", "spacetime.kind=kerr", "--set", "spacetime.spin=0.9", "--alpha", "3", "--beta", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["fate"], "horizon");
    for key in ["steps", "final_position", "min_radius", "hamiltonian", "conserved"] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    for key in ["x", "y", "z", "r", "theta", "phi"] {
        assert!(v["final_position"][key].is_number(), "final_position.{key}");
    }
    for q in ["energy", "angular_momentum", "carter"] {
        assert!(v["conserved"][q]["relative_drift"].as_f64().unwrap() < 1e-6, "{q}");
    }
    assert_eq!(v["conserved"]["angular_momentum"]["start"], -3.0, "λ = −α sin i");

    let o = gargantua(&["trace", "--set", "spacetime.kind=schwarzschild", "--alpha", "-10", "--beta", "0", "--path"]);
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
        (vec!["trace", "--set", "spacetime.kind=kerrr"], "did you mean `kerr`"),
        (vec!["trace", "--set", "camera.inclination=-5"], "camera.inclination"),
        (vec!["trace", "--set", "camera.distance=1"], "inside the outer horizon"),
        (vec!["trace", "--set", "spacetime.spin"], "KEY=VALUE"),
        (vec!["trace", "--alpha", "nan"], "finite"),
        (vec!["trace", "no-such-scene.toml"], "cannot read scene file"),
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
    assert!(text.contains("trace") && text.contains("geodesics"), "{text}");
}
