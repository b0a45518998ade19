//! Post-processing of the linear-light HDR frame: bloom and exposure, and the bolometric
//! and I_ν channels as pictures ([`post_process`]). The tone curve and sRGB encoding
//! that make the displayed picture are [`crate::display`]'s.
//!
//! Images are `[f32; 3]` linear RGB pixels, row-major, `y` down, with explicit
//! `width` and `height` (`image.len() == width * height`). Nothing here tone-maps
//! or clamps: the output is still linear HDR, for the tone mapper that follows.
//!
//! # Bloom
//!
//! Real lenses and eyes scatter a little of every bright source's light into a
//! halo; in a black-hole render this is what makes the Doppler-boosted side of
//! the disk and the photon ring glow. [`apply_bloom`] does
//!
//! ```text
//! out = image + strength × blur(bright_pass(image))
//! ```
//!
//! **Bright pass with a soft knee.** A hard cut (`p > threshold`) makes pixels pop
//! in and out of the halo as they cross the threshold, which flickers in
//! animation. Instead, as in the "soft knee" thresholds of game-engine bloom
//! (e.g. Jimenez, *Next Generation Post Processing in Call of Duty: Advanced
//! Warfare*, SIGGRAPH 2014; Unity/Unreal bloom prefilters), each pixel is weighted
//! by a continuous function of its brightness `p`:
//!
//! ```text
//! weight(p) = 1                       if p ≥ p₀ = threshold
//!           = (p / p₀)^knee           if 0 < p < p₀
//!           = 0                       if p ≤ 0 or the pixel is not finite
//! ```
//!
//! and the bright pass is `pixel × weight`. `knee` is a power: 0 disables the
//! threshold (everything blooms), 4 is a gentle knee, ≥ 32 is practically a hard
//! cut. Because of the knee, pixels *below* the threshold still leak a little
//! (`(p/p₀)^knee`) into the halo; that is the point of a soft threshold.
//!
//! The brightness `p` is the **maximum channel**, not luminance: the disk's
//! Doppler-shifted blue and red regions are strongly saturated, and luminance
//! (0.07 × blue) would keep an intense pure-blue pixel out of the bloom. Using the
//! max channel and a single scalar weight per pixel also preserves hue. Negative
//! channels are clamped to 0 and pixels with a NaN/∞ channel are excluded, so one
//! bad sample cannot smear over the whole halo.
//!
//! **Blur.** A separable Gaussian: a horizontal then a vertical 1-D pass with a
//! normalised kernel of standard deviation `radius` pixels, truncated at 3σ
//! (captures 99.7 % of the weight; the kernel is renormalised to sum to 1, so the
//! blur conserves energy), with clamp-to-edge sampling. The pair of passes is
//! applied `passes` times to the bright-pass image. Gaussians compose, so `n`
//! passes give a Gaussian of σ = `radius × √n` (each pass costs the same, so the
//! halo widens as √n for linear cost); `passes = 0` means no bloom at all. No
//! image pyramid or per-pass σ growth is used — the result is an exact (sampled,
//! truncated) Gaussian, which keeps the energy tests and the GPU port simple.
//!
//! **Large radii.** The kernel half-width is `min(ceil(3σ), max(width, height) / 2)`
//! (see [`kernel_radius_cap`]): wider kernels would mostly sample clamped edge
//! pixels, and the cost per pass stays bounded by `O(pixels × image size)` rather
//! than growing with σ without limit. Beyond the cap the kernel is a truncated,
//! renormalised Gaussian (flatter than the requested one, still normalised).
//!
//! **Implementation.** The image is split into three planar channels so each tap
//! of a pass is a contiguous `row += w × (left + right)` over a whole row, which
//! the compiler vectorises (four taps per sweep); the kernel's symmetry halves
//! the multiplies. The
//! vertical pass does the same over whole rows (cache-friendly, no transpose).
//! On x86-64 an AVX build of the blur loops is selected at run time (bit-identical
//! results, see `blur_planes`). Single-threaded and dependency-free; the three
//! channels (and rows) are independent if a caller wants to parallelise.
//!
//! **Very large images.** Above [`BLOOM_FULL_RES_PIXELS`] pixels (4096², 16.8 Mpx) the
//! bright pass is averaged over f × f blocks (f a power of two), blurred with σ/f on
//! that grid, and added back with bilinear interpolation — the half- and
//! quarter-resolution bloom of real-time renderers. f is the smallest power of two that
//! brings the grid under the limit, but never so large that σ/f drops below
//! [`MIN_REDUCED_SIGMA`] px, so the halo stays resolved (the test
//! `reduced_resolution_bloom_matches_the_full_one` bounds the difference). This keeps a
//! 16384² render from holding a second full-size float image for its bloom (12 bytes
//! per pixel of bright pass plus 4 of scratch at full resolution; 1/f² of that here).
//! Images up to 4096² are bloomed exactly as above.
//!
//! # Exposure
//!
//! [`apply_exposure`] multiplies by `2^stops`, the photographic exposure scale, so
//! one stop doubles the light.

/// Upper bound accepted by [`BloomSettings::validate`] for `passes`. Cost is
/// linear in it; anything larger is almost certainly a configuration mistake.
pub const MAX_PASSES: u32 = 16;

/// Bloom parameters. See the module docs for the exact formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BloomSettings {
    /// Brightness `p₀` (max channel, linear units) above which a pixel blooms
    /// fully. Finite, ≥ 0; 0 makes every pixel bloom fully.
    pub threshold: f32,
    /// Power of the soft knee below the threshold: weight `(p/p₀)^knee`.
    /// Finite, ≥ 0; 0 disables thresholding, large values approach a hard cut.
    pub knee: f32,
    /// Standard deviation of each Gaussian pass, in pixels. Finite, ≥ 0 (0: no
    /// spreading; the bright pass is added back unblurred).
    pub radius: f32,
    /// Number of blur passes, 0..=[`MAX_PASSES`]; effective σ = radius × √passes.
    /// 0 disables bloom.
    pub passes: u32,
    /// Scale of the halo added to the image. Finite, ≥ 0; 0 disables bloom.
    pub strength: f32,
}

impl Default for BloomSettings {
    /// Threshold 1 (a pixel at display white starts to glow), knee 4, radius
    /// 8 px × 3 passes (σ ≈ 14 px), strength 0.1 (a subtle, lens-like halo).
    fn default() -> Self {
        Self {
            threshold: 1.0,
            knee: 4.0,
            radius: 8.0,
            passes: 3,
            strength: 0.1,
        }
    }
}

impl BloomSettings {
    /// Checks every field; the error names the field, the allowed range and the
    /// offending value.
    pub fn validate(&self) -> Result<(), String> {
        fn non_negative(name: &str, v: f32) -> Result<(), String> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "bloom {name} must be a finite number >= 0, got {v}"
                ))
            }
        }
        non_negative("threshold", self.threshold)?;
        non_negative("knee", self.knee)?;
        non_negative("radius", self.radius)?;
        non_negative("strength", self.strength)?;
        if self.passes > MAX_PASSES {
            return Err(format!(
                "bloom passes must be in 0..={MAX_PASSES}, got {}",
                self.passes
            ));
        }
        Ok(())
    }
}

/// Brightness used by the bright pass: the maximum channel (see module docs for
/// why not luminance). NaN channels are ignored by `f32::max`.
#[inline]
pub fn brightness(px: [f32; 3]) -> f32 {
    px[0].max(px[1]).max(px[2])
}

/// Soft-threshold weight for brightness `p`: 1 at or above `threshold`,
/// `(p/threshold)^knee` below it, 0 for `p ≤ 0` or non-finite `p`.
#[inline]
pub fn soft_threshold_weight(p: f32, threshold: f32, knee: f32) -> f32 {
    if !p.is_finite() || p <= 0.0 {
        0.0
    } else if p >= threshold {
        1.0
    } else {
        (p / threshold).powf(knee)
    }
}

/// The bright-pass image: each pixel (negative channels clamped to 0) times its
/// [`soft_threshold_weight`]; pixels with a non-finite channel become black.
pub fn bright_pass(image: &[[f32; 3]], threshold: f32, knee: f32) -> Vec<[f32; 3]> {
    let weight = Weighter::new(threshold, knee);
    image.iter().map(|&px| weight.apply(px)).collect()
}

/// The soft-threshold weight with the power specialised once per image: `powf`
/// is ~10× slower than `powi`, and integer knees (the usual 2, 4, 8) are exact
/// with repeated multiplication.
struct Weighter {
    threshold: f32,
    knee: f32,
    int_knee: Option<i32>,
}

impl Weighter {
    fn new(threshold: f32, knee: f32) -> Self {
        let int_knee = (knee.fract() == 0.0 && knee <= 64.0).then_some(knee as i32);
        Self {
            threshold,
            knee,
            int_knee,
        }
    }

    #[inline]
    fn apply(&self, px: [f32; 3]) -> [f32; 3] {
        if !(px[0].is_finite() && px[1].is_finite() && px[2].is_finite()) {
            return [0.0; 3];
        }
        let c = [px[0].max(0.0), px[1].max(0.0), px[2].max(0.0)];
        let p = brightness(c);
        let w = if p <= 0.0 {
            0.0
        } else if p >= self.threshold {
            1.0
        } else {
            let x = p / self.threshold;
            match self.int_knee {
                Some(k) => x.powi(k),
                None => x.powf(self.knee),
            }
        };
        [c[0] * w, c[1] * w, c[2] * w]
    }
}

/// Largest kernel half-width used for a `width × height` image: half the larger
/// dimension (see module docs, "Large radii").
#[inline]
pub fn kernel_radius_cap(width: usize, height: usize) -> usize {
    width.max(height) / 2
}

/// Half of a normalised, sampled Gaussian kernel: entry `k` is the weight at
/// offset ±k, so the full kernel is `[w_r … w_1, w_0, w_1 … w_r]` and
/// `w_0 + 2 Σ w_k = 1` (up to f32 rounding).
///
/// The half-width is `min(ceil(3σ), max_radius)`; `sigma ≤ 0`, NaN or
/// `max_radius == 0` give the identity kernel `[1.0]`.
pub fn gaussian_kernel(sigma: f32, max_radius: usize) -> Vec<f32> {
    if sigma.is_nan() || sigma <= 0.0 || max_radius == 0 {
        return vec![1.0];
    }
    let sigma = sigma as f64;
    // Compare in f64 before converting so huge σ (or ∞) cannot overflow the cast.
    let r = (3.0 * sigma).ceil().min(max_radius as f64) as usize;
    // Weights and their sum in f64 so the normalisation is exact to f32 rounding.
    let inv_two_var = 1.0 / (2.0 * sigma * sigma);
    let w: Vec<f64> = (0..=r)
        .map(|k| (-((k * k) as f64) * inv_two_var).exp())
        .collect();
    let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    w.iter().map(|&v| (v / total) as f32).collect()
}

/// Blurs `image` in place with `passes` repetitions of the separable Gaussian of
/// standard deviation `sigma` pixels (clamp-to-edge, truncated at 3σ and at
/// [`kernel_radius_cap`]). Effective σ = `sigma × √passes`.
///
/// # Panics
/// If `image.len() != width * height`.
pub fn gaussian_blur(image: &mut [[f32; 3]], width: usize, height: usize, sigma: f32, passes: u32) {
    assert_eq!(
        Some(image.len()),
        width.checked_mul(height),
        "gaussian_blur: image has {} pixels, expected {width} x {height}",
        image.len()
    );
    let kernel = gaussian_kernel(sigma, kernel_radius_cap(width, height));
    if passes == 0 || image.is_empty() || kernel.len() == 1 {
        return;
    }
    let mut planes = to_planes(image.iter().copied());
    blur_planes(&mut planes, width, height, &kernel, passes);
    for (i, px) in image.iter_mut().enumerate() {
        *px = [planes[0][i], planes[1][i], planes[2][i]];
    }
}

/// Images with more pixels than this get their bloom at reduced resolution.
pub const BLOOM_FULL_RES_PIXELS: usize = 4096 * 4096;
/// The reduced-resolution bloom keeps its blur at least this wide (σ in grid pixels).
pub const MIN_REDUCED_SIGMA: f32 = 8.0;

/// The block size f (a power of two, 1 = full resolution) on which a `width × height`
/// image with blur σ = `radius` px is bloomed. See the module docs.
pub fn bloom_reduction(width: usize, height: usize, radius: f32) -> usize {
    let mut f = 1usize;
    while width.div_ceil(f) * height.div_ceil(f) > BLOOM_FULL_RES_PIXELS
        && radius / (2 * f) as f32 >= MIN_REDUCED_SIGMA
    {
        f *= 2;
    }
    f
}

/// Bloom into a new image: `image + strength × blur(bright_pass(image))`.
/// See [`apply_bloom`].
pub fn bloom(
    image: &[[f32; 3]],
    width: usize,
    height: usize,
    settings: &BloomSettings,
) -> Result<Vec<[f32; 3]>, String> {
    let mut out = image.to_vec();
    apply_bloom(&mut out, width, height, settings)?;
    Ok(out)
}

/// Bloom in place: `image += strength × blur(bright_pass(image))` (module docs).
///
/// Errors if the settings are invalid or `image.len() != width * height`; the
/// image is untouched then. `passes == 0` or `strength == 0` leave the image
/// bit-for-bit unchanged.
pub fn apply_bloom(
    image: &mut [[f32; 3]],
    width: usize,
    height: usize,
    settings: &BloomSettings,
) -> Result<(), String> {
    settings.validate()?;
    if width.checked_mul(height) != Some(image.len()) {
        return Err(format!(
            "bloom: image has {} pixels, but width x height = {width} x {height}",
            image.len()
        ));
    }
    if settings.passes == 0 || settings.strength == 0.0 || image.is_empty() {
        return Ok(());
    }
    let f = bloom_reduction(width, height, settings.radius);
    if f > 1 {
        apply_reduced_bloom(image, width, height, settings, f);
        return Ok(());
    }
    let weight = Weighter::new(settings.threshold, settings.knee);
    let mut planes = to_planes(image.iter().map(|&px| weight.apply(px)));
    // A frame with nothing bright (common while the disk is off screen) needs no blur.
    if planes.iter().all(|p| p.iter().all(|&v| v == 0.0)) {
        return Ok(());
    }
    let kernel = gaussian_kernel(settings.radius, kernel_radius_cap(width, height));
    if kernel.len() > 1 {
        blur_planes(&mut planes, width, height, &kernel, settings.passes);
    }
    let s = settings.strength;
    for (i, px) in image.iter_mut().enumerate() {
        px[0] += s * planes[0][i];
        px[1] += s * planes[1][i];
        px[2] += s * planes[2][i];
    }
    Ok(())
}

/// Bloom on an f × f block grid (module docs, "Very large images"): the bright pass is
/// averaged over each block (partial blocks at the right and bottom edges average the
/// pixels they have), blurred with σ/f, and added back at every pixel by bilinear
/// interpolation between block centres (clamped at the edges). Settings are valid.
pub fn apply_reduced_bloom(
    image: &mut [[f32; 3]],
    width: usize,
    height: usize,
    settings: &BloomSettings,
    f: usize,
) {
    let weight = Weighter::new(settings.threshold, settings.knee);
    let (lw, lh) = (width.div_ceil(f), height.div_ceil(f));
    let mut planes = [
        vec![0.0f32; lw * lh],
        vec![0.0; lw * lh],
        vec![0.0; lw * lh],
    ];
    for y in 0..height {
        let row = &image[y * width..(y + 1) * width];
        let o = (y / f) * lw;
        for (x, &px) in row.iter().enumerate() {
            let b = weight.apply(px);
            for c in 0..3 {
                planes[c][o + x / f] += b[c];
            }
        }
    }
    for by in 0..lh {
        let rows = (height - by * f).min(f);
        for bx in 0..lw {
            let inv = 1.0 / (rows * (width - bx * f).min(f)) as f32;
            for plane in planes.iter_mut() {
                plane[by * lw + bx] *= inv;
            }
        }
    }
    if planes.iter().all(|p| p.iter().all(|&v| v == 0.0)) {
        return;
    }
    let kernel = gaussian_kernel(settings.radius / f as f32, kernel_radius_cap(lw, lh));
    if kernel.len() > 1 {
        blur_planes(&mut planes, lw, lh, &kernel, settings.passes);
    }
    // Bilinear weights along one axis: pixel i lies at (i + ½)/f − ½ in block-centre
    // coordinates.
    let axis = |n: usize, blocks: usize| -> Vec<(usize, usize, f32)> {
        (0..n)
            .map(|i| {
                let u = ((i as f32 + 0.5) / f as f32 - 0.5).clamp(0.0, (blocks - 1) as f32);
                let i0 = (u.floor() as usize).min(blocks - 1);
                let i1 = (i0 + 1).min(blocks - 1);
                (i0, i1, u - i0 as f32)
            })
            .collect()
    };
    let (xs, ys) = (axis(width, lw), axis(height, lh));
    let s = settings.strength;
    for (y, &(y0, y1, ty)) in ys.iter().enumerate() {
        let row = &mut image[y * width..(y + 1) * width];
        for (px, &(x0, x1, tx)) in row.iter_mut().zip(&xs) {
            for c in 0..3 {
                let p = &planes[c];
                let top = p[y0 * lw + x0] * (1.0 - tx) + p[y0 * lw + x1] * tx;
                let bottom = p[y1 * lw + x0] * (1.0 - tx) + p[y1 * lw + x1] * tx;
                px[c] += s * (top * (1.0 - ty) + bottom * ty);
            }
        }
    }
}

/// Multiplies every channel by `2^stops` (photographic exposure; +1 stop doubles
/// the light). Integer stops are exact (a power-of-two scale).
///
/// # Panics
/// If `stops` is not finite — it would turn every pixel into NaN/∞/0 silently.
pub fn apply_exposure(image: &mut [[f32; 3]], stops: f32) {
    assert!(
        stops.is_finite(),
        "apply_exposure: stops must be finite, got {stops}"
    );
    let m = stops.exp2();
    for px in image.iter_mut() {
        px[0] *= m;
        px[1] *= m;
        px[2] *= m;
    }
}

fn to_planes(pixels: impl ExactSizeIterator<Item = [f32; 3]>) -> [Vec<f32>; 3] {
    let n = pixels.len();
    let mut planes = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for px in pixels {
        planes[0].push(px[0]);
        planes[1].push(px[1]);
        planes[2].push(px[2]);
    }
    planes
}

/// `passes` × (horizontal then vertical) on each plane, in place. `kernel` is a
/// half kernel as from [`gaussian_kernel`].
///
/// On x86-64 CPUs with AVX the same code is compiled a second time with 8-wide
/// vectors and picked at run time (the default target only assumes SSE2). No FMA
/// is enabled and Rust never contracts `a*b + c`, so both versions perform the
/// same IEEE operations lane for lane and give bit-identical images.
fn blur_planes(
    planes: &mut [Vec<f32>; 3],
    width: usize,
    height: usize,
    kernel: &[f32],
    passes: u32,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX, checked just above.
        unsafe { blur_planes_avx(planes, width, height, kernel, passes) };
        return;
    }
    blur_planes_generic(planes, width, height, kernel, passes);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn blur_planes_avx(
    planes: &mut [Vec<f32>; 3],
    width: usize,
    height: usize,
    kernel: &[f32],
    passes: u32,
) {
    blur_planes_generic(planes, width, height, kernel, passes);
}

#[inline(always)]
fn blur_planes_generic(
    planes: &mut [Vec<f32>; 3],
    width: usize,
    height: usize,
    kernel: &[f32],
    passes: u32,
) {
    let r = kernel.len() - 1;
    let mut tmp = vec![0.0f32; width * height];
    let mut pad = vec![0.0f32; width + 2 * r];
    for plane in planes.iter_mut() {
        for _ in 0..passes {
            blur_rows(plane, &mut tmp, width, kernel, &mut pad);
            blur_columns(&tmp, plane, width, height, kernel);
        }
    }
}

/// Horizontal pass `src → dst`. Each row is copied into `pad` with `r` replicated
/// edge pixels on each side (clamp-to-edge without per-tap branches); then the
/// tap pairs `k_j (left_j + right_j)` are accumulated over contiguous slices.
#[inline(always)]
fn blur_rows(src: &[f32], dst: &mut [f32], width: usize, kernel: &[f32], pad: &mut [f32]) {
    let r = kernel.len() - 1;
    for (s, d) in src.chunks_exact(width).zip(dst.chunks_exact_mut(width)) {
        pad[..r].fill(s[0]);
        pad[r..r + width].copy_from_slice(s);
        pad[r + width..].fill(s[width - 1]);
        let pad = &*pad;
        accumulate_taps(d, kernel, &pad[r..r + width], |j| {
            (&pad[r - j..r - j + width], &pad[r + j..r + j + width])
        });
    }
}

/// Vertical pass `src → dst`, row at a time: output row `y` accumulates whole
/// source rows `y ± j` (clamped to the image), which stays contiguous in memory
/// (no transpose, no strided access).
#[inline(always)]
fn blur_columns(src: &[f32], dst: &mut [f32], width: usize, height: usize, kernel: &[f32]) {
    let row = |y: usize| &src[y * width..(y + 1) * width];
    for (y, d) in dst.chunks_exact_mut(width).enumerate() {
        accumulate_taps(d, kernel, row(y), |j| {
            (row(y.saturating_sub(j)), row((y + j).min(height - 1)))
        });
    }
}

/// `d = k₀·centre + Σ_j k_j (left_j + right_j)` with `taps(j) = (left_j, right_j)`,
/// all slices of `d.len()`. Taps are consumed four at a time so each sweep over
/// `d` loads/stores it once per four taps instead of once per tap (the loop is
/// memory-op bound; this made the blur ~1.6× faster). Bounds are hoisted by
/// re-slicing to `n`, so the inner loops vectorise.
#[inline(always)]
fn accumulate_taps<'a>(
    d: &mut [f32],
    kernel: &[f32],
    centre: &[f32],
    taps: impl Fn(usize) -> (&'a [f32], &'a [f32]),
) {
    let n = d.len();
    let centre = &centre[..n];
    let k0 = kernel[0];
    for i in 0..n {
        d[i] = k0 * centre[i];
    }
    let r = kernel.len() - 1;
    let mut j = 1;
    while j + 3 <= r {
        let (l0, r0) = taps(j);
        let (l1, r1) = taps(j + 1);
        let (l2, r2) = taps(j + 2);
        let (l3, r3) = taps(j + 3);
        let (l0, r0, l1, r1) = (&l0[..n], &r0[..n], &l1[..n], &r1[..n]);
        let (l2, r2, l3, r3) = (&l2[..n], &r2[..n], &l3[..n], &r3[..n]);
        let (k0, k1, k2, k3) = (kernel[j], kernel[j + 1], kernel[j + 2], kernel[j + 3]);
        for i in 0..n {
            d[i] += (k0 * (l0[i] + r0[i]) + k1 * (l1[i] + r1[i]))
                + (k2 * (l2[i] + r2[i]) + k3 * (l3[i] + r3[i]));
        }
        j += 4;
    }
    while j <= r {
        let (l, rr) = taps(j);
        let (l, rr) = (&l[..n], &rr[..n]);
        let k = kernel[j];
        for i in 0..n {
            d[i] += k * (l[i] + rr[i]);
        }
        j += 1;
    }
}

// ---------------------------------------------------------------------------------------
// The scene's post-processing (`[post]`: channel, exposure, bloom) in place on the film;
// what is then displayed is `crate::display`'s.

use crate::renderer::Frame;
use scene::{Channel, PostSection};

/// Applies exposure and bloom in linear light, in place on the film's colour (for the
/// bolometric channel, the colour is first replaced by that channel as grey), so a large
/// render holds one float film and the bloom's own buffer, never a second copy.
pub fn post_process(frame: &mut Frame, post: &PostSection) {
    if post.channel == Channel::Intensity {
        if let Some(plane) = &frame.intensity {
            // I_ν over its peak in the EHT images' false colours (afmhot), decoded from
            // the map's sRGB values to linear light so that the PNG shows the map.
            let peak = plane.values.iter().copied().fold(0.0f32, f32::max);
            let scale = if peak > 0.0 { peak } else { 1.0 };
            for (c, v) in frame.rgb.iter_mut().zip(&plane.values) {
                *c = afmhot_linear(*v / scale);
            }
        }
    }
    if post.channel == Channel::Bolometric {
        // Grey from the bolometric channel, normalised so its 99.5th percentile is 1
        // before exposure (the channel's absolute units depend on the emitter). The
        // colour is overwritten anyway, so it holds the values while the bolometric
        // plane itself becomes the scratch space of the percentile: no extra image.
        for (c, b) in frame.rgb.iter_mut().zip(&frame.bolometric) {
            c[0] = *b;
        }
        let scale = grey_scale_of(std::mem::take(&mut frame.bolometric));
        frame.bolometric = frame.rgb.iter().map(|c| c[0]).collect();
        for c in frame.rgb.iter_mut() {
            *c = [c[0] / scale; 3];
        }
    }
    apply_exposure(&mut frame.rgb, post.exposure as f32);
    let b = &post.bloom;
    if b.enabled && b.strength > 0.0 && b.passes > 0 {
        let settings = BloomSettings {
            threshold: b.threshold as f32,
            knee: b.knee as f32,
            radius: (b.radius * frame.height as f64).max(0.5) as f32,
            passes: b.passes,
            strength: b.strength as f32,
        };
        // The scene was validated against the same ranges, so this cannot fail; a
        // failure would leave the image without bloom rather than abort the render.
        let _ = apply_bloom(&mut frame.rgb, frame.width, frame.height, &settings);
    }
}

/// matplotlib's `afmhot` colour map at x ∈ [0, 1] (black → red → orange → yellow →
/// white: r = 2x, g = 2x − ½, b = 2x − 1, clipped), as linear sRGB.
pub fn afmhot_linear(x: f32) -> [f32; 3] {
    let x = x.clamp(0.0, 1.0) as f64;
    let c = |v: f64| color::srgb::decode(v.clamp(0.0, 1.0)) as f32;
    [c(2.0 * x), c(2.0 * x - 0.5), c(2.0 * x - 1.0)]
}

/// The divisor that turns the bolometric channel into grey for `post.channel =
/// "bolometric"`: its 99.5th percentile over the pixels that received light, so that
/// value is 1 before exposure (the channel's absolute units depend on the emitter).
pub fn bolometric_grey_scale(bolometric: &[f32]) -> f32 {
    grey_scale_of(bolometric.to_vec())
}

/// [`bolometric_grey_scale`] using `v` itself as the scratch space.
fn grey_scale_of(mut v: Vec<f32>) -> f32 {
    v.retain(|b| *b > 0.0);
    let k = (v.len() as f64 * 0.995) as usize;
    let scale = if k < v.len() {
        *v.select_nth_unstable_by(k, f32::total_cmp).1
    } else {
        1.0
    };
    if scale > 0.0 {
        scale
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn impulse(w: usize, h: usize, x: usize, y: usize, v: [f32; 3]) -> Vec<[f32; 3]> {
        let mut img = vec![[0.0; 3]; w * h];
        img[y * w + x] = v;
        img
    }

    fn total(img: &[[f32; 3]]) -> [f64; 3] {
        let mut s = [0.0f64; 3];
        for px in img {
            for c in 0..3 {
                s[c] += px[c] as f64;
            }
        }
        s
    }

    #[test]
    fn default_is_valid_and_each_bad_field_is_named() {
        assert_eq!(BloomSettings::default().validate(), Ok(()));
        let d = BloomSettings::default();
        let cases: [(BloomSettings, &str); 9] = [
            (
                BloomSettings {
                    threshold: -1.0,
                    ..d
                },
                "threshold",
            ),
            (
                BloomSettings {
                    threshold: f32::NAN,
                    ..d
                },
                "threshold",
            ),
            (BloomSettings { knee: -0.5, ..d }, "knee"),
            (
                BloomSettings {
                    knee: f32::INFINITY,
                    ..d
                },
                "knee",
            ),
            (BloomSettings { radius: -2.0, ..d }, "radius"),
            (
                BloomSettings {
                    radius: f32::NAN,
                    ..d
                },
                "radius",
            ),
            (
                BloomSettings {
                    passes: MAX_PASSES + 1,
                    ..d
                },
                "passes",
            ),
            (
                BloomSettings {
                    strength: -0.1,
                    ..d
                },
                "strength",
            ),
            (
                BloomSettings {
                    strength: f32::INFINITY,
                    ..d
                },
                "strength",
            ),
        ];
        for (s, field) in cases {
            let e = s.validate().unwrap_err();
            assert!(e.contains(field), "{e}");
            assert!(e.contains(">= 0") || e.contains("0..="), "no range in: {e}");
        }
        // Edge values are allowed.
        let edge = BloomSettings {
            threshold: 0.0,
            knee: 0.0,
            radius: 0.0,
            passes: MAX_PASSES,
            strength: 0.0,
        };
        assert_eq!(edge.validate(), Ok(()));
    }

    #[test]
    fn soft_threshold_weight_follows_the_spec() {
        assert_eq!(soft_threshold_weight(2.0, 1.0, 4.0), 1.0);
        assert_eq!(soft_threshold_weight(1.0, 1.0, 4.0), 1.0);
        assert!((soft_threshold_weight(0.5, 1.0, 4.0) - 0.0625).abs() < 1e-7);
        assert!((soft_threshold_weight(0.5, 2.0, 2.5) - 0.25f32.powf(2.5)).abs() < 1e-7);
        assert_eq!(soft_threshold_weight(0.0, 1.0, 4.0), 0.0);
        assert_eq!(soft_threshold_weight(-1.0, 1.0, 4.0), 0.0);
        assert_eq!(soft_threshold_weight(f32::NAN, 1.0, 4.0), 0.0);
        assert_eq!(soft_threshold_weight(f32::INFINITY, 1.0, 4.0), 0.0);
        assert_eq!(soft_threshold_weight(0.3, 0.0, 4.0), 1.0); // threshold 0: all bloom
        assert_eq!(soft_threshold_weight(0.3, 1.0, 0.0), 1.0); // knee 0: no threshold
                                                               // Continuous at the threshold and monotone below it.
        let below = soft_threshold_weight(1.0 - 1e-6, 1.0, 4.0);
        assert!((below - 1.0).abs() < 1e-4);
        let mut last = 0.0;
        for i in 1..=100 {
            let w = soft_threshold_weight(i as f32 / 100.0, 1.0, 4.0);
            assert!(w >= last);
            last = w;
        }
    }

    #[test]
    fn bright_pass_uses_max_channel_and_rejects_bad_pixels() {
        let img = [
            [0.0, 0.0, 2.0],      // saturated blue: bright by max channel
            [0.5, 0.5, 0.5],      // below threshold: (0.5)^4
            [f32::NAN, 5.0, 5.0], // bad sample: excluded
            [f32::INFINITY, 0.0, 0.0],
            [-1.0, 2.0, 0.0], // negative channel clamped
        ];
        let b = bright_pass(&img, 1.0, 4.0);
        assert_eq!(b[0], [0.0, 0.0, 2.0]);
        assert_eq!(b[1], [0.03125; 3]);
        assert_eq!(b[2], [0.0; 3]);
        assert_eq!(b[3], [0.0; 3]);
        assert_eq!(b[4], [0.0, 2.0, 0.0]);
        // Non-integer knee goes through powf; integer through powi: same value.
        let b2 = bright_pass(&img, 1.0, 4.000_000_5);
        assert!((b2[1][0] - b[1][0]).abs() < 1e-6);
    }

    #[test]
    fn kernel_is_normalised_symmetric_and_truncated_at_3_sigma() {
        for sigma in [0.3f32, 1.0, 2.5, 8.0, 40.0] {
            let k = gaussian_kernel(sigma, 10_000);
            assert_eq!(k.len() - 1, (3.0 * sigma).ceil() as usize, "sigma {sigma}");
            let sum: f64 = k[0] as f64 + 2.0 * k[1..].iter().map(|&v| v as f64).sum::<f64>();
            assert!((sum - 1.0).abs() < 1e-6, "sigma {sigma}: {sum}");
            assert!(k.windows(2).all(|w| w[0] >= w[1]), "not decreasing");
            // Shape: ratio of neighbours is the Gaussian's.
            let expect = (-1.0 / (2.0 * (sigma as f64).powi(2))).exp();
            assert!(((k[1] / k[0]) as f64 - expect).abs() < 1e-5);
        }
        assert_eq!(gaussian_kernel(0.0, 100), vec![1.0]);
        assert_eq!(gaussian_kernel(f32::NAN, 100), vec![1.0]);
        assert_eq!(gaussian_kernel(5.0, 0), vec![1.0]);
        // Capped (and still normalised) for huge σ, including ∞.
        for sigma in [1e6f32, f32::INFINITY] {
            let k = gaussian_kernel(sigma, 32);
            assert_eq!(k.len(), 33);
            let sum: f32 = k[0] + 2.0 * k[1..].iter().sum::<f32>();
            assert!((sum - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn blurred_impulse_conserves_energy_and_has_expected_width() {
        let (w, h) = (101, 101);
        let v = [10.0, 5.0, 1.0];
        let mut img = impulse(w, h, 50, 50, v);
        let (sigma, passes) = (3.0f32, 3u32);
        gaussian_blur(&mut img, w, h, sigma, passes);
        let t = total(&img);
        for c in 0..3 {
            assert!(
                (t[c] / v[c] as f64 - 1.0).abs() < 1e-5,
                "channel {c}: {}",
                t[c]
            );
        }
        // Second moment along x: passes × σ² (slightly less, kernels cut at 3σ).
        let mut m2 = 0.0f64;
        for y in 0..h {
            for x in 0..w {
                m2 += img[y * w + x][0] as f64 * ((x as f64 - 50.0).powi(2));
            }
        }
        let var = m2 / t[0];
        let expect = passes as f64 * (sigma as f64).powi(2);
        assert!(
            (var / expect - 1.0).abs() < 0.05,
            "variance {var} vs {expect}"
        );
        assert!(img.iter().all(|p| p.iter().all(|&c| c >= 0.0)));
    }

    #[test]
    fn impulse_response_is_symmetric_and_isotropic() {
        let n = 61;
        let mut img = impulse(n, n, 30, 30, [1.0; 3]);
        gaussian_blur(&mut img, n, n, 2.5, 2);
        let at = |x: usize, y: usize| img[y * n + x][0];
        for y in 0..n {
            for x in 0..n {
                let v = at(x, y);
                let tol = 1e-6 * at(30, 30);
                assert!((v - at(n - 1 - x, y)).abs() <= tol, "x-mirror at {x},{y}");
                assert!((v - at(x, n - 1 - y)).abs() <= tol, "y-mirror at {x},{y}");
                assert!((v - at(y, x)).abs() <= tol, "transpose at {x},{y}");
            }
        }
    }

    #[test]
    fn repeated_passes_equal_one_wider_gaussian() {
        // Away from edges, 2 passes of σ match one pass of σ√2 (Gaussians compose).
        let n = 81;
        let mut a = impulse(n, n, 40, 40, [1.0; 3]);
        let mut b = a.clone();
        gaussian_blur(&mut a, n, n, 3.0, 2);
        gaussian_blur(&mut b, n, n, 3.0 * 2f32.sqrt(), 1);
        let peak = b[40 * n + 40][0];
        let worst = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p[0] - q[0]).abs())
            .fold(0.0, f32::max);
        assert!(worst < 0.02 * peak, "worst {worst}, peak {peak}");
    }

    #[test]
    fn simd_dispatch_is_bit_identical_to_the_generic_loops() {
        let (w, h) = (37, 23); // odd sizes exercise the vector remainders
        let mut rng = 12345u32;
        let mut planes: [Vec<f32>; 3] = Default::default();
        for p in planes.iter_mut() {
            *p = (0..w * h)
                .map(|_| {
                    rng = rng.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    (rng >> 8) as f32 / (1 << 24) as f32 * 10.0
                })
                .collect();
        }
        for sigma in [0.7f32, 2.0, 5.3] {
            let kernel = gaussian_kernel(sigma, kernel_radius_cap(w, h));
            let mut a = planes.clone();
            let mut b = planes.clone();
            blur_planes(&mut a, w, h, &kernel, 2);
            blur_planes_generic(&mut b, w, h, &kernel, 2);
            for c in 0..3 {
                assert!(a[c]
                    .iter()
                    .zip(&b[c])
                    .all(|(x, y)| x.to_bits() == y.to_bits()));
            }
        }
    }

    #[test]
    fn uniform_image_is_a_fixed_point_of_the_blur() {
        let (w, h) = (40, 30);
        let mut img = vec![[0.7, 1.5, 3.0]; w * h];
        gaussian_blur(&mut img, w, h, 4.0, 3);
        for px in &img {
            for (c, &expect) in [0.7f32, 1.5, 3.0].iter().enumerate() {
                assert!((px[c] - expect).abs() < 1e-5 * expect, "{px:?}");
            }
        }
    }

    #[test]
    fn uniform_image_below_threshold_only_gets_the_knee_leak() {
        let (w, h) = (32, 24);
        let level = [0.5f32, 0.25, 0.125]; // max channel 0.5 < threshold 1
        let img = vec![level; w * h];
        let s = BloomSettings {
            threshold: 1.0,
            knee: 4.0,
            radius: 3.0,
            passes: 2,
            strength: 0.2,
        };
        let out = bloom(&img, w, h, &s).unwrap();
        // The blur of a uniform image is uniform, so out = I (1 + strength (p/p₀)^k).
        let gain = 1.0 + 0.2 * 0.5f32.powi(4);
        for px in &out {
            for c in 0..3 {
                assert!((px[c] - level[c] * gain).abs() < 1e-6, "{px:?}");
            }
        }
        // With a hard knee the leak vanishes and the image is unchanged exactly.
        let hard = BloomSettings { knee: 64.0, ..s };
        assert_eq!(bloom(&img, w, h, &hard).unwrap(), img);
        // A black image is unchanged for any settings.
        let black = vec![[0.0; 3]; w * h];
        assert_eq!(
            bloom(
                &black,
                w,
                h,
                &BloomSettings {
                    threshold: 0.0,
                    ..s
                }
            )
            .unwrap(),
            black
        );
    }

    #[test]
    fn zero_passes_or_zero_strength_is_the_identity() {
        let (w, h) = (16, 9);
        let img: Vec<[f32; 3]> = (0..w * h)
            .map(|i| [i as f32 * 0.1, 3.0, (i % 7) as f32])
            .collect();
        for s in [
            BloomSettings {
                passes: 0,
                ..Default::default()
            },
            BloomSettings {
                strength: 0.0,
                ..Default::default()
            },
        ] {
            let out = bloom(&img, w, h, &s).unwrap();
            assert!(out
                .iter()
                .zip(&img)
                .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits)));
        }
        let mut blurred = img.clone();
        gaussian_blur(&mut blurred, w, h, 5.0, 0);
        assert_eq!(blurred, img);
    }

    #[test]
    fn bloom_adds_strength_times_the_bright_energy() {
        let (w, h) = (128, 96);
        let mut img = vec![[0.01; 3]; w * h]; // dark background, contributes ~0
        img[48 * w + 64] = [40.0, 20.0, 4.0];
        let s = BloomSettings {
            threshold: 1.0,
            knee: 64.0,
            radius: 4.0,
            passes: 3,
            strength: 0.25,
        };
        let before = total(&img);
        let out = bloom(&img, w, h, &s).unwrap();
        let after = total(&out);
        for (c, v) in [40.0f64, 20.0, 4.0].iter().enumerate() {
            let added = after[c] - before[c];
            assert!(
                (added / (0.25 * v) - 1.0).abs() < 1e-4,
                "channel {c}: added {added}"
            );
        }
        // The halo is centred on the source and spreads it.
        assert!(out[48 * w + 70][0] > 0.01 && out[48 * w + 58][0] > 0.01);
        // apply_bloom in place gives the same result.
        let mut inplace = img.clone();
        apply_bloom(&mut inplace, w, h, &s).unwrap();
        assert_eq!(inplace, out);
    }

    #[test]
    fn bad_pixels_do_not_spread() {
        let (w, h) = (20, 20);
        let mut img = vec![[2.0; 3]; w * h];
        img[10 * w + 10] = [f32::NAN, 1.0, 1.0];
        img[3 * w + 3] = [f32::INFINITY, 1.0, 1.0];
        let out = bloom(&img, w, h, &BloomSettings::default()).unwrap();
        let bad = out
            .iter()
            .filter(|p| p.iter().any(|c| !c.is_finite()))
            .count();
        assert_eq!(bad, 2, "only the two bad pixels themselves stay non-finite");
    }

    #[test]
    fn huge_radius_is_capped_and_stays_sane() {
        let (w, h) = (64, 48);
        let img: Vec<[f32; 3]> = (0..w * h)
            .map(|i| [((i * 37) % 11) as f32, 2.0, 0.5])
            .collect();
        let s = BloomSettings {
            radius: 1e9,
            passes: MAX_PASSES,
            threshold: 0.0,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let out = bloom(&img, w, h, &s).unwrap();
        assert!(t.elapsed().as_secs_f64() < 2.0, "took {:?}", t.elapsed());
        assert!(out
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
        // Uniform channels stay uniform (2 + 0.1·2), whatever the radius.
        assert!(out
            .iter()
            .all(|p| (p[1] - 2.2).abs() < 1e-5 && (p[2] - 0.55).abs() < 1e-5));
        assert_eq!(gaussian_kernel(1e9, kernel_radius_cap(w, h)).len(), 33);
    }

    #[test]
    fn tiny_and_degenerate_images() {
        let s = BloomSettings {
            threshold: 0.0,
            ..Default::default()
        };
        assert_eq!(bloom(&[], 0, 0, &s).unwrap(), Vec::<[f32; 3]>::new());
        assert_eq!(bloom(&[[1.0; 3]], 1, 1, &s).unwrap(), vec![[1.1; 3]]);
        let line = vec![[1.0; 3]; 7];
        for (w, h) in [(7, 1), (1, 7)] {
            let out = bloom(&line, w, h, &s).unwrap();
            assert!(
                out.iter().all(|p| (p[0] - 1.1).abs() < 1e-6),
                "{w}x{h}: {out:?}"
            );
        }
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let mut img = vec![[1.0; 3]; 10];
        let e = apply_bloom(&mut img, 4, 3, &BloomSettings::default()).unwrap_err();
        assert!(e.contains("10") && e.contains("4 x 3"), "{e}");
        assert_eq!(img, vec![[1.0; 3]; 10]);
        let e = apply_bloom(&mut img, usize::MAX, 2, &BloomSettings::default()).unwrap_err();
        assert!(e.contains("pixels"));
        let bad = BloomSettings {
            radius: -1.0,
            ..Default::default()
        };
        assert!(apply_bloom(&mut img, 5, 2, &bad)
            .unwrap_err()
            .contains("radius"));
    }

    #[test]
    #[should_panic(expected = "expected 4 x 3")]
    fn gaussian_blur_panics_on_size_mismatch() {
        gaussian_blur(&mut [[0.0; 3]; 10], 4, 3, 1.0, 1);
    }

    #[test]
    fn exposure_scales_by_powers_of_two() {
        let img = vec![[0.25, 1.0, 3.0], [0.0, 7.5, 1e-3]];
        let mut a = img.clone();
        apply_exposure(&mut a, 1.0);
        assert_eq!(a, vec![[0.5, 2.0, 6.0], [0.0, 15.0, 2e-3]]);
        apply_exposure(&mut a, -3.0);
        assert_eq!(a, vec![[0.0625, 0.25, 0.75], [0.0, 1.875, 2.5e-4]]);
        let mut b = img.clone();
        apply_exposure(&mut b, 0.0);
        assert_eq!(b, img);
        let mut c = img.clone();
        apply_exposure(&mut c, 0.5);
        assert!((c[0][1] - std::f32::consts::SQRT_2).abs() < 1e-6);
    }

    #[test]
    #[should_panic(expected = "stops must be finite")]
    fn exposure_rejects_nan() {
        apply_exposure(&mut [[1.0; 3]], f32::NAN);
    }

    #[test]
    fn reduced_resolution_bloom_matches_the_full_one() {
        // A disk-like bright ring and a few hot spots on a dim background, bloomed with
        // σ = 32 px exactly and on 2×2 and 4×4 grids (σ/f = 16 and 8, the smallest the
        // large-image path uses): the halo differs by < 1 % of its peak.
        let (w, h) = (384usize, 256usize);
        let mut img = vec![[0.05f32, 0.04, 0.03]; w * h];
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as f32 - 190.0, (y as f32 - 130.0) * 3.0);
                let r = (dx * dx + dy * dy).sqrt();
                if (r - 100.0).abs() < 6.0 {
                    img[y * w + x] = [4.0, 2.5, 1.0];
                }
            }
        }
        for (x, y) in [(20usize, 30usize), (301, 200), (150, 17)] {
            img[y * w + x] = [300.0, 200.0, 100.0];
        }
        let settings = BloomSettings {
            threshold: 1.0,
            knee: 4.0,
            radius: 32.0,
            passes: 2,
            strength: 1.0,
        };
        let mut exact = img.clone();
        apply_bloom(&mut exact, w, h, &settings).unwrap();
        let halo: Vec<[f32; 3]> = exact
            .iter()
            .zip(&img)
            .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
            .collect();
        let peak = halo.iter().map(|p| p[0]).fold(0.0f32, f32::max);
        assert!(peak > 0.1, "the test image must bloom (peak {peak})");
        for f in [2usize, 4] {
            let mut reduced = img.clone();
            apply_reduced_bloom(&mut reduced, w, h, &settings, f);
            let worst = reduced
                .iter()
                .zip(&exact)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0f32, f32::max);
            assert!(
                worst < 0.01 * peak,
                "f = {f}: largest difference {worst} vs halo peak {peak}"
            );
            let (se, sr) = (total(&exact), total(&reduced));
            for c in 0..3 {
                assert!(
                    (se[c] - sr[c]).abs() < 1e-3 * se[c],
                    "f = {f}: energy {se:?} vs {sr:?}"
                );
            }
        }
    }

    #[test]
    fn only_very_large_images_get_a_reduced_bloom() {
        assert_eq!(bloom_reduction(4096, 4096, 41.0), 1);
        assert_eq!(bloom_reduction(8192, 8192, 82.0), 2);
        assert_eq!(bloom_reduction(16384, 16384, 164.0), 4);
        // A narrow halo stays resolved: σ/f never drops below MIN_REDUCED_SIGMA.
        assert_eq!(bloom_reduction(16384, 16384, 12.0), 1);
        assert_eq!(bloom_reduction(16384, 16384, 20.0), 2);
    }
}
