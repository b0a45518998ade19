// Part of the ray-tracing shader (joined after trace.wgsl by crates/gpu/src/shaders.rs):
// the blackbody colour table and the skies' radiance, with their Doppler and
// gravitational shift.

// ---------------------------------------------------------------------------------------
// Colour (color::BlackbodyTable::lookup)

fn blackbody_rgb(t: f32) -> vec3<f32> {
    let last = f32(P.bb_len - 1u);
    var s: f32;
    if (t >= P.bb_t_max) {
        s = last;
    } else {
        s = (log(t) - P.bb_ln_t_min) / P.bb_ln_step;
        if (!(s == s)) {
            s = 0.0;
        }
        s = clamp(s, 0.0, last);
    }
    let i = min(u32(floor(s)), P.bb_len - 2u);
    let f = s - f32(i);
    let a = blackbody[i].xyz;
    let b = blackbody[i + 1u].xyz;
    return a + f * (b - a);
}

// color::BlackbodyTable::ln_luminance_interp: ln Y in ln T, extrapolated with the end
// slopes outside the table.
fn blackbody_ln_y(t: f32) -> f32 {
    let s = (log(t) - P.bb_ln_t_min) / P.bb_ln_step;
    var i = 0u;
    if (s >= 0.0) {
        i = min(u32(floor(min(s, f32(P.bb_len)))), P.bb_len - 2u);
    }
    let f = s - f32(i);
    let a = blackbody[i].w;
    let b = blackbody[i + 1u].w;
    return a + f * (b - a);
}

// emission::shift::Brightness::at: a blackbody at t against one at t_ref (ln Y(t_ref)
// from the host), Y(t)/Y(t_ref) or, with the bolometric law, (t/t_ref)⁴.
fn brightness_at(t: f32, t_ref: f32, ln_y_ref: f32) -> f32 {
    if (!(t > 0.0)) {
        return 0.0;
    }
    if (has(FLAG_SPECTRAL)) {
        return exp(blackbody_ln_y(t) - ln_y_ref);
    }
    let x = t / t_ref;
    return x * x * x * x;
}

// emission::shift::brightness_change: Y(gt)/Y(t), or g⁴.
fn brightness_change(t: f32, g: f32) -> f32 {
    if (g == 1.0) {
        return 1.0;
    }
    if (has(FLAG_SPECTRAL)) {
        return exp(blackbody_ln_y(g * t) - blackbody_ln_y(t));
    }
    let g2 = g * g;
    return g2 * g2;
}

// ---------------------------------------------------------------------------------------
// Skies (crates/emission/src/sky.rs)

fn hash(x_in: u32) -> u32 {
    var x = x_in;
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    x = x ^ (x >> 16u);
    return x;
}

fn unit(h: u32) -> f32 {
    return f32(h >> 8u) / 16777216.0;
}

fn cube_direction(face: u32, u: f32, v: f32) -> vec3<f32> {
    var d: vec3<f32>;
    switch face {
        case 0u: { d = vec3<f32>(1.0, u, v); }
        case 1u: { d = vec3<f32>(-1.0, u, v); }
        case 2u: { d = vec3<f32>(u, 1.0, v); }
        case 3u: { d = vec3<f32>(u, -1.0, v); }
        case 4u: { d = vec3<f32>(u, v, 1.0); }
        default: { d = vec3<f32>(u, v, -1.0); }
    }
    return normalize(d);
}

fn stars(d: vec3<f32>, k: u32, g_color: f32, g_bright: f32) -> vec3<f32> {
    let ad = abs(d);
    var face: u32;
    var u: f32;
    var v: f32;
    if (ad.x >= ad.y && ad.x >= ad.z) {
        face = select(1u, 0u, d.x > 0.0);
        u = d.y / ad.x;
        v = d.z / ad.x;
    } else if (ad.y >= ad.z) {
        face = select(3u, 2u, d.y > 0.0);
        u = d.x / ad.y;
        v = d.z / ad.y;
    } else {
        face = select(5u, 4u, d.z > 0.0);
        u = d.x / ad.z;
        v = d.y / ad.z;
    }
    let cells = P.sky_cells[k];
    let n = f32(cells);
    let ci = clamp(i32(floor((u + 1.0) * 0.5 * n)), 0, i32(cells) - 1);
    let cj = clamp(i32(floor((v + 1.0) * 0.5 * n)), 0, i32(cells) - 1);
    let sigma = P.sky_sigma[k];
    let inv_two_sigma2 = 0.5 / (sigma * sigma);
    let seed_hash = hash(P.sky_seed[k] * 0x9e3779b9u);
    var out = vec3<f32>(0.0);
    for (var dj = -1; dj <= 1; dj = dj + 1) {
        for (var di = -1; di <= 1; di = di + 1) {
            let i = ci + di;
            let j = cj + dj;
            if (i < 0 || j < 0 || i >= i32(cells) || j >= i32(cells)) {
                continue;
            }
            let id = (face * cells + u32(i)) * cells + u32(j);
            let h0 = hash(id ^ seed_hash);
            if (unit(h0) >= P.sky_probability[k]) {
                continue;
            }
            let h1 = hash(h0);
            let h2 = hash(h1);
            let h3 = hash(h2);
            let h4 = hash(h3);
            let su = -1.0 + 2.0 * (f32(i) + unit(h1)) / n;
            let sv = -1.0 + 2.0 * (f32(j) + unit(h2)) / n;
            let sd = cube_direction(face, su, sv);
            // |d − s|² = 2(1 − cos): the same quantity as the CPU's, without the
            // cancellation of 1 − cos in f32.
            let diff = d - sd;
            let ang2 = dot(diff, diff);
            let profile = exp(-ang2 * inv_two_sigma2);
            if (profile < 1e-6) {
                continue;
            }
            let flux = min(0.02 / (unit(h3) + 0.002), 10.0);
            let uh4 = unit(h4);
            let t = 2500.0 * pow(12.0, uh4 * uh4);
            let boost = brightness_change(t, g_bright);
            out = out + P.sky_brightness[k] * flux * profile * boost
                * blackbody_rgb(max(t * g_color, 1.0));
        }
    }
    return out;
}

fn sky_pixel(k: u32, xi: f32, yi: f32) -> vec3<f32> {
    let w = i32(P.sky_width[k]);
    let h = i32(P.sky_height[k]);
    var x = i32(xi) % w;
    if (x < 0) {
        x = x + w;
    }
    let y = clamp(i32(yi), 0, h - 1);
    return sky_pixels[P.sky_offset[k] + u32(y * w + x)].xyz;
}

fn sky_image(d: vec3<f32>, k: u32) -> vec3<f32> {
    let phi = atan2(d.y, d.x);
    let theta = acos(clamp(d.z, -1.0, 1.0));
    let turns = phi / TAU;
    let x = (turns - floor(turns)) * f32(P.sky_width[k]) - 0.5;
    let y = (theta / PI) * f32(P.sky_height[k]) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let a = sky_pixel(k, x0, y0);
    let b = sky_pixel(k, x0 + 1.0, y0);
    let c = sky_pixel(k, x0, y0 + 1.0);
    let e = sky_pixel(k, x0 + 1.0, y0 + 1.0);
    let top = a * (1.0 - fx) + b * fx;
    let bottom = c * (1.0 - fx) + e * fx;
    return P.sky_brightness[k] * (top * (1.0 - fy) + bottom * fy);
}

// emission::sky::grey_tint: the colour change of a 6500 K grey body seen with shift g.
fn grey_tint(g: f32) -> vec3<f32> {
    if (g == 1.0) {
        return vec3<f32>(1.0);
    }
    let shifted = blackbody_rgb(max(GREY_SKY_KELVIN * g, 1.0));
    let base = P.grey_base.xyz;
    return select(vec3<f32>(1.0), max(shifted / base, vec3<f32>(0.0)), base > vec3<f32>(0.0));
}

// Sky::radiance_shifted: colour temperatures × g_color, intensity changed as each
// blackbody's seen with g_bright (stars: a blackbody at T seen at g_color T; image and
// uniform skies: grey bodies of 6500 K).
fn sky_radiance(d: vec3<f32>, k: u32, g_color: f32, g_bright: f32) -> vec3<f32> {
    var boost = 1.0;
    if (g_bright != 1.0) {
        if (has(FLAG_SPECTRAL)) {
            boost = exp(blackbody_ln_y(GREY_SKY_KELVIN * g_bright) - P.grey_base.w);
        } else {
            let g2 = g_bright * g_bright;
            boost = g2 * g2;
        }
    }
    switch P.sky_kind[k] {
        case SKY_UNIFORM: { return vec3<f32>(P.sky_brightness[k]) * grey_tint(g_color) * boost; }
        case SKY_STARS: { return stars(d, k, g_color, g_bright); }
        case SKY_IMAGE: { return sky_image(d, k) * grey_tint(g_color) * boost; }
        default: { return vec3<f32>(0.0); }
    }
}

