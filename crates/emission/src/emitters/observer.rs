//! Following one backward ray through the emitters: where steps must be short
//! ([`PixelObserver`]'s `max_step`), what each accepted step adds (`accept`), and the
//! redshift factor g of the gas (Cunningham & Bardeen 1973; [`gas_redshift`]).

use super::{
    lerp4, midplane_crossing, Accumulated, Emitters, NoisePoint, VolumeDisk, VolumeSample,
};
use super::{CHORD_SAG, CLOSED_FORM_GAS_MARGIN, MIN_TRANSMITTANCE};
use crate::gas::GasMotion;
use crate::noise_lanes::LANES;
use spacetime::linalg::Vec4;
use spacetime::{RayState, Spacetime, StepObserver};

/// Redshift factor g = (k·u)_camera / (k·u)_gas of the disk's gas at radius r through
/// `pos` (on its circular orbit, or plunging inside the ISCO: [`GasMotion`]), for the
/// backward momentum `k` of a ray whose photon energy at the camera is `camera_energy`
/// (k·u of the camera observer).
pub fn gas_redshift(
    spacetime: &Spacetime,
    motion: &GasMotion,
    pos: &Vec4,
    k: &Vec4,
    sheet: f64,
    r: f64,
    camera_energy: f64,
) -> Option<f64> {
    let omega = motion.omega(spacetime, r);
    let energies = motion.photon_energies(spacetime, pos, k, sheet, r, omega)?;
    GasShift::new(energies)?.g(Camera::Energy(camera_energy))
}

/// The photon's energy in the gas frame and in the local zero-angular-momentum frame at
/// a point, E_gas > 0.
struct GasShift {
    e_gas: f64,
    e_local: f64,
}

/// What the camera's side of g = E_cam / E_gas is.
enum Camera {
    /// The photon's energy at the camera: the full shift, gravitational part included.
    Energy(f64),
    /// The camera's Doppler factor against its local static observer: g = D_cam
    /// E_local / E_gas, the gas against its local ZAMO (no gravitational part).
    Doppler(f64),
}

impl GasShift {
    /// From (E_gas, E_local) of [`GasMotion::photon_energies`]; `None` where the
    /// photon's energy in the gas frame is not positive.
    fn new((e_gas, e_local): (f64, f64)) -> Option<GasShift> {
        (e_gas > 0.0).then_some(GasShift { e_gas, e_local })
    }

    /// g, where it is finite.
    fn g(&self, camera: Camera) -> Option<f64> {
        let g = match camera {
            Camera::Energy(e) => e / self.e_gas,
            Camera::Doppler(d) => d * self.e_local / self.e_gas,
        };
        g.is_finite().then_some(g)
    }
}

/// Follows one backward ray: accumulates emission, limits steps inside emitters.
pub struct PixelObserver<'a> {
    pub emitters: &'a Emitters,
    pub spacetime: &'a Spacetime,
    /// k·u of the camera observer for this ray (the photon's energy at the camera).
    pub camera_energy: f64,
    /// The camera's Doppler factor against its local static observer (ZAMO), k·u/k·u_ref:
    /// the camera's share of g when the gravitational part is dropped.
    pub camera_doppler: f64,
    /// Coordinate time t of the ray's start (the camera event), for light-travel time.
    pub launch_time: f64,
    pub acc: Accumulated,
    /// The `[formula]` plasma's last sampled step end (its Hermite interpolant's data).
    pub formula_end: Option<crate::formula::StepEnd>,
    /// The ray is followed in closed form (`StepObserver::closed_form`): the thin disk's
    /// crossing needs no short steps near the plane, and the volume's chords need only be
    /// straight (`max_step`).
    pub closed_form: bool,
    /// Gas samples whose turbulence is not yet computed: it is computed eight at a time
    /// (`VolumeDisk::turbulence_lanes`), so samples wait here, across steps, until eight
    /// have come or the ray ends ([`PixelObserver::finish`]).
    gas: GasBatch,
}

/// Up to [`LANES`] gas samples waiting for their turbulence, in order along the ray.
#[derive(Clone, Copy, Debug, Default)]
struct GasBatch {
    samples: [VolumeSample; LANES],
    len: usize,
}

impl GasBatch {
    /// Adds the waiting samples' emission and absorption to `acc`, in order, stopping
    /// (and answering false) at the first that leaves the ray opaque, exactly where
    /// shading the samples one at a time would stop; the batch is then empty.
    fn shade(&mut self, disk: &VolumeDisk, emitters: &Emitters, acc: &mut Accumulated) -> bool {
        let n = std::mem::take(&mut self.len);
        if n == 0 {
            return true;
        }
        let mut points = [NoisePoint::default(); LANES];
        for (q, gas) in points.iter_mut().zip(&self.samples[..n]) {
            *q = NoisePoint {
                ln_r: gas.r.ln(),
                z_over_h: gas.z / disk.height(gas.r),
                phi: gas.phi,
                omega: gas.omega,
                dt: gas.dt,
            };
        }
        let turbulence = disk.turbulence_lanes(&points[..n]);
        for (gas, t) in self.samples[..n].iter().zip(turbulence) {
            let dtau = disk.kappa * gas.smooth * t * gas.e_gas * gas.dl;
            let (rgb, bright) = emitters.thermal(gas.temperature, gas.g);
            let rgb = rgb.map(|c| c * disk.brightness);
            acc.add(rgb, bright * disk.brightness, dtau, gas.g, gas.r);
            if acc.transmittance < MIN_TRANSMITTANCE {
                return false;
            }
        }
        true
    }
}

impl<'a> PixelObserver<'a> {
    pub fn new(emitters: &'a Emitters, spacetime: &'a Spacetime, camera_energy: f64) -> Self {
        PixelObserver {
            emitters,
            spacetime,
            camera_energy,
            camera_doppler: 1.0,
            launch_time: 0.0,
            closed_form: false,
            acc: Accumulated {
                transmittance: 1.0,
                ..Default::default()
            },
            formula_end: None,
            gas: GasBatch::default(),
        }
    }

    /// Shades the gas samples still waiting for their turbulence: call once the ray has
    /// ended, before reading `acc`. True unless they left the ray opaque.
    pub fn finish(&mut self) -> bool {
        match &self.emitters.volume {
            Some(disk) => self.gas.shade(disk, self.emitters, &mut self.acc),
            None => true,
        }
    }

    /// Sets the camera's Doppler factor against its local static observer (used when
    /// `effects.gravitational_redshift` is off).
    pub fn with_camera_doppler(mut self, doppler: f64) -> Self {
        self.camera_doppler = doppler;
        self
    }

    /// Sets the coordinate time of the camera event the ray starts from.
    pub fn with_launch_time(mut self, t: f64) -> Self {
        self.launch_time = t;
        self
    }

    /// Redshift factor g = (k·u)_cam / (k·u)_gas and the path energy at a point whose
    /// photon energies (E_gas, E_local) are `energies` ([`GasMotion::photon_energies`]);
    /// with the gravitational part dropped, g = D_cam (k·u)_local / (k·u)_gas (Doppler
    /// only: the gas against its local ZAMO, times the camera against its local static
    /// observer).
    fn redshift(&self, energies: (f64, f64)) -> Option<(f64, f64)> {
        let shift = GasShift::new(energies)?;
        let camera = if self.emitters.effects.gravitational_redshift {
            Camera::Energy(self.camera_energy)
        } else {
            Camera::Doppler(self.camera_doppler)
        };
        // The photon energy that converts affine parameter to path length in the gas
        // frame. The g⁴ of beaming includes this Doppler-boosted path length; with
        // beaming off, the gas is treated as at rest with the local observer.
        let e_path = if self.emitters.effects.beaming {
            shift.e_gas
        } else {
            shift.e_local
        };
        Some((shift.g(camera)?, e_path))
    }

    /// The gas at `pos` (radius r there) without its turbulence, or `None` where there is
    /// (almost) none; `dl` is the affine length the sample stands for.
    #[allow(clippy::too_many_arguments)]
    fn sample_volume(
        &self,
        disk: &VolumeDisk,
        pos: &Vec4,
        k: &Vec4,
        sheet: f64,
        r: f64,
        dl: f64,
    ) -> Option<VolumeSample> {
        if r < disk.r_in || r > disk.r_max() {
            return None;
        }
        let z = pos[3];
        let (smooth, profile) = disk.smooth_density(r, z);
        if smooth * disk.max_turbulence() < super::volume::GAS_CUT {
            return None;
        }
        let omega = self.emitters.motion.omega(self.spacetime, r);
        let energies =
            self.emitters
                .motion
                .photon_energies(self.spacetime, pos, k, sheet, r, omega)?;
        let (g, e_gas) = self.redshift(energies)?;
        // Azimuth: Kerr–Schild x + iy = (r + ia) sinθ e^{iφ}, so φ = arg(x + iy) − arg(r + ia).
        let phi = match self.spacetime {
            Spacetime::KerrNewman(kn) => pos[2].atan2(pos[1]) - kn.spin.atan2(r),
            _ => pos[2].atan2(pos[1]),
        };
        Some(VolumeSample {
            r,
            phi,
            z,
            omega,
            smooth,
            profile,
            dt: pos[0] - self.launch_time,
            temperature: disk.temperature * profile,
            e_gas,
            g,
            dl,
        })
    }

    /// Calls `sample` for each gas sample on the chord of an accepted step (midpoints of
    /// short sub-intervals), in order along the backward ray, until it returns false;
    /// returns false if it did.
    pub fn volume_chord(
        &self,
        disk: &VolumeDisk,
        from: &RayState,
        to: &RayState,
        dlambda: f64,
        mut sample: impl FnMut(&VolumeSample) -> bool,
    ) -> bool {
        let m = lerp4(&from.pos, &to.pos, 0.5);
        let r_mid = (m[1] * m[1] + m[2] * m[2] + m[3] * m[3]).sqrt();
        // A chord wholly on one side of the slab (|z| > 5H at both ends, H taken at the
        // larger radius) carries no gas: steps are capped so that none jumps the slab.
        let r_far = r_mid + 0.5 * (dlambda * (to.p[1].hypot(to.p[2]).hypot(to.p[3])));
        let h_far = disk.height(r_far.clamp(disk.r_in, disk.r_max()));
        let outside =
            from.pos[3] * to.pos[3] > 0.0 && from.pos[3].abs().min(to.pos[3].abs()) > 5.0 * h_far;
        if outside || r_mid <= 0.5 * disk.r_in || r_mid >= disk.r_max() * 1.2 + 1.0 {
            return true;
        }
        let dx = [
            to.pos[1] - from.pos[1],
            to.pos[2] - from.pos[2],
            to.pos[3] - from.pos[3],
        ];
        let len = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        // Sub-steps resolve H/4 in height (so along the chord H/(4 sin γ) for a
        // path at angle γ to the plane) and 3 % of the radius across (the noise
        // cells are several times larger).
        let h = disk.height(r_mid.clamp(disk.r_in, disk.r_max()));
        let sin_gamma = (dx[2].abs() / len.max(1e-300)).max(1e-3);
        let spacing =
            (0.25 * h / sin_gamma).min(0.03 * r_mid.max(disk.r_in)) * self.emitters.coarseness;
        let n = ((len / spacing).ceil() as usize).clamp(1, 256);
        let dl = dlambda / n as f64;
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            let pos = lerp4(&from.pos, &to.pos, s);
            let k = lerp4(&from.p, &to.p, s);
            let sheet = if s < 0.5 { from.sheet } else { to.sheet };
            let r = self.spacetime.radius(&pos, sheet);
            if let Some(gas) = self.sample_volume(disk, &pos, &k, sheet, r, dl) {
                if !sample(&gas) {
                    return false;
                }
            }
        }
        true
    }
}

impl PixelObserver<'_> {
    /// The opaque thin disk at a crossing of the plane at `pos` with momentum `k`, radius
    /// r on the disk: shades it into the pixel and answers true (absorbed), or false where
    /// the photon's redshift has no value there (the ray passes).
    fn thin_disk(&mut self, pos: &Vec4, k: &Vec4, r: f64) -> bool {
        let Some(thin) = &self.emitters.thin else {
            return false;
        };
        let motion = &self.emitters.motion;
        let omega = motion.omega(self.spacetime, r);
        let energies = motion.photon_energies(self.spacetime, pos, k, 1.0, r, omega);
        let Some((g, _)) = energies.and_then(|e| self.redshift(e)) else {
            return false;
        };
        thin.shade(self.emitters, g, r, &mut self.acc);
        true
    }
}

impl StepObserver for PixelObserver<'_> {
    /// Each length below is turned into an affine step by dividing it by a speed: |k|, as
    /// the caps were tuned, but no more than twice the coordinate speed |dx/dλ|. Where
    /// the two agree within a factor 2 — everywhere but near a horizon — nothing changes
    /// (pictures, and the GPU's agreement with them, are as before; at r ~ 10 M they
    /// differ by tens of %, and the point stars of `kerr-orbiting-ship` moved by 3 % of
    /// the film when |dx/dλ| alone was used). Near a horizon k_μ grows like 1/Δ while
    /// |dx/dλ| stays finite: there the caps are coordinate distances (to a factor 2)
    /// instead of shrinking like Δ (rays at a = 0.99998 with a disk ran out of steps).
    fn max_step(&mut self, state: &RayState, velocity: &Vec4) -> f64 {
        let mut cap = f64::INFINITY;
        let (p, v) = (&state.p, velocity);
        let k_norm = (p[1] * p[1] + p[2] * p[2] + p[3] * p[3]).sqrt();
        let speed = k_norm
            .min(2.0 * (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt())
            .max(1e-12);
        // The Euclidean |x| bounds the Kerr–Schild r from above (r ≤ |x| ≤ √(r² + a²)):
        // good enough to decide whether an emitter is near, at one square root.
        let r_euclid = (state.pos[1] * state.pos[1]
            + state.pos[2] * state.pos[2]
            + state.pos[3] * state.pos[3])
            .sqrt();
        // The disks live in the home region only: nothing to resolve on the far side of
        // the wormhole (R < b₀, where the chart's |x| is small and |p| large) or on the
        // r < 0 sheet.
        let far_side = state.sheet < 0.0
            || matches!(self.spacetime, Spacetime::Ellis(e) if r_euclid < e.throat);
        if let (Some(disk), false) = (&self.emitters.volume, far_side) {
            let r = r_euclid;
            if r > 0.5 * disk.r_in && r < 1.2 * disk.r_max() + 1.0 {
                let rr = r.clamp(disk.r_in, disk.r_max());
                let h = disk.height(rr);
                let slab = 4.0 * h;
                let dz = state.pos[3].abs() - slab;
                // Outside the slab a step may enter it by at most 2H, so it can never jump
                // over it (8H thick); inside, steps of 2H are sampled along the chord every
                // H/4 in `accept`, which resolves the vertical profile and the noise.
                let c = self.emitters.coarseness;
                let step = if self.closed_form {
                    // Exact states, and none outside the band the gas fills (the driver
                    // jumps there, `closed_form_band`): the chords need only be straight
                    // enough. A chord of length L on a path of curvature κ strays from it
                    // by at most L²κ/8, and for light κ ≤ 3M/r² (the orbit equation
                    // u″ + u = 3Mu², u = 1/r: κ = 3Mu⁵/(u² + u′²)^{3/2}). L² = 8 ε H r²/3M
                    // keeps that within ε H, the integrator's own at the inner edge with
                    // its 2H steps, and longer chords farther out (4H at r = 10 M for H/r = 0.015).
                    let m = self.spacetime.scale();
                    (8.0 * CHORD_SAG * h * rr * rr / (3.0 * m))
                        .sqrt()
                        .max(2.0 * h)
                        * c
                } else if dz <= 0.0 {
                    2.0 * h * c
                } else if c > 1.0 {
                    // Preview: the same 2H of entry, but measured vertically along the
                    // ray's current direction (a grazing ray closes in on the slab in a
                    // few steps instead of a geometric series of them); bent rays may
                    // enter deeper than 2H, which the preview accepts.
                    let toward = (-p[3] * state.pos[3].signum()).max(0.0) / k_norm.max(1e-12);
                    (dz + 2.0 * h) / toward.max(1.0 / (4.0 * c))
                } else {
                    dz + 2.0 * h
                };
                cap = cap.min(step / speed);
            }
        }
        if let (Some(thin), false, false) = (&self.emitters.thin, far_side, self.closed_form) {
            let r = r_euclid;
            if r < 1.5 * thin.r_out + 2.0 {
                // Short steps near the plane keep the linear crossing point accurate.
                let step = state.pos[3].abs().max(0.05 * r.abs().max(thin.r_in));
                cap = cap.min(step / speed);
            }
        }
        if let (Some(f), false) = (&self.emitters.formula, far_side) {
            cap = cap.min(f.max_step(r_euclid, speed));
            if self.closed_form {
                let r = self.spacetime.radius(&state.pos, 1.0);
                cap = cap.min(f.closed_form_step(r, speed));
            }
        }
        if let Some(orb) = &self.emitters.orbital {
            let x = &state.pos;
            let r = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
            cap = cap.min(orb.max_step(r) / speed);
        }
        cap
    }

    fn needs_time(&self) -> bool {
        // Only the volume's light-travel time reads t.
        self.emitters
            .volume
            .as_ref()
            .is_some_and(|v| v.light_travel_time)
    }

    fn closed_form(&mut self) -> f64 {
        self.closed_form = true;
        // The volume's gas lies within the Boyer–Lindquist r_max (`sample_volume`), which
        // the closed form knows exactly (its caps in `max_step`, on |x| ≥ r, reach on to
        // 1.2 r_max + 1 for the integrator); 1 % beyond it the ray's state at that radius
        // sees none. The orbital's caps are finite everywhere; the thin disk needs its
        // crossings only.
        let mut sampled: f64 = 0.0;
        if let Some(disk) = &self.emitters.volume {
            sampled = sampled.max(CLOSED_FORM_GAS_MARGIN * disk.r_max());
        }
        if let Some(f) = &self.emitters.formula {
            sampled = sampled.max(CLOSED_FORM_GAS_MARGIN * f.r_cut);
        }
        if self.emitters.orbital.is_some() {
            sampled = f64::INFINITY;
        }
        sampled
    }

    fn closed_form_band(&self) -> Option<f64> {
        // The volume's gas lies within |z| ≤ c r (`VolumeDisk::polar_band`); a thin disk,
        // the plasma or an orbital beside it would need states elsewhere.
        let e = self.emitters;
        if e.thin.is_some() || e.formula.is_some() || e.orbital.is_some() {
            return None;
        }
        e.volume.as_ref().map(|v| v.polar_band())
    }

    fn axisymmetric(&self) -> bool {
        // The [formula] plasma reads r, θ, |x|, z and the ray's k_t, k_φ
        // (`FormulaPlasma::sample_step`); the volume disk's turbulence, the thin disk's
        // crossings (on their own path, `crossings_only`) and an orbital read more.
        let e = self.emitters;
        e.formula.is_some() && e.volume.is_none() && e.thin.is_none() && e.orbital.is_none()
    }

    fn crossings_only(&self) -> Option<std::ops::RangeInclusive<f64>> {
        // The thin disk is axisymmetric: its shading reads r, k_t and k_φ (the gas's g and
        // the flux at r), never the azimuth.
        let e = self.emitters;
        if e.volume.is_some() || e.formula.is_some() || e.orbital.is_some() {
            return None;
        }
        Some(match &e.thin {
            Some(thin) => thin.r_in..=thin.r_out,
            // Nothing in the plane: no crossing is wanted (an empty range).
            None => f64::INFINITY..=0.0,
        })
    }

    fn crossing(&mut self, state: &RayState, r: f64) -> bool {
        match &self.emitters.thin {
            Some(thin) if r >= thin.r_in && r <= thin.r_out => {
                !self.thin_disk(&state.pos, &state.p, r)
            }
            _ => true,
        }
    }

    fn accept(&mut self, from: &RayState, to: &RayState, dlambda: f64) -> bool {
        if let Some(thin) = &self.emitters.thin {
            if let Some((pos, k, r)) = midplane_crossing(self.spacetime, from, to, dlambda) {
                if r >= thin.r_in && r <= thin.r_out {
                    // Absorbed where shaded; where the photon's redshift has no value the
                    // ray goes on (without the other emitters for this step, as ever).
                    return !self.thin_disk(&pos, &k, r);
                }
            }
        }
        if let Some(disk) = &self.emitters.volume {
            let emitters = self.emitters;
            let mut acc = self.acc;
            let mut batch = self.gas;
            let mut go_on = self.volume_chord(disk, from, to, dlambda, |gas| {
                batch.samples[batch.len] = *gas;
                batch.len += 1;
                batch.len < LANES || batch.shade(disk, emitters, &mut acc)
            });
            // An orbital's light on this step lies behind the gas sampled so far.
            if go_on && emitters.orbital.is_some() {
                go_on = batch.shade(disk, emitters, &mut acc);
            }
            self.gas = batch;
            self.acc = acc;
            if !go_on {
                return false;
            }
        }
        if let Some(f) = &self.emitters.formula {
            if !f.sample_step(
                self.spacetime,
                from,
                to,
                dlambda,
                &mut self.acc,
                &mut self.formula_end,
            ) {
                return false;
            }
        }
        if let Some(orb) = &self.emitters.orbital {
            if !orb.sample_chord(from, to, self.emitters.table, &mut self.acc) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spacetime::Direction;

    /// g of gas on a prograde Keplerian orbit at radius r in the plane, for a photon of
    /// energy E = 1 at infinity and angular momentum λ about the axis, received at rest at
    /// infinity (Cunningham & Bardeen 1973; physics-values.md):
    /// g = √(1 − 3/r + 2a r^{−3/2}) / (1 + (a − λ) r^{−3/2}).
    #[test]
    fn keplerian_gas_redshift_matches_the_closed_form() {
        for a in [0.0, 0.9] {
            let st = Spacetime::kerr(1.0, a);
            let motion = GasMotion::new(&st, Direction::Prograde);
            for r in [6.0 * (1.0 + 1e-9), 10.0, 25.0] {
                if r < motion.plunge.unwrap().r_isco {
                    continue;
                }
                // The point (x, y) = (r, a) in the plane is at Boyer–Lindquist radius r
                // (Kerr–Schild x + iy = (r + ia) e^{iφ}); there ξ_φ = (0, −y, x, 0).
                let pos = [0.0, r, a, 0.0];
                for lambda in [0.0, 3.0, -3.0] {
                    // Backward momentum k = −p: k_t = E = 1, k·ξ_φ = x k_y − y k_x = −λ.
                    let k = [1.0, 0.0, -lambda / r, 0.0];
                    let g = gas_redshift(&st, &motion, &pos, &k, 1.0, r, 1.0).unwrap();
                    let x = r.powf(-1.5);
                    let expected = (1.0 - 3.0 / r + 2.0 * a * x).sqrt() / (1.0 + (a - lambda) * x);
                    assert!(
                        (g - expected).abs() < 1e-12,
                        "a = {a}, r = {r}, λ = {lambda}: {g} vs {expected}"
                    );
                }
            }
        }
        // physics-values.md at the Schwarzschild ISCO: 0.707107, 0.888464, 0.587237.
        let st = Spacetime::schwarzschild(1.0);
        let motion = GasMotion::new(&st, Direction::Prograde);
        let r = 6.0 * (1.0 + 1e-12);
        for (lambda, expected) in [(0.0, 0.707107), (3.0, 0.888464), (-3.0, 0.587237)] {
            let k = [1.0, 0.0, -lambda / r, 0.0];
            let g = gas_redshift(&st, &motion, &[0.0, r, 0.0, 0.0], &k, 1.0, r, 1.0).unwrap();
            assert!((g - expected).abs() < 1e-6, "λ = {lambda}: {g}");
        }
    }
}
