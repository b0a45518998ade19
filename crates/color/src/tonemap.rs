//! Tone mapping: scene-referred linear RGB (HDR) × exposure → display-referred linear
//! RGB in [0, 1]. Apply [`crate::srgb::encode`] afterwards, never before.

use crate::srgb::{clip_to_unit_cube, luminance};

/// A tone curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum ToneMap {
    /// ACES filmic, Krzysztof Narkowicz's 2015 fit ("ACES Filmic Tone Mapping Curve",
    /// knarkowicz.wordpress.com, 2016-01-06) to the ACES ODT(RRT(x)) luminance response
    /// (Rec. 709 D65 ODT with the 2.4 gamma removed; max fit error 0.0138), applied per
    /// channel:
    ///
    /// f(x) = clamp(x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), 0, 1)
    ///
    /// The fit's data was pre-exposed so that 1 maps to ≈ 0.8; for the original ACES
    /// curve multiply `exposure` by 0.6 (Narkowicz). Being a per-channel luminance-only
    /// fit it over-saturates bright colours compared with the full RRT (his caveat;
    /// Stephen Hill's RRT+ODT fit with the AP1 matrices is the more faithful option).
    /// f reaches 1 (then clamped) at x ≈ 7.24, as its rational part tends to 2.51/2.43 > 1.
    /// Negative inputs are clamped to 0 (clip out-of-gamut colours first with
    /// [`crate::srgb::clip_to_gamut`] to keep their hue).
    #[default]
    Aces,
    /// Reinhard et al. 2002 ("Photographic Tone Reproduction for Digital Images"),
    /// global operator on luminance: L' = L / (1 + L) with L the Rec. 709 luminance,
    /// colour scaled by L'/L so hue and saturation are preserved; channels that would
    /// exceed 1 are brought in by desaturating at constant L'
    /// ([`crate::srgb::clip_to_unit_cube`]).
    Reinhard,
    /// No curve: clamp each channel to [0, 1].
    None,
}

/// Narkowicz (2015) ACES filmic fit, scalar, clamped to [0, 1]. See [`ToneMap::Aces`].
#[inline]
pub fn aces_narkowicz(x: f64) -> f64 {
    const A: f64 = 2.51;
    const B: f64 = 0.03;
    const C: f64 = 2.43;
    const D: f64 = 0.59;
    const E: f64 = 0.14;
    let x = if x > 0.0 { x } else { 0.0 }; // also maps NaN to 0
    if x == f64::INFINITY {
        return 1.0;
    }
    (x * (A * x + B) / (x * (C * x + D) + E)).clamp(0.0, 1.0)
}

/// Reinhard's simple curve L / (1 + L) (0 for L ≤ 0 or NaN, 1 for +∞).
#[inline]
pub fn reinhard(l: f64) -> f64 {
    if l.is_nan() || l <= 0.0 {
        0.0
    } else if l == f64::INFINITY {
        1.0
    } else {
        l / (1.0 + l)
    }
}

impl ToneMap {
    /// All variants, for UIs.
    pub const ALL: [ToneMap; 3] = [ToneMap::Aces, ToneMap::Reinhard, ToneMap::None];

    /// Lower-case name ("aces", "reinhard", "none").
    pub fn name(self) -> &'static str {
        match self {
            ToneMap::Aces => "aces",
            ToneMap::Reinhard => "reinhard",
            ToneMap::None => "none",
        }
    }

    /// Inverse of [`Self::name`] (case-insensitive).
    pub fn from_name(s: &str) -> Option<ToneMap> {
        Self::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(s))
    }

    /// The curve on a grey (achromatic) value x: the output channel value for input
    /// (x, x, x) at exposure 1.
    pub fn curve(self, x: f64) -> f64 {
        self.apply([x; 3], 1.0)[0]
    }

    /// Tone-map scene-referred linear RGB: `rgb * exposure` (a linear multiplier; use
    /// `2f64.powf(ev)` for stops) → display-referred linear RGB, every channel in
    /// [0, 1]; 0 ↦ 0. Non-finite or negative channel values are treated as 0 (ACES,
    /// None) or through the luminance (Reinhard).
    pub fn apply(self, rgb: [f64; 3], exposure: f64) -> [f64; 3] {
        let v = rgb.map(|c| c * exposure);
        match self {
            ToneMap::Aces => v.map(aces_narkowicz),
            ToneMap::None => v.map(|c| if c > 0.0 { c.min(1.0) } else { 0.0 }),
            ToneMap::Reinhard => {
                let l = luminance(v);
                if l.is_nan() || l <= 0.0 {
                    return [0.0; 3];
                }
                if !l.is_finite() {
                    return [1.0; 3];
                }
                let k = reinhard(l) / l;
                clip_to_unit_cube(v.map(|c| c * k))
            }
        }
    }
}

impl std::fmt::Display for ToneMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_maps_to_zero() {
        for t in ToneMap::ALL {
            assert_eq!(t.apply([0.0; 3], 1.0), [0.0; 3], "{t}");
            assert_eq!(t.apply([5.0, 1.0, 0.2], 0.0), [0.0; 3], "{t}");
        }
    }

    #[test]
    fn monotonic_and_bounded_on_grey() {
        for t in ToneMap::ALL {
            let mut prev = 0.0;
            for i in 1..=20_000 {
                let x = 1e-4 * 1.001f64.powi(i);
                let y = t.curve(x);
                assert!(y >= prev, "{t} not monotonic at {x}: {y} < {prev}");
                assert!((0.0..=1.0).contains(&y), "{t}({x}) = {y}");
                prev = y;
            }
        }
    }

    #[test]
    fn large_values_approach_one_from_below() {
        for t in ToneMap::ALL {
            for &x in &[1e3, 1e6, 1e12, f64::INFINITY] {
                let y = t.curve(x);
                assert!(y <= 1.0 && y > 0.998, "{t}({x}) = {y}");
            }
        }
        // Reinhard approaches 1 strictly from below.
        assert!(ToneMap::Reinhard.curve(1e6) < 1.0);
        // ACES per-channel is monotonic in each channel.
        let mut prev = 0.0;
        for i in 0..2000 {
            let x = i as f64 * 0.01;
            let y = aces_narkowicz(x);
            assert!(y >= prev);
            prev = y;
        }
    }

    #[test]
    fn reinhard_half_at_one_and_preserves_hue() {
        assert!((ToneMap::Reinhard.curve(1.0) - 0.5).abs() < 1e-15);
        let rgb = [0.8, 0.5, 0.3];
        let l = luminance(rgb);
        let out = ToneMap::Reinhard.apply(rgb, 2.0);
        assert!((luminance(out) - 2.0 * l / (1.0 + 2.0 * l)).abs() < 1e-14);
        for k in 0..3 {
            assert!((out[k] / out[0] - rgb[k] / rgb[0]).abs() < 1e-14);
        }
        // A saturated colour whose scaled channel would exceed 1 stays in [0, 1]
        // with the Reinhard luminance.
        let blue = ToneMap::Reinhard.apply([0.0, 0.0, 50.0], 1.0);
        assert!(blue.iter().all(|&c| (0.0..=1.0).contains(&c)), "{blue:?}");
        let l = 0.0722 * 50.0;
        assert!((luminance(blue) - l / (1.0 + l)).abs() < 1e-12);
    }

    #[test]
    fn aces_reference_points() {
        // f(1) = 2.54 / 3.16, f(0.18) (mid grey) ≈ 0.2670
        assert!((aces_narkowicz(1.0) - 2.54 / 3.16).abs() < 1e-15);
        let g = aces_narkowicz(0.18);
        assert!(
            (g - 0.18 * (2.51 * 0.18 + 0.03) / (0.18 * (2.43 * 0.18 + 0.59) + 0.14)).abs() < 1e-15
        );
        assert!(aces_narkowicz(f64::NAN) == 0.0 && aces_narkowicz(-1.0) == 0.0);
        // Saturates (clamps to 1) from x ≈ 7.2417 on.
        assert!(aces_narkowicz(7.24) < 1.0 && aces_narkowicz(7.25) == 1.0);
    }

    #[test]
    fn none_clamps_and_exposure_scales() {
        assert_eq!(
            ToneMap::None.apply([0.25, 2.0, -1.0], 1.0),
            [0.25, 1.0, 0.0]
        );
        assert_eq!(ToneMap::None.apply([0.25, 0.1, 0.0], 2.0), [0.5, 0.2, 0.0]);
        assert_eq!(ToneMap::from_name("ACES"), Some(ToneMap::Aces));
        assert_eq!(ToneMap::from_name("bogus"), None);
    }
}
