//! The Novikov–Thorne flux of a thin disk in any stationary, axisymmetric spacetime with
//! circular equatorial geodesics, from the orbits themselves.
//!
//! Page & Thorne (1974, ApJ 191, 499, eq. 11b) derived the flux radiated from each face
//! of a thin disk of gas on circular geodesics, with zero torque at its inner edge r_in,
//! from conservation of rest mass, energy and angular momentum alone; nothing in the
//! derivation is particular to Kerr:
//!
//!   F(r) = −Ṁ/(4π √−g) · Ω_,r/(E − ΩL)² · ∫_{r_in}^r (E − ΩL) L_,r dr,
//!
//! with E(r), L(r), Ω(r) the specific energy, angular momentum and angular velocity of
//! the circular orbit at r (`spacetime::orbits`, Bardeen, Press & Teukolsky 1972
//! eq. 2.14 in general form) and √−g = e^{ν+ψ+μ} the volume element of the equatorial
//! (t, r, φ) block in coordinates where the height above the plane is proper length:
//! √(−(g_tt g_φφ − g_tφ²)/g^{rr}) (r for Kerr and Reissner–Nordström). Under a change of
//! the radial coordinate the flux is unchanged (one r-derivative above, one in √−g).
//!
//! [`PageThorneTable`] evaluates this for a spacetime given by its equatorial metric
//! functions: E, L, Ω from the exact metric derivatives, Ω_,r and L_,r by central
//! differences (step 10⁻⁵ r: truncation and rounding both near 10⁻¹⁰), the integral by
//! 4-point Gauss–Legendre on each cell of a logarithmic grid, and F at the nodes,
//! interpolated by cubics in ln r. Tested against Kerr's closed form
//! ([`crate::thin_disk::ThinDisk`]) and against Reissner–Nordström's orbits computed
//! independently.

use crate::thin_disk::ThinDisk;
use spacetime::orbits::{Direction, EquatorialMetric};
use spacetime::Spacetime;
use std::f64::consts::PI;

/// Nodes of the logarithmic grid.
const NODES: usize = 4096;

/// 4-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS_4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

/// The circular orbit at one radius: E, L, Ω.
#[derive(Clone, Copy, Debug)]
struct Orbit {
    energy: f64,
    angular_momentum: f64,
    omega: f64,
}

/// The Page–Thorne flux of a disk from `r_in` to `r_out`, tabulated.
#[derive(Clone, Debug)]
pub struct PageThorneTable {
    r_in: f64,
    r_out: f64,
    ln_r_in: f64,
    ln_step: f64,
    /// F at the nodes r_k = r_in (r_out/r_in)^{k/(n−1)}, Ṁ = 1, in the spacetime's units.
    flux: Vec<f64>,
    max_flux: f64,
    peak_radius: f64,
}

impl PageThorneTable {
    /// Tabulates the flux for the circular orbits of `metric` (equatorial functions at a
    /// radius) in `direction`. The error says why no flux can be built: no circular
    /// geodesic at some radius in [r_in, r_out], or orbits that are unstable there (the
    /// inner edge inside the ISCO: the flux would come out negative).
    pub fn new(
        metric: impl Fn(f64) -> Option<EquatorialMetric>,
        direction: Direction,
        r_in: f64,
        r_out: f64,
    ) -> Result<PageThorneTable, String> {
        if !(r_in > 0.0 && r_out > r_in && r_out.is_finite()) {
            return Err(format!(
                "the disk needs 0 < inner radius < outer radius, got {r_in} and {r_out}"
            ));
        }
        let orbit = |r: f64| -> Option<Orbit> {
            let m = metric(r)?;
            let omega = m.omega(direction)?;
            let (energy, angular_momentum) = m.energy_angular_momentum(direction)?;
            Some(Orbit {
                energy,
                angular_momentum,
                omega,
            })
        };
        let missing = |r: f64| {
            format!(
                "no circular equatorial geodesic at r = {r:.6} (the disk spans {r_in} to {r_out})"
            )
        };
        // d/dr by central differences of exactly evaluated orbit functions.
        let derivative = |r: f64, f: &dyn Fn(&Orbit) -> f64| -> Result<f64, String> {
            let h = 1e-5 * r;
            let (hi, lo) = (orbit(r + h), orbit(r - h));
            match (hi, lo) {
                (Some(a), Some(b)) => Ok((f(&a) - f(&b)) / (2.0 * h)),
                // At an inner edge where orbits end (the photon orbit), one-sided.
                (Some(a), None) => {
                    let o = orbit(r).ok_or_else(|| missing(r))?;
                    Ok((f(&a) - f(&o)) / h)
                }
                _ => Err(missing(r)),
            }
        };
        let integrand = |r: f64| -> Result<f64, String> {
            let o = orbit(r).ok_or_else(|| missing(r))?;
            let dl = derivative(r, &|o| o.angular_momentum)?;
            Ok((o.energy - o.omega * o.angular_momentum) * dl)
        };
        let ln_r_in = r_in.ln();
        let ln_step = (r_out.ln() - ln_r_in) / (NODES - 1) as f64;
        let node = |k: usize| {
            if k + 1 == NODES {
                r_out
            } else {
                (ln_r_in + ln_step * k as f64).exp()
            }
        };
        let mut flux = Vec::with_capacity(NODES);
        let mut integral = 0.0;
        flux.push(0.0);
        for k in 1..NODES {
            let (a, b) = (node(k - 1), node(k));
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for (x, w) in GAUSS_4 {
                integral += w * half * integrand(mid + half * x)?;
            }
            let o = orbit(b).ok_or_else(|| missing(b))?;
            let d_omega = derivative(b, &|o| o.omega)?;
            let m = metric(b).ok_or_else(|| missing(b))?;
            let redshift = o.energy - o.omega * o.angular_momentum;
            let f = -d_omega / (redshift * redshift) * integral / (4.0 * PI * m.volume_element());
            if !f.is_finite() {
                return Err(format!("the flux is not finite at r = {b:.6}"));
            }
            flux.push(f);
        }
        let (peak_k, max_flux) =
            flux.iter().copied().enumerate().fold(
                (0, 0.0),
                |best, (k, f)| if f > best.1 { (k, f) } else { best },
            );
        if !(max_flux > 0.0) {
            return Err(format!(
                "the circular orbits between r = {r_in} and {r_out} give no positive flux"
            ));
        }
        if let Some((k, f)) = flux
            .iter()
            .enumerate()
            .find(|(_, f)| **f < -1e-9 * max_flux)
        {
            return Err(format!(
                "the orbits at r = {:.6} are unstable (flux {f:.3e} < 0): the inner edge \
                 r = {r_in} lies inside the innermost stable circular orbit",
                node(k)
            ));
        }
        for f in &mut flux {
            *f = f.max(0.0);
        }
        Ok(PageThorneTable {
            r_in,
            r_out,
            ln_r_in,
            ln_step,
            flux,
            max_flux,
            peak_radius: node(peak_k),
        })
    }

    /// Flux from each face at radius r (Ṁ = 1; lengths in the spacetime's units), zero
    /// outside [r_in, r_out]: the cubic through the four nodes around r, in ln r (linear
    /// interpolation would leave 10⁻⁵ of the peak; the nodes themselves are good to
    /// 10⁻¹⁰).
    pub fn flux(&self, r: f64) -> f64 {
        if !(r > self.r_in && r <= self.r_out) {
            return 0.0;
        }
        let s = (r.ln() - self.ln_r_in) / self.ln_step;
        let k = (s.floor() as usize).clamp(1, NODES - 3) - 1;
        let t = s - k as f64; // in [0, 3]: nodes k … k + 3 sit at t = 0 … 3
        let y = &self.flux[k..k + 4];
        let (t0, t1, t2, t3) = (t, t - 1.0, t - 2.0, t - 3.0);
        let f = -y[0] * t1 * t2 * t3 / 6.0 + y[1] * t0 * t2 * t3 / 2.0 - y[2] * t0 * t1 * t3 / 2.0
            + y[3] * t0 * t1 * t2 / 6.0;
        f.max(0.0)
    }

    /// The largest tabulated flux.
    pub fn max_flux(&self) -> f64 {
        self.max_flux
    }

    /// The node where the flux peaks.
    pub fn peak_radius(&self) -> f64 {
        self.peak_radius
    }

    /// Inner and outer radius of the table.
    pub fn range(&self) -> (f64, f64) {
        (self.r_in, self.r_out)
    }
}

/// The Page–Thorne flux of a disk around a spacetime: Kerr's closed form where it
/// applies, else tabulated from the circular orbits.
#[derive(Clone, Debug)]
pub enum DiskFlux {
    /// Kerr (Q = 0, M > 0, |a| < M): [`ThinDisk`] in units of M.
    Kerr { disk: ThinDisk, mass: f64 },
    /// Any other spacetime with circular equatorial geodesics; `scale` is M, so that
    /// the flux is in the same units Ṁ c⁶/(G²M²) as Kerr's.
    Table { table: PageThorneTable, scale: f64 },
}

impl DiskFlux {
    /// The flux of a disk from `r_in` to `r_out` with orbits in `direction`; the error
    /// says why none can be built (no circular geodesics, unstable ones, …).
    pub fn new(
        spacetime: &Spacetime,
        direction: Direction,
        r_in: f64,
        r_out: f64,
    ) -> Result<DiskFlux, String> {
        if let Some(kn) = spacetime.kerr_hole() {
            let spin = match direction {
                Direction::Prograde => kn.spin,
                Direction::Retrograde => -kn.spin,
            } / kn.mass;
            return ThinDisk::new(spin, Some(r_in / kn.mass)).map(|disk| DiskFlux::Kerr {
                disk,
                mass: kn.mass,
            });
        }
        let scale = spacetime.scale();
        PageThorneTable::new(|r| spacetime.equatorial(r), direction, r_in, r_out)
            .map(|table| DiskFlux::Table { table, scale })
    }

    /// Flux from each face at radius r, units of Ṁ c⁶/(G²M²) with Ṁ = 1.
    pub fn flux(&self, r: f64) -> f64 {
        match self {
            DiskFlux::Kerr { disk, mass } => disk.flux(r / mass),
            DiskFlux::Table { table, scale } => table.flux(r) * scale * scale,
        }
    }

    /// The flux maximum, same units.
    pub fn max_flux(&self) -> f64 {
        match self {
            DiskFlux::Kerr { disk, .. } => disk.max_flux(),
            DiskFlux::Table { table, scale } => table.max_flux() * scale * scale,
        }
    }

    /// (F(r)/F_max)^{1/4}: the effective temperature's shape, 1 at the peak.
    pub fn temperature_profile(&self, r: f64) -> f64 {
        (self.flux(r) / self.max_flux()).max(0.0).powf(0.25)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrature::GaussLegendre;

    #[test]
    fn kerr_table_matches_the_closed_form() {
        for (a, dir) in [
            (0.0, Direction::Prograde),
            (0.9, Direction::Prograde),
            (0.9, Direction::Retrograde),
            (0.998, Direction::Prograde),
        ] {
            let st = Spacetime::kerr(1.0, a);
            let signed = if dir == Direction::Prograde { a } else { -a };
            let exact = ThinDisk::new(signed, None).unwrap();
            let r_in = exact.r_in();
            let table = PageThorneTable::new(|r| st.equatorial(r), dir, r_in, 1000.0).unwrap();
            let mut worst: f64 = 0.0;
            for i in 1..400 {
                let r = r_in * (1000.0 / r_in).powf(i as f64 / 400.0);
                let (f, e) = (table.flux(r), exact.flux(r));
                worst = worst.max((f - e).abs() / exact.max_flux());
            }
            eprintln!("Kerr a = {a} {dir:?}: table against the closed form within {worst:.2e} of the peak");
            assert!(
                worst < 2e-7,
                "a = {a} {dir:?}: worst |ΔF|/F_max = {worst:.2e}"
            );
            assert!((table.max_flux() / exact.max_flux() - 1.0).abs() < 1e-5);
            assert!((table.peak_radius() / exact.peak_radius() - 1.0).abs() < 3e-3);
        }
    }

    /// Reissner–Nordström's circular orbits in closed form (M = 1, charge q):
    /// Ω = √(1/r³ − q²/r⁴), E = (r² − 2r + q²)/(r √(r² − 3r + 2q²)),
    /// L = r √(r − q²)/√(r² − 3r + 2q²) (e.g. Pugliese, Quevedo & Ruffini 2011).
    fn rn_orbit(r: f64, q: f64) -> [num_dual::Dual64; 3] {
        use num_dual::{Dual64, DualNum};
        let c = Dual64::from_re;
        let r = Dual64::from_re(r).derivative();
        let q2 = c(q * q);
        let root = (r * r - c(3.0) * r + c(2.0) * q2).sqrt();
        [
            (r * r - c(2.0) * r + q2) / (r * root),
            r * (r - q2).sqrt() / root,
            (r.powi(3).recip() - r.powi(4).recip() * q2).sqrt(),
        ]
    }

    #[test]
    fn reissner_nordstrom_table_matches_its_closed_form_orbits() {
        // F = −Ω'/(4π r (E − ΩL)²) ∫ (E − ΩL) L' dr with √−g = r, from the orbits above
        // (derivatives by dual numbers, the integral by 16-point Gauss–Legendre panels),
        // from the ISCO, the root of r³ − 6r² + 9q²r − 4q⁴ = 0 (dE/dr = 0).
        let q = 0.5;
        let st = Spacetime::KerrNewman(spacetime::kerr_newman::KerrNewman {
            mass: 1.0,
            spin: 0.0,
            charge: q,
        });
        let cubic = |r: f64| r.powi(3) - 6.0 * r * r + 9.0 * q * q * r - 4.0 * q.powi(4);
        let (mut lo, mut hi) = (4.0, 6.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (cubic(mid) < 0.0) == (cubic(lo) < 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let isco = 0.5 * (lo + hi);
        let found = st.isco(Direction::Prograde).unwrap();
        // The library finds the minimum of E(r), flat there: to ~√ε.
        assert!((found / isco - 1.0).abs() < 1e-7, "ISCO {found} vs {isco}");
        let table =
            PageThorneTable::new(|r| st.equatorial(r), Direction::Prograde, isco, 500.0).unwrap();
        let integrand = |r: f64| {
            let [e, l, om] = rn_orbit(r, q);
            (e.re - om.re * l.re) * l.eps
        };
        let rule = GaussLegendre::new(16);
        let exact = |r: f64| {
            let integral = rule.integrate_panels(isco, r, 400, &integrand);
            let [e, l, om] = rn_orbit(r, q);
            -om.eps / (4.0 * PI * r * (e.re - om.re * l.re).powi(2)) * integral
        };
        let mut worst: f64 = 0.0;
        let mut peak: f64 = 0.0;
        for r in [isco + 0.01, isco + 0.3, 7.3, 9.0, 12.0, 22.4, 60.0, 300.0] {
            let e = exact(r);
            peak = peak.max(e);
            worst = worst.max((table.flux(r) - e).abs());
            assert!(
                (table.flux(r) / e - 1.0).abs() < 1e-5
                    || (table.flux(r) - e).abs() < 1e-9 * e.max(1e-6),
                "r = {r}: table {:.8e}, closed-form orbits {e:.8e}",
                table.flux(r)
            );
        }
        eprintln!("Reissner–Nordström q = {q}: ISCO {isco:.6}, worst |ΔF| {worst:.2e} of peak ~{peak:.3e}");
    }

    #[test]
    fn inner_edge_inside_the_isco_is_refused() {
        let st = Spacetime::kerr(1.0, 0.0);
        let err = PageThorneTable::new(|r| st.equatorial(r), Direction::Prograde, 5.0, 100.0)
            .unwrap_err();
        assert!(err.contains("innermost stable"), "{err}");
        let flat = Spacetime::Flat;
        let err = PageThorneTable::new(|r| flat.equatorial(r), Direction::Prograde, 6.0, 100.0)
            .unwrap_err();
        assert!(err.contains("no circular"), "{err}");
    }
}
