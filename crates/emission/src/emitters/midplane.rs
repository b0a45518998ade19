//! Where a step of a ray crosses the disk's plane z = 0: the thin disk's (and the
//! `[formula]` plasma's) sampling point.

use spacetime::linalg::Vec4;
use spacetime::{RayState, Spacetime};

/// A step whose height changes by less than this fraction of its distance from the
/// centre does not cross the plane z = 0, whatever the signs of z at its ends: that is
/// rounding. A ray in the plane keeps |z| ~ 10⁻¹⁶ of its distance (cos 90° = 6·10⁻¹⁷ at
/// the camera, kept by the plane's symmetry), and its z changes sign at random; a ray
/// that really crosses it moves by far more than 10⁻¹² of its distance in a step.
pub const MIDPLANE_ROUNDING: f64 = 1e-12;

/// Where a step of affine length `dlambda` from `from` to `to` crosses the equatorial
/// plane z = 0 on the home sheet: position, backward momentum and radius there.
///
/// The sides are half-open (z > 0 and z ≤ 0), so a step that ends exactly on the plane
/// crosses it and the next one, starting there, does not: each crossing counts once. A
/// change of sign smaller than rounding ([`MIDPLANE_ROUNDING`]) is no crossing, so a
/// ray lying in the plane never crosses it.
///
/// The step is interpolated by the cubic Hermite polynomial through both ends' states
/// and their derivatives (Hamilton's equations), so the crossing is found to O(h⁴) of the
/// step instead of the O(h²) of a straight chord: near the ISCO, where rays cross
/// steeply curved, a chord put the crossing radius off by ~10⁻⁴ (and g with it). The
/// crossing parameter starts from the chord's and is refined by Newton's method on z(s).
pub fn midplane_crossing(
    spacetime: &Spacetime,
    from: &RayState,
    to: &RayState,
    dlambda: f64,
) -> Option<(Vec4, Vec4, f64)> {
    let (z0, z1) = (from.pos[3], to.pos[3]);
    if !(from.sheet > 0.0 && to.sheet > 0.0 && (z0 > 0.0) != (z1 > 0.0)) {
        return None;
    }
    let distance = |x: &Vec4| (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
    if (z0 - z1).abs() <= MIDPLANE_ROUNDING * distance(&from.pos).max(distance(&to.pos)) {
        return None;
    }
    let (dx0, dp0, _) = spacetime.hamilton(&from.pos, &from.p, from.sheet);
    let (dx1, dp1, _) = spacetime.hamilton(&to.pos, &to.p, to.sheet);
    let h = dlambda;
    // Hermite basis on s ∈ [0, 1] and its derivative.
    let basis = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ]
    };
    let slope = |s: f64| {
        let s2 = s * s;
        [
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        ]
    };
    let cubic = |b: [f64; 4], a0: f64, d0: f64, a1: f64, d1: f64| {
        b[0] * a0 + b[1] * h * d0 + b[2] * a1 + b[3] * h * d1
    };
    let z = |s: f64| cubic(basis(s), z0, dx0[3], z1, dx1[3]);
    let mut s = z0 / (z0 - z1);
    for _ in 0..8 {
        let dz = cubic(slope(s), z0, dx0[3], z1, dx1[3]);
        if dz == 0.0 || !dz.is_finite() {
            break;
        }
        let next = (s - z(s) / dz).clamp(0.0, 1.0);
        let done = (next - s).abs() < 1e-14;
        s = next;
        if done {
            break;
        }
    }
    if !(z(s).abs() <= 1e-6 * z0.abs().max(z1.abs())) {
        // Newton left the bracket (a step that barely grazes the plane): the chord.
        s = z0 / (z0 - z1);
    }
    let b = basis(s);
    let pos: Vec4 = std::array::from_fn(|m| {
        if m == 3 {
            0.0
        } else {
            cubic(b, from.pos[m], dx0[m], to.pos[m], dx1[m])
        }
    });
    let k: Vec4 = std::array::from_fn(|m| cubic(b, from.p[m], dp0[m], to.p[m], dp1[m]));
    Some((pos, k, spacetime.radius(&pos, 1.0)))
}
