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

/// Tone maps and encodes to 8-bit sRGB with triangular-PDF dither (deterministic).
pub fn to_srgb8(img: &[[f32; 3]], tone: ToneMapKind) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.len() * 3);
    srgb8_into(img, 0, tone, &mut out);
    out
}

/// [`to_srgb8`] of pixels `first..first + img.len()` of an image, appended to `out`
/// (the dither depends on the pixel's index, so a row encoded alone equals the same row
/// of the whole image).
pub fn srgb8_into(img: &[[f32; 3]], first: usize, tone: ToneMapKind, out: &mut Vec<u8>) {
    let curve = match tone {
        ToneMapKind::Aces => color::ToneMap::Aces,
        ToneMapKind::Reinhard => color::ToneMap::Reinhard,
        ToneMapKind::None => color::ToneMap::None,
    };
    for (i, px) in (first..).zip(img) {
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
}

/// Writes a film's colour as an 8-bit sRGB PNG, encoding and compressing a band of rows
/// at a time, so a very large picture never exists as a whole in 8 bits.
pub fn write_png(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
    tone: ToneMapKind,
    file: &Path,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", file.display());
    let out = std::fs::File::create(file).map_err(|e| err(&e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(out), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| err(&e))?;
    let mut stream = writer.stream_writer().map_err(|e| err(&e))?;
    let band = (1 << 20) / width.max(1) + 1;
    let mut bytes = Vec::with_capacity(band.min(height) * width * 3);
    for y0 in (0..height).step_by(band) {
        let y1 = (y0 + band).min(height);
        bytes.clear();
        srgb8_into(&rgb[y0 * width..y1 * width], y0 * width, tone, &mut bytes);
        std::io::Write::write_all(&mut stream, &bytes).map_err(|e| err(&e))?;
    }
    stream.finish().map_err(|e| err(&e))?;
    Ok(())
}

/// The film channels an output needs: an EXR holds them all; a PNG holds the colours, or
/// the bolometric channel as grey.
pub fn channels_for(format: Format, post: &PostSection) -> crate::renderer::Channels {
    use crate::renderer::Channels;
    match (format, post.channel) {
        (Format::Exr, _) => Channels::All,
        (Format::Png, Channel::Bolometric) => Channels::ColorAndBolometric,
        (Format::Png, Channel::Color) => Channels::ColorOnly,
    }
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
            let written = match display {
                // ToneMap::None only clamps to [0, 1]: the identity on tone-mapped values.
                Some(d) => write_png(d, frame.width, frame.height, ToneMapKind::None, tmp),
                None => write_png(&frame.rgb, frame.width, frame.height, tone, tmp),
            };
            written.map_err(|e| e.replace(&tmp.display().to_string(), &path.display().to_string()))
        }
        Format::Exr => {
            if frame.redshift.len() != frame.rgb.len() || frame.bolometric.len() != frame.rgb.len()
            {
                return Err(format!(
                    "cannot write {}: the film was rendered without the EXR's physical channels",
                    path.display()
                ));
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_png_holds_the_same_bytes_as_the_whole_image_encoding() {
        // Wide enough that the encoder works in several bands of rows.
        let (w, h) = (1500usize, 800usize);
        let img: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                [
                    x / w as f32 * 3.0,
                    y / h as f32,
                    ((x + y) * 0.01).sin().abs() * 0.2,
                ]
            })
            .collect();
        let dir = std::env::temp_dir().join(format!("gargantua-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("band.png");
        write_png(&img, w, h, ToneMapKind::Aces, &path).unwrap();
        let decoded = image::open(&path).unwrap().to_rgb8();
        assert_eq!((decoded.width(), decoded.height()), (w as u32, h as u32));
        assert!(decoded.as_raw() == &to_srgb8(&img, ToneMapKind::Aces));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_png_film_keeps_only_what_the_picture_shows() {
        use crate::renderer::Channels;
        let mut post = PostSection::default();
        assert_eq!(channels_for(Format::Png, &post), Channels::ColorOnly);
        assert_eq!(channels_for(Format::Exr, &post), Channels::All);
        post.channel = Channel::Bolometric;
        assert_eq!(
            channels_for(Format::Png, &post),
            Channels::ColorAndBolometric
        );
        let f = Frame::empty(4, 3, 1, Channels::ColorOnly);
        assert_eq!(
            (f.rgb.len(), f.bolometric.len(), f.redshift.len()),
            (12, 0, 0)
        );
        let f = Frame::empty(4, 3, 1, Channels::ColorAndBolometric);
        assert_eq!((f.bolometric.len(), f.radius.len()), (12, 0));
    }

    #[test]
    fn bolometric_post_processing_keeps_the_channel_for_the_exr() {
        use crate::renderer::Channels;
        let mut f = Frame::empty(10, 10, 1, Channels::All);
        for (i, b) in f.bolometric.iter_mut().enumerate() {
            *b = i as f32;
        }
        let before = f.bolometric.clone();
        let mut post = PostSection::default();
        post.channel = Channel::Bolometric;
        post.bloom.enabled = false;
        post_process(&mut f, &post);
        assert_eq!(f.bolometric, before);
        // 99.5th percentile of the 99 positive values 1..=99 is the value at index 98.
        assert_eq!(f.rgb[99], [1.0; 3]);
        assert_eq!(f.rgb[50], [50.0 / 99.0; 3]);
    }
}
