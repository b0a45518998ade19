//! What a film's colour looks like on a screen: the tone curve of `post.tone_map`, then
//! the sRGB transfer (IEC 61966-2-1), 0..1 per channel ([`displayed`]), and its 8-bit
//! encoding with the triangular-PDF dither every PNG is written with ([`srgb8_into`]).
//! Adaptive sampling measures its threshold in these displayed values, so this module
//! depends on nothing of the renderer (only `scene`'s tone-map key and `color`).

use scene::ToneMapKind;

/// Tone maps and encodes to 8-bit sRGB with triangular-PDF dither (deterministic).
pub fn to_srgb8(img: &[[f32; 3]], tone: ToneMapKind) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.len() * 3);
    srgb8_into(img, 0, tone, &mut out);
    out
}

/// The tone curve of `post.tone_map`.
pub fn tone_curve(tone: ToneMapKind) -> color::ToneMap {
    match tone {
        ToneMapKind::Aces => color::ToneMap::Aces,
        ToneMapKind::Reinhard => color::ToneMap::Reinhard,
        ToneMapKind::None => color::ToneMap::None,
    }
}

/// A linear colour (after exposure) as displayed, 0..1 per channel: the tone curve, then
/// the sRGB transfer; what [`srgb8_into`] quantises to 8 bits with its dither.
pub fn displayed(px: [f64; 3], curve: color::ToneMap) -> [f64; 3] {
    curve
        .apply(px, 1.0)
        .map(|v| color::srgb::encode(v.clamp(0.0, 1.0)))
}

/// [`to_srgb8`] of pixels `first..first + img.len()` of an image, appended to `out`
/// (the dither depends on the pixel's index, so a row encoded alone equals the same row
/// of the whole image).
pub fn srgb8_into(img: &[[f32; 3]], first: usize, tone: ToneMapKind, out: &mut Vec<u8>) {
    let curve = tone_curve(tone);
    for (i, px) in (first..).zip(img) {
        let px = [px[0] as f64, px[1] as f64, px[2] as f64];
        for (c, v) in displayed(px, curve).iter().enumerate() {
            let e = v * 255.0;
            let h = (i as u32)
                .wrapping_mul(3)
                .wrapping_add(c as u32)
                .wrapping_mul(0x9e37_79b9);
            let h = h ^ (h >> 15);
            let (a, b) = ((h & 0xffff) as f64 / 65536.0, (h >> 16) as f64 / 65536.0);
            let dither = a - b; // triangular on (−1, 1): removes banding in dark gradients
            out.push((e + 0.5 + 0.5 * dither).floor().clamp(0.0, 255.0) as u8);
        }
    }
}
