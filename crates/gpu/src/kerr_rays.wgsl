// Kerr light rays in closed form, in f32: the formulas of spacetime::kerr_rays
// (docs/physics.md, "Kerr rays in closed form"; Gralla & Lupsasca 2020) for what a thin
// disk and the sky need of a ray — its equatorial crossings (radius and momentum there)
// and its end (the horizon, or the direction it escapes in). `closed_form_ray` answers
// `ok = false` wherever f32 cannot be trusted (near-double radial roots, a camera inside
// the photon shell, η ≤ 0, a non-finite intermediate) and the caller integrates instead.
//
// What is exact by symmetry rather than computed: a thin disk is axisymmetric, so a
// crossing is shaded at azimuth φ̃ = 0 of its radius with the momentum rotated there
// (the shading depends on r, k_t and k_φ only); the azimuth is computed where it is
// seen — the escape direction.

// ---------------------------------------------------------------------------------------
// Carlson's symmetric integrals by duplication (Carlson 1995, "Numerical computation of
// real or complex elliptic integrals", Numer. Algorithms 10, 13–26, §2; DLMF §19.36(i)):
// each step quarters the spread of the arguments; the series after it is exact to
// O(spread⁶).

const CF_SPREAD: f32 = 2e-3;

fn cf_rf(x_in: f32, y_in: f32, z_in: f32) -> f32 {
    var x = x_in;
    var y = y_in;
    var z = z_in;
    for (var i = 0; i < 16; i = i + 1) {
        let a = (x + y + z) / 3.0;
        if (max(max(abs(a - x), abs(a - y)), abs(a - z)) < CF_SPREAD * a) {
            break;
        }
        let sx = sqrt(x);
        let sy = sqrt(y);
        let sz = sqrt(z);
        let l = sx * sy + sy * sz + sz * sx;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
    }
    let a = (x + y + z) / 3.0;
    let dx = 1.0 - x / a;
    let dy = 1.0 - y / a;
    let dz = -(dx + dy);
    let e2 = dx * dy - dz * dz;
    let e3 = dx * dy * dz;
    return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0) / sqrt(a);
}

// R_C(x, y), y > 0, by the same duplication and its series in s = (y − A)/A.
fn cf_rc(x_in: f32, y_in: f32) -> f32 {
    var x = x_in;
    var y = y_in;
    for (var i = 0; i < 16; i = i + 1) {
        let a = (x + 2.0 * y) / 3.0;
        if (abs(y - a) < CF_SPREAD * a) {
            break;
        }
        let l = 2.0 * sqrt(x) * sqrt(y) + y;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
    }
    let a = (x + 2.0 * y) / 3.0;
    let s = (y - a) / a;
    return (1.0 + s * s * (0.3 + s * (1.0 / 7.0 + s * (0.375 + s * 9.0 / 22.0)))) / sqrt(a);
}

// R_J(x, y, z, p) for p > 0: the duplication with its R_C sum, then the series.
fn cf_rj(x_in: f32, y_in: f32, z_in: f32, p_in: f32) -> f32 {
    var x = x_in;
    var y = y_in;
    var z = z_in;
    var p = p_in;
    var sum = 0.0;
    var fac = 1.0;
    for (var i = 0; i < 16; i = i + 1) {
        let a = (x + y + z + 2.0 * p) / 5.0;
        let spread = max(max(abs(a - x), abs(a - y)), max(abs(a - z), abs(a - p)));
        if (spread < CF_SPREAD * a) {
            break;
        }
        let sx = sqrt(x);
        let sy = sqrt(y);
        let sz = sqrt(z);
        let l = sx * sy + sy * sz + sz * sx;
        let al = p * (sx + sy + sz) + sx * sy * sz;
        let be = p * (p + l) * (p + l);
        sum = sum + fac * cf_rc(al * al, be);
        fac = 0.25 * fac;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
        p = 0.25 * (p + l);
    }
    let a = (x + y + z + 2.0 * p) / 5.0;
    let dx = (a - x) / a;
    let dy = (a - y) / a;
    let dz = (a - z) / a;
    let dp = -0.5 * (dx + dy + dz);
    let e2 = dx * dy + dx * dz + dy * dz - 3.0 * dp * dp;
    let e3 = dx * dy * dz + 2.0 * e2 * dp + 4.0 * dp * dp * dp;
    let e4 = (2.0 * dx * dy * dz + e2 * dp + 3.0 * dp * dp * dp) * dp;
    let e5 = dx * dy * dz * dp * dp;
    let series = 1.0 - 3.0 * e2 / 14.0 + e3 / 6.0 + 9.0 * e2 * e2 / 88.0 - 3.0 * e4 / 22.0
        - 9.0 * e2 * e3 / 52.0 + 3.0 * e5 / 26.0;
    return 3.0 * sum + fac * series / (a * sqrt(a));
}

// ---------------------------------------------------------------------------------------
// Legendre integrals of a reduced amplitude φ_r ∈ [−π/2, π/2] given as (sin, cos), the
// parameter as (m, 1 − m) (spacetime::elliptic): F = s R_F(c², Δ², 1),
// Π(n) = F + (n/3) s³ R_J(c², Δ², 1, 1 − n s²), Δ² = 1 − m s² (DLMF 19.25.5, 19.25.14).

fn cf_delta2(s: f32, c: f32, m: f32, mc: f32) -> f32 {
    if (m <= 0.5) {
        return 1.0 - m * s * s;
    }
    return c * c + mc * s * s;
}

fn cf_f(s: f32, c: f32, m: f32, mc: f32) -> f32 {
    return s * cf_rf(c * c, cf_delta2(s, c, m, mc), 1.0);
}

// Π(n; φ_r|m) for n < 1 (no principal value).
fn cf_pi(n: f32, s: f32, c: f32, m: f32, mc: f32) -> f32 {
    let d2 = cf_delta2(s, c, m, mc);
    var q = 1.0 - n * s * s;
    if (n > 0.5) {
        q = c * c + (1.0 - n) * s * s;
    }
    return s * cf_rf(c * c, d2, 1.0) + n / 3.0 * s * s * s * cf_rj(c * c, d2, 1.0, q);
}

// ---------------------------------------------------------------------------------------
// Jacobi sn, cn, dn by the AGM and descending Landen scheme (A&S 16.4), the argument
// reduced by the period 2K (BIG: no reduction), negative m by the imaginary-modulus
// transformation (A&S 16.10); am(u) = π·turns + atan2(am_sin, am_cos).

struct CfJacobi {
    sn: f32,
    cn: f32,
    dn: f32,
    turns: f32,
    am_sin: f32,
    am_cos: f32,
}

fn cf_jacobi_reduced(u: f32, m: f32, mc: f32) -> vec3<f32> {
    if (m == 0.0) {
        return vec3<f32>(sin(u), cos(u), 1.0);
    }
    if (mc <= 0.0) {
        let sech = 1.0 / cosh(u);
        return vec3<f32>(tanh(u), sech, sech);
    }
    var a: array<f32, 12>;
    var c: array<f32, 12>;
    a[0] = 1.0;
    c[0] = sqrt(m);
    var b = sqrt(mc);
    var n = 0;
    while (n < 10 && abs(c[n]) > 1e-7 * a[n]) {
        let an = 0.5 * (a[n] + b);
        c[n + 1] = 0.5 * (a[n] - b);
        b = sqrt(a[n] * b);
        a[n + 1] = an;
        n = n + 1;
    }
    var phi = exp2(f32(n)) * a[n] * u;
    var prev = phi;
    for (var j = n; j >= 1; j = j - 1) {
        prev = phi;
        phi = 0.5 * (phi + asin(clamp(c[j] / a[j] * sin(phi), -1.0, 1.0)));
    }
    let s = sin(phi);
    let cp = cos(phi);
    var dn = sqrt(max(1.0 - m * s * s, 0.0));
    if (n > 0) {
        dn = cp / cos(prev - phi);
    }
    return vec3<f32>(s, cp, dn);
}

fn cf_jacobi(u: f32, m: f32, mc: f32, k: f32) -> CfJacobi {
    var turns = 0.0;
    var ur = u;
    if (k < BIG) {
        turns = round(u / (2.0 * k));
        ur = u - 2.0 * k * turns;
    }
    var r: vec3<f32>;
    if (m >= 0.0) {
        r = cf_jacobi_reduced(ur, m, mc);
    } else {
        // μ = −m/(1 − m), 1 − μ = 1/(1 − m), v = u√(1 − m).
        let v = cf_jacobi_reduced(ur * sqrt(mc), -m / mc, 1.0 / mc);
        r = vec3<f32>(sqrt(1.0 / mc) * v.x / v.z, v.y / v.z, 1.0 / v.z);
    }
    var out: CfJacobi;
    out.turns = turns;
    out.am_sin = r.x;
    out.am_cos = abs(r.y);
    var sign = 1.0;
    if (i32(turns) % 2 != 0) {
        sign = -1.0;
    }
    out.sn = sign * r.x;
    out.cn = sign * r.y;
    out.dn = r.z;
    return out;
}

// ---------------------------------------------------------------------------------------
// The ray (KerrRay::new): constants λ, η from the launch, the polar motion
// cos θ = √u₊ sn(X₀ + ωs | m_θ), the radial roots and their case, r(s), the Mino time
// to the end.

const CF_CASE_REAL: u32 = 1u;    // cases 1, 2: r = r₃ + r₄₃/(1 − n sn²(Y|k))
const CF_CASE_TWO: u32 = 3u;     // case 3: r from cn X
const CF_CASE_NONE: u32 = 4u;    // case 4: r = −z + a₁ tan(am X − ψ₀)

struct CfRay {
    ok: bool,
    escapes: bool,
    // The launch: energy, λ, η, Kerr–Schild azimuth φ̃₀ and radius.
    energy: f32,
    lambda: f32,
    eta: f32,
    phi0: f32,
    r0: f32,
    // Polar motion: u₊, 1 − u₊, parameter m_θ (and 1 − m_θ), ω, K(m_θ), X₀,
    // Π(u₊; ψ₀|m_θ) and the complete Π(u₊|m_θ).
    u_plus: f32,
    one_minus_u: f32,
    m_t: f32,
    mc_t: f32,
    omega: f32,
    k_t: f32,
    x0: f32,
    pi0: f32,
    pi_c: f32,
    // Radial motion: the form, roots (r₁ … r₄; case 3: r₁, r₂, A, B; case 4: z, a₁, ψ₀),
    // n, parameter, K (BIG where no reduction is needed), phase Y = y0 + c s.
    form: u32,
    turning: bool,
    r1: f32,
    r2: f32,
    r3: f32,
    r4: f32,
    n: f32,
    m_r: f32,
    mc_r: f32,
    k_r: f32,
    c: f32,
    y0: f32,
    // Mino time at the end (infinity or the horizon).
    s_end: f32,
}

// Largest root of the resolvent m³ + A m² + (A²/4 − C) m − B²/8 (radial_roots), Newton
// polished: (z, D₁, D₂) of r₁,₂ = −z ∓ √D₁, r₃,₄ = z ∓ √D₂.
fn cf_resolvent(a_: f32, b_: f32, c_: f32) -> vec3<f32> {
    let p2 = a_;
    let p1 = 0.25 * a_ * a_ - c_;
    let p0 = -0.125 * b_ * b_;
    let sh = p2 / 3.0;
    let p = p1 - p2 * p2 / 3.0;
    let q = 2.0 * p2 * p2 * p2 / 27.0 - p2 * p1 / 3.0 + p0;
    let disc = 0.25 * q * q + p * p * p / 27.0;
    var m: f32;
    if (disc > 0.0) {
        let w = -0.5 * q - select(-1.0, 1.0, q >= 0.0) * sqrt(disc);
        let u = sign(w) * pow(abs(w), 1.0 / 3.0);
        var t = 0.0;
        if (u != 0.0) {
            t = u - p / (3.0 * u);
        }
        m = t - sh;
    } else {
        let rr = sqrt(max(-p / 3.0, 0.0));
        var arg = 0.0;
        if (rr > 0.0) {
            arg = clamp(-0.5 * q / (rr * rr * rr), -1.0, 1.0);
        }
        m = 2.0 * rr * cos(acos(arg) / 3.0) - sh;
    }
    for (var i = 0; i < 4; i = i + 1) {
        let f = ((m + p2) * m + p1) * m + p0;
        let df = (3.0 * m + 2.0 * p2) * m + p1;
        if (df == 0.0) {
            break;
        }
        m = m - f / df;
    }
    let z = sqrt(0.5 * max(m, 0.0));
    return vec3<f32>(z, -0.5 * a_ - z * z + b_ / (4.0 * z), -0.5 * a_ - z * z - b_ / (4.0 * z));
}

fn cf_polish(r_in: f32, a_: f32, b_: f32, c_: f32) -> f32 {
    var r = r_in;
    for (var i = 0; i < 3; i = i + 1) {
        let f = ((r * r + a_) * r + b_) * r + c_;
        let df = (4.0 * r * r + 2.0 * a_) * r + b_;
        if (df == 0.0) {
            break;
        }
        let next = r - f / df;
        if (!finite(next) || abs(next - r) > 1e-3 * (1.0 + abs(r))) {
            break;
        }
        r = next;
    }
    return r;
}

// The radial phase at radius r (BIG: infinity) on the final branch (phase_at_radius,
// radial_phase).
fn cf_phase_at(ray: CfRay, r: f32) -> f32 {
    if (ray.form == CF_CASE_REAL) {
        let f = cf_real_phase(ray, r);
        if (ray.y0 >= 0.0 || ray.turning) {
            return f;
        }
        return -f;
    }
    if (ray.form == CF_CASE_TWO) {
        // cn X = (A(r − r₁) − B(r − r₂))/(A(r − r₁) + B(r − r₂)), sn X ≥ 0 (r3 = A, r4 = B).
        let aa = ray.r3;
        let bb = ray.r4;
        var cn = (aa - bb) / (aa + bb);
        var sn = 2.0 * sqrt(aa * bb) / (aa + bb);
        if (r < BIG) {
            let u = aa * (r - ray.r1);
            let v = bb * (r - ray.r2);
            cn = (u - v) / (u + v);
            sn = 2.0 * sqrt(max(u * v, 0.0)) / (u + v);
        }
        return cf_f_any(sn, cn, ray.m_r, ray.mc_r, ray.k_r);
    }
    // Case 4: ψ = atan((r + z)/a₁) + ψ₀ (r1 = z, r2 = a₁, r3 = ψ₀).
    var psi = 0.5 * PI + ray.r3;
    if (r < BIG) {
        psi = atan((r + ray.r1) / ray.r2) + ray.r3;
    }
    let turns = round(psi / PI);
    let pr = psi - turns * PI;
    return cf_f(sin(pr), cos(pr), ray.m_r, ray.mc_r) + 2.0 * turns * ray.k_r;
}

// F(ψ(r)|k) of cases 1, 2 (real_phase): sin²ψ = r₃₁(r − r₄)/(r₄₁(r − r₃)),
// cos²ψ = r₄₃(r − r₁)/(r₄₁(r − r₃)); r = BIG: infinity.
fn cf_real_phase(ray: CfRay, r: f32) -> f32 {
    let r41 = ray.r4 - ray.r1;
    var s2 = (ray.r3 - ray.r1) / r41;
    var c2 = (ray.r4 - ray.r3) / r41;
    if (r < BIG) {
        let den = r41 * (r - ray.r3);
        s2 = (ray.r3 - ray.r1) * (r - ray.r4) / den;
        c2 = (ray.r4 - ray.r3) * (r - ray.r1) / den;
    }
    return cf_f(sqrt(max(s2, 0.0)), sqrt(max(c2, 0.0)), ray.m_r, ray.mc_r);
}

// F of an amplitude in [0, π] given by (sin, cos), cos possibly negative.
fn cf_f_any(s: f32, c: f32, m: f32, mc: f32, k: f32) -> f32 {
    if (c >= 0.0) {
        return cf_f(s, c, m, mc);
    }
    return cf_f(-s, -c, m, mc) + 2.0 * k;
}

// (r, dr/ds) at Mino time s (KerrRay::radius).
fn cf_radius(ray: CfRay, s: f32) -> vec2<f32> {
    let y = ray.y0 + ray.c * s;
    let j = cf_jacobi(y, ray.m_r, ray.mc_r, ray.k_r);
    if (ray.form == CF_CASE_REAL) {
        let q = 1.0 - ray.n * j.sn * j.sn;
        let r43 = ray.r4 - ray.r3;
        return vec2<f32>(ray.r3 + r43 / q, r43 * 2.0 * ray.n * j.sn * j.cn * j.dn / (q * q) * ray.c);
    }
    if (ray.form == CF_CASE_TWO) {
        let aa = ray.r3;
        let bb = ray.r4;
        let pp = bb * ray.r2 - aa * ray.r1;
        let qq = bb * ray.r2 + aa * ray.r1;
        let uu = bb - aa;
        let vv = bb + aa;
        let den = uu + vv * j.cn;
        return vec2<f32>((pp + qq * j.cn) / den, (qq * uu - pp * vv) * (-j.sn * j.dn) / (den * den) * ray.c);
    }
    let psi = j.turns * PI + atan2(j.am_sin, j.am_cos) - ray.r3;
    let cp = cos(psi);
    return vec2<f32>(-ray.r1 + ray.r2 * sin(psi) / cp, ray.r2 / (cp * cp) * j.dn * ray.c);
}

fn cf_fail() -> CfRay {
    var ray: CfRay;
    ray.ok = false;
    return ray;
}

// The closed form of the backward ray from x with covariant momentum (pt, p) (Kerr–Schild
// Cartesian, home sheet).
fn closed_form_ray(x: vec3<f32>, p: vec3<f32>, pt: f32) -> CfRay {
    let mass = P.mass;
    let a = P.spin;
    let r_plus = P.horizon;
    let r_minus = P.inner_horizon;
    let r0 = kn_radius(x, 1.0);
    let energy = pt;
    if (!(r0 > r_plus * (1.0 + 1e-4)) || !(energy > 0.0)) {
        return cf_fail();
    }
    let a2 = a * a;
    let ra2 = r0 * r0 + a2;
    let rho2 = x.x * x.x + x.y * x.y;
    let ct0 = clamp(x.z / r0, -1.0, 1.0);
    let s2t0 = rho2 / ra2;
    let k_phi = x.x * p.y - x.y * p.x;
    let lambda = -k_phi / energy;
    // k_θ sin θ = cos θ (x p_x + y p_y) − r sin²θ p_z (kerr_newman::carter_constant).
    let axial = (x.x * p.x + x.y * p.y) * ct0 - p.z * r0 * s2t0;
    if (!(s2t0 > 1e-12)) {
        return cf_fail();
    }
    let eta = (axial * axial + ct0 * ct0 * k_phi * k_phi) / s2t0 / (energy * energy)
        - ct0 * ct0 * a2;
    if (!(eta > 1e-6 * mass * mass)) {
        return cf_fail();
    }
    // Signs of k^r and k^θ: k_r(BL) = k_r(spheroidal KS) + (2Mr/Δ) k_t + (a/Δ) k_φ.
    let delta = r0 * r0 - 2.0 * mass * r0 + a2;
    let kr_sph = (p.x * (r0 * x.x + a * x.y) + p.y * (r0 * x.y - a * x.x)) / ra2 + p.z * x.z / r0;
    let kr_bl = kr_sph + (2.0 * mass * r0 * pt + a * k_phi) / delta;
    let nu_r = select(-1.0, 1.0, kr_bl >= 0.0);
    let k_theta = axial / sqrt(s2t0);
    let nu_theta = select(-1.0, 1.0, k_theta >= 0.0);

    var ray: CfRay;
    ray.ok = true;
    ray.energy = energy;
    ray.lambda = lambda;
    ray.eta = eta;
    ray.r0 = r0;
    // x + iy = (r + ia) sin θ e^{iφ̃}.
    ray.phi0 = atan2(x.y, x.x) - atan2(a, r0);

    // Polar motion (GL §III): a²(u₊ − u)(u − u₋) with w = −a²u₋ = η/u₊.
    let s_ = eta + lambda * lambda - a2;
    let dq = sqrt(s_ * s_ + 4.0 * a2 * eta);
    var w = 0.5 * (s_ + dq);
    if (s_ < 0.0) {
        w = 2.0 * a2 * eta / (dq - s_);
    }
    ray.u_plus = eta / w;
    ray.one_minus_u = lambda * lambda / (a2 + w);
    ray.m_t = -a2 * ray.u_plus / w;
    ray.mc_t = 1.0 + a2 * ray.u_plus / w;
    ray.omega = sqrt(w);
    ray.k_t = cf_rf(0.0, ray.mc_t, 1.0);
    ray.pi_c = ray.k_t + ray.u_plus / 3.0 * cf_rj(0.0, ray.mc_t, 1.0, ray.one_minus_u);
    let x_sin = clamp(ct0 / sqrt(ray.u_plus), -1.0, 1.0);
    let theta_dot = k_theta / energy;
    let x_cos_mag = sqrt(s2t0 * theta_dot * theta_dot / ((a2 * ct0 * ct0 + w) * ray.u_plus));
    let x_cos = -nu_theta * min(x_cos_mag, 1.0);
    var am_s = x_sin;
    var am_c = x_cos;
    var turns0 = 0.0;
    if (x_cos < 0.0) {
        am_s = -x_sin;
        am_c = -x_cos;
        turns0 = 1.0;
    }
    ray.x0 = cf_f(am_s, am_c, ray.m_t, ray.mc_t) + 2.0 * turns0 * ray.k_t;
    ray.pi0 = cf_pi(ray.u_plus, am_s, am_c, ray.m_t, ray.mc_t) + 2.0 * turns0 * ray.pi_c;

    // Radial roots and case (GL §IV; KerrRay::new).
    let a_ = a2 - eta - lambda * lambda;
    let b_ = 2.0 * mass * (eta + (lambda - a) * (lambda - a));
    let c_ = -a2 * eta;
    let zd = cf_resolvent(a_, b_, c_);
    let z = zd.x;
    if (!(z > 0.0) || !finite(zd.y) || !finite(zd.z)) {
        return cf_fail();
    }
    ray.turning = false;
    if (zd.z >= 0.0) {
        let s1 = sqrt(max(zd.y, 0.0));
        let s2 = sqrt(zd.z);
        ray.r1 = -z - s1;
        ray.r2 = -z + s1;
        ray.r3 = z - s2;
        ray.r4 = cf_polish(z + s2, a_, b_, c_);
        if (s2 > 1e-2 * max(z, 1.0)) {
            ray.r3 = cf_polish(ray.r3, a_, b_, c_);
        }
        let r31 = ray.r3 - ray.r1;
        let r32 = ray.r3 - ray.r2;
        let r41 = ray.r4 - ray.r1;
        let r42 = ray.r4 - ray.r2;
        let r43 = ray.r4 - ray.r3;
        let r21 = ray.r2 - ray.r1;
        ray.form = CF_CASE_REAL;
        ray.m_r = r32 * r41 / (r31 * r42);
        ray.mc_r = r21 * r43 / (r31 * r42);
        // Near a double root r₃ = r₄ (the photon shell) f32 has too few digits of the
        // phase: integrate.
        if (!(ray.mc_r > 1e-4)) {
            return cf_fail();
        }
        ray.n = r41 / r31;
        ray.turning = ray.r4 > r_plus;
        if (ray.turning && r0 < ray.r4) {
            return cf_fail();
        }
        ray.k_r = BIG;
        ray.c = 0.5 * sqrt(r31 * r42);
        ray.y0 = nu_r * cf_real_phase(ray, r0);
    } else if (zd.y >= 0.0) {
        let s1 = sqrt(zd.y);
        let r1 = cf_polish(-z - s1, a_, b_, c_);
        let r2 = cf_polish(-z + s1, a_, b_, c_);
        let im = sqrt(-zd.z);
        let aa = sqrt((z - r2) * (z - r2) + im * im);
        let bb = sqrt((z - r1) * (z - r1) + im * im);
        let r21 = r2 - r1;
        ray.form = CF_CASE_TWO;
        ray.r1 = r1;
        ray.r2 = r2;
        ray.r3 = aa;
        ray.r4 = bb;
        ray.m_r = ((aa + bb) * (aa + bb) - r21 * r21) / (4.0 * aa * bb);
        ray.mc_r = (r21 * r21 - (aa - bb) * (aa - bb)) / (4.0 * aa * bb);
        if (!(ray.mc_r > 1e-4)) {
            return cf_fail();
        }
        ray.k_r = cf_rf(0.0, ray.mc_r, 1.0);
        ray.c = nu_r * sqrt(aa * bb);
        ray.y0 = 0.0;
        ray.y0 = cf_phase_at(ray, r0);
    } else {
        let a1 = sqrt(-zd.y);
        let a2_ = sqrt(-zd.z);
        let cc = sqrt(4.0 * z * z + (a2_ - a1) * (a2_ - a1));
        let dd = sqrt(4.0 * z * z + (a2_ + a1) * (a2_ + a1));
        ray.form = CF_CASE_NONE;
        ray.m_r = 4.0 * cc * dd / ((cc + dd) * (cc + dd));
        ray.mc_r = ((cc - dd) / (cc + dd)) * ((cc - dd) / (cc + dd));
        if (!(ray.mc_r > 1e-4)) {
            return cf_fail();
        }
        let g0sq = (4.0 * a1 * a1 - (cc - dd) * (cc - dd)) / ((cc + dd) * (cc + dd) - 4.0 * a1 * a1);
        ray.r1 = z;
        ray.r2 = a1;
        ray.r3 = atan(sqrt(max(g0sq, 0.0)));
        ray.k_r = cf_rf(0.0, ray.mc_r, 1.0);
        ray.c = nu_r * 0.5 * (cc + dd);
        ray.y0 = cf_phase_at(ray, r0);
    }
    // The end: infinity on the outgoing branch, or the horizon.
    ray.escapes = nu_r > 0.0 || ray.turning;
    if (ray.escapes) {
        ray.s_end = (cf_phase_at(ray, BIG) - ray.y0) / ray.c;
    } else {
        ray.s_end = (cf_phase_at(ray, r_plus) - ray.y0) / ray.c;
    }
    if (!(ray.s_end > 0.0) || !finite(ray.s_end) || !finite(ray.x0) || !finite(ray.pi0)
        || !finite(ray.y0)) {
        return cf_fail();
    }
    return ray;
}

// The Mino time of the j-th equatorial crossing from the launch (j = 0, 1, …: sn(X₀ + ωs)
// = 0 at X = 2iK, i > X₀/2K), or BIG past the end. By index, so that f32 rounding of a
// crossing's own X cannot make it come round twice.
// A crossing within a thousandth of a half-oscillation of the launch is the launch
// itself (a camera in the plane, X₀ = 2iK up to rounding): it is skipped, as the CPU's
// driver skips a launch within rounding of the plane.
fn cf_crossing(ray: CfRay, j: u32) -> f32 {
    let period = 2.0 * ray.k_t;
    var first = floor(ray.x0 / period) + 1.0;
    if ((first * period - ray.x0) < 1e-3 * period) {
        first = first + 1.0;
    }
    let sj = ((first + f32(j)) * period - ray.x0) / ray.omega;
    if (sj < ray.s_end) {
        return sj;
    }
    return BIG;
}

// ∫ f ds over the monotone radial piece [r_a, r_b] (r_b may be BIG), f = a(2Mr − aλ)/Δ
// (`time` false: the azimuth's radial part) or (r² + a²)(r² + a² − aλ)/Δ (`time` true:
// t̄'s), by Gauss–Legendre in x = w/(1 + w), w = √(r − r_base): r_base = r₄ for a piece
// that starts at the turning point (the 1/√(r − r₄) of ds = dr/√R becomes regular),
// else r₊; the map also takes r → ∞ to x → 1, where the azimuth's integrand vanishes
// like (1 − x)³ (t̄'s grows there: it is only taken over finite pieces).
fn cf_radial_piece(ray: CfRay, r_a: f32, r_b: f32, at_turn: bool, time: bool) -> f32 {
    let a = P.spin;
    let mass = P.mass;
    var base = P.horizon;
    if (at_turn) {
        base = ray.r4;
    }
    let wa = sqrt(max(r_a - base, 0.0));
    let xa = wa / (1.0 + wa);
    var xb = 1.0;
    if (r_b < BIG) {
        let wb = sqrt(max(r_b - base, 0.0));
        xb = wb / (1.0 + wb);
    }
    let half = 0.5 * (xb - xa);
    let mid = 0.5 * (xa + xb);
    let a_ = a * a - ray.eta - ray.lambda * ray.lambda;
    let b_ = 2.0 * mass * (ray.eta + (ray.lambda - a) * (ray.lambda - a));
    var sum = 0.0;
    var nodes = CF_GL_NODES;
    var weights = CF_GL_WEIGHTS;
    for (var i = 0u; i < CF_GL_ORDER; i = i + 1u) {
        let xi = mid + half * nodes[i];
        let t = xi / (1.0 - xi);
        let r = base + t * t;
        let delta = r * r - 2.0 * mass * r + a * a;
        var f = a * (2.0 * mass * r - a * ray.lambda) / delta;
        if (time) {
            let ra = r * r + a * a;
            f = ra * (ra - a * ray.lambda) / delta;
        }
        // dr/dx = 2t/(1 − x)²; ds = dr/√R.
        var inv_sqrt_r_dr: f32;
        if (at_turn) {
            // R = (r − r₄)(r − r₁)(r − r₂)(r − r₃), r − r₄ = t².
            let rest = (r - ray.r1) * (r - ray.r2) * (r - ray.r3);
            inv_sqrt_r_dr = 2.0 / (sqrt(max(rest, 1e-30)) * (1.0 - xi) * (1.0 - xi));
        } else {
            let big_r = ((r * r + a_) * r + b_) * r - a * a * ray.eta;
            inv_sqrt_r_dr = 2.0 * t / (sqrt(max(big_r, 1e-30)) * (1.0 - xi) * (1.0 - xi));
        }
        sum = sum + weights[i] * f * inv_sqrt_r_dr;
    }
    return half * sum;
}

// The polar part of the azimuth from the launch to the polar phase whose Jacobi functions
// are `j`: Δφ_θ = −λ (Π(u₊; am X|m_θ) − Π(u₊; am X₀|m_θ))/ω.
fn cf_dphi_theta(ray: CfRay, j: CfJacobi) -> f32 {
    if (ray.lambda == 0.0) {
        return 0.0;
    }
    let pi_x = cf_pi(ray.u_plus, j.am_sin, j.am_cos, ray.m_t, ray.mc_t) + 2.0 * j.turns * ray.pi_c;
    return -ray.lambda * (pi_x - ray.pi0) / ray.omega;
}

// A(r) = ∫a/Δ dr = a ln((r − r₊)/(r − r₋))/(r₊ − r₋), 0 at infinity: the Kerr–Schild
// azimuth φ̃ less the Boyer–Lindquist φ.
fn cf_a_offset(r: f32) -> f32 {
    return P.spin / (P.horizon - P.inner_horizon)
        * log((r - P.horizon) / (r - P.inner_horizon));
}

// The radial integral of the azimuth (time false: a(2Mr − aλ)/Δ) or of t̄ (time true:
// (r² + a²)(r² + a² − aλ)/Δ) over ds from the launch to radius r at radial phase y (r
// BIG: infinity): P(y) − P(Y₀) with P(y) = sign(y) ∫ from the turning point to r for a
// ray that has one (`whole` = P(Y₀), cf_turning_piece), else the monotone piece.
fn cf_radial_from_launch(ray: CfRay, y: f32, r: f32, whole: f32, time: bool) -> f32 {
    if (ray.turning) {
        return sign(y) * cf_radial_piece(ray, ray.r4, r, true, time) - whole;
    }
    return cf_radial_piece(ray, min(r, ray.r0), max(r, ray.r0), false, time);
}

// The direction the ray escapes in, as sky_direction's (KerrRay::new's φ̃∞ =
// φ̃₀ − A(r₀) + Δφ_r + Δφ_θ, A = ∫a/Δ dr).
fn cf_escape_direction(ray: CfRay) -> vec3<f32> {
    let a = P.spin;
    let j = cf_jacobi(ray.x0 + ray.omega * ray.s_end, ray.m_t, ray.mc_t, ray.k_t);
    let ct = sqrt(ray.u_plus) * j.sn;
    let st = sqrt(max(ray.one_minus_u + ray.u_plus * j.cn * j.cn, 0.0));
    let dphi_theta = cf_dphi_theta(ray, j);
    var radial = 0.0;
    if (a != 0.0) {
        // To infinity, on the way out (phase Y > 0).
        radial = cf_radial_from_launch(ray, 1.0, BIG, cf_turning_piece(ray, false), false);
    }
    let phi = ray.phi0 - cf_a_offset(ray.r0) - radial + dphi_theta;
    return vec3<f32>(st * cos(phi), st * sin(phi), ct);
}

// ---------------------------------------------------------------------------------------
// The volume disk in closed form (spacetime::kerr_rays::trace_closed_form with the pixel
// observer's closed-form rules): exact states of the ray at Mino times s, each computed
// from the launch (no chain: f32 errors do not pile up along a ray), handed to `accept`
// as the integrator's steps are. Within the gas's radius the ray goes from band entry to
// band exit of |cos θ| ≤ P.vol_band (the gas's polar band, VolumeDisk::polar_band) in
// chords of L = max(2H, √(8 ε H r²/3M)), ε = CHORD_SAG (the chord strays ≤ ε H from the
// ray, κ ≤ 3M/r²); outside the band it jumps to the next entry. With light-travel time
// each state's Kerr–Schild t̄ is in closed form too (cf_time).

// More states than any ray through the gas takes (the CPU's average is ~10): a ray that
// needs them is handed to the integrator.
const CF_MAX_STATES: u32 = 256u;

// The lowest turning point, in units of r₊, at which cf_time is trusted (see cf_volume).
const CF_TIME_MIN_TURN: f32 = 1.5;

struct CfState {
    ok: bool,
    x: vec3<f32>,
    p: vec3<f32>,
    r: f32,
    // dr/ds, cos θ, d cos θ/ds.
    dr: f32,
    ct: f32,
    dct: f32,
    // The polar phase's amplitude (cf_jacobi's turns, sin and cos of the reduced one).
    am_turns: f32,
    am_sin: f32,
    am_cos: f32,
}

// For a ray with a turning point, the signed piece P(Y₀) = sign(Y₀) ∫ f ds from the
// turning point to the launch (once per ray; f as in cf_radial_from_launch, the azimuth's
// vanishing without spin): the radial integral from the launch to phase Y is
// P(Y) − P(Y₀), P(Y) = sign(Y) ∫ from r₄ to r(Y), which covers a launch on the way in
// (Y₀ < 0) and one already on the way out (Y₀ > 0).
fn cf_turning_piece(ray: CfRay, time: bool) -> f32 {
    if (ray.turning && (time || P.spin != 0.0)) {
        return sign(ray.y0) * cf_radial_piece(ray, ray.r4, ray.r0, true, time);
    }
    return 0.0;
}

// The ray's point at Mino time s: Kerr–Schild Cartesian position and covariant momentum
// (`whole`: cf_turning_piece(ray, false)).
// φ̃(s) = φ̃₀ − A(r₀) + A(r) − ∫a(2Mr − aλ)/Δ ds + Δφ_θ(s), A(r) = ∫a/Δ dr (as
// cf_escape_direction at the end); the momentum k_BL = E(1, r′/Δ, θ′, −λ), its
// spheroidal Kerr–Schild k_r = k_r,BL − (2MrE + a k_φ)/Δ, then Cartesian: with (u, v)
// the (x, y) components turned by −φ̃, k_r = sin θ u + cos θ k_z,
// k_θ = cos θ (r u + a v) − r sin θ k_z, k_φ = sin θ (r v − a u), solved in closed form
// (the 2 × 2 determinant is −Σ/r).
fn cf_state(ray: CfRay, s: f32, whole: f32) -> CfState {
    var st: CfState;
    st.ok = false;
    let a = P.spin;
    let mass = P.mass;
    let rd = cf_radius(ray, s);
    let r = rd.x;
    let j = cf_jacobi(ray.x0 + ray.omega * s, ray.m_t, ray.mc_t, ray.k_t);
    let su = sqrt(ray.u_plus);
    let ct = su * j.sn;
    let sin_t = sqrt(max(ray.one_minus_u + ray.u_plus * j.cn * j.cn, 0.0));
    let dct = su * ray.omega * j.cn * j.dn;
    if (!finite(r) || !(r > P.horizon) || !(sin_t > 1e-3)) {
        return st;
    }
    let dphi_theta = cf_dphi_theta(ray, j);
    var radial = 0.0;
    var offset = 0.0;
    if (a != 0.0) {
        radial = cf_radial_from_launch(ray, ray.y0 + ray.c * s, r, whole, false);
        offset = cf_a_offset(r) - cf_a_offset(ray.r0);
    }
    let phi = ray.phi0 + offset - radial + dphi_theta;
    let cp = cos(phi);
    let sp = sin(phi);
    st.x = vec3<f32>((r * cp - a * sp) * sin_t, (r * sp + a * cp) * sin_t, r * ct);
    let e = ray.energy;
    let delta = r * r - 2.0 * mass * r + a * a;
    let k_phi = -e * ray.lambda;
    let k_r = e * rd.y / delta - (2.0 * mass * r * e + a * k_phi) / delta;
    let k_th = -e * dct / sin_t;
    let sigma = r * r + a * a * ct * ct;
    let q = k_th - a * ct * k_phi / (r * sin_t);
    let u = r * (r * sin_t * k_r + ct * q) / sigma;
    let kz = (ct * (r * r + a * a) * k_r - r * sin_t * q) / sigma;
    let v = (k_phi / sin_t + a * u) / r;
    st.p = vec3<f32>(cp * u - sp * v, sp * u + cp * v, kz);
    st.r = r;
    st.dr = rd.y;
    st.ct = ct;
    st.dct = dct;
    st.am_turns = j.turns;
    st.am_sin = j.am_sin;
    st.am_cos = j.am_cos;
    st.ok = finite3(st.x) && finite3(st.p);
    return st;
}

// Light-travel time in closed form: t̄′ = [2Mr r′ − P(r)]/Δ + a² − aλ − a² cos²θ
// (kerr_rays::dense, P = (r² + a²)(r² + a² − aλ)) integrates to
// t̄(s) − t̄₀ = T(r) − T(r₀) − ∫P/Δ ds + (a² − aλ) s − a²∫cos²θ ds, with
// T(r) = ∫2Mr/Δ dr = 2M (r₊ ln(r − r₊) − r₋ ln(r − r₋))/(r₊ − r₋), the radial integral
// over monotone pieces as the azimuth's (cf_radial_piece, the turning point's piece
// signed), and with cos θ = √u₊ sn X, ∫sn² dX = (X − E(am X|m))/m and m = −a²u₊/w:
// a²∫cos²θ ds = −ω [(X − E(am X)) − (X₀ − E(am X₀))].
struct CfTime {
    whole: f32,
    e_c: f32,
    x0_term: f32,
    t_r0: f32,
}

fn cf_ks_time(r: f32) -> f32 {
    let rp = P.horizon;
    let rm = P.inner_horizon;
    var lm = 0.0;
    if (rm > 0.0) {
        lm = rm * log(r - rm);
    }
    return 2.0 * P.mass / (rp - rm) * (rp * log(r - rp) - lm);
}

// E(φ|m) of the amplitude φ = turns π + φ_r (sin, cos of φ_r) with the complete E(m):
// sin φ_r R_F(c², Δ², 1) − (m/3) sin³φ_r R_D(c², Δ², 1) + 2 turns E(m), R_D = R_J(·, z, z).
fn cf_e(turns: f32, s: f32, c: f32, m: f32, mc: f32, e_c: f32) -> f32 {
    let d2 = cf_delta2(s, c, m, mc);
    let cc = c * c;
    return s * cf_rf(cc, d2, 1.0) - m / 3.0 * s * s * s * cf_rj(cc, d2, 1.0, 1.0)
        + 2.0 * turns * e_c;
}

fn cf_time_setup(ray: CfRay) -> CfTime {
    var tm: CfTime;
    tm.whole = cf_turning_piece(ray, true);
    tm.e_c = cf_rf(0.0, ray.mc_t, 1.0) - ray.m_t / 3.0 * cf_rj(0.0, ray.mc_t, 1.0, 1.0);
    let j = cf_jacobi(ray.x0, ray.m_t, ray.mc_t, ray.k_t);
    tm.x0_term = ray.x0 - cf_e(j.turns, j.am_sin, j.am_cos, ray.m_t, ray.mc_t, tm.e_c);
    tm.t_r0 = cf_ks_time(ray.r0);
    return tm;
}

// t̄(s) − t̄₀ at the state `st` of Mino time s.
fn cf_time(ray: CfRay, st: CfState, s: f32, tm: CfTime) -> f32 {
    let a = P.spin;
    let radial = cf_radial_from_launch(ray, ray.y0 + ray.c * s, st.r, tm.whole, true);
    let x = ray.x0 + ray.omega * s;
    let e_x = cf_e(st.am_turns, st.am_sin, st.am_cos, ray.m_t, ray.mc_t, tm.e_c);
    let cos_part = -ray.omega * ((x - e_x) - tm.x0_term);
    return cf_ks_time(st.r) - tm.t_r0 - radial + (a * a - a * ray.lambda) * s - cos_part;
}

// The Mino time where the ray enters r ≤ r_in from outside, or −1 if it never does
// (the phase at that radius on either branch, checked by the radius it gives).
fn cf_entry_at_radius(ray: CfRay, r_in: f32) -> f32 {
    var phases = vec2<f32>(BIG, BIG);
    if (ray.form == CF_CASE_REAL) {
        if (ray.turning && ray.r4 > r_in) {
            return -1.0;
        }
        let f = cf_real_phase(ray, r_in);
        phases = vec2<f32>(-f, f);
    } else {
        phases.x = cf_phase_at(ray, r_in);
    }
    var best = BIG;
    for (var i = 0; i < 2; i = i + 1) {
        let y = phases[i];
        if (y >= BIG) {
            continue;
        }
        let s = (y - ray.y0) / ray.c;
        // (f32 gives r to ~10⁻³ of itself out here: the check only rejects a branch
        // the ray is not on.)
        if (s > 0.0 && s < ray.s_end && abs(cf_radius(ray, s).x - r_in) < 0.05 * r_in) {
            best = min(best, s);
        }
    }
    if (best >= BIG) {
        return -1.0;
    }
    return best;
}

// Runs the volume along the closed-form ray: 1 done (the ray left the gas or fell in), 0
// absorbed, −1 where f32 cannot follow it (the caller integrates from scratch).
fn cf_volume(ray: CfRay, acc: ptr<function, Acc>, steps: ptr<function, u32>) -> i32 {
    // Root cases 3 and 4 (the rays that fall in without a turning point): f32 gives
    // their r(s) to ~10⁻³ of r only (measured against the CPU, gpu/tests/closed_form.rs),
    // coarser than the finest turbulence cells; the integrator follows those.
    if (ray.form != CF_CASE_REAL) {
        return -1;
    }
    let a = P.spin;
    let e = ray.energy;
    let r_gas = CLOSED_FORM_GAS_MARGIN * P.vol_r_max;
    var s = 0.0;
    if (ray.r0 > r_gas) {
        s = cf_entry_at_radius(ray, r_gas);
        if (s < 0.0) {
            return 1;
        }
    }
    // Light-travel time: t̄ − t̄₀ at each state in closed form (cf_time).
    let timed = has(FLAG_LIGHT_TRAVEL);
    var tm: CfTime;
    if (timed) {
        // A turning point near the horizon (prograde rays about the photon ring: at
        // a = 0.9 the shell reaches down to 1.56 M, r₊ = 1.44 M) brings the pole of
        // t̄'s radial part, (r² + a²)²/Δ at r₊, close to the 16-point sum's interval,
        // which then loses its accuracy (a dark streak at the shadow's prograde edge on
        // lavapipe): those rays are integrated.
        if (ray.turning && ray.r4 < CF_TIME_MIN_TURN * P.horizon) {
            return -1;
        }
        tm = cf_time_setup(ray);
    }
    var t0 = 0.0;
    var t_known = false;
    // The band |cos θ| ≤ c: |X_θ − 2jK| ≤ X_c (none to leave where √u₊ ≤ c).
    let su = sqrt(ray.u_plus);
    let period = 2.0 * ray.k_t;
    var x_c = BIG;
    if (P.vol_band < su) {
        let v = P.vol_band / su;
        x_c = cf_f(v, sqrt(max(1.0 - v * v, 0.0)), ray.m_t, ray.mc_t);
    }
    let r_stop = max(P.capture_inside, P.capture_radius);
    let whole = cf_turning_piece(ray, false);
    var st = cf_state(ray, s, whole);
    if (!st.ok) {
        return -1;
    }
    var entered = true;
    for (var i = 0u; i < min(P.max_steps, CF_MAX_STATES); i = i + 1u) {
        // Out of the gas: beyond its radius on the way out, or inside the emitters' inner
        // edge on the final plunge.
        if ((st.r > r_gas && st.dr > 0.0) || (!ray.escapes && st.r <= r_stop)) {
            return 1;
        }
        let xt = ray.x0 + ray.omega * s;
        let from_crossing = xt - period * round(xt / period);
        if (!entered && x_c < BIG && abs(from_crossing) > x_c + 1e-5 * (abs(xt) + period)) {
            let entry = period * floor((xt + x_c) / period) + period - x_c;
            let s_entry = (entry - ray.x0) / ray.omega;
            if (!(s_entry > s) || s_entry >= ray.s_end) {
                return 1;
            }
            s = s_entry;
            t_known = false;
            st = cf_state(ray, s, whole);
            if (!st.ok) {
                return -1;
            }
            *steps = *steps + 1u;
            entered = true;
            continue;
        }
        entered = false;
        // The chord: L of the gas's scale height (PixelObserver::max_step in closed form),
        // as an affine step over the speed min(|k|, 2|dx/dλ|), then Mino time ds = E dλ/Σ.
        let rc = clamp(length(st.x), P.vol_r_in, P.vol_r_max);
        let h = disk_height(rc);
        let len = max(2.0 * h, sqrt(8.0 * CHORD_SAG * h * rc * rc / (3.0 * P.mass)));
        let v = hamilton(st.x, st.p, e, 1.0).dx;
        let speed = max(min(length(st.p), 2.0 * length(v)), 1e-12);
        let len_fraction = min(len, P.max_step_fraction * st.r);
        let sigma0 = st.r * st.r + a * a * st.ct * st.ct;
        var s_next = s + len_fraction / speed * e / sigma0;
        if (!ray.escapes) {
            s_next = min(s_next, 0.5 * (s + ray.s_end));
        }
        let nx = cf_state(ray, s_next, whole);
        if (!nx.ok) {
            return -1;
        }
        // The affine length of the chord: the Hermite rule on λ′ = Σ/E.
        let hs = s_next - s;
        let sigma1 = nx.r * nx.r + a * a * nx.ct * nx.ct;
        let d0 = 2.0 * (st.r * st.dr + a * a * st.ct * st.dct);
        let d1 = 2.0 * (nx.r * nx.dr + a * a * nx.ct * nx.dct);
        let dl = (0.5 * hs * (sigma0 + sigma1) + hs * hs / 12.0 * (d0 - d1)) / e;
        *steps = *steps + 1u;
        var t1 = 0.0;
        if (timed) {
            if (!t_known) {
                t0 = cf_time(ray, st, s, tm);
            }
            t1 = cf_time(ray, nx, s_next, tm);
        }
        if (!accept(acc, st.x, st.p, 1.0, nx.x, nx.p, 1.0, e, dl, t0, t1)) {
            return 0;
        }
        st = nx;
        s = s_next;
        // The chord's end is the next one's start.
        t0 = t1;
        t_known = true;
    }
    return -1;
}

// Follows the ray in closed form, handing the thin disk each crossing (see the top);
// `ok = false` in the result: no closed form for this ray.
struct CfOut {
    ok: bool,
    out: RayOut,
}

fn trace_closed_form(x: vec3<f32>, p: vec3<f32>, pt: f32, acc: ptr<function, Acc>) -> CfOut {
    var res: CfOut;
    res.ok = false;
    let ray = closed_form_ray(x, p, pt);
    if (!ray.ok) {
        return res;
    }
    res.ok = true;
    res.out.fate = FATE_HORIZON;
    res.out.steps = 0u;
    res.out.universe = 0;
    res.out.direction = vec3<f32>(0.0);
    let a = P.spin;
    let mass = P.mass;
    var s = 0.0;
    if (has(FLAG_VOLUME)) {
        var steps = 0u;
        let done = cf_volume(ray, acc, &steps);
        res.out.steps = steps;
        if (done < 0) {
            // Not in f32: the caller integrates the ray, from an untouched accumulator.
            *acc = acc_empty();
            res.ok = false;
            return res;
        }
        if (done == 0) {
            res.out.fate = FATE_ABSORBED;
            return res;
        }
    }
    if (has(FLAG_THIN)) {
        for (var i = 0u; i < P.max_steps; i = i + 1u) {
            s = cf_crossing(ray, i);
            if (s >= BIG) {
                break;
            }
            res.out.steps = res.out.steps + 1u;
            let rd = cf_radius(ray, s);
            let r = rd.x;
            if (!finite(r)) {
                res.ok = false;
                return res;
            }
            if (r >= P.thin_r_in && r <= P.thin_r_out) {
                // The point of radius r in the plane at φ̃ = 0: x = (r cos φ̃ − a sin φ̃),
                // y = (r sin φ̃ + a cos φ̃), z = 0.
                let pos = vec3<f32>(r, a, 0.0);
                // BL covariant k = E (1, (dr/ds)/Δ, dθ/ds, −λ); dθ/ds = −√u₊ ω cn dn / sin θ
                // with dn = 1, sin θ = 1 on the plane and cn(X_θ) = cn(2jK) = (−1)^j.
                let delta = r * r - 2.0 * mass * r + a * a;
                let j = round((ray.x0 + ray.omega * s) / (2.0 * ray.k_t));
                let cn = select(-1.0, 1.0, i32(j) % 2 == 0);
                let k_r = ray.energy * rd.y / delta;
                let k_th = -ray.energy * sqrt(ray.u_plus) * ray.omega * cn;
                let k_ph = -ray.energy * ray.lambda;
                // Spheroidal Kerr–Schild k_r, then Cartesian at φ̃ = 0, θ = π/2:
                // k_r = k_x, k_φ̃ = −a k_x + r k_y, k_θ = −r k_z.
                let kr_sph = k_r - (2.0 * mass * r * ray.energy + a * k_ph) / delta;
                let kx = kr_sph;
                let ky = (k_ph + a * kx) / r;
                let kz = -k_th / r;
                if (!thin_disk_hit(acc, pos, vec4<f32>(ray.energy, kx, ky, kz))) {
                    res.out.fate = FATE_ABSORBED;
                    return res;
                }
            }
        }
    }
    if (ray.escapes) {
        res.out.fate = FATE_ESCAPED;
        res.out.universe = 1;
        res.out.direction = cf_escape_direction(ray);
        if (!finite3(res.out.direction)) {
            res.ok = false;
        }
    }
    return res;
}
