//! Scene sections of the renderer: image, disk, orbital, sky, effects, post, time.
//! Every section has `Default` and denies unknown keys; [`validate`] checks ranges.

use crate::SceneError;
use serde::{Deserialize, Serialize};

/// `[image]`: the film.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImageSection {
    /// Pixels across, 1..=65536.
    pub width: u32,
    /// Pixels down, 1..=65536.
    pub height: u32,
    /// Samples per pixel (stratified), 1..=4096; rounded up to a square number of strata.
    pub spp: u32,
    /// Relative tolerance of the geodesic integrator for pictures, 1e-12..=1e-4 (looser
    /// than `integrator.tolerance`, which serves single-ray diagnostics: an error of 1e-6
    /// of the distance is far below a pixel). Default 1e-6.
    pub tolerance: f64,
    /// Adaptive anti-aliasing: after the first pass (`spp` samples), pixels whose
    /// neighbourhood differs in fate or in displayed colour by more than
    /// `adaptive_threshold` are rendered again with `max_spp` stratified samples.
    pub adaptive: bool,
    /// Samples of a refined pixel, 1..=4096, rounded up to a square; no refinement when
    /// it is not above `spp`. Default 16.
    pub max_spp: u32,
    /// Largest difference of displayed value (exposure, tone map and sRGB transfer
    /// applied, 0..1 per channel) between a pixel and a neighbour that is left
    /// unrefined, 0 < t ≤ 1. Default 0.1 (26 of 255 levels).
    pub adaptive_threshold: f64,
}

impl Default for ImageSection {
    fn default() -> Self {
        ImageSection {
            width: 1280,
            height: 720,
            spp: 1,
            tolerance: 1e-6,
            adaptive: true,
            max_spp: 16,
            adaptive_threshold: 0.1,
        }
    }
}

/// Where the disk's inner edge is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum InnerEdge {
    /// "isco": the prograde innermost stable circular orbit.
    Named(String),
    /// A radius in units of M.
    Radius(f64),
}

/// Disk models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiskModel {
    /// Emitting and absorbing volume about the equatorial plane.
    Volume,
    /// Geometrically thin, optically thick Novikov–Thorne disk with the Page–Thorne flux.
    Thin,
}

/// Radial temperature profiles, scaled to peak at `disk.temperature`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TemperatureProfile {
    /// (F(r)/F_max)^{1/4} with the Page–Thorne flux of the spacetime's spin.
    NovikovThorne,
    /// [r⁻³(1 − √(r_in/r))]^{1/4}, normalised.
    ShakuraSunyaev,
    /// The same temperature everywhere.
    Uniform,
}

/// How the disk's two noise copies are cross-faded (`disk.crossfade_blend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrossfadeBlend {
    /// Weights sin(π frac(kt)) and |cos(π frac(kt))|, whose squares sum to one: the blend
    /// of two uncorrelated fields keeps the variance of one, so the turbulence's contrast
    /// is constant; each copy's clock runs over [0, 1/k).
    EqualPower,
    /// The seed's weights sin²(π frac(kt)) and cos²(π frac(kt)), which sum to one: the
    /// variance dips to one half at mid-fade (the contrast pulses at 2k), and the second
    /// copy's clock t − floor(kt − ½)/k runs over [½/k, 3/(2k)). Kept for comparison.
    Linear,
}

/// `[disk.noise]`: fractal Perlin turbulence modulating the density.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSection {
    pub enabled: bool,
    /// Octaves of the fractal sum, 1..=12.
    pub octaves: u32,
    /// Noise cells per e-fold of radius (radial scale), > 0.
    pub scale_r: f64,
    /// Noise cells around the disk (azimuthal scale), 1..=4096 (an integer so the pattern closes).
    pub cells_phi: u32,
    /// Noise cells per local scale height (vertical scale), > 0.
    pub scale_z: f64,
    /// Density = smooth profile × exp(contrast × noise); 0..=10.
    pub contrast: f64,
    pub seed: u32,
    /// Frequency ratio between octaves: 2, 3 or 4.
    pub lacunarity: f64,
    /// Amplitude ratio between octaves, 0..=1.
    pub gain: f64,
}

impl Default for NoiseSection {
    fn default() -> Self {
        NoiseSection {
            enabled: true,
            octaves: 5,
            scale_r: 2.0,
            cells_phi: 24,
            scale_z: 1.0,
            contrast: 1.5,
            seed: 7,
            lacunarity: 2.0,
            gain: 0.5,
        }
    }
}

/// `[disk]`: the accretion disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiskSection {
    pub enabled: bool,
    /// volume | thin
    pub model: DiskModel,
    /// "isco" or a radius in M.
    pub inner: InnerEdge,
    /// Outer radius in M (> inner).
    pub outer: f64,
    /// Width of the soft inner edge in M (≥ 0).
    pub inner_falloff: f64,
    /// Width of the soft outer edge in M (≥ 0).
    pub outer_falloff: f64,
    /// Scale height over radius, H/r, 0.001..=1 (volume model).
    pub thickness: f64,
    /// Flaring: H ∝ r^(1 + flare) (volume model), −1..=2.
    pub flare: f64,
    /// Radial density power law: n ∝ (r/r_in)^density_power, −5..=5.
    pub density_power: f64,
    /// Optical depth through the mid-plane at the inner edge (absorption scale), 0..=1e4.
    pub opacity: f64,
    /// Peak temperature in kelvin, 100..=10⁶.
    pub temperature: f64,
    pub temperature_profile: TemperatureProfile,
    /// Emission scale (multiplies the blackbody brightness), 0..=1e6.
    pub brightness: f64,
    /// Gas orbits: true = prograde (with the spin), false = retrograde.
    pub prograde: bool,
    /// Differential rotation of the noise pattern with the Keplerian Ω(r).
    pub rotate: bool,
    /// Cross-fade rate k (per unit time M) of the two noise copies, > 0.
    pub crossfade_rate: f64,
    /// The cross-fade's weights: equal-power (constant contrast) or the seed's linear one.
    pub crossfade_blend: CrossfadeBlend,
    pub noise: NoiseSection,
}

impl Default for DiskSection {
    fn default() -> Self {
        DiskSection {
            enabled: true,
            model: DiskModel::Volume,
            inner: InnerEdge::Named("isco".into()),
            outer: 22.0,
            inner_falloff: 0.6,
            outer_falloff: 6.0,
            thickness: 0.04,
            flare: 0.0,
            density_power: -1.0,
            opacity: 1.5,
            temperature: 6500.0,
            temperature_profile: TemperatureProfile::NovikovThorne,
            brightness: 1.0,
            prograde: true,
            rotate: true,
            crossfade_rate: 0.05,
            crossfade_blend: CrossfadeBlend::EqualPower,
            noise: NoiseSection::default(),
        }
    }
}

/// The `[disk]` keys that only the volume model reads (its gas: edges' fall-offs, scale
/// height, density, opacity and turbulence). The thin disk is an opaque plane with hard
/// edges at `inner` and `outer`, so with `model = "thin"` a value other than the default
/// is refused, naming the key ([`validate_disk`]), and `--set disk.model=thin` over a
/// file leaves the file's out, with a note ([`crate::apply_overrides`]).
pub const VOLUME_ONLY_DISK_KEYS: &[&str] = &[
    "inner_falloff",
    "outer_falloff",
    "thickness",
    "flare",
    "density_power",
    "opacity",
    "rotate",
    "crossfade_rate",
    "crossfade_blend",
    "noise",
];

impl DiskSection {
    /// The volume-only keys ([`VOLUME_ONLY_DISK_KEYS`]) set to something other than
    /// their defaults, as dotted keys with their values (`disk.noise.octaves = 8`).
    pub fn volume_only_changes(&self) -> Vec<(String, String)> {
        let table = |d: &DiskSection| match toml::Value::try_from(d) {
            Ok(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        let (ours, defaults) = (table(self), table(&DiskSection::default()));
        let mut out = Vec::new();
        for key in VOLUME_ONLY_DISK_KEYS {
            match (ours.get(*key), defaults.get(*key)) {
                (Some(toml::Value::Table(a)), Some(toml::Value::Table(b))) => {
                    for (sub, v) in a {
                        if b.get(sub) != Some(v) {
                            out.push((format!("disk.{key}.{sub}"), v.to_string()));
                        }
                    }
                }
                (Some(a), b) if Some(a) != b => out.push((format!("disk.{key}"), a.to_string())),
                _ => {}
            }
        }
        out
    }

    /// The volume-only keys back at their defaults (what a thin disk may hold).
    pub fn reset_volume_only(&mut self) {
        self.take_volume_only(&DiskSection::default());
    }

    /// The volume-only keys taken from `other`, the rest kept.
    pub fn take_volume_only(&mut self, other: &DiskSection) {
        self.inner_falloff = other.inner_falloff;
        self.outer_falloff = other.outer_falloff;
        self.thickness = other.thickness;
        self.flare = other.flare;
        self.density_power = other.density_power;
        self.opacity = other.opacity;
        self.rotate = other.rotate;
        self.crossfade_rate = other.crossfade_rate;
        self.crossfade_blend = other.crossfade_blend;
        self.noise = other.noise.clone();
    }
}

/// `[orbital]`: the hydrogen-orbital volume (flat-space test of the volume integrator).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrbitalSection {
    pub enabled: bool,
    /// Principal quantum number, 1..=12.
    pub n: u32,
    /// Angular momentum, 0..n.
    pub l: u32,
    /// Magnetic quantum number, −l..=l.
    pub m: i32,
    /// real (textbook lobes) | complex
    pub kind: String,
    /// Bohr radius in units of length of the scene, > 0.
    pub bohr_radius: f64,
    /// Emission scale, ≥ 0.
    pub brightness: f64,
    /// Absorption scale, ≥ 0.
    pub opacity: f64,
    /// Colour temperature of the glow in kelvin.
    pub temperature: f64,
}

impl Default for OrbitalSection {
    fn default() -> Self {
        OrbitalSection {
            enabled: false,
            n: 3,
            l: 2,
            m: 2,
            kind: "real".into(),
            bohr_radius: 1.0,
            brightness: 1.0,
            opacity: 0.5,
            temperature: 9000.0,
        }
    }
}

/// Kinds of sky.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyKind {
    Black,
    Stars,
    Uniform,
    Image,
}

impl SkyKind {
    /// The name a scene file gives it.
    pub fn name(self) -> &'static str {
        match self {
            SkyKind::Black => "black",
            SkyKind::Stars => "stars",
            SkyKind::Uniform => "uniform",
            SkyKind::Image => "image",
        }
    }
}

/// One sky.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkyLayer {
    /// black | stars | uniform | image
    pub kind: SkyKind,
    /// Radiance scale, ≥ 0.
    pub brightness: f64,
    /// Equirectangular image (kind = image): PNG, JPEG or EXR.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// Stars per square degree (kind = stars), 0..=100.
    pub star_density: f64,
    /// Angular radius of a star's image in degrees, 0.001..=1.
    pub star_size: f64,
    pub seed: u32,
}

impl Default for SkyLayer {
    fn default() -> Self {
        SkyLayer {
            kind: SkyKind::Black,
            brightness: 1.0,
            image: None,
            star_density: 1.0,
            star_size: 0.03,
            seed: 1,
        }
    }
}

/// `[sky]`: what escaping rays see; `[sky.second]` for rays that end in the second
/// asymptotic region (through a wormhole, or onto the r < 0 sheet).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkySection {
    #[serde(flatten)]
    pub home: SkyLayer,
    pub second: SkyLayer,
}

impl Default for SkySection {
    fn default() -> Self {
        SkySection {
            home: SkyLayer::default(),
            second: SkyLayer {
                kind: SkyKind::Stars,
                seed: 2,
                ..SkyLayer::default()
            },
        }
    }
}

/// How a shift g changes the light of a blackbody at T (`effects.shift_law`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShiftLaw {
    /// Exact: the observed spectrum is g³ B_{ν/g}(T) = B_ν(gT), so the pixel is the CIE
    /// integral of the blackbody at gT — colour and visible brightness change together.
    #[default]
    Spectral,
    /// The seed's approximation: the chromaticity of gT with the bolometric brightness
    /// × g⁴ (in visible light wrong by the ratio of Y(gT)/Y(T) to g⁴).
    Bolometric,
}

/// `[effects]`: relativistic switches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EffectsSection {
    /// Brightness of the shifted spectrum: the luminance of the blackbody at gT (the
    /// `bolometric` shift law: × g⁴), instead of at T.
    pub beaming: bool,
    /// Chromaticity of the blackbody at gT instead of T.
    pub color_shift: bool,
    /// `spectral` (default, exact) or `bolometric` (the seed's law).
    pub shift_law: ShiftLaw,
    /// Keep the gravitational part of g (false: only the Doppler shift seen by a local static observer).
    pub gravitational_redshift: bool,
    /// Sample the disk at the time the light left it, t_camera + (t_ray − t_launch), not at t_camera.
    pub light_travel_time: bool,
}

impl Default for EffectsSection {
    fn default() -> Self {
        EffectsSection {
            beaming: true,
            color_shift: true,
            shift_law: ShiftLaw::Spectral,
            gravitational_redshift: true,
            light_travel_time: false,
        }
    }
}

/// Tone-mapping curves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ToneMapKind {
    Aces,
    Reinhard,
    None,
}

/// `[post.bloom]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BloomSection {
    pub enabled: bool,
    /// Brightness above which a pixel blooms fully (linear units after exposure), > 0.
    pub threshold: f64,
    /// Below the threshold a pixel blooms with weight (p/threshold)^knee, 0..=16.
    pub knee: f64,
    /// Gaussian standard deviation as a fraction of the image height, 0..=0.5.
    pub radius: f64,
    /// Repeated blur passes for a wider halo, 0..=8.
    pub passes: u32,
    /// How much of the blurred light is added, 0..=10.
    pub strength: f64,
}

impl Default for BloomSection {
    fn default() -> Self {
        BloomSection {
            enabled: true,
            threshold: 0.8,
            knee: 4.0,
            radius: 0.01,
            passes: 3,
            strength: 0.35,
        }
    }
}

/// What the 8-bit picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channel {
    /// The blackbody colours.
    Color,
    /// The observed bolometric intensity as grey (Luminet's figure; g⁴F/π for the thin disk).
    Bolometric,
    /// The specific intensity I_ν of an emitter in physical units (`[formula]`), in the
    /// false colours of EHT images (matplotlib's afmhot), normalised to its peak.
    Intensity,
}

/// `[post]`: exposure, tone mapping, bloom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PostSection {
    /// color | bolometric
    pub channel: Channel,
    /// Exposure in stops (×2^exposure), −30..=30.
    pub exposure: f64,
    /// aces | reinhard | none
    pub tone_map: ToneMapKind,
    pub bloom: BloomSection,
}

impl Default for PostSection {
    fn default() -> Self {
        PostSection {
            channel: Channel::Color,
            exposure: 0.0,
            tone_map: ToneMapKind::Aces,
            bloom: BloomSection::default(),
        }
    }
}

/// `[time]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct TimeSection {
    /// Coordinate time of the frame in units of M (rotates the disk's pattern).
    pub t: f64,
}

fn range(key: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), SceneError> {
    if !v.is_finite() || v < lo || v > hi {
        return Err(SceneError::new(
            key,
            format!("must be {what} ({lo} to {hi}), got {v}"),
        ));
    }
    Ok(())
}

fn positive(key: &str, v: f64, hi: f64) -> Result<(), SceneError> {
    if !v.is_finite() || v <= 0.0 || v > hi {
        return Err(SceneError::new(
            key,
            format!("must be a positive number up to {hi}, got {v}"),
        ));
    }
    Ok(())
}

/// Largest image the renderer accepts, in pixels: the float film of 16384² takes 3 GiB.
pub const MAX_PIXELS: u64 = 16384 * 16384;

pub fn validate_image(im: &ImageSection) -> Result<(), SceneError> {
    for (key, v) in [("image.width", im.width), ("image.height", im.height)] {
        if v == 0 || v > 65536 {
            return Err(SceneError::new(
                key,
                format!("must be between 1 and 65536 pixels, got {v}"),
            ));
        }
    }
    let pixels = im.width as u64 * im.height as u64;
    if pixels > MAX_PIXELS {
        let gib = pixels as f64 * 12.0 / (1u64 << 30) as f64;
        return Err(SceneError::new(
            "image.width",
            format!(
                "{} × {} = {pixels} pixels is more than the limit of {MAX_PIXELS} (16384 × 16384): its linear float film alone would take {gib:.1} GiB",
                im.width, im.height
            ),
        ));
    }
    range(
        "image.tolerance",
        im.tolerance,
        1e-12,
        1e-4,
        "a relative integration tolerance",
    )?;
    if im.spp == 0 || im.spp > 4096 {
        return Err(SceneError::new(
            "image.spp",
            format!(
                "must be between 1 and 4096 samples per pixel, got {}",
                im.spp
            ),
        ));
    }
    if im.max_spp == 0 || im.max_spp > 4096 {
        return Err(SceneError::new(
            "image.max_spp",
            format!(
                "must be between 1 and 4096 samples per refined pixel, got {}",
                im.max_spp
            ),
        ));
    }
    if !(im.adaptive_threshold > 0.0 && im.adaptive_threshold <= 1.0) {
        return Err(SceneError::new(
            "image.adaptive_threshold",
            format!(
                "must be a difference of displayed value in (0, 1], got {}",
                im.adaptive_threshold
            ),
        ));
    }
    Ok(())
}

pub fn validate_disk(d: &DiskSection) -> Result<(), SceneError> {
    if let InnerEdge::Named(name) = &d.inner {
        if name != "isco" {
            return Err(SceneError::new(
                "disk.inner",
                format!("must be \"isco\" or a radius in M, got \"{name}\""),
            ));
        }
    }
    if let InnerEdge::Radius(r) = d.inner {
        positive("disk.inner", r, 1e6)?;
    }
    positive("disk.outer", d.outer, 1e6)?;
    if let InnerEdge::Radius(r) = d.inner {
        if d.outer <= r {
            return Err(SceneError::new(
                "disk.outer",
                format!("must be larger than disk.inner = {r}, got {}", d.outer),
            ));
        }
    }
    range(
        "disk.inner_falloff",
        d.inner_falloff,
        0.0,
        1e3,
        "a width in M",
    )?;
    range(
        "disk.outer_falloff",
        d.outer_falloff,
        0.0,
        1e4,
        "a width in M",
    )?;
    range(
        "disk.thickness",
        d.thickness,
        0.001,
        1.0,
        "a scale height over radius",
    )?;
    range("disk.flare", d.flare, -1.0, 2.0, "a flaring power")?;
    range(
        "disk.density_power",
        d.density_power,
        -5.0,
        5.0,
        "a power-law index",
    )?;
    range("disk.opacity", d.opacity, 0.0, 1e4, "an optical depth")?;
    if d.opacity == 0.0 && d.enabled && d.model == DiskModel::Volume {
        // The gas emits its source function in proportion to its optical depth
        // (j = κS; `emission::transfer`), so at zero opacity it is invisible.
        return Err(SceneError::new(
            "disk.opacity",
            "must be > 0 for the volume disk: its gas emits in proportion to its optical \
             depth (j = κS), so at 0 nothing is seen; use a small value for optically thin \
             gas, or disk.enabled = false for no disk",
        ));
    }
    range(
        "disk.temperature",
        d.temperature,
        100.0,
        1e6,
        "a temperature in kelvin",
    )?;
    range(
        "disk.brightness",
        d.brightness,
        0.0,
        1e6,
        "an emission scale",
    )?;
    positive("disk.crossfade_rate", d.crossfade_rate, 1e3)?;
    let n = &d.noise;
    if !(1..=12).contains(&n.octaves) {
        return Err(SceneError::new(
            "disk.noise.octaves",
            format!("must be 1 to 12, got {}", n.octaves),
        ));
    }
    positive("disk.noise.scale_r", n.scale_r, 1e4)?;
    if !(1..=4096).contains(&n.cells_phi) {
        return Err(SceneError::new(
            "disk.noise.cells_phi",
            format!("must be 1 to 4096, got {}", n.cells_phi),
        ));
    }
    positive("disk.noise.scale_z", n.scale_z, 1e4)?;
    range("disk.noise.contrast", n.contrast, 0.0, 10.0, "a contrast")?;
    if ![2.0, 3.0, 4.0].contains(&n.lacunarity) {
        return Err(SceneError::new(
            "disk.noise.lacunarity",
            format!("must be 2, 3 or 4 (a whole frequency ratio keeps every octave periodic around the disk), got {}", n.lacunarity),
        ));
    }
    range("disk.noise.gain", n.gain, 0.0, 1.0, "an amplitude ratio")?;
    if d.enabled && d.model == DiskModel::Thin {
        if let Some((key, value)) = d.volume_only_changes().into_iter().next() {
            return Err(SceneError::new(
                key.clone(),
                format!(
                    "`{key} = {value}` applies to the volume disk only (disk.model = \"volume\"): \
                     the thin disk is an opaque plane with hard edges at disk.inner and \
                     disk.outer, no fall-offs, opacity or turbulence; remove the key or use \
                     the volume model"
                ),
            ));
        }
    }
    Ok(())
}

pub fn validate_orbital(o: &OrbitalSection) -> Result<(), SceneError> {
    if !(1..=12).contains(&o.n) {
        return Err(SceneError::new(
            "orbital.n",
            format!("must be 1 to 12, got {}", o.n),
        ));
    }
    if o.l >= o.n {
        return Err(SceneError::new(
            "orbital.l",
            format!(
                "must be in 0..n (0 to {} for n = {}), got {}",
                o.n - 1,
                o.n,
                o.l
            ),
        ));
    }
    if o.m.unsigned_abs() > o.l {
        return Err(SceneError::new(
            "orbital.m",
            format!("must be in −l..=l (−{0} to {0}), got {1}", o.l, o.m),
        ));
    }
    if o.kind != "real" && o.kind != "complex" {
        return Err(SceneError::new(
            "orbital.kind",
            format!("must be \"real\" or \"complex\", got \"{}\"", o.kind),
        ));
    }
    positive("orbital.bohr_radius", o.bohr_radius, 1e6)?;
    range(
        "orbital.brightness",
        o.brightness,
        0.0,
        1e6,
        "an emission scale",
    )?;
    range(
        "orbital.opacity",
        o.opacity,
        0.0,
        1e4,
        "an absorption scale",
    )?;
    range(
        "orbital.temperature",
        o.temperature,
        100.0,
        1e6,
        "a temperature in kelvin",
    )?;
    Ok(())
}

fn validate_sky_layer(prefix: &str, s: &SkyLayer) -> Result<(), SceneError> {
    range(
        &format!("{prefix}brightness"),
        s.brightness,
        0.0,
        1e6,
        "a radiance scale",
    )?;
    range(
        &format!("{prefix}star_density"),
        s.star_density,
        0.0,
        100.0,
        "stars per square degree",
    )?;
    range(
        &format!("{prefix}star_size"),
        s.star_size,
        0.001,
        1.0,
        "an angular radius in degrees",
    )?;
    match (s.kind, &s.image) {
        (SkyKind::Image, None) => Err(SceneError::new(
            format!("{prefix}image"),
            "sky kind \"image\" needs an equirectangular image file: image = \"path.png\"",
        )),
        (SkyKind::Image, Some(path)) if !std::path::Path::new(path).is_file() => {
            Err(SceneError::new(
                format!("{prefix}image"),
                format!("cannot read the sky image \"{path}\": no such file"),
            ))
        }
        (kind, Some(path)) if kind != SkyKind::Image => Err(SceneError::new(
            format!("{prefix}image"),
            format!(
                "`{prefix}image = \"{path}\"` is only read by {prefix}kind = \"image\" (the kind is \"{}\"): set {prefix}kind = \"image\" to show it, or remove the key",
                kind.name()
            ),
        )),
        _ => Ok(()),
    }
}

pub fn validate_sky(s: &SkySection) -> Result<(), SceneError> {
    validate_sky_layer("sky.", &s.home)?;
    validate_sky_layer("sky.second.", &s.second)
}

pub fn validate_post(p: &PostSection) -> Result<(), SceneError> {
    range(
        "post.exposure",
        p.exposure,
        -30.0,
        30.0,
        "an exposure in stops",
    )?;
    let b = &p.bloom;
    positive("post.bloom.threshold", b.threshold, 1e6)?;
    range("post.bloom.knee", b.knee, 0.0, 16.0, "a power")?;
    range(
        "post.bloom.radius",
        b.radius,
        0.0,
        0.5,
        "a fraction of the image height",
    )?;
    if b.passes > 8 {
        return Err(SceneError::new(
            "post.bloom.passes",
            format!("must be 0 to 8, got {}", b.passes),
        ));
    }
    range("post.bloom.strength", b.strength, 0.0, 10.0, "a strength")?;
    Ok(())
}

pub fn validate_time(t: &TimeSection) -> Result<(), SceneError> {
    range("time.t", t.t, -1e12, 1e12, "a coordinate time in M")
}
