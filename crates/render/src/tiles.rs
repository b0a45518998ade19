//! Tiled rendering with a checkpoint, so a long render survives `kill -9`, a crash or
//! Ctrl-C and continues where it stopped.
//!
//! The image is rendered in bands of [`TILE_ROWS`] rows, in parallel. Each finished band
//! is appended to a checkpoint file next to the output and flushed before the next is
//! counted as done. The checkpoint begins with a header naming the scene (a hash of the
//! resolved scene text) and the film size; each record is
//! `[u32 tile][u32 payload bytes][payload][11 × u64 counts][u64 FNV-1a of payload and counts]`,
//! all little-endian, so a record cut short by a kill is recognised and ignored. A
//! first-pass record (tile < T, the number of bands) holds per pixel seven f32 (colour,
//! bolometric, g, r, I_ν) and a u32 set of fates; with adaptive anti-aliasing a
//! refinement record (tile T + t, written once every first-pass band is done, since
//! refining a pixel looks at its neighbours) holds per refined pixel of band t a u32
//! index within the band and the seven f32 it refines to. Every
//! pixel is a deterministic function of the scene and its position, so a resumed render
//! is bit-identical to an uninterrupted one. The checkpoint is removed once the output
//! has been written.

use crate::renderer::{merge, Channels, FateCounts, Frame, Renderer, Stats};
use spacetime::FateKind;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Rows per tile.
pub const TILE_ROWS: usize = 8;
/// Version 4: I_ν, fates per pixel and refinement records (adaptive anti-aliasing);
/// version 2 added the fate "trapped".
const MAGIC: &[u8; 8] = b"GARGCKP4";
/// rays, steps, NaN pixels, refined pixels, then one count per fate in `FateKind` code
/// order (the codes are stored, so existing checkpoints keep their meaning).
const COUNTS: usize = 4 + FateKind::COUNT;
/// Floats a pixel: R, G, B, bolometric, redshift, radius, I_ν.
const FLOATS: usize = 7;
/// Bytes per pixel of either kind of record: the floats and one u32.
const PIXEL_BYTES: usize = 4 * FLOATS + 4;
/// A pixel's values.
type Values = [f32; FLOATS];

/// FNV-1a, 64-bit: cheap and enough to tell a torn record from a whole one.
pub fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The checkpoint path of an output path: `OUT.checkpoint`.
pub fn checkpoint_path(output: &Path) -> PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".checkpoint");
    PathBuf::from(s)
}

/// How a tiled render ended.
pub enum Outcome {
    Complete(Frame),
    /// Stopped by the stop flag; the checkpoint holds `done` of `total` records (a band's
    /// first pass and, with adaptive anti-aliasing, its refinement are one each).
    Interrupted {
        done: usize,
        total: usize,
    },
}

fn header(scene_hash: u64, width: usize, height: usize) -> Vec<u8> {
    let mut h = MAGIC.to_vec();
    h.extend_from_slice(&scene_hash.to_le_bytes());
    h.extend_from_slice(&(width as u32).to_le_bytes());
    h.extend_from_slice(&(height as u32).to_le_bytes());
    h.extend_from_slice(&(TILE_ROWS as u32).to_le_bytes());
    h
}

fn counts(stats: &Stats) -> [u64; COUNTS] {
    let mut c = [0; COUNTS];
    c[..4].copy_from_slice(&[stats.rays, stats.steps, stats.nan_pixels, stats.refined]);
    c[4..].copy_from_slice(&stats.fates.0);
    c
}

fn stats_from(c: &[u64; COUNTS], spp: u32) -> Stats {
    let mut fates = FateCounts::default();
    fates.0.copy_from_slice(&c[4..]);
    Stats {
        rays: c[0],
        steps: c[1],
        nan_pixels: c[2],
        refined: c[3],
        fates,
        spp,
        refined_spp: 0,
    }
}

/// One record: its tile number, payload and counts, with the checksum.
fn record(tile: usize, payload: Vec<u8>, stats: &Stats) -> Vec<u8> {
    let mut payload = payload;
    let len = payload.len() as u32;
    for c in counts(stats) {
        payload.extend_from_slice(&c.to_le_bytes());
    }
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(&(tile as u32).to_le_bytes());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv1a(&payload, FNV_OFFSET).to_le_bytes());
    out
}

/// Seven f32 (colour, bolometric, g, r, I_ν) in little-endian bytes.
fn push_values(out: &mut Vec<u8>, c: [f32; 3], e: [f32; 4]) {
    for v in [c[0], c[1], c[2], e[0], e[1], e[2], e[3]] {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Stores one pixel's values in the channels `frame` keeps.
fn set_pixel(frame: &mut Frame, o: usize, v: &Values) {
    frame.rgb[o] = [v[0], v[1], v[2]];
    for (k, plane) in [
        &mut frame.bolometric,
        &mut frame.redshift,
        &mut frame.radius,
    ]
    .into_iter()
    .enumerate()
    {
        if !plane.is_empty() {
            plane[o] = v[3 + k];
        }
    }
    if let Some(plane) = &mut frame.intensity {
        plane.values[o] = v[6];
    }
}

/// A refinement record read back: band, (pixel index in the band, six values), counts.
type Refined = (usize, Vec<(usize, Values)>, Stats);

/// What a checkpoint holds for this render.
struct Loaded {
    /// Bands whose first pass is done.
    first: Vec<bool>,
    /// Refinement records, applied once the refinement plan is known.
    refined: Vec<Refined>,
    /// Length of the file's whole records: appending resumes there.
    valid: u64,
}

/// Reads the records of a checkpoint that match this render: first passes into `frame`
/// (the channels it keeps) and `fates`, refinements kept aside (a torn record at the end
/// is cut off there). A header that does not match is an error (another scene or size).
fn load(
    path: &Path,
    head: &[u8],
    frame: &mut Frame,
    fates: &mut [u8],
    tiles: usize,
) -> Result<Loaded, String> {
    let file = File::open(path)
        .map_err(|e| format!("cannot read the checkpoint {}: {e}", path.display()))?;
    let mut r = BufReader::new(file);
    let mut got = vec![0u8; head.len()];
    if r.read_exact(&mut got).is_err() || got != head {
        return Err(format!(
            "the checkpoint {} belongs to another scene or image size; remove it, or render without --resume to start over",
            path.display()
        ));
    }
    let (w, h) = (frame.width, frame.height);
    let mut out = Loaded {
        first: vec![false; tiles],
        refined: Vec::new(),
        valid: head.len() as u64,
    };
    let mut refined_done = vec![false; tiles];
    loop {
        let mut fixed = [0u8; 8];
        if r.read_exact(&mut fixed).is_err() {
            break;
        }
        let tile = u32::from_le_bytes(fixed[0..4].try_into().unwrap_or_default()) as usize;
        let len = u32::from_le_bytes(fixed[4..8].try_into().unwrap_or_default()) as usize;
        if tile >= 2 * tiles || len > TILE_ROWS * w * PIXEL_BYTES || len % PIXEL_BYTES != 0 {
            break;
        }
        let mut payload = vec![0u8; len + COUNTS * 8];
        let mut sum = [0u8; 8];
        if r.read_exact(&mut payload).is_err() || r.read_exact(&mut sum).is_err() {
            break; // torn record at the end: the kill came mid-write
        }
        if fnv1a(&payload, FNV_OFFSET) != u64::from_le_bytes(sum) {
            break;
        }
        let word = |i: usize| payload[4 * i..4 * i + 4].try_into().unwrap_or_default();
        let f = |i: usize| f32::from_le_bytes(word(i));
        let u = |i: usize| u32::from_le_bytes(word(i));
        // A pixel's words: the values then its fates (first pass), or its index then
        // the values (refinement).
        let words = PIXEL_BYTES / 4;
        let values = |p: usize, first: usize| -> Values {
            std::array::from_fn(|k| f(words * p + first + k))
        };
        let mut c = [0u64; COUNTS];
        for (k, v) in c.iter_mut().enumerate() {
            let o = len + 8 * k;
            *v = u64::from_le_bytes(payload[o..o + 8].try_into().unwrap_or_default());
        }
        let stats = stats_from(&c, frame.stats.spp);
        let px = len / PIXEL_BYTES;
        if tile < tiles {
            let y0 = tile * TILE_ROWS;
            let rows = TILE_ROWS.min(h - y0);
            if px != rows * w {
                break;
            }
            for p in 0..px {
                set_pixel(frame, y0 * w + p, &values(p, 0));
                fates[y0 * w + p] = u(words * p + FLOATS) as u8;
            }
            if !out.first[tile] {
                merge(&mut frame.stats, &stats);
            }
            out.first[tile] = true;
        } else {
            let band = tile - tiles;
            let pixels: Vec<(usize, Values)> = (0..px)
                .map(|p| (u(words * p) as usize, values(p, 1)))
                .collect();
            if pixels.iter().any(|(i, _)| *i >= TILE_ROWS * w) {
                break;
            }
            if !refined_done[band] {
                out.refined.push((band, pixels, stats));
            }
            refined_done[band] = true;
        }
        out.valid += (8 + len + COUNTS * 8 + 8) as u64;
    }
    Ok(out)
}

/// Renders in checkpointed tiles. With `resume`, records already in the checkpoint are
/// kept; otherwise a new checkpoint is started. `stop` is polled between tiles.
/// `progress(rows_done)` is called as tiles finish (with adaptive anti-aliasing the
/// first pass counts as the first half of the rows, the refinement as the second). The
/// film in memory keeps only `channels` (and I_ν for a scene in physical units); the
/// checkpoint always holds all seven, so it can be resumed whatever the output needs.
pub fn render_tiled_with(
    renderer: &Renderer,
    scene_hash: u64,
    checkpoint: &Path,
    resume: bool,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
    channels: Channels,
) -> Result<Outcome, String> {
    use rayon::prelude::*;
    use std::io::{Seek, SeekFrom};
    let (w, h) = (renderer.width(), renderer.height());
    let tiles = h.div_ceil(TILE_ROWS);
    let refining = renderer.refinement().is_some();
    let total = if refining { 2 * tiles } else { tiles };
    let head = header(scene_hash, w, h);
    let mut frame =
        Frame::empty(w, h, renderer.spp(), channels).with_intensity(renderer.physical_scale());
    let mut fates = vec![0u8; w * h];
    let loaded = if resume && checkpoint.exists() {
        load(checkpoint, &head, &mut frame, &mut fates, tiles)?
    } else {
        Loaded {
            first: vec![false; tiles],
            refined: Vec::new(),
            valid: 0,
        }
    };
    let io =
        |e: std::io::Error| format!("cannot write the checkpoint {}: {e}", checkpoint.display());
    // Resuming appends after the last whole record (a torn tail is cut off); otherwise a
    // new checkpoint starts with its header.
    let mut file = OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(loaded.valid == 0)
        .open(checkpoint)
        .map_err(io)?;
    if loaded.valid == 0 {
        file.write_all(&head).map_err(io)?;
    } else {
        file.set_len(loaded.valid).map_err(io)?;
        file.seek(SeekFrom::Start(loaded.valid)).map_err(io)?;
    }
    file.sync_data().map_err(io)?;
    let rows_of = |t: usize| TILE_ROWS.min(h - t * TILE_ROWS);
    // Progress in rows: the first pass fills [0, first_span], the refinement the rest.
    let first_span = if refining { h / 2 } else { h };
    let scaled = |rows: usize| rows * first_span / h.max(1);
    let kept = loaded.first.iter().filter(|d| **d).count();
    let rows_done = AtomicUsize::new((0..tiles).filter(|t| loaded.first[*t]).map(rows_of).sum());
    let records_done = AtomicUsize::new(kept);
    progress(scaled(rows_done.load(Ordering::Relaxed)).min(h));
    let shared = Mutex::new((file, frame, fates, None::<String>));
    // Appends a record and flushes it before the band counts as done.
    let append = |bytes: &[u8], guard: &mut (File, Frame, Vec<u8>, Option<String>)| -> bool {
        if let Err(e) = guard.0.write_all(bytes).and_then(|_| guard.0.flush()) {
            guard.3.get_or_insert_with(|| io(e));
            stop.store(true, Ordering::Relaxed);
            return false;
        }
        true
    };
    let todo: Vec<usize> = (0..tiles).filter(|t| !loaded.first[*t]).collect();
    todo.par_iter().for_each(|&tile| {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let y0 = tile * TILE_ROWS;
        let rows = rows_of(tile);
        let mut stats = Stats {
            spp: renderer.spp(),
            ..Default::default()
        };
        let results: Vec<_> = (y0..y0 + rows)
            .map(|y| renderer.first_pass_row(y))
            .collect();
        let mut payload = Vec::with_capacity(rows * w * PIXEL_BYTES);
        for row in &results {
            merge(&mut stats, &row.stats);
            for ((c, e), f) in row.rgb.iter().zip(&row.channels).zip(&row.fates) {
                push_values(&mut payload, *c, *e);
                payload.extend_from_slice(&(*f as u32).to_le_bytes());
            }
        }
        let bytes = record(tile, payload, &stats);
        let Ok(mut guard) = shared.lock() else { return };
        if !append(&bytes, &mut guard) {
            return;
        }
        for (dy, row) in results.iter().enumerate() {
            guard.1.put_row(y0 + dy, &row.rgb, &row.channels);
            guard.2[(y0 + dy) * w..(y0 + dy + 1) * w].copy_from_slice(&row.fates);
        }
        merge(&mut guard.1.stats, &stats);
        records_done.fetch_add(1, Ordering::Relaxed);
        let d = rows_done.fetch_add(rows, Ordering::Relaxed) + rows;
        progress(scaled(d).min(h));
    });
    let first_done = records_done.load(Ordering::Relaxed) == tiles;
    if refining && first_done && !stop.load(Ordering::Relaxed) {
        // The refinement: its plan from the whole first pass, each band's part of it.
        let plan = {
            let guard = shared
                .lock()
                .map_err(|_| "a render thread failed".to_string())?;
            renderer.refinement_plan(&guard.1.rgb, &guard.2)
        };
        let mut by_band: Vec<Vec<(usize, Vec<usize>)>> = vec![Vec::new(); tiles];
        for (y, xs) in plan {
            by_band[y / TILE_ROWS].push((y, xs));
        }
        let mut refined_done = vec![false; tiles];
        {
            let mut guard = shared
                .lock()
                .map_err(|_| "a render thread failed".to_string())?;
            for (band, pixels, stats) in &loaded.refined {
                for (i, v) in pixels {
                    set_pixel(&mut guard.1, band * TILE_ROWS * w + i, v);
                }
                merge(&mut guard.1.stats, stats);
                refined_done[*band] = true;
            }
        }
        let kept = refined_done.iter().filter(|d| **d).count();
        records_done.fetch_add(kept, Ordering::Relaxed);
        let left: Vec<usize> = (0..tiles).filter(|t| !refined_done[*t]).collect();
        let bands_refined = AtomicUsize::new(0);
        let to_refine = left.len().max(1);
        progress(first_span + (h - first_span) * (tiles - left.len()) / tiles.max(1));
        left.par_iter().for_each(|&band| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let y0 = band * TILE_ROWS;
            let rows: Vec<_> = by_band[band]
                .iter()
                .map(|(y, xs)| renderer.refine_row(*y, xs))
                .collect();
            let mut stats = Stats::default();
            let mut payload = Vec::new();
            for ((y, xs), row) in by_band[band].iter().zip(&rows) {
                merge(&mut stats, &row.stats);
                stats.refined += xs.len() as u64;
                for (i, &x) in xs.iter().enumerate() {
                    let index = ((y - y0) * w + x) as u32;
                    payload.extend_from_slice(&index.to_le_bytes());
                    push_values(&mut payload, row.rgb[i], row.channels[i]);
                }
            }
            let bytes = record(tiles + band, payload, &stats);
            let Ok(mut guard) = shared.lock() else { return };
            if !append(&bytes, &mut guard) {
                return;
            }
            for ((y, xs), row) in by_band[band].iter().zip(&rows) {
                guard.1.put_pixels(*y, xs, &row.rgb, &row.channels);
            }
            merge(&mut guard.1.stats, &stats);
            records_done.fetch_add(1, Ordering::Relaxed);
            let d = bands_refined.fetch_add(1, Ordering::Relaxed) + 1;
            let before = tiles - left.len();
            progress(
                first_span
                    + (h - first_span) * (before + d * left.len() / to_refine) / tiles.max(1),
            );
        });
    }
    let (file, mut frame, _, failure) = shared
        .into_inner()
        .map_err(|_| "a render thread failed".to_string())?;
    if let Some(e) = failure {
        return Err(e);
    }
    let _ = file.sync_data();
    let done = records_done.load(Ordering::Relaxed);
    if done < total {
        return Ok(Outcome::Interrupted { done, total });
    }
    if let Some(rf) = renderer.refinement() {
        frame.stats.refined_spp = rf.spp();
    }
    Ok(Outcome::Complete(frame))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A render stopped during its adaptive refinement resumes to the picture of an
    /// uninterrupted render, bit for bit (refinement records after the first pass's).
    #[test]
    fn a_render_stopped_while_refining_resumes_bit_for_bit() {
        let text = scene::presets::find("kerr-6000k").unwrap();
        let o: Vec<String> = ["image.width=48", "image.height=40", "image.spp=1"]
            .map(String::from)
            .to_vec();
        let s = scene::Scene::from_toml_with_overrides(text, "kerr-6000k", &o).unwrap();
        let r = Renderer::new(&s).unwrap();
        assert!(r.refinement().is_some());
        let whole = r.render(&|_| {});
        assert!(whole.stats.refined > 0);
        let dir = std::env::temp_dir().join(format!("gargantua-tiles-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ck = dir.join("out.exr.checkpoint");
        let _ = std::fs::remove_file(&ck);
        let h = r.height();
        // Stop once the refinement is under way (progress beyond the first half).
        let stop = AtomicBool::new(false);
        let progress = |d: usize| {
            if d > h / 2 {
                stop.store(true, Ordering::Relaxed);
            }
        };
        let first = render_tiled_with(&r, 7, &ck, false, &stop, &progress, Channels::All).unwrap();
        let Outcome::Interrupted { done, total } = first else {
            panic!("not interrupted")
        };
        assert!(
            done > h.div_ceil(TILE_ROWS) && done < total,
            "{done} of {total}"
        );
        let never = AtomicBool::new(false);
        let Outcome::Complete(resumed) =
            render_tiled_with(&r, 7, &ck, true, &never, &|_| {}, Channels::All).unwrap()
        else {
            panic!("not complete")
        };
        let bits = |f: &Frame| -> Vec<u32> {
            f.rgb
                .iter()
                .flatten()
                .chain(&f.bolometric)
                .chain(&f.redshift)
                .chain(&f.radius)
                .map(|v| v.to_bits())
                .collect()
        };
        assert!(bits(&resumed) == bits(&whole), "resumed picture differs");
        assert_eq!(resumed.stats.refined, whole.stats.refined);
        assert_eq!(resumed.stats.rays, whole.stats.rays);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
