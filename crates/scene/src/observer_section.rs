//! The camera's state of motion: `camera.observer` and the keys that go with it, their
//! validation against the spacetime, and the resulting placement and
//! [`spacetime::observer::Motion`].

use crate::{Scene, SceneError};
use serde::{Deserialize, Serialize};
use spacetime::observer::{rain_position, Motion, ReferenceFrame};
use spacetime::{CameraPlacement, Direction, Spacetime};

/// `camera.observer`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ObserverChoice {
    /// At rest (u ∝ ∂_t); the ZAMO inside an ergosphere.
    #[default]
    Static,
    /// The zero-angular-momentum observer.
    Zamo,
    /// On a circular equatorial geodesic (`camera.orbit`).
    Orbit,
    /// Radially free-falling from rest at infinity (`camera.proper_time`).
    FreeFall,
    /// An explicit `camera.velocity` or `camera.four_velocity`.
    Velocity,
}

impl ObserverChoice {
    pub fn name(self) -> &'static str {
        match self {
            ObserverChoice::Static => "static",
            ObserverChoice::Zamo => "zamo",
            ObserverChoice::Orbit => "orbit",
            ObserverChoice::FreeFall => "free_fall",
            ObserverChoice::Velocity => "velocity",
        }
    }
}

/// `camera.orbit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OrbitSense {
    #[default]
    Prograde,
    Retrograde,
}

/// `camera.velocity_frame`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VelocityFrame {
    #[default]
    Static,
    Zamo,
}

fn wrong_observer(key: &str, needs: &str, observer: ObserverChoice) -> SceneError {
    SceneError::new(
        key,
        format!(
            "only applies to camera.observer = \"{needs}\" (observer is \"{}\")",
            observer.name()
        ),
    )
}

impl Scene {
    /// The camera's placement (for a free fall given by proper time: where the observer
    /// is then) and its state of motion, checked against the spacetime; errors name
    /// the key at fault.
    pub fn camera_observer(
        &self,
        spacetime: &Spacetime,
    ) -> Result<(CameraPlacement, Motion), SceneError> {
        let cam = &self.camera;
        let observer = cam.observer;
        let mut placement = self.camera_placement();
        if cam.orbit.is_some() && observer != ObserverChoice::Orbit {
            return Err(wrong_observer("camera.orbit", "orbit", observer));
        }
        if cam.proper_time.is_some() && observer != ObserverChoice::FreeFall {
            return Err(wrong_observer("camera.proper_time", "free_fall", observer));
        }
        for (key, given) in [
            ("camera.velocity", cam.velocity.is_some()),
            ("camera.velocity_frame", cam.velocity_frame.is_some()),
            ("camera.four_velocity", cam.four_velocity.is_some()),
        ] {
            if given && observer != ObserverChoice::Velocity {
                return Err(wrong_observer(key, "velocity", observer));
            }
        }
        let horizon = spacetime.horizons().first().copied().filter(|h| *h > 0.0);
        let motion = match observer {
            ObserverChoice::Static => Motion::Static,
            ObserverChoice::Zamo => Motion::Zamo,
            ObserverChoice::Orbit => {
                let direction = match cam.orbit.unwrap_or_default() {
                    OrbitSense::Prograde => Direction::Prograde,
                    OrbitSense::Retrograde => Direction::Retrograde,
                };
                let sense = if direction == Direction::Prograde {
                    "prograde"
                } else {
                    "retrograde"
                };
                if cam.inclination != 90.0 {
                    return Err(SceneError::new(
                        "camera.inclination",
                        format!(
                            "must be 90 for camera.observer = \"orbit\" (circular geodesic orbits lie in the equatorial plane), got {}",
                            cam.inclination
                        ),
                    ));
                }
                let r = cam.distance;
                let omega = spacetime.keplerian_omega(r, direction);
                let photon = spacetime.photon_orbit(direction).filter(|p| *p > 0.0);
                let isco = spacetime.isco(direction);
                let range = match (photon, isco) {
                    (Some(p), Some(i)) => format!(
                        "r > {p:.6} (the {sense} photon orbit; orbits inside the ISCO at r = {i:.6} exist but are unstable)"
                    ),
                    (Some(p), None) => format!("r > {p:.6} (the {sense} photon orbit)"),
                    _ => "none".into(),
                };
                let timelike = omega.is_some_and(|om| {
                    let (pos, sheet) = placement.position(spacetime);
                    let g = spacetime.g_cov(&pos, sheet);
                    let u = [1.0, -om * pos[2], om * pos[1], 0.0];
                    spacetime::linalg::quad(&g, &u, &u) < 0.0
                });
                if photon.is_none() && omega.is_none() {
                    return Err(SceneError::new(
                        "camera.observer",
                        format!(
                            "\"orbit\": no circular geodesic orbits exist in this spacetime ({}; gravity must attract)",
                            self.caption()
                        ),
                    ));
                }
                if !timelike || photon.is_some_and(|p| r <= p) {
                    return Err(SceneError::new(
                        "camera.distance",
                        format!(
                            "{r} allows no {sense} circular orbit (inside the photon orbit a circular orbit would have to move at or faster than light); allowed: {range}"
                        ),
                    ));
                }
                Motion::Orbit(direction)
            }
            ObserverChoice::FreeFall => {
                if let Some(tau) = cam.proper_time {
                    if !(tau >= 0.0 && tau.is_finite()) {
                        return Err(SceneError::new(
                            "camera.proper_time",
                            format!("must be a finite proper time ≥ 0 (units of M) since the camera passed r = camera.distance, got {tau}"),
                        ));
                    }
                }
                if let Spacetime::KerrNewman(kn) = spacetime {
                    if !(kn.mass > 0.0) {
                        return Err(SceneError::new(
                            "camera.observer",
                            "\"free_fall\" needs attracting gravity (spacetime.mass > 0): nothing falls from rest at infinity here",
                        ));
                    }
                    // The worldline is followed down to the inner horizon (the Cauchy
                    // horizon, where this chart's story ends), or to 1 % of M above
                    // the singularity without one.
                    let hs = kn.horizons();
                    let inner = hs.get(1).copied().filter(|h| *h > 0.0);
                    let floor = (0.5 * kn.charge * kn.charge / kn.mass).max(0.0);
                    let r_min = inner.unwrap_or(0.0).max(floor) + 0.01 * kn.mass;
                    let what = match inner {
                        Some(h) => format!("the inner (Cauchy) horizon at r = {h:.6}"),
                        None => "the singularity".into(),
                    };
                    if cam.distance <= r_min {
                        return Err(SceneError::new(
                            "camera.distance",
                            format!(
                                "{} is too deep: the free-falling camera is followed down to r = {r_min:.6}, 0.01 M above {what}",
                                cam.distance
                            ),
                        ));
                    }
                    if let Some(tau) = cam.proper_time.filter(|t| *t > 0.0) {
                        let theta = placement.safe_inclination();
                        match rain_position(kn, cam.distance, theta, tau, r_min) {
                            Ok((r, dphi)) => {
                                placement.distance = r;
                                placement.azimuth += dphi;
                            }
                            Err(total) => {
                                return Err(SceneError::new(
                                    "camera.proper_time",
                                    format!(
                                        "{tau} is past the end of the fall: from r = {} the camera reaches r = {r_min:.6} (0.01 M above {what}) after τ = {total:.6} M; allowed 0 ≤ τ < {total:.6}",
                                        cam.distance
                                    ),
                                ));
                            }
                        }
                    }
                } else if !matches!(spacetime, Spacetime::Flat | Spacetime::Ellis(_)) {
                    return Err(SceneError::new(
                        "camera.observer",
                        "\"free_fall\" is available for flat, schwarzschild, kerr, reissner-nordstrom, kerr-newman and ellis-wormhole spacetimes",
                    ));
                }
                Motion::FreeFall
            }
            ObserverChoice::Velocity => match (cam.velocity, cam.four_velocity) {
                (Some(_), Some(_)) | (None, None) => {
                    return Err(SceneError::new(
                        "camera.velocity",
                        "camera.observer = \"velocity\" needs exactly one of camera.velocity = [v_r, v_theta, v_phi] (3-velocity in units of c against camera.velocity_frame) or camera.four_velocity = [u_t, u_x, u_y, u_z] (Kerr–Schild components)",
                    ))
                }
                (Some(v), None) => {
                    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    if !(speed < 1.0) {
                        return Err(SceneError::new(
                            "camera.velocity",
                            format!("the speed |v| must be below 1 (the speed of light), got {speed}"),
                        ));
                    }
                    let frame = match cam.velocity_frame.unwrap_or_default() {
                        VelocityFrame::Static => ReferenceFrame::Static,
                        VelocityFrame::Zamo => ReferenceFrame::Zamo,
                    };
                    Motion::Velocity { frame, v }
                }
                (None, Some(u)) => {
                    if cam.velocity_frame.is_some() {
                        return Err(SceneError::new(
                            "camera.velocity_frame",
                            "only applies to camera.velocity (camera.four_velocity is in Kerr–Schild coordinates)",
                        ));
                    }
                    Motion::FourVelocity(u)
                }
            },
        };
        // Only a free-falling camera may be inside the horizon.
        if let Some(rh) = horizon {
            if placement.distance <= rh && observer != ObserverChoice::FreeFall {
                return Err(SceneError::new(
                    "camera.distance",
                    format!(
                        "{} is inside the outer horizon at r = {rh:.6} M: no observer can stay there; use camera.distance > {rh:.6}, or camera.observer = \"free_fall\" to fall through it",
                        placement.distance
                    ),
                ));
            }
        }
        let key = match observer {
            ObserverChoice::Velocity if cam.four_velocity.is_some() => "camera.four_velocity",
            ObserverChoice::Velocity => "camera.velocity",
            _ => "camera.observer",
        };
        placement
            .observer(spacetime, motion)
            .map_err(|e| SceneError::new(key, e.0))?;
        Ok((placement, motion))
    }
}
