//! The analytic plasma of the EHT code comparison (Gold et al. 2020, ApJ 897, 148,
//! appendix C; Blacklight's `formula` model, ipole's `analytic` one), in physical units.
//!
//! Model, in Boyer–Lindquist r, θ of a Kerr hole of spin a (lengths in M = GM/c²):
//! - density n/n₀ = exp(−½ [r²/r₀² + h² cos²θ]);
//! - gas with specific angular momentum ℓ = l₀ R^(1+q)/(1 + R), R = r sin θ, and
//!   covariant velocity u_t = −(−g^tt + 2ℓ g^tφ − ℓ² g^φφ)^(−1/2), u_φ = −ℓ u_t,
//!   u_r = u_θ = 0 (C 6–8). Its contravariant components u^t = g^tt u_t + g^tφ u_φ,
//!   u^φ = g^tφ u_t + g^φφ u_φ are the coefficients of the Killing vectors ξ_t, ξ_φ, which
//!   are the same vector fields in Kerr–Schild coordinates, so in the renderer's chart
//!   u = u^t ξ_t + u^φ ξ_φ = (u^t, −y u^φ, x u^φ, 0) (as for the disk's gas, `gas.rs`),
//!   and the photon energy in the gas frame is k·u = k_t u^t + k_φ u^φ with
//!   k_φ = x k_y − y k_x. Where the square root has no real value the gas neither emits
//!   nor absorbs — what ipole does (its coefficients are fmax(NaN, 0) = 0 there); for
//!   the five problems the argument is positive everywhere outside the horizon (tested);
//! - emission j_ν = C n₀ (n/n₀)(ν/ν_p)^(−α), absorption α_ν = A C n₀ (n/n₀)(ν/ν_p)^(−(β+α))
//!   (C 9–12), ν the frequency in the gas frame.
//!
//! Frequencies, as the EHT codes launch their rays (k_t = −1 at the camera for the
//! forward photon): the photon's energy at infinity is the observing frequency ν_obs, so
//! the gas sees ν = ν_obs (k·u)/k_t. The renderer's backward rays have k_t = 1.
//!
//! Transfer of the invariant I_ν/ν³ (C 1–4): along the backward ray, with the path length
//! in the gas frame dl = (k·u) dλ (× GM/c² for cm),
//!   I_ν,obs = Σ T (ν_obs/ν)³ j_ν Δl (1 − e^{−Δτ})/Δτ,  T ← T e^{−Δτ},  Δτ = α_ν Δl:
//! the volume disk's update ([`Accumulated::add`]: (1 − e^{−Δτ}) of the source function
//! S = j/α through the transmittance in front, which is the same when j Δl = S Δτ),
//! written with the emissivity so that gas that only emits (A = 0) adds its light.
//!
//! Sampling: along a ray the gas is a function of Boyer–Lindquist r and θ alone, for the
//! ray's conserved k_t and k_φ (the photon's energy in the gas frame reads only those).
//! Between the states of a step inside the plasma's sphere (the integrator's accepted
//! steps, or a closed-form ray's exact states, at most r/4 apart) r and cos θ follow cubic
//! Hermite polynomials in the affine parameter of both ends' values and rates, cut into
//! sub-steps that resolve the density's radial and polar scales, a fraction of r and the
//! redshift near the horizon (a fraction of r − r+) over the radii and polar angles the
//! step spans. Samples where n/n₀ < 10⁻⁶, chords wholly outside that sphere or wholly
//! inside the empty polar cones cost one test each.

use crate::transfer::{Accumulated, MIN_TRANSMITTANCE};
use scene::Scene;
use spacetime::linalg::Vec4;
use spacetime::{RayState, Spacetime};

/// ln(n₀/n) beyond which the gas is left out: n/n₀ < 10⁻⁶.
const EXPONENT_CUT: f64 = 13.815_510_557_964_274;
/// Jansky in erg s⁻¹ cm⁻² Hz⁻¹.
pub const JANSKY_CGS: f64 = 1e-23;
/// Microarcseconds per radian.
pub const UAS_PER_RAD: f64 = 180.0 / std::f64::consts::PI * 3600.0 * 1e6;

/// Sub-step lengths as fractions of the local scales (see [`FormulaPlasma::spacing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Of the density's scale r₀ min(1, r₀/r) and of its polar scale σ_z = r/h along z.
    pub density: f64,
    /// Of r (the gas's motion and the bending of the ray).
    pub motion: f64,
    /// Of r − r+ (the redshift, which goes to 0 at the horizon).
    pub horizon: f64,
    /// Longest integrator step inside the plasma, as a fraction of r.
    pub step: f64,
}

impl Default for Sampling {
    /// Converged to 0.1 % of every problem's flux: halving every length (the closed
    /// form's steps too) changes none by more than 0.063 % (`tests/gold.rs`).
    fn default() -> Self {
        Sampling {
            density: 0.5,
            motion: 0.3,
            horizon: 0.7,
            step: 0.5,
        }
    }
}

impl Sampling {
    /// Every fraction times `f` (f < 1: finer; for convergence tests).
    pub fn scaled(self, f: f64) -> Sampling {
        Sampling {
            density: self.density * f,
            motion: self.motion * f,
            horizon: self.horizon * f,
            step: self.step * f,
        }
    }
}

/// The physical scale of a picture in cgs units (what a FITS header and a total flux
/// need).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalScale {
    /// Observing frequency ν_obs, Hz.
    pub frequency_hz: f64,
    /// Angular side of one pixel at the picture's centre as seen from the source's
    /// distance, radians.
    pub pixel_rad: f64,
    /// The black hole's mass, solar masses, and GM/c², cm.
    pub mass_msun: f64,
    pub length_cm: f64,
    /// Distance to the source, pc.
    pub distance_pc: f64,
}

impl PhysicalScale {
    /// Solid angle of one pixel, sr.
    pub fn pixel_solid_angle(&self) -> f64 {
        self.pixel_rad * self.pixel_rad
    }

    /// Total flux density in Jy of a picture of I_ν (erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹) per pixel:
    /// Σ I_ν ΔΩ / (10⁻²³ erg s⁻¹ cm⁻² Hz⁻¹).
    pub fn flux_jy(&self, intensity: &[f32]) -> f64 {
        let sum: f64 = intensity.iter().map(|&v| v as f64).sum();
        sum * self.pixel_solid_angle() / JANSKY_CGS
    }
}

/// x ↦ (c x)^p (for the frequency ratio x = ν/ν_obs, c = ν_obs/ν_p; for R^(1+q), c = 1):
/// by integer powers and a square root where 2p is a whole number below 16 (the five
/// problems' −3, −2, 0, −2.5 and 1.5), otherwise by exp(p ln(c x)).
#[derive(Clone, Copy, Debug)]
struct PowerLaw {
    /// c^p.
    factor: f64,
    c: f64,
    p: f64,
    /// 2p when it is a small whole number.
    twice: Option<i32>,
}

impl PowerLaw {
    fn new(c: f64, p: f64) -> PowerLaw {
        let twice = (2.0 * p).round();
        PowerLaw {
            factor: c.powf(p),
            c,
            p,
            twice: ((2.0 * p - twice).abs() < 1e-12 && twice.abs() < 16.0).then_some(twice as i32),
        }
    }

    #[inline]
    fn at(&self, x: f64) -> f64 {
        match self.twice {
            Some(0) => self.factor,
            Some(t) if t % 2 == 0 => self.factor * integer_power(x, t / 2),
            // x^(t/2) = x^((t − 1)/2) √x for odd t (t − 1 is even).
            Some(t) => self.factor * integer_power(x, (t - 1) / 2) * x.sqrt(),
            None => (self.p * (self.c * x).ln()).exp(),
        }
    }
}

/// x^n by repeated squaring, inlined (`powi` with an exponent known only at run time is a
/// call into the compiler's runtime library, a measurable part of each sample).
#[inline(always)]
fn integer_power(x: f64, n: i32) -> f64 {
    let mut base = if n < 0 { 1.0 / x } else { x };
    let mut e = n.unsigned_abs();
    let mut out = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            out *= base;
        }
        base *= base;
        e >>= 1;
    }
    out
}

/// The Gold et al. plasma in a Kerr spacetime, ready to sample.
#[derive(Clone, Debug)]
pub struct FormulaPlasma {
    spin: f64,
    r0: f64,
    h: f64,
    l0: f64,
    cn0: f64,
    absorption: f64,
    /// (ν/ν_p)^(−α) and (ν/ν_p)^(−(β+α)) as functions of ν/ν_obs.
    emission_law: PowerLaw,
    absorption_law: PowerLaw,
    /// R ↦ R^(1+q) of the angular momentum.
    angular_law: PowerLaw,
    /// GM/c², cm.
    pub length_cm: f64,
    /// Outer horizon r+.
    pub horizon: f64,
    /// Radius beyond which n/n₀ < 10⁻⁶ whatever θ.
    pub r_cut: f64,
    /// |cos θ| beyond which n/n₀ < 10⁻⁶ whatever r (≥ 1: none).
    cos_cut: f64,
    /// Sub-step lengths.
    pub sampling: Sampling,
    scale: PhysicalScale,
}

/// A ray's state at the end of a sampled step with its Boyer–Lindquist (r, dr/dλ,
/// cos θ, d cos θ/dλ) there, kept for the Hermite interpolants of the next step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEnd {
    pos: Vec4,
    p: Vec4,
    polar: [f64; 4],
}

/// The cubic Hermite polynomial on s ∈ [0, 1] of a quantity with values y₀, y₁ and rates
/// (per affine parameter) v₀, v₁ at the ends of a step of affine length h.
#[derive(Clone, Copy, Debug)]
struct Hermite {
    c: [f64; 4],
}

impl Hermite {
    fn new(y0: f64, v0: f64, y1: f64, v1: f64, h: f64) -> Hermite {
        let (m0, m1) = (v0 * h, v1 * h);
        // y(s) = c₀ + c₁ s + c₂ s² + c₃ s³.
        Hermite {
            c: [
                y0,
                m0,
                3.0 * (y1 - y0) - 2.0 * m0 - m1,
                2.0 * (y0 - y1) + m0 + m1,
            ],
        }
    }

    #[inline]
    fn at(&self, s: f64) -> f64 {
        let c = &self.c;
        c[0] + s * (c[1] + s * (c[2] + s * c[3]))
    }

    /// (smallest, largest, total variation) of the polynomial on [0, 1]: its ends and the
    /// extrema within, where y′ = c₁ + 2c₂ s + 3c₃ s² = 0.
    fn range(&self) -> (f64, f64, f64) {
        let c = &self.c;
        let mut roots = [0.0; 2];
        let mut found = 0;
        let mut keep = |root: f64| {
            if root > 0.0 && root < 1.0 {
                roots[found] = root;
                found += 1;
            }
        };
        let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
        if qa.abs() > 1e-300 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc > 0.0 {
                let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                keep(q / qa);
                if q != 0.0 {
                    keep(qc / q);
                }
            }
        } else if qb.abs() > 1e-300 {
            keep(-qc / qb);
        }
        let roots = &mut roots[..found];
        roots.sort_by(f64::total_cmp);
        let mut prev = self.at(0.0);
        let (mut lo, mut hi, mut var) = (prev, prev, 0.0);
        for &k in roots.iter().chain(std::iter::once(&1.0)) {
            let y = self.at(k);
            lo = lo.min(y);
            hi = hi.max(y);
            var += (y - prev).abs();
            prev = y;
        }
        (lo, hi, var)
    }
}

/// The gas at one point: n/n₀ and the photon's frequency ratio ν/ν_obs there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasPoint {
    pub density: f64,
    /// ν_gas/ν_obs = (k·u)/k_t.
    pub shift: f64,
    /// k·u for the ray's normalisation (converts affine length to gas-frame length).
    pub energy: f64,
}

impl FormulaPlasma {
    /// The plasma of a scene with an enabled `[formula]` (validated: Kerr or
    /// Schwarzschild with M = 1, a complete `[source]`); `None` without one.
    /// `pixel_angle` is the camera's angular pixel size at the centre (radians in its
    /// own tangent plane), so that a pixel is `pixel_angle × camera.distance` M across.
    pub fn new(
        scene: &Scene,
        spacetime: &Spacetime,
        pixel_angle: f64,
    ) -> Result<Option<FormulaPlasma>, String> {
        let Some(f) = scene.formula.as_ref().filter(|f| f.enabled) else {
            return Ok(None);
        };
        let Spacetime::KerrNewman(kn) = spacetime else {
            return Err("[formula] needs a Kerr spacetime".into());
        };
        let source = scene
            .source
            .as_ref()
            .ok_or("[formula] needs a [source] section")?;
        let length_cm = source.length_unit_cm();
        let distance_cm = source.distance_cm();
        let frequency_hz = source.frequency_hz.unwrap_or(f64::NAN);
        let horizon = kn.mass + (kn.mass * kn.mass - kn.spin * kn.spin).sqrt();
        let pixel_m = pixel_angle * scene.camera.distance;
        let cos_cut = if f.h > 0.0 {
            (2.0 * EXPONENT_CUT).sqrt() / f.h
        } else {
            f64::INFINITY
        };
        Ok(Some(FormulaPlasma {
            spin: kn.spin,
            r0: f.r0,
            h: f.h,
            l0: f.l0,
            cn0: f.cn0,
            absorption: f.absorption,
            emission_law: PowerLaw::new(frequency_hz / f.nu_p, -f.alpha),
            absorption_law: PowerLaw::new(frequency_hz / f.nu_p, -(f.beta + f.alpha)),
            angular_law: PowerLaw::new(1.0, 1.0 + f.q),
            length_cm,
            horizon,
            r_cut: f.r0 * (2.0 * EXPONENT_CUT).sqrt(),
            cos_cut,
            sampling: Sampling::default(),
            scale: PhysicalScale {
                frequency_hz,
                pixel_rad: pixel_m * length_cm / distance_cm,
                mass_msun: source.mass_in_msun(),
                length_cm,
                distance_pc: source.distance_pc.unwrap_or(f64::NAN),
            },
        }))
    }

    /// The picture's physical scale.
    pub fn scale(&self) -> PhysicalScale {
        self.scale
    }

    /// Boyer–Lindquist r of a Kerr–Schild point (as `KerrNewman::radius` on the r > 0
    /// sheet; inlined: it is evaluated for every sample).
    #[inline(always)]
    fn radius(&self, x: f64, y: f64, z: f64) -> f64 {
        spacetime::kerr_newman::radius_squared(x, y, z, self.spin * self.spin)
            .0
            .sqrt()
    }

    /// ln(n₀/n) at (r, cos θ).
    #[inline]
    fn exponent(&self, r: f64, cos_theta: f64) -> f64 {
        let x = r / self.r0;
        let c = self.h * cos_theta;
        0.5 * (x * x + c * c)
    }

    /// The gas's contravariant Boyer–Lindquist (u^t, u^φ) at (r, cos θ) (C 6–8); `None`
    /// where the model's u_t has no real value (or at the horizon).
    pub fn velocity(&self, r: f64, cos_theta: f64) -> Option<(f64, f64)> {
        let a = self.spin;
        let (r2, a2) = (r * r, a * a);
        let cos2 = cos_theta * cos_theta;
        let sin2 = (1.0 - cos2).max(0.0);
        let sigma = r2 + a2 * cos2;
        let delta = r2 - 2.0 * r + a2;
        if !(delta > 0.0) {
            return None;
        }
        let big_a = (r2 + a2) * (r2 + a2) - a2 * delta * sin2;
        let inv_sd = 1.0 / (sigma * delta);
        let g_tt = -big_a * inv_sd;
        let g_tp = -2.0 * a * r * inv_sd;
        let big_r = r * sin2.sqrt();
        let ell = if self.l0 == 0.0 || big_r == 0.0 {
            0.0
        } else {
            self.l0 * self.angular_law.at(big_r) / (1.0 + big_r)
        };
        // ℓ² g^φφ = ℓ² (Δ − a² sin²θ)/(ΣΔ sin²θ): only where ℓ ≠ 0 (on the axis ℓ = 0 and
        // g^φφ is infinite).
        let (l2_g_pp, g_pp) = if ell == 0.0 {
            (0.0, 0.0)
        } else {
            let g_pp = (delta - a2 * sin2) * inv_sd / sin2;
            (ell * ell * g_pp, g_pp)
        };
        let arg = -g_tt + 2.0 * ell * g_tp - l2_g_pp;
        if !(arg > 0.0 && arg.is_finite()) {
            return None;
        }
        let u_t = -1.0 / arg.sqrt();
        let u_p = -ell * u_t;
        let ut = g_tt * u_t + g_tp * u_p;
        let uphi = g_tp * u_t + if ell == 0.0 { 0.0 } else { g_pp * u_p };
        Some((ut, uphi))
    }

    /// The gas at Boyer–Lindquist (r, cos θ) for a backward ray of conserved energy k_t
    /// and angular momentum k_φ = x k_y − y k_x about the axis; `None` where there is
    /// (almost) none or no gas frame. The gas frame's photon energy
    /// k·u = k_t u^t + k_φ u^φ reads only the two constants of the motion (Killing vectors
    /// ξ_t, ξ_φ): along a ray the gas is a function of r and θ alone.
    #[inline]
    pub fn gas(&self, r: f64, cos_theta: f64, k_t: f64, k_phi: f64) -> Option<GasPoint> {
        if !(r > self.horizon) {
            return None;
        }
        let e = self.exponent(r, cos_theta);
        if e > EXPONENT_CUT {
            return None;
        }
        let (ut, uphi) = self.velocity(r, cos_theta)?;
        let energy = k_t * ut + k_phi * uphi;
        let shift = energy / k_t;
        (energy > 0.0 && shift.is_finite()).then(|| GasPoint {
            density: (-e).exp(),
            shift,
            energy,
        })
    }

    /// (ΔI_ν unattenuated, Δτ) of the gas at `gas` standing for affine length `dl` of the
    /// ray: (ν_obs/ν)³ j_ν Δl and α_ν Δl, Δl = (k·u) dl GM/c² in cm.
    #[inline]
    pub fn emission(&self, gas: &GasPoint, dl: f64) -> (f64, f64) {
        let path_cm = gas.energy * dl * self.length_cm;
        let cn = self.cn0 * gas.density;
        // ν/ν_p = shift · ν_obs/ν_p to the powers −α and −(β + α).
        let emitted = cn * self.emission_law.at(gas.shift) * path_cm / gas.shift.powi(3);
        let dtau = if self.absorption == 0.0 {
            0.0
        } else {
            self.absorption * cn * self.absorption_law.at(gas.shift) * path_cm
        };
        (emitted, dtau)
    }

    /// Largest integrator step (affine) from a point at Euclidean distance `r_euclid` moving
    /// at coordinate speed `speed`: a fraction of r inside the plasma's sphere.
    #[inline]
    pub fn max_step(&self, r_euclid: f64, speed: f64) -> f64 {
        if r_euclid > 1.1 * self.r_cut + self.spin.abs() {
            return f64::INFINITY;
        }
        self.sampling.step * r_euclid.max(self.horizon) / speed
    }

    /// Largest step (affine) between two exact states of a closed-form ray at
    /// Boyer–Lindquist radius r moving at coordinate speed `speed`: a quarter of r inside
    /// the plasma's sphere, half the integrator's cap ([`Self::max_step`]), which its
    /// error control shortens further where the ray bends. Between two states the
    /// samples follow cubic Hermite polynomials of r and cos θ (`sample_step`); on the
    /// five problems, pictures at 0.5, 0.35, 0.25 and 0.15 r are 2.0, 1.3, 0.85 and
    /// 0.43 × 10⁻³ of the brightest pixel off the integrator's at tolerance 10⁻¹⁰ at
    /// most (gold-1; the integrator at its default 10⁻⁶: 8 × 10⁻³), and 0.25 r costs
    /// no more than the integrator (docs/BENCHMARKS.md).
    #[inline]
    pub fn closed_form_step(&self, r: f64, speed: f64) -> f64 {
        if r > self.r_cut {
            return f64::INFINITY;
        }
        0.5 * self.sampling.step * r / speed
    }

    /// Whether the chord from `a` to `b` (spatial points) certainly misses the gas: it
    /// lies outside the sphere r > r_cut, or wholly inside one of the empty polar cones
    /// |cos θ| > cos_cut (convex, so a chord between two of their points stays in them;
    /// z/|x| ≤ cos θ bounds it since r ≤ |x|). The curved path between the two points
    /// strays from the chord by a few per cent of its length at most: margins of 10 %.
    fn misses(&self, a: &[f64; 3], b: &[f64; 3]) -> bool {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let s = if dd > 0.0 {
            (-(a[0] * d[0] + a[1] * d[1] + a[2] * d[2]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]];
        let closest2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        // r² ≥ |x|² − a²; the path within 10 % of the chord's length of it.
        let reach = self.r_cut + 0.1 * dd.sqrt();
        if closest2 - self.spin * self.spin > reach * reach {
            return true;
        }
        if self.cos_cut < 1.0 {
            let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let nb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
            let c = (self.cos_cut + 0.1).min(1.0);
            if (a[2] > c * na && b[2] > c * nb) || (a[2] < -c * na && b[2] < -c * nb) {
                return true;
            }
        }
        false
    }

    /// Boyer–Lindquist (r, dr/dλ, cos θ, d cos θ/dλ) of a state: r from the Kerr–Schild
    /// point (r⁴ − (ρ² − a²) r² − a² z² = 0, ρ = |x|), its rate from the velocity dx/dλ
    /// (Hamilton's equations) by differentiating that:
    /// ṙ = (r² x·ẋ + a² z ż)/(2r³ − (ρ² − a²) r), and cos θ = z/r.
    fn polar(&self, spacetime: &Spacetime, state: &RayState) -> [f64; 4] {
        let x = &state.pos;
        let v = spacetime.hamilton(x, &state.p, state.sheet).0;
        let a2 = self.spin * self.spin;
        let r = self.radius(x[1], x[2], x[3]);
        let rho2 = x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
        let xv = x[1] * v[1] + x[2] * v[2] + x[3] * v[3];
        let dr = (r * r * xv + a2 * x[3] * v[3]) / (2.0 * r * r * r - (rho2 - a2) * r);
        let cos = x[3] / r;
        [r, dr, cos, v[3] / r - cos * dr / r]
    }

    /// The number of sub-steps of a step whose radii span [r_lo, r_hi] (a total variation
    /// of `dr`) and whose cos θ varies by `dcos` in all: each resolves the density's
    /// radial scale r₀ min(1, r₀/r_hi) and its polar one 1/h in cos θ (n/n₀ =
    /// exp(−½ h² cos²θ)), a fraction of r_lo, and a fraction of r_lo − r+ (the redshift,
    /// which goes to 0 at the horizon).
    ///
    /// Where even the densest point of the step is thin (n/n₀ = e^(−ε), ε = ½ (r_lo/r₀)²
    /// at the mid-plane), its light matters little and the sub-steps grow by
    /// 1 + ½ max(0, ε − 2): × 2.25 at r = 3 r₀, × 4 at 4 r₀ (n/n₀ = 3 × 10⁻⁴).
    fn sub_steps(&self, dr: f64, dcos: f64, r_lo: f64, r_hi: f64) -> usize {
        let s = &self.sampling;
        let radial = (s.density * self.r0 * (self.r0 / r_hi).min(1.0))
            .min(s.motion * r_lo)
            .min(s.horizon * (r_lo - self.horizon).max(1e-3));
        let mut n = dr / radial;
        if self.h > 0.0 {
            n = n.max(dcos * self.h / s.density);
        }
        let thin = 1.0 + 0.5 * (0.5 * (r_lo / self.r0).powi(2) - 2.0).max(0.0);
        ((n / thin).ceil() as usize).clamp(1, 4096)
    }

    /// Samples the gas along the accepted step `from` → `to` (affine length `dlambda`)
    /// into `acc`, in order along the backward ray; false once the transmittance is below
    /// [`MIN_TRANSMITTANCE`] (the ray stops). `ends` carries the last sampled step's end
    /// (r, cos θ and their rates) to the next step of the same ray, whose start it is
    /// (accepted steps join end to start), so Hamilton's equations are evaluated once per
    /// step.
    ///
    /// Along a ray the gas is a function of Boyer–Lindquist r and θ alone (for the ray's
    /// conserved k_t and k_φ, [`FormulaPlasma::gas`]), so the samples between the two
    /// states interpolate those: cubic Hermite polynomials in the affine parameter of
    /// both ends' r, cos θ and their rates (to O(h⁴)). Both are smooth functions of λ
    /// everywhere outside the horizon, also where a backward ray nears it and the
    /// Kerr–Schild chart's x, y wind about the axis and the momentum's components grow
    /// like 1/Δ, which no polynomial between two states follows.
    pub fn sample_step(
        &self,
        spacetime: &Spacetime,
        from: &RayState,
        to: &RayState,
        dlambda: f64,
        acc: &mut Accumulated,
        ends: &mut Option<StepEnd>,
    ) -> bool {
        let a = [from.pos[1], from.pos[2], from.pos[3]];
        let b = [to.pos[1], to.pos[2], to.pos[3]];
        if self.misses(&a, &b) || from.sheet < 0.0 || to.sheet < 0.0 || !(dlambda > 0.0) {
            return true;
        }
        let start = match ends {
            Some(e) if e.pos == from.pos && e.p == from.p => e.polar,
            _ => self.polar(spacetime, from),
        };
        let end = self.polar(spacetime, to);
        *ends = Some(StepEnd {
            pos: to.pos,
            p: to.p,
            polar: end,
        });
        let r_curve = Hermite::new(start[0], start[1], end[0], end[1], dlambda);
        let cos_curve = Hermite::new(start[2], start[3], end[2], end[3], dlambda);
        let (r_lo, r_hi, dr) = r_curve.range();
        let (_, _, dcos) = cos_curve.range();
        if r_lo > self.r_cut {
            return true;
        }
        let n = self.sub_steps(dr, dcos, r_lo.max(self.horizon), r_hi);
        let k_t = from.p[0];
        let k_phi = from.pos[1] * from.p[2] - from.pos[2] * from.p[1];
        let dl = dlambda / n as f64;
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            let r = r_curve.at(s);
            if !(r > self.horizon) || r > self.r_cut {
                continue;
            }
            let cos_theta = cos_curve.at(s).clamp(-1.0, 1.0);
            let Some(gas) = self.gas(r, cos_theta, k_t, k_phi) else {
                continue;
            };
            let (emitted, dtau) = self.emission(&gas, dl);
            acc.add_emission(emitted, dtau, 1.0 / gas.shift, r);
            if acc.transmittance < MIN_TRANSMITTANCE {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plasma(problem: usize) -> (FormulaPlasma, Spacetime) {
        let (p, st, _) = plasma_and_section(problem);
        (p, st)
    }

    fn plasma_and_section(problem: usize) -> (FormulaPlasma, Spacetime, scene::FormulaSection) {
        let text = scene::presets::find(&format!("gold-{problem}")).unwrap();
        let s = Scene::from_toml_with_overrides(text, "test", &[]).unwrap();
        let st = s.build_spacetime().unwrap();
        let section = s.formula.clone().unwrap();
        (
            FormulaPlasma::new(&s, &st, 1e-3).unwrap().unwrap(),
            st,
            section,
        )
    }

    /// The Hermite polynomial takes its ends' values and rates, and its range and total
    /// variation are those of a dense sampling of it (a turning point within the step
    /// included).
    #[test]
    fn hermite_range_and_variation_match_dense_sampling() {
        let cases = [
            (3.0, -2.0, 2.0, 1.5, 0.7),
            (5.0, 1.0, 6.0, 1.0, 1.0),
            (0.2, -0.9, -0.1, 0.8, 0.5),
            (1.0, 0.0, 1.0, 0.0, 2.0),
            (1.0, 4.0, 0.0, 4.0, 1.0),
        ];
        for (y0, v0, y1, v1, h) in cases {
            let c = Hermite::new(y0, v0, y1, v1, h);
            assert!((c.at(0.0) - y0).abs() < 1e-15 && (c.at(1.0) - y1).abs() < 1e-14);
            // y′(s)/h = (c₁ + 2c₂ s + 3c₃ s²)/h at the ends.
            let k = &c.c;
            assert!((k[1] / h - v0).abs() < 1e-14);
            assert!(((k[1] + 2.0 * k[2] + 3.0 * k[3]) / h - v1).abs() < 1e-13);
            let n = 100_000;
            let ys: Vec<f64> = (0..=n).map(|i| c.at(i as f64 / n as f64)).collect();
            let lo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let var: f64 = ys.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
            let (rlo, rhi, rvar) = c.range();
            assert!(
                (rlo - lo).abs() < 1e-9 && (rhi - hi).abs() < 1e-9 && (rvar - var).abs() < 1e-8,
                "{:?}: ({rlo}, {rhi}, {rvar}) against ({lo}, {hi}, {var})",
                (y0, v0, y1, v1, h)
            );
        }
    }

    /// The Boyer–Lindquist rates of a state (`FormulaPlasma::polar`) are the derivatives
    /// of r and cos θ along the state's own velocity dx/dλ (central differences of the
    /// exact radius), near the horizon and off the plane included.
    #[test]
    fn the_polar_rates_are_the_derivatives_along_the_velocity() {
        let (plasma, st) = plasma(4);
        let a = plasma.spin;
        for (r, theta, phi) in [
            (10.0, 1.2, 0.3),
            (2.0, 0.4, 2.0),
            (1.5, 2.5, -1.0),
            (30.0, 1.5707, 4.0),
        ] {
            let (s, c) = (f64::sin(theta), f64::cos(theta));
            let pos = [
                0.0,
                (r * f64::cos(phi) - a * f64::sin(phi)) * s,
                (r * f64::sin(phi) + a * f64::cos(phi)) * s,
                r * c,
            ];
            for k in [[1.0, 0.3, -0.2, 0.5], [1.0, -0.6, 0.1, -0.4]] {
                let state = RayState {
                    pos,
                    p: k,
                    sheet: 1.0,
                };
                let [r0, dr, c0, dc] = plasma.polar(&st, &state);
                assert!((r0 - r).abs() < 1e-12 && (c0 - c).abs() < 1e-12);
                let v = st.hamilton(&pos, &k, 1.0).0;
                let e = 1e-6;
                let moved = |sign: f64| -> [f64; 2] {
                    let x: Vec4 = std::array::from_fn(|m| pos[m] + sign * e * v[m]);
                    let rr = st.radius(&x, 1.0);
                    [rr, x[3] / rr]
                };
                let (p, m) = (moved(1.0), moved(-1.0));
                let fd = [(p[0] - m[0]) / (2.0 * e), (p[1] - m[1]) / (2.0 * e)];
                assert!(
                    (fd[0] - dr).abs() < 1e-6 * (1.0 + dr.abs())
                        && (fd[1] - dc).abs() < 1e-6 * (1.0 + dc.abs()),
                    "r {r}, θ {theta}: ({dr}, {dc}) against {fd:?}"
                );
            }
        }
    }

    #[test]
    fn gas_velocity_is_normalised_in_kerr_schild_coordinates() {
        // u = u^t ξ_t + u^φ ξ_φ = (u^t, −y u^φ, x u^φ, 0) must have u·u = −1 with the
        // Kerr–Schild metric, and its covariant t and φ components must be the model's
        // u_t and u_φ = −ℓ u_t (Killing components, the same in both charts).
        for problem in 1..=5 {
            let (p, st, section) = plasma_and_section(problem);
            let Spacetime::KerrNewman(kn) = &st else {
                unreachable!()
            };
            let mut checked = 0;
            for r in [1.01 * p.horizon, 1.5, 2.2, 3.0, 6.0, 12.0, 40.0] {
                for theta in [0.02_f64, 0.3, 0.8, 1.2, 1.5707963, 2.0, 3.1] {
                    if r <= p.horizon {
                        continue;
                    }
                    let phi = 0.7_f64;
                    let [x, y, z] = kn.cartesian_from_spheroidal(r, theta, phi);
                    let pos = [0.0, x, y, z];
                    assert!((st.radius(&pos, 1.0) - r).abs() < 1e-9 * r);
                    let (ut, uphi) = p.velocity(r, theta.cos()).expect("a gas frame");
                    let u = [ut, -y * uphi, x * uphi, 0.0];
                    let g = st.g_cov(&pos, 1.0);
                    let dot = |a: &Vec4, b: &Vec4| -> f64 {
                        (0..4)
                            .map(|m| (0..4).map(|n| g[m][n] * a[m] * b[n]).sum::<f64>())
                            .sum()
                    };
                    assert!((dot(&u, &u) + 1.0).abs() < 1e-10, "u·u at r {r}, θ {theta}");
                    let xi_t = [1.0, 0.0, 0.0, 0.0];
                    let xi_phi = [0.0, -y, x, 0.0];
                    let u_t = dot(&u, &xi_t);
                    let u_phi = dot(&u, &xi_phi);
                    let big_r = r * theta.sin();
                    let ell = section.l0 * big_r.powf(1.0 + section.q) / (1.0 + big_r);
                    assert!(u_t < 0.0);
                    assert!((u_phi + ell * u_t).abs() < 1e-9 * (1.0 + u_phi.abs()));
                    checked += 1;
                }
            }
            assert!(checked > 40);
        }
    }

    #[test]
    fn the_velocity_exists_everywhere_outside_the_horizon_for_the_five_problems() {
        for problem in 1..=5 {
            let (p, _) = plasma(problem);
            for i in 0..400 {
                let r = p.horizon * (1.0 + 1e-6) + (i as f64 / 400.0).powi(2) * 80.0;
                for j in 0..=180 {
                    let theta = (j as f64).to_radians();
                    assert!(
                        p.velocity(r, theta.cos()).is_some(),
                        "problem {problem}: no u_t at r = {r}, θ = {j}°"
                    );
                }
            }
        }
    }

    #[test]
    fn power_laws_match_powf() {
        for p in [-3.0, -2.5, -2.0, 0.0, 1.5, 2.0, 0.3, -7.5] {
            let law = PowerLaw::new(0.8, p);
            for x in [0.01, 0.37, 1.0, 2.5, 40.0] {
                let exact = (0.8f64 * x).powf(p);
                assert!((law.at(x) / exact - 1.0).abs() < 1e-13, "({x} × 0.8)^{p}");
            }
        }
        assert_eq!(integer_power(3.0, 0), 1.0);
        assert_eq!(integer_power(2.0, -3), 0.125);
        assert_eq!(integer_power(-2.0, 5), -32.0);
    }

    #[test]
    fn emission_follows_the_power_laws_in_the_gas_frame() {
        let (p, _) = plasma(4);
        let gas = GasPoint {
            density: 0.5,
            shift: 2.0,
            energy: 2.0,
        };
        let (e, tau) = p.emission(&gas, 1.0);
        // α = 0: j = C n₀ n/n₀, seen × (1/2)³; α_ν = A C n₀ n/n₀ (ν/ν_p)^(−2.5).
        let path = 2.0 * p.length_cm;
        assert!((e / (3e-18 * 0.5 * path / 8.0) - 1.0).abs() < 1e-12);
        assert!((tau / (1e5 * 3e-18 * 0.5 * 2f64.powf(-2.5) * path) - 1.0).abs() < 1e-12);
        let (p1, _) = plasma(1);
        let (e1, tau1) = p1.emission(&gas, 1.0);
        // α = −3: j ∝ ν³, so (ν_obs/ν)³ j is the emissivity at ν_obs.
        assert!((e1 / (3e-18 * 0.5 * path) - 1.0).abs() < 1e-12);
        assert_eq!(tau1, 0.0);
    }

    #[test]
    fn the_pixel_scale_is_thirty_m_over_128_at_7778_pc() {
        let text = scene::presets::find("gold-1").unwrap();
        let s = Scene::from_toml_with_overrides(text, "test", &[]).unwrap();
        let st = s.build_spacetime().unwrap();
        // The camera's angular pixel at the centre (render's `Camera::pixel_angle`).
        let pixel_angle = 2.0 * (s.camera.fov.to_radians() * 0.5).tan() / 128.0;
        let p = FormulaPlasma::new(&s, &st, pixel_angle).unwrap().unwrap();
        let sc = p.scale();
        // GM/c² of 4.063e6 M☉ = 5.9995e11 cm; 7778 pc = 2.4000e22 cm.
        assert!(
            (sc.length_cm / 5.9995e11 - 1.0).abs() < 1e-4,
            "{}",
            sc.length_cm
        );
        let expected = 30.0 / 128.0 * sc.length_cm / (7778.0 * scene::PARSEC_CM);
        assert!((sc.pixel_rad / expected - 1.0).abs() < 1e-12);
        assert!((sc.pixel_rad * UAS_PER_RAD - 1.2087).abs() < 1e-3);
    }
}
