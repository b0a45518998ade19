//! Emitters: the volumetric accretion disk, the thin Novikov–Thorne disk, and the
//! hydrogen-orbital volume, and the radiative transfer along a ray through them.
//!
//! Radiative transfer (Rybicki & Lightman 1979, §1.4; in curved spacetime with the
//! invariant I_ν/ν³, Misner, Thorne & Wheeler §22.6): along the backward ray,
//!   I_obs = Σ_steps S_obs · (1 − e^{−Δτ}) · e^{−τ_before},
//! with Δτ = α · Δl the optical depth of the step measured in the gas frame
//! (Δl = E_gas Δλ, E_gas = −p·u_gas for the photon normalised to E = 1 at infinity) and
//! S_obs the source function seen by the camera. For thermal gas at temperature T moving
//! with 4-velocity u, emitting j_ν = α B_ν(T) with a grey absorption coefficient α in its
//! own frame, the invariant transfer d(I_ν/ν³)/dλ = E_gas (j_ν/ν³ − α I_ν/ν³) gives
//!   I_ν,obs = ∫ g³ j_{ν/g} e^{−τ} dl = ∫ α B_ν(gT) e^{−τ} dl,  dl = E_gas dλ,
//! with g = (p·u)_cam/(p·u)_gas and ν/g the frequency in the gas frame: every sample is
//! the blackbody at gT, weighted by its own opacity and the transmittance in front (see
//! [`crate::shift`]). The renderer keeps the two parts separately switchable: colour
//! from unit_rgb(T_c) with T_c = gT (`effects.color_shift`) or T, brightness
//! Y(T_b)/Y(T_ref) (`effects.shift_law = "spectral"`, exact; the seed's "bolometric"
//! law uses (T_b/T_ref)⁴) with T_b = gT (`effects.beaming`) or T, where T_ref = 6500 K
//! sets the brightness scale (a hotter disk is brighter; exposure compensates). The
//! bolometric channel records (T_b/T_ref)⁴ under either law. The integration stops when
//! the transmittance falls below 10⁻⁴.
//!
//! Where each part lives: [`volume`] (the volumetric disk and its cross-faded turbulence,
//! [`crossfade`]), [`thin`] (the Novikov–Thorne disk), [`orbital`] (the hydrogen cloud),
//! [`crate::transfer`] (the one emission/absorption update, [`Accumulated`], which the
//! `[formula]` plasma shares: a module of its own, so that the plasma and the disks
//! use it and not each other), [`observer`] (step control along a ray and the redshift of
//! the gas, [`PixelObserver`]), [`midplane`] (where a step crosses the disk's plane) and
//! [`gpu_data`] (the same parameters and tables as plain data for the GPU back end).

mod crossfade;
mod gpu_data;
mod midplane;
mod observer;
mod orbital;
mod thin;
mod volume;

pub use crate::transfer::{Accumulated, MIN_TRANSMITTANCE};
pub use gpu_data::{NoiseData, OrbitalData, ThinDiskData, VolumeDiskData};
pub use midplane::{midplane_crossing, MIDPLANE_ROUNDING};
pub use observer::{gas_redshift, PixelObserver};
pub use orbital::OrbitalEmitter;
pub use thin::ThinEmitter;
pub use volume::VolumeDisk;
pub use volume::{NoisePoint, VolumeSample};

use crate::formula::FormulaPlasma;
use crate::gas::GasMotion;
use crate::shift::Brightness;
use scene::{DiskModel, InnerEdge, Scene};
use spacetime::linalg::Vec4;
use spacetime::{Direction, Spacetime};

/// Reference temperature of the brightness scale.
pub const T_REF: f64 = 6500.0;
/// The largest distance, as a fraction of the scale height H, of a closed-form ray from
/// the chords its volume samples lie on (`PixelObserver::max_step`; the shader's
/// `cf_volume` too).
pub const CHORD_SAG: f64 = 0.01;
/// The radius a closed-form ray samples the volume within, over its gas's
/// Boyer–Lindquist r_max (`PixelObserver::closed_form`; the shader's `cf_volume` too).
pub const CLOSED_FORM_GAS_MARGIN: f64 = 1.01;

/// Relativistic switches.
#[derive(Clone, Copy, Debug)]
pub struct Effects {
    pub beaming: bool,
    pub color_shift: bool,
    pub gravitational_redshift: bool,
    pub shift_law: scene::ShiftLaw,
}

impl Effects {
    /// (colour temperature T_c, brightness temperature T_b) of a blackbody at `t` seen
    /// with shift g, after the switches.
    #[inline]
    pub fn shifted_temperatures(&self, t: f64, g: f64) -> (f64, f64) {
        (
            if self.color_shift { g * t } else { t },
            if self.beaming { g * t } else { t },
        )
    }
}

/// The inner edge of a scene's disk (ISCO for "isco"; where none exists — negative
/// mass, a wormhole — 6 × the spacetime's scale).
pub fn inner_radius(scene: &Scene, spacetime: &Spacetime) -> f64 {
    match scene.disk.inner {
        InnerEdge::Radius(r) => r,
        InnerEdge::Named(_) => spacetime
            .isco(disk_direction(scene))
            .unwrap_or(6.0 * spacetime.scale()),
    }
}

/// The sense of the disk's orbits (`disk.prograde`).
pub fn disk_direction(scene: &Scene) -> Direction {
    if scene.disk.prograde {
        Direction::Prograde
    } else {
        Direction::Retrograde
    }
}

/// `a + s (b − a)` componentwise.
pub fn lerp4(a: &Vec4, b: &Vec4, s: f64) -> Vec4 {
    [
        a[0] + s * (b[0] - a[0]),
        a[1] + s * (b[1] - a[1]),
        a[2] + s * (b[2] - a[2]),
        a[3] + s * (b[3] - a[3]),
    ]
}

/// All emitters of a scene.
#[derive(Clone, Debug)]
pub struct Emitters {
    pub volume: Option<VolumeDisk>,
    pub thin: Option<ThinEmitter>,
    pub orbital: Option<OrbitalEmitter>,
    /// The EHT code comparison's analytic plasma, in cgs units (`[formula]`).
    pub formula: Option<FormulaPlasma>,
    pub effects: Effects,
    pub direction: Direction,
    /// How the gas moves (circular, plunging inside the ISCO).
    pub motion: GasMotion,
    /// Sampling of the volumetric disk relative to the reference (1): steps inside its
    /// slab of 2H·c and chord samples every H/4·c. An interactive preview uses c > 1
    /// (fewer steps and samples, slightly smoothed gas); pictures keep 1.
    pub coarseness: f64,
    pub(super) table: &'static color::BlackbodyTable,
    /// The volume disk's (and orbital's) brightness scale, relative to T_REF.
    brightness: Brightness,
    /// What the emitters could not do as the scene asks, and what they do instead (a
    /// renderer says each once, on stderr and in `--stats`).
    pub notes: Vec<String>,
}

impl Emitters {
    pub fn new(scene: &Scene, spacetime: &Spacetime) -> Result<Emitters, String> {
        let d = &scene.disk;
        let direction = disk_direction(scene);
        let mut notes = Vec::new();
        if d.enabled
            && matches!(d.inner, InnerEdge::Named(_))
            && spacetime.isco(direction).is_none()
        {
            notes.push(format!(
                "disk.inner = \"isco\": this spacetime has no innermost stable circular orbit \
                 (no stable circular geodesics); the disk starts at 6 × its length scale, \
                 r = {:.4} (set disk.inner to a radius to choose)",
                inner_radius(scene, spacetime)
            ));
        }
        if d.enabled && matches!(d.inner, InnerEdge::Named(_)) {
            // (A radius given for disk.inner is checked against disk.outer by the scene.)
            let r_in = inner_radius(scene, spacetime);
            if !(d.outer > r_in) {
                return Err(format!(
                    "disk.outer = {} must lie beyond the disk's inner edge, disk.inner = \"isco\" \
                     at r = {r_in:.4} M in this spacetime ({} orbits): the disk would be empty",
                    d.outer,
                    if d.prograde { "prograde" } else { "retrograde" }
                ));
            }
        }
        let (volume, thin) = if !d.enabled {
            (None, None)
        } else {
            match d.model {
                DiskModel::Volume => {
                    let (disk, note) = VolumeDisk::new(scene, spacetime);
                    notes.extend(note);
                    (Some(disk), None)
                }
                DiskModel::Thin => {
                    let (disk, note) = ThinEmitter::new(scene, spacetime);
                    notes.extend(note);
                    (None, Some(disk))
                }
            }
        };
        let orbital = OrbitalEmitter::new(scene)?;
        // The camera's angular pixel at the centre (`Camera::pixel_angle`).
        let pixel_angle =
            2.0 * (scene.camera.fov.to_radians() * 0.5).tan() / scene.image.height as f64;
        let formula = FormulaPlasma::new(scene, spacetime, pixel_angle)?;
        if formula.is_some() && scene.post.channel != scene::Channel::Intensity {
            notes.push(
                "[formula] emits in physical units only (the EXR's `intensity` channel, FITS, \
                 --stats flux_jy); the colour picture stays black: set post.channel = \
                 \"intensity\" to see I_ν"
                    .into(),
            );
        }
        Ok(Emitters {
            volume,
            thin,
            orbital,
            formula,
            effects: Effects {
                beaming: scene.effects.beaming,
                color_shift: scene.effects.color_shift,
                gravitational_redshift: scene.effects.gravitational_redshift,
                shift_law: scene.effects.shift_law,
            },
            direction,
            motion: GasMotion::new(spacetime, direction),
            coarseness: 1.0,
            table: color::BlackbodyTable::shared(),
            brightness: Brightness::new(scene.effects.shift_law, T_REF),
            notes,
        })
    }

    /// Radius beyond which no emitter has anything.
    pub fn extent(&self) -> f64 {
        let v = self.volume.as_ref().map_or(0.0, |v| v.r_max());
        let t = self.thin.as_ref().map_or(0.0, |t| t.r_out);
        let o = self.orbital.as_ref().map_or(0.0, |o| o.radius);
        let f = self.formula.as_ref().map_or(0.0, |f| f.r_cut);
        v.max(t).max(o).max(f)
    }

    /// The smallest Boyer–Lindquist radius at which any emitter has anything (∞ without
    /// emitters, 0 with an orbital, which fills a ball around the centre): a ray that
    /// will fall into the horizon may end once inside it (`TraceOptions::capture_inside`).
    pub fn inner_edge(&self) -> f64 {
        let mut edge = f64::INFINITY;
        if let Some(v) = &self.volume {
            edge = edge.min(v.r_in);
        }
        if let Some(t) = &self.thin {
            edge = edge.min(t.r_in);
        }
        if self.orbital.is_some() {
            edge = 0.0;
        }
        if let Some(f) = &self.formula {
            edge = edge.min(f.horizon);
        }
        edge
    }

    /// Whether anything inside radius `r` must be seen (then rays may not end early
    /// inside it).
    pub fn reaches_inside(&self, r: f64) -> bool {
        self.inner_edge() < r
    }

    /// Colour (linear sRGB, unit luminance × brightness scale) of thermal emission at
    /// temperature `t_emit` seen with redshift factor g, following the effect switches
    /// and the shift law, and its bolometric brightness (T_b/T_ref)⁴.
    pub fn thermal(&self, t_emit: f64, g: f64) -> ([f64; 3], f64) {
        let (t_color, t_bright) = self.effects.shifted_temperatures(t_emit, g);
        let c = self.table.lookup(t_color.max(1.0));
        self.scaled(c, t_bright)
    }

    /// [`Self::thermal`] with the colour lookup remembered in `last` (colour temperature,
    /// colour; start with NaN): the same values, one table lookup per run of equal
    /// colour temperatures (every sample of a disk without colour shift and with a
    /// uniform profile).
    pub fn thermal_remembered(
        &self,
        t_emit: f64,
        g: f64,
        last: &mut (f64, [f32; 3]),
    ) -> ([f64; 3], f64) {
        let (t_color, t_bright) = self.effects.shifted_temperatures(t_emit, g);
        if last.0 != t_color {
            *last = (t_color, self.table.lookup(t_color.max(1.0)));
        }
        self.scaled(last.1, t_bright)
    }

    /// A unit-luminance colour at the visible brightness of T_b, and (T_b/T_ref)⁴.
    #[inline]
    fn scaled(&self, c: [f32; 3], t_bright: f64) -> ([f64; 3], f64) {
        let bolometric = (t_bright / T_REF).powi(4);
        let visible = match self.effects.shift_law {
            scene::ShiftLaw::Bolometric => bolometric,
            scene::ShiftLaw::Spectral => self.brightness.at(t_bright),
        };
        (
            [
                c[0] as f64 * visible,
                c[1] as f64 * visible,
                c[2] as f64 * visible,
            ],
            bolometric,
        )
    }
}

impl Emitters {
    /// The blackbody colour table every emitter reads.
    pub fn table(&self) -> &'static color::BlackbodyTable {
        self.table
    }
}
