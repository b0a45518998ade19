//! Scene parsing, validation and the custom-metric example.

use scene::Scene;
use spacetime::launch::screen_ray;
use spacetime::linalg::angle_between;
use spacetime::{trace, Fate, NullObserver, TraceOptions};

fn example(name: &str) -> String {
    let path = format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn load(text: &str, overrides: &[&str]) -> Result<Scene, scene::SceneError> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_with_overrides(text, "test", &o)
}

#[test]
fn typed_in_schwarzschild_traces_the_same_rays_as_the_built_in_one() {
    let custom = load(&example("custom-schwarzschild.toml"), &[]).unwrap();
    let builtin = load(
        "",
        &["spacetime.kind=schwarzschild", "camera.distance=1000"],
    )
    .unwrap();
    let (st_c, st_b) = (
        custom.build_spacetime().unwrap(),
        builtin.build_spacetime().unwrap(),
    );
    assert!(
        (st_c.horizons()[0] - 2.0).abs() < 1e-9,
        "horizon found at g^rr = 0"
    );
    let pc = st_c.photon_orbit(spacetime::Direction::Prograde).unwrap();
    assert!(
        (pc - 3.0).abs() < 1e-7,
        "photon sphere of the typed-in metric: {pc}"
    );
    let isco = st_c.isco(spacetime::Direction::Prograde).unwrap();
    assert!(
        (isco - 6.0).abs() < 1e-5,
        "ISCO of the typed-in metric: {isco}"
    );
    let opts = TraceOptions {
        tolerance: 1e-12,
        ..Default::default()
    };
    let cam = custom.camera_placement();
    let mut compared = 0;
    for (alpha, beta) in [
        (6.0, 0.0),
        (0.0, 7.5),
        (-9.0, 4.0),
        (15.0, -12.0),
        (5.6, 1.0),
        (30.0, 2.0),
    ] {
        let rc = trace(
            &st_c,
            screen_ray(&st_c, &cam, alpha, beta).unwrap(),
            &opts,
            &mut NullObserver,
        );
        let rb = trace(
            &st_b,
            screen_ray(&st_b, &cam, alpha, beta).unwrap(),
            &opts,
            &mut NullObserver,
        );
        match (&rc.fate, &rb.fate) {
            (Fate::Escaped { direction: dc, .. }, Fate::Escaped { direction: db, .. }) => {
                let angle = angle_between(dc, db);
                assert!(
                    angle < 1e-8,
                    "α = {alpha}, β = {beta}: directions differ by {angle:e} rad"
                );
                compared += 1;
            }
            (a, b) => panic!("α = {alpha}, β = {beta}: fates {a:?} vs {b:?}"),
        }
    }
    assert_eq!(compared, 6);
    // And a captured ray is captured by both.
    let rc = trace(
        &st_c,
        screen_ray(&st_c, &cam, 3.0, 0.0).unwrap(),
        &opts,
        &mut NullObserver,
    );
    assert_eq!(rc.fate, Fate::Horizon);
}

#[test]
fn malformed_expression_points_at_the_position() {
    let err = load(
        &example("custom-schwarzschild.toml"),
        &["spacetime.custom.metric.r_r=1/(1 - 2*M/rr)"],
    )
    .unwrap_err();
    let text = err.to_string();
    assert_eq!(err.key, "spacetime.custom.metric.r_r");
    assert!(text.contains('^'), "{text}");
    assert!(text.contains("did you mean `r`"), "{text}");
    let caret_line = text.lines().find(|l| l.trim() == "^").expect("caret line");
    let expr_line = text
        .lines()
        .find(|l| l.contains("1/(1 - 2*M/rr)"))
        .expect("expression line");
    let col = expr_line.find("rr").unwrap();
    assert_eq!(caret_line.find('^').unwrap(), col, "{text}");
}

#[test]
fn unknown_keys_name_the_full_path_with_a_suggestion() {
    let err = load("", &["spacetime.spinn=0.5"]).unwrap_err();
    assert_eq!(err.key, "spacetime.spinn");
    assert!(
        err.message.contains("did you mean `spacetime.spin`"),
        "{err}"
    );
    let err = load("[camera]\ninclinaton = 3\n", &[]).unwrap_err();
    assert!(
        err.to_string().contains("camera.inclinaton")
            && err.to_string().contains("camera.inclination"),
        "{err}"
    );
    let err = load("", &["spacetime.kind=ker"]).unwrap_err();
    assert!(err.to_string().contains("did you mean `kerr`"), "{err}");
    let err = load("[cam]\n", &[]).unwrap_err();
    assert!(err.to_string().contains("did you mean `camera`"), "{err}");
}

#[test]
fn syntax_errors_give_line_and_column() {
    let err = load("[spacetime]\nkind = \"kerr\"\nspin = 0.9.1\n", &[]).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("line 3"), "{text}");
    assert!(text.contains("column"), "{text}");
}

#[test]
fn values_are_validated_with_what_is_allowed() {
    for (set, key, needle) in [
        (
            "camera.inclination=190",
            "camera.inclination",
            "between 0 and 180",
        ),
        ("camera.distance=nan", "camera.distance", "finite"),
        (
            "camera.distance=1.2",
            "camera.distance",
            "inside the outer horizon at r = 1.435890",
        ),
        ("spacetime.spin=inf", "spacetime.spin", "finite"),
        (
            "integrator.tolerance=0.5",
            "integrator.tolerance",
            "between 1e-14 and 1e-3",
        ),
        ("spacetime.charge=0.3", "spacetime.charge", "does not apply"),
        ("spacetime.mass=0", "spacetime.mass", "must not be 0"),
    ] {
        let err = load("", &[set]).unwrap_err();
        assert_eq!(err.key, key, "{set}: {err}");
        assert!(err.to_string().contains(needle), "{set}: {err}");
    }
    let err = load(
        "",
        &["spacetime.kind=ellis-wormhole", "spacetime.throat=-1"],
    )
    .unwrap_err();
    assert_eq!(err.key, "spacetime.throat");
    // Allowed on purpose: negative mass, |a| > M.
    load("", &["spacetime.mass=-1"]).unwrap();
    load("", &["spacetime.spin=1.5"]).unwrap();
}

#[test]
fn resolved_scene_round_trips() {
    let s = load(
        &example("custom-schwarzschild.toml"),
        &["camera.azimuth=30"],
    )
    .unwrap();
    let again = load(&s.to_toml(), &[]).unwrap();
    assert_eq!(s, again);
}

#[test]
fn observer_keys_are_checked_and_errors_name_the_key_and_the_allowed_range() {
    let kerr = [
        "spacetime.kind=kerr",
        "spacetime.spin=0.9",
        "camera.inclination=90",
    ];
    let with = |extra: &[&str]| {
        let mut all: Vec<&str> = kerr.to_vec();
        all.extend_from_slice(extra);
        load("", &all)
    };
    // Inside the prograde photon orbit (1.557855): no circular orbit, and the message
    // gives the allowed range.
    let e = with(&["camera.observer=orbit", "camera.distance=1.5"]).unwrap_err();
    assert_eq!(e.key, "camera.distance");
    assert!(e.message.contains("1.557855"), "{}", e.message);
    let e = with(&[
        "camera.observer=orbit",
        "camera.orbit=retrograde",
        "camera.distance=3.5",
    ])
    .unwrap_err();
    assert!(e.message.contains("3.910268"), "{}", e.message);
    assert!(with(&["camera.observer=orbit", "camera.distance=10"]).is_ok());
    let e = load("", &["camera.observer=orbit", "camera.inclination=60"]).unwrap_err();
    assert_eq!(e.key, "camera.inclination");
    // Keys of another observer.
    let e = with(&["camera.orbit=prograde"]).unwrap_err();
    assert_eq!(e.key, "camera.orbit");
    let e = with(&["camera.proper_time=3"]).unwrap_err();
    assert_eq!(e.key, "camera.proper_time");
    // Static cameras may not be inside the horizon; falling ones may, down to r−.
    let e = with(&["camera.distance=1.2"]).unwrap_err();
    assert!(
        e.message.contains("1.435890") && e.message.contains("free_fall"),
        "{}",
        e.message
    );
    assert!(with(&["camera.observer=free_fall", "camera.distance=1.2"]).is_ok());
    let e = with(&["camera.observer=free_fall", "camera.distance=0.5"]).unwrap_err();
    assert!(e.message.contains("inner"), "{}", e.message);
    let e = with(&[
        "camera.observer=free_fall",
        "camera.distance=30",
        "camera.proper_time=80",
    ])
    .unwrap_err();
    assert_eq!(e.key, "camera.proper_time");
    assert!(e.message.contains("allowed 0 ≤ τ <"), "{}", e.message);
    // Velocities.
    let e = with(&["camera.observer=velocity", "camera.velocity=[0.8, 0.7, 0]"]).unwrap_err();
    assert_eq!(e.key, "camera.velocity");
    let e = with(&["camera.observer=velocity"]).unwrap_err();
    assert_eq!(e.key, "camera.velocity");
    let e = with(&[
        "camera.observer=velocity",
        "camera.four_velocity=[1, 2, 0, 0]",
    ])
    .unwrap_err();
    assert_eq!(e.key, "camera.four_velocity");
    assert!(e.message.contains("timelike"), "{}", e.message);
    let e = with(&[
        "camera.observer=velocity",
        "camera.velocity=[0, 0, 0.5]",
        "camera.distance=1.8",
    ])
    .unwrap_err();
    assert!(e.message.contains("ZAMO"), "{}", e.message);
    assert!(with(&[
        "camera.observer=velocity",
        "camera.velocity=[0, 0, 0.5]",
        "camera.velocity_frame=zamo",
        "camera.distance=1.8"
    ])
    .is_ok());
    let e = load("", &["camera.observer=drifting"]).unwrap_err();
    assert!(e.message.contains("free_fall"), "{}", e.message);
    // The resolved scene reads back identically.
    let s = with(&[
        "camera.observer=free_fall",
        "camera.distance=30",
        "camera.proper_time=10",
    ])
    .unwrap();
    assert_eq!(load(&s.to_toml(), &[]).unwrap(), s);
}
