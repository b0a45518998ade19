//! Kerr light rays in closed form (Gralla & Lupsasca 2020, "Null geodesics of the Kerr
//! exterior", Phys. Rev. D 101, 044032 — "GL" below), for
//! M > 0, |a| < M, Q = 0, rays that start outside the outer horizon on the r > 0 sheet.
//!
//! Units: G = c = 1, lengths and times in units of M (or whatever unit M is given in).
//!
//! A backward ray (state k_μ = −p_μ, Kerr–Schild Cartesian, see [`crate::launch`]) is
//! converted to the Boyer–Lindquist constants λ = L/E, η = Q/E² (E = k_t, L = −k_φ) and
//! the signs ν_r, ν_θ of k^r, k^θ. With Mino time s (dλ_affine = Σ ds/E, s ≥ 0 along the
//! backward ray) r(s) and θ(s) obey (dr/ds)² = R(r), (dθ/ds)² = Θ(θ) (GL §II) and
//! are Jacobi elliptic functions of s; φ and t are then elliptic integrals:
//!   dφ/ds = −[a(2Mr − aλ)/Δ + λ/sin²θ],  dt/ds = −[(r² + a²)(r² + a² − aλ)/Δ + a(λ − a sin²θ)]
//! (the sign of the backward ray). The Kerr–Schild chart of this crate differs
//! by functions of r only: φ̃ = φ + ∫a/Δ dr, t̄ = t + ∫2Mr/Δ dr (see
//! [`crate::kerr_newman::KerrNewman::jacobian_ks_from_bl`]); both integrals converge
//! at infinity, so the escape direction (sin θ∞ cos φ̃∞, sin θ∞ sin φ̃∞, cos θ∞) is
//! exact, the same point of the sky as the integrator's asymptotic direction.
//!
//! Radial roots (GL §IV; a depressed quartic R = r⁴ + A r² + B r + C, A = a² − η − λ²,
//! B = 2M[η + (λ − a)²], C = −a²η) are found by Ferrari's resolvent (its root is 2z², the
//! z of GL's root formula), then the cases of GL §IV: [`RootCase`]. Cases 1 and 2 (four
//! real roots) use GL App. B's substitution r = r₃ + r₄₃/(1 − n sn²), n = r₄₁/r₃₁,
//! k = r₃₂r₄₁/(r₃₁r₄₂); case 3 (two real roots) the Möbius form in cn; case 4 (none) the
//! tangent of the amplitude. The angular motion is GL §III in u = cos²θ:
//! cos θ = √u₊ sn(X_θ|u₊/u₋). In cases 1 and 2 every radial integral (φ, t, affine) is in
//! closed form; in cases 3 and 4 — rays with no radial turning point, which never come
//! back from the horizon — r(s), θ(s), the Mino time, the crossings and the angular parts
//! are closed form, and the radial parts of φ, t and the affine parameter, integrals of
//! smooth functions of r along a monotone r, are computed by adaptive Gauss–Kronrod
//! quadrature to 10⁻¹³. Formulas, with their derivations where not GL's: docs/physics.md.

use crate::elliptic::{self, Amplitude, Parameter};
use crate::kerr_newman::KerrNewman;
use crate::linalg::{self, Vec4};
use crate::RayState;

mod dense;
mod motion;
mod quadrature;
mod trace;

use motion::{radial_phase, real_amplitude};

pub use dense::{Dense, DIFFERENCE_LIMIT, MAX_HALVINGS, RESEED_EVERY};
pub use quadrature::gauss_kronrod;
pub use trace::{applies, trace_closed_form, trace_many_with, trace_with, Method};

/// Which configuration the radial roots r₁ … r₄ take (GL §V A). The numbering is ours: One
/// and Two are both GL's case (2) (rays with r > r₄), Three and Four are GL's (3) and (4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootCase {
    /// Four real roots, all inside the outer horizon.
    One,
    /// Four real roots, r₄ outside the horizon: incoming rays turn at r₄.
    Two,
    /// Two real roots (inside the horizon), r₃ = r̄₄ complex.
    Three,
    /// No real root.
    Four,
}

impl RootCase {
    pub fn number(&self) -> u8 {
        match self {
            RootCase::One => 1,
            RootCase::Two => 2,
            RootCase::Three => 3,
            RootCase::Four => 4,
        }
    }
}

/// How a closed-form ray ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnalyticFate {
    Horizon,
    /// Escaped to infinity; `direction` as [`crate::Fate::Escaped`]'s.
    Escaped {
        direction: [f64; 3],
        theta: f64,
        phi: f64,
    },
}

/// One crossing of the equatorial plane θ = π/2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Mino time (unit energy).
    pub mino: f64,
    /// Boyer–Lindquist radius.
    pub radius: f64,
}

/// A point of the ray: BL r, θ, Kerr–Schild φ̃ and t̄ (t̄ = the launch's t at s = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub r: f64,
    pub theta: f64,
    pub phi: f64,
    pub t: f64,
    /// Affine parameter of the backward ray (its own normalisation) from the launch.
    pub affine: f64,
    /// dr/ds and dθ/ds (unit energy).
    pub dr: f64,
    pub dtheta: f64,
    pub cos_theta: f64,
    pub sin_theta: f64,
}

#[derive(Clone, Copy, Debug)]
enum Radial {
    /// Cases 1, 2: r = r₃ + r₄₃/(1 − n sn²(Y|k)), Y = y0 + c s, r(−Y) = r(Y).
    Real {
        r: [f64; 4],
        n: f64,
        par: Parameter,
        kk: f64,
    },
    /// Case 3: r = [(B r₂ − A r₁) + (B r₂ + A r₁) cn X]/[(B − A) + (B + A) cn X].
    Two {
        r1: f64,
        r2: f64,
        a: f64,
        b: f64,
        par: Parameter,
        kk: f64,
    },
    /// Case 4: r = −z + a₁ tan(am X − ψ₀).
    NoReal {
        z: f64,
        a1: f64,
        psi0: f64,
        par: Parameter,
        kk: f64,
    },
}

/// A Kerr ray in closed form.
#[derive(Clone, Debug)]
pub struct KerrRay {
    pub mass: f64,
    pub spin: f64,
    /// E = k_t of the launch state (the scale of its momentum).
    pub energy: f64,
    pub lambda: f64,
    pub eta: f64,
    /// Radial roots, ascending where real; complex ones as (re, im) pairs in `roots_im`.
    pub roots: [f64; 4],
    pub roots_im: [f64; 4],
    pub case: RootCase,
    pub r_plus: f64,
    pub r_minus: f64,
    radial: Radial,
    /// Radial phase Y(s) = y0 + c s.
    y0: f64,
    c: f64,
    // Angular motion: cos θ = √u₊ sn(X_θ|m_θ), X_θ = x0 + ω s.
    u_plus: f64,
    /// 1 − u₊.
    one_minus_u: f64,
    omega: f64,
    x0: f64,
    apar: Parameter,
    ak: f64,
    /// Complete D(m_θ) and Π(u₊|m_θ), for amplitudes beyond a quarter period.
    ad: std::cell::OnceCell<f64>,
    api: std::cell::OnceCell<f64>,
    // Launch.
    pub start: RayState,
    r0: f64,
    phi0: f64,
    t0: f64,
    /// Values at s = 0 of the closed-form antiderivatives (cases 1, 2) or 0.
    g0: std::cell::OnceCell<[f64; 5]>,
    /// Π(u₊; ψ₀|m_θ) and D(ψ₀|m_θ) at the launch.
    ang0_pi: f64,
    ang0_d: std::cell::OnceCell<f64>,
    amp0: Amplitude,
    /// Jacobi functions of the radial phase at the launch (cases 1, 2), and the reduced
    /// integrals there and at infinity.
    jac0: Option<elliptic::Jacobi>,
    red_r0: Option<elliptic::Reduced>,
    red_inf: Option<elliptic::Reduced>,
    /// Mino time at the end (the horizon, or infinity).
    pub mino_end: f64,
    /// Mino time of the radial turning point, if the ray passes one.
    pub mino_turn: Option<f64>,
    pub fate: AnalyticFate,
}

/// The radial parts of φ, t and the affine parameter known at radius r (see
/// [`KerrRay::point_from`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialBase {
    pub r: f64,
    pub parts: [f64; 3],
}

/// Why a ray has no closed form here (the caller integrates it).
#[derive(Clone, Debug, PartialEq)]
pub struct NotAnalytic(pub &'static str);

/// Real roots of the resolvent and the radial roots (Ferrari): R = (r² + 2z r + q₁)(r² − 2z r + q₂).
fn radial_roots(a_: f64, b_: f64, c_: f64) -> Option<(f64, f64, f64)> {
    // Largest root of m³ + A m² + (A²/4 − C) m − B²/8 = 0, m = 2z².
    let (p2, p1, p0) = (a_, 0.25 * a_ * a_ - c_, -0.125 * b_ * b_);
    let sh = p2 / 3.0;
    let p = p1 - p2 * p2 / 3.0;
    let q = 2.0 * p2 * p2 * p2 / 27.0 - p2 * p1 / 3.0 + p0;
    let disc = 0.25 * q * q + p * p * p / 27.0;
    let mut m = if disc > 0.0 {
        let u = (-0.5 * q - q.signum() * disc.sqrt()).cbrt();
        let t = if u != 0.0 { u - p / (3.0 * u) } else { 0.0 };
        t - sh
    } else {
        let rr = (-p / 3.0).sqrt();
        let arg = if rr > 0.0 {
            (-0.5 * q / (rr * rr * rr)).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        2.0 * rr * (arg.acos() / 3.0).cos() - sh
    };
    for _ in 0..4 {
        let f = ((m + p2) * m + p1) * m + p0;
        let df = (3.0 * m + 2.0 * p2) * m + p1;
        if df == 0.0 {
            break;
        }
        let next = m - f / df;
        if !next.is_finite() || next == m {
            break;
        }
        m = next;
    }
    if !(m > 0.0) {
        return None;
    }
    let z = (0.5 * m).sqrt();
    // r₁,₂ = −z ∓ √D₁, r₃,₄ = z ∓ √D₂ (GL §IV).
    let d1 = -0.5 * a_ - z * z + b_ / (4.0 * z);
    let d2 = -0.5 * a_ - z * z - b_ / (4.0 * z);
    Some((z, d1, d2))
}

impl KerrRay {
    /// The closed form of the backward ray `start` in `kn`, or why there is none.
    pub fn new(kn: &KerrNewman, start: &RayState) -> Result<KerrRay, NotAnalytic> {
        let mut ray = KerrRay::without_direction(kn, start)?;
        ray.find_escape_direction();
        Ok(ray)
    }

    /// [`KerrRay::new`] but for the escape direction (about a third of its cost): an
    /// escaping ray's fate holds NaN for it until [`KerrRay::find_escape_direction`], for
    /// drivers that may not need it (a ray a disk absorbs).
    pub fn without_direction(kn: &KerrNewman, start: &RayState) -> Result<KerrRay, NotAnalytic> {
        let (mass, a) = (kn.mass, kn.spin);
        if !(mass > 0.0) || kn.charge != 0.0 || !(kn.extremality() > 0.0) {
            return Err(NotAnalytic("needs Kerr with M > 0, |a| < M and no charge"));
        }
        if start.sheet < 0.0 {
            return Err(NotAnalytic("the ray starts on the r < 0 sheet"));
        }
        let hz = kn.horizons();
        let (r_plus, r_minus) = (hz[0], hz[1]);
        let pos = start.pos;
        let [r0, theta0, phi0] = kn.spheroidal_from_cartesian(pos[1], pos[2], pos[3], 1.0);
        if !(r0 > r_plus * (1.0 + 1e-6)) {
            return Err(NotAnalytic("the ray starts at or inside the horizon"));
        }
        let energy = start.p[0];
        if !(energy > 0.0) {
            return Err(NotAnalytic("the photon's Killing energy is not positive"));
        }
        // BL covariant components: k_BL = Jᵀ k_KS.
        let j = kn.jacobian_ks_from_bl(r0, theta0, phi0);
        let mut k_bl = [0.0; 4];
        for (nu, out) in k_bl.iter_mut().enumerate() {
            for mu in 0..4 {
                *out += j[mu][nu] * start.p[mu];
            }
        }
        let lambda = -(pos[1] * start.p[2] - pos[2] * start.p[1]) / energy;
        let eta = kn.carter_constant(&pos, &start.p, 1.0) / (energy * energy);
        if !(eta > 1e-12 * mass * mass) {
            // η ≤ 0: vortical rays (never reach the equator) and rays in the plane.
            return Err(NotAnalytic("η ≤ 0 (vortical or in-plane ray)"));
        }
        let nu_r = if k_bl[1] >= 0.0 { 1.0 } else { -1.0 };
        let nu_theta = if k_bl[2] >= 0.0 { 1.0 } else { -1.0 };

        // Angular motion (GL §III): a²(u₊ − u)(u − u₋) with w = −a²u₋ = η/u₊.
        let a2 = a * a;
        let s_ = eta + lambda * lambda - a2;
        let dq = (s_ * s_ + 4.0 * a2 * eta).sqrt();
        let w = if s_ >= 0.0 {
            0.5 * (s_ + dq)
        } else {
            2.0 * a2 * eta / (dq - s_)
        };
        let u_plus = eta / w;
        let one_minus_u = lambda * lambda / (a2 + w);
        let apar = Parameter {
            m: -a2 * u_plus / w,
            mc: 1.0 + a2 * u_plus / w,
        };
        let omega = w.sqrt();
        let ak = apar.k();
        // sin²θ, cos θ each from the form accurate where the other is not (see carter_constant).
        let ct0 = (pos[3] / r0).clamp(-1.0, 1.0);
        let st0 = ((pos[1] * pos[1] + pos[2] * pos[2]) / (r0 * r0 + a2)).sqrt();
        let x_sin = (ct0 / u_plus.sqrt()).clamp(-1.0, 1.0);
        // cos ψ₀ from Θ(θ₀) (no cancellation at a turning point): u₊ − c² = s²Θ/(a²c² + w).
        let theta_dot = k_bl[2] / energy;
        let x_cos_mag =
            (st0 * st0 * theta_dot * theta_dot / ((a2 * ct0 * ct0 + w) * u_plus)).sqrt();
        // dc/ds = −sin θ dθ/ds has the sign of cn.
        let x_cos = -nu_theta * x_cos_mag.min(1.0);
        let amp0 = Amplitude::from_sin_cos(x_sin, x_cos);
        // F and Π(u₊) at the launch share one R_F.
        let red0 = elliptic::Reduced::new(&amp0, &apar);
        let x0 = if amp0.turns != 0.0 {
            red0.f() + 2.0 * amp0.turns * ak
        } else {
            red0.f()
        };

        // Radial roots and case.
        let a_ = a2 - eta - lambda * lambda;
        let b_ = 2.0 * mass * (eta + (lambda - a).powi(2));
        let c_ = -a2 * eta;
        let (z, d1, d2) =
            radial_roots(a_, b_, c_).ok_or(NotAnalytic("degenerate radial potential"))?;
        let rpot = |r: f64| ((r * r + a_) * r + b_) * r + c_;
        let polish = |mut r: f64| {
            for _ in 0..3 {
                let f = rpot(r);
                let df = (4.0 * r * r + 2.0 * a_) * r + b_;
                if df == 0.0 {
                    break;
                }
                let next = r - f / df;
                if !next.is_finite() || (next - r).abs() > 1e-6 * (1.0 + r.abs()) {
                    break;
                }
                r = next;
            }
            r
        };
        let mut roots_im = [0.0; 4];
        let (roots, case, radial, y0, c, mino_turn_phase);
        let mut jac0 = None;
        let (mut red_r0, mut red_inf) = (None, None);
        if d2 >= 0.0 {
            let (s1, s2) = (d1.sqrt(), d2.sqrt());
            let mut r = [-z - s1, -z + s1, z - s2, z + s2];
            // The outer pair is well conditioned except near a double root; polish.
            r[3] = polish(r[3]);
            if s2 > 1e-4 * z.max(1.0) {
                r[2] = polish(r[2]);
            }
            roots = r;
            let [r1, r2, r3, r4] = r;
            let (r31, r32, r41, r42, r43, r21) =
                (r3 - r1, r3 - r2, r4 - r1, r4 - r2, r4 - r3, r2 - r1);
            let par = Parameter {
                m: r32 * r41 / (r31 * r42),
                mc: r21 * r43 / (r31 * r42),
            };
            let n = r41 / r31;
            case = if r4 > r_plus {
                RootCase::Two
            } else {
                RootCase::One
            };
            if r4 > r_plus && r0 < r4 {
                return Err(NotAnalytic(
                    "the ray starts inside the photon shell's allowed region r < r₃",
                ));
            }
            // |Y| < K on the whole ray (r < ∞): the Jacobi functions need no reduction.
            let kk = f64::INFINITY;
            radial = Radial::Real { r, n, par, kk };
            c = 0.5 * (r31 * r42).sqrt();
            let (am, red) = real_amplitude(&r, &par, r0);
            let f0 = red.f();
            red_r0 = Some(elliptic::Reduced {
                s: nu_r * red.s,
                ..red
            });
            red_inf = Some(real_amplitude(&r, &par, f64::INFINITY).1);
            y0 = nu_r * f0;
            let (sn, cn) = (nu_r * am.sin, am.cos);
            jac0 = Some(elliptic::Jacobi {
                sn,
                cn,
                dn: (cn * cn + par.mc * sn * sn).sqrt(),
                am: Amplitude {
                    turns: 0.0,
                    sin: sn,
                    cos: cn,
                },
            });
            mino_turn_phase = (case == RootCase::Two && nu_r < 0.0).then_some(0.0);
        } else if d1 >= 0.0 {
            let s1 = d1.sqrt();
            let (r1, r2) = (polish(-z - s1), polish(-z + s1));
            let im = (-d2).sqrt();
            roots = [r1, r2, z, z];
            roots_im = [0.0, 0.0, im, -im];
            case = RootCase::Three;
            let aa = ((z - r2).powi(2) + im * im).sqrt();
            let bb = ((z - r1).powi(2) + im * im).sqrt();
            let r21 = r2 - r1;
            let par = Parameter {
                m: ((aa + bb).powi(2) - r21 * r21) / (4.0 * aa * bb),
                mc: (r21 * r21 - (aa - bb).powi(2)) / (4.0 * aa * bb),
            };
            let kk = par.k();
            radial = Radial::Two {
                r1,
                r2,
                a: aa,
                b: bb,
                par,
                kk,
            };
            c = nu_r * (aa * bb).sqrt();
            y0 = radial_phase(&radial, r0);
            mino_turn_phase = None;
        } else {
            let (a1, a2_) = ((-d1).sqrt(), (-d2).sqrt());
            roots = [-z, -z, z, z];
            roots_im = [a1, -a1, a2_, -a2_];
            case = RootCase::Four;
            let cc = (4.0 * z * z + (a2_ - a1).powi(2)).sqrt();
            let dd = (4.0 * z * z + (a2_ + a1).powi(2)).sqrt();
            let par = Parameter {
                m: 4.0 * cc * dd / (cc + dd).powi(2),
                mc: ((cc - dd) / (cc + dd)).powi(2),
            };
            let g0sq = (4.0 * a1 * a1 - (cc - dd).powi(2)) / ((cc + dd).powi(2) - 4.0 * a1 * a1);
            let psi0 = g0sq.max(0.0).sqrt().atan();
            let kk = par.k();
            radial = Radial::NoReal {
                z,
                a1,
                psi0,
                par,
                kk,
            };
            c = nu_r * 0.5 * (cc + dd);
            y0 = radial_phase(&radial, r0);
            mino_turn_phase = None;
        }

        let mut ray = KerrRay {
            mass,
            spin: a,
            energy,
            lambda,
            eta,
            roots,
            roots_im,
            case,
            r_plus,
            r_minus,
            radial,
            y0,
            c,
            u_plus,
            one_minus_u,
            omega,
            x0,
            apar,
            ak,
            ad: std::cell::OnceCell::new(),
            api: std::cell::OnceCell::new(),
            start: *start,
            r0,
            phi0,
            t0: pos[0],
            g0: std::cell::OnceCell::new(),
            ang0_pi: 0.0,
            ang0_d: std::cell::OnceCell::new(),
            amp0,
            jac0,
            red_r0,
            red_inf,
            mino_end: 0.0,
            mino_turn: mino_turn_phase.map(|yt| (yt - y0) / c),
            fate: AnalyticFate::Horizon,
        };
        ray.ang0_pi = {
            let pi = red0.pi(u_plus, one_minus_u);
            if amp0.turns != 0.0 {
                pi + 2.0 * amp0.turns * ray.complete_pi()
            } else {
                pi
            }
        };
        // The end: infinity on the outgoing branch, or the horizon.
        let outgoing = nu_r > 0.0 || case == RootCase::Two;
        if outgoing {
            let y_inf = ray.phase_at_radius(f64::INFINITY);
            ray.mino_end = (y_inf - y0) / c;
            ray.fate = AnalyticFate::Escaped {
                direction: [f64::NAN; 3],
                theta: f64::NAN,
                phi: f64::NAN,
            };
        } else {
            let y_h = ray.phase_at_radius(r_plus);
            ray.mino_end = (y_h - y0) / c;
        }
        if !(ray.mino_end > 0.0) || !ray.mino_end.is_finite() {
            return Err(NotAnalytic("no finite Mino time to the end"));
        }
        Ok(ray)
    }

    /// Fills in an escaping ray's direction at infinity: θ∞ from the polar motion at the
    /// end, φ̃∞ = φ̃₀ − A(r₀) + Δφ_r + Δφ_θ (docs/physics.md).
    pub fn find_escape_direction(&mut self) {
        if !matches!(self.fate, AnalyticFate::Escaped { .. }) {
            return;
        }
        let p = self.angles(self.mino_end);
        let phi_r = self.phi_radial(self.mino_end, f64::INFINITY);
        let phi = self.phi0 - self.a_offset(self.r0) + phi_r + p.2;
        let (sp, cp) = phi.sin_cos();
        self.fate = AnalyticFate::Escaped {
            direction: [p.1 * cp, p.1 * sp, p.0],
            theta: p.0.clamp(-1.0, 1.0).acos(),
            phi: crate::kerr_newman::wrap_angle(phi),
        };
    }
}
