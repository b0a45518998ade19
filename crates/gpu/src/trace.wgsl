// The renderer on the GPU: one invocation per pixel traces its samples' backward rays
// through the spacetime with the Dormand–Prince 5(4) integrator of
// crates/spacetime/src/integrate.rs (same tableau, error norm, step controller and
// fates), accumulating the emitters of crates/emission/src/emitters along each accepted
// step, and writes the same linear film as render::Renderer::render_row.
//
// Everything is f32. The state is x^i and k_i (i = x, y, z); k_t is constant (every
// built-in spacetime is stationary; 1 for rays that come from infinity), and the
// coordinate time is integrated alongside as Δt = t − t_camera with dt/dλ = ∂H/∂k_t (it
// never feeds back into the ray; the light-travel time of the disk's pattern reads it).
// The camera's tetrad, the metric at the camera and every table come from the CPU
// objects (see crates/gpu/src/scene_data.rs).
//
// The shader is this file (metrics, capture and ray ends, the Dormand–Prince driver, the
// entry point), sky.wgsl (colour table, skies) and emitters.wgsl, joined by
// crates/gpu/src/shaders.rs.

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<uniform> T: Tile;
@group(0) @binding(2) var<storage, read> tables: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> blackbody: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> sky_pixels: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> film_rgb: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> film_aux: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> counters: array<atomic<u32>, COUNTERS>;
// The suspended rays of a band on a software rasteriser (store_carry), CARRY_TEXELS per
// pixel of the band.
@group(0) @binding(8) var<storage, read_write> ray_carry: array<vec4<f32>>;

// The constants shared with the host (METRIC_*, FLAG_*, FATE_*, SKY_*, COUNTER_*, …) are
// not spelled here: crates/gpu/src/constants.rs declares them before this text.

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;
const BIG: f32 = 3.0e38;

fn finite(v: f32) -> bool {
    return abs(v) <= 3.4e38;
}
fn finite3(v: vec3<f32>) -> bool {
    return finite(v.x) && finite(v.y) && finite(v.z);
}
fn has(flag: u32) -> bool {
    return (P.flags & flag) != 0u;
}

// ---------------------------------------------------------------------------------------
// Metrics (crates/spacetime/src/kerr_newman.rs, ellis.rs)

struct Deriv {
    dx: vec3<f32>,
    dp: vec3<f32>,
    // dt/dλ = ∂H/∂k_t.
    dt: f32,
}

// (d, R²) of the Kerr–Schild point x: d = √(w² + 4a²z²) with w = |x|² − a², and the
// squared Boyer–Lindquist radius R² = (w + d)/2, written 2a²z²/(d − w) for w < 0 so that
// it is cancellation-free for R² < a² (KerrNewman::radius).
fn kn_d_and_r2(x: vec3<f32>) -> vec2<f32> {
    let a2 = P.spin * P.spin;
    let w = dot(x, x) - a2;
    let d = sqrt(w * w + 4.0 * a2 * x.z * x.z);
    var r2: f32;
    if (w >= 0.0) {
        r2 = 0.5 * (w + d);
    } else {
        r2 = 2.0 * a2 * x.z * x.z / (d - w);
    }
    return vec2<f32>(d, r2);
}

// Signed Boyer–Lindquist radius on sheet ±1.
fn kn_radius(x: vec3<f32>, sheet: f32) -> f32 {
    return sheet * sqrt(kn_d_and_r2(x).y);
}

// Hamilton's equations of H = ½(η^{μν}k_μk_ν − f L²) in Kerr–Schild form
// (KerrNewman::hamilton, whose comments derive every term).
fn kn_rhs(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> Deriv {
    let m = P.mass;
    let a = P.spin;
    let q = P.charge;
    let a2 = a * a;
    let q2 = q * q;
    let d_r2 = kn_d_and_r2(x);
    let d = d_r2.x;
    let r2 = d_r2.y;
    let r = sheet * sqrt(r2);
    let ra = r2 + a2;
    let den = r2 * r2 + a2 * x.z * x.z;
    let inv_rd = 1.0 / (r * d);
    let inv_ra_den = 1.0 / (ra * den);
    let inv_r = inv_rd * d;
    let inv_d = inv_rd * r;
    let inv_ra = inv_ra_den * den;
    let inv_den = inv_ra_den * ra;
    let num = r2 * (2.0 * m * r - q2);
    let f = num * inv_den;
    let f_r = ((6.0 * m * r2 - 2.0 * q2 * r) - f * 4.0 * r2 * r) * inv_den;
    let f_z = -f * 2.0 * a2 * x.z * inv_den;
    let r_x = x.x * r * inv_d;
    let r_y = x.y * r * inv_d;
    let r_z = x.z * ra * inv_r * inv_d;
    let lx = (r * x.x + a * x.y) * inv_ra;
    let ly = (r * x.y - a * x.x) * inv_ra;
    let lz = x.z * inv_r;
    let big_l = -pt + lx * p.x + ly * p.y + lz * p.z;
    let fl = f * big_l;
    var out: Deriv;
    out.dx = vec3<f32>(p.x - fl * lx, p.y - fl * ly, p.z - fl * lz);
    out.dt = -pt + fl;
    let c = (p.x * (x.x - 2.0 * r * lx) + p.y * (x.y - 2.0 * r * ly)) * inv_ra - p.z * lz * inv_r;
    let half_l2 = 0.5 * big_l * big_l;
    let common_term = half_l2 * f_r + fl * c;
    out.dp = vec3<f32>(
        r_x * common_term + fl * (p.x * r - p.y * a) * inv_ra,
        r_y * common_term + fl * (p.x * a + p.y * r) * inv_ra,
        r_z * common_term + half_l2 * f_z + fl * p.z * inv_r);
    return out;
}

// f and the spatial l of the Kerr–Schild form (KerrNewman::f_and_l); w = f.
fn kn_f_and_l(x: vec3<f32>, sheet: f32) -> vec4<f32> {
    let a = P.spin;
    let r = kn_radius(x, sheet);
    let r2 = r * r;
    let den = r2 * r2 + a * a * x.z * x.z;
    var f = 0.0;
    if (den > 0.0) {
        f = r2 * (2.0 * P.mass * r - P.charge * P.charge) / den;
    }
    let ra = r2 + a * a;
    var lz = 0.0;
    if (r != 0.0) {
        lz = x.z / r;
    }
    return vec4<f32>((r * x.x + a * x.y) / ra, (r * x.y - a * x.x) / ra, lz, f);
}

fn ellis_phi(x: vec3<f32>) -> f32 {
    let s = 1.0 + P.throat * P.throat / dot(x, x);
    return 0.25 * s * s;
}

// H = ½(−k_t² + |k|²/Φ): dx = k/Φ, dk = ½|k|² ∂Φ/Φ² (EllisWormhole::hamilton).
fn ellis_rhs(x: vec3<f32>, p: vec3<f32>, pt: f32) -> Deriv {
    let b2 = P.throat * P.throat;
    let r2 = dot(x, x);
    let s = 1.0 + b2 / r2;
    let phi = 0.25 * s * s;
    let inv_phi = 1.0 / phi;
    let p2 = dot(p, p);
    let dphi_coeff = -s * b2 / (r2 * r2);
    let c = 0.5 * p2 * inv_phi * inv_phi * dphi_coeff;
    var out: Deriv;
    out.dx = p * inv_phi;
    out.dp = c * x;
    out.dt = -pt;
    return out;
}

fn hamilton(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> Deriv {
    if (P.metric == METRIC_KERR_NEWMAN) {
        return kn_rhs(x, p, pt, sheet);
    }
    if (P.metric == METRIC_ELLIS) {
        return ellis_rhs(x, p, pt);
    }
    var out: Deriv;
    out.dx = p;
    out.dp = vec3<f32>(0.0);
    out.dt = -pt;
    return out;
}

// Spacetime::sheet_after: a straight segment through z = 0 inside the ring changes sheet.
fn sheet_after(seg_from: vec3<f32>, seg_to: vec3<f32>, sheet: f32) -> f32 {
    if (P.metric == METRIC_KERR_NEWMAN && P.spin != 0.0 && seg_from.z * seg_to.z < 0.0) {
        let s = seg_from.z / (seg_from.z - seg_to.z);
        let x = seg_from.x + s * (seg_to.x - seg_from.x);
        let y = seg_from.y + s * (seg_to.y - seg_from.y);
        if (x * x + y * y < P.spin * P.spin) {
            return -sheet;
        }
    }
    return sheet;
}

fn rhs(x: vec3<f32>, p: vec3<f32>, pt: f32, start: vec3<f32>, sheet: f32) -> Deriv {
    return hamilton(x, p, pt, sheet_after(start, x, sheet));
}

// Spacetime::radius: BL r (signed), wormhole proper distance, or |x|.
fn radius(x: vec3<f32>, sheet: f32) -> f32 {
    if (P.metric == METRIC_KERR_NEWMAN) {
        return kn_radius(x, sheet);
    }
    let r = length(x);
    if (P.metric == METRIC_ELLIS) {
        return 0.5 * (r - P.throat * P.throat / r);
    }
    return r;
}

// Spacetime::capture: where one ray ends as captured, decided at its launch from its
// constants of motion. radius: moving towards the horizon with |r| below it, the ray
// reaches the horizon (no root of its radial potential R in between); inside_end: a ray
// that started between the horizons ends once r ≥ inside_end (BIG: it leaves).
struct Capture {
    radius: f32,
    inside_end: f32,
    // radius is the turning point ρ and no emitter reaches it: ends either way inside.
    confined: bool,
    // Without a horizon: bound between two turning points of R, inside every emitter's
    // reach (Spacetime::capture's `trapped`).
    trapped: bool,
}

// Relative slack of the radial-potential test in f32 (CAPTURE_SLACK is 1e-9 in f64):
// above the f32 error of E, L, Q at a camera 10⁴ M away and their drift along a ray.
const CAPTURE_SLACK_F32: f32 = 1e-3;

// RadialPotential: q(r) = c4 r⁴ + c2 r² + c1 r + c0, with c = (c0, c1, c2, c4).
fn potential_at(c: vec4<f32>, r: f32) -> f32 {
    return ((c.w * r * r + c.z) * r + c.y) * r + c.x;
}

// Bisection between a (q > 0) and b (q ≤ 0), in either order; the last point with q > 0.
fn potential_bisect(c: vec4<f32>, a_in: f32, b_in: f32) -> f32 {
    var a = a_in;
    var b = b_in;
    for (var i = 0; i < 64; i = i + 1) {
        let mid = 0.5 * (a + b);
        // (Either order: a may lie above b.)
        if (mid == a || mid == b) {
            break;
        }
        if (potential_at(c, mid) > 0.0) {
            a = mid;
        } else {
            b = mid;
        }
    }
    return a;
}

// The stationary points of q (roots of the depressed cubic q′ = 4c4 r³ + 2c2 r + c1),
// ascending, −BIG for the missing ones: they cut the axis into intervals where q is
// monotone.
fn potential_stationary(c: vec4<f32>) -> vec3<f32> {
    var t = vec3<f32>(-BIG);
    if (c.w != 0.0) {
        let p = c.z / (2.0 * c.w);
        let s = c.y / (4.0 * c.w);
        let disc = 0.25 * s * s + p * p * p / 27.0;
        if (disc > 0.0) {
            let w = sqrt(disc);
            let u = -0.5 * s + w;
            let v = -0.5 * s - w;
            t.x = sign(u) * pow(abs(u), 1.0 / 3.0) + sign(v) * pow(abs(v), 1.0 / 3.0);
        } else if (p < 0.0) {
            let m = 2.0 * sqrt(-p / 3.0);
            let phi = acos(clamp(3.0 * s / (p * m), -1.0, 1.0)) / 3.0;
            t = m * cos(vec3<f32>(phi, phi - TAU / 3.0, phi - 2.0 * TAU / 3.0));
        }
    } else if (c.z != 0.0) {
        t.x = -c.y / (2.0 * c.z);
    }
    // Ascending order.
    var t0 = min(t.x, t.y);
    var t1 = max(t.x, t.y);
    let t2 = max(t1, t.z);
    t1 = max(t0, min(t1, t.z));
    t0 = min(t0, t.z);
    return vec3<f32>(t0, t1, t2);
}

// RadialPotential::last_root_below: the largest r in [lo, hi] with q(r) ≤ 0, or −BIG.
fn potential_last_root(c: vec4<f32>, hi: f32, lo: f32) -> f32 {
    if (!(potential_at(c, hi) > 0.0)) {
        return hi;
    }
    let t = potential_stationary(c);
    var b = hi;
    var ts = array<f32, 4>(t.z, t.y, t.x, lo);
    for (var i = 0; i < 4; i = i + 1) {
        let point = ts[i];
        if (point < b && point >= lo) {
            if (!(potential_at(c, point) > 0.0)) {
                return potential_bisect(c, b, point);
            }
            b = point;
        }
    }
    return -BIG;
}

// RadialPotential::first_root_above: the smallest r ≥ lo with q(r) ≤ 0, or BIG.
fn potential_first_root(c: vec4<f32>, lo: f32) -> f32 {
    if (!(potential_at(c, lo) > 0.0)) {
        return lo;
    }
    let t = potential_stationary(c);
    var a = lo;
    var ts = array<f32, 3>(t.x, t.y, t.z);
    for (var i = 0; i < 3; i = i + 1) {
        if (ts[i] > a) {
            if (!(potential_at(c, ts[i]) > 0.0)) {
                return potential_bisect(c, a, ts[i]);
            }
            a = ts[i];
        }
    }
    let falls = c.w < 0.0 || (c.w == 0.0 && (c.z < 0.0 || (c.z == 0.0 && c.y < 0.0)));
    if (!falls) {
        return BIG;
    }
    var b = a + 2.0 * max(abs(a), 1.0);
    for (var i = 0; i < 120; i = i + 1) {
        if (!(potential_at(c, b) > 0.0)) {
            return potential_bisect(c, a, b);
        }
        a = b;
        b = 2.0 * b;
    }
    return BIG;
}

// E, L_z and Carter's Q of the photon at x with backward momentum (pt, p) on `sheet`
// (p = −k; R needs them only up to a common sign), as KerrNewman::carter_constant:
// sin²θ = (x² + y²)/(r² + a²), cos θ = z/r.
fn ray_constants(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> vec3<f32> {
    let a = P.spin;
    let lz = -(x.x * p.y - x.y * p.x);
    let r = kn_radius(x, sheet);
    var ct = 0.0;
    var s2 = 1.0;
    if (r != 0.0) {
        ct = clamp(x.z / r, -1.0, 1.0);
        s2 = (x.x * x.x + x.y * x.y) / (r * r + a * a);
    }
    let num = (x.x * p.x + x.y * p.y) * ct - p.z * r * s2;
    var angular = ct * ct * (r * r + a * a) * (p.x * p.x + p.y * p.y);
    if (s2 > 1e-30) {
        angular = (num * num + ct * ct * lz * lz) / s2;
    }
    return vec3<f32>(pt, lz, angular - ct * ct * a * a * pt * pt);
}

// The radial potential's coefficients (RadialPotential::new) for constants (E, L, Q),
// the mass signed as `side`, with relative weights wp, wd of its two parts (the slack).
fn potential_coefficients(k3: vec3<f32>, side: f32, wp: f32, wd: f32) -> vec4<f32> {
    let a = P.spin;
    let energy = k3.x;
    let lz = k3.y;
    let k = k3.z + (lz - a * energy) * (lz - a * energy);
    let b = a * a * energy - a * lz;
    let m = P.mass * side;
    return vec4<f32>(wp * b * b - wd * (a * a + P.charge * P.charge) * k, wd * 2.0 * m * k,
        wp * 2.0 * energy * b - wd * k, wp * energy * energy);
}

// Spacetime::capture's `trapped` without a horizon: a ray between two roots of its
// radial potential (found with the slack the other way, so that the forbidden zones are
// certain) is bound to that shell — the photon regions by the ring of a naked
// singularity — and ends `trapped` when the shell lies inside every emitter's reach.
fn naked_trapped(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> bool {
    let r = kn_radius(x, sheet);
    if (!(sheet > 0.0 && r > 0.0 && P.capture_inside > r)) {
        return false;
    }
    let c = potential_coefficients(ray_constants(x, p, pt, sheet), 1.0,
        1.0 + CAPTURE_SLACK_F32, 1.0 - CAPTURE_SLACK_F32);
    if (!(finite(c.x) && finite(c.y) && finite(c.z) && finite(c.w))) {
        return false;
    }
    let hi = potential_first_root(c, r);
    let lo = potential_last_root(c, r, 0.0);
    return lo > 0.0 && lo < r && r < hi && hi < P.capture_inside;
}

// Spacetime::capture for the ray at x with backward momentum (pt, p) on `sheet`.
fn ray_capture(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> Capture {
    var cap: Capture;
    cap.radius = 0.0;
    cap.inside_end = BIG;
    cap.confined = false;
    cap.trapped = false;
    if (P.metric != METRIC_KERR_NEWMAN) {
        return cap;
    }
    if (P.has_horizon == 0u) {
        cap.trapped = naked_trapped(x, p, pt, sheet);
        return cap;
    }
    let a = P.spin;
    let rh = abs(P.horizon);
    let k3 = ray_constants(x, p, pt, sheet);
    let energy = k3.x;
    let lz = k3.y;
    let c = potential_coefficients(k3, sign(P.horizon), 1.0 - CAPTURE_SLACK_F32,
        1.0 + CAPTURE_SLACK_F32);
    if (!(finite(c.x) && finite(c.y) && finite(c.z) && finite(c.w))) {
        cap.radius = P.capture_radius;
        return cap;
    }
    // DEGENERATE_THROAT: at an exactly degenerate horizon of a spinning hole, turning
    // points within 10⁻³ of the scale of r+ count as absent.
    var lowest = rh;
    if (P.inner_horizon == P.horizon && P.spin != 0.0) {
        lowest = rh + 1e-3 * P.length_scale;
    }
    let rho = potential_first_root(c, lowest);
    let deepest = max(P.capture_inside, P.capture_radius);
    cap.radius = min(rho, deepest);
    cap.confined = rho < BIG && rho <= deepest;
    // P(r+) = (r+² + a²)E − aL: ≤ 0, from the other branch (in f32 with the slack: a ray
    // with P ≈ 0 grazes the bifurcation sphere and f32 cannot follow it either way).
    let p_plus = (rh * rh + a * a) * energy - a * lz;
    let p_scale = (rh * rh + a * a) * abs(energy) + abs(a * lz);
    let leaves = p_plus > CAPTURE_SLACK_F32 * p_scale;
    if (!leaves || cap.confined) {
        if (P.capture_inside >= rh) {
            cap.inside_end = 0.0;
        } else if (!leaves) {
            cap.inside_end = rh - (P.capture_radius - rh);
        }
    }
    return cap;
}

// Spacetime::termination: FATE_NONE, FATE_HORIZON or FATE_SINGULARITY. A ray moving
// towards the horizon inside cap.radius is certain to reach it; within 10⁻⁶ of the scale
// of r+ is a backstop for rounding.
fn termination(x: vec3<f32>, vel: vec3<f32>, r: f32, cap: Capture) -> u32 {
    if (P.metric != METRIC_KERR_NEWMAN) {
        return FATE_NONE;
    }
    if (P.has_horizon != 0u) {
        let side = sign(P.horizon);
        let rs = r * side;
        if (rs > 0.0 && ((rs < cap.radius && (cap.confined || side * radial_velocity(x, vel, r) < 0.0))
            || rs < abs(P.horizon) + 1e-6 * P.length_scale)) {
            return FATE_HORIZON;
        }
    }
    if (ring_sigma(x, r) < P.singular_sigma) {
        return FATE_SINGULARITY;
    }
    return FATE_NONE;
}

// KerrNewman::radial_velocity: dr/dλ.
fn radial_velocity(x: vec3<f32>, vel: vec3<f32>, r: f32) -> f32 {
    let a2 = P.spin * P.spin;
    let w = dot(x, x) - a2;
    let d = sqrt(w * w + 4.0 * a2 * x.z * x.z);
    return (x.x * r * vel.x + x.y * r * vel.y + x.z * (r * r + a2) / r * vel.z) / d;
}

// Spacetime::starts_inside: the ray starts inside the outer horizon (a camera that has
// fallen through it) and is judged by termination_inside until it is out.
fn starts_inside(r: f32) -> bool {
    return P.metric == METRIC_KERR_NEWMAN && P.has_horizon != 0u && P.horizon > 0.0
        && r > 0.0 && r < P.horizon;
}

// Spacetime::termination_inside: FATE_NONE (still inside), FATE_LEFT, FATE_SINGULARITY,
// or FATE_HORIZON for a ray between the horizons whose P(r+) = (r+² + a²)E − aL ≤ 0
// (light from the white hole / the other exterior, redshifted to nothing) once
// r ≥ cap.inside_end, or for one that leaves confined below its turning point (it falls
// back). vel_t is dt/dλ.
fn termination_inside(x: vec3<f32>, vel: vec3<f32>, vel_t: f32, r: f32, cap: Capture) -> u32 {
    if (P.metric != METRIC_KERR_NEWMAN || P.has_horizon == 0u) {
        return FATE_LEFT;
    }
    if (!(r > 0.0)) {
        return FATE_LEFT;
    }
    if (ring_sigma(x, r) < P.singular_sigma) {
        return FATE_SINGULARITY;
    }
    if (r > P.inner_horizon && r >= cap.inside_end) {
        return FATE_HORIZON;
    }
    if (r >= P.horizon) {
        if (cap.confined) {
            return FATE_HORIZON;
        }
        return FATE_LEFT;
    }
    return FATE_NONE;
}

// Spacetime::escaping: 0 (not yet), +1 home sky, −1 second sky.
fn escaping(x: vec3<f32>, vel: vec3<f32>, sheet: f32) -> i32 {
    let rdot = dot(x, vel);
    if (P.metric == METRIC_ELLIS) {
        let r = length(x);
        let ell = 0.5 * (r - P.throat * P.throat / r);
        if (ell > P.escape_radius && rdot > 0.0) {
            return 1;
        }
        if (ell < -P.escape_radius && rdot < 0.0) {
            return -1;
        }
        return 0;
    }
    if (dot(x, x) > P.escape_radius * P.escape_radius && rdot > 0.0) {
        if (sheet < 0.0) {
            return -1;
        }
        return 1;
    }
    return 0;
}

// integrate::asymptotic_direction: the bending (2M/b)(1 − cos ψ) still ahead.
fn asymptotic_direction(x: vec3<f32>, d_in: vec3<f32>, mass: f32) -> vec3<f32> {
    let d = normalize(d_in);
    let xd = dot(x, d);
    let bvec = x - xd * d;
    let b = length(bvec);
    let r = length(x);
    if (mass == 0.0 || b == 0.0 || r == 0.0) {
        return d;
    }
    let cos_psi = clamp(xd / r, -1.0, 1.0);
    let one_minus = (b / r) * (b / r) / (1.0 + cos_psi);
    let delta = 2.0 * mass / b * one_minus;
    return normalize(d * cos(delta) - bvec / b * sin(delta));
}

// Spacetime::sky_direction. For Kerr–Schild, γ_ij − δ_ij = c l_i l_j with c = f/(1 − f)
// (g_ij = δ_ij + f l_i l_j, g_ti = f l_i, g_tt = f − 1, |l| = 1), so
// √γ v ≈ v + (c/2 − c²/8) l (l·v); the monopole mass is R(1 + g_tt)/2 = R f/2.
fn sky_direction(x_in: vec3<f32>, v_in: vec3<f32>, sheet: f32, universe: i32) -> vec3<f32> {
    var x = x_in;
    var v = v_in;
    if (P.metric == METRIC_ELLIS) {
        if (universe < 0) {
            let r = length(x);
            let n = x / r;
            v = v - 2.0 * n * dot(n, v);
            x = x * (P.throat * P.throat / (r * r));
        }
        return normalize(v);
    }
    if (P.metric == METRIC_FLAT) {
        return normalize(v);
    }
    let fl = kn_f_and_l(x, sheet);
    let l = fl.xyz;
    let f = fl.w;
    let c = f / (1.0 - f);
    let w = v + (0.5 * c - 0.125 * c * c) * dot(l, v) * l;
    return asymptotic_direction(x, w, 0.5 * length(x) * f);
}

// ---------------------------------------------------------------------------------------
// The integrator (integrate.rs: Dormand & Prince 1980; Hairer, Nørsett & Wanner table 5.2)

// Σ = r² + a² cos²θ at x, whose signed Boyer–Lindquist radius is r (r² + a²z²/r², or
// on the ring's disk a² − x² − y²).
fn ring_sigma(x: vec3<f32>, r: f32) -> f32 {
    let a2 = P.spin * P.spin;
    if (r != 0.0) {
        return r * r + a2 * (x.z / r) * (x.z / r);
    }
    return max(a2 - x.x * x.x - x.y * x.y, 0.0);
}

// Σ (in units of the length scale squared) below which a ray whose f32 step underflows
// has met the ring singularity rather than failed: 10⁻² M from the ring.
const RING_SIGMA_F32: f32 = 1e-4;

// KerrNewman::hamiltonian: H = ½(η^{μν}k_μk_ν − f L²), L = l^μ k_μ (zero on light rays).
fn kn_hamiltonian(x: vec3<f32>, p: vec3<f32>, pt: f32, sheet: f32) -> f32 {
    let fl = kn_f_and_l(x, sheet);
    let big_l = -pt + dot(fl.xyz, p);
    return 0.5 * (-pt * pt + dot(p, p) - fl.w * big_l * big_l);
}

// |H|/|k|² above which a state with |k| > NAKED_TRANSVERSE_RATIO |k_t| is put back on
// the null cone (integrate.rs, Context::project, whose CONSTRAINT_DRIFT is 10⁻⁹ in
// f64): above the f32 rounding of H itself, ~10⁻⁷ |k|².
const CONSTRAINT_DRIFT_F32: f32 = 1e-7;
const NAKED_TRANSVERSE_RATIO: f32 = 10.0;

struct Projected {
    ok: bool,
    p: vec3<f32>,
    d: Deriv,
}

// integrate.rs, Context::project: in a spacetime without a horizon, where |k| far
// exceeds the energy (the throat at r ≈ M of a barely naked hole, |k| ~ 1/Δ), an
// accepted state that has drifted off the null cone is moved back by one Newton step
// k_i → k_i − μ v_i along v = ∂H/∂k (spatial; k_t, hence E, kept), μ = H/|v|² (Hairer,
// Lubich & Wanner, Geometric Numerical Integration, §IV.4). Without it the drift of
// the per-step errors settles rays onto spurious orbits: at a = 1.0001 from 30 M, 7.8 %
// of the rays ended otherwise than on the CPU (1.8 % with it, tests/naked.rs). In f32
// the drift is measured against H's own rounding, ~10⁻⁷ |k|².
fn project_null(x: vec3<f32>, p: vec3<f32>, d: Deriv, pt: f32, start: vec3<f32>,
    sheet: f32) -> Projected {
    var out: Projected;
    out.ok = false;
    let s = sheet_after(start, x, sheet);
    let ks2 = dot(p, p);
    let v2 = dot(d.dx, d.dx);
    if (!(ks2 > NAKED_TRANSVERSE_RATIO * NAKED_TRANSVERSE_RATIO * pt * pt) || !(v2 > 0.0)) {
        return out;
    }
    let ham = kn_hamiltonian(x, p, pt, s);
    if (!(abs(ham) > CONSTRAINT_DRIFT_F32 * (ks2 + pt * pt))) {
        return out;
    }
    let q = p - (ham / v2) * d.dx;
    let dq = hamilton(x, q, pt, s);
    if (finite3(q) && finite3(dq.dx) && finite3(dq.dp)
        && abs(kn_hamiltonian(x, q, pt, s)) < abs(ham)) {
        out.ok = true;
        out.p = q;
        out.d = dq;
    }
    return out;
}

// The tableau (A21 … E7) is spacetime::DORMAND_PRINCE, declared in f32 before this text
// (crates/gpu/src/constants.rs).

struct RayOut {
    fate: u32,
    steps: u32,
    universe: i32,
    direction: vec3<f32>,
    // Units of work this call spent (steps and the emitters' samples, see trace_ray).
    work: u32,
}

// What a ray carries from one dispatch to the next when its dispatch's work budget
// runs out (a software rasteriser's loop guard, see GpuRenderer::trace_band): the
// integrator's whole state, so that the resumed ray goes on bit for bit as if it had
// not stopped (k1 is recomputed from x and p exactly as the step computed it).
struct Carry {
    x: vec3<f32>,
    p: vec3<f32>,
    x_lo: vec3<f32>,
    p_lo: vec3<f32>,
    sheet: f32,
    h: f32,
    t: f32,
    t_lo: f32,
    steps: u32,
    rejected: u32,
    inside: bool,
    last_rejected: bool,
    cap: Capture,
}

// Follows the backward ray from (x_start, p_start) on sheet_start — or, with `resume`,
// from the state in `carry` — until its fate, or until `budget` units of work (0: no
// budget) are spent: then the state is left in `carry` and the fate is FATE_SUSPENDED.
// A unit is about one loop iteration of llvmpipe's guard: STEP_WORK for each trial step
// (its own loops: the thin disk's Newton crossing), and for each sample the emitters
// take along a chord its loops' iterations (`emitter_work`).
const STEP_WORK: u32 = 10u;

fn trace_ray(x_start: vec3<f32>, p_start: vec3<f32>, pt: f32, sheet_start: f32,
    acc: ptr<function, Acc>, carry: ptr<function, Carry>, resume: bool, budget: u32) -> RayOut {
    var out: RayOut;
    out.fate = FATE_MAX_STEPS;
    out.steps = 0u;
    out.universe = 0;
    out.direction = vec3<f32>(0.0);
    out.work = 0u;
    emitter_work = 0u;
    var x = x_start;
    var p = p_start;
    var sheet = sheet_start;
    var k1: Deriv;
    var inside = false;
    var cap: Capture;
    let scale = P.length_scale;
    let tol = P.tolerance;
    let frac = P.max_step_fraction;
    var h = 0.0;
    var rejected = 0u;
    var last_rejected = false;
    var x_lo = vec3<f32>(0.0);
    var p_lo = vec3<f32>(0.0);
    // Δt = t − t_camera (compensated like x), excluded from the error norm as on the CPU.
    var t = 0.0;
    var t_lo = 0.0;
    if (resume) {
        let c = *carry;
        x = c.x;
        p = c.p;
        x_lo = c.x_lo;
        p_lo = c.p_lo;
        sheet = c.sheet;
        h = c.h;
        t = c.t;
        t_lo = c.t_lo;
        out.steps = c.steps;
        rejected = c.rejected;
        inside = c.inside;
        last_rejected = c.last_rejected;
        cap = c.cap;
        k1 = rhs(x, p, pt, x, sheet);
    } else {
        k1 = rhs(x, p, pt, x, sheet);
        if (!(finite3(x) && finite3(p) && finite3(k1.dx) && finite3(k1.dp))) {
            out.fate = FATE_ERROR;
            return out;
        }
        // A ray from a camera inside the outer horizon (integrate.rs, Lane::inside).
        let r0 = radius(x, sheet);
        inside = starts_inside(r0);
        cap = ray_capture(x, p, pt, sheet);
        var fate0: u32;
        if (inside) {
            fate0 = termination_inside(x, k1.dx, k1.dt, r0, cap);
            if (fate0 == FATE_LEFT) {
                fate0 = FATE_NONE;
            }
        } else {
            fate0 = termination(x, k1.dx, r0, cap);
        }
        if (fate0 != FATE_NONE) {
            out.fate = fate0;
            return out;
        }
        if (cap.trapped && !inside) {
            out.fate = FATE_TRAPPED;
            return out;
        }
        h = 1e-2 * max(length(x), scale) / max(length(k1.dx), 1e-30);
    }
    var work = 0u;
    loop {
        if (out.steps >= P.max_steps) {
            out.fate = FATE_MAX_STEPS;
            break;
        }
        if (budget > 0u && work + emitter_work >= budget) {
            var c: Carry;
            c.x = x;
            c.p = p;
            c.x_lo = x_lo;
            c.p_lo = p_lo;
            c.sheet = sheet;
            c.h = h;
            c.t = t;
            c.t_lo = t_lo;
            c.steps = out.steps;
            c.rejected = rejected;
            c.inside = inside;
            c.last_rejected = last_rejected;
            c.cap = cap;
            *carry = c;
            out.fate = FATE_SUSPENDED;
            out.work = work + emitter_work;
            return out;
        }
        work = work + STEP_WORK;
        // Step cap h ≤ fraction · r/|v|, and the emitters' limits.
        let r2_here = max(dot(x, x), scale * scale);
        let v2 = dot(k1.dx, k1.dx);
        if (h * h * v2 > frac * frac * r2_here) {
            h = frac * sqrt(r2_here) / max(sqrt(v2), 1e-30);
        }
        h = min(h, max_step(x, p, k1.dx, sheet));
        // f32: a step below one ulp of the position would make no progress.
        if (!(h > 1e-15 * scale) || h * sqrt(v2) < 1e-7 * sqrt(r2_here)) {
            // Within RING_SIGMA_F32 of a naked ring the f32 step can no longer resolve
            // the curvature (∝ M/Σ^{3/2}) or the sheet of each stage: the ray has met the
            // singularity (the CPU's f64 follows it to Σ < 10⁻⁶ M²).
            if (P.metric == METRIC_KERR_NEWMAN && ring_sigma(x, radius(x, sheet)) < RING_SIGMA_F32 * scale * scale) {
                out.fate = FATE_SINGULARITY;
                break;
            }
            out.fate = FATE_ERROR;
            break;
        }
        let k2 = rhs(x + h * A21 * k1.dx, p + h * A21 * k1.dp, pt, x, sheet);
        let k3 = rhs(x + h * (A31 * k1.dx + A32 * k2.dx), p + h * (A31 * k1.dp + A32 * k2.dp), pt, x, sheet);
        let k4 = rhs(x + h * (A41 * k1.dx + A42 * k2.dx + A43 * k3.dx),
            p + h * (A41 * k1.dp + A42 * k2.dp + A43 * k3.dp), pt, x, sheet);
        let k5 = rhs(x + h * (A51 * k1.dx + A52 * k2.dx + A53 * k3.dx + A54 * k4.dx),
            p + h * (A51 * k1.dp + A52 * k2.dp + A53 * k3.dp + A54 * k4.dp), pt, x, sheet);
        let k6 = rhs(x + h * (A61 * k1.dx + A62 * k2.dx + A63 * k3.dx + A64 * k4.dx + A65 * k5.dx),
            p + h * (A61 * k1.dp + A62 * k2.dp + A63 * k3.dp + A64 * k4.dp + A65 * k5.dp), pt, x, sheet);
        // The update is added with compensated (Fast2Sum) arithmetic: x + x_lo carries
        // the state to ~10⁻¹⁴, so the rounding of many small steps onto a large |x| (a
        // camera at 160 M) does not accumulate into a drift the CPU's f64 does not have.
        let inc_x = h * (B1 * k1.dx + B3 * k3.dx + B4 * k4.dx + B5 * k5.dx + B6 * k6.dx) + x_lo;
        let inc_p = h * (B1 * k1.dp + B3 * k3.dp + B4 * k4.dp + B5 * k5.dp + B6 * k6.dp) + p_lo;
        let inc_t = h * (B1 * k1.dt + B3 * k3.dt + B4 * k4.dt + B5 * k5.dt + B6 * k6.dt) + t_lo;
        let x_new = x + inc_x;
        let p_step = p + inc_p;
        let k7_step = rhs(x_new, p_step, pt, x, sheet);
        let err_x = h * (E1 * k1.dx + E3 * k3.dx + E4 * k4.dx + E5 * k5.dx + E6 * k6.dx + E7 * k7_step.dx);
        let err_p = h * (E1 * k1.dp + E3 * k3.dp + E4 * k4.dp + E5 * k5.dp + E6 * k6.dp + E7 * k7_step.dp);
        let pos_scale = tol * max(max(length(x), length(x_new)), scale);
        let mom_scale = tol * max(max(length(p), length(p_step)), 1e-30);
        let ex = abs(err_x) / pos_scale;
        let ep = abs(err_p) / mom_scale;
        let e = max(max(max(ex.x, ex.y), ex.z), max(max(ep.x, ep.y), ep.z));
        let ok = finite(e) && finite3(x_new) && finite3(p_step) && finite3(k7_step.dx)
            && finite3(k7_step.dp);
        if (!ok || e > 1.0) {
            rejected = rejected + 1u;
            if (ok) {
                h = h * clamp(0.9 * pow(e, -0.2), 0.1, 0.9);
            } else {
                h = h * 0.25;
            }
            last_rejected = true;
            if (rejected > P.max_rejected) {
                out.fate = FATE_ERROR;
                break;
            }
            continue;
        }
        // Accept (on the null cone, where a barely naked hole's throat needs it).
        var p_new = p_step;
        var k7 = k7_step;
        var projected = false;
        if (P.metric == METRIC_KERR_NEWMAN && P.has_horizon == 0u) {
            let onto = project_null(x_new, p_step, k7_step, pt, x, sheet);
            if (onto.ok) {
                p_new = onto.p;
                k7 = onto.d;
                projected = true;
            }
        }
        let new_sheet = sheet_after(x, x_new, sheet);
        out.steps = out.steps + 1u;
        let t_new = t + inc_t;
        let keep_going = accept(acc, x, p, sheet, x_new, p_new, new_sheet, pt, h, t, t_new);
        let flipped = new_sheet != sheet;
        let r_old = max(length(x), scale);
        let r_new = max(length(x_new), scale);
        x_lo = inc_x - (x_new - x);
        p_lo = inc_p - (p_new - p);
        if (projected) {
            // The projection moved k off the Runge–Kutta sum: nothing of its rounding
            // is left to carry.
            p_lo = vec3<f32>(0.0);
        }
        t_lo = inc_t - (t_new - t);
        x = x_new;
        p = p_new;
        t = t_new;
        sheet = new_sheet;
        if (flipped) {
            k1 = rhs(x, p, pt, x, sheet);
        } else {
            k1 = k7;
        }
        let r_now = radius(x, sheet);
        var fate = FATE_NONE;
        if (inside) {
            fate = termination_inside(x, k1.dx, k1.dt, r_now, cap);
            if (fate == FATE_LEFT) {
                inside = false;
                fate = FATE_NONE;
            }
        } else {
            fate = termination(x, k1.dx, r_now, cap);
        }
        if (fate != FATE_NONE) {
            out.fate = fate;
            break;
        }
        let universe = escaping(x, k1.dx, sheet);
        if (universe != 0) {
            out.fate = FATE_ESCAPED;
            out.universe = universe;
            out.direction = sky_direction(x, k1.dx, sheet, universe);
            break;
        }
        if (!keep_going) {
            out.fate = FATE_ABSORBED;
            break;
        }
        var fac = 5.0;
        if (e > 0.0) {
            fac = 0.9 * pow(e, -0.2);
        }
        if (last_rejected) {
            fac = min(fac, 1.0);
        } else {
            fac = min(fac, 5.0);
        }
        h = h * max(fac, 0.2) * (r_new / r_old);
        last_rejected = false;
    }
    out.work = work + emitter_work;
    return out;
}

// ---------------------------------------------------------------------------------------
// Camera (render::camera::Camera::ray, spacetime::launch::ray_from_tetrad) and the pixel

fn hash2(a: u32, b: u32) -> u32 {
    var x = (a * 0x9e3779b9u) ^ (b * 0x85ebca6bu);
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    return x ^ (x >> 16u);
}

// A pixel's sums so far (rgb, fate bits, the auxiliary channels' sums), marked
// FILM_PARTIAL_BIT, for the dispatch that goes on with its samples.
fn store_partial(idx: u32, rgb_sum: vec3<f32>, fates: u32, extra: vec4<f32>) {
    film_rgb[idx] = vec4<f32>(rgb_sum, f32(fates | FILM_PARTIAL_BIT));
    film_aux[idx] = extra;
}

// Texel 4's z bit of a pixel whose pending sample is a ray in flight (its Carry kept),
// not one still to start.
const CARRY_IN_FLIGHT: u32 = 8u;

// A suspended ray's Carry and accumulator in ray_carry at `slot` (CARRY_TEXELS texels),
// with the pixel's pending sample + 1 in texel 4's w.
fn store_carry(slot: u32, acc: Acc, c: Carry, pending: u32) {
    ray_carry[slot] = vec4<f32>(c.x, c.sheet);
    ray_carry[slot + 1u] = vec4<f32>(c.p, c.h);
    ray_carry[slot + 2u] = vec4<f32>(c.x_lo, c.t);
    ray_carry[slot + 3u] = vec4<f32>(c.p_lo, c.t_lo);
    let flags = select(0u, 1u, c.inside) | select(0u, 2u, c.last_rejected)
        | select(0u, 4u, c.cap.confined) | CARRY_IN_FLIGHT;
    ray_carry[slot + 4u] = bitcast<vec4<f32>>(vec4<u32>(c.steps, c.rejected, flags, pending));
    ray_carry[slot + 5u] = vec4<f32>(c.cap.radius, c.cap.inside_end, 0.0, 0.0);
    ray_carry[slot + 6u] = vec4<f32>(acc.rgb, acc.transmittance);
    ray_carry[slot + 7u] = vec4<f32>(acc.bolometric, acc.g_sum, acc.r_sum, acc.weight);
}

fn load_carry(slot: u32, acc: ptr<function, Acc>, carry: ptr<function, Carry>) {
    var c: Carry;
    let v0 = ray_carry[slot];
    let v1 = ray_carry[slot + 1u];
    let v2 = ray_carry[slot + 2u];
    let v3 = ray_carry[slot + 3u];
    let v4 = bitcast<vec4<u32>>(ray_carry[slot + 4u]);
    let v5 = ray_carry[slot + 5u];
    let v6 = ray_carry[slot + 6u];
    let v7 = ray_carry[slot + 7u];
    c.x = v0.xyz;
    c.sheet = v0.w;
    c.p = v1.xyz;
    c.h = v1.w;
    c.x_lo = v2.xyz;
    c.t = v2.w;
    c.p_lo = v3.xyz;
    c.t_lo = v3.w;
    c.steps = v4.x;
    c.rejected = v4.y;
    c.inside = (v4.z & 1u) != 0u;
    c.last_rejected = (v4.z & 2u) != 0u;
    c.cap.confined = (v4.z & 4u) != 0u;
    c.cap.radius = v5.x;
    c.cap.inside_end = v5.y;
    *carry = c;
    var a: Acc;
    a.rgb = v6.xyz;
    a.transmittance = v6.w;
    a.bolometric = v7.x;
    a.g_sum = v7.y;
    a.r_sum = v7.z;
    a.weight = v7.w;
    *acc = a;
}

@compute @workgroup_size(WORKGROUP_SIZE, WORKGROUP_SIZE, 1)
fn render_tile(@builtin(global_invocation_id) gid: vec3<u32>) {
    let px = gid.x;
    let py = T.y0 + gid.y;
    if (px >= P.width || gid.y >= T.rows || py >= P.height) {
        return;
    }
    let idx = py * P.width + px;
    var n = P.strata;
    // Adaptive anti-aliasing (render::adaptive): the refinement pass renders the pixels
    // the host marked in film_rgb.w (where the first pass left the fates the host chose
    // them by) with T.refine² strata, jittered with the CPU's salt.
    var salt = 0u;
    if (T.refine > 0u) {
        if (film_rgb[idx].w == 0.0) {
            return;
        }
        n = T.refine;
        salt = REFINEMENT_SALT;
    }
    let spp = n * n;
    var rgb_sum = vec3<f32>(0.0);
    var extra = vec4<f32>(0.0); // bolometric, g·w, r·w, w
    // The set of the samples' fates, one bit each as adaptive::fate_bit: escaped into
    // the second universe is bit FATE_BIT_SECOND_UNIVERSE.
    var fates = 0u;
    // On a software rasteriser the invocation spends at most T.work_budget units of
    // work (trace_ray), then suspends: its ray's state, or the sample to start next, in
    // ray_carry; the pixel's sums so far in the film, marked FILM_PARTIAL_BIT (which
    // also keeps a refined pixel's mark non-zero). A resumed dispatch (T.resume) goes
    // on from there (texel 4's w: the pending sample + 1; 0 once the pixel is done).
    // The dispatch traces samples T.sample_begin..T.sample_end: all of them on a
    // hardware GPU, one a dispatch on a software rasteriser (its loop guard counts the
    // closed form's iterations too, which are not budgeted), the sums carried in the
    // film between dispatches.
    let s_end = min(T.sample_end, spp);
    let slot = (gid.y * P.width + px) * CARRY_TEXELS;
    let budgeted = T.work_budget > 0u;
    var left = T.work_budget;
    var s_first = T.sample_begin;
    var in_flight = false;
    if (T.resume != 0u) {
        let head = bitcast<vec4<u32>>(ray_carry[slot + 4u]);
        if (head.w == 0u) {
            return;
        }
        s_first = head.w - 1u;
        in_flight = (head.z & CARRY_IN_FLIGHT) != 0u;
    }
    if (T.resume != 0u || s_first > 0u) {
        let partial = film_rgb[idx];
        rgb_sum = partial.xyz;
        fates = u32(partial.w) & (FILM_PARTIAL_BIT - 1u);
        extra = film_aux[idx];
    }
    for (var s = s_first; s < s_end; s = s + 1u) {
        let resumed = in_flight && s == s_first;
        if (budgeted && left == 0u && !resumed) {
            // Out of budget between two samples: the next dispatch starts sample s.
            ray_carry[slot + 4u] = bitcast<vec4<f32>>(vec4<u32>(0u, 0u, 0u, s + 1u));
            store_partial(idx, rgb_sum, fates, extra);
            atomicAdd(&counters[COUNTER_SUSPENDED], 1u);
            return;
        }
        var fx = f32(px) + 0.5;
        var fy = f32(py) + 0.5;
        if (spp > 1u) {
            let h = hash2(py * P.width + px, s ^ salt);
            let jx = f32(h & 0xffffu) / 65536.0;
            let jy = f32(h >> 16u) / 65536.0;
            fx = f32(px) + (f32(s % n) + jx) / f32(n);
            fy = f32(py) + (f32(s / n) + jy) / f32(n);
        }
        let u = (fx - 0.5 * f32(P.width)) * P.pixel_scale;
        let v = (0.5 * f32(P.height) - fy) * P.pixel_scale;
        let dir = normalize(P.forward.xyz + u * P.right.xyz + v * P.up.xyz);
        // k^μ = −u^μ + n^a e_a^μ, lowered with g at the camera, scaled to k_t = 1 where
        // k_t > 0; otherwise (a camera in an ergoregion or inside a horizon sees photons
        // that cannot have come from infinity) energy 1 in the camera's frame is kept
        // (launch::ray_from_tetrad).
        var k = -P.tet_u + dir.x * P.tet_r + dir.y * P.tet_theta + dir.z * P.tet_phi;
        // k·u = 1 (the tetrad is orthonormal), so the camera measures 1/k_t after the
        // rescaling; k·u_ref from the host's dot products (well conditioned for any boost).
        camera_energy = 1.0;
        if (k.x > 1e-12) {
            camera_energy = 1.0 / k.x;
            k = k / k.x;
        }
        if (!(finite(k.x) && finite3(k.yzw))) {
            atomicAdd(&counters[FATE_ERROR], 1u);
            fates = fates | (1u << FATE_ERROR);
            continue;
        }
        let k_ref = -P.ref_dot.x + dir.x * P.ref_dot.y + dir.y * P.ref_dot.z + dir.z * P.ref_dot.w;
        camera_doppler = 1.0 / k_ref;
        var acc = acc_empty();
        var carry: Carry;
        var res: RayOut;
        var closed = false;
        if (resumed) {
            load_carry(slot, &acc, &carry);
        } else if (has(FLAG_CLOSED_FORM)) {
            // Kerr in closed form (kerr_rays.wgsl); rays it cannot trust in f32 are
            // integrated (the accumulator is untouched then).
            let cf = trace_closed_form(P.cam_pos.xyz, k.yzw, k.x, &acc);
            closed = cf.ok;
            res = cf.out;
        }
        if (!closed) {
            res = trace_ray(P.cam_pos.xyz, k.yzw, k.x, P.cam_sheet, &acc, &carry, resumed,
                left);
            if (budgeted) {
                left = left - min(res.work, left);
            }
        }
        if (res.fate == FATE_SUSPENDED) {
            // Out of this dispatch's budget: the ray, the pixel's sums so far and which
            // sample it is wait for the next dispatch.
            store_carry(slot, acc, carry, s + 1u);
            store_partial(idx, rgb_sum, fates, extra);
            atomicAdd(&counters[COUNTER_SUSPENDED], 1u);
            return;
        }
        atomicAdd(&counters[res.fate], 1u);
        atomicAdd(&counters[COUNTER_STEPS], res.steps);
        if (res.fate == FATE_ESCAPED && res.universe < 0) {
            fates = fates | (1u << FATE_BIT_SECOND_UNIVERSE);
        } else {
            fates = fates | (1u << res.fate);
        }
        var c = acc.rgb;
        if (res.fate == FATE_ESCAPED && acc.transmittance > 0.0) {
            var sky = 0u;
            if (res.universe < 0) {
                sky = 1u;
            }
            // g = k·u_camera / k_t: the sky is at rest at infinity, where the photon's
            // energy is k_t (Renderer::render_row); the Doppler part only without the
            // gravitational one.
            var g = camera_doppler;
            if (has(FLAG_GRAV_REDSHIFT)) {
                g = camera_energy / k.x;
            }
            if (!(finite(g) && g > 0.0)) {
                g = 1.0;
            }
            let g_color = select(1.0, g, has(FLAG_COLOR_SHIFT));
            let g_bright = select(1.0, g, has(FLAG_BEAMING));
            c = c + acc.transmittance * sky_radiance(res.direction, sky, g_color, g_bright);
        }
        rgb_sum = rgb_sum + c;
        extra = extra + vec4<f32>(acc.bolometric, acc.g_sum, acc.r_sum, acc.weight);
    }
    if (budgeted) {
        ray_carry[slot + 4u].w = bitcast<f32>(0u);
    }
    if (s_end < spp) {
        store_partial(idx, rgb_sum, fates, extra);
        return;
    }
    let inv = 1.0 / f32(spp);
    var pixel = rgb_sum * inv;
    if (!finite3(pixel)) {
        atomicAdd(&counters[COUNTER_NAN], 1u);
        pixel = vec3<f32>(0.0);
    }
    var ch = vec3<f32>(extra.x * inv, 0.0, 0.0);
    if (extra.w > 0.0) {
        ch.y = extra.y / extra.w;
        ch.z = extra.z / extra.w;
    }
    if (!finite(ch.x)) { ch.x = 0.0; }
    if (!finite(ch.y)) { ch.y = 0.0; }
    if (!finite(ch.z)) { ch.z = 0.0; }
    film_rgb[idx] = vec4<f32>(pixel, f32(fates));
    film_aux[idx] = vec4<f32>(ch, 0.0);
}
