//! How a redshift factor g changes the light of a blackbody (`effects.*`).
//!
//! I_ν/ν³ is invariant along a ray, so a camera receiving light emitted by a blackbody
//! at T with shift g = ν_obs/ν_emit sees the specific intensity
//!   I_ν,obs(ν) = g³ I_ν,emit(ν/g) = g³ B_{ν/g}(T) = B_ν(gT)
//! (the last step because hν/(k T) at ν/g equals hν/(k gT), and the g³ turns the ν³ of
//! Planck's numerator back): the light is exactly that of a blackbody at gT. Its CIE XYZ
//! are those of the blackbody at gT, so colour and visible brightness change together;
//! the bolometric intensity ∫ I_ν dν goes as (gT)⁴, but the luminance Y(gT) does not —
//! for a 6500 K source seen at g = 1.289 and 0.578 the luminance ratio is 46.4, the g⁴
//! ratio 24.7; at 2500 K the luminances differ 13 000-fold.
//!
//! The renderer draws a blackbody at T seen with shift g as the unit-luminance colour of
//! T_c times a brightness factor of T_b, with T_c = gT (`effects.color_shift`) or T and
//! T_b = gT (`effects.beaming`) or T, so each switch can be turned off on its own. The
//! brightness factor relative to a reference temperature T_ref is Y(T_b)/Y(T_ref) under
//! the exact `spectral` law, and (T_b/T_ref)⁴ under the seed's `bolometric` law. Both
//! switches on with the spectral law is the exact XYZ of B_ν(gT), scaled by 1/Y(T_ref).

use color::BlackbodyTable;
use scene::ShiftLaw;

/// Visible brightness of blackbodies relative to one at a fixed reference temperature,
/// under a shift law; ln Y(T_ref) is computed once.
#[derive(Clone, Copy, Debug)]
pub struct Brightness {
    pub law: ShiftLaw,
    pub t_ref: f64,
    ln_y_ref: f64,
    table: &'static BlackbodyTable,
}

impl Brightness {
    pub fn new(law: ShiftLaw, t_ref: f64) -> Brightness {
        let table = BlackbodyTable::shared();
        Brightness {
            law,
            t_ref,
            ln_y_ref: table.ln_luminance_interp(t_ref),
            table,
        }
    }

    /// Brightness of a blackbody at `t` relative to one at `t_ref`: Y(t)/Y(t_ref)
    /// (spectral) or (t/t_ref)⁴ (bolometric). 0 for t ≤ 0.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if !(t > 0.0) {
            return 0.0;
        }
        match self.law {
            ShiftLaw::Spectral => (self.table.ln_luminance_interp(t) - self.ln_y_ref).exp(),
            ShiftLaw::Bolometric => (t / self.t_ref).powi(4),
        }
    }

    /// ln Y(T_ref), for another back end that evaluates [`Self::at`] itself.
    pub fn ln_y_ref(&self) -> f64 {
        self.ln_y_ref
    }
}

/// The change of brightness of a blackbody at `t` seen with shift `g` under `law`:
/// Y(gt)/Y(t) or g⁴ (1 for g = 1).
pub fn brightness_change(law: ShiftLaw, t: f64, g: f64) -> f64 {
    if g == 1.0 {
        return 1.0;
    }
    match law {
        ShiftLaw::Spectral => BlackbodyTable::shared().luminance_ratio(g * t, t),
        ShiftLaw::Bolometric => g.powi(4),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spectral_brightness_is_the_luminance_ratio_and_bolometric_the_fourth_power() {
        let s = Brightness::new(ShiftLaw::Spectral, 6500.0);
        let b = Brightness::new(ShiftLaw::Bolometric, 6500.0);
        assert!((s.at(6500.0) - 1.0).abs() < 1e-12);
        assert_eq!(b.at(13_000.0), 16.0);
        let exact = color::blackbody::luminance(3000.0) / color::blackbody::luminance(6500.0);
        assert!((s.at(3000.0) / exact - 1.0).abs() < 1e-4);
        assert_eq!(s.at(0.0), 0.0);
        assert_eq!(brightness_change(ShiftLaw::Bolometric, 5000.0, 2.0), 16.0);
        let ratio = brightness_change(ShiftLaw::Spectral, 5000.0, 2.0);
        let exact = color::blackbody::luminance(10_000.0) / color::blackbody::luminance(5000.0);
        assert!((ratio / exact - 1.0).abs() < 1e-4);
    }
}
