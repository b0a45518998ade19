//! Runs the shader's noise on the device at given points, so tests can hold it against
//! the CPU's `render::noise::Perlin` (the two must agree for the pictures to match).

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
    let device = &gpu.device;
    let source = probe_source();
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("noise probe"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("probe"),
        layout: None,
        module: &module,
        entry_point: Some("probe"),
        compilation_options: Default::default(),
        cache: None,
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Device(format!("probe shader: {e}")));
    }
    let mut params: Params = bytemuck::Zeroable::zeroed();
    for (i, w) in perm.iter().enumerate() {
        params.perm[i / 4][i % 4] = *w;
    }
    let init = |label, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    let p = init(
        "params",
        bytemuck::bytes_of(&params),
        wgpu::BufferUsages::UNIFORM,
    );
    let f: [f32; 4] = [octaves as f32, lacunarity, gain, 0.0];
    let fb = init("fbm", bytemuck::bytes_of(&f), wgpu::BufferUsages::UNIFORM);
    let pts = init(
        "points",
        bytemuck::cast_slice(points),
        wgpu::BufferUsages::STORAGE,
    );
    let bytes = (points.len() * 4) as u64;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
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
    let layout = pipeline.get_bind_group_layout(0);
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: p.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: pts.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: out.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: fb.as_entire_binding(),
            },
        ],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &staging, 0, bytes);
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
    fn probe_shader_compiles() {
        crate::shaders::validated(&super::probe_source());
    }
}
