//! Structs shared by the host and the shaders, defined once.
//!
//! [`shared_struct!`] declares a `#[repr(C)]` bytemuck struct and generates its WGSL
//! declaration from the same field list, so a field cannot be added, renamed or
//! reordered on one side only. Fields are 4-byte scalars (`f32`, `u32`, `i32`) or
//! 16-byte vectors (`[f32; 4]` = `vec4<f32>`, `[u32; 4]` = `vec4<u32>`, arrays of
//! `vec4<u32>`); Rust lays those out without padding, and the WGSL layout rules
//! (align 16 for vectors) agree as long as every vector starts at a multiple of 16
//! bytes. [`SharedStruct::layout`] computes the WGSL offsets by the rules of the WGSL
//! specification (§ "Memory layout") and the tests compare them with Rust's
//! `offset_of!` and with the offsets naga itself assigns when it compiles the shader.

/// A type that can be a field of a shared struct.
pub trait WgslType {
    const ALIGN: usize;
    const SIZE: usize;
    fn wgsl_name() -> String;
}

impl WgslType for f32 {
    const ALIGN: usize = 4;
    const SIZE: usize = 4;
    fn wgsl_name() -> String {
        "f32".into()
    }
}
impl WgslType for u32 {
    const ALIGN: usize = 4;
    const SIZE: usize = 4;
    fn wgsl_name() -> String {
        "u32".into()
    }
}
impl WgslType for i32 {
    const ALIGN: usize = 4;
    const SIZE: usize = 4;
    fn wgsl_name() -> String {
        "i32".into()
    }
}
impl WgslType for [f32; 4] {
    const ALIGN: usize = 16;
    const SIZE: usize = 16;
    fn wgsl_name() -> String {
        "vec4<f32>".into()
    }
}
impl WgslType for [u32; 4] {
    const ALIGN: usize = 16;
    const SIZE: usize = 16;
    fn wgsl_name() -> String {
        "vec4<u32>".into()
    }
}
impl<const N: usize> WgslType for [[u32; 4]; N] {
    const ALIGN: usize = 16;
    const SIZE: usize = 16 * N;
    fn wgsl_name() -> String {
        format!("array<vec4<u32>, {N}>")
    }
}

/// One field of a shared struct: name, WGSL offset (by the layout rules), Rust offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldLayout {
    pub name: &'static str,
    pub wgsl_offset: usize,
    pub rust_offset: usize,
    pub size: usize,
}

/// A field as [`shared_struct!`] declares it: its name, Rust offset and WGSL type.
pub struct FieldDecl {
    pub name: &'static str,
    pub rust_offset: usize,
    pub align: usize,
    pub size: usize,
    pub wgsl_name: String,
}

impl FieldDecl {
    pub fn of<T: WgslType>(name: &'static str, rust_offset: usize) -> FieldDecl {
        FieldDecl {
            name,
            rust_offset,
            align: T::ALIGN,
            size: T::SIZE,
            wgsl_name: T::wgsl_name(),
        }
    }
}

/// What [`shared_struct!`] implements.
pub trait SharedStruct: bytemuck::Pod {
    const NAME: &'static str;
    /// The fields in declaration order.
    fn fields() -> Vec<FieldDecl>;

    /// The WGSL `struct` declaration.
    fn wgsl() -> String {
        let mut s = format!("struct {} {{\n", Self::NAME);
        for f in Self::fields() {
            s += &format!("    {}: {},\n", f.name, f.wgsl_name);
        }
        s + "}\n"
    }

    /// Every field's offsets, the WGSL ones by the layout rules.
    fn layout() -> Vec<FieldLayout> {
        let mut offset = 0usize;
        let mut out = Vec::new();
        for f in Self::fields() {
            offset = offset.div_ceil(f.align) * f.align;
            out.push(FieldLayout {
                name: f.name,
                wgsl_offset: offset,
                rust_offset: f.rust_offset,
                size: f.size,
            });
            offset += f.size;
        }
        out
    }

    /// Size of the WGSL struct (rounded up to its alignment, 16).
    fn wgsl_size() -> usize {
        let end = Self::layout().last().map_or(0, |f| f.wgsl_offset + f.size);
        end.div_ceil(16) * 16
    }
}

/// Declares a struct shared by host and shader (see the module docs). Fields of one
/// type that belong together may share a declaration (`mass, spin, charge: f32`); a
/// doc comment before a group describes the group.
macro_rules! shared_struct {
    (
        $(#[doc = $doc:literal])*
        $name:ident {
            $($(#[doc = $fdoc:literal])* $first:ident $(, $rest:ident)* : $ty:ty),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $($(#[doc = $fdoc])* pub $first: $ty, $(pub $rest: $ty,)*)*
        }
        impl $crate::layout::SharedStruct for $name {
            const NAME: &'static str = stringify!($name);
            fn fields() -> Vec<$crate::layout::FieldDecl> {
                use $crate::layout::FieldDecl;
                vec![$(
                    FieldDecl::of::<$ty>(stringify!($first), core::mem::offset_of!($name, $first)),
                    $(FieldDecl::of::<$ty>(stringify!($rest), core::mem::offset_of!($name, $rest)),)*
                )*]
            }
        }
    };
}

shared_struct! {
    /// Everything constant over one render: camera, spacetime, integrator, emitters, skies.
    /// Lengths in units of M, as on the CPU; all numbers rounded from the CPU's f64.
    Params {
        /// Camera event (x, y, z; w unused).
        cam_pos: [f32; 4],
        /// Camera tetrad legs u, e_r, e_θ, e_φ lowered with g at the camera (covariant
        /// (t, x, y, z), computed in f64 on the host): the launch momentum is
        /// k_μ = −u_μ + n^a e_aμ without an f32 product of large components.
        tet_u, tet_r, tet_theta, tet_phi: [f32; 4],
        /// u·u_ref, e_r·u_ref, e_θ·u_ref, e_φ·u_ref with the camera's reference observer
        /// u_ref (static, or ZAMO; the camera's own u inside a horizon): k·u_ref for the
        /// Doppler-only shift k·u / k·u_ref.
        ref_dot: [f32; 4],
        /// Viewing axes in tetrad components (e_r, e_θ, e_φ).
        forward, right, up: [f32; 4],
        /// Image-plane units per pixel, 2 tan(fov/2)/height (`Camera::screen_axes`).
        pixel_scale: f32,
        /// Image size in pixels.
        width, height: u32,
        /// Strata per pixel side of the uniform sampling (spp = strata²).
        strata: u32,
        /// The camera's sheet (+1 home, −1 the wormhole's or ring's other side).
        cam_sheet: f32,
        /// `constants::METRIC_*`.
        metric: u32,
        /// Step caps per ray (accepted, rejected), within the dispatch's budget.
        max_steps, max_rejected: u32,
        /// Kerr–Newman M, a, Q; the Ellis throat b₀.
        mass, spin, charge, throat: f32,
        /// `Spacetime::scale`, the length the step control measures against.
        length_scale: f32,
        /// Dormand–Prince tolerance, floored for f32 (`F32_TOLERANCE_FLOOR`).
        tolerance: f32,
        /// Where a ray has escaped, and the largest step as a fraction of r.
        escape_radius, max_step_fraction: f32,
        /// Signed outer horizon radius (used when has_horizon = 1).
        horizon: f32,
        has_horizon: u32,
        /// Boundaries::capture_radius (r+ + margin, the deepest a captured ray is followed)
        /// and singular_sigma (the Σ below which a ray has hit the ring singularity).
        capture_radius, singular_sigma: f32,
        /// TraceOptions::capture_inside (emitters' inner edge; 3e38 for none).
        capture_inside: f32,
        /// Signed inner horizon radius (used when has_horizon = 1).
        inner_horizon: f32,
        /// Emitter switches (the `constants::FLAG_*` bits).
        flags: u32,
        /// Blackbody table (`color::BlackbodyTable`): entries, ln T of the first, ln-T step,
        /// its highest T; and T_REF, the volume disk's reference temperature.
        bb_len: u32,
        bb_ln_t_min, bb_ln_step, bb_t_max, t_ref: f32,
        /// Radial table cells of the volume disk and of the thin disk, and where the
        /// thin disk's table starts in the table buffer.
        vol_cells, thin_cells, thin_offset: u32,
        /// Turbulence (`disk.noise`): octaves and cells around φ, then the scales and
        /// ratios below.
        noise_octaves, noise_cells_phi: u32,
        /// The volume's polar band |cos θ| ≤ vol_band, beyond which no sample holds gas
        /// (`VolumeDisk::polar_band`; the closed form jumps over the rest).
        vol_band: f32,
        /// The volume disk (`emission::emitters::volume`): radii, shape, opacity,
        /// brightness, temperature and the largest noise factor exp(1.2 c W).
        vol_r_in, vol_r_max, vol_thickness, vol_flare: f32,
        vol_kappa, vol_brightness, vol_temperature, vol_max_turbulence: f32,
        /// The turbulence's cell sizes in ln r and z/h, contrast, and octave ratios.
        noise_scale_r, noise_scale_z, noise_contrast, noise_lacunarity, noise_gain: f32,
        /// The two cross-faded copies of the pattern: weight and rotation time each.
        copy1_weight, copy1_time, copy2_weight, copy2_time: f32,
        /// The thin disk (`emission::emitters::thin`): radii, temperature, brightness.
        thin_r_in, thin_r_out, thin_temperature, thin_brightness: f32,
        /// The hydrogen orbital (`emission::emitters::orbital`): normalisations, Bohr
        /// radius, extent, 1/max density, brightness, opacity, then n, l, m and
        /// whether the real form is drawn.
        orb_radial_norm, orb_angular_norm2, orb_bohr, orb_radius, orb_inv_max: f32,
        orb_brightness, orb_opacity: f32,
        orb_n, orb_l: u32,
        orb_m: i32,
        orb_real: u32,
        /// ln Y(T_REF) and ln Y(thin_temperature): the brightness references of the
        /// spectral shift law (`emission::shift::Brightness`).
        vol_ln_y_ref, thin_ln_y_ref: f32,
        orb_color: [f32; 4],
        /// Unit-luminance blackbody colour at 6500 K (`emission::sky::grey_tint`'s base),
        /// and ln Y(6500 K) in w.
        grey_base: [f32; 4],
        /// Light-travel time (FLAG_LIGHT_TRAVEL): cross-fade rate k, frac(k t_camera) and
        /// t_camera − floor(k t_camera)/k, from the host's f64 so that the shader adds only
        /// the ray's (small) Δt to them; 1 for the seed's linear blend (`disk.crossfade_blend`),
        /// 0 for the equal-power one.
        ltt_rate, ltt_frac, ltt_base: f32,
        ltt_linear: u32,
        /// Per sky (x: home, y: second): kind (`constants::SKY_*`), star
        /// cells per cube face, star seed, image size and offset in the pixel buffer.
        sky_kind, sky_cells, sky_seed, sky_width, sky_height, sky_offset: [u32; 4],
        /// Per sky: brightness, and the stars' probability per cell and angular width σ.
        sky_brightness, sky_probability, sky_sigma: [f32; 4],
        /// The disk's gas inside the ISCO (`emission::gas::Plunge`): r_isco, E, L, and 1
        /// when it plunges (0: no ISCO).
        plunge: [f32; 4],
        /// The Perlin permutation, four entries per word.
        perm: [[u32; 4]; 16],
    }
}

shared_struct! {
    /// The band of rows one dispatch renders; `refine` > 0: the adaptive refinement
    /// pass, with that many strata per side, of the pixels whose `film_rgb.w` is set.
    /// The dispatch traces samples `sample_begin..sample_end` of each pixel: all of them
    /// on a hardware GPU, one at a time on a software rasteriser
    /// (`scene_data::SOFTWARE_SAMPLES_PER_DISPATCH`), the sums carried in the film
    /// between dispatches.
    Tile {
        y0, rows, refine, sample_begin, sample_end: u32,
        /// 1: go on with the rays the previous dispatch of this share suspended.
        resume: u32,
        /// Work (steps, rejected steps, emitter samples) an invocation's ray may spend
        /// before it is suspended; 0: unlimited (hardware GPUs).
        work_budget: u32,
        _pad0: u32,
    }
}

shared_struct! {
    /// Post-processing settings (see `render::post`).
    PostParams {
        width: u32,
        height: u32,
        /// Entries of the half kernel (1 = no blur).
        kernel_len: u32,
        /// `constants::TONE_*`.
        tone: u32,
        exposure_scale: f32,
        threshold: f32,
        knee: f32,
        strength: f32,
        /// > 0: the colour is the bolometric channel divided by this (grey).
        grey_scale: f32,
        /// The knee as an integer power when it is one (≤ 64), else −1.
        int_knee: i32,
        _pad0: u32,
        _pad1: u32,
    }
}

/// The WGSL declarations of every shared struct, prepended to the shaders.
pub fn wgsl_declarations() -> String {
    format!("{}{}{}", Params::wgsl(), Tile::wgsl(), PostParams::wgsl())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<T: SharedStruct>() {
        for f in T::layout() {
            assert_eq!(f.wgsl_offset, f.rust_offset, "field {}", f.name);
        }
        assert_eq!(std::mem::size_of::<T>(), T::wgsl_size());
    }

    #[test]
    fn rust_and_wgsl_layouts_agree() {
        check::<Params>();
        check::<Tile>();
        check::<PostParams>();
    }

    #[test]
    fn post_shader_compiles() {
        crate::shaders::validated(&crate::shaders::post_source());
    }

    /// The offsets naga assigns when it compiles the real shader source.
    #[test]
    fn naga_agrees_with_the_rust_offsets() {
        let module = crate::shaders::validated(&crate::shaders::trace_source());
        let mut checked = 0;
        for (_, ty) in module.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner)
            else {
                continue;
            };
            let layout = match name.as_str() {
                "Params" => Params::layout(),
                "Tile" => Tile::layout(),
                "PostParams" => PostParams::layout(),
                _ => continue,
            };
            assert_eq!(members.len(), layout.len(), "{name}");
            for (m, f) in members.iter().zip(&layout) {
                assert_eq!(m.name.as_deref(), Some(f.name));
                assert_eq!(m.offset as usize, f.rust_offset, "{name}.{}", f.name);
            }
            let size = match name.as_str() {
                "Params" => std::mem::size_of::<Params>(),
                "Tile" => std::mem::size_of::<Tile>(),
                _ => std::mem::size_of::<PostParams>(),
            };
            assert_eq!(*span as usize, size, "{name}");
            checked += 1;
        }
        assert_eq!(checked, 3, "all three shared structs found in the shader");
    }
}
