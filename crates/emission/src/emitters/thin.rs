//! The geometrically thin, optically thick disk in the plane z = 0: each face radiates
//! a blackbody at σT_eff⁴ = F(r), with the flux of `disk.temperature_profile`: the
//! Page–Thorne flux (Page & Thorne 1974; [`crate::page_thorne`]; the Shakura–Sunyaev
//! shape where the spacetime has no circular orbits to build it from), the
//! Shakura–Sunyaev shape F ∝ r⁻³(1 − √(r_in/r)), or a uniform temperature.

use super::{disk_direction, inner_radius, Accumulated, Emitters};
use crate::page_thorne::DiskFlux;
use crate::shift::Brightness;
use crate::thin_disk::shakura_sunyaev_flux;
use scene::{Scene, TemperatureProfile};
use spacetime::Spacetime;
use std::f64::consts::PI;

/// The flux F(r) that one face of the thin disk radiates, by `disk.temperature_profile`.
#[derive(Clone, Debug)]
enum ThinFlux {
    /// Page–Thorne from the spacetime's circular orbits (Novikov–Thorne), in Page–Thorne
    /// units (Ṁ = M = 1).
    PageThorne(DiskFlux),
    /// The Newtonian shape F ∝ r⁻³(1 − √(r_in/r)), asked for or where no Page–Thorne
    /// flux exists; no physical scale.
    ShakuraSunyaev,
    /// One temperature, `disk.temperature`, from r_in to r_out: F = F_max.
    Uniform,
}

/// The geometrically thin, optically thick disk in the plane z = 0.
#[derive(Clone, Debug)]
pub struct ThinEmitter {
    pub r_in: f64,
    pub r_out: f64,
    flux: ThinFlux,
    pub(super) temperature: f64,
    pub(super) brightness: f64,
    /// Brightness relative to the blackbody at the peak temperature (`temperature`).
    law: Brightness,
}

impl ThinEmitter {
    /// The scene's thin disk, and a note when the Novikov–Thorne profile was asked for
    /// but the spacetime has no Page–Thorne flux (saying what is drawn instead).
    pub(super) fn new(scene: &Scene, spacetime: &Spacetime) -> (ThinEmitter, Option<String>) {
        let d = &scene.disk;
        let r_in = inner_radius(scene, spacetime);
        let (flux, note) = match d.temperature_profile {
            TemperatureProfile::Uniform => (ThinFlux::Uniform, None),
            TemperatureProfile::ShakuraSunyaev => (ThinFlux::ShakuraSunyaev, None),
            TemperatureProfile::NovikovThorne => {
                match DiskFlux::new(spacetime, disk_direction(scene), r_in, d.outer) {
                    Ok(flux) => (ThinFlux::PageThorne(flux), None),
                    Err(why) => (
                        ThinFlux::ShakuraSunyaev,
                        Some(format!(
                            "disk.model = \"thin\": no Novikov–Thorne flux in this \
                             spacetime ({why}); using the Shakura–Sunyaev shape \
                             F ∝ r⁻³(1 − √(r_in/r)) from r_in = {r_in:.4} instead (the \
                             bolometric channel is then F/F_max)"
                        )),
                    ),
                }
            }
        };
        let thin = ThinEmitter {
            r_in,
            r_out: d.outer,
            flux,
            temperature: d.temperature,
            brightness: d.brightness,
            law: Brightness::new(scene.effects.shift_law, d.temperature),
        };
        (thin, note)
    }

    /// Flux F(r) in units of its maximum (Page–Thorne from the spacetime's circular
    /// orbits; the Shakura–Sunyaev shape F ∝ r⁻³(1 − √(r_in/r)); 1 for the uniform
    /// disk, 0 inside r_in), and the emitted temperature T = T_peak (F/F_max)^¼.
    pub(super) fn flux_and_temperature(&self, r: f64) -> (f64, f64) {
        let f = match &self.flux {
            ThinFlux::PageThorne(d) => d.flux(r) / d.max_flux(),
            ThinFlux::ShakuraSunyaev => shakura_sunyaev_flux(r, self.r_in),
            ThinFlux::Uniform => {
                if r >= self.r_in {
                    1.0
                } else {
                    0.0
                }
            }
        };
        (f, self.temperature * f.max(0.0).powf(0.25))
    }

    /// Whether the flux is Page–Thorne's, with its physical scale (Page–Thorne units).
    pub fn page_thorne(&self) -> bool {
        matches!(self.flux, ThinFlux::PageThorne(_))
    }

    /// Bolometric flux F(r) in Page–Thorne units (Ṁ = M = 1), for the float channel; 0
    /// for the profiles without a physical scale.
    pub fn physical_flux(&self, r: f64) -> f64 {
        match &self.flux {
            ThinFlux::PageThorne(d) => d.flux(r),
            _ => 0.0,
        }
    }

    /// What the bolometric channel records at r, where the normalised flux is `f`: the
    /// intensity F/π of a Lambertian face in Page–Thorne units, or F/F_max for the
    /// Shakura–Sunyaev shape and the uniform disk (which have no physical scale).
    fn bolometric(&self, r: f64, f: f64) -> f64 {
        if self.page_thorne() {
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
        emitters_with(kind, inner, TemperatureProfile::NovikovThorne)
    }

    fn emitters_with(
        kind: SpacetimeKind,
        inner: InnerEdge,
        profile: TemperatureProfile,
    ) -> Emitters {
        let mut scene = Scene::default();
        scene.disk.temperature_profile = profile;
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

    /// `disk.temperature_profile` is the thin disk's too: uniform is T_peak at every
    /// radius from r_in (F = F_max, no physical scale), Shakura–Sunyaev the Newtonian
    /// shape even where Page–Thorne exists, and neither leaves a note.
    #[test]
    fn the_thin_disk_follows_its_temperature_profile() {
        let isco = || InnerEdge::Named("isco".into());
        let e = emitters_with(
            SpacetimeKind::Schwarzschild,
            isco(),
            TemperatureProfile::Uniform,
        );
        assert!(e.notes.is_empty(), "{:?}", e.notes);
        let thin = e.thin.as_ref().unwrap();
        assert!(!thin.page_thorne());
        for r in [6.0, 6.5, 9.0, 12.0, 39.9] {
            assert_eq!(thin.flux_and_temperature(r), (1.0, 8000.0), "r = {r}");
        }
        assert_eq!(thin.flux_and_temperature(5.99).0, 0.0);
        assert_eq!(thin.physical_flux(9.0), 0.0);
        assert_eq!(thin.flux_table(4), vec![[1.0, 1.0]; 5]);

        let e = emitters_with(
            SpacetimeKind::Schwarzschild,
            isco(),
            TemperatureProfile::ShakuraSunyaev,
        );
        assert!(e.notes.is_empty(), "{:?}", e.notes);
        let thin = e.thin.as_ref().unwrap();
        assert!(!thin.page_thorne());
        // Peak at 49 r_in/36; at 2 r_in the closed form of the fallback test above.
        assert!((thin.flux_and_temperature(6.0 * 49.0 / 36.0).0 - 1.0).abs() < 1e-14);
        let expected = (1.0 - 0.5f64.sqrt()) / 8.0 * 7.0 * (49.0f64 / 36.0).powi(3);
        let (f, t) = thin.flux_and_temperature(12.0);
        assert!((f - expected).abs() < 1e-14, "{f} vs {expected}");
        assert!((t - 8000.0 * expected.powf(0.25)).abs() < 1e-10);
        // Page–Thorne at 12 M is not that: the profile was honoured, not the default.
        let nt = schwarzschild_from_the_isco();
        let (f_nt, _) = nt.thin.as_ref().unwrap().flux_and_temperature(12.0);
        assert!((f_nt - f).abs() > 0.05, "{f_nt} vs {f}");
    }

    /// A uniform disk seen with two shifts: under the spectral law each point is the
    /// blackbody at gT, so the brightness ratio is Y(g₁T)/Y(g₂T) of the colour table,
    /// whatever the radius.
    #[test]
    fn a_uniform_thin_disk_is_the_blackbody_at_g_t_everywhere() {
        let mut scene = Scene::default();
        scene.spacetime.kind = SpacetimeKind::Schwarzschild;
        scene.disk.model = DiskModel::Thin;
        scene.disk.temperature = 6500.0;
        scene.disk.temperature_profile = TemperatureProfile::Uniform;
        let st = scene.build_spacetime().unwrap();
        let e = Emitters::new(&scene, &st).unwrap();
        let thin = e.thin.as_ref().unwrap();
        let luminance = |g: f64, r: f64| {
            let mut acc = Accumulated {
                transmittance: 1.0,
                ..Default::default()
            };
            thin.shade(&e, g, r, &mut acc);
            0.2126 * acc.rgb[0] + 0.7152 * acc.rgb[1] + 0.0722 * acc.rgb[2]
        };
        let y = |t: f64| e.table.ln_luminance_interp(t).exp();
        let expected = y(1.3 * 6500.0) / y(0.7 * 6500.0);
        for r in [7.0, 12.0, 20.0] {
            let ratio = luminance(1.3, r) / luminance(0.7, r);
            assert!(
                (ratio / expected - 1.0).abs() < 2e-3,
                "r = {r}: {ratio} vs {expected}"
            );
        }
    }

    /// A disk from the ISCO that ends inside it would be empty: refused, naming the key
    /// and the ISCO (a retrograde disk around a = 0.9 starts at 8.7174 M).
    #[test]
    fn a_disk_ending_inside_its_isco_is_refused() {
        for model in [DiskModel::Thin, DiskModel::Volume] {
            let mut scene = Scene::default();
            scene.disk.model = model;
            scene.disk.prograde = false;
            scene.disk.outer = 7.0;
            let st = scene.build_spacetime().unwrap();
            let why = Emitters::new(&scene, &st).err().expect("refused");
            assert!(
                why.starts_with("disk.outer = 7") && why.contains("8.7174"),
                "{why}"
            );
            scene.disk.outer = 9.0;
            assert!(Emitters::new(&scene, &st).is_ok());
        }
    }
}
