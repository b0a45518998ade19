//! The closed-form ray after launch: r(s), θ(s), φ(s), t(s) and the affine parameter at
//! any Mino time s, the equatorial crossings, and the state there (GL §III–V; docs/physics.md).

use super::*;

impl KerrRay {
    /// Radial phase Y at radius r on the final branch (after any turning point).
    pub(super) fn phase_at_radius(&self, r: f64) -> f64 {
        match &self.radial {
            Radial::Real { r: roots, par, .. } => {
                let f = match (r.is_infinite(), self.red_inf) {
                    (true, Some(red)) => red.f(),
                    _ => real_phase(roots, par, r),
                };
                // Outgoing branch: Y > 0; the inward branch of a ray that falls in: Y < 0.
                if self.c > 0.0 && (self.y0 >= 0.0 || self.case == RootCase::Two) {
                    f
                } else {
                    -f
                }
            }
            _ => radial_phase(&self.radial, r),
        }
    }

    /// Mino time at which the final branch reaches radius r (None if it never does).
    pub fn mino_at_radius(&self, r: f64) -> Option<f64> {
        if r <= self.r_plus || (r < self.min_radius()) {
            return None;
        }
        let s = (self.phase_at_radius(r) - self.y0) / self.c;
        (s >= 0.0 && s <= self.mino_end).then_some(s)
    }

    /// Every Mino time at which the ray is at radius r (in, and out after a turning point).
    pub fn minos_at_radius(&self, r: f64) -> Vec<f64> {
        let mut out = Vec::new();
        if r <= self.r_plus {
            return out;
        }
        if let (Radial::Real { r: roots, par, .. }, Some(_)) = (&self.radial, self.mino_turn) {
            if r > roots[3] {
                let f = real_phase(roots, par, r);
                for y in [-f, f] {
                    let s = (y - self.y0) / self.c;
                    if s > 0.0 && s <= self.mino_end {
                        out.push(s);
                    }
                }
            }
            return out;
        }
        if let Some(s) = self.mino_at_radius(r) {
            out.push(s);
        }
        out
    }

    /// Smallest r along the ray (the turning point r₄, or the end at the horizon).
    pub fn min_radius(&self) -> f64 {
        match (self.mino_turn, &self.fate) {
            (Some(_), _) => self.roots[3],
            (None, AnalyticFate::Escaped { .. }) => self.r0,
            (None, AnalyticFate::Horizon) => self.r_plus,
        }
    }

    /// (r, dr/ds) at Mino time s.
    pub fn radius(&self, s: f64) -> (f64, f64) {
        let (r, dr, _) = self.radius_with_jacobi(s);
        (r, dr)
    }

    /// (r, dr/ds) at Mino time s and the radial Jacobi functions there (of Y = y0 + c s).
    pub(super) fn radius_with_jacobi(&self, s: f64) -> (f64, f64, elliptic::Jacobi) {
        let y = self.y0 + self.c * s;
        let (par, kk) = self.radial_parameter();
        let jf = elliptic::jacobi(y, par, kk);
        let (r, dr) = self.radius_from([jf.sn, jf.cn, jf.dn]);
        (r, dr, jf)
    }

    /// The radial phase's elliptic parameter and its quarter period.
    pub(super) fn radial_parameter(&self) -> (&Parameter, f64) {
        match &self.radial {
            Radial::Real { par, kk, .. }
            | Radial::Two { par, kk, .. }
            | Radial::NoReal { par, kk, .. } => (par, *kk),
        }
    }

    /// (r, dr/ds) from [sn, cn, dn] of the radial phase Y (the case's form of r(Y)).
    pub(super) fn radius_from(&self, [sn, cn, dn]: [f64; 3]) -> (f64, f64) {
        match &self.radial {
            Radial::Real { r, n, .. } => {
                let q = 1.0 - n * sn * sn;
                let r43 = r[3] - r[2];
                let rr = r[2] + r43 / q;
                let dr = r43 * 2.0 * n * sn * cn * dn / (q * q) * self.c;
                (rr, dr)
            }
            Radial::Two { r1, r2, a, b, .. } => {
                let num = (b * r2 - a * r1) + (b * r2 + a * r1) * cn;
                let den = (b - a) + (b + a) * cn;
                let rr = num / den;
                // d/dX of (P + Q cn)/(U + V cn) = (QU − PV)(−sn dn)/(U + V cn)².
                let (pp, qq, uu, vv) = (b * r2 - a * r1, b * r2 + a * r1, b - a, b + a);
                let dr = (qq * uu - pp * vv) * (-sn * dn) / (den * den) * self.c;
                (rr, dr)
            }
            Radial::NoReal { z, a1, psi0, .. } => {
                // tan and cos of ψ = am Y − ψ₀ from sn = sin am, cn = cos am (no angle).
                let (s0, c0) = psi0.sin_cos();
                let (sp, cp) = (sn * c0 - cn * s0, cn * c0 + sn * s0);
                let rr = -z + a1 * sp / cp;
                let dr = a1 / (cp * cp) * dn * self.c;
                (rr, dr)
            }
        }
    }

    /// (cos θ, sin θ, d cos θ/ds, dθ/ds) from [sn, cn, dn] of the polar phase X_θ:
    /// cos θ = √u₊ sn, sin θ = √(1 − u₊ sn²) = √(1 − u₊ + u₊ cn²) (GL §III),
    /// d cos θ/ds = √u₊ ω cn dn, dθ/ds = −(d cos θ/ds)/sin θ.
    pub(super) fn polar_from(&self, [sn, cn, dn]: [f64; 3]) -> (f64, f64, f64, f64) {
        let su = self.u_plus.sqrt();
        let ct = su * sn;
        let st = (self.one_minus_u + self.u_plus * cn * cn).sqrt();
        let dc = su * self.omega * cn * dn;
        (ct, st, dc, -dc / st)
    }

    /// Closed-form radial antiderivatives at phase Y (cases 1, 2): [Y, ∫r dY, ∫r² dY,
    /// ∫dY/(r − r₊), ∫dY/(r − r₋)] (GL App. B, case 2), zeros otherwise.
    pub(super) fn closed_integrals(&self, y: f64) -> [f64; 5] {
        let Radial::Real { par, kk, .. } = &self.radial else {
            return [y, 0.0, 0.0, 0.0, 0.0];
        };
        let jf = if y == self.y0 && self.jac0.is_some() {
            self.jac0.unwrap()
        } else {
            elliptic::jacobi(y, par, *kk)
        };
        self.closed_integrals_with(y, &jf)
    }

    pub(super) fn closed_integrals_with(&self, y: f64, jf: &elliptic::Jacobi) -> [f64; 5] {
        let Radial::Real { r, n, par, .. } = &self.radial else {
            return [y, 0.0, 0.0, 0.0, 0.0];
        };
        let (r3, r4) = (r[2], r[3]);
        let r43 = r4 - r3;
        let am = jf.am;
        let n = *n;
        let m = par.m;
        // |Y| < K here (r < ∞): no whole turns.
        let red = elliptic::Reduced::new(&am, par);
        let pi_n = red.pi(n, 1.0 - n);
        let e = red.f() - m * red.d();
        // ∫dY/(1 − n sn²)² (Byrd & Friedman 336.02; re-derived in docs/physics.md).
        let q = 1.0 - n * jf.sn * jf.sn;
        let v2 = (n * e + (m - n) * y + (2.0 * n * m + 2.0 * n - n * n - 3.0 * m) * pi_n
            - n * n * jf.sn * jf.cn * jf.dn / q)
            / (2.0 * (n - 1.0) * (m - n));
        let g1 = r3 * y + r43 * pi_n;
        let g2 = r3 * r3 * y + 2.0 * r3 * r43 * pi_n + r43 * r43 * v2;
        let pole = |rc: f64| pole_integral(&red, y, n, r3, r4, rc);
        // At a = 0 the pole at r₋ = 0 carries no weight (A₋ = B₋ = 0).
        let g_minus = if self.spin == 0.0 {
            0.0
        } else {
            pole(self.r_minus)
        };
        [y, g1, g2, pole(self.r_plus), g_minus]
    }

    /// [∫ds/sin²θ · ω, ∫cos²θ ds · ω/u₊] antiderivatives at amplitude ψ (GL §III):
    /// Π(u₊; ψ|m_θ) and D(ψ|m_θ).
    pub(super) fn angular_integrals(&self, am: &Amplitude) -> [f64; 2] {
        let red = elliptic::Reduced::new(am, &self.apar);
        let t2 = 2.0 * am.turns;
        let (mut pi, mut d) = (red.pi(self.u_plus, self.one_minus_u), red.d());
        if t2 != 0.0 {
            pi += t2 * self.complete_pi();
            d += t2 * *self.ad.get_or_init(|| self.apar.d());
        }
        [pi, d]
    }

    /// Π(u₊; ψ|m_θ) alone.
    pub(super) fn angular_pi(&self, am: &Amplitude) -> f64 {
        let red = elliptic::Reduced::new(am, &self.apar);
        let pi = red.pi(self.u_plus, self.one_minus_u);
        if am.turns != 0.0 {
            pi + 2.0 * am.turns * self.complete_pi()
        } else {
            pi
        }
    }

    pub(super) fn complete_pi(&self) -> f64 {
        *self
            .api
            .get_or_init(|| self.apar.pi(self.u_plus, self.one_minus_u))
    }

    /// The radial antiderivatives at the launch (computed when first needed).
    pub(super) fn g0(&self) -> &[f64; 5] {
        self.g0.get_or_init(|| self.closed_integrals(self.y0))
    }

    /// D(ψ₀|m_θ) at the launch.
    pub(super) fn ang0_d(&self) -> f64 {
        *self.ang0_d.get_or_init(|| {
            let d = elliptic::Reduced::new(&self.amp0, &self.apar).d();
            if self.amp0.turns != 0.0 {
                d + 2.0 * self.amp0.turns * *self.ad.get_or_init(|| self.apar.d())
            } else {
                d
            }
        })
    }

    /// [∫dY/(r − r₊), ∫dY/(r − r₋)] at phase Y (cases 1, 2), or at infinity.
    pub(super) fn pole_integrals(&self, y: Option<f64>) -> [f64; 2] {
        self.pole_integrals_with(y, None)
    }

    /// [`Self::pole_integrals`] with the radial Jacobi functions at Y, where the caller
    /// has them already.
    fn pole_integrals_with(&self, y: Option<f64>, jf: Option<&elliptic::Jacobi>) -> [f64; 2] {
        let Radial::Real { r, n, par, kk } = &self.radial else {
            return [0.0; 2];
        };
        let (r1, r3, r4) = (r[0], r[2], r[3]);
        let (r41, r43) = (r4 - r1, r4 - r3);
        let (red, y) = match (y, self.red_r0, self.red_inf) {
            (Some(y), Some(red), _) if y == self.y0 => (red, y),
            (Some(y), _, _) => {
                let am = match jf {
                    Some(jf) => jf.am,
                    None => elliptic::jacobi(y, par, *kk).am,
                };
                (elliptic::Reduced::new(&am, par), y)
            }
            (None, _, Some(red)) => (red, red.f()),
            (None, _, None) => {
                let am = Amplitude {
                    turns: 0.0,
                    sin: ((r3 - r1) / r41).sqrt(),
                    cos: (r43 / r41).sqrt(),
                };
                let red = elliptic::Reduced::new(&am, par);
                (red, red.f())
            }
        };
        let pole = |rc: f64| pole_integral(&red, y, *n, r3, r4, rc);
        [pole(self.r_plus), pole(self.r_minus)]
    }

    /// (cos θ, sin θ, Δφ_θ) at Mino time s, with Δφ_θ = −λ∫ds/sin²θ from the launch.
    pub(super) fn angles(&self, s: f64) -> (f64, f64, f64) {
        let xt = self.x0 + self.omega * s;
        let jf = elliptic::jacobi(xt, &self.apar, self.ak);
        let ct = self.u_plus.sqrt() * jf.sn;
        let st = (self.one_minus_u + self.u_plus * jf.cn * jf.cn).sqrt();
        let dphi = if self.lambda != 0.0 {
            -self.lambda * (self.angular_pi(&jf.am) - self.ang0_pi) / self.omega
        } else {
            0.0
        };
        (ct, st, dphi)
    }

    /// −∫ a(2Mr − aλ)/Δ ds from the launch to Mino time s (radius r there).
    pub(super) fn phi_radial(&self, s: f64, r: f64) -> f64 {
        self.phi_radial_with(s, r, None)
    }

    /// [`Self::phi_radial`] with the radial Jacobi functions at s, where the caller has
    /// them already (cases 1, 2).
    fn phi_radial_with(&self, s: f64, r: f64, jf: Option<&elliptic::Jacobi>) -> f64 {
        let (bp, bm) = self.pole_weights_phi();
        match self.radial {
            _ if self.spin == 0.0 => 0.0,
            Radial::Real { .. } => {
                let y = self.y0 + self.c * s;
                let g = self.pole_integrals_with((!r.is_infinite()).then_some(y), jf);
                let g0 = match self.g0.get() {
                    Some(g0) => [g0[3], g0[4]],
                    None => self.pole_integrals(Some(self.y0)),
                };
                -(bp * (g[0] - g0[0]) + bm * (g[1] - g0[1])) / self.c
            }
            _ => {
                // Quadrature in u = 1/r (the integrand ~ u at infinity).
                let f = |u: f64| {
                    let rr = 1.0 / u;
                    let sq = self.rpot(rr).max(0.0).sqrt();
                    let v = (bp / (rr - self.r_plus) + bm / (rr - self.r_minus)) / sq / (u * u);
                    [v, 0.0, 0.0]
                };
                let (u0, u1) = (1.0 / self.r0, if r.is_infinite() { 0.0 } else { 1.0 / r });
                // ds = dr/|dr/ds| along a monotone r: ∫ f dr/√R, with dr = −du/u².
                let val = gauss_kronrod(&f, u1.min(u0), u1.max(u0), 1e-14, 16)[0];
                -val
            }
        }
    }

    /// R(r) for unit energy.
    pub fn rpot(&self, r: f64) -> f64 {
        let (a, l, e) = (self.spin, self.lambda, self.eta);
        let a_ = a * a - e - l * l;
        let b_ = 2.0 * self.mass * (e + (l - a).powi(2));
        ((r * r + a_) * r + b_) * r - a * a * e
    }

    /// Residues B± of a(2Mr − aλ)/Δ at r±.
    pub(super) fn pole_weights_phi(&self) -> (f64, f64) {
        let (a, m, l) = (self.spin, self.mass, self.lambda);
        let d = self.r_plus - self.r_minus;
        (
            a * (2.0 * m * self.r_plus - a * l) / d,
            -a * (2.0 * m * self.r_minus - a * l) / d,
        )
    }

    /// Residues A± of the pole part of (r² + a²)(r² + a² − aλ)/Δ: its non-polar part is
    /// r² + 2Mr + 4M² + a² − aλ.
    pub(super) fn pole_weights_t(&self) -> (f64, f64) {
        let (a, m, l) = (self.spin, self.mass, self.lambda);
        let d = self.r_plus - self.r_minus;
        let lin = |r: f64| 2.0 * m * (4.0 * m * m - a * l) * r - 4.0 * m * m * a * a;
        (lin(self.r_plus) / d, -lin(self.r_minus) / d)
    }

    /// ∫a/Δ dr (the KS − BL azimuth), 0 at infinity.
    pub(super) fn a_offset(&self, r: f64) -> f64 {
        if self.spin == 0.0 {
            return 0.0;
        }
        let d = self.r_plus - self.r_minus;
        self.spin / d * ((r - self.r_plus) / (r - self.r_minus)).ln()
    }

    /// ∫2Mr/Δ dr (the KS − BL time), up to a constant.
    pub(super) fn t_offset(&self, r: f64) -> f64 {
        let d = self.r_plus - self.r_minus;
        let lp = (r - self.r_plus).ln();
        let lm = if self.r_minus > 0.0 {
            (r - self.r_minus).ln()
        } else {
            0.0
        };
        2.0 * self.mass / d * (self.r_plus * lp - self.r_minus * lm)
    }

    /// r and dr/ds at Mino time s, the polar Jacobi functions there and (cos θ, sin θ):
    /// cos θ = √u₊ sn(X_θ), sin θ = √(1 − u₊ sn²) (GL §III); last, the radial Jacobi
    /// functions (of Y) there.
    pub(super) fn radius_and_polar(
        &self,
        s: f64,
    ) -> (f64, f64, elliptic::Jacobi, f64, f64, elliptic::Jacobi) {
        let (r, dr, radial) = self.radius_with_jacobi(s);
        let xt = self.x0 + self.omega * s;
        let jf = elliptic::jacobi(xt, &self.apar, self.ak);
        let (ct, st, _, _) = self.polar_from([jf.sn, jf.cn, jf.dn]);
        (r, dr, jf, ct, st, radial)
    }

    /// The point of the ray at Mino time s ∈ [0, mino_end).
    pub fn point(&self, s: f64) -> Point {
        self.point_from(s, None).0
    }

    /// [`Self::point`], reusing the radial parts already known at an earlier point
    /// (cases 3, 4 then integrate only the increment); returns them at s too.
    pub fn point_from(&self, s: f64, base: Option<RadialBase>) -> (Point, RadialBase) {
        let (p, b, _, _) = self.point_with_phases(s, base);
        (p, b)
    }

    /// [`Self::point_from`] with [sn, cn, dn] of the radial and the polar phase at s.
    pub(super) fn point_with_phases(
        &self,
        s: f64,
        base: Option<RadialBase>,
    ) -> (Point, RadialBase, [f64; 3], [f64; 3]) {
        let (r, dr, jf, ct, st, jr) = self.radius_and_polar(s);
        let ang = self.angular_integrals(&jf.am);
        let a2 = self.spin * self.spin;
        let int_inv_sin2 = (ang[0] - self.ang0_pi) / self.omega;
        let int_cos2 = self.u_plus * (ang[1] - self.ang0_d()) / self.omega;
        let (phi_r, t_r, aff_r) = self.radial_parts(s, r, base);
        let phi_bl = -(phi_r + self.lambda * int_inv_sin2);
        // t: the constant a² − aλ moved into 4M² + a² cos²θ (see pole_weights_t).
        let t_bl = -(t_r + a2 * int_cos2);
        let phi = self.phi0 - self.a_offset(self.r0) + phi_bl + self.a_offset(r);
        let t = self.t0 - self.t_offset(self.r0) + t_bl + self.t_offset(r);
        let affine = (aff_r + a2 * int_cos2) / self.energy;
        // dθ/ds = −(dc/ds)/sin θ, dc/ds = √u₊ ω cn dn.
        let dtheta = -self.u_plus.sqrt() * self.omega * jf.cn * jf.dn / st;
        (
            Point {
                r,
                theta: ct.clamp(-1.0, 1.0).acos(),
                phi,
                t,
                affine,
                dr,
                dtheta,
                cos_theta: ct,
                sin_theta: st,
            },
            RadialBase {
                r,
                parts: [phi_r, t_r, aff_r],
            },
            [jr.sn, jr.cn, jr.dn],
            [jf.sn, jf.cn, jf.dn],
        )
    }

    /// The point at Mino time s without t and the affine parameter (left at the launch's
    /// t and 0): position and momentum only, at a third of the cost (no E, D or Π(n)).
    pub fn point_positional(&self, s: f64) -> Point {
        self.point_positional_with_phases(s, None).0
    }

    /// [`Self::point_positional`] reusing the radial quadrature of cases 3, 4 from an
    /// earlier point (see [`Self::point_from`]), with [sn, cn, dn] of the radial and the
    /// polar phase at s.
    pub(super) fn point_positional_with_phases(
        &self,
        s: f64,
        base: Option<RadialBase>,
    ) -> (Point, Option<RadialBase>, [f64; 3], [f64; 3]) {
        let (mut point, jf, jf_radial) = self.point_at_launch_azimuth(s);
        let dphi_theta = if self.lambda != 0.0 {
            -self.lambda * (self.angular_pi(&jf.am) - self.ang0_pi) / self.omega
        } else {
            0.0
        };
        let (phi_r, new_base) = match self.radial {
            Radial::Real { .. } => (self.phi_radial_with(s, point.r, Some(&jf_radial)), None),
            _ => {
                let parts = self.radial_parts(s, point.r, base);
                (
                    -parts.0,
                    Some(RadialBase {
                        r: point.r,
                        parts: [parts.0, parts.1, parts.2],
                    }),
                )
            }
        };
        point.phi =
            self.phi0 - self.a_offset(self.r0) + phi_r + dphi_theta + self.a_offset(point.r);
        (
            point,
            new_base,
            [jf_radial.sn, jf_radial.cn, jf_radial.dn],
            [jf.sn, jf.cn, jf.dn],
        )
    }

    /// The point at Mino time s with φ̃ and t left at the launch's and the affine
    /// parameter at 0 (r, θ and their rates only: two Jacobi functions, no elliptic
    /// integral), with the Jacobi functions of the polar and the radial phase there.
    pub(super) fn point_at_launch_azimuth(
        &self,
        s: f64,
    ) -> (Point, elliptic::Jacobi, elliptic::Jacobi) {
        let (r, dr, jf, ct, st, jf_radial) = self.radius_and_polar(s);
        let point = Point {
            r,
            theta: ct.clamp(-1.0, 1.0).acos(),
            phi: self.phi0,
            t: self.t0,
            affine: 0.0,
            dr,
            dtheta: -self.u_plus.sqrt() * self.omega * jf.cn * jf.dn / st,
            cos_theta: ct,
            sin_theta: st,
        };
        (point, jf, jf_radial)
    }

    /// The ray's point at the equatorial crossing of Mino time `s` (one of
    /// [`Self::crossing_minos`]) turned about the axis to φ̃ = 0: its r, dr/ds and
    /// dθ/ds = −√u₊ ω cn(2jK) dn(2jK) = −√u₊ ω (−1)^j on the plane, t left at the launch's.
    /// For observers whose response is the same at every azimuth (a thin disk), at the
    /// cost of one Jacobi evaluation: no Π and no radial azimuth integral.
    pub fn crossing_point_at_zero_azimuth(&self, s: f64) -> Point {
        let (r, dr) = self.radius(s);
        let j = ((self.x0 + self.omega * s) / (2.0 * self.ak)).round();
        let cn = if (j as i64) % 2 == 0 { 1.0 } else { -1.0 };
        Point {
            r,
            theta: std::f64::consts::FRAC_PI_2,
            phi: 0.0,
            t: self.t0,
            affine: 0.0,
            dr,
            dtheta: -self.u_plus.sqrt() * self.omega * cn,
            cos_theta: 0.0,
            sin_theta: 1.0,
        }
    }

    /// Radial parts from the launch: (∫a(2Mr − aλ)/Δ ds, ∫[(r² + a²)(r² + a² − aλ)/Δ − a² + aλ] ds, ∫r² ds).
    pub(super) fn radial_parts(&self, s: f64, r: f64, base: Option<RadialBase>) -> (f64, f64, f64) {
        let (bp, bm) = self.pole_weights_phi();
        let (ap, am) = self.pole_weights_t();
        let m = self.mass;
        match self.radial {
            Radial::Real { .. } => {
                let g = self.closed_integrals(self.y0 + self.c * s);
                let g0 = self.g0();
                let d: [f64; 5] = std::array::from_fn(|i| (g[i] - g0[i]) / self.c);
                let phi = bp * d[3] + bm * d[4];
                let t = d[2] + 2.0 * m * d[1] + 4.0 * m * m * d[0] + ap * d[3] + am * d[4];
                (phi, t, d[2])
            }
            _ => {
                // Quadrature in ρ = ln r along the monotone r.
                let f = |rho: f64| {
                    let rr = rho.exp();
                    let sq = self.rpot(rr).max(0.0).sqrt();
                    let w = rr / sq;
                    let (ip, im) = (1.0 / (rr - self.r_plus), 1.0 / (rr - self.r_minus));
                    [
                        (bp * ip + bm * im) * w,
                        (rr * rr + 2.0 * m * rr + 4.0 * m * m + ap * ip + am * im) * w,
                        rr * rr * w,
                    ]
                };
                let b = base.unwrap_or(RadialBase {
                    r: self.r0,
                    parts: [0.0; 3],
                });
                let (l0, l1) = (b.r.ln(), r.ln());
                let v = gauss_kronrod(&f, l1.min(l0), l1.max(l0), 1e-13, 16);
                (b.parts[0] + v[0], b.parts[1] + v[1], b.parts[2] + v[2])
            }
        }
    }

    /// Every crossing of the equatorial plane at Mino time in (0, mino_end) (sn(X_θ) = 0 at X_θ = 2jK).
    pub fn crossings(&self) -> Vec<Crossing> {
        self.crossing_minos()
            .into_iter()
            .map(|s| Crossing {
                mino: s,
                radius: self.radius(s).0,
            })
            .collect()
    }

    /// The Mino times of [`Self::crossings`] alone.
    pub fn crossing_minos(&self) -> Vec<f64> {
        let mut out = Vec::new();
        let period = 2.0 * self.ak;
        let mut j = (self.x0 / period).floor() + 1.0;
        loop {
            let s = (j * period - self.x0) / self.omega;
            if !(s < self.mino_end) {
                break;
            }
            if s > 0.0 {
                out.push(s);
            }
            j += 1.0;
            if out.len() > 10_000 {
                break;
            }
        }
        out
    }

    /// The Kerr–Schild Cartesian state (position, backward covariant momentum) at a point.
    pub fn state(&self, kn: &KerrNewman, p: &Point) -> RayState {
        let e = self.energy;
        let delta = kn.delta(p.r);
        let k_bl = [e, e * p.dr / delta, e * p.dtheta, -e * self.lambda];
        let (sp, cp) = p.phi.sin_cos();
        let k = kn.covariant_ks_from_bl(p.r, (p.sin_theta, p.cos_theta), (sp, cp), &k_bl);
        let a = self.spin;
        let pos: Vec4 = [
            p.t,
            (p.r * cp - a * sp) * p.sin_theta,
            (p.r * sp + a * cp) * p.sin_theta,
            p.r * p.cos_theta,
        ];
        RayState {
            pos,
            p: k,
            sheet: 1.0,
        }
    }
}

/// F(ψ(r)|k) of cases 1, 2: sin²ψ = r₃₁(r − r₄)/(r₄₁(r − r₃)), cos²ψ = r₄₃(r − r₁)/(r₄₁(r − r₃)).
pub(super) fn real_phase(r: &[f64; 4], par: &Parameter, x: f64) -> f64 {
    real_phase_amplitude(r, par, x).0
}

/// The amplitude ψ(r) of cases 1, 2 and its reduced integrals.
pub(super) fn real_amplitude(
    r: &[f64; 4],
    par: &Parameter,
    x: f64,
) -> (Amplitude, elliptic::Reduced) {
    let am = real_phase_amplitude_only(r, x);
    (am, elliptic::Reduced::new(&am, par))
}

pub(super) fn real_phase_amplitude_only(r: &[f64; 4], x: f64) -> Amplitude {
    let [r1, _, r3, r4] = *r;
    let (s2, c2) = if x.is_infinite() {
        ((r3 - r1) / (r4 - r1), (r4 - r3) / (r4 - r1))
    } else {
        let den = (r4 - r1) * (x - r3);
        ((r3 - r1) * (x - r4) / den, (r4 - r3) * (x - r1) / den)
    };
    Amplitude {
        turns: 0.0,
        sin: s2.max(0.0).sqrt(),
        cos: c2.max(0.0).sqrt(),
    }
}

/// [`real_phase`] and its amplitude ψ(r).
pub(super) fn real_phase_amplitude(r: &[f64; 4], par: &Parameter, x: f64) -> (f64, Amplitude) {
    let am = real_phase_amplitude_only(r, x);
    (elliptic::f(&am, par), am)
}

/// Phase X(r) of cases 3, 4 (increasing with r).
pub(super) fn radial_phase(radial: &Radial, x: f64) -> f64 {
    match radial {
        Radial::Two {
            r1, r2, a, b, par, ..
        } => {
            // cn X = x₃ = (A(r − r₁) − B(r − r₂))/(A(r − r₁) + B(r − r₂)), sn X ≥ 0.
            let (cn, sn) = if x.is_infinite() {
                ((a - b) / (a + b), 2.0 * (a * b).sqrt() / (a + b))
            } else {
                let (u, v) = (a * (x - r1), b * (x - r2));
                ((u - v) / (u + v), 2.0 * (u * v).max(0.0).sqrt() / (u + v))
            };
            elliptic::f(&Amplitude::from_sin_cos(sn, cn), par)
        }
        Radial::NoReal {
            z, a1, psi0, par, ..
        } => {
            let psi = if x.is_infinite() {
                std::f64::consts::FRAC_PI_2 + psi0
            } else {
                ((x + z) / a1).atan() + psi0
            };
            elliptic::f(&Amplitude::from_angle(psi), par)
        }
        Radial::Real { .. } => unreachable!("real roots use real_phase"),
    }
}

/// ∫dY/(r − r_c) of cases 1, 2 at amplitude `red` and phase `y` (the horizon poles of φ
/// and t, r_c = r±): Y/(r₃ − r_c) − r₄₃/((r₄ − r_c)(r₃ − r_c)) Π(n_c), n_c =
/// n(r₃ − r_c)/(r₄ − r_c), with 1 − n_c = (r₄ − r_c − n(r₃ − r_c))/(r₄ − r_c) formed
/// without cancellation; 0 where r₃ = r_c (the pole carries no weight there).
fn pole_integral(red: &elliptic::Reduced, y: f64, n: f64, r3: f64, r4: f64, rc: f64) -> f64 {
    if (r3 - rc).abs() < 1e-300 {
        return 0.0;
    }
    let r43 = r4 - r3;
    let nc = n * (r3 - rc) / (r4 - rc);
    let one_minus = (r4 - rc - n * (r3 - rc)) / (r4 - rc);
    y / (r3 - rc) - r43 / ((r4 - rc) * (r3 - rc)) * red.pi(nc, one_minus)
}
