//! The transfer sum along a backward ray (Rybicki & Lightman 1979, §1.4): a sample of
//! optical depth Δτ behind transmittance T adds T (1 − e^{−Δτ}) of its source function
//! and leaves T e^{−Δτ} for what lies behind it. Every emitter — the volumetric disk, the
//! `[formula]` plasma and the opaque thin disk (Δτ = ∞) — goes through
//! [`Accumulated::absorb`], the one place where that update is written; the hydrogen
//! cloud's [`Accumulated::add_emission_colour`] is the same update in the rounding its
//! pictures were made with (see there).

/// Rays stop once this little light gets through.
pub const MIN_TRANSMITTANCE: f64 = 1e-4;

/// What a ray accumulates.
#[derive(Clone, Copy, Debug, Default)]
pub struct Accumulated {
    pub rgb: [f64; 3],
    pub transmittance: f64,
    /// Bolometric intensity in units of the source's (T_ref) brightness (g⁴-weighted).
    pub bolometric: f64,
    /// Emission-weighted redshift factor and radius, and their weight.
    pub g_sum: f64,
    pub r_sum: f64,
    pub weight: f64,
    /// Thin-disk hit: (radius, g) of the first crossing, if any.
    pub thin_hit: Option<(f64, f64)>,
    /// Specific intensity I_ν at the observing frequency, erg s⁻¹ cm⁻² sr⁻¹ Hz⁻¹, of the
    /// emitters in physical units (`[formula]`).
    pub intensity: f64,
}

impl Accumulated {
    /// Adds one emitting and absorbing sample: (1 − e^{−Δτ}) of its source function,
    /// through the transmittance of what is in front.
    pub fn add(&mut self, rgb: [f64; 3], bright: f64, dtau: f64, g: f64, r: f64) {
        let w = self.absorb(dtau);
        for (a, c) in self.rgb.iter_mut().zip(rgb) {
            *a += w * c;
        }
        self.bolometric += w * bright;
        self.g_sum += w * bright * g;
        self.r_sum += w * bright * r;
        self.weight += w * bright;
    }

    /// The one transfer step of every absorbing emitter: a sample of optical depth Δτ
    /// takes w = T (1 − e^{−Δτ}) of the transmittance T in front (T ← T − w) and returns
    /// w, the weight of its source function.
    #[inline]
    fn absorb(&mut self, dtau: f64) -> f64 {
        let absorbed = if dtau > 1e-8 {
            1.0 - (-dtau).exp()
        } else {
            dtau
        };
        let w = self.transmittance * absorbed;
        self.transmittance -= w;
        w
    }

    /// An opaque surface (the thin disk): it takes all the transmittance left (the step
    /// with Δτ = ∞), adding `colour` × `bright` and `gain` × `bolometric` through it; the
    /// redshift and radius channels record the surface's g and r once, and the ray's
    /// first hit is remembered in `thin_hit`.
    pub fn add_opaque(
        &mut self,
        colour: [f32; 3],
        bright: f64,
        gain: f64,
        bolometric: f64,
        g: f64,
        r: f64,
    ) {
        let w = self.absorb(f64::INFINITY);
        for (a, c) in self.rgb.iter_mut().zip(colour) {
            *a += w * c as f64 * bright;
        }
        self.bolometric += w * gain * bolometric;
        self.g_sum += g;
        self.r_sum += r;
        self.weight += 1.0;
        self.thin_hit = Some((r, g));
    }

    /// [`Self::add`] for an emitter in physical units given by its emissivity: a sample
    /// whose unattenuated intensity is `emitted` (Σ (ν_obs/ν)³ j_ν Δl, cgs) and optical
    /// depth Δτ adds `emitted` (1 − e^{−Δτ})/Δτ through the transmittance in front — the
    /// same update with the source function S = emitted/Δτ, and the plain emission
    /// T · emitted for gas that does not absorb. g and r weight the redshift and radius
    /// channels by the light added.
    pub fn add_emission(&mut self, emitted: f64, dtau: f64, g: f64, r: f64) {
        let before = self.transmittance;
        let w = self.absorb(dtau);
        let added = if dtau > 1e-8 {
            w * emitted / dtau
        } else {
            before * emitted * (1.0 - 0.5 * dtau)
        };
        self.intensity += added;
        self.g_sum += added * g;
        self.r_sum += added * r;
        self.weight += added;
    }

    /// [`Self::add_emission`] for an emitter drawn in a unit-luminance `colour` (the
    /// hydrogen cloud): `emitted` (1 − e^{−Δτ})/Δτ through the transmittance T in front
    /// goes to the colour and bolometric channels, and T ← T e^{−Δτ}.
    ///
    /// The same update as [`Self::absorb`]'s, T − T (1 − e^{−Δτ}) = T e^{−Δτ}, kept in the
    /// arithmetic the hydrogen pictures were made with: written through `absorb` it
    /// rounds differently, and the EXRs of the hydrogen presets change in the last bit
    /// of ~150 of their values (measured; their PNGs stay identical).
    pub fn add_emission_colour(&mut self, colour: [f32; 3], emitted: f64, dtau: f64) {
        let tr = self.transmittance;
        let transmitted = if dtau > 1e-8 {
            (1.0 - (-dtau).exp()) / dtau
        } else {
            1.0
        };
        for (a, c) in self.rgb.iter_mut().zip(colour) {
            *a += tr * emitted * transmitted * c as f64;
        }
        self.bolometric += tr * emitted * transmitted;
        self.transmittance *= (-dtau).exp();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clear() -> Accumulated {
        Accumulated {
            transmittance: 1.0,
            ..Default::default()
        }
    }

    /// A uniform slab of optical depth τ and source function S, cut into `n` equal
    /// samples through [`Accumulated::add`]: Beer–Lambert gives the transmittance e^{−τ}
    /// and the formal solution I = S (1 − e^{−τ}) (Rybicki & Lightman eq. 1.30), for any
    /// n, since each sample's share T (1 − e^{−Δτ}) is exact.
    #[test]
    fn uniform_slab_transmits_beer_lambert_and_emits_s_times_one_minus_e_to_minus_tau() {
        let source = [0.7, 1.3, 2.1];
        for (tau, n) in [(2.5, 1), (2.5, 1000), (0.03, 7), (12.0, 300)] {
            let mut acc = clear();
            for _ in 0..n {
                acc.add(source, 4.0, tau / n as f64, 0.8, 9.0);
            }
            let expected_t = (-tau as f64).exp();
            assert!(
                (acc.transmittance - expected_t).abs() < 1e-13,
                "τ = {tau}, n = {n}"
            );
            for (c, s) in acc.rgb.iter().zip(source) {
                assert!(
                    (c - s * (1.0 - expected_t)).abs() < 1e-12,
                    "τ = {tau}, n = {n}"
                );
            }
            assert!((acc.bolometric - 4.0 * (1.0 - expected_t)).abs() < 1e-12);
            // The redshift and radius channels are weighted by the light added.
            assert!((acc.g_sum / acc.weight - 0.8).abs() < 1e-14);
            assert!((acc.r_sum / acc.weight - 9.0).abs() < 1e-13);
        }
    }

    /// The same slab given by its emissivity (emitted = j Δl = S Δτ per sample), in the
    /// physical and the colour channel, down to optically thin samples (Δτ < 10⁻⁸, where
    /// the update is expanded): I = S (1 − e^{−τ}) again, and for τ → 0, I → S τ.
    #[test]
    fn emissivity_form_gives_the_same_slab() {
        let s = 3.0;
        for (tau, n) in [(2.0, 500), (1e-6, 1000), (1e-5, 1)] {
            let (mut phys, mut colour) = (clear(), clear());
            let dtau = tau / n as f64;
            for _ in 0..n {
                phys.add_emission(s * dtau, dtau, 1.0, 5.0);
                colour.add_emission_colour([0.5, 1.0, 0.25], s * dtau, dtau);
            }
            let expected = s * -(-tau as f64).exp_m1();
            // The colour form takes an optically thin sample's emission whole: O(Δτ).
            for (acc, value, tolerance) in [
                (phys, phys.intensity, 1e-12),
                (colour, colour.bolometric, 1e-12 + dtau),
            ] {
                assert!(
                    (value / expected - 1.0).abs() < tolerance,
                    "τ = {tau}: {value} vs {expected}"
                );
                assert!((acc.transmittance - (-tau as f64).exp()).abs() < 1e-13);
            }
            assert!((colour.rgb[0] / (0.5 * expected) - 1.0).abs() < 1e-12 + dtau);
        }
        // A sample that does not absorb adds its emission through the transmittance in front.
        let mut acc = clear();
        acc.transmittance = 0.25;
        acc.add_emission(2.0, 0.0, 1.0, 1.0);
        assert_eq!((acc.intensity, acc.transmittance), (0.5, 0.25));
    }

    /// An opaque surface behind transmittance T adds T × its intensity and ends the ray.
    #[test]
    fn opaque_surface_takes_what_is_left() {
        let mut acc = clear();
        acc.add([1.0; 3], 1.0, 0.5f64.ln().abs(), 1.0, 1.0); // T = 1/2 in front
        let t = acc.transmittance;
        assert!((t - 0.5).abs() < 1e-15);
        acc.add_opaque([0.25, 0.5, 1.0], 8.0, 0.5, 3.0, 0.9, 7.0);
        assert_eq!(acc.transmittance, 0.0);
        assert!((acc.rgb[2] - (0.5 + t * 8.0)).abs() < 1e-15);
        assert!((acc.bolometric - (0.5 + t * 1.5)).abs() < 1e-15);
        assert_eq!(acc.thin_hit, Some((7.0, 0.9)));
    }
}
