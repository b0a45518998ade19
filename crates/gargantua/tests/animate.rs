//! End-to-end tests of `gargantua animate`: frames equal stills, the ray cache equals
//! the full render, shards and resume make exactly the frames of one plain run, bad
//! keyframes are rejected, and the GIF/APNG/MP4 writers produce playable files.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A Kerr a = 0.9 animation seen from `camera` (the keys of its [camera] table), then
/// `rest` (the image size and the further tables). It samples uniformly: the ray cache
/// samples image.spp uniformly, and the full renders compared with it must too.
fn kerr_animation(camera: &str, rest: &str) -> String {
    format!("[spacetime]\nkind = \"kerr\"\nspin = 0.9\n[camera]\n{camera}\n[image]\nadaptive = false\n{rest}")
}

/// The camera of the orbit, the turning disk and the circling camera (before it moves).
const CAMERA: &str = "distance = 40\ninclination = 80\nfov = 30";

/// A small orbit: the camera moves (full render per frame) while the disk turns.
fn orbit() -> String {
    let azimuth = keys("camera.azimuth", &[(0.0, 0.0), (6.0, 90.0)]).replacen(
        "value = 0\n",
        "value = 0\ninterpolation = \"smooth\"\n",
        1,
    );
    let inclination = keys("camera.inclination", &[(2.0, 80.0), (4.0, 70.0)]);
    kerr_animation(
        CAMERA,
        &format!("width = 48\nheight = 27\n[disk.noise]\noctaves = 3\n[animation]\nfps = 4\nframes = 3\nspeed = 8\n{azimuth}{inclination}"),
    )
}

/// A fixed camera with only shading-only keys changing: the cached path.
fn turning() -> String {
    let temperature = keys("disk.temperature", &[(0.0, 6000.0), (7.0, 8000.0)]);
    kerr_animation(CAMERA, &format!("{TURNING_REST}{temperature}"))
}

/// The turning scene's image, disk and sky, and its animation up to the keys.
const TURNING_REST: &str = "width = 64\nheight = 36\n[disk]\nopacity = 3\n[sky]\nkind = \"stars\"\nbrightness = 5\n[animation]\nfps = 2\nframes = 3\nspeed = 7\n";

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The orbit animated quietly into `pattern` in a fresh directory `name`: the directory,
/// the scene file and the frames' pattern.
fn animated_orbit(name: &str, pattern: &str) -> (TestDir, PathBuf, PathBuf) {
    let d = fresh_dir("animate", name);
    let scene = write_scene(&d, "orbit.toml", &orbit());
    let pattern = d.join(pattern);
    run_quietly("animate", &scene, &pattern);
    (d, scene, pattern)
}

/// Frame `k` of the EXR frames in the folder `folder` of `d`, as linear RGB.
fn exr_frame(d: &Path, folder: &str, k: usize) -> Vec<[f32; 3]> {
    exr_rgb(&d.join(format!("{folder}/{k}.exr")))
}

/// |a − b| channel by channel.
fn abs_diffs<'a>(a: &'a [[f32; 3]], b: &'a [[f32; 3]]) -> impl Iterator<Item = f64> + 'a {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
}

/// The mean channel value of the reference `b` and the mean |a − b| over all channels.
fn mean_and_mean_abs_diff(a: &[[f32; 3]], b: &[[f32; 3]]) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "frames of different sizes");
    let n = (3 * b.len()) as f64;
    let mean = b.iter().flatten().map(|v| *v as f64).sum::<f64>() / n;
    (mean, abs_diffs(a, b).sum::<f64>() / n)
}

/// Animates `scene` into `c/%d.exr` of `d` with the ray cache (`--cache on`, then
/// `cache`) and into `u/%d.exr` with every frame rendered in full; returns the cached
/// run's stderr.
fn cached_and_full(d: &Path, scene: &Path, cache: &[&str]) -> String {
    let cached = animate_ok(
        scene,
        &d.join("c/%d.exr"),
        &[&["--cache", "on"], cache].concat(),
    );
    animate_ok(scene, &d.join("u/%d.exr"), &["--cache", "off", "--quiet"]);
    stderr(&cached)
}

/// Frames 0 to 2 in the folder `folder` of `d` against the full renders in `u/`: the
/// mean |difference| of each is below `tolerance` of the full frame's mean (positive).
fn assert_near_the_full_render(d: &Path, folder: &str, tolerance: f64, label: &str) {
    for k in 0..3 {
        let (a, b) = (exr_frame(d, folder, k), exr_frame(d, "u", k));
        let (mean, diff) = mean_and_mean_abs_diff(&a, &b);
        println!(
            "{label}, frame {k}: mean |diff| {:.2e} of the mean",
            diff / mean
        );
        assert!(mean > 0.0);
        assert!(diff < tolerance * mean, "frame {k}: {diff} vs mean {mean}");
    }
}

#[test]
fn frame_k_equals_a_still_render_at_the_same_time() {
    let (d, scene, _) = animated_orbit("stills", "f/%02d.png");
    for k in 0..3 {
        let text = frame_scene(&scene, k);
        assert!(!text.contains("[animation]"), "a frame is a still");
        let still_scene = write_scene(&d, &format!("still{k}.toml"), &text);
        let still = d.join(format!("still{k}.png"));
        run_quietly("render", &still_scene, &still);
        let a = std::fs::read(d.join(format!("f/{k:02}.png"))).unwrap();
        let b = std::fs::read(&still).unwrap();
        assert!(a == b, "frame {k} differs from the still render");
    }
    // The keyed values really are interpolated: frame 1 is at t = 2 M (azimuth 15°·smooth).
    let v: toml::Table = frame_scene(&scene, 1).parse().unwrap();
    assert_eq!(v["time"]["t"].as_float(), Some(2.0));
    let az = v["camera"]["azimuth"].as_float().unwrap();
    // Smooth (PCHIP, zero end slopes, two keys = smoothstep): 90·(3s² − 2s³), s = 1/3.
    let s3 = 1.0 / 3.0f64;
    assert!(
        (az - 90.0 * (3.0 * s3 * s3 - 2.0 * s3 * s3 * s3)).abs() < 1e-12,
        "{az}"
    );
    assert_eq!(v["camera"]["inclination"].as_float(), Some(80.0));
}

#[test]
fn cached_reshade_equals_the_full_render() {
    let d = fresh_dir("animate", "cache");
    let scene = write_scene(&d, "turning.toml", &turning());
    assert!(cached_and_full(&d, &scene, &[]).contains("ray cache"));
    // Every sample kept: only f32 rounding of the cached values and the f32 noise remain.
    let exact = d.join("e/%d.exr");
    animate_ok(
        &scene,
        &exact,
        &["--cache", "on", "--cache-tolerance", "0", "--quiet"],
    );
    assert_near_the_full_render(&d, "e", 1e-5, "every sample kept");
    let mut previous: Option<Vec<[f32; 3]>> = None;
    for k in 0..3 {
        let (a, b) = (exr_frame(&d, "c", k), exr_frame(&d, "u", k));
        assert_eq!(a.len(), 64 * 36);
        let (mean, diff) = mean_and_mean_abs_diff(&a, &b);
        let max = abs_diffs(&a, &b).fold(0.0, f64::max);
        println!("frame {k}: mean {mean:.4e}, mean |diff| {diff:.3e} ({:.2e} of the mean), max {max:.3e}", diff / mean);
        assert!(mean > 0.0);
        assert!(
            diff < 0.005 * mean,
            "frame {k}: mean |diff| {diff} vs mean {mean}"
        );
        assert!(a.iter().flatten().all(|v| v.is_finite()));
        // The disk does change between frames (turning and heating up).
        if let Some(p) = &previous {
            let change = abs_diffs(p, &a).sum::<f64>() / (3 * a.len()) as f64;
            assert!(
                change > 0.02 * mean,
                "frame {k} barely differs from frame {}",
                k - 1
            );
        }
        previous = Some(a);
    }
}

#[test]
fn sharded_runs_together_make_exactly_the_frames_of_one_run() {
    let d = fresh_dir("animate", "shards");
    let mut scene_text = turning().replace("frames = 3", "frames = 5");
    scene_text = scene_text.replace("width = 64\nheight = 36", "width = 32\nheight = 18");
    let scene = write_scene(&d, "turning.toml", &scene_text);
    let whole = d.join("whole/%03d.png");
    run_quietly("animate", &scene, &whole);
    let parts = d.join("parts/%03d.png");
    // Shard 0 of 3 from the flag, 1 from SLURM (array 1-3), 2 from a Kubernetes index.
    animate_ok(&scene, &parts, &["--quiet", "--shard", "0/3"]);
    let mine: Vec<bool> = (0..5)
        .map(|k| d.join(format!("parts/{k:03}.png")).exists())
        .collect();
    assert_eq!(
        mine,
        [true, false, false, true, false],
        "shard 0/3 renders 0 and 3"
    );
    animate_ok_env(
        &scene,
        &parts,
        &["--quiet"],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
    );
    assert!(d.join("parts/001.png").exists() && d.join("parts/004.png").exists());
    assert!(!d.join("parts/002.png").exists());
    animate_ok_env(
        &scene,
        &parts,
        &["--quiet"],
        &[
            ("JOB_COMPLETION_INDEX", "2"),
            ("GARGANTUA_SHARD_COUNT", "3"),
        ],
    );
    for k in 0..5 {
        let a = std::fs::read(d.join(format!("whole/{k:03}.png"))).unwrap();
        let b = std::fs::read(d.join(format!("parts/{k:03}.png"))).unwrap();
        assert!(a == b, "frame {k} of the shards differs");
    }
    // An index without a count, and a shard that does not exist, are input errors.
    let o = gargantua_env(
        &["animate", &s(&scene), "-o", &s(&parts)],
        &[("JOB_COMPLETION_INDEX", "1")],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("GARGANTUA_SHARD_COUNT"));
    let o = gargantua(&["animate", &s(&scene), "-o", &s(&parts), "--shard", "3/3"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_rerun_skips_complete_frames_and_redoes_missing_ones() {
    let (d, scene, pattern) = animated_orbit("resume", "f/%d.png");
    let frame2 = std::fs::read(d.join("f/2.png")).unwrap();
    // A frame from an earlier run stays untouched: mark it and check the mark survives.
    let f1 = d.join("f/1.png");
    let mut marked = std::fs::read(&f1).unwrap();
    let original1 = marked.clone();
    marked.extend_from_slice(b"kept");
    std::fs::write(&f1, &marked).unwrap();
    std::fs::remove_file(d.join("f/2.png")).unwrap();
    let err = stderr(&animate_ok(&scene, &pattern, &[]));
    assert!(
        err.contains("rendered 1 frame(s) of 3 (2 already complete"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&f1).unwrap(),
        marked,
        "complete frame 1 was rendered again"
    );
    assert_eq!(std::fs::read(d.join("f/2.png")).unwrap(), frame2);
    std::fs::write(&f1, &original1).unwrap();
    // Another scene into the same frames is refused instead of mixing frames.
    let other = write_scene(
        &d,
        "other.toml",
        &orbit().replace("distance = 40", "distance = 45"),
    );
    let o = gargantua(&["animate", &s(&other), "-o", &s(&pattern)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another scene"));
}

#[test]
fn bad_keyframes_exit_with_code_2_and_name_the_key() {
    let d = fresh_dir("animate", "bad");
    let key = |k: &str, t: &str, v: &str| {
        format!("[[animation.keys]]\nkey = \"{k}\"\ntime = {t}\nvalue = {v}\n")
    };
    let head = "[image]\nwidth = 16\nheight = 9\n[animation]\nframes = 2\n";
    for (body, needles) in [
        (
            key("camera.azimut", "0", "1"),
            vec!["camera.azimut", "did you mean `camera.azimuth`"],
        ),
        (
            key("spacetime.kind", "0", "1"),
            vec!["spacetime.kind", "not a numeric key"],
        ),
        (
            key("camera.azimuth", "1", "0") + &key("camera.azimuth", "1", "5"),
            vec!["camera.azimuth", "increasing times"],
        ),
        (
            key("camera.azimuth", "0", "nan"),
            vec!["camera.azimuth", "finite"],
        ),
        (key("time.t", "0", "1"), vec!["time.t", "clock"]),
        (
            key("camera.inclination", "0", "90") + &key("camera.inclination", "0.02", "200"),
            vec!["camera.inclination", "frame 1"],
        ),
        (
            key("camera.azimuth", "0", "1")
                .replace("value = 1", "value = 1\ninterpolation = \"smoth\""),
            vec!["smooth"],
        ),
    ] {
        let scene = write_scene(&d, "bad.toml", &format!("{head}{body}"));
        let out = d.join("out/%d.png");
        let o = gargantua(&["animate", &s(&scene), "-o", &s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{body}: {err}");
        for n in needles {
            assert!(err.contains(n), "{body}: `{n}` not in: {err}");
        }
        assert!(!d.join("out/0.png").exists(), "no frame is written");
    }
    let scene = write_scene(&d, "ok.toml", head);
    for (args, needle) in [
        (vec!["-o", "x.png"], ".apng"),
        (vec!["-o", "x/%d%d.png"], "exactly one"),
        (vec!["-o", "x.avi"], "unknown animation format"),
        (vec!["-o", "x/%d.png", "--shard", "2"], "K/N"),
    ] {
        let scene_arg = s(&scene);
        let mut a = vec!["animate", scene_arg.as_str()];
        a.extend(args);
        let o = gargantua(&a);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains(needle), "{needle}");
    }
}

#[test]
fn gif_apng_and_video_outputs() {
    let d = fresh_dir("animate", "containers");
    let text = turning().replace("width = 64\nheight = 36", "width = 33\nheight = 19");
    let scene = write_scene(&d, "turning.toml", &text);
    let gif_path = d.join("a.gif");
    run_quietly("animate", &scene, &gif_path);
    assert!(
        !d.join("a.gif.frames").exists(),
        "the frame folder is removed"
    );
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let mut frames = 0;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (33, 19));
        assert_eq!(f.delay, 50, "2 fps = 50 centiseconds");
        frames += 1;
    }
    assert_eq!(frames, 3);

    let apng = d.join("a.apng");
    run_quietly("animate", &scene, &apng);
    let reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&apng).unwrap()))
        .read_info()
        .unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), (33, 19));
    assert_eq!(info.animation_control.map(|a| a.num_frames), Some(3));

    // Sharded into a video: frames wait in a.mp4.frames/ until --assemble.
    let mp4 = d.join("a.mp4");
    let have_ffmpeg = Command::new("ffmpeg").arg("-version").output().is_ok();
    for k in 0..2 {
        animate_ok(&scene, &mp4, &["--quiet", "--shard", &format!("{k}/2")]);
    }
    assert!(!mp4.exists());
    assert!(d.join("a.mp4.frames/000002.png").exists());
    // Without ffmpeg on the PATH the message says so and the frames stay.
    let o = gargantua_env(
        &["animate", &s(&scene), "-o", &s(&mp4), "--assemble"],
        &[("PATH", &s(&d.join("no-such-dir")))],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("ffmpeg was not found"));
    assert!(d.join("a.mp4.frames/000000.png").exists());
    if !have_ffmpeg {
        eprintln!("SKIPPED: the MP4 part of this test (ffmpeg is not on the PATH)");
        return;
    }
    animate_ok(&scene, &mp4, &["--assemble", "--quiet"]);
    let bytes = std::fs::read(&mp4).unwrap();
    assert_eq!(&bytes[4..8], b"ftyp", "an MP4 file");
    assert!(!d.join("a.mp4.frames").exists());
}

#[test]
fn scene_prints_the_animation_and_it_round_trips() {
    let text = run_ok(&["scene", "orbit"]);
    assert!(text.contains("[animation]") && text.contains("[[animation.keys]]"));
    let d = fresh_dir("animate", "roundtrip");
    let p = write_scene(&d, "resolved.toml", &text);
    assert_eq!(run_ok(&["scene", &s(&p)]), text);
    // The presets render as stills too.
    for preset in ["orbit", "fly-in", "disk-turning"] {
        let out = d.join(format!("{preset}.png"));
        assert_success(&gargantua_sized(
            "render",
            &[preset, "--quiet"],
            (32, 18),
            &out,
        ));
    }
}

/// A camera moving at half the speed of light (moving observer: boosted frame, Doppler-shifted stars) watching
/// the disk turn, with light-travel time (on by default in animations).
fn ship() -> String {
    kerr_animation(
        "distance = 20\ninclination = 80\nfov = 40\nobserver = \"velocity\"\nvelocity = [-0.2, 0.0, 0.5]",
        "width = 48\nheight = 27\n[disk]\nopacity = 2\n[disk.noise]\noctaves = 3\n[effects]\nbeaming = true\ncolor_shift = true\n[sky]\nkind = \"stars\"\nbrightness = 5\n[animation]\nfps = 2\nframes = 3\nspeed = 20\n",
    )
}

#[test]
fn cached_reshade_follows_a_moving_camera_and_light_travel_time() {
    let d = fresh_dir("animate", "ship");
    let scene = write_scene(&d, "ship.toml", &ship());
    // Frame 1's still has light-travel time on, as the animation's frames do.
    assert!(frame_scene(&scene, 1).contains("light_travel_time = true"));
    cached_and_full(&d, &scene, &["--cache-tolerance", "0", "--quiet"]);
    assert_near_the_full_render(&d, "c", 1e-4, "ship");
}

/// On the GPU back end (shaders compiled once, each frame's scene uploaded into them)
/// frame k is byte for byte the still `render --backend gpu` of `scene --frame k`: for
/// a moving camera and for a fixed one (which on the CPU would take the ray cache).
#[test]
fn gpu_frames_equal_gpu_stills() {
    if !have_gpu() {
        return;
    }
    let dir = fresh_dir("animate", "gpu");
    for (name, text, frames) in [("orbit", orbit(), [1, 2]), ("turning", turning(), [0, 2])] {
        let scene = write_scene(&dir, &format!("{name}.toml"), &text);
        let pattern = dir.join(format!("{name}/%04d.png"));
        let err = stderr(&animate_ok(&scene, &pattern, &["--backend", "gpu"]));
        assert!(err.contains("on the GPU"), "{err}");
        assert!(
            !err.contains("ray cache"),
            "the GPU path must not use the CPU's ray cache: {err}"
        );
        for k in frames {
            let still = write_scene(&dir, &format!("{name}-{k}.toml"), &frame_scene(&scene, k));
            let png = dir.join(format!("{name}-{k}.png"));
            run_ok(&[
                "render",
                &s(&still),
                "--backend",
                "gpu",
                "-q",
                "-o",
                &s(&png),
            ]);
            let frame = dir.join(format!("{name}/{k:04}.png"));
            assert!(
                std::fs::read(&frame).unwrap() == std::fs::read(&png).unwrap(),
                "{name}: frame {k} on the GPU differs from the GPU still"
            );
        }
    }
    // The ray cache is a CPU path: asking for it on the GPU is an input error.
    let scene = write_scene(&dir, "turning.toml", &turning());
    let o = gargantua(&[
        "animate",
        &s(&scene),
        "--backend",
        "gpu",
        "--cache",
        "on",
        "-o",
        &s(&dir.join("cache/%04d.png")),
    ]);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("--cache on"));
}

/// The camera circles the hole (camera.azimuth keyed) while the disk turns: one ray
/// cache serves every frame, its samples and sky directions turned about the spin axis.
fn circling() -> String {
    let azimuth = keys("camera.azimuth", &[(0.0, 0.0), (1.0, 50.0)]);
    kerr_animation(
        &format!("{CAMERA}\nobserver = \"velocity\"\nvelocity = [0.0, 0.0, 0.3]"),
        &format!("{TURNING_REST}{azimuth}"),
    )
}

#[test]
fn cached_reshade_turns_with_the_camera_azimuth() {
    // The turned cache samples each ray where it was sampled at azimuth 0 and keeps the
    // samples in f32; a full render at the new azimuth samples the same (turned) ray
    // afresh, in f64. So the two differ by the sampling of the emission integral, as much
    // as two full renders of the frame by other means do: by the integrator at a tighter
    // tolerance, where `auto` follows this Kerr scene in closed form. That spread is the
    // bound.
    let d = fresh_dir("animate", "circling");
    let scene = write_scene(&d, "circling.toml", &circling());
    assert!(cached_and_full(&d, &scene, &["--cache-tolerance", "0"]).contains("ray cache"));
    let first = exr_frame(&d, "u", 0);
    for k in 0..3 {
        let (a, b) = (exr_frame(&d, "c", k), exr_frame(&d, "u", k));
        let (mean, diff) = mean_and_mean_abs_diff(&a, &b);
        assert!(mean > 0.0);
        if k == 0 {
            // Not turned: the cache is the render up to f32 rounding.
            assert!(diff < 1e-5 * mean, "frame 0: {diff} vs mean {mean}");
            continue;
        }
        // The renderer's own spread at this frame: the still integrated at tolerance 10⁻⁷.
        let still = write_scene(&d, &format!("still{k}.toml"), &frame_scene(&scene, k));
        let tight = d.join(format!("tight{k}.exr"));
        assert_success(&gargantua(&[
            "render",
            &s(&still),
            "--set",
            "image.tolerance=1e-7",
            "--set",
            "integrator.method=numerical",
            "-o",
            &s(&tight),
            "--quiet",
        ]));
        let (_, spread) = mean_and_mean_abs_diff(&exr_rgb(&tight), &b);
        println!(
            "circling frame {k}: cache vs full render {:.2e} of the mean; full render \
             integrated at tolerance 1e-7 vs the full render {:.2e}",
            diff / mean,
            spread / mean
        );
        assert!(
            diff < 1.5 * spread && diff < 2e-3 * mean,
            "frame {k}: cache differs by {diff}, the renderer from itself by {spread} (mean {mean})"
        );
        // The picture does change as the camera circles (stars, the disk's pattern).
        let (_, change) = mean_and_mean_abs_diff(&a, &first);
        assert!(
            change > 0.01 * mean,
            "frame {k} barely differs from frame 0"
        );
    }
}
