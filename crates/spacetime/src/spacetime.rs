//! The closed set of spacetimes, dispatched by `match` (one arm per metric), and the
//! per-spacetime facts the rest of the program needs: horizons, photon orbits, ISCO,
//! Keplerian Ω, where rays end, and conserved quantities.

use crate::custom::{CustomMetric, CustomMetricError, CustomMetricSpec};
use crate::ellis::EllisWormhole;
use crate::kerr_newman::{KerrNewman, RadialPotential, SINGULARITY_SIGMA};
use crate::linalg::{self, Mat4, Vec4};
use crate::orbits::{self, Direction, EquatorialMetric};

/// A spacetime with its parameters (geometric units).
#[derive(Clone, Debug)]
pub enum Spacetime {
    /// Minkowski space.
    Flat,
    /// Kerr–Newman family (Schwarzschild: a = Q = 0; Kerr: Q = 0; Reissner–Nordström: a = 0).
    KerrNewman(KerrNewman),
    /// Ellis–Bronnikov wormhole.
    Ellis(EllisWormhole),
    /// A metric typed in by the user.
    Custom(Box<CustomSpacetime>),
}

/// A user-defined metric plus the facts derived from it once, at construction.
#[derive(Clone, Debug)]
pub struct CustomSpacetime {
    pub metric: CustomMetric,
    /// Outer horizon radius (given by the user, or found where g^{rr} = 0 on the equator).
    pub horizon: Option<f64>,
    /// Length scale for tolerances (the user's `scale`, default 1).
    pub scale: f64,
    /// Radii of the prograde/retrograde photon orbits and ISCOs found numerically.
    photon: [Option<f64>; 2],
    isco: [Option<f64>; 2],
}

/// Why a spacetime could not be built.
#[derive(Debug, Clone)]
pub enum SpacetimeError {
    Custom(CustomMetricError),
    Invalid(String),
}

impl std::fmt::Display for SpacetimeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpacetimeError::Custom(e) => write!(f, "{e}"),
            SpacetimeError::Invalid(s) => write!(f, "{s}"),
        }
    }
}
impl std::error::Error for SpacetimeError {}

/// How a ray's integration stops inside the spacetime (escape is handled separately).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Termination {
    Horizon,
    Singularity,
}

/// A ray that started inside the outer horizon: still inside, out (an ordinary ray from
/// now on), or ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InsideFate {
    Still,
    Left,
    Ended(Termination),
}

/// Where rays end in a spacetime (see [`Spacetime::termination`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundaries {
    /// Outer horizon radius (signed), if any.
    pub horizon: Option<f64>,
    /// Inner horizon radius (signed), if any (equal to `horizon` when degenerate).
    pub inner_horizon: Option<f64>,
    /// |r+| + [`Spacetime::horizon_margin`]. Kerr–Newman: the deepest a ray certain to
    /// be captured is followed (when an emitter reaches further in than it would
    /// otherwise end); custom metrics: |r| below which a ray counts as captured.
    pub capture_radius: f64,
    /// Σ below which a ray counts as having hit the singularity.
    pub singular_sigma: f64,
    /// Custom metrics only (the Kerr–Newman family decides per ray, see
    /// [`Spacetime::capture`]): inside this radius an ingoing ray is certainly captured
    /// (just inside the prograde photon orbit, the smallest radius at which a photon
    /// from infinity can turn); `None` disables the shortcut.
    pub photon_capture: Option<f64>,
}

/// Where one ray ends as captured, decided once from its constants of motion (see
/// [`Spacetime::capture`]); radii are |r| on the horizon's sheet, units of M.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capture {
    /// A ray moving towards the horizon with |r| below this is certain to reach it and
    /// ends as `Horizon` (0: never).
    pub radius: f64,
    /// `radius` is the smallest root ρ of the ray's radial potential above r+ and no
    /// emitter reaches ρ: a ray inside it ends whichever way it moves (it can only rise
    /// to ρ and fall back).
    pub confined: bool,
    /// A ray that started inside the outer horizon ends as `Horizon` once it is between
    /// the horizons with r ≥ this (∞: it leaves through r+ instead; see
    /// [`Spacetime::termination_inside`]).
    pub inside_end: f64,
    /// The ray is bound: its radial potential confines it between two turning points
    /// outside any horizon, and no emitter reaches that shell (fate `Trapped`).
    pub trapped: bool,
}

impl Capture {
    /// No capture (spacetimes without a horizon, custom metrics).
    pub const NONE: Capture = Capture {
        radius: 0.0,
        confined: false,
        inside_end: f64::INFINITY,
        trapped: false,
    };
}

/// Relative slack of the radial-potential test (see [`RadialPotential::new`]): far
/// above the rounding of R and the drift of E, L, Q along a ray at the tolerances used
/// (≲ 10⁻¹⁰), far below anything visible (it moves the capture boundary by ~10⁻⁹ in
/// λ or η, or by ~3 × 10⁻⁵ M in radius where R has a double root).
pub const CAPTURE_SLACK: f64 = 1e-9;

/// At an exactly degenerate horizon (a² + Q² = M², a ≠ 0) the prograde photon orbit lies
/// on the horizon and a ray can turn at any r_t > M; before it comes back out it winds
/// ∫ 2a dr/Δ ~ 2a/(r_t − M) radians in φ̃ in the throat (and as many in Boyer–Lindquist
/// φ): at the image tolerance about 60 M/(r_t − M) steps (measured from a camera at
/// 1.02 M in the extremal a = 0.6, Q = 0.8 hole: 5.1 × 10⁴ steps for r_t = M + 1.15 ×
/// 10⁻³ M). A ray whose turning point lies within this distance (units of the scale) of
/// r+ is ended as captured instead: it would need more than ~6 × 10⁴ steps (the limit
/// is 2 × 10⁵), and its sky direction, after hundreds of turns, is lost in the pixel
/// anyway. Only exactly
/// extremal spinning holes have such rays: below extremality photons turn no closer
/// than the prograde photon orbit (1.0073 M at a = 0.99998), and for Q² = M², a = 0
/// nothing winds.
pub const DEGENERATE_THROAT: f64 = 1e-3;

/// Constants of motion of a ray (per unit of the photon's energy scale).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conserved {
    /// E = −p_t.
    pub energy: f64,
    /// L_z = x p_y − y p_x.
    pub angular_momentum: f64,
    /// Carter's constant Q (Kerr–Newman family only).
    pub carter: Option<f64>,
}

fn index(direction: Direction) -> usize {
    match direction {
        Direction::Prograde => 0,
        Direction::Retrograde => 1,
    }
}

impl CustomSpacetime {
    /// Builds a custom spacetime; `horizon` overrides the automatic search and `scale` sets
    /// the length unit of the tolerances and of the orbit searches.
    pub fn new(
        spec: &CustomMetricSpec,
        horizon: Option<f64>,
        scale: f64,
    ) -> Result<Self, SpacetimeError> {
        let metric = CustomMetric::new(spec).map_err(SpacetimeError::Custom)?;
        let mut cs = CustomSpacetime {
            metric,
            horizon,
            scale,
            photon: [None; 2],
            isco: [None; 2],
        };
        let probe = cs.metric.g_cov(&[0.0, 1e3 * scale, 0.0, 0.0]);
        if probe.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SpacetimeError::Invalid(format!(
                "the custom metric is not finite at r = {} on the equator",
                1e3 * scale
            )));
        }
        if cs.horizon.is_none() {
            // Outermost radius where g^{rr} = n_i n_j g^{ij} (n radial) vanishes on the
            // equator: there no observer can stay at fixed r.
            cs.horizon = orbits::outermost_root(
                |r| {
                    let (gc, _) = cs.metric.g_con_with_gradient(&[0.0, r, 0.0, 0.0]);
                    gc[1][1].is_finite().then_some(gc[1][1])
                },
                1e-3 * scale,
                1e3 * scale,
            );
        }
        let r_min = cs.horizon.map_or(1e-3 * scale, |h| h * (1.0 + 1e-9));
        for d in [Direction::Prograde, Direction::Retrograde] {
            cs.photon[index(d)] = orbits::photon_orbit(|r| cs.equatorial(r), d, r_min..1e3 * scale);
            let isco_min = cs.photon[index(d)].unwrap_or(r_min);
            cs.isco[index(d)] = orbits::isco(|r| cs.equatorial(r), d, isco_min..1e3 * scale);
        }
        Ok(cs)
    }

    /// Equatorial metric functions at (x, y, z) = (r, 0, 0): g_tφ = r g_ty,
    /// g_φφ = r² g_yy, and their r-derivatives from ∂_x g_μν = −g_μα ∂_x g^{αβ} g_βν.
    pub fn equatorial(&self, r: f64) -> EquatorialMetric {
        let pos = [0.0, r, 0.0, 0.0];
        let g = self.metric.g_cov(&pos);
        let (g_con, dg_con) = self.metric.g_con_with_gradient(&pos);
        let dg = linalg::mat_mul(&linalg::mat_mul(&g, &dg_con[1]), &g);
        EquatorialMetric {
            g_tt: g[0][0],
            g_tphi: r * g[0][2],
            g_phiphi: r * r * g[2][2],
            d_g_tt: -dg[0][0],
            d_g_tphi: g[0][2] - r * dg[0][2],
            d_g_phiphi: 2.0 * r * g[2][2] - r * r * dg[2][2],
            // r = |x|, so ∇r = ∂_x at (r, 0, 0).
            g_rr_con: g_con[1][1],
        }
    }
}

impl Spacetime {
    /// Schwarzschild of mass M.
    pub fn schwarzschild(mass: f64) -> Self {
        Spacetime::KerrNewman(KerrNewman {
            mass,
            spin: 0.0,
            charge: 0.0,
        })
    }

    /// Kerr of mass M and spin a.
    pub fn kerr(mass: f64, spin: f64) -> Self {
        Spacetime::KerrNewman(KerrNewman {
            mass,
            spin,
            charge: 0.0,
        })
    }

    /// The Kerr black hole this spacetime is, if it is one: M > 0, no charge and a
    /// horizon (|a| < M, with the rounding margin of [`KerrNewman::extremality`]) —
    /// where Kerr's closed forms (Page–Thorne's flux, the closed-form ray tracer) apply.
    pub fn kerr_hole(&self) -> Option<&KerrNewman> {
        match self {
            Spacetime::KerrNewman(kn)
                if kn.mass > 0.0 && kn.charge == 0.0 && kn.extremality() > 0.0 =>
            {
                Some(kn)
            }
            _ => None,
        }
    }

    /// A short name of the family, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Spacetime::Flat => "flat",
            Spacetime::KerrNewman(_) => "kerr-newman",
            Spacetime::Ellis(_) => "ellis-wormhole",
            Spacetime::Custom(_) => "custom",
        }
    }

    /// Length scale of the spacetime (largest parameter), for tolerances and limits.
    pub fn scale(&self) -> f64 {
        match self {
            Spacetime::Flat => 1.0,
            Spacetime::KerrNewman(kn) => kn.scale(),
            Spacetime::Ellis(e) => e.throat,
            Spacetime::Custom(c) => c.scale,
        }
    }

    /// True when the metric does not depend on t (then E = −p_t is exact).
    pub fn is_stationary(&self) -> bool {
        match self {
            Spacetime::Custom(c) => c.metric.is_stationary(),
            _ => true,
        }
    }

    /// Covariant metric g_μν at `pos` on `sheet` (±1; only Kerr–Newman with a ≠ 0 has two).
    pub fn g_cov(&self, pos: &Vec4, sheet: f64) -> Mat4 {
        match self {
            Spacetime::Flat => linalg::MINKOWSKI,
            Spacetime::KerrNewman(kn) => kn.g_cov(pos, sheet),
            Spacetime::Ellis(e) => {
                let r = (pos[1] * pos[1] + pos[2] * pos[2] + pos[3] * pos[3]).sqrt();
                let phi = e.conformal_factor(r);
                let mut g = linalg::MINKOWSKI;
                for (i, row) in g.iter_mut().enumerate().skip(1) {
                    row[i] = phi;
                }
                g
            }
            Spacetime::Custom(c) => c.metric.g_cov(pos),
        }
    }

    /// Contravariant metric g^{μν}.
    pub fn g_con(&self, pos: &Vec4, sheet: f64) -> Mat4 {
        match self {
            Spacetime::KerrNewman(kn) => kn.g_con(pos, sheet),
            Spacetime::Custom(c) => c.metric.g_con_with_gradient(pos).0,
            _ => linalg::invert(&self.g_cov(pos, sheet)).unwrap_or(linalg::MINKOWSKI),
        }
    }

    /// Hamilton's equations: (dx^μ/dλ = ∂H/∂p_μ, dp_μ/dλ = −∂H/∂x^μ, H).
    #[inline(always)]
    pub fn hamilton(&self, pos: &Vec4, p: &Vec4, sheet: f64) -> (Vec4, Vec4, f64) {
        match self {
            Spacetime::Flat => (
                [-p[0], p[1], p[2], p[3]],
                [0.0; 4],
                0.5 * (-p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]),
            ),
            Spacetime::KerrNewman(kn) => kn.hamilton(pos, p, sheet),
            Spacetime::Ellis(e) => e.hamilton(pos, p),
            Spacetime::Custom(c) => {
                let (g, dg) = c.metric.g_con_with_gradient(pos);
                let dx = linalg::mat_vec(&g, p);
                let mut dp = [0.0; 4];
                for (a, dpa) in dp.iter_mut().enumerate() {
                    *dpa = -0.5 * linalg::quad(&dg[a], p, p);
                }
                (dx, dp, 0.5 * linalg::dot(p, &dx))
            }
        }
    }

    /// The sheet a point reached from `from` lands on. A straight segment from `from` to
    /// `to` that crosses z = 0 inside the ring x² + y² < a² passes through the disk r = 0
    /// onto the other sheet (see [`crate::kerr_newman`]). Used for each Runge–Kutta stage
    /// relative to the step's start, so every stage sees the smooth continuation.
    #[inline(always)]
    pub fn sheet_after(&self, from: &Vec4, to: &Vec4, sheet: f64) -> f64 {
        if let Spacetime::KerrNewman(kn) = self {
            if kn.spin != 0.0 && from[3] * to[3] < 0.0 {
                let s = from[3] / (from[3] - to[3]);
                let x = from[1] + s * (to[1] - from[1]);
                let y = from[2] + s * (to[2] - from[2]);
                if x * x + y * y < kn.spin * kn.spin {
                    return -sheet;
                }
            }
        }
        sheet
    }

    /// Signed radial coordinate: Boyer–Lindquist r (negative on the r < 0 sheet) for the
    /// Kerr–Newman family, proper distance ℓ from the throat (negative on the far side)
    /// for the wormhole, |x| otherwise.
    pub fn radius(&self, pos: &Vec4, sheet: f64) -> f64 {
        match self {
            Spacetime::KerrNewman(kn) => kn.radius(pos[1], pos[2], pos[3], sheet),
            Spacetime::Ellis(e) => e.proper_distance(linalg::norm3(&linalg::spatial(pos))),
            _ => linalg::norm3(&linalg::spatial(pos)),
        }
    }

    /// Unit Euclidean vector along the gradient of the radial coordinate (Kerr–Newman:
    /// ∇r ∝ (x r², y r², z (r² + a²)) from r⁴ − (R² − a²) r² − a² z² = 0); `None` for the
    /// other metrics and where it is undefined (the ring's disk).
    pub fn radial_direction(&self, pos: &Vec4, sheet: f64) -> Option<[f64; 3]> {
        let Spacetime::KerrNewman(kn) = self else {
            return None;
        };
        let r = kn.radius(pos[1], pos[2], pos[3], sheet);
        let r2 = r * r;
        let w = [pos[1] * r2, pos[2] * r2, pos[3] * (r2 + kn.spin * kn.spin)];
        let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        (n > 0.0 && n.is_finite()).then(|| [w[0] / n, w[1] / n, w[2] / n])
    }

    /// (r, θ, φ) of a point: Boyer–Lindquist-like (r, θ, φ̃) for Kerr–Newman, (ℓ, θ, φ)
    /// for the wormhole, flat spherical angles otherwise.
    pub fn spherical(&self, pos: &Vec4, sheet: f64) -> [f64; 3] {
        match self {
            Spacetime::KerrNewman(kn) => {
                kn.spheroidal_from_cartesian(pos[1], pos[2], pos[3], sheet)
            }
            _ => {
                let rho = pos[1].hypot(pos[2]);
                [
                    self.radius(pos, sheet),
                    rho.atan2(pos[3]),
                    pos[2].atan2(pos[1]),
                ]
            }
        }
    }

    /// Horizon radii, outer first (signed for Kerr–Newman; see [`KerrNewman::horizons`]).
    pub fn horizons(&self) -> Vec<f64> {
        match self {
            Spacetime::KerrNewman(kn) => kn.horizons(),
            Spacetime::Custom(c) => c.horizon.into_iter().collect(),
            _ => Vec::new(),
        }
    }

    /// The circumference radius (equatorial circumference / 2π) of the circle at
    /// `radius`, where `radius` is in the radial coordinate every radius of this API is
    /// given in — the one [`Spacetime::radius`] measures: Boyer–Lindquist r for the
    /// Kerr–Newman family (r = √(r² + a² + (2Mr − Q²)a²/r²) only at a = 0), the signed
    /// proper radial distance ℓ for the Ellis wormhole (√(ℓ² + b₀²): the throat ℓ = 0
    /// has circumference radius b₀), the equatorial chart's r for typed-in metrics.
    /// For a static orbit of photons the critical impact parameter is this radius over
    /// √(−g_tt) there (tested against 3√3 M, 4 M and b₀).
    pub fn circumference_radius(&self, radius: f64) -> f64 {
        match self {
            Spacetime::Flat => radius.abs(),
            Spacetime::Ellis(e) => radius.hypot(e.throat),
            Spacetime::KerrNewman(kn) => kn.equatorial(radius).g_phiphi.max(0.0).sqrt(),
            Spacetime::Custom(c) => c.equatorial(radius).g_phiphi.max(0.0).sqrt(),
        }
    }

    /// Radius of the circular equatorial photon orbit, where one exists outside the
    /// horizon (or the singularity), in the radial coordinate of [`Spacetime::radius`]
    /// like every radius here (horizons, ISCO): for the Ellis wormhole the throat, ℓ = 0
    /// (its circumference radius is b₀: [`Spacetime::circumference_radius`]).
    pub fn photon_orbit(&self, direction: Direction) -> Option<f64> {
        match self {
            Spacetime::Flat => None,
            // The throat: proper distance ℓ = 0, area radius b₀.
            Spacetime::Ellis(_) => Some(0.0),
            Spacetime::KerrNewman(kn) => {
                if kn.mass <= 0.0 {
                    return None;
                }
                if kn.charge == 0.0 {
                    // Kerr closed form; for |a| > M the prograde orbit is gone.
                    return orbits::kerr::photon_orbit(kn.mass, kn.spin, direction);
                }
                let r_min = kn
                    .horizons()
                    .first()
                    .copied()
                    .unwrap_or(0.0)
                    .max(1e-9 * kn.scale());
                let outside = r_min * (1.0 + 1e-12)..1e3 * kn.scale();
                orbits::photon_orbit(|r| kn.equatorial(r), direction, outside)
            }
            Spacetime::Custom(c) => c.photon[index(direction)],
        }
    }

    /// Radius of the innermost stable circular orbit, where one exists.
    pub fn isco(&self, direction: Direction) -> Option<f64> {
        match self {
            Spacetime::Flat | Spacetime::Ellis(_) => None,
            Spacetime::KerrNewman(kn) => {
                if kn.mass <= 0.0 {
                    return None;
                }
                if kn.charge == 0.0 && kn.spin.abs() <= kn.mass {
                    return orbits::kerr::isco(kn.mass, kn.spin, direction);
                }
                let r_min = self
                    .photon_orbit(direction)
                    .or(kn.horizons().first().copied())
                    .unwrap_or(1e-6 * kn.scale());
                let outside = r_min * (1.0 + 1e-9)..1e3 * kn.scale();
                orbits::isco(|r| kn.equatorial(r), direction, outside)
            }
            Spacetime::Custom(c) => c.isco[index(direction)],
        }
    }

    /// Keplerian angular velocity Ω = dφ/dt of a circular equatorial geodesic at radius r
    /// (Kerr: Ω = ±M^{1/2}/(r^{3/2} ± aM^{1/2})), `None` where none exists (negative mass,
    /// the wormhole without mass, inside the photon orbit).
    pub fn keplerian_omega(&self, r: f64, direction: Direction) -> Option<f64> {
        let eq = match self {
            Spacetime::Flat | Spacetime::Ellis(_) => return None,
            Spacetime::KerrNewman(kn) => {
                if kn.mass <= 0.0 {
                    return None;
                }
                if kn.charge == 0.0 {
                    return Some(orbits::kerr::omega(kn.mass, kn.spin, r, direction));
                }
                kn.equatorial(r)
            }
            Spacetime::Custom(c) => c.equatorial(r),
        };
        eq.omega(direction)
    }

    /// The equatorial metric functions at radius r, where the spacetime has circular
    /// orbits to speak of (the Kerr–Newman family and custom metrics); `None` for flat
    /// space and the wormhole.
    pub fn equatorial(&self, r: f64) -> Option<EquatorialMetric> {
        match self {
            Spacetime::Flat | Spacetime::Ellis(_) => None,
            Spacetime::KerrNewman(kn) => Some(kn.equatorial(r)),
            Spacetime::Custom(c) => Some(c.equatorial(r)),
        }
    }

    /// Where rays end, computed once per trace rather than per step.
    pub fn boundaries(&self) -> Boundaries {
        let horizons = self.horizons();
        let horizon = horizons.first().copied();
        let photon_capture = match (self, horizon, self.photon_orbit(Direction::Prograde)) {
            (Spacetime::Custom(_), Some(h), Some(rp)) if h > 0.0 && rp > h => {
                Some(rp * (1.0 - 1e-6))
            }
            _ => None,
        };
        Boundaries {
            horizon,
            inner_horizon: horizons.get(1).copied(),
            capture_radius: horizon.map_or(0.0, |h| h.abs() + self.horizon_margin()),
            singular_sigma: SINGULARITY_SIGMA * self.scale() * self.scale(),
            photon_capture,
        }
    }

    /// Where the ray with backward momentum `k` at `pos` ends as captured: decided once,
    /// from its constants of motion, and exact. `capture_inside` is the radius inside
    /// which it may end (the innermost radius where something must still be seen, ∞
    /// when nothing must).
    ///
    /// Kerr–Newman: the radial potential R(r) of the ray ([`RadialPotential`]) decides.
    /// If ρ is its smallest root above r+ (found with the slack [`CAPTURE_SLACK`], i.e.
    /// slightly too low), no ray inside ρ can turn before the horizon, and one moving
    /// inwards there reaches it; a ray that turns does so at a root, never inside ρ.
    /// So `radius` = min(ρ, max(`capture_inside`, r+ + margin)) ends every captured ray
    /// as soon as that is certain and no emitter lies further in, and never one that
    /// would turn — whatever the spin: there is no band near a (nearly) degenerate
    /// horizon, and the prograde photon orbit is not needed. The margin
    /// ([`Spacetime::horizon_margin`]) only bounds how deep a captured ray is followed
    /// when an emitter reaches the horizon: in ingoing Kerr–Schild coordinates a
    /// backward ray reaches the (past) horizon only as t → −∞, winding ever faster in φ̃
    /// (dφ̃/dr = 2a/Δ), and its light from there is redshifted to nothing.
    ///
    /// For a ray that starts between the horizons, `inside_end` is set from the sign of
    /// P(r+) = (r+² + a²)E − aL (see [`Spacetime::termination_inside`]).
    ///
    /// A ray that starts outside any horizon between two roots r_lo < r < r_hi of R
    /// (found with the slack the other way, so that the forbidden zones are certain) is
    /// bound to that shell for ever — the photon regions near the ring of a naked
    /// singularity have such orbits — and is `trapped` when r_hi < `capture_inside`.
    pub fn capture(
        &self,
        pos: &Vec4,
        k: &Vec4,
        sheet: f64,
        bounds: &Boundaries,
        capture_inside: f64,
    ) -> Capture {
        let Spacetime::KerrNewman(kn) = self else {
            return Capture::NONE;
        };
        // The photon's own constants (p = −k); R only needs them up to a common sign.
        let energy = k[0];
        let lz = -(pos[1] * k[2] - pos[2] * k[1]);
        let carter = kn.carter_constant(pos, k, sheet);
        if !(energy.is_finite() && lz.is_finite() && carter.is_finite()) {
            return Capture {
                radius: bounds.capture_radius,
                ..Capture::NONE
            };
        }
        let r = kn.radius(pos[1], pos[2], pos[3], sheet);
        let floor = bounds.horizon.filter(|h| *h > 0.0).unwrap_or(0.0);
        let mut trapped = false;
        if sheet > 0.0 && r > floor && capture_inside > r {
            let loose = RadialPotential::new(kn, energy, lz, carter, 1.0, -CAPTURE_SLACK);
            if let (Some(hi), Some(lo)) =
                (loose.first_root_above(r), loose.last_root_below(r, floor))
            {
                trapped = lo > floor && lo < r && r < hi && hi < capture_inside;
            }
        }
        let Some(rh) = bounds.horizon else {
            return Capture {
                trapped,
                ..Capture::NONE
            };
        };
        let potential = RadialPotential::new(kn, energy, lz, carter, rh.signum(), CAPTURE_SLACK);
        // At an exactly degenerate horizon of a spinning hole, turning points within
        // DEGENERATE_THROAT of it are treated as absent (see the constant).
        let lowest_turn = if kn.extremality() == 0.0 && kn.spin != 0.0 {
            rh.abs() + DEGENERATE_THROAT * kn.scale()
        } else {
            rh.abs()
        };
        let rho = potential
            .first_root_above(lowest_turn)
            .unwrap_or(f64::INFINITY);
        let deepest = capture_inside.max(bounds.capture_radius);
        let radius = rho.min(deepest);
        let confined = rho.is_finite() && rho <= deepest;
        // Between the horizons: P(r+) > 0 leaves through our future horizon (and, if
        // confined, falls back in); P(r+) ≤ 0 never leaves. Either way the fate is
        // certain now unless an emitter lies inside r+.
        let leaves = (rh * rh + kn.spin * kn.spin) * energy - kn.spin * lz > 0.0;
        let inside_end = if leaves && !confined {
            f64::INFINITY
        } else if capture_inside >= rh.abs() {
            0.0
        } else if leaves {
            f64::INFINITY
        } else {
            rh.abs() - (bounds.capture_radius - rh.abs())
        };
        Capture {
            radius,
            confined,
            inside_end,
            trapped,
        }
    }

    /// Whether a ray at `pos` (coordinate velocity `vel`) has reached the horizon or the
    /// singularity; `r` is [`Spacetime::radius`] at `pos` (the caller has it already),
    /// `capture` the ray's [`Spacetime::capture`].
    ///
    /// Rays are traced backwards in time from the camera, and in ingoing Kerr–Schild
    /// coordinates a past-directed ray only approaches the horizon asymptotically (it
    /// reaches the past horizon at t → −∞). Kerr–Newman: a ray ends as `Horizon` when
    /// it moves towards the horizon (d|r|/dλ < 0) with |r| < `capture.radius`, i.e. when
    /// its radial potential leaves it no turning point before the horizon (exact, see
    /// [`Spacetime::capture`]), or either way when it is inside its lowest turning
    /// point ρ and no emitter reaches ρ (`capture.confined`: it can only rise to ρ and
    /// fall back); and, as a backstop for rounding, within 10⁻⁹ M of r+
    /// (no ray from outside can cross the horizon backwards in time). Custom metrics
    /// (no Carter constant): within `bounds.capture_radius`, or moving inwards inside
    /// the prograde photon orbit (`bounds.photon_capture`: no photon from infinity turns
    /// there).
    #[inline]
    pub fn termination(
        &self,
        pos: &Vec4,
        vel: &Vec4,
        r: f64,
        bounds: &Boundaries,
        capture: &Capture,
    ) -> Option<Termination> {
        match self {
            Spacetime::Flat | Spacetime::Ellis(_) => None,
            Spacetime::KerrNewman(kn) => {
                if let Some(rh) = bounds.horizon {
                    // Horizons lie on the sheet where r has the sign of M.
                    let side = rh.signum();
                    let rs = r * side;
                    let inward = || side * kn.radial_velocity(pos, vel, r) < 0.0;
                    if rs > 0.0
                        && ((rs < capture.radius && (capture.confined || inward()))
                            || rs < rh.abs() + 1e-9 * kn.scale())
                    {
                        return Some(Termination::Horizon);
                    }
                }
                let a2 = kn.spin * kn.spin;
                let z = pos[3];
                let sigma = if r != 0.0 {
                    r * r + a2 * (z / r) * (z / r)
                } else {
                    kn.sigma(pos[1], pos[2], z)
                };
                (sigma < bounds.singular_sigma).then_some(Termination::Singularity)
            }
            Spacetime::Custom(c) => {
                let inward = pos[1] * vel[1] + pos[2] * vel[2] + pos[3] * vel[3] < 0.0;
                let inside_orbit = bounds.photon_capture.is_some_and(|rc| r < rc);
                if bounds.horizon.is_some()
                    && (r < bounds.capture_radius || (inside_orbit && inward))
                {
                    Some(Termination::Horizon)
                } else if r < 1e-6 * c.scale {
                    Some(Termination::Singularity)
                } else {
                    None
                }
            }
        }
    }

    /// Whether a ray starting at signed radius `r` starts inside the outer horizon (a
    /// camera falling through it); such a ray is judged by
    /// [`Spacetime::termination_inside`] until it is out.
    pub fn starts_inside(&self, r: f64, bounds: &Boundaries) -> bool {
        matches!(self, Spacetime::KerrNewman(_))
            && bounds
                .horizon
                .is_some_and(|rh| rh > 0.0 && r > 0.0 && r < rh)
    }

    /// Fate of a ray that started inside the outer horizon r+ (see
    /// [`Spacetime::starts_inside`]); `capture` is the ray's [`Spacetime::capture`].
    ///
    /// Between the horizons Δ < 0, so R(r) = P² − ΔK > 0 (K = Q + (L − aE)² ≥ 0): r is a
    /// time coordinate and every past-directed ray moves monotonically to larger r, up
    /// to r+. Which branch of the interior's past boundary it meets is fixed by the sign
    /// of P(r+) = (r+² + a²)(E − Ω_H L), the photon's energy against the horizon
    /// generator ∂_t + Ω_H ∂_φ: a photon that crossed our future horizon has
    /// E − Ω_H L > 0 (a future-directed null vector crossing a
    /// Killing horizon inwards has p·χ < 0). Those rays cross r+ at finite Kerr–Schild
    /// t (the singular terms of dt/dr and dφ̃/dr cancel), leave (`Left`) and are ordinary
    /// rays from then on. The others came from the white hole / the other exterior of
    /// the eternal hole: they approach r+ only as t → −∞ and nothing reaches the camera
    /// along them (their light is redshifted to nothing), so they end as `Horizon`
    /// between the horizons at r ≥ `capture.inside_end` — at once when no emitter lies
    /// inside r+, else within the margin of r+. So does, at once, a ray that leaves but
    /// has a turning point ρ below every emitter outside (`capture.confined`): it rises
    /// to ρ and falls back. Exact: no band, no test on speeds.
    pub fn termination_inside(
        &self,
        pos: &Vec4,
        _vel: &Vec4,
        r: f64,
        bounds: &Boundaries,
        capture: &Capture,
    ) -> InsideFate {
        let (Spacetime::KerrNewman(kn), Some(rh)) = (self, bounds.horizon) else {
            return InsideFate::Left;
        };
        if !(r > 0.0) {
            return InsideFate::Left;
        }
        let a2 = kn.spin * kn.spin;
        let sigma = r * r + a2 * (pos[3] / r) * (pos[3] / r);
        if sigma < bounds.singular_sigma {
            return InsideFate::Ended(Termination::Singularity);
        }
        let between = bounds.inner_horizon.is_none_or(|rm| r > rm);
        if between && r >= capture.inside_end {
            return InsideFate::Ended(Termination::Horizon);
        }
        if r >= rh {
            // Out through our future horizon; with a turning point ρ below every
            // emitter it can only rise to ρ and fall back (a ray with P(r+) ≈ 0 leaves
            // by a hair and turns within ~P² of r+, too close to follow).
            if capture.confined {
                return InsideFate::Ended(Termination::Horizon);
            }
            return InsideFate::Left;
        }
        InsideFate::Still
    }

    /// Distance outside the outer horizon of `Boundaries::capture_radius`.
    ///
    /// Kerr–Newman: 10⁻² of the scale. It is not a capture criterion (that is exact, see
    /// [`Spacetime::capture`]) but the deepest a ray certain to fall in is followed when
    /// an emitter reaches the horizon; what lies within it is seen through a redshift
    /// g ∝ √Δ → 0, and following a ray deeper costs steps without bound at a degenerate
    /// horizon (the winding dφ̃/dr = 2a/Δ grows like 1/(r − M)²).
    ///
    /// Custom metrics: rays there count as captured, so the margin stays below any
    /// turning point: a quarter of the gap to the prograde photon orbit (photons from
    /// infinity turn no closer), at most 10⁻² of the scale.
    pub fn horizon_margin(&self) -> f64 {
        let Some(&rh) = self.horizons().first() else {
            return 0.0;
        };
        let rh = rh.abs();
        let scale = self.scale();
        if let Spacetime::KerrNewman(_) = self {
            return 1e-2 * scale;
        }
        let gap = match self.photon_orbit(Direction::Prograde) {
            Some(rp) if rp > rh => rp - rh,
            _ => scale,
        };
        (0.25 * gap).min(1e-2 * scale).max(1e-7 * scale)
    }

    /// Which asymptotic region a ray at `pos` moving with coordinate velocity `vel` is
    /// leaving to, once it is beyond `escape_radius`: `Some(+1)` for the home sky,
    /// `Some(-1)` for the second sky (the far side of the wormhole, or r → −∞).
    #[inline]
    pub fn escaping(&self, pos: &Vec4, vel: &Vec4, sheet: f64, escape_radius: f64) -> Option<i8> {
        let rdot = pos[1] * vel[1] + pos[2] * vel[2] + pos[3] * vel[3];
        match self {
            Spacetime::Ellis(e) => {
                let r = linalg::norm3(&linalg::spatial(pos));
                let ell = e.proper_distance(r);
                if ell > escape_radius && rdot > 0.0 {
                    Some(1)
                } else if ell < -escape_radius && rdot < 0.0 {
                    Some(-1)
                } else {
                    None
                }
            }
            _ => {
                let r2 = pos[1] * pos[1] + pos[2] * pos[2] + pos[3] * pos[3];
                (r2 > escape_radius * escape_radius && rdot > 0.0).then_some(if sheet < 0.0 {
                    -1
                } else {
                    1
                })
            }
        }
    }

    /// Position and coordinate velocity of an escaping ray expressed in the asymptotically
    /// Cartesian frame of the sky it is heading to. Only the wormhole's far side needs a
    /// change of chart: there the inversion x' = b₀² x/R² maps velocity v to the mirror
    /// image v − 2 x̂(x̂·v), up to a positive factor.
    pub fn asymptotic_frame(&self, pos: &Vec4, vel: &Vec4, universe: i8) -> ([f64; 3], [f64; 3]) {
        let x = linalg::spatial(pos);
        let v = linalg::spatial(vel);
        if let (Spacetime::Ellis(e), -1) = (self, universe) {
            let r = linalg::norm3(&x);
            let n = [x[0] / r, x[1] / r, x[2] / r];
            let nv = linalg::dot3(&n, &v);
            let v2 = [
                v[0] - 2.0 * n[0] * nv,
                v[1] - 2.0 * n[1] * nv,
                v[2] - 2.0 * n[2] * nv,
            ];
            let s = e.throat * e.throat / (r * r);
            return ([x[0] * s, x[1] * s, x[2] * s], v2);
        }
        (x, v)
    }

    /// The direction on the sky (unit Euclidean 3-vector) of a ray at `pos` far from the
    /// hole moving with coordinate velocity `vel` towards asymptotic region `universe`.
    ///
    /// Two first-order corrections make this exact to O(M²/r²): the coordinate velocity
    /// is turned into the direction a local static observer measures, by the square root
    /// of the spatial metric γ_ij = g_ij − g_ti g_tj/g_tt (√γ ≈ 1 + h/2 − h²/8 with
    /// h = γ − 1; Kerr–Schild γ is anisotropic at O(M/r), isotropic coordinates are not);
    /// then the bending still ahead of the ray is added ([`crate::integrate::asymptotic_direction`]).
    pub fn sky_direction(&self, pos: &Vec4, vel: &Vec4, sheet: f64, universe: i8) -> [f64; 3] {
        let (x, v) = self.asymptotic_frame(pos, vel, universe);
        let w = match self {
            Spacetime::Flat | Spacetime::Ellis(_) => v, // conformally flat space: no change
            _ => {
                let g = self.g_cov(pos, sheet);
                let mut h = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        h[i][j] = g[i + 1][j + 1]
                            - g[0][i + 1] * g[0][j + 1] / g[0][0]
                            - if i == j { 1.0 } else { 0.0 };
                    }
                }
                let hv = mat3_vec(&h, &v);
                let hhv = mat3_vec(&h, &hv);
                [
                    v[0] + 0.5 * hv[0] - 0.125 * hhv[0],
                    v[1] + 0.5 * hv[1] - 0.125 * hhv[1],
                    v[2] + 0.5 * hv[2] - 0.125 * hhv[2],
                ]
            }
        };
        crate::integrate::asymptotic_direction(&x, &w, self.monopole_mass(pos, sheet))
    }

    /// The monopole mass seen far away, M ≈ R(1 + g_tt)/2 at the ray's position — exact
    /// for the 1/R term of any asymptotically flat metric; used to add the bending still
    /// ahead of a ray that stops at a finite escape radius.
    pub fn monopole_mass(&self, pos: &Vec4, sheet: f64) -> f64 {
        if let Spacetime::Ellis(_) | Spacetime::Flat = self {
            return 0.0;
        }
        let r = linalg::norm3(&linalg::spatial(pos));
        0.5 * r * (1.0 + self.g_cov(pos, sheet)[0][0])
    }

    /// E, L_z and (Kerr–Newman) Carter's Q of covariant momentum `p` at `pos`.
    pub fn conserved(&self, pos: &Vec4, p: &Vec4, sheet: f64) -> Conserved {
        Conserved {
            energy: -p[0],
            angular_momentum: pos[1] * p[2] - pos[2] * p[1],
            carter: match self {
                Spacetime::KerrNewman(kn) => Some(kn.carter_constant(pos, p, sheet)),
                _ => None,
            },
        }
    }
}

fn mat3_vec(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kerr_hole_is_kerr_with_a_horizon_and_nothing_else() {
        assert!(Spacetime::kerr(1.0, 0.9).kerr_hole().is_some());
        assert!(Spacetime::schwarzschild(2.0).kerr_hole().is_some());
        assert!(Spacetime::kerr(1.0, -0.99).kerr_hole().is_some());
        // Extremal (within rounding), over-spun, negative mass, charged, not Kerr–Newman.
        assert!(Spacetime::kerr(1.0, 1.0).kerr_hole().is_none());
        assert!(Spacetime::kerr(1.0, 1.5).kerr_hole().is_none());
        assert!(Spacetime::kerr(-1.0, 0.0).kerr_hole().is_none());
        let charged = KerrNewman {
            mass: 1.0,
            spin: 0.3,
            charge: 0.2,
        };
        assert!(Spacetime::KerrNewman(charged).kerr_hole().is_none());
        assert!(Spacetime::Flat.kerr_hole().is_none());
    }
}
