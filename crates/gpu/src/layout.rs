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

/// What [`shared_struct!`] implements.
pub trait SharedStruct: bytemuck::Pod {
    /// The WGSL `struct` declaration.
    fn wgsl() -> String;
    /// Every field's offsets.
    fn layout() -> Vec<FieldLayout>;
    /// Size of the WGSL struct (rounded up to its alignment, 16).
    fn wgsl_size() -> usize;
}

/// Declares a struct shared by host and shader (see the module docs).
macro_rules! shared_struct {
    ($(#[doc = $doc:literal])* $name:ident { $($(#[doc = $fdoc:literal])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $($(#[doc = $fdoc])* pub $field: $ty,)*
        }
        impl $crate::layout::SharedStruct for $name {
            fn wgsl() -> String {
                let mut s = format!("struct {} {{\n", stringify!($name));
                $(s += &format!("    {}: {},\n", stringify!($field),
                    <$ty as $crate::layout::WgslType>::wgsl_name());)*
                s += "}\n";
                s
            }
            fn layout() -> Vec<$crate::layout::FieldLayout> {
                let mut offset = 0usize;
                let mut out = Vec::new();
                $(
                    let align = <$ty as $crate::layout::WgslType>::ALIGN;
                    offset = offset.div_ceil(align) * align;
                    out.push($crate::layout::FieldLayout {
                        name: stringify!($field),
                        wgsl_offset: offset,
                        rust_offset: core::mem::offset_of!($name, $field),
                        size: <$ty as $crate::layout::WgslType>::SIZE,
                    });
                    offset += <$ty as $crate::layout::WgslType>::SIZE;
                )*
                let _ = offset;
                out
            }
            fn wgsl_size() -> usize {
                let end = Self::layout().last().map_or(0, |f| f.wgsl_offset + f.size);
                end.div_ceil(16) * 16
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
        tet_u: [f32; 4],
        tet_r: [f32; 4],
        tet_theta: [f32; 4],
        tet_phi: [f32; 4],
        /// u·u_ref, e_r·u_ref, e_θ·u_ref, e_φ·u_ref with the camera's reference observer
        /// u_ref (static, or ZAMO; the camera's own u inside a horizon): k·u_ref for the
        /// Doppler-only shift k·u / k·u_ref.
        ref_dot: [f32; 4],
        /// Viewing axes in tetrad components (e_r, e_θ, e_φ).
        forward: [f32; 4],
        right: [f32; 4],
        up: [f32; 4],
        pixel_scale: f32,
        width: u32,
        height: u32,
        strata: u32,
        cam_sheet: f32,
        /// `constants::METRIC_*`.
        metric: u32,
        max_steps: u32,
        max_rejected: u32,
        mass: f32,
        spin: f32,
        charge: f32,
        throat: f32,
        length_scale: f32,
        tolerance: f32,
        escape_radius: f32,
        max_step_fraction: f32,
        /// Signed outer horizon radius (used when has_horizon = 1).
        horizon: f32,
        has_horizon: u32,
        /// Boundaries::capture_radius: r+ + margin, the deepest a captured ray is followed.
        capture_radius: f32,
        singular_sigma: f32,
        /// TraceOptions::capture_inside (emitters' inner edge; 3e38 for none).
        capture_inside: f32,
        /// Signed inner horizon radius (used when has_horizon = 1).
        inner_horizon: f32,
        /// Emitter switches (the `constants::FLAG_*` bits).
        flags: u32,
        bb_len: u32,
        bb_ln_t_min: f32,
        bb_ln_step: f32,
        bb_t_max: f32,
        t_ref: f32,
        vol_cells: u32,
        thin_cells: u32,
        thin_offset: u32,
        noise_octaves: u32,
        noise_cells_phi: u32,
        _pad0: u32,
        vol_r_in: f32,
        vol_r_max: f32,
        vol_thickness: f32,
        vol_flare: f32,
        vol_kappa: f32,
        vol_brightness: f32,
        vol_temperature: f32,
        vol_max_turbulence: f32,
        noise_scale_r: f32,
        noise_scale_z: f32,
        noise_contrast: f32,
        noise_lacunarity: f32,
        noise_gain: f32,
        copy1_weight: f32,
        copy1_time: f32,
        copy2_weight: f32,
        copy2_time: f32,
        thin_r_in: f32,
        thin_r_out: f32,
        thin_temperature: f32,
        thin_brightness: f32,
        orb_radial_norm: f32,
        orb_angular_norm2: f32,
        orb_bohr: f32,
        orb_radius: f32,
        orb_inv_max: f32,
        orb_brightness: f32,
        orb_opacity: f32,
        orb_n: u32,
        orb_l: u32,
        orb_m: i32,
        orb_real: u32,
        /// ln Y(T_REF) and ln Y(thin_temperature): the brightness references of the
        /// spectral shift law (`render::shift::Brightness`).
        vol_ln_y_ref: f32,
        thin_ln_y_ref: f32,
        orb_color: [f32; 4],
        /// Unit-luminance blackbody colour at 6500 K (`render::sky::grey_tint`'s base),
        /// and ln Y(6500 K) in w.
        grey_base: [f32; 4],
        /// Light-travel time (FLAG_LIGHT_TRAVEL): cross-fade rate k, frac(k t_camera) and
        /// t_camera − floor(k t_camera)/k, from the host's f64 so that the shader adds only
        /// the ray's (small) Δt to them; 1 for the seed's linear blend (`disk.crossfade_blend`),
        /// 0 for the equal-power one.
        ltt_rate: f32,
        ltt_frac: f32,
        ltt_base: f32,
        ltt_linear: u32,
        /// Per sky (x: home, y: second): kind (`constants::SKY_*`), star
        /// cells per cube face, star seed, image size and offset in the pixel buffer.
        sky_kind: [u32; 4],
        sky_cells: [u32; 4],
        sky_seed: [u32; 4],
        sky_width: [u32; 4],
        sky_height: [u32; 4],
        sky_offset: [u32; 4],
        sky_brightness: [f32; 4],
        sky_probability: [f32; 4],
        sky_sigma: [f32; 4],
        /// The disk's gas inside the ISCO (`render::gas::Plunge`): r_isco, E, L, and 1
        /// when it plunges (0: no ISCO).
        plunge: [f32; 4],
        /// The Perlin permutation, four entries per word.
        perm: [[u32; 4]; 16],
    }
}

shared_struct! {
    /// The band of rows one dispatch renders; `refine` > 0: the adaptive refinement
    /// pass, with that many strata per side, of the pixels whose `film_rgb.w` is set.
    Tile {
        y0: u32,
        rows: u32,
        refine: u32,
        _pad1: u32,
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
