//! Figures drawn from a few vector primitives: filled rectangles and circles, stroked
//! polylines (solid, dashed or dotted, optionally clipped to a rectangle) and text.
//!
//! One [`Canvas`] trait, two back ends: [`png::PngCanvas`] rasterises with tiny-skia
//! (anti-aliased paths; text by plotters with the embedded DejaVu Sans) and
//! [`svg::SvgCanvas`] writes the same primitives as SVG elements, so both files show the
//! same elements. [`geodesics`] is the `gargantua geodesics` figure, with the fan of
//! rays it draws traced in [`fan`].
//!
//! The crate's job is figures of rays, not pictures of the sky: it depends on
//! `spacetime` (the rays, their fates and the spacetime's orbits) and the drawing
//! crates only, and nothing of the renderer.

pub mod fan;
pub mod geodesics;
pub mod png;
pub mod svg;

/// An 8-bit sRGB colour.
pub type Rgb = (u8, u8, u8);

/// How a polyline is stroked. Lengths are in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dash {
    Solid,
    /// Dashes `on` long separated by gaps `off`; the pattern runs on across vertices.
    Dashed {
        on: f64,
        off: f64,
    },
    /// Round dots of the line's width, `spacing` apart (centre to centre).
    Dotted {
        spacing: f64,
    },
}

/// Colour, opacity, width and dash pattern of a stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pen {
    pub color: Rgb,
    pub alpha: f64,
    pub width: f64,
    pub dash: Dash,
}

/// Horizontal anchor of a text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical anchor of a text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VAlign {
    Top,
    Center,
    Bottom,
}

/// A line of text anchored at (x, y) pixels; `vertical` reads bottom to top.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub text: String,
    pub x: f64,
    pub y: f64,
    pub size: f64,
    pub color: Rgb,
    pub h: HAlign,
    pub v: VAlign,
    pub vertical: bool,
}

/// A rectangle (x0, y0, x1, y1) in pixels, x0 < x1 and y0 < y1.
pub type Rect = (f64, f64, f64, f64);

/// The drawing operations of a figure, in pixels from the top left corner. Later
/// operations paint over earlier ones; text is drawn over all the geometry.
pub trait Canvas {
    fn fill_rect(&mut self, rect: Rect, color: Rgb, alpha: f64);
    fn fill_circle(&mut self, centre: (f64, f64), radius: f64, color: Rgb, alpha: f64);
    /// A polyline (closed back to its first point when `closed`), painted as one shape:
    /// it never darkens where it overlaps itself. `clip` limits it to a rectangle.
    fn stroke(&mut self, points: &[(f64, f64)], closed: bool, pen: &Pen, clip: Option<Rect>);
    fn text(&mut self, label: Label);
}

/// The embedded font, registered with plotters once as "sans-serif".
pub(crate) fn font_ready() -> Result<(), String> {
    static FONT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| "the embedded DejaVu Sans font could not be loaded".to_string())
    })
    .clone()
}

/// Width in pixels of `text` set in the embedded font at `size` pixels (an estimate of
/// 0.55 em a character if the font cannot measure it).
pub fn text_width(text: &str, size: f64) -> f64 {
    use plotters::style::IntoFont;
    ("sans-serif", size)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as f64)
        .unwrap_or(0.55 * size * text.chars().count() as f64)
}

/// A number with up to 3 significant decimals and a proper minus sign.
pub fn fmt_num(v: f64) -> String {
    let s = if v == v.round() && v.abs() < 1e6 {
        format!("{}", v as i64)
    } else if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s.replace('-', "−")
    }
}

/// A "nice" tick step (1, 2 or 5 × 10ⁿ) giving about 8 ticks over ±`half_range`.
pub fn tick_step(half_range: f64) -> f64 {
    let raw = 2.0 * half_range / 8.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_ticks() {
        assert_eq!(fmt_num(-2.0), "−2");
        assert_eq!(fmt_num(0.9), "0.9");
        assert_eq!(fmt_num(5.196152), "5.196");
        assert_eq!(fmt_num(-0.0001), "0");
        assert_eq!(fmt_num(12.5), "12.5");
        assert_eq!(tick_step(20.0), 5.0);
        assert_eq!(tick_step(10.0), 2.0);
        assert_eq!(tick_step(3.0), 1.0);
        assert_eq!(tick_step(300.0), 100.0);
    }

    #[test]
    fn text_is_measured_in_the_embedded_font() {
        font_ready().unwrap();
        let w = text_width("photon orbit", 20.0);
        // DejaVu Sans sets lower-case text at about 0.55 em a character.
        assert!(w > 0.4 * 20.0 * 12.0 && w < 0.7 * 20.0 * 12.0, "{w}");
        assert!(text_width("iiii", 20.0) < text_width("WWWW", 20.0));
    }
}
