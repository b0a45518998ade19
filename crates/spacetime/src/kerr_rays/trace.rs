//! The closed-form ray as a driver of step observers: the same states a numerical
//! integration would hand to a [`crate::StepObserver`], at exact points of the ray.

use super::*;

/// Which way rays are followed (`integrator.method` of a scene).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Closed form where it applies ([`applies`]), numerical integration elsewhere.
    #[default]
    Auto,
    Numerical,
    Analytic,
}

impl Method {
    pub fn name(&self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Numerical => "numerical",
            Method::Analytic => "analytic",
        }
    }
    /// Whether rays in `spacetime` are followed in closed form with this method.
    pub fn uses_closed_form(&self, spacetime: &crate::Spacetime) -> bool {
        !matches!(self, Method::Numerical) && applies(spacetime)
    }
}

/// The closed form applies: Kerr with M > 0 and |a| < M (a = 0 included), no charge.
pub fn applies(spacetime: &crate::Spacetime) -> bool {
    spacetime.kerr_hole().is_some()
}

/// Longest chord, as a fraction of r, between two states where the observer sets no cap
/// inside the radius it samples (see [`trace_closed_form`]).
const CHORD_FRACTION: f64 = 0.05;

/// Where a closed-form ray is within the polar band |cos θ| ≤ c of an observer
/// (`StepObserver::closed_form_band`). With cos θ = √u₊ sn(X_θ|m_θ), X_θ = x₀ + ω s
/// (GL20 eq. 38), |sn| has period 2K and rises from 0 at X_θ = 2jK (a crossing of the
/// plane) to 1 at (2j + 1)K, so the band is the union of the phase intervals
/// |X_θ − 2jK| ≤ X_c with X_c = F(arcsin(c/√u₊)|m_θ), each centred on a crossing.
struct PolarBand {
    x0: f64,
    omega: f64,
    /// 2K(m_θ): the period of |sn|.
    period: f64,
    x_c: f64,
}

impl PolarBand {
    /// `None` where the ray never leaves the band (√u₊ ≤ c) or its polar motion is
    /// degenerate.
    fn new(ray: &KerrRay, c: f64) -> Option<PolarBand> {
        let su = ray.u_plus.sqrt();
        let period = 2.0 * ray.ak;
        if !(c < su) || !(ray.omega > 0.0) || !period.is_finite() {
            return None;
        }
        let v = c / su;
        let x_c = elliptic::f(
            &elliptic::Amplitude::from_sin_cos(v, (1.0 - v * v).sqrt()),
            &ray.apar,
        );
        (x_c.is_finite() && x_c >= 0.0).then_some(PolarBand {
            x0: ray.x0,
            omega: ray.omega,
            period,
            x_c,
        })
    }

    /// Whether Mino time s is in the band (to rounding of the phase: a state placed at
    /// an entry is inside).
    fn contains(&self, s: f64) -> bool {
        let x = self.x0 + self.omega * s;
        let from_crossing = x - self.period * (x / self.period).round();
        from_crossing.abs() <= self.x_c + 1e-12 * (x.abs() + self.period)
    }

    /// The Mino time of the next entry into the band after s, for s outside it.
    fn next_entry(&self, s: f64) -> f64 {
        let x = self.x0 + self.omega * s;
        let entry = self.period * ((x + self.x_c) / self.period).floor() + self.period - self.x_c;
        (entry - self.x0) / self.omega
    }
}

/// Follows `start` along its closed form, feeding `observer` the states a numerical
/// integration would: the observer's `max_step` caps every step (converted from affine
/// parameter to Mino time at the step's start) wherever it is finite. Where it is
/// infinite, the ray jumps to its next event beyond the radius the observer asked for
/// (`StepObserver::closed_form`), and within it steps by at most [`CHORD_FRACTION`] of
/// the radius. Events are: every equatorial crossing — a state exactly on
/// the plane, its z set to the smallest normal number on the side the ray moves to, so
/// that the step into it straddles the plane and the one out of it does not (between
/// two crossings with nothing else a midpoint is added) —, the crossings of that radius,
/// and the end: the escape radius on the way out, or on the final plunge the larger of
/// `capture_inside` and the horizon's margin (the integrator's rules). Within the radius
/// and outside the observer's polar band (`StepObserver::closed_form_band`), the ray
/// goes from its first state there to its next entry with no chord. The states are
/// exact points of the ray (position, covariant momentum, t̄); `dlambda` is the exact
/// affine distance between them.
pub fn trace_closed_form<O: crate::StepObserver>(
    spacetime: &crate::Spacetime,
    start: crate::RayState,
    options: &crate::TraceOptions,
    observer: &mut O,
) -> Result<crate::RayResult, NotAnalytic> {
    use crate::RayResult;
    let Some(kn) = spacetime.kerr_hole() else {
        return Err(NotAnalytic("needs Kerr with M > 0, |a| < M and no charge"));
    };
    let mut ray = KerrRay::without_direction(kn, &start)?;
    let sampled = observer.closed_form();
    // An observer that samples nothing (radius 0) or reads no time gets positions and
    // momenta only (`StepObserver::needs_time`).
    let positional = sampled <= 0.0 || !observer.needs_time();
    let r_start = linalg::norm3(&linalg::spatial(&start.pos));
    let scale = spacetime.scale();
    let crossings_only = observer.crossings_only();
    // Where the integrator would stop: the escape radius on the way out, the capture
    // radius on the way in. An observer of crossings only whose radii lie within that
    // needs no Mino time for it (the crossings beyond are outside its radii anyway).
    let s_stop = match ray.fate {
        AnalyticFate::Escaped { .. } => {
            let r_esc = options
                .escape_radius
                .unwrap_or_else(|| (1e4 * scale).max(2.0 * r_start))
                .max(ray.r0 * (1.0 + 1e-9));
            if crossings_only.as_ref().is_some_and(|c| *c.end() < r_esc) {
                ray.mino_end
            } else {
                ray.mino_at_radius(r_esc).unwrap_or(ray.mino_end)
            }
        }
        AnalyticFate::Horizon => {
            let floor = ray.r_plus + spacetime.horizon_margin();
            let r_stop = options.capture_inside.min(ray.r0).max(floor);
            if r_stop >= ray.r0 {
                0.0
            } else if crossings_only.as_ref().is_some_and(|c| *c.start() > r_stop) {
                ray.mino_end
            } else {
                ray.mino_at_radius(r_stop).unwrap_or(ray.mino_end)
            }
        }
    };
    if let Some(range) = crossings_only {
        return Ok(follow_crossings(kn, ray, start, s_stop, range, observer));
    }
    // Events: crossings (true) and the crossings of the sampled radius (false).
    let mut events: Vec<(f64, bool)> = ray
        .crossing_minos()
        .into_iter()
        .filter(|s| *s < s_stop)
        .map(|s| (s, true))
        .collect();
    if sampled.is_finite() && sampled > 0.0 {
        // A little inside the radius, so that the state there is within it for the
        // observer too (whose own tests may use |x| ≥ r).
        for s in ray.minos_at_radius(sampled * (1.0 - 1e-3)) {
            if s > 0.0 && s < s_stop {
                events.push((s, false));
            }
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let band = observer
        .closed_form_band()
        .and_then(|c| PolarBand::new(&ray, c));
    let mut result = RayResult::at_start(start, ray.r0, 0.0);
    let mut state = start;
    let mut s = 0.0;
    let mut r = ray.r0;
    let mut affine = 0.0;
    let mut base: Option<RadialBase> = None;
    // Dense states, each from the one before where that is safe (`dense`).
    let mut dense = if positional && observer.axisymmetric() {
        ray.dense_without_azimuth()
    } else {
        ray.dense(!positional)
    };
    let mut sigma = ray.r0 * ray.r0 + ray.spin * ray.spin * (start.pos[3] / ray.r0).powi(2);
    let mut next_event = 0;
    let mut at_crossing = false;
    let mut absorbed = false;
    let near_plane = |x: &crate::RayState| {
        x.pos[3].abs() <= 1e-9 * (x.pos[1].abs() + x.pos[2].abs() + x.pos[3].abs())
    };
    while s < s_stop {
        while next_event < events.len() && events[next_event].0 <= s {
            next_event += 1;
        }
        let (event, is_crossing) = events.get(next_event).copied().unwrap_or((s_stop, false));
        // Outside the band within the sampled radius: nothing to see until the band's
        // next entry, or the next event if that comes first (a crossing lies in the band).
        let jump = match &band {
            Some(b) if r <= sampled && !b.contains(s) => {
                let entry = b.next_entry(s);
                Some((entry.min(event), is_crossing && event <= entry)).filter(|j| j.0 > s)
            }
            _ => None,
        };
        let (s_next, crossing) = match jump {
            Some(next) => next,
            None => {
                let vel = kn.velocity(&state.pos, &state.p, 1.0);
                let mut cap = observer.max_step(&state, &vel);
                if r <= sampled {
                    // Within the sampled radius: where the observer sets no cap (the hole
                    // inside a volume, or an observer that gives no radius), short chords
                    // as the integrator's error control makes them — a twentieth of the
                    // radius (or its own cap, if smaller) —, and where it does, chords
                    // within the integrator's own cap on every step, `max_step_fraction`
                    // of the radius (a coarse preview's steps are long), so that no
                    // straight chord between two states cuts across what the curved ray
                    // passes.
                    let v = (vel[1] * vel[1] + vel[2] * vel[2] + vel[3] * vel[3]).sqrt();
                    let fraction = if cap < f64::INFINITY {
                        options.max_step_fraction
                    } else {
                        options.max_step_fraction.min(CHORD_FRACTION)
                    };
                    cap = cap.min(fraction * r / v.max(1e-300));
                }
                if next_event >= events.len() && !(cap < f64::INFINITY) && r > sampled {
                    // Nothing left to see: the ray ends here, its fate known (the
                    // integrator's end state would be at the escape radius or the capture
                    // radius).
                    break;
                }
                let mut s_next = event;
                let mut crossing = is_crossing;
                if cap.is_finite() && cap > 0.0 && s + cap * ray.energy / sigma < s_next {
                    s_next = s + cap * ray.energy / sigma;
                    crossing = false;
                } else if is_crossing && (at_crossing || near_plane(&state)) {
                    // Two crossings in a row, or a launch within rounding of the plane
                    // (which the crossing test cannot tell from the plane): a state
                    // between them.
                    s_next = 0.5 * (s + event);
                    crossing = false;
                }
                if !(s_next > s) {
                    s_next = s_stop.min(s + 1e-12 * s_stop.max(1.0));
                    crossing = false;
                }
                (s_next, crossing)
            }
        };
        let p = ray.dense_point(&mut dense, s_next, &mut base);
        let mut next = ray.state(kn, &p);
        if crossing {
            // Exactly on the plane, on the side the ray moves to (dz/ds = −r sin θ dθ/ds).
            let side = if p.dtheta < 0.0 { 1.0 } else { -1.0 };
            next.pos[3] = side * f64::MIN_POSITIVE;
        }
        let dl = p.affine - affine;
        result.steps += 1;
        result.min_radius = result.min_radius.min(p.r);
        // No chord is handed over for a jump across the band's outside, nor from a state
        // beyond the sampled radius: the ray goes straight to the next event (the radius,
        // a crossing, the end), all of it beyond the radius but for the last 10⁻³ of it,
        // where the observer needs nothing (`StepObserver::closed_form`), and that
        // chord's affine length is only the Hermite rule's over the whole stretch.
        let go_on = jump.is_some() || r > sampled || observer.accept(&state, &next, dl);
        state = next;
        s = s_next;
        r = p.r;
        at_crossing = crossing;
        affine = p.affine;
        sigma = p.r * p.r + ray.spin * ray.spin * p.cos_theta * p.cos_theta;
        if !go_on {
            absorbed = true;
            break;
        }
    }
    if let Some(st) = ray.mino_turn {
        if st <= s {
            result.min_radius = result.min_radius.min(ray.roots[3]);
        }
    }
    result.end = state;
    result.affine = affine;
    result.fate = final_fate(&mut ray, absorbed);
    Ok(result)
}

/// The fate of a closed-form ray: absorbed, or its own end (the escape direction found
/// now, where it is needed).
fn final_fate(ray: &mut KerrRay, absorbed: bool) -> crate::Fate {
    use crate::Fate;
    if absorbed {
        return Fate::Absorbed;
    }
    ray.find_escape_direction();
    match ray.fate {
        AnalyticFate::Horizon => Fate::Horizon,
        AnalyticFate::Escaped { direction, .. } => Fate::Escaped {
            direction,
            universe: 1,
        },
    }
}

/// [`trace_closed_form`] for an observer that needs only crossings of the plane within
/// `range` (`StepObserver::crossings_only`): each such crossing before `s_stop` is handed
/// to it as the exact state on the plane turned about the axis to φ̃ = 0, nothing else; the escape direction is found
/// only for a ray that is not absorbed. A crossing within rounding of the launch (a
/// camera in the plane) is the launch itself, not a crossing.
fn follow_crossings<O: crate::StepObserver>(
    kn: &KerrNewman,
    mut ray: KerrRay,
    start: crate::RayState,
    s_stop: f64,
    range: std::ops::RangeInclusive<f64>,
    observer: &mut O,
) -> crate::RayResult {
    let mut result = crate::RayResult::at_start(start, ray.r0, 0.0);
    let mut reached = s_stop;
    let mut absorbed = false;
    if !range.is_empty() {
        let launch = 1e-9 * 2.0 * ray.ak / ray.omega;
        for s in ray.crossing_minos() {
            if s >= s_stop {
                break;
            }
            if s < launch {
                continue;
            }
            // The observer of crossings only reads nothing that depends on the azimuth
            // (`StepObserver::crossings_only`): the crossing at φ̃ = 0.
            let p = ray.crossing_point_at_zero_azimuth(s);
            result.min_radius = result.min_radius.min(p.r);
            if !range.contains(&p.r) {
                continue;
            }
            let mut state = ray.state(kn, &p);
            state.pos[3] = 0.0;
            result.steps += 1;
            result.end = state;
            if !observer.crossing(&state, p.r) {
                absorbed = true;
                reached = s;
                break;
            }
        }
    }
    if ray.mino_turn.is_some_and(|st| st <= reached) {
        result.min_radius = result.min_radius.min(ray.roots[3]);
    }
    result.fate = final_fate(&mut ray, absorbed);
    result
}

/// Traces rays with the chosen method: the closed form for every ray it covers (with
/// `Auto` or `Analytic` in a Kerr spacetime), the numerical integrator for the rest
/// ([`crate::trace_many`], lanes interleaved as ever). Returns the results and, per ray,
/// whether the closed form followed it.
pub fn trace_many_with<O: crate::StepObserver>(
    method: Method,
    spacetime: &crate::Spacetime,
    starts: &[crate::RayState],
    options: &crate::TraceOptions,
    observers: &mut [O],
) -> (Vec<crate::RayResult>, Vec<bool>) {
    assert_eq!(starts.len(), observers.len(), "one observer per ray");
    if !method.uses_closed_form(spacetime) {
        return (
            crate::trace_many(spacetime, starts, options, observers),
            vec![false; starts.len()],
        );
    }
    let mut results: Vec<Option<crate::RayResult>> = vec![None; starts.len()];
    let mut rest = Vec::new();
    for (i, (start, obs)) in starts.iter().zip(observers.iter_mut()).enumerate() {
        match trace_closed_form(spacetime, *start, options, obs) {
            Ok(r) => results[i] = Some(r),
            Err(_) => rest.push(i),
        }
    }
    let closed: Vec<bool> = results.iter().map(Option::is_some).collect();
    if !rest.is_empty() {
        // The numerical rays, each with its own observer, in their lanes.
        // (One at a time: the observers stay in their slice.)
        for &i in &rest {
            results[i] = Some(crate::trace(
                spacetime,
                starts[i],
                options,
                &mut observers[i],
            ));
        }
    }
    (
        results
            .into_iter()
            .map(|r| r.expect("every ray ends"))
            .collect(),
        closed,
    )
}

/// One ray with the chosen method; `true` with it when the closed form followed it.
pub fn trace_with<O: crate::StepObserver>(
    method: Method,
    spacetime: &crate::Spacetime,
    start: crate::RayState,
    options: &crate::TraceOptions,
    observer: &mut O,
) -> (crate::RayResult, bool) {
    if method.uses_closed_form(spacetime) {
        if let Ok(r) = trace_closed_form(spacetime, start, options, observer) {
            return (r, true);
        }
    }
    (crate::trace(spacetime, start, options, observer), false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch::{bardeen_ray, CameraPlacement};
    use crate::Spacetime;

    /// The band's intervals are where |cos θ| ≤ c along the ray (checked against exact
    /// points at 400 Mino times per ray), and each next entry is a point with
    /// |cos θ| = c on its way in.
    #[test]
    fn polar_band_holds_exactly_the_points_near_the_plane() {
        let mut checked = 0;
        let mut entries = 0;
        for (i, spin) in [0.0, 0.5, 0.9, 0.998].into_iter().enumerate() {
            let kn = KerrNewman {
                mass: 1.0,
                spin,
                charge: 0.0,
            };
            let st = Spacetime::KerrNewman(kn);
            for (j, inclination) in [0.2, 0.9, 1.3, 1.47, 1.55].into_iter().enumerate() {
                let cam = CameraPlacement {
                    distance: 40.0 + 10.0 * i as f64,
                    inclination,
                    azimuth: 0.3,
                };
                for k in 0..12 {
                    let (al, be) = (-9.0 + 1.7 * k as f64, 6.0 - 1.1 * (k + j) as f64);
                    let Ok(start) = bardeen_ray(&st, &cam, al, be) else {
                        continue;
                    };
                    let Ok(ray) = KerrRay::new(&kn, &start) else {
                        continue;
                    };
                    let c = 0.05 + 0.02 * k as f64;
                    let Some(band) = PolarBand::new(&ray, c) else {
                        // Never leaves the band: its largest |cos θ| is √u₊ ≤ c.
                        assert!(ray.u_plus.sqrt() <= c, "spin {spin}, α {al}, β {be}");
                        continue;
                    };
                    let s_end = ray.mino_end.min(40.0 / ray.omega);
                    for n in 0..400 {
                        let s = s_end * (n as f64 + 0.5) / 400.0;
                        let ct = ray.point_positional(s).cos_theta;
                        // Away from the band's edge (rounding of the phase) the two agree.
                        if (ct.abs() - c).abs() > 1e-9 {
                            assert_eq!(band.contains(s), ct.abs() <= c, "s {s}, cos θ {ct}, c {c}");
                            checked += 1;
                        }
                        if !band.contains(s) {
                            let e = band.next_entry(s);
                            assert!(e > s, "entry {e} after {s}");
                            let p = ray.point_positional(e);
                            assert!(
                                (p.cos_theta.abs() - c).abs() < 1e-10,
                                "|cos θ| {} at entry, c {c}",
                                p.cos_theta
                            );
                            assert!(band.contains(e), "the entry is in the band");
                            let q = ray.point_positional(0.5 * (s + e));
                            assert!(q.cos_theta.abs() > c - 1e-10, "no entry before the next");
                            entries += 1;
                        }
                    }
                }
            }
        }
        assert!(
            checked > 50_000 && entries > 5_000,
            "{checked} points, {entries} entries"
        );
    }
}
