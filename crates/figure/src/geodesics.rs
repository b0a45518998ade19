//! The `gargantua geodesics` figure: light rays in the equatorial plane.
//!
//! The fan of rays ([`super::fan`]) is drawn coloured by its fate over the features of
//! the spacetime:
//! - Kerr–Newman family: Kerr–Schild x, y (on the equator a Boyer–Lindquist circle of
//!   radius r is the Cartesian circle √(r² + a²)). The outer horizon is filled black,
//!   the equatorial photon orbits are dashed and the ISCOs dotted (prograde and
//!   retrograde). A naked ring singularity is drawn as a thin magenta circle.
//! - Ellis wormhole: the isotropic chart is not drawn directly (far out its radius is
//!   twice the physical distance). Points are drawn at their circumferential (area)
//!   radius ρ = ½(R + b₀²/R) = √(ℓ² + b₀²) along their direction, so the throat is the
//!   circle ρ = b₀ and distances far away are physical. Points on the far side (R < b₀)
//!   are first mapped by the antipodal inversion x → −b₀² x/R² (an isometry onto our
//!   side), so a ray that goes through the throat visibly *continues* on the other side
//!   of the throat circle; those parts are drawn dashed in another colour.
//! - Custom metrics: their Cartesian chart x, y, with the horizon and orbit radii as
//!   plain circles.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub use super::fan::GeodesicsSummary;
use super::fan::{self, FanGeometry, Features, PlotMap, TracedRay};
use super::png::PngCanvas;
use super::svg::SvgCanvas;
use super::{fmt_num, text_width, tick_step, Canvas, Dash, HAlign, Label, Pen, Rect, Rgb, VAlign};
use spacetime::{Direction, Fate, Spacetime};

/// Settings of the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct GeodesicsOptions {
    /// Number of rays in the fan.
    pub rays: usize,
    /// Half-width of the plotted square, in units of M (of the shorter side when the
    /// image is not square).
    pub extent: f64,
    /// Impact parameters span [−max_impact, max_impact] (in units of M).
    pub max_impact: f64,
    /// Image width in pixels (SVG uses the same size).
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Default for GeodesicsOptions {
    fn default() -> Self {
        GeodesicsOptions {
            rays: 41,
            extent: 20.0,
            max_impact: 12.0,
            width: 1200,
            height: 1200,
        }
    }
}

/// A traced fan, ready to be drawn.
pub struct Figure<'a> {
    spacetime: &'a Spacetime,
    title: String,
    options: GeodesicsOptions,
    layout: Layout,
    features: Features,
    rays: Vec<TracedRay>,
    summary: GeodesicsSummary,
}

impl<'a> Figure<'a> {
    /// Traces the fan of `options` (checked by the caller: at least one ray, a positive
    /// extent, a size tiny-skia can allocate). An empty `title` is the spacetime's name
    /// and parameters.
    pub fn trace(
        spacetime: &'a Spacetime,
        title: &str,
        options: &GeodesicsOptions,
    ) -> Result<Figure<'a>, String> {
        let mut features = Features::of(spacetime);
        let layout = Layout::new(options);
        features.keep_visible(layout.xr.hypot(layout.yr));
        let map = PlotMap::of(spacetime);
        let geometry = FanGeometry::new(spacetime, layout.xr, layout.yr, &features);
        let rays: Vec<TracedRay> =
            fan::impact_parameters(spacetime, options.rays, options.max_impact)
                .iter()
                .map(|&b| fan::trace_ray(spacetime, &map, &geometry, b))
                .collect::<Result<_, _>>()?;
        let summary = fan::summarize(&rays);
        let title = if title.trim().is_empty() {
            default_title(spacetime)
        } else {
            title.to_string()
        };
        Ok(Figure {
            spacetime,
            title,
            options: options.clone(),
            layout,
            features,
            rays,
            summary,
        })
    }

    pub fn summary(&self) -> GeodesicsSummary {
        self.summary
    }

    /// The figure as a raster image.
    pub fn png(&self) -> Result<PngCanvas, String> {
        let mut canvas =
            PngCanvas::new(self.options.width, self.options.height).ok_or_else(|| {
                format!(
                    "cannot allocate a {} × {} image",
                    self.options.width, self.options.height
                )
            })?;
        self.paint(&mut canvas)?;
        Ok(canvas)
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<SvgCanvas, String> {
        let mut canvas = SvgCanvas::new(self.options.width, self.options.height);
        self.paint(&mut canvas)?;
        Ok(canvas)
    }
}

fn default_title(st: &Spacetime) -> String {
    match st {
        Spacetime::Flat => "Flat spacetime".into(),
        Spacetime::KerrNewman(kn) => {
            let mut s = if kn.spin == 0.0 && kn.charge == 0.0 {
                "Schwarzschild".to_string()
            } else if kn.charge == 0.0 {
                "Kerr".to_string()
            } else if kn.spin == 0.0 {
                "Reissner–Nordström".to_string()
            } else {
                "Kerr–Newman".to_string()
            };
            s += &format!("  M = {}", fmt_num(kn.mass));
            if kn.spin != 0.0 {
                s += &format!("  a = {}", fmt_num(kn.spin));
            }
            if kn.charge != 0.0 {
                s += &format!("  Q = {}", fmt_num(kn.charge));
            }
            s
        }
        Spacetime::Ellis(e) => format!("Ellis wormhole  b₀ = {}", fmt_num(e.throat)),
        Spacetime::Custom(_) => "Custom metric".into(),
    }
}

pub const BACKGROUND: Rgb = (6, 9, 22);
const FRAME: Rgb = (92, 102, 134);
const GRID: Rgb = (150, 165, 210);
const TICK_TEXT: Rgb = (168, 178, 204);
const TITLE_TEXT: Rgb = (236, 239, 246);
const SUBTITLE_TEXT: Rgb = (142, 153, 186);
/// Rays by fate, and those parts of them on the far side (the wormhole's other
/// universe, Kerr's r < 0 sheet).
pub const ESCAPED: Rgb = (255, 198, 112);
pub const CAPTURED: Rgb = (255, 98, 62);
pub const OTHER: Rgb = (196, 142, 255);
pub const FAR_SIDE: Rgb = (104, 208, 255);
pub const HORIZON_RIM: Rgb = (150, 160, 190);
pub const THROAT: Rgb = FAR_SIDE;
pub const SINGULARITY: Rgb = (255, 84, 196);

/// Colours of a kind of circular orbit: prograde, retrograde, and the one orbit where
/// both coincide (no spin).
pub struct OrbitColors {
    pub prograde: Rgb,
    pub retrograde: Rgb,
    pub both: Rgb,
}

impl OrbitColors {
    fn of(&self, direction: Option<Direction>) -> Rgb {
        match direction {
            None => self.both,
            Some(Direction::Prograde) => self.prograde,
            Some(Direction::Retrograde) => self.retrograde,
        }
    }
}

pub const PHOTON: OrbitColors = OrbitColors {
    prograde: (135, 215, 255),
    retrograde: (255, 150, 205),
    both: (175, 220, 255),
};
pub const ISCO: OrbitColors = OrbitColors {
    prograde: (125, 238, 168),
    retrograde: (238, 226, 118),
    both: (150, 236, 170),
};

/// Pixel geometry of the figure.
#[derive(Clone, Copy, Debug)]
struct Layout {
    width: f64,
    height: f64,
    /// Size unit: 1 at 1200 px.
    s: f64,
    /// Plot rectangle in pixels.
    left: f64,
    top: f64,
    pw: f64,
    ph: f64,
    /// Half-ranges in data units.
    xr: f64,
    yr: f64,
}

impl Layout {
    fn new(o: &GeodesicsOptions) -> Layout {
        let (w, h) = (o.width as f64, o.height as f64);
        let s = w.min(h) / 1200.0;
        let (left, right, top, bottom) = (92.0 * s, 36.0 * s, 112.0 * s, 78.0 * s);
        let mut left = left;
        let mut top = top;
        let mut pw = (w - left - right).max(10.0);
        let mut ph = (h - top - bottom).max(10.0);
        // A nearly square area gets a square plot (centred); a clearly oblong one keeps
        // its shape and shows more than `extent` along the long side.
        let aspect = pw / ph;
        if (0.8..=1.25).contains(&aspect) {
            let side = pw.min(ph);
            left += 0.5 * (pw - side);
            top += 0.5 * (ph - side);
            pw = side;
            ph = side;
        }
        let ppm = pw.min(ph) / (2.0 * o.extent);
        Layout {
            width: w,
            height: h,
            s,
            left,
            top,
            pw,
            ph,
            xr: pw / (2.0 * ppm),
            yr: ph / (2.0 * ppm),
        }
    }

    /// Pixel of the data point (x, y).
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.left + (x + self.xr) / (2.0 * self.xr) * self.pw,
            self.top + (self.yr - y) / (2.0 * self.yr) * self.ph,
        )
    }

    fn ppm(&self) -> f64 {
        self.pw / (2.0 * self.xr)
    }

    fn clip_rect(&self) -> Rect {
        (self.left, self.top, self.left + self.pw, self.top + self.ph)
    }
}

/// Line style of a legend entry / drawn element.
#[derive(Clone, Copy, Debug)]
enum Stroke {
    Solid,
    Dashed,
    Dotted,
}

#[derive(Clone, Debug)]
enum Glyph {
    Line {
        color: Rgb,
        alpha: f64,
        width: f64,
        stroke: Stroke,
    },
    Disk {
        fill: Rgb,
        rim: Rgb,
    },
    /// A small filled dot.
    Dot {
        color: Rgb,
    },
    /// No glyph: a small grey note.
    Note,
}

/// A circle of data radius `r` around the origin as a closed pixel polygon.
fn circle_px(layout: &Layout, r: f64) -> Vec<(f64, f64)> {
    circle_points(layout.px(0.0, 0.0), r * layout.ppm())
}

impl Figure<'_> {
    /// The pen of a stroke style at this figure's size.
    fn pen(&self, color: Rgb, alpha: f64, width: f64, stroke: Stroke) -> Pen {
        let s = self.layout.s;
        let dash = match stroke {
            Stroke::Solid => Dash::Solid,
            Stroke::Dashed => Dash::Dashed {
                on: DASH_ON * s,
                off: DASH_OFF * s,
            },
            Stroke::Dotted => Dash::Dotted {
                spacing: dot_spacing(width, s),
            },
        };
        Pen {
            color,
            alpha,
            width,
            dash,
        }
    }

    /// A pixel polyline in the plot, clipped to it; `closed` for circles.
    #[allow(clippy::too_many_arguments)]
    fn stroke_px<C: Canvas>(
        &self,
        c: &mut C,
        pts: &[(f64, f64)],
        closed: bool,
        width: f64,
        color: Rgb,
        alpha: f64,
        stroke: Stroke,
    ) {
        let pen = self.pen(color, alpha, width, stroke);
        c.stroke(pts, closed, &pen, Some(self.layout.clip_rect()));
    }

    /// A solid, unclipped line (grid, ticks, frames, chevrons).
    fn line<C: Canvas>(&self, c: &mut C, pts: &[(f64, f64)], width: f64, color: Rgb, alpha: f64) {
        c.stroke(
            pts,
            false,
            &self.pen(color, alpha, width, Stroke::Solid),
            None,
        );
    }

    fn paint<C: Canvas>(&self, c: &mut C) -> Result<(), String> {
        super::font_ready()?;
        let l = self.layout;
        let s = l.s;
        let f = &self.features;
        c.fill_rect((0.0, 0.0, l.width, l.height), BACKGROUND, 1.0);

        // Grid, frame and ticks.
        let step = tick_step(l.xr.min(l.yr));
        // Thin axis-parallel lines on pixel centres stay crisp.
        let snap = |v: f64| v.floor() + 0.5;
        let (x0, y0, x1, y1) = l.clip_rect();
        let (x0, y0, x1, y1) = (snap(x0), snap(y0), snap(x1), snap(y1));
        let tick_size = 15.0 * s;
        let fmt_tick = |v: f64| fmt_num((v / step).round() * step);
        let mut k = (-l.xr / step).ceil() as i64;
        while (k as f64) * step <= l.xr + 1e-9 * step {
            let v = k as f64 * step;
            let px = snap(l.px(v, 0.0).0);
            self.line(
                c,
                &[(px, y0), (px, y1)],
                1.0 * s,
                GRID,
                if k == 0 { 0.09 } else { 0.04 },
            );
            self.line(c, &[(px, y1), (px, y1 + 6.0 * s)], 1.2 * s, FRAME, 1.0);
            c.text(Label {
                text: fmt_tick(v),
                x: px,
                y: y1 + 10.0 * s,
                size: tick_size,
                color: TICK_TEXT,
                h: HAlign::Center,
                v: VAlign::Top,
                vertical: false,
            });
            k += 1;
        }
        let mut k = (-l.yr / step).ceil() as i64;
        while (k as f64) * step <= l.yr + 1e-9 * step {
            let v = k as f64 * step;
            let py = snap(l.px(0.0, v).1);
            self.line(
                c,
                &[(x0, py), (x1, py)],
                1.0 * s,
                GRID,
                if k == 0 { 0.09 } else { 0.04 },
            );
            self.line(c, &[(x0 - 6.0 * s, py), (x0, py)], 1.2 * s, FRAME, 1.0);
            c.text(Label {
                text: fmt_tick(v),
                x: x0 - 10.0 * s,
                y: py,
                size: tick_size,
                color: TICK_TEXT,
                h: HAlign::Right,
                v: VAlign::Center,
                vertical: false,
            });
            k += 1;
        }
        let (xl, yl) = match self.spacetime {
            Spacetime::Ellis(_) => (
                "x / M   (circumferential radius along each direction)",
                "y / M",
            ),
            Spacetime::KerrNewman(kn) if kn.spin != 0.0 => ("x / M   (Kerr–Schild)", "y / M"),
            _ => ("x / M", "y / M"),
        };
        c.text(Label {
            text: xl.into(),
            x: x0 + 0.5 * l.pw,
            y: y1 + 38.0 * s,
            size: 18.0 * s,
            color: TICK_TEXT,
            h: HAlign::Center,
            v: VAlign::Top,
            vertical: false,
        });
        c.text(Label {
            text: yl.into(),
            x: x0 - 62.0 * s,
            y: y0 + 0.5 * l.ph,
            size: 18.0 * s,
            color: TICK_TEXT,
            h: HAlign::Center,
            v: VAlign::Center,
            vertical: true,
        });

        // Features under the rays: wormhole throat interior, horizon.
        let origin = l.px(0.0, 0.0);
        let ppm = l.ppm();
        if let Some(b0) = f.throat {
            c.fill_circle(origin, b0 * ppm, THROAT, 0.10);
        }
        if let Some((rh, _)) = f.horizon {
            c.fill_circle(origin, rh * ppm + 2.5 * s, CAPTURED, 0.10);
            c.fill_circle(origin, rh * ppm, (0, 0, 0), 1.0);
        }

        // Rays.
        let ray_w = 1.35 * s;
        for ray in &self.rays {
            let (color, alpha) = match ray.fate {
                Fate::Horizon => (CAPTURED, 0.85),
                Fate::Escaped { .. } => (ESCAPED, 0.72),
                _ => (OTHER, 0.85),
            };
            // Split into runs on one side; a run on the far side is drawn dashed.
            let mut i = 0;
            let pts = &ray.points;
            while i < pts.len() {
                let far = pts[i].far;
                let mut j = i;
                while j < pts.len() && pts[j].far == far {
                    j += 1;
                }
                // Join to the next run when the map is continuous across (Kerr sheets).
                let end = if j < pts.len() && matches!(self.spacetime, Spacetime::KerrNewman(_)) {
                    j + 1
                } else {
                    j
                };
                let px: Vec<(f64, f64)> = pts[i..end].iter().map(|p| l.px(p.x, p.y)).collect();
                if far {
                    self.stroke_px(c, &px, false, ray_w * 1.1, FAR_SIDE, 0.85, Stroke::Dashed);
                } else {
                    self.stroke_px(c, &px, false, ray_w, color, alpha, Stroke::Solid);
                }
                if i == 0 {
                    // A chevron where the incoming ray crosses x = −0.8 × half-range.
                    let xa = l.px(-0.8 * l.xr, 0.0).0;
                    if let Some(k) = px.windows(2).position(|w| w[0].0 < xa && w[1].0 >= xa) {
                        let (p, q) = (px[k], px[k + 1]);
                        let t = (xa - p.0) / (q.0 - p.0);
                        let at = (xa, p.1 + t * (q.1 - p.1));
                        let (_, _, _, ymax) = l.clip_rect();
                        if at.1 > l.top && at.1 < ymax {
                            self.line(
                                c,
                                &chevron(at, (q.0 - p.0, q.1 - p.1), 7.0 * s),
                                ray_w,
                                color,
                                alpha,
                            );
                        }
                    }
                }
                i = j;
            }
        }

        // Circles on top of the rays.
        if let Some((rh, _)) = f.horizon {
            self.stroke_px(
                c,
                &circle_px(&l, rh),
                true,
                1.3 * s,
                HORIZON_RIM,
                0.9,
                Stroke::Solid,
            );
        }
        if let Some(b0) = f.throat {
            self.stroke_px(
                c,
                &circle_px(&l, b0),
                true,
                1.8 * s,
                THROAT,
                0.95,
                Stroke::Solid,
            );
        }
        if let Some(ring) = f.singularity {
            if ring > 0.0 {
                self.stroke_px(
                    c,
                    &circle_px(&l, ring),
                    true,
                    1.8 * s,
                    SINGULARITY,
                    0.95,
                    Stroke::Solid,
                );
            } else {
                c.fill_circle(origin, 3.5 * s, SINGULARITY, 1.0);
            }
        }
        for &(d, r, _) in &f.photon {
            self.stroke_px(
                c,
                &circle_px(&l, r),
                true,
                1.6 * s,
                PHOTON.of(d),
                0.95,
                Stroke::Dashed,
            );
        }
        for &(d, r, _) in &f.isco {
            self.stroke_px(
                c,
                &circle_px(&l, r),
                true,
                ISCO_WIDTH * s,
                ISCO.of(d),
                0.95,
                Stroke::Dotted,
            );
        }

        // Frame.
        self.line(
            c,
            &[(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
            (1.2 * s).max(1.0),
            FRAME,
            1.0,
        );

        // Title and subtitle.
        c.text(Label {
            text: self.title.clone(),
            x: l.left + 0.5 * l.pw,
            y: 26.0 * s,
            size: 34.0 * s,
            color: TITLE_TEXT,
            h: HAlign::Center,
            v: VAlign::Top,
            vertical: false,
        });
        c.text(Label {
            text: self.subtitle(),
            x: l.left + 0.5 * l.pw,
            y: 70.0 * s,
            size: 17.0 * s,
            color: SUBTITLE_TEXT,
            h: HAlign::Center,
            v: VAlign::Top,
            vertical: false,
        });

        self.legend(c);
        Ok(())
    }

    fn subtitle(&self) -> String {
        let sm = &self.summary;
        let mut parts = vec![format!(
            "{} rays from the left, impact parameter −{m}…{m} M",
            sm.rays,
            m = fmt_num(self.options.max_impact)
        )];
        let mut fates = Vec::new();
        if sm.captured > 0 || self.features.horizon.is_some() {
            fates.push(format!("{} captured", sm.captured));
        }
        fates.push(format!("{} escaped", sm.escaped));
        if sm.other > 0 {
            fates.push(format!("{} other", sm.other));
        }
        parts.push(fates.join(", "));
        if self.features.spin_sign != 0.0 {
            parts.push(if self.features.spin_sign > 0.0 {
                "hole turns counter-clockwise: prograde rays pass below".into()
            } else {
                "hole turns clockwise: prograde rays pass above".into()
            });
        }
        if let Spacetime::Ellis(_) = self.spacetime {
            let through = self
                .rays
                .iter()
                .filter(|r| matches!(r.fate, Fate::Escaped { universe: -1, .. }))
                .count();
            parts.push(format!("{through} through the throat"));
        }
        parts.join("   ·   ")
    }

    fn legend<C: Canvas>(&self, c: &mut C) {
        let l = self.layout;
        let s = l.s;
        let f = &self.features;
        let mut rays: Vec<(Glyph, String)> = Vec::new();
        let mut circles: Vec<(Glyph, String)> = Vec::new();
        let line = |color, alpha, width, stroke| Glyph::Line {
            color,
            alpha,
            width,
            stroke,
        };
        let has = |pred: &dyn Fn(&Fate) -> bool| self.rays.iter().any(|r| pred(&r.fate));
        if has(&|f| matches!(f, Fate::Escaped { .. })) {
            rays.push((line(ESCAPED, 0.9, 2.0 * s, Stroke::Solid), "escaped".into()));
        }
        if has(&|f| matches!(f, Fate::Horizon)) {
            rays.push((
                line(CAPTURED, 0.95, 2.0 * s, Stroke::Solid),
                "captured by the horizon".into(),
            ));
        }
        if has(&|f| !matches!(f, Fate::Horizon | Fate::Escaped { .. })) {
            let mut names: Vec<&str> = self
                .rays
                .iter()
                .filter(|r| !matches!(r.fate, Fate::Horizon | Fate::Escaped { .. }))
                .map(|r| match r.fate {
                    Fate::Singularity => "hit the singularity",
                    Fate::MaxSteps => "step limit",
                    Fate::Absorbed => "absorbed",
                    Fate::Trapped => "bound orbit",
                    _ => "integration error",
                })
                .collect();
            names.sort();
            names.dedup();
            rays.push((line(OTHER, 0.95, 2.0 * s, Stroke::Solid), names.join(", ")));
        }
        if self.rays.iter().any(|r| r.points.iter().any(|p| p.far)) {
            let label = match self.spacetime {
                Spacetime::Ellis(_) => "beyond the throat (other universe)",
                _ => "on the r < 0 sheet",
            };
            rays.push((line(FAR_SIDE, 0.95, 2.0 * s, Stroke::Dashed), label.into()));
        }
        if let Some((_, r)) = f.horizon {
            circles.push((
                Glyph::Disk {
                    fill: (0, 0, 0),
                    rim: HORIZON_RIM,
                },
                format!("horizon  r₊ = {} M", fmt_num(r)),
            ));
        }
        if let Some(b0) = f.throat {
            circles.push((
                line(THROAT, 0.95, 2.0 * s, Stroke::Solid),
                format!("throat  b₀ = {} M  (photon sphere)", fmt_num(b0)),
            ));
        }
        if let Some(ring) = f.singularity {
            if ring > 0.0 {
                circles.push((
                    line(SINGULARITY, 0.95, 2.0 * s, Stroke::Solid),
                    format!("naked ring singularity  r = 0 (radius {} M)", fmt_num(ring)),
                ));
            } else {
                circles.push((
                    Glyph::Dot { color: SINGULARITY },
                    "naked singularity  r = 0".to_string(),
                ));
            }
        }
        let orbits = [
            (
                &f.photon,
                "photon orbit",
                "photon sphere",
                &PHOTON,
                1.8,
                Stroke::Dashed,
            ),
            (&f.isco, "ISCO", "ISCO", &ISCO, ISCO_WIDTH, Stroke::Dotted),
        ];
        for (list, kind, single, colors, width, stroke) in orbits {
            for &(d, _, r) in list {
                let name = match d {
                    None => single.to_string(),
                    Some(Direction::Prograde) => format!("prograde {kind}"),
                    Some(Direction::Retrograde) => format!("retrograde {kind}"),
                };
                circles.push((
                    line(colors.of(d), 0.95, width * s, stroke),
                    format!("{name}  r = {} M", fmt_num(r)),
                ));
            }
        }
        if matches!(self.spacetime, Spacetime::KerrNewman(kn) if kn.spin != 0.0)
            && !circles.is_empty()
        {
            circles.push((
                Glyph::Note,
                "circles: Boyer–Lindquist r, drawn at √(r² + a²)".into(),
            ));
        }
        self.legend_box(c, &rays, true);
        self.legend_box(c, &circles, false);
    }

    /// One legend box in the upper (`top`) or lower left corner of the plot.
    fn legend_box<C: Canvas>(&self, c: &mut C, entries: &[(Glyph, String)], top: bool) {
        if entries.is_empty() {
            return;
        }
        let l = self.layout;
        let s = l.s;
        let size = 15.5 * s;
        let row = 25.0 * s;
        let glyph_w = 36.0 * s;
        let pad = 12.0 * s;
        let text_w = entries
            .iter()
            .map(|(g, t)| {
                text_width(
                    t,
                    if matches!(g, Glyph::Note) {
                        0.85 * size
                    } else {
                        size
                    },
                )
            })
            .fold(0.0, f64::max);
        let w = pad * 2.0 + glyph_w + 10.0 * s + text_w;
        let h = pad * 2.0 + row * entries.len() as f64 - (row - size);
        let bx = (l.left + 14.0 * s).floor() + 0.5;
        let by = (if top {
            l.top + 14.0 * s
        } else {
            l.top + l.ph - 14.0 * s - h
        })
        .floor()
            + 0.5;
        let (w, h) = (w.round(), h.round());
        c.fill_rect((bx, by, bx + w, by + h), (11, 15, 33), 0.8);
        self.line(
            c,
            &[
                (bx, by),
                (bx + w, by),
                (bx + w, by + h),
                (bx, by + h),
                (bx, by),
            ],
            s.max(1.0),
            FRAME,
            0.7,
        );
        for (i, (glyph, text)) in entries.iter().enumerate() {
            let cy = by + pad + row * i as f64 + 0.5 * size;
            let gx = bx + pad;
            let mut tx = gx + glyph_w + 10.0 * s;
            let mut color = TITLE_TEXT;
            let mut tsize = size;
            match *glyph {
                Glyph::Line {
                    color,
                    alpha,
                    width,
                    stroke,
                } => {
                    let pen = self.pen(color, alpha, width, stroke);
                    c.stroke(&[(gx, cy), (gx + glyph_w, cy)], false, &pen, None);
                }
                Glyph::Disk { fill, rim } => {
                    let ctr = (gx + 0.5 * glyph_w, cy);
                    c.fill_circle(ctr, 8.0 * s, fill, 1.0);
                    let pen = self.pen(rim, 0.9, 1.2 * s, Stroke::Solid);
                    c.stroke(&circle_points(ctr, 8.0 * s), true, &pen, None);
                }
                Glyph::Dot { color } => {
                    c.fill_circle((gx + 0.5 * glyph_w, cy), 3.5 * s, color, 1.0);
                }
                Glyph::Note => {
                    tx = gx;
                    color = SUBTITLE_TEXT;
                    tsize = 0.85 * size;
                }
            }
            c.text(Label {
                text: text.clone(),
                x: tx,
                y: cy,
                size: tsize,
                color,
                h: HAlign::Left,
                v: VAlign::Center,
                vertical: false,
            });
        }
    }
}

/// Dash pattern (pixels at 1200 px) and dotted-line geometry.
const DASH_ON: f64 = 9.0;
const DASH_OFF: f64 = 6.0;
const ISCO_WIDTH: f64 = 3.2;

fn dot_spacing(width: f64, s: f64) -> f64 {
    2.4 * width.max(1.0) + 2.0 * s
}

/// A small chevron at `p` pointing along `d` (pixels).
fn chevron(p: (f64, f64), d: (f64, f64), size: f64) -> Vec<(f64, f64)> {
    let n = d.0.hypot(d.1);
    if !(n > 0.0) {
        return vec![p];
    }
    let (ux, uy) = (d.0 / n, d.1 / n);
    let (len, half) = (size, 0.6 * size);
    vec![
        (p.0 - len * ux - half * uy, p.1 - len * uy + half * ux),
        p,
        (p.0 - len * ux + half * uy, p.1 - len * uy - half * ux),
    ]
}

/// A circle of `r` pixels as a closed polygon with sides of about 1.25 px (48 at least).
fn circle_points(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    let n = (r.max(8.0) * 0.8).clamp(48.0, 2000.0) as usize;
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            (c.0 + r * t.cos(), c.1 + r * t.sin())
        })
        .collect()
}

#[cfg(test)]
#[path = "geodesics_tests.rs"]
mod tests;
