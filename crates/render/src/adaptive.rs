//! Adaptive anti-aliasing: which pixels of a first pass get more samples.
//!
//! At one sample per pixel a black-hole picture aliases where the light changes within a
//! pixel: the shadow's edge, the photon ring (thinner than a pixel at any practical
//! size), the disk's edges and stars. Those are exactly the pixels whose neighbourhood
//! differs, so after the first pass ([`crate::Renderer`] with `image.spp` samples) a
//! pixel is refined when
//!
//! - its own samples, or it and one of its 8 neighbours, met different fates (horizon,
//!   escaped, absorbed, …): the shadow's edge even where both sides are black, since a
//!   star or the ring may lie in between; or
//! - one channel of its displayed value (exposure, tone map and the sRGB transfer of
//!   `post` applied: what a person sees, so dark noise is not refined for nothing and a
//!   bright ring is) differs from a neighbour's by more than `image.adaptive_threshold`.
//!
//! A refined pixel is rendered again with `image.max_spp` jittered strata (the first
//! pass's samples are not reused: the n² strata then cover the pixel evenly), and its
//! value is their mean. Both back ends apply the same rule to the same first pass.

use scene::{Scene, ToneMapKind};
use spacetime::{Fate, FateKind};

/// The refinement of one picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refinement {
    /// Strata per side of a refined pixel (max_spp rounded up to n²).
    pub strata: u32,
    /// Largest displayed-value difference left unrefined.
    pub threshold: f64,
    /// Exposure in stops and tone map of the display the threshold refers to.
    pub exposure: f64,
    pub tone_map: ToneMapKind,
}

impl Refinement {
    /// The scene's refinement: `None` when `image.adaptive` is off or `max_spp` gives no
    /// more strata than the first pass (`spp` rounded up to n²) has.
    pub fn of(scene: &Scene) -> Option<Refinement> {
        let im = &scene.image;
        let strata = strata_of(im.max_spp);
        (im.adaptive && strata > strata_of(im.spp)).then_some(Refinement {
            strata,
            threshold: im.adaptive_threshold,
            exposure: scene.post.exposure,
            tone_map: scene.post.tone_map,
        })
    }

    /// Samples of a refined pixel.
    pub fn spp(&self) -> u32 {
        self.strata * self.strata
    }

    /// The displayed value of a linear colour, 0..1 per channel, as `display::srgb8_into`
    /// shows it (before its dither and bloom, which spread over many pixels).
    pub fn displayed(&self, c: [f32; 3]) -> [f32; 3] {
        let m = self.exposure.exp2();
        let exposed = [c[0] as f64 * m, c[1] as f64 * m, c[2] as f64 * m];
        crate::display::displayed(exposed, crate::display::tone_curve(self.tone_map))
            .map(|v| v as f32)
    }

    /// Which pixels of a first pass (`rgb`, `fates` as [`fate_bit`] sets, row-major
    /// `width × height`) get refined.
    pub fn mask(&self, rgb: &[[f32; 3]], fates: &[u8], width: usize, height: usize) -> Vec<bool> {
        let shown: Vec<[f32; 3]> = rgb.iter().map(|&c| self.displayed(c)).collect();
        let t = self.threshold as f32;
        let differs = |i: usize, j: usize| {
            fates[j] != fates[i] || (0..3).any(|k| (shown[i][k] - shown[j][k]).abs() > t)
        };
        (0..width * height)
            .map(|i| {
                let (x, y) = (i % width, i / width);
                // Several fates among the pixel's own samples, or a neighbour unlike it.
                fates[i].count_ones() > 1
                    || (y.saturating_sub(1)..(y + 2).min(height)).any(|ny| {
                        (x.saturating_sub(1)..(x + 2).min(width))
                            .any(|nx| (nx, ny) != (x, y) && differs(i, ny * width + nx))
                    })
            })
            .collect()
    }
}

/// Strata per pixel side of `spp` samples (rounded up to n²).
pub fn strata_of(spp: u32) -> u32 {
    (spp as f64).sqrt().ceil() as u32
}

/// The bit of an escape into the second universe (the other sky, through a wormhole or
/// a Kerr–Newman ring): the first after the kinds' bits, so that the edge between the
/// two skies is refined like any edge between fates.
pub const SECOND_UNIVERSE_BIT: u32 = FateKind::COUNT as u32;
const _: () = assert!(SECOND_UNIVERSE_BIT < u8::BITS, "a pixel's fates are a u8");

/// One bit per fate, so that a pixel's samples' fates form a set (`u8`): bit
/// `FateKind::code`, or [`SECOND_UNIVERSE_BIT`].
pub fn fate_bit(fate: &Fate) -> u8 {
    1 << match fate {
        Fate::Escaped { universe, .. } if *universe < 0 => SECOND_UNIVERSE_BIT,
        _ => fate.kind().code() as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refinement() -> Refinement {
        Refinement {
            strata: 4,
            threshold: 0.04,
            exposure: 0.0,
            tone_map: ToneMapKind::None,
        }
    }

    /// The sets are stored in checkpoints (a u32 per pixel) and carried by the GPU's
    /// film_rgb.w: each fate keeps its bit.
    #[test]
    fn fate_bits_are_the_stored_ones() {
        let escaped = |universe| Fate::Escaped {
            direction: [0.0, 0.0, 1.0],
            universe,
        };
        let bits = [
            (Fate::Horizon, 1),
            (escaped(1), 2),
            (Fate::Singularity, 4),
            (Fate::MaxSteps, 8),
            (Fate::Absorbed, 16),
            (Fate::Error(String::new()), 32),
            (Fate::Trapped, 64),
            (escaped(-1), 128),
        ];
        for (fate, bit) in bits {
            assert_eq!(fate_bit(&fate), bit, "{fate:?}");
        }
    }

    #[test]
    fn a_fate_edge_is_refined_on_both_sides_and_nowhere_else() {
        // 6 × 3, fates change between columns 2 and 3; colours all equal.
        let (w, h) = (6, 3);
        let rgb = vec![[0.0; 3]; w * h];
        let fates: Vec<u8> = (0..w * h).map(|i| if i % w < 3 { 1 } else { 2 }).collect();
        let m = refinement().mask(&rgb, &fates, w, h);
        for y in 0..h {
            for x in 0..w {
                assert_eq!(m[y * w + x], x == 2 || x == 3, "({x}, {y})");
            }
        }
    }

    #[test]
    fn a_bright_pixel_refines_its_neighbourhood_above_the_threshold_only() {
        let (w, h) = (5, 5);
        let mut rgb = vec![[0.0f32; 3]; w * h];
        let fates = vec![2u8; w * h];
        // 0.5 linear is 0.735 displayed: far above 0.04.
        rgb[2 * w + 2] = [0.5; 3];
        let m = refinement().mask(&rgb, &fates, w, h);
        let count = m.iter().filter(|b| **b).count();
        assert_eq!(count, 9, "the pixel and its 8 neighbours");
        assert!(!m[0] && m[w + 1] && m[3 * w + 3]);
        // A step of 0.03 displayed stays below the threshold.
        let small = refinement().displayed([0.0; 3])[0] + 0.03;
        let lin = color::srgb::decode(small as f64) as f32;
        rgb[2 * w + 2] = [lin; 3];
        assert!(refinement().mask(&rgb, &fates, w, h).iter().all(|b| !b));
    }

    #[test]
    fn mixed_fates_within_a_pixel_refine_it() {
        let (w, h) = (3, 1);
        let fates = vec![2u8, 3, 2];
        let m = refinement().mask(&[[0.0; 3]; 3], &fates, w, h);
        assert_eq!(m, vec![true, true, true]);
        let fates = vec![2u8, 2, 2];
        let m = refinement().mask(&[[0.0; 3]; 3], &fates, w, h);
        assert_eq!(m, vec![false; 3]);
        // Every pixel mixed (horizon and sky, bits 0 and 1): all refined.
        let fates = vec![3u8, 3, 3];
        let m = refinement().mask(&[[0.0; 3]; 3], &fates, w, h);
        assert_eq!(m, vec![true; 3]);
    }
}
