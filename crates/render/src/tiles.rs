//! Tiled rendering with a checkpoint, so a long render survives `kill -9`, a crash or
//! Ctrl-C and continues where it stopped.
//!
//! The image is rendered in bands of [`TILE_ROWS`] rows, in parallel. Each finished band
//! is appended to a checkpoint file next to the output and flushed before the next is
//! counted as done. The checkpoint begins with a header naming the scene (a hash of the
//! resolved scene text) and the film size; each record is
//! `[u32 tile][u32 payload bytes][payload: f32 × rows × width × 6][9 × u64 counts][u64 FNV-1a of payload and counts]`,
//! all little-endian, so a record cut short by a kill is recognised and ignored. Every
//! pixel is a deterministic function of the scene and its position, so a resumed render
//! is bit-identical to an uninterrupted one. The checkpoint is removed once the output
//! has been written.

use crate::renderer::{merge, Frame, Renderer, Stats};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Rows per tile.
pub const TILE_ROWS: usize = 8;
const MAGIC: &[u8; 8] = b"GARGCKP1";
const FATES: [&str; 6] = [
    "horizon",
    "escaped",
    "singularity",
    "max_steps",
    "absorbed",
    "error",
];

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
    /// Stopped by the stop flag; the checkpoint holds `done` of `total` tiles.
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

fn empty_frame(width: usize, height: usize, spp: u32) -> Frame {
    Frame {
        width,
        height,
        rgb: vec![[0.0; 3]; width * height],
        bolometric: vec![0.0; width * height],
        redshift: vec![0.0; width * height],
        radius: vec![0.0; width * height],
        stats: Stats {
            spp,
            ..Default::default()
        },
    }
}

fn counts(stats: &Stats) -> [u64; 9] {
    let mut c = [stats.rays, stats.steps, stats.nan_pixels, 0, 0, 0, 0, 0, 0];
    for (i, name) in FATES.iter().enumerate() {
        c[3 + i] = stats.fates.get(*name).copied().unwrap_or(0);
    }
    c
}

fn stats_from(c: &[u64; 9], spp: u32) -> Stats {
    let mut fates = BTreeMap::new();
    for (i, name) in FATES.iter().enumerate() {
        if c[3 + i] > 0 {
            fates.insert(name.to_string(), c[3 + i]);
        }
    }
    Stats {
        rays: c[0],
        steps: c[1],
        nan_pixels: c[2],
        fates,
        spp,
    }
}

/// Reads the tiles of a checkpoint that match this render into `frame`; returns which
/// tiles are done. A header that does not match is an error (another scene or size).
fn load(path: &Path, head: &[u8], frame: &mut Frame, tiles: usize) -> Result<Vec<bool>, String> {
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
    let w = frame.width;
    let mut done = vec![false; tiles];
    loop {
        let mut fixed = [0u8; 8];
        if r.read_exact(&mut fixed).is_err() {
            break;
        }
        let tile = u32::from_le_bytes(fixed[0..4].try_into().unwrap_or_default()) as usize;
        let len = u32::from_le_bytes(fixed[4..8].try_into().unwrap_or_default()) as usize;
        if tile >= tiles || len > TILE_ROWS * w * 24 || len % 24 != 0 {
            break;
        }
        let mut payload = vec![0u8; len + 9 * 8];
        let mut sum = [0u8; 8];
        if r.read_exact(&mut payload).is_err() || r.read_exact(&mut sum).is_err() {
            break; // torn record at the end: the kill came mid-write
        }
        if fnv1a(&payload, FNV_OFFSET) != u64::from_le_bytes(sum) {
            break;
        }
        let y0 = tile * TILE_ROWS;
        let px = len / 24;
        let f =
            |i: usize| f32::from_le_bytes(payload[4 * i..4 * i + 4].try_into().unwrap_or_default());
        for p in 0..px {
            let o = y0 * w + p;
            frame.rgb[o] = [f(6 * p), f(6 * p + 1), f(6 * p + 2)];
            frame.bolometric[o] = f(6 * p + 3);
            frame.redshift[o] = f(6 * p + 4);
            frame.radius[o] = f(6 * p + 5);
        }
        let mut c = [0u64; 9];
        for (k, v) in c.iter_mut().enumerate() {
            let o = len + 8 * k;
            *v = u64::from_le_bytes(payload[o..o + 8].try_into().unwrap_or_default());
        }
        if !done[tile] {
            let spp = frame.stats.spp;
            merge(&mut frame.stats, &stats_from(&c, spp));
        }
        done[tile] = true;
    }
    Ok(done)
}

/// Renders in checkpointed tiles. With `resume`, tiles already in the checkpoint are
/// kept; otherwise a new checkpoint is started. `stop` is polled between tiles.
/// `progress(rows_done)` is called as tiles finish.
pub fn render_tiled(
    renderer: &Renderer,
    scene_hash: u64,
    checkpoint: &Path,
    resume: bool,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Outcome, String> {
    use rayon::prelude::*;
    let (w, h) = (renderer.width(), renderer.height());
    let tiles = h.div_ceil(TILE_ROWS);
    let head = header(scene_hash, w, h);
    let mut frame = empty_frame(w, h, renderer.spp());
    let done = if resume && checkpoint.exists() {
        load(checkpoint, &head, &mut frame, tiles)?
    } else {
        vec![false; tiles]
    };
    // Rewrite the checkpoint with the tiles kept (this also drops a torn tail), then append.
    let mut file = OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(true)
        .open(checkpoint)
        .map_err(|e| format!("cannot write the checkpoint {}: {e}", checkpoint.display()))?;
    let record = |tile: usize, frame: &Frame, stats: &Stats| -> Vec<u8> {
        let y0 = tile * TILE_ROWS;
        let rows = TILE_ROWS.min(h - y0);
        let mut payload = Vec::with_capacity(rows * w * 24 + 72);
        for o in y0 * w..(y0 + rows) * w {
            for v in [
                frame.rgb[o][0],
                frame.rgb[o][1],
                frame.rgb[o][2],
                frame.bolometric[o],
                frame.redshift[o],
                frame.radius[o],
            ] {
                payload.extend_from_slice(&v.to_le_bytes());
            }
        }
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
    };
    let io =
        |e: std::io::Error| format!("cannot write the checkpoint {}: {e}", checkpoint.display());
    file.write_all(&head).map_err(io)?;
    // Kept tiles go back in with the counts they had: re-derive them per tile is not
    // possible, so their merged counts are written once, with the first kept tile.
    let kept: Vec<usize> = (0..tiles).filter(|t| done[*t]).collect();
    for (i, &t) in kept.iter().enumerate() {
        let st = if i == 0 {
            frame.stats.clone()
        } else {
            Stats::default()
        };
        file.write_all(&record(t, &frame, &st)).map_err(io)?;
    }
    file.sync_data().map_err(io)?;
    let rows_of = |t: usize| TILE_ROWS.min(h - t * TILE_ROWS);
    let rows_done = AtomicUsize::new(kept.iter().map(|&t| rows_of(t)).sum());
    let tiles_done = AtomicUsize::new(kept.len());
    progress(rows_done.load(Ordering::Relaxed).min(h));
    let shared = Mutex::new((file, frame, None::<String>));
    let todo: Vec<usize> = (0..tiles).filter(|t| !done[*t]).collect();
    todo.par_iter().for_each(|&tile| {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let y0 = tile * TILE_ROWS;
        let rows = TILE_ROWS.min(h - y0);
        let mut stats = Stats {
            spp: renderer.spp(),
            ..Default::default()
        };
        let results: Vec<_> = (y0..y0 + rows).map(|y| renderer.render_row(y)).collect();
        let Ok(mut guard) = shared.lock() else { return };
        let (file, frame, failure) = &mut *guard;
        for (dy, (rgb, ch, st)) in results.into_iter().enumerate() {
            let o = (y0 + dy) * w;
            frame.rgb[o..o + w].copy_from_slice(&rgb);
            for (x, c) in ch.iter().enumerate() {
                frame.bolometric[o + x] = c[0];
                frame.redshift[o + x] = c[1];
                frame.radius[o + x] = c[2];
            }
            merge(&mut stats, &st);
        }
        let bytes = record(tile, frame, &stats);
        if let Err(e) = file.write_all(&bytes).and_then(|_| file.flush()) {
            failure.get_or_insert_with(|| io(e));
            stop.store(true, Ordering::Relaxed);
            return;
        }
        merge(&mut frame.stats, &stats);
        tiles_done.fetch_add(1, Ordering::Relaxed);
        let d = rows_done.fetch_add(rows, Ordering::Relaxed) + rows;
        progress(d.min(h));
    });
    let (file, frame, failure) = shared
        .into_inner()
        .map_err(|_| "a render thread failed".to_string())?;
    if let Some(e) = failure {
        return Err(e);
    }
    let _ = file.sync_data();
    let done_tiles = tiles_done.load(Ordering::Relaxed);
    if done_tiles < tiles {
        return Ok(Outcome::Interrupted {
            done: done_tiles,
            total: tiles,
        });
    }
    Ok(Outcome::Complete(frame))
}
