//! Seeded 3-D gradient ("Perlin") noise and its fractal sums, written so that a
//! WGSL compute shader can reproduce it operation for operation.
//!
//! The accretion disk's density is modulated by fractal noise. The CPU path
//! (this module) and a later GPU path must agree, so everything here is plain
//! arithmetic that WGSL has too: 32-bit integer hashing, `floor`, `+ - *`, no
//! lookup table larger than 256 bytes, nothing that only exists in `f64`.
//!
//! # Algorithm: Ken Perlin, "Improving Noise", SIGGRAPH 2002
//!
//! [`Perlin::noise3`] is Perlin's *Improved Noise* reference implementation:
//!
//! * the point's unit lattice cell is found with `floor`; the cell's corner
//!   integer indices are wrapped with `& 255`, which is well defined for negative
//!   coordinates in two's complement (so noise is continuous across 0);
//! * each of the 8 corners is hashed through the 256-entry permutation `P`:
//!   `P[(P[(P[x] + y) & 255] + z) & 255]` — the `& 255` replaces the 512-entry
//!   "doubled" table of the reference code and gives identical values;
//! * the hash's low 4 bits pick one of the 12 cube-edge gradients
//!   `(±1,±1,0), (±1,0,±1), (0,±1,±1)`, four of them repeated to make 16
//!   (`(1,1,0), (-1,1,0), (0,-1,1), (0,-1,-1)`), exactly as in Perlin's `grad`
//!   (evaluated from the table [`GRADIENTS`] instead of branches — same values);
//! * corner contributions `g · (p − corner)` are blended with the quintic fade
//!   `6t⁵ − 15t⁴ + 10t³`, whose first *and second* derivatives vanish at 0 and 1,
//!   so the noise is C² across cell faces (the 1985 cubic `3t² − 2t³` is only C¹,
//!   which shows as creases once the noise is used as a density or bump).
//!
//! The value is exactly 0 at every integer lattice point and lies in about
//! [−1.04, 1.04]; it is *not* rescaled, so with [`Perlin::reference`] (Perlin's
//! own table) it reproduces his Java `ImprovedNoise` values (tested to 1e-15).
//!
//! # Seeding: reproducible permutation from a `u32`
//!
//! [`permutation_from_seed`] fills `P = [0, 1, …, 255]` and shuffles it with
//! Fisher–Yates (`for i in 255..=1: j = r % (i + 1); swap(P[i], P[j])`), where `r`
//! is drawn from a 32-bit PCG generator (O'Neill 2014, variant RXS-M-XS with a
//! 32-bit state; the same function as `pcg_hash` in Jarzynski & Olano, "Hash
//! Functions for GPU Rendering", JCGT 2020):
//!
//! ```text
//! state = state * 747796405 + 2891336453          (wrapping u32, state starts at seed)
//! word  = ((state >> ((state >> 28) + 4)) ^ state) * 277803737
//! r     = (word >> 22) ^ word
//! ```
//!
//! Only 32-bit wrapping integer operations are used, so a shader can rebuild the
//! table itself; usually the CPU builds it once and uploads [`Perlin::permutation`]
//! (256 bytes, e.g. packed four to a `u32`). The modulo's bias (≤ 256 / 2³² ) is
//! irrelevant here and keeps the recipe trivial to port.
//!
//! # Precision: `f64` and the `f32` reference
//!
//! [`Perlin::noise3`] (f64) and [`Perlin::noise3_f32`] (f32) are generated from one
//! macro, so they evaluate the *same expression tree in the same order*. The f32
//! one is the reference the WGSL shader mirrors: `fade(t) = t*t*t*(t*(t*6-15)+10)`,
//! `lerp(t,a,b) = a + t*(b-a)`, left to right, no fused multiply-add (Rust never
//! contracts `a*b+c`; shader compilers may, so expect agreement to a few ulp
//! unless the shader is compiled without contraction). The two precisions agree to
//! ~1e-6 for coordinates of magnitude ≲ 100; f32 loses the fractional part
//! entirely beyond 2²⁴, so keep noise coordinates small (the disk uses `r / scale`).
//! Lattice indices are `floor(c)` as a 64-bit integer (computed by truncation),
//! then `& 255`; a WGSL port can use `i32(floor(c)) & 255`, which gives the same
//! index for |c| < 2³¹ (f32 has no fractional bits left long before that). The
//! 64 bits matter on the CPU only: high octaves of the f64 fBm reach 10¹⁰.
//!
//! # Fractal sums
//!
//! [`Perlin::fbm`] (fractional Brownian motion) sums `octaves` copies at
//! frequencies `lacunarity^i` and amplitudes `gain^i`, and divides by `Σ |gain^i|`,
//! so by the triangle inequality |fbm| ≤ max |noise| ≈ 1.04 for *any* number of
//! octaves — adding octaves adds detail, not amplitude. [`Perlin::turbulence`] is
//! the same sum of `|noise|` (Perlin 1985's "turbulence"), in [0, ~1], giving the
//! billowy, creased look of hot plasma.
//!
//! [`Perlin::noise3_periodic_x`] and [`Perlin::fbm_periodic_x`] are the same
//! noise with the x lattice index taken modulo an integer period, so a pattern
//! can wrap around the disk's azimuth without a seam (x = φ/2π × period); the
//! fBm scales the period by `lacunarity^i` per octave, exact for integer
//! lacunarity.
//!
//! Octave `i` is additionally shifted by `i × OCTAVE_OFFSET` (a fixed vector of
//! f32-exact constants). Without the shift, with an integer lacunarity every octave
//! vanishes at the same integer points (all noise is 0 on the lattice), which
//! shows as a regular grid of calm spots. The shader must apply the same shift.

/// Per-octave translation applied by the fractal sums (see the module docs).
///
/// The values are exactly representable in `f32`, so the f32 and f64 paths (and
/// the shader) shift by the very same amount. They are deliberately not simple
/// fractions so that no small multiple of them lands back on the lattice.
pub const OCTAVE_OFFSET: [f32; 3] = [0.618_034, 0.381_966_02, 0.754_877_7];

/// The permutation table of Perlin's reference implementation (2002).
///
/// Used by [`Perlin::reference`]; with it [`Perlin::noise3`] reproduces the Java
/// `ImprovedNoise` values exactly.
pub const REFERENCE_PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

/// One step of the 32-bit PCG generator (RXS-M-XS output), see the module docs.
///
/// Advances `state` and returns the next 32-bit output. Kept to wrapping `u32`
/// operations so the shader side can run the identical recipe.
#[inline]
pub fn pcg32_next(state: &mut u32) -> u32 {
    *state = state.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let s = *state;
    let word = ((s >> ((s >> 28) + 4)) ^ s).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// The 256-entry permutation for `seed`: identity shuffled by Fisher–Yates with
/// [`pcg32_next`] (generator state starts at `seed`). See the module docs for the
/// exact recipe a GPU implementation must follow to rebuild it.
pub fn permutation_from_seed(seed: u32) -> [u8; 256] {
    let mut perm = [0u8; 256];
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i as u8;
    }
    let mut state = seed;
    for i in (1..256usize).rev() {
        let j = (pcg32_next(&mut state) % (i as u32 + 1)) as usize;
        perm.swap(i, j);
    }
    perm
}

/// Seeded Improved Perlin noise (Perlin 2002) with fBm and turbulence sums.
///
/// Cheap to clone (256 bytes); immutable after construction, so it can be shared
/// across threads by reference.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Perlin {
    perm: [u8; 256],
}

/// Generates `noise3` / `fbm` / `turbulence` for one float type. One macro body
/// for both precisions guarantees the f64 and f32 paths evaluate the same
/// expressions in the same order — the f32 instance is the shader's reference.
macro_rules! perlin_impl {
    ($t:ty, $noise:ident, $fbm:ident, $turb:ident, $noise_px:ident, $fbm_px:ident,
     $lattice:ident, $sum:ident, $prec:literal) => {
        #[doc = concat!("Improved Perlin noise at `p` in ", $prec, ".")]
        ///
        /// About [−1.04, 1.04], exactly 0 at integer lattice points, C² smooth.
        /// Defined for all finite coordinates (negative included); meaningful while
        /// the coordinate's fractional part is representable (|c| ≲ 2²⁴ in f32).
        #[inline]
        pub fn $noise(&self, p: [$t; 3]) -> $t {
            let [x, y, z] = p;
            // floor via truncation: `floor` is a libm call on baseline x86-64, and
            // this is exactly floor(c) for |c| < 2⁶³ (see `floor_i64`).
            let (ix, iy, iz) = (floor_i64(x), floor_i64(y), floor_i64(z));
            let (fx, fy, fz) = (ix as $t, iy as $t, iz as $t);
            // Two's-complement `& 255` is the lattice index modulo 256, correct for
            // negative cells too (−1 → 255).
            let xi = (ix & 255) as usize;
            let yi = (iy & 255) as usize;
            let zi = (iz & 255) as usize;
            // Position inside the cell, in [0, 1].
            let frac = [x - fx, y - fy, z - fz];
            self.$lattice(frac, xi, (xi + 1) & 255, yi, zi)
        }

        #[doc = concat!("Noise in ", $prec, " that is periodic in x with integer period `period`: `f(x + period, y, z) = f(x, y, z)`.")]
        ///
        /// The x lattice index is taken modulo `period` before hashing (so any
        /// period ≥ 1 works, not only divisors of 256); y and z are as in the
        /// plain noise, which this equals bit for bit on `0 ≤ x < period − 1` when
        /// `period` is a multiple of 256. For wrapping a pattern around an angle:
        /// `x = φ / 2π · period`. The lattice arithmetic is 64-bit so periods and
        /// coordinates beyond 2³¹ (high octaves of large periods) stay exact.
        ///
        /// # Panics
        /// If `period < 1`.
        #[inline]
        pub fn $noise_px(&self, p: [$t; 3], period: i64) -> $t {
            assert!(period >= 1, "noise period must be >= 1, got {period}");
            let [x, y, z] = p;
            let ix = floor_i64(x);
            let fx = ix as $t;
            let x0 = ix.rem_euclid(period);
            let x1 = if x0 + 1 == period { 0 } else { x0 + 1 };
            let (iy, iz) = (floor_i64(y), floor_i64(z));
            let (fy, fz) = (iy as $t, iz as $t);
            let frac = [x - fx, y - fy, z - fz];
            self.$lattice(
                frac,
                (x0 & 255) as usize,
                (x1 & 255) as usize,
                (iy & 255) as usize,
                (iz & 255) as usize,
            )
        }

        /// The 8-corner gradient blend of Perlin 2002, given the position inside
        /// the cell and the wrapped lattice indices of its low (`xi0`, `yi`, `zi`)
        /// and high-x (`xi1`) corners (the high y/z corners are `+ 1`, wrapped by
        /// the `& 255` of the hash). Shared by the plain and periodic noise.
        #[inline(always)]
        fn $lattice(&self, frac: [$t; 3], xi0: usize, xi1: usize, yi: usize, zi: usize) -> $t {
            let [x, y, z] = frac;
            let (u, v, w) = (fade(x), fade(y), fade(z));

            let pm = &self.perm;
            let a = pm[xi0 & 255] as usize + yi;
            let aa = pm[a & 255] as usize + zi;
            let ab = pm[(a + 1) & 255] as usize + zi;
            let b = pm[xi1 & 255] as usize + yi;
            let ba = pm[b & 255] as usize + zi;
            let bb = pm[(b + 1) & 255] as usize + zi;
            let h = |i: usize| pm[i & 255];

            let one: $t = 1.0;
            let (x1, y1, z1) = (x - one, y - one, z - one);
            lerp(
                w,
                lerp(
                    v,
                    lerp(u, grad(h(aa), x, y, z), grad(h(ba), x1, y, z)),
                    lerp(u, grad(h(ab), x, y1, z), grad(h(bb), x1, y1, z)),
                ),
                lerp(
                    v,
                    lerp(u, grad(h(aa + 1), x, y, z1), grad(h(ba + 1), x1, y, z1)),
                    lerp(u, grad(h(ab + 1), x, y1, z1), grad(h(bb + 1), x1, y1, z1)),
                ),
            )
        }

        #[doc = concat!("Fractal Brownian motion in ", $prec, ": normalised sum of `octaves` noise octaves.")]
        ///
        /// Octave `i` samples `noise(p · lacunarity^i + i · OCTAVE_OFFSET)` with weight
        /// `gain^i`; the sum is divided by `Σ |gain^i|`, so the result stays within the
        /// noise's own range (≈ [−1, 1]) for any octave count. Typical values:
        /// `lacunarity = 2`, `gain = 0.5`. Returns 0 when `octaves == 0`.
        pub fn $fbm(&self, p: [$t; 3], octaves: u32, lacunarity: $t, gain: $t) -> $t {
            self.$sum(p, 0, octaves, lacunarity, gain, false)
        }

        #[doc = concat!("fBm in ", $prec, " periodic in x with integer period `period` (see the periodic noise).")]
        ///
        /// Octave `i` uses the periodic noise with period `round(period · lacunarity^i)`,
        /// so the sum is exactly periodic when `lacunarity` is an integer (2, 3, 4);
        /// with a fractional lacunarity the higher octaves would show a seam.
        /// Otherwise identical to the plain fBm (same offsets, weights, normalisation).
        ///
        /// # Panics
        /// If `period < 1`.
        pub fn $fbm_px(&self, p: [$t; 3], period: i32, octaves: u32, lacunarity: $t, gain: $t) -> $t {
            assert!(period >= 1, "noise period must be >= 1, got {period}");
            self.$sum(p, period as i64, octaves, lacunarity, gain, false)
        }

        #[doc = concat!("Turbulence in ", $prec, ": like the fBm but summing `|noise|`; in [0, ~1].")]
        pub fn $turb(&self, p: [$t; 3], octaves: u32, lacunarity: $t, gain: $t) -> $t {
            self.$sum(p, 0, octaves, lacunarity, gain, true)
        }

        /// Shared fractal sum; `period == 0` means not periodic.
        #[inline(always)]
        fn $sum(&self, p: [$t; 3], period: i64, octaves: u32, lacunarity: $t, gain: $t, abs: bool) -> $t {
            let off = [
                OCTAVE_OFFSET[0] as $t,
                OCTAVE_OFFSET[1] as $t,
                OCTAVE_OFFSET[2] as $t,
            ];
            let mut sum: $t = 0.0;
            let mut norm: $t = 0.0;
            let mut amp: $t = 1.0;
            let mut freq: $t = 1.0;
            for i in 0..octaves {
                let s = i as $t;
                let q = [
                    p[0] * freq + s * off[0],
                    p[1] * freq + s * off[1],
                    p[2] * freq + s * off[2],
                ];
                let n = if period == 0 {
                    self.$noise(q)
                } else {
                    // In f64 so large periods × frequencies round to the right integer.
                    let octave_period = (period as f64 * freq as f64).round() as i64;
                    self.$noise_px(q, octave_period.max(1))
                };
                sum += amp * if abs { n.abs() } else { n };
                norm += amp.abs();
                freq *= lacunarity;
                amp *= gain;
            }
            // norm == 0 only for octaves == 0 (amp starts at 1).
            if norm > 0.0 {
                sum / norm
            } else {
                0.0
            }
        }
    };
}

impl Perlin {
    /// Noise whose permutation is [`permutation_from_seed`]`(seed)`.
    pub fn new(seed: u32) -> Self {
        Self {
            perm: permutation_from_seed(seed),
        }
    }

    /// Noise built on an explicit permutation table.
    ///
    /// # Panics
    /// If `perm` is not a permutation of 0..=255 (a repeated entry would bias the
    /// gradient distribution silently).
    pub fn from_permutation(perm: [u8; 256]) -> Self {
        let mut seen = [false; 256];
        for &v in &perm {
            assert!(
                !seen[v as usize],
                "Perlin::from_permutation: value {v} appears twice"
            );
            seen[v as usize] = true;
        }
        Self { perm }
    }

    /// Noise with Perlin's own 2002 table ([`REFERENCE_PERMUTATION`]), for checking
    /// against published `ImprovedNoise` values.
    pub fn reference() -> Self {
        Self {
            perm: REFERENCE_PERMUTATION,
        }
    }

    /// The 256-entry permutation table, for upload to the GPU back end.
    pub fn permutation(&self) -> &[u8; 256] {
        &self.perm
    }

    /// The table packed little-endian four entries per `u32` (entry `i` is byte
    /// `i % 4` of word `i / 4`): a 64-word `array<u32, 64>` uniform, since WGSL has
    /// no 8-bit storage type.
    pub fn permutation_packed_u32(&self) -> [u32; 64] {
        let mut out = [0u32; 64];
        for (w, chunk) in out.iter_mut().zip(self.perm.chunks_exact(4)) {
            *w = u32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        }
        out
    }

    perlin_impl!(
        f64,
        noise3,
        fbm,
        turbulence,
        noise3_periodic_x,
        fbm_periodic_x,
        lattice,
        fractal_sum,
        "f64"
    );
    perlin_impl!(
        f32,
        noise3_f32,
        fbm_f32,
        turbulence_f32,
        noise3_periodic_x_f32,
        fbm_periodic_x_f32,
        lattice_f32,
        fractal_sum_f32,
        "f32 (the GPU reference)"
    );
}

/// [`GRADIENTS`] with each component cast to `$t`, evaluated at compile time.
macro_rules! grad_table {
    ($t:ty) => {{
        let mut out = [[0.0 as $t; 3]; 16];
        let mut i = 0;
        while i < 16 {
            let mut c = 0;
            while c < 3 {
                out[i][c] = GRADIENTS[i][c] as $t;
                c += 1;
            }
            i += 1;
        }
        out
    }};
}

/// Generic float operations shared by both precisions (private; only what the
/// macro needs, so the expression order is fixed in one place).
trait NoiseFloat:
    Copy
    + PartialOrd
    + core::ops::Add<Output = Self>
    + core::ops::Sub<Output = Self>
    + core::ops::Mul<Output = Self>
    + core::ops::Neg<Output = Self>
{
    const SIX: Self;
    const FIFTEEN: Self;
    const TEN: Self;
    /// [`GRADIENTS`] as `Self`, converted at compile time (converting the `i8`
    /// components per call cost more than the rest of `grad`).
    const GRADIENTS: [[Self; 3]; 16];
    fn from_i64(v: i64) -> Self;
    fn trunc_i64(self) -> i64;
}
/// The two widths: f64 for the CPU disk, f32 for the reference of the shader and of
/// the vector lanes.
macro_rules! impl_noise_float {
    ($($t:ident),*) => {$(
        impl NoiseFloat for $t {
            const SIX: Self = 6.0;
            const FIFTEEN: Self = 15.0;
            const TEN: Self = 10.0;
            const GRADIENTS: [[Self; 3]; 16] = grad_table!($t);
            #[inline(always)]
            fn from_i64(v: i64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn trunc_i64(self) -> i64 {
                self as i64
            }
        }
    )*};
}
impl_noise_float!(f64, f32);

/// `floor(c)` as an `i64`: truncate toward zero (saturating), then step down by
/// one for negative non-integers. Equals `c.floor() as i64` for every |c| < 2⁶³;
/// NaN gives 0. A shader uses `i32(floor(c))` — same value for |c| < 2³¹.
#[inline(always)]
fn floor_i64<T: NoiseFloat>(c: T) -> i64 {
    let t = c.trunc_i64();
    t - (c < T::from_i64(t)) as i64
}

/// Quintic fade 6t⁵ − 15t⁴ + 10t³ in Perlin's Horner order `t³(t(6t − 15) + 10)`.
#[inline(always)]
fn fade<T: NoiseFloat>(t: T) -> T {
    t * t * t * (t * (t * T::SIX - T::FIFTEEN) + T::TEN)
}

/// `a + t (b − a)`: Perlin's form (not `(1−t)a + tb`); the shader must use the same.
#[inline(always)]
fn lerp<T: NoiseFloat>(t: T, a: T, b: T) -> T {
    a + t * (b - a)
}

/// Perlin's 16 gradients, `GRADIENTS[hash & 15]`: the 12 cube-edge midpoints
/// followed by the 4 repeats `(1,1,0), (-1,1,0), (0,-1,1), (0,-1,-1)`. This is
/// the table form of the branches in Perlin's `grad` (same vectors, same order);
/// a shader can use it as a `const` array.
pub const GRADIENTS: [[i8; 3]; 16] = [
    [1, 1, 0],
    [-1, 1, 0],
    [1, -1, 0],
    [-1, -1, 0],
    [1, 0, 1],
    [-1, 0, 1],
    [1, 0, -1],
    [-1, 0, -1],
    [0, 1, 1],
    [0, -1, 1],
    [0, 1, -1],
    [0, -1, -1],
    [1, 1, 0],
    [0, -1, 1],
    [-1, 1, 0],
    [0, -1, -1],
];

/// `GRADIENTS[hash & 15] · (x, y, z)`, evaluated as `(gx·x + gy·y) + gz·z`.
///
/// Perlin's reference selects components with data-dependent branches; with
/// incoherent hashes (high octaves, random access) those mispredict, and noise3
/// measured ~1.6× slower that way. Multiplying by the exact components
/// 0/±1 gives the same value as his `±u ± v` (up to the sign of an exact zero),
/// branch-free — which is also how a GPU evaluates it.
#[inline(always)]
fn grad<T: NoiseFloat>(hash: u8, x: T, y: T, z: T) -> T {
    let g = &T::GRADIENTS[(hash & 15) as usize];
    g[0] * x + g[1] * y + g[2] * z
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Test-local xorshift64* so the tests need no crates.
    struct Rng(u64);
    impl Rng {
        fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next_f64()
        }
        fn point(&mut self, lo: f64, hi: f64) -> [f64; 3] {
            [self.range(lo, hi), self.range(lo, hi), self.range(lo, hi)]
        }
    }

    fn is_permutation(p: &[u8; 256]) -> bool {
        let mut seen = [false; 256];
        p.iter()
            .all(|&v| !std::mem::replace(&mut seen[v as usize], true))
    }

    #[test]
    fn seeded_tables_are_permutations_and_reproducible() {
        for seed in [0u32, 1, 42, 0xDEAD_BEEF, u32::MAX] {
            let p = permutation_from_seed(seed);
            assert!(is_permutation(&p), "seed {seed}");
            assert_eq!(p, permutation_from_seed(seed));
            assert_eq!(Perlin::new(seed).permutation(), &p);
        }
        assert!(is_permutation(&REFERENCE_PERMUTATION));
        assert_ne!(permutation_from_seed(1), permutation_from_seed(2));
    }

    #[test]
    fn pcg32_and_shuffle_are_pinned() {
        // Pin the generator and the shuffle so a silent change (which would break
        // CPU/GPU agreement) fails loudly. Expected values come from an independent
        // Python transcription of the recipe in the module docs.
        let mut s = 0u32;
        let first: Vec<u32> = (0..4).map(|_| pcg32_next(&mut s)).collect();
        assert_eq!(
            first,
            [129_708_002, 582_399_676, 1_006_035_121, 1_462_727_737]
        );
        assert_eq!(
            permutation_from_seed(0)[..16],
            [0, 162, 20, 140, 75, 2, 223, 73, 22, 12, 31, 97, 21, 203, 186, 245]
        );
        assert_eq!(
            permutation_from_seed(42)[..16],
            [250, 242, 184, 128, 211, 176, 17, 9, 97, 41, 147, 3, 143, 224, 229, 217]
        );
    }

    #[test]
    fn packed_table_round_trips() {
        let n = Perlin::new(7);
        let packed = n.permutation_packed_u32();
        for i in 0..256 {
            assert_eq!(
                ((packed[i / 4] >> (8 * (i % 4))) & 255) as u8,
                n.permutation()[i]
            );
        }
    }

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the published input, not π
    fn matches_perlin_reference_value() {
        // Ken Perlin's Java ImprovedNoise.noise(3.14, 42, 7) = 0.13691995878400012.
        let v = Perlin::reference().noise3([3.14, 42.0, 7.0]);
        assert!((v - 0.136_919_958_784_000_12).abs() < 1e-15, "{v}");
    }

    #[test]
    #[should_panic(expected = "appears twice")]
    fn from_permutation_rejects_duplicates() {
        let mut p = REFERENCE_PERMUTATION;
        p[0] = p[1];
        let _ = Perlin::from_permutation(p);
    }

    #[test]
    fn gradient_table_equals_perlins_branches() {
        // Perlin's original `grad`, verbatim, against the table form used here.
        fn reference(hash: u8, x: f64, y: f64, z: f64) -> f64 {
            let h = hash & 15;
            let u = if h < 8 { x } else { y };
            let v = if h < 4 {
                y
            } else if h == 12 || h == 14 {
                x
            } else {
                z
            };
            (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
        }
        let mut rng = Rng(1);
        for _ in 0..1000 {
            let [x, y, z] = rng.point(-2.0, 2.0);
            for h in 0..=255u8 {
                assert_eq!(grad(h, x, y, z), reference(h, x, y, z), "hash {h}");
            }
        }
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        let a = Perlin::new(1234);
        let b = Perlin::new(1234);
        let c = Perlin::new(1235);
        let mut rng = Rng(99);
        let mut differ = 0;
        for _ in 0..1000 {
            let p = rng.point(-50.0, 50.0);
            assert_eq!(a.noise3(p).to_bits(), b.noise3(p).to_bits());
            if (a.noise3(p) - c.noise3(p)).abs() > 1e-3 {
                differ += 1;
            }
        }
        assert!(
            differ > 900,
            "only {differ}/1000 points differ between seeds"
        );
    }

    #[test]
    fn zero_at_integer_lattice_points() {
        let n = Perlin::new(5);
        for x in -5..=5 {
            for y in -5..=5 {
                for z in [-300, -1, 0, 1, 255, 256, 1000] {
                    let p = [x as f64, y as f64, z as f64];
                    assert_eq!(n.noise3(p), 0.0, "{p:?}");
                    assert_eq!(n.noise3_f32([x as f32, y as f32, z as f32]), 0.0);
                }
            }
        }
    }

    #[test]
    fn bounded_over_many_points() {
        let n = Perlin::new(17);
        let mut rng = Rng(3);
        let mut max: f64 = 0.0;
        for _ in 0..200_000 {
            let v = n.noise3(rng.point(-300.0, 300.0));
            assert!(v.abs() <= 1.1, "{v}");
            max = max.max(v.abs());
        }
        // It should also actually use its range, not be stuck near 0.
        assert!(max > 0.7, "max |noise| only {max}");
    }

    #[test]
    fn mean_and_standard_deviation() {
        let n = Perlin::new(2024);
        let mut rng = Rng(11);
        let count = 100_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..count {
            let v = n.noise3(rng.point(-1000.0, 1000.0));
            s1 += v;
            s2 += v * v;
        }
        let mean = s1 / count as f64;
        let sd = (s2 / count as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.01, "mean {mean}");
        // Improved noise has sd ≈ 0.27 over uniformly random points (measured
        // 0.2665 over 10⁶); a broken hash or fade moves it far from that.
        assert!((0.22..0.32).contains(&sd), "sd {sd}");
    }

    #[test]
    fn continuous_including_across_zero_and_cell_faces() {
        let n = Perlin::new(8);
        let mut rng = Rng(21);
        let h = 1e-7;
        for _ in 0..20_000 {
            let p = rng.point(-20.0, 20.0);
            for axis in 0..3 {
                let mut q = p;
                q[axis] += h;
                // |∇noise| is bounded by a few units, so the change is O(h).
                assert!((n.noise3(q) - n.noise3(p)).abs() < 10.0 * h);
            }
        }
        // Straddling integer planes, in particular 0 (negative-index wrap).
        for c in [-256.0, -1.0, 0.0, 1.0, 255.0, 256.0] {
            let lo = n.noise3([c - 1e-9, 0.3, 0.7]);
            let hi = n.noise3([c + 1e-9, 0.3, 0.7]);
            assert!((hi - lo).abs() < 1e-7, "jump at x = {c}: {lo} vs {hi}");
        }
    }

    #[test]
    fn f32_and_f64_agree() {
        let n = Perlin::new(77);
        let mut rng = Rng(5);
        let mut worst_same_input = 0.0f64;
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            // |p| ≤ 10: rounding p itself to f32 costs ≤ 5e-7 per coordinate.
            let p = rng.point(-10.0, 10.0);
            let pf = [p[0] as f32, p[1] as f32, p[2] as f32];
            let a = n.noise3(p);
            let b = n.noise3_f32(pf) as f64;
            worst = worst.max((a - b).abs());
            // Farther out, compare on the same (f32-rounded) input so that only the
            // arithmetic precision differs, not the f32 quantisation of the point.
            let q = rng.point(-1000.0, 1000.0);
            let qf = [q[0] as f32, q[1] as f32, q[2] as f32];
            let a2 = n.noise3([qf[0] as f64, qf[1] as f64, qf[2] as f64]);
            let b2 = n.noise3_f32(qf) as f64;
            worst_same_input = worst_same_input.max((a2 - b2).abs());
        }
        assert!(worst < 1e-5, "f32 vs f64 differ by {worst}");
        assert!(
            worst_same_input < 1e-5,
            "same-input f32 vs f64 differ by {worst_same_input}"
        );
        for _ in 0..10_000 {
            let p = rng.point(-10.0, 10.0);
            let pf = [p[0] as f32, p[1] as f32, p[2] as f32];
            let a = n.fbm(p, 6, 2.0, 0.5);
            let b = n.fbm_f32(pf, 6, 2.0, 0.5) as f64;
            assert!((a - b).abs() < 1e-5, "fbm {p:?}: {a} vs {b}");
            let a = n.turbulence(p, 6, 2.0, 0.5);
            let b = n.turbulence_f32(pf, 6, 2.0, 0.5) as f64;
            assert!((a - b).abs() < 1e-5, "turbulence {p:?}: {a} vs {b}");
        }
    }

    #[test]
    fn fade_is_quintic_with_vanishing_first_and_second_derivatives() {
        let f = |t: f64| fade(t);
        assert_eq!(f(0.0), 0.0);
        assert_eq!(f(1.0), 1.0);
        assert!((f(0.5) - 0.5).abs() < 1e-15);
        for t in [0.1f64, 0.37, 0.8] {
            let exact = 6.0 * t.powi(5) - 15.0 * t.powi(4) + 10.0 * t.powi(3);
            assert!((f(t) - exact).abs() < 1e-14);
        }
        // f'(t) = 30 t²(t−1)², f''(t) = 60 t (t−1)(2t−1): both 0 at t = 0, 1.
        let h = 1e-4;
        for t0 in [0.0, 1.0] {
            let d1 = (f(t0 + h) - f(t0 - h)) / (2.0 * h);
            let d2 = (f(t0 + h) - 2.0 * f(t0) + f(t0 - h)) / (h * h);
            assert!(
                d1.abs() < 1e-6 && d2.abs() < 1e-2,
                "t0 {t0}: f' {d1}, f'' {d2}"
            );
        }
    }

    /// One-sided second differences just left and right of cell faces must agree
    /// (C² continuity). With the old cubic fade they would jump by O(1).
    #[test]
    fn second_derivative_continuous_across_cell_faces() {
        let n = Perlin::new(31);
        let mut rng = Rng(77);
        let h = 1e-4;
        let mut biggest_curvature: f64 = 0.0;
        for _ in 0..2000 {
            let mut p = rng.point(-30.0, 30.0);
            let axis = (rng.next_f64() * 3.0) as usize % 3;
            p[axis] = p[axis].round(); // sit exactly on a cell face
            let at = |dx: f64| {
                let mut q = p;
                q[axis] += dx;
                n.noise3(q)
            };
            let d2_left = (at(-3.0 * h) - 2.0 * at(-2.0 * h) + at(-h)) / (h * h);
            let d2_right = (at(h) - 2.0 * at(2.0 * h) + at(3.0 * h)) / (h * h);
            assert!(d2_left.abs() < 100.0 && d2_right.abs() < 100.0);
            assert!(
                (d2_left - d2_right).abs() < 0.05,
                "f'' jumps at {p:?} axis {axis}: {d2_left} vs {d2_right}"
            );
            biggest_curvature = biggest_curvature.max(d2_left.abs());
        }
        // On a face the quintic fade makes the along-axis curvature itself vanish
        // (fade''(0) = 0), so the values above are small; with the cubic fade they
        // would differ by ~6× the corner-value jump. Guard against a vacuous
        // finite-difference setup by checking curvature is O(1) inside cells.
        assert!(biggest_curvature < 0.05, "{biggest_curvature}");
        let mut inside: f64 = 0.0;
        for _ in 0..200 {
            let p = rng.point(-30.0, 30.0);
            let at = |dx: f64| n.noise3([p[0] + dx, p[1], p[2]]);
            inside = inside.max(((at(h) - 2.0 * at(0.0) + at(-h)) / (h * h)).abs());
        }
        assert!(inside > 1.0, "interior curvature only {inside}");
    }

    #[test]
    fn fbm_is_normalised_regardless_of_octaves() {
        let n = Perlin::new(3);
        let mut rng = Rng(8);
        assert_eq!(n.fbm([0.3, 0.4, 0.5], 0, 2.0, 0.5), 0.0);
        // One octave is plain noise.
        let p = [1.3, -2.7, 0.25];
        assert_eq!(n.fbm(p, 1, 2.0, 0.5), n.noise3(p));
        for octaves in [1u32, 2, 4, 8, 16] {
            let (mut s2, mut max) = (0.0f64, 0.0f64);
            for _ in 0..20_000 {
                let v = n.fbm(rng.point(-100.0, 100.0), octaves, 2.0, 0.5);
                assert!(v.abs() <= 1.1, "octaves {octaves}: {v}");
                s2 += v * v;
                max = max.max(v.abs());
            }
            let rms = (s2 / 20_000.0).sqrt();
            assert!((0.08..0.3).contains(&rms), "octaves {octaves}: rms {rms}");
            assert!(max > 0.3, "octaves {octaves}: max {max}");
        }
        // gain = 1 (equal weights) and gain > 1 remain bounded too.
        for gain in [1.0, 1.5] {
            for _ in 0..2000 {
                assert!(n.fbm(rng.point(-10.0, 10.0), 8, 2.0, gain).abs() <= 1.1);
            }
        }
    }

    #[test]
    fn fbm_not_zero_on_lattice() {
        // The per-octave offset keeps higher octaves alive at integer points.
        let n = Perlin::new(4);
        let v: f64 = (0..10)
            .map(|i| n.fbm([i as f64, 2.0, 3.0], 5, 2.0, 0.5).abs())
            .sum();
        assert!(v > 1e-3, "{v}");
    }

    #[test]
    fn periodic_noise_and_fbm_wrap_exactly() {
        let n = Perlin::new(9);
        let mut rng = Rng(41);
        for period in [1i64, 3, 7, 64, 256, 300, 4096] {
            for _ in 0..500 {
                let p = rng.point(-50.0, 50.0);
                let a = n.noise3_periodic_x(p, period);
                // Shift by whole periods (exact in f64 for these magnitudes).
                let b = n.noise3_periodic_x([p[0] + period as f64, p[1], p[2]], period);
                let c = n.noise3_periodic_x([p[0] - 2.0 * period as f64, p[1], p[2]], period);
                assert!(
                    (a - b).abs() < 1e-9 && (a - c).abs() < 1e-9,
                    "period {period}"
                );
                assert!(a.abs() <= 1.1);
            }
            // Continuous across the wrap point x = period ≡ 0.
            let lo = n.noise3_periodic_x([period as f64 - 1e-9, 0.4, 0.6], period);
            let hi = n.noise3_periodic_x([1e-9, 0.4, 0.6], period);
            assert!((lo - hi).abs() < 1e-7, "period {period}: {lo} vs {hi}");
        }
        // With a multiple of 256 it is the plain noise on [0, period − 1).
        for _ in 0..500 {
            let p = [
                rng.range(0.0, 511.0),
                rng.range(-9.0, 9.0),
                rng.range(-9.0, 9.0),
            ];
            assert_eq!(n.noise3_periodic_x(p, 512), n.noise3(p));
        }
        // fBm: periodic for integer lacunarity, for every octave (including
        // periods beyond 2³¹ at high octaves: 4096 · 4¹¹ ≈ 1.7e10).
        for (period, lac, octaves) in [(16, 2.0, 6), (4096, 4.0, 12), (5, 3.0, 8)] {
            for _ in 0..200 {
                let p = rng.point(0.0, period as f64);
                let a = n.fbm_periodic_x(p, period, octaves, lac, 0.5);
                let b = n.fbm_periodic_x(
                    [p[0] + period as f64, p[1], p[2]],
                    period,
                    octaves,
                    lac,
                    0.5,
                );
                assert!((a - b).abs() < 1e-6, "period {period}: {a} vs {b}");
                assert!(a.abs() <= 1.1);
                // The f32 reference agrees while coordinates stay small (4 octaves
                // here: ≤ ~140); at 4096 · 4⁵ f32 has no fractional bits left.
                if period <= 16 {
                    let pf = [p[0] as f32, p[1] as f32, p[2] as f32];
                    let af = n.fbm_periodic_x_f32(pf, period, 4, lac as f32, 0.5) as f64;
                    let pd = [pf[0] as f64, pf[1] as f64, pf[2] as f64];
                    let ad = n.fbm_periodic_x(pd, period, 4, lac, 0.5);
                    assert!((af - ad).abs() < 1e-5, "f32 periodic fbm {af} vs {ad}");
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "period must be >= 1")]
    fn periodic_noise_rejects_bad_period() {
        let _ = Perlin::new(1).fbm_periodic_x([0.5; 3], 0, 4, 2.0, 0.5);
    }

    #[test]
    fn turbulence_is_nonnegative_and_bounded() {
        let n = Perlin::new(6);
        let mut rng = Rng(13);
        let mut mean = 0.0;
        for _ in 0..20_000 {
            let v = n.turbulence(rng.point(-50.0, 50.0), 5, 2.0, 0.5);
            assert!((0.0..=1.1).contains(&v), "{v}");
            mean += v / 20_000.0;
        }
        assert!(mean > 0.05 && mean < 0.5, "mean turbulence {mean}");
    }
}
