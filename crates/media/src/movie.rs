//! Animations from their frames: GIF and APNG encoded here, videos through ffmpeg, and
//! the size check of a frame already on disk (a resumed `gargantua animate`). The
//! frames are the 8-bit PNGs [`crate::output::write_frame`] writes; the command line
//! only chooses which of these to call.

use crate::metadata::{ImageMetadata, SOFTWARE};
use crate::output::{add_png_metadata, read_metadata, write_atomically, Format};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Width and height of a PNG or EXR frame from its header alone (frames are renamed into
/// place only once complete, so the header is enough).
pub fn frame_size(path: &Path) -> Result<(usize, usize), String> {
    match Format::from_path(path)? {
        Format::Png => image::image_dimensions(path)
            .map(|(w, h)| (w as usize, h as usize))
            .map_err(|e| e.to_string()),
        Format::Exr => exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| e.to_string())
            .and_then(|m| {
                m.headers
                    .first()
                    .map(|h| (h.layer_size.0, h.layer_size.1))
                    .ok_or_else(|| "no layer".to_string())
            }),
        // Frame sequences are PNG or EXR.
        Format::Fits => Err("frames are written as PNG or EXR, not FITS".to_string()),
    }
}

/// The placeholder of a printf-style frame pattern (`frames/%04d.png`): (prefix,
/// zero-padded width, suffix). Exactly one `%d` or `%0Nd` (N ≤ 20).
pub fn parse_pattern(pattern: &str) -> Result<(String, usize, String), String> {
    let bad = || {
        format!("frame pattern `{pattern}` must hold exactly one %d or %0Nd (e.g. frames/%04d.png)")
    };
    let i = pattern.find('%').ok_or_else(bad)?;
    let rest = &pattern[i + 1..];
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    let after = &rest[digits.len()..];
    if !after.starts_with('d') || after[1..].contains('%') {
        return Err(bad());
    }
    let width = if digits.is_empty() {
        0
    } else {
        digits.parse::<usize>().map_err(|_| bad())?.min(20)
    };
    Ok((pattern[..i].to_string(), width, after[1..].to_string()))
}

/// Frame `k` of `pattern` (a pattern that does not parse names frame 0's text).
pub fn frame_path(pattern: &str, k: u32) -> PathBuf {
    let (pre, width, post) = parse_pattern(pattern).unwrap_or_default();
    PathBuf::from(format!("{pre}{k:0width$}{post}"))
}

/// The PNG frames a GIF, APNG or video `output` is assembled from: `OUTPUT.frames/`.
pub fn frames_dir_pattern(output: &Path) -> String {
    let mut s = output.as_os_str().to_owned();
    s.push(".frames");
    format!("{}/%06d.png", Path::new(&s).display())
}

/// Where the manifest of a frame sequence lies (the resolved animation scene the frames
/// were rendered from): beside the frames.
pub fn manifest_path(pattern: &str) -> Result<PathBuf, String> {
    let first = frame_path(pattern, 0);
    let dir = crate::output::directory_of(&first);
    let (pre, _, post) = parse_pattern(pattern)?;
    let stem = pre.rsplit('/').next().unwrap_or("");
    Ok(dir.join(format!(".gargantua-animation-{stem}{post}.toml")))
}

/// Whether `ffmpeg` runs (videos need it; GIF and APNG do not).
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The frames of an animation: `count` PNG files, `path(k)` the k-th.
pub struct Frames<'a> {
    pub count: u32,
    pub path: &'a dyn Fn(u32) -> PathBuf,
}

impl Frames<'_> {
    fn rgb(&self, k: u32) -> Result<(u32, u32, Vec<u8>), String> {
        let path = (self.path)(k);
        let img = image::open(&path)
            .map_err(|e| format!("cannot read the frame {}: {e}", path.display()))?
            .to_rgb8();
        Ok((img.width(), img.height(), img.into_raw()))
    }

    /// Frame k, checked against frame 0's size.
    fn rgb_sized(&self, k: u32, (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
        let (fw, fh, rgb) = self.rgb(k)?;
        if (fw, fh) != (w, h) {
            return Err(format!("frame {k} is {fw} × {fh}, frame 0 is {w} × {h}"));
        }
        Ok(rgb)
    }
}

/// A looping GIF at `fps`, one NeuQuant palette per frame.
pub fn write_gif(frames: &Frames, fps: f64, output: &Path) -> Result<(), String> {
    write_atomically(output, |tmp| {
        let (w, h, _) = frames.rgb(0)?;
        if w > 65535 || h > 65535 {
            return Err("a GIF is at most 65535 pixels across".into());
        }
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &[])
            .map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        // GIF delays are in 1/100 s: round the running time, not each delay, so the
        // length stays right at any fps.
        let mut shown = 0u64;
        for k in 0..frames.count {
            let rgb = frames.rgb_sized(k, (w, h))?;
            // NeuQuant palette per frame (speed 10 of 1..30: good colours, quick).
            let mut frame = gif::Frame::from_rgb_speed(w as u16, h as u16, &rgb, 10);
            let until = ((k as f64 + 1.0) * 100.0 / fps).round() as u64;
            frame.delay = (until.saturating_sub(shown)).clamp(1, 65535) as u16;
            shown = until.max(shown + 1);
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

/// An APNG at `fps`. With `animation` (the resolved animation scene) it carries that and
/// the back end frame 0 was rendered on, as its frames carry theirs, so rendering the
/// file again reproduces it; without, only the software name.
pub fn write_apng(
    frames: &Frames,
    fps: f64,
    animation: Option<String>,
    output: &Path,
) -> Result<(), String> {
    write_atomically(output, |tmp| {
        let (w, h, _) = frames.rgb(0)?;
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        match animation {
            Some(scene) => {
                let backend = read_metadata(&(frames.path)(0))
                    .map(|m| m.backend)
                    .unwrap_or_default();
                let meta = ImageMetadata {
                    scene,
                    software: SOFTWARE.to_string(),
                    backend,
                };
                add_png_metadata(&mut enc, &meta);
            }
            None => enc
                .add_text_chunk("Software".into(), SOFTWARE.into())
                .map_err(|e| e.to_string())?,
        }
        enc.set_animated(frames.count, 0)
            .map_err(|e| e.to_string())?;
        let (num, den) = apng_delay(fps);
        enc.set_frame_delay(num, den).map_err(|e| e.to_string())?;
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        for k in 0..frames.count {
            writer
                .write_image_data(&frames.rgb_sized(k, (w, h))?)
                .map_err(|e| e.to_string())?;
        }
        writer.finish().map_err(|e| e.to_string())
    })
}

/// The frame delay 1/fps s as APNG's fraction of two u16: exact for whole fps, to 1 ms
/// otherwise.
fn apng_delay(fps: f64) -> (u16, u16) {
    let (num, den) = if fps.fract() == 0.0 && fps <= 65535.0 {
        (1u16, fps as u16)
    } else if fps * 1000.0 <= 65535.0 {
        (1000u16, (fps * 1000.0).round() as u16)
    } else {
        (1u16, fps.round().min(65535.0) as u16)
    };
    (num, den.max(1))
}

/// A video in `container` (mp4, mov, mkv, webm) from the frames `pattern` (printf-style,
/// numbered from 0) through ffmpeg: H.264 CRF 18, or VP9 CRF 30 for WebM.
pub fn write_video(pattern: &str, container: &str, fps: f64, output: &Path) -> Result<(), String> {
    write_atomically(output, |tmp| {
        let codec: &[&str] = if container == "webm" {
            &["-c:v", "libvpx-vp9", "-b:v", "0", "-crf", "30"]
        } else {
            &["-c:v", "libx264", "-crf", "18", "-preset", "medium"]
        };
        let out = Command::new("ffmpeg")
            .args(["-y", "-loglevel", "error", "-framerate"])
            .arg(format!("{fps}"))
            .args(["-start_number", "0", "-i"])
            .arg(pattern)
            .args(codec)
            // yuv420p (what players expect) needs even sizes.
            .args([
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                "-pix_fmt",
                "yuv420p",
            ])
            .args(if container == "mp4" || container == "mov" {
                &["-movflags", "+faststart"][..]
            } else {
                &[][..]
            })
            .args(["-f", container])
            .arg(tmp)
            .output()
            .map_err(|e| format!("cannot run ffmpeg: {e}"))?;
        if out.status.success() {
            Ok(())
        } else {
            Err(format!(
                "ffmpeg failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_patterns() {
        assert_eq!(
            frame_path("frames/%04d.png", 7),
            PathBuf::from("frames/0007.png")
        );
        assert_eq!(frame_path("f%d.exr", 12), PathBuf::from("f12.exr"));
        assert!(parse_pattern("f%04x.png").is_err());
        assert!(parse_pattern("f%d%d.png").is_err());
        assert_eq!(
            manifest_path("out/f%03d.png").unwrap(),
            PathBuf::from("out/.gargantua-animation-f.png.toml")
        );
        assert_eq!(
            frames_dir_pattern(Path::new("a/m.gif")),
            "a/m.gif.frames/%06d.png"
        );
    }

    #[test]
    fn apng_delays_are_one_over_fps() {
        assert_eq!(apng_delay(24.0), (1, 24));
        assert_eq!(apng_delay(29.97), (1000, 29_970));
        assert_eq!(apng_delay(0.5), (1000, 500));
        assert_eq!(apng_delay(1e6), (1, 65535));
    }
}
