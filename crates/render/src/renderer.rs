//! The CPU back end: every pixel's rays traced in f64, rows in parallel (rayon), the rays
//! of a row several at a time (`spacetime::trace_many`).
//!
//! Sampling: `spp` is rounded up to n² and each pixel is divided into n × n strata with
//! one jittered sample each (jitter from a hash of the pixel and sample index, so a
//! render is deterministic); with spp = 1 the sample is the pixel centre.

use crate::adaptive::{fate_bit, Refinement};
use crate::camera::Camera;
use emission::emitters::{Emitters, PixelObserver};
use emission::sky::Sky;
use scene::Scene;
use spacetime::kerr_rays::{trace_many_with, Method};
use spacetime::{Fate, FateKind, Spacetime, TraceOptions};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The float film of a render: linear HDR colour and the physical channels.
///
/// A channel the output does not need (see [`Channels`]) is left empty, so that a PNG
/// of a very large image holds 12 bytes per pixel instead of 24.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// Linear sRGB radiance, before exposure, bloom and tone mapping.
    pub rgb: Vec<[f32; 3]>,
    /// Observed bolometric intensity (thin disk: g⁴F/π in Page–Thorne units); empty
    /// unless kept.
    pub bolometric: Vec<f32>,
    /// Emission-weighted redshift factor g (0 where nothing emitted); empty unless kept.
    pub redshift: Vec<f32>,
    /// Emission-weighted disk radius hit (0 where none); empty unless kept.
    pub radius: Vec<f32>,
    /// Specific intensity I_ν per pixel in cgs and the picture's physical scale, for a
    /// scene with an emitter in physical units (`[formula]`); `None` otherwise.
    pub intensity: Option<IntensityPlane>,
    pub stats: Stats,
}

/// The I_ν channel of a film: erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹ at the observing frequency, per
/// pixel (row-major, top row first), and what turns it into fluxes and angles.
#[derive(Clone, Debug)]
pub struct IntensityPlane {
    pub values: Vec<f32>,
    pub scale: emission::formula::PhysicalScale,
}

impl IntensityPlane {
    /// The picture's total flux density, Jy.
    pub fn flux_jy(&self) -> f64 {
        self.scale.flux_jy(&self.values)
    }
}

/// Which film channels a render keeps besides the colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channels {
    /// Colour, bolometric, redshift and radius (EXR output, tests).
    All,
    /// Colour and bolometric intensity (a PNG of the bolometric channel).
    ColorAndBolometric,
    /// Colour only (a PNG of the colours).
    ColorOnly,
}

impl Frame {
    /// A black film of `width × height` with the given channels allocated.
    pub fn empty(width: usize, height: usize, spp: u32, channels: Channels) -> Frame {
        let n = width * height;
        let sized = |keep: bool| if keep { vec![0.0; n] } else { Vec::new() };
        Frame {
            width,
            height,
            rgb: vec![[0.0; 3]; n],
            bolometric: sized(channels != Channels::ColorOnly),
            redshift: sized(channels == Channels::All),
            radius: sized(channels == Channels::All),
            intensity: None,
            stats: Stats {
                spp,
                ..Default::default()
            },
        }
    }

    /// This film with an I_ν plane of the scale's picture (all zero), when given.
    pub fn with_intensity(mut self, scale: Option<emission::formula::PhysicalScale>) -> Frame {
        let n = self.width * self.height;
        self.intensity = scale.map(|scale| IntensityPlane {
            values: vec![0.0; n],
            scale,
        });
        self
    }

    /// Stores one rendered row (`Renderer::render_row`'s colour and channels) in the
    /// channels this film keeps.
    pub fn put_row(&mut self, y: usize, rgb: &[[f32; 3]], channels: &[[f32; 4]]) {
        let o = y * self.width;
        let w = self.width;
        self.rgb[o..o + w].copy_from_slice(rgb);
        let planes = [&mut self.bolometric, &mut self.redshift, &mut self.radius];
        for (k, plane) in planes.into_iter().enumerate() {
            if !plane.is_empty() {
                for (x, c) in channels.iter().enumerate() {
                    plane[o + x] = c[k];
                }
            }
        }
        if let Some(plane) = &mut self.intensity {
            for (x, c) in channels.iter().enumerate() {
                plane.values[o + x] = c[3];
            }
        }
    }

    /// Stores refined pixels `xs` of row `y` (`Renderer::refine_row`'s output).
    pub fn put_pixels(&mut self, y: usize, xs: &[usize], rgb: &[[f32; 3]], channels: &[[f32; 4]]) {
        let o = y * self.width;
        for (i, &x) in xs.iter().enumerate() {
            self.rgb[o + x] = rgb[i];
            let planes = [&mut self.bolometric, &mut self.redshift, &mut self.radius];
            for (k, plane) in planes.into_iter().enumerate() {
                if !plane.is_empty() {
                    plane[o + x] = channels[i][k];
                }
            }
            if let Some(plane) = &mut self.intensity {
                plane.values[o + x] = channels[i][3];
            }
        }
    }
}

/// Rays counted by fate: an array indexed by [`FateKind`].
#[derive(Clone, Copy, Default, PartialEq, Eq)]
pub struct FateCounts(pub [u64; FateKind::COUNT]);

/// As a map from the names of the kinds met to their counts, as `--stats` lists them.
impl std::fmt::Debug for FateCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_map()
            .entries(self.met().map(|(k, n)| (k.name(), n)))
            .finish()
    }
}

impl FateCounts {
    /// The kinds met (count > 0) with their counts, in code order: what `--stats` lists.
    pub fn met(&self) -> impl Iterator<Item = (FateKind, u64)> + '_ {
        FateKind::ALL
            .iter()
            .map(|&k| (k, self[k]))
            .filter(|&(_, n)| n > 0)
    }

    /// All rays counted.
    pub fn total(&self) -> u64 {
        self.0.iter().sum()
    }

    /// Adds another set of counts to this one.
    pub fn add(&mut self, other: &FateCounts) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += b;
        }
    }
}

impl std::ops::Index<FateKind> for FateCounts {
    type Output = u64;
    fn index(&self, kind: FateKind) -> &u64 {
        &self.0[kind.code()]
    }
}

impl std::ops::IndexMut<FateKind> for FateCounts {
    fn index_mut(&mut self, kind: FateKind) -> &mut u64 {
        &mut self.0[kind.code()]
    }
}

/// What the sample index of a refinement pass's strata is xor-ed with before hashing
/// (`Renderer::stratified_point`; the GPU's `render_tile` uses the same).
pub const REFINEMENT_SALT: u32 = 0x5bd1_e995;

/// Counts for `--stats`.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub rays: u64,
    pub steps: u64,
    pub fates: FateCounts,
    /// Pixels that came out non-finite and were set to 0 (always expected to be 0).
    pub nan_pixels: u64,
    /// Samples per pixel of the first pass.
    pub spp: u32,
    /// Pixels refined by adaptive anti-aliasing, and the samples each of them got.
    pub refined: u64,
    pub refined_spp: u32,
}

/// One row's pixels (all of them, or those a refinement pass lists): colour, (bolometric,
/// g, r, I_ν), the set of their samples' fates (`adaptive::fate_bit`), and the row's counts.
pub struct RowOut {
    pub rgb: Vec<[f32; 3]>,
    pub channels: Vec<[f32; 4]>,
    pub fates: Vec<u8>,
    pub stats: Stats,
}

/// Everything needed to render a scene.
pub struct Renderer {
    pub spacetime: Spacetime,
    pub camera: Camera,
    pub emitters: Emitters,
    pub(crate) skies: [Sky; 2],
    /// `effects.color_shift`, `effects.beaming`, `effects.gravitational_redshift` for the sky.
    pub(crate) sky_effects: [bool; 3],
    pub(crate) options: TraceOptions,
    /// `integrator.method`: closed-form Kerr rays where they apply (see `spacetime::kerr_rays`).
    pub(crate) method: Method,
    width: usize,
    height: usize,
    strata: u32,
    /// Adaptive anti-aliasing (`image.adaptive`), if it refines anything.
    refinement: Option<Refinement>,
}

fn hash2(a: u32, b: u32) -> u32 {
    let mut x = a.wrapping_mul(0x9e37_79b9) ^ b.wrapping_mul(0x85eb_ca6b);
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

impl Renderer {
    pub fn new(scene: &Scene) -> Result<Renderer, String> {
        let spacetime = scene.build_spacetime().map_err(|e| e.to_string())?;
        let (w, h) = (scene.image.width, scene.image.height);
        let camera = Camera::new(&spacetime, scene, w, h)?;
        let emitters = Emitters::new(scene, &spacetime)?;
        let mut options = scene.trace_options();
        options.tolerance = scene.image.tolerance;
        if options.escape_radius.is_none() {
            // A picture needs sky directions to a fraction of a pixel, not 10⁻⁹ rad: with
            // the asymptotic corrections (O(M²/r²) left) twice the camera distance, and
            // beyond every emitter, is enough.
            let extent = emitters.extent();
            options.escape_radius = Some(
                (2.0 * scene.camera.distance.abs())
                    .max(50.0 * spacetime.scale())
                    .max(2.0 * extent),
            );
        }
        // Rays certain to fall in end once no emitter lies further in.
        options.capture_inside = emitters.inner_edge();
        let skies = [Sky::new(&scene.sky.home)?, Sky::new(&scene.sky.second)?];
        let fx = &scene.effects;
        let sky_effects = [fx.color_shift, fx.beaming, fx.gravitational_redshift];
        let strata = crate::adaptive::strata_of(scene.image.spp);
        let refinement = Refinement::of(scene);
        // `auto` follows Kerr rays in closed form: where only a ray's crossings of the
        // plane and its end matter (a thin disk, the sky) at 5× the integrator's speed,
        // through the volume disk at 1.1–1.6× (docs/BENCHMARKS.md, 2026-12-23: the ray
        // jumps to the gas's band about the plane and within it takes chords as long as
        // their straightness allows, `StepObserver::closed_form_band`), and through the
        // `[formula]` plasma and orbitals at about the integrator's cost with exact states
        // (docs/BENCHMARKS.md, "The [formula] plasma in closed form").
        let method = scene.integrator.method.method();
        Ok(Renderer {
            spacetime,
            camera,
            emitters,
            skies,
            sky_effects,
            options,
            method,
            width: w as usize,
            height: h as usize,
            strata,
            refinement,
        })
    }

    /// The adaptive refinement this picture gets after its first pass, if any.
    pub fn refinement(&self) -> Option<Refinement> {
        self.refinement
    }

    /// Turns adaptive refinement off (a first pass only, as with `image.adaptive =
    /// false`), e.g. for the viewer's previews.
    pub fn without_refinement(mut self) -> Renderer {
        self.refinement = None;
        self
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    /// The integration settings of the picture (tolerance, escape radius, capture).
    pub fn options(&self) -> &TraceOptions {
        &self.options
    }
    /// How rays are followed (`integrator.method`); `set_method` overrides the scene's.
    pub fn method(&self) -> Method {
        self.method
    }
    pub fn set_method(&mut self, method: Method) {
        self.method = method;
    }
    /// The home and second skies.
    pub fn skies(&self) -> &[Sky; 2] {
        &self.skies
    }
    /// `effects.color_shift`, `effects.beaming`, `effects.gravitational_redshift` as the
    /// sky's shift g = k·u_camera / k_t applies them (see `render_row`).
    pub fn sky_effects(&self) -> [bool; 3] {
        self.sky_effects
    }
    /// Strata per pixel side (spp = n²).
    pub fn strata(&self) -> u32 {
        self.strata
    }

    /// Samples per pixel actually taken (n²).
    pub fn spp(&self) -> u32 {
        self.strata * self.strata
    }

    /// Continuous image position of sample `s` of `n × n` jittered strata of pixel
    /// (x, y): a jittered point in stratum (s mod n, s div n); `n = 1` is the centre. The
    /// refinement pass's strata (n > the first pass's) hash with a different salt, so
    /// their jitter is independent of the first pass's.
    pub(crate) fn stratified_point(&self, x: usize, y: usize, s: u32, n: u32) -> (f64, f64) {
        if n == 1 {
            return (x as f64 + 0.5, y as f64 + 0.5);
        }
        let salt = if n == self.strata { 0 } else { REFINEMENT_SALT };
        let h = hash2((y * self.width + x) as u32, s ^ salt);
        let jx = (h & 0xffff) as f64 / 65536.0;
        let jy = (h >> 16) as f64 / 65536.0;
        let (sx, sy) = (s % n, s / n);
        (
            x as f64 + (sx as f64 + jx) / n as f64,
            y as f64 + (sy as f64 + jy) / n as f64,
        )
    }

    /// The physical scale of the picture (an emitter in cgs units: `[formula]`).
    pub fn physical_scale(&self) -> Option<emission::formula::PhysicalScale> {
        self.emitters.formula.as_ref().map(|f| f.scale())
    }

    /// Renders one row: (rgb, [bolometric, g, r, I_ν]) per pixel, and the row's counts (the
    /// first pass only: adaptive refinement needs the neighbouring rows, see
    /// [`Renderer::render_until`]).
    pub fn render_row(&self, y: usize) -> (Vec<[f32; 3]>, Vec<[f32; 4]>, Stats) {
        let out = self.render_pixels(y, None);
        (out.rgb, out.channels, out.stats)
    }

    /// The first pass of row `y` with each pixel's set of fates.
    pub fn first_pass_row(&self, y: usize) -> RowOut {
        self.render_pixels(y, None)
    }

    /// The refinement pass of pixels `xs` of row `y`: each the mean of the refinement's
    /// n² strata. Panics without a refinement.
    pub fn refine_row(&self, y: usize, xs: &[usize]) -> RowOut {
        self.render_pixels(y, Some(xs))
    }

    /// Pixels of row `y`: every one with the first pass's strata (`xs` = None), or the
    /// listed ones with the refinement's.
    fn render_pixels(&self, y: usize, xs: Option<&[usize]>) -> RowOut {
        let (n, count) = match xs {
            None => (self.strata, self.width),
            Some(xs) => (
                self.refinement
                    .expect("a refinement pass needs image.adaptive")
                    .strata,
                xs.len(),
            ),
        };
        let spp = (n * n) as usize;
        let mut stats = Stats {
            spp: self.strata * self.strata,
            ..Default::default()
        };
        let all: Vec<usize>;
        let columns = match xs {
            Some(xs) => xs,
            None => {
                all = (0..self.width).collect();
                &all
            }
        };
        let RowLaunch {
            starts,
            energies,
            dopplers,
            slots,
        } = self.launch_pixels(y, columns, n, &mut stats);
        let mut observers: Vec<PixelObserver> =
            starts.iter().map(|ray| self.pixel_observer(ray)).collect();
        let (results, _) = trace_many_with(
            self.method,
            &self.spacetime,
            &starts,
            &self.options,
            &mut observers,
        );
        let mut rgb = vec![[0.0f64; 3]; count];
        let mut extra = vec![[0.0f64; 5]; count]; // bolometric, g·w, r·w, w, I_ν
        let mut fates = vec![0u8; count];
        let mut launched = vec![0usize; count];
        for (((res, obs), &x), (&e_cam, &doppler)) in results
            .iter()
            .zip(observers.iter_mut())
            .zip(&slots)
            .zip(energies.iter().zip(&dopplers))
        {
            // The last gas samples are shaded now; a ray they leave opaque was absorbed
            // (had they been shaded one by one, its tracing would have stopped there).
            let fate = if obs.finish() {
                &res.fate
            } else {
                &Fate::Absorbed
            };
            stats.rays += 1;
            stats.steps += res.steps as u64;
            stats.fates[fate.kind()] += 1;
            fates[x] |= fate_bit(fate);
            launched[x] += 1;
            let acc = &obs.acc;
            let mut c = acc.rgb;
            if let Fate::Escaped {
                direction,
                universe,
            } = fate
            {
                if acc.transmittance > 0.0 {
                    let sky = &self.skies[usize::from(*universe < 0)];
                    let (g_color, g_beam) = self.sky_shift(e_cam, doppler, res.end.p[0]);
                    let s = sky.radiance_shifted(
                        *direction,
                        g_color,
                        g_beam,
                        self.emitters.effects.shift_law,
                    );
                    for k in 0..3 {
                        c[k] += acc.transmittance * s[k];
                    }
                }
            }
            add_sample(&mut rgb[x], &mut extra[x], &c, &acc);
        }
        // A sample the camera could not launch is an "error" among the pixel's fates.
        for (f, &n) in fates.iter_mut().zip(&launched) {
            if n < spp {
                *f |= fate_bit(&Fate::Error(String::new()));
            }
        }
        let (out, chans) = finish_row(&rgb, &extra, spp, &mut stats);
        RowOut {
            rgb: out,
            channels: chans,
            fates,
            stats,
        }
    }

    /// The shift of the sky's light along an escaped ray, as (g for the colour, g for the
    /// brightness) after the effect switches: g = k·u_camera / k_t, since the sky is at
    /// rest at infinity, where the photon's energy is k_t (1 for stationary metrics);
    /// without the gravitational part, the camera's Doppler factor against its local
    /// static observer.
    pub(crate) fn sky_shift(&self, e_cam: f64, doppler: f64, k_t: f64) -> (f64, f64) {
        let [color_shift, beaming, gravitational] = self.sky_effects;
        let g = if gravitational { e_cam / k_t } else { doppler };
        let g = if g.is_finite() && g > 0.0 { g } else { 1.0 };
        (
            if color_shift { g } else { 1.0 },
            if beaming { g } else { 1.0 },
        )
    }

    /// The observer of one backward ray: the emitters seen with the camera's energy and
    /// Doppler factor for this photon, from the camera event's time.
    pub(crate) fn pixel_observer(&self, ray: &spacetime::RayState) -> PixelObserver<'_> {
        PixelObserver::new(&self.emitters, &self.spacetime, self.camera.energy(&ray.p))
            .with_camera_doppler(self.camera.doppler(&ray.p))
            .with_launch_time(ray.pos[0])
    }

    /// The backward rays of row `y`, `spp` samples per pixel, with the camera's energy and
    /// Doppler factor for each; a sample the camera cannot launch is counted in `stats` as
    /// an `error`.
    pub(crate) fn launch_row(&self, y: usize, spp: u32, stats: &mut Stats) -> RowLaunch {
        debug_assert_eq!(spp, self.strata * self.strata);
        let all: Vec<usize> = (0..self.width).collect();
        self.launch_pixels(y, &all, self.strata, stats)
    }

    /// The backward rays of pixels `xs` of row `y` with `strata²` samples each; `slots`
    /// index into `xs`.
    fn launch_pixels(&self, y: usize, xs: &[usize], strata: u32, stats: &mut Stats) -> RowLaunch {
        let spp = strata * strata;
        let n = xs.len() * spp as usize;
        let mut launch = RowLaunch {
            starts: Vec::with_capacity(n),
            energies: Vec::with_capacity(n),
            dopplers: Vec::with_capacity(n),
            slots: Vec::with_capacity(n),
        };
        for (slot, &x) in xs.iter().enumerate() {
            for s in 0..spp {
                let (px, py) = self.stratified_point(x, y, s, strata);
                if let Some(ray) = self.camera.ray(&self.spacetime, px, py) {
                    launch.energies.push(self.camera.energy(&ray.p));
                    launch.dopplers.push(self.camera.doppler(&ray.p));
                    launch.starts.push(ray);
                    launch.slots.push(slot);
                } else {
                    stats.fates[FateKind::Error] += 1;
                }
            }
        }
        launch
    }

    /// Renders rows `rows` in parallel, calling `progress(rows_done)` as rows finish.
    pub fn render_rows(
        &self,
        rows: std::ops::Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Vec<(usize, Vec<[f32; 3]>, Vec<[f32; 4]>, Stats)> {
        use rayon::prelude::*;
        let done = AtomicUsize::new(0);
        rows.into_par_iter()
            .map(|y| {
                let (rgb, ch, st) = self.render_row(y);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(d);
                (y, rgb, ch, st)
            })
            .collect()
    }

    /// Renders the whole frame.
    pub fn render(&self, progress: &(dyn Fn(usize) + Sync)) -> Frame {
        self.render_until(&std::sync::atomic::AtomicBool::new(false), progress)
            .expect("never stopped")
    }

    /// Renders the whole frame in memory unless `stop` is raised: each row checks it
    /// before it starts, so a raised flag ends the render within a row per thread
    /// (`None`). With adaptive anti-aliasing the first pass is followed by the refinement
    /// of the pixels it calls for ([`crate::adaptive`]); `progress` then counts the
    /// first pass as the first half of the rows. The pixels are those of the checkpointed
    /// tiles (`tiles::render_tiled_with`), bit for bit.
    pub fn render_until(
        &self,
        stop: &std::sync::atomic::AtomicBool,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Option<Frame> {
        self.render_while(&|| !stop.load(Ordering::Relaxed), progress)
    }

    /// [`Renderer::render_until`] with the stop condition as a closure: rows start only
    /// while `keep_going()` holds.
    pub fn render_while(
        &self,
        keep_going: &(dyn Fn() -> bool + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> Option<Frame> {
        use rayon::prelude::*;
        let done = AtomicUsize::new(0);
        let h = self.height;
        let halve = self.refinement.is_some();
        let rows: Vec<_> = (0..h)
            .into_par_iter()
            .map(|y| {
                if !keep_going() {
                    return None;
                }
                let row = self.first_pass_row(y);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(if halve { d / 2 } else { d });
                Some(row)
            })
            .collect::<Option<_>>()?;
        let mut frame = Frame::empty(self.width, h, self.spp(), Channels::All)
            .with_intensity(self.physical_scale());
        let mut fates = Vec::with_capacity(self.width * h);
        for (y, row) in rows.into_iter().enumerate() {
            frame.put_row(y, &row.rgb, &row.channels);
            merge(&mut frame.stats, &row.stats);
            fates.extend_from_slice(&row.fates);
        }
        if self.refinement.is_some() {
            let plan = self.refinement_plan(&frame.rgb, &fates);
            let done = AtomicUsize::new(0);
            let total = plan.len().max(1);
            let refined: Vec<_> = plan
                .par_iter()
                .map(|(y, xs)| {
                    if !keep_going() {
                        return None;
                    }
                    let row = self.refine_row(*y, xs);
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(h / 2 + d * (h - h / 2) / total);
                    Some(row)
                })
                .collect::<Option<_>>()?;
            for ((y, xs), row) in plan.iter().zip(refined) {
                self.put_refined(&mut frame, *y, xs, &row);
            }
        }
        Some(frame)
    }

    /// The pixels a first pass (`rgb`, `fates` of the whole picture) calls to refine, as
    /// (row, columns) for the rows that have any; empty without a refinement.
    pub fn refinement_plan(&self, rgb: &[[f32; 3]], fates: &[u8]) -> Vec<(usize, Vec<usize>)> {
        let Some(rf) = self.refinement else {
            return Vec::new();
        };
        let w = self.width;
        let mask = rf.mask(rgb, fates, w, self.height);
        (0..self.height)
            .filter_map(|y| {
                let xs: Vec<usize> = (0..w).filter(|&x| mask[y * w + x]).collect();
                (!xs.is_empty()).then_some((y, xs))
            })
            .collect()
    }

    /// Stores a refined row's pixels in `frame` and adds its counts.
    pub fn put_refined(&self, frame: &mut Frame, y: usize, xs: &[usize], row: &RowOut) {
        frame.put_pixels(y, xs, &row.rgb, &row.channels);
        merge(&mut frame.stats, &row.stats);
        frame.stats.refined += xs.len() as u64;
        if let Some(rf) = self.refinement {
            frame.stats.refined_spp = rf.spp();
        }
    }
}

/// The rays of one row as launched: initial states, the camera's energy k·u and Doppler
/// factor for each, and the pixel column each belongs to.
pub(crate) struct RowLaunch {
    pub starts: Vec<spacetime::RayState>,
    pub energies: Vec<f64>,
    pub dopplers: Vec<f64>,
    pub slots: Vec<usize>,
}

/// Adds one set of counts to another.
pub fn merge(into: &mut Stats, from: &Stats) {
    into.rays += from.rays;
    into.steps += from.steps;
    into.nan_pixels += from.nan_pixels;
    into.refined += from.refined;
    into.refined_spp = into.refined_spp.max(from.refined_spp);
    into.fates.add(&from.fates);
}

/// Adds one sample to a pixel's sums: its colour `c` and the channels it accumulated
/// along the ray (bolometric, g and r weighted by emission, the weight, I_ν);
/// [`finish_row`] averages them.
pub(crate) fn add_sample(
    rgb: &mut [f64; 3],
    extra: &mut [f64; 5],
    c: &[f64; 3],
    acc: &emission::emitters::Accumulated,
) {
    for k in 0..3 {
        rgb[k] += c[k];
    }
    extra[0] += acc.bolometric;
    extra[1] += acc.g_sum;
    extra[2] += acc.r_sum;
    extra[3] += acc.weight;
    extra[4] += acc.intensity;
}

/// Averages a row's per-pixel sums over its samples: linear colour (non-finite pixels
/// counted in `stats.nan_pixels` and set to 0) and (bolometric, mean g, mean r, I_ν);
/// `extra` holds (bolometric, g·w, r·w, w, I_ν) summed over the samples.
pub(crate) fn finish_row(
    rgb: &[[f64; 3]],
    extra: &[[f64; 5]],
    spp: usize,
    stats: &mut Stats,
) -> (Vec<[f32; 3]>, Vec<[f32; 4]>) {
    let width = rgb.len();
    let inv = 1.0 / spp as f64;
    let mut out = Vec::with_capacity(width);
    let mut chans = Vec::with_capacity(width);
    for x in 0..width {
        let mut px = [
            (rgb[x][0] * inv) as f32,
            (rgb[x][1] * inv) as f32,
            (rgb[x][2] * inv) as f32,
        ];
        if px.iter().any(|v| !v.is_finite()) {
            stats.nan_pixels += 1;
            px = [0.0; 3];
        }
        let w = extra[x][3];
        let ch = [
            (extra[x][0] * inv) as f32,
            if w > 0.0 {
                (extra[x][1] / w) as f32
            } else {
                0.0
            },
            if w > 0.0 {
                (extra[x][2] / w) as f32
            } else {
                0.0
            },
            (extra[x][4] * inv) as f32,
        ];
        out.push(px);
        chans.push(ch.map(|v| if v.is_finite() { v } else { 0.0 }));
    }
    (out, chans)
}

/// The closed-form volume's chords against the ray itself (the renderer launches the
/// rays and hands them its pixel observers, so the test lives with it).
#[cfg(test)]
mod closed_form_chords {
    use emission::emitters::PixelObserver;
    use spacetime::linalg::Vec4;
    use spacetime::{RayState, StepObserver};

    /// Records the chords a closed-form ray hands its pixel observer.
    struct Chords<'a> {
        inner: PixelObserver<'a>,
        chords: Vec<(RayState, RayState, f64)>,
    }

    impl StepObserver for Chords<'_> {
        fn max_step(&mut self, state: &RayState, velocity: &Vec4) -> f64 {
            self.inner.max_step(state, velocity)
        }
        fn closed_form(&mut self) -> f64 {
            self.inner.closed_form()
        }
        fn closed_form_band(&self) -> Option<f64> {
            self.inner.closed_form_band()
        }
        fn axisymmetric(&self) -> bool {
            self.inner.axisymmetric()
        }
        fn needs_time(&self) -> bool {
            self.inner.needs_time()
        }
        fn accept(&mut self, from: &RayState, to: &RayState, dlambda: f64) -> bool {
            self.chords.push((*from, *to, dlambda));
            self.inner.accept(from, to, dlambda)
        }
    }

    /// The ray's own path from a state, every `step` of affine parameter up to `length`.
    struct Path {
        step: f64,
        length: f64,
        travelled: f64,
        points: Vec<Vec4>,
    }

    impl StepObserver for Path {
        fn max_step(&mut self, _: &RayState, _: &Vec4) -> f64 {
            self.step
        }
        fn accept(&mut self, _: &RayState, to: &RayState, dlambda: f64) -> bool {
            self.travelled += dlambda;
            if self.travelled <= self.length * (1.0 + 1e-9) {
                self.points.push(to.pos);
            }
            self.travelled < self.length
        }
    }

    /// In closed form the volume's chords between states are not the integrator's 2H but
    /// as long as keeps the straight chord within 1 % of H of the curved ray (κ ≤ 3M/r²,
    /// `PixelObserver::max_step`). Checked on the default scene's rays: every chord with
    /// both ends in the gas (r_in ≤ r ≤ r_max, |z| ≤ 6H) against the ray integrated from
    /// its start at tolerance 10⁻¹² — the largest distance of the path from the chord's
    /// line is at most 1.2 % of H at the chord's middle, and chords reach beyond 3H.
    #[test]
    fn closed_form_chords_stay_within_a_hundredth_of_the_scale_height() {
        use crate::Renderer;
        use spacetime::kerr_rays::{trace_with, Method};
        let text = scene::presets::find("interstellar").unwrap();
        let o = ["image.width=64".to_string(), "image.height=36".to_string()];
        let scene = scene::Scene::from_toml_with_overrides(text, "t", &o).unwrap();
        let renderer = Renderer::new(&scene).unwrap();
        let disk = renderer.emitters.volume.as_ref().unwrap();
        let tight = spacetime::TraceOptions {
            tolerance: 1e-12,
            ..Default::default()
        };
        let (mut checked, mut worst, mut longest) = (0, 0.0f64, 0.0f64);
        let mut stats = crate::Stats::default();
        for y in (0..36).step_by(3) {
            let launch = renderer.launch_row(y, 1, &mut stats);
            for start in launch.starts.iter().step_by(2) {
                let mut obs = Chords {
                    inner: renderer.pixel_observer(start),
                    chords: Vec::new(),
                };
                let (_, closed) = trace_with(
                    Method::Analytic,
                    &renderer.spacetime,
                    *start,
                    renderer.options(),
                    &mut obs,
                );
                assert!(closed);
                for (from, to, dl) in obs.chords {
                    let r = |x: &RayState| renderer.spacetime.radius(&x.pos, 1.0);
                    let (ra, rb) = (r(&from), r(&to));
                    let in_gas = |x: &RayState, r: f64| {
                        r >= disk.r_in
                            && r <= disk.r_max()
                            && x.pos[3].abs() <= 6.0 * disk.height(r)
                    };
                    if !(in_gas(&from, ra) && in_gas(&to, rb)) {
                        continue;
                    }
                    let mut path = Path {
                        step: dl / 24.0,
                        length: dl,
                        travelled: 0.0,
                        points: Vec::new(),
                    };
                    spacetime::trace(&renderer.spacetime, from, &tight, &mut path);
                    let a = [from.pos[1], from.pos[2], from.pos[3]];
                    let d = [to.pos[1] - a[0], to.pos[2] - a[1], to.pos[3] - a[2]];
                    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    let u = d.map(|c| c / len);
                    let mut far: f64 = 0.0;
                    for q in &path.points {
                        let v = [q[1] - a[0], q[2] - a[1], q[3] - a[2]];
                        let along = v[0] * u[0] + v[1] * u[1] + v[2] * u[2];
                        let off = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - along * along)
                            .max(0.0)
                            .sqrt();
                        far = far.max(off);
                    }
                    let h = disk.height(0.5 * (ra + rb));
                    worst = worst.max(far / h);
                    longest = longest.max(len / h);
                    checked += 1;
                }
            }
        }
        println!("{checked} chords, farthest {worst:.4} H from the path, longest {longest:.2} H");
        assert!(checked > 500, "{checked} chords in the gas");
        assert!(worst <= 0.012, "a chord strays {worst} H from the ray");
        assert!(longest > 3.0, "chords no longer than {longest} H");
    }
}
