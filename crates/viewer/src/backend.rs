//! Frame sources: what turns a scene into pictures for the window.
//!
//! The window never renders itself. It hands each new scene to a [`FrameSource`] with
//! [`FrameSource::request`] and, every time it paints, takes the newest finished picture
//! with [`FrameSource::take_frame`]. A source works on its own threads, so the interface
//! never waits for it; a new request supersedes (cancels) the previous one.
//!
//! [`CpuProgressive`] is the CPU back end: it renders a small preview at once (loose
//! integrator tolerance, coarser sampling of the gas), then, unless the user is still
//! dragging, refines in stages up to the full size of the picture and supersampling.
//! A GPU back end implements the same trait.

use render::renderer::{Frame, Stats};
use render::reshade::{CacheError, ShadingCache};
use render::Renderer;
use scene::Scene;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

/// What the window wants drawn.
#[derive(Clone, Debug)]
pub struct FrameRequest {
    /// The scene (validated); its `image.width`/`image.height` are the full size.
    pub scene: Scene,
    /// True while the user drags or plays an animation: a source should then favour
    /// latency over quality (the CPU back end stops after the preview).
    pub interacting: bool,
}

/// How far a picture has been refined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    /// Small and fast (the CPU back end's frame while dragging).
    Preview,
    /// The rays traced for the last full-size picture, shaded again for a scene that
    /// differs only in shading-only keys (`camera.azimuth`, `time.t`, …; see
    /// `render::reshade`): no ray is traced. Full size when it fits the time budget of
    /// an interactive frame (or when still), else every k-th pixel.
    Reshaded,
    /// Half the full size, full accuracy.
    Half,
    /// Full size, one sample per pixel, full accuracy.
    Full,
    /// Full size with supersampling (the final picture).
    Supersampled,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Preview => "preview",
            Stage::Reshaded => "re-shaded",
            Stage::Half => "half size",
            Stage::Full => "full size",
            Stage::Supersampled => "supersampled",
        }
    }
}

/// A finished picture: tone-mapped 8-bit sRGB, ready to show.
#[derive(Clone, Debug)]
pub struct DisplayFrame {
    pub width: usize,
    pub height: usize,
    /// Row-major RGB, 3 bytes per pixel.
    pub rgb8: Vec<u8>,
    /// The request this picture answers (see [`FrameSource::request`]).
    pub generation: u64,
    pub stage: Stage,
    pub spp: u32,
    /// Wall-clock seconds this stage took.
    pub seconds: f64,
    pub stats: Stats,
    /// What the renderer could not do as the scene asks and does instead
    /// (`emission::emitters::Emitters::notes`), for the status bar.
    pub notes: Vec<String>,
}

/// What a source is doing now.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Progress {
    /// The stage in work, `None` when idle.
    pub stage: Option<Stage>,
    pub rows_done: usize,
    pub rows_total: usize,
    /// When the stage in work started (for the time left: elapsed × rows left / rows done).
    pub started: Option<Instant>,
    /// Why the newest request could not be rendered (e.g. an unreadable sky image).
    pub error: Option<String>,
}

impl Progress {
    /// Seconds left in the stage in work, estimated from the rows done so far (`None`
    /// until a few rows are done).
    pub fn seconds_left(&self, now: Instant) -> Option<f64> {
        let started = self.started?;
        if self.rows_done < 2 || self.rows_total == 0 {
            return None;
        }
        let elapsed = now.saturating_duration_since(started).as_secs_f64();
        let left = self.rows_total.saturating_sub(self.rows_done) as f64;
        Some(elapsed * left / self.rows_done as f64)
    }
}

/// A back end that renders scenes for the window.
pub trait FrameSource: Send {
    /// Shown in the window, e.g. "CPU (2 threads, progressive)".
    fn name(&self) -> String;
    /// Starts rendering `request`, abandoning any earlier request (a source may finish
    /// a quick preview already in flight, so that a stream of requests still shows
    /// pictures); returns its generation number (increasing), which the frames it
    /// produces carry.
    fn request(&mut self, request: FrameRequest) -> u64;
    /// The newest picture finished since the last call, if any.
    fn take_frame(&mut self) -> Option<DisplayFrame>;
    /// What the source is working on.
    fn progress(&self) -> Progress;
    /// Whether a still picture is refined by a final supersampled pass (the CPU back
    /// end's last stage; on by default). Takes effect with the next request.
    fn set_final_pass(&mut self, _on: bool) {}
}

/// Fraction of a ray's light the viewer's ray cache may drop in its faintest samples
/// (`gargantua animate --cache-tolerance`'s default).
const CACHE_TOLERANCE: f64 = 1e-3;

/// Settings of the CPU back end's preview.
#[derive(Clone, Debug)]
pub struct PreviewSettings {
    /// Rows of the preview at least (the width follows the picture's aspect ratio, at
    /// least 160 columns).
    pub min_height: usize,
    /// Rows at most (the preview grows while frames stay within `budget_seconds`).
    pub max_height: usize,
    /// Target time of one preview frame.
    pub budget_seconds: f64,
    /// Integrator tolerance of the preview (pictures use `image.tolerance`, 10⁻⁶ by
    /// default); the preview uses the looser of the two.
    pub tolerance: f64,
    /// Coarseness of the gas sampling (see `emission::emitters::Emitters::coarseness`).
    pub coarseness: f64,
    /// Noise octaves at most: the finest octaves are below a preview pixel anyway.
    pub max_octaves: u32,
    /// Samples per pixel of the last stage when the scene asks for one.
    pub refine_spp: u32,
    /// Target time of one re-shaded frame while interacting (a ray cache shades every
    /// k-th pixel when the whole picture would take longer).
    pub reshade_budget_seconds: f64,
    /// Largest ray cache kept for re-shading, in bytes (0: none; larger scenes are
    /// rendered as before).
    pub cache_bytes: usize,
}

impl Default for PreviewSettings {
    fn default() -> Self {
        PreviewSettings {
            min_height: 90,
            max_height: 270,
            budget_seconds: 0.07,
            tolerance: 1e-4,
            coarseness: 4.0,
            max_octaves: 3,
            refine_spp: 4,
            reshade_budget_seconds: 0.1,
            cache_bytes: 1 << 30,
        }
    }
}

/// One stage of a job: size, samples and whether it uses preview accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StagePlan {
    pub stage: Stage,
    pub width: usize,
    pub height: usize,
    pub spp: u32,
}

/// The stages the CPU back end renders for a picture of `full_w × full_h`, given the
/// preview height chosen for this machine.
pub fn plan_stages(
    full_w: usize,
    full_h: usize,
    scene_spp: u32,
    preview_height: usize,
    settings: &PreviewSettings,
    interacting: bool,
) -> Vec<StagePlan> {
    let aspect = full_w as f64 / full_h.max(1) as f64;
    // At least 160 × 90 (or the full size, if smaller), in the picture's aspect ratio.
    let mut ph = preview_height.max(90);
    let mut pw = (ph as f64 * aspect).round() as usize;
    if pw < 160 {
        pw = 160;
        ph = (160.0 / aspect).round() as usize;
    }
    let (pw, ph) = if pw >= full_w || ph >= full_h {
        (full_w.max(1), full_h.max(1))
    } else {
        (pw, ph)
    };
    let mut plan = vec![StagePlan {
        stage: Stage::Preview,
        width: pw,
        height: ph,
        spp: 1,
    }];
    if interacting {
        return plan;
    }
    if full_h >= 4 * ph {
        plan.push(StagePlan {
            stage: Stage::Half,
            width: (full_w / 2).max(1),
            height: (full_h / 2).max(1),
            spp: 1,
        });
    }
    plan.push(StagePlan {
        stage: Stage::Full,
        width: full_w,
        height: full_h,
        spp: 1,
    });
    let spp = if scene_spp > 1 {
        scene_spp
    } else {
        settings.refine_spp
    };
    if spp > 1 {
        plan.push(StagePlan {
            stage: Stage::Supersampled,
            width: full_w,
            height: full_h,
            spp,
        });
    }
    plan
}

/// The scene a stage renders: its size and samples, and for the preview the looser
/// tolerance and fewer noise octaves.
pub fn stage_scene(scene: &Scene, plan: &StagePlan, settings: &PreviewSettings) -> Scene {
    let mut s = scene.clone();
    s.image.width = plan.width as u32;
    s.image.height = plan.height as u32;
    s.image.spp = plan.spp;
    if plan.stage == Stage::Preview {
        s.image.tolerance = s.image.tolerance.max(settings.tolerance);
        s.disk.noise.octaves = s.disk.noise.octaves.min(settings.max_octaves);
    }
    s
}

/// Builds the renderer of a stage.
pub fn stage_renderer(
    scene: &Scene,
    plan: &StagePlan,
    settings: &PreviewSettings,
) -> Result<Renderer, String> {
    let s = stage_scene(scene, plan, settings);
    let mut renderer = Renderer::new(&s)?;
    if plan.stage == Stage::Preview {
        renderer.emitters.coarseness = settings.coarseness;
    }
    // Adaptive refinement belongs to the finished picture: the full-size stages.
    if matches!(plan.stage, Stage::Preview | Stage::Half) {
        renderer = renderer.without_refinement();
    }
    Ok(renderer)
}

/// Renders every row of `renderer` in parallel (with its adaptive refinement, as
/// `gargantua render`), giving up (returning `None`) as soon as `keep_going` says so;
/// rows already started finish, rows not started are skipped. `rows_done` counts the
/// rows (the refinement as the second half, see `Renderer::render_until`).
pub fn render_cancellable(
    renderer: &Renderer,
    keep_going: &(dyn Fn() -> bool + Sync),
    rows_done: &AtomicUsize,
) -> Option<Frame> {
    let frame = renderer.render_while(keep_going, &|d| {
        rows_done.fetch_max(d, Ordering::Relaxed);
    })?;
    keep_going().then_some(frame)
}

/// Post-processes a film (exposure, bloom) and tone-maps it to 8-bit sRGB.
pub fn to_display(mut frame: Frame, scene: &Scene) -> (Vec<u8>, Stats) {
    render::post::post_process(&mut frame, &scene.post);
    (
        render::display::to_srgb8(&frame.rgb, scene.post.tone_map),
        frame.stats,
    )
}

/// The newest request for a frame source's worker thread, and the signal that the source
/// is gone. A newer request replaces one not yet taken up (the window asks on every mouse
/// move; only the newest picture matters).
pub(crate) struct JobQueue {
    job: Mutex<Option<(u64, FrameRequest)>>,
    wake: Condvar,
    closed: std::sync::atomic::AtomicBool,
}

impl JobQueue {
    pub(crate) fn new() -> Self {
        JobQueue {
            job: Mutex::new(None),
            wake: Condvar::new(),
            closed: std::sync::atomic::AtomicBool::new(false),
        }
    }

    /// Posts request `generation`; `under_lock` runs while the queue is locked, so the
    /// worker cannot take the job in between (a stop meant for the frame in flight must
    /// not hit the next one).
    pub(crate) fn post(&self, generation: u64, request: FrameRequest, under_lock: impl FnOnce()) {
        let mut job = self.job.lock().unwrap();
        *job = Some((generation, request));
        under_lock();
        drop(job);
        self.wake.notify_all();
    }

    /// Ends the worker's [`JobQueue::wait`].
    pub(crate) fn close(&self) {
        self.closed.store(true, Ordering::SeqCst);
        self.wake.notify_all();
    }

    pub(crate) fn is_closed(&self) -> bool {
        self.closed.load(Ordering::SeqCst)
    }

    /// Blocks until a request is posted and takes it (`on_take` runs under the lock), or
    /// returns `None` once the queue is closed. `on_idle` runs, under the lock, whenever
    /// the worker finds nothing to do before it sleeps.
    pub(crate) fn wait(
        &self,
        on_take: impl Fn(&FrameRequest),
        on_idle: impl Fn(),
    ) -> Option<(u64, FrameRequest)> {
        let mut job = self.job.lock().unwrap();
        loop {
            if self.is_closed() {
                return None;
            }
            if let Some(j) = job.take() {
                on_take(&j.1);
                return Some(j);
            }
            on_idle();
            job = self.wake.wait(job).unwrap();
        }
    }
}

/// What a worker hands the UI: the newest finished frame, the stage in work, its rows
/// done (counted without a lock, as rows finish in parallel) and the newest error.
#[derive(Default)]
pub(crate) struct Outbox {
    pub(crate) done: Mutex<Option<DisplayFrame>>,
    pub(crate) progress: Mutex<Progress>,
    pub(crate) rows_done: AtomicUsize,
    pub(crate) error: Mutex<Option<String>>,
}

impl Outbox {
    /// The progress as the UI shows it: the stage's, with its rows done and the error.
    pub(crate) fn progress(&self) -> Progress {
        let mut p = self.progress.lock().unwrap().clone();
        p.rows_done = self.rows_done.load(Ordering::Relaxed);
        p.error = self.error.lock().unwrap().clone();
        p
    }
}

struct Shared {
    /// Bumped by every request; rows of older requests are skipped.
    generation: AtomicU64,
    queue: JobQueue,
    out: Outbox,
    /// Preview height that fits the time budget on this machine (adapted as frames come).
    preview_height: AtomicUsize,
    /// Whether still pictures get the supersampled stage.
    final_pass: std::sync::atomic::AtomicBool,
}

/// The CPU back end: a worker thread that renders the newest request in stages, rows in
/// parallel on rayon's pool, and drops a stage as soon as a newer request arrives.
pub struct CpuProgressive {
    shared: Arc<Shared>,
    worker: Option<std::thread::JoinHandle<()>>,
    next_generation: u64,
}

impl CpuProgressive {
    /// Starts the worker. `on_frame` is called (from the worker) whenever a picture is
    /// finished, e.g. to make the window repaint.
    pub fn new(settings: PreviewSettings, on_frame: Box<dyn Fn() + Send + Sync>) -> Self {
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            queue: JobQueue::new(),
            out: Outbox::default(),
            preview_height: AtomicUsize::new(settings.min_height),
            final_pass: std::sync::atomic::AtomicBool::new(true),
        });
        let worker_shared = shared.clone();
        let worker = std::thread::Builder::new()
            .name("cpu-frames".into())
            .spawn(move || worker_loop(&worker_shared, &settings, &*on_frame))
            .expect("cannot start the render thread");
        CpuProgressive {
            shared,
            worker: Some(worker),
            next_generation: 0,
        }
    }

    /// The preview height in use now (adapted to the machine's speed).
    pub fn preview_height(&self) -> usize {
        self.shared.preview_height.load(Ordering::Relaxed)
    }
}

impl Drop for CpuProgressive {
    fn drop(&mut self) {
        self.shared.generation.fetch_add(1, Ordering::SeqCst);
        self.shared.queue.close();
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

impl FrameSource for CpuProgressive {
    fn name(&self) -> String {
        format!(
            "CPU ({} threads, progressive)",
            rayon::current_num_threads()
        )
    }

    fn request(&mut self, request: FrameRequest) -> u64 {
        self.next_generation += 1;
        let generation = self.next_generation;
        // Publish the generation first: rows of the old job stop as soon as they see it.
        self.shared.generation.store(generation, Ordering::SeqCst);
        self.shared.queue.post(generation, request, || {});
        generation
    }

    fn take_frame(&mut self) -> Option<DisplayFrame> {
        self.shared.out.done.lock().unwrap().take()
    }

    fn progress(&self) -> Progress {
        self.shared.out.progress()
    }

    fn set_final_pass(&mut self, on: bool) {
        self.shared.final_pass.store(on, Ordering::Relaxed);
    }
}

/// The ray cache of the last full-size picture, and what re-shading it costs.
#[derive(Default)]
struct Reshader {
    cache: Option<ShadingCache>,
    /// Seconds one whole re-shaded frame took (measured; picks the interactive step).
    whole_frame_seconds: f64,
    /// The scene (geometry) whose cache would not fit `cache_bytes`: not tried again.
    too_large: Option<Scene>,
}

impl Reshader {
    /// Every how many pixels an interactive re-shade keeps within `budget` seconds,
    /// from the cost of the last whole frame (cost ∝ pixels ∝ 1/step²).
    fn step_within(&self, budget: f64) -> usize {
        if !(self.whole_frame_seconds > budget) {
            return 1;
        }
        (self.whole_frame_seconds / budget).sqrt().ceil() as usize
    }

    /// Whether a cache is worth building for `scene`: it has gas to re-shade and is not
    /// known to be too large.
    fn may_cache(&self, scene: &Scene, settings: &PreviewSettings) -> bool {
        settings.cache_bytes > 0
            && render::reshade::check_shading_only(std::slice::from_ref(scene)).is_ok()
            && self.too_large.as_ref().is_none_or(|s| {
                render::reshade::check_shading_only(&[s.clone(), scene.clone()]).is_err()
            })
    }
}

/// Shades `scene` from the cache (every `step`-th pixel, rows begun while `go` holds) and
/// publishes it as `stage`, begun at `started` (the trace included, for a picture that
/// built the cache).
fn publish_reshade(
    shared: &Shared,
    reshader: &mut Reshader,
    scene: &Scene,
    (stage, step, started): (Stage, usize, Instant),
    (generation, go): (u64, &(dyn Fn() -> bool + Sync)),
    on_frame: &(dyn Fn() + Send + Sync),
) -> Result<(), CacheError> {
    let Some(cache) = &reshader.cache else {
        return Err(CacheError::Scene("no ray cache".into()));
    };
    let start = Instant::now();
    let frame = cache.shade_every_while(scene, step, go)?;
    let (width, height) = (frame.width, frame.height);
    let mut shown = scene.clone();
    shown.image.width = width as u32;
    shown.image.height = height as u32;
    let (rgb8, stats) = to_display(frame, &shown);
    // A decimated frame measures the whole frame's cost too (∝ pixels shaded).
    reshader.whole_frame_seconds = start.elapsed().as_secs_f64() * (step * step) as f64;
    let seconds = started.elapsed().as_secs_f64();
    *shared.out.done.lock().unwrap() = Some(DisplayFrame {
        width,
        height,
        rgb8,
        generation,
        stage,
        spp: scene.image.spp,
        seconds,
        stats,
        notes: cache.notes().to_vec(),
    });
    on_frame();
    Ok(())
}

fn worker_loop(shared: &Shared, settings: &PreviewSettings, on_frame: &(dyn Fn() + Send + Sync)) {
    let mut reshader = Reshader::default();
    loop {
        let Some((generation, request)) = shared.queue.wait(
            |_| {},
            || *shared.out.progress.lock().unwrap() = Progress::default(),
        ) else {
            return;
        };
        let keep_going =
            || shared.generation.load(Ordering::Relaxed) == generation && !shared.queue.is_closed();
        // Frames that are finished even when a newer request arrives (see below).
        let open = || !shared.queue.is_closed();
        *shared.out.error.lock().unwrap() = None;
        let scene = &request.scene;
        let mut plan = plan_stages(
            scene.image.width as usize,
            scene.image.height as usize,
            scene.image.spp,
            shared.preview_height.load(Ordering::Relaxed),
            settings,
            request.interacting,
        );
        if !shared.final_pass.load(Ordering::Relaxed) {
            plan.retain(|p| p.stage != Stage::Supersampled);
        }
        // A scene that differs from the cached one in shading-only keys (an azimuth
        // drag, a playing clock, a colour) is shaded from the cache: no ray is traced.
        // While interacting, that frame is all; a still picture then goes on to the
        // supersampled stage.
        // The cache holds the full-size stage's rays: one uniform sample per pixel.
        let full = stage_scene(
            scene,
            &StagePlan {
                stage: Stage::Full,
                width: scene.image.width as usize,
                height: scene.image.height as usize,
                spp: 1,
            },
            settings,
        );
        if reshader.cache.as_ref().is_some_and(|c| c.serves(&full)) {
            let step = if request.interacting {
                reshader.step_within(settings.reshade_budget_seconds)
            } else {
                1
            };
            *shared.out.progress.lock().unwrap() = Progress {
                stage: Some(Stage::Reshaded),
                rows_done: 0,
                rows_total: (scene.image.height as usize).div_ceil(step),
                started: Some(Instant::now()),
                error: None,
            };
            // An interactive frame (every k-th pixel, within its budget) is finished, like
            // a preview; a whole frame gives way to a newer request at once.
            let go: &(dyn Fn() -> bool + Sync) = if step > 1 { &open } else { &keep_going };
            match publish_reshade(
                shared,
                &mut reshader,
                &full,
                (Stage::Reshaded, step, Instant::now()),
                (generation, go),
                on_frame,
            ) {
                Ok(()) => plan.retain(|p| p.stage == Stage::Supersampled && !request.interacting),
                Err(CacheError::Interrupted) => plan.clear(),
                Err(e) => *shared.out.error.lock().unwrap() = Some(e.to_string()),
            }
        }
        for step in plan {
            if !keep_going() {
                break;
            }
            shared.out.rows_done.store(0, Ordering::Relaxed);
            *shared.out.progress.lock().unwrap() = Progress {
                stage: Some(step.stage),
                rows_done: 0,
                rows_total: step.height,
                started: Some(Instant::now()),
                error: None,
            };
            let start = Instant::now();
            // The full-size picture is traced into a ray cache and shaded from it, so that
            // the next azimuth drag or clock tick is a re-shade.
            if step.stage == Stage::Full && reshader.may_cache(scene, settings) {
                reshader.cache = None;
                let cached = ShadingCache::build(
                    &full,
                    scene.disk.opacity,
                    CACHE_TOLERANCE,
                    settings.cache_bytes,
                    &keep_going,
                    &|d| {
                        shared.out.rows_done.fetch_max(d, Ordering::Relaxed);
                    },
                );
                match cached {
                    Ok(c) => {
                        reshader.cache = Some(c);
                        match publish_reshade(
                            shared,
                            &mut reshader,
                            &full,
                            (Stage::Full, 1, start),
                            (generation, &keep_going),
                            on_frame,
                        ) {
                            Ok(()) => continue,
                            Err(CacheError::Interrupted) => break,
                            // Rendered in full instead.
                            Err(_) => {}
                        }
                    }
                    Err(CacheError::Interrupted) => break,
                    Err(CacheError::TooLarge { .. }) => reshader.too_large = Some(scene.clone()),
                    Err(_) => {}
                }
            }
            let renderer = match stage_renderer(scene, &step, settings) {
                Ok(r) => r,
                // The window validates scenes before asking; a renderer that still
                // refuses (e.g. an unreadable sky image) leaves the last picture up
                // and says why.
                Err(e) => {
                    *shared.out.error.lock().unwrap() = Some(e);
                    break;
                }
            };
            // A preview in flight is finished even when a newer request arrives: while
            // the user drags (or plays), requests come with every mouse move or paint,
            // faster than previews can be rendered, and cancelling each one would show
            // nothing at all. The newest request is taken up when this one is done, so
            // the picture lags by at most one preview. Refinement stages stop at once.
            let go: &(dyn Fn() -> bool + Sync) = if step.stage == Stage::Preview {
                &open
            } else {
                &keep_going
            };
            let Some(frame) = render_cancellable(&renderer, go, &shared.out.rows_done) else {
                break;
            };
            let stage_scene = stage_scene(scene, &step, settings);
            let (rgb8, stats) = to_display(frame, &stage_scene);
            let seconds = start.elapsed().as_secs_f64();
            if step.stage == Stage::Preview {
                adapt_preview(shared, settings, step.height, seconds);
            }
            if !go() {
                break;
            }
            *shared.out.done.lock().unwrap() = Some(DisplayFrame {
                width: step.width,
                height: step.height,
                rgb8,
                generation,
                stage: step.stage,
                spp: step.spp,
                seconds,
                stats,
                notes: renderer.emitters.notes.clone(),
            });
            on_frame();
            if !keep_going() {
                break;
            }
        }
        if keep_going() {
            *shared.out.progress.lock().unwrap() = Progress::default();
        }
    }
}

/// Grows or shrinks the preview so that a frame takes about the time budget: the cost
/// is proportional to the pixel count, i.e. to height² at a fixed aspect ratio.
fn adapt_preview(shared: &Shared, settings: &PreviewSettings, height: usize, seconds: f64) {
    if seconds <= 0.0 {
        return;
    }
    let ideal = height as f64 * (settings.budget_seconds / seconds).sqrt();
    // Move a quarter of the way there: single frames are noisy on a busy machine.
    let next = height as f64 + 0.25 * (ideal - height as f64);
    let next = (next.round() as usize).clamp(settings.min_height, settings.max_height);
    shared.preview_height.store(next, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_refine_to_full_size_and_supersampling() {
        let s = PreviewSettings::default();
        let plan = plan_stages(1280, 720, 1, 90, &s, false);
        let stages: Vec<Stage> = plan.iter().map(|p| p.stage).collect();
        assert_eq!(
            stages,
            [
                Stage::Preview,
                Stage::Half,
                Stage::Full,
                Stage::Supersampled
            ]
        );
        assert_eq!((plan[0].width, plan[0].height), (160, 90));
        assert_eq!((plan[2].width, plan[2].height), (1280, 720));
        assert_eq!(plan[3].spp, 4);
        let dragging = plan_stages(1280, 720, 1, 90, &s, true);
        assert_eq!(dragging.len(), 1);
        // A scene's own spp is kept for the last stage; tiny pictures skip the half stage.
        let small = plan_stages(64, 36, 9, 90, &s, false);
        assert_eq!((small[0].width, small[0].height), (64, 36));
        // A tall window: the preview keeps its aspect ratio, at least 160 wide.
        let tall = plan_stages(930, 735, 1, 90, &s, true);
        assert_eq!((tall[0].width, tall[0].height), (160, 126));
        let wide = plan_stages(1920, 540, 1, 90, &s, true);
        assert_eq!((wide[0].width, wide[0].height), (320, 90));
        assert_eq!(small.last().unwrap().spp, 9);
        assert!(small.iter().all(|p| p.stage != Stage::Half));
    }
}
