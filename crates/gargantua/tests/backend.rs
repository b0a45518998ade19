//! `gargantua render --backend cpu|gpu|auto`: the GPU picture against the CPU's, and the
//! messages and exit codes when there is no adapter or the scene needs the CPU.

mod common;
use common::*;

fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("gargantua-backend-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_string_lossy().into_owned()
}

/// Without any Vulkan driver: `gpu` is an error naming the cause, `auto` renders on the CPU.
#[test]
fn without_an_adapter_gpu_fails_and_auto_falls_back() {
    let no_driver = [
        ("VK_ICD_FILENAMES", "/nonexistent.json"),
        ("VK_DRIVER_FILES", "/nonexistent.json"),
    ];
    let out = tmp("none.png");
    let o = gargantua_sized_env("render", &["--backend", "gpu"], (32, 18), &out, &no_driver);
    assert_exit(&o, 1);
    assert!(stderr(&o).contains("no GPU available"), "{}", stderr(&o));
    assert!(!std::path::Path::new(&out).exists(), "no output on failure");
    let o = gargantua_sized_env("render", &["--backend", "auto"], (32, 18), &out, &no_driver);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("backend auto: the CPU"),
        "{}",
        stderr(&o)
    );
    assert!(std::path::Path::new(&out).exists());
}

#[test]
fn gpu_render_matches_the_cpu_render() {
    if !have_gpu() {
        return;
    }
    let (cpu, gpu_png, stats) = (tmp("cpu.png"), tmp("gpu.png"), tmp("gpu.json"));
    let common = [
        "render",
        "kerr-6000k",
        "--width",
        "64",
        "--height",
        "36",
        "--spp",
        "4",
        // Uniform samples: adaptive refinement picks pixels from each back end's own
        // first pass (gpu/tests/crosscheck.rs `adaptive_sampling_matches_the_cpu`).
        "--set",
        "image.adaptive=false",
    ];
    let o = gargantua(&[&common[..], &["--backend", "cpu", "-o", &cpu]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gargantua(
        &[
            &common[..],
            &["--backend", "gpu", "-o", &gpu_png, "--stats", &stats],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("rendering on the GPU"),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(v["backend"], "gpu");
    assert_eq!(v["nan_pixels"], 0);
    let a = image::open(&cpu).unwrap().to_rgb8();
    let b = image::open(&gpu_png).unwrap().to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let diff: f64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .sum::<f64>()
        / a.as_raw().len() as f64;
    let mean: f64 = a.as_raw().iter().map(|&x| x as f64).sum::<f64>() / a.as_raw().len() as f64;
    eprintln!("PNG mean |GPU − CPU| = {diff:.3} levels (mean level {mean:.1})");
    assert!(
        diff < 0.01 * mean.max(1.0),
        "PNGs differ by {diff} levels on average"
    );
}

#[test]
fn gpu_refuses_what_only_the_cpu_does() {
    if !have_gpu() {
        return;
    }
    let out = tmp("custom.png");
    let o = gargantua_sized(
        "render",
        &["scenes/custom-schwarzschild.toml", "--backend", "gpu"],
        (32, 18),
        &out,
    );
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("custom"), "{}", stderr(&o));
    let o = gargantua(&["render", "--backend", "gpu", "--resume", "-o", &out]);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
}

/// Ctrl-C during a GPU render: stops between bands, exit code 130, a message, no file.
#[test]
fn ctrl_c_stops_a_gpu_render_without_output() {
    if !have_gpu() {
        return;
    }
    use std::io::BufRead;
    let out = tmp("interrupted.png");
    let mut child = spawn(&[
        "render",
        "kerr-6000k",
        "--backend",
        "gpu",
        "--width",
        "320",
        "--height",
        "180",
        "--spp",
        "16",
        "-o",
        &out,
    ]);
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let mut log = String::new();
    for line in lines.by_ref() {
        let line = line.unwrap();
        log += &line;
        log += "\n";
        if line.contains("rendering on the GPU") {
            break;
        }
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    interrupt(&child);
    for line in lines {
        log += &line.unwrap();
        log += "\n";
    }
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130), "{log}");
    assert!(log.contains("interrupted after"), "{log}");
    assert!(!std::path::Path::new(&out).exists(), "nothing written");
}
