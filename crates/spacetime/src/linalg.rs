//! Small fixed-size linear algebra on `[f64; 4]` and `[[f64; 4]; 4]`.
//!
//! Index convention: `Vec4[μ]` with μ = 0 for t and 1..=3 for x, y, z; `Mat4[μ][ν]`.
//! Hand-written because the integrator's inner loop needs nothing more and a dependency
//! would only add conversions.

/// A 4-vector or covector, components (t, x, y, z).
pub type Vec4 = [f64; 4];
/// A 4×4 matrix, row index first.
pub type Mat4 = [[f64; 4]; 4];

/// The Minkowski metric η = diag(−1, 1, 1, 1) (its own inverse).
pub const MINKOWSKI: Mat4 = [
    [-1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// `m · v`, e.g. raising an index: `v^μ = g^{μν} v_ν`.
pub fn mat_vec(m: &Mat4, v: &Vec4) -> Vec4 {
    let mut out = [0.0; 4];
    for (o, row) in out.iter_mut().zip(m) {
        *o = row[0] * v[0] + row[1] * v[1] + row[2] * v[2] + row[3] * v[3];
    }
    out
}

/// `a · b` for matrices.
pub fn mat_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

/// The bilinear form `u^μ m_μν v^ν`.
pub fn quad(m: &Mat4, u: &Vec4, v: &Vec4) -> f64 {
    let mv = mat_vec(m, v);
    dot(u, &mv)
}

/// Plain component sum `Σ a_μ b^μ` (a contraction, no metric).
pub fn dot(a: &Vec4, b: &Vec4) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Inverse of a 4×4 matrix by Gauss–Jordan elimination with partial pivoting.
/// Returns `None` when the matrix is singular to working precision.
pub fn invert(m: &Mat4) -> Option<Mat4> {
    let mut a = *m;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let scale = m.iter().flatten().fold(0.0_f64, |acc, v| acc.max(v.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    for col in 0..4 {
        let pivot = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[pivot][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let d = 1.0 / a[col][col];
        for k in 0..4 {
            a[col][k] *= d;
            inv[col][k] *= d;
        }
        for row in 0..4 {
            if row != col {
                let factor = a[row][col];
                if factor != 0.0 {
                    for k in 0..4 {
                        a[row][k] -= factor * a[col][k];
                        inv[row][k] -= factor * inv[col][k];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// Inverse by Gauss–Jordan elimination with partial pivoting (the first largest pivot of
/// each column), with no singularity test: a singular matrix yields non-finite entries
/// rather than `None`. For typed-in metrics, whose components can be huge beside small
/// ones near a coordinate singularity (g_rr = 1/(1 − 2M/r) at the horizon of a
/// Schwarzschild chart): [`invert`]'s relative pivot floor would refuse the inverse
/// there, where the horizon finder needs g^rr → 0.
pub fn invert_unguarded(m: &Mat4) -> Mat4 {
    let mut a = *m;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..4 {
        // Largest remaining pivot in this column, for stability.
        let mut piv = col;
        for row in col + 1..4 {
            if a[row][col].abs() > a[piv][col].abs() {
                piv = row;
            }
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col].recip();
        for k in 0..4 {
            a[col][k] *= d;
            inv[col][k] *= d;
        }
        for row in 0..4 {
            if row == col {
                continue;
            }
            let f = a[row][col];
            if f != 0.0 {
                for k in 0..4 {
                    a[row][k] -= f * a[col][k];
                    inv[row][k] -= f * inv[col][k];
                }
            }
        }
    }
    inv
}

/// Euclidean helpers on the spatial part (components 1..=3) of a 4-vector.
pub fn spatial(v: &Vec4) -> [f64; 3] {
    [v[1], v[2], v[3]]
}

/// Euclidean dot product of 3-vectors.
pub fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Euclidean norm of a 3-vector.
pub fn norm3(a: &[f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}

/// Cross product of 3-vectors.
pub fn cross3(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a` scaled to unit Euclidean length (returned unchanged if it is zero).
pub fn normalize3(a: &[f64; 3]) -> [f64; 3] {
    let n = norm3(a);
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        *a
    }
}

/// Angle in radians between two 3-vectors, accurate for small and near-π angles
/// (atan2 of |a×b| and a·b rather than acos of the cosine).
pub fn angle_between(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    norm3(&cross3(a, b)).atan2(dot3(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_boosted_metric_is_exact() {
        let m: Mat4 = [
            [-0.7, 0.2, 0.1, 0.05],
            [0.2, 1.3, 0.0, 0.1],
            [0.1, 0.0, 1.1, 0.2],
            [0.05, 0.1, 0.2, 1.7],
        ];
        let inv = invert(&m).expect("regular");
        let id = mat_mul(&m, &inv);
        for (i, row) in id.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((v - expected).abs() < 1e-14, "{i}{j}: {v}");
            }
        }
        assert!(invert(&[[0.0; 4]; 4]).is_none());
    }

    #[test]
    fn small_angles_are_accurate() {
        let a = [1.0, 0.0, 0.0];
        let b = [1.0, 1e-9, 0.0];
        assert!((angle_between(&a, &b) - 1e-9).abs() < 1e-22);
        assert!((angle_between(&a, &[-1.0, 0.0, 0.0]) - std::f64::consts::PI).abs() < 1e-15);
    }
}
