//! A key is honoured or refused, never silently ignored: the volume disk's own keys
//! under a thin disk, a sky file for a sky kind that reads none, `[source]` without the
//! emitter it scales, a volume disk that cannot emit.

use scene::{Scene, SceneError};

fn load(text: &str, overrides: &[&str]) -> Result<(Scene, Vec<String>), SceneError> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_with_notes(text, "test.toml", &o)
}

fn refused(text: &str, overrides: &[&str], key: &str) -> String {
    match load(text, overrides) {
        Ok(_) => panic!("{text} {overrides:?}: accepted"),
        Err(e) => {
            assert_eq!(e.key, key, "{e}");
            e.to_string()
        }
    }
}

#[test]
fn a_thin_disk_refuses_the_volume_disks_own_keys() {
    for (text, key) in [
        (
            "[disk]\nmodel = \"thin\"\nthickness = 0.1\n",
            "disk.thickness",
        ),
        ("[disk]\nmodel = \"thin\"\nopacity = 3\n", "disk.opacity"),
        ("[disk]\nmodel = \"thin\"\nrotate = false\n", "disk.rotate"),
        (
            "[disk]\nmodel = \"thin\"\n[disk.noise]\noctaves = 8\n",
            "disk.noise.octaves",
        ),
        (
            "[disk]\nmodel = \"thin\"\ncrossfade_blend = \"linear\"\n",
            "disk.crossfade_blend",
        ),
    ] {
        let message = refused(text, &[], key);
        assert!(message.contains("volume disk only"), "{message}");
    }
    // At their defaults (as every resolved scene writes them) they are accepted, and a
    // disabled disk reads none of its keys.
    let thin = load("[disk]\nmodel = \"thin\"\n", &[]).unwrap().0;
    let resolved = thin.resolved().to_toml();
    assert!(resolved.contains("thickness = 0.04"), "{resolved}");
    assert_eq!(
        Scene::from_toml_with_overrides(&resolved, "resolved", &[]).unwrap(),
        thin.resolved()
    );
    load(
        "[disk]\nenabled = false\nmodel = \"thin\"\nthickness = 0.1\n",
        &[],
    )
    .unwrap();
    // An override that sets one explicitly is refused too.
    refused(
        "[disk]\nmodel = \"thin\"\n",
        &["disk.flare=1"],
        "disk.flare",
    );
}

#[test]
fn switching_a_preset_to_the_thin_disk_leaves_out_its_gas_keys_saying_so() {
    let text = scene::presets::find("interstellar").unwrap();
    let (s, notes) = load(text, &["disk.model=thin"]).unwrap();
    assert!(s.disk.volume_only_changes().is_empty());
    assert!(
        notes
            .iter()
            .any(|n| n.contains("`disk.thickness`")
                && n.contains("left out for disk.model = \"thin\"")),
        "{notes:?}"
    );
    assert!(
        notes.iter().any(|n| n.contains("`disk.noise` (a section")),
        "{notes:?}"
    );
    // Only what the preset says: the disk's common keys stay.
    let volume = load(text, &[]).unwrap().0;
    assert_eq!(
        (s.disk.outer, s.disk.temperature),
        (volume.disk.outer, volume.disk.temperature)
    );
    // A volume key set in the same breath is the user's: refused, not dropped.
    refused(
        text,
        &["disk.model=thin", "disk.thickness=0.2"],
        "disk.thickness",
    );
}

#[test]
fn a_sky_file_needs_the_image_kind() {
    let message = refused(
        "[sky]\nkind = \"stars\"\nimage = \"milky-way.png\"\n",
        &[],
        "sky.image",
    );
    assert!(message.contains("sky.kind = \"image\""), "{message}");
    refused(
        "[sky.second]\nkind = \"black\"\nimage = \"x.png\"\n",
        &[],
        "sky.second.image",
    );
    // Another kind over a file's image sky leaves its file out, saying so.
    let dir = std::env::temp_dir().join(format!("gargantua-sky-kind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("sky.png");
    std::fs::write(&file, b"not read by validation").unwrap();
    let text = format!("[sky]\nkind = \"image\"\nimage = \"{}\"\n", file.display());
    let (s, notes) = load(&text, &["sky.kind=stars"]).unwrap();
    assert_eq!(s.sky.home.image, None);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("`sky.image`") && n.contains("left out")),
        "{notes:?}"
    );
    refused(
        &text,
        &["sky.kind=stars", &format!("sky.image={}", file.display())],
        "sky.image",
    );
}

#[test]
fn a_physical_scale_needs_an_emitter_in_physical_units() {
    let message = refused(
        "[source]\nmass_msun = 6.2e9\ndistance_pc = 16.8e6\nfrequency_hz = 230e9\n",
        &[],
        "source",
    );
    assert!(message.contains("[formula]"), "{message}");
}

#[test]
fn a_volume_disk_without_opacity_is_refused() {
    let message = refused("[disk]\nopacity = 0\n", &[], "disk.opacity");
    assert!(message.contains("disk.enabled = false"), "{message}");
    load("[disk]\nopacity = 1e-3\n", &[]).unwrap();
    load("[disk]\nenabled = false\nopacity = 0\n", &[]).unwrap();
}

/// `DiskSection::reset_volume_only` covers every key of `VOLUME_ONLY_DISK_KEYS` (the
/// viewer resets and restores the gas's keys through it).
#[test]
fn resetting_the_volume_keys_clears_every_one_of_them() {
    let text = "[disk]\ninner_falloff = 1\nouter_falloff = 2\nthickness = 0.1\nflare = 0.5\n\
                density_power = -2\nopacity = 3\nrotate = false\ncrossfade_rate = 0.1\n\
                crossfade_blend = \"linear\"\n[disk.noise]\nenabled = false\noctaves = 3\n\
                scale_r = 3\ncells_phi = 12\nscale_z = 2\ncontrast = 1\nseed = 9\n\
                lacunarity = 3\ngain = 0.4\n";
    let (mut s, _) = load(text, &[]).unwrap();
    let changed: Vec<String> = s
        .disk
        .volume_only_changes()
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    for key in scene::VOLUME_ONLY_DISK_KEYS {
        assert!(
            changed
                .iter()
                .any(|k| k == &format!("disk.{key}") || k.starts_with(&format!("disk.{key}."))),
            "{key} not among {changed:?}"
        );
    }
    s.disk.reset_volume_only();
    assert!(
        s.disk.volume_only_changes().is_empty(),
        "{:?}",
        s.disk.volume_only_changes()
    );
}
