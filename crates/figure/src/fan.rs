//! The fan of the `geodesics` figure: which circles to draw, where the rays start, how
//! a point of spacetime is placed in the plane, and the rays traced with their fates.
//!
//! A fan of parallel rays comes in from the left (from x = −X₀, moving towards +x) at a
//! range of impact parameters b (the ray's height y at the left edge, with E = −k_t = 1
//! and L_z = x k_y − y k_x = −b exactly, so b = −L_z/E is the true impact parameter at
//! infinity). Each ray is integrated *future-directed* with the spacetime crate's
//! integrator, its path recorded with steps short enough for smooth curves. Extra rays
//! are clustered just outside and just inside the critical impact parameters (those of
//! the equatorial photon orbits) so that some wind around the photon orbit before
//! escaping or falling in.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::fmt_num;
use spacetime::{
    equatorial, linalg, trace, Direction, Fate, RayState, Spacetime, StepObserver, TraceOptions,
};

/// Radii (in plot coordinates) of everything drawn besides the rays.
#[derive(Clone, Debug, Default)]
pub(crate) struct Features {
    /// Outer horizon: (plotted radius, BL radius).
    pub(crate) horizon: Option<(f64, f64)>,
    /// Photon orbits (direction, plotted radius, BL radius); one entry when both coincide.
    pub(crate) photon: Vec<(Option<Direction>, f64, f64)>,
    /// ISCOs, as the photon orbits.
    pub(crate) isco: Vec<(Option<Direction>, f64, f64)>,
    /// Ellis throat radius b₀.
    pub(crate) throat: Option<f64>,
    /// Naked singularity: radius of the ring (0: a point).
    pub(crate) singularity: Option<f64>,
    /// Sense of rotation: sign of a (0 when not rotating).
    pub(crate) spin_sign: f64,
}

impl Features {
    pub(crate) fn of(st: &Spacetime) -> Features {
        let mut f = Features::default();
        // Plotted radius of a Boyer–Lindquist equatorial radius.
        let a = match st {
            Spacetime::KerrNewman(kn) => kn.spin,
            _ => 0.0,
        };
        let plotted = |r: f64| (r * r + a * a).sqrt();
        if let Spacetime::Ellis(e) = st {
            f.throat = Some(e.throat);
            return f;
        }
        if let Some(&rh) = st.horizons().first() {
            if rh > 0.0 && rh.is_finite() {
                f.horizon = Some((plotted(rh), rh));
            }
        }
        let both = |g: &dyn Fn(Direction) -> Option<f64>| {
            let valid = |r: Option<f64>| r.filter(|r| r.is_finite() && *r > 0.0);
            let p = valid(g(Direction::Prograde));
            let r = valid(g(Direction::Retrograde));
            match (p, r) {
                (Some(p), Some(r)) if (p - r).abs() <= 1e-9 * p.abs().max(1.0) => {
                    vec![(None, plotted(p), p)]
                }
                _ => p
                    .map(|p| (Some(Direction::Prograde), plotted(p), p))
                    .into_iter()
                    .chain(r.map(|r| (Some(Direction::Retrograde), plotted(r), r)))
                    .collect(),
            }
        };
        f.photon = both(&|d| st.photon_orbit(d));
        f.isco = both(&|d| st.isco(d));
        if let Spacetime::KerrNewman(kn) = st {
            f.spin_sign = kn.spin.signum() * (kn.spin != 0.0) as i32 as f64;
            if f.horizon.is_none() && kn.mass != 0.0 || kn.mass < 0.0 {
                f.singularity = Some(kn.spin.abs());
            }
        }
        f
    }

    /// Drops the circles that lie wholly outside a plot whose corners are at `corner`.
    pub(crate) fn keep_visible(&mut self, corner: f64) {
        self.photon.retain(|p| p.1 < corner);
        self.isco.retain(|p| p.1 < corner);
    }

    /// The largest plotted radius of a drawn feature (0 when none).
    pub(crate) fn outer_radius(&self) -> f64 {
        let mut r: f64 = 0.0;
        for v in self.horizon.iter().map(|h| h.0) {
            r = r.max(v);
        }
        for v in self.photon.iter().chain(self.isco.iter()).map(|p| p.1) {
            r = r.max(v);
        }
        r.max(self.throat.unwrap_or(0.0))
            .max(self.singularity.unwrap_or(0.0))
    }
}

/// How a spacetime point is drawn in the plane.
#[derive(Clone, Copy, Debug)]
pub(crate) enum PlotMap {
    /// Chart x, y as they are; "far side" is the r < 0 sheet.
    Identity,
    /// Ellis wormhole: area radius along the direction, far side mapped antipodally.
    Ellis { b0: f64 },
}

impl PlotMap {
    pub(crate) fn of(st: &Spacetime) -> PlotMap {
        match st {
            Spacetime::Ellis(e) => PlotMap::Ellis { b0: e.throat },
            _ => PlotMap::Identity,
        }
    }

    /// Plotted (x, y) and whether the point is on the far side.
    pub(crate) fn plot(&self, pos: &[f64; 4], sheet: f64) -> (f64, f64, bool) {
        match *self {
            PlotMap::Identity => (pos[1], pos[2], sheet < 0.0),
            PlotMap::Ellis { b0 } => {
                let r = (pos[1] * pos[1] + pos[2] * pos[2] + pos[3] * pos[3]).sqrt();
                if !(r > 0.0) {
                    return (f64::INFINITY, 0.0, true);
                }
                let rho = 0.5 * (r + b0 * b0 / r);
                let s = rho / r;
                if r >= b0 {
                    (pos[1] * s, pos[2] * s, false)
                } else {
                    (-pos[1] * s, -pos[2] * s, true)
                }
            }
        }
    }

    /// Chart (x, y) on our side of a plotted point (outside the throat).
    pub(crate) fn chart_from_plot(&self, x: f64, y: f64) -> (f64, f64) {
        match *self {
            PlotMap::Identity => (x, y),
            PlotMap::Ellis { b0 } => {
                let rho = x.hypot(y).max(b0);
                let r = rho + (rho * rho - b0 * b0).sqrt();
                (x * r / rho, y * r / rho)
            }
        }
    }
}

/// Where rays start, where they stop, and how finely they are sampled.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FanGeometry {
    /// Plotted x of the start (negative: rays come in from the left).
    pub(crate) start_x: f64,
    /// Half-ranges of the plot in x and y.
    pub(crate) xr: f64,
    pub(crate) yr: f64,
    /// Radius beyond which outgoing rays count as escaped.
    pub(crate) escape_radius: f64,
}

impl FanGeometry {
    /// Rays start just left of a plot of half-ranges `xr`, `yr` (farther out when the
    /// drawn circles reach beyond it) and escape beyond its corners.
    pub(crate) fn new(st: &Spacetime, xr: f64, yr: f64, features: &Features) -> FanGeometry {
        let scale = st.scale().abs().max(1e-12);
        let start = (1.04 * xr).max(1.5 * features.outer_radius() + 4.0 * scale);
        FanGeometry {
            start_x: -start,
            xr,
            yr,
            escape_radius: 1.05 * xr.hypot(yr),
        }
    }
}

/// The y-offsets of the critical rays, those that approach the circular photon orbits
/// asymptotically: a ray at height y from the left has L_z = −y (E = 1), so y = −b_c.
pub(crate) fn critical_offsets(st: &Spacetime) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for d in [Direction::Prograde, Direction::Retrograde] {
        if let Some(b) = equatorial::critical_impact_parameter(st, d) {
            let y = -b;
            if !out.iter().any(|o| (o - y).abs() < 1e-9 * y.abs().max(1.0)) {
                out.push(y);
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// The fan's impact parameters (y-offsets), sorted: a uniform spread over
/// [−max_impact, max_impact] plus, when there is room, rays clustered just outside and
/// inside each critical value (so that some wind around the photon orbit).
pub(crate) fn impact_parameters(st: &Spacetime, n: usize, max_impact: f64) -> Vec<f64> {
    let crit: Vec<f64> = critical_offsets(st)
        .into_iter()
        .filter(|y| y.abs() <= max_impact && y.abs() > 0.0)
        .collect();
    let extras = if n >= 12 && !crit.is_empty() {
        (n * 3) / 10
    } else {
        0
    };
    let uniform = n - extras;
    let mut out: Vec<f64> = (0..uniform)
        .map(|i| {
            if uniform == 1 {
                0.0
            } else {
                -max_impact + 2.0 * max_impact * i as f64 / (uniform - 1) as f64
            }
        })
        .collect();
    for (k, &yc) in crit.iter().enumerate() {
        let m = extras / crit.len() + usize::from(k < extras % crit.len());
        let m_in = m / 3;
        let m_out = m - m_in;
        // Relative offsets: outside |b| > b_c escape after winding, inside are captured
        // (or, for the wormhole, pass through the throat).
        let geometric = |i: usize, count: usize, hi: f64, lo: f64| {
            if count <= 1 {
                (hi * lo).sqrt()
            } else {
                hi * (lo / hi).powf(i as f64 / (count - 1) as f64)
            }
        };
        for i in 0..m_out {
            out.push(yc * (1.0 + geometric(i, m_out, 0.08, 2e-5)));
        }
        for i in 0..m_in {
            out.push(yc * (1.0 - geometric(i, m_in, 0.05, 1e-3)));
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// A point of a drawn path: plotted x, y, and whether it lies on the far side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlotPoint {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) far: bool,
}

#[derive(Clone, Debug)]
pub(crate) struct TracedRay {
    pub(crate) fate: Fate,
    pub(crate) points: Vec<PlotPoint>,
}

/// Records the plotted path and keeps steps short where the ray is in the picture.
struct PathObserver<'a> {
    spacetime: &'a Spacetime,
    map: PlotMap,
    geometry: FanGeometry,
    points: Vec<PlotPoint>,
}

impl PathObserver<'_> {
    fn push(&mut self, s: &RayState) {
        let (x, y, far) = self.map.plot(&s.pos, s.sheet);
        self.points.push(PlotPoint { x, y, far });
    }
}

impl StepObserver for PathObserver<'_> {
    fn max_step(&mut self, s: &RayState, velocity: &linalg::Vec4) -> f64 {
        let v = linalg::spatial(velocity);
        let speed = linalg::norm3(&v);
        let r = linalg::norm3(&linalg::spatial(&s.pos));
        if !(speed > 0.0) || !speed.is_finite() {
            return f64::INFINITY;
        }
        let (px, py, _) = self.map.plot(&s.pos, s.sheet);
        // Speed in the plot, by a small finite difference along the velocity.
        let eps = 1e-6 * r.max(self.spacetime.scale().abs()).max(1e-9) / speed;
        let mut ahead = s.pos;
        for i in 0..3 {
            ahead[i + 1] += eps * v[i];
        }
        let (qx, qy, _) = self.map.plot(&ahead, s.sheet);
        let plot_speed = (qx - px).hypot(qy - py) / eps;
        if !(plot_speed > 0.0) || !plot_speed.is_finite() {
            return f64::INFINITY;
        }
        let rho = px.hypot(py);
        let ext = self.geometry.xr.min(self.geometry.yr);
        let inside = px.abs() < 1.1 * self.geometry.xr && py.abs() < 1.1 * self.geometry.yr;
        let ds = if inside {
            (0.03 * rho).clamp(0.003 * ext, 0.01 * ext)
        } else {
            0.1 * rho.max(ext)
        };
        ds / plot_speed
    }

    fn accept(&mut self, _from: &RayState, to: &RayState, _dlambda: f64) -> bool {
        self.push(to);
        true
    }
}

/// The initial state of the fan ray with y-offset `b`: at plotted (start_x, b), E = 1,
/// L_z = −b, null and future-directed, moving towards +x.
fn initial_state(
    st: &Spacetime,
    map: &PlotMap,
    geometry: &FanGeometry,
    b: f64,
) -> Result<RayState, String> {
    let (x0, y0) = map.chart_from_plot(geometry.start_x, b);
    equatorial::ray_with_angular_momentum(st, [0.0, x0, y0, 0.0], 1.0, -b, [1.0, 0.0]).map_err(
        |e| {
            format!(
                "cannot launch a ray at x = {}, y = {}: {e}",
                fmt_num(geometry.start_x),
                fmt_num(b)
            )
        },
    )
}

pub(crate) fn trace_ray(
    st: &Spacetime,
    map: &PlotMap,
    geometry: &FanGeometry,
    b: f64,
) -> Result<TracedRay, String> {
    let start = initial_state(st, map, geometry, b)?;
    let mut obs = PathObserver {
        spacetime: st,
        map: *map,
        geometry: *geometry,
        points: Vec::new(),
    };
    obs.push(&start);
    // Captured rays are drawn down to the prograde photon orbit (inside it they only
    // spiral onto the horizon), where they end once their capture is certain.
    let options = TraceOptions {
        escape_radius: Some(geometry.escape_radius),
        tolerance: 1e-9,
        capture_inside: st.photon_orbit(Direction::Prograde).unwrap_or(0.0),
        ..Default::default()
    };
    let result = trace(st, start, &options, &mut obs);
    let mut points = obs.points;
    points.retain(|p| p.x.is_finite() && p.y.is_finite());
    Ok(TracedRay {
        fate: result.fate,
        points,
    })
}

/// How the rays of a drawn fan ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GeodesicsSummary {
    /// Rays that fell into the horizon.
    pub captured: usize,
    /// Rays that left the picture for infinity (either sky of a wormhole).
    pub escaped: usize,
    /// Everything else (singularity, step limit, numerical error).
    pub other: usize,
    /// All rays.
    pub rays: usize,
}

pub(crate) fn summarize(rays: &[TracedRay]) -> GeodesicsSummary {
    let mut s = GeodesicsSummary {
        captured: 0,
        escaped: 0,
        other: 0,
        rays: rays.len(),
    };
    for r in rays {
        match r.fate {
            Fate::Horizon => s.captured += 1,
            Fate::Escaped { .. } => s.escaped += 1,
            _ => s.other += 1,
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use spacetime::ellis::EllisWormhole;
    use spacetime::kerr_newman::KerrNewman;

    fn fan(st: &Spacetime, impacts: &[f64]) -> Vec<TracedRay> {
        let map = PlotMap::of(st);
        let geometry = FanGeometry::new(st, 20.0, 20.0, &Features::of(st));
        impacts
            .iter()
            .map(|&b| trace_ray(st, &map, &geometry, b).unwrap())
            .collect()
    }

    fn escaped(r: &TracedRay) -> bool {
        matches!(r.fate, Fate::Escaped { .. })
    }

    #[test]
    fn schwarzschild_capture_boundary_is_3_sqrt_3() {
        let st = Spacetime::schwarzschild(1.0);
        let bc = 27f64.sqrt();
        let inside = [0.0, 1.0, -2.5, 4.0, -5.0, 5.15, -5.19];
        let outside = [bc + 0.05, -(bc + 0.05), 5.5, -6.5, 8.0, -12.0];
        for (b, r) in inside.iter().zip(fan(&st, &inside)) {
            assert_eq!(r.fate, Fate::Horizon, "b = {b} should be captured");
        }
        for (b, r) in outside.iter().zip(fan(&st, &outside)) {
            assert!(escaped(&r), "b = {b} should escape, got {:?}", r.fate);
        }
        let crit = critical_offsets(&st);
        assert!(
            (crit[0] + bc).abs() < 1e-9 && (crit[1] - bc).abs() < 1e-9,
            "{crit:?}"
        );
    }

    fn custom_schwarzschild() -> Spacetime {
        use spacetime::custom::{CustomCoordinates, CustomMetricSpec};
        let spec = CustomMetricSpec {
            coordinates: CustomCoordinates::Spherical,
            components: [
                ("t_t", "-(1-2*M/r)"),
                ("r_r", "1/(1-2*M/r)"),
                ("theta_theta", "r^2"),
                ("phi_phi", "r^2*sin(theta)^2"),
            ]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
            parameters: vec![("M".into(), 1.0)],
        };
        Spacetime::Custom(Box::new(
            spacetime::CustomSpacetime::new(&spec, None, 1.0).unwrap(),
        ))
    }

    #[test]
    fn custom_schwarzschild_matches_the_built_in_one() {
        let st = custom_schwarzschild();
        let crit = critical_offsets(&st);
        assert_eq!(crit.len(), 2);
        assert!((crit[1] - 27f64.sqrt()).abs() < 1e-6, "{crit:?}");
        let rays = fan(&st, &[0.0, -4.0, 5.0, 5.5, -7.0]);
        for r in &rays[..3] {
            assert_eq!(r.fate, Fate::Horizon);
        }
        for r in &rays[3..] {
            assert!(escaped(r), "{:?}", r.fate);
        }
    }

    #[test]
    fn kerr_fan_is_asymmetric() {
        let st = Spacetime::kerr(1.0, 0.9);
        let crit = critical_offsets(&st);
        // Prograde (L > 0, passing below for a > 0) is captured less easily.
        assert!(crit[0] < 0.0 && crit[1] > 0.0);
        assert!(crit[0].abs() < crit[1].abs() - 2.0, "{crit:?}");
        let rays = fan(
            &st,
            &[
                crit[0] * 1.02,
                crit[0] * 0.98,
                crit[1] * 1.02,
                crit[1] * 0.98,
            ],
        );
        assert!(escaped(&rays[0]));
        assert_eq!(rays[1].fate, Fate::Horizon);
        assert!(escaped(&rays[2]));
        assert_eq!(rays[3].fate, Fate::Horizon);
    }

    #[test]
    fn negative_mass_captures_nothing() {
        let st = Spacetime::KerrNewman(KerrNewman {
            mass: -1.0,
            spin: 0.0,
            charge: 0.0,
        });
        let impacts = impact_parameters(&st, 41, 12.0);
        let rays = fan(&st, &impacts);
        assert!(rays.iter().all(|r| r.fate != Fate::Horizon));
        for (b, r) in impacts.iter().zip(&rays) {
            if b.abs() > 0.5 {
                assert!(escaped(r), "b = {b}: {:?}", r.fate);
                // Repelled: the ray ends farther from the axis than it started.
                let last = r.points.last().unwrap();
                assert!(last.y.abs() > b.abs(), "b = {b} ends at y = {}", last.y);
            }
        }
    }

    #[test]
    fn flat_rays_are_straight_and_escape() {
        let st = Spacetime::Flat;
        let impacts = impact_parameters(&st, 21, 12.0);
        for (b, r) in impacts.iter().zip(fan(&st, &impacts)) {
            assert!(escaped(&r));
            assert!(r.points.iter().all(|p| (p.y - b).abs() < 1e-9), "b = {b}");
            assert!(r.points.last().unwrap().x > 20.0);
        }
    }

    #[test]
    fn ellis_rays_inside_the_throat_pass_through() {
        let st = Spacetime::Ellis(EllisWormhole { throat: 1.0 });
        let rays = fan(&st, &[0.0, 0.5, -0.9, 1.1, -2.0, 5.0]);
        for r in &rays[..3] {
            assert!(
                matches!(r.fate, Fate::Escaped { universe: -1, .. }),
                "{:?}",
                r.fate
            );
            assert!(r.points.iter().any(|p| p.far));
        }
        for r in &rays[3..] {
            assert!(
                matches!(r.fate, Fate::Escaped { universe: 1, .. }),
                "{:?}",
                r.fate
            );
            assert!(r.points.iter().all(|p| !p.far));
        }
    }

    #[test]
    fn fan_counts_and_clusters() {
        let st = Spacetime::schwarzschild(1.0);
        for n in [1, 2, 11, 12, 41, 100] {
            let b = impact_parameters(&st, n, 12.0);
            assert_eq!(b.len(), n);
            assert!(b.iter().all(|v| v.abs() <= 12.0 * (1.0 + 0.08) + 1e-9));
        }
        assert_eq!(impact_parameters(&st, 1, 12.0), vec![0.0]);
        // 41 rays: 29 uniform and 12 (30 %) clustered round the two critical values ±3√3.
        let b = impact_parameters(&st, 41, 12.0);
        let bc = 27f64.sqrt();
        let near = b
            .iter()
            .filter(|v| (v.abs() - bc).abs() <= 0.081 * bc)
            .count();
        assert!(near >= 12, "{near} rays near ±b_c");
    }
}
