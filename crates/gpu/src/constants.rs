//! The numbers the host and the shaders must agree on, defined once here. The shaders do
//! not spell them: [`wgsl_declarations`] writes them as a WGSL `const` block that
//! [`crate::shaders`] puts before the shader text (as [`crate::layout`] does with the
//! structs), so a shader that uses a name not defined here fails to compile.
//!
//! Where the CPU back end owns a number (a fate's code, the integrator's tableau, the
//! refinement salt, the transmittance at which a ray stops, the grey sky's temperature,
//! the Perlin octave offset), the constant here is that number, read from the `render`
//! or `spacetime` item that defines it.

use spacetime::FateKind;

/// A constant's value, as WGSL spells it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    U32(u32),
    F32(f32),
    Vec3(f32, f32, f32),
}

/// An f32 as a WGSL literal: the exact decimal value of the f32 (printed through f64,
/// whose shortest round-trip form of an f32 value is that value), so that WGSL's
/// conversion of the abstract float to f32 is exact and gives back the same bits.
fn f32_literal(v: f32) -> String {
    let s = format!("{:?}", v as f64);
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

impl Value {
    fn wgsl_type(self) -> &'static str {
        match self {
            Value::U32(_) => "u32",
            Value::F32(_) => "f32",
            Value::Vec3(..) => "vec3<f32>",
        }
    }

    fn wgsl_literal(self) -> String {
        match self {
            Value::U32(v) => format!("{v}u"),
            Value::F32(v) => f32_literal(v),
            Value::Vec3(x, y, z) => format!(
                "vec3<f32>({}, {}, {})",
                f32_literal(x),
                f32_literal(y),
                f32_literal(z)
            ),
        }
    }
}

trait IntoValue {
    fn value(self) -> Value;
}
impl IntoValue for u32 {
    fn value(self) -> Value {
        Value::U32(self)
    }
}
impl IntoValue for f32 {
    fn value(self) -> Value {
        Value::F32(self)
    }
}
impl IntoValue for [f32; 3] {
    fn value(self) -> Value {
        Value::Vec3(self[0], self[1], self[2])
    }
}

/// Declares each constant as a Rust `pub const` and lists it in [`shared`].
macro_rules! shared_constants {
    ($($(#[$doc:meta])* $name:ident: $ty:ty = $value:expr;)*) => {
        $($(#[$doc])* pub const $name: $ty = $value;)*

        /// The constants declared with `shared_constants!`, by name.
        fn declared() -> Vec<(String, Value)> {
            vec![$((stringify!($name).to_string(), IntoValue::value($name))),*]
        }
    };
}

shared_constants! {
    /// `Params::metric`: which spacetime.
    METRIC_FLAT: u32 = 0;
    METRIC_KERR_NEWMAN: u32 = 1;
    METRIC_ELLIS: u32 = 2;

    /// Bits of `Params::flags`: the emitters present, the effects switched on, the
    /// disk's noise and its light-travel-time pattern, the spectral shift law.
    FLAG_VOLUME: u32 = 1 << 0;
    FLAG_THIN: u32 = 1 << 1;
    FLAG_ORBITAL: u32 = 1 << 2;
    FLAG_BEAMING: u32 = 1 << 3;
    FLAG_COLOR_SHIFT: u32 = 1 << 4;
    FLAG_GRAV_REDSHIFT: u32 = 1 << 5;
    FLAG_NOISE: u32 = 1 << 6;
    FLAG_LIGHT_TRAVEL: u32 = 1 << 7;
    FLAG_SPECTRAL: u32 = 1 << 8;
    /// Kerr rays in closed form (`kerr_rays.wgsl`) for a thin disk, the sky and the
    /// volume disk.
    FLAG_CLOSED_FORM: u32 = 1 << 9;

    /// `Params::sky_kind`: `emission::sky::SkyData`'s variants.
    SKY_BLACK: u32 = 0;
    SKY_UNIFORM: u32 = 1;
    SKY_STARS: u32 = 2;
    SKY_IMAGE: u32 = 3;

    /// `PostParams::tone`: `scene::ToneMapKind`.
    TONE_ACES: u32 = 0;
    TONE_REINHARD: u32 = 1;
    TONE_NONE: u32 = 2;

    /// A ray's state in the shader that is not a fate (beyond every `FateKind` code):
    /// still travelling, and (termination_inside) left the outer horizon, an ordinary ray
    /// from then on.
    FATE_NONE: u32 = 99;
    FATE_LEFT: u32 = 98;
    /// Out of its dispatch's work budget, its state kept for the next (trace_ray).
    FATE_SUSPENDED: u32 = 97;
    /// The bit of a pixel's fate set (film_rgb.w) for an escape into the second universe.
    FATE_BIT_SECOND_UNIVERSE: u32 = render::adaptive::SECOND_UNIVERSE_BIT;

    /// The bit of film_rgb.w that marks a pixel's partial sums between the dispatches of
    /// its samples (above every fate bit).
    FILM_PARTIAL_BIT: u32 = 1 << 8;

    /// The trace's counters: one per fate code (rays), then accepted steps and non-finite
    /// pixels.
    COUNTER_STEPS: u32 = FateKind::COUNT as u32;
    COUNTER_NAN: u32 = COUNTER_STEPS + 1;
    /// Rays suspended by the dispatch (resumed by the next).
    COUNTER_SUSPENDED: u32 = COUNTER_NAN + 1;
    COUNTERS: u32 = COUNTER_SUSPENDED + 1;
    /// vec4 texels of one suspended ray in the carry buffer (`store_carry`).
    CARRY_TEXELS: u32 = 8;

    /// Invocations per side of a compute workgroup (8 × 8 × 1), in every entry point; the
    /// host dispatches ⌈width / 8⌉ × ⌈rows / 8⌉ groups.
    WORKGROUP_SIZE: u32 = 8;

    /// The salt of the refinement pass's jitter (`Renderer::stratified_point`).
    REFINEMENT_SALT: u32 = render::renderer::REFINEMENT_SALT;

    /// Entries of the Perlin permutation less one: lattice indices are taken `& 255`.
    PERMUTATION_MASK: u32 = emission::noise::REFERENCE_PERMUTATION.len() as u32 - 1;

    /// Transmittance below which a ray stops gathering emission (the emitters' rule).
    MIN_TRANSMITTANCE: f32 = emission::emitters::MIN_TRANSMITTANCE as f32;

    /// The closed-form volume's chord straightness (a fraction of H) and the radius it
    /// samples within, over r_max (`kerr_rays.wgsl`, `cf_volume`).
    CHORD_SAG: f32 = emission::emitters::CHORD_SAG as f32;
    CLOSED_FORM_GAS_MARGIN: f32 = emission::emitters::CLOSED_FORM_GAS_MARGIN as f32;

    /// Temperature (K) of the grey body the image and uniform skies shift like.
    GREY_SKY_KELVIN: f32 = emission::sky::GREY_SKY_KELVIN as f32;

    /// The offset between the noise's octaves (`emission::noise::OCTAVE_OFFSET`).
    OCTAVE_OFFSET: [f32; 3] = emission::noise::OCTAVE_OFFSET;
}

const _: () = assert!(
    FATE_NONE as usize >= FateKind::COUNT && FATE_LEFT as usize >= FateKind::COUNT,
    "the shader's non-fates must not be fate codes"
);

/// Every shared constant: those above, one `FATE_<NAME>` per [`FateKind`] (its code), and
/// the integrator's Dormand–Prince tableau (`spacetime::DORMAND_PRINCE`, rounded to f32).
pub fn shared() -> Vec<(String, Value)> {
    let mut all = declared();
    for kind in FateKind::ALL {
        let name = format!("FATE_{}", kind.name().to_uppercase());
        all.push((name, Value::U32(kind.code() as u32)));
    }
    for (name, value) in spacetime::DORMAND_PRINCE {
        all.push((name.to_string(), Value::F32(*value as f32)));
    }
    all
}

/// Points of the Gauss–Legendre rule of the closed form's radial azimuth integral
/// (`kerr_rays.wgsl`, `cf_radial_piece`: the azimuth's and t̄'s).
pub const CLOSED_FORM_GL_ORDER: usize = 16;

/// The Gauss–Legendre rule of the closed form (`emission::quadrature`, rounded to f32) as
/// WGSL `const` arrays `CF_GL_NODES`, `CF_GL_WEIGHTS` and their length `CF_GL_ORDER`.
pub fn quadrature_declarations() -> String {
    let rule = emission::quadrature::GaussLegendre::new(CLOSED_FORM_GL_ORDER);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| f32_literal(*x as f32))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let n = CLOSED_FORM_GL_ORDER;
    format!(
        "const CF_GL_ORDER: u32 = {n}u;\nconst CF_GL_NODES = array<f32, {n}>({});\nconst CF_GL_WEIGHTS = array<f32, {n}>({});\n",
        list(&rule.nodes),
        list(&rule.weights)
    )
}

/// The WGSL `const` block of every shared constant.
pub fn wgsl_declarations() -> String {
    shared()
        .into_iter()
        .map(|(name, v)| format!("const {name}: {} = {};\n", v.wgsl_type(), v.wgsl_literal()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_literals_are_wgsl_floats() {
        assert_eq!(f32_literal(6500.0), "6500.0");
        assert_eq!(f32_literal(0.5), "0.5");
        assert!(f32_literal(1e-4).parse::<f64>().unwrap() as f32 == 1e-4);
    }
}
