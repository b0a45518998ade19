//! `gargantua geodesics`: the classic figure of light rays in the equatorial plane,
//! drawn by [`figure::geodesics`]. This module checks the options and the
//! output file name and writes the file in one piece.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use figure::geodesics::Figure;
pub use figure::geodesics::{GeodesicsOptions, GeodesicsSummary};
use spacetime::Spacetime;
use std::path::Path;

/// Traces the fan and draws it to `output` (`.png` or `.svg`). The file is written
/// to a temporary name next to `output` and renamed, so a failure leaves no partial file.
pub fn draw(
    spacetime: &Spacetime,
    title: &str,
    options: &GeodesicsOptions,
    output: &Path,
) -> Result<GeodesicsSummary, String> {
    validate(options)?;
    let format = output_format(output)?;
    media::output::check_output_directory(output)?;
    let figure = Figure::trace(spacetime, title, options)?;
    media::output::write_atomically(output, |tmp| match format {
        Format::Png => figure.png().and_then(|c| c.write(tmp)),
        Format::Svg => figure.svg().and_then(|c| c.write(tmp)),
    })?;
    Ok(figure.summary())
}

fn validate(o: &GeodesicsOptions) -> Result<(), String> {
    if !(1..=2000).contains(&o.rays) {
        return Err(format!(
            "`rays` must be between 1 and 2000 (got {})",
            o.rays
        ));
    }
    if !(o.extent.is_finite() && o.extent > 0.0) {
        return Err(format!(
            "`extent` must be a positive finite number of M (got {})",
            o.extent
        ));
    }
    if !(o.max_impact.is_finite() && o.max_impact >= 0.0) {
        return Err(format!(
            "`max_impact` must be a finite number of M, zero or more (got {})",
            o.max_impact
        ));
    }
    for (name, v) in [("width", o.width), ("height", o.height)] {
        if !(100..=8000).contains(&v) {
            return Err(format!(
                "`{name}` must be between 100 and 8000 pixels (got {v})"
            ));
        }
    }
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

fn output_format(output: &Path) -> Result<Format, String> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        Some(e) => Err(format!(
            "unsupported output format `.{e}` for {}: use a file name ending in .png or .svg",
            output.display()
        )),
        None => Err(format!(
            "output {} has no extension: use a file name ending in .png or .svg",
            output.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn temp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("gargantua-geodesics-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_the_figure_under_its_name_only() {
        let dir = temp_dir("draw");
        let st = Spacetime::kerr(1.0, 0.9);
        let options = GeodesicsOptions {
            rays: 15,
            width: 400,
            height: 300,
            ..Default::default()
        };
        for name in ["fan.png", "fan.SVG"] {
            let out = dir.join(name);
            let summary = draw(&st, "Kerr  a = 0.9 M", &options, &out).unwrap();
            assert_eq!(summary.rays, 15);
            assert_eq!(summary.captured + summary.escaped + summary.other, 15);
            assert!(summary.captured > 0 && summary.escaped > 0);
            if name.ends_with("png") {
                let image = image::open(&out).unwrap();
                assert_eq!((image.width(), image.height()), (400, 300));
            } else {
                let svg = std::fs::read_to_string(&out).unwrap();
                assert!(svg.contains(r#"width="400" height="300""#));
                assert!(svg.contains(">Kerr  a = 0.9 M</text>"));
            }
        }
        // No temporary files left behind.
        let mut left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        left.sort();
        assert_eq!(left, ["fan.SVG", "fan.png"], "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_extension_and_options_are_errors() {
        let dir = temp_dir("bad");
        let st = Spacetime::schwarzschild(1.0);
        let o = GeodesicsOptions::default();
        let e = draw(&st, "x", &o, &dir.join("fan.jpg")).unwrap_err();
        assert!(
            e.contains(".jpg") && e.contains(".png") && e.contains(".svg"),
            "{e}"
        );
        let e = draw(&st, "x", &o, &dir.join("fan")).unwrap_err();
        assert!(e.contains(".png"), "{e}");
        let e = draw(&st, "x", &o, &dir.join("missing/fan.png")).unwrap_err();
        assert!(e.contains("does not exist"), "{e}");
        for (opts, word) in [
            (
                GeodesicsOptions {
                    rays: 0,
                    ..o.clone()
                },
                "rays",
            ),
            (
                GeodesicsOptions {
                    rays: 2001,
                    ..o.clone()
                },
                "rays",
            ),
            (
                GeodesicsOptions {
                    extent: 0.0,
                    ..o.clone()
                },
                "extent",
            ),
            (
                GeodesicsOptions {
                    extent: f64::NAN,
                    ..o.clone()
                },
                "extent",
            ),
            (
                GeodesicsOptions {
                    max_impact: f64::INFINITY,
                    ..o.clone()
                },
                "max_impact",
            ),
            (
                GeodesicsOptions {
                    width: 99,
                    ..o.clone()
                },
                "width",
            ),
            (
                GeodesicsOptions {
                    height: 8001,
                    ..o.clone()
                },
                "height",
            ),
        ] {
            let e = draw(&st, "x", &opts, &dir.join("fan.png")).unwrap_err();
            assert!(e.contains(word), "{e}");
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
