//! Reproducible, self-describing outputs: the same scene gives the same PNG and EXR bytes
//! (from `render`, `animate` and the viewer's Save image), every file carries its
//! resolved scene and the program version, `gargantua scene IMAGE` prints that scene and
//! `gargantua render IMAGE` renders the same bytes again.

mod common;
use common::*;

use std::path::Path;

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `render FROM --backend BACKEND -q -o TO`: a picture rendered again from the scene it
/// carries.
fn render_again(from: &Path, backend: &str, to: &Path) {
    run_ok(&["render", &s(from), "--backend", backend, "-q", "-o", &s(to)]);
}

/// The text chunks of a PNG, read with the png crate alone: (keyword, text).
fn png_text(path: &Path) -> Vec<(String, String)> {
    let mut reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()))
        .read_info()
        .unwrap();
    reader.finish().unwrap();
    let info = reader.info();
    let mut out: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    for t in &info.utf8_text {
        out.push((t.keyword.clone(), t.get_text().unwrap()));
    }
    out
}

fn lookup<'a>(chunks: &'a [(String, String)], key: &str) -> Option<&'a str> {
    chunks
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

/// The text attributes of an EXR's first header, read with the exr crate alone.
fn exr_text(path: &Path) -> Vec<(String, String)> {
    use exr::meta::attribute::AttributeValue;
    let meta = exr::meta::MetaData::read_from_file(path, false).unwrap();
    let h = &meta.headers[0];
    let mut out = Vec::new();
    if let Some(sw) = &h.own_attributes.software_name {
        out.push((
            "software".to_string(),
            String::from_utf8(sw.bytes().to_vec()).unwrap(),
        ));
    }
    for (name, v) in h
        .own_attributes
        .other
        .iter()
        .chain(&h.shared_attributes.other)
    {
        if let AttributeValue::Text(t) = v {
            out.push((
                String::from_utf8(name.bytes().to_vec()).unwrap(),
                String::from_utf8(t.bytes().to_vec()).unwrap(),
            ));
        }
    }
    out
}

/// On the CPU, without progress output.
const CPU_QUIETLY: [&str; 3] = ["--backend", "cpu", "-q"];

const VERSION: &str = concat!("gargantua ", env!("CARGO_PKG_VERSION"));

/// A small render with an override, the size given by flags.
const SMALL: [&str; 12] = [
    "kerr-6000k",
    "--set",
    "disk.temperature=9000",
    "--width",
    "48",
    "--height",
    "32",
    "--spp",
    "2",
    "--backend",
    "cpu",
    "-q",
];

#[test]
fn renders_are_byte_identical_carry_their_scene_and_render_again() {
    let d = fresh_dir("outputs", "render");
    let render_to = |out: &Path| {
        let mut args = vec!["render"];
        args.extend(SMALL);
        let out = s(out);
        args.extend(["-o", &out]);
        run_ok(&args);
    };
    for ext in ["png", "exr"] {
        let (a, b) = (d.join(format!("a.{ext}")), d.join(format!("b.{ext}")));
        render_to(&a);
        render_to(&b);
        assert!(bytes(&a) == bytes(&b), "two renders to .{ext} differ");
    }
    let (png, exr) = (d.join("a.png"), d.join("a.exr"));

    // The stored scene is what `gargantua scene` prints for the same scene and overrides,
    // with the size and spp actually used.
    let expected = run_ok(&[
        "scene",
        "kerr-6000k",
        "--set",
        "disk.temperature=9000",
        "--set",
        "image.width=48",
        "--set",
        "image.height=32",
        "--set",
        "image.spp=2",
    ]);
    assert!(expected.contains("temperature = 9000.0") && expected.contains("width = 48"));
    let chunks = png_text(&png);
    assert_eq!(lookup(&chunks, "gargantua:scene"), Some(expected.as_str()));
    assert_eq!(lookup(&chunks, "Software"), Some(VERSION));
    assert_eq!(lookup(&chunks, "gargantua:backend"), Some("cpu"));
    let attrs = exr_text(&exr);
    assert_eq!(lookup(&attrs, "gargantua:scene"), Some(expected.as_str()));
    assert_eq!(lookup(&attrs, "software"), Some(VERSION));
    assert_eq!(lookup(&attrs, "gargantua:backend"), Some("cpu"));
    assert_eq!(run_ok(&["scene", &s(&png)]), expected);
    assert_eq!(run_ok(&["scene", &s(&exr)]), expected);
    eprintln!(
        "metadata: scene {} bytes; PNG text chunks {} bytes of {}",
        expected.len(),
        chunks
            .iter()
            .map(|(k, v)| k.len() + v.len() + 12 + 1)
            .sum::<usize>()
            + 4 * 2,
        bytes(&png).len()
    );

    // Rendering an image renders it again, byte for byte, in either format.
    for (from, to) in [
        (&png, "again.png"),
        (&exr, "again.exr"),
        (&png, "cross.exr"),
    ] {
        let to = d.join(to);
        render_again(from, "cpu", &to);
        let original = if to.extension().unwrap() == "png" {
            &png
        } else {
            &exr
        };
        assert!(
            bytes(&to) == bytes(original),
            "{} differs from {}",
            to.display(),
            original.display()
        );
    }
    // Overrides apply on top of the stored scene.
    let warmer = d.join("warmer.png");
    run_ok(&[
        "render",
        &s(&png),
        "--set",
        "disk.temperature=4000",
        "--width",
        "40",
        "--backend",
        "cpu",
        "-q",
        "-o",
        &s(&warmer),
    ]);
    let text = run_ok(&["scene", &s(&warmer)]);
    assert!(
        text.contains("temperature = 4000.0")
            && text.contains("width = 40")
            && text.contains("height = 32"),
        "{text}"
    );
    assert_eq!(image::image_dimensions(&warmer).unwrap(), (40, 32));

    // `trace` (and `geodesics`, which reads scenes the same way) take an image too.
    let toml = d.join("resolved.toml");
    std::fs::write(&toml, &expected).unwrap();
    let from_image = run_ok(&["trace", &s(&png), "--alpha", "7"]);
    assert_eq!(from_image, run_ok(&["trace", &s(&toml), "--alpha", "7"]));

    // The viewer's Save image writes the same bytes as `gargantua render`.
    let scene = scene::Scene::from_toml_with_overrides(&expected, "test", &[]).unwrap();
    for original in [&png, &exr] {
        let saved = d.join(format!(
            "viewer.{}",
            original.extension().unwrap().to_str().unwrap()
        ));
        let rows = std::sync::atomic::AtomicUsize::new(0);
        viewer::render_to_file(&scene, &saved, &rows, &|| true).unwrap();
        assert!(
            bytes(&saved) == bytes(original),
            "the viewer's {} differs",
            saved.display()
        );
    }
}

#[test]
fn images_without_a_scene_or_broken_ones_are_refused_with_exit_2() {
    let d = fresh_dir("outputs", "foreign");
    let foreign = d.join("foreign.png");
    image::RgbImage::from_pixel(16, 8, image::Rgb([10, 20, 30]))
        .save(&foreign)
        .unwrap();
    let out = d.join("out.png");
    let no_scene = format!(
        "{} carries no Gargantua scene (it was not written by gargantua, or its metadata was stripped)",
        foreign.display()
    );
    for args in [
        vec!["render", &s(&foreign), "-q", "-o", &s(&out)],
        vec!["scene", &s(&foreign)],
        vec!["trace", &s(&foreign)],
        vec!["animate", &s(&foreign), "-o", &s(&d.join("f/%d.png"))],
    ] {
        let o = gargantua(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(&no_scene), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty());
    }
    assert!(!out.exists(), "nothing written");
    assert!(!d.join("f").exists(), "nothing written");

    // A damaged Gargantua PNG (cut short inside its header chunks), an empty .exr and a
    // missing image: the message names the file.
    let good = d.join("good.png");
    assert_success(&gargantua_sized("render", &CPU_QUIETLY, (8, 6), &good));
    let cut = d.join("cut.png");
    std::fs::write(&cut, &bytes(&good)[..60]).unwrap();
    let empty = d.join("empty.exr");
    std::fs::write(&empty, b"").unwrap();
    let missing = d.join("missing.png");
    for (path, needle) in [
        (&cut, "cannot read the image"),
        (&empty, "not an EXR"),
        (&missing, "no such file"),
    ] {
        let o = gargantua(&["render", &s(path), "-q", "-o", &s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(&s(path)) && e.contains(needle), "{e}");
        assert!(!e.contains("panicked"), "{e}");
    }
    assert!(!out.exists(), "nothing written");
}

/// Two frames of a Schwarzschild scene with `key` going from `from` at t = 0 to `to` at
/// t = 4 M.
fn two_frames(key: &str, from: f64, to: f64) -> String {
    let keys = keys(key, &[(0.0, from), (4.0, to)]);
    format!(
        r#"
[spacetime]
kind = "schwarzschild"
[camera]
distance = 40
inclination = 80
[image]
width = 32
height = 18
[disk.noise]
octaves = 2
[animation]
fps = 4
frames = 2
speed = 8
{keys}"#
    )
}

#[test]
fn animation_frames_and_containers_are_byte_identical_and_carry_their_scene() {
    let d = fresh_dir("outputs", "animate");
    let scene = d.join("moving.toml");
    // The camera moving: every frame rendered in full.
    std::fs::write(&scene, two_frames("camera.inclination", 80.0, 60.0)).unwrap();
    let animate = |out: &Path| animate_ok(&scene, out, &CPU_QUIETLY);
    for ext in ["png", "exr"] {
        animate(&d.join(format!("a/%d.{ext}")));
        animate(&d.join(format!("b/%d.{ext}")));
        for k in 0..2 {
            let (a, b) = (
                d.join(format!("a/{k}.{ext}")),
                d.join(format!("b/{k}.{ext}")),
            );
            assert!(
                bytes(&a) == bytes(&b),
                "frame {k}.{ext} differs between runs"
            );
            // Frame k carries its still scene: time and keyed values of that frame.
            assert_eq!(run_ok(&["scene", &s(&a)]), frame_scene(&scene, k));
        }
    }
    // `render FRAME` is that frame again.
    let again = d.join("again.png");
    render_again(&d.join("a/1.png"), "cpu", &again);
    assert!(bytes(&again) == bytes(&d.join("a/1.png")));

    // GIF and APNG: the same bytes run to run; the APNG carries the animation scene.
    for ext in ["gif", "apng"] {
        let (a, b) = (d.join(format!("a.{ext}")), d.join(format!("b.{ext}")));
        animate(&a);
        animate(&b);
        assert!(bytes(&a) == bytes(&b), ".{ext} differs between runs");
    }
    let animation = run_ok(&["scene", &s(&scene)]);
    assert!(animation.contains("[animation]"));
    let apng = d.join("a.apng");
    assert_eq!(
        lookup(&png_text(&apng), "gargantua:scene"),
        Some(animation.as_str())
    );
    assert_eq!(lookup(&png_text(&apng), "Software"), Some(VERSION));
    assert_eq!(run_ok(&["scene", &s(&apng)]), animation);
    // ... so `animate` of it renders it again.
    let c = d.join("c.apng");
    animate_ok(&apng, &c, &CPU_QUIETLY);
    assert!(bytes(&c) == bytes(&apng));

    // A fixed camera is re-shaded from the ray cache: the frames say so.
    let turning = d.join("turning.toml");
    std::fs::write(&turning, two_frames("disk.temperature", 5000.0, 7000.0)).unwrap();
    let cached = d.join("cached/%d.png");
    animate_ok(&turning, &cached, &CPU_QUIETLY);
    let chunks = png_text(&d.join("cached/1.png"));
    let backend = lookup(&chunks, "gargantua:backend").unwrap();
    assert!(backend.starts_with("cpu, ray cache"), "{backend}");
}

/// On a GPU (skipped without an adapter): the same bytes run to run on the same device,
/// and the file says which device.
#[test]
fn gpu_renders_are_byte_identical_on_one_device() {
    if !have_gpu() {
        return;
    }
    let d = fresh_dir("outputs", "gpu");
    for ext in ["png", "exr"] {
        let (a, b) = (d.join(format!("a.{ext}")), d.join(format!("b.{ext}")));
        for out in [&a, &b] {
            let mut args = vec!["render"];
            args.extend(&SMALL[..9]);
            let out = s(out);
            args.extend(["--backend", "gpu", "-q", "-o", &out]);
            run_ok(&args);
        }
        assert!(bytes(&a) == bytes(&b), "two GPU renders to .{ext} differ");
    }
    let chunks = png_text(&d.join("a.png"));
    let backend = lookup(&chunks, "gargantua:backend").unwrap();
    assert!(backend.starts_with("gpu: "), "{backend}");
    // Rendered again on the GPU from the file: the same bytes.
    let again = d.join("again.png");
    render_again(&d.join("a.png"), "gpu", &again);
    assert!(bytes(&again) == bytes(&d.join("a.png")));
}
