//! Plain data for other back ends: the GPU crate uploads exactly these numbers and
//! tables, so both back ends work from one set of emitter parameters.

use super::{OrbitalEmitter, ThinEmitter, VolumeDisk};
use crate::hydrogen::OrbitalKind;
use scene::CrossfadeBlend;

/// The volumetric disk's parameters and its radial lookup table.
#[derive(Clone, Debug)]
pub struct VolumeDiskData {
    pub r_in: f64,
    /// Outer radius including the soft edge (where the table ends).
    pub r_max: f64,
    pub thickness: f64,
    pub flare: f64,
    pub kappa: f64,
    pub brightness: f64,
    pub temperature: f64,
    /// exp(1.2 contrast W), W the cross-fade's largest weight sum (√2 equal-power, 1
    /// linear): the largest noise factor (1 without noise).
    pub max_turbulence: f64,
    /// |cos θ| beyond which no sample holds gas ([`VolumeDisk::polar_band`]).
    pub band: f64,
    /// [radial density factor, temperature profile] on `table.len()` radii evenly from
    /// r_in to r_max (the CPU's own interpolation table).
    pub table: Vec<[f64; 2]>,
    pub noise: Option<NoiseData>,
    /// (weight, pattern time) of the two cross-faded noise copies.
    pub copies: [(f64, f64); 2],
    /// `effects.light_travel_time`: the cross-fade is rebuilt per sample at the
    /// retarded time `time` + (t_sample − t_launch), with this rate and rotation switch.
    pub light_travel_time: bool,
    pub time: f64,
    pub crossfade_rate: f64,
    pub crossfade_blend: CrossfadeBlend,
    pub rotate: bool,
}

/// The disk's turbulence parameters.
#[derive(Clone, Debug)]
pub struct NoiseData {
    /// The Perlin permutation, packed four entries per word ([`Perlin::permutation_packed_u32`]).
    pub permutation: [u32; 64],
    pub octaves: u32,
    pub scale_r: f64,
    pub cells_phi: u32,
    pub scale_z: f64,
    pub contrast: f64,
    pub lacunarity: f64,
    pub gain: f64,
}

/// The thin disk's parameters.
#[derive(Clone, Copy, Debug)]
pub struct ThinDiskData {
    pub r_in: f64,
    pub r_out: f64,
    pub temperature: f64,
    pub brightness: f64,
    /// Page–Thorne flux (a Kerr hole) rather than the Shakura–Sunyaev shape.
    pub page_thorne: bool,
}

/// The hydrogen orbital's parameters.
#[derive(Clone, Copy, Debug)]
pub struct OrbitalData {
    pub n: u32,
    pub l: u32,
    pub m: i32,
    pub real: bool,
    /// Radial normalisation and angular normalisation of |Y|² ([`Orbital::normalisation`]).
    pub radial_norm: f64,
    pub angular_norm2: f64,
    pub bohr: f64,
    pub radius: f64,
    pub inv_max: f64,
    pub brightness: f64,
    pub opacity: f64,
    /// Unit-luminance colour of the orbital's temperature (from the blackbody table).
    pub color: [f32; 3],
}

impl VolumeDisk {
    /// The disk's parameters and tables, as the CPU uses them.
    pub fn data(&self) -> VolumeDiskData {
        VolumeDiskData {
            r_in: self.r_in,
            r_max: self.r_max(),
            thickness: self.thickness,
            flare: self.flare,
            kappa: self.kappa,
            brightness: self.brightness,
            temperature: self.temperature,
            max_turbulence: self.max_turbulence(),
            band: self.polar_band(),
            table: self.table.clone(),
            noise: self.noise.as_ref().map(|n| n.data()),
            copies: self.crossfade.copies,
            light_travel_time: self.light_travel_time,
            time: self.time,
            crossfade_rate: self.crossfade_rate,
            crossfade_blend: self.crossfade_blend,
            rotate: self.rotate,
        }
    }
}

impl ThinEmitter {
    /// The disk's parameters (its flux table: [`ThinEmitter::flux_table`]).
    pub fn data(&self) -> ThinDiskData {
        ThinDiskData {
            r_in: self.r_in,
            r_out: self.r_out,
            temperature: self.temperature,
            brightness: self.brightness,
            page_thorne: self.page_thorne(),
        }
    }
}

impl OrbitalEmitter {
    /// The orbital's parameters.
    pub fn data(&self, table: &color::BlackbodyTable) -> OrbitalData {
        let (radial_norm, angular_norm2) = self.orbital.normalisation();
        OrbitalData {
            n: self.orbital.n(),
            l: self.orbital.l(),
            m: self.orbital.m(),
            real: self.orbital.kind() == OrbitalKind::Real,
            radial_norm,
            angular_norm2,
            bohr: self.bohr,
            radius: self.radius,
            inv_max: self.inv_max,
            brightness: self.brightness,
            opacity: self.opacity,
            color: table.lookup(self.temperature),
        }
    }
}
