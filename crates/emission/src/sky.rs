//! Skies: what a ray that escapes to infinity sees, by the direction it came from.
//!
//! - `black`: nothing (the original renderer's choice).
//! - `uniform`: radiance 1 in every direction (white), for measuring the shadow.
//! - `stars`: a procedural star field. The sphere is divided into the cells of a cube map;
//!   each cell holds at most one star at a hashed position, with a hashed brightness
//!   (power law, more faint stars than bright ones) and a blackbody colour. A star is
//!   point-like: its image is a Gaussian of angular radius `star_size` on the sky, so
//!   lensing stretches it into arcs and Einstein rings just as it would a real point.
//! - `image`: an equirectangular map (longitude = azimuth φ across, latitude down),
//!   bilinearly interpolated, in linear light.
//!
//! The sky is at rest at infinity. A camera that measures the photon energy k·u where a
//! static observer at infinity measures E = k_t sees it shifted by g = k·u / k_t: the
//! Doppler shift of its motion and the gravitational shift of its depth in the well
//! together (a static camera at r sees g = (−g_tt)^{−1/2}, 1.0010 at 1000 M). With
//! I_ν/ν³ invariant ([`Sky::radiance_shifted`]): a star, a blackbody at T, is seen as a
//! blackbody at gT, its intensity × Y(gT)/Y(T) in visible light (× g⁴ under the
//! bolometric shift law; see [`crate::shift`]). Its image, a Gaussian of fixed size on
//! the sky at infinity, shrinks by the aberration, 1/g per axis, so its bolometric flux
//! goes as g², as it should for a point source. Image and uniform skies carry no
//! spectrum; they are treated as grey bodies of a 6500 K colour: each pixel's linear RGB
//! is multiplied by the ratio of the unit-luminance blackbody colours at 6500 g K and
//! 6500 K (bluer ahead, redder behind) and by Y(6500 g K)/Y(6500 K) (or g⁴).

use crate::shift::brightness_change;
use scene::{ShiftLaw, SkyKind, SkyLayer};

/// One sky, ready to sample.
#[derive(Clone, Debug)]
pub enum Sky {
    Black,
    Uniform(f64),
    Stars(StarField),
    Image(SkyImage),
}

/// Procedural stars.
#[derive(Clone, Debug)]
pub struct StarField {
    cells: u32,
    probability: f64,
    sigma: f64,
    seed: u32,
    brightness: f64,
    table: &'static color::BlackbodyTable,
}

/// An equirectangular image in linear sRGB.
#[derive(Clone, Debug)]
pub struct SkyImage {
    width: usize,
    height: usize,
    pixels: Vec<[f32; 3]>,
    brightness: f64,
}

fn hash(mut x: u32) -> u32 {
    // A 32-bit integer hash (the "lowbias32" finaliser), cheap and well mixed.
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

fn unit(h: u32) -> f64 {
    (h >> 8) as f64 / (1u32 << 24) as f64
}

/// Cube-map face and (u, v) ∈ [−1, 1]² of a unit direction.
fn cube_coords(d: [f64; 3]) -> (u32, f64, f64) {
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    if ax >= ay && ax >= az {
        (if d[0] > 0.0 { 0 } else { 1 }, d[1] / ax, d[2] / ax)
    } else if ay >= az {
        (if d[1] > 0.0 { 2 } else { 3 }, d[0] / ay, d[2] / ay)
    } else {
        (if d[2] > 0.0 { 4 } else { 5 }, d[0] / az, d[1] / az)
    }
}

fn cube_direction(face: u32, u: f64, v: f64) -> [f64; 3] {
    let d = match face {
        0 => [1.0, u, v],
        1 => [-1.0, u, v],
        2 => [u, 1.0, v],
        3 => [u, -1.0, v],
        4 => [u, v, 1.0],
        _ => [u, v, -1.0],
    };
    spacetime::linalg::normalize3(&d)
}

impl StarField {
    fn new(layer: &SkyLayer) -> StarField {
        // Cells small enough that each holds at most one star on average half the time.
        let sigma = layer.star_size.to_radians();
        let sphere_deg2 = 41_252.96;
        let per_cell = 0.5_f64;
        let cells_total = (sphere_deg2 * layer.star_density / per_cell).max(6.0);
        let cells = ((cells_total / 6.0).sqrt().ceil() as u32).clamp(1, 4096);
        let cell_deg2 = sphere_deg2 / (6.0 * (cells as f64).powi(2));
        StarField {
            cells,
            probability: (layer.star_density * cell_deg2).min(1.0),
            sigma,
            seed: layer.seed,
            brightness: layer.brightness,
            table: color::BlackbodyTable::shared(),
        }
    }

    /// The stars' radiance towards `d`, colour temperatures × `g_color`, intensity × the
    /// brightness change of each star's blackbody seen with `g_bright` under `law`.
    fn sample(&self, d: [f64; 3], g_color: f64, g_bright: f64, law: ShiftLaw) -> [f64; 3] {
        let (face, u, v) = cube_coords(d);
        let n = self.cells as f64;
        let ci = (((u + 1.0) * 0.5 * n).floor() as i64).clamp(0, self.cells as i64 - 1);
        let cj = (((v + 1.0) * 0.5 * n).floor() as i64).clamp(0, self.cells as i64 - 1);
        let mut out = [0.0; 3];
        let inv_two_sigma2 = 0.5 / (self.sigma * self.sigma);
        // The star of this cell and of its neighbours (a star's glow can cross a cell edge).
        for dj in -1..=1 {
            for di in -1..=1 {
                let (i, j) = (ci + di, cj + dj);
                if i < 0 || j < 0 || i >= self.cells as i64 || j >= self.cells as i64 {
                    continue;
                }
                let id = (face * self.cells + i as u32) * self.cells + j as u32;
                let h0 = hash(id ^ hash(self.seed.wrapping_mul(0x9e37_79b9)));
                if unit(h0) >= self.probability {
                    continue;
                }
                let h1 = hash(h0);
                let h2 = hash(h1);
                let h3 = hash(h2);
                let h4 = hash(h3);
                let su = -1.0 + 2.0 * (i as f64 + unit(h1)) / n;
                let sv = -1.0 + 2.0 * (j as f64 + unit(h2)) / n;
                let sd = cube_direction(face, su, sv);
                let c = d[0] * sd[0] + d[1] * sd[1] + d[2] * sd[2];
                let ang2 = 2.0 * (1.0 - c).max(0.0); // ≈ angle² for small angles
                let profile = (-ang2 * inv_two_sigma2).exp();
                if profile < 1e-6 {
                    continue;
                }
                // Brightness: a power law in flux (N(>F) ∝ F^{−1}), capped.
                let flux = (0.02 / (unit(h3) + 0.002)).min(10.0);
                // Colour temperature 2500–30 000 K, more cool stars than hot ones.
                let t = 2500.0 * (12.0f64).powf(unit(h4).powi(2));
                let col = if g_color == 1.0 {
                    self.table.lookup(t)
                } else {
                    self.table.lookup((t * g_color).max(1.0))
                };
                let boost = brightness_change(law, t, g_bright);
                let s = self.brightness * flux * profile * boost;
                for k in 0..3 {
                    out[k] += s * col[k] as f64;
                }
            }
        }
        out
    }
}

impl SkyImage {
    pub fn load(path: &str, brightness: f64) -> Result<SkyImage, String> {
        let img =
            image::open(path).map_err(|e| format!("cannot read the sky image \"{path}\": {e}"))?;
        let rgb = img.to_rgb32f();
        let (w, h) = rgb.dimensions();
        if w < 2 || h < 2 {
            return Err(format!("the sky image \"{path}\" is too small ({w} × {h})"));
        }
        // 8-bit images are sRGB-encoded; float images (EXR) are already linear.
        let linear = !matches!(
            img,
            image::DynamicImage::ImageRgb8(_)
                | image::DynamicImage::ImageRgba8(_)
                | image::DynamicImage::ImageLuma8(_)
                | image::DynamicImage::ImageLumaA8(_)
        );
        let pixels = rgb
            .pixels()
            .map(|p| {
                let f = |c: f32| {
                    if linear {
                        c
                    } else {
                        color::srgb::decode(c as f64) as f32
                    }
                };
                [f(p[0]), f(p[1]), f(p[2])]
            })
            .collect();
        Ok(SkyImage {
            width: w as usize,
            height: h as usize,
            pixels,
            brightness,
        })
    }

    fn sample(&self, d: [f64; 3]) -> [f64; 3] {
        let phi = d[1].atan2(d[0]);
        let theta = d[2].clamp(-1.0, 1.0).acos();
        let x = (phi / std::f64::consts::TAU).rem_euclid(1.0) * self.width as f64 - 0.5;
        let y = (theta / std::f64::consts::PI) * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let px = |xi: f64, yi: f64| {
            let xi = (xi as i64).rem_euclid(self.width as i64) as usize;
            let yi = (yi as i64).clamp(0, self.height as i64 - 1) as usize;
            self.pixels[yi * self.width + xi]
        };
        let (a, b, c, e) = (
            px(x0, y0),
            px(x0 + 1.0, y0),
            px(x0, y0 + 1.0),
            px(x0 + 1.0, y0 + 1.0),
        );
        let mut out = [0.0; 3];
        for k in 0..3 {
            let top = a[k] as f64 * (1.0 - fx) + b[k] as f64 * fx;
            let bottom = c[k] as f64 * (1.0 - fx) + e[k] as f64 * fx;
            out[k] = self.brightness * (top * (1.0 - fy) + bottom * fy);
        }
        out
    }
}

impl Sky {
    pub fn new(layer: &SkyLayer) -> Result<Sky, String> {
        Ok(match layer.kind {
            SkyKind::Black => Sky::Black,
            SkyKind::Uniform => Sky::Uniform(layer.brightness),
            SkyKind::Stars => Sky::Stars(StarField::new(layer)),
            SkyKind::Image => {
                let path = layer
                    .image
                    .as_deref()
                    .ok_or("sky kind \"image\" needs sky.image = \"path\"")?;
                Sky::Image(SkyImage::load(path, layer.brightness)?)
            }
        })
    }

    /// Radiance (linear sRGB) arriving from the sky direction `d` (unit vector), as a
    /// static observer at infinity sees it.
    pub fn radiance(&self, d: [f64; 3]) -> [f64; 3] {
        self.radiance_shifted(d, 1.0, 1.0, ShiftLaw::Spectral)
    }

    /// Radiance seen with the colour shifted by `g_color` and the intensity by `g_bright`
    /// under `law` (both g = k·u_camera / k_t for the full effect, 1 for none; see the
    /// module docs for what a shift means for each kind of sky).
    pub fn radiance_shifted(
        &self,
        d: [f64; 3],
        g_color: f64,
        g_bright: f64,
        law: ShiftLaw,
    ) -> [f64; 3] {
        let grey = |c: [f64; 3]| {
            let boost = brightness_change(law, GREY_SKY_KELVIN, g_bright);
            let tint = grey_tint(g_color);
            [
                c[0] * tint[0] * boost,
                c[1] * tint[1] * boost,
                c[2] * tint[2] * boost,
            ]
        };
        match self {
            Sky::Black => [0.0; 3],
            Sky::Uniform(b) => grey([*b; 3]),
            Sky::Stars(s) => s.sample(d, g_color, g_bright, law),
            Sky::Image(i) => grey(i.sample(d)),
        }
    }
}

/// Reference colour temperature of grey skies.
pub const GREY_SKY_KELVIN: f64 = 6500.0;

/// Per-channel ratio of the unit-luminance blackbody colours at 6500 g K and 6500 K: the
/// colour change of a grey sky seen with shift g (exactly 1 for g = 1).
pub fn grey_tint(g: f64) -> [f64; 3] {
    if g == 1.0 {
        return [1.0; 3];
    }
    let table = color::BlackbodyTable::shared();
    let base = table.lookup(GREY_SKY_KELVIN);
    let shifted = table.lookup((GREY_SKY_KELVIN * g).max(1.0));
    let ratio = |k: usize| {
        if base[k] > 0.0 {
            (shifted[k] / base[k]).max(0.0) as f64
        } else {
            1.0
        }
    };
    [ratio(0), ratio(1), ratio(2)]
}

/// A sky's parameters as plain data, for other back ends (the GPU crate), which must
/// reproduce [`Sky::radiance`] from exactly these numbers.
#[derive(Clone, Copy, Debug)]
pub enum SkyData<'a> {
    Black,
    Uniform(f64),
    Stars {
        cells: u32,
        probability: f64,
        sigma: f64,
        seed: u32,
        brightness: f64,
    },
    Image {
        width: usize,
        height: usize,
        pixels: &'a [[f32; 3]],
        brightness: f64,
    },
}

impl Sky {
    /// The sky's parameters (see [`SkyData`]).
    pub fn data(&self) -> SkyData<'_> {
        match self {
            Sky::Black => SkyData::Black,
            Sky::Uniform(b) => SkyData::Uniform(*b),
            Sky::Stars(s) => SkyData::Stars {
                cells: s.cells,
                probability: s.probability,
                sigma: s.sigma,
                seed: s.seed,
                brightness: s.brightness,
            },
            Sky::Image(i) => SkyData::Image {
                width: i.width,
                height: i.height,
                pixels: &i.pixels,
                brightness: i.brightness,
            },
        }
    }
}
