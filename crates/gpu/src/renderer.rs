//! The GPU renderer: buffers, pipelines, tiled dispatch, read-back, post-processing.

use crate::constants::{
    CARRY_TEXELS, COUNTERS, COUNTER_NAN, COUNTER_STEPS, COUNTER_SUSPENDED, TONE_ACES, TONE_NONE,
    TONE_REINHARD, WORKGROUP_SIZE,
};
use crate::context::{Gpu, GpuError};
use crate::layout::{Params, PostParams, Tile};
use crate::scene_data::{self, SceneData};
use render::renderer::{Frame, Stats};
use scene::{Channel, PostSection, ToneMapKind};
use spacetime::FateKind;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Wall time one dispatch should take: far below any driver watchdog (Windows resets a
/// GPU that runs a command for 2 s), long enough that the per-band overhead is small.
const TARGET_DISPATCH: Duration = Duration::from_millis(150);
/// Rows of the first band, before the first timing is known.
const FIRST_BAND_RAYS: usize = 4096;
/// Bytes of the trace's counters (`constants::COUNTERS` words).
const COUNTER_BYTES: u64 = COUNTERS as u64 * 4;

/// The counters of one band, indexed as the shader's `counters`.
type Counters = [u32; COUNTERS as usize];

/// How a render ended.
pub enum Outcome {
    Complete(Frame),
    /// Stopped between bands (the stop flag was raised).
    Interrupted {
        done: usize,
        total: usize,
    },
}

/// The post-processed film: linear colour after exposure and bloom (for EXR) and its
/// tone-mapped display version in [0, 1] (for PNG).
pub struct PostOutput {
    pub rgb: Vec<[f32; 3]>,
    pub display: Vec<[f32; 3]>,
}

/// Seconds spent, for benchmarks.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    pub trace: f64,
    pub post: f64,
}

/// A scene ready to render on the GPU.
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    width: usize,
    height: usize,
    spp: u32,
    trace_pipeline: wgpu::ComputePipeline,
    trace_bind: wgpu::BindGroup,
    tile_buffer: wgpu::Buffer,
    film_rgb: wgpu::Buffer,
    film_aux: wgpu::Buffer,
    counters: wgpu::Buffer,
    counters_read: wgpu::Buffer,
    /// Rows of a band whose suspended rays the carry buffer holds (software rasterisers;
    /// a band is never taller).
    carry_rows: usize,
    post_layout: wgpu::BindGroupLayout,
    post_pipelines: [wgpu::ComputePipeline; 4],
    /// Rows per band that keep a dispatch near [`TARGET_DISPATCH`] (adapted as it runs).
    band_rows: std::cell::Cell<usize>,
    /// The scene's buffers and their lengths (texels), for [`GpuRenderer::update`].
    scene_buffers: [(wgpu::Buffer, usize); 4],
    software: bool,
    /// Adaptive anti-aliasing after the first pass (`image.adaptive`), as on the CPU.
    refinement: Option<render::adaptive::Refinement>,
}

fn entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
const UNIFORM: wgpu::BufferBindingType = wgpu::BufferBindingType::Uniform;
const READ: wgpu::BufferBindingType = wgpu::BufferBindingType::Storage { read_only: true };
const WRITE: wgpu::BufferBindingType = wgpu::BufferBindingType::Storage { read_only: false };

fn bind(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout,
        entries: &entries,
    })
}

/// A buffer holding `contents` from the start.
fn upload(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage,
    })
}

fn storage(device: &wgpu::Device, label: &str, data: &[[f32; 4]]) -> wgpu::Buffer {
    let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
    upload(device, label, bytemuck::cast_slice(data), usage)
}

/// A buffer of `bytes`, not initialised.
fn buffer(
    device: &wgpu::Device,
    label: &str,
    bytes: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes,
        usage,
        mapped_at_creation: false,
    })
}

/// Storage the device writes and the host copies from and to.
const STORAGE_RW: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

fn film_buffer(device: &wgpu::Device, label: &str, pixels: usize) -> wgpu::Buffer {
    buffer(device, label, (pixels.max(1) * 16) as u64, STORAGE_RW)
}

fn pipelines(
    device: &wgpu::Device,
    source: String,
    layout: &wgpu::BindGroupLayout,
    entries: &[&str],
) -> Result<Vec<wgpu::ComputePipeline>, GpuError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("gargantua"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    let out = entries
        .iter()
        .map(|e| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(e),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(e),
                compilation_options: Default::default(),
                cache: None,
            })
        })
        .collect();
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Device(format!("shader: {e}")));
    }
    Ok(out)
}

impl GpuRenderer {
    /// Uploads a scene prepared by the CPU back end's [`render::Renderer`].
    pub fn new(gpu: &Gpu, cpu: &render::Renderer) -> Result<GpuRenderer, GpuError> {
        let software =
            gpu.info.device_type == wgpu::DeviceType::Cpu || gpu.info.name.contains("llvmpipe");
        let data: SceneData = scene_data::build(cpu, software)?;
        let device = gpu.device.clone();
        let queue = gpu.queue.clone();
        let (width, height) = (cpu.width(), cpu.height());
        let pixels = width * height;
        let limit = device.limits().max_storage_buffer_binding_size as usize;
        if pixels * 16 > limit {
            return Err(GpuError::Unsupported(format!(
                "{width} × {height} needs {} MiB film buffers, more than this device's {} MiB",
                (pixels * 16) >> 20,
                limit >> 20
            )));
        }
        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let params = upload(&device, "params", bytemuck::bytes_of(&data.params), uniform);
        let tile_size = std::mem::size_of::<Tile>() as u64;
        let tile_buffer = buffer(&device, "tile", tile_size, uniform);
        let tables = storage(&device, "tables", &data.tables);
        let blackbody = storage(&device, "blackbody", &data.blackbody);
        let sky = storage(&device, "sky", &data.sky_pixels);
        let film_rgb = film_buffer(&device, "film rgb", pixels);
        let film_aux = film_buffer(&device, "film aux", pixels);
        let counters = buffer(&device, "counters", COUNTER_BYTES, STORAGE_RW);
        // Suspended rays (software rasterisers only, `trace_share`): CARRY_TEXELS texels
        // for each pixel of a band, bands at most `carry_rows` tall.
        let carry_texel_bytes = CARRY_TEXELS as usize * 16;
        let carry_rows = if software {
            (scene_data::CARRY_BUFFER_BYTES / (width.max(1) * carry_texel_bytes))
                .clamp(1, height.max(1))
        } else {
            0
        };
        let carry = buffer(
            &device,
            "ray carry",
            ((width * carry_rows).max(1) * carry_texel_bytes) as u64,
            STORAGE_RW,
        );
        let read_back = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let counters_read = buffer(&device, "counters read", COUNTER_BYTES, read_back);
        let trace_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("trace"),
            entries: &[
                entry(0, UNIFORM),
                entry(1, UNIFORM),
                entry(2, READ),
                entry(3, READ),
                entry(4, READ),
                entry(5, WRITE),
                entry(6, WRITE),
                entry(7, WRITE),
                entry(8, WRITE),
            ],
        });
        let trace_pipeline = pipelines(
            &device,
            crate::shaders::trace_source(),
            &trace_layout,
            &["render_tile"],
        )?
        .remove(0);
        let trace_bind = bind(
            &device,
            &trace_layout,
            &[
                &params,
                &tile_buffer,
                &tables,
                &blackbody,
                &sky,
                &film_rgb,
                &film_aux,
                &counters,
                &carry,
            ],
        );
        let post_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("post"),
            entries: &[
                entry(0, UNIFORM),
                entry(1, READ),
                entry(2, READ),
                entry(3, WRITE),
                entry(4, WRITE),
                entry(5, WRITE),
                entry(6, WRITE),
                entry(7, READ),
            ],
        });
        let mut post = pipelines(
            &device,
            crate::shaders::post_source(),
            &post_layout,
            &["prepare", "blur_h", "blur_v", "combine"],
        )?;
        let post_pipelines = [
            post.remove(0),
            post.remove(0),
            post.remove(0),
            post.remove(0),
        ];
        let mut first =
            (FIRST_BAND_RAYS / (width * cpu.spp() as usize).max(1)).clamp(1, height.max(1));
        if software {
            first = first.min(carry_rows);
        }
        Ok(GpuRenderer {
            device,
            queue,
            width,
            height,
            spp: cpu.spp(),
            trace_pipeline,
            trace_bind,
            tile_buffer,
            film_rgb,
            film_aux,
            counters,
            counters_read,
            carry_rows,
            post_layout,
            post_pipelines,
            band_rows: std::cell::Cell::new(first),
            scene_buffers: [
                (params, 0),
                (tables, data.tables.len()),
                (blackbody, data.blackbody.len()),
                (sky, data.sky_pixels.len()),
            ],
            software,
            refinement: cpu.refinement(),
        })
    }

    /// Uploads a changed scene without rebuilding the pipelines (compiling the shaders
    /// is the slow part of [`GpuRenderer::new`]): for animation, where the scene time,
    /// the camera or emitter parameters change between frames. The image size, spp and
    /// the sizes of the tables must stay the same (else build a new renderer).
    pub fn update(&self, cpu: &render::Renderer) -> Result<(), GpuError> {
        if (cpu.width(), cpu.height(), cpu.spp(), cpu.refinement())
            != (self.width, self.height, self.spp, self.refinement)
        {
            return Err(GpuError::Unsupported(
                "the image size, spp or adaptive sampling changed: build a new GpuRenderer".into(),
            ));
        }
        let data = scene_data::build(cpu, self.software)?;
        let [(params, _), (tables, nt), (blackbody, nb), (sky, ns)] = &self.scene_buffers;
        if (
            data.tables.len(),
            data.blackbody.len(),
            data.sky_pixels.len(),
        ) != (*nt, *nb, *ns)
        {
            return Err(GpuError::Unsupported(
                "the emitters or skies changed shape: build a new GpuRenderer".into(),
            ));
        }
        self.queue
            .write_buffer(params, 0, bytemuck::bytes_of(&data.params));
        self.queue
            .write_buffer(tables, 0, bytemuck::cast_slice(&data.tables));
        self.queue
            .write_buffer(blackbody, 0, bytemuck::cast_slice(&data.blackbody));
        self.queue
            .write_buffer(sky, 0, bytemuck::cast_slice(&data.sky_pixels));
        Ok(())
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Device(e.to_string()))
    }

    /// Traces one band of rows and waits for it; returns the band's counters. The
    /// pixels' samples go in shares of [`GpuRenderer::samples_per_dispatch`], the sums
    /// carried in the film between them.
    fn trace_band(&self, y0: usize, rows: usize, refine: u32) -> Result<Counters, GpuError> {
        let spp = if refine > 0 {
            refine * refine
        } else {
            self.spp
        };
        let share = self.samples_per_dispatch().min(spp);
        let mut total: Counters = [0; COUNTERS as usize];
        let mut begin = 0;
        while begin < spp {
            let end = (begin + share).min(spp);
            let c = self.trace_share(y0, rows, refine, begin, end)?;
            for (t, v) in total.iter_mut().zip(c) {
                *t += v;
            }
            begin = end;
        }
        Ok(total)
    }

    /// Samples of a pixel one invocation traces: all of them on a hardware GPU, on a
    /// software rasteriser [`scene_data::SOFTWARE_SAMPLES_PER_DISPATCH`].
    fn samples_per_dispatch(&self) -> u32 {
        if self.software {
            scene_data::SOFTWARE_SAMPLES_PER_DISPATCH
        } else {
            u32::MAX
        }
    }

    /// Samples `begin..end` of each pixel of a band. On a software rasteriser an invocation
    /// spends at most [`scene_data::SOFTWARE_WORK_BUDGET`] units of work (steps and the
    /// emitters' samples, about one loop iteration each) in one dispatch and is then
    /// suspended, its ray's state kept in the carry buffer; further dispatches resume
    /// the suspended pixels until none is left. llvmpipe ends an invocation's loops after
    /// a fixed total of iterations (every step of every sample, with the emitters' own
    /// loops inside them), and a ray cut off that way vanished without a fate:
    /// hydrogen-3-2-1's 16-sample refinement lost 5 076 of its 10 880 rays, and a barely
    /// naked hole's rays, which wind through its throat for ~10⁴ steps, 11 324 of 58 000
    /// at a = 1.0001 from 30 M. The counters are the sums over the dispatches.
    fn trace_share(
        &self,
        y0: usize,
        rows: usize,
        refine: u32,
        begin: u32,
        end: u32,
    ) -> Result<Counters, GpuError> {
        let budget = if self.software {
            scene_data::SOFTWARE_WORK_BUDGET
        } else {
            0
        };
        let mut total: Counters = [0; COUNTERS as usize];
        let mut resume = 0;
        // Every dispatch moves each suspended pixel on by a budget's work (a step at
        // least), and each of its rays ends within max_steps + max_rejected steps: a
        // bound on the dispatches a band needs.
        let most = 2 + (end - begin) * 2 * scene_data::GPU_MAX_STEPS as u32;
        for _ in 0..most {
            let c = self.dispatch_share(y0, rows, refine, [begin, end], resume, budget)?;
            for (t, v) in total.iter_mut().zip(c) {
                *t += v;
            }
            if c[COUNTER_SUSPENDED as usize] == 0 {
                total[COUNTER_SUSPENDED as usize] = 0;
                return Ok(total);
            }
            resume = 1;
        }
        Err(GpuError::Device(format!(
            "pixels still suspended after {most} dispatches of rows {y0}..{}",
            y0 + rows
        )))
    }

    /// One dispatch over a band's samples `sample_begin..sample_end`, or (with `resume`)
    /// over the pixels the previous one suspended.
    fn dispatch_share(
        &self,
        y0: usize,
        rows: usize,
        refine: u32,
        [sample_begin, sample_end]: [u32; 2],
        resume: u32,
        work_budget: u32,
    ) -> Result<Counters, GpuError> {
        let tile = Tile {
            y0: y0 as u32,
            rows: rows as u32,
            refine,
            sample_begin,
            sample_end,
            resume,
            work_budget,
            _pad0: 0,
        };
        self.queue
            .write_buffer(&self.tile_buffer, 0, bytemuck::bytes_of(&tile));
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        enc.clear_buffer(&self.counters, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("trace"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.trace_pipeline);
            pass.set_bind_group(0, &self.trace_bind, &[]);
            pass.dispatch_workgroups(
                (self.width as u32).div_ceil(WORKGROUP_SIZE),
                (rows as u32).div_ceil(WORKGROUP_SIZE),
                1,
            );
        }
        enc.copy_buffer_to_buffer(&self.counters, 0, &self.counters_read, 0, COUNTER_BYTES);
        self.queue.submit([enc.finish()]);
        let words = self.read(&self.counters_read, COUNTER_BYTES)?;
        let mut out: Counters = [0; COUNTERS as usize];
        out.copy_from_slice(&words);
        Ok(out)
    }

    /// Maps a MAP_READ buffer and returns its first `bytes` as u32 words.
    fn read(&self, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u32>, GpuError> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, 0..bytes, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|e| GpuError::Device(e.to_string()))?
            .map_err(|e| GpuError::Device(e.to_string()))?;
        let words = {
            let view = buffer
                .get_mapped_range(0..bytes)
                .map_err(|e| GpuError::Device(e.to_string()))?;
            bytemuck::cast_slice::<u8, u32>(&view).to_vec()
        };
        buffer.unmap();
        Ok(words)
    }

    /// Copies a device buffer of `pixels` vec4 texels back to the host.
    fn read_texels(&self, src: &wgpu::Buffer) -> Result<Vec<[f32; 4]>, GpuError> {
        let bytes = (self.width * self.height).max(1) as u64 * 16;
        let read_back = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let staging = buffer(&self.device, "staging", bytes, read_back);
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, bytes);
        self.queue.submit([enc.finish()]);
        let words = self.read(&staging, bytes)?;
        Ok(bytemuck::cast_slice::<u32, [f32; 4]>(&words).to_vec())
    }

    /// Traces every band of the first pass into the film on the device, calling
    /// `progress(rows_done)` after each; stops early (returning the rows done) when
    /// `stop` is raised.
    pub fn trace(
        &self,
        stop: &AtomicBool,
        progress: &dyn Fn(usize),
    ) -> Result<(usize, Stats), GpuError> {
        let per_row = self.width as u64 * self.spp as u64;
        self.trace_pass(
            0,
            &|y0, rows| (y0..y0 + rows).map(|_| per_row).sum(),
            stop,
            progress,
        )
    }

    /// One pass over every band: the first (`refine` = 0) or the refinement with
    /// `refine` strata per side; `expected(y0, rows)` is the number of rays a band
    /// launches.
    fn trace_pass(
        &self,
        refine: u32,
        expected: &dyn Fn(usize, usize) -> u64,
        stop: &AtomicBool,
        progress: &dyn Fn(usize),
    ) -> Result<(usize, Stats), GpuError> {
        let mut stats = Stats {
            spp: self.spp,
            ..Default::default()
        };
        let mut y = 0;
        while y < self.height {
            if stop.load(Ordering::Relaxed) {
                return Ok((y, stats));
            }
            let rows = self.band_rows.get().min(self.height - y);
            let want = expected(y, rows);
            if want == 0 {
                y += rows;
                progress(y);
                continue;
            }
            let t0 = Instant::now();
            let c = self.trace_band(y, rows, refine)?;
            let dt = t0.elapsed();
            // Adapt the band to the device: aim at TARGET_DISPATCH per band, growing by at
            // most 4× at a time (the next rows may be slower than these).
            let per_row = dt.as_secs_f64() / rows as f64;
            let ideal = (TARGET_DISPATCH.as_secs_f64() / per_row.max(1e-9)) as usize;
            let mut next = ideal.clamp(1, (4 * rows).max(1)).min(self.height.max(1));
            if self.software {
                next = next.min(self.carry_rows);
            }
            self.band_rows.set(next);
            // The first counters are the rays by fate code (`counters[res.fate]`).
            let mut band = render::FateCounts::default();
            for kind in FateKind::ALL {
                band[kind] = c[kind.code()] as u64;
            }
            let counted = band.total();
            // A ray that never reached its fate (a driver cut its loop short) counts as
            // an error, so the statistics show it.
            band[FateKind::Error] += want.saturating_sub(counted);
            stats.fates.add(&band);
            stats.rays += counted.max(want);
            stats.steps += c[COUNTER_STEPS as usize] as u64;
            stats.nan_pixels += c[COUNTER_NAN as usize] as u64;
            y += rows;
            progress(y);
        }
        Ok((y, stats))
    }

    /// Both passes into the film on the device: the first, then (with adaptive
    /// anti-aliasing) the refinement of the pixels `render::adaptive` picks from the
    /// first pass's colours and fates, read back for the choice. `progress` counts the
    /// first pass as the first half of the rows when there is a refinement. `None`:
    /// stopped, after `done` of `total` rows.
    fn render_film(
        &self,
        stop: &AtomicBool,
        progress: &dyn Fn(usize),
    ) -> Result<Result<Stats, (usize, usize)>, GpuError> {
        let h = self.height;
        let half = |y: usize| if self.refinement.is_some() { y / 2 } else { y };
        let (done, mut stats) = self.trace(stop, &|y| progress(half(y)))?;
        if done < h {
            return Ok(Err((half(done), h)));
        }
        let Some(rf) = self.refinement else {
            return Ok(Ok(stats));
        };
        let n = self.width * h;
        let mut rgb = self.read_texels(&self.film_rgb)?;
        let colour: Vec<[f32; 3]> = rgb[..n].iter().map(|c| [c[0], c[1], c[2]]).collect();
        let fates: Vec<u8> = rgb[..n].iter().map(|c| c[3] as u8).collect();
        let mask = rf.mask(&colour, &fates, self.width, h);
        // The fates have served: film_rgb.w now carries the mask to the refinement pass.
        let mut per_row = vec![0u64; h];
        for (i, &m) in mask.iter().enumerate() {
            rgb[i][3] = if m { 1.0 } else { 0.0 };
            per_row[i / self.width] += m as u64;
        }
        let refined: u64 = per_row.iter().sum();
        if refined > 0 {
            self.queue
                .write_buffer(&self.film_rgb, 0, bytemuck::cast_slice(&rgb[..n]));
            let spp2 = rf.spp() as u64;
            let (done, st) = self.trace_pass(
                rf.strata,
                &|y0, rows| per_row[y0..y0 + rows].iter().sum::<u64>() * spp2,
                stop,
                &|y| progress(h / 2 + y * (h - h / 2) / h.max(1)),
            )?;
            if done < h {
                return Ok(Err((h / 2 + done * (h - h / 2) / h.max(1), h)));
            }
            render::renderer::merge(&mut stats, &st);
        }
        stats.refined = refined;
        stats.refined_spp = rf.spp();
        Ok(Ok(stats))
    }

    /// Renders the linear film (as the CPU's `Renderer::render`), tiled; the film also
    /// stays on the device for [`GpuRenderer::post`].
    pub fn render(&self, stop: &AtomicBool, progress: &dyn Fn(usize)) -> Result<Outcome, GpuError> {
        let stats = match self.render_film(stop, progress)? {
            Ok(stats) => stats,
            Err((done, total)) => return Ok(Outcome::Interrupted { done, total }),
        };
        let rgb = self.read_texels(&self.film_rgb)?;
        let aux = self.read_texels(&self.film_aux)?;
        let n = self.width * self.height;
        Ok(Outcome::Complete(Frame {
            width: self.width,
            height: self.height,
            rgb: rgb[..n].iter().map(|c| [c[0], c[1], c[2]]).collect(),
            bolometric: aux[..n].iter().map(|c| c[0]).collect(),
            redshift: aux[..n].iter().map(|c| c[1]).collect(),
            radius: aux[..n].iter().map(|c| c[2]).collect(),
            intensity: None,

            stats,
        }))
    }

    /// The set of fates of each pixel's samples after [`GpuRenderer::render`] (one bit
    /// per `FateKind` code, as `render::adaptive::fate_bit`; a refined pixel's are its
    /// refinement's), row-major: with one sample per pixel, each pixel's ray's fate.
    pub fn pixel_fates(&self) -> Result<Vec<u8>, GpuError> {
        let rgb = self.read_texels(&self.film_rgb)?;
        Ok(rgb[..self.width * self.height]
            .iter()
            .map(|c| c[3] as u32 as u8)
            .collect())
    }

    /// Runs the post-processing passes on the film held on the device and waits; with
    /// `read_back` the result is copied to the host. `bolometric` is the film's
    /// bolometric channel, needed only for `post.channel = "bolometric"` (its 99.5th
    /// percentile sets the grey scale, as on the CPU).
    pub fn post(
        &self,
        post: &PostSection,
        bolometric: Option<&[f32]>,
        read_back: bool,
    ) -> Result<Option<PostOutput>, GpuError> {
        let b = &post.bloom;
        let bloom = b.enabled && b.strength > 0.0 && b.passes > 0;
        let radius = (b.radius * self.height as f64).max(0.5) as f32;
        let kernel = if bloom {
            render::post::gaussian_kernel(
                radius,
                render::post::kernel_radius_cap(self.width, self.height),
            )
        } else {
            vec![1.0]
        };
        let knee = b.knee as f32;
        let grey_scale = match (post.channel, bolometric) {
            (Channel::Bolometric, Some(bol)) => render::post::bolometric_grey_scale(bol),
            (Channel::Bolometric, None) => {
                let aux = self.read_texels(&self.film_aux)?;
                let bol: Vec<f32> = aux.iter().map(|c| c[0]).collect();
                render::post::bolometric_grey_scale(&bol[..self.width * self.height])
            }
            _ => 0.0,
        };
        let q = PostParams {
            width: self.width as u32,
            height: self.height as u32,
            kernel_len: kernel.len() as u32,
            tone: match post.tone_map {
                ToneMapKind::Aces => TONE_ACES,
                ToneMapKind::Reinhard => TONE_REINHARD,
                ToneMapKind::None => TONE_NONE,
            },
            exposure_scale: (post.exposure as f32).exp2(),
            threshold: b.threshold as f32,
            knee,
            strength: if bloom { b.strength as f32 } else { 0.0 },
            grey_scale,
            int_knee: if knee.fract() == 0.0 && knee <= 64.0 {
                knee as i32
            } else {
                -1
            },
            _pad0: 0,
            _pad1: 0,
        };
        let pixels = self.width * self.height;
        let uniform = upload(
            &self.device,
            "post params",
            bytemuck::bytes_of(&q),
            wgpu::BufferUsages::UNIFORM,
        );
        let kernel_buf = upload(
            &self.device,
            "kernel",
            bytemuck::cast_slice(&kernel),
            wgpu::BufferUsages::STORAGE,
        );
        let base = film_buffer(&self.device, "base", pixels);
        let bloom_a = film_buffer(&self.device, "bloom a", pixels);
        let bloom_b = film_buffer(&self.device, "bloom b", pixels);
        let display = film_buffer(&self.device, "display", pixels);
        let group = bind(
            &self.device,
            &self.post_layout,
            &[
                &uniform,
                &self.film_rgb,
                &self.film_aux,
                &base,
                &bloom_a,
                &bloom_b,
                &display,
                &kernel_buf,
            ],
        );
        let (gx, gy) = (
            (self.width as u32).div_ceil(WORKGROUP_SIZE),
            (self.height as u32).div_ceil(WORKGROUP_SIZE),
        );
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("post"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &group, &[]);
            pass.set_pipeline(&self.post_pipelines[0]);
            pass.dispatch_workgroups(gx, gy, 1);
            if bloom && kernel.len() > 1 {
                for _ in 0..b.passes {
                    pass.set_pipeline(&self.post_pipelines[1]);
                    pass.dispatch_workgroups(gx, gy, 1);
                    pass.set_pipeline(&self.post_pipelines[2]);
                    pass.dispatch_workgroups(gx, gy, 1);
                }
            }
            pass.set_pipeline(&self.post_pipelines[3]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        self.queue.submit([enc.finish()]);
        if !read_back {
            self.wait()?;
            return Ok(None);
        }
        let rgb = self.read_texels(&base)?;
        let disp = self.read_texels(&display)?;
        Ok(Some(PostOutput {
            rgb: rgb[..pixels].iter().map(|c| [c[0], c[1], c[2]]).collect(),
            display: disp[..pixels].iter().map(|c| [c[0], c[1], c[2]]).collect(),
        }))
    }

    /// One frame without read-back, for benchmarks: the trace (all bands, and the
    /// adaptive refinement with its read-back of the first pass) and the post passes,
    /// each timed to completion.
    pub fn time_frame(&self, post: &PostSection) -> Result<Timings, GpuError> {
        let never = AtomicBool::new(false);
        let t0 = Instant::now();
        let _ = self.render_film(&never, &|_| {})?;
        let trace = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        self.post(post, None, false)?;
        Ok(Timings {
            trace,
            post: t1.elapsed().as_secs_f64(),
        })
    }
}

#[allow(dead_code)]
fn _assert_params_is_uniform_sized() {
    // Uniform buffers must be a multiple of 16 bytes.
    const _: () = assert!(std::mem::size_of::<Params>().is_multiple_of(16));
}
