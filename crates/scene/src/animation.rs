//! `[animation]`: frame rate, length, and keyframes for any numeric scene key.
//!
//! One clock: the scene's coordinate time `time.t` (units of M). Frame k of an
//! animation is the still scene at
//!   t_k = time.t + speed · k / fps
//! (`speed` = M of coordinate time per second of video), with every keyed value
//! evaluated at t_k. Keyframe times are on the same clock (M), so changing `fps` or the
//! number of frames never moves a camera path in scene time.
//!
//! Interpolation of the segment that starts at a key (the key's `interpolation`):
//! - `linear`: v_i + s (v_{i+1} − v_i), s = (t − t_i)/(t_{i+1} − t_i);
//! - `smooth`: monotone piecewise-cubic Hermite (Fritsch & Butland 1984, the PCHIP
//!   tangents: weighted harmonic mean of the neighbouring slopes, 0 where they differ
//!   in sign) with zero slope at the first and last key, so a path eases in and out and
//!   never overshoots a key (a spin keyed from 0 to 0.99 never exceeds 0.99). With two
//!   keys it is smoothstep: v₀ + (v₁ − v₀)(3s² − 2s³).
//!
//! Before the first key of a track the value is the first key's, after the last the
//! last key's. Keyed values replace the scene's own value of that key (the same path as
//! `--set`), so every numeric key works, and each frame's scene is validated like a file.

use crate::{apply_override, Scene, SceneError};
use serde::{Deserialize, Serialize};

/// How a keyed value moves from one key to the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    #[default]
    Linear,
    Smooth,
}

/// One `[[animation.keys]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Dotted scene key with a numeric value, e.g. `camera.azimuth`.
    pub key: String,
    /// Scene time of the key in M (the clock of `time.t`).
    pub time: f64,
    /// The key's value at that time (its unit is the key's: degrees, M, kelvin, ...).
    pub value: f64,
    /// Interpolation towards the next key of the same scene key.
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// `[animation]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationSection {
    /// Frames per second of video, 0.01..=1000. Default 30.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Number of frames, 1..=1000000 (or give `duration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<u32>,
    /// Length of the video in seconds (frames = round(duration · fps)); instead of `frames`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Coordinate time per second of video, M/s, any finite number. Default 1.
    #[serde(default = "default_speed")]
    pub speed: f64,
    /// Whether every frame sees the disk's turning pattern at the time the light left it
    /// (turns `effects.light_travel_time` on in each frame; default true: in a moving
    /// picture the shear between the near and far side is part of what one sees).
    #[serde(default = "default_light_travel_time")]
    pub light_travel_time: bool,
    /// Keyframes, grouped by `key`; the times of one key must increase.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keys: Vec<Keyframe>,
}

fn default_light_travel_time() -> bool {
    true
}

fn default_fps() -> f64 {
    30.0
}
fn default_speed() -> f64 {
    1.0
}

impl Default for AnimationSection {
    fn default() -> Self {
        AnimationSection {
            fps: default_fps(),
            light_travel_time: default_light_travel_time(),
            frames: None,
            duration: None,
            speed: default_speed(),
            keys: Vec::new(),
        }
    }
}

/// Keys that cannot be keyframed, and why.
const UNKEYABLE: &[(&str, &str)] = &[
    (
        "time.t",
        "it is the clock of the animation: set time.t for the start and animation.speed for the rate",
    ),
    (
        "image.width",
        "every frame of an animation has the same size (use --width)",
    ),
    (
        "image.height",
        "every frame of an animation has the same size (use --height)",
    ),
];

/// One key's keyframes in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    pub key: String,
    pub times: Vec<f64>,
    pub values: Vec<f64>,
    pub interpolation: Vec<Interpolation>,
    /// The key holds an integer (values are rounded to the nearest whole number).
    pub integer: bool,
}

impl Track {
    /// The value at scene time t.
    pub fn value_at(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values);
        let n = ts.len();
        if t <= ts[0] || n == 1 {
            return vs[0];
        }
        if t >= ts[n - 1] {
            return vs[n - 1];
        }
        let i = ts.partition_point(|&x| x <= t) - 1;
        let h = ts[i + 1] - ts[i];
        let s = (t - ts[i]) / h;
        match self.interpolation[i] {
            Interpolation::Linear => vs[i] + s * (vs[i + 1] - vs[i]),
            Interpolation::Smooth => {
                let (m0, m1) = (self.slope(i), self.slope(i + 1));
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                h00 * vs[i] + h10 * h * m0 + h01 * vs[i + 1] + h11 * h * m1
            }
        }
    }

    /// PCHIP slope at key i (Fritsch & Butland 1984); 0 at the ends and at extrema.
    fn slope(&self, i: usize) -> f64 {
        let n = self.times.len();
        if i == 0 || i + 1 >= n {
            return 0.0;
        }
        let h0 = self.times[i] - self.times[i - 1];
        let h1 = self.times[i + 1] - self.times[i];
        let d0 = (self.values[i] - self.values[i - 1]) / h0;
        let d1 = (self.values[i + 1] - self.values[i]) / h1;
        if d0 * d1 <= 0.0 {
            return 0.0;
        }
        let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
        (w0 + w1) / (w0 / d0 + w1 / d1)
    }
}

fn lookup<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut v = table.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

impl AnimationSection {
    /// Number of frames, if the section says (frames, or round(duration · fps)).
    pub fn frame_count(&self) -> Option<u32> {
        self.frames.or_else(|| {
            self.duration
                .map(|d| (d * self.fps).round().max(1.0) as u32)
        })
    }

    /// Scene time of frame k for a scene starting at t0.
    pub fn frame_time(&self, t0: f64, k: u32) -> f64 {
        t0 + self.speed * k as f64 / self.fps
    }
}

/// Checks `[animation]` of a scene: ranges, key names (unknown keys get a
/// did-you-mean), numeric keys, increasing times, finite numbers.
pub fn validate_animation(scene: &Scene) -> Result<(), SceneError> {
    let Some(a) = &scene.animation else {
        return Ok(());
    };
    if !(a.fps.is_finite() && a.fps >= 0.01 && a.fps <= 1000.0) {
        return Err(SceneError::new(
            "animation.fps",
            format!(
                "must be between 0.01 and 1000 frames per second, got {}",
                a.fps
            ),
        ));
    }
    if let Some(f) = a.frames {
        if !(1..=1_000_000).contains(&f) {
            return Err(SceneError::new(
                "animation.frames",
                format!("must be 1 to 1000000, got {f}"),
            ));
        }
        if a.duration.is_some() {
            return Err(SceneError::new(
                "animation.duration",
                "give animation.frames or animation.duration, not both",
            ));
        }
    }
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0 && d * a.fps <= 1e6) {
            return Err(SceneError::new(
                "animation.duration",
                format!("must be a positive length in seconds (at most 1000000 frames), got {d}"),
            ));
        }
    }
    if !(a.speed.is_finite() && a.speed.abs() <= 1e9) {
        return Err(SceneError::new(
            "animation.speed",
            format!(
                "must be a finite rate in M of coordinate time per second of video (|speed| ≤ 1e9), got {}",
                a.speed
            ),
        ));
    }
    tracks(scene).map(|_| ())
}

/// The keyframes of a scene grouped into tracks (validated).
pub fn tracks(scene: &Scene) -> Result<Vec<Track>, SceneError> {
    let Some(a) = &scene.animation else {
        return Ok(Vec::new());
    };
    let mut base = scene.resolved();
    base.animation = None;
    let table = toml::Table::try_from(&base)
        .map_err(|e| SceneError::new("animation", format!("internal: {e}")))?;
    let mut out: Vec<Track> = Vec::new();
    for (i, k) in a.keys.iter().enumerate() {
        let at = format!("animation.keys[{i}]");
        let name = k.key.trim();
        if name.is_empty() {
            return Err(SceneError::new(
                format!("{at}.key"),
                "is empty: name a numeric scene key, e.g. key = \"camera.azimuth\"",
            ));
        }
        if !k.time.is_finite() {
            return Err(SceneError::new(
                format!("{at}.time"),
                format!(
                    "(key `{name}`) must be a finite scene time in M, got {}",
                    k.time
                ),
            ));
        }
        if !k.value.is_finite() {
            return Err(SceneError::new(
                format!("{at}.value"),
                format!("(key `{name}`) must be a finite number, got {}", k.value),
            ));
        }
        if let Some((_, why)) = UNKEYABLE.iter().find(|(n, _)| *n == name) {
            return Err(SceneError::new(
                format!("{at}.key"),
                format!("`{name}` cannot be keyframed: {why}"),
            ));
        }
        if name == "animation" || name.starts_with("animation.") {
            return Err(SceneError::new(
                format!("{at}.key"),
                format!("`{name}` cannot be keyframed: the animation's own settings are fixed"),
            ));
        }
        if let Some(track) = out.iter_mut().find(|t| t.key == name) {
            let last = *track.times.last().unwrap_or(&f64::NEG_INFINITY);
            if !(k.time > last) {
                return Err(SceneError::new(
                    format!("{at}.time"),
                    format!(
                        "the keys of `{name}` must have increasing times: {} M follows {last} M",
                        k.time
                    ),
                ));
            }
            track.times.push(k.time);
            track.values.push(k.value);
            track.interpolation.push(k.interpolation);
            continue;
        }
        // A new key name: it must be a numeric key of the scene.
        let integer = match lookup(&table, name) {
            Some(toml::Value::Integer(_)) => true,
            Some(toml::Value::Float(_)) => false,
            Some(other) => {
                return Err(SceneError::new(
                    format!("{at}.key"),
                    format!(
                        "`{name}` is not a numeric key (it holds {} {other}); keyframes interpolate numbers",
                        other.type_str()
                    ),
                ))
            }
            None => {
                // Not written out (an optional key such as integrator.escape_radius), or
                // unknown: setting it tells which, with a did-you-mean for a typo.
                let mut t = table.clone();
                apply_override(&mut t, &format!("{name}={:?}", k.value))
                    .and_then(|_| Scene::from_table(t))
                    .map_err(|e| {
                        SceneError::new(format!("{at}.key"), format!("`{name}`: {}", e))
                    })?;
                false
            }
        };
        out.push(Track {
            key: name.to_string(),
            times: vec![k.time],
            values: vec![k.value],
            interpolation: vec![k.interpolation],
            integer,
        });
    }
    Ok(out)
}

impl Scene {
    /// The still scene of frame `k` (no `[animation]`; `time.t` and every keyed value
    /// at t_k), validated; an invalid keyed value is an error naming the frame and key.
    pub fn frame(&self, k: u32) -> Result<Scene, SceneError> {
        let Some(a) = &self.animation else {
            let mut s = self.clone();
            s.animation = None;
            return Ok(s);
        };
        let t = a.frame_time(self.time.t, k);
        let tracks = tracks(self)?;
        let mut base = self.clone();
        base.animation = None;
        base.time.t = t;
        base.effects.light_travel_time |= a.light_travel_time;
        let mut table = toml::Table::try_from(&base)
            .map_err(|e| SceneError::new("animation", format!("internal: {e}")))?;
        for track in &tracks {
            let v = track.value_at(t);
            let text = if track.integer {
                format!("{}={}", track.key, v.round() as i64)
            } else {
                format!("{}={v:?}", track.key)
            };
            apply_override(&mut table, &text)?;
        }
        Scene::from_table(table).map_err(|e| {
            SceneError::new(
                e.key.clone(),
                format!("in frame {k} (t = {t} M) of the animation: {}", e.message),
            )
        })
    }
}
