//! The raster back end: geometry by tiny-skia (anti-aliased, composited in 8-bit sRGB
//! as browsers composite SVG), then the text by plotters onto the finished image.

use super::{Canvas, Dash, HAlign, Label, Pen, Rect, Rgb, VAlign};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use tiny_skia::{
    FillRule, LineCap, LineJoin, Mask, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform,
};

/// A raster figure of fixed size on an opaque background.
pub struct PngCanvas {
    pixmap: Pixmap,
    labels: Vec<Label>,
    /// Clip masks already built, by rectangle (a figure clips to one or two).
    masks: Vec<(Rect, Mask)>,
}

fn paint(color: Rgb, alpha: f64) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(
        color.0,
        color.1,
        color.2,
        (alpha.clamp(0.0, 1.0) * 255.0).round() as u8,
    );
    p.anti_alias = true;
    p
}

impl PngCanvas {
    /// `None` for a size tiny-skia cannot allocate (zero or too large).
    pub fn new(width: u32, height: u32) -> Option<PngCanvas> {
        Some(PngCanvas {
            pixmap: Pixmap::new(width, height)?,
            labels: Vec::new(),
            masks: Vec::new(),
        })
    }

    fn mask(&mut self, rect: Rect) -> Option<usize> {
        if let Some(i) = self.masks.iter().position(|(r, _)| *r == rect) {
            return Some(i);
        }
        let mut mask = Mask::new(self.pixmap.width(), self.pixmap.height())?;
        let r =
            tiny_skia::Rect::from_ltrb(rect.0 as f32, rect.1 as f32, rect.2 as f32, rect.3 as f32)?;
        mask.fill_path(
            &PathBuilder::from_rect(r),
            FillRule::Winding,
            true,
            Transform::identity(),
        );
        self.masks.push((rect, mask));
        Some(self.masks.len() - 1)
    }

    /// The finished image, 8-bit RGB, rows top to bottom, with the text drawn.
    pub fn into_rgb(self) -> Result<(u32, u32, Vec<u8>), String> {
        let (w, h) = (self.pixmap.width(), self.pixmap.height());
        // The background is opaque, so the premultiplied pixels are the colours.
        let mut rgb: Vec<u8> = self
            .pixmap
            .pixels()
            .iter()
            .flat_map(|p| [p.red(), p.green(), p.blue()])
            .collect();
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            super::font_ready()?;
            for label in &self.labels {
                draw_label(&area, label)?;
            }
            area.present()
                .map_err(|e| format!("cannot draw text: {e}"))?;
        }
        Ok((w, h, rgb))
    }

    /// Writes the image as PNG to `path`.
    pub fn write(self, path: &Path) -> Result<(), String> {
        let (w, h, rgb) = self.into_rgb()?;
        image::save_buffer_with_format(
            path,
            &rgb,
            w,
            h,
            image::ColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}

/// Draws one label with plotters (the same font and anchors in every raster figure).
pub(crate) fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    label: &Label,
) -> Result<(), String> {
    let mut font = ("sans-serif", label.size.max(6.0)).into_font();
    if label.vertical {
        font = font.transform(FontTransform::Rotate270);
    }
    let h = match label.h {
        HAlign::Left => HPos::Left,
        HAlign::Center => HPos::Center,
        HAlign::Right => HPos::Right,
    };
    let v = match label.v {
        VAlign::Top => VPos::Top,
        VAlign::Center => VPos::Center,
        VAlign::Bottom => VPos::Bottom,
    };
    let color = RGBColor(label.color.0, label.color.1, label.color.2);
    let style = TextStyle::from(font).color(&color).pos(Pos::new(h, v));
    area.draw(&Text::new(
        label.text.clone(),
        (label.x.round() as i32, label.y.round() as i32),
        style,
    ))
    .map_err(|e| format!("cannot draw text: {e}"))
}

impl Canvas for PngCanvas {
    fn fill_rect(&mut self, rect: Rect, color: Rgb, alpha: f64) {
        if let Some(r) =
            tiny_skia::Rect::from_ltrb(rect.0 as f32, rect.1 as f32, rect.2 as f32, rect.3 as f32)
        {
            self.pixmap
                .fill_rect(r, &paint(color, alpha), Transform::identity(), None);
        }
    }

    fn fill_circle(&mut self, centre: (f64, f64), radius: f64, color: Rgb, alpha: f64) {
        if let Some(path) =
            PathBuilder::from_circle(centre.0 as f32, centre.1 as f32, radius as f32)
        {
            self.pixmap.fill_path(
                &path,
                &paint(color, alpha),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    fn stroke(&mut self, points: &[(f64, f64)], closed: bool, pen: &Pen, clip: Option<Rect>) {
        let Some((first, rest)) = points.split_first() else {
            return;
        };
        let mut pb = PathBuilder::new();
        pb.move_to(first.0 as f32, first.1 as f32);
        for p in rest {
            pb.line_to(p.0 as f32, p.1 as f32);
        }
        // A single point is a zero-length line: its round caps make a dot.
        if rest.is_empty() {
            pb.line_to(first.0 as f32, first.1 as f32);
        }
        if closed {
            pb.close();
        }
        let Some(path) = pb.finish() else { return };
        let (dash, cap) = match pen.dash {
            Dash::Solid => (
                None,
                if rest.is_empty() {
                    LineCap::Round
                } else {
                    LineCap::Butt
                },
            ),
            Dash::Dashed { on, off } => (
                StrokeDash::new(vec![on as f32, off as f32], 0.0),
                LineCap::Butt,
            ),
            // Zero-length dashes with round caps are dots of the line's width.
            Dash::Dotted { spacing } => (
                StrokeDash::new(vec![0.0, spacing as f32], 0.0),
                LineCap::Round,
            ),
        };
        let stroke = Stroke {
            width: pen.width as f32,
            line_cap: cap,
            line_join: LineJoin::Round,
            dash,
            ..Stroke::default()
        };
        let mask = clip.and_then(|r| self.mask(r));
        let mask = mask.map(|i| &self.masks[i].1);
        self.pixmap.stroke_path(
            &path,
            &paint(pen.color, pen.alpha),
            &stroke,
            Transform::identity(),
            mask,
        );
    }

    fn text(&mut self, label: Label) {
        self.labels.push(label);
    }
}
