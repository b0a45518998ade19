//! Null-geodesic integration: an adaptive Dormand–Prince 5(4) Runge–Kutta method
//! (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5, table 5.2)
//! on Hamilton's equations, and the driver that decides each ray's fate.
//!
//! State: x^μ and k_μ (8 numbers; k_t is constant for stationary metrics). Error control
//! is relative, measured on the spatial position against max(|x|, scale) and on the
//! spatial momentum against |k|, so the step grows in proportion to r far from the hole
//! (where a straight line is integrated exactly, the error per step falls as r grows) and
//! shrinks near it. The coordinate time is excluded from the norm for stationary metrics:
//! it never feeds back, and it diverges logarithmically as a backward ray nears the
//! horizon. An additional cap keeps every step below `max_step_fraction · r / |dx/dλ|`.
//!
//! Fates: `Horizon`, `Escaped` (with the asymptotic direction, corrected for the bending
//! still ahead of the ray beyond the escape radius), `Singularity`, `MaxSteps`, or `Error`
//! with a reason. A non-finite stage never leaves the integrator: it rejects the step.

use crate::linalg::{self, Vec4};
use crate::{Spacetime, Termination};

/// Position, backward covariant momentum k_μ = −p_μ, and sheet of one ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayState {
    pub pos: Vec4,
    pub p: Vec4,
    /// +1, or −1 on the r < 0 sheet of a spinning Kerr–Newman spacetime.
    pub sheet: f64,
}

/// Integration settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// Relative error tolerance per step.
    pub tolerance: f64,
    /// Accepted steps before the ray gives up with fate `MaxSteps`.
    pub max_steps: usize,
    /// Radius (units of M) beyond which an outgoing ray counts as escaped; `None`: the
    /// larger of 10⁴ × scale and twice the starting radius.
    pub escape_radius: Option<f64>,
    /// Upper bound on a step, as a fraction of r / |dx/dλ|.
    pub max_step_fraction: f64,
    /// End ingoing rays as soon as they are inside the prograde photon orbit (they cannot
    /// escape). Turn off when something between there and the horizon must be seen.
    pub capture_inside_photon_orbit: bool,
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions {
            tolerance: 1e-10,
            max_steps: 200_000,
            escape_radius: None,
            max_step_fraction: 0.5,
            capture_inside_photon_orbit: true,
        }
    }
}

/// How a ray ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Fate {
    /// Reached the outer horizon.
    Horizon,
    /// Left for infinity. `direction`: unit vector of the backward ray's asymptotic
    /// direction of travel, i.e. the point of the sky the light came from; `universe`:
    /// +1 for the home sky, −1 for the second one.
    Escaped { direction: [f64; 3], universe: i8 },
    /// Came within reach of a curvature singularity.
    Singularity,
    /// Used up `max_steps`.
    MaxSteps,
    /// Stopped by the step observer (an opaque emitter absorbed it).
    Absorbed,
    /// Numerical failure, with the reason.
    Error(String),
}

impl Fate {
    /// The fate's name as printed in JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Fate::Horizon => "horizon",
            Fate::Escaped { .. } => "escaped",
            Fate::Singularity => "singularity",
            Fate::MaxSteps => "max_steps",
            Fate::Absorbed => "absorbed",
            Fate::Error(_) => "error",
        }
    }
}

/// Everything a traced ray reports.
#[derive(Clone, Debug)]
pub struct RayResult {
    pub fate: Fate,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected trial steps.
    pub rejected: usize,
    pub start: RayState,
    pub end: RayState,
    /// Smallest |r| met along the ray.
    pub min_radius: f64,
    /// |H| at the end.
    pub hamiltonian: f64,
    /// Largest |H| met along the ray.
    pub max_hamiltonian: f64,
    /// Affine parameter at the end.
    pub affine: f64,
}

/// Hooks for whoever follows a ray: emitters that need short steps inside their volume
/// and accumulate along each accepted step, or a path recorder.
pub trait StepObserver {
    /// Largest step allowed from `state` (affine parameter units).
    fn max_step(&mut self, _state: &RayState) -> f64 {
        f64::INFINITY
    }
    /// Called after every accepted step; return `false` to stop the ray (its fate is then
    /// whatever the driver decides for the current state, e.g. an opaque hit).
    fn accept(&mut self, _from: &RayState, _to: &RayState, _dlambda: f64) -> bool {
        true
    }
}

/// A step observer that does nothing.
pub struct NullObserver;
impl StepObserver for NullObserver {}

/// Records the position after every accepted step.
#[derive(Default)]
pub struct PathRecorder {
    pub points: Vec<Vec4>,
}
impl StepObserver for PathRecorder {
    fn accept(&mut self, from: &RayState, to: &RayState, _dlambda: f64) -> bool {
        if self.points.is_empty() {
            self.points.push(from.pos);
        }
        self.points.push(to.pos);
        true
    }
}

// Dormand–Prince 5(4) tableau.
// The nodes c_i are not needed: Hamilton's equations do not depend on λ.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients b − b̂ (5th minus embedded 4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

type Y = [f64; 8];

#[inline(always)]
fn split(y: &Y) -> (Vec4, Vec4) {
    ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]])
}

#[inline(always)]
fn combine(y: &Y, h: f64, terms: &[(f64, &Y)]) -> Y {
    let mut out = *y;
    for (c, k) in terms {
        let hc = h * c;
        for i in 0..8 {
            out[i] += hc * k[i];
        }
    }
    out
}

struct System<'a> {
    spacetime: &'a Spacetime,
}

impl System<'_> {
    /// Right-hand side at `y`, evaluated on the sheet reached from the step's start.
    #[inline(always)]
    fn rhs(&self, y: &Y, start: &Y, sheet: f64) -> (Y, f64) {
        let (x, p) = split(y);
        let s = self.spacetime.sheet_after(&[start[0], start[1], start[2], start[3]], &x, sheet);
        let (dx, dp, h) = self.spacetime.hamilton(&x, &p, s);
        ([dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]], h)
    }
}

/// Bends an escaping ray's direction by the deflection still ahead of it. For a ray at
/// position x with unit direction d far from a monopole mass M, the remaining weak-field
/// deflection is (2M/b)(1 − cos ψ), with b the impact parameter and ψ the angle between
/// x and d (the full 4M/b over the whole line), towards the mass. The residual after this
/// correction is O(M²b/r³).
pub fn asymptotic_direction(x: &[f64; 3], d: &[f64; 3], mass: f64) -> [f64; 3] {
    let d = linalg::normalize3(d);
    let xd = linalg::dot3(x, &d);
    let bvec = [x[0] - xd * d[0], x[1] - xd * d[1], x[2] - xd * d[2]];
    let b = linalg::norm3(&bvec);
    let r = linalg::norm3(x);
    if mass == 0.0 || b == 0.0 || r == 0.0 {
        return d;
    }
    let cos_psi = (xd / r).clamp(-1.0, 1.0);
    // 1 − cos ψ without cancellation: (b/r)² / (1 + cos ψ).
    let one_minus = (b / r).powi(2) / (1.0 + cos_psi);
    let delta = 2.0 * mass / b * one_minus;
    let (s, c) = delta.sin_cos();
    linalg::normalize3(&[
        d[0] * c - bvec[0] / b * s,
        d[1] * c - bvec[1] / b * s,
        d[2] * c - bvec[2] / b * s,
    ])
}

/// Traces one ray until its fate is decided.
pub fn trace(
    spacetime: &Spacetime,
    start: RayState,
    options: &TraceOptions,
    observer: &mut impl StepObserver,
) -> RayResult {
    let system = System { spacetime };
    let mut bounds = spacetime.boundaries();
    if !options.capture_inside_photon_orbit {
        bounds.photon_capture = None;
    }
    let scale = spacetime.scale();
    let stationary = spacetime.is_stationary();
    let tol = options.tolerance;
    let r_start = linalg::norm3(&linalg::spatial(&start.pos));
    let escape_radius = options
        .escape_radius
        .unwrap_or_else(|| (1e4 * scale).max(2.0 * r_start));

    let mut y: Y = [
        start.pos[0], start.pos[1], start.pos[2], start.pos[3], start.p[0], start.p[1], start.p[2], start.p[3],
    ];
    let mut sheet = start.sheet;
    let mut state = start;
    let (mut k1, h0) = system.rhs(&y, &y, sheet);
    let mut result = RayResult {
        fate: Fate::MaxSteps,
        steps: 0,
        rejected: 0,
        start,
        end: start,
        min_radius: spacetime.radius(&start.pos, sheet).abs(),
        hamiltonian: h0.abs(),
        max_hamiltonian: h0.abs(),
        affine: 0.0,
    };
    if y.iter().chain(k1.iter()).any(|v| !v.is_finite()) {
        result.fate = Fate::Error("the initial state or the metric at the camera is not finite".into());
        return result;
    }
    if let Some(t) = spacetime.termination(&start.pos, &[k1[0], k1[1], k1[2], k1[3]], sheet, &bounds) {
        result.fate = match t {
            Termination::Horizon => Fate::Horizon,
            Termination::Singularity => Fate::Singularity,
        };
        return result;
    }
    let speed = |k: &Y| (k[1] * k[1] + k[2] * k[2] + k[3] * k[3]).sqrt().max(1e-300);
    let mut h = 1e-2 * r_start.max(scale) / speed(&k1);
    let mut lambda = 0.0;
    let mut last_rejected = false;

    loop {
        if result.steps >= options.max_steps {
            result.fate = Fate::MaxSteps;
            break;
        }
        // Step cap h ≤ fraction · r/|v|, compared in squares to spare two square roots.
        let r2_here = (y[1] * y[1] + y[2] * y[2] + y[3] * y[3]).max(scale * scale);
        let v2 = k1[1] * k1[1] + k1[2] * k1[2] + k1[3] * k1[3];
        let frac = options.max_step_fraction;
        if h * h * v2 > frac * frac * r2_here {
            h = frac * r2_here.sqrt() / v2.sqrt().max(1e-300);
        }
        h = h.min(observer.max_step(&state));
        if !(h > 1e-15 * scale) {
            result.fate = Fate::Error(format!(
                "step size underflow at r = {:.6e} (the metric varies too fast to integrate)",
                spacetime.radius(&state.pos, sheet)
            ));
            break;
        }

        let (k2, _) = system.rhs(&combine(&y, h, &[(A21, &k1)]), &y, sheet);
        let (k3, _) = system.rhs(&combine(&y, h, &[(A31, &k1), (A32, &k2)]), &y, sheet);
        let (k4, _) = system.rhs(&combine(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]), &y, sheet);
        let (k5, _) = system.rhs(&combine(&y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]), &y, sheet);
        let (k6, _) = system.rhs(
            &combine(&y, h, &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)]),
            &y,
            sheet,
        );
        let y_new = combine(&y, h, &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)]);
        let (k7, h_new) = system.rhs(&y_new, &y, sheet);

        // Error estimate, scaled per group (see the module docs).
        let mut err = [0.0; 8];
        for i in 0..8 {
            err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        let sq = |v: &Y, o: usize| v[o] * v[o] + v[o + 1] * v[o + 1] + v[o + 2] * v[o + 2];
        let pos_scale = tol * sq(&y, 1).max(sq(&y_new, 1)).sqrt().max(scale);
        let mom_scale = tol * sq(&y, 5).max(sq(&y_new, 5)).sqrt().max(1e-300);
        let mut e = 0.0_f64;
        for i in 1..4 {
            e = e.max(err[i].abs() / pos_scale).max(err[i + 4].abs() / mom_scale);
        }
        if !stationary {
            e = e.max(err[0].abs() / (tol * y[0].abs().max(scale)));
            e = e.max(err[4].abs() / (tol * y[4].abs().max(1e-300)));
        }
        let finite = e.is_finite() && y_new.iter().chain(k7.iter()).all(|v| v.is_finite());
        if !finite || e > 1.0 {
            result.rejected += 1;
            let fac = if finite { (0.9 * e.powf(-0.2)).clamp(0.1, 0.9) } else { 0.25 };
            h *= fac;
            last_rejected = true;
            if result.rejected > 50 * options.max_steps.max(1000) {
                result.fate = Fate::Error("too many rejected steps".into());
                break;
            }
            continue;
        }

        // Accept.
        let (x_new, p_new) = split(&y_new);
        let new_sheet = spacetime.sheet_after(&state.pos, &x_new, sheet);
        let next = RayState {
            pos: x_new,
            p: p_new,
            sheet: new_sheet,
        };
        result.steps += 1;
        lambda += h;
        let keep_going = observer.accept(&state, &next, h);
        let flipped = new_sheet != sheet;
        y = y_new;
        sheet = new_sheet;
        state = next;
        k1 = if flipped { system.rhs(&y, &y, sheet).0 } else { k7 };
        let habs = h_new.abs();
        result.hamiltonian = habs;
        result.max_hamiltonian = result.max_hamiltonian.max(habs);
        result.min_radius = result.min_radius.min(spacetime.radius(&state.pos, sheet).abs());

        let vel = [k1[0], k1[1], k1[2], k1[3]];
        if let Some(t) = spacetime.termination(&state.pos, &vel, sheet, &bounds) {
            result.fate = match t {
                Termination::Horizon => Fate::Horizon,
                Termination::Singularity => Fate::Singularity,
            };
            break;
        }
        if let Some(universe) = spacetime.escaping(&state.pos, &vel, sheet, escape_radius) {
            result.fate = Fate::Escaped {
                direction: spacetime.sky_direction(&state.pos, &vel, sheet, universe),
                universe,
            };
            break;
        }
        if !keep_going {
            result.fate = Fate::Absorbed;
            break;
        }

        let fac = if e > 0.0 { 0.9 * e.powf(-0.2) } else { 5.0 };
        let fac = if last_rejected { fac.min(1.0) } else { fac.min(5.0) };
        h *= fac.max(0.2);
        last_rejected = false;
    }
    result.end = state;
    result.affine = lambda;
    result
}
