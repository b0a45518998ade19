//! Adaptive Gauss–Kronrod quadrature for the radial parts of φ, t and the affine
//! parameter in root cases 3 and 4 (no closed form there; see the module above).

const GK_X: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const GK_W: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const G_W: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// ∫_a^b f (three components at once), adaptive Gauss–Kronrod 7–15 to `tol` absolute
/// on each (QUADPACK's rule; Piessens et al. 1983).
pub fn gauss_kronrod(
    f: &impl Fn(f64) -> [f64; 3],
    a: f64,
    b: f64,
    tol: f64,
    depth: u32,
) -> [f64; 3] {
    let h = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut k = [0.0; 3];
    let mut g = [0.0; 3];
    for i in 0..8 {
        let pts: &[f64] = if i == 7 { &[0.0] } else { &[-1.0, 1.0] };
        for &sgn in pts {
            let v = f(mid + sgn * GK_X[i] * h);
            for j in 0..3 {
                k[j] += GK_W[i] * v[j];
                if i % 2 == 1 {
                    g[j] += G_W[i / 2] * v[j];
                }
            }
        }
    }
    let err = (0..3)
        .map(|j| ((k[j] - g[j]) * h).abs())
        .fold(0.0, f64::max);
    // Relative floor: below ~10⁻¹⁴ of the panel's value the difference is rounding.
    let size = (0..3).map(|j| (k[j] * h).abs()).fold(0.0, f64::max);
    if err <= tol.max(1e-14 * size) || depth == 0 || !err.is_finite() {
        return [k[0] * h, k[1] * h, k[2] * h];
    }
    let l = gauss_kronrod(f, a, mid, 0.5 * tol, depth - 1);
    let r = gauss_kronrod(f, mid, b, 0.5 * tol, depth - 1);
    [l[0] + r[0], l[1] + r[1], l[2] + r[2]]
}
