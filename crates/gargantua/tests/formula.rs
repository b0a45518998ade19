//! The EHT code comparison's plasma end to end: `render gold-N` writes I_ν in cgs to the
//! EXR's `intensity` channel and to FITS, `--stats` reports the total flux, the GPU back
//! end refuses it by name, and bad physical input is an error naming the key (exit 2).

mod common;
use common::*;

use std::path::Path;
use std::process::Command;

/// A FITS primary HDU read by hand (an independent reader of what cfitsio wrote): the
/// header cards as (key, value text) and the BITPIX −32 data, bottom row first.
fn read_fits(path: &Path) -> (Vec<(String, String)>, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    let mut cards = Vec::new();
    let mut end = 0;
    for (i, card) in bytes.chunks(80).enumerate() {
        let text = std::str::from_utf8(card).unwrap();
        let key = text[..8].trim().to_string();
        if key == "END" {
            end = (i + 1) * 80;
            break;
        }
        if &text[8..10] == "= " {
            let value = text[10..].split(" /").next().unwrap().trim().to_string();
            cards.push((key, value));
        }
    }
    let data_start = end.div_ceil(2880) * 2880;
    let get = |k: &str| -> usize {
        cards
            .iter()
            .find(|(c, _)| c == k)
            .unwrap()
            .1
            .parse()
            .unwrap()
    };
    assert_eq!(cards[0], ("SIMPLE".into(), "T".into()));
    let n = get("NAXIS1") * get("NAXIS2");
    let data = bytes[data_start..data_start + 4 * n]
        .chunks(4)
        .map(|b| f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    (cards, data)
}

#[test]
fn a_gold_preset_writes_i_nu_to_fits_and_exr_and_its_flux_to_the_stats() {
    let dir = fresh_dir("formula", "outputs");
    let (fits, exr, png) = (dir.join("g.fits"), dir.join("g.exr"), dir.join("g.png"));
    let stats = dir.join("s.json");
    let small = ["--width", "48", "--height", "32", "-q"];
    for out in [&fits, &exr, &png] {
        let mut args = vec!["render", "gold-3", "-o", out.to_str().unwrap()];
        args.extend(small);
        args.extend(["--stats", stats.to_str().unwrap()]);
        let o = gargantua(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let flux = v["flux_jy"].as_f64().expect("flux_jy");
    // The field of view is vertical: 32 rows span the preset's 30 M, the 48 columns 45 M,
    // which hold more of the plasma's light than the 128² square (0.4449 Jy).
    assert!(flux > 0.445 && flux < 0.7, "{flux}");

    let (cards, data) = read_fits(&fits);
    let card = |k: &str| cards.iter().find(|(c, _)| c == k).map(|(_, v)| v.clone());
    assert_eq!(card("NAXIS1").as_deref(), Some("48"));
    assert_eq!(card("NAXIS2").as_deref(), Some("32"));
    assert_eq!(card("BITPIX").as_deref(), Some("-32"));
    assert_eq!(card("BUNIT").as_deref(), Some("'erg s-1 cm-2 Hz-1 sr-1'"));
    let number = |k: &str| card(k).unwrap().parse::<f64>().unwrap();
    assert_eq!(number("FREQ"), 230e9);
    // 30 M over 32 rows of 4.063e6 M☉ at 7778 pc: 4 × 1.2085 µas (1.2085 at 128²).
    let uas = number("PIXSCALE");
    assert!((uas - 4.0 * 1.2085).abs() < 4e-3, "{uas}");
    assert!((number("CDELT2") * 3.6e9 - uas).abs() < 1e-9 * uas);
    assert!(number("CDELT1") < 0.0, "RA grows to the left");
    // The data are the flux: Σ I_ν ΔΩ.
    let pixel_sr = (uas / 206_264.806_247e6).powi(2);
    let from_data: f64 = data.iter().map(|&v| v as f64).sum::<f64>() * pixel_sr / 1e-23;
    assert!(
        (from_data / flux - 1.0).abs() < 1e-6,
        "{from_data} vs {flux}"
    );
    assert!((number("FLUX") / flux - 1.0).abs() < 1e-9);
    // FITS stores the bottom row first: the brighter approaching side is on the left in
    // both, and the rows are in reverse order of the EXR's.
    let exr_i = exr_channel(&exr, "intensity");
    assert_eq!(exr_i.len(), data.len());
    for y in 0..32 {
        for x in 0..48 {
            assert_eq!(exr_i[y * 48 + x], data[(31 - y) * 48 + x]);
        }
    }
}

#[test]
fn scenes_without_physical_units_have_no_intensity_and_no_fits() {
    let dir = fresh_dir("formula", "plain");
    let fits = dir.join("x.fits");
    let o = gargantua_sized("render", &["luminet", "-q"], (8, 8), &fits);
    assert_exit(&o, 2);
    assert!(
        stderr(&o).contains("FITS image holds I_ν"),
        "{}",
        stderr(&o)
    );
    assert!(!fits.exists());
}

#[test]
fn bad_physical_input_names_the_key_and_exits_with_2() {
    let dir = fresh_dir("formula", "bad");
    let out = dir.join("x.exr");
    let out = out.to_str().unwrap();
    // `render SCENE --set SET` is refused, naming `key`.
    let refused = |scene: &str, set: &str, key: &str| {
        let o = gargantua(&["render", scene, "--set", set, "-q", "-o", out]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("`{key}`")),
            "{set}: {}",
            stderr(&o)
        );
    };
    for (set, key) in [
        ("source.mass_msun=0", "source.mass_msun"),
        ("source.mass_msun=-4e6", "source.mass_msun"),
        ("source.distance_pc=0", "source.distance_pc"),
        ("source.distance_pc=-1", "source.distance_pc"),
        ("source.frequency_hz=0", "source.frequency_hz"),
        ("source.frequency_hz=-230e9", "source.frequency_hz"),
        ("source.mass_grams=8e39", "source.mass_grams"),
        ("spacetime.kind=flat", "spacetime.kind"),
        ("spacetime.kind=reissner-nordstrom", "spacetime.kind"),
        ("spacetime.mass=2", "spacetime.mass"),
        ("disk.enabled=true", "disk.enabled"),
        ("formula.r0=0", "formula.r0"),
        ("formula.A=-1", "formula.A"),
        ("formula.nu_p=0", "formula.nu_p"),
        ("formula.colour=1", "formula.colour"),
    ] {
        // gold-2 is Schwarzschild (no spin key to trip over when the kind changes).
        refused("gold-2", set, key);
    }
    // Over-spun Kerr has no horizon, which the model's Boyer–Lindquist velocity needs.
    refused("gold-1", "spacetime.spin=1.2", "spacetime.spin");
    // A missing unit is named too, not guessed.
    let scene = dir.join("s.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/gold-2.toml"
    ))
    .unwrap()
    .replace("distance_pc = 7778\n", "");
    std::fs::write(&scene, text).unwrap();
    let o = gargantua(&["render", scene.to_str().unwrap(), "-q", "-o", out]);
    assert_exit(&o, 2);
    assert!(
        stderr(&o).contains("`source.distance_pc`"),
        "{}",
        stderr(&o)
    );
    // The intensity picture needs the plasma.
    refused("luminet", "post.channel=intensity", "post.channel");
}

#[test]
fn the_gpu_back_end_refuses_the_plasma_and_auto_renders_it_on_the_cpu() {
    let dir = fresh_dir("formula", "gpu");
    let out = dir.join("x.exr");
    let o = gargantua_sized("render", &["gold-2", "--backend", "gpu"], (16, 16), &out);
    // Without any adapter the GPU cannot even start (a runtime failure); with one it
    // refuses the scene by name (exit 2).
    if o.status.code() == Some(2) {
        assert!(stderr(&o).contains("[formula]"), "{}", stderr(&o));
    }
    assert!(!o.status.success());
    let o = gargantua_sized("render", &["gold-2", "--backend", "auto"], (16, 16), &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("the CPU"), "{}", stderr(&o));
}

/// The Python that reads FITS with astropy: GARGANTUA_PYTHON, or `python3`.
fn python() -> String {
    std::env::var("GARGANTUA_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn have_astropy() -> bool {
    succeeds(Command::new(python()).args(["-c", "import astropy.io.fits, astropy.wcs"]))
}

/// The reader astronomers use: astropy opens the FITS image, finds it standard-conforming
/// (`verify("exception")`), parses BUNIT as erg s⁻¹ cm⁻² Hz⁻¹ sr⁻¹, builds the celestial
/// WCS whose pixel scale is PIXSCALE µas, and its Σ I_ν ΔΩ is the `--stats` flux. Needs
/// Python with astropy (GARGANTUA_PYTHON names one; Debian: python3-astropy); skipped
/// without, unless GARGANTUA_REQUIRE_ASTROPY=1 (CI), where it fails.
#[test]
fn astropy_reads_the_fits_image_with_its_units_scale_and_flux() {
    if !have_astropy() {
        assert!(
            std::env::var("GARGANTUA_REQUIRE_ASTROPY").as_deref() != Ok("1"),
            "GARGANTUA_REQUIRE_ASTROPY=1 but `{}` cannot import astropy",
            python()
        );
        eprintln!("skipped: `{}` has no astropy", python());
        return;
    }
    let dir = fresh_dir("formula", "astropy");
    let (fits, stats) = (dir.join("g.fits"), dir.join("s.json"));
    let o = gargantua_sized(
        "render",
        &["gold-4", "-q", "--stats", &s(&stats)],
        (40, 40),
        &fits,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let flux = v["flux_jy"].as_f64().expect("flux_jy");
    let script = r#"
import sys
import numpy as np
import astropy.units as u
from astropy.io import fits
from astropy.wcs import WCS
with fits.open(sys.argv[1]) as hdul:
    hdul.verify("exception")
    header, data = hdul[0].header, hdul[0].data.astype(np.float64)
unit = u.Unit(header["BUNIT"], format="fits")
assert unit.is_equivalent(u.erg / u.s / u.cm**2 / u.Hz / u.sr), unit
assert abs(unit.to(u.erg / u.s / u.cm**2 / u.Hz / u.sr) - 1.0) < 1e-12, unit
wcs = WCS(header)
assert wcs.has_celestial and wcs.pixel_shape == (40, 40), wcs
scales = (wcs.proj_plane_pixel_scales()[0].to(u.uas).value,
          wcs.proj_plane_pixel_scales()[1].to(u.uas).value)
pixel_sr = (header["PIXSCALE"] * u.uas).to(u.rad).value ** 2
flux = (data.sum() * pixel_sr * unit * u.sr).to(u.Jy).value
print(header["FREQ"], header["PIXSCALE"], scales[0], scales[1], flux)
"#;
    let out = Command::new(python())
        .args(["-c", script, fits.to_str().unwrap()])
        .output()
        .expect("run python");
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let n: Vec<f64> = text
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(n[0], 230e9);
    // 30 M over 40 rows of 4.063e6 M☉ at 7778 pc: 128/40 × 1.2085 µas.
    assert!((n[1] - 3.2 * 1.2085).abs() < 3e-3, "{}", n[1]);
    assert!((n[2] / n[1] - 1.0).abs() < 1e-9 && (n[3] / n[1] - 1.0).abs() < 1e-9);
    assert!(
        (n[4] / flux - 1.0).abs() < 1e-6,
        "astropy {} Jy, stats {flux} Jy",
        n[4]
    );
}
