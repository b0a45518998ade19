//! Runs parts of the shaders on the device at given points, so tests can hold them
//! against the CPU: the disk's noise (`emission::noise::Perlin`) and the closed-form Kerr
//! rays (`spacetime::kerr_rays`).

use crate::context::{Gpu, GpuError};
use crate::layout::Params;
use wgpu::util::DeviceExt;

const PROBE: &str = r#"
@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> values: array<f32>;
@group(0) @binding(3) var<uniform> F: vec4<f32>;

@compute @workgroup_size(64, 1, 1)
fn probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= arrayLength(&points)) {
        return;
    }
    let q = points[gid.x];
    values[gid.x] = fbm_periodic_x(q.xyz, i32(q.w), u32(F.x), F.y, F.z);
}
"#;

/// The probe shader: the shared declarations, the noise and the probe's entry point.
fn probe_source() -> String {
    format!(
        "{}\n{}\n{}",
        crate::shaders::prelude(),
        include_str!("noise.wgsl"),
        PROBE
    )
}

/// The shader's `fbm_periodic_x(p, period, octaves, lacunarity, gain)` with permutation
/// `perm` (packed as `Perlin::permutation_packed_u32`), at each `(x, y, z, period)`.
pub fn fbm_periodic_x(
    gpu: &Gpu,
    perm: &[u32; 64],
    points: &[[f32; 4]],
    octaves: u32,
    lacunarity: f32,
    gain: f32,
) -> Result<Vec<f32>, GpuError> {
    let mut params: Params = bytemuck::Zeroable::zeroed();
    for (i, w) in perm.iter().enumerate() {
        params.perm[i / 4][i % 4] = *w;
    }
    let f: [f32; 4] = [octaves as f32, lacunarity, gain, 0.0];
    let uniform = wgpu::BufferUsages::UNIFORM;
    run(
        gpu,
        &probe_source(),
        "probe",
        &[
            ((0, 0), bytemuck::bytes_of(&params), uniform),
            (
                (0, 1),
                bytemuck::cast_slice(points),
                wgpu::BufferUsages::STORAGE,
            ),
            ((0, 3), bytemuck::bytes_of(&f), uniform),
        ],
        (0, 2),
        points.len(),
        points.len(),
    )
}

const CLOSED_FORM_PROBE: &str = r#"
@group(1) @binding(0) var<storage, read> cf_in: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> cf_out: array<vec4<f32>>;

@compute @workgroup_size(64, 1, 1)
fn cf_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&cf_in) / 2u) {
        return;
    }
    let a = cf_in[2u * i];
    let b = cf_in[2u * i + 1u];
    let ray = closed_form_ray(a.xyz, b.xyz, a.w);
    var head = vec4<f32>(0.0);
    var tail = vec4<f32>(0.0, 0.0, 0.0, -1.0);
    if (ray.ok) {
        head.x = 1.0;
        head.y = select(0.0, 1.0, ray.escapes);
        head.z = ray.s_end;
        var s = 0.0;
        var n = 0u;
        loop {
            s = cf_crossing(ray, n);
            if (s >= BIG || n >= 1000u) {
                break;
            }
            if (n == 0u) {
                tail.w = cf_radius(ray, s).x;
            }
            n = n + 1u;
        }
        head.w = f32(n);
        if (ray.escapes) {
            tail = vec4<f32>(cf_escape_direction(ray), tail.w);
        }
    }
    cf_out[2u * i] = head;
    cf_out[2u * i + 1u] = tail;
}
"#;

/// One ray of the shader's closed form (`kerr_rays.wgsl`, `closed_form_ray`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedFormRay {
    /// False: no closed form in f32 (the shader integrates this ray).
    pub ok: bool,
    pub escapes: bool,
    /// Mino time to the end (infinity or the horizon).
    pub mino_end: f32,
    /// Equatorial crossings before the end, and the radius of the first (−1: none).
    pub crossings: u32,
    pub first_crossing: f32,
    /// Escape direction (where it escapes).
    pub direction: [f32; 3],
}

/// The shader's closed form of each backward ray (Kerr–Schild Cartesian position,
/// covariant spatial momentum, k_t), in the spacetime and camera of `renderer`.
pub fn closed_form_rays(
    gpu: &Gpu,
    renderer: &render::Renderer,
    rays: &[([f32; 3], [f32; 3], f32)],
) -> Result<Vec<ClosedFormRay>, GpuError> {
    let input: Vec<[f32; 4]> = rays
        .iter()
        .flat_map(|(x, p, pt)| [[x[0], x[1], x[2], *pt], [p[0], p[1], p[2], 0.0]])
        .collect();
    let words = run_ray_probe(gpu, renderer, CLOSED_FORM_PROBE, "cf_probe", &input)?;
    Ok(words
        .chunks_exact(8)
        .map(|w| ClosedFormRay {
            ok: w[0] == 1.0,
            escapes: w[1] == 1.0,
            mino_end: w[2],
            crossings: w[3] as u32,
            first_crossing: w[7],
            direction: [w[4], w[5], w[6]],
        })
        .collect())
}

const STATE_PROBE: &str = r#"
@group(1) @binding(0) var<storage, read> st_in: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> st_out: array<vec4<f32>>;

@compute @workgroup_size(64, 1, 1)
fn state_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&st_in) / 2u) {
        return;
    }
    let a = st_in[2u * i];
    let b = st_in[2u * i + 1u];
    let ray = closed_form_ray(a.xyz, b.xyz, a.w);
    var head = vec4<f32>(0.0);
    var tail = vec4<f32>(0.0);
    if (ray.ok) {
        let st = cf_state(ray, b.w, cf_turning_piece(ray, false));
        if (st.ok) {
            head = vec4<f32>(st.x, 1.0);
            tail = vec4<f32>(st.p, cf_time(ray, st, b.w, cf_time_setup(ray)));
        }
    }
    st_out[2u * i] = head;
    st_out[2u * i + 1u] = tail;
}
"#;

/// The shader's closed-form state (`kerr_rays.wgsl`, `cf_state`) of each backward ray
/// (Kerr–Schild Cartesian position, covariant spatial momentum, k_t) at Mino time `s`
/// (unit energy, as `spacetime::kerr_rays`): Some((position, momentum, t̄ − t̄₀ by
/// `cf_time`)), or `None` where the shader has no closed form for it.
#[allow(clippy::type_complexity)]
pub fn closed_form_states(
    gpu: &Gpu,
    renderer: &render::Renderer,
    rays: &[([f32; 3], [f32; 3], f32, f32)],
) -> Result<Vec<Option<([f32; 3], [f32; 3], f32)>>, GpuError> {
    let input: Vec<[f32; 4]> = rays
        .iter()
        .flat_map(|(x, p, pt, s)| [[x[0], x[1], x[2], *pt], [p[0], p[1], p[2], *s]])
        .collect();
    let words = run_ray_probe(gpu, renderer, STATE_PROBE, "state_probe", &input)?;
    Ok(words
        .chunks_exact(8)
        .map(|w| (w[3] == 1.0).then(|| ([w[0], w[1], w[2]], [w[4], w[5], w[6]], w[7])))
        .collect())
}

/// Runs a closed-form probe (`probe`, entry `entry`, appended to the trace shader) with
/// the renderer's parameters, two input and two output vec4 per ray.
fn run_ray_probe(
    gpu: &Gpu,
    renderer: &render::Renderer,
    probe: &str,
    entry: &str,
    input: &[[f32; 4]],
) -> Result<Vec<f32>, GpuError> {
    let data = crate::scene_data::build(renderer, false)?;
    let source = format!("{}\n{}", crate::shaders::trace_source(), probe);
    let rays = input.len() / 2;
    run(
        gpu,
        &source,
        entry,
        &[
            (
                (0, 0),
                bytemuck::bytes_of(&data.params),
                wgpu::BufferUsages::UNIFORM,
            ),
            (
                (1, 0),
                bytemuck::cast_slice(input),
                wgpu::BufferUsages::STORAGE,
            ),
        ],
        (1, 1),
        rays * 8,
        rays,
    )
}

/// Compiles `source` and runs `entry` once per item (64 to a workgroup), with each input
/// buffer bound at its (group, binding) and the output (`out_words` f32) at `out`; returns
/// the output.
fn run(
    gpu: &Gpu,
    source: &str,
    entry: &str,
    inputs: &[((u32, u32), &[u8], wgpu::BufferUsages)],
    out: (u32, u32),
    out_words: usize,
    items: usize,
) -> Result<Vec<f32>, GpuError> {
    let device = &gpu.device;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(entry),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: None,
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Device(format!("probe shader: {e}")));
    }
    let bytes = (out_words * 4) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("values"),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("staging"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let buffers: Vec<((u32, u32), wgpu::Buffer)> = inputs
        .iter()
        .map(|(place, contents, usage)| {
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(entry),
                contents,
                usage: *usage,
            });
            (*place, buffer)
        })
        .collect();
    // (group, binding, buffer) of every binding.
    let mut places: Vec<(u32, u32, &wgpu::Buffer)> =
        buffers.iter().map(|((g, b), buf)| (*g, *b, buf)).collect();
    places.push((out.0, out.1, &output));
    let groups: Vec<wgpu::BindGroup> = (0..=places.iter().map(|p| p.0).max().unwrap_or(0))
        .map(|g| {
            let entries: Vec<wgpu::BindGroupEntry> = places
                .iter()
                .filter(|p| p.0 == g)
                .map(|p| wgpu::BindGroupEntry {
                    binding: p.1,
                    resource: p.2.as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &pipeline.get_bind_group_layout(g),
                entries: &entries,
            })
        })
        .collect();
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        for (g, group) in groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.dispatch_workgroups((items as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &staging, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::Device(e.to_string()))?;
    rx.recv()
        .map_err(|e| GpuError::Device(e.to_string()))?
        .map_err(|e| GpuError::Device(e.to_string()))?;
    let values = bytemuck::cast_slice::<u8, f32>(
        &staging
            .get_mapped_range(..)
            .map_err(|e| GpuError::Device(e.to_string()))?,
    )
    .to_vec();
    staging.unmap();
    Ok(values)
}

#[cfg(test)]
mod tests {
    #[test]
    fn probe_shaders_compile() {
        crate::shaders::validated(&super::probe_source());
        crate::shaders::validated(&format!(
            "{}\n{}",
            crate::shaders::trace_source(),
            super::CLOSED_FORM_PROBE
        ));
        crate::shaders::validated(&format!(
            "{}\n{}",
            crate::shaders::trace_source(),
            super::STATE_PROBE
        ));
    }
}
