// Seeded Improved Perlin noise (Perlin 2002) and its periodic fractal sum: a line-by-line
// port of emission::noise (the f32 instance `Perlin::noise3_periodic_x_f32` /
// `fbm_periodic_x_f32` is the reference): same permutation (uploaded from the CPU,
// packed four entries per word in P.perm), same gradient table, fade, lerp, octave
// offsets and evaluation order.

var<private> GRADIENTS: array<vec3<f32>, 16> = array<vec3<f32>, 16>(
    vec3<f32>(1.0, 1.0, 0.0), vec3<f32>(-1.0, 1.0, 0.0), vec3<f32>(1.0, -1.0, 0.0), vec3<f32>(-1.0, -1.0, 0.0),
    vec3<f32>(1.0, 0.0, 1.0), vec3<f32>(-1.0, 0.0, 1.0), vec3<f32>(1.0, 0.0, -1.0), vec3<f32>(-1.0, 0.0, -1.0),
    vec3<f32>(0.0, 1.0, 1.0), vec3<f32>(0.0, -1.0, 1.0), vec3<f32>(0.0, 1.0, -1.0), vec3<f32>(0.0, -1.0, -1.0),
    vec3<f32>(1.0, 1.0, 0.0), vec3<f32>(0.0, -1.0, 1.0), vec3<f32>(-1.0, 1.0, 0.0), vec3<f32>(0.0, -1.0, -1.0),
);

// OCTAVE_OFFSET (emission::noise::OCTAVE_OFFSET) and PERMUTATION_MASK come from
// crates/gpu/src/constants.rs.

fn perm(i: u32) -> u32 {
    let j = i & PERMUTATION_MASK;
    let word = P.perm[j >> 4u][(j >> 2u) & 3u];
    return (word >> ((j & 3u) * 8u)) & 255u;
}

fn fade(t: f32) -> f32 {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

fn nlerp(t: f32, a: f32, b: f32) -> f32 {
    return a + t * (b - a);
}

fn grad(hash: u32, x: f32, y: f32, z: f32) -> f32 {
    let g = GRADIENTS[hash & 15u];
    return g.x * x + g.y * y + g.z * z;
}

fn lattice(frac: vec3<f32>, xi0: u32, xi1: u32, yi: u32, zi: u32) -> f32 {
    let x = frac.x;
    let y = frac.y;
    let z = frac.z;
    let u = fade(x);
    let v = fade(y);
    let w = fade(z);
    let a = perm(xi0) + yi;
    let aa = perm(a) + zi;
    let ab = perm(a + 1u) + zi;
    let b = perm(xi1) + yi;
    let ba = perm(b) + zi;
    let bb = perm(b + 1u) + zi;
    let x1 = x - 1.0;
    let y1 = y - 1.0;
    let z1 = z - 1.0;
    return nlerp(w,
        nlerp(v,
            nlerp(u, grad(perm(aa), x, y, z), grad(perm(ba), x1, y, z)),
            nlerp(u, grad(perm(ab), x, y1, z), grad(perm(bb), x1, y1, z))),
        nlerp(v,
            nlerp(u, grad(perm(aa + 1u), x, y, z1), grad(perm(ba + 1u), x1, y, z1)),
            nlerp(u, grad(perm(ab + 1u), x, y1, z1), grad(perm(bb + 1u), x1, y1, z1))));
}

// Noise periodic in x with integer period (the x lattice index taken modulo period).
fn noise_periodic_x(p: vec3<f32>, period: i32) -> f32 {
    let fl = floor(p);
    let ix = i32(fl.x);
    var x0 = ix % period;
    if (x0 < 0) {
        x0 = x0 + period;
    }
    var x1 = x0 + 1;
    if (x1 == period) {
        x1 = 0;
    }
    let iy = i32(fl.y);
    let iz = i32(fl.z);
    let frac = p - fl;
    // u32(i32) keeps the bits (two's complement), so the mask wraps negative cells too.
    let m = PERMUTATION_MASK;
    return lattice(frac, u32(x0) & m, u32(x1) & m, u32(iy) & m, u32(iz) & m);
}

// Normalised fBm, periodic in x: octave i samples noise(p·λ^i + i·OCTAVE_OFFSET) with
// period round(period·λ^i) and weight gain^i; divided by Σ|gain^i|.
fn fbm_periodic_x(p: vec3<f32>, period: i32, octaves: u32, lacunarity: f32, gain: f32) -> f32 {
    var sum = 0.0;
    var norm = 0.0;
    var amp = 1.0;
    var freq = 1.0;
    for (var i = 0u; i < octaves; i = i + 1u) {
        let s = f32(i);
        let q = vec3<f32>(p.x * freq + s * OCTAVE_OFFSET.x, p.y * freq + s * OCTAVE_OFFSET.y,
            p.z * freq + s * OCTAVE_OFFSET.z);
        let octave_period = max(i32(round(f32(period) * freq)), 1);
        let n = noise_periodic_x(q, octave_period);
        sum = sum + amp * n;
        norm = norm + abs(amp);
        freq = freq * lacunarity;
        amp = amp * gain;
    }
    if (norm > 0.0) {
        return sum / norm;
    }
    return 0.0;
}
