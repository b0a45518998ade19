//! The disk's cross-fade on `disk-turning` frames: the turbulence's contrast in the
//! picture must not pulse from frame to frame (equal-power blend), where the seed's
//! linear blend (`disk.crossfade_blend = "linear"`) makes it dip twice per period 1/k.
//!
//! Contrast of a frame: the standard deviation, over the disk's pixels, of
//! ln(L / L_smooth), L the frame's luminance and L_smooth that of the same picture with
//! the noise off (the smooth disk is axisymmetric, so one picture serves every frame):
//! the log of the noise factor as the camera sees it, shape of the disk divided out.
//!
//! Measured (160 × 90, 20 frames over one period, 6 seeds): without light-travel time
//! the equal-power contrast varies by 2.5 % (its 2k component 0.7 %), the linear one by
//! 35.5 % (2k: 17.3 %); with light-travel time (as `gargantua animate` renders it, each
//! part of the disk at its own phase of the fade) 3.9 % (1.0 %) against 9.8 % (4.5 %).

use render::reshade::ShadingCache;
use render::Renderer;
use scene::{CrossfadeBlend, Scene};

fn preset(blend: CrossfadeBlend, light_travel_time: bool) -> Scene {
    let text = scene::presets::find("disk-turning").unwrap();
    let mut s = Scene::from_toml_with_overrides(text, "disk-turning", &[]).unwrap();
    s.image.width = 160;
    s.image.height = 90;
    // Frames re-shaded from one trace, as `animate` makes them: uniform samples.
    s.image.adaptive = false;
    // The stars are no part of the disk's contrast.
    s.sky.home.kind = scene::SkyKind::Black;
    s.disk.crossfade_blend = blend;
    if let Some(a) = &mut s.animation {
        a.light_travel_time = light_travel_time;
    }
    s
}

fn luminance(rgb: &[f32; 3]) -> f64 {
    0.2126 * rgb[0] as f64 + 0.7152 * rgb[1] as f64 + 0.0722 * rgb[2] as f64
}

/// Frames per period 1/k of the cross-fade (k = 0.05, 10 M per second of video, 30 fps).
const PERIOD_FRAMES: u32 = 60;
/// Frames measured in a period (every third).
const SAMPLES: u32 = 20;
/// Noise seeds the contrast is averaged over: one seed's pattern has few cells in view,
/// so the two copies' own contrasts differ by ~10 % (a realisation's sampling error,
/// which makes the contrast drift at the rate k between them); averaged over seeds only
/// what the blend does systematically remains.
const SEEDS: [u32; 6] = [7, 1, 2, 3, 4, 5];

/// The contrast of every third frame of one period, averaged over [`SEEDS`].
fn contrasts(blend: CrossfadeBlend, light_travel_time: bool) -> Vec<f64> {
    let anim = preset(blend, light_travel_time);
    let step = PERIOD_FRAMES / SAMPLES;
    let frames: Vec<Scene> = (0..SAMPLES)
        .map(|j| anim.frame(j * step).unwrap())
        .collect();
    let mut smooth = frames[0].clone();
    smooth.disk.noise.enabled = false;
    let smooth = Renderer::new(&smooth).unwrap().render(&|_| {});
    let l0: Vec<f64> = smooth.rgb.iter().map(luminance).collect();
    let mut sorted = l0.clone();
    sorted.sort_by(f64::total_cmp);
    let bright = sorted[sorted.len() * 99 / 100];
    // The disk: pixels at least 2 % of the bright end (the shadow and the sky are black).
    let disk: Vec<usize> = (0..l0.len()).filter(|&i| l0[i] > 0.02 * bright).collect();
    assert!(disk.len() > 1500, "disk pixels: {}", disk.len());
    let cache = ShadingCache::build(
        &frames[0],
        frames[0].disk.opacity,
        frames[0].image.tolerance,
        1 << 30,
        &|| true,
        &|_| {},
    )
    .unwrap();
    frames
        .iter()
        .map(|f| {
            let mut sum = 0.0;
            for seed in SEEDS {
                let mut f = f.clone();
                f.disk.noise.seed = seed;
                let frame = cache.shade(&f).unwrap();
                let logs: Vec<f64> = disk
                    .iter()
                    .map(|&i| (luminance(&frame.rgb[i]).max(1e-30) / l0[i]).ln())
                    .collect();
                let mean = logs.iter().sum::<f64>() / logs.len() as f64;
                sum += (logs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / logs.len() as f64)
                    .sqrt();
            }
            sum / SEEDS.len() as f64
        })
        .collect()
}

/// (max − min) / mean.
fn spread(c: &[f64]) -> f64 {
    let max = c.iter().cloned().fold(0.0, f64::max);
    let min = c.iter().cloned().fold(f64::MAX, f64::min);
    (max - min) / mean(c)
}

fn mean(c: &[f64]) -> f64 {
    c.iter().sum::<f64>() / c.len() as f64
}

/// Amplitude of the contrast's Fourier component at `n` cycles per period, over its mean
/// (the samples cover one period evenly).
fn harmonic(c: &[f64], n: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (j, v) in c.iter().enumerate() {
        let phase = std::f64::consts::TAU * n * j as f64 / c.len() as f64;
        re += v * phase.cos();
        im += v * phase.sin();
    }
    2.0 * (re * re + im * im).sqrt() / c.len() as f64 / mean(c)
}

#[test]
fn the_turning_disks_contrast_does_not_pulse() {
    for light_travel_time in [false, true] {
        let equal = contrasts(CrossfadeBlend::EqualPower, light_travel_time);
        let linear = contrasts(CrossfadeBlend::Linear, light_travel_time);
        let show = |c: &[f64]| {
            c.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        eprintln!(
            "light-travel time {light_travel_time}: equal-power spread {:.1} %, pulse (2k) {:.1} %, \
             drift (k) {:.1} % [{}]; linear spread {:.1} %, pulse {:.1} %, drift {:.1} % [{}]",
            100.0 * spread(&equal),
            100.0 * harmonic(&equal, 2.0),
            100.0 * harmonic(&equal, 1.0),
            show(&equal),
            100.0 * spread(&linear),
            100.0 * harmonic(&linear, 2.0),
            100.0 * harmonic(&linear, 1.0),
            show(&linear)
        );
        assert!(
            harmonic(&equal, 2.0) < 0.02,
            "equal-power contrast pulses at 2k: {}",
            show(&equal)
        );
        assert!(
            spread(&equal) < 0.05,
            "equal-power contrast from frame to frame: {}",
            show(&equal)
        );
        if !light_travel_time {
            // Without light-travel time every pixel fades in step, and the seed's blend
            // shows its pulse.
            assert!(harmonic(&linear, 2.0) > 0.1, "linear: {}", show(&linear));
        }
    }
}
