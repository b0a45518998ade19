//! Re-shading a fixed camera: trace every ray once, shade it for every frame.
//!
//! When only the disk turns (and shading-only keys change) the geodesics do not change,
//! so neither do the points where a ray samples the gas, nor the redshift g, the path
//! length per sample, the smooth density or the temperature profile there. The tracing
//! pass ([`ShadingCache::build`]) follows each ray with the same step control and chord
//! sub-sampling as the renderer ([`PixelObserver`]) and records, per gas sample,
//! (r, ln r, z/H, φ, Ω, ρ_smooth·E_gas·Δλ, temperature profile, g, Δt) in f32 (36 bytes),
//! and per ray its fate and sky radiance. A frame ([`ShadingCache::shade`]) then evaluates only
//! the time-dependent turbulence exp(c·fBm(φ − Ω t, r, z)) and the emission–absorption
//! sum
//!   I = Σ_i S_i (1 − e^{−Δτ_i}) Π_{j<i} e^{−Δτ_j},  Δτ_i = κ ρ_i E_gas,i Δλ_i,
//! in the same order as the renderer, stopping where the renderer stops (transmittance
//! below 10⁻⁴), so a frame is the full render up to f32 rounding of the cached values.
//!
//! Shading-only keys (may differ between frames; everything else must be the same in
//! every frame, or each frame is rendered in full): `time.t`, `disk.temperature`,
//! `disk.brightness`, `disk.opacity`, `disk.crossfade_rate`, `disk.noise.*` except
//! `enabled` and `contrast` (both decide which samples carry gas), every `sky.*` key
//! (an escaped ray's direction is fixed; the radiance is looked up again when the sky
//! changes) and every `post.*` key (applied to the film afterwards). Scenes with a thin
//! disk or a hydrogen orbital are not cached (nothing in them changes with time).
//!
//! Memory: the tracing pass need not record a ray beyond the point where it is opaque in
//! every frame. With |fBm| ≤ 1.04 < 1.2 and cross-fade weights summing to at most W (√2
//! for the equal-power blend, at mid-fade; 1 for the linear one) the turbulence is at least
//! e^{−1.2cW}, so the optical depth so far is at least τ_min = Σ κ_min e^{−1.2cW} ρ_smooth
//! E Δλ (κ_min from
//! the smallest opacity of any frame); once τ_min > ln 10⁴ + 1 every frame has stopped
//! and the ray is cut there. Beyond that the cache is capped by a byte budget.

use crate::renderer::{add_sample, finish_row, merge, Channels, Frame, Renderer, RowLaunch, Stats};
use emission::emitters::{Accumulated, Emitters, NoisePoint, PixelObserver, MIN_TRANSMITTANCE};
use emission::noise_lanes::LANES;
use emission::sky::Sky;
use scene::{Scene, SceneError};
use spacetime::{Fate, RayState, StepObserver};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A shaded row: linear colour, (bolometric, g, r), counts.
type ShadedRow = (Vec<[f32; 3]>, Vec<[f32; 4]>, Stats);

/// One gas sample of a ray, time-independent parts only (36 bytes).
#[derive(Clone, Copy, Debug)]
struct CachedSample {
    r: f32,
    /// ln r and z / H(r): the turbulence's radial and vertical coordinates before the
    /// noise's scales (shading-only keys) multiply them, kept so that a frame spends no
    /// logarithm or disk height per sample.
    ln_r: f32,
    z_over_h: f32,
    phi: f32,
    omega: f32,
    /// ρ_smooth · E_gas · Δλ: Δτ = κ · turbulence · this.
    column: f32,
    profile: f32,
    g: f32,
    /// Coordinate time since the camera event (≤ 0), for `effects.light_travel_time`.
    dt: f32,
}

/// One ray: its samples are `samples[start..end]` of its row.
#[derive(Clone, Copy, Debug)]
struct CachedRay {
    /// Pixel column.
    x: u32,
    end: u32,
    /// Escaped (not cut as opaque): direction of the sky it sees and which sky.
    sky: Option<([f32; 3], i8)>,
    /// Radiance of that sky direction with the cache's own sky, shifted.
    radiance: [f64; 3],
    /// The sky's shift along this ray (g for colour, g for brightness; `Renderer::sky_shift`).
    sky_shift: [f32; 2],
}

#[derive(Default)]
struct RowCache {
    rays: Vec<CachedRay>,
    samples: Vec<CachedSample>,
    stats: Stats,
}

/// The traced rays of one camera, ready to be shaded at any time.
pub struct ShadingCache {
    renderer: Renderer,
    scene: Scene,
    /// The smallest `disk.opacity` a frame may have: rays were cut where they are opaque
    /// at this opacity.
    min_opacity: f64,
    rows: Vec<RowCache>,
    /// Bytes held by the rays and samples.
    pub bytes: usize,
    /// Gas samples held.
    pub samples: usize,
    /// Counts of the tracing pass.
    pub stats: Stats,
}

/// Why a cache could not be used.
#[derive(Debug, Clone)]
pub enum CacheError {
    /// The frames differ in a key that changes ray paths (named), or the scene has an
    /// emitter that is not cached.
    NotShadingOnly(String),
    /// More than the byte budget would be needed.
    TooLarge {
        budget: usize,
        needed_at_least: usize,
    },
    /// The scene cannot be rendered.
    Scene(String),
    /// Stopped by the stop flag.
    Interrupted,
}

impl std::fmt::Display for CacheError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CacheError::NotShadingOnly(why) => write!(f, "{why}"),
            CacheError::TooLarge {
                budget,
                needed_at_least,
            } => write!(
                f,
                "the ray cache would need more than {:.2} GiB (at least {:.2} GiB); raise --cache-memory",
                *budget as f64 / (1u64 << 30) as f64,
                *needed_at_least as f64 / (1u64 << 30) as f64
            ),
            CacheError::Scene(e) => write!(f, "{e}"),
            CacheError::Interrupted => write!(f, "interrupted"),
        }
    }
}

/// Whether turning `scene`'s camera about the spin axis turns its rays with it, so that
/// `camera.azimuth` is a shading-only key: the spacetime is axisymmetric about z (every
/// built-in one; a typed-in metric may depend on φ), the camera looks along its own
/// radial direction (a `target` is a fixed Cartesian point) and its motion is given in
/// its local frame (a `four_velocity` is in fixed Cartesian components). Then the rays
/// of the camera at azimuth φ₀ + Δ are those at φ₀ turned by Δ about z: every gas sample's
/// r, z, g, Δt and path length are the same, its azimuth is φ + Δ, and the sky is looked
/// up in the direction turned by Δ.
pub fn azimuth_turns_rays(scene: &Scene) -> bool {
    scene.spacetime.kind != scene::SpacetimeKind::Custom
        && scene.camera.target.is_none()
        && scene.camera.four_velocity.is_none()
}

/// The scene with every shading-only key set to `base`'s value.
fn geometry_of(scene: &Scene, base: &Scene) -> Scene {
    let mut s = scene.clone();
    if azimuth_turns_rays(scene) && azimuth_turns_rays(base) {
        s.camera.azimuth = base.camera.azimuth;
    }
    s.time = base.time.clone();
    // The cache samples uniformly: adaptive refinement's keys do not reach it.
    s.image.adaptive = base.image.adaptive;
    s.image.max_spp = base.image.max_spp;
    s.image.adaptive_threshold = base.image.adaptive_threshold;
    s.disk.temperature = base.disk.temperature;
    s.disk.brightness = base.disk.brightness;
    s.disk.opacity = base.disk.opacity;
    s.disk.crossfade_rate = base.disk.crossfade_rate;
    let (enabled, contrast) = (s.disk.noise.enabled, s.disk.noise.contrast);
    s.disk.noise = base.disk.noise.clone();
    s.disk.noise.enabled = enabled;
    s.disk.noise.contrast = contrast;
    s.sky = base.sky.clone();
    s.post = base.post.clone();
    s.animation = None;
    s
}

/// First dotted key where two tables differ.
fn first_difference(a: &toml::Table, b: &toml::Table, prefix: &str) -> Option<String> {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    for k in keys {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (a.get(k), b.get(k)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                if let Some(p) = first_difference(x, y, &path) {
                    return Some(p);
                }
            }
            (x, y) if x != y => return Some(path),
            _ => {}
        }
    }
    None
}

/// Whether the frames of an animation can share one ray cache: every frame equals the
/// first in everything but shading-only keys, and the scene has no thin disk or
/// orbital. The error names the key (or emitter) that prevents it.
pub fn check_shading_only(frames: &[Scene]) -> Result<(), String> {
    let Some(first) = frames.first() else {
        return Ok(());
    };
    if first.disk.enabled && first.disk.model == scene::DiskModel::Thin {
        return Err("the thin disk is not re-shaded (it does not change with time)".into());
    }
    if first.orbital.enabled {
        return Err("the hydrogen orbital is not re-shaded (it does not change with time)".into());
    }
    if first.formula.as_ref().is_some_and(|f| f.enabled) {
        return Err("the [formula] plasma is not re-shaded (it does not change with time)".into());
    }
    let base = geometry_of(first, first).resolved();
    for (k, f) in frames.iter().enumerate().skip(1) {
        let g = geometry_of(f, first).resolved();
        if g != base {
            let ta = toml::Table::try_from(&base).unwrap_or_default();
            let tb = toml::Table::try_from(&g).unwrap_or_default();
            let key = first_difference(&ta, &tb, "").unwrap_or_else(|| "?".into());
            return Err(format!(
                "`{key}` changes between frames 0 and {k} and moves the rays (only time.t, disk.temperature, disk.brightness, disk.opacity, disk.crossfade_rate, disk.noise.* except enabled and contrast, sky.* and post.* keep them, and camera.azimuth where the camera has no target and no four_velocity and the metric is a built-in one)"
            ));
        }
    }
    Ok(())
}

/// Follows a ray like [`PixelObserver`] (the same step limits and chord samples) and
/// records the gas samples instead of shading them.
struct Recorder<'a> {
    inner: PixelObserver<'a>,
    samples: Vec<CachedSample>,
    /// Lower bound of the optical depth so far, and its factor per unit column.
    tau_min: f64,
    tau_floor: f64,
    opaque: bool,
}

/// τ_min beyond which every frame has stopped the ray: ln(1/MIN_TRANSMITTANCE) + 1.
fn tau_cut() -> f64 {
    (1.0 / MIN_TRANSMITTANCE).ln() + 1.0
}

impl StepObserver for Recorder<'_> {
    fn max_step(&mut self, state: &RayState, velocity: &spacetime::linalg::Vec4) -> f64 {
        self.inner.max_step(state, velocity)
    }

    fn closed_form(&mut self) -> f64 {
        self.inner.closed_form()
    }

    fn closed_form_band(&self) -> Option<f64> {
        self.inner.closed_form_band()
    }

    fn accept(&mut self, from: &RayState, to: &RayState, dlambda: f64) -> bool {
        let Some(disk) = &self.inner.emitters.volume else {
            return true;
        };
        let samples = &mut self.samples;
        let tau_min = &mut self.tau_min;
        let floor = self.tau_floor;
        let cut = tau_cut();
        let go_on = self.inner.volume_chord(disk, from, to, dlambda, |gas| {
            let column = gas.smooth * gas.e_gas * gas.dl;
            samples.push(CachedSample {
                r: gas.r as f32,
                ln_r: gas.r.ln() as f32,
                z_over_h: (gas.z / disk.height(gas.r)) as f32,
                phi: gas.phi as f32,
                omega: gas.omega as f32,
                column: column as f32,
                profile: gas.profile as f32,
                g: gas.g as f32,
                dt: gas.dt as f32,
            });
            *tau_min += floor * column;
            *tau_min <= cut
        });
        if !go_on {
            self.opaque = true;
        }
        go_on
    }
}

impl ShadingCache {
    /// Traces every ray of `scene` (the first frame) and records its samples.
    /// `min_opacity` is the smallest `disk.opacity` of any frame to be shaded (it bounds
    /// how far a ray must be followed); `budget` caps the bytes held. Rows not yet begun
    /// are skipped once `keep_going` turns false, and the build is then `Interrupted`.
    pub fn build(
        scene: &Scene,
        min_opacity: f64,
        tolerance: f64,
        budget: usize,
        keep_going: &(dyn Fn() -> bool + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<ShadingCache, CacheError> {
        use rayon::prelude::*;
        check_shading_only(std::slice::from_ref(scene)).map_err(CacheError::NotShadingOnly)?;
        // Adaptive refinement is not cached: re-shaded frames have the first pass's
        // uniform samples (`image.spp`).
        let renderer = Renderer::new(scene)
            .map_err(CacheError::Scene)?
            .without_refinement();
        let (w, h) = (renderer.width(), renderer.height());
        let spp = renderer.spp();
        let tau_floor = match &renderer.emitters.volume {
            Some(v) if scene.disk.opacity > 0.0 => {
                v.kappa * (min_opacity / scene.disk.opacity) / v.max_turbulence()
            }
            _ => 0.0,
        };
        let bytes = AtomicUsize::new(0);
        let over = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let rows: Vec<RowCache> = (0..h)
            .into_par_iter()
            .map(|y| {
                if over.load(Ordering::Relaxed) || !keep_going() {
                    return RowCache::default();
                }
                let row = Self::trace_row(&renderer, y, spp, tau_floor, tolerance);
                let b = row.rays.len() * std::mem::size_of::<CachedRay>()
                    + row.samples.len() * std::mem::size_of::<CachedSample>();
                if bytes.fetch_add(b, Ordering::Relaxed) + b > budget {
                    over.store(true, Ordering::Relaxed);
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                row
            })
            .collect();
        let bytes = bytes.into_inner();
        if over.into_inner() {
            return Err(CacheError::TooLarge {
                budget,
                needed_at_least: bytes,
            });
        }
        if !keep_going() {
            return Err(CacheError::Interrupted);
        }
        let mut stats = Stats {
            spp,
            ..Default::default()
        };
        let mut samples = 0;
        for r in &rows {
            merge(&mut stats, &r.stats);
            samples += r.samples.len();
        }
        let _ = w;
        Ok(ShadingCache {
            renderer,
            scene: scene.clone(),
            min_opacity,
            rows,
            bytes,
            samples,
            stats,
        })
    }

    fn trace_row(
        renderer: &Renderer,
        y: usize,
        spp: u32,
        tau_floor: f64,
        tolerance: f64,
    ) -> RowCache {
        let mut row = RowCache::default();
        let RowLaunch {
            starts,
            energies,
            dopplers,
            slots,
        } = renderer.launch_row(y, spp, &mut row.stats);
        let mut observers: Vec<Recorder> = starts
            .iter()
            .map(|ray| Recorder {
                inner: renderer.pixel_observer(ray),
                samples: Vec::new(),
                tau_min: 0.0,
                tau_floor,
                opaque: false,
            })
            .collect();
        let (results, _) = spacetime::kerr_rays::trace_many_with(
            renderer.method,
            &renderer.spacetime,
            &starts,
            &renderer.options,
            &mut observers,
        );
        for (((res, obs), &x), (&e_cam, &doppler)) in results
            .iter()
            .zip(observers)
            .zip(&slots)
            .zip(energies.iter().zip(&dopplers))
        {
            let (g_color, g_beam) = renderer.sky_shift(e_cam, doppler, res.end.p[0]);
            row.stats.rays += 1;
            row.stats.steps += res.steps as u64;
            row.stats.fates[res.fate.kind()] += 1;
            let sky = match (&res.fate, obs.opaque) {
                (
                    Fate::Escaped {
                        direction,
                        universe,
                    },
                    false,
                ) => Some((*direction, *universe)),
                _ => None,
            };
            let radiance = sky.map_or([0.0; 3], |(d, u)| {
                renderer.skies[usize::from(u < 0)].radiance_shifted(
                    d,
                    g_color,
                    g_beam,
                    renderer.emitters.effects.shift_law,
                )
            });
            let mut samples = obs.samples;
            if tolerance > 0.0 {
                let sky_light = radiance.iter().copied().fold(0.0, f64::max);
                prune(&renderer.emitters, &mut samples, sky_light, tolerance);
            }
            row.samples.extend_from_slice(&samples);
            row.rays.push(CachedRay {
                x: x as u32,
                end: row.samples.len() as u32,
                sky: sky.map(|(d, u)| (d.map(|v| v as f32), u)),
                radiance,
                sky_shift: [g_color as f32, g_beam as f32],
            });
        }
        row.rays.shrink_to_fit();
        row.samples.shrink_to_fit();
        row
    }

    /// Shades one frame (a scene that differs from the cached one in shading-only keys
    /// only; checked). Rows in parallel; deterministic.
    pub fn shade(&self, frame_scene: &Scene) -> Result<Frame, CacheError> {
        self.shade_every(frame_scene, 1)
    }

    /// Whether [`Self::shade`] can draw `frame_scene`: it differs from the traced scene in
    /// shading-only keys only (so also has its image size and samples) and is no less
    /// opaque than the cache was cut for.
    pub fn serves(&self, frame_scene: &Scene) -> bool {
        frame_scene.disk.opacity >= self.min_opacity
            && check_shading_only(&[self.scene.clone(), frame_scene.clone()]).is_ok()
    }

    /// [`Self::shade`] of every `step`-th row and column only: a picture of ⌈w/step⌉ ×
    /// ⌈h/step⌉ pixels (each the cached pixel at its top-left corner), for an
    /// interactive window that must keep a frame within a time budget. It costs about
    /// 1/step² of a whole frame and needs no tracing.
    pub fn shade_every(&self, frame_scene: &Scene, step: usize) -> Result<Frame, CacheError> {
        self.shade_every_while(frame_scene, step, &|| true)
    }

    /// [`Self::shade_every`], giving up (`Interrupted`) as soon as `keep_going` turns
    /// false: rows not yet begun are skipped.
    pub fn shade_every_while(
        &self,
        frame_scene: &Scene,
        step: usize,
        keep_going: &(dyn Fn() -> bool + Sync),
    ) -> Result<Frame, CacheError> {
        use rayon::prelude::*;
        check_shading_only(&[self.scene.clone(), frame_scene.clone()])
            .map_err(CacheError::NotShadingOnly)?;
        let step = step.max(1);
        let r = &self.renderer;
        let emitters = Emitters::new(frame_scene, &r.spacetime).map_err(CacheError::Scene)?;
        let skies = if frame_scene.sky == self.scene.sky {
            None
        } else {
            Some([
                Sky::new(&frame_scene.sky.home).map_err(CacheError::Scene)?,
                Sky::new(&frame_scene.sky.second).map_err(CacheError::Scene)?,
            ])
        };
        let (w, h) = (r.width().div_ceil(step), r.height().div_ceil(step));
        let spp = r.spp() as usize;
        // The camera turned about the spin axis by Δφ: samples' azimuths and sky
        // directions turn with it (`azimuth_turns_rays`; otherwise Δφ is 0 here).
        let dphi = (frame_scene.camera.azimuth - self.scene.camera.azimuth).to_radians();
        let (sin_d, cos_d) = dphi.sin_cos();
        let turned = dphi != 0.0;
        let rows: Vec<ShadedRow> = self
            .rows
            .par_iter()
            .step_by(step)
            .map(|row| {
                if !keep_going() {
                    return (Vec::new(), Vec::new(), Stats::default());
                }
                let mut rgb = vec![[0.0f64; 3]; w];
                let mut extra = vec![[0.0f64; 5]; w];
                let mut start = 0usize;
                for ray in &row.rays {
                    let end = ray.end as usize;
                    if ray.x as usize % step != 0 {
                        start = end;
                        continue;
                    }
                    let acc = shade_ray(&emitters, &row.samples[start..end], dphi);
                    start = end;
                    let mut c = acc.rgb;
                    if let (Some((d, u)), false) = (ray.sky, acc.transmittance < MIN_TRANSMITTANCE)
                    {
                        if acc.transmittance > 0.0 {
                            let d = d.map(|v| v as f64);
                            let d = [
                                cos_d * d[0] - sin_d * d[1],
                                sin_d * d[0] + cos_d * d[1],
                                d[2],
                            ];
                            let sky = match &skies {
                                None if !turned => None,
                                None => Some(&r.skies),
                                Some(sk) => Some(sk),
                            };
                            let s = match sky {
                                None => ray.radiance,
                                Some(sk) => sk[usize::from(u < 0)].radiance_shifted(
                                    d,
                                    ray.sky_shift[0] as f64,
                                    ray.sky_shift[1] as f64,
                                    emitters.effects.shift_law,
                                ),
                            };
                            for k in 0..3 {
                                c[k] += acc.transmittance * s[k];
                            }
                        }
                    }
                    let x = ray.x as usize / step;
                    add_sample(&mut rgb[x], &mut extra[x], &c, &acc);
                }
                let mut stats = Stats::default();
                let (a, b) = finish_row(&rgb, &extra, spp, &mut stats);
                (a, b, stats)
            })
            .collect();
        if !keep_going() {
            return Err(CacheError::Interrupted);
        }
        let mut frame = Frame::empty(w, h, self.stats.spp, Channels::All);
        frame.stats = self.stats.clone();
        for (y, (rgb, ch, st)) in rows.into_iter().enumerate() {
            frame.put_row(y, &rgb, &ch);
            frame.stats.nan_pixels += st.nan_pixels;
        }
        Ok(frame)
    }

    /// The notes of the traced scene's renderer (e.g. where the disk starts).
    pub fn notes(&self) -> &[String] {
        &self.renderer.emitters.notes
    }

    /// Image size.
    pub fn size(&self) -> (usize, usize) {
        (self.renderer.width(), self.renderer.height())
    }
}

/// Drops the samples of a ray that change its light by at most `tolerance` of it in
/// all. The light is estimated with the smooth density (turbulence 1, its typical
/// value, so the choice does not favour one frame): sample i adds c_i = T_i (1 − e^{−Δτ_i}) S_i
/// (S_i its brightest channel) and dims what lies behind it, A_i, by e^{−Δτ_i}; removing
/// it changes the ray's light by about c_i + (e^{Δτ_i} − 1)·e^{−Δτ_i}·A_i... bounded
/// here by c_i + a_i/(1 − a_i)·A_i with a_i = 1 − e^{−Δτ_i}. The cheapest samples go
/// first while their summed cost stays within `tolerance` × the ray's light. Thin,
/// cool or faint gas far from the mid-plane is what goes; the error is measured
/// against full renders in the tests and docs/BENCHMARKS.md.
fn prune(emitters: &Emitters, samples: &mut Vec<CachedSample>, sky_light: f64, tolerance: f64) {
    let Some(disk) = &emitters.volume else {
        return;
    };
    let n = samples.len();
    if n == 0 {
        return;
    }
    let mut absorbed = vec![0.0f64; n];
    let mut light = vec![0.0f64; n];
    let mut t = 1.0f64;
    for (i, s) in samples.iter().enumerate() {
        if t < MIN_TRANSMITTANCE {
            break;
        }
        let dtau = disk.kappa * s.column as f64;
        let a = if dtau > 1e-8 {
            1.0 - (-dtau).exp()
        } else {
            dtau
        };
        let (rgb, _) = emitters.thermal(disk.temperature * s.profile as f64, s.g as f64);
        let brightest = rgb.iter().copied().fold(0.0, f64::max) * disk.brightness;
        absorbed[i] = a;
        light[i] = t * a * brightest;
        t -= t * a;
    }
    let behind_end = if t >= MIN_TRANSMITTANCE {
        t * sky_light
    } else {
        0.0
    };
    let total: f64 = light.iter().sum::<f64>() + behind_end;
    if !(total > 0.0) {
        return;
    }
    let mut cost = vec![0.0f64; n];
    let mut behind = behind_end;
    for i in (0..n).rev() {
        let a = absorbed[i].min(0.999);
        cost[i] = light[i] + a / (1.0 - a) * behind;
        behind += light[i];
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| cost[x].total_cmp(&cost[y]));
    let mut keep = vec![true; n];
    let mut spent = 0.0;
    for i in order {
        spent += cost[i];
        if spent > tolerance * total {
            break;
        }
        keep[i] = false;
    }
    let mut k = 0;
    samples.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// The emission–absorption sum of one ray's samples at the frame's time, in the
/// renderer's order and with its stopping rule.
fn shade_ray(emitters: &Emitters, samples: &[CachedSample], dphi: f64) -> Accumulated {
    let mut acc = Accumulated {
        transmittance: 1.0,
        ..Default::default()
    };
    let Some(disk) = &emitters.volume else {
        return acc;
    };
    let mut turbulence = [1.0f64; LANES];
    let mut colour = (f64::NAN, [0.0f32; 3]);
    for (i, s) in samples.iter().enumerate() {
        if i % LANES == 0 {
            let end = (i + LANES).min(samples.len());
            let mut points = [NoisePoint::default(); LANES];
            for (q, s) in points.iter_mut().zip(&samples[i..end]) {
                *q = NoisePoint {
                    ln_r: s.ln_r as f64,
                    z_over_h: s.z_over_h as f64,
                    phi: s.phi as f64 + dphi,
                    omega: s.omega as f64,
                    dt: s.dt as f64,
                };
            }
            turbulence = disk.turbulence_lanes(&points[..end - i]);
        }
        let r = s.r as f64;
        let g = s.g as f64;
        let dtau = disk.kappa * turbulence[i % LANES] * s.column as f64;
        let (rgb, bright) =
            emitters.thermal_remembered(disk.temperature * s.profile as f64, g, &mut colour);
        let rgb = rgb.map(|c| c * disk.brightness);
        acc.add(rgb, bright * disk.brightness, dtau, g, r);
        if acc.transmittance < MIN_TRANSMITTANCE {
            break;
        }
    }
    acc
}

/// Shading-only check as a scene error (for messages that name a key).
pub fn shading_only_error(frames: &[Scene]) -> Option<SceneError> {
    check_shading_only(frames)
        .err()
        .map(|e| SceneError::new("animation.keys", e))
}
