//! Display pipeline and image files.
//!
//! Linear HDR film → exposure → bloom → tone map → sRGB transfer (last) → 8 bits with
//! triangular dither (PNG); or the linear film and the physical channels as 32-bit
//! float EXR (R, G, B, bolometric, redshift, radius, and for a scene in physical units
//! intensity: I_ν in erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹); or I_ν alone as a FITS image
//! ([`crate::fits`]). Files are written to a temporary
//! name in the same directory and renamed, so a failure never leaves a partial file or
//! clobbers an older one.
//!
//! Files are reproducible and self-describing:
//! - The same film and metadata give the same bytes: no timestamps, PNG rows encoded in
//!   order, EXR chunks in increasing-y order (the exr crate compresses them in parallel;
//!   [`LineOrder::Increasing`](exr::prelude::LineOrder) makes it write them sorted), and
//!   the EXR's custom attributes one per map (the crate keeps them in `HashMap`s, whose
//!   order differs from run to run).
//! - Every PNG and EXR carries [`ImageMetadata`]: the resolved scene TOML (exactly what
//!   `gargantua scene` prints, so rendering it draws the image again), the program and
//!   version, and the back end. PNG: iTXt chunks [`SCENE_KEY`] and [`BACKEND_KEY`] and a
//!   tEXt `Software` chunk, before the image data; EXR: text attributes of the same names
//!   and the standard `software`. [`read_metadata`] reads them back, and
//!   [`read_scene_text`] is the one function that turns a scene argument (a TOML file or
//!   an image) into scene text.

use render::display::srgb8_into;
use render::post::post_process;
use render::renderer::Frame;
use scene::{Channel, PostSection, ToneMapKind};
use std::io::Read;
use std::path::{Path, PathBuf};

pub use crate::metadata::{ImageMetadata, BACKEND_KEY, SCENE_KEY, SOFTWARE};

/// The PNG keyword registered for the program that made the file.
const PNG_SOFTWARE_KEY: &str = "Software";

/// Output formats by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Exr,
    /// I_ν of an emitter in physical units (`.fits`, `.fit`, `.fts`).
    Fits,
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
            Some("fits" | "fit" | "fts") => Ok(Format::Fits),
            _ => Err(format!(
                "cannot tell the image format of {}: use a .png, .exr or .fits file name",
                path.display()
            )),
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
    meta: &ImageMetadata,
    file: &Path,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", file.display());
    let out = std::fs::File::create(file).map_err(|e| err(&e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(out), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    add_png_metadata(&mut encoder, meta);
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

/// Adds the metadata's text chunks to a PNG encoder (written with the header, before the
/// image data, where readers that stop at the pixels still find them). The scene and the
/// back end are UTF-8 (iTXt), uncompressed: a scene is 1.3–1.8 kB, and stays readable to
/// `strings` and any PNG tool.
pub fn add_png_metadata<W: std::io::Write>(encoder: &mut png::Encoder<W>, meta: &ImageMetadata) {
    // These only push onto the encoder's list (they cannot fail); the keywords are
    // constant and valid, which the writer checks when it encodes them.
    let _ = encoder.add_text_chunk(PNG_SOFTWARE_KEY.into(), meta.software.clone());
    let _ = encoder.add_itxt_chunk(SCENE_KEY.into(), meta.scene.clone());
    let _ = encoder.add_itxt_chunk(BACKEND_KEY.into(), meta.backend.clone());
}

/// The format a file's first bytes announce (PNG or EXR signature), whatever its name.
pub fn sniff_format(path: &Path) -> std::io::Result<Option<Format>> {
    let mut head = [0u8; 8];
    let mut file = std::fs::File::open(path)?;
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(if head[..n] == *b"\x89PNG\r\n\x1a\n" {
        Some(Format::Png)
    } else if n >= 4 && head[..4] == [0x76, 0x2f, 0x31, 0x01] {
        Some(Format::Exr)
    } else {
        None
    })
}

/// Reads the metadata of a PNG or EXR written by Gargantua. Errors name the file: one
/// that cannot be read or decoded, or an image without a stored scene.
pub fn read_metadata(path: &Path) -> Result<ImageMetadata, String> {
    let unreadable =
        |e: &dyn std::fmt::Display| format!("cannot read the image {}: {e}", path.display());
    let format = match sniff_format(path).map_err(|e| unreadable(&e))? {
        Some(f) => f,
        None => {
            return Err(unreadable(&format!(
                "it is not {} file (empty, truncated or corrupt?)",
                match Format::from_path(path) {
                    Ok(Format::Exr) => "an EXR",
                    Ok(Format::Png) => "a PNG",
                    // FITS images hold I_ν, not the scene.
                    Ok(Format::Fits) | Err(_) => "a PNG or EXR",
                }
            )));
        }
    };
    let mut scene = None;
    let mut software = String::new();
    let mut backend = String::new();
    match format {
        // Never sniffed: FITS images carry no scene.
        Format::Fits => {}
        Format::Png => {
            let file = std::fs::File::open(path).map_err(|e| unreadable(&e))?;
            let mut reader = png::Decoder::new(std::io::BufReader::new(file))
                .read_info()
                .map_err(|e| unreadable(&e))?;
            let mut collect = |info: &png::Info| {
                for t in &info.uncompressed_latin1_text {
                    if t.keyword == PNG_SOFTWARE_KEY {
                        software = t.text.clone();
                    }
                }
                let mut found = None;
                for t in &info.utf8_text {
                    let text = || t.get_text().unwrap_or_default();
                    match t.keyword.as_str() {
                        SCENE_KEY => found = Some(text()),
                        BACKEND_KEY => backend = text(),
                        _ => {}
                    }
                }
                found
            };
            scene = collect(reader.info());
            if scene.is_none() {
                // Gargantua writes its chunks before the pixels; other tools may have
                // moved them after, so read on to the end.
                reader.finish().map_err(|e| unreadable(&e))?;
                scene = collect(reader.info());
            }
        }
        Format::Exr => {
            let meta =
                exr::meta::MetaData::read_from_file(path, false).map_err(|e| unreadable(&e))?;
            let text = |v: &exr::meta::attribute::AttributeValue| match v {
                exr::meta::attribute::AttributeValue::Text(t) => {
                    Some(String::from_utf8_lossy(t.bytes()).into_owned())
                }
                _ => None,
            };
            for h in &meta.headers {
                let attrs = h
                    .own_attributes
                    .other
                    .iter()
                    .chain(&h.shared_attributes.other);
                for (name, value) in attrs {
                    match (name.bytes(), text(value)) {
                        (n, Some(t)) if n == SCENE_KEY.as_bytes() => scene = scene.or(Some(t)),
                        (n, Some(t)) if n == BACKEND_KEY.as_bytes() => backend = t,
                        _ => {}
                    }
                }
                if let Some(s) = &h.own_attributes.software_name {
                    software = String::from_utf8_lossy(s.bytes()).into_owned();
                }
            }
        }
    }
    match scene {
        Some(scene) => Ok(ImageMetadata {
            scene,
            software,
            backend,
        }),
        None => Err(format!(
            "{} carries no Gargantua scene (it was not written by gargantua, or its metadata was stripped)",
            path.display()
        )),
    }
}

/// The scene text a scene argument names: a TOML file as it is, or the scene stored in a
/// PNG or EXR that Gargantua wrote (told apart by the file's first bytes; a `.png` or
/// `.exr` name without the signature is a corrupt image, not a scene file).
pub fn read_scene_text(path: &Path) -> Result<String, String> {
    let named_image = Format::from_path(path).is_ok();
    let is_image = named_image
        || sniff_format(path)
            .map_err(|e| format!("cannot read scene file {}: {e}", path.display()))?
            .is_some();
    if is_image {
        return read_metadata(path).map(|m| m.scene);
    }
    std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scene file {}: {e}", path.display()))
}

/// The film channels an output needs: an EXR holds them all; a PNG holds the colours, or
/// the bolometric channel as grey.
pub fn channels_for(format: Format, post: &PostSection) -> render::renderer::Channels {
    use render::renderer::Channels;
    match (format, post.channel) {
        (Format::Exr | Format::Fits, _) => Channels::All,
        (Format::Png, Channel::Bolometric) => Channels::ColorAndBolometric,
        (Format::Png, Channel::Color | Channel::Intensity) => Channels::ColorOnly,
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    directory_of(path).join(format!(".{name}.partial-{}", std::process::id()))
}

/// The directory a file named `path` goes in (`.` for a bare file name).
pub fn directory_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// An error naming `path` unless its directory exists: checked before a render starts,
/// so a long render is not lost to a typo in the output's directory.
pub fn check_output_directory(path: &Path) -> Result<(), String> {
    let dir = directory_of(path);
    if dir.is_dir() {
        Ok(())
    } else {
        Err(format!(
            "cannot write {}: the directory {} does not exist",
            path.display(),
            dir.display()
        ))
    }
}

/// Writes `write` to a temporary file next to `path` and renames it into place.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    check_output_directory(path)?;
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
pub fn write_frame(
    mut frame: Frame,
    post: &PostSection,
    meta: &ImageMetadata,
    path: &Path,
) -> Result<(), String> {
    Format::from_path(path)?;
    post_process(&mut frame, post);
    write_processed(&frame, None, post.tone_map, meta, path)
}

/// Writes a frame whose colour is already post-processed (exposure, bloom): PNG from
/// `display` when given (already tone-mapped into [0, 1], as the GPU back end delivers
/// it), else from the frame's colour tone-mapped with `tone`; EXR from the frame. Both
/// carry `meta`.
pub fn write_processed(
    frame: &Frame,
    display: Option<&[[f32; 3]]>,
    tone: ToneMapKind,
    meta: &ImageMetadata,
    path: &Path,
) -> Result<(), String> {
    let format = Format::from_path(path)?;
    write_atomically(path, |tmp| match format {
        Format::Png => {
            let written = match display {
                // ToneMap::None only clamps to [0, 1]: the identity on tone-mapped values.
                Some(d) => write_png(d, frame.width, frame.height, ToneMapKind::None, meta, tmp),
                None => write_png(&frame.rgb, frame.width, frame.height, tone, meta, tmp),
            };
            written.map_err(|e| e.replace(&tmp.display().to_string(), &path.display().to_string()))
        }
        Format::Fits => crate::fits::write_fits(frame, meta, tmp)
            .map_err(|e| e.replace(&tmp.display().to_string(), &path.display().to_string())),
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
            let text = |s: &str| Text::from_slice_unchecked(s.as_bytes());
            // Chunks are compressed in parallel; increasing-y order makes the writer put
            // them in the file sorted, so the bytes do not depend on the threads.
            let encoding = Encoding {
                line_order: LineOrder::Increasing,
                ..Encoding::FAST_LOSSLESS
            };
            let mut layer_attributes = LayerAttributes {
                software_name: Some(text(&meta.software)),
                ..LayerAttributes::default()
            };
            // One custom attribute per map: the crate keeps them in `HashMap`s and writes
            // a map's entries in its (per-process random) order.
            layer_attributes
                .other
                .insert(text(SCENE_KEY), AttributeValue::Text(text(&meta.scene)));
            let backend = (text(BACKEND_KEY), AttributeValue::Text(text(&meta.backend)));
            let size = (frame.width, frame.height);
            // The colour and the three physical maps, and I_ν (erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹; f32
            // holds it with room to spare) where the scene has it: one channel builder and one
            // pixel of the six, extended by the seventh.
            let six_channels = || {
                SpecificChannels::build()
                    .with_channel("R")
                    .with_channel("G")
                    .with_channel("B")
                    .with_channel("bolometric")
                    .with_channel("redshift")
                    .with_channel("radius")
            };
            let index = |p: Vec2<usize>| p.1 * w + p.0;
            let six = |i: usize| {
                let c = frame.rgb[i];
                (
                    c[0],
                    c[1],
                    c[2],
                    frame.bolometric[i],
                    frame.redshift[i],
                    frame.radius[i],
                )
            };
            // The channel tuples differ in type, so the layer is written by a macro.
            macro_rules! write_layer {
                ($channels:expr) => {{
                    let layer = Layer::new(size, layer_attributes, encoding, $channels);
                    let mut image = Image::from_layer(layer);
                    image.attributes.other.insert(backend.0, backend.1);
                    image.write().to_file(tmp)
                }};
            }
            let written = match &frame.intensity {
                None => write_layer!(six_channels().with_pixel_fn(|p| six(index(p)))),
                Some(plane) => {
                    write_layer!(six_channels().with_channel("intensity").with_pixel_fn(|p| {
                        let i = index(p);
                        let (r, g, b, bol, z, rad) = six(i);
                        (r, g, b, bol, z, rad, plane.values[i])
                    }))
                }
            };
            written.map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use render::display::to_srgb8;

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
        let meta = ImageMetadata {
            scene: "[image]\nwidth = 1500\n".into(),
            software: SOFTWARE.into(),
            backend: "test".into(),
        };
        write_png(&img, w, h, ToneMapKind::Aces, &meta, &path).unwrap();
        assert_eq!(read_metadata(&path).unwrap(), meta);
        let decoded = image::open(&path).unwrap().to_rgb8();
        assert_eq!((decoded.width(), decoded.height()), (w as u32, h as u32));
        assert!(decoded.as_raw() == &to_srgb8(&img, ToneMapKind::Aces));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn test_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gargantua-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A film with structure in every channel, several EXR chunks tall.
    fn test_frame(w: usize, h: usize) -> Frame {
        use render::renderer::Channels;
        let mut f = Frame::empty(w, h, 1, Channels::All);
        for i in 0..w * h {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            f.rgb[i] = [x / w as f32, y / h as f32, ((x * y) * 0.01).sin().abs()];
            f.bolometric[i] = (x - y).abs();
            f.redshift[i] = 0.5 + 0.001 * x;
            f.radius[i] = if (x as usize + y as usize).is_multiple_of(7) {
                0.0
            } else {
                6.0 + y
            };
        }
        f
    }

    #[test]
    fn exr_files_are_byte_identical_and_carry_their_metadata() {
        let dir = test_dir("exr-meta");
        let meta = ImageMetadata {
            // Non-ASCII text survives (EXR text attributes are bytes; these are UTF-8).
            scene: "[spacetime]\nkind = \"kerr\"\n# Kerr–Newman, α\n".into(),
            software: SOFTWARE.into(),
            backend: "cpu".into(),
        };
        let frame = test_frame(300, 200);
        let post = PostSection::default();
        let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
        write_processed(&frame, None, post.tone_map, &meta, &a).unwrap();
        write_processed(&frame, None, post.tone_map, &meta, &b).unwrap();
        assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
        assert_eq!(read_metadata(&a).unwrap(), meta);
        // The order is fixed by the header, not by which thread finished first.
        let m = exr::meta::MetaData::read_from_file(&a, false).unwrap();
        assert_eq!(
            m.headers[0].line_order,
            exr::meta::attribute::LineOrder::Increasing
        );
        assert!(
            m.headers[0].chunk_count >= 20,
            "{}",
            m.headers[0].chunk_count
        );
        // The pixels are the film's.
        use exr::prelude::*;
        let img = read_first_rgba_layer_from_file(
            &a,
            |res, _| vec![[0f32; 3]; res.width() * res.height()],
            |px: &mut Vec<[f32; 3]>, p, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[p.y() * 300 + p.x()] = [r, g, b]
            },
        )
        .unwrap();
        assert!(img.layer_data.channel_data.pixels == frame.rgb);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn images_without_a_scene_or_broken_ones_are_named_in_the_error() {
        let dir = test_dir("foreign");
        let foreign = dir.join("foreign.png");
        image::RgbImage::new(8, 4).save(&foreign).unwrap();
        let e = read_metadata(&foreign).unwrap_err();
        assert!(
            e.contains("foreign.png carries no Gargantua scene") && e.contains("stripped"),
            "{e}"
        );
        assert_eq!(read_scene_text(&foreign).unwrap_err(), e);

        let meta = ImageMetadata {
            scene: "[image]\nwidth = 4\n".into(),
            software: SOFTWARE.into(),
            backend: "cpu".into(),
        };
        let good = dir.join("good.png");
        let f = test_frame(4, 3);
        write_processed(&f, None, ToneMapKind::Aces, &meta, &good).unwrap();
        assert_eq!(read_scene_text(&good).unwrap(), meta.scene);
        let bytes = std::fs::read(&good).unwrap();
        for (name, content) in [
            ("truncated.png", &bytes[..20]),
            ("empty.png", &[][..]),
            ("text.exr", &b"[image]\n"[..]),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, content).unwrap();
            let e = read_scene_text(&path).unwrap_err();
            assert!(
                e.starts_with(&format!("cannot read the image {}", path.display())),
                "{e}"
            );
        }
        // A file that is neither an image by name nor by signature is scene text.
        let toml = dir.join("scene.toml");
        std::fs::write(&toml, "[image]\nwidth = 4\n").unwrap();
        assert_eq!(read_scene_text(&toml).unwrap(), "[image]\nwidth = 4\n");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_png_film_keeps_only_what_the_picture_shows() {
        use render::renderer::Channels;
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
        use render::renderer::Channels;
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
