//! A user-defined spacetime: the covariant metric components g_μν are typed
//! as text expressions (see [`crate::expr`] for the language) in spherical
//! (t, r, θ, φ) or Cartesian (t, x, y, z) coordinates.
//!
//! Whatever chart the user writes in, [`CustomMetric`] always answers in the
//! Cartesian chart (t, x, y, z), so the geodesic integrator never meets the
//! coordinate singularity of the polar axis. Values and *exact* first
//! derivatives come from one pass of forward-mode automatic differentiation
//! with four derivative directions (`DualSVec64<4>`) through the compiled
//! expression tape and, for spherical input, through the analytic Jacobian of
//! the chart change; there are no finite differences.
//!
//! For spherical input, `g_cart = Jᵀ g_sph J` with
//! `J = ∂(t, r, θ, φ)/∂(t, x, y, z)`. The product is finite near the axis for
//! a regular metric (`g_φφ ∝ ρ²` cancels the `1/ρ²` of `∂φ/∂x`), but
//! individual terms are not, so points closer than [`AXIS_NUDGE`]·max(r, 1)
//! to the z axis are moved out radially (along +x when exactly on it) to that
//! distance before evaluation. The results are then those of a point at most
//! 10⁻⁸·max(r, 1) away.
//!
//! In the southern hemisphere θ is close to π, where an `f64` angle is only
//! known to ~2·10⁻¹⁶ absolute; the user's `sin(theta)` would then disagree
//! with the Jacobian's ρ/r by a relative ~10⁻¹⁶·r/ρ, which `1/ρ²` amplifies
//! into O(1) derivative errors next to the axis. There the point is moved by
//! about one ulp of r to where θ is exactly representable, which makes the
//! two consistent. With both measures the metric is accurate to rounding
//! everywhere, and its derivatives to ~10⁻¹⁶·r/ρ absolute (the unavoidable
//! cancellation between Jacobian terms of size 1/ρ), i.e. ~10⁻⁸ on the axis.
//!
//! Four derivative directions at once (`DualSVec64<4>`) measured about twice
//! as fast as four passes with `Dual64`.

use crate::expr::{write_caret_report, Context, Expr, ExprError, Tape};
use crate::linalg;
use num_dual::{DualNum, DualSVec64};
use std::fmt;

/// Relative distance from the z axis below which spherical-chart input is
/// evaluated at a slightly displaced point (see the module docs).
pub const AXIS_NUDGE: f64 = 1e-8;

/// The chart the user's expressions are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CustomCoordinates {
    /// (t, r, theta, phi), with theta the polar angle from +z.
    Spherical,
    /// (t, x, y, z).
    Cartesian,
}

impl CustomCoordinates {
    /// Coordinate names in index order, as usable in expressions and keys.
    pub fn names(&self) -> [&'static str; 4] {
        match self {
            CustomCoordinates::Spherical => ["t", "r", "theta", "phi"],
            CustomCoordinates::Cartesian => ["t", "x", "y", "z"],
        }
    }

    /// All canonical component keys (`a_b` with index a ≤ b).
    fn allowed_keys(&self) -> Vec<String> {
        let n = self.names();
        let mut keys = Vec::new();
        for a in 0..4 {
            for b in a..4 {
                keys.push(format!("{}_{}", n[a], n[b]));
            }
        }
        keys
    }
}

/// The user's description of a metric.
#[derive(Debug, Clone, PartialEq)]
pub struct CustomMetricSpec {
    /// The chart the expressions are written in.
    pub coordinates: CustomCoordinates,
    /// component key → expression. Keys are two coordinate names joined by '_':
    /// spherical: t, r, theta, phi (e.g. "t_t", "r_r", "theta_theta", "phi_phi", "t_phi");
    /// cartesian: t, x, y, z (e.g. "t_t", "x_x", "x_y"). Order within a key is free
    /// ("phi_t" == "t_phi"); the same component given twice is an error; missing components are 0.
    pub components: Vec<(String, String)>,
    /// named parameters usable in the expressions (e.g. ("M", 1.0))
    pub parameters: Vec<(String, f64)>,
}

/// Why a [`CustomMetricSpec`] was rejected.
#[derive(Debug, Clone, PartialEq)]
pub struct CustomMetricError {
    /// The component key concerned, as the user wrote it; empty for errors in
    /// the parameter list.
    pub component: String,
    /// The expression (or, for parameter errors, the parameter name).
    pub expression: String,
    /// 0-based character position in `expression`, when the error has one.
    pub position: Option<usize>,
    /// Human-readable description.
    pub message: String,
}

impl CustomMetricError {
    fn from_expr(component: &str, e: ExprError) -> Self {
        CustomMetricError {
            component: component.to_owned(),
            expression: e.expression,
            position: e.position,
            message: e.message,
        }
    }
}

impl fmt::Display for CustomMetricError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.component.is_empty() {
            writeln!(f, "in the metric parameters:")?;
        } else {
            writeln!(f, "in metric component `{}`:", self.component)?;
        }
        write_caret_report(f, &self.expression, self.position, &self.message, "  ")
    }
}

impl std::error::Error for CustomMetricError {}

/// A compiled user-defined metric. Cheap to clone; evaluation is `&self` and
/// thread-safe.
#[derive(Clone, Debug)]
pub struct CustomMetric {
    coordinates: CustomCoordinates,
    /// One output per given component, in the order of `slots`.
    tape: Tape,
    /// Chart indices (a ≤ b) of each tape output.
    slots: Vec<(usize, usize)>,
    stationary: bool,
}

/// A 4×4 symmetric matrix of optional entries: `None` is a known zero, which
/// lets the chart change skip work for sparse (e.g. diagonal) metrics.
type Sparse<D> = [[Option<D>; 4]; 4];

fn madd<D: DualNum<Primitive = f64> + Copy>(
    acc: Option<D>,
    a: Option<D>,
    b: Option<D>,
) -> Option<D> {
    match (a, b) {
        (Some(a), Some(b)) => Some(match acc {
            Some(c) => c + a * b,
            None => a * b,
        }),
        _ => acc,
    }
}

impl CustomMetric {
    /// Parses and validates `spec`.
    ///
    /// Errors name the offending component: unknown coordinate names in a key
    /// (the message lists the allowed keys), a component given twice, a bad
    /// parameter name, or an expression that does not parse.
    pub fn new(spec: &CustomMetricSpec) -> Result<CustomMetric, CustomMetricError> {
        let names = spec.coordinates.names();
        let ctx = Context::new(&names, &spec.parameters)
            .map_err(|e| CustomMetricError::from_expr("", e))?;

        let mut exprs: Vec<Expr> = Vec::new();
        let mut slots: Vec<(usize, usize)> = Vec::new();
        let mut keys: Vec<&str> = Vec::new();
        for (key, source) in &spec.components {
            let (a, b) = parse_key(key, &names).ok_or_else(|| CustomMetricError {
                component: key.clone(),
                expression: source.clone(),
                position: None,
                message: format!(
                    "unknown component key `{key}`; allowed keys are {} \
                     (the two names may come in either order)",
                    spec.coordinates.allowed_keys().join(", ")
                ),
            })?;
            if let Some(i) = slots.iter().position(|&s| s == (a, b)) {
                return Err(CustomMetricError {
                    component: key.clone(),
                    expression: source.clone(),
                    position: None,
                    message: format!("component `{key}` is given twice (also as `{}`)", keys[i]),
                });
            }
            let expr =
                Expr::parse(source, &ctx).map_err(|e| CustomMetricError::from_expr(key, e))?;
            exprs.push(expr);
            slots.push((a, b));
            keys.push(key);
        }
        let tape = Tape::compile(&exprs.iter().collect::<Vec<_>>());
        let stationary = (0..tape.n_outputs()).all(|k| !tape.depends_on(k, 0));
        Ok(CustomMetric {
            coordinates: spec.coordinates,
            tape,
            slots,
            stationary,
        })
    }

    /// The chart the expressions were written in.
    pub fn coordinates(&self) -> &CustomCoordinates {
        &self.coordinates
    }

    /// True when no expression depends on t.
    pub fn is_stationary(&self) -> bool {
        self.stationary
    }

    /// Covariant metric g_μν in the Cartesian chart (t, x, y, z), geometric
    /// units.
    pub fn g_cov(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let (p, theta0) = self.prepare(x);
        let g = self.cartesian_metric(p, theta0);
        let mut out = [[0.0; 4]; 4];
        for (row, grow) in out.iter_mut().zip(&g) {
            for (o, v) in row.iter_mut().zip(grow) {
                *o = v.unwrap_or(0.0);
            }
        }
        out
    }

    /// Inverse metric g^{μν} and its exact partial derivatives ∂_α g^{μν},
    /// indexed `[α][μ][ν]`, α over (t, x, y, z).
    ///
    /// A singular metric gives non-finite entries (it does not panic).
    pub fn g_con_with_gradient(&self, x: &[f64; 4]) -> ([[f64; 4]; 4], [[[f64; 4]; 4]; 4]) {
        let (p, theta0) = self.prepare(x);
        let seeded: [DualSVec64<4>; 4] =
            std::array::from_fn(|i| DualSVec64::<4>::from_re(p[i]).derivative(i));
        let g = self.cartesian_metric(seeded, theta0);

        let mut cov = [[0.0; 4]; 4];
        let mut dcov = [[[0.0; 4]; 4]; 4];
        for mu in 0..4 {
            for nu in 0..4 {
                let Some(d) = g[mu][nu] else { continue };
                cov[mu][nu] = d.re;
                if let Some(eps) = d.eps.0 {
                    for (alpha, dc) in dcov.iter_mut().enumerate() {
                        dc[mu][nu] = eps[alpha];
                    }
                }
            }
        }

        let con = linalg::invert_unguarded(&cov);
        // ∂g^{μν} = −g^{μκ} (∂g_κλ) g^{λν}
        let mut dcon = [[[0.0; 4]; 4]; 4];
        for (dn, dc) in dcon.iter_mut().zip(&dcov) {
            let t = linalg::mat_mul(&con, dc);
            let t = linalg::mat_mul(&t, &con);
            for (row, trow) in dn.iter_mut().zip(&t) {
                for (o, v) in row.iter_mut().zip(trow) {
                    *o = -v;
                }
            }
        }
        (con, dcon)
    }

    /// Prepares an evaluation point: for spherical input, moves points off
    /// the z axis and, in the southern hemisphere, snaps θ (see the module
    /// docs). Returns the point and the pinned value of θ, if any.
    fn prepare(&self, x: &[f64; 4]) -> ([f64; 4], Option<f64>) {
        if self.coordinates == CustomCoordinates::Cartesian {
            return (*x, None);
        }
        let [t, mut px, mut py, pz] = *x;
        // (Plain square roots: `hypot` costs ~10% of an evaluation and the
        // coordinates of a ray tracer are nowhere near overflow.)
        let rho = (px * px + py * py).sqrt();
        let r = (rho * rho + pz * pz).sqrt();
        if !r.is_finite() {
            return (*x, None);
        }
        let min_rho = AXIS_NUDGE * r.max(1.0);
        if rho < min_rho {
            if rho > 0.0 {
                let s = min_rho / rho;
                px *= s;
                py *= s;
            } else {
                px = min_rho;
                py = 0.0;
            }
        }
        if pz >= 0.0 {
            return ([t, px, py, pz], None);
        }
        // Southern hemisphere: θ near π carries an absolute rounding error
        // that `1/ρ²` in the Jacobian would amplify. Move the point (by about
        // one ulp of r) to where θ is exactly the representable `t0`, so that
        // the user's sin(θ) and the Jacobian's ρ agree to rounding.
        let rho = (px * px + py * py).sqrt();
        let r = (rho * rho + pz * pz).sqrt();
        let t0 = rho.atan2(pz);
        let (s, c) = t0.sin_cos();
        let k = r * s / rho;
        ([t, px * k, py * k, r * c], Some(t0))
    }

    /// g_μν in the Cartesian chart, on any number type, as a sparse matrix.
    /// `theta0` pins the real part of θ (see [`Self::prepare`]).
    fn cartesian_metric<D: DualNum<Primitive = f64> + Copy>(
        &self,
        p: [D; 4],
        theta0: Option<f64>,
    ) -> Sparse<D> {
        match self.coordinates {
            CustomCoordinates::Cartesian => self.chart_metric(p),
            CustomCoordinates::Spherical => {
                let [t, x, y, z] = p;
                let rho2 = x * x + y * y;
                let rho = rho2.sqrt();
                let r2 = rho2 + z * z;
                let r = r2.sqrt();
                let theta = match theta0 {
                    Some(t0) => crate::expr::atan2_with_value(rho, z, t0),
                    None => crate::expr::atan2(rho, z),
                };
                let phi = crate::expr::atan2(y, x);
                let g = self.chart_metric([t, r, theta, phi]);

                // J[a][i] = ∂(t, r, θ, φ)_a / ∂(t, x, y, z)_i, written out
                // analytically; evaluating it on the duals makes the
                // derivatives of the transformed metric exact too.
                let rr = r.recip();
                let r2rho = (r2 * rho).recip();
                let rho2i = rho2.recip();
                let jac: [[Option<D>; 4]; 4] = [
                    [Some(D::from(1.0)), None, None, None],
                    [None, Some(x * rr), Some(y * rr), Some(z * rr)],
                    [
                        None,
                        Some(x * z * r2rho),
                        Some(y * z * r2rho),
                        Some(-rho / r2),
                    ],
                    [None, Some(-y * rho2i), Some(x * rho2i), None],
                ];
                transform(&g, &jac)
            }
        }
    }

    /// g_ab in the user's chart at chart coordinates `q`.
    fn chart_metric<D: DualNum<Primitive = f64> + Copy>(&self, q: [D; 4]) -> Sparse<D> {
        // At most 10 independent components, so no heap buffer is needed.
        let mut values = [D::from(0.0); 10];
        self.tape.eval_into(&q, &mut values);
        let mut g: Sparse<D> = [[None; 4]; 4];
        for (&(a, b), &v) in self.slots.iter().zip(&values) {
            g[a][b] = Some(v);
            g[b][a] = Some(v);
        }
        g
    }
}

/// `Jᵀ g J` for symmetric `g`, skipping known zeros.
fn transform<D: DualNum<Primitive = f64> + Copy>(g: &Sparse<D>, jac: &Sparse<D>) -> Sparse<D> {
    // m[a][j] = Σ_b g[a][b] J[b][j]
    let mut m: Sparse<D> = [[None; 4]; 4];
    for a in 0..4 {
        for j in 0..4 {
            for b in 0..4 {
                m[a][j] = madd(m[a][j], g[a][b], jac[b][j]);
            }
        }
    }
    // out[i][j] = Σ_a J[a][i] m[a][j], upper triangle then mirrored.
    let mut out: Sparse<D> = [[None; 4]; 4];
    for i in 0..4 {
        for j in i..4 {
            let mut acc = None;
            for a in 0..4 {
                acc = madd(acc, jac[a][i], m[a][j]);
            }
            out[i][j] = acc;
            out[j][i] = acc;
        }
    }
    out
}

/// Splits a key such as `t_phi` into chart indices (a ≤ b).
fn parse_key(key: &str, names: &[&str; 4]) -> Option<(usize, usize)> {
    let (l, r) = key.trim().split_once('_')?;
    let a = names.iter().position(|n| *n == l.trim())?;
    let b = names.iter().position(|n| *n == r.trim())?;
    Some((a.min(b), a.max(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct XorShift(u64);
    impl XorShift {
        fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next_f64()
        }
    }

    fn spec(
        coordinates: CustomCoordinates,
        components: &[(&str, &str)],
        parameters: &[(&str, f64)],
    ) -> CustomMetricSpec {
        CustomMetricSpec {
            coordinates,
            components: components
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            parameters: parameters
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
        }
    }

    fn schwarzschild() -> CustomMetric {
        CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[
                ("t_t", "-(1-2*M/r)"),
                ("r_r", "1/(1-2*M/r)"),
                ("theta_theta", "r^2"),
                ("phi_phi", "r^2*sin(theta)^2"),
            ],
            &[("M", 1.0)],
        ))
        .unwrap_or_else(|e| panic!("{e}"))
    }

    fn kerr_bl(m: f64, a: f64) -> CustomMetric {
        CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[
                ("t_t", "-(1 - 2*M*r/(r^2 + a^2*cos(theta)^2))"),
                ("phi_t", "-2*M*a*r*sin(theta)^2/(r^2 + a^2*cos(theta)^2)"),
                ("r_r", "(r^2 + a^2*cos(theta)^2)/(r^2 - 2*M*r + a^2)"),
                ("theta_theta", "r^2 + a^2*cos(theta)^2"),
                (
                    "phi_phi",
                    "(r^2 + a^2 + 2*M*a^2*r*sin(theta)^2/(r^2 + a^2*cos(theta)^2))*sin(theta)^2",
                ),
            ],
            &[("M", m), ("a", a)],
        ))
        .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Random point with r in [r_lo, r_hi], away from the axis.
    fn random_point(rng: &mut XorShift, r_lo: f64, r_hi: f64) -> [f64; 4] {
        let r = rng.range(r_lo, r_hi);
        let ct = rng.range(-0.95, 0.95);
        let st = (1.0 - ct * ct).sqrt();
        let ph = rng.range(-3.1, 3.1);
        [
            rng.range(-10.0, 10.0),
            r * st * ph.cos(),
            r * st * ph.sin(),
            r * ct,
        ]
    }

    fn max_abs(m: &[[f64; 4]; 4]) -> f64 {
        m.iter().flatten().fold(0.0, |a, v| a.max(v.abs()))
    }

    fn assert_inverse(g: &[[f64; 4]; 4], gi: &[[f64; 4]; 4], tol: f64) {
        let p = linalg::mat_mul(g, gi);
        for i in 0..4 {
            for j in 0..4 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p[i][j] - want).abs() < tol, "g·g⁻¹ = {p:?}");
            }
        }
    }

    /// ∂g^{μν} against central differences of g_con (test-only numerics).
    fn assert_gradient_matches_fd(m: &CustomMetric, x: &[f64; 4], h: f64, rel: f64) {
        let (_, d) = m.g_con_with_gradient(x);
        let scale = d.iter().map(max_abs).fold(0.0, f64::max).max(1e-12);
        for alpha in 0..4 {
            let mut xp = *x;
            let mut xm = *x;
            xp[alpha] += h;
            xm[alpha] -= h;
            let (gp, _) = m.g_con_with_gradient(&xp);
            let (gm, _) = m.g_con_with_gradient(&xm);
            for mu in 0..4 {
                for nu in 0..4 {
                    let fd = (gp[mu][nu] - gm[mu][nu]) / (2.0 * h);
                    let an = d[alpha][mu][nu];
                    assert!(
                        (fd - an).abs() <= rel * an.abs().max(scale),
                        "∂_{alpha} g^{mu}{nu} at {x:?}: AD {an} vs FD {fd}"
                    );
                }
            }
        }
    }

    #[test]
    fn schwarzschild_matches_analytic_cartesian_form() {
        let m = schwarzschild();
        assert!(m.is_stationary());
        assert_eq!(m.coordinates(), &CustomCoordinates::Spherical);
        let mut rng = XorShift(12345);
        for _ in 0..50 {
            let x = random_point(&mut rng, 3.0, 50.0);
            let r = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
            let f = 1.0 - 2.0 / r;
            let n = [x[1] / r, x[2] / r, x[3] / r];
            let g = m.g_cov(&x);
            let mut want = [[0.0; 4]; 4];
            want[0][0] = -f;
            for i in 0..3 {
                for j in 0..3 {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    want[i + 1][j + 1] = delta + (1.0 / f - 1.0) * n[i] * n[j];
                }
            }
            for mu in 0..4 {
                for nu in 0..4 {
                    assert!(
                        (g[mu][nu] - want[mu][nu]).abs() < 1e-12,
                        "g_{mu}{nu} at {x:?}: {} vs {}",
                        g[mu][nu],
                        want[mu][nu]
                    );
                }
            }

            let (gi, dgi) = m.g_con_with_gradient(&x);
            assert_inverse(&g, &gi, 1e-12);

            // Analytic inverse: g^tt = −1/f, g^ij = δ_ij − (2M/r) n_i n_j, so
            // ∂_k g^tt = (2M/r²)(x_k/r)/f² and
            // ∂_k g^ij = −2M[(δ_ik x_j + δ_jk x_i)/r³ − 3 x_i x_j x_k/r⁵].
            let xs = [x[1], x[2], x[3]];
            for k in 0..3 {
                assert!(dgi[0][0][k + 1].abs() == 0.0 && dgi[0][k + 1][0] == 0.0);
                let want_tt = (2.0 / (r * r)) * (xs[k] / r) / (f * f);
                assert!((dgi[k + 1][0][0] - want_tt).abs() < 1e-12 * (1.0 + want_tt.abs()));
                for i in 0..3 {
                    for j in 0..3 {
                        let d = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
                        let want = -2.0
                            * ((d(i, k) * xs[j] + d(j, k) * xs[i]) / r.powi(3)
                                - 3.0 * xs[i] * xs[j] * xs[k] / r.powi(5));
                        let got = dgi[k + 1][i + 1][j + 1];
                        assert!(
                            (got - want).abs() < 1e-12,
                            "∂_{k} g^{i}{j}: {got} vs {want}"
                        );
                    }
                }
            }
            assert_gradient_matches_fd(&m, &x, 1e-5 * r, 1e-6);
        }
    }

    #[test]
    fn kerr_boyer_lindquist_inverse_and_gradient() {
        let m = kerr_bl(1.0, 0.5);
        assert!(m.is_stationary());
        let mut rng = XorShift(777);
        for _ in 0..30 {
            let x = random_point(&mut rng, 3.0, 40.0);
            let g = m.g_cov(&x);
            let (gi, _) = m.g_con_with_gradient(&x);
            assert_inverse(&g, &gi, 1e-12);
            assert_inverse(&gi, &g, 1e-12);
            let r = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
            assert_gradient_matches_fd(&m, &x, 1e-5 * r, 1e-6);
        }
        // On the equatorial plane (z = 0, where θ = π/2 and ∂θ/∂z is finite).
        let x = [0.0, 6.0, 2.0, 0.0];
        assert_gradient_matches_fd(&m, &x, 1e-5, 1e-6);
    }

    /// Kerr in BL coordinates far from the hole, compared with g_tφ → −2Ma sin²θ/r.
    #[test]
    fn kerr_frame_dragging_term_transforms_correctly() {
        let m = kerr_bl(1.0, 0.5);
        // On the +x axis: φ̂ = +y, so g_ty = g_tφ · ∂φ/∂y = g_tφ / x.
        let x0 = 20.0;
        let g = m.g_cov(&[0.0, x0, 0.0, 0.0]);
        let g_tphi = -2.0 * 0.5 * x0 / (x0 * x0);
        assert!((g[0][2] - g_tphi / x0).abs() < 1e-15);
        assert_eq!(g[0][1], 0.0);
        assert_eq!(g[0][3], 0.0);
    }

    #[test]
    fn cartesian_metric_derivatives() {
        // Weak-field metric with softening plus a time-dependent shear.
        let m = CustomMetric::new(&spec(
            CustomCoordinates::Cartesian,
            &[
                ("t_t", "-(1 - 2*M/sqrt(x^2 + y^2 + z^2 + s^2))"),
                ("x_x", "1 + 2*M/sqrt(x^2 + y^2 + z^2 + s^2)"),
                ("y_y", "1 + 2*M/sqrt(x^2 + y^2 + z^2 + s^2)"),
                ("z_z", "1 + 2*M/sqrt(x^2 + y^2 + z^2 + s^2)"),
                ("y_x", "A*exp(-t^2)*x*y"),
            ],
            &[("M", 0.3), ("s", 1.0), ("A", 0.01)],
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(!m.is_stationary());
        let mut rng = XorShift(99);
        for _ in 0..30 {
            let x = [
                rng.range(-1.0, 1.0),
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
            ];
            let g = m.g_cov(&x);
            let rs = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + 1.0).sqrt();
            assert!((g[0][0] + 1.0 - 0.6 / rs).abs() < 1e-14);
            assert!((g[2][2] - 1.0 - 0.6 / rs).abs() < 1e-14);
            let shear = 0.01 * (-x[0] * x[0]).exp() * x[1] * x[2];
            assert!((g[1][2] - shear).abs() < 1e-16 && (g[2][1] - shear).abs() < 1e-16);
            assert_eq!(g[0][1], 0.0);
            let (gi, _) = m.g_con_with_gradient(&x);
            assert_inverse(&g, &gi, 1e-12);
            assert_gradient_matches_fd(&m, &x, 1e-5, 1e-6);
        }
    }

    #[test]
    fn flat_spherical_is_minkowski_everywhere_including_the_axis() {
        let m = CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[
                ("t_t", "-1"),
                ("r_r", "1"),
                ("theta_theta", "r^2"),
                ("phi_phi", "r^2*sin(theta)^2"),
            ],
            &[],
        ))
        .unwrap();
        for x in [
            [0.0, 3.0, -4.0, 1.0],
            [0.0, 1e-9, 0.0, 5.0],
            [0.0, 0.0, 0.0, 5.0],
            [0.0, 0.0, 0.0, -5.0],
            [0.0, 1.0, 1.0, 0.0],
        ] {
            // Near the axis the chart limits accuracy (see the module docs).
            let tol = if f64::hypot(x[1], x[2]) < 1e-6 {
                1e-10
            } else {
                1e-14
            };
            let g = m.g_cov(&x);
            let (gi, dgi) = m.g_con_with_gradient(&x);
            for mu in 0..4 {
                for nu in 0..4 {
                    let eta = if mu != nu {
                        0.0
                    } else if mu == 0 {
                        -1.0
                    } else {
                        1.0
                    };
                    assert!((g[mu][nu] - eta).abs() < tol, "{x:?}: {g:?}");
                    assert!((gi[mu][nu] - eta).abs() < tol, "{x:?}: {gi:?}");
                }
            }
            // Derivatives vanish up to the cancellation error near the axis.
            assert!(dgi.iter().all(|d| max_abs(d) < 1e3 * tol), "{x:?}: {dgi:?}");
        }
    }

    #[test]
    fn near_axis_values_are_finite() {
        let m = schwarzschild();
        let k = kerr_bl(1.0, 0.9);
        for x in [
            [0.0, 1e-9, 0.0, 10.0],
            [0.0, 0.0, 1e-9, -7.0],
            [0.0, 6e-10, 8e-10, 10.0],
            [0.0, 0.0, 0.0, 10.0],
            [0.0, 0.0, 0.0, -10.0],
            [0.0, 1e-300, 0.0, 10.0],
        ] {
            for metric in [&m, &k] {
                let g = metric.g_cov(&x);
                let (gi, dgi) = metric.g_con_with_gradient(&x);
                assert!(g.iter().flatten().all(|v| v.is_finite()), "{x:?}: {g:?}");
                assert!(gi.iter().flatten().all(|v| v.is_finite()), "{x:?}: {gi:?}");
                assert!(
                    dgi.iter().flatten().flatten().all(|v| v.is_finite()),
                    "{x:?}: {dgi:?}"
                );
                assert_inverse(&g, &gi, 1e-9);
            }
            // On the axis Schwarzschild is g_ij = δ_ij + (1/f − 1) ẑẑ.
            let g = m.g_cov(&x);
            let f = 1.0 - 2.0 / x[3].abs();
            assert!((g[3][3] - 1.0 / f).abs() < 1e-7, "{g:?}");
            assert!(
                (g[1][1] - 1.0).abs() < 1e-7 && (g[2][2] - 1.0).abs() < 1e-7,
                "{g:?}"
            );
            assert!((g[0][0] + f).abs() < 1e-7);
        }
        // The gradient next to the axis still agrees with differences taken
        // at a safe distance from it.
        assert_gradient_matches_fd(&m, &[0.0, 1e-3, 2e-3, 8.0], 1e-5, 1e-5);
    }

    #[test]
    fn key_errors() {
        let bad_key = CustomMetric::new(&spec(CustomCoordinates::Spherical, &[("t_rr", "1")], &[]));
        let e = bad_key.unwrap_err();
        assert_eq!(e.component, "t_rr");
        assert!(e.message.contains("theta_phi"), "{e}");
        assert!(e.to_string().contains("`t_rr`"));

        let e = CustomMetric::new(&spec(CustomCoordinates::Cartesian, &[("t_r", "1")], &[]))
            .unwrap_err();
        assert!(e.message.contains("x_y"), "{e}");

        for key in ["tt", "t_t_t", "", "_t"] {
            assert!(
                CustomMetric::new(&spec(CustomCoordinates::Cartesian, &[(key, "1")], &[])).is_err(),
                "{key}"
            );
        }

        let e = CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[("t_phi", "1"), ("phi_t", "2")],
            &[],
        ))
        .unwrap_err();
        assert_eq!(e.component, "phi_t");
        assert!(e.message.contains("twice"), "{e}");

        // Either order within a key means the same component.
        let a = CustomMetric::new(&spec(
            CustomCoordinates::Cartesian,
            &[
                ("t_t", "-1"),
                ("x_x", "1"),
                ("y_y", "1"),
                ("z_z", "1"),
                ("x_t", "0.1"),
            ],
            &[],
        ))
        .unwrap();
        let g = a.g_cov(&[0.0, 1.0, 2.0, 3.0]);
        assert_eq!(g[0][1], 0.1);
        assert_eq!(g[1][0], 0.1);
    }

    #[test]
    fn expression_and_parameter_errors_name_the_component() {
        let e = CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[("t_t", "-(1-2*M/r)"), ("r_r", "1/(1-2*M/rr)")],
            &[("M", 1.0)],
        ))
        .unwrap_err();
        assert_eq!(e.component, "r_r");
        assert_eq!(e.position, Some(9));
        let shown = e.to_string();
        assert!(shown.contains("`r_r`"), "{shown}");
        assert!(shown.contains("did you mean `r`?"), "{shown}");
        let caret_line = shown.lines().nth(2).unwrap();
        assert_eq!(caret_line.find('^'), Some(2 + 9), "{shown}");

        let e = CustomMetric::new(&spec(
            CustomCoordinates::Spherical,
            &[("t_t", "-1")],
            &[("theta", 1.0)],
        ))
        .unwrap_err();
        assert!(e.message.contains("theta"), "{e}");
        let e = CustomMetric::new(&spec(
            CustomCoordinates::Cartesian,
            &[("t_t", "-1")],
            &[("pi", 3.0)],
        ))
        .unwrap_err();
        assert!(e.message.contains("constant"), "{e}");
    }

    #[test]
    fn random_specs_never_panic() {
        let mut rng = XorShift(4242);
        let pieces = [
            "r", "x", "theta", "t", "sin(", "(", ")", "+", "-", "*", "/", "^", "2", "M", ",",
            "atan2(", " ", "0", "1e-300", "1e300",
        ];
        let keys = [
            "t_t",
            "r_r",
            "x_x",
            "t_phi",
            "phi_phi",
            "y_z",
            "bad",
            "theta_theta",
        ];
        for i in 0..300 {
            let n = (rng.next_f64() * 12.0) as usize;
            let s: String = (0..n)
                .map(|_| pieces[(rng.next_f64() * pieces.len() as f64) as usize])
                .collect();
            let key = keys[(rng.next_f64() * keys.len() as f64) as usize];
            let coordinates = if i % 2 == 0 {
                CustomCoordinates::Spherical
            } else {
                CustomCoordinates::Cartesian
            };
            if let Ok(m) = CustomMetric::new(&spec(coordinates, &[(key, &s)], &[("M", 1.0)])) {
                let x = [0.0, 1.0, 0.0, 0.0];
                let _ = m.g_cov(&x);
                let _ = m.g_con_with_gradient(&x);
                let _ = m.g_con_with_gradient(&[0.0; 4]);
            }
        }
    }
}
