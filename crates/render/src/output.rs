//! Display pipeline and image files.
//!
//! Linear HDR film → exposure → bloom → tone map → sRGB transfer (last) → 8 bits with
//! triangular dither (PNG); or the linear film and the physical channels as 32-bit
//! float EXR (R, G, B, bolometric, redshift, radius). Files are written to a temporary
//! name in the same directory and renamed, so a failure never leaves a partial file or
//! clobbers an older one.

use crate::post::{apply_bloom, apply_exposure, BloomSettings};
use crate::renderer::Frame;
use scene::{Channel, PostSection, ToneMapKind};
use std::path::{Path, PathBuf};

/// Output formats by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Exr,
}

impl Format {
    pub fn from_path(path: &Path) -> Result<Format, String> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(format!(
                "cannot tell the image format of {}: use a .png or .exr file name",
                path.display()
            )),
        }
    }
}

/// Applies exposure and bloom in linear light, in place on the film's colour (for the
/// bolometric channel, the colour is first replaced by that channel as grey), so a large
/// render holds one float film and the bloom's own buffer, never a second copy.
pub fn post_process(frame: &mut Frame, post: &PostSection) {
    if post.channel == Channel::Bolometric {
        let scale = bolometric_grey_scale(&frame.bolometric);
        for (c, b) in frame.rgb.iter_mut().zip(&frame.bolometric) {
            *c = [b / scale; 3];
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

/// The divisor that turns the bolometric channel into grey for `post.channel =
/// "bolometric"`: its 99.5th percentile over the pixels that received light, so that
/// value is 1 before exposure (the channel's absolute units depend on the emitter).
pub fn bolometric_grey_scale(bolometric: &[f32]) -> f32 {
    let mut v: Vec<f32> = bolometric.iter().copied().filter(|b| *b > 0.0).collect();
    v.sort_by(f32::total_cmp);
    v.get((v.len() as f64 * 0.995) as usize)
        .copied()
        .filter(|s| *s > 0.0)
        .unwrap_or(1.0)
}

/// Tone maps and encodes to 8-bit sRGB with triangular-PDF dither (deterministic).
pub fn to_srgb8(img: &[[f32; 3]], tone: ToneMapKind) -> Vec<u8> {
    let curve = match tone {
        ToneMapKind::Aces => color::ToneMap::Aces,
        ToneMapKind::Reinhard => color::ToneMap::Reinhard,
        ToneMapKind::None => color::ToneMap::None,
    };
    let mut out = Vec::with_capacity(img.len() * 3);
    for (i, px) in img.iter().enumerate() {
        let mapped = curve.apply([px[0] as f64, px[1] as f64, px[2] as f64], 1.0);
        for (c, v) in mapped.iter().enumerate() {
            let e = color::srgb::encode(v.clamp(0.0, 1.0)) * 255.0;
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
    out
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    dir.join(format!(".{name}.partial-{}", std::process::id()))
}

/// Writes `write` to a temporary file next to `path` and renames it into place.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(format!(
            "cannot write {}: the directory {} does not exist",
            path.display(),
            dir.display()
        ));
    }
    let tmp = temp_path(path);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cannot write {}: {e}", path.display())
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes the frame as PNG (display pipeline) or EXR (post-processed linear colour and
/// the physical channels). Consumes the frame: post-processing happens in place.
pub fn write_frame(mut frame: Frame, post: &PostSection, path: &Path) -> Result<(), String> {
    Format::from_path(path)?;
    post_process(&mut frame, post);
    write_processed(&frame, None, post.tone_map, path)
}

/// Writes a frame whose colour is already post-processed (exposure, bloom): PNG from
/// `display` when given (already tone-mapped into [0, 1], as the GPU back end delivers
/// it), else from the frame's colour tone-mapped with `tone`; EXR from the frame.
pub fn write_processed(
    frame: &Frame,
    display: Option<&[[f32; 3]]>,
    tone: ToneMapKind,
    path: &Path,
) -> Result<(), String> {
    let format = Format::from_path(path)?;
    write_atomically(path, |tmp| match format {
        Format::Png => {
            let bytes = match display {
                // ToneMap::None only clamps to [0, 1]: the identity on tone-mapped values.
                Some(d) => to_srgb8(d, ToneMapKind::None),
                None => to_srgb8(&frame.rgb, tone),
            };
            image::save_buffer_with_format(
                tmp,
                &bytes,
                frame.width as u32,
                frame.height as u32,
                image::ExtendedColorType::Rgb8,
                image::ImageFormat::Png,
            )
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        Format::Exr => {
            use exr::prelude::*;
            let w = frame.width;
            let pixels = SpecificChannels::build()
                .with_channel("R")
                .with_channel("G")
                .with_channel("B")
                .with_channel("bolometric")
                .with_channel("redshift")
                .with_channel("radius")
                .with_pixel_fn(|p: Vec2<usize>| {
                    let i = p.1 * w + p.0;
                    let c = frame.rgb[i];
                    (
                        c[0],
                        c[1],
                        c[2],
                        frame.bolometric[i],
                        frame.redshift[i],
                        frame.radius[i],
                    )
                });
            Image::from_channels((frame.width, frame.height), pixels)
                .write()
                .to_file(tmp)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
    })
}
