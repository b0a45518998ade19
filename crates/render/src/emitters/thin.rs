//! The geometrically thin, optically thick Novikov–Thorne disk in the plane z = 0: each
//! face radiates the Page–Thorne flux F(r) as a blackbody at σT_eff⁴ = F (Page & Thorne
//! 1974; [`crate::page_thorne`]), or the Shakura–Sunyaev shape where the spacetime has no
//! circular orbits to build it from.

use super::{disk_direction, inner_radius, Accumulated, Emitters};
use crate::page_thorne::DiskFlux;
use crate::shift::Brightness;
use crate::thin_disk::shakura_sunyaev_flux;
use scene::Scene;
use spacetime::Spacetime;
use std::f64::consts::PI;

/// The geometrically thin, optically thick Novikov–Thorne disk in the plane z = 0.
#[derive(Clone, Debug)]
pub struct ThinEmitter {
    pub r_in: f64,
    pub r_out: f64,
    /// The Page–Thorne flux (`None`: the Shakura–Sunyaev shape).
    pub(super) disk: Option<DiskFlux>,
    pub(super) temperature: f64,
    pub(super) brightness: f64,
    /// Brightness relative to the blackbody at the peak temperature (`temperature`).
    law: Brightness,
}

impl ThinEmitter {
    /// The scene's thin disk, and a note when the spacetime has no Novikov–Thorne flux
    /// (saying what is drawn instead).
    pub(super) fn new(scene: &Scene, spacetime: &Spacetime) -> (ThinEmitter, Option<String>) {
        let d = &scene.disk;
        let r_in = inner_radius(scene, spacetime);
        let (disk, note) = match DiskFlux::new(spacetime, disk_direction(scene), r_in, d.outer) {
            Ok(flux) => (Some(flux), None),
            Err(why) => (
                None,
                Some(format!(
                    "disk.model = \"thin\": no Novikov–Thorne flux in this \
                     spacetime ({why}); using the Shakura–Sunyaev shape \
                     F ∝ r⁻³(1 − √(r_in/r)) from r_in = {r_in:.4} instead (the \
                     bolometric channel is then F/F_max)"
                )),
            ),
        };
        let thin = ThinEmitter {
            r_in,
            r_out: d.outer,
            disk,
            temperature: d.temperature,
            brightness: d.brightness,
            law: Brightness::new(scene.effects.shift_law, d.temperature),
        };
        (thin, note)
    }

    /// Flux F(r) in units of its maximum (Page–Thorne from the spacetime's circular
    /// orbits; the Shakura–Sunyaev shape F ∝ r⁻³(1 − √(r_in/r)) where there is none),
    /// and the emitted temperature.
    pub(super) fn flux_and_temperature(&self, r: f64) -> (f64, f64) {
        let f = match &self.disk {
            Some(d) => d.flux(r) / d.max_flux(),
            None => shakura_sunyaev_flux(r, self.r_in),
        };
        (f, self.temperature * f.max(0.0).powf(0.25))
    }

    /// Bolometric flux F(r) in Page–Thorne units (Ṁ = M = 1), for the float channel.
    pub fn physical_flux(&self, r: f64) -> f64 {
        self.disk.as_ref().map_or(0.0, |d| d.flux(r))
    }

    /// What the bolometric channel records at r, where the normalised flux is `f`: the
    /// intensity F/π of a Lambertian face in Page–Thorne units, or F/F_max for the
    /// Shakura–Sunyaev shape (which has no physical scale).
    fn bolometric(&self, r: f64, f: f64) -> f64 {
        if self.disk.is_some() {
            self.physical_flux(r) / PI
        } else {
            f
        }
    }

    /// The ray meets the disk at radius r, seen with shift g: the observed intensity is
    /// the blackbody at gT_eff(r), drawn relative to the blackbody at the peak
    /// temperature — brightness Y(gT)/Y(T_peak), or under the bolometric law F/F_max · g⁴
    /// (I_ν/ν³ invariant: the bolometric intensity goes as g⁴) — and the bolometric
    /// channel gets g⁴F/π. The disk is opaque: nothing behind it is seen.
    pub(super) fn shade(&self, emitters: &Emitters, g: f64, r: f64, acc: &mut Accumulated) {
        let (f, t) = self.flux_and_temperature(r);
        let effects = &emitters.effects;
        let (t_color, t_bright) = effects.shifted_temperatures(t, g);
        let gain = if effects.beaming { g.powi(4) } else { 1.0 };
        let bright = self.brightness
            * match effects.shift_law {
                scene::ShiftLaw::Bolometric => f * gain,
                scene::ShiftLaw::Spectral => self.law.at(t_bright),
            };
        let colour = emitters.table.lookup(t_color.max(1.0));
        acc.add_opaque(colour, bright, gain, self.bolometric(r, f), g, r);
    }

    /// Radius of row `i` of [`Self::flux_table`]: evenly in ln r from r_in to r_out, so
    /// that the steep rise of the flux just outside r_in is resolved however far out the
    /// disk reaches (with even steps in r, a disk to 10⁴ M had 1.2 M cells).
    pub fn table_radius(&self, i: usize, cells: usize) -> f64 {
        if i >= cells {
            return self.r_out;
        }
        self.r_in * (self.r_out / self.r_in).powf(i as f64 / cells as f64)
    }

    /// [F/F_max, bolometric value] at the `cells + 1` radii [`Self::table_radius`]: the
    /// normalised flux that sets colour and brightness, and what the bolometric channel
    /// records (F/π in Page–Thorne units, or F/F_max for the Shakura–Sunyaev shape).
    pub fn flux_table(&self, cells: usize) -> Vec<[f64; 2]> {
        (0..=cells)
            .map(|i| {
                let r = self.table_radius(i, cells);
                let (f, _) = self.flux_and_temperature(r);
                [f, self.bolometric(r, f)]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{DiskModel, InnerEdge, ShiftLaw, SpacetimeKind};

    fn emitters(kind: SpacetimeKind, inner: InnerEdge) -> Emitters {
        let mut scene = Scene::default();
        scene.spacetime.kind = kind;
        scene.disk.model = DiskModel::Thin;
        scene.disk.inner = inner;
        scene.disk.outer = 40.0;
        scene.disk.temperature = 8000.0;
        scene.effects.shift_law = ShiftLaw::Bolometric;
        let st = scene.build_spacetime().unwrap();
        Emitters::new(&scene, &st).unwrap()
    }

    fn schwarzschild_from_the_isco() -> Emitters {
        emitters(
            SpacetimeKind::Schwarzschild,
            InnerEdge::Named("isco".into()),
        )
    }

    /// Page–Thorne at a = 0 from the ISCO (physics-values.md): F(9) = 1.346312e−5 and
    /// F(12) = 1.168421e−5 in units of Ṁ c⁶/(G²M²); T_eff ∝ F^{1/4}.
    #[test]
    fn schwarzschild_flux_matches_page_thorne_values() {
        let e = schwarzschild_from_the_isco();
        let thin = e.thin.as_ref().unwrap();
        assert!((thin.r_in - 6.0).abs() < 1e-9);
        assert!((thin.physical_flux(9.0) / 1.346312e-5 - 1.0).abs() < 1e-6);
        assert!((thin.physical_flux(12.0) / 1.168421e-5 - 1.0).abs() < 1e-6);
        let (f9, t9) = thin.flux_and_temperature(9.0);
        let (f12, t12) = thin.flux_and_temperature(12.0);
        assert!((f12 / f9 - 1.168421 / 1.346312).abs() < 1e-6);
        assert!((t12 / t9 - (f12 / f9).powf(0.25)).abs() < 1e-14);
        // The peak (r ≈ 9.55) is the disk's temperature.
        let (f_peak, t_peak) = thin.flux_and_temperature(9.5509);
        assert!((f_peak - 1.0).abs() < 1e-6 && (t_peak / 8000.0 - 1.0).abs() < 1e-6);
        assert_eq!(thin.flux_and_temperature(6.0).0, 0.0);
    }

    /// Without circular orbits (flat space) the disk falls back to the Shakura–Sunyaev
    /// shape: F/F_max at r = 2 r_in is (1 − 1/√2)/8 over (36/49)³/7, its peak value at
    /// 49 r_in/36.
    #[test]
    fn shakura_sunyaev_fallback_without_circular_orbits() {
        let e = emitters(SpacetimeKind::Flat, InnerEdge::Radius(4.0));
        assert!(e.notes.iter().any(|n| n.contains("Shakura–Sunyaev")));
        let thin = e.thin.as_ref().unwrap();
        let expected = (1.0 - 0.5f64.sqrt()) / 8.0 * 7.0 * (49.0f64 / 36.0).powi(3);
        let (f, t) = thin.flux_and_temperature(8.0);
        assert!((f - expected).abs() < 1e-14, "{f} vs {expected}");
        assert!((t - 8000.0 * expected.powf(0.25)).abs() < 1e-10);
        assert!((thin.flux_and_temperature(4.0 * 49.0 / 36.0).0 - 1.0).abs() < 1e-14);
        // No physical scale: the bolometric channel records F/F_max.
        let r = thin.table_radius(2, 4);
        assert_eq!(thin.flux_table(4)[2], [shakura_sunyaev_flux(r, 4.0); 2]);
    }

    /// An opaque face seen with shift g behind transmittance T: the bolometric channel
    /// gets T g⁴ F/π (I_ν/ν³ is invariant, so the bolometric intensity scales as g⁴), the
    /// brightness under the bolometric law is F/F_max · g⁴, and nothing behind is seen.
    #[test]
    fn a_hit_adds_g_to_the_fourth_times_f_over_pi_and_ends_the_ray() {
        let e = schwarzschild_from_the_isco();
        let thin = e.thin.as_ref().unwrap();
        let mut acc = Accumulated {
            transmittance: 0.5,
            ..Default::default()
        };
        let g = 0.8;
        thin.shade(&e, g, 9.0, &mut acc);
        let expected = 0.5 * g.powi(4) * 1.346312e-5 / PI;
        assert!((acc.bolometric / expected - 1.0).abs() < 1e-6);
        assert_eq!(acc.transmittance, 0.0);
        assert_eq!(acc.thin_hit, Some((9.0, g)));
        // The colour is unit luminance (Rec. 709 weights) times the brightness.
        let luminance = 0.2126 * acc.rgb[0] + 0.7152 * acc.rgb[1] + 0.0722 * acc.rgb[2];
        let bright = 0.5 * thin.flux_and_temperature(9.0).0 * g.powi(4);
        assert!(
            (luminance / bright - 1.0).abs() < 1e-3,
            "{luminance} vs {bright}"
        );
    }
}
