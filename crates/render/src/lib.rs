//! # render — how a picture is made on the CPU
//!
//! Camera, the parallel renderer and its film, checkpointed tiles, adaptive sampling, the
//! ray cache and post-processing. Depends on `spacetime`, `color`, `scene` and `emission`
//! (everything a ray meets), never on the file formats (`media`), the GPU or a window.
//!
//! Invariants:
//! - Work in linear light until the last step (tone mapping, then the sRGB curve).
//! - A render never writes a NaN pixel (non-finite pixels are counted and set to 0).
//! - Physics comes from `spacetime`, colour from `color`; the scene format from `scene`.
//!
//! Modules: [`camera`] (pinhole in the observer's tetrad), [`renderer`] (the parallel
//! driver), [`adaptive`] (adaptive sampling), [`tiles`] (checkpointed bands),
//! [`reshade`] (the ray cache), [`post`] (bloom, exposure, the channels as pictures),
//! [`display`] (tone curve, sRGB, the 8-bit dither). What glows is the `emission` crate's; files are `media`'s.

pub mod adaptive;
pub mod camera;
pub mod display;
pub mod post;
pub mod renderer;
pub mod reshade;
pub mod tiles;

pub use renderer::{Channels, FateCounts, Frame, IntensityPlane, Renderer, Stats};
