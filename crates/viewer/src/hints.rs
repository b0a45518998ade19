//! Hints for the status bar about pictures that look wrong but are not: the renderer's
//! own notes (`emission::emitters::Emitters::notes`, carried by each frame) say what it
//! could not do; these say why a scene it renders as asked may surprise.

use emission::page_thorne::DiskFlux;
use scene::{Scene, SpacetimeKind, TemperatureProfile};
use spacetime::Direction;

/// Hints about `scene` (valid), shortest first.
pub fn scene_hints(scene: &Scene) -> Vec<String> {
    let mut hints = Vec::new();
    if let Some(h) = concentrated_novikov_thorne(scene) {
        hints.push(h);
    }
    hints
}

/// The radius where the Novikov–Thorne temperature peaks, and the radius beyond it where
/// it has fallen to half the peak, for the scene's disk (`None` without a Page–Thorne
/// profile).
pub fn novikov_thorne_extent(scene: &Scene) -> Option<(f64, f64)> {
    let d = &scene.disk;
    let st = scene.build_spacetime().ok()?;
    let direction = if d.prograde {
        Direction::Prograde
    } else {
        Direction::Retrograde
    };
    let r_in = emission::emitters::inner_radius(scene, &st);
    let flux = DiskFlux::new(&st, direction, r_in, d.outer).ok()?;
    // The profile on 2000 radii evenly in ln r.
    let n = 2000;
    let radii: Vec<f64> = (0..=n)
        .map(|i| r_in * (d.outer / r_in).powf(i as f64 / n as f64))
        .collect();
    let profile: Vec<f64> = radii.iter().map(|&r| flux.temperature_profile(r)).collect();
    let peak = (0..=n).max_by(|&a, &b| profile[a].total_cmp(&profile[b]))?;
    let half = (peak..=n)
        .find(|&i| profile[i] < 0.5)
        .map_or(d.outer, |i| radii[i]);
    Some((radii[peak], half))
}

/// A Novikov–Thorne disk around a Kerr–Newman singularity without a horizon: the flux
/// peaks so deep in the well (the over-spun ISCO lies at a fraction of M) that, scaled
/// to that peak, the rest of the disk is dim — `spin = 1.3` shows a faint patch.
fn concentrated_novikov_thorne(scene: &Scene) -> Option<String> {
    let d = &scene.disk;
    if !d.enabled || d.temperature_profile != TemperatureProfile::NovikovThorne {
        return None;
    }
    let st = &scene.spacetime;
    if !matches!(
        st.kind,
        SpacetimeKind::Kerr | SpacetimeKind::KerrNewman | SpacetimeKind::ReissnerNordstrom
    ) {
        return None;
    }
    let spacetime = scene.build_spacetime().ok()?;
    if !spacetime.horizons().is_empty() {
        return None;
    }
    let (peak, half) = novikov_thorne_extent(scene)?;
    Some(format!(
        "no horizon (a² + Q² > M²): the Novikov–Thorne temperature peaks at r = {peak:.2} M \
         and is below half the peak beyond r = {half:.2} M, so the rest of the disk is faint \
         at this temperature scale (disk.temperature_profile = shakura-sunyaev or uniform \
         spreads the light)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(sets: &[&str]) -> Scene {
        let o: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scene::from_toml_with_overrides(scene::presets::find("interstellar").unwrap(), "test", &o)
            .unwrap()
    }

    #[test]
    fn an_over_spun_novikov_thorne_disk_is_explained() {
        let naked = scene(&[
            "spacetime.spin=1.3",
            "disk.temperature_profile=novikov-thorne",
        ]);
        let hints = scene_hints(&naked);
        assert_eq!(hints.len(), 1, "{hints:?}");
        assert!(hints[0].contains("no horizon"), "{}", hints[0]);
        let (peak, half) = novikov_thorne_extent(&naked).unwrap();
        let (peak_09, half_09) = novikov_thorne_extent(&scene(&[
            "spacetime.spin=0.9",
            "disk.temperature_profile=novikov-thorne",
        ]))
        .unwrap();
        eprintln!("a = 1.3: peak {peak:.3}, half {half:.3}; a = 0.9: peak {peak_09:.3}, half {half_09:.3}");
        assert!(half < half_09, "{half} vs {half_09}");
        // A hole with a horizon, or another profile: nothing to explain.
        assert!(scene_hints(&scene(&["disk.temperature_profile=novikov-thorne"])).is_empty());
        assert!(scene_hints(&scene(&["spacetime.spin=1.3"])).is_empty());
    }
}
