//! CIE XYZ ↔ linear sRGB (Rec. 709 primaries, D65 white), the sRGB transfer curve,
//! luminance and gamut clipping.
//!
//! All functions except [`encode`], [`encode_rgb`] and [`to_srgb8`] work on *linear*
//! values.

/// XYZ → linear sRGB (D65), IEC 61966-2-1 as given by Lindbloom (the matrix in
/// `shared/reference/physics-values.md`). `rgb = M · xyz`.
pub const XYZ_TO_LINEAR_SRGB: [[f64; 3]; 3] = [
    [3.2404542, -1.5371385, -0.4985314],
    [-0.9692660, 1.8760108, 0.0415560],
    [0.0556434, -0.2040259, 1.0572252],
];

/// Linear sRGB → XYZ: the exact inverse of [`XYZ_TO_LINEAR_SRGB`], computed at compile
/// time (≈ [[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750],
/// [0.0193339, 0.1191920, 0.9503041]]).
pub const LINEAR_SRGB_TO_XYZ: [[f64; 3]; 3] = invert3(&XYZ_TO_LINEAR_SRGB);

/// Rec. 709 / sRGB luminance weights (Y of linear sRGB): Y = 0.2126 R + 0.7152 G +
/// 0.0722 B. They sum to exactly 1, so the white of luminance Y is (Y, Y, Y). (The Y row
/// of [`LINEAR_SRGB_TO_XYZ`] agrees with them to 1e-4.)
pub const LUMA_REC709: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// D65 white point chromaticity (x, y) (sRGB's value, 4 decimals).
pub const D65_XY: [f64; 2] = [0.3127, 0.3290];

const fn invert3(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let d = 1.0 / det;
    [
        [
            c00 * d,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * d,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * d,
        ],
        [
            c01 * d,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * d,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * d,
        ],
        [
            c02 * d,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * d,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * d,
        ],
    ]
}

#[inline]
fn mul3(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// CIE XYZ → linear sRGB (D65): `XYZ_TO_LINEAR_SRGB · xyz`. Out-of-gamut colours give
/// negative components, which are kept (see [`clip_to_gamut`]).
#[inline]
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    mul3(&XYZ_TO_LINEAR_SRGB, xyz)
}

/// Linear sRGB → CIE XYZ: `LINEAR_SRGB_TO_XYZ · rgb`.
#[inline]
pub fn linear_srgb_to_xyz(rgb: [f64; 3]) -> [f64; 3] {
    mul3(&LINEAR_SRGB_TO_XYZ, rgb)
}

/// Chromaticity (x, y) = (X, Y) / (X + Y + Z). Returns the D65 white for X+Y+Z = 0
/// (black has no chromaticity; white is the neutral choice).
#[inline]
pub fn xyz_to_xy(xyz: [f64; 3]) -> [f64; 2] {
    let s = xyz[0] + xyz[1] + xyz[2];
    if s == 0.0 || !s.is_finite() {
        return D65_XY;
    }
    [xyz[0] / s, xyz[1] / s]
}

/// XYZ of chromaticity (x, y) with luminance `big_y`: (x Y / y, Y, (1 − x − y) Y / y).
#[inline]
pub fn xy_to_xyz(xy: [f64; 2], big_y: f64) -> [f64; 3] {
    let [x, y] = xy;
    if y == 0.0 {
        return [0.0; 3];
    }
    [x * big_y / y, big_y, (1.0 - x - y) * big_y / y]
}

/// Luminance of linear sRGB with the Rec. 709 weights [`LUMA_REC709`].
#[inline]
pub fn luminance(rgb: [f64; 3]) -> f64 {
    LUMA_REC709[0] * rgb[0] + LUMA_REC709[1] * rgb[1] + LUMA_REC709[2] * rgb[2]
}

/// sRGB transfer function (IEC 61966-2-1), linear → encoded:
/// 12.92 u for u ≤ 0.0031308, else 1.055 u^(1/2.4) − 0.055.
///
/// This is the **last** step before quantising; inputs are not clamped (negative u
/// stays on the linear segment; u > 1 gives > 1).
#[inline]
pub fn encode(u: f64) -> f64 {
    if u <= 0.003_130_8 {
        12.92 * u
    } else {
        1.055 * u.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse sRGB transfer function, encoded → linear:
/// v / 12.92 for v ≤ 0.04045, else ((v + 0.055) / 1.055)^2.4.
#[inline]
pub fn decode(v: f64) -> f64 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// [`encode`] per channel.
#[inline]
pub fn encode_rgb(rgb: [f64; 3]) -> [f64; 3] {
    rgb.map(encode)
}

/// [`decode`] per channel.
#[inline]
pub fn decode_rgb(rgb: [f64; 3]) -> [f64; 3] {
    rgb.map(decode)
}

/// Display-referred linear RGB in [0, 1] → 8-bit sRGB: clamp each channel to [0, 1]
/// (NaN → 0), [`encode`], round to nearest.
#[inline]
pub fn to_srgb8(rgb: [f64; 3]) -> [u8; 3] {
    rgb.map(|c| {
        let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
        (encode(c) * 255.0).round() as u8
    })
}

/// Bring a linear sRGB colour into the gamut (no negative component) by desaturating it
/// towards the white of the **same luminance**, (Y, Y, Y) with Y = [`luminance`]`(rgb)`,
/// rather than clamping channels independently (which shifts hue and raises luminance):
///
/// rgb' = Y + s (rgb − Y),  s = largest value in [0, 1] with min(rgb') ≥ 0.
///
/// Luminance and hue angle (the direction from white) are preserved; colours already
/// in gamut are returned unchanged; Y ≤ 0 (or NaN) gives black. There is no upper
/// bound: HDR values above 1 are left alone (tone mapping handles those).
pub fn clip_to_gamut(rgb: [f64; 3]) -> [f64; 3] {
    let y = luminance(rgb);
    if y.is_nan() || y <= 0.0 {
        return [0.0; 3];
    }
    let mut s = 1.0f64;
    for &c in &rgb {
        if c < 0.0 {
            // y + s (c − y) ≥ 0  ⇔  s ≤ y / (y − c)
            s = s.min(y / (y - c));
        }
    }
    if s >= 1.0 {
        return rgb;
    }
    rgb.map(|c| (y + s * (c - y)).max(0.0))
}

/// Like [`clip_to_gamut`] but also enforces the upper bound 1 of a display: desaturate
/// towards (Y, Y, Y) until every channel is in [0, 1]. Y ≥ 1 gives (1, 1, 1); Y ≤ 0 gives
/// black. Used by the Reinhard tone curve (`tonemap`), whose luminance curve keeps
/// Y < 1 but can push saturated channels above 1.
pub fn clip_to_unit_cube(rgb: [f64; 3]) -> [f64; 3] {
    let y = luminance(rgb);
    if y.is_nan() || y <= 0.0 {
        return [0.0; 3];
    }
    if y >= 1.0 {
        return [1.0; 3];
    }
    let mut s = 1.0f64;
    for &c in &rgb {
        if c < 0.0 {
            s = s.min(y / (y - c));
        } else if c > 1.0 {
            // y + s (c − y) ≤ 1  ⇔  s ≤ (1 − y) / (c − y)
            s = s.min((1.0 - y) / (c - y));
        }
    }
    if s >= 1.0 {
        return rgb;
    }
    rgb.map(|c| (y + s * (c - y)).clamp(0.0, 1.0))
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn transfer_reference_values() {
        assert!(close(encode(0.5), 0.735357, 5e-7), "{}", encode(0.5));
        assert!(close(encode(0.18), 0.461356, 5e-7), "{}", encode(0.18));
        assert_eq!(encode(0.0), 0.0);
        assert!(close(encode(1.0), 1.0, 1e-15));
        assert!(close(encode(0.002), 0.02584, 1e-12));
    }

    #[test]
    fn transfer_round_trip_and_monotonic() {
        let mut prev = -1.0;
        for i in 0..=10_000 {
            let u = i as f64 / 10_000.0;
            let v = encode(u);
            assert!(v > prev);
            prev = v;
            assert!(close(decode(v), u, 1e-12), "u = {u}");
        }
        // The two segments of the encode curve meet (continuity at the break).
        assert!(close(
            12.92 * 0.0031308,
            1.055 * 0.0031308f64.powf(1.0 / 2.4) - 0.055,
            1e-7
        ));
    }

    #[test]
    fn matrices_are_inverse() {
        for i in 0..3 {
            for j in 0..3 {
                let mut s = 0.0;
                for k in 0..3 {
                    s += XYZ_TO_LINEAR_SRGB[i][k] * LINEAR_SRGB_TO_XYZ[k][j];
                }
                assert!(close(s, (i == j) as u8 as f64, 1e-14), "({i},{j}) = {s}");
            }
        }
        let known = [
            [0.4124564, 0.3575761, 0.1804375],
            [0.2126729, 0.7151522, 0.0721750],
            [0.0193339, 0.1191920, 0.9503041],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!(close(LINEAR_SRGB_TO_XYZ[i][j], known[i][j], 2e-7));
            }
        }
        let xyz = [0.3, 0.5, 0.9];
        let back = linear_srgb_to_xyz(xyz_to_linear_srgb(xyz));
        for k in 0..3 {
            assert!(close(back[k], xyz[k], 1e-14));
        }
    }

    #[test]
    fn white_maps_to_d65() {
        let xyz = linear_srgb_to_xyz([1.0, 1.0, 1.0]);
        let xy = xyz_to_xy(xyz);
        assert!(
            close(xy[0], D65_XY[0], 1e-4) && close(xy[1], D65_XY[1], 1e-4),
            "{xy:?}"
        );
        assert!(close(xyz[1], 1.0, 1e-6));
        let rgb = xyz_to_linear_srgb(xy_to_xyz(D65_XY, 1.0));
        for c in rgb {
            assert!(close(c, 1.0, 5e-4), "{rgb:?}");
        }
        assert!(close(luminance([1.0, 1.0, 1.0]), 1.0, 1e-15));
        for k in 0..3 {
            assert!(close(LUMA_REC709[k], LINEAR_SRGB_TO_XYZ[1][k], 1e-4));
        }
    }

    #[test]
    fn chromaticity_round_trip() {
        let xyz = [0.2, 0.3, 0.4];
        let back = xy_to_xyz(xyz_to_xy(xyz), xyz[1]);
        for k in 0..3 {
            assert!(close(back[k], xyz[k], 1e-15));
        }
        assert_eq!(xyz_to_xy([0.0; 3]), D65_XY);
    }

    #[test]
    fn clip_to_gamut_desaturates_at_equal_luminance() {
        let inside = [0.2, 0.5, 0.1];
        assert_eq!(clip_to_gamut(inside), inside);
        let out = [1.2, 0.3, -0.1];
        let c = clip_to_gamut(out);
        assert!(c.iter().all(|&v| v >= 0.0));
        assert!(c.iter().any(|&v| v == 0.0 || v.abs() < 1e-15));
        assert!(close(luminance(c), luminance(out), 1e-14));
        // Same direction from white: (c − Y) ∥ (out − Y) with a positive factor.
        let y = luminance(out);
        let s = (c[0] - y) / (out[0] - y);
        assert!(s > 0.0 && s < 1.0);
        for k in 0..3 {
            assert!(close(c[k] - y, s * (out[k] - y), 1e-14));
        }
        assert_eq!(clip_to_gamut([-1.0, -1.0, 0.5]), [0.0; 3]);
        assert_eq!(clip_to_gamut([f64::NAN, 0.0, 0.0]), [0.0; 3]);
    }

    #[test]
    fn clip_to_unit_cube_bounds() {
        let c = clip_to_unit_cube([0.0, 0.0, 5.0]); // Y = 0.361
        assert!(c.iter().all(|&v| (0.0..=1.0).contains(&v)), "{c:?}");
        assert!(close(luminance(c), 0.361, 1e-12));
        assert_eq!(clip_to_unit_cube([3.0, 3.0, 3.0]), [1.0; 3]);
        assert_eq!(clip_to_unit_cube([0.2, 0.3, 0.4]), [0.2, 0.3, 0.4]);
    }

    #[test]
    fn srgb8() {
        assert_eq!(to_srgb8([0.0, 1.0, 2.0]), [0, 255, 255]);
        assert_eq!(to_srgb8([0.5, f64::NAN, -1.0]), [188, 0, 0]);
        assert_eq!(to_srgb8([0.215_860_5, 0.0, 0.0])[0], 128);
    }
}
