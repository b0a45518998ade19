//! The hydrogen-orbital volume centred on the origin: a cloud whose emission and
//! absorption per Bohr radius of path follow the probability density |ψ_nlm|²
//! ([`crate::hydrogen`]), drawn in flat space (g = 1) to test the transfer integral
//! without relativity (docs/physics.md §6).

use super::{lerp4, Accumulated, MIN_TRANSMITTANCE};
use crate::hydrogen::{Orbital, OrbitalKind};
use scene::Scene;
use spacetime::RayState;

/// The hydrogen-orbital volume centred on the origin.
#[derive(Clone, Debug)]
pub struct OrbitalEmitter {
    pub(super) orbital: Orbital,
    pub(super) bohr: f64,
    /// Radius of the ball outside which the density is negligible ([`Orbital::extent`]).
    pub(super) radius: f64,
    /// 1 / max |ψ|², so the density is drawn relative to its peak.
    pub(super) inv_max: f64,
    pub(super) brightness: f64,
    pub(super) opacity: f64,
    pub(super) temperature: f64,
}

impl OrbitalEmitter {
    /// The scene's orbital (`None` when `[orbital]` is off); the error names a state that
    /// does not exist.
    pub(super) fn new(scene: &Scene) -> Result<Option<OrbitalEmitter>, String> {
        if !scene.orbital.enabled {
            return Ok(None);
        }
        let o = &scene.orbital;
        let kind = if o.kind == "complex" {
            OrbitalKind::Complex
        } else {
            OrbitalKind::Real
        };
        let orbital = Orbital::new(o.n, o.l, o.m, kind).map_err(|e| format!("orbital: {e}"))?;
        let max = orbital.max_density_estimate();
        Ok(Some(OrbitalEmitter {
            radius: orbital.extent() * o.bohr_radius,
            orbital,
            bohr: o.bohr_radius,
            inv_max: if max > 0.0 { 1.0 / max } else { 0.0 },
            brightness: o.brightness,
            opacity: o.opacity,
            temperature: o.temperature,
        }))
    }

    /// Density relative to the peak at a point given in units of length (not Bohr radii).
    fn relative_density(&self, p: &[f64; 4]) -> f64 {
        let x = [p[1] / self.bohr, p[2] / self.bohr, p[3] / self.bohr];
        self.orbital.density(x) * self.inv_max
    }

    /// Longest step at Euclidean radius r: a 1/80 of the cloud inside it, and outside no
    /// further than its edge (so no step jumps over it).
    pub(super) fn max_step(&self, r: f64) -> f64 {
        if r < self.radius {
            self.radius / 80.0
        } else {
            (r - self.radius).max(self.radius / 80.0)
        }
    }

    /// Adds the cloud's light along the straight chord of an accepted step (midpoints of
    /// sub-intervals of a 1/160 of its radius, at most 64) into `acc`, in order along the
    /// backward ray; false once the transmittance is below [`MIN_TRANSMITTANCE`].
    pub(super) fn sample_chord(
        &self,
        from: &RayState,
        to: &RayState,
        table: &color::BlackbodyTable,
        acc: &mut Accumulated,
    ) -> bool {
        let dx = [
            to.pos[1] - from.pos[1],
            to.pos[2] - from.pos[2],
            to.pos[3] - from.pos[3],
        ];
        let len = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        let r_mid = {
            let m = lerp4(&from.pos, &to.pos, 0.5);
            (m[1] * m[1] + m[2] * m[2] + m[3] * m[3]).sqrt()
        };
        if !(r_mid < self.radius + len) {
            return true;
        }
        let colour = table.lookup(self.temperature);
        let n = ((len / (self.radius / 160.0)).ceil() as usize).clamp(1, 64);
        let dl = len / n as f64;
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            let rho = self.relative_density(&lerp4(&from.pos, &to.pos, s));
            if rho > 1e-9 {
                // Emission and absorption per Bohr radius of path, in flat space (g = 1).
                let dtau = self.opacity * rho * dl / self.bohr;
                let emit = self.brightness * rho * dl / self.bohr;
                acc.add_emission_colour(colour, emit, dtau);
                if acc.transmittance < MIN_TRANSMITTANCE {
                    return false;
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn emitter(n: u32, l: u32, m: i32, kind: &str, bohr: f64) -> OrbitalEmitter {
        let mut scene = Scene::default();
        scene.orbital.enabled = true;
        (scene.orbital.n, scene.orbital.l, scene.orbital.m) = (n, l, m);
        scene.orbital.kind = kind.into();
        scene.orbital.bohr_radius = bohr;
        OrbitalEmitter::new(&scene).unwrap().unwrap()
    }

    /// |ψ_nlm|² of the textbook hydrogen states (a₀ = 1; e.g. Griffiths, Introduction to
    /// Quantum Mechanics, tables 4.3 and 4.7): ψ₁₀₀ = e^{−r}/√π,
    /// ψ₂₁₀ = r e^{−r/2} cos θ/(4√(2π)), |ψ₂₁₁|² = r² e^{−r} sin²θ/(64π),
    /// ψ₃₂₀ = r² e^{−r/3}(3cos²θ − 1)/(81√(6π)); the emitter's Bohr radius scales lengths.
    #[test]
    fn density_is_the_hydrogen_probability_density() {
        let bohr = 2.0;
        type Density = fn(f64, f64) -> f64;
        let states: [(u32, u32, i32, &str, Density); 4] = [
            (1, 0, 0, "real", |r, _| (-2.0 * r).exp() / PI),
            (2, 1, 0, "real", |r, c| {
                r * r * (-r).exp() * c * c / (32.0 * PI)
            }),
            (2, 1, 1, "complex", |r, c| {
                r * r * (-r).exp() * (1.0 - c * c) / (64.0 * PI)
            }),
            (3, 2, 0, "real", |r, c| {
                let psi =
                    r * r * (-r / 3.0).exp() * (3.0 * c * c - 1.0) / (81.0 * (6.0f64 * PI).sqrt());
                psi * psi
            }),
        ];
        for (n, l, m, kind, density) in states {
            let orb = emitter(n, l, m, kind, bohr);
            let points: [[f64; 3]; 4] = [
                [0.3, 0.4, 1.2],
                [2.0, -1.0, 0.5],
                [-3.5, 0.2, -4.0],
                [0.0, 0.0, 6.0],
            ];
            for x in points {
                let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                let expected = density(r, x[2] / r);
                let p = [0.0, bohr * x[0], bohr * x[1], bohr * x[2]];
                let got = orb.relative_density(&p) / orb.inv_max;
                assert!(
                    (got - expected).abs() <= 1e-12 * expected.max(1e-6),
                    "ψ_{n}{l}{m} at {x:?}: {got:e} vs {expected:e}"
                );
            }
        }
    }

    /// A ray straight through the 1s cloud, with emission and absorption both ∝ |ψ|²:
    /// the source function S = brightness/opacity is uniform, so the cloud adds
    /// S (1 − e^{−τ}), with τ = opacity ∫ |ψ|²/max|ψ|² dl/a₀ = opacity · 1 (∫ e^{−2|s|} ds
    /// = 1 through the centre, max |ψ₁₀₀|² = 1/π at the nucleus).
    #[test]
    fn a_ray_through_the_ground_state_sees_s_times_one_minus_e_to_minus_tau() {
        let orb = emitter(1, 0, 0, "real", 1.5);
        assert!((orb.inv_max * (1.0 / PI) - 1.0).abs() < 1e-8);
        let table = color::BlackbodyTable::shared();
        let mut acc = Accumulated {
            transmittance: 1.0,
            ..Default::default()
        };
        let state = |x: f64| RayState {
            pos: [0.0, x, 0.0, 0.0],
            p: [1.0, -1.0, 0.0, 0.0],
            sheet: 1.0,
        };
        let (mut x, end) = (20.0 * orb.bohr, -20.0 * orb.bohr);
        while x > end {
            let step = orb.max_step(x.abs()).min(x - end);
            assert!(orb.sample_chord(&state(x), &state(x - step), table, &mut acc));
            x -= step;
        }
        let (s, tau) = (orb.brightness / orb.opacity, orb.opacity);
        assert!(
            (acc.transmittance / (-tau).exp() - 1.0).abs() < 1e-3,
            "{}",
            acc.transmittance
        );
        assert!((acc.bolometric - s * (1.0 - acc.transmittance)).abs() < 1e-12);
    }
}
