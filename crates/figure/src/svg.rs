//! The vector back end: each primitive becomes one SVG element (SVG 1.1), with the same
//! dash patterns, opacities and clip rectangles as the raster figure.

use super::{Canvas, Dash, HAlign, Label, Pen, Rect, Rgb, VAlign};
use std::fmt::Write;
use std::path::Path;

/// An SVG document being written.
pub struct SvgCanvas {
    width: u32,
    height: u32,
    body: String,
    labels: Vec<Label>,
    clips: Vec<Rect>,
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// Text content with the characters XML reserves escaped.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Shortest decimal of a pixel coordinate to 1/100 px, far below what a viewer shows.
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

impl SvgCanvas {
    pub fn new(width: u32, height: u32) -> SvgCanvas {
        SvgCanvas {
            width,
            height,
            body: String::new(),
            labels: Vec::new(),
            clips: Vec::new(),
        }
    }

    fn clip_id(&mut self, rect: Rect) -> usize {
        match self.clips.iter().position(|r| *r == rect) {
            Some(i) => i,
            None => {
                self.clips.push(rect);
                self.clips.len() - 1
            }
        }
    }

    /// The finished document.
    pub fn into_string(self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            // xml:space keeps the titles' double spaces, which XML would collapse.
            r#"<svg xmlns="http://www.w3.org/2000/svg" xml:space="preserve" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
            w = self.width,
            h = self.height
        );
        if !self.clips.is_empty() {
            s.push_str("<defs>\n");
            for (i, r) in self.clips.iter().enumerate() {
                let _ = writeln!(
                    s,
                    r#"<clipPath id="clip{i}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
                    num(r.0),
                    num(r.1),
                    num(r.2 - r.0),
                    num(r.3 - r.1)
                );
            }
            s.push_str("</defs>\n");
        }
        s.push_str(&self.body);
        for l in &self.labels {
            let anchor = match l.h {
                HAlign::Left => "start",
                HAlign::Center => "middle",
                HAlign::Right => "end",
            };
            let baseline = match l.v {
                VAlign::Top => "text-before-edge",
                VAlign::Center => "central",
                VAlign::Bottom => "text-after-edge",
            };
            let rotate = if l.vertical {
                format!(r#" transform="rotate(-90 {} {})""#, num(l.x), num(l.y))
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" font-family="DejaVu Sans, sans-serif" font-size="{}" fill="{}" text-anchor="{anchor}" dominant-baseline="{baseline}"{rotate}>{}</text>"#,
                num(l.x),
                num(l.y),
                num(l.size.max(6.0)),
                hex(l.color),
                escape(&l.text)
            );
        }
        s.push_str("</svg>\n");
        s
    }

    pub fn write(self, path: &Path) -> Result<(), String> {
        std::fs::write(path, self.into_string())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}

impl Canvas for SvgCanvas {
    fn fill_rect(&mut self, rect: Rect, color: Rgb, alpha: f64) {
        let _ = writeln!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" fill-opacity="{}"/>"#,
            num(rect.0),
            num(rect.1),
            num(rect.2 - rect.0),
            num(rect.3 - rect.1),
            hex(color),
            num(alpha)
        );
    }

    fn fill_circle(&mut self, centre: (f64, f64), radius: f64, color: Rgb, alpha: f64) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{}" cy="{}" r="{}" fill="{}" fill-opacity="{}"/>"#,
            num(centre.0),
            num(centre.1),
            num(radius),
            hex(color),
            num(alpha)
        );
    }

    fn stroke(&mut self, points: &[(f64, f64)], closed: bool, pen: &Pen, clip: Option<Rect>) {
        if points.is_empty() {
            return;
        }
        let mut d = String::new();
        for (i, p) in points.iter().enumerate() {
            let _ = write!(
                d,
                "{}{} {}",
                if i == 0 { "M" } else { " L" },
                num(p.0),
                num(p.1)
            );
        }
        // A single point is a zero-length line: its round caps make a dot.
        if points.len() == 1 {
            let _ = write!(d, " L{} {}", num(points[0].0), num(points[0].1));
        }
        if closed {
            d.push_str(" Z");
        }
        let (dash, cap) = match pen.dash {
            Dash::Solid => (
                String::new(),
                if points.len() == 1 { "round" } else { "butt" },
            ),
            Dash::Dashed { on, off } => (
                format!(r#" stroke-dasharray="{} {}""#, num(on), num(off)),
                "butt",
            ),
            Dash::Dotted { spacing } => (
                format!(r#" stroke-dasharray="0 {}""#, num(spacing)),
                "round",
            ),
        };
        let clip = match clip {
            Some(r) => format!(r#" clip-path="url(#clip{})""#, self.clip_id(r)),
            None => String::new(),
        };
        let _ = writeln!(
            self.body,
            r#"<path d="{d}" fill="none" stroke="{}" stroke-opacity="{}" stroke-width="{}" stroke-linecap="{cap}" stroke-linejoin="round"{dash}{clip}/>"#,
            hex(pen.color),
            num(pen.alpha),
            num(pen.width)
        );
    }

    fn text(&mut self, label: Label) {
        self.labels.push(label);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_become_elements() {
        let mut c = SvgCanvas::new(200, 100);
        c.fill_rect((0.0, 0.0, 200.0, 100.0), (6, 9, 22), 1.0);
        let pen = Pen {
            color: (255, 150, 205),
            alpha: 0.95,
            width: 1.6,
            dash: Dash::Dashed { on: 9.0, off: 6.0 },
        };
        c.stroke(
            &[(10.0, 10.0), (50.5, 20.25)],
            false,
            &pen,
            Some((5.0, 5.0, 95.0, 95.0)),
        );
        c.text(Label {
            text: "a < b & c".into(),
            x: 100.0,
            y: 50.0,
            size: 12.0,
            color: (1, 2, 3),
            h: HAlign::Center,
            v: VAlign::Top,
            vertical: true,
        });
        let s = c.into_string();
        assert!(
            s.contains(
                r##"<rect x="0" y="0" width="200" height="100" fill="#060916" fill-opacity="1"/>"##
            ),
            "{s}"
        );
        assert!(s.contains(r##"<path d="M10 10 L50.5 20.25" fill="none" stroke="#ff96cd" stroke-opacity="0.95" stroke-width="1.6" stroke-linecap="butt" stroke-linejoin="round" stroke-dasharray="9 6" clip-path="url(#clip0)"/>"##), "{s}");
        assert!(s.contains(
            r##"<clipPath id="clip0"><rect x="5" y="5" width="90" height="90"/></clipPath>"##
        ));
        assert!(
            s.contains(r##"transform="rotate(-90 100 50)">a &lt; b &amp; c</text>"##),
            "{s}"
        );
        assert!(s.trim_end().ends_with("</svg>"));
    }
}
