//! The volumetric disk: a Gaussian slab in height with scale height H = h r (r/r_in)^flare,
//! a power law in radius with soft edges, a temperature profile, and the turbulence
//! factor exp(c N) of fractal Perlin noise (docs/physics.md, "The disk's density").

use super::crossfade::Crossfade;
use super::{disk_direction, NoiseData};
use crate::noise::Perlin;
use crate::noise_lanes::{Fbm, LaneNoise, LANES};
use crate::page_thorne::DiskFlux;
use crate::thin_disk::{shakura_sunyaev_peak_radius, shakura_sunyaev_shape};
use scene::{CrossfadeBlend, Scene, TemperatureProfile};
use spacetime::{Direction, Spacetime};

/// The volumetric disk.
#[derive(Clone, Debug)]
pub struct VolumeDisk {
    pub r_in: f64,
    pub r_out: f64,
    inner_falloff: f64,
    outer_falloff: f64,
    pub(super) thickness: f64,
    pub(super) flare: f64,
    density_power: f64,
    /// Absorption coefficient per unit density: the mid-plane optical depth at r_in is `opacity`.
    pub kappa: f64,
    pub brightness: f64,
    pub temperature: f64,
    profile: Profile,
    pub noise: Option<NoiseField>,
    pub crossfade: Crossfade,
    /// Frame time, cross-fade rate and rotation switch (to rebuild the cross-fade at
    /// the retarded time of each sample when `light_travel_time` is on).
    pub time: f64,
    pub(super) crossfade_rate: f64,
    pub(super) crossfade_blend: CrossfadeBlend,
    pub(super) rotate: bool,
    /// Sample the pattern at t_camera + (t_sample − t_launch) instead of t_camera.
    pub light_travel_time: bool,
    /// `radial_exact` on RADIAL_CELLS + 1 radii.
    pub(super) table: Vec<[f64; 2]>,
    /// The largest |z|/r at which a sample holds any gas ([`VolumeDisk::polar_band`]).
    band: f64,
}

/// Where the turbulence is looked up: the noise's coordinates before its scales (ln r,
/// z/H(r)), the azimuth φ, the angular velocity Ω of the gas there, and the coordinate
/// time since the camera event (for light-travel time).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoisePoint {
    pub ln_r: f64,
    pub z_over_h: f64,
    pub phi: f64,
    pub omega: f64,
    pub dt: f64,
}

/// Smooth density × largest turbulence factor below which a sample holds no gas.
pub(super) const GAS_CUT: f64 = 1e-7;

/// Cells of the radial lookup table.
const RADIAL_CELLS: usize = 4096;

/// The turbulence's Perlin field and its parameters; the parameters are the GPU's
/// [`NoiseData`] itself (read through `Deref`), so that both back ends hold one copy.
#[derive(Clone, Debug)]
pub struct NoiseField {
    /// The Perlin field, evaluated eight points at a time in f32 (`noise_lanes`; bit for
    /// bit the f32 reference, which the GPU's shader computes too).
    pub lanes: LaneNoise,
    params: NoiseData,
}

impl NoiseField {
    fn new(n: &scene::NoiseSection) -> NoiseField {
        let perlin = Perlin::new(n.seed);
        NoiseField {
            params: NoiseData {
                permutation: perlin.permutation_packed_u32(),
                octaves: n.octaves,
                scale_r: n.scale_r,
                cells_phi: n.cells_phi,
                scale_z: n.scale_z,
                contrast: n.contrast,
                lacunarity: n.lacunarity,
                gain: n.gain,
            },
            lanes: LaneNoise::new(&perlin),
        }
    }

    /// The parameters as the GPU uploads them.
    pub(super) fn data(&self) -> NoiseData {
        self.params.clone()
    }
}

impl std::ops::Deref for NoiseField {
    type Target = NoiseData;
    fn deref(&self) -> &NoiseData {
        &self.params
    }
}

/// A radial temperature profile normalised to peak 1.
#[derive(Clone, Debug)]
enum Profile {
    NovikovThorne(DiskFlux),
    ShakuraSunyaev { r_in: f64, peak: f64 },
    Uniform,
}

impl Profile {
    /// The profile, and a note when the Novikov–Thorne one was asked for but cannot be
    /// built (saying why, and what is used instead).
    fn new(
        kind: TemperatureProfile,
        spacetime: &Spacetime,
        r_in: f64,
        r_out: f64,
        direction: Direction,
    ) -> (Profile, Option<String>) {
        match kind {
            TemperatureProfile::Uniform => (Profile::Uniform, None),
            TemperatureProfile::ShakuraSunyaev => (Profile::shakura(r_in), None),
            // Page–Thorne from the spacetime's own circular orbits (closed form for Kerr).
            TemperatureProfile::NovikovThorne => {
                match DiskFlux::new(spacetime, direction, r_in, r_out) {
                    Ok(flux) => (Profile::NovikovThorne(flux), None),
                    Err(why) => (
                        Profile::shakura(r_in),
                        Some(format!(
                            "disk.temperature_profile = \"novikov-thorne\": no Page–Thorne \
                             profile in this spacetime ({why}); using the Shakura–Sunyaev \
                             shape T ∝ [r⁻³(1 − √(r_in/r))]^(1/4) from r_in = {r_in:.4} instead"
                        )),
                    ),
                }
            }
        }
    }

    /// T ∝ [r⁻³(1 − √(r_in/r))]^{1/4}, divided by its value at the peak radius.
    fn shakura(r_in: f64) -> Profile {
        let peak_r = shakura_sunyaev_peak_radius(r_in);
        Profile::ShakuraSunyaev {
            r_in,
            peak: shakura_sunyaev_shape(peak_r, r_in).max(0.0).powf(0.25),
        }
    }

    fn at(&self, r: f64) -> f64 {
        match self {
            Profile::Uniform => 1.0,
            Profile::NovikovThorne(flux) => flux.temperature_profile(r),
            Profile::ShakuraSunyaev { r_in, peak } => {
                if r <= *r_in {
                    0.0
                } else {
                    shakura_sunyaev_shape(r, *r_in).max(0.0).sqrt().sqrt() / peak
                }
            }
        }
    }
}

/// One sample of the gas along a ray, before the time-dependent turbulence: everything
/// here is fixed by the ray's path (and so can be cached for re-shading, `reshade`).
#[derive(Clone, Copy, Debug, Default)]
pub struct VolumeSample {
    /// Radius, azimuth φ (Boyer–Lindquist-like, see `sample_volume`), height z.
    pub r: f64,
    pub phi: f64,
    pub z: f64,
    /// Keplerian angular velocity at r (rotates the noise pattern).
    pub omega: f64,
    /// Smooth density (no noise) and the temperature profile (peak 1).
    pub smooth: f64,
    pub profile: f64,
    /// Temperature, disk.temperature × profile.
    pub temperature: f64,
    /// Coordinate time of the sample minus that of the camera event (≤ 0 on a backward
    /// ray): the light left the gas this long before it is seen.
    pub dt: f64,
    /// Photon energy in the frame where path lengths are measured (the gas frame, or
    /// the local observer's with beaming off), for the camera-normalised photon; and g.
    pub e_gas: f64,
    pub g: f64,
    /// Affine-parameter length of the sub-step the sample stands for.
    pub dl: f64,
}

impl VolumeDisk {
    /// The disk, and a note when its temperature profile is not the one asked for.
    pub fn new(scene: &Scene, spacetime: &Spacetime) -> (VolumeDisk, Option<String>) {
        let d = &scene.disk;
        let r_in = super::inner_radius(scene, spacetime);
        let direction = disk_direction(scene);
        let h_in = d.thickness * r_in;
        let n = &d.noise;
        let r_max = d.outer + 3.0 * d.outer_falloff;
        let (profile, note) =
            Profile::new(d.temperature_profile, spacetime, r_in, r_max, direction);
        let mut disk = VolumeDisk {
            r_in,
            r_out: d.outer,
            inner_falloff: d.inner_falloff,
            outer_falloff: d.outer_falloff,
            thickness: d.thickness,
            flare: d.flare,
            density_power: d.density_power,
            kappa: d.opacity / ((2.0 * std::f64::consts::PI).sqrt() * h_in),
            brightness: d.brightness,
            temperature: d.temperature,
            profile,
            noise: n.enabled.then(|| NoiseField::new(n)),
            crossfade: Crossfade::new(scene.time.t, d.crossfade_rate, d.rotate, d.crossfade_blend),
            time: scene.time.t,
            crossfade_rate: d.crossfade_rate,
            crossfade_blend: d.crossfade_blend,
            rotate: d.rotate,
            light_travel_time: scene.effects.light_travel_time,
            table: Vec::new(),
            band: 1.0,
        };
        disk.build_table();
        disk.band = disk.gas_band();
        (disk, note)
    }

    /// Scale height H(r) = thickness · r · (r/r_in)^flare.
    pub fn height(&self, r: f64) -> f64 {
        if self.flare == 0.0 {
            self.thickness * r
        } else {
            self.thickness * r * (r / self.r_in).powf(self.flare)
        }
    }

    /// |cos θ| beyond which no sample holds gas: `sample_volume` drops a sample whose
    /// smooth density times the largest turbulence factor is below [`GAS_CUT`], and at
    /// radius r that is |z| > H(r) √(2 ln(ρ_r(r) T_max / GAS_CUT)) for the radial factor
    /// ρ_r of the tabulated radii (z = r cos θ in Kerr–Schild coordinates). A closed-form
    /// ray moves through the rest of the sphere it samples without states
    /// (`StepObserver::closed_form_band`). Plus 2 % for the table's linear interpolation
    /// between its radii.
    pub fn polar_band(&self) -> f64 {
        self.band
    }

    fn gas_band(&self) -> f64 {
        let cells = self.table.len().max(2) - 1;
        let turbulence = self.max_turbulence();
        let mut band: f64 = 0.0;
        for (i, [radial, _]) in self.table.iter().enumerate() {
            let r = self.r_in + (self.r_max() - self.r_in) * i as f64 / cells as f64;
            let peak = radial * turbulence / GAS_CUT;
            if peak > 1.0 {
                let z = self.height(r) * (2.0 * peak.ln()).sqrt();
                band = band.max(z / r);
            }
        }
        (1.02 * band).min(1.0)
    }

    /// Radial extent including the soft outer edge.
    pub fn r_max(&self) -> f64 {
        self.r_out + 3.0 * self.outer_falloff
    }

    /// The radial part of the density (power law × soft edges) and the temperature
    /// profile at radius r, computed directly (see `radial_table` for the fast path).
    fn radial_exact(&self, r: f64) -> [f64; 2] {
        if r < self.r_in || r > self.r_max() {
            return [0.0, 0.0];
        }
        let inner = if self.inner_falloff > 0.0 {
            let s = ((r - self.r_in) / self.inner_falloff).clamp(0.0, 1.0);
            s * s * (3.0 - 2.0 * s)
        } else {
            1.0
        };
        let outer = if r > self.r_out && self.outer_falloff > 0.0 {
            (-((r - self.r_out) / self.outer_falloff).powi(2)).exp()
        } else if r > self.r_out {
            0.0
        } else {
            1.0
        };
        [
            (r / self.r_in).powf(self.density_power) * inner * outer,
            self.profile.at(r),
        ]
    }

    /// Tabulates `radial_exact` on a uniform grid from r_in to r_max (both factors are
    /// smooth, so linear interpolation in 4096 cells is exact to ~10⁻⁶ and spares a
    /// power and a fourth root per sample).
    fn build_table(&mut self) {
        let n = RADIAL_CELLS;
        self.table = (0..=n)
            .map(|i| {
                self.radial_exact(self.r_in + (self.r_max() - self.r_in) * i as f64 / n as f64)
            })
            .collect();
    }

    /// Radial density factor and temperature profile at r, interpolated.
    fn radial(&self, r: f64) -> [f64; 2] {
        if r < self.r_in || r > self.r_max() || self.table.is_empty() {
            return [0.0, 0.0];
        }
        let x = (r - self.r_in) / (self.r_max() - self.r_in) * RADIAL_CELLS as f64;
        let i = (x.floor() as usize).min(RADIAL_CELLS - 1);
        let f = x - i as f64;
        let (a, b) = (self.table[i], self.table[i + 1]);
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    }

    /// Smooth density (no noise) at radius r, height z, and the temperature profile.
    pub(super) fn smooth_density(&self, r: f64, z: f64) -> (f64, f64) {
        let [radial, temperature] = self.radial(r);
        if radial == 0.0 {
            return (0.0, temperature);
        }
        let h = self.height(r);
        (radial * (-0.5 * (z / h).powi(2)).exp(), temperature)
    }

    /// The cross-fade at which a sample `dt` before the camera's time is seen: the
    /// frame's own, or with `light_travel_time` the one at the retarded time t + dt.
    pub fn crossfade_at(&self, dt: f64) -> Crossfade {
        if self.light_travel_time {
            Crossfade::new(
                self.time + dt,
                self.crossfade_rate,
                self.rotate,
                self.crossfade_blend,
            )
        } else {
            self.crossfade
        }
    }

    /// Noise factor exp(contrast · fBm) of the turbulence at (r, φ, z), cross-faded
    /// between the two copies, each rotated back by Ω(r)·t to where the gas was at t = 0:
    /// the f64 reference of [`Self::turbulence_lanes`], which the renderer uses.
    #[cfg(test)]
    pub fn turbulence(&self, r: f64, phi: f64, z: f64, omega: f64, crossfade: &Crossfade) -> f64 {
        let Some(nf) = &self.noise else { return 1.0 };
        let h = self.height(r);
        let u_r = r.ln() * nf.scale_r;
        let u_z = z / h * nf.scale_z;
        let mut value = 0.0;
        for (i, (w, t)) in crossfade.copies.iter().enumerate() {
            if *w <= 1e-6 {
                continue;
            }
            let phi0 = phi - omega * t;
            let u_phi = (phi0 / std::f64::consts::TAU).rem_euclid(1.0) * nf.cells_phi as f64;
            // The second copy is offset so the two patterns are independent.
            let offset = 37.0 * i as f64;
            let n = nf.lanes.perlin().fbm_periodic_x(
                [u_phi, u_r + offset, u_z],
                nf.cells_phi as i32,
                nf.octaves,
                nf.lacunarity,
                nf.gain,
            );
            value += w * n;
        }
        (nf.contrast * value).exp()
    }

    /// [`Self::turbulence`] at up to [`LANES`] points at once, with the fBm of the eight
    /// in f32 lanes (`noise_lanes`; the f32 and f64 noise agree to ~10⁻⁶ of its range).
    /// Each point's cross-fade is the disk's, or with light-travel time the one at its
    /// retarded time. Lanes beyond `points.len()` are 1.
    pub fn turbulence_lanes(&self, points: &[NoisePoint]) -> [f64; LANES] {
        let mut out = [1.0f64; LANES];
        let Some(nf) = &self.noise else {
            return out;
        };
        let n_points = points.len().min(LANES);
        let points = &points[..n_points];
        let fbm = Fbm {
            period: nf.cells_phi as i32,
            octaves: nf.octaves,
            lacunarity: nf.lacunarity as f32,
            gain: nf.gain as f32,
        };
        let mut value = [0.0f64; LANES];
        let mut base = [[0.0f32; LANES]; 3];
        let mut u_r = [0.0f64; LANES];
        for (l, q) in points.iter().enumerate() {
            u_r[l] = q.ln_r * nf.scale_r;
            base[2][l] = (q.z_over_h * nf.scale_z) as f32;
        }
        let mut fades = [self.crossfade; LANES];
        if self.light_travel_time {
            for (l, q) in points.iter().enumerate() {
                fades[l] = self.crossfade_at(q.dt);
            }
        }
        for i in 0..2 {
            if fades[..n_points].iter().all(|f| f.copies[i].0 <= 1e-6) {
                continue;
            }
            let mut p = base;
            // The second copy is offset so the two patterns are independent.
            let offset = 37.0 * i as f64;
            for (l, q) in points.iter().enumerate() {
                let phi0 = q.phi - q.omega * fades[l].copies[i].1;
                // rem_euclid(1) exactly (x − trunc x is exact), without the fmod call.
                let x = phi0 / std::f64::consts::TAU;
                let mut frac = x - (x as i64) as f64;
                if frac < 0.0 {
                    frac += 1.0;
                }
                p[0][l] = (frac * nf.cells_phi as f64) as f32;
                p[1][l] = (u_r[l] + offset) as f32;
            }
            let n = nf.lanes.fbm_periodic_x(&p, fbm);
            for l in 0..n_points {
                let w = fades[l].copies[i].0;
                // As `turbulence`: a copy of (nearly) zero weight is left out.
                if w > 1e-6 {
                    value[l] += w * n[l] as f64;
                }
            }
        }
        for l in 0..n_points {
            out[l] = (nf.contrast * value[l]).exp();
        }
        out
    }

    /// The largest noise factor exp(1.2 c W), W the cross-fade's largest weight sum (for
    /// skipping empty space cheaply; its inverse bounds the factor from below).
    pub fn max_turbulence(&self) -> f64 {
        let w = Crossfade::max_weight_sum(self.rotate, self.crossfade_blend);
        self.noise
            .as_ref()
            .map_or(1.0, |nf| (nf.contrast * 1.2 * w).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{InnerEdge, SpacetimeKind};

    /// The eight-lane f32 turbulence the renderer uses against the f64 reference, at
    /// points across the disk, with the cross-fade of the frame's time and with each
    /// point's retarded time (light-travel time), in batches of 1 to 8 points.
    #[test]
    fn lane_turbulence_matches_the_f64_reference() {
        for light_travel_time in [false, true] {
            let mut scene = Scene::default();
            scene.disk.noise.octaves = 6;
            scene.time.t = 123.4;
            scene.effects.light_travel_time = light_travel_time;
            let st = scene.build_spacetime().unwrap();
            let (disk, _) = VolumeDisk::new(&scene, &st);
            let mut worst = 0.0f64;
            let mut spread = (f64::MAX, 0.0f64);
            for batch in 0..60 {
                let n = 1 + batch % LANES;
                let points: Vec<(f64, f64, f64, f64, f64)> = (0..n)
                    .map(|l| {
                        let k = (batch * LANES + l) as f64;
                        let r = 3.0 + 20.0 * ((k * 0.618_034) % 1.0);
                        let phi = std::f64::consts::TAU * ((k * 0.754_877_7) % 1.0) - 1.0;
                        let z = (2.0 * ((k * 0.569_840_3) % 1.0) - 1.0) * disk.height(r);
                        (
                            r,
                            phi,
                            z,
                            1.0 / (r.powf(1.5) + 0.9),
                            -40.0 * ((k * 0.3) % 1.0),
                        )
                    })
                    .collect();
                let lanes: Vec<NoisePoint> = points
                    .iter()
                    .map(|&(r, phi, z, omega, dt)| NoisePoint {
                        ln_r: r.ln(),
                        z_over_h: z / disk.height(r),
                        phi,
                        omega,
                        dt,
                    })
                    .collect();
                let got = disk.turbulence_lanes(&lanes);
                for (l, &(r, phi, z, omega, dt)) in points.iter().enumerate() {
                    let want = disk.turbulence(r, phi, z, omega, &disk.crossfade_at(dt));
                    worst = worst.max((got[l] / want - 1.0).abs());
                    spread = (spread.0.min(want), spread.1.max(want));
                }
                assert!(got[n..].iter().all(|&t| t == 1.0), "unused lanes are 1");
            }
            // f32 coordinates (≈ 6·10⁻⁸ of ≈ 40 cells) and f32 sums: ~10⁻⁵ of the factor.
            assert!(worst < 2e-5, "worst relative difference {worst:e}");
            assert!(
                spread.1 > 2.0 * spread.0,
                "the points see the pattern: {spread:?}"
            );
        }
    }

    /// A Schwarzschild volume disk from r_in = 6 to r_out = 20 with soft edges 1.5 and 4
    /// wide, H/r = 0.05 flaring as (r/r_in)^{1/2}, density ∝ (r/r_in)^{−3/2}.
    fn disk(profile: TemperatureProfile) -> (VolumeDisk, Option<String>) {
        let mut scene = Scene::default();
        scene.spacetime.kind = SpacetimeKind::Schwarzschild;
        let d = &mut scene.disk;
        d.inner = InnerEdge::Radius(6.0);
        d.outer = 20.0;
        d.inner_falloff = 1.5;
        d.outer_falloff = 4.0;
        d.thickness = 0.05;
        d.flare = 0.5;
        d.density_power = -1.5;
        d.temperature_profile = profile;
        let st = scene.build_spacetime().unwrap();
        VolumeDisk::new(&scene, &st)
    }

    /// docs/physics.md, "The disk's density": a Gaussian in height with scale height
    /// H = h r (r/r_in)^flare, the power law (r/r_in)^p, the smoothstep s²(3 − 2s) inner
    /// edge (s = (r − r_in)/w_in) and the Gaussian outer edge exp(−((r − r_out)/w_out)²).
    #[test]
    fn density_is_the_gaussian_slab_with_power_law_and_soft_edges() {
        let (d, _) = disk(TemperatureProfile::Uniform);
        let height = |r: f64| 0.05 * r * (r / 6.0f64).sqrt();
        // (r, z in units of H, expected smooth density), worked by hand:
        let cases: [(f64, f64, f64); 3] = [
            // Half-way up the inner edge: s = 1/2, smoothstep 1/2; (9/8)^{−3/2}; z = H.
            (6.75, 1.0, 0.5 * (8.0f64 / 9.0).powf(1.5) * (-0.5f64).exp()),
            // Past the inner edge, inside r_out: 2^{−3/2} in the mid-plane.
            (12.0, 0.0, 1.0 / 8.0f64.sqrt()),
            // One outer-edge width past r_out: 4^{−3/2} e^{−1}; z = 2H: e^{−2}.
            (24.0, 2.0, 0.125 * (-3.0f64).exp()),
        ];
        for (r, zh, expected) in cases {
            let h = height(r);
            assert!((d.height(r) / h - 1.0).abs() < 1e-14, "H({r})");
            let exact = d.radial_exact(r)[0] * (-0.5 * zh * zh).exp();
            assert!(
                (exact / expected - 1.0).abs() < 1e-13,
                "r = {r}: {exact} vs {expected}"
            );
            // The interpolated table the renderer reads (4096 cells from r_in to r_max).
            let (smooth, _) = d.smooth_density(r, zh * h);
            assert!(
                (smooth / expected - 1.0).abs() < 1e-4,
                "r = {r}: {smooth} vs {expected}"
            );
        }
        assert_eq!(d.smooth_density(5.9, 0.0).0, 0.0);
        assert_eq!(d.smooth_density(20.0 + 3.0 * 4.0 + 0.1, 0.0).0, 0.0);
    }

    /// The absorption coefficient makes the optical depth through the mid-plane at r_in
    /// (without the soft inner edge) the scene's `disk.opacity`: κ ∫ e^{−z²/2H²} dz =
    /// κ √(2π) H, here summed over z numerically.
    #[test]
    fn opacity_is_the_vertical_optical_depth_at_the_inner_edge() {
        let mut scene = Scene::default();
        scene.disk.inner_falloff = 0.0;
        scene.disk.opacity = 2.5;
        let st = scene.build_spacetime().unwrap();
        let (d, _) = VolumeDisk::new(&scene, &st);
        let r = d.r_in * (1.0 + 1e-9);
        let h = d.height(r);
        let n = 4000;
        let dz = 16.0 * h / n as f64;
        let tau: f64 = (0..n)
            .map(|i| d.kappa * d.smooth_density(r, -8.0 * h + (i as f64 + 0.5) * dz).0 * dz)
            .sum();
        assert!((tau / 2.5 - 1.0).abs() < 1e-6, "τ = {tau}");
    }

    /// Shakura–Sunyaev: T ∝ [r⁻³(1 − √(r_in/r))]^{1/4}, 1 at its peak 49 r_in/36; at
    /// r = 2 r_in the ratio of the bracket to its peak value (36/49)³/7 is
    /// (1 − 1/√2)/8 · 7 (49/36)³. Novikov–Thorne at a = 0 from the ISCO: T ∝ F^{1/4} with
    /// F(9) = 1.346312e−5 and F(12) = 1.168421e−5 (physics-values.md).
    #[test]
    fn temperature_profiles_follow_their_closed_forms() {
        let (d, note) = disk(TemperatureProfile::ShakuraSunyaev);
        assert!(note.is_none());
        let at_two = ((1.0 - 0.5f64.sqrt()) / 8.0 * 7.0 * (49.0f64 / 36.0).powi(3)).powf(0.25);
        assert!((d.radial_exact(12.0)[1] - at_two).abs() < 1e-14);
        assert!((d.radial_exact(49.0 / 6.0)[1] - 1.0).abs() < 1e-14);
        assert_eq!(d.radial_exact(6.0)[1], 0.0);

        let mut scene = Scene::default();
        scene.spacetime.kind = SpacetimeKind::Schwarzschild;
        let st = scene.build_spacetime().unwrap();
        let (nt, note) = VolumeDisk::new(&scene, &st);
        assert!(note.is_none());
        let ratio = nt.radial_exact(12.0)[1] / nt.radial_exact(9.0)[1];
        let expected = (1.168421e-5f64 / 1.346312e-5).powf(0.25);
        assert!((ratio - expected).abs() < 1e-6, "{ratio} vs {expected}");
        // A spacetime without circular orbits falls back to the Shakura–Sunyaev shape.
        let mut scene = Scene::default();
        scene.spacetime.kind = SpacetimeKind::Flat;
        scene.disk.inner = InnerEdge::Radius(6.0);
        let st = scene.build_spacetime().unwrap();
        let (flat, note) = VolumeDisk::new(&scene, &st);
        assert!(note.unwrap().contains("Shakura–Sunyaev"));
        assert!((flat.radial_exact(12.0)[1] - at_two).abs() < 1e-14);
    }

    /// The polar band holds every sample with gas: over the radii (the interpolated
    /// radial factor, as samples see it) no point with |z| > c r has smooth density ×
    /// largest turbulence at or above the cut, while within 0.9 c r some point does (the
    /// band is not loose) — for the flaring test disk and for the default scene's
    /// (c = 0.0932: H/r = 0.015 times 6.09 scale heights, where the density peaks, plus
    /// 2 %).
    #[test]
    fn polar_band_holds_every_sample_with_gas() {
        let text = scene::presets::find("interstellar").unwrap();
        let default = Scene::from_toml_with_overrides(text, "t", &[]).unwrap();
        let st = default.build_spacetime().unwrap();
        for (name, d) in [
            ("test disk", disk(TemperatureProfile::Uniform).0),
            ("default", VolumeDisk::new(&default, &st).0),
        ] {
            let c = d.polar_band();
            let t = d.max_turbulence();
            let mut inside = false;
            for i in 0..=2000 {
                let r = d.r_in + (d.r_max() - d.r_in) * i as f64 / 2000.0;
                for k in 0..=200 {
                    let ct = k as f64 / 200.0;
                    let z = r * ct;
                    let gas = d.smooth_density(r, z).0 * t >= GAS_CUT;
                    if ct > c {
                        assert!(
                            !gas,
                            "{name}: gas at r = {r}, cos θ = {ct} beyond the band {c}"
                        );
                    } else if ct > 0.9 * c && gas {
                        inside = true;
                    }
                }
            }
            assert!(inside, "{name}: no gas within 10 % of the band {c}");
            if name == "default" {
                assert!((c - 0.0932).abs() < 5e-4, "default band {c}");
            }
        }
    }
}
