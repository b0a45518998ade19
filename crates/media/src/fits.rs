//! FITS images of the specific intensity (`-o image.fits`), written with cfitsio
//! (`fitsio`): one primary HDU of I_ν per pixel in erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹ (BITPIX −32),
//! the bottom row first as FITS orders them, with the units, the observing frequency,
//! the pixel scale (µas, and as a celestial WCS in degrees with RA growing to the left),
//! the source's mass and distance and the total flux in the header.

use crate::metadata::ImageMetadata;
use emission::formula::UAS_PER_RAD;
use fitsio::images::{ImageDescription, ImageType};
use fitsio::FitsFile;
use render::renderer::Frame;
use std::path::Path;

/// BUNIT of the data (FITS units: erg per second, square centimetre, hertz, steradian).
pub const BUNIT: &str = "erg s-1 cm-2 Hz-1 sr-1";

/// Writes the film's I_ν plane to `path` (which must not exist). The error says what is
/// missing when the scene has no emitter in physical units.
pub fn write_fits(frame: &Frame, meta: &ImageMetadata, path: &Path) -> Result<(), String> {
    let Some(plane) = &frame.intensity else {
        return Err(format!(
            "cannot write {}: a FITS image holds I_ν in physical units, and this scene has no emitter in them (add [formula] with [source])",
            path.display()
        ));
    };
    let err = |e: fitsio::errors::Error| format!("cannot write {}: {e}", path.display());
    let (w, h) = (frame.width, frame.height);
    let desc = ImageDescription {
        data_type: ImageType::Float,
        // Slowest axis first: NAXIS2 = rows, NAXIS1 = columns.
        dimensions: &[h, w],
    };
    let mut file = FitsFile::create(path)
        .with_custom_primary(&desc)
        .open()
        .map_err(err)?;
    let hdu = file.primary_hdu().map_err(err)?;
    // FITS stores the bottom row first; the film's first row is the top.
    let mut data = Vec::with_capacity(w * h);
    for y in (0..h).rev() {
        data.extend_from_slice(&plane.values[y * w..(y + 1) * w]);
    }
    hdu.write_image(&mut file, &data).map_err(err)?;
    let sc = &plane.scale;
    let pixel_deg = sc.pixel_rad.to_degrees();
    let text: [(&str, String, &str); 6] = [
        ("BUNIT", BUNIT.into(), "specific intensity I_nu"),
        ("BTYPE", "Intensity".into(), ""),
        (
            "CTYPE1",
            "RA---SIN".into(),
            "sky offset, growing to the left",
        ),
        (
            "CTYPE2",
            "DEC--SIN".into(),
            "sky offset, growing upwards (+spin axis)",
        ),
        ("CUNIT1", "deg".into(), ""),
        ("CUNIT2", "deg".into(), ""),
    ];
    for (key, value, comment) in text {
        hdu.write_key(&mut file, key, (value, comment))
            .map_err(err)?;
    }
    let numbers: [(&str, f64, &str); 11] = [
        ("CRPIX1", (w as f64 + 1.0) / 2.0, "the picture's centre"),
        ("CRPIX2", (h as f64 + 1.0) / 2.0, ""),
        ("CRVAL1", 0.0, "[deg]"),
        ("CRVAL2", 0.0, "[deg]"),
        (
            "CDELT1",
            -pixel_deg,
            "[deg] pixel scale (RA grows to the left)",
        ),
        ("CDELT2", pixel_deg, "[deg] pixel scale"),
        (
            "PIXSCALE",
            sc.pixel_rad * UAS_PER_RAD,
            "[uas] angular side of one pixel",
        ),
        ("FREQ", sc.frequency_hz, "[Hz] observing frequency"),
        ("DISTANCE", sc.distance_pc, "[pc] distance to the source"),
        ("MASS", sc.mass_msun, "[solMass] black hole mass"),
        (
            "FLUX",
            plane.flux_jy(),
            "[Jy] total flux density of the image",
        ),
    ];
    for (key, value, comment) in numbers {
        hdu.write_key(&mut file, key, (value, comment))
            .map_err(err)?;
    }
    hdu.write_key(&mut file, "CREATOR", (meta.software.clone(), "program"))
        .map_err(err)?;
    hdu.write_key(&mut file, "BACKEND", (meta.backend.clone(), "rendered by"))
        .map_err(err)?;
    Ok(())
}
