//! # scene — the scene description and its file format
//!
//! Depends on `spacetime` (to build and check the spacetime a scene names) and serde/toml;
//! nothing of the renderer.
//!
//! The only crate that knows the TOML format. A scene is read in three steps:
//! 1. the text is parsed as TOML (syntax errors carry line and column);
//! 2. `--set KEY=VALUE` overrides are merged into the table (VALUE is a TOML value;
//!    a bare word is taken as a string, so `--set spacetime.kind=kerr` works); when they
//!    change `spacetime.kind`, the text's parameters the new kind does not use are left
//!    out with a note ([`apply_overrides`]), so a preset's `spin` does not stop
//!    `--set spacetime.kind=schwarzschild`;
//! 3. the table is deserialised with every section `deny_unknown_fields`, so a misspelt
//!    key is an error naming its full dotted path with a did-you-mean, and then every
//!    value is validated ([`Scene::validate`]) with a message saying what is allowed.
//!
//! Units: geometric (G = c = 1), lengths in units of M; angles in the file are degrees.

mod animation;
mod formula_section;
mod observer_section;

pub mod presets;
mod render_sections;
pub use animation::*;
pub use formula_section::*;
pub use observer_section::*;
pub use render_sections::*;

use serde::{Deserialize, Serialize};
use spacetime::custom::{CustomCoordinates, CustomMetricSpec};
use spacetime::{CustomSpacetime, Spacetime};
use std::collections::BTreeMap;
use std::fmt;

/// A problem with the scene, phrased for the person who wrote it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// Dotted key the problem is about (empty when it is about the file as a whole).
    pub key: String,
    pub message: String,
}

impl SceneError {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            key: key.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}
impl std::error::Error for SceneError {}

/// Kinds of spacetime a scene can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SpacetimeKind {
    Flat,
    Schwarzschild,
    #[default]
    Kerr,
    ReissnerNordstrom,
    KerrNewman,
    EllisWormhole,
    Custom,
}

impl SpacetimeKind {
    pub const ALL: [SpacetimeKind; 7] = [
        SpacetimeKind::Flat,
        SpacetimeKind::Schwarzschild,
        SpacetimeKind::Kerr,
        SpacetimeKind::ReissnerNordstrom,
        SpacetimeKind::KerrNewman,
        SpacetimeKind::EllisWormhole,
        SpacetimeKind::Custom,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SpacetimeKind::Flat => "flat",
            SpacetimeKind::Schwarzschild => "schwarzschild",
            SpacetimeKind::Kerr => "kerr",
            SpacetimeKind::ReissnerNordstrom => "reissner-nordstrom",
            SpacetimeKind::KerrNewman => "kerr-newman",
            SpacetimeKind::EllisWormhole => "ellis-wormhole",
            SpacetimeKind::Custom => "custom",
        }
    }

    /// Which of the parameters `mass`, `spin`, `charge`, `throat` the kind uses.
    fn parameters(self) -> &'static [&'static str] {
        match self {
            SpacetimeKind::Flat => &[],
            SpacetimeKind::Schwarzschild => &["mass"],
            SpacetimeKind::Kerr => &["mass", "spin"],
            SpacetimeKind::ReissnerNordstrom => &["mass", "charge"],
            SpacetimeKind::KerrNewman => &["mass", "spin", "charge"],
            SpacetimeKind::EllisWormhole => &["throat"],
            SpacetimeKind::Custom => &["mass", "spin", "charge", "throat"],
        }
    }
}

/// `[spacetime]`: which metric, with parameters in geometric units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpacetimeSection {
    /// flat | schwarzschild | kerr | reissner-nordstrom | kerr-newman | ellis-wormhole | custom
    #[serde(default)]
    pub kind: SpacetimeKind,
    /// M, any sign (negative mass repels light). Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// a = J/M in units of M, any sign and size (|a| > M is a naked singularity). Default 0.9 for kerr, 0.5 for kerr-newman.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin: Option<f64>,
    /// Q in units of M. Default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<f64>,
    /// Ellis wormhole throat radius b₀ in units of length. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub throat: Option<f64>,
    /// The user-defined metric, for kind = custom.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub custom: Option<CustomSection>,
}

impl Default for SpacetimeSection {
    fn default() -> Self {
        SpacetimeSection {
            kind: SpacetimeKind::Kerr,
            mass: None,
            spin: None,
            charge: None,
            throat: None,
            custom: None,
        }
    }
}

/// Coordinates of a custom metric's expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Coordinates {
    /// (t, r, theta, phi)
    #[default]
    Spherical,
    /// (t, x, y, z)
    Cartesian,
}

/// `[spacetime.custom]`: g_μν typed in as expressions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomSection {
    /// spherical (t, r, theta, phi) or cartesian (t, x, y, z).
    #[serde(default)]
    pub coordinates: Coordinates,
    /// Named constants usable in the expressions (besides `mass`, `spin`, `charge`, `throat`).
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// Components keyed by two coordinate names joined by `_`: `t_t`, `r_r`, `theta_theta`, `t_phi`, ...
    pub metric: BTreeMap<String, String>,
    /// Outer horizon radius; found automatically (where g^rr = 0 on the equator) when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<f64>,
    /// Length scale for tolerances and searches. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

/// `[camera]`: where the observer is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Distance from the centre in units of M (Boyer–Lindquist r; proper distance from the
    /// throat for the wormhole, negative for its far side). Default 1000.
    #[serde(default = "default_distance")]
    pub distance: f64,
    /// Degrees from the +spin (+z) axis, 0..=180. Default 90 (edge-on).
    #[serde(default = "default_inclination")]
    pub inclination: f64,
    /// Degrees about the spin axis. Default 0.
    #[serde(default)]
    pub azimuth: f64,
    /// Full vertical angle of view in degrees, 0.01..=179. Default 30.
    #[serde(default = "default_fov")]
    pub fov: f64,
    /// Point the camera looks at, Cartesian Kerr–Schild (x, y, z) in M. Unset (the
    /// default): the camera looks along its own inward radial direction, so that for a
    /// distant camera the picture's centre is Bardeen's α = β = 0 at any spin (a spinning
    /// hole's Kerr–Schild origin is seen a·sin i to the side of that).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 3]>,
    /// Rotation of the picture about the viewing direction, degrees. Default 0.
    #[serde(default)]
    pub roll: f64,
    /// State of motion: static (default), zamo, orbit, free_fall, velocity.
    #[serde(default)]
    pub observer: ObserverChoice,
    /// observer = "orbit": prograde (default) or retrograde.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orbit: Option<OrbitSense>,
    /// observer = "free_fall": proper time (M) since the camera passed r = distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proper_time: Option<f64>,
    /// observer = "velocity": 3-velocity (units of c) along (e_r, e_θ, e_φ) of `velocity_frame`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Frame `velocity` is measured in: static (default) or zamo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_frame: Option<VelocityFrame>,
    /// observer = "velocity": contravariant 4-velocity (t, x, y, z) in Kerr–Schild coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub four_velocity: Option<[f64; 4]>,
}

fn default_fov() -> f64 {
    30.0
}

fn default_distance() -> f64 {
    1000.0
}
fn default_inclination() -> f64 {
    90.0
}

impl Default for CameraSection {
    fn default() -> Self {
        CameraSection {
            distance: default_distance(),
            inclination: default_inclination(),
            azimuth: 0.0,
            fov: default_fov(),
            target: None,
            roll: 0.0,
            observer: ObserverChoice::Static,
            orbit: None,
            proper_time: None,
            velocity: None,
            velocity_frame: None,
            four_velocity: None,
        }
    }
}

/// `[integrator]`: geodesic integration settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// Relative error per Dormand–Prince step, 1e-14..=1e-3.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Accepted steps per ray before it ends as max_steps, 10..=10⁸.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// Radius beyond which outgoing rays count as escaped (default: 10⁴ M or twice the camera distance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub escape_radius: Option<f64>,
    /// How rays are followed: `auto` (the closed form of Kerr rays where it applies —
    /// Kerr with M > 0 and |a| < M, a = 0 included — numerical integration elsewhere),
    /// `numerical`, or `analytic` (an error for any other spacetime).
    #[serde(default, skip_serializing_if = "IntegratorMethod::is_auto")]
    pub method: IntegratorMethod,
}

/// `integrator.method`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorMethod {
    #[default]
    Auto,
    Numerical,
    Analytic,
}

impl IntegratorMethod {
    fn is_auto(&self) -> bool {
        *self == IntegratorMethod::Auto
    }
    /// The spacetime crate's method.
    pub fn method(&self) -> spacetime::kerr_rays::Method {
        match self {
            IntegratorMethod::Auto => spacetime::kerr_rays::Method::Auto,
            IntegratorMethod::Numerical => spacetime::kerr_rays::Method::Numerical,
            IntegratorMethod::Analytic => spacetime::kerr_rays::Method::Analytic,
        }
    }
}

fn default_tolerance() -> f64 {
    spacetime::TraceOptions::default().tolerance
}
fn default_max_steps() -> u64 {
    spacetime::TraceOptions::default().max_steps as u64
}

impl Default for IntegratorSection {
    fn default() -> Self {
        IntegratorSection {
            tolerance: default_tolerance(),
            max_steps: default_max_steps(),
            escape_radius: None,
            method: IntegratorMethod::Auto,
        }
    }
}

/// A whole scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default)]
    pub spacetime: SpacetimeSection,
    #[serde(default)]
    pub camera: CameraSection,
    #[serde(default)]
    pub integrator: IntegratorSection,
    #[serde(default)]
    pub image: ImageSection,
    #[serde(default)]
    pub disk: DiskSection,
    #[serde(default)]
    pub orbital: OrbitalSection,
    #[serde(default)]
    pub sky: SkySection,
    #[serde(default)]
    pub effects: EffectsSection,
    #[serde(default)]
    pub post: PostSection,
    #[serde(default)]
    pub time: TimeSection,
    /// `[animation]`: frame rate, length and keyframes (`gargantua animate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationSection>,
    /// `[formula]`: the analytic plasma of the EHT code comparison, in cgs units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formula: Option<FormulaSection>,
    /// `[source]`: the black hole's mass, distance and the observing frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<SourceSection>,
}

/// Parses TOML text into a table; the error carries line and column.
pub fn parse_table(text: &str, origin: &str) -> Result<toml::Table, SceneError> {
    text.parse::<toml::Table>()
        .map_err(|e| SceneError::new("", format!("{origin}: TOML syntax error: {e}")))
}

/// Applies one `KEY=VALUE` override to a table.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), SceneError> {
    let Some((key, value)) = assignment.split_once('=') else {
        return Err(SceneError::new(
            "",
            format!("--set `{assignment}`: expected KEY=VALUE, e.g. --set spacetime.spin=0.9"),
        ));
    };
    let key = key.trim();
    let value_text = value.trim();
    if key.is_empty() {
        return Err(SceneError::new(
            "",
            format!("--set `{assignment}`: the key is empty"),
        ));
    }
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(SceneError::new(key, "malformed dotted key (empty part)"));
    }
    // A TOML value if it parses as one, otherwise the bare text as a string.
    let value = match format!("v = {value_text}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value_text.into())),
        Err(_) => toml::Value::String(value_text.to_string()),
    };
    let mut cursor = table;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cursor.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = cursor
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry {
            toml::Value::Table(t) => cursor = t,
            _ => {
                return Err(SceneError::new(
                    parts[..=i].join("."),
                    "is a value, not a section, so it has no sub-keys",
                ))
            }
        }
    }
    Ok(())
}

/// The dotted key an override `KEY=VALUE` sets, normalised as [`apply_override`] reads
/// it (`None` when it has no `=`).
fn override_key(assignment: &str) -> Option<String> {
    let (key, _) = assignment.split_once('=')?;
    Some(key.split('.').map(str::trim).collect::<Vec<_>>().join("."))
}

/// The spacetime kind a table names (the default kind when it names none; `None` for a
/// name that is not a kind, which deserialising then reports).
fn table_kind(table: &toml::Table) -> Option<SpacetimeKind> {
    match table.get("spacetime").and_then(|s| s.get("kind")) {
        None => Some(SpacetimeKind::default()),
        Some(toml::Value::String(name)) => {
            SpacetimeKind::ALL.into_iter().find(|k| k.name() == name)
        }
        Some(_) => None,
    }
}

/// A value left out by an override, as its note shows it: the value, or "a section".
fn shown_in_note(value: &toml::Value) -> String {
    match value {
        toml::Value::Table(_) => "a section".to_string(),
        v => v.to_string(),
    }
}

/// Whether a table's `disk.model` is `"thin"`.
fn table_thin_disk(table: &toml::Table) -> bool {
    matches!(
        table.get("disk").and_then(|d| d.get("model")),
        Some(toml::Value::String(m)) if m == "thin"
    )
}

/// `--set disk.model=thin` over a text with a volume disk: the text's volume-only keys
/// ([`VOLUME_ONLY_DISK_KEYS`]) are left out, one note each, as a change of spacetime
/// kind leaves out the parameters the new kind does not use; one set by an override is
/// kept, so validation names it.
fn leave_out_volume_keys(
    table: &mut toml::Table,
    origin: &str,
    set: &[String],
    notes: &mut Vec<String>,
) {
    let Some(toml::Value::Table(disk)) = table.get_mut("disk") else {
        return;
    };
    for name in VOLUME_ONLY_DISK_KEYS {
        let key = format!("disk.{name}");
        if set
            .iter()
            .any(|k| *k == key || k.starts_with(&format!("{key}.")))
        {
            continue;
        }
        if let Some(value) = disk.remove(*name) {
            let shown = shown_in_note(&value);
            notes.push(format!(
                "`{key}` ({shown}, from {origin}) applies to the volume disk only; left out for disk.model = \"thin\""
            ));
        }
    }
}

/// `--set sky.kind=K` (or `sky.second.kind`) with K other than `image` over a text with
/// a sky file: the text's file is left out, with a note (only `kind = "image"` reads
/// it); one set by an override is kept, so validation names it.
fn leave_out_sky_image(
    table: &mut toml::Table,
    sky: &str,
    origin: &str,
    set: &[String],
    notes: &mut Vec<String>,
) {
    let key = format!("{sky}.image");
    if set.iter().any(|k| *k == key) {
        return;
    }
    let mut layer = Some(&mut *table);
    for part in sky.split('.') {
        layer = match layer.and_then(|t| t.get_mut(part)) {
            Some(toml::Value::Table(t)) => Some(t),
            _ => None,
        };
    }
    let Some(layer) = layer else { return };
    let image_kind = matches!(layer.get("kind"), Some(toml::Value::String(k)) if k == "image");
    if image_kind {
        return;
    }
    if let Some(value) = layer.remove("image") {
        notes.push(format!(
            "`{key}` ({value}, from {origin}) is only read by {sky}.kind = \"image\"; left out"
        ));
    }
}

/// Applies `--set` overrides to the table of a scene read from `origin`, in order (see
/// [`apply_override`]), and returns notes on what it left out.
///
/// When the overrides change `spacetime.kind`, the spacetime parameters from the text
/// that the new kind does not use are dropped, one note each: `--set
/// spacetime.kind=schwarzschild` on a Kerr preset leaves out the preset's `spin` (and
/// a kind other than `custom` the preset's `[spacetime.custom]`). A parameter set by an
/// override itself is kept, so validation reports it as not applying: only what the
/// user wrote explicitly is an error. Without a change of kind nothing is dropped (a
/// file that contradicts itself is an error too).
pub fn apply_overrides(
    table: &mut toml::Table,
    origin: &str,
    overrides: &[String],
) -> Result<Vec<String>, SceneError> {
    let kind_before = table_kind(table);
    let thin_before = table_thin_disk(table);
    for o in overrides {
        apply_override(table, o)?;
    }
    let set: Vec<String> = overrides.iter().filter_map(|o| override_key(o)).collect();
    let kind_after = table_kind(table);
    let mut notes = Vec::new();
    if !thin_before && table_thin_disk(table) && set.iter().any(|k| k == "disk.model") {
        leave_out_volume_keys(table, origin, &set, &mut notes);
    }
    for sky in ["sky", "sky.second"] {
        if set.iter().any(|k| *k == format!("{sky}.kind")) {
            leave_out_sky_image(table, sky, origin, &set, &mut notes);
        }
    }
    let (Some(before), Some(after)) = (kind_before, kind_after) else {
        return Ok(notes);
    };
    if before == after || !set.iter().any(|k| k == "spacetime.kind") {
        return Ok(notes);
    }
    let Some(toml::Value::Table(st)) = table.get_mut("spacetime") else {
        return Ok(notes);
    };
    for name in ["mass", "spin", "charge", "throat", "custom"] {
        let key = format!("spacetime.{name}");
        let applies = if name == "custom" {
            after == SpacetimeKind::Custom
        } else {
            after.parameters().contains(&name)
        };
        let explicit = set
            .iter()
            .any(|k| *k == key || k.starts_with(&format!("{key}.")));
        if applies || explicit {
            continue;
        }
        if let Some(value) = st.remove(name) {
            let shown = shown_in_note(&value);
            notes.push(format!(
                "`{key}` ({shown}, from {origin}) does not apply to spacetime.kind = \"{}\"; left out",
                after.name()
            ));
        }
    }
    Ok(notes)
}

pub use spacetime::suggest::did_you_mean;

/// Turns a serde error at `path` into a message naming the full key, with a did-you-mean.
fn deserialize_error(err: serde_path_to_error::Error<toml::de::Error>) -> SceneError {
    let path = err.path().to_string();
    let inner = err.into_inner();
    let msg = inner.message().to_string();
    // serde: "unknown field `spinn`, expected one of `kind`, `mass`, ..."
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (field, tail) = rest.split_once('`').unwrap_or((rest, ""));
        let expected: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
        let section = path.rsplit_once('.').map(|(s, _)| s).unwrap_or("");
        let full = if path.is_empty() || path == "." {
            field.to_string()
        } else {
            path.clone()
        };
        let mut message = format!("unknown key `{full}`");
        if let Some(s) = did_you_mean(field, expected.iter().copied()) {
            let suggestion = if section.is_empty() || section == "." {
                s.to_string()
            } else {
                format!("{section}.{s}")
            };
            message.push_str(&format!(" (did you mean `{suggestion}`?)"));
        }
        if !expected.is_empty() {
            let where_ = if section.is_empty() || section == "." {
                "at the top level".to_string()
            } else {
                format!("in [{section}]")
            };
            message.push_str(&format!("; allowed {where_}: {}", expected.join(", ")));
        }
        return SceneError::new(full, message);
    }
    if let Some(rest) = msg.strip_prefix("unknown variant `") {
        let (variant, tail) = rest.split_once('`').unwrap_or((rest, ""));
        let expected: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
        let mut message = format!("unknown value `{variant}`");
        if let Some(s) = did_you_mean(variant, expected.iter().copied()) {
            message.push_str(&format!(" (did you mean `{s}`?)"));
        }
        message.push_str(&format!("; allowed: {}", expected.join(", ")));
        return SceneError::new(path, message);
    }
    SceneError::new(path, msg)
}

impl Scene {
    /// Builds a scene from TOML text (may be empty) and `--set` overrides, validated.
    /// Parameters of the text that a kind chosen by an override does not use are left
    /// out silently; [`Scene::from_toml_with_notes`] says which.
    pub fn from_toml_with_overrides(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Scene, SceneError> {
        Scene::from_toml_with_notes(text, origin, overrides).map(|(scene, _)| scene)
    }

    /// [`Scene::from_toml_with_overrides`], with a note for each parameter of the text
    /// left out because the kind an override chose does not use it (see
    /// [`apply_overrides`]); the command line prints them once, on stderr.
    pub fn from_toml_with_notes(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<(Scene, Vec<String>), SceneError> {
        let mut table = parse_table(text, origin)?;
        let notes = apply_overrides(&mut table, origin, overrides)?;
        Ok((Scene::from_table(table)?, notes))
    }

    /// Deserialises and validates a table.
    pub fn from_table(table: toml::Table) -> Result<Scene, SceneError> {
        let scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(deserialize_error)?;
        scene.validate()?;
        Ok(scene)
    }

    /// The scene with every default written out (the spacetime parameters its kind uses),
    /// so that its TOML shows everything and renders identically when read back.
    pub fn resolved(&self) -> Scene {
        let mut s = self.clone();
        let st = &mut s.spacetime;
        let (spin, charge) = match st.kind {
            SpacetimeKind::Kerr => (0.9, 0.0),
            SpacetimeKind::KerrNewman => (0.5, 0.5),
            SpacetimeKind::ReissnerNordstrom => (0.0, 0.5),
            _ => (0.0, 0.0),
        };
        if st.kind != SpacetimeKind::Custom {
            let used = st.kind.parameters();
            if used.contains(&"mass") {
                st.mass.get_or_insert(1.0);
            }
            if used.contains(&"spin") {
                st.spin.get_or_insert(spin);
            }
            if used.contains(&"charge") {
                st.charge.get_or_insert(charge);
            }
            if used.contains(&"throat") {
                st.throat.get_or_insert(1.0);
            }
        } else if let Some(c) = &mut st.custom {
            c.scale.get_or_insert(1.0);
        }
        s
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every value and the relations between them.
    pub fn validate(&self) -> Result<(), SceneError> {
        let st = &self.spacetime;
        let kind = st.kind;
        let used = kind.parameters();
        for (name, value) in [
            ("mass", st.mass),
            ("spin", st.spin),
            ("charge", st.charge),
            ("throat", st.throat),
        ] {
            let key = format!("spacetime.{name}");
            if let Some(v) = value {
                if !v.is_finite() {
                    return Err(SceneError::new(
                        key,
                        format!("must be a finite number, got {v}"),
                    ));
                }
                if !used.contains(&name) {
                    let kinds: Vec<&str> = SpacetimeKind::ALL
                        .iter()
                        .filter(|k| k.parameters().contains(&name) && **k != SpacetimeKind::Custom)
                        .map(|k| k.name())
                        .collect();
                    return Err(SceneError::new(
                        key,
                        format!(
                            "does not apply to spacetime.kind = \"{}\"; it is a parameter of {}",
                            kind.name(),
                            kinds.join(", ")
                        ),
                    ));
                }
            }
        }
        if let Some(m) = st.mass {
            if m == 0.0 && kind != SpacetimeKind::Custom {
                return Err(SceneError::new(
                    "spacetime.mass",
                    "must not be 0 (use spacetime.kind = \"flat\" for empty space); negative values are allowed",
                ));
            }
        }
        if let Some(b) = st.throat {
            if !(b > 0.0) {
                return Err(SceneError::new(
                    "spacetime.throat",
                    format!("must be > 0, got {b}"),
                ));
            }
        }
        match (kind, &st.custom) {
            (SpacetimeKind::Custom, None) => {
                return Err(SceneError::new(
                    "spacetime.custom",
                    "spacetime.kind = \"custom\" needs a [spacetime.custom] section with a [spacetime.custom.metric] table of components",
                ))
            }
            (k, Some(_)) if k != SpacetimeKind::Custom => {
                return Err(SceneError::new(
                    "spacetime.custom",
                    format!("only applies to spacetime.kind = \"custom\" (kind is \"{}\")", k.name()),
                ))
            }
            _ => {}
        }
        if let Some(c) = &st.custom {
            for (name, v) in &c.parameters {
                if !v.is_finite() {
                    return Err(SceneError::new(
                        format!("spacetime.custom.parameters.{name}"),
                        format!("must be a finite number, got {v}"),
                    ));
                }
            }
            if let Some(h) = c.horizon {
                if !(h > 0.0 && h.is_finite()) {
                    return Err(SceneError::new(
                        "spacetime.custom.horizon",
                        format!("must be a positive radius, got {h}"),
                    ));
                }
            }
            if let Some(s) = c.scale {
                if !(s > 0.0 && s.is_finite()) {
                    return Err(SceneError::new(
                        "spacetime.custom.scale",
                        format!("must be a positive length, got {s}"),
                    ));
                }
            }
        }

        let cam = &self.camera;
        if !cam.distance.is_finite() || cam.distance == 0.0 || cam.distance.abs() > 1e12 {
            return Err(SceneError::new(
                "camera.distance",
                format!(
                    "must be a non-zero finite distance up to 1e12 M, got {}",
                    cam.distance
                ),
            ));
        }
        if cam.distance < 0.0 && kind != SpacetimeKind::EllisWormhole {
            return Err(SceneError::new(
                "camera.distance",
                format!(
                    "must be > 0 for spacetime.kind = \"{}\" (negative distances place the camera on the far side of an ellis-wormhole)",
                    kind.name()
                ),
            ));
        }
        if !(0.0..=180.0).contains(&cam.inclination) {
            return Err(SceneError::new(
                "camera.inclination",
                format!(
                    "must be between 0 and 180 degrees (from the +spin axis), got {}",
                    cam.inclination
                ),
            ));
        }
        if !cam.azimuth.is_finite() {
            return Err(SceneError::new(
                "camera.azimuth",
                format!("must be a finite angle in degrees, got {}", cam.azimuth),
            ));
        }
        if !(cam.fov >= 0.01 && cam.fov <= 179.0) {
            return Err(SceneError::new(
                "camera.fov",
                format!(
                    "must be a vertical angle of view between 0.01 and 179 degrees, got {}",
                    cam.fov
                ),
            ));
        }
        if cam.target.iter().flatten().any(|v| !v.is_finite()) || !cam.roll.is_finite() {
            return Err(SceneError::new(
                "camera.target",
                "camera.target and camera.roll must be finite",
            ));
        }
        validate_image(&self.image)?;
        validate_disk(&self.disk)?;
        validate_orbital(&self.orbital)?;
        validate_sky(&self.sky)?;
        validate_post(&self.post)?;
        validate_time(&self.time)?;
        if let Some(source) = &self.source {
            validate_source(source)?;
            if self.formula.is_none() {
                return Err(SceneError::new(
                    "source",
                    "[source] sets the physical scale (mass, distance, frequency) of an emitter in physical units, and only [formula] is one: add a [formula] section or remove [source]",
                ));
            }
        }
        validate_formula(self)?;
        if self.post.channel == Channel::Intensity
            && !self.formula.as_ref().is_some_and(|f| f.enabled)
        {
            return Err(SceneError::new(
                "post.channel",
                "\"intensity\" shows I_ν of an emitter in physical units: it needs [formula] (with [source])",
            ));
        }

        let it = &self.integrator;
        if !(1e-14..=1e-3).contains(&it.tolerance) {
            return Err(SceneError::new(
                "integrator.tolerance",
                format!("must be between 1e-14 and 1e-3, got {}", it.tolerance),
            ));
        }
        if !(10..=100_000_000).contains(&it.max_steps) {
            return Err(SceneError::new(
                "integrator.max_steps",
                format!("must be between 10 and 100000000, got {}", it.max_steps),
            ));
        }
        if let Some(r) = it.escape_radius {
            if !(r > 0.0 && r.is_finite()) {
                return Err(SceneError::new(
                    "integrator.escape_radius",
                    format!("must be a positive radius, got {r}"),
                ));
            }
        }

        // The camera's observer must exist there (outside the horizon unless falling).
        let spacetime = self.build_spacetime()?;
        if it.method == IntegratorMethod::Analytic && !spacetime::kerr_rays::applies(&spacetime) {
            return Err(SceneError::new(
                "integrator.method",
                format!(
                    "\"analytic\" needs spacetime.kind = \"kerr\" or \"schwarzschild\" with mass > 0 and |spin| < mass (closed-form Kerr rays); this scene has spacetime.kind = \"{}\"{}: use \"auto\" or \"numerical\"",
                    self.spacetime.kind.name(),
                    match &spacetime {
                        Spacetime::KerrNewman(kn) if kn.charge == 0.0 => format!(" with mass {} and spin {}", kn.mass, kn.spin),
                        _ => String::new(),
                    }
                ),
            ));
        }
        self.camera_observer(&spacetime)?;
        validate_animation(self)?;
        Ok(())
    }

    /// The spacetime the scene describes (defaults filled in).
    pub fn build_spacetime(&self) -> Result<Spacetime, SceneError> {
        let st = &self.spacetime;
        let mass = st.mass.unwrap_or(1.0);
        let kn = |spin: f64, charge: f64| {
            Spacetime::KerrNewman(spacetime::kerr_newman::KerrNewman { mass, spin, charge })
        };
        Ok(match st.kind {
            SpacetimeKind::Flat => Spacetime::Flat,
            SpacetimeKind::Schwarzschild => kn(0.0, 0.0),
            SpacetimeKind::Kerr => kn(st.spin.unwrap_or(0.9), 0.0),
            SpacetimeKind::ReissnerNordstrom => kn(0.0, st.charge.unwrap_or(0.5)),
            SpacetimeKind::KerrNewman => kn(st.spin.unwrap_or(0.5), st.charge.unwrap_or(0.5)),
            SpacetimeKind::EllisWormhole => Spacetime::Ellis(spacetime::ellis::EllisWormhole {
                throat: st.throat.unwrap_or(1.0),
            }),
            SpacetimeKind::Custom => {
                let c = st
                    .custom
                    .as_ref()
                    .ok_or_else(|| SceneError::new("spacetime.custom", "missing"))?;
                let mut parameters: Vec<(String, f64)> = Vec::new();
                for (name, v) in [
                    ("mass", st.mass),
                    ("spin", st.spin),
                    ("charge", st.charge),
                    ("throat", st.throat),
                ] {
                    if let Some(v) = v {
                        parameters.push((name.into(), v));
                    }
                }
                for (k, v) in &c.parameters {
                    if parameters.iter().any(|(n, _)| n == k) {
                        return Err(SceneError::new(
                            format!("spacetime.custom.parameters.{k}"),
                            "is also given as spacetime.{k}; give it once",
                        ));
                    }
                    parameters.push((k.clone(), *v));
                }
                let spec = CustomMetricSpec {
                    coordinates: match c.coordinates {
                        Coordinates::Spherical => CustomCoordinates::Spherical,
                        Coordinates::Cartesian => CustomCoordinates::Cartesian,
                    },
                    components: c
                        .metric
                        .iter()
                        .map(|(k, v)| (k.clone(), v.clone()))
                        .collect(),
                    parameters,
                };
                let cs = CustomSpacetime::new(&spec, c.horizon, c.scale.unwrap_or(1.0)).map_err(
                    |e| match e {
                        spacetime::SpacetimeError::Custom(ce) => {
                            let key = if ce.component.is_empty() {
                                "spacetime.custom.parameters".to_string()
                            } else {
                                format!("spacetime.custom.metric.{}", ce.component)
                            };
                            SceneError::new(key, format!("\n{ce}"))
                        }
                        other => SceneError::new("spacetime.custom", other.to_string()),
                    },
                )?;
                Spacetime::Custom(Box::new(cs))
            }
        })
    }

    /// Camera placement in radians.
    pub fn camera_placement(&self) -> spacetime::CameraPlacement {
        spacetime::CameraPlacement {
            distance: self.camera.distance,
            inclination: self.camera.inclination.to_radians(),
            azimuth: self.camera.azimuth.to_radians(),
        }
    }

    /// Integrator settings.
    pub fn trace_options(&self) -> spacetime::TraceOptions {
        spacetime::TraceOptions {
            tolerance: self.integrator.tolerance,
            max_steps: self.integrator.max_steps as usize,
            escape_radius: self.integrator.escape_radius,
            ..Default::default()
        }
    }

    /// A caption such as "Kerr  a = 0.9 M" for figures.
    pub fn caption(&self) -> String {
        let st = &self.spacetime;
        let m = st.mass.unwrap_or(1.0);
        match st.kind {
            SpacetimeKind::Flat => "Flat (Minkowski) space".into(),
            SpacetimeKind::Schwarzschild => format!("Schwarzschild  M = {m}"),
            SpacetimeKind::Kerr => format!("Kerr  M = {m}, a = {} M", st.spin.unwrap_or(0.9)),
            SpacetimeKind::ReissnerNordstrom => format!(
                "Reissner–Nordström  M = {m}, Q = {} M",
                st.charge.unwrap_or(0.5)
            ),
            SpacetimeKind::KerrNewman => format!(
                "Kerr–Newman  M = {m}, a = {} M, Q = {} M",
                st.spin.unwrap_or(0.5),
                st.charge.unwrap_or(0.5)
            ),
            SpacetimeKind::EllisWormhole => {
                format!("Ellis wormhole  b₀ = {}", st.throat.unwrap_or(1.0))
            }
            SpacetimeKind::Custom => "User-defined metric".into(),
        }
    }
}
