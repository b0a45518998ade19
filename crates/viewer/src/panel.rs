//! The side panel: every scene key, grouped as in `docs/scenes.md`, with its unit in
//! the label. The panel edits a copy of the scene; the window validates the copy after
//! every change and only renders it when it is valid (otherwise it says why).
//!
//! A number is a row of three: a slider (live while dragged), a number field, and the
//! label, which wraps to the panel's width (nothing is clipped at any width). The slider
//! covers the useful values — fine steps near the usual ones, logarithmic where a key
//! spans decades (temperature, distance, opacity, …) — and never clamps; the field
//! takes any value. A typed value is applied when Enter is pressed or the field loses
//! focus, not at every keystroke (typing "3000" over 6000 would otherwise render 3 K, 30
//! K and 300 K on the way, and an invalid half-typed value would interrupt the typing);
//! text that is not a number is refused with a message ([`PanelResponse::refused`]) and
//! the field shows the value again. Each row's widgets take their ids from its label,
//! so rows that come and go (a spin for Kerr only) never shift the ids of the others.

use egui::{ComboBox, DragValue, Label, RichText, Slider, SliderClamping, Ui, Vec2};
use scene::{
    Channel, Coordinates, CrossfadeBlend, DiskModel, InnerEdge, Scene, ShiftLaw, SkyKind, SkyLayer,
    SpacetimeKind, TemperatureProfile, ToneMapKind,
};
use std::cell::RefCell;

/// Whether any control changed, whether one is being dragged now, and what typed text
/// was refused.
#[derive(Clone, Debug, Default)]
pub struct PanelResponse {
    pub changed: bool,
    pub dragging: bool,
    /// Text typed into a number field that is not a value of it, with the reason, e.g.
    /// "temperature (K): “abc” is not a number; it stays 6000".
    pub refused: Option<String>,
}

/// Width of a number field in points.
const FIELD_WIDTH: f32 = 74.0;
/// Rows narrower than this put the label above the slider and field.
const STACK_BELOW: f32 = 380.0;

/// How a slider maps its rail to values.
#[derive(Clone, Copy, Debug)]
pub struct Rail {
    pub lo: f64,
    pub hi: f64,
    /// Logarithmic (for keys that span decades; `lo` > 0).
    pub log: bool,
    /// Values a drag snaps to on a linear rail (logarithmic rails aim at round numbers).
    pub step: Option<f64>,
}

/// A linear rail from `lo` to `hi` in steps of `step`.
pub const fn lin(lo: f64, hi: f64, step: f64) -> Rail {
    Rail {
        lo,
        hi,
        log: false,
        step: Some(step),
    }
}

/// A logarithmic rail from `lo` to `hi` (both > 0).
pub const fn log(lo: f64, hi: f64) -> Rail {
    Rail {
        lo,
        hi,
        log: true,
        step: None,
    }
}

/// What a number field accepts beyond "a finite number".
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Real,
    /// A whole number at least this.
    Whole(f64),
}

/// A number as the field shows it: at most six significant digits, no trailing zeros,
/// an exponent below 10⁻³ and from 10⁷ (what it shows reads back as the same text).
pub fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e7).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = if mantissa.contains('.') {
            mantissa.trim_end_matches('0').trim_end_matches('.')
        } else {
            mantissa
        };
        format!("{mantissa}e{exponent}")
    }
}

/// Parses a typed number (spaces ignored, "−" read as "-"); the error says why not.
fn parse_number(text: &str, kind: Kind) -> Result<f64, String> {
    let t: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| if c == '−' { '-' } else { c })
        .collect();
    let v: f64 = match t.parse() {
        Ok(v) => v,
        Err(_) if t.is_empty() => return Err("is empty".into()),
        Err(_) => return Err("is not a number".into()),
    };
    if !v.is_finite() {
        return Err("is not a finite number".into());
    }
    match kind {
        Kind::Real => Ok(v),
        Kind::Whole(min) if v.fract() != 0.0 || v < min => {
            Err(format!("is not a whole number ≥ {}", format_number(min)))
        }
        Kind::Whole(_) => Ok(v),
    }
}

struct Panel<'u> {
    ui: &'u mut Ui,
    out: PanelResponse,
}

impl Panel<'_> {
    fn note(&mut self, r: &egui::Response) {
        self.out.changed |= r.changed();
        self.out.dragging |= r.dragged();
    }

    /// The row of a number: slider, field, label. Returns whether `x` changed.
    fn number_row(&mut self, label: &str, x: &mut f64, rail: Rail, kind: Kind) -> bool {
        let refused = RefCell::new(None::<String>);
        let before = *x;
        let mut changed = false;
        let mut dragging = false;
        self.ui.push_id(label, |ui| {
            let gap = ui.spacing().item_spacing.x;
            let avail = ui.available_width();
            // Wide enough: slider, field and label on one line (slider and field take 60 %
            // of it). Narrower: the label above, slider and field below across the width,
            // so the rail stays long (at 280 points, 170 points: 0.006 M of spin a point).
            let stacked = avail < STACK_BELOW;
            let name = stacked.then(|| ui.add(Label::new(label).wrap().selectable(false)));
            ui.horizontal(|ui| {
                let share = if stacked { avail } else { 0.6 * avail };
                let slider_width = (share - FIELD_WIDTH - 2.0 * gap).clamp(48.0, 360.0);
                ui.spacing_mut().slider_width = slider_width;
                let mut slider = Slider::new(x, rail.lo..=rail.hi)
                    .show_value(false)
                    .logarithmic(rail.log)
                    .clamping(SliderClamping::Never);
                if let Some(step) = rail.step {
                    slider = slider.step_by(step);
                }
                if kind != Kind::Real {
                    slider = slider.integer();
                }
                let slider = ui.add(slider);
                // The field: applied on Enter or when it loses focus; dragging it is live.
                let shown = format_number(*x);
                let current = *x;
                let speed = if rail.log {
                    0.004 * current.abs().max(rail.lo)
                } else {
                    rail.step.unwrap_or((rail.hi - rail.lo) / 400.0)
                };
                let field = ui.add(
                    DragValue::new(x)
                        .speed(speed)
                        .update_while_editing(false)
                        .min_size(Vec2::new(FIELD_WIDTH, 0.0))
                        .clip_text(true)
                        .custom_formatter(|v, _| {
                            if kind == Kind::Real {
                                format_number(v)
                            } else {
                                format!("{}", v.round())
                            }
                        })
                        .custom_parser(|text| {
                            // Unchanged text keeps the value exactly (the field shows six
                            // significant digits).
                            if text.trim() == shown {
                                return Some(current);
                            }
                            match parse_number(text, kind) {
                                Ok(v) => Some(v),
                                Err(why) => {
                                    *refused.borrow_mut() = Some(format!(
                                        "{label}: “{}” {why}; it stays {shown}",
                                        text.trim()
                                    ));
                                    None
                                }
                            }
                        }),
                );
                let name = name
                    .clone()
                    .unwrap_or_else(|| ui.add(Label::new(label).wrap().selectable(false)));
                let slider = slider.labelled_by(name.id);
                let field = field.labelled_by(name.id);
                changed = slider.changed() || field.changed();
                dragging = slider.dragged() || field.dragged();
            });
        });
        if kind != Kind::Real {
            *x = x.round();
        }
        self.out.changed |= changed && *x != before;
        self.out.dragging |= dragging;
        if let Some(r) = refused.into_inner() {
            self.out.refused = Some(r);
        }
        changed && *x != before
    }

    fn f64(&mut self, label: &str, v: &mut f64, rail: Rail) {
        self.number_row(label, v, rail, Kind::Real);
    }

    fn u32(&mut self, label: &str, v: &mut u32, rail: Rail) {
        let mut x = *v as f64;
        if self.number_row(label, &mut x, rail, Kind::Whole(0.0)) {
            *v = x.clamp(0.0, u32::MAX as f64) as u32;
        }
    }

    fn i32(&mut self, label: &str, v: &mut i32, rail: Rail) {
        let mut x = *v as f64;
        if self.number_row(label, &mut x, rail, Kind::Whole(i32::MIN as f64)) {
            *v = x.clamp(i32::MIN as f64, i32::MAX as f64) as i32;
        }
    }

    /// A parameter whose absence means its default.
    fn opt_f64(&mut self, label: &str, v: &mut Option<f64>, default: f64, rail: Rail) {
        let mut x = v.unwrap_or(default);
        if self.number_row(label, &mut x, rail, Kind::Real) {
            *v = Some(x);
        }
    }

    fn bool(&mut self, label: &str, v: &mut bool) {
        let r = self.ui.checkbox(v, label);
        self.note(&r);
    }

    fn seed(&mut self, label: &str, v: &mut u32) {
        let r = self
            .ui
            .push_id(label, |ui| {
                ui.add(
                    egui::DragValue::new(v)
                        .update_while_editing(false)
                        .prefix(format!("{label}: ")),
                )
            })
            .inner;
        self.note(&r);
    }

    fn choice<T: PartialEq + Copy>(&mut self, label: &str, v: &mut T, options: &[(T, &str)]) {
        let current = options
            .iter()
            .find(|(o, _)| o == v)
            .map_or("?", |(_, n)| *n);
        let mut changed = false;
        self.ui.horizontal(|ui| {
            let width = (0.6 * ui.available_width()).clamp(80.0, 320.0);
            let combo = ComboBox::from_id_salt(label)
                .width(width)
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for (o, name) in options {
                        changed |= ui.selectable_value(v, *o, *name).changed();
                    }
                });
            let name = ui.add(Label::new(label).wrap().selectable(false));
            combo.response.labelled_by(name.id);
        });
        self.out.changed |= changed;
    }

    fn text(&mut self, label: &str, v: &mut String) {
        let r = self
            .ui
            .horizontal(|ui| {
                ui.add(Label::new(label).wrap().selectable(false));
                ui.text_edit_singleline(v)
            })
            .inner;
        // Text takes effect when the field loses focus or Enter is pressed, not on
        // every keystroke (a half-typed path or expression is not worth a render).
        self.out.changed |= r.lost_focus();
    }

    fn hint(&mut self, text: &str) {
        self.ui
            .add(Label::new(RichText::new(text).weak().small()).wrap());
    }

    fn section(&mut self, title: &str, open: bool, body: impl FnOnce(&mut Panel<'_>)) {
        let mut out = std::mem::take(&mut self.out);
        egui::CollapsingHeader::new(title)
            .default_open(open)
            .show(self.ui, |ui| {
                let mut p = Panel {
                    ui,
                    out: std::mem::take(&mut out),
                };
                body(&mut p);
                out = p.out;
            });
        self.out = out;
    }
}

const SPACETIMES: [(SpacetimeKind, &str); 7] = [
    (SpacetimeKind::Flat, "flat"),
    (SpacetimeKind::Schwarzschild, "Schwarzschild"),
    (SpacetimeKind::Kerr, "Kerr"),
    (SpacetimeKind::ReissnerNordstrom, "Reissner–Nordström"),
    (SpacetimeKind::KerrNewman, "Kerr–Newman"),
    (SpacetimeKind::EllisWormhole, "Ellis wormhole"),
    (SpacetimeKind::Custom, "custom metric"),
];

/// Switching kind: the parameters the new kind does not use are removed (the scene
/// rejects them), the ones it uses keep their values or take their defaults.
pub fn set_spacetime_kind(scene: &mut Scene, kind: SpacetimeKind) {
    let st = &mut scene.spacetime;
    let old = std::mem::take(st);
    st.kind = kind;
    let mut probe = Scene::default();
    probe.spacetime.kind = kind;
    let defaults = probe.resolved().spacetime;
    st.mass = defaults.mass.map(|d| old.mass.unwrap_or(d));
    st.spin = defaults.spin.map(|d| old.spin.unwrap_or(d));
    st.charge = defaults.charge.map(|d| old.charge.unwrap_or(d));
    st.throat = defaults.throat.map(|d| old.throat.unwrap_or(d));
    if kind == SpacetimeKind::Custom {
        // Keep a metric typed earlier; without one the scene says what is missing.
        st.custom = old.custom;
        st.mass = old.mass;
        st.spin = old.spin;
        st.charge = old.charge;
        st.throat = old.throat;
    }
}

/// Switching the disk's model: to thin, the volume-only keys go back to their defaults
/// (the thin disk refuses others) and are kept in the window's memory; back to volume,
/// they come back, so a round trip loses nothing.
fn switch_disk_model(ui: &mut Ui, d: &mut scene::DiskSection, from: DiskModel) {
    let id = egui::Id::unique("gargantua-volume-disk-keys");
    if from == DiskModel::Volume {
        ui.data_mut(|m| m.insert_temp(id, d.clone()));
        d.reset_volume_only();
    } else if let Some(kept) = ui.data_mut(|m| m.get_temp::<scene::DiskSection>(id)) {
        d.take_volume_only(&kept);
    }
}

/// The unit of lengths and times in labels: M where the spacetime has a mass, else the
/// scene's length unit (flat space, the wormhole, a custom metric without `mass`).
fn length_unit(scene: &Scene) -> &'static str {
    let st = &scene.spacetime;
    let massive = matches!(
        st.kind,
        SpacetimeKind::Schwarzschild
            | SpacetimeKind::Kerr
            | SpacetimeKind::ReissnerNordstrom
            | SpacetimeKind::KerrNewman
    ) || (st.kind == SpacetimeKind::Custom && st.mass.is_some());
    if massive {
        "M"
    } else {
        "length unit"
    }
}

/// The axis inclinations are measured from: the spin axis where there is a spin, else z.
fn axis(scene: &Scene) -> &'static str {
    let st = &scene.spacetime;
    if matches!(st.kind, SpacetimeKind::Kerr | SpacetimeKind::KerrNewman) || st.spin.is_some() {
        "spin axis"
    } else {
        "z axis"
    }
}

/// Draws the panel for `scene` and applies the user's edits to it.
pub fn scene_panel(ui: &mut Ui, scene: &mut Scene) -> PanelResponse {
    let mut p = Panel {
        ui,
        out: PanelResponse::default(),
    };
    let m = length_unit(scene);
    let axis = axis(scene);

    p.section("Spacetime", true, |p| {
        let mut kind = scene.spacetime.kind;
        p.choice("kind", &mut kind, &SPACETIMES);
        if kind != scene.spacetime.kind {
            set_spacetime_kind(scene, kind);
        }
        let st = &mut scene.spacetime;
        if st.mass.is_some()
            || matches!(
                kind,
                SpacetimeKind::Schwarzschild
                    | SpacetimeKind::Kerr
                    | SpacetimeKind::ReissnerNordstrom
                    | SpacetimeKind::KerrNewman
            )
        {
            p.opt_f64("mass M", &mut st.mass, 1.0, lin(-2.0, 2.0, 0.01));
        }
        if st.spin.is_some() || matches!(kind, SpacetimeKind::Kerr | SpacetimeKind::KerrNewman) {
            // The slider covers 0 ≤ a ≤ M in steps of 0.001 M; retrograde (a < 0) and
            // over-spun (|a| > M, a naked singularity) values are typed.
            p.opt_f64(
                "spin a (M; |a| > M naked)",
                &mut st.spin,
                0.9,
                lin(0.0, 1.0, 0.001),
            );
        }
        if st.charge.is_some()
            || matches!(
                kind,
                SpacetimeKind::ReissnerNordstrom | SpacetimeKind::KerrNewman
            )
        {
            p.opt_f64("charge Q (M)", &mut st.charge, 0.5, lin(0.0, 1.0, 0.001));
        }
        if st.throat.is_some() || kind == SpacetimeKind::EllisWormhole {
            p.opt_f64(
                "throat b₀ (length unit)",
                &mut st.throat,
                1.0,
                log(0.1, 10.0),
            );
        }
        if let Some(c) = &mut st.custom {
            let mut coords = c.coordinates;
            p.choice(
                "coordinates",
                &mut coords,
                &[
                    (Coordinates::Spherical, "spherical (t, r, θ, φ)"),
                    (Coordinates::Cartesian, "cartesian (t, x, y, z)"),
                ],
            );
            c.coordinates = coords;
            p.ui.label("metric components g_μν (expressions):");
            for (key, expr) in c.metric.iter_mut() {
                p.text(key, expr);
            }
            for (key, v) in c.parameters.iter_mut() {
                p.f64(key, v, lin(-10.0, 10.0, 0.01));
            }
        }
        p.hint("sliders cover the usual values; type any other into the field (Enter applies it)");
    });

    p.section("Camera", true, |p| {
        let c = &mut scene.camera;
        p.f64(&format!("distance ({m})"), &mut c.distance, log(2.0, 1e4));
        p.f64(
            &format!("inclination (° from {axis})"),
            &mut c.inclination,
            lin(0.0, 180.0, 0.1),
        );
        p.f64("azimuth (°)", &mut c.azimuth, lin(-180.0, 180.0, 0.1));
        p.f64("field of view (° vertical)", &mut c.fov, log(1.0, 179.0));
        p.f64("roll (°)", &mut c.roll, lin(-180.0, 180.0, 0.1));
        // Unset, the camera looks along its inward radial direction (Bardeen's α = β = 0
        // at the centre); ticking the box aims it at a point, starting from the origin.
        let mut aimed = c.target.is_some();
        p.bool("look at a point (else: inward radial)", &mut aimed);
        match (aimed, c.target.is_some()) {
            (true, false) => c.target = Some([0.0; 3]),
            (false, true) => c.target = None,
            _ => {}
        }
        if let Some([x, y, z]) = &mut c.target {
            p.f64(&format!("target x ({m})"), x, lin(-30.0, 30.0, 0.01));
            p.f64(&format!("target y ({m})"), y, lin(-30.0, 30.0, 0.01));
            p.f64(&format!("target z ({m})"), z, lin(-30.0, 30.0, 0.01));
        }
    });

    p.section("Disk", true, |p| {
        let d = &mut scene.disk;
        p.bool("disk enabled", &mut d.enabled);
        let model_before = d.model;
        p.choice(
            "model",
            &mut d.model,
            &[
                (DiskModel::Volume, "volume (emitting gas)"),
                (DiskModel::Thin, "thin (opaque plane)"),
            ],
        );
        if d.model != model_before {
            switch_disk_model(p.ui, d, model_before);
        }
        let volume = d.model == DiskModel::Volume;
        let mut at_isco = matches!(d.inner, InnerEdge::Named(_));
        let before = at_isco;
        p.bool("inner edge at the ISCO", &mut at_isco);
        if at_isco != before {
            d.inner = if at_isco {
                InnerEdge::Named("isco".into())
            } else {
                InnerEdge::Radius(6.0)
            };
        }
        if let InnerEdge::Radius(r) = &mut d.inner {
            p.f64(&format!("inner edge ({m})"), r, log(0.5, 50.0));
        }
        p.f64(&format!("outer edge ({m})"), &mut d.outer, log(2.0, 200.0));
        // The gas's own keys (scene::VOLUME_ONLY_DISK_KEYS): the thin disk refuses them.
        if volume {
            p.f64(
                &format!("inner fall-off ({m})"),
                &mut d.inner_falloff,
                lin(0.0, 10.0, 0.01),
            );
            p.f64(
                &format!("outer fall-off ({m})"),
                &mut d.outer_falloff,
                lin(0.0, 50.0, 0.1),
            );
            p.f64("thickness H/r", &mut d.thickness, log(0.001, 1.0));
            p.f64(
                "flare (H ~ r^(1+flare))",
                &mut d.flare,
                lin(-1.0, 2.0, 0.01),
            );
            p.f64("density power", &mut d.density_power, lin(-5.0, 5.0, 0.01));
            p.f64("opacity (mid-plane τ)", &mut d.opacity, log(0.01, 1e4));
        }
        p.f64("temperature (K)", &mut d.temperature, log(1000.0, 1e5));
        p.choice(
            "temperature profile",
            &mut d.temperature_profile,
            &[
                (TemperatureProfile::NovikovThorne, "Novikov–Thorne"),
                (TemperatureProfile::ShakuraSunyaev, "Shakura–Sunyaev"),
                (TemperatureProfile::Uniform, "uniform"),
            ],
        );
        p.f64("brightness", &mut d.brightness, log(0.01, 1000.0));
        p.bool("prograde (orbits with the spin)", &mut d.prograde);
        if !volume {
            return;
        }
        p.bool("rotate (Keplerian Ω(r))", &mut d.rotate);
        p.f64(
            &format!("cross-fade rate (1/{m})"),
            &mut d.crossfade_rate,
            log(0.001, 1.0),
        );
        p.choice(
            "cross-fade blend",
            &mut d.crossfade_blend,
            &[
                (CrossfadeBlend::EqualPower, "equal power (steady contrast)"),
                (
                    CrossfadeBlend::Linear,
                    "linear (the seed's; contrast pulses)",
                ),
            ],
        );
        p.section("Turbulence (noise)", false, |p| {
            let n = &mut scene.disk.noise;
            p.bool("noise enabled", &mut n.enabled);
            p.u32("octaves", &mut n.octaves, lin(1.0, 12.0, 1.0));
            p.f64(
                "radial scale (cells per e-fold)",
                &mut n.scale_r,
                log(0.1, 50.0),
            );
            p.u32("cells around", &mut n.cells_phi, log(1.0, 4096.0));
            p.f64(
                "vertical scale (cells per H)",
                &mut n.scale_z,
                log(0.1, 20.0),
            );
            p.f64("contrast", &mut n.contrast, lin(0.0, 10.0, 0.01));
            p.choice(
                "lacunarity",
                &mut n.lacunarity,
                &[(2.0, "2"), (3.0, "3"), (4.0, "4")],
            );
            p.f64("gain", &mut n.gain, lin(0.0, 1.0, 0.01));
            p.seed("noise seed", &mut n.seed);
        });
    });

    p.section("Hydrogen orbital", false, |p| {
        let o = &mut scene.orbital;
        p.bool("orbital enabled", &mut o.enabled);
        p.u32("n", &mut o.n, lin(1.0, 12.0, 1.0));
        p.u32("l", &mut o.l, lin(0.0, 11.0, 1.0));
        p.i32("m", &mut o.m, lin(-11.0, 11.0, 1.0));
        let mut complex = o.kind == "complex";
        p.bool("complex (not real) orbital", &mut complex);
        o.kind = if complex { "complex" } else { "real" }.into();
        p.f64(
            "Bohr radius (length unit)",
            &mut o.bohr_radius,
            log(0.1, 10.0),
        );
        p.f64(
            "orbital brightness",
            &mut o.brightness,
            lin(0.0, 10.0, 0.01),
        );
        p.f64("orbital opacity", &mut o.opacity, lin(0.0, 10.0, 0.01));
        p.f64(
            "orbital temperature (K)",
            &mut o.temperature,
            log(1000.0, 40000.0),
        );
    });

    p.section("Relativistic effects", true, |p| {
        let e = &mut scene.effects;
        p.bool("beaming (brightness of T × g)", &mut e.beaming);
        p.bool("colour shift (T × g)", &mut e.color_shift);
        p.choice(
            "shift law",
            &mut e.shift_law,
            &[
                (ShiftLaw::Spectral, "spectral (B_ν(gT), exact)"),
                (ShiftLaw::Bolometric, "bolometric (colour of gT, × g⁴)"),
            ],
        );
        p.bool("gravitational redshift", &mut e.gravitational_redshift);
        p.bool(
            "light-travel time (the far side seen earlier)",
            &mut e.light_travel_time,
        );
    });

    p.section("Sky", false, |p| {
        sky_layer(p, "sky", &mut scene.sky.home);
        p.section("Second universe sky", false, |p| {
            sky_layer(p, "second sky", &mut scene.sky.second);
        });
    });

    p.section("Exposure, tone map, bloom", true, |p| {
        let post = &mut scene.post;
        p.choice(
            "channel",
            &mut post.channel,
            &[
                (Channel::Color, "colour"),
                (Channel::Bolometric, "bolometric (grey)"),
            ],
        );
        p.f64(
            "exposure (stops)",
            &mut post.exposure,
            lin(-20.0, 20.0, 0.05),
        );
        p.choice(
            "tone map",
            &mut post.tone_map,
            &[
                (ToneMapKind::Aces, "ACES"),
                (ToneMapKind::Reinhard, "Reinhard"),
                (ToneMapKind::None, "none (clip)"),
            ],
        );
        let b = &mut post.bloom;
        p.bool("bloom", &mut b.enabled);
        p.f64(
            "bloom threshold (linear)",
            &mut b.threshold,
            log(0.01, 100.0),
        );
        p.f64("bloom knee", &mut b.knee, lin(0.0, 16.0, 0.1));
        p.f64(
            "bloom radius (× height)",
            &mut b.radius,
            lin(0.0, 0.1, 0.001),
        );
        p.u32("bloom passes", &mut b.passes, lin(0.0, 8.0, 1.0));
        p.f64("bloom strength", &mut b.strength, lin(0.0, 5.0, 0.01));
    });

    p.section("Time", true, |p| {
        p.f64(
            &format!("time t ({m})"),
            &mut scene.time.t,
            lin(0.0, 1000.0, 0.1),
        );
    });

    p.section("Picture and integrator", false, |p| {
        let im = &mut scene.image;
        p.u32("width (pixels)", &mut im.width, log(16.0, 7680.0));
        p.u32("height (pixels)", &mut im.height, log(16.0, 4320.0));
        p.u32("samples per pixel", &mut im.spp, log(1.0, 64.0));
        p.f64("picture tolerance", &mut im.tolerance, log(1e-12, 1e-4));
        let it = &mut scene.integrator;
        p.f64("ray tolerance (trace)", &mut it.tolerance, log(1e-14, 1e-3));
        let mut steps = it.max_steps as f64;
        let before = steps;
        p.number_row(
            "max steps per ray",
            &mut steps,
            log(10.0, 1e8),
            Kind::Whole(0.0),
        );
        if steps != before {
            it.max_steps = steps.clamp(0.0, u64::MAX as f64) as u64;
        }
        let mut auto = it.escape_radius.is_none();
        p.bool("automatic escape radius", &mut auto);
        if auto {
            it.escape_radius = None;
        } else {
            let mut r = it.escape_radius.unwrap_or(1e4);
            p.f64(&format!("escape radius ({m})"), &mut r, log(10.0, 1e6));
            it.escape_radius = Some(r);
        }
    });
    p.out
}

fn sky_layer(p: &mut Panel<'_>, name: &str, s: &mut SkyLayer) {
    let kind_before = s.kind;
    p.choice(
        &format!("{name} kind"),
        &mut s.kind,
        &[
            (SkyKind::Black, "black"),
            (SkyKind::Stars, "stars"),
            (SkyKind::Uniform, "uniform white"),
            (SkyKind::Image, "image (equirectangular)"),
        ],
    );
    p.f64(
        &format!("{name} brightness"),
        &mut s.brightness,
        log(0.01, 1000.0),
    );
    p.f64(
        &format!("{name} stars per deg²"),
        &mut s.star_density,
        log(0.01, 100.0),
    );
    p.f64(
        &format!("{name} star size (°)"),
        &mut s.star_size,
        log(0.001, 1.0),
    );
    p.seed(&format!("{name} seed"), &mut s.seed);
    // Only kind = "image" reads (and allows) a file: switching away keeps it in the
    // window's memory, switching back brings it back.
    let id = egui::Id::unique(("gargantua-sky-image", name));
    if kind_before == SkyKind::Image && s.kind != SkyKind::Image {
        if let Some(path) = s.image.take() {
            p.ui.data_mut(|m| m.insert_temp(id, path));
        }
    } else if s.kind == SkyKind::Image && s.image.is_none() {
        s.image = p.ui.data_mut(|m| m.get_temp::<String>(id));
    }
    if s.kind == SkyKind::Image {
        let mut path = s.image.clone().unwrap_or_default();
        p.text(&format!("{name} image file"), &mut path);
        s.image = (!path.trim().is_empty()).then(|| path.trim().to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_as_shown() {
        for (v, text) in [
            (6000.0, "6000"),
            (0.9, "0.9"),
            (0.301_000_000_000_000_05, "0.301"),
            (1e-6, "1e-6"),
            (5e-10, "5e-10"),
            (200_000.0, "200000"),
            (1e8, "1e8"),
            (-1.5, "-1.5"),
            (0.0, "0"),
            (123.456_789, "123.457"),
        ] {
            assert_eq!(format_number(v), text);
            let back = parse_number(text, Kind::Real).unwrap();
            assert!((back - v).abs() <= 5e-6 * v.abs(), "{text}");
        }
        assert_eq!(parse_number(" −2 ", Kind::Real), Ok(-2.0));
        assert_eq!(parse_number("3 000", Kind::Real), Ok(3000.0));
        assert!(parse_number("abc", Kind::Real)
            .unwrap_err()
            .contains("not a number"));
        assert!(parse_number("inf", Kind::Real).is_err());
        assert!(parse_number("", Kind::Real).is_err());
        assert!(parse_number("2.5", Kind::Whole(0.0)).is_err());
        assert!(parse_number("-1", Kind::Whole(0.0)).is_err());
        assert_eq!(parse_number("12", Kind::Whole(0.0)), Ok(12.0));
    }
}
