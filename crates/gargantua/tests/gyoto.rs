//! An independent check: GYOTO (Vincent, Paumard, Gourgoulhon & Perrin 2011, CQG 28,
//! 225011; the Debian package `gyoto-bin`) renders its Page–Thorne example scene — Kerr
//! a = 0.9 in Boyer–Lindquist coordinates, a screen at r = 100, θ = 1.22 rad, φ = 0,
//! field of view π/10 rad, the bolometric `PageThorneDisk` — and Gargantua renders the
//! same scene (`tests/data/gyoto-page-thorne.{xml,toml}`) through its command line. The
//! two images must agree pixel by pixel in absolute units, with no fitted scale or shift.
//!
//! What GYOTO computes there (read from its source, 1.4.4):
//! - Each pixel is one ray through the pixel's centre: pixel i (1-based) of N sits at
//!   (i − (N + 1)/2)·δ on the screen, so the centres are at k + ½ as in Gargantua with
//!   `image.spp = 1`. With `AngleKind` Rectilinear the screen is the tangent plane,
//!   δ = 2 tan(fov/2)/N, `FieldOfView` the full width (= height): Gargantua's pinhole
//!   with `camera.fov` = 18°.
//! - The observer (`ObserverAtInfinity`, the default) sits at r = 100 with the static
//!   frame's coordinate-aligned legs; the photon's energy it measures is 1 (up to g_tφ
//!   terms of 10⁻⁵), so GYOTO's redshift ν_obs/ν_em is Gargantua's
//!   g = (k·u)_camera/(k·u)_gas for a static camera at r = 100.
//! - The bolometric `PageThorneDisk` writes (quantity `User4`) I = g⁴ F(r)/π with F the
//!   Page–Thorne flux for Ṁ = M = 1 (c = G = 1) from the ISCO outwards, on a Keplerian
//!   prograde disk: exactly the EXR's `bolometric` channel. No unit conversion is needed.
//! - Orientation: the first FITS axis is i, growing to the right on the sky (towards
//!   +φ seen from the camera, the receding side of the disk), the second is j, growing
//!   upwards (towards the +z axis); the FITS rows are stored bottom row first. The EXR's
//!   rows are stored top row first, so GYOTO's rows are read in reverse.
//!
//! Needs `gyoto` on PATH (`apt-get install gyoto-bin`; GARGANTUA_GYOTO=PATH names another
//! build). Without it the test says it was skipped, unless GARGANTUA_REQUIRE_GYOTO=1 or
//! GARGANTUA_REQUIRE_GPU=1 is set (CI), where it fails.

mod common;
use common::{any_set_to_1, fresh_dir, succeeds};

use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The GYOTO program: `gyoto` on PATH, or GARGANTUA_GYOTO if set (another build).
fn gyoto_program() -> String {
    std::env::var("GARGANTUA_GYOTO").unwrap_or_else(|_| "gyoto".into())
}

fn have_gyoto() -> bool {
    succeeds(Command::new(gyoto_program()).arg("--version"))
}

fn required() -> bool {
    any_set_to_1(&["GARGANTUA_REQUIRE_GYOTO", "GARGANTUA_REQUIRE_GPU"])
}

/// A square image, row-major, top row first, x to the right.
struct Picture {
    size: usize,
    pixels: Vec<f64>,
}

/// GYOTO's FITS output: the first image plane, rows reversed to top-first.
fn read_gyoto_fits(path: &Path) -> Picture {
    use fitsrs::{Fits, Pixels, HDU};
    let file = std::fs::File::open(path).expect("open GYOTO's FITS file");
    let mut hdu_list = Fits::from_reader(BufReader::new(file));
    let Some(Ok(HDU::Primary(hdu))) = hdu_list.next() else {
        panic!("{}: no primary HDU", path.display());
    };
    let xtension = hdu.get_header().get_xtension();
    let naxis1 = *xtension.get_naxisn(1).expect("NAXIS1") as usize;
    let naxis2 = *xtension.get_naxisn(2).expect("NAXIS2") as usize;
    assert_eq!(naxis1, naxis2, "GYOTO's screen is square");
    let values: Vec<f64> = match hdu_list.get_data(&hdu).pixels() {
        Pixels::F64(it) => it.take(naxis1 * naxis2).collect(),
        Pixels::F32(it) => it.take(naxis1 * naxis2).map(f64::from).collect(),
        _ => panic!("{}: expected floating-point pixels", path.display()),
    };
    assert_eq!(values.len(), naxis1 * naxis2);
    // FITS row j = 1 (GYOTO's bottom row, the lowest δ on the sky) comes first.
    let pixels = values
        .chunks(naxis1)
        .rev()
        .flatten()
        .map(|&v| if v.is_finite() { v } else { 0.0 })
        .collect();
    Picture {
        size: naxis1,
        pixels,
    }
}

/// The `bolometric` channel of a Gargantua EXR (rows top first).
fn read_bolometric_exr(path: &Path) -> Picture {
    use exr::prelude::*;
    let img = read_all_flat_layers_from_file(path).expect("read Gargantua's EXR");
    let layer = &img.layer_data[0];
    let (w, h) = (layer.size.0, layer.size.1);
    assert_eq!(w, h);
    let channel = layer
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == "bolometric")
        .expect("bolometric channel");
    let pixels = (0..w * h)
        .map(|i| channel.sample_data.value_by_flat_index(i).to_f32() as f64)
        .collect();
    Picture { size: w, pixels }
}

/// Agreement of `ours` with the reference `theirs`.
#[derive(Debug)]
struct Agreement {
    /// Mean |ours − theirs|/theirs over the reference's pixels above 1 % of its peak.
    mean_relative: f64,
    /// Largest such relative difference and its pixel (x, y), and how many pixels were
    /// compared.
    max_relative: f64,
    max_at: (usize, usize),
    compared: usize,
    /// Flux-weighted centroid of ours minus theirs, pixels (x right, y down).
    centroid_dx: f64,
    centroid_dy: f64,
    /// Σ ours / Σ theirs.
    flux_ratio: f64,
}

fn centroid(img: &Picture) -> (f64, f64, f64) {
    let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
    for (i, &v) in img.pixels.iter().enumerate() {
        let (x, y) = ((i % img.size) as f64 + 0.5, (i / img.size) as f64 + 0.5);
        sx += v * x;
        sy += v * y;
        s += v;
    }
    (sx / s, sy / s, s)
}

fn compare(ours: &Picture, theirs: &Picture) -> Agreement {
    assert_eq!(ours.size, theirs.size);
    let peak = theirs.pixels.iter().cloned().fold(0.0, f64::max);
    let (mut sum, mut max, mut max_at, mut n) = (0.0, 0.0_f64, (0, 0), 0);
    for (i, (a, b)) in ours.pixels.iter().zip(&theirs.pixels).enumerate() {
        if *b > 0.01 * peak {
            let d = (a - b).abs() / b;
            sum += d;
            if d > max {
                (max, max_at) = (d, (i % theirs.size, i / theirs.size));
            }
            n += 1;
        }
    }
    let (ox, oy, os) = centroid(ours);
    let (tx, ty, ts) = centroid(theirs);
    Agreement {
        mean_relative: sum / n as f64,
        max_relative: max,
        max_at,
        compared: n,
        centroid_dx: ox - tx,
        centroid_dy: oy - ty,
        flux_ratio: os / ts,
    }
}

/// CPU time (user + system, seconds) of this process's finished children, from
/// /proc/self/stat (Linux; clock ticks of 1/100 s); `None` elsewhere.
fn children_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (in parentheses, which may hold spaces): state is
    // field 3, cutime and cstime are fields 16 and 17.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k - 3)?.parse::<f64>().ok();
    Some((ticks(16)? + ticks(17)?) / 100.0)
}

/// Wall and CPU seconds of one child process run to completion.
#[derive(Clone, Copy, Debug)]
struct Timing {
    wall: f64,
    cpu: Option<f64>,
}

fn run_timed(command: &mut Command) -> (std::process::Output, Timing) {
    let cpu_before = children_cpu_seconds();
    let start = Instant::now();
    let output = command.output().expect("run the command");
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_before.zip(children_cpu_seconds()).map(|(b, a)| a - b);
    (output, Timing { wall, cpu })
}

/// Renders both images at `size`²: (Gargantua's, GYOTO's, GYOTO's time, Gargantua's).
fn render_both(size: usize, backend: &str, dir: &Path) -> (Picture, Picture, Timing, Timing) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let fits = dir.join(format!("gyoto-{size}.fits"));
    let (o, gyoto_time) = run_timed(
        Command::new(gyoto_program())
            .arg("--silent")
            .arg(format!("--nthreads={threads}"))
            .arg(format!("--resolution={size}"))
            .arg(data("gyoto-page-thorne.xml"))
            // cfitsio's "!" prefix: overwrite an existing file.
            .arg(format!("!{}", fits.display())),
    );
    assert!(
        o.status.success() && fits.exists(),
        "gyoto failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let exr = dir.join(format!("gargantua-{size}.exr"));
    let side = size.to_string();
    let (o, gargantua_time) = run_timed(
        Command::new(env!("CARGO_BIN_EXE_gargantua"))
            .args(["render", data("gyoto-page-thorne.toml").to_str().unwrap()])
            .args([
                "--width",
                &side,
                "--height",
                &side,
                "--backend",
                backend,
                "-q",
            ])
            .args(["-o", exr.to_str().unwrap()]),
    );
    assert!(
        o.status.success(),
        "gargantua failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (
        read_bolometric_exr(&exr),
        read_gyoto_fits(&fits),
        gyoto_time,
        gargantua_time,
    )
}

/// The picture mirrored left–right (`horizontal`) or top–bottom.
fn mirrored(img: &Picture, horizontal: bool) -> Picture {
    let n = img.size;
    let pixels = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            if horizontal {
                img.pixels[y * n + (n - 1 - x)]
            } else {
                img.pixels[(n - 1 - y) * n + x]
            }
        })
        .collect();
    Picture { size: n, pixels }
}

/// Flux of the left half over that of the right half.
fn left_over_right(img: &Picture) -> f64 {
    let n = img.size;
    let (mut left, mut right) = (0.0, 0.0);
    for (i, v) in img.pixels.iter().enumerate() {
        if i % n < n / 2 {
            left += v;
        } else {
            right += v;
        }
    }
    left / right
}

/// A line on the real stderr, past the test harness's capture (`eprintln!` is captured
/// and shown only for failures): the measured agreement and times, and a skip, are
/// always in the log.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

fn seconds(t: Timing) -> String {
    match t.cpu {
        Some(cpu) => format!("{:.2} s wall, {cpu:.2} s CPU", t.wall),
        None => format!("{:.2} s wall", t.wall),
    }
}

#[test]
fn page_thorne_disk_matches_gyoto() {
    if !have_gyoto() {
        if required() {
            panic!("`{}` cannot be run (apt-get install gyoto-bin); GARGANTUA_REQUIRE_GYOTO/GPU=1 makes this a failure", gyoto_program());
        }
        say(&format!("SKIPPED page_thorne_disk_matches_gyoto: `{}` is not installed (Debian: apt-get install gyoto-bin)", gyoto_program()));
        return;
    }
    let dir = fresh_dir("gyoto", "page-thorne");
    // 64² and 128² take GYOTO about 2.3 and 9 s of CPU time (AMD EPYC), Gargantua 0.05
    // and 0.15 s. GARGANTUA_GYOTO_SIZES=64,128,256 picks the sizes; GARGANTUA_GYOTO_BACKEND
    // = gpu | auto renders Gargantua's side on another back end (default cpu).
    let backend = std::env::var("GARGANTUA_GYOTO_BACKEND").unwrap_or_else(|_| "cpu".into());
    let sizes: Vec<usize> = std::env::var("GARGANTUA_GYOTO_SIZES")
        .map(|s| s.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .unwrap_or_else(|_| vec![64, 128]);
    for size in sizes {
        let (ours, theirs, gyoto_time, gargantua_time) = render_both(size, &backend, &dir);
        let a = compare(&ours, &theirs);
        say(&format!(
            "GYOTO vs Gargantua, Page–Thorne disk, Kerr a = 0.9, {size}²: \
             mean relative difference {:.4} % over {} pixels above 1 % of the peak \
             (largest {:.2} % at {:?}), centroid offset ({:+.4}, {:+.4}) px, \
             total flux ratio {:.6}",
            100.0 * a.mean_relative,
            a.compared,
            100.0 * a.max_relative,
            a.max_at,
            a.centroid_dx,
            a.centroid_dy,
            a.flux_ratio
        ));
        say(&format!(
            "  times: GYOTO {}, Gargantua {} (--backend {backend}; {:.0}× faster in wall time)",
            seconds(gyoto_time),
            seconds(gargantua_time),
            gyoto_time.wall / gargantua_time.wall
        ));
        assert!(
            a.compared * 5 > size * size,
            "{size}²: only {} pixels above 1 % of GYOTO's peak",
            a.compared
        );
        assert!(a.mean_relative <= 0.01, "{size}²: {a:?}");
        assert!(
            a.centroid_dx.abs() <= 0.2 && a.centroid_dy.abs() <= 0.2,
            "{size}²: {a:?}"
        );
        assert!((a.flux_ratio - 1.0).abs() <= 0.01, "{size}²: {a:?}");
        // The orientation is checked, not assumed: either mirror image of GYOTO's picture
        // is far off, and in both pictures the approaching side (beamed, brighter) is on
        // the left for a disk turning with the hole (DESIGN.md's orientation).
        let flipped_x = compare(&ours, &mirrored(&theirs, true));
        let flipped_y = compare(&ours, &mirrored(&theirs, false));
        let sides = [left_over_right(&ours), left_over_right(&theirs)];
        say(&format!(
            "  orientation: against GYOTO mirrored left–right {:.1} %, top–bottom {:.1} %; \
             left/right flux Gargantua {:.3}, GYOTO {:.3}",
            100.0 * flipped_x.mean_relative,
            100.0 * flipped_y.mean_relative,
            sides[0],
            sides[1]
        ));
        assert!(
            flipped_x.mean_relative > 0.1 && flipped_y.mean_relative > 0.1,
            "{size}²: a mirrored GYOTO picture agrees too: {flipped_x:?} {flipped_y:?}"
        );
        assert!(
            sides.iter().all(|&r| r > 1.5),
            "{size}²: left/right flux {sides:?}"
        );
    }
}
