//! What the figure shows: each element in its colour where it belongs, and the same
//! elements in the PNG and the SVG.

use super::*;
use spacetime::ellis::EllisWormhole;
use spacetime::kerr_newman::KerrNewman;

struct Image {
    w: i64,
    h: i64,
    rgb: Vec<u8>,
}

impl Image {
    fn of(figure: &Figure) -> Image {
        let (w, h, rgb) = figure.png().unwrap().into_rgb().unwrap();
        Image {
            w: w as i64,
            h: h as i64,
            rgb,
        }
    }

    fn at(&self, x: i64, y: i64) -> Option<[f64; 3]> {
        if x < 0 || y < 0 || x >= self.w || y >= self.h {
            return None;
        }
        let i = 3 * (y * self.w + x) as usize;
        Some([
            self.rgb[i] as f64,
            self.rgb[i + 1] as f64,
            self.rgb[i + 2] as f64,
        ])
    }

    /// Whether a pixel within one pixel of (x, y) shows `color`.
    fn shows_near(&self, (x, y): (f64, f64), color: Rgb, min_opacity: f64) -> bool {
        let (x, y) = (x.floor() as i64, y.floor() as i64);
        (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                self.at(x + dx, y + dy)
                    .is_some_and(|p| shows(p, color, min_opacity))
            })
        })
    }

    fn count(&self, color: Rgb, min_opacity: f64) -> usize {
        self.rgb
            .chunks(3)
            .filter(|p| shows([p[0] as f64, p[1] as f64, p[2] as f64], color, min_opacity))
            .count()
    }
}

/// Whether pixel `p` is `color` painted over the background at an opacity of at least
/// `min_opacity`: p = bg + t (color − bg) with t ≥ min_opacity, within 6 levels.
fn shows(p: [f64; 3], color: Rgb, min_opacity: f64) -> bool {
    let bg = [
        BACKGROUND.0 as f64,
        BACKGROUND.1 as f64,
        BACKGROUND.2 as f64,
    ];
    let c = [color.0 as f64, color.1 as f64, color.2 as f64];
    let d: Vec<f64> = (0..3).map(|i| c[i] - bg[i]).collect();
    let t =
        (0..3).map(|i| (p[i] - bg[i]) * d[i]).sum::<f64>() / d.iter().map(|v| v * v).sum::<f64>();
    t >= min_opacity && (0..3).all(|i| (p[i] - bg[i] - t * d[i]).abs() <= 6.0)
}

/// Fraction of the points of a circle of data radius `r` that show `color` near them.
fn circle_shows(figure: &Figure, image: &Image, r: f64, color: Rgb) -> f64 {
    let n = 720;
    let hits = (0..n)
        .filter(|&i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            image.shows_near(figure.layout.px(r * t.cos(), r * t.sin()), color, 0.6)
        })
        .count();
    hits as f64 / n as f64
}

/// Three rays, at y = −12, 0 and 12 M: few enough to leave the circles unobstructed.
fn kerr_figure(st: &Spacetime) -> Figure<'_> {
    let options = GeodesicsOptions {
        rays: 3,
        ..Default::default()
    };
    Figure::trace(st, "", &options).unwrap()
}

#[test]
fn orbits_horizon_and_rays_are_drawn_where_they_are() {
    let st = Spacetime::kerr(1.0, 0.9);
    let figure = kerr_figure(&st);
    let image = Image::of(&figure);
    let plotted = |r: f64| (r * r + 0.81f64).sqrt();

    // The horizon disc (r₊ = 1.435890 M, plotted at √(r₊² + a²)) is filled black.
    let rh = plotted(1.435890);
    for i in 0..36 {
        let t = std::f64::consts::TAU * i as f64 / 36.0;
        let (x, y) = figure.layout.px(0.7 * rh * t.cos(), 0.7 * rh * t.sin());
        assert_eq!(
            image.at(x as i64, y as i64),
            Some([0.0; 3]),
            "inside the horizon at {t}"
        );
    }
    // Dashed photon orbits (r = 1.557855 / 3.910268 M), 9 on and 6 off: 60 % inked.
    // Dotted ISCOs (r = 2.320883 / 8.717352 M). Each circle in its own colour only.
    for (r, color, other, least) in [
        (1.557855, PHOTON.prograde, PHOTON.retrograde, 0.4),
        (3.910268, PHOTON.retrograde, PHOTON.prograde, 0.4),
        (2.320883, ISCO.prograde, ISCO.retrograde, 0.2),
        (8.717352, ISCO.retrograde, ISCO.prograde, 0.2),
    ] {
        let own = circle_shows(&figure, &image, plotted(r), color);
        let wrong = circle_shows(&figure, &image, plotted(r), other);
        assert!(
            own > least && wrong < 0.02,
            "r = {r}: {own} in its colour, {wrong} in the other"
        );
    }
    // Between the circles there is no orbit colour.
    assert!(circle_shows(&figure, &image, plotted(3.0), PHOTON.prograde) < 0.02);
    assert!(circle_shows(&figure, &image, plotted(5.5), ISCO.retrograde) < 0.02);

    // The top ray (y = 12 M at the left) escapes and is drawn in the escaped colour;
    // the ray through the middle falls in, in the captured colour.
    let x = -0.9 * figure.layout.xr;
    let ray_at = |y0: f64, color: Rgb| {
        (0..60).any(|k| {
            let y = y0 - 0.5 + k as f64 / 60.0;
            image.shows_near(figure.layout.px(x, y), color, 0.6)
        })
    };
    assert!(ray_at(12.0, ESCAPED) && !ray_at(12.0, CAPTURED));
    assert!(ray_at(0.0, CAPTURED) && !ray_at(0.0, ESCAPED));
    // Where no ray passes (y = 6 M), the background.
    let (px, py) = figure.layout.px(x, 6.0);
    assert!(
        image
            .at(px as i64, py as i64)
            .is_some_and(|p| p == [6.0, 9.0, 22.0]),
        "{:?}",
        image.at(px as i64, py as i64)
    );
}

/// The stroked paths of an SVG written by [`SvgCanvas`]: colour, opacity and vertices.
fn svg_paths(svg: &str) -> Vec<(Rgb, f64, Vec<(f64, f64)>)> {
    let attr = |line: &str, name: &str| -> Option<String> {
        let start = line.find(&format!(" {name}=\""))? + name.len() + 3;
        let end = line[start..].find('"')? + start;
        Some(line[start..end].to_string())
    };
    svg.lines()
        .filter(|l| l.starts_with("<path "))
        .map(|l| {
            let hex = attr(l, "stroke").unwrap();
            let c = |i: usize| u8::from_str_radix(&hex[1 + 2 * i..3 + 2 * i], 16).unwrap();
            let alpha: f64 = attr(l, "stroke-opacity").unwrap().parse().unwrap();
            let points = attr(l, "d")
                .unwrap()
                .split(['M', 'L'])
                .filter_map(|v| {
                    let mut xy = v.trim().trim_end_matches('Z').split_whitespace();
                    Some((xy.next()?.parse().ok()?, xy.next()?.parse().ok()?))
                })
                .collect();
            ((c(0), c(1), c(2)), alpha, points)
        })
        .collect()
}

#[test]
fn png_and_svg_show_the_same_elements() {
    let kn = |mass, spin, charge| Spacetime::KerrNewman(KerrNewman { mass, spin, charge });
    let options = GeodesicsOptions {
        rays: 25,
        width: 1000,
        height: 900,
        ..Default::default()
    };
    let mut seen = Vec::new();
    for st in [
        Spacetime::kerr(1.0, 0.9),
        Spacetime::schwarzschild(1.0),
        kn(1.0, 1.5, 0.0),
        Spacetime::Ellis(EllisWormhole { throat: 1.0 }),
    ] {
        let figure = Figure::trace(&st, "", &options).unwrap();
        let svg = figure.svg().unwrap().into_string();
        let image = Image::of(&figure);
        let (x0, y0, x1, y1) = figure.layout.clip_rect();
        let paths = svg_paths(&svg);
        assert!(
            paths.len() > options.rays,
            "{}: {} paths",
            st.name(),
            paths.len()
        );
        // Every colour of a ray or circle of the SVG is in the PNG along the vertices
        // of one of its paths at least (rays of one colour may lie under the others, as
        // near-critical rays do under their neighbours; dashes and dots leave gaps).
        let mut best: Vec<(Rgb, f64)> = Vec::new();
        for (color, alpha, points) in &paths {
            let inside: Vec<(f64, f64)> = points
                .iter()
                .copied()
                .filter(|p| p.0 > x0 + 2.0 && p.0 < x1 - 2.0 && p.1 > y0 + 2.0 && p.1 < y1 - 2.0)
                .collect();
            if *alpha < 0.5 || inside.len() < 10 {
                continue; // the faint grid, ticks and glyphs outside the plot
            }
            let shown = inside
                .iter()
                .filter(|p| image.shows_near(**p, *color, 0.5))
                .count();
            let fraction = shown as f64 / inside.len() as f64;
            match best.iter_mut().find(|(c, _)| c == color) {
                Some(entry) => entry.1 = entry.1.max(fraction),
                None => best.push((*color, fraction)),
            }
        }
        for (color, fraction) in best {
            assert!(
                fraction >= 0.1,
                "{}: {color:?} shown at {fraction} of its vertices",
                st.name()
            );
            seen.push(color);
        }
        let title = default_title(&st);
        assert!(svg.contains(&format!(">{title}</text>")), "{title}");
        // The title's text is drawn at the top of the PNG in the title colour.
        let top = Image {
            w: image.w,
            h: 60,
            rgb: image.rgb[..3 * 60 * image.w as usize].to_vec(),
        };
        assert!(top.count(TITLE_TEXT, 0.95) > 20, "{title}");
    }
    // Every kind of element was compared somewhere.
    for color in [
        ESCAPED,
        CAPTURED,
        OTHER,
        FAR_SIDE,
        HORIZON_RIM,
        PHOTON.prograde,
        PHOTON.retrograde,
        PHOTON.both,
        ISCO.prograde,
        ISCO.retrograde,
        ISCO.both,
        SINGULARITY,
    ] {
        assert!(seen.contains(&color), "{color:?} never drawn");
    }
}

#[test]
fn every_spacetime_draws_its_horizon_or_none() {
    let options = GeodesicsOptions {
        rays: 13,
        width: 300,
        height: 300,
        ..Default::default()
    };
    let kn = |mass, spin, charge| Spacetime::KerrNewman(KerrNewman { mass, spin, charge });
    for (st, has_horizon) in [
        (Spacetime::Flat, false),
        (Spacetime::schwarzschild(1.0), true),
        (kn(1.0, 0.998, 0.0), true),
        (kn(1.0, -0.7, 0.0), true),
        (kn(1.0, 0.0, 0.8), true),
        (kn(1.0, 0.5, 0.5), true),
        (kn(-1.0, 0.0, 0.0), false),
        (kn(1.0, 1.5, 0.0), false),
        (kn(1.0, 0.0, 1.2), false),
        (Spacetime::Ellis(EllisWormhole { throat: 1.0 }), false),
    ] {
        let figure =
            Figure::trace(&st, "", &options).unwrap_or_else(|e| panic!("{}: {e}", st.name()));
        assert_eq!(figure.summary().rays, 13);
        figure.svg().unwrap();
        let image = Image::of(&figure);
        let (x, y) = figure.layout.px(0.0, 0.0);
        let centre = image.at(x as i64, y as i64).unwrap();
        assert_eq!(
            centre == [0.0; 3],
            has_horizon,
            "{}: centre {centre:?}",
            st.name()
        );
    }
}
