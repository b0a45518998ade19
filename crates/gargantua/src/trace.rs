//! `gargantua trace`: one ray, reported as JSON.

use crate::Failure;
use scene::Scene;
use serde_json::{json, Value};
use spacetime::integrate::PathRecorder;
use spacetime::launch::image_plane_ray;
use spacetime::linalg::{angle_between, spatial};
use spacetime::{Direction, Fate, RayState, Spacetime, StepObserver};

/// Records the path, the crossings of the disk's mid-plane (z = 0) inside the disk and
/// the smallest radius, each located inside the step that contains it.
struct TraceObserver<'a> {
    spacetime: &'a Spacetime,
    path: PathRecorder,
    disk: Option<(f64, f64, emission::gas::GasMotion)>,
    camera_energy: f64,
    crossings: Vec<Value>,
    /// Smallest |r| inside a step (a turning point between its ends), when smaller than
    /// at the step's ends, which the integrator's own `min_radius` holds.
    min_radius: f64,
}

impl TraceObserver<'_> {
    /// The ray's state a fraction `s` into the accepted step of affine length `dlambda`
    /// from `from`: one Dormand–Prince step of s·dlambda, as accurate as the step itself.
    fn inside(&self, from: &RayState, dlambda: f64, s: f64) -> Option<RayState> {
        spacetime::integrate::dormand_prince_step(self.spacetime, from, s * dlambda)
    }

    /// The smallest |r| strictly inside the step, if r has a minimum there: the step
    /// starts inwards and ends outwards (the sign of d|r|/dλ along each end's exact
    /// velocity), and the minimum is located on the ray itself by a golden-section
    /// search over exact sub-steps from the step's start, so that a turning point is the
    /// root of the radial potential to the integrator's accuracy (the step's ends alone
    /// miss it by O(step²)).
    fn interior_minimum(&self, from: &RayState, to: &RayState, dlambda: f64) -> Option<f64> {
        if from.sheet != to.sheet {
            return None;
        }
        let st = self.spacetime;
        // d|r|/dλ by a central difference of |r| along the velocity.
        let radial_rate = |state: &RayState| {
            let (v, _, _) = st.hamilton(&state.pos, &state.p, state.sheet);
            let x = &state.pos;
            let size = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3])
                .sqrt()
                .max(st.scale());
            let speed = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt().max(1e-300);
            let eps = 1e-6 * size / speed;
            let at = |sign: f64| {
                let p: [f64; 4] = std::array::from_fn(|m| x[m] + sign * eps * v[m]);
                st.radius(&p, state.sheet).abs()
            };
            (at(1.0) - at(-1.0)) / (2.0 * eps)
        };
        if !(radial_rate(from) < 0.0 && radial_rate(to) > 0.0) {
            return None;
        }
        let exact = |s: f64| {
            self.inside(from, dlambda, s)
                .map_or(f64::INFINITY, |state| {
                    st.radius(&state.pos, state.sheet).abs()
                })
        };
        // Golden-section search on exact values, not derivatives: at a minimum the value
        // is flat, so an error δs in its place moves r by only O(δs²).
        let s = spacetime::orbits::golden_section_minimum(exact, 0.0, 1.0);
        let r = exact(s);
        r.is_finite().then_some(r)
    }

    /// Where the step crosses the mid-plane z = 0 on the home sheet, if it does: the
    /// crossing on the step's interpolant ([`emission::emitters::midplane_crossing`]),
    /// then Newton's method on z of exact sub-steps from the step's start, so the point
    /// is the ray's own however long the step. Position, backward momentum, radius.
    fn plane_crossing(
        &self,
        from: &RayState,
        to: &RayState,
        dlambda: f64,
    ) -> Option<([f64; 4], [f64; 4], f64)> {
        let hermite = emission::emitters::midplane_crossing(self.spacetime, from, to, dlambda)?;
        let (z0, z1) = (from.pos[3], to.pos[3]);
        let mut s = z0 / (z0 - z1);
        for _ in 0..20 {
            let Some(state) = self.inside(from, dlambda, s) else {
                break;
            };
            let (dx, _, _) = self.spacetime.hamilton(&state.pos, &state.p, state.sheet);
            let step = state.pos[3] / (dlambda * dx[3]);
            if !step.is_finite() {
                break;
            }
            let next = (s - step).clamp(0.0, 1.0);
            let converged = (next - s).abs() < 1e-14;
            s = next;
            if converged {
                let state = self.inside(from, dlambda, s)?;
                let mut pos = state.pos;
                pos[3] = 0.0;
                let r = self.spacetime.radius(&pos, 1.0);
                return Some((pos, state.p, r));
            }
        }
        // Newton did not settle (a step that grazes the plane): the interpolant's point.
        Some(hermite)
    }
}

impl StepObserver for TraceObserver<'_> {
    // No cap near the disk's plane: its crossings are located inside whatever step
    // contains them (`TraceObserver::plane_crossing`), so a ray in the plane costs what its
    // neighbours cost.
    fn accept(&mut self, from: &RayState, to: &RayState, dlambda: f64) -> bool {
        self.path.accept(from, to, dlambda);
        if let Some(r) = self.interior_minimum(from, to, dlambda) {
            self.min_radius = self.min_radius.min(r);
        }
        if let Some((r_in, r_out, motion)) = &self.disk {
            if let Some((pos, k, r)) = self.plane_crossing(from, to, dlambda) {
                if r >= *r_in && r <= *r_out {
                    let g = emission::emitters::gas_redshift(
                        self.spacetime,
                        motion,
                        &pos,
                        &k,
                        1.0,
                        r,
                        self.camera_energy,
                    );
                    self.crossings
                        .push(json!({"radius": r, "redshift": g, "x": pos[1], "y": pos[2]}));
                }
            }
        }
        true
    }
}

/// Relative drift |end − start| / max(|start|, floor): the floor keeps quantities that
/// vanish for the ray (L_z of a ray in a meridian plane, Q of an equatorial one) from
/// dividing by zero; it is the natural size of the quantity (E, E·M, E²M²).
fn drift(start: f64, end: f64, floor: f64) -> f64 {
    (end - start).abs() / start.abs().max(floor)
}

fn position_json(spacetime: &Spacetime, pos: &[f64; 4], sheet: f64) -> Value {
    let [r, theta, phi] = spacetime.spherical(pos, sheet);
    json!({
        "t": pos[0], "x": pos[1], "y": pos[2], "z": pos[3],
        "r": r, "theta": theta, "phi": phi, "sheet": sheet as i64,
    })
}

/// Facts about the spacetime for the report.
pub fn facts_json(spacetime: &Spacetime) -> Value {
    let orbit = |f: &dyn Fn(Direction) -> Option<f64>| json!({"prograde": f(Direction::Prograde), "retrograde": f(Direction::Retrograde)});
    json!({
        "horizons": spacetime.horizons(),
        "photon_orbit": orbit(&|d| spacetime.photon_orbit(d)),
        "isco": orbit(&|d| spacetime.isco(d)),
    })
}

/// Prints the report of the ray at (α, β) of `scene` ([`report`]) as JSON on stdout.
pub fn run(scene: &Scene, alpha: f64, beta: f64, with_path: bool) -> Result<(), Failure> {
    let report = report(scene, alpha, beta, with_path)?;
    println!(
        "{}",
        serde_json::to_string_pretty(&report).map_err(|e| Failure::runtime(e.to_string()))?
    );
    Ok(())
}

/// The report of `gargantua trace` on the ray at image-plane coordinates (α, β) in M:
/// fate, steps, final position, conserved quantities and their drift, disk crossings,
/// escape direction and deflection, and with `with_path` the points along the ray.
pub fn report(scene: &Scene, alpha: f64, beta: f64, with_path: bool) -> Result<Value, Failure> {
    if !alpha.is_finite() || !beta.is_finite() {
        return Err(Failure::input(format!(
            "--alpha and --beta must be finite numbers, got {alpha}, {beta}"
        )));
    }
    let spacetime = scene.build_spacetime()?;
    let (start, camera_energy) = if scene.camera.observer == scene::ObserverChoice::Static {
        let camera = scene.camera_placement();
        let start =
            image_plane_ray(&spacetime, &camera, alpha, beta).map_err(|e| Failure::input(e.0))?;
        // The photon's energy measured by the camera observer (k·u), for redshift factors.
        let camera_energy = camera
            .tetrad(&spacetime)
            .map(|(_, _, t)| {
                start
                    .p
                    .iter()
                    .zip(t.u.iter())
                    .map(|(k, u)| k * u)
                    .sum::<f64>()
            })
            .unwrap_or(1.0);
        (start, camera_energy)
    } else {
        // A moving camera: (α, β) are positions on a screen at the camera's distance in
        // its own (boosted) frame, n ∝ −D e_r + α e_φ − β e_θ, as for `screen_ray`.
        let (camera, motion) = scene.camera_observer(&spacetime)?;
        let (pos, sheet, tetrad) = camera
            .observer(&spacetime, motion)
            .map_err(|e| Failure::input(e.0))?;
        let d = camera.distance.abs();
        let n = spacetime::linalg::normalize3(&[-d, -beta, alpha]);
        let start = spacetime::launch::ray_from_tetrad(&spacetime, pos, sheet, &tetrad, n)
            .map_err(|e| Failure::input(e.0))?;
        let e: f64 = start
            .p
            .iter()
            .zip(tetrad.u.iter())
            .map(|(k, u)| k * u)
            .sum();
        (start, e)
    };
    let mut options = scene.trace_options();
    let direction = if scene.disk.prograde {
        Direction::Prograde
    } else {
        Direction::Retrograde
    };
    let disk = scene.disk.enabled.then(|| {
        (
            emission::emitters::inner_radius(scene, &spacetime),
            scene.disk.outer,
            emission::gas::GasMotion::new(&spacetime, direction),
        )
    });
    // A ray certain to fall in ends as soon as nothing recorded lies further in: the
    // disk's inner edge (its crossings are reported); with --path, at the horizon.
    if with_path {
        options.capture_inside = 0.0;
    } else if let Some((r_in, _, _)) = disk {
        options.capture_inside = r_in;
    }
    let mut observer = TraceObserver {
        spacetime: &spacetime,
        path: PathRecorder::default(),
        disk,
        camera_energy,
        crossings: Vec::new(),
        min_radius: f64::INFINITY,
    };
    // `integrator.method`: with --path the integrator's steps are the path's points, so
    // `auto` integrates numerically there; `analytic` gives the closed form's states.
    let mut method = scene.integrator.method.method();
    if with_path && method == spacetime::kerr_rays::Method::Auto {
        method = spacetime::kerr_rays::Method::Numerical;
    }
    let (result, closed_form) =
        spacetime::kerr_rays::trace_with(method, &spacetime, start, &options, &mut observer);

    // The photon's own momentum is p = −k (the integrated state is the backward ray).
    let physical = |k: &[f64; 4]| [-k[0], -k[1], -k[2], -k[3]];
    let c0 = spacetime.conserved(&start.pos, &physical(&start.p), start.sheet);
    let c1 = spacetime.conserved(&result.end.pos, &physical(&result.end.p), result.end.sheet);
    let scale = spacetime.scale();
    let e_scale = c0.energy.abs().max(1e-300);
    let mut conserved = json!({
        "energy": {"start": c0.energy, "end": c1.energy, "relative_drift": drift(c0.energy, c1.energy, e_scale)},
        "angular_momentum": {"start": c0.angular_momentum, "end": c1.angular_momentum,
            "relative_drift": drift(c0.angular_momentum, c1.angular_momentum, e_scale * scale)},
    });
    if let (Some(q0), Some(q1)) = (c0.carter, c1.carter) {
        conserved["carter"] = json!({"start": q0, "end": q1,
            "relative_drift": drift(q0, q1, e_scale * e_scale * scale * scale)});
    }

    let mut report = json!({
        "spacetime": {"kind": scene.spacetime.kind.name(), "description": scene.caption(), "facts": facts_json(&spacetime)},
        "camera": {"distance": scene.camera.distance, "inclination_deg": scene.camera.inclination, "azimuth_deg": scene.camera.azimuth},
        "ray": {"alpha": alpha, "beta": beta,
            "launch": if matches!(spacetime, Spacetime::KerrNewman(_)) { "bardeen" } else { "screen" }},
        "method": if closed_form { "analytic" } else { "numerical" },
        "fate": result.fate.name(),
        "steps": result.steps,
        "rejected_steps": result.rejected,
        "final_position": position_json(&spacetime, &result.end.pos, result.end.sheet),
        "min_radius": result.min_radius.min(observer.min_radius),
        "hamiltonian": result.hamiltonian,
        "max_hamiltonian": result.max_hamiltonian,
        "affine_parameter": result.affine,
        "conserved": conserved,
        "disk_crossings": observer.crossings,
    });
    match &result.fate {
        Fate::Escaped {
            direction,
            universe,
        } => {
            let d = direction;
            let theta = d[0].hypot(d[1]).atan2(d[2]);
            let phi = d[1].atan2(d[0]);
            report["escape_direction"] = json!({
                "theta": theta, "phi": phi, "vector": d,
                "sky": if *universe > 0 { "home" } else { "second" },
            });
            // Deflection: angle between the photon's direction of travel where it came
            // from (−d) and where it goes after the camera (both asymptotic).
            let (dx0, _, _) = spacetime.hamilton(&start.pos, &start.p, start.sheet);
            let v0 = spatial(&dx0);
            let future =
                spacetime.sky_direction(&start.pos, &[0.0, -v0[0], -v0[1], -v0[2]], start.sheet, 1);
            report["deflection"] = json!(angle_between(&future, &[-d[0], -d[1], -d[2]]));
        }
        Fate::Error(reason) => report["error"] = json!(reason),
        _ => {}
    }
    if with_path {
        report["path"] = json!(observer.path.points);
    }
    if closed_form {
        if let Spacetime::KerrNewman(kn) = &spacetime {
            if let Ok(ray) = spacetime::kerr_rays::KerrRay::new(kn, &start) {
                report["closed_form"] = json!({
                    "lambda": ray.lambda, "eta": ray.eta,
                    "root_case": ray.case.number(),
                    "roots": {"re": ray.roots, "im": ray.roots_im},
                    "mino_time": ray.mino_end,
                    "mino_turning_point": ray.mino_turn,
                    "equatorial_crossings": ray.crossings().iter().map(|c| json!({"radius": c.radius, "mino_time": c.mino})).collect::<Vec<_>>(),
                });
            }
        }
    }
    Ok(report)
}
