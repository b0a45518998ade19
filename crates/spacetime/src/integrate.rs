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
//! In a Kerr–Newman spacetime without a horizon, where |k| > 10 |k_t| (the throat at
//! r ≈ M of a barely naked hole) the errors across the radial direction, which carry L_z
//! and Carter's Q, get a scale of their own, and a state that has drifted off the null
//! cone is projected back onto it (`Context::project`); every other ray is integrated
//! as before.
//!
//! Fates: `Horizon`, `Escaped` (with the asymptotic direction, corrected for the bending
//! still ahead of the ray beyond the escape radius), `Singularity`, `Absorbed`, `Trapped`
//! (bound between two turning points), `MaxSteps`, or `Error` with a reason. A non-finite
//! stage never leaves the integrator: it rejects the step.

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
    /// Radius (Boyer–Lindquist r, units of M) inside which a ray certain to fall into the
    /// horizon ends as `Horizon` (see `Spacetime::capture`): ∞, the default, ends it as
    /// soon as that is certain; set it to the innermost radius where something must
    /// still be seen along the ray (the renderer: its emitters' inner edge). Rays are
    /// followed no deeper than the horizon's margin whatever it is.
    pub capture_inside: f64,
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions {
            tolerance: 5e-10,
            max_steps: 200_000,
            escape_radius: None,
            max_step_fraction: 0.5,
            capture_inside: f64::INFINITY,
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
    /// Bound for ever between two turning points of its radial potential, where no
    /// emitter is (photon orbits near the ring of a naked singularity): nothing reaches
    /// the camera along it. Decided at launch (`Spacetime::capture`).
    Trapped,
    /// Numerical failure, with the reason.
    Error(String),
}

impl Fate {
    /// The fate without its data.
    pub fn kind(&self) -> FateKind {
        match self {
            Fate::Horizon => FateKind::Horizon,
            Fate::Escaped { .. } => FateKind::Escaped,
            Fate::Singularity => FateKind::Singularity,
            Fate::MaxSteps => FateKind::MaxSteps,
            Fate::Absorbed => FateKind::Absorbed,
            Fate::Trapped => FateKind::Trapped,
            Fate::Error(_) => FateKind::Error,
        }
    }

    /// The fate's name as printed in JSON.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// The kinds of [`Fate`], the index of every per-fate count (render statistics, the
/// GPU's counters, the checkpoint's counts). The codes are stored: the checkpoint
/// (`render::tiles`, GARGCKP4) writes its counts in code order, `render::adaptive::fate_bit`
/// sets bit `code`, and the shader's `FATE_*` constants are these codes, so a kind keeps
/// its code for ever and a new one takes the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum FateKind {
    Horizon = 0,
    Escaped = 1,
    Singularity = 2,
    MaxSteps = 3,
    Absorbed = 4,
    Error = 5,
    Trapped = 6,
}

impl FateKind {
    /// Every kind, in code order (`ALL[k.code()] == k`).
    pub const ALL: [FateKind; 7] = [
        FateKind::Horizon,
        FateKind::Escaped,
        FateKind::Singularity,
        FateKind::MaxSteps,
        FateKind::Absorbed,
        FateKind::Error,
        FateKind::Trapped,
    ];
    pub const COUNT: usize = FateKind::ALL.len();

    /// The stored code: the index into per-fate arrays.
    pub const fn code(self) -> usize {
        self as usize
    }

    /// The kind with this code.
    pub fn from_code(code: usize) -> Option<FateKind> {
        FateKind::ALL.get(code).copied()
    }

    /// The name printed in JSON (`--stats`, the Python module's statistics).
    pub const fn name(self) -> &'static str {
        match self {
            FateKind::Horizon => "horizon",
            FateKind::Escaped => "escaped",
            FateKind::Singularity => "singularity",
            FateKind::MaxSteps => "max_steps",
            FateKind::Absorbed => "absorbed",
            FateKind::Error => "error",
            FateKind::Trapped => "trapped",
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

impl RayResult {
    /// A ray at its start, not yet stepped: `max_steps` until something ends it, with
    /// the radius and |H| of the start.
    pub(crate) fn at_start(start: RayState, min_radius: f64, hamiltonian: f64) -> RayResult {
        RayResult {
            fate: Fate::MaxSteps,
            steps: 0,
            rejected: 0,
            start,
            end: start,
            min_radius,
            hamiltonian,
            max_hamiltonian: hamiltonian,
            affine: 0.0,
        }
    }
}

/// Hooks for whoever follows a ray: emitters that need short steps inside their volume
/// and accumulate along each accepted step, or a path recorder.
pub trait StepObserver {
    /// Largest step allowed from `state` (affine parameter units); `velocity` is the
    /// coordinate velocity dx^μ/dλ = ∂H/∂k_μ there, so a step of h moves the ray by
    /// h |dx/dλ| in coordinate distance. (Divide lengths by |dx/dλ|, not by |k|: near a
    /// horizon k_μ grows like 1/Δ while the ray's coordinate speed stays finite.)
    fn max_step(&mut self, _state: &RayState, _velocity: &Vec4) -> f64 {
        f64::INFINITY
    }
    /// Called after every accepted step; return `false` to stop the ray (its fate is then
    /// whatever the driver decides for the current state, e.g. an opaque hit).
    fn accept(&mut self, _from: &RayState, _to: &RayState, _dlambda: f64) -> bool {
        true
    }
    /// Called once, before the first step, when the ray is followed in closed form
    /// ([`crate::kerr_rays::trace_closed_form`]): its states are then exact points of
    /// the ray and every equatorial crossing is one of them, so caps that only serve the
    /// accuracy of interpolation between steps may be dropped. Returns the Boyer–Lindquist
    /// radius beyond which the observer needs no states at all (where its `max_step` is
    /// infinite the closed form may then jump from event to event); the default, ∞,
    /// asks for short chords everywhere. 0 says the observer samples nothing between
    /// states (as the thin disk, which needs its crossings only).
    fn closed_form(&mut self) -> f64 {
        f64::INFINITY
    }
    /// For a closed-form driver: `Some(c)` when, within the radius of
    /// [`StepObserver::closed_form`], everything the observer samples lies in the polar
    /// band |cos θ| ≤ c (Boyer–Lindquist θ): a chord whose ends and the ray between them
    /// lie outside the band adds nothing in [`StepObserver::accept`], and the caps of
    /// `max_step` there only bring the ray to the band. The driver then takes the ray
    /// from its first state outside the band straight to its next entry (or the next
    /// event: the radius, the end), exactly, with no `accept` for that stretch. The
    /// default, `None`, asks for states everywhere within the radius.
    fn closed_form_band(&self) -> Option<f64> {
        None
    }
    /// Whether the observer's response to a chord is the same at every azimuth: it reads
    /// only what a rotation about the spin axis leaves alone (r, θ, |x|, z, k_t, k_φ).
    /// A closed-form ray then hands it its states turned about the axis to the launch's
    /// φ̃ (and without t), which costs no elliptic integral for φ̃
    /// (`KerrRay::dense_without_azimuth`). The default, `false`, asks for the states as
    /// they are.
    fn axisymmetric(&self) -> bool {
        false
    }
    /// Whether the observer reads the states' coordinate time t (light-travel time).
    /// Without it a closed-form ray leaves t at the launch's, and its exact points (where
    /// the dense states cannot be chained) cost half as much; `dlambda` is the Hermite
    /// rule's either way (`kerr_rays::dense`: within 10⁻⁹ relative along a chain).
    fn needs_time(&self) -> bool {
        true
    }
    /// For a closed-form driver: `Some(range)` when the observer needs nothing of the ray
    /// but its crossings of the equatorial plane at Boyer–Lindquist radii in `range` (an
    /// opaque thin disk; an empty range: none, the sky alone) and its end, and what it
    /// does with a crossing is the same at every azimuth (it reads r, k_t and k_φ, not
    /// φ). The driver then hands it exactly those crossings through
    /// [`StepObserver::crossing`], each turned about the axis to φ̃ = 0, and no
    /// [`StepObserver::accept`] chords. The default, `None`, asks for every state.
    fn crossings_only(&self) -> Option<std::ops::RangeInclusive<f64>> {
        None
    }
    /// A crossing of the equatorial plane: `state` is the point of the ray on the plane
    /// (z = 0) with its momentum there, exact but for a rotation about the axis (see
    /// [`StepObserver::crossings_only`]), `r` its Boyer–Lindquist radius. Return `false`
    /// to stop the ray (absorbed).
    fn crossing(&mut self, _state: &RayState, _r: f64) -> bool {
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

/// Declares the tableau's coefficients and lists them in [`DORMAND_PRINCE`]. Each row
/// of the invocation is a row of the tableau, as it is printed in the paper.
macro_rules! tableau {
    ($($($name:ident = $value:expr),+;)*) => {
        $($(const $name: f64 = $value;)+)*

        /// The Dormand–Prince 5(4) tableau by name (Dormand & Prince 1980; Hairer,
        /// Nørsett & Wanner table 5.2): the GPU's WGSL integrator declares these, in f32.
        pub const DORMAND_PRINCE: &[(&str, f64)] = &[$($((stringify!($name), $name)),+),*];
    };
}

// Dormand–Prince 5(4) tableau: a_ij by rows, then the 5th-order weights b_i, then the
// error coefficients e_i = b_i − b̂_i (5th minus the embedded 4th order; b_2 = e_2 = 0).
// The nodes c_i are not needed: Hamilton's equations do not depend on λ.
tableau! {
    A21 = 1.0 / 5.0;
    A31 = 3.0 / 40.0,       A32 = 9.0 / 40.0;
    A41 = 44.0 / 45.0,      A42 = -56.0 / 15.0,      A43 = 32.0 / 9.0;
    A51 = 19372.0 / 6561.0, A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0, A54 = -212.0 / 729.0;
    A61 = 9017.0 / 3168.0,  A62 = -355.0 / 33.0,     A63 = 46732.0 / 5247.0, A64 = 49.0 / 176.0,
        A65 = -5103.0 / 18656.0;
    B1 = 35.0 / 384.0, B3 = 500.0 / 1113.0, B4 = 125.0 / 192.0, B5 = -2187.0 / 6784.0,
        B6 = 11.0 / 84.0;
    E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0, E5 = -17253.0 / 339200.0,
        E6 = 22.0 / 525.0, E7 = -1.0 / 40.0;
}

type Y = [f64; 8];

/// |H|/|k|² above which an accepted state with |k| > `TRANSVERSE_RATIO` |k_t| is
/// projected back onto the null cone (see `Context::project`).
const CONSTRAINT_DRIFT: f64 = 1e-9;

/// |k|/|k_t| beyond which, without a horizon, errors across the radial direction get
/// their own, tighter scale and drifted states are projected (see `Context::finish`).
const TRANSVERSE_RATIO: f64 = 10.0;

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

/// One Dormand–Prince 5(4) step of affine length `h` from `from`, without error control:
/// the 5th-order solution, each stage on the sheet reached from `from` (as the driver's
/// stages). Within an accepted step of length H, a step of h ≤ H from its start is at
/// least as accurate as the accepted one (local error ∝ h⁶), so this locates points
/// inside a step — an extremum of r, a crossing of a plane — to the integrator's own
/// accuracy, where an interpolant between the step's ends is only O(H⁴).
/// `None` when a stage is not finite.
pub fn dormand_prince_step(spacetime: &Spacetime, from: &RayState, h: f64) -> Option<RayState> {
    let y: Y = [
        from.pos[0],
        from.pos[1],
        from.pos[2],
        from.pos[3],
        from.p[0],
        from.p[1],
        from.p[2],
        from.p[3],
    ];
    let rhs = |arg: &Y| {
        let (x, p) = split(arg);
        let s = spacetime.sheet_after(&from.pos, &x, from.sheet);
        let (dx, dp, _) = spacetime.hamilton(&x, &p, s);
        [dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]]
    };
    let k1 = rhs(&y);
    let k2 = rhs(&combine(&y, h, &[(A21, &k1)]));
    let k3 = rhs(&combine(&y, h, &[(A31, &k1), (A32, &k2)]));
    let k4 = rhs(&combine(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]));
    let k5 = rhs(&combine(
        &y,
        h,
        &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)],
    ));
    let k6 = rhs(&combine(
        &y,
        h,
        &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
    ));
    let out = combine(
        &y,
        h,
        &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
    );
    if !out.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (pos, p) = split(&out);
    Some(RayState {
        pos,
        p,
        sheet: spacetime.sheet_after(&from.pos, &pos, from.sheet),
    })
}

/// Traces one ray until its fate is decided.
pub fn trace(
    spacetime: &Spacetime,
    start: RayState,
    options: &TraceOptions,
    observer: &mut impl StepObserver,
) -> RayResult {
    let mut out = run_lanes::<_, 1>(
        spacetime,
        std::slice::from_ref(&start),
        options,
        std::slice::from_mut(observer),
    );
    out.pop().expect("one ray in, one result out")
}

/// Traces many rays, several at a time in interleaved lanes: the Runge–Kutta stages of
/// one ray form a chain of dependent divisions and square roots, and interleaving
/// independent rays lets the processor overlap those latencies. Each ray keeps its own
/// step size and fate; results are identical to [`trace`] ray by ray.
/// `observers[i]` follows ray `i`.
pub fn trace_many<O: StepObserver>(
    spacetime: &Spacetime,
    starts: &[RayState],
    options: &TraceOptions,
    observers: &mut [O],
) -> Vec<RayResult> {
    assert_eq!(starts.len(), observers.len(), "one observer per ray");
    run_lanes::<O, LANES>(spacetime, starts, options, observers)
}

/// Rays integrated together by [`trace_many`].
pub const LANES: usize = 4;

/// What every lane shares.
struct Context<'a> {
    spacetime: &'a Spacetime,
    bounds: crate::Boundaries,
    options: &'a TraceOptions,
    scale: f64,
    stationary: bool,
    /// A Kerr–Newman spacetime without a horizon: only there must rays be followed
    /// through a region where |k| ≫ E (the throat at r ≈ M of a barely naked hole), and
    /// only there do `Context::project` and the transverse error scale apply.
    naked: bool,
}

/// One ray in flight.
struct Lane {
    ray: usize,
    y: Y,
    k1: Y,
    h: f64,
    sheet: f64,
    state: RayState,
    result: RayResult,
    last_rejected: bool,
    escape_radius: f64,
    /// Started inside the outer horizon and not out yet (see `Spacetime::termination_inside`).
    inside: bool,
    /// Where the ray ends as captured (`Spacetime::capture`, from its launch state).
    capture: crate::Capture,
}

impl Context<'_> {
    /// Right-hand side at `y`, on the sheet reached from the step's start.
    #[inline(always)]
    fn rhs(&self, y: &Y, start: &Y, sheet: f64) -> (Y, f64) {
        let (x, p) = split(y);
        let s = self
            .spacetime
            .sheet_after(&[start[0], start[1], start[2], start[3]], &x, sheet);
        let (dx, dp, h) = self.spacetime.hamilton(&x, &p, s);
        ([dx[0], dx[1], dx[2], dx[3], dp[0], dp[1], dp[2], dp[3]], h)
    }

    fn terminated(&self, t: Termination) -> Fate {
        match t {
            Termination::Horizon => Fate::Horizon,
            Termination::Singularity => Fate::Singularity,
        }
    }

    /// Sets a ray up; returns its result at once if it ends before the first step.
    fn start(&self, ray: usize, start: RayState) -> Result<Lane, RayResult> {
        let y: Y = [
            start.pos[0],
            start.pos[1],
            start.pos[2],
            start.pos[3],
            start.p[0],
            start.p[1],
            start.p[2],
            start.p[3],
        ];
        let sheet = start.sheet;
        let (k1, h0) = self.rhs(&y, &y, sheet);
        let r_start = linalg::norm3(&linalg::spatial(&start.pos));
        let min_radius = self.spacetime.radius(&start.pos, sheet).abs();
        let mut result = RayResult::at_start(start, min_radius, h0.abs());
        if y.iter().chain(k1.iter()).any(|v| !v.is_finite()) {
            result.fate =
                Fate::Error("the initial state or the metric at the camera is not finite".into());
            return Err(result);
        }
        let r0 = self.spacetime.radius(&start.pos, sheet);
        let inside = self.spacetime.starts_inside(r0, &self.bounds);
        let capture = self.spacetime.capture(
            &start.pos,
            &start.p,
            sheet,
            &self.bounds,
            self.options.capture_inside,
        );
        let vel0 = [k1[0], k1[1], k1[2], k1[3]];
        let ended = if inside {
            match self
                .spacetime
                .termination_inside(&start.pos, &vel0, r0, &self.bounds, &capture)
            {
                crate::InsideFate::Ended(t) => Some(t),
                _ => None,
            }
        } else {
            self.spacetime
                .termination(&start.pos, &vel0, r0, &self.bounds, &capture)
        };
        if let Some(t) = ended {
            result.fate = self.terminated(t);
            return Err(result);
        }
        if capture.trapped && !inside {
            result.fate = Fate::Trapped;
            return Err(result);
        }
        let speed = (k1[1] * k1[1] + k1[2] * k1[2] + k1[3] * k1[3])
            .sqrt()
            .max(1e-300);
        Ok(Lane {
            ray,
            y,
            k1,
            h: 1e-2 * r_start.max(self.scale) / speed,
            sheet,
            state: start,
            result,
            last_rejected: false,
            inside,
            capture,
            escape_radius: self
                .options
                .escape_radius
                .unwrap_or_else(|| (1e4 * self.scale).max(2.0 * r_start)),
        })
    }

    /// Chooses the next trial step; `Some(fate)` if the ray must stop first.
    fn prepare(&self, lane: &mut Lane, observer: &mut impl StepObserver) -> Option<Fate> {
        if lane.result.steps >= self.options.max_steps {
            return Some(Fate::MaxSteps);
        }
        let (y, k1) = (&lane.y, &lane.k1);
        // Step cap h ≤ fraction · r/|v|, compared in squares to spare two square roots.
        let r2_here = (y[1] * y[1] + y[2] * y[2] + y[3] * y[3]).max(self.scale * self.scale);
        let v2 = k1[1] * k1[1] + k1[2] * k1[2] + k1[3] * k1[3];
        let frac = self.options.max_step_fraction;
        if lane.h * lane.h * v2 > frac * frac * r2_here {
            lane.h = frac * r2_here.sqrt() / v2.sqrt().max(1e-300);
        }
        lane.h = lane
            .h
            .min(observer.max_step(&lane.state, &[k1[0], k1[1], k1[2], k1[3]]));
        if !(lane.h > 1e-15 * self.scale) {
            return Some(Fate::Error(format!(
                "step size underflow at r = {:.6e} (the metric varies too fast to integrate)",
                self.spacetime.radius(&lane.state.pos, lane.sheet)
            )));
        }
        None
    }

    /// Stage `s` (1..=5 → k2..k6) of a lane's trial step.
    #[inline(always)]
    fn stage(&self, lane: &Lane, k: &[Y; 7], s: usize) -> Y {
        let (y, h) = (&lane.y, lane.h);
        let arg = match s {
            1 => combine(y, h, &[(A21, &lane.k1)]),
            2 => combine(y, h, &[(A31, &lane.k1), (A32, &k[1])]),
            3 => combine(y, h, &[(A41, &lane.k1), (A42, &k[1]), (A43, &k[2])]),
            4 => combine(
                y,
                h,
                &[(A51, &lane.k1), (A52, &k[1]), (A53, &k[2]), (A54, &k[3])],
            ),
            _ => combine(
                y,
                h,
                &[
                    (A61, &lane.k1),
                    (A62, &k[1]),
                    (A63, &k[2]),
                    (A64, &k[3]),
                    (A65, &k[4]),
                ],
            ),
        };
        self.rhs(&arg, y, lane.sheet).0
    }

    /// Puts an accepted state back on the null cone when the Runge–Kutta error has moved
    /// it off by more than `CONSTRAINT_DRIFT` of |k|², in a spacetime without a horizon
    /// where |k| > `TRANSVERSE_RATIO` |k_t| (a projection method: Hairer, Lubich & Wanner,
    /// *Geometric Numerical Integration*, §IV.4): one Newton step k_i → k_i − μ v_i along
    /// v = ∂H/∂k (spatial part; k_t, hence E, is kept), μ = H/|v|². In the throat of a
    /// barely naked hole (Δ_min ≪ M²) |k| ~ 1/Δ and the per-step errors of 10⁻⁶ |k| add
    /// up to |H|/|k|² ~ 10⁻⁴ within a few thousand steps, after which the state is no
    /// longer a light ray: it settles onto a spurious trapped orbit whose |k| grows
    /// without bound (step-size underflow; a = 1.0001 from 3 M: 14 of 2 304 rays).
    /// Everywhere else rays are left exactly as the Runge–Kutta step makes them: at the
    /// image tolerance |H| drifts to ~10⁻⁷ harmlessly, and projecting those too would
    /// change every picture at that level and part the CPU from the GPU (measured: the
    /// camera 0.03 M above an inner horizon, GPU vs CPU mean 2.9 % instead of 1.7 %).
    /// Returns the corrected state, its derivatives and H.
    fn project(&self, y: &Y, k: &Y, h: f64, start: &Y, sheet: f64) -> Option<(Y, Y, f64)> {
        let ks2 = y[5] * y[5] + y[6] * y[6] + y[7] * y[7];
        let k2 = y[4] * y[4] + ks2;
        let v2 = k[1] * k[1] + k[2] * k[2] + k[3] * k[3];
        // (False for a NaN H or velocity.)
        let drifted = self.naked
            && ks2 > (TRANSVERSE_RATIO * y[4]).powi(2)
            && h.abs() > CONSTRAINT_DRIFT * k2
            && v2 > 0.0;
        if !drifted {
            return None;
        }
        let mu = h / v2;
        let mut out = *y;
        for i in 1..4 {
            out[i + 4] -= mu * k[i];
        }
        let (k_new, h_new) = self.rhs(&out, start, sheet);
        let finite = out.iter().chain(k_new.iter()).all(|v| v.is_finite());
        (finite && h_new.abs() < h.abs()).then_some((out, k_new, h_new))
    }

    /// Accepts or rejects a trial step from its stages; `Some(fate)` when the ray ends.
    fn finish(
        &self,
        lane: &mut Lane,
        k: &[Y; 7],
        observer: &mut impl StepObserver,
    ) -> Option<Fate> {
        let tol = self.options.tolerance;
        let (y, h, k1) = (lane.y, lane.h, lane.k1);
        let mut y_new = combine(
            &y,
            h,
            &[
                (B1, &k1),
                (B3, &k[2]),
                (B4, &k[3]),
                (B5, &k[4]),
                (B6, &k[5]),
            ],
        );
        let (mut k7, mut h_new) = self.rhs(&y_new, &y, lane.sheet);

        // Error estimate, scaled per group (see the module docs).
        let mut err = [0.0; 8];
        for (i, e) in err.iter_mut().enumerate() {
            *e = h
                * (E1 * k1[i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k7[i]);
        }
        let sq = |v: &Y, o: usize| v[o] * v[o] + v[o + 1] * v[o + 1] + v[o + 2] * v[o + 2];
        let pos_scale = tol * sq(&y, 1).max(sq(&y_new, 1)).sqrt().max(self.scale);
        let mom_scale = tol * sq(&y, 5).max(sq(&y_new, 5)).sqrt().max(1e-300);
        let mut e = 0.0_f64;
        for i in 1..4 {
            e = e
                .max(err[i].abs() / pos_scale)
                .max(err[i + 4].abs() / mom_scale);
        }
        // Where |k| far exceeds the energy in a spacetime without a horizon (a backward ray
        // in the throat of a barely naked hole has k ≈ k_r ∇r with k_r ~ 1/Δ), a relative
        // error of |k| in the components across ∇r — which carry L_z and Carter's Q,
        // O(E r) — would let those constants random-walk by O(tol |k| r) a step: they are
        // held to tol · max(|k_⊥|, 10 |k_t|) instead. (Near a horizon the rays with
        // |k| ≫ E are certain to fall in, or inside it; they are integrated as before.)
        let k_norm = sq(&y, 5).max(sq(&y_new, 5)).sqrt();
        let k_t = y[4].abs();
        if self.naked && k_norm > TRANSVERSE_RATIO * k_t {
            if let Some(n) = self
                .spacetime
                .radial_direction(&[y[0], y[1], y[2], y[3]], lane.sheet)
            {
                let across = |v: &[f64]| {
                    let along = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
                    let w = [
                        v[0] - along * n[0],
                        v[1] - along * n[1],
                        v[2] - along * n[2],
                    ];
                    (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
                };
                let k_across = across(&y_new[5..8]);
                let scale_across = tol
                    * k_across
                        .max(TRANSVERSE_RATIO * k_t)
                        .max(1e-6 * k_norm)
                        .max(1e-300);
                e = e.max(across(&err[5..8]) / scale_across);
                // The same constants move by |δx_⊥| |k| under a position error across ∇r.
                let ratio = (TRANSVERSE_RATIO * k_t / k_norm).max(1e-6);
                e = e.max(across(&err[1..4]) / (pos_scale * ratio));
            }
        }
        if !self.stationary {
            e = e.max(err[0].abs() / (tol * y[0].abs().max(self.scale)));
            e = e.max(err[4].abs() / (tol * y[4].abs().max(1e-300)));
        }
        let finite = e.is_finite() && y_new.iter().chain(k7.iter()).all(|v| v.is_finite());
        if !finite || e > 1.0 {
            lane.result.rejected += 1;
            lane.h *= if finite {
                (0.9 * e.powf(-0.2)).clamp(0.1, 0.9)
            } else {
                0.25
            };
            lane.last_rejected = true;
            if lane.result.rejected > 50 * self.options.max_steps.max(1000) {
                return Some(Fate::Error("too many rejected steps".into()));
            }
            return None;
        }

        // Accept.
        if let Some((y_proj, k_proj, h_proj)) = self.project(&y_new, &k7, h_new, &y, lane.sheet) {
            y_new = y_proj;
            k7 = k_proj;
            h_new = h_proj;
        }
        let (x_new, p_new) = split(&y_new);
        let new_sheet = self
            .spacetime
            .sheet_after(&lane.state.pos, &x_new, lane.sheet);
        let next = RayState {
            pos: x_new,
            p: p_new,
            sheet: new_sheet,
        };
        lane.result.steps += 1;
        lane.result.affine += h;
        let keep_going = observer.accept(&lane.state, &next, h);
        let flipped = new_sheet != lane.sheet;
        lane.y = y_new;
        lane.sheet = new_sheet;
        lane.state = next;
        lane.k1 = if flipped {
            self.rhs(&y_new, &y_new, new_sheet).0
        } else {
            k7
        };
        let habs = h_new.abs();
        lane.result.hamiltonian = habs;
        lane.result.max_hamiltonian = lane.result.max_hamiltonian.max(habs);
        let r_now = self.spacetime.radius(&lane.state.pos, new_sheet);
        lane.result.min_radius = lane.result.min_radius.min(r_now.abs());

        let vel = [lane.k1[0], lane.k1[1], lane.k1[2], lane.k1[3]];
        if lane.inside {
            match self.spacetime.termination_inside(
                &lane.state.pos,
                &vel,
                r_now,
                &self.bounds,
                &lane.capture,
            ) {
                crate::InsideFate::Ended(t) => return Some(self.terminated(t)),
                crate::InsideFate::Left => lane.inside = false,
                crate::InsideFate::Still => {}
            }
        } else if let Some(t) =
            self.spacetime
                .termination(&lane.state.pos, &vel, r_now, &self.bounds, &lane.capture)
        {
            return Some(self.terminated(t));
        }
        if let Some(universe) =
            self.spacetime
                .escaping(&lane.state.pos, &vel, new_sheet, lane.escape_radius)
        {
            return Some(Fate::Escaped {
                direction: self
                    .spacetime
                    .sky_direction(&lane.state.pos, &vel, new_sheet, universe),
                universe,
            });
        }
        if !keep_going {
            return Some(Fate::Absorbed);
        }
        let fac = if e > 0.0 { 0.9 * e.powf(-0.2) } else { 5.0 };
        let fac = if lane.last_rejected {
            fac.min(1.0)
        } else {
            fac.min(5.0)
        };
        // The error of a step of given length falls as r grows (far away the solution is
        // nearly a straight line), so the controller works with h/r: a ray moving inwards
        // shrinks its next step in proportion, instead of overshooting and being rejected
        // on every other step, and an outgoing ray grows it.
        let r_old = sq(&y, 1).sqrt().max(self.scale);
        let r_new = sq(&y_new, 1).sqrt().max(self.scale);
        lane.h *= fac.max(0.2) * (r_new / r_old);
        lane.last_rejected = false;
        None
    }
}

fn run_lanes<O: StepObserver, const L: usize>(
    spacetime: &Spacetime,
    starts: &[RayState],
    options: &TraceOptions,
    observers: &mut [O],
) -> Vec<RayResult> {
    let mut bounds = spacetime.boundaries();
    // The photon-orbit shortcut (custom metrics) may only end rays inside the radius the
    // options allow.
    bounds.photon_capture = bounds
        .photon_capture
        .map(|rc| rc.min(options.capture_inside));
    let ctx = Context {
        spacetime,
        bounds,
        options,
        scale: spacetime.scale(),
        stationary: spacetime.is_stationary(),
        naked: matches!(spacetime, Spacetime::KerrNewman(_)) && bounds.horizon.is_none(),
    };
    let n = starts.len();
    let mut results: Vec<Option<RayResult>> = vec![None; n];
    let mut lanes: [Option<Lane>; L] = std::array::from_fn(|_| None);
    let mut next = 0;
    let end = |lane: Lane, fate: Fate, results: &mut Vec<Option<RayResult>>| {
        let mut r = lane.result;
        r.fate = fate;
        r.end = lane.state;
        results[lane.ray] = Some(r);
    };
    loop {
        for slot in lanes.iter_mut() {
            while slot.is_none() && next < n {
                match ctx.start(next, starts[next]) {
                    Ok(lane) => *slot = Some(lane),
                    Err(done) => results[next] = Some(done),
                }
                next += 1;
            }
        }
        if lanes.iter().all(Option::is_none) {
            break;
        }
        for slot in lanes.iter_mut() {
            if let Some(lane) = slot {
                if let Some(fate) = ctx.prepare(lane, &mut observers[lane.ray]) {
                    end(slot.take().expect("lane"), fate, &mut results);
                }
            }
        }
        // The stages, interleaved across lanes.
        let mut k = [[[0.0; 8]; 7]; L];
        for s in 1..6 {
            for (lane, kl) in lanes.iter().zip(k.iter_mut()) {
                if let Some(lane) = lane {
                    kl[s] = ctx.stage(lane, kl, s);
                }
            }
        }
        for (slot, kl) in lanes.iter_mut().zip(k.iter()) {
            if let Some(lane) = slot {
                if let Some(fate) = ctx.finish(lane, kl, &mut observers[lane.ray]) {
                    end(slot.take().expect("lane"), fate, &mut results);
                }
            }
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every ray ends"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::FateKind;

    #[test]
    fn every_fate_kind_is_at_its_code_in_all() {
        for (i, k) in FateKind::ALL.iter().enumerate() {
            assert_eq!(k.code(), i, "{k:?}");
            assert_eq!(FateKind::from_code(i), Some(*k));
        }
        assert_eq!(FateKind::from_code(FateKind::COUNT), None);
    }

    /// The codes are stored in checkpoints (GARGCKP4 counts in code order) and their names
    /// are the `--stats` JSON keys: these pairs must never change.
    #[test]
    fn stored_codes_and_names_are_those_of_existing_checkpoints() {
        let stored = [
            (0, "horizon"),
            (1, "escaped"),
            (2, "singularity"),
            (3, "max_steps"),
            (4, "absorbed"),
            (5, "error"),
            (6, "trapped"),
        ];
        let now: Vec<(usize, &str)> = FateKind::ALL.iter().map(|k| (k.code(), k.name())).collect();
        assert_eq!(now, stored);
    }
}
