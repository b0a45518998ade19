//! Reference values from `shared/reference/physics-values.md` (section Colour) and
//! physical sanity checks of the blackbody pipeline.

use color::blackbody::{blackbody_radiance_rgb, luminance};
use color::cie1931::CIE_1931_2DEG;
use color::planck::{total_radiance, BOLTZMANN_K, SPEED_OF_LIGHT_C};
use color::srgb::{self, clip_to_gamut};
use color::*;

const PLANCKIAN: [(f64, f64, f64); 3] = [
    (3000.0, 0.4369, 0.4041),
    (6500.0, 0.3135, 0.3236),
    (10000.0, 0.2806, 0.2883),
];

fn log_temperatures(t0: f64, t1: f64, factor: f64) -> impl Iterator<Item = f64> {
    std::iter::successors(Some(t0), move |t| Some(t * factor)).take_while(move |&t| t <= t1)
}

#[test]
fn planck_reference_value() {
    let b = planck_radiance(500e-9, 5778.0);
    assert!((b - 2.637567e13).abs() < 0.5e6 * 10.0, "B = {b:e}"); // 7 significant digits
}

#[test]
fn planckian_chromaticity_1nm_and_5nm_tables() {
    for (t, x, y) in PLANCKIAN {
        for obs in [Observer::Cie1931, Observer::Cie1931FiveNm] {
            let xy = xyz_to_xy(blackbody_xyz_with(t, obs));
            assert!(
                (xy[0] - x).abs() < 5e-4 && (xy[1] - y).abs() < 5e-4,
                "{t} K {obs:?}: {xy:?} vs ({x}, {y})"
            );
        }
    }
}

/// The Planckian locus in the cubic-spline approximation of Kim et al. 2002 (US patent
/// 7 024 034; also Kang et al., J. Korean Phys. Soc. 41, 865), valid 1667–25 000 K and
/// derived independently of any matching-function table the crate holds.
fn planckian_locus_kim(t: f64) -> [f64; 2] {
    let (t1, t2, t3) = (1e3 / t, 1e6 / (t * t), 1e9 / (t * t * t));
    let x = if t <= 4000.0 {
        -0.266_123_9 * t3 - 0.234_358_9 * t2 + 0.877_695_6 * t1 + 0.179_910
    } else {
        -3.025_846_9 * t3 + 2.107_037_9 * t2 + 0.222_634_7 * t1 + 0.240_390
    };
    let y = if t <= 2222.0 {
        -1.106_381_4 * x.powi(3) - 1.348_110_20 * x * x + 2.185_558_32 * x - 0.202_196_83
    } else if t <= 4000.0 {
        -0.954_947_6 * x.powi(3) - 1.374_185_93 * x * x + 2.091_370_15 * x - 0.167_488_67
    } else {
        3.081_758_0 * x.powi(3) - 5.873_386_70 * x * x + 3.751_129_97 * x - 0.370_014_83
    };
    [x, y]
}

#[test]
fn chromaticity_follows_the_planckian_locus() {
    // The fit's own accuracy is a few 10⁻⁴ against the CIE locus over its range.
    let mut worst: f64 = 0.0;
    for t in log_temperatures(1700.0, 25_000.0, 1.05) {
        let xy = blackbody_chromaticity(t);
        let fit = planckian_locus_kim(t);
        let d = (xy[0] - fit[0]).abs().max((xy[1] - fit[1]).abs());
        worst = worst.max(d);
        assert!(d < 1.5e-3, "{t} K: {xy:?} vs the Kim et al. locus {fit:?}");
    }
    println!("chromaticity vs Kim et al. 2002 Planckian locus, 1700–25 000 K: worst {worst:.1e}");
}

#[test]
fn wss_fit_max_abs_difference_per_function() {
    let mut max = [0.0f64; 3];
    for row in CIE_1931_2DEG.iter() {
        let f = cmf_wss(row[0]);
        for k in 0..3 {
            max[k] = max[k].max((f[k] - row[k + 1]).abs());
        }
    }
    println!("WSS 2013 multi-lobe vs CIE 1931 table, max |Δ| (x̄, ȳ, z̄) = {max:.4?}");
    // Measured: 0.0148 (x̄, at 631 nm), 0.0076 (ȳ, 528 nm), 0.0238 (z̄, 425 nm).
    assert!(
        max[0] < 0.016 && max[1] < 0.008 && max[2] < 0.025,
        "{max:?}"
    );
}

#[test]
fn wss_planckian_chromaticity_close_to_table() {
    let mut worst: f64 = 0.0;
    for t in log_temperatures(3000.0, 1e6, 1.01) {
        let a = xyz_to_xy(blackbody_xyz(t));
        let b = xyz_to_xy(blackbody_xyz_with(t, Observer::Wyman2013));
        let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
        worst = worst.max(d);
        // Measured: |Δx| = 1.03e-3 at 3000 K, < 1e-3 from ≈ 3030 K up, ≤ 2e-4 above 6000 K.
        let tol = if t >= 3050.0 { 1e-3 } else { 1.05e-3 };
        assert!(d < tol, "{t} K: table {a:?}, WSS {b:?}");
        if t >= 6000.0 {
            assert!(d < 2e-4, "{t} K: table {a:?}, WSS {b:?}");
        }
    }
    println!("WSS Planckian chromaticity, worst max(|Δx|,|Δy|) for T ≥ 3000 K: {worst:.2e}");
    // And against the reference numbers themselves.
    for (t, x, y) in PLANCKIAN {
        let xy = xyz_to_xy(blackbody_xyz_with(t, Observer::Wyman2013));
        assert!(
            (xy[0] - x).abs() < 1.1e-3 && (xy[1] - y).abs() < 1.1e-3,
            "{t}: {xy:?}"
        );
    }
}

#[test]
fn blackbody_luminance_physics() {
    // ȳ ≤ 1, so Y ≤ ∫ B_λ dλ = σT⁴/π.
    for t in log_temperatures(500.0, 1e6, 1.1) {
        let y = luminance(t);
        assert!(y > 0.0 && y < total_radiance(t), "{t}");
    }
    // Luminous efficacy of blackbody radiation, 683 Y / (σT⁴/π), peaks at ≈ 95 lm/W
    // near 6600 K.
    let eff = |t: f64| LUMINOUS_EFFICACY_KM * luminance(t) / total_radiance(t);
    let (tp, ep) = (3000..12000)
        .step_by(10)
        .map(|t| (t as f64, eff(t as f64)))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    assert!(
        (6400.0..6900.0).contains(&tp) && (94.0..97.0).contains(&ep),
        "{tp} K {ep} lm/W"
    );
    // Rayleigh–Jeans: Y(T) → T · 2ck ∫ ȳ/λ⁴ dλ.
    let rj: f64 = CIE_1931_2DEG
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let l = r[0] * 1e-9;
            let w = if i == 0 || i == CIE_1931_2DEG.len() - 1 {
                0.5e-9
            } else {
                1e-9
            };
            2.0 * SPEED_OF_LIGHT_C * BOLTZMANN_K * r[2] / l.powi(4) * w
        })
        .sum();
    assert!((luminance(1e8) / 1e8 / rj - 1.0).abs() < 5e-4);
    // The Sun as a 5778 K blackbody: ≈ 1.85e9 cd m⁻² (measured solar disc ≈ 1.6e9).
    let sun = LUMINOUS_EFFICACY_KM * luminance(5778.0);
    assert!((1.7e9..2.0e9).contains(&sun), "{sun:e}");
}

#[test]
fn blackbody_gamut() {
    // Outside sRGB (blue < 0) below ≈ 1901 K, green < 0 too below ≈ 964 K; inside
    // from there up to T → ∞ (red never goes negative).
    for t in log_temperatures(500.0, 1e7, 1.002) {
        let c = blackbody_rgb_unit(t);
        assert_eq!(c[2] < 0.0, t < 1901.3, "{t} K: {c:?}");
        assert_eq!(c[1] < 0.0, t < 963.9, "{t} K: {c:?}");
        assert!(c[0] > 0.0);
        // Y = 1 exactly with the matrix's Y row; the Rec. 709 weights differ by < 1e-4.
        let y_exact = color::srgb::linear_srgb_to_xyz(c)[1];
        assert!((y_exact - 1.0).abs() < 1e-12, "{t} K: {c:?}");
        let l1: f64 = c.iter().map(|v| v.abs()).sum();
        assert!((srgb::luminance(c) - 1.0).abs() < 1e-4 * l1, "{t} K: {c:?}");
        let k = clip_to_gamut(c);
        assert!(k.iter().all(|&v| v >= 0.0));
        assert!((srgb::luminance(k) - srgb::luminance(c)).abs() < 1e-12);
    }
    // 6500 K is close to the D65 white.
    let w = blackbody_rgb_unit(6500.0);
    assert!(w.iter().all(|&v| (v - 1.0).abs() < 0.05), "{w:?}");
}

#[test]
fn table_matches_exact_and_interpolates() {
    let tb = BlackbodyTable::shared();
    assert_eq!(tb.len(), 2048);
    assert_eq!((tb.t_min(), tb.t_max()), (100.0, 1_000_000.0));
    let mut worst_c: f64 = 0.0;
    // Worst luminance error below and above 500 K (the cold end curves most in ln T).
    let mut worst_y_cold: f64 = 0.0;
    let mut worst_y: f64 = 0.0;
    for i in 0..tb.len() {
        let t = tb.temperature(i);
        let ex = blackbody_rgb_unit(t);
        let lk = tb.lookup(t);
        for k in 0..3 {
            assert!(
                (lk[k] as f64 - ex[k]).abs() <= 1e-6 * ex[k].abs().max(1.0),
                "{t}"
            );
        }
        if i + 1 < tb.len() {
            let tm = (t * tb.temperature(i + 1)).sqrt();
            let ex = blackbody_rgb_unit(tm);
            let lk = tb.lookup(tm);
            let scale = ex.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for k in 0..3 {
                worst_c = worst_c.max((lk[k] as f64 - ex[k]).abs() / scale);
            }
            let ey = (tb.luminance_interp(tm) / luminance(tm) - 1.0).abs();
            if tm < 500.0 {
                worst_y_cold = worst_y_cold.max(ey);
            } else {
                worst_y = worst_y.max(ey);
            }
        }
    }
    println!(
        "table mid-texel errors: colour {worst_c:.2e} (rel. to max channel), luminance \
         {worst_y:.2e} (≥ 500 K), {worst_y_cold:.2e} (100–500 K)"
    );
    assert!(worst_c < 1e-5, "{worst_c}");
    assert!(worst_y < 1.5e-4, "{worst_y}");
    assert!(worst_y_cold < 1e-3, "{worst_y_cold}");
    // Hot end is much better than the cold end for the log–log luminance.
    let t = 80_000.0;
    assert!((tb.luminance_interp(t) / luminance(t) - 1.0).abs() < 2e-6);
}

#[test]
fn table_clamps_and_raw_access() {
    let tb = BlackbodyTable::shared();
    let lo = tb.lookup(tb.t_min());
    let hi = tb.lookup(tb.t_max());
    for t in [0.0, -5.0, 50.0, f64::NAN, f64::NEG_INFINITY] {
        assert_eq!(tb.lookup(t), lo, "{t}");
    }
    for t in [2e6, 1e9, f64::INFINITY] {
        assert_eq!(tb.lookup(t), hi, "{t}");
    }
    assert_eq!(tb.index_coord(tb.t_max()), (tb.len() - 1) as f64);
    assert!((tb.gpu_u(tb.t_min()) - 0.5 / 2048.0).abs() < 1e-9);
    assert!((tb.gpu_u(tb.t_max()) - 2047.5 / 2048.0).abs() < 1e-7);
    // Raw data: 4 floats per texel, [r, g, b, ln Y].
    let raw = tb.as_f32_slice();
    assert_eq!(raw.len(), 4 * tb.len());
    assert_eq!(&raw[4..8], &tb.texels()[1]);
    assert!((raw[3] as f64 - luminance(tb.t_min()).ln()).abs() < 1e-5);
    let bytes = tb.to_le_bytes();
    assert_eq!(bytes.len(), 16 * tb.len());
    assert_eq!(
        f32::from_le_bytes(bytes[20..24].try_into().unwrap()),
        raw[5]
    );
    // radiance_rgb = unit colour × exact luminance.
    for t in [800.0, 3000.0, 6500.0, 40_000.0] {
        let a = tb.radiance_rgb(t);
        let b = blackbody_radiance_rgb(t);
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 1e-5 * b.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        }
        // Y(T) against ∫ B_λ ȳ dλ from the definition (own Planck, Simpson on 5 nm rows).
        let y = shifted_luminance_from_definition(t, 1.0);
        assert!(
            (tb.luminance(t) / y - 1.0).abs() < 1e-3,
            "{t} K: {} vs {y}",
            tb.luminance(t)
        );
    }
    // A custom table.
    let small = BlackbodyTable::new(1000.0, 10_000.0, 2);
    assert_eq!(small.len(), 2);
    assert_eq!(small.temperature(1), 10_000.0);
}

#[test]
#[should_panic]
fn table_rejects_bad_range() {
    let _ = BlackbodyTable::new(1000.0, 500.0, 16);
}

#[test]
fn srgb_reference_values_and_pipeline() {
    assert!((srgb::encode(0.5) - 0.735357).abs() < 5e-7);
    assert!((srgb::encode(0.18) - 0.461356).abs() < 5e-7);
    // Full chain on a 6500 K blackbody: radiance → exposure → tone map → encode.
    let rgb = blackbody_radiance_rgb(6500.0);
    let exposure = 0.18 / luminance(6500.0);
    let out = ToneMap::Aces.apply(rgb, exposure);
    let px = srgb::to_srgb8(out);
    assert!(px.iter().all(|&c| (125..=150).contains(&c)), "{px:?}");
}

/// ȳ-weighted radiance of the spectrum a camera receives from a blackbody at `t` seen
/// with shift g, computed from the definition and independently of the crate's Planck
/// code: I_ν,obs(ν) = g³ B_ν(ν/g; T) (I_ν/ν³ invariant), converted per unit wavelength
/// (I_λ = I_ν c/λ²) and integrated against ȳ on the 5 nm rows of the CIE table with
/// Simpson's rule.
fn shifted_luminance_from_definition(t: f64, g: f64) -> f64 {
    const H: f64 = 6.626_070_15e-34;
    const C: f64 = 299_792_458.0;
    const K: f64 = 1.380_649e-23;
    let b_nu = |nu: f64| 2.0 * H * nu.powi(3) / (C * C) / ((H * nu / (K * t)).exp() - 1.0);
    let rows: Vec<&[f64; 4]> = CIE_1931_2DEG.iter().step_by(5).collect();
    let dl = 5e-9;
    let n = rows.len() - 1; // 94 intervals: even, as Simpson's rule needs
    assert_eq!(n % 2, 0);
    let mut sum = 0.0;
    for (i, row) in rows.iter().enumerate() {
        let lambda = row[0] * 1e-9;
        let nu = C / lambda;
        let i_lambda = g.powi(3) * b_nu(nu / g) * C / (lambda * lambda);
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += w * i_lambda * row[2];
    }
    sum * dl / 3.0
}

#[test]
fn a_shifted_blackbody_is_the_blackbody_at_gt_in_visible_light() {
    // The table's luminance ratio Y(gT)/Y(T) against the shifted spectrum integrated from
    // its definition, and the figures of the "exact light" issue: the two sides of a
    // 6500 K disk at g = 1.289 and 0.578 differ by 46.1 in luminance (24.6 = their g⁴
    // ratio is the bolometric law's answer), at 2500 K by about 12 700.
    let tb = BlackbodyTable::shared();
    for t in [2500.0, 6500.0, 13_500.0] {
        for g in [0.3, 0.578, 1.0, 1.289, 2.5] {
            let exact =
                shifted_luminance_from_definition(t, g) / shifted_luminance_from_definition(t, 1.0);
            let table = tb.luminance_ratio(g * t, t);
            assert!(
                (table / exact - 1.0).abs() < 2e-3,
                "T = {t} K, g = {g}: table {table:.6e}, definition {exact:.6e}"
            );
        }
    }
    let ratio = |t: f64| {
        shifted_luminance_from_definition(t, 1.289) / shifted_luminance_from_definition(t, 0.578)
    };
    // (The g were rounded to these digits: 46.1 and 24.6 there, 46.4 and 24.7 here.)
    eprintln!(
        "g = 1.289 vs 0.578: luminance ratio {:.2} at 6500 K, {:.0} at 2500 K; g⁴ ratio {:.2}",
        ratio(6500.0),
        ratio(2500.0),
        (1.289f64 / 0.578).powi(4)
    );
    assert!(
        (ratio(6500.0) / 46.1 - 1.0).abs() < 0.01,
        "{}",
        ratio(6500.0)
    );
    assert!(
        (ratio(2500.0) / 12_700.0 - 1.0).abs() < 0.03,
        "{}",
        ratio(2500.0)
    );
}
