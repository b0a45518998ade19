//! The Kerr–Newman family (Schwarzschild, Kerr, Reissner–Nordström, Kerr–Newman) in
//! Kerr–Schild Cartesian coordinates (t, x, y, z), geometric units G = c = 1.
//!
//! g_μν = η_μν + f l_μ l_ν,  g^{μν} = η^{μν} − f l^μ l^ν  (l null for η and for g), with
//!   f = r²(2Mr − Q²)/(r⁴ + a²z²),
//!   l_μ = (1, (rx + ay)/(r² + a²), (ry − ax)/(r² + a²), z/r),
//!   r² = ½[R² − a² + √((R² − a²)² + 4a²z²)],  R² = x² + y² + z²
//! (Kerr & Schild 1965; Visser, "The Kerr spacetime: a brief introduction", eq. 40ff;
//! the charge enters f only, Debever 1971). r is the Boyer–Lindquist radius; the map
//! to Boyer–Lindquist-like angles is x + iy = (r + ia) sin θ e^{iφ̃}, z = r cos θ, with
//! φ̃ the ingoing Kerr azimuth. For a > 0 the hole turns towards +φ (counter-clockwise
//! seen from +z): the ZAMO angular velocity −g_tφ/g_φφ is positive.
//!
//! **The r < 0 sheet.** For a ≠ 0 the surface r = 0 is the disk z = 0, x² + y² < a²,
//! bounded by the ring singularity. The formula above only gives r ≥ 0, and its l_z = z/r
//! jumps sign across the disk. The analytic continuation through the disk is the same
//! formula with r → −r: a ray that crosses the disk continues on the r < 0 sheet, where
//! f has the sign of −M (gravity repels) and a second asymptotically flat sky lies at
//! r → −∞. The integrator carries a `sheet` = ±1 per ray and flips it when a step crosses
//! the disk; every formula here takes r signed. Because f → 0 on the disk the metric is
//! continuous there, so no value jumps when the sheet flips.
//!
//! Negative M and |a| > M (or a² + Q² > M²) are allowed: without a horizon the ring (or
//! the point r = 0 for a = 0) is naked, and rays that come within `SINGULARITY_SIGMA` of
//! it end with fate `singularity`.

use crate::linalg::{Mat4, Vec4};

/// Rays whose Σ = r² + a² cos²θ (in units of M², or of the largest parameter squared)
/// drops below this end at the singularity: curvature there grows like M/Σ^{3/2}.
pub const SINGULARITY_SIGMA: f64 = 1e-6;

/// Kerr–Newman parameters, geometric units: `mass` M, `spin` a = J/M (same unit as M,
/// either sign, any size), `charge` Q (same unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KerrNewman {
    pub mass: f64,
    pub spin: f64,
    pub charge: f64,
}

impl KerrNewman {
    /// The length scale used for tolerances: the largest of |M|, |a|, |Q| (or 1 when all vanish).
    pub fn scale(&self) -> f64 {
        let s = self.mass.abs().max(self.spin.abs()).max(self.charge.abs());
        if s > 0.0 {
            s
        } else {
            1.0
        }
    }

    /// Signed Boyer–Lindquist radius of a Cartesian point on the given sheet.
    /// Cancellation-free in both regimes: for R² < a² the root is written as
    /// 2a²z²/(√(…) − (R² − a²)).
    pub fn radius(&self, x: f64, y: f64, z: f64, sheet: f64) -> f64 {
        sheet * radius_squared(x, y, z, self.spin * self.spin).0.sqrt()
    }

    /// Σ = r² + a² cos²θ = (r⁴ + a²z²)/r², which vanishes only on the singularity.
    pub fn sigma(&self, x: f64, y: f64, z: f64) -> f64 {
        let r = self.radius(x, y, z, 1.0);
        let a2 = self.spin * self.spin;
        if r == 0.0 {
            // On the disk interior z = 0 too; Σ = a² cos²θ = a² − ρ² there.
            return (a2 - x * x - y * y).max(0.0);
        }
        r * r + a2 * (z / r) * (z / r)
    }

    /// f and l (no gradients): enough for the metric itself.
    pub fn f_and_l(&self, x: f64, y: f64, z: f64, sheet: f64) -> (f64, [f64; 3], f64) {
        let (m, a, q) = (self.mass, self.spin, self.charge);
        let r = self.radius(x, y, z, sheet);
        let r2 = r * r;
        let den = r2 * r2 + a * a * z * z;
        let f = if den > 0.0 {
            r2 * (2.0 * m * r - q * q) / den
        } else {
            0.0
        };
        let ra = r2 + a * a;
        let lz = if r != 0.0 { z / r } else { 0.0 };
        ((f), [(r * x + a * y) / ra, (r * y - a * x) / ra, lz], r)
    }

    /// dr/dλ of a ray at `pos` (Boyer–Lindquist radius `r` there) moving with coordinate
    /// velocity `vel`: ∇r · dx/dλ with ∇r from [`KerrNewman::hamilton`]'s formulae.
    pub fn radial_velocity(&self, pos: &Vec4, vel: &Vec4, r: f64) -> f64 {
        let a2 = self.spin * self.spin;
        let (x, y, z) = (pos[1], pos[2], pos[3]);
        let w = x * x + y * y + z * z - a2;
        let d = (w * w + 4.0 * a2 * z * z).sqrt();
        (x * r * vel[1] + y * r * vel[2] + z * (r * r + a2) / r * vel[3]) / d
    }

    /// Covariant metric g_μν.
    pub fn g_cov(&self, pos: &Vec4, sheet: f64) -> Mat4 {
        let (f, l, _) = self.f_and_l(pos[1], pos[2], pos[3], sheet);
        let lc = [1.0, l[0], l[1], l[2]];
        let mut g = crate::linalg::MINKOWSKI;
        for (mu, row) in g.iter_mut().enumerate() {
            for (nu, v) in row.iter_mut().enumerate() {
                *v += f * lc[mu] * lc[nu];
            }
        }
        g
    }

    /// Contravariant metric g^{μν} = η^{μν} − f l^μ l^ν, l^μ = (−1, l_x, l_y, l_z).
    pub fn g_con(&self, pos: &Vec4, sheet: f64) -> Mat4 {
        let (f, l, _) = self.f_and_l(pos[1], pos[2], pos[3], sheet);
        let lu = [-1.0, l[0], l[1], l[2]];
        let mut g = crate::linalg::MINKOWSKI;
        for (mu, row) in g.iter_mut().enumerate() {
            for (nu, v) in row.iter_mut().enumerate() {
                *v -= f * lu[mu] * lu[nu];
            }
        }
        g
    }

    /// dx^μ/dλ = η^{μν} p_ν − f L l^μ alone (the first of [`Self::hamilton`]'s equations,
    /// without the gradients), for callers that need the coordinate velocity of a state
    /// they did not integrate (the closed form's observers).
    pub fn velocity(&self, pos: &Vec4, p: &Vec4, sheet: f64) -> Vec4 {
        let (a, q) = (self.spin, self.charge);
        let (x, y, z) = (pos[1], pos[2], pos[3]);
        let (r2, _) = radius_squared(x, y, z, a * a);
        let r = sheet * r2.sqrt();
        let inv_ra = 1.0 / (r2 + a * a);
        let f = r2 * (2.0 * self.mass * r - q * q) / (r2 * r2 + a * a * z * z);
        let (lx, ly, lz) = ((r * x + a * y) * inv_ra, (r * y - a * x) * inv_ra, z / r);
        let fl = f * (-p[0] + lx * p[1] + ly * p[2] + lz * p[3]);
        [-p[0] + fl, p[1] - fl * lx, p[2] - fl * ly, p[3] - fl * lz]
    }

    /// Hamilton's equations for H = ½ g^{μν} p_μ p_ν = ½(η^{μν} p_μ p_ν − f L²),
    /// L = l^μ p_μ = −p_t + l·p:
    ///   dx^μ/dλ = η^{μν} p_ν − f L l^μ,
    ///   dp_i/dλ = −∂_i H = ½ L² ∂_i f + f L ∂_i L,   dp_t/dλ = 0.
    /// The gradients follow from differentiating r⁴ − (R² − a²) r² − a² z² = 0:
    ///   ∂_x r = x r/D, ∂_y r = y r/D, ∂_z r = z (r² + a²)/(r D),
    ///   D = √((R² − a²)² + 4a²z²) = 2r² − R² + a²,
    /// and with ∂_i l_x = [∂_i r (x − 2r l_x) + r δ_ix + a δ_iy]/(r² + a²),
    /// ∂_i l_y = [∂_i r (y − 2r l_y) + r δ_iy − a δ_ix]/(r² + a²), ∂_i l_z = (δ_iz − l_z ∂_i r)/r,
    /// ∂_i L = ∂_i r · C + (explicit terms), C = [p_x(x − 2r l_x) + p_y(y − 2r l_y)]/(r² + a²) − p_z l_z/r.
    /// Written out flat (two divisions, two square roots) because this is the inner loop
    /// of every ray. Returns (dx/dλ, dp/dλ, H).
    #[inline(always)]
    pub fn hamilton(&self, pos: &Vec4, p: &Vec4, sheet: f64) -> (Vec4, Vec4, f64) {
        let (m, a, q) = (self.mass, self.spin, self.charge);
        let (x, y, z) = (pos[1], pos[2], pos[3]);
        let a2 = a * a;
        let q2 = q * q;
        let (r2, d) = radius_squared(x, y, z, a2);
        let r = sheet * r2.sqrt();
        let ra = r2 + a2;
        let den = r2 * r2 + a2 * z * z;
        // Two independent divisions instead of four (they dominate the latency).
        let inv_rd = 1.0 / (r * d);
        let inv_ra_den = 1.0 / (ra * den);
        let inv_r = inv_rd * d;
        let inv_d = inv_rd * r;
        let inv_ra = inv_ra_den * den;
        let inv_den = inv_ra_den * ra;

        let num = r2 * (2.0 * m * r - q2);
        let f = num * inv_den;
        // ∂f/∂r at fixed z, and the explicit ∂f/∂z through a²z².
        let f_r = ((6.0 * m * r2 - 2.0 * q2 * r) - f * 4.0 * r2 * r) * inv_den;
        let f_z = -f * 2.0 * a2 * z * inv_den;
        let r_x = x * r * inv_d;
        let r_y = y * r * inv_d;
        let r_z = z * ra * inv_r * inv_d;

        let lx = (r * x + a * y) * inv_ra;
        let ly = (r * y - a * x) * inv_ra;
        let lz = z * inv_r;
        let big_l = -p[0] + lx * p[1] + ly * p[2] + lz * p[3];
        let fl = f * big_l;
        let dx = [-p[0] + fl, p[1] - fl * lx, p[2] - fl * ly, p[3] - fl * lz];

        let c =
            (p[1] * (x - 2.0 * r * lx) + p[2] * (y - 2.0 * r * ly)) * inv_ra - p[3] * lz * inv_r;
        let half_l2 = 0.5 * big_l * big_l;
        let common = half_l2 * f_r + fl * c;
        let dp = [
            0.0,
            r_x * common + fl * (p[1] * r - p[2] * a) * inv_ra,
            r_y * common + fl * (p[1] * a + p[2] * r) * inv_ra,
            r_z * common + half_l2 * f_z + fl * p[3] * inv_r,
        ];
        let h = 0.5 * (-p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]) - 0.5 * fl * big_l;
        (dx, dp, h)
    }

    /// Δ(r) = r² − 2Mr + a² + Q² (Boyer–Lindquist), signed r.
    pub fn delta(&self, r: f64) -> f64 {
        r * r - 2.0 * self.mass * r + self.spin * self.spin + self.charge * self.charge
    }

    /// M² − a² − Q²: ≥ 0 with horizons, < 0 for a naked singularity. One expression for
    /// every caller, so that the same rounding decides both. Within rounding of zero
    /// (8 ulp of M² + a² + Q²) it is exactly 0: parameters such as a = 0.6, Q = 0.8 are
    /// extremal, and the 1.1 × 10⁻¹⁶ by which their squares overshoot M² in floating point
    /// would otherwise make a naked singularity whose throat at r = M (Δ_min ~ 10⁻¹⁶ M²,
    /// backward rays there have |k| ~ 1/Δ_min) no f64 chart can follow.
    pub fn extremality(&self) -> f64 {
        let (m2, a2, q2) = (
            self.mass * self.mass,
            self.spin * self.spin,
            self.charge * self.charge,
        );
        let disc = m2 - a2 - q2;
        if disc.abs() <= 8.0 * f64::EPSILON * (m2 + a2 + q2) {
            0.0
        } else {
            disc
        }
    }

    /// Horizon radii (roots of Δ), outer first, signed: for M < 0 they lie on the r < 0
    /// sheet. Empty for a naked singularity (a² + Q² > M²).
    pub fn horizons(&self) -> Vec<f64> {
        let m = self.mass;
        let disc = self.extremality();
        // For M < 0 the roots are negative; they exist only on the r < 0 sheet, which a
        // non-spinning spacetime does not have (there r = 0 is a point, not a disk).
        if m == 0.0 || disc < 0.0 || (m < 0.0 && self.spin == 0.0) {
            return Vec::new();
        }
        let s = disc.sqrt();
        if m > 0.0 {
            vec![m + s, m - s]
        } else {
            vec![m - s, m + s]
        }
    }

    /// Cartesian Kerr–Schild position of the Boyer–Lindquist point (r, θ, φ̃).
    pub fn cartesian_from_spheroidal(&self, r: f64, theta: f64, phi: f64) -> [f64; 3] {
        let a = self.spin;
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        [(r * cp - a * sp) * st, (r * sp + a * cp) * st, r * ct]
    }

    /// Boyer–Lindquist-like (r, θ, φ̃) of a Cartesian Kerr–Schild point (r signed by sheet).
    pub fn spheroidal_from_cartesian(&self, x: f64, y: f64, z: f64, sheet: f64) -> [f64; 3] {
        let a = self.spin;
        let r = self.radius(x, y, z, sheet);
        let cos_theta = if r != 0.0 {
            (z / r).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let theta = cos_theta.acos();
        // x + iy = (r + ia) sinθ e^{iφ̃}  ⇒  φ̃ = arg(x + iy) − arg(r + ia).
        let phi = y.atan2(x) - a.atan2(r);
        [r, theta, wrap_angle(phi)]
    }

    /// Jacobian ∂(t̄, x, y, z)/∂(t, r, θ, φ) from Boyer–Lindquist to Kerr–Schild
    /// coordinates at (r, θ, φ̃), with dt̄ = dt + (2Mr − Q²)/Δ dr and dφ̃ = dφ + a/Δ dr
    /// (ingoing Kerr coordinates). Row = KS coordinate, column = BL coordinate.
    pub fn jacobian_ks_from_bl(&self, r: f64, theta: f64, phi: f64) -> Mat4 {
        self.jacobian_ks_from_bl_at(r, theta.sin_cos(), phi.sin_cos())
    }

    /// The covariant Kerr–Schild components of a covector given in Boyer–Lindquist ones
    /// (k_t, k_r, k_θ, k_φ) at (r, θ, φ̃), with θ and φ̃ as (sin, cos) pairs. The covector
    /// transforms as k_BL = Jᵀ k_KS with J = [`Self::jacobian_ks_from_bl`]; t̄ enters J only
    /// through its first column and row, so k̄_t = k_t and the spatial part solves a 3 × 3
    /// system (Cramer's rule, by cross products). NaN where that system is singular (on
    /// the axis, where φ̃ is no coordinate).
    pub fn covariant_ks_from_bl(
        &self,
        r: f64,
        theta: (f64, f64),
        phi: (f64, f64),
        k_bl: &Vec4,
    ) -> Vec4 {
        let j = self.jacobian_ks_from_bl_at(r, theta, phi);
        // Rows of Jᵀ's spatial block: the r, θ and φ̃ columns of J.
        let col = |n: usize| [j[1][n], j[2][n], j[3][n]];
        let (cr, ct, cp) = (col(1), col(2), col(3));
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        };
        let (tp, pr, rt) = (cross(ct, cp), cross(cp, cr), cross(cr, ct));
        let det = cr[0] * tp[0] + cr[1] * tp[1] + cr[2] * tp[2];
        if !(det != 0.0 && det.is_finite()) {
            return [f64::NAN; 4];
        }
        let inv = 1.0 / det;
        let b = [k_bl[1] - j[0][1] * k_bl[0], k_bl[2], k_bl[3]];
        let v: [f64; 3] =
            std::array::from_fn(|i| (b[0] * tp[i] + b[1] * pr[i] + b[2] * rt[i]) * inv);
        [k_bl[0], v[0], v[1], v[2]]
    }

    /// [`Self::jacobian_ks_from_bl`] with θ and φ̃ given as (sin, cos) pairs.
    pub fn jacobian_ks_from_bl_at(&self, r: f64, theta: (f64, f64), phi: (f64, f64)) -> Mat4 {
        let (m, a, q) = (self.mass, self.spin, self.charge);
        let delta = self.delta(r);
        let dt_dr = (2.0 * m * r - q * q) / delta;
        let dphi_dr = a / delta;
        let (st, ct) = theta;
        let (sp, cp) = phi;
        let x = (r * cp - a * sp) * st;
        let y = (r * sp + a * cp) * st;
        // ∂/∂φ̃ of (x, y) is (−y, x); ∂/∂r at fixed φ̃ is (cos φ̃ sinθ, sin φ̃ sinθ).
        let dx_dr = cp * st - y * dphi_dr;
        let dy_dr = sp * st + x * dphi_dr;
        [
            [1.0, dt_dr, 0.0, 0.0],
            [0.0, dx_dr, (r * cp - a * sp) * ct, -y],
            [0.0, dy_dr, (r * sp + a * cp) * ct, x],
            [0.0, ct, -r * st, 0.0],
        ]
    }

    /// Carter's constant Q = p_θ² + cos²θ (L_z²/sin²θ − a²E²) of a null ray from its
    /// Kerr–Schild state; p_θ = p_μ ∂x^μ/∂θ (t̄ and φ̃ do not depend on θ). With
    /// x + iy = (r + ia) sinθ e^{iφ̃} and z = r cosθ, ∂(x, y)/∂θ = (x, y) cotθ and
    /// ∂z/∂θ = −r sinθ, so
    ///   Q = {[(x p_x + y p_y) cosθ − p_z r sin²θ]² + cos²θ L_z²}/sin²θ − cos²θ a²E²,
    /// evaluated with sin²θ = (x² + y²)/(r² + a²) and cosθ = z/r, each accurate where the
    /// other is not (near the axis z/r rounds to ±1 and sin θ from it would be lost).
    pub fn carter_constant(&self, pos: &Vec4, p: &Vec4, sheet: f64) -> f64 {
        let a = self.spin;
        let (x, y, z) = (pos[1], pos[2], pos[3]);
        let r = self.radius(x, y, z, sheet);
        let energy = -p[0];
        let lz = x * p[2] - y * p[1];
        let rho2 = x * x + y * y;
        let ra2 = r * r + a * a;
        let (ct, s2) = if r != 0.0 {
            ((z / r).clamp(-1.0, 1.0), rho2 / ra2)
        } else {
            // On the disk r = 0 (θ = π/2 there): cosθ = 0.
            (0.0, 1.0)
        };
        let axial = (x * p[1] + y * p[2]) * ct - p[3] * r * s2;
        let angular = if s2 > 1e-300 {
            (axial * axial + ct * ct * lz * lz) / s2
        } else {
            // The limit on the axis: with (x, y) = ρ(cos φ, sin φ), the braces tend to
            // ρ² cos²θ (p_x² + p_y²) and sin²θ to ρ²/(r² + a²).
            ct * ct * ra2 * (p[1] * p[1] + p[2] * p[2])
        };
        angular - ct * ct * a * a * energy * energy
    }

    /// Equatorial (θ = π/2) Boyer–Lindquist metric functions g_tt, g_tφ, g_φφ and their
    /// r-derivatives at signed radius r: with h = (2Mr − Q²)/r²,
    /// g_tt = −(1 − h), g_tφ = −a h, g_φφ = r² + a² + a² h.
    pub fn equatorial(&self, r: f64) -> crate::orbits::EquatorialMetric {
        let (m, a, q) = (self.mass, self.spin, self.charge);
        let h = (2.0 * m * r - q * q) / (r * r);
        let dh = -2.0 * m / (r * r) + 2.0 * q * q / (r * r * r);
        crate::orbits::EquatorialMetric {
            g_tt: -(1.0 - h),
            g_tphi: -a * h,
            g_phiphi: r * r + a * a + a * a * h,
            d_g_tt: dh,
            d_g_tphi: -a * dh,
            d_g_phiphi: 2.0 * r + a * a * dh,
            // Δ/r² with Δ = r² − 2Mr + a² + Q².
            g_rr_con: (r * r - 2.0 * m * r + a * a + q * q) / (r * r),
        }
    }
}

/// The radial potential of a null geodesic with constants of motion E = −p_t,
/// L = p_φ and Carter's Q, as a polynomial in Boyer–Lindquist r:
///   R(r) = [(r² + a²)E − aL]² − Δ(r)[Q + (L − aE)²],  Σ dr/dλ = ±√R
/// (Carter 1968; Chandrasekhar, *The Mathematical Theory of Black Holes*, ch. 7 for
/// Kerr, ch. 11 with the charge in Δ; Gralla & Lupsasca 2020, "Null geodesics of the
/// Kerr exterior"). It is even in (E, L), has no r³ term, and its coefficients are
/// `[c0, c1, c2, c4]`: R = c4 r⁴ + c2 r² + c1 r + c0.
///
/// A ray can only be where R ≥ 0, and its r turns only at a root of R. So a ray moving
/// inwards at r > r+ reaches the horizon exactly when R has no root in (r+, r), and a
/// ray anywhere in (r+, ρ), ρ the smallest root above r+, can never get out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialPotential {
    pub coefficients: [f64; 4],
}

impl RadialPotential {
    /// R(r) for the constants (E, L, Q) of a photon, on the sheet where r has the sign
    /// `sheet` (r → −r maps R to the same polynomial with M → −M).
    ///
    /// `slack` ≥ 0 widens the forbidden region: the polynomial is (1 − slack) P² −
    /// (1 + slack) ΔK with P = (r² + a²)E − aL and K = Q + (L − aE)², so its roots lie
    /// inside those of R (on the side of the allowed region) by a relative amount of
    /// order `slack`: it stands for the rounding and the drift of the constants along an
    /// integrated ray (see [`crate::Spacetime::capture`]).
    pub fn new(kn: &KerrNewman, energy: f64, lz: f64, carter: f64, sheet: f64, slack: f64) -> Self {
        let (m, a, q) = (kn.mass * sheet.signum(), kn.spin, kn.charge);
        let k = carter + (lz - a * energy).powi(2);
        let b = a * a * energy - a * lz;
        let (wp, wd) = (1.0 - slack, 1.0 + slack);
        RadialPotential {
            coefficients: [
                wp * b * b - wd * (a * a + q * q) * k,
                wd * 2.0 * m * k,
                wp * 2.0 * energy * b - wd * k,
                wp * energy * energy,
            ],
        }
    }

    /// R at r.
    pub fn at(&self, r: f64) -> f64 {
        let [c0, c1, c2, c4] = self.coefficients;
        ((c4 * r * r + c2) * r + c1) * r + c0
    }

    /// dR/dr at r.
    fn slope(&self, r: f64) -> f64 {
        let [_, c1, c2, c4] = self.coefficients;
        (4.0 * c4 * r * r + 2.0 * c2) * r + c1
    }

    /// The stationary points of R, ascending: the real roots of the depressed cubic
    /// R′ = 4c4 r³ + 2c2 r + c1, in closed form (Cardano; three real roots by the
    /// trigonometric form), polished by Newton steps.
    fn stationary_points(&self) -> Vec<f64> {
        let [_, c1, c2, c4] = self.coefficients;
        let mut stationary: Vec<f64> = Vec::with_capacity(3);
        if c4 != 0.0 {
            // t³ + p t + s = 0.
            let p = c2 / (2.0 * c4);
            let s = c1 / (4.0 * c4);
            let disc = 0.25 * s * s + p * p * p / 27.0;
            if disc > 0.0 {
                let w = disc.sqrt();
                stationary.push((-0.5 * s + w).cbrt() + (-0.5 * s - w).cbrt());
            } else if p < 0.0 {
                let m = 2.0 * (-p / 3.0).sqrt();
                let phi = (3.0 * s / (p * m)).clamp(-1.0, 1.0).acos() / 3.0;
                for k in 0..3 {
                    stationary.push(m * (phi - 2.0 * std::f64::consts::PI * k as f64 / 3.0).cos());
                }
            }
        } else if c2 != 0.0 {
            stationary.push(-c1 / (2.0 * c2));
        }
        for t in stationary.iter_mut() {
            for _ in 0..2 {
                let d2 = 12.0 * c4 * *t * *t + 2.0 * c2;
                if d2 != 0.0 {
                    let next = *t - self.slope(*t) / d2;
                    if next.is_finite() {
                        *t = next;
                    }
                }
            }
        }
        stationary.retain(|t| t.is_finite());
        stationary.sort_by(f64::total_cmp);
        stationary
    }

    /// The smallest r ≥ `lo` with R(r) ≤ 0, if any (`lo` itself when R(lo) ≤ 0; else
    /// to rounding, from below).
    ///
    /// The stationary points of R cut [lo, ∞) into intervals on which R is monotone; the
    /// first interval whose end has R ≤ 0 holds the root, found by bisection.
    pub fn first_root_above(&self, lo: f64) -> Option<f64> {
        if !positive(self.at(lo)) {
            return Some(lo);
        }
        let [_, c1, c2, c4] = self.coefficients;
        let mut a = lo;
        for t in self.stationary_points().into_iter().filter(|t| *t > lo) {
            if !positive(self.at(t)) {
                return Some(self.bisect(a, t));
            }
            a = t;
        }
        // Beyond the last stationary point R is monotone; it has a root there only if it
        // falls to −∞.
        let falls = c4 < 0.0 || (c4 == 0.0 && (c2 < 0.0 || (c2 == 0.0 && c1 < 0.0)));
        if !falls {
            return None;
        }
        let mut b = a.abs().max(1.0) * 2.0 + a;
        for _ in 0..2000 {
            if !positive(self.at(b)) {
                return Some(self.bisect(a, b));
            }
            a = b;
            b *= 2.0;
        }
        None
    }

    /// The largest r in [lo, hi] with R(r) ≤ 0, if any, for R(hi) > 0 (to rounding, from
    /// above): the same search downwards from hi.
    pub fn last_root_below(&self, hi: f64, lo: f64) -> Option<f64> {
        if !positive(self.at(hi)) {
            return Some(hi);
        }
        let mut b = hi;
        let mut points: Vec<f64> = self
            .stationary_points()
            .into_iter()
            .filter(|t| *t < hi && *t > lo)
            .collect();
        points.reverse();
        points.push(lo);
        for t in points {
            if !positive(self.at(t)) {
                return Some(self.bisect(b, t));
            }
            b = t;
        }
        None
    }

    /// Bisection for the root between a (R > 0) and b (R ≤ 0), in either order; returns
    /// the last point with R > 0, within rounding of the root.
    fn bisect(&self, mut a: f64, mut b: f64) -> f64 {
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if mid == a || mid == b {
                break;
            }
            if self.at(mid) > 0.0 {
                a = mid;
            } else {
                b = mid;
            }
        }
        a
    }
}

/// v > 0, false for NaN (so a NaN potential counts as a root: the ray is not certain to
/// go on).
fn positive(v: f64) -> bool {
    v > 0.0
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(phi: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut p = phi % two_pi;
    if p <= -std::f64::consts::PI {
        p += two_pi;
    } else if p > std::f64::consts::PI {
        p -= two_pi;
    }
    p
}

/// r² of the Kerr–Schild point (x, y, z) for spin² `a2`, the root of
/// r⁴ − (R² − a²) r² − a²z² = 0, and d = √((R² − a²)² + 4a²z²) (the Hamiltonian needs it
/// too). Cancellation-free in both regimes: for R² < a² the root is written as
/// 2a²z²/(d − (R² − a²)). Inlined: every step and every gas sample evaluates it.
#[inline(always)]
pub fn radius_squared(x: f64, y: f64, z: f64, a2: f64) -> (f64, f64) {
    let w = x * x + y * y + z * z - a2;
    let d = (w * w + 4.0 * a2 * z * z).sqrt();
    let r2 = if w >= 0.0 {
        0.5 * (w + d)
    } else {
        2.0 * a2 * z * z / (d - w)
    };
    (r2, d)
}
