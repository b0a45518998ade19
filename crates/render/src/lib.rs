//! # render — scene in, picture out (CPU back end)
//!
//! Invariants:
//! - Work in linear light until the last step (tone mapping, then the sRGB curve).
//! - A render never writes a NaN pixel (non-finite pixels are counted and set to 0).
//! - Physics comes from `spacetime`, colour from `color`; the scene format from `scene`.
//!
//! Modules: [`camera`] (pinhole in the observer's tetrad), [`emitters`] (volumetric and
//! thin disks, hydrogen orbitals, radiative transfer), [`formula`] (the EHT code
//! comparison's plasma in cgs units), [`sky`], [`noise`] (Perlin),
//! [`shift`] (what a shift g does to blackbody light), [`thin_disk`] (Page–Thorne flux), [`hydrogen`] (|ψ_nlm|²), [`quadrature`] (Gauss–Legendre), [`post`] (bloom,
//! exposure), [`renderer`] (the parallel driver), [`output`] (PNG/EXR).

pub mod adaptive;
pub mod camera;
pub mod emitters;
#[cfg(feature = "figure")]
pub mod figure;
pub mod fits;
pub mod formula;
pub mod gas;
pub mod hydrogen;
pub mod movie;
pub mod noise;
pub mod noise_lanes;
pub mod output;
pub mod page_thorne;
pub mod post;
pub mod quadrature;
pub mod renderer;
pub mod reshade;
pub mod shift;
pub mod sky;
pub mod thin_disk;
pub mod tiles;

pub use renderer::{Channels, FateCounts, Frame, IntensityPlane, Renderer, Stats};
