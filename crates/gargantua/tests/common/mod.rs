//! What every end-to-end test of the binary needs: running it from the workspace root,
//! its output, fresh temporary directories, whether a GPU is there, and EXR channels
//! read with the `exr` crate alone (independently of the renderer's writer).
#![allow(dead_code)] // each test binary uses its own part

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// The workspace root, where the tests run the binary (scene paths are relative to it).
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The command, from the workspace root, without the shard variables of a batch system
/// (`gargantua animate` reads them) that the test's own environment may hold.
pub fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gargantua"));
    c.args(args).current_dir(root());
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
        "GARGANTUA_SHARD_COUNT",
    ] {
        c.env_remove(k);
    }
    c
}

/// Runs the binary with extra environment variables.
pub fn gargantua_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = command(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run gargantua")
}

pub fn gargantua(args: &[&str]) -> Output {
    gargantua_env(args, &[])
}

/// `gargantua COMMAND ARGS… --width W --height H -o OUT` (render or animate) with extra
/// environment variables: a picture of the given size.
pub fn gargantua_sized_env(
    command: &str,
    args: &[&str],
    (width, height): (u32, u32),
    out: impl AsRef<Path>,
    env: &[(&str, &str)],
) -> Output {
    let (width, height, out) = (width.to_string(), height.to_string(), s(out.as_ref()));
    let mut all = vec![command];
    all.extend(args);
    all.extend(["--width", &width, "--height", &height, "-o", &out]);
    gargantua_env(&all, env)
}

/// `gargantua COMMAND ARGS… --width W --height H -o OUT`: a picture of the given size.
pub fn gargantua_sized(
    command: &str,
    args: &[&str],
    size: (u32, u32),
    out: impl AsRef<Path>,
) -> Output {
    gargantua_sized_env(command, args, size, out, &[])
}

/// `gargantua animate SCENE -o OUT EXTRA…` with extra environment variables, which must
/// succeed.
pub fn animate_ok_env(scene: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let (scene, out) = (s(scene), s(out));
    let mut args = vec!["animate", &scene, "-o", &out];
    args.extend(extra);
    let o = gargantua_env(&args, env);
    assert_success(&o);
    o
}

/// `gargantua animate SCENE -o OUT EXTRA…`, which must succeed.
pub fn animate_ok(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    animate_ok_env(scene, out, extra, &[])
}

/// `gargantua scene SCENE --frame K`, which must succeed: frame k's still scene.
pub fn frame_scene(scene: &Path, k: usize) -> String {
    run_ok(&["scene", &s(scene), "--frame", &k.to_string()])
}

/// The binary started in the background (from the workspace root), its stdout
/// discarded and its stderr piped.
pub fn spawn(args: &[&str]) -> Child {
    command(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn gargantua")
}

/// Sends SIGINT (what Ctrl-C sends) to `child`.
pub fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Whether the command runs and exits with 0, its output discarded: is a tool there?
pub fn succeeds(c: &mut Command) -> bool {
    c.stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Whether any of these environment variables is set to 1 (as CI sets the REQUIRE ones).
pub fn any_set_to_1(vars: &[&str]) -> bool {
    vars.iter().any(|v| std::env::var(v).as_deref() == Ok("1"))
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Panics with the exit code and stderr unless the run succeeded.
pub fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
}

/// Panics with stderr unless the run exited with `code`.
pub fn assert_exit(o: &Output, code: i32) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
}

/// Runs the binary, asserts success, returns stdout.
pub fn run_ok(args: &[&str]) -> String {
    let o = gargantua(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

/// A test's own directory, removed when it goes out of scope at the end of a test that
/// passes, and kept (to look at what the test wrote) when the test fails.
pub struct TestDir(PathBuf);

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// An empty directory of this test process: `gargantua-{suite}-{name}-{pid}`.
pub fn fresh_dir(suite: &str, name: &str) -> TestDir {
    let d = std::env::temp_dir().join(format!("gargantua-{suite}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TestDir(d)
}

pub fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Whether a GPU adapter exists (fails instead when GARGANTUA_REQUIRE_GPU=1).
pub fn have_gpu() -> bool {
    match gpu::Gpu::new() {
        Ok(_) => true,
        Err(e) => {
            if std::env::var("GARGANTUA_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("GARGANTUA_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED (no GPU adapter): {e}");
            false
        }
    }
}

/// One channel of an EXR file's first layer, by name, as f32 (row-major, top row first).
pub fn exr_channel(path: &Path, name: &str) -> Vec<f32> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let list = image.layer_data.channel_data.list;
    let names: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
    let i = names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no {name} channel in {names:?}"));
    list[i].sample_data.values_as_f32().collect()
}

/// Linear RGB of an EXR frame.
pub fn exr_rgb(path: &Path) -> Vec<[f32; 3]> {
    let (r, g, b) = (
        exr_channel(path, "R"),
        exr_channel(path, "G"),
        exr_channel(path, "B"),
    );
    (0..r.len()).map(|i| [r[i], g[i], b[i]]).collect()
}

/// `[[animation.keys]]` tables of `key` at the (time, value) points.
pub fn keys(key: &str, points: &[(f64, f64)]) -> String {
    points
        .iter()
        .map(|(t, v)| format!("[[animation.keys]]\nkey = \"{key}\"\ntime = {t}\nvalue = {v}\n"))
        .collect()
}

/// `gargantua COMMAND INPUT -o OUTPUT --quiet` (render or animate), which must succeed.
pub fn run_quietly(command: &str, input: &Path, output: &Path) {
    assert_success(&gargantua(&[
        command,
        &s(input),
        "-o",
        &s(output),
        "--quiet",
    ]));
}
