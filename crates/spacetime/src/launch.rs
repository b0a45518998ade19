//! Initial conditions for rays traced backwards from a camera.
//!
//! Rays are integrated backwards in time: the state carries k_μ = −p_μ, minus the
//! covariant momentum of the photon that arrives at the camera. Normalisation: the
//! photon has E = −p_t = 1 (so k_t = +1) in stationary spacetimes.
//!
//! Two ways to pick a ray:
//! - [`bardeen_ray`] (Kerr–Newman family): Bardeen's image-plane coordinates (α, β) of
//!   a distant observer at inclination i fix the constants of motion exactly,
//!   λ = L_z/E = −α sin i,  η = Q/E² = β² + (α² − a²) cos² i  (Bardeen 1973), and the
//!   Boyer–Lindquist momentum at the camera is p = (−1, +√R/Δ, p_θ, λ) with
//!   p_θ = +β (Θ(i) = β² exactly), R(r) = (r² + a² − aλ)² − Δ[η + (λ − a)²].
//!   β > 0 is a photon moving towards +θ, which the camera sees coming from above (from
//!   the +spin-axis side); α > 0 has λ < 0, on the side receding from a prograde disk.
//! - [`screen_ray`] (any spacetime): the direction through the point (α, β) of a screen
//!   at the camera's distance D, in the camera's local tetrad: n ∝ −D e_r + α e_φ − β e_θ
//!   (right = e_φ, up = −e_θ).

use crate::linalg::{self, Vec4};
use crate::observer::{observer_tetrad, Motion, Tetrad};
use crate::{RayState, Spacetime};

/// Camera placement: distance D (units of M; for the wormhole the proper distance from
/// the throat, negative for the far side), inclination i from the +z (spin) axis and
/// azimuth, both in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPlacement {
    pub distance: f64,
    pub inclination: f64,
    pub azimuth: f64,
}

/// Why a ray could not be launched.
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchError(pub String);

impl std::fmt::Display for LaunchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for LaunchError {}

/// Smallest angle from the axis used for a camera: on the axis itself φ is undefined and
/// the Boyer–Lindquist frame degenerates; 10⁻⁹ rad changes no image-plane coordinate
/// measurably (λ = −α sin i is then 10⁻⁹ α).
pub const AXIS_OFFSET: f64 = 1e-9;

impl CameraPlacement {
    /// Inclination moved off the axis by [`AXIS_OFFSET`] where needed.
    pub fn safe_inclination(&self) -> f64 {
        self.inclination
            .clamp(AXIS_OFFSET, std::f64::consts::PI - AXIS_OFFSET)
    }

    /// The camera's event (t = 0) and sheet in the spacetime's Cartesian chart.
    pub fn position(&self, spacetime: &Spacetime) -> (Vec4, f64) {
        let theta = self.safe_inclination();
        match spacetime {
            Spacetime::KerrNewman(kn) => {
                let [x, y, z] =
                    kn.cartesian_from_spheroidal(self.distance.abs(), theta, self.azimuth);
                let sheet = if self.distance < 0.0 { -1.0 } else { 1.0 };
                // On the r < 0 sheet the same Cartesian point has r = −D.
                ([0.0, x, y, z], sheet)
            }
            Spacetime::Ellis(e) => {
                let r = e.isotropic_radius(self.distance);
                let (st, ct) = theta.sin_cos();
                let (sp, cp) = self.azimuth.sin_cos();
                ([0.0, r * st * cp, r * st * sp, r * ct], 1.0)
            }
            _ => {
                let r = self.distance;
                let (st, ct) = theta.sin_cos();
                let (sp, cp) = self.azimuth.sin_cos();
                ([0.0, r * st * cp, r * st * sp, r * ct], 1.0)
            }
        }
    }

    /// The local frame of the camera's observer (static, or ZAMO in an ergosphere).
    pub fn tetrad(&self, spacetime: &Spacetime) -> Result<(Vec4, f64, Tetrad), LaunchError> {
        self.observer(spacetime, Motion::Static)
    }

    /// The local frame of a camera observer in the given state of motion (see
    /// [`crate::observer::observer_tetrad`]).
    pub fn observer(
        &self,
        spacetime: &Spacetime,
        motion: Motion,
    ) -> Result<(Vec4, f64, Tetrad), LaunchError> {
        let (pos, sheet) = self.position(spacetime);
        let tetrad = observer_tetrad(
            spacetime,
            &pos,
            sheet,
            self.safe_inclination(),
            self.azimuth,
            motion,
        )
        .map_err(|e| LaunchError(e.reason))?;
        Ok((pos, sheet, tetrad))
    }
}

/// Backward-ray state for a photon arriving at the camera along local direction `-n`
/// (so the ray is traced along +n), n given in the tetrad as (n_r, n_θ, n_φ), unit.
pub fn ray_from_tetrad(
    spacetime: &Spacetime,
    pos: Vec4,
    sheet: f64,
    tetrad: &Tetrad,
    n: [f64; 3],
) -> Result<RayState, LaunchError> {
    // k^μ = −p^μ = −u^μ + n^a e_a^μ (photon energy 1 in the observer's frame), lowered.
    let mut k_con = [0.0; 4];
    for (mu, k) in k_con.iter_mut().enumerate() {
        *k = -tetrad.u[mu]
            + n[0] * tetrad.e_r[mu]
            + n[1] * tetrad.e_theta[mu]
            + n[2] * tetrad.e_phi[mu];
    }
    let g = spacetime.g_cov(&pos, sheet);
    let mut k = linalg::mat_vec(&g, &k_con);
    if spacetime.is_stationary() && k[0] > 1e-12 {
        // Rescale to E = k_t = 1, the normalisation of the Bardeen rays.
        let s = 1.0 / k[0];
        k = [k[0] * s, k[1] * s, k[2] * s, k[3] * s];
    }
    // Otherwise (a camera in an ergoregion or inside a horizon sees photons of zero or
    // negative Killing energy, which cannot have come from infinity) the photon keeps
    // energy 1 in the camera's frame; the ray is traced all the same.
    if k.iter().any(|v| !v.is_finite()) {
        return Err(LaunchError("the camera's frame is not finite".into()));
    }
    Ok(RayState { pos, p: k, sheet })
}

/// The ray through screen point (α, β) (units of M at the camera's distance).
pub fn screen_ray(
    spacetime: &Spacetime,
    camera: &CameraPlacement,
    alpha: f64,
    beta: f64,
) -> Result<RayState, LaunchError> {
    let (pos, sheet, tetrad) = camera.tetrad(spacetime)?;
    let d = camera.distance.abs();
    let n = linalg::normalize3(&[-d, -beta, alpha]);
    ray_from_tetrad(spacetime, pos, sheet, &tetrad, n)
}

/// The Kerr–Newman ray with E = 1, λ = −α sin i, η = β² + (α² − a²) cos² i.
pub fn bardeen_ray(
    spacetime: &Spacetime,
    camera: &CameraPlacement,
    alpha: f64,
    beta: f64,
) -> Result<RayState, LaunchError> {
    let Spacetime::KerrNewman(kn) = spacetime else {
        return Err(LaunchError(
            "Bardeen coordinates need a Kerr–Newman spacetime".into(),
        ));
    };
    let a = kn.spin;
    let r = camera.distance;
    if !(r > 0.0) {
        return Err(LaunchError(
            "Bardeen rays need a camera at positive r".into(),
        ));
    }
    let inc = camera.safe_inclination();
    let lambda = -alpha * inc.sin();
    let eta = beta * beta + (alpha * alpha - a * a) * inc.cos().powi(2);
    let delta = kn.delta(r);
    if !(delta > 0.0) {
        return Err(LaunchError(format!(
            "the camera at r = {r} is not outside the horizon (Δ = {delta:.3e} ≤ 0)"
        )));
    }
    let big_r = (r * r + a * a - a * lambda).powi(2) - delta * (eta + (lambda - a).powi(2));
    if big_r < 0.0 {
        return Err(LaunchError(format!(
            "no photon with α = {alpha}, β = {beta} reaches a camera at r = {r} (R(r) = {big_r:.3e} < 0): the camera is too close for this image-plane point"
        )));
    }
    let p_bl = [-1.0, big_r.sqrt() / delta, beta, lambda];
    let (pos, sheet) = camera.position(spacetime);
    // p^BL_ν = p^KS_μ ∂x^μ_KS/∂x^ν_BL, i.e. p_BL = Jᵀ p_KS.
    let j = kn.jacobian_ks_from_bl(r, inc, camera.azimuth);
    let mut jt = [[0.0; 4]; 4];
    for (m, row) in j.iter().enumerate() {
        for (n, v) in row.iter().enumerate() {
            jt[n][m] = *v;
        }
    }
    let jt_inv = linalg::invert(&jt)
        .ok_or_else(|| LaunchError("singular Boyer–Lindquist Jacobian at the camera".into()))?;
    let p_ks = linalg::mat_vec(&jt_inv, &p_bl);
    Ok(RayState {
        pos,
        p: [-p_ks[0], -p_ks[1], -p_ks[2], -p_ks[3]],
        sheet,
    })
}

/// The natural ray for image-plane point (α, β): Bardeen's for the Kerr–Newman family
/// (camera at positive r), the screen ray otherwise.
pub fn image_plane_ray(
    spacetime: &Spacetime,
    camera: &CameraPlacement,
    alpha: f64,
    beta: f64,
) -> Result<RayState, LaunchError> {
    match spacetime {
        Spacetime::KerrNewman(_) if camera.distance > 0.0 => {
            bardeen_ray(spacetime, camera, alpha, beta)
        }
        _ => screen_ray(spacetime, camera, alpha, beta),
    }
}
