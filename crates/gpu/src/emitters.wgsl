// Part of the ray-tracing shader (joined after sky.wgsl by crates/gpu/src/shaders.rs):
// the emitters gathered along each accepted step (volumetric disk with noise, thin
// disk, hydrogen orbital) and the step-size limits they impose.

// ---------------------------------------------------------------------------------------
// Emitters (crates/emission/src/emitters)

struct Acc {
    rgb: vec3<f32>,
    transmittance: f32,
    bolometric: f32,
    g_sum: f32,
    r_sum: f32,
    weight: f32,
}

// An accumulator before any emission: nothing gathered, everything transmitted.
fn acc_empty() -> Acc {
    var acc: Acc;
    acc.rgb = vec3<f32>(0.0);
    acc.transmittance = 1.0;
    acc.bolometric = 0.0;
    acc.g_sum = 0.0;
    acc.r_sum = 0.0;
    acc.weight = 0.0;
    return acc;
}

// Per-ray constants: k·u of the camera observer (the photon's energy at the camera), and
// the camera's Doppler factor against its reference observer, k·u / k·u_ref.
var<private> camera_energy: f32;
var<private> camera_doppler: f32;

// The loop iterations of the emitters' samples along the current ray's chords since the
// ray was last started or resumed: with its steps, the work trace_ray measures against
// a dispatch's budget (Tile.work_budget) on a software rasteriser.
var<private> emitter_work: u32;

// Linear interpolation in a table of cells + 1 rows seg_from r0 seg_to r1 at `offset`.
fn table_at(offset: u32, cells: u32, r0: f32, r1: f32, r: f32) -> vec4<f32> {
    let x = (r - r0) / (r1 - r0) * f32(cells);
    let i = min(u32(max(floor(x), 0.0)), cells - 1u);
    let f = x - f32(i);
    let a = tables[offset + i];
    let b = tables[offset + i + 1u];
    return a + f * (b - a);
}

// The same in ln r, rows at r0 (r1/r0)^(i/cells) (ThinEmitter::table_radius).
fn table_at_log(offset: u32, cells: u32, r0: f32, r1: f32, r: f32) -> vec4<f32> {
    let x = log(r / r0) / log(r1 / r0) * f32(cells);
    let i = min(u32(max(floor(x), 0.0)), cells - 1u);
    let f = x - f32(i);
    let a = tables[offset + i];
    let b = tables[offset + i + 1u];
    return a + f * (b - a);
}

// (E_gas, E_local, ok) for gas circling the z axis at Ω (emitters::photon_energies).
// Inside the ISCO (P.plunge = r_isco, E, L, on) the gas plunges with the ISCO's E and L
// (emission::gas::GasMotion::velocity): u = A ξ_t + B ξ_φ + C ∇r, G (A, B) = (−E, L),
// C = −√((−1 + AE − BL)/g^{rr}); with g^{μν} = η^{μν} − f l^μ l^ν (l^μ = (−1, l)),
// g^{rr} = |∇r|² − f (l·∇r)² and k_μ g^{μν} ∂_ν r = k·∇r + f (l·∇r)(k_t − l·k).
// Returns E_gas = k·u, or a negative number where the plunge leaves no timelike u.
fn plunge_energy(x: vec3<f32>, k: vec4<f32>, sheet: f32, r: f32, g_tt: f32, g_tp: f32,
    g_pp: f32, k_phi: f32) -> f32 {
    let e = P.plunge.y;
    let l = P.plunge.z;
    let det = g_tt * g_pp - g_tp * g_tp;
    let a = (-e * g_pp - l * g_tp) / det;
    let b = (l * g_tt + e * g_tp) / det;
    let killing = a * k.x + b * k_phi;
    let killing_norm = -a * e + b * l;
    let fl = kn_f_and_l(x, sheet);
    let a2 = P.spin * P.spin;
    let d = 2.0 * r * r - dot(x, x) + a2;
    let grad = vec3<f32>(x.x * r / d, x.y * r / d, x.z * (r * r + a2) / (r * d));
    let l_grad = dot(fl.xyz, grad);
    let g_rr = dot(grad, grad) - fl.w * l_grad * l_grad;
    let c2 = (-1.0 - killing_norm) / g_rr;
    if (c2 >= 0.0 && g_rr > 0.0) {
        let k_grad = dot(k.yzw, grad) + fl.w * l_grad * (k.x - dot(fl.xyz, k.yzw));
        return killing - sqrt(c2) * k_grad;
    }
    if (killing_norm < 0.0) {
        return killing / sqrt(-killing_norm);
    }
    return -1.0;
}

fn photon_energies(x: vec3<f32>, k: vec4<f32>, sheet: f32, r: f32, omega: f32) -> vec3<f32> {
    var g_tt = -1.0;
    var g_tp = 0.0;
    var g_pp = x.x * x.x + x.y * x.y;
    if (P.metric == METRIC_KERR_NEWMAN) {
        let fl = kn_f_and_l(x, sheet);
        g_tt = -1.0 + fl.w;
        g_tp = fl.w * (-x.y * fl.x + x.x * fl.y);
        let c = x.y * fl.x - x.x * fl.y;
        g_pp = g_pp + fl.w * c * c;
    } else if (P.metric == METRIC_ELLIS) {
        g_pp = g_pp * ellis_phi(x);
    }
    let k_phi = x.x * k.z - x.y * k.y;
    var omega_zamo = 0.0;
    if (g_pp > 1e-30) {
        omega_zamo = -g_tp / g_pp;
    }
    let n2_local = -(g_tt + 2.0 * omega_zamo * g_tp + omega_zamo * omega_zamo * g_pp);
    if (!(n2_local > 0.0)) {
        return vec3<f32>(0.0, 0.0, 0.0);
    }
    let e_local = (k.x + omega_zamo * k_phi) / sqrt(n2_local);
    var e_gas = e_local;
    if (P.plunge.w > 0.0 && r < P.plunge.x && P.metric == METRIC_KERR_NEWMAN) {
        let e = plunge_energy(x, k, sheet, r, g_tt, g_tp, g_pp, k_phi);
        if (e > 0.0) {
            e_gas = e;
        }
    } else {
        let n2_gas = -(g_tt + 2.0 * omega * g_tp + omega * omega * g_pp);
        if (n2_gas > 0.0) {
            e_gas = (k.x + omega * k_phi) / sqrt(n2_gas);
        }
    }
    return vec3<f32>(e_gas, e_local, 1.0);
}

// (g, E_path, ok): PixelObserver::redshift_with_omega.
fn redshift(x: vec3<f32>, k: vec4<f32>, sheet: f32, r: f32, omega: f32) -> vec3<f32> {
    let e = photon_energies(x, k, sheet, r, omega);
    if (e.z == 0.0 || !(e.x > 0.0)) {
        return vec3<f32>(0.0);
    }
    var g: f32;
    if (has(FLAG_GRAV_REDSHIFT)) {
        g = camera_energy / e.x;
    } else {
        g = camera_doppler * e.y / e.x;
    }
    var e_path = e.y;
    if (has(FLAG_BEAMING)) {
        e_path = e.x;
    }
    if (!finite(g)) {
        return vec3<f32>(0.0);
    }
    return vec3<f32>(g, e_path, 1.0);
}

fn disk_height(r: f32) -> f32 {
    if (P.vol_flare == 0.0) {
        return P.vol_thickness * r;
    }
    return P.vol_thickness * r * pow(r / P.vol_r_in, P.vol_flare);
}

// Turbulence at the sample's Δt = t − t_camera (used with FLAG_LIGHT_TRAVEL).
fn turbulence(r: f32, phi: f32, z: f32, omega: f32, dt: f32) -> f32 {
    if (!has(FLAG_NOISE)) {
        return 1.0;
    }
    let h = disk_height(r);
    let u_r = log(r) * P.noise_scale_r;
    let u_z = z / h * P.noise_scale_z;
    var w1 = P.copy1_weight;
    var t1 = P.copy1_time;
    var w2 = P.copy2_weight;
    var t2 = P.copy2_time;
    if (has(FLAG_LIGHT_TRAVEL)) {
        // Crossfade::new at the retarded time t_camera + Δt (emitters.rs), with
        // k(t_camera + Δt) = floor(k t_camera) + f, f = frac(k t_camera) + kΔt.
        let k = P.ltt_rate;
        let f = P.ltt_frac + k * dt;
        let fl = floor(f);
        let phase = PI * (f - fl);
        let s = sin(phase);
        t1 = P.ltt_base + dt - fl / k;
        if (P.ltt_linear != 0u) {
            // The seed's linear blend: sin², cos², copy 2 on t − floor(kt − ½)/k.
            w1 = s * s;
            w2 = 1.0 - w1;
            t2 = P.ltt_base + dt - floor(f - 0.5) / k;
        } else {
            // Equal power: sin, |cos| (squares sum to one), copy 2 on
            // t − (floor(kt − ½) + ½)/k.
            w1 = s;
            w2 = abs(cos(phase));
            t2 = P.ltt_base + dt - (floor(f - 0.5) + 0.5) / k;
        }
    }
    var value = 0.0;
    for (var i = 0u; i < 2u; i = i + 1u) {
        var w = w1;
        var t = t1;
        if (i == 1u) {
            w = w2;
            t = t2;
        }
        if (w <= 1e-6) {
            continue;
        }
        let phi0 = phi - omega * t;
        let turns = phi0 / TAU;
        let u_phi = (turns - floor(turns)) * f32(P.noise_cells_phi);
        let offset = 37.0 * f32(i);
        let n = fbm_periodic_x(vec3<f32>(u_phi, u_r + offset, u_z), i32(P.noise_cells_phi),
            P.noise_octaves, P.noise_lacunarity, P.noise_gain);
        value = value + w * n;
    }
    return exp(P.noise_contrast * value);
}

// (1 − e^{−Δτ}) of the step's source, through what is in front (PixelObserver::add).
fn add_emission(acc: ptr<function, Acc>, rgb: vec3<f32>, bright: f32, dtau: f32, g: f32, r: f32) {
    var absorbed = dtau;
    if (dtau > 1e-8) {
        absorbed = 1.0 - exp(-dtau);
    }
    let w = (*acc).transmittance * absorbed;
    (*acc).rgb = (*acc).rgb + w * rgb;
    (*acc).bolometric = (*acc).bolometric + w * bright;
    (*acc).g_sum = (*acc).g_sum + w * bright * g;
    (*acc).r_sum = (*acc).r_sum + w * bright * r;
    (*acc).weight = (*acc).weight + w * bright;
    (*acc).transmittance = (*acc).transmittance - w;
}

// One gas sample of the volumetric disk; false when the ray must stop (opaque).
fn volume_sample(acc: ptr<function, Acc>, x: vec3<f32>, k: vec4<f32>, sheet: f32, dl: f32, dt: f32) -> bool {
    let r = radius(x, sheet);
    if (r < P.vol_r_in || r > P.vol_r_max) {
        return true;
    }
    let row = table_at(0u, P.vol_cells, P.vol_r_in, P.vol_r_max, r);
    let radial = row.x;
    if (radial == 0.0) {
        return true;
    }
    let h = disk_height(r);
    let smooth_density = radial * exp(-0.5 * (x.z / h) * (x.z / h));
    if (smooth_density * P.vol_max_turbulence < 1e-7) {
        return true;
    }
    let omega = row.z;
    let red = redshift(x, k, sheet, r, omega);
    if (red.z == 0.0) {
        return true;
    }
    var phi = atan2(x.y, x.x);
    if (P.metric == METRIC_KERR_NEWMAN) {
        phi = phi - atan2(P.spin, r);
    }
    let density = smooth_density * turbulence(r, phi, x.z, omega, dt);
    let temperature = P.vol_temperature * row.y;
    let g = red.x;
    let dtau = P.vol_kappa * density * red.y * dl;
    var t_color = temperature;
    if (has(FLAG_COLOR_SHIFT)) {
        t_color = g * temperature;
    }
    var t_bright = temperature;
    if (has(FLAG_BEAMING)) {
        t_bright = g * temperature;
    }
    let tb = t_bright / P.t_ref;
    let bolometric = tb * tb * tb * tb;
    let visible = brightness_at(t_bright, P.t_ref, P.vol_ln_y_ref);
    let rgb = blackbody_rgb(max(t_color, 1.0)) * visible * P.vol_brightness;
    add_emission(acc, rgb, bolometric * P.vol_brightness, dtau, g, r);
    return (*acc).transmittance >= MIN_TRANSMITTANCE;
}

// PixelObserver::max_step (v = dx/dλ: the speed is |k|, at most 2 |dx/dλ|)
fn max_step(x: vec3<f32>, p: vec3<f32>, v: vec3<f32>, sheet: f32) -> f32 {
    var cap = BIG;
    let speed = max(min(length(p), 2.0 * length(v)), 1e-12);
    let r = length(x);
    let far_side = sheet < 0.0 || (P.metric == METRIC_ELLIS && r < P.throat);
    if (has(FLAG_VOLUME) && !far_side) {
        if (r > 0.5 * P.vol_r_in && r < 1.2 * P.vol_r_max + 1.0) {
            let h = disk_height(clamp(r, P.vol_r_in, P.vol_r_max));
            let dz = abs(x.z) - 4.0 * h;
            var step = 2.0 * h;
            if (dz > 0.0) {
                step = dz + 2.0 * h;
            }
            cap = min(cap, step / speed);
        }
    }
    if (has(FLAG_THIN) && !far_side) {
        if (r < 1.5 * P.thin_r_out + 2.0) {
            let step = max(abs(x.z), 0.05 * max(r, P.thin_r_in));
            cap = min(cap, step / speed);
        }
    }
    if (has(FLAG_ORBITAL)) {
        var step = P.orb_radius / 80.0;
        if (r >= P.orb_radius) {
            step = max(r - P.orb_radius, P.orb_radius / 80.0);
        }
        cap = min(cap, step / speed);
    }
    return cap;
}

// ---- hydrogen orbital (crates/emission/src/hydrogen.rs) ----

fn laguerre(k: u32, alpha: f32, x: f32) -> f32 {
    if (k == 0u) {
        return 1.0;
    }
    var previous = 1.0;
    var current = 1.0 + alpha - x;
    for (var j = 1u; j < k; j = j + 1u) {
        let jf = f32(j);
        let next = ((2.0 * jf + 1.0 + alpha - x) * current - (jf + alpha) * previous) / (jf + 1.0);
        previous = current;
        current = next;
    }
    return current;
}

fn legendre(l: u32, m: u32, c: f32, s: f32) -> f32 {
    if (m > l) {
        return 0.0;
    }
    var p_mm = 1.0;
    for (var i = 1u; i <= m; i = i + 1u) {
        p_mm = p_mm * (-f32(2u * i - 1u) * s);
    }
    if (l == m) {
        return p_mm;
    }
    var p_prev = p_mm;
    var p_cur = f32(2u * m + 1u) * c * p_mm;
    for (var degree = m + 2u; degree <= l; degree = degree + 1u) {
        let p_next = (f32(2u * degree - 1u) * c * p_cur - f32(degree + m - 1u) * p_prev) / f32(degree - m);
        p_prev = p_cur;
        p_cur = p_next;
    }
    return p_cur;
}

fn orbital_density(x: vec3<f32>) -> f32 {
    let n = P.orb_n;
    let l = P.orb_l;
    let r = length(x);
    let rho = 2.0 * r / f32(n);
    let decay = exp(-0.5 * rho);
    if (decay == 0.0) {
        return 0.0;
    }
    var rho_l = 1.0;
    for (var i = 0u; i < l; i = i + 1u) {
        rho_l = rho_l * rho;
    }
    let radial = P.orb_radial_norm * decay * rho_l * laguerre(n - l - 1u, f32(2u * l + 1u), rho);
    if (radial == 0.0) {
        return 0.0;
    }
    let s2 = x.x * x.x + x.y * x.y;
    var cos_t = 1.0;
    var sin_t = 0.0;
    if (r > 0.0) {
        cos_t = x.z / r;
        sin_t = sqrt(s2) / r;
    }
    let mu = u32(abs(P.orb_m));
    var y = legendre(l, mu, cos_t, sin_t);
    if (P.orb_real != 0u && P.orb_m != 0) {
        let s = sqrt(s2);
        var cp = 1.0;
        var sp = 0.0;
        if (s > 0.0) {
            cp = x.x / s;
            sp = x.y / s;
        }
        var c = 1.0;
        var sn = 0.0;
        for (var i = 0u; i < mu; i = i + 1u) {
            let c2 = c * cp - sn * sp;
            sn = c * sp + sn * cp;
            c = c2;
        }
        if (P.orb_m > 0) {
            y = y * c;
        } else {
            y = y * sn;
        }
    }
    return radial * radial * y * y * P.orb_angular_norm2;
}

// PixelObserver::accept: emission along the accepted step seg_from (x0, p0) seg_to (x1, p1).
// Returns false when the ray stops (the thin disk, or an opaque volume).
// t0, t1: Δt = t − t_camera at the two ends.
fn accept(acc: ptr<function, Acc>, x0: vec3<f32>, p0: vec3<f32>, s0: f32, x1: vec3<f32>,
    p1: vec3<f32>, s1: f32, pt: f32, dlambda: f32, t0: f32, t1: f32) -> bool {
    if (has(FLAG_THIN)) {
        let z0 = x0.z;
        let z1 = x1.z;
        // emitters::midplane_crossing: half-open sides, and a change of sign within
        // rounding (a ray lying in the plane; f32: 10⁻⁶ of the distance, the CPU 10⁻¹²)
        // is no crossing.
        let rounding = 1e-6 * max(length(x0), length(x1));
        if (s0 > 0.0 && s1 > 0.0 && (z0 > 0.0) != (z1 > 0.0) && abs(z0 - z1) > rounding) {
            // emitters::midplane_crossing: z = 0 on the step's cubic Hermite interpolant
            // (Newton from the chord's parameter), position and momentum on it there.
            let d0 = hamilton(x0, p0, pt, s0);
            let d1 = hamilton(x1, p1, pt, s1);
            let h = dlambda;
            var s = z0 / (z0 - z1);
            for (var it = 0; it < 8; it = it + 1) {
                let s2 = s * s;
                let s3 = s2 * s;
                let zs = (2.0 * s3 - 3.0 * s2 + 1.0) * z0 + (s3 - 2.0 * s2 + s) * h * d0.dx.z
                    + (-2.0 * s3 + 3.0 * s2) * z1 + (s3 - s2) * h * d1.dx.z;
                let dz = (6.0 * s2 - 6.0 * s) * z0 + (3.0 * s2 - 4.0 * s + 1.0) * h * d0.dx.z
                    + (-6.0 * s2 + 6.0 * s) * z1 + (3.0 * s2 - 2.0 * s) * h * d1.dx.z;
                if (dz == 0.0 || !finite(dz)) {
                    break;
                }
                s = clamp(s - zs / dz, 0.0, 1.0);
            }
            let s2 = s * s;
            let s3 = s2 * s;
            let b0 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let b1 = (s3 - 2.0 * s2 + s) * h;
            let b2 = -2.0 * s3 + 3.0 * s2;
            let b3 = (s3 - s2) * h;
            var pos = b0 * x0 + b1 * d0.dx + b2 * x1 + b3 * d1.dx;
            pos.z = 0.0;
            let k = vec4<f32>(pt, b0 * p0 + b1 * d0.dp + b2 * p1 + b3 * d1.dp);
            if (!thin_disk_hit(acc, pos, k)) {
                return false;
            }
        }
    }
    if (has(FLAG_VOLUME)) {
        let m = 0.5 * (x0 + x1);
        let r_mid = length(m);
        let r_far = r_mid + 0.5 * (dlambda * length(p1));
        let h_far = disk_height(clamp(r_far, P.vol_r_in, P.vol_r_max));
        let outside = z_same_side(x0.z, x1.z) && min(abs(x0.z), abs(x1.z)) > 5.0 * h_far;
        if (!outside && r_mid > 0.5 * P.vol_r_in && r_mid < P.vol_r_max * 1.2 + 1.0) {
            let dx = x1 - x0;
            let len = length(dx);
            let h = disk_height(clamp(r_mid, P.vol_r_in, P.vol_r_max));
            let sin_gamma = max(abs(dx.z) / max(len, 1e-30), 1e-3);
            let spacing = min(0.25 * h / sin_gamma, 0.03 * max(r_mid, P.vol_r_in));
            let n = u32(clamp(ceil(len / spacing), 1.0, 256.0));
            // A sample's loops: the noise's octaves, for each of two cross-faded copies.
            emitter_work = emitter_work + n * (2u + 2u * P.noise_octaves);
            let dl = dlambda / f32(n);
            for (var i = 0u; i < n; i = i + 1u) {
                let s = (f32(i) + 0.5) / f32(n);
                let pos = x0 + s * (x1 - x0);
                let k = vec4<f32>(pt, p0 + s * (p1 - p0));
                var sheet = s1;
                if (s < 0.5) {
                    sheet = s0;
                }
                if (!volume_sample(acc, pos, k, sheet, dl, t0 + s * (t1 - t0))) {
                    return false;
                }
            }
        }
    }
    if (has(FLAG_ORBITAL)) {
        let dx = x1 - x0;
        let len = length(dx);
        let r_mid = length(0.5 * (x0 + x1));
        if (r_mid < P.orb_radius + len) {
            let n = u32(clamp(ceil(len / (P.orb_radius / 160.0)), 1.0, 64.0));
            // A sample's loops: the Laguerre and Legendre recurrences, powers of ρ and
            // the azimuthal rotation (fewer than n + 2l).
            emitter_work = emitter_work + n * (2u + P.orb_n + 2u * P.orb_l);
            let dl = len / f32(n);
            for (var i = 0u; i < n; i = i + 1u) {
                let s = (f32(i) + 0.5) / f32(n);
                let pos = (x0 + s * dx) / P.orb_bohr;
                let rho = orbital_density(pos) * P.orb_inv_max;
                if (rho > 1e-9) {
                    let dtau = P.orb_opacity * rho * dl / P.orb_bohr;
                    let emit = P.orb_brightness * rho * dl / P.orb_bohr;
                    let tr = (*acc).transmittance;
                    var transmitted = 1.0;
                    if (dtau > 1e-8) {
                        transmitted = (1.0 - exp(-dtau)) / dtau;
                    }
                    (*acc).rgb = (*acc).rgb + tr * emit * transmitted * P.orb_color.xyz;
                    (*acc).bolometric = (*acc).bolometric + tr * emit * transmitted;
                    (*acc).transmittance = (*acc).transmittance * exp(-dtau);
                    if ((*acc).transmittance < MIN_TRANSMITTANCE) {
                        return false;
                    }
                }
            }
        }
    }
    return true;
}

// The thin disk at the point `pos` of the plane (z = 0) crossed with momentum k = (k_t,
// k_x, k_y, k_z): adds its emission and answers false (the disk is opaque) where the
// point is on the disk; true where the ray goes on. Shared by the integrator's step test
// (`accept`) and the closed form (`kerr_rays.wgsl`).
fn thin_disk_hit(acc: ptr<function, Acc>, pos: vec3<f32>, k: vec4<f32>) -> bool {
    let r = radius(pos, 1.0);
    if (r >= P.thin_r_in && r <= P.thin_r_out) {
        let row = table_at_log(P.thin_offset, P.thin_cells, P.thin_r_in, P.thin_r_out, r);
        let red = redshift(pos, k, 1.0, r, row.z);
        if (red.z == 0.0) {
            return true;
        }
        let g = red.x;
        let f = row.x;
        let t = P.thin_temperature * pow(max(f, 0.0), 0.25);
        var t_color = t;
        if (has(FLAG_COLOR_SHIFT)) {
            t_color = g * t;
        }
        var gb = 1.0;
        var t_bright = t;
        if (has(FLAG_BEAMING)) {
            gb = g * g * g * g;
            t_bright = g * t;
        }
        // Y(gT)/Y(T_peak), or with the bolometric law F/F_max · g⁴.
        var bright = P.thin_brightness * f * gb;
        if (has(FLAG_SPECTRAL)) {
            bright = P.thin_brightness
                * brightness_at(t_bright, P.thin_temperature, P.thin_ln_y_ref);
        }
        let c = blackbody_rgb(max(t_color, 1.0));
        let tr = (*acc).transmittance;
        (*acc).rgb = (*acc).rgb + tr * c * bright;
        (*acc).bolometric = (*acc).bolometric + tr * gb * row.y;
        (*acc).g_sum = (*acc).g_sum + g;
        (*acc).r_sum = (*acc).r_sum + r;
        (*acc).weight = (*acc).weight + 1.0;
        (*acc).transmittance = 0.0;
        return false;
    }
    return true;
}

fn z_same_side(a: f32, b: f32) -> bool {
    return a * b > 0.0;
}

