//! # gpu — the renderer on wgpu compute shaders (WGSL, f32)
//!
//! Depends on `render` and `emission` (the CPU objects its upload is built from and the
//! post-processing it mirrors), `spacetime`, `scene`, `color` and wgpu; not on `media`
//! (files are the callers').
//!
//! Same scene in, same film out as the CPU back end (`render::Renderer`): every built-in
//! spacetime (Kerr–Newman family with any M, a, Q including the r < 0 sheet, flat, the
//! Ellis wormhole), every emitter (volumetric disk with noise and the cross-faded
//! rotating copies, thin Novikov–Thorne disk, hydrogen orbital), every sky, every camera
//! observer (static, ZAMO, orbiting, free-falling through the horizon, explicit
//! velocity: the sky's Doppler and gravitational shift per ray, light-travel time from
//! each ray's integrated coordinate time), and the post-processing (exposure, bloom,
//! tone map).
//!
//! Invariants:
//! - The CPU builds everything that is not per ray, in f64, and uploads it: the camera
//!   (its position, tetrad legs lowered with the metric there, their products with the
//!   reference observer, and the screen axes — the shader never builds a tetrad, so
//!   whatever observer the CPU camera holds is the one used), the integration settings and ray boundaries, and every table (blackbody colours, the
//!   disk's radial table, the Page–Thorne flux table, Keplerian Ω, the Perlin
//!   permutation, sky images). See [`scene_data`].
//! - Host/shader structs are defined once ([`layout`]).
//! - Rendering is tiled in bands of rows, each dispatch small enough that no driver
//!   watchdog fires on a slow device; the host waits for each band, so progress can be
//!   shown and a stop request honoured between bands.
//! - A film pixel is never NaN (non-finite pixels are counted and set to 0).
//! - User-typed (custom) metrics are not supported here: [`GpuRenderer::new`] returns
//!   [`GpuError::Unsupported`], and the caller renders on the CPU.

pub mod constants;
pub mod layout;
pub mod probe;
pub mod scene_data;
pub mod shaders;

mod context;
mod renderer;

pub use context::{Gpu, GpuError};
pub use renderer::{GpuRenderer, Outcome, PostOutput, Timings};
pub use wgpu;
