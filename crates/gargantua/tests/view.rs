//! End to end: the real `gargantua view` window under Xvfb (X virtual frame buffer,
//! Mesa's software OpenGL). A parameter is changed in the running window (through the
//! `GARGANTUA_VIEW_TEST_SET` hook, which goes through the same path as the panel), the
//! screen is captured with ImageMagick's `import -window root`, and the capture must
//! show the black hole: a dark shadow in the middle of a bright disk, in the colour of
//! the changed temperature.
//!
//! Needs `xvfb-run` and `import` (Debian: xvfb, imagemagick, libgl1-mesa-dri, libegl1).
//! Without them the test says it was skipped, unless GARGANTUA_REQUIRE_GPU=1 or
//! GARGANTUA_REQUIRE_DISPLAY=1 is set (CI), where it fails.

mod common;
use common::{any_set_to_1, command, fresh_dir, gargantua, succeeds};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn have(tool: &str) -> bool {
    succeeds(Command::new("sh").args(["-c", &format!("command -v {tool}")]))
}

fn required() -> bool {
    any_set_to_1(&["GARGANTUA_REQUIRE_GPU", "GARGANTUA_REQUIRE_DISPLAY"])
}

/// Luma of an sRGB pixel, 0–255.
fn luma(p: &[u8]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

#[test]
fn the_window_shows_the_black_hole_after_a_parameter_change() {
    for tool in ["xvfb-run", "import"] {
        if !have(tool) {
            if required() {
                panic!("`{tool}` is missing (install xvfb and imagemagick); GARGANTUA_REQUIRE_GPU/DISPLAY=1 makes this a failure");
            }
            eprintln!("SKIPPED the_window_shows_the_black_hole_after_a_parameter_change: `{tool}` is not installed (Debian: apt-get install xvfb imagemagick libgl1-mesa-dri libegl1)");
            return;
        }
    }
    let dir = fresh_dir("view", "window");
    let log = dir.join("log");
    let go = dir.join("go");
    let shot = dir.join("shot.png");
    // The viewer runs in the background of the X session; when the test has seen the
    // changed scene's full-size frame in the log, it creates `go` and the script
    // captures the screen and closes the window.
    let script = format!(
        r#"
"$BIN" view interstellar --no-fit --window 960x600 --set image.width=320 --set image.height=180 2>"{log}" &
pid=$!
while [ ! -e "{go}" ]; do
  if ! kill -0 $pid 2>/dev/null; then echo "viewer exited early" >&2; exit 3; fi
  sleep 0.1
done
import -window root "{shot}"
kill $pid
wait $pid 2>/dev/null
exit 0
"#,
        log = log.display(),
        go = go.display(),
        shot = shot.display()
    );
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", "sh", "-c", &script])
        .env("BIN", env!("CARGO_BIN_EXE_gargantua"))
        // Exposure +0.8 stops: a 4000 K blackbody has 0.082 of the luminance of the
        // 6500 K brightness reference (the bolometric (T/T_ref)⁴ would be 0.143).
        .env(
            "GARGANTUA_VIEW_TEST_SET",
            "disk.temperature=4000; post.exposure=0.8; sky.brightness=1; camera.inclination=75",
        )
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("xvfb-run starts");

    // Wait for: the assignments applied, then a full-size frame of a later request.
    let start = Instant::now();
    let mut seen = false;
    while start.elapsed() < Duration::from_secs(240) {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        if text.contains("viewer: applied --set camera.inclination=75") {
            // Requests are numbered in order: the highest is the changed scene's.
            let last_request = text
                .lines()
                .filter_map(|l| l.strip_prefix("viewer: request "))
                .filter_map(|l| l.split_whitespace().next()?.parse::<u64>().ok())
                .max();
            if let Some(g) = last_request {
                if text.lines().any(|l| {
                    l.starts_with(&format!("viewer: frame {g} ")) && l.contains("full size")
                }) {
                    seen = true;
                    break;
                }
            }
        }
        if let Ok(Some(status)) = child.try_wait() {
            panic!(
                "the viewer session ended early ({status}); its log:\n{text}\nxvfb-run: {}",
                std::io::read_to_string(child.stderr.take().unwrap()).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    if !seen {
        let _ = child.kill();
        panic!("no full-size frame of the changed scene within 240 s; log:\n{text}");
    }
    // One more paint for the texture to reach the screen.
    std::thread::sleep(Duration::from_millis(700));
    std::fs::write(&go, b"").unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "session: {status}; log:\n{text}");
    // GARGANTUA_VIEW_SCREENSHOT=FILE keeps the capture (docs/gallery/viewer.png).
    if let Ok(keep) = std::env::var("GARGANTUA_VIEW_SCREENSHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
    check_screenshot(&shot);
}

/// The capture must hold the picture: a large dark shadow in the middle of a bright,
/// orange (4000 K) disk.
fn check_screenshot(path: &Path) {
    let img = image::open(path).expect("screenshot").to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let px = |x: usize, y: usize| img.get_pixel(x as u32, y as u32).0;
    // The disk: bright pixels (stars are few and small).
    let mut bright = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let p = px(x, y);
            if luma(&p) > 70.0 && (p[0] as i32 - p[2] as i32) > 20 {
                bright.push((x, y, p));
            }
        }
    }
    assert!(
        bright.len() > 8000,
        "too few bright orange pixels for a disk: {}",
        bright.len()
    );
    let (x0, x1) = (
        bright.iter().map(|b| b.0).min().unwrap(),
        bright.iter().map(|b| b.0).max().unwrap(),
    );
    let (y0, y1) = (
        bright.iter().map(|b| b.1).min().unwrap(),
        bright.iter().map(|b| b.1).max().unwrap(),
    );
    assert!(x1 - x0 > 250, "disk {x0}..{x1} is not wide");
    let (r, b) = bright.iter().fold((0.0, 0.0), |(r, b), p| {
        (r + p.2[0] as f64, b + p.2[2] as f64)
    });
    assert!(r > 1.3 * b, "a 4000 K disk is orange: mean R {r} vs B {b}");
    // The shadow: the darkest 15 × 15 block near the disk's centre is black.
    let (cx, cy) = ((x0 + x1) / 2, (y0 + y1) / 2);
    let mut darkest = f64::MAX;
    for y in (cy.saturating_sub(60)..(cy + 60).min(h - 15)).step_by(3) {
        for x in (cx.saturating_sub(60)..(cx + 60).min(w - 15)).step_by(3) {
            let mut s = 0.0;
            for dy in 0..15 {
                for dx in 0..15 {
                    s += luma(&px(x + dx, y + dy));
                }
            }
            darkest = darkest.min(s / 225.0);
        }
    }
    assert!(darkest < 12.0, "no dark shadow near the centre ({darkest})");
}

#[test]
fn view_reports_bad_input_before_opening_a_window() {
    for (args, needle) in [
        (
            &["view", "no-such-preset"][..],
            "neither a scene file nor a preset",
        ),
        (
            &["view", "--set", "camera.inclination=200"],
            "camera.inclination",
        ),
        (&["view", "--window", "10x10"], "--window"),
    ] {
        let out = gargantua(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{err}");
    }
}

#[test]
fn view_without_a_display_says_so() {
    let out = command(&["view"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot open the window"), "{err}");
    assert!(err.contains("xvfb-run"), "{err}");
}
