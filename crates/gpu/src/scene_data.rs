//! Everything the shader reads, built on the CPU from the CPU back end's own objects
//! (`render::Renderer`: its camera, emitters, skies and integration settings), so the
//! two back ends start from the very same numbers.

use crate::constants::*;
use crate::layout::Params;
use crate::GpuError;
use emission::emitters::{VolumeDiskData, T_REF};
use emission::gas::GasMotion;
use emission::sky::SkyData;
use render::Renderer;
use spacetime::Spacetime;

/// Accepted steps per ray at most on the GPU. A picture's rays need a few hundred; the
/// CPU default (200 000) only matters for rays that never end, and on a GPU one such
/// ray holds up its whole workgroup.
pub const GPU_MAX_STEPS: usize = 20_000;

/// Smallest relative tolerance used in f32. The error estimate of a step is computed from
/// stage differences whose rounding is ~10⁻⁷ of |k|; tolerances much below ~10⁻⁶ would
/// reject steps on rounding noise alone. Pictures use 10⁻⁶ on the CPU by default.
pub const F32_TOLERANCE_FLOOR: f64 = 1e-6;

/// Rows of the thin disk's flux table (r_in to r_out).
pub const THIN_CELLS: usize = 8192;

/// Everything uploaded for one render.
pub struct SceneData {
    pub params: Params,
    /// Radial tables, four floats per row: the volumetric disk's [density factor,
    /// temperature profile, Ω, 0] then the thin disk's [F/F_max, bolometric, Ω, 0].
    pub tables: Vec<[f32; 4]>,
    /// The blackbody colour table (color::BlackbodyTable texels).
    pub blackbody: Vec<[f32; 4]>,
    /// Both sky images' linear pixels (at least one entry).
    pub sky_pixels: Vec<[f32; 4]>,
}

fn v4(v: &[f64; 4]) -> [f32; 4] {
    [v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32]
}
fn v3(v: &[f64; 3]) -> [f32; 4] {
    [v[0] as f32, v[1] as f32, v[2] as f32, 0.0]
}

/// Appends a radial table (its two values per radius, row i at `radius(i)`) with the
/// Keplerian Ω at each radius beside them.
fn push_radial(
    tables: &mut Vec<[f32; 4]>,
    rows: &[[f64; 2]],
    radius: impl Fn(usize) -> f64,
    st: &Spacetime,
    motion: &GasMotion,
) {
    for (i, row) in rows.iter().enumerate() {
        let r = radius(i);
        tables.push([row[0] as f32, row[1] as f32, omega(st, r, motion), 0.0]);
    }
}

/// Δ/M² down to which a ray certain to fall in is followed on the GPU (see
/// [`gpu_capture_radius`]).
const GPU_MIN_DELTA: f64 = 2.5e-3;

/// `Boundaries::capture_radius` for the GPU: how deep a ray certain to fall in is
/// followed when an emitter reaches the horizon. f32 cannot follow it into the throat of
/// a (nearly) degenerate horizon, where |k| ~ 1/Δ (at a = 1 with the disk down to the
/// ISCO = r+, 6 % of the rays ended as `error` at the CPU's r+ + 0.01 M), so the GPU
/// stops where Δ = 2.5 × 10⁻³ M²: r+ + 0.05 M at extremality, 0.044 M at a = 0.99998,
/// and the CPU's r+ + 0.01 M (unchanged) below a ≈ 0.9. Like the CPU's margin this
/// never ends a ray that would turn (the radial-potential test still decides); only
/// emission from within it is dropped, seen there through g ∝ √Δ.
fn gpu_capture_radius(st: &Spacetime, bounds: &spacetime::Boundaries) -> f64 {
    let (Spacetime::KerrNewman(kn), Some(rh)) = (st, bounds.horizon) else {
        return bounds.capture_radius;
    };
    let rm = bounds.inner_horizon.unwrap_or(rh);
    // Δ(r+ + m) = m (m + r+ − r−).
    let gap = (rh - rm).abs();
    let d = GPU_MIN_DELTA * kn.scale() * kn.scale();
    let m = 0.5 * (-gap + (gap * gap + 4.0 * d).sqrt());
    bounds.capture_radius.max(rh.abs() + m)
}

fn omega(spacetime: &Spacetime, r: f64, motion: &GasMotion) -> f32 {
    motion.omega(spacetime, r) as f32
}

/// Loop iterations that one shader invocation may run on llvmpipe (lavapipe): its code
/// generator ends an invocation's loops after this many in all (a guard against hangs),
/// and a ray cut off that way vanishes without a fate. What the budgets for software
/// rasterisers below are measured against.
pub const LLVMPIPE_LOOP_GUARD: usize = 65_535;

/// Samples of a pixel that one invocation traces on a software rasteriser; the rest go
/// in further dispatches (`GpuRenderer::trace_band`). llvmpipe's guard counts every loop
/// iteration of the invocation — the closed form's elliptic integrals, which
/// `SOFTWARE_WORK_BUDGET` does not count, the emitters' sub-sampling and the noise's
/// octaves — so several rays in one invocation run out of it together where each alone
/// would not: at 16 samples per invocation hydrogen-3-2-1 lost 47 % of its rays, the
/// Kerr presets ~150 each at 96 × 54.
pub const SOFTWARE_SAMPLES_PER_DISPATCH: u32 = 1;

/// Work one invocation may spend in one dispatch on a software rasteriser before it is
/// suspended and resumed by the next dispatch (`GpuRenderer::trace_share`): its trial
/// steps (10 units each) and the emitters' samples along the chords (their loops'
/// iterations), about the loop iterations llvmpipe's guard counts, within half of the
/// [`LLVMPIPE_LOOP_GUARD`] iterations it allows (the guard is shared by the lanes that run together, and a step's
/// samples may overshoot the budget).
pub const SOFTWARE_WORK_BUDGET: u32 = 30_000;

/// Bytes of the buffer that keeps a band's suspended rays on a software rasteriser
/// (CARRY_TEXELS vec4 a pixel): bands are at most as tall as it holds.
pub const CARRY_BUFFER_BYTES: usize = 64 << 20;

/// The smallest throat Δ_min = a² + Q² − M² (in M²) of a naked Kerr–Newman singularity
/// the GPU renders. Backward rays cross the throat at r = M with |k| ~ E/Δ_min and wind
/// there ~π/√Δ_min radians of Kerr–Schild azimuth; in f32 the null condition then holds
/// to ~10⁻⁷/Δ_min only. Measured from 30 M with the default disk (tests/naked.rs), one
/// sample a pixel: at a = 1.001 (Δ_min = 2.0 × 10⁻³) 0.35 % of the rays end otherwise
/// than on the CPU (the CPU at half its tolerance: 0.17 %); at a = 1.0003 160 of 52 544
/// rays ran to max_steps; at a = 1.0001 (2 × 10⁻⁴) 1.8–5.2 % ended otherwise and up to
/// 4 % ran to max_steps, changing with how the shader happened to be compiled.
pub const NAKED_THROAT_F32: f64 = 2e-3;

/// Why the GPU back end cannot render this scene, if it cannot, decided from the scene
/// alone (no device is opened): a custom metric, a time-dependent one, or the `[formula]`
/// plasma have no WGSL version, and a barely naked throat needs f64 ([`NAKED_THROAT_F32`]). `--backend auto` asks this before it looks for an adapter,
/// so such scenes pay nothing for the GPU's start-up.
pub fn unsupported(renderer: &Renderer) -> Option<String> {
    let st = &renderer.spacetime;
    if matches!(st, Spacetime::Custom(_)) {
        return Some(
            "a custom (user-typed) metric has no WGSL version; it renders on the CPU".into(),
        );
    }
    if !st.is_stationary() {
        return Some("a time-dependent metric".into());
    }
    if let Spacetime::KerrNewman(kn) = st {
        // Δ_min = a² + Q² − M², at r = M: a barely naked hole's throat.
        let throat = -kn.extremality();
        let m2 = kn.mass * kn.mass;
        if throat > 0.0 && kn.mass > 0.0 && throat < NAKED_THROAT_F32 * m2 {
            return Some(format!(
                "a barely naked singularity (a² + Q² − M² = {throat:.2e} M², below {NAKED_THROAT_F32:.0e} M²): \
                 its backward rays cross the throat at r = M with |k| ~ 1/Δ_min, which f32 \
                 cannot follow; it renders on the CPU (f64)"
            ));
        }
    }
    if renderer.emitters.formula.is_some() {
        return Some(
            "the [formula] plasma (I_ν in physical units) has no WGSL version; it renders on the CPU"
                .into(),
        );
    }
    None
}

/// Whether the shader follows this picture's rays in closed form (`kerr_rays.wgsl`): as
/// the CPU's `integrator.method` decides (`auto`: Kerr with a thin disk, the sky or the
/// volume disk), for a camera on the home sheet; orbitals are integrated.
pub fn closed_form(renderer: &Renderer) -> bool {
    let em = &renderer.emitters;
    renderer.method().uses_closed_form(&renderer.spacetime)
        && em.orbital.is_none()
        && renderer.camera.sheet > 0.0
}

/// Whether the volume in closed form fits a software rasteriser's loop budget: llvmpipe
/// ends an invocation's loops after a fixed count of iterations (see
/// [`LLVMPIPE_LOOP_GUARD`]), and counts every one — the closed form's elliptic integrals
/// and Jacobi functions, about a hundred per state, as much as the integrator's steps.
/// Measured on `kerr-noise-fine` at 16 samples per pixel: 152 of 82 944 rays ended in
/// error in closed form (682 with root cases 3 and 4 handed to the integrator after
/// /// it, as `cf_volume` does), 88 integrated, when one invocation traced all 16. With at
/// most 4 samples per invocation (both passes) nothing was lost (with light-travel
/// time: 1 sample); beyond that a software rasteriser would integrate the volume. Its
/// invocations now trace one sample each ([`SOFTWARE_SAMPLES_PER_DISPATCH`]), so the
/// closed form fits. Hardware GPUs have no such guard.
fn volume_fits(renderer: &Renderer, software: bool) -> bool {
    // The most samples of a pixel one invocation traces, in either pass.
    let mut samples = renderer
        .refinement()
        .map_or(renderer.spp(), |r| renderer.spp().max(r.strata * r.strata));
    if software {
        samples = samples.min(SOFTWARE_SAMPLES_PER_DISPATCH);
    }
    // Light-travel time adds t̄ in closed form at every state (`cf_time`: a 16-point
    // sum and two Carlson integrals): at 4 samples per pixel rays integrated beside such
    // rays in one workgroup were cut short (a streak of 24 pixels at the shadow's edge in
    // the default scene at 192 × 108), at 1 none.
    let timed = renderer
        .emitters
        .volume
        .as_ref()
        .is_some_and(|v| v.light_travel_time);
    let limit = if timed { 1 } else { 4 };
    !software || samples <= limit
}

/// Builds the upload for a renderer; `Unsupported` for what [`unsupported`] names. With
/// `software` (a software rasteriser, see [`LLVMPIPE_LOOP_GUARD`]) the volume is
/// integrated where its closed form would not fit the guard ([`volume_fits`]).
pub fn build(renderer: &Renderer, software: bool) -> Result<SceneData, GpuError> {
    if let Some(why) = unsupported(renderer) {
        return Err(GpuError::Unsupported(why));
    }
    let st = &renderer.spacetime;
    let mut p: Params = bytemuck::Zeroable::zeroed();
    match st {
        Spacetime::Flat => p.metric = METRIC_FLAT,
        Spacetime::KerrNewman(kn) => {
            p.metric = METRIC_KERR_NEWMAN;
            p.mass = kn.mass as f32;
            p.spin = kn.spin as f32;
            p.charge = kn.charge as f32;
        }
        Spacetime::Ellis(e) => {
            p.metric = METRIC_ELLIS;
            p.throat = e.throat as f32;
        }
        Spacetime::Custom(_) => unreachable!("refused by `unsupported`"),
    }

    // Camera: position, tetrad and the metric there, all from the CPU camera.
    let cam = &renderer.camera;
    p.cam_pos = [cam.pos[1] as f32, cam.pos[2] as f32, cam.pos[3] as f32, 0.0];
    p.cam_sheet = cam.sheet as f32;
    let g = st.g_cov(&cam.pos, cam.sheet);
    let t = &cam.tetrad;
    let lower = |v: &[f64; 4]| spacetime::linalg::mat_vec(&g, v);
    p.tet_u = v4(&lower(&t.u));
    p.tet_r = v4(&lower(&t.e_r));
    p.tet_theta = v4(&lower(&t.e_theta));
    p.tet_phi = v4(&lower(&t.e_phi));
    let with_ref = |v: &[f64; 4]| -> f64 {
        let l = lower(v);
        (0..4).map(|i| l[i] * cam.reference_u[i]).sum()
    };
    p.ref_dot = [
        with_ref(&t.u) as f32,
        with_ref(&t.e_r) as f32,
        with_ref(&t.e_theta) as f32,
        with_ref(&t.e_phi) as f32,
    ];
    let (forward, right, up, scale) = cam.screen_axes();
    p.forward = v3(&forward);
    p.right = v3(&right);
    p.up = v3(&up);
    p.pixel_scale = scale as f32;
    p.width = renderer.width() as u32;
    p.height = renderer.height() as u32;
    p.strata = renderer.strata();

    // Integration settings and where rays end.
    let o = renderer.options();
    // The same caps on every device: on a software rasteriser a long ray is suspended
    // and resumed across dispatches rather than cut short (SOFTWARE_WORK_BUDGET).
    let max_steps = o.max_steps.min(GPU_MAX_STEPS);
    let max_rejected = max_steps;
    p.max_steps = max_steps as u32;
    p.max_rejected = max_rejected as u32;
    p.length_scale = st.scale() as f32;
    p.tolerance = o.tolerance.max(F32_TOLERANCE_FLOOR) as f32;
    p.escape_radius = o
        .escape_radius
        .expect("the renderer always sets an escape radius") as f32;
    p.max_step_fraction = o.max_step_fraction as f32;
    // The shader decides capture per ray from these (`Spacetime::capture`).
    let bounds = st.boundaries();
    if let Some(h) = bounds.horizon {
        p.has_horizon = 1;
        p.horizon = h as f32;
        p.inner_horizon = bounds.inner_horizon.unwrap_or(h) as f32;
    }
    p.capture_radius = gpu_capture_radius(st, &bounds) as f32;
    p.singular_sigma = bounds.singular_sigma as f32;
    p.capture_inside = o.capture_inside.min(3e38) as f32;

    // Emitters.
    let em = &renderer.emitters;
    let table = em.table();
    let blackbody: Vec<[f32; 4]> = table
        .as_f32_slice()
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    p.bb_len = blackbody.len() as u32;
    p.bb_ln_t_min = table.ln_t_min() as f32;
    p.bb_ln_step = table.ln_step() as f32;
    p.bb_t_max = table.t_max() as f32;
    p.t_ref = T_REF as f32;
    let mut flags = 0u32;
    if em.effects.beaming {
        flags |= FLAG_BEAMING;
    }
    if em.effects.color_shift {
        flags |= FLAG_COLOR_SHIFT;
    }
    if em.effects.gravitational_redshift {
        flags |= FLAG_GRAV_REDSHIFT;
    }
    // The sky's shift uses the same three switches as the emitters (Renderer::render_row).
    if renderer.sky_effects()
        != [
            em.effects.color_shift,
            em.effects.beaming,
            em.effects.gravitational_redshift,
        ]
    {
        return Err(GpuError::Unsupported(
            "sky and emitter effect switches differ".into(),
        ));
    }
    if em.effects.shift_law == scene::ShiftLaw::Spectral {
        flags |= FLAG_SPECTRAL;
    }
    if closed_form(renderer) && (em.volume.is_none() || volume_fits(renderer, software)) {
        flags |= FLAG_CLOSED_FORM;
    }
    let grey = table.lookup(emission::sky::GREY_SKY_KELVIN);
    let grey_ln_y = table.ln_luminance_interp(emission::sky::GREY_SKY_KELVIN);
    p.grey_base = [grey[0], grey[1], grey[2], grey_ln_y as f32];
    p.vol_ln_y_ref = table.ln_luminance_interp(T_REF) as f32;
    let mut tables: Vec<[f32; 4]> = Vec::new();
    if let Some(vol) = &em.volume {
        flags |= FLAG_VOLUME;
        let d: VolumeDiskData = vol.data();
        let cells = d.table.len() - 1;
        p.vol_cells = cells as u32;
        let step = (d.r_max - d.r_in) / cells as f64;
        push_radial(
            &mut tables,
            &d.table,
            |i| d.r_in + step * i as f64,
            st,
            &em.motion,
        );
        // Extent and shape of the gas.
        p.vol_r_in = d.r_in as f32;
        p.vol_r_max = d.r_max as f32;
        p.vol_thickness = d.thickness as f32;
        p.vol_flare = d.flare as f32;
        // Absorption and emission.
        p.vol_kappa = d.kappa as f32;
        p.vol_brightness = d.brightness as f32;
        p.vol_temperature = d.temperature as f32;
        p.vol_max_turbulence = d.max_turbulence as f32;
        p.vol_band = d.band as f32;
        // The two cross-faded copies of the pattern: (weight, rotation time).
        p.copy1_weight = d.copies[0].0 as f32;
        p.copy1_time = d.copies[0].1 as f32;
        p.copy2_weight = d.copies[1].0 as f32;
        p.copy2_time = d.copies[1].1 as f32;
        if d.light_travel_time && d.rotate && d.noise.is_some() {
            // Crossfade::new at t_camera + Δt, split so that f32 only carries Δt:
            // floor(k(t + Δt)) = floor(kt) + floor(frac(kt) + kΔt) exactly.
            flags |= FLAG_LIGHT_TRAVEL;
            let kt = d.crossfade_rate * d.time;
            p.ltt_rate = d.crossfade_rate as f32;
            p.ltt_frac = (kt - kt.floor()) as f32;
            p.ltt_base = (d.time - kt.floor() / d.crossfade_rate) as f32;
            p.ltt_linear = (d.crossfade_blend == scene::CrossfadeBlend::Linear) as u32;
        }
        if let Some(n) = &d.noise {
            flags |= FLAG_NOISE;
            // Octaves and cells around φ, then the cell sizes and the octave ratios.
            p.noise_octaves = n.octaves;
            p.noise_cells_phi = n.cells_phi;
            p.noise_scale_r = n.scale_r as f32;
            p.noise_scale_z = n.scale_z as f32;
            p.noise_contrast = n.contrast as f32;
            p.noise_lacunarity = n.lacunarity as f32;
            p.noise_gain = n.gain as f32;
            for (i, w) in n.permutation.iter().enumerate() {
                p.perm[i / 4][i % 4] = *w;
            }
        }
    }
    if let Some(thin) = &em.thin {
        flags |= FLAG_THIN;
        let d = thin.data();
        p.thin_offset = tables.len() as u32;
        p.thin_cells = THIN_CELLS as u32;
        let flux = thin.flux_table(THIN_CELLS);
        push_radial(
            &mut tables,
            &flux,
            |i| thin.table_radius(i, THIN_CELLS),
            st,
            &em.motion,
        );
        p.thin_r_in = d.r_in as f32;
        p.thin_r_out = d.r_out as f32;
        p.thin_temperature = d.temperature as f32;
        p.thin_ln_y_ref = table.ln_luminance_interp(d.temperature) as f32;
        p.thin_brightness = d.brightness as f32;
    }
    if let Some(orb) = &em.orbital {
        flags |= FLAG_ORBITAL;
        let d = orb.data(table);
        // Quantum numbers, and whether the real orbital is drawn.
        p.orb_n = d.n;
        p.orb_l = d.l;
        p.orb_m = d.m;
        p.orb_real = d.real as u32;
        // Normalisations, Bohr radius, extent and 1/max density.
        p.orb_radial_norm = d.radial_norm as f32;
        p.orb_angular_norm2 = d.angular_norm2 as f32;
        p.orb_bohr = d.bohr as f32;
        p.orb_radius = d.radius as f32;
        p.orb_inv_max = d.inv_max as f32;
        // Appearance.
        p.orb_brightness = d.brightness as f32;
        p.orb_opacity = d.opacity as f32;
        p.orb_color = [d.color[0], d.color[1], d.color[2], 0.0];
    }
    if let Some(pl) = em.motion.plunge {
        p.plunge = [
            pl.r_isco as f32,
            pl.energy as f32,
            pl.angular_momentum as f32,
            1.0,
        ];
    }
    p.flags = flags;
    if tables.is_empty() {
        tables.push([0.0; 4]);
    }

    // Skies.
    let mut sky_pixels: Vec<[f32; 4]> = Vec::new();
    for (k, sky) in renderer.skies().iter().enumerate() {
        match sky.data() {
            SkyData::Black => p.sky_kind[k] = SKY_BLACK,
            SkyData::Uniform(b) => {
                p.sky_kind[k] = SKY_UNIFORM;
                p.sky_brightness[k] = b as f32;
            }
            SkyData::Stars {
                cells,
                probability,
                sigma,
                seed,
                brightness,
            } => {
                p.sky_kind[k] = SKY_STARS;
                p.sky_cells[k] = cells;
                p.sky_probability[k] = probability as f32;
                p.sky_sigma[k] = sigma as f32;
                p.sky_seed[k] = seed;
                p.sky_brightness[k] = brightness as f32;
            }
            SkyData::Image {
                width,
                height,
                pixels,
                brightness,
            } => {
                p.sky_kind[k] = SKY_IMAGE;
                p.sky_width[k] = width as u32;
                p.sky_height[k] = height as u32;
                p.sky_offset[k] = sky_pixels.len() as u32;
                p.sky_brightness[k] = brightness as f32;
                sky_pixels.extend(pixels.iter().map(|c| [c[0], c[1], c[2], 0.0]));
            }
        }
    }
    if sky_pixels.is_empty() {
        sky_pixels.push([0.0; 4]);
    }
    Ok(SceneData {
        params: p,
        tables,
        blackbody,
        sky_pixels,
    })
}
