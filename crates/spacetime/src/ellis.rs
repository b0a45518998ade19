//! The Ellis–Bronnikov (Morris–Thorne) massless wormhole, geometric units.
//!
//! In proper radial distance ℓ ∈ (−∞, ∞): ds² = −dt² + dℓ² + (ℓ² + b₀²) dΩ² (Ellis 1973;
//! Morris & Thorne 1988, eq. 55), throat radius b₀ at ℓ = 0, two asymptotically flat sides.
//!
//! One Cartesian chart covers both sides: isotropic coordinates with
//! ℓ = (R − b₀²/R)/2,  R = |(x, y, z)|, give (with ℓ = b₀ sinh u, R = b₀ e^u)
//!   ds² = −dt² + Φ(R)(dx² + dy² + dz²),  Φ = ¼(1 + b₀²/R²)².
//! R > b₀ is "our" side, R < b₀ the other one, whose infinity is the point R → 0; the
//! inversion x → b₀² x/R² swaps the sides and is an isometry. The chart is smooth
//! everywhere except at R = 0, which rays only approach as they escape to the other sky.

use crate::linalg::Vec4;

/// Ellis wormhole of throat radius `throat` b₀ (units of length, b₀ > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllisWormhole {
    pub throat: f64,
}

impl EllisWormhole {
    /// Conformal factor Φ(R) of the spatial metric.
    pub fn conformal_factor(&self, r_iso: f64) -> f64 {
        let s = 1.0 + self.throat * self.throat / (r_iso * r_iso);
        0.25 * s * s
    }

    /// Signed proper radial distance ℓ of isotropic radius R.
    pub fn proper_distance(&self, r_iso: f64) -> f64 {
        0.5 * (r_iso - self.throat * self.throat / r_iso)
    }

    /// Isotropic radius R of proper distance ℓ (inverse of `proper_distance`), written
    /// without cancellation for both signs of ℓ.
    pub fn isotropic_radius(&self, ell: f64) -> f64 {
        let b2 = self.throat * self.throat;
        let s = (ell * ell + b2).sqrt();
        if ell >= 0.0 {
            ell + s
        } else {
            b2 / (s - ell)
        }
    }

    /// Hamilton's equations for H = ½(−p_t² + |p|²/Φ):
    ///   dx^i/dλ = p_i/Φ,  dp_i/dλ = ½|p|² ∂_iΦ/Φ²,
    ///   ∂_iΦ = −(1 + b₀²/R²) b₀² x_i/R⁴.
    #[inline(always)]
    pub fn hamilton(&self, pos: &Vec4, p: &Vec4) -> (Vec4, Vec4, f64) {
        let b2 = self.throat * self.throat;
        let r2 = pos[1] * pos[1] + pos[2] * pos[2] + pos[3] * pos[3];
        let s = 1.0 + b2 / r2;
        let phi = 0.25 * s * s;
        let inv_phi = 1.0 / phi;
        let p2 = p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
        let dphi_coeff = -s * b2 / (r2 * r2);
        let c = 0.5 * p2 * inv_phi * inv_phi * dphi_coeff;
        (
            [-p[0], p[1] * inv_phi, p[2] * inv_phi, p[3] * inv_phi],
            [0.0, c * pos[1], c * pos[2], c * pos[3]],
            0.5 * (-p[0] * p[0] + p2 * inv_phi),
        )
    }
}
