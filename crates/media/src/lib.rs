//! # media — pictures into files, and files back into scenes
//!
//! The formats a render is written in and read back from: PNG (8-bit sRGB, the scene
//! and program version in its text chunks) and EXR (linear float channels) with the
//! metadata every file carries ([`metadata`]), written atomically ([`output`]); FITS
//! images of I_ν in cgs ([`fits`]); animations as GIF, APNG or ffmpeg videos
//! ([`movie`]).
//!
//! It depends on `render` (the film, `Frame`, and the displayed picture of
//! `render::display`), `emission` (the plasma's physical scale), `scene` and the format
//! crates; nothing of it depends back on `media` but the front ends (CLI, viewer,
//! Python).

pub mod fits;
pub mod metadata;
pub mod movie;
pub mod output;
