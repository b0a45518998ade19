// Post-processing on the GPU, the same operations as media::output::post_process and
// render::post: (optionally grey from the bolometric channel) → exposure 2^stops →
// soft-knee bright pass on the max channel → `passes` × separable Gaussian (the CPU's
// normalised half kernel, clamp-to-edge) → image + strength × halo → tone map
// (color::ToneMap: ACES Narkowicz, Reinhard on Rec. 709 luminance with desaturation
// into the unit cube, or a clamp).

@group(0) @binding(0) var<uniform> Q: PostParams;
@group(0) @binding(1) var<storage, read> film_rgb: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> film_aux: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> base: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> bloom_a: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> bloom_b: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> display: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> kernel: array<f32>;

fn finite_p(v: f32) -> bool {
    return abs(v) <= 3.4e38;
}

fn pixel_index(gid: vec3<u32>) -> i32 {
    if (gid.x >= Q.width || gid.y >= Q.height) {
        return -1;
    }
    return i32(gid.y * Q.width + gid.x);
}

// post::Weighter::apply
fn bright_pass(px: vec3<f32>) -> vec3<f32> {
    if (!(finite_p(px.x) && finite_p(px.y) && finite_p(px.z))) {
        return vec3<f32>(0.0);
    }
    let c = max(px, vec3<f32>(0.0));
    let p = max(max(c.x, c.y), c.z);
    var w = 0.0;
    if (p >= Q.threshold) {
        w = 1.0;
    } else if (p > 0.0) {
        let x = p / Q.threshold;
        if (Q.int_knee >= 0) {
            w = 1.0;
            for (var i = 0; i < Q.int_knee; i = i + 1) {
                w = w * x;
            }
        } else {
            w = pow(x, Q.knee);
        }
    }
    return c * w;
}

@compute @workgroup_size(WORKGROUP_SIZE, WORKGROUP_SIZE, 1)
fn prepare(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = pixel_index(gid);
    if (i < 0) {
        return;
    }
    var c = film_rgb[i].xyz;
    if (Q.grey_scale > 0.0) {
        c = vec3<f32>(film_aux[i].x / Q.grey_scale);
    }
    c = c * Q.exposure_scale;
    base[i] = vec4<f32>(c, 0.0);
    bloom_a[i] = vec4<f32>(bright_pass(c), 0.0);
}

@compute @workgroup_size(WORKGROUP_SIZE, WORKGROUP_SIZE, 1)
fn blur_h(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = pixel_index(gid);
    if (i < 0) {
        return;
    }
    let row = i32(gid.y * Q.width);
    let last = i32(Q.width) - 1;
    let x = i32(gid.x);
    var sum = kernel[0] * bloom_a[i].xyz;
    for (var k = 1; k < i32(Q.kernel_len); k = k + 1) {
        let l = clamp(x - k, 0, last);
        let r = clamp(x + k, 0, last);
        sum = sum + kernel[k] * (bloom_a[row + l].xyz + bloom_a[row + r].xyz);
    }
    bloom_b[i] = vec4<f32>(sum, 0.0);
}

@compute @workgroup_size(WORKGROUP_SIZE, WORKGROUP_SIZE, 1)
fn blur_v(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = pixel_index(gid);
    if (i < 0) {
        return;
    }
    let w = i32(Q.width);
    let last = i32(Q.height) - 1;
    let y = i32(gid.y);
    let x = i32(gid.x);
    var sum = kernel[0] * bloom_b[i].xyz;
    for (var k = 1; k < i32(Q.kernel_len); k = k + 1) {
        let u = clamp(y - k, 0, last);
        let d = clamp(y + k, 0, last);
        sum = sum + kernel[k] * (bloom_b[u * w + x].xyz + bloom_b[d * w + x].xyz);
    }
    bloom_a[i] = vec4<f32>(sum, 0.0);
}

fn aces(x_in: f32) -> f32 {
    let x = max(x_in, 0.0);
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

fn rec709_luminance(c: vec3<f32>) -> f32 {
    return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
}

// color::srgb::clip_to_unit_cube: desaturate towards grey at constant luminance.
fn clip_to_unit_cube(c: vec3<f32>) -> vec3<f32> {
    let y = rec709_luminance(c);
    if (!(y > 0.0)) {
        return vec3<f32>(0.0);
    }
    if (y >= 1.0) {
        return vec3<f32>(1.0);
    }
    var s = 1.0;
    for (var k = 0; k < 3; k = k + 1) {
        let v = c[k];
        if (v < 0.0) {
            s = min(s, y / (y - v));
        } else if (v > 1.0) {
            s = min(s, (1.0 - y) / (v - y));
        }
    }
    return clamp(vec3<f32>(y) + s * (c - vec3<f32>(y)), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn tone_map(c: vec3<f32>) -> vec3<f32> {
    if (Q.tone == TONE_ACES) {
        return vec3<f32>(aces(c.x), aces(c.y), aces(c.z));
    }
    if (Q.tone == TONE_REINHARD) {
        let l = rec709_luminance(c);
        if (!(l > 0.0)) {
            return vec3<f32>(0.0);
        }
        if (!finite_p(l)) {
            return vec3<f32>(1.0);
        }
        return clip_to_unit_cube(c * (1.0 / (1.0 + l)));
    }
    return clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
}

@compute @workgroup_size(WORKGROUP_SIZE, WORKGROUP_SIZE, 1)
fn combine(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = pixel_index(gid);
    if (i < 0) {
        return;
    }
    var c = base[i].xyz;
    if (Q.strength > 0.0) {
        c = c + Q.strength * bloom_a[i].xyz;
        base[i] = vec4<f32>(c, 0.0);
    }
    display[i] = vec4<f32>(tone_map(c), 0.0);
}
