//! Everything the shader reads, built on the CPU from the CPU back end's own objects
//! (`render::Renderer`: its camera, emitters, skies and integration settings), so the
//! two back ends start from the very same numbers.

use crate::constants::*;
use crate::layout::Params;
use crate::GpuError;
use render::emitters::{VolumeDiskData, T_REF};
use render::gas::GasMotion;
use render::sky::SkyData;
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

/// Loop iterations (accepted plus rejected steps, over all the rays of a pixel) that one
/// shader invocation may run on llvmpipe (lavapipe). Its code generator ends long loops
/// (a guard against hangs, nominally after 65 535 iterations), and a ray cut off that way
/// vanishes without a fate: measured on the naked-singularity preset, 8 of 20 736 rays
/// vanished with a budget of 30 000 per pixel and none with 20 000.
pub const LLVMPIPE_ITERATIONS: usize = 20000;

/// Why the GPU back end cannot render this scene, if it cannot, decided from the scene
/// alone (no device is opened): a custom metric, a time-dependent one, or the `[formula]`
/// plasma have no WGSL version. `--backend auto` asks this before it looks for an adapter,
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
/// [`LLVMPIPE_ITERATIONS`]), and counts every one — the closed form's elliptic integrals
/// and Jacobi functions, about a hundred per state, as much as the integrator's steps.
/// Measured on `kerr-noise-fine` at 16 samples per pixel: 152 of 82 944 rays ended in
/// error in closed form (682 with root cases 3 and 4 handed to the integrator after
/// it, as `cf_volume` does), 88 integrated. With at most 4 samples per pixel (both passes) nothing was
/// lost (with light-travel time: 1 sample); beyond that a software rasteriser integrates
/// the volume. Hardware GPUs have no such guard.
fn volume_fits(renderer: &Renderer, iteration_budget: Option<usize>) -> bool {
    let samples = renderer
        .refinement()
        .map_or(renderer.spp(), |r| renderer.spp().max(r.strata * r.strata));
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
    iteration_budget.is_none() || samples <= limit
}

/// Builds the upload for a renderer; `Unsupported` for what [`unsupported`] names. With
/// `iteration_budget` (software rasterisers, see [`LLVMPIPE_ITERATIONS`]) the accepted and
/// rejected steps of each of a pixel's rays are capped so the pixel stays within it.
pub fn build(renderer: &Renderer, iteration_budget: Option<usize>) -> Result<SceneData, GpuError> {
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
    let mut max_steps = o.max_steps.min(GPU_MAX_STEPS);
    let mut max_rejected = max_steps;
    if let Some(budget) = iteration_budget {
        // Two thirds for accepted steps, one third for rejections, per ray.
        let per_ray = budget / renderer.spp().max(1) as usize;
        max_steps = max_steps.min((2 * per_ray / 3).max(100));
        max_rejected = max_rejected.min((per_ray / 3).max(50));
    }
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
    if closed_form(renderer) && (em.volume.is_none() || volume_fits(renderer, iteration_budget)) {
        flags |= FLAG_CLOSED_FORM;
    }
    let grey = table.lookup(render::sky::GREY_SKY_KELVIN);
    let grey_ln_y = table.ln_luminance_interp(render::sky::GREY_SKY_KELVIN);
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
