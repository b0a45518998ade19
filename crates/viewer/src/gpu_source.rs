//! The GPU back end of the window: every request rendered at full resolution and the
//! scene's spp on the device (`gpu::GpuRenderer`), post-processed there, read back as
//! the tone-mapped picture.
//!
//! One worker thread owns the device and the renderer. Compiling the shaders is the
//! slow part of building a renderer, so a new request re-uses it through
//! `GpuRenderer::update` (new uploads, same pipelines) whenever the image size, spp and
//! the shapes of the scene's tables are unchanged — which covers dragging the camera,
//! playing `time`, and every slider that is not a size; otherwise (a resized window,
//! another spacetime or emitter with tables of another size) the renderer is rebuilt.
//!
//! Cancellation follows the CPU source: a new request raises the stop flag, which the
//! renderer checks between bands of rows, and the worker takes up the newest request. A
//! frame requested while the user drags or plays is finished instead (requests then
//! come with every mouse move, faster than frames on a slow device; cancelling each
//! would show nothing), so the picture lags by at most one frame.
//!
//! Scenes the GPU back end does not implement (user-typed metrics) are handed to a
//! [`CpuProgressive`] source, and [`FrameSource::name`] says so and why for as long as
//! that lasts.

use crate::backend::{
    CpuProgressive, DisplayFrame, FrameRequest, FrameSource, JobQueue, Outbox, PreviewSettings,
    Progress, Stage,
};
use render::Renderer;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

type Repaint = Arc<dyn Fn() + Send + Sync>;

/// The CPU source standing in for a scene the device cannot render.
struct Fallback {
    source: CpuProgressive,
    /// Why the GPU cannot render the scene.
    reason: String,
    /// (CPU generation, our generation) of the request forwarded last.
    forwarded: (u64, u64),
}

struct Shared {
    /// The newest request not yet taken up by the worker.
    queue: JobQueue,
    /// Raised by a request that supersedes the frame in flight (checked between bands).
    stop: AtomicBool,
    /// Whether the frame in flight was asked for while interacting (then it is finished).
    in_flight_interacting: AtomicBool,
    /// The newest generation requested; frames of older ones are not shown.
    latest: AtomicU64,
    out: Outbox,
    fallback: Mutex<Option<Fallback>>,
    /// How many renderers were built (each compiles the shaders), for tests and the UI.
    builds: AtomicUsize,
    /// Handed to the CPU fallback (the device renders the scene's spp in one pass).
    final_pass: AtomicBool,
}

/// The GPU back end: full-resolution frames from one worker thread that owns the device.
pub struct GpuSource {
    shared: Arc<Shared>,
    worker: Option<std::thread::JoinHandle<()>>,
    next_generation: u64,
    device: String,
}

impl GpuSource {
    /// Starts the worker on an open device. `on_frame` is called (from the worker)
    /// whenever a picture is finished, e.g. to make the window repaint.
    pub fn new(gpu: gpu::Gpu, on_frame: Box<dyn Fn() + Send + Sync>) -> Self {
        let device = gpu.describe();
        let shared = Arc::new(Shared {
            queue: JobQueue::new(),
            stop: AtomicBool::new(false),
            in_flight_interacting: AtomicBool::new(false),
            latest: AtomicU64::new(0),
            out: Outbox::default(),
            fallback: Mutex::new(None),
            builds: AtomicUsize::new(0),
            final_pass: AtomicBool::new(true),
        });
        let repaint: Repaint = Arc::from(on_frame);
        let worker_shared = shared.clone();
        let worker = std::thread::Builder::new()
            .name("gpu-frames".into())
            .spawn(move || worker_loop(&worker_shared, &gpu, &repaint))
            .expect("cannot start the GPU render thread");
        GpuSource {
            shared,
            worker: Some(worker),
            next_generation: 0,
            device,
        }
    }

    /// Renderers built so far (a changed image size or table shape rebuilds; every other
    /// change re-uses the compiled renderer).
    pub fn renderers_built(&self) -> usize {
        self.shared.builds.load(Ordering::Relaxed)
    }

    /// Why the newest request is rendered on the CPU instead, if it is.
    pub fn fallback_reason(&self) -> Option<String> {
        self.shared
            .fallback
            .lock()
            .unwrap()
            .as_ref()
            .map(|f| f.reason.clone())
    }
}

impl Drop for GpuSource {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.queue.close();
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

impl FrameSource for GpuSource {
    fn name(&self) -> String {
        match self.fallback_reason() {
            Some(reason) => format!(
                "CPU ({} threads, progressive) — {reason}",
                rayon::current_num_threads()
            ),
            None => format!("GPU: {}", self.device),
        }
    }

    fn request(&mut self, request: FrameRequest) -> u64 {
        self.next_generation += 1;
        let generation = self.next_generation;
        self.shared.latest.store(generation, Ordering::SeqCst);
        // Under the job lock: the worker clears the flag when it takes a job, so a stop
        // meant for the frame in flight never hits the next one.
        self.shared.queue.post(generation, request, || {
            if !self.shared.in_flight_interacting.load(Ordering::SeqCst) {
                self.shared.stop.store(true, Ordering::SeqCst);
            }
        });
        generation
    }

    fn take_frame(&mut self) -> Option<DisplayFrame> {
        let latest = self.shared.latest.load(Ordering::SeqCst);
        if let Some(f) = self.shared.out.done.lock().unwrap().take() {
            return Some(f);
        }
        let mut fallback = self.shared.fallback.lock().unwrap();
        let fb = fallback.as_mut()?;
        let frame = fb.source.take_frame()?;
        let (cpu_generation, ours) = fb.forwarded;
        // Only pictures of the request forwarded last, and only while it is the newest.
        (frame.generation == cpu_generation && ours == latest).then_some(DisplayFrame {
            generation: ours,
            ..frame
        })
    }

    fn progress(&self) -> Progress {
        if let Some(fb) = self.shared.fallback.lock().unwrap().as_ref() {
            return fb.source.progress();
        }
        self.shared.out.progress()
    }

    fn set_final_pass(&mut self, on: bool) {
        self.shared.final_pass.store(on, Ordering::Relaxed);
        if let Some(fb) = self.shared.fallback.lock().unwrap().as_mut() {
            fb.source.set_final_pass(on);
        }
    }
}

fn worker_loop(shared: &Shared, gpu: &gpu::Gpu, repaint: &Repaint) {
    let mut renderer: Option<gpu::GpuRenderer> = None;
    loop {
        let Some((generation, request)) = shared.queue.wait(
            |request| {
                shared.stop.store(false, Ordering::SeqCst);
                shared
                    .in_flight_interacting
                    .store(request.interacting, Ordering::SeqCst);
            },
            || {
                shared.in_flight_interacting.store(false, Ordering::SeqCst);
                *shared.out.progress.lock().unwrap() = Progress::default();
            },
        ) else {
            return;
        };
        let scene = &request.scene;
        let start = Instant::now();
        *shared.out.error.lock().unwrap() = None;
        shared.out.rows_done.store(0, Ordering::Relaxed);
        *shared.out.progress.lock().unwrap() = Progress {
            stage: Some(Stage::Full),
            rows_done: 0,
            rows_total: scene.image.height as usize,
            started: Some(start),
            error: None,
        };
        let cpu = match Renderer::new(scene) {
            Ok(r) => r,
            // The window validates scenes first; a renderer that still refuses (e.g. an
            // unreadable sky image) leaves the last picture up and says why.
            Err(e) => {
                *shared.out.error.lock().unwrap() = Some(e);
                continue;
            }
        };
        // Re-use the compiled renderer when the uploads fit it; else build a new one.
        let reused = renderer.as_ref().is_some_and(|r| r.update(&cpu).is_ok());
        if !reused {
            renderer = None;
            match gpu::GpuRenderer::new(gpu, &cpu) {
                Ok(r) => {
                    shared.builds.fetch_add(1, Ordering::Relaxed);
                    renderer = Some(r);
                }
                Err(gpu::GpuError::Unsupported(why)) => {
                    forward_to_cpu(shared, generation, request, why, repaint);
                    continue;
                }
                Err(e) => {
                    *shared.out.error.lock().unwrap() = Some(e.to_string());
                    continue;
                }
            }
        }
        // Back on the device: a CPU source still working on an older scene is stopped
        // (dropping it cancels its rows).
        shared.fallback.lock().unwrap().take();
        let Some(r) = renderer.as_ref() else { continue };
        match render_display(r, scene, &shared.stop, &shared.out.rows_done) {
            Ok(Some((rgb8, stats))) => {
                if shared.latest.load(Ordering::SeqCst) != generation && !request.interacting {
                    // Superseded after its last band: the newer request is in the queue.
                    continue;
                }
                *shared.out.done.lock().unwrap() = Some(DisplayFrame {
                    width: r.width(),
                    height: r.height(),
                    rgb8,
                    generation,
                    stage: Stage::Full,
                    spp: scene.image.spp,
                    seconds: start.elapsed().as_secs_f64(),
                    stats,
                    notes: cpu.emitters.notes.clone(),
                });
                repaint();
            }
            Ok(None) => {} // stopped between bands by a newer request
            Err(e) => {
                // A lost device or failed dispatch: rebuild on the next request.
                renderer = None;
                *shared.out.error.lock().unwrap() = Some(e.to_string());
            }
        }
    }
}

/// Renders the film, post-processes it on the device and reads back the 8-bit picture;
/// `None` when `stop` was raised between bands.
pub fn render_display(
    r: &gpu::GpuRenderer,
    scene: &scene::Scene,
    stop: &AtomicBool,
    rows_done: &AtomicUsize,
) -> Result<Option<(Vec<u8>, render::Stats)>, gpu::GpuError> {
    let outcome = r.render(stop, &|rows| rows_done.store(rows, Ordering::Relaxed))?;
    let frame = match outcome {
        gpu::Outcome::Complete(f) => f,
        gpu::Outcome::Interrupted { .. } => return Ok(None),
    };
    let post = r
        .post(&scene.post, Some(&frame.bolometric), true)?
        .ok_or_else(|| gpu::GpuError::Device("the post-processed film was not read back".into()))?;
    // The display film is tone-mapped already: ToneMap::None only clamps and encodes
    // (as the GPU render command writes its PNGs).
    Ok(Some((
        display_to_srgb8(&post.display, r.width()),
        frame.stats,
    )))
}

/// Intervals of the sRGB table of [`display_to_srgb8`].
const SRGB_TABLE: usize = 4096;

/// The sRGB transfer function × 255 at `SRGB_TABLE + 1` equally spaced points of [0, 1].
fn srgb_table() -> &'static [f32] {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=SRGB_TABLE)
            .map(|i| (color::srgb::encode(i as f64 / SRGB_TABLE as f64) * 255.0) as f32)
            .collect()
    })
}

/// The 8-bit sRGB picture of a tone-mapped film in [0, 1], as
/// `render::display::to_srgb8(display, ToneMapKind::None)` with the same dither, but
/// with the transfer function interpolated in a table (at most 0.01 of a level off, so
/// a rare byte differs by one) and rows in parallel: the exact `powf` per channel took
/// 180 ms for a 1920 × 1080 frame on this machine's two cores, more than a hardware
/// GPU's whole frame.
pub fn display_to_srgb8(display: &[[f32; 3]], width: usize) -> Vec<u8> {
    use rayon::prelude::*;
    let table = srgb_table();
    let band = width.max(1) * 16;
    let mut out = vec![0u8; display.len() * 3];
    out.par_chunks_mut(band * 3)
        .zip(display.par_chunks(band))
        .enumerate()
        .for_each(|(b, (bytes, pixels))| {
            for (j, (px, o)) in pixels.iter().zip(bytes.chunks_exact_mut(3)).enumerate() {
                let i = (b * band + j) as u32;
                for c in 0..3 {
                    // ToneMap::None: NaN and negatives to 0, at most 1.
                    let v = if px[c] > 0.0 { px[c].min(1.0) } else { 0.0 };
                    let x = v * SRGB_TABLE as f32;
                    let k = (x as usize).min(SRGB_TABLE - 1);
                    let e = table[k] + (x - k as f32) * (table[k + 1] - table[k]);
                    // The dither of `render::display::srgb8_into` (triangular on (−1, 1)).
                    let h = i
                        .wrapping_mul(3)
                        .wrapping_add(c as u32)
                        .wrapping_mul(0x9e37_79b9);
                    let h = h ^ (h >> 15);
                    let dither = ((h & 0xffff) as f32 - (h >> 16) as f32) / 65536.0;
                    o[c] = (e + 0.5 + 0.5 * dither).floor().clamp(0.0, 255.0) as u8;
                }
            }
        });
    out
}

fn forward_to_cpu(
    shared: &Shared,
    generation: u64,
    request: FrameRequest,
    why: String,
    repaint: &Repaint,
) {
    let mut fallback = shared.fallback.lock().unwrap();
    let fb = fallback.get_or_insert_with(|| {
        let r = repaint.clone();
        Fallback {
            source: CpuProgressive::new(PreviewSettings::default(), Box::new(move || r())),
            reason: String::new(),
            forwarded: (0, 0),
        }
    });
    fb.reason = format!("the GPU back end cannot render this scene: {why}");
    fb.source
        .set_final_pass(shared.final_pass.load(Ordering::Relaxed));
    let cpu_generation = fb.source.request(request);
    fb.forwarded = (cpu_generation, generation);
    drop(fallback);
    repaint();
}
