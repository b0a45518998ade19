//! # render — scene in, picture out (CPU back end)
//!
//! Invariants:
//! - Work in linear light until the last step (tone mapping, then the sRGB curve).
//! - A render never writes a NaN pixel (non-finite pixels are counted and set to 0).
//! - Physics comes from `spacetime`, colour from `color`; the scene format from `scene`.
//!
//! Modules: [`camera`] (pinhole in the observer's tetrad), [`renderer`] (the parallel
//! driver), [`adaptive`] (adaptive sampling), [`tiles`] (checkpointed bands),
//! [`reshade`] (the ray cache), [`post`] (bloom, exposure, tone curves and the
//! displayed picture). What glows is the `emission` crate's; files are `media`'s.

pub mod adaptive;
pub mod camera;
pub mod post;
pub mod renderer;
pub mod reshade;
pub mod tiles;

pub use renderer::{Channels, FateCounts, Frame, IntensityPlane, Renderer, Stats};
