//! # emission — what glows, what absorbs, and how the gas moves
//!
//! Everything a ray meets on its way: the volumetric and thin accretion disks
//! ([`emitters`]: the volume disk with its cross-faded turbulence, the thin disk, the
//! hydrogen orbital, the transfer sum, the step observer that integrates them along a
//! ray, the plain-data tables the GPU reads), the EHT code comparison's plasma in cgs
//! units ([`formula`]), the gas's motion and redshift ([`gas`], [`shift`]), the
//! Novikov–Thorne and Page–Thorne fluxes ([`thin_disk`], [`page_thorne`]), hydrogen
//! orbitals ([`hydrogen`]), skies ([`sky`]), Perlin noise ([`noise`], its f32 lanes
//! [`noise_lanes`]), Gauss–Legendre rules ([`quadrature`]) and the one
//! emission/absorption update every emitter shares ([`transfer`]).
//!
//! A new emitter is a module here (and its WGSL twin in `gpu`). It may depend on
//! `spacetime` (the rays and the metric), `color` (blackbody light) and `scene` (its
//! keys), never on the renderer, the file formats or anything downstream of them.
//!
//! Invariants: light is linear; nothing here writes a NaN into an accumulator.

pub mod emitters;
pub mod formula;
pub mod gas;
pub mod hydrogen;
pub mod noise;
pub mod noise_lanes;
pub mod page_thorne;
pub mod quadrature;
pub mod shift;
pub mod sky;
pub mod thin_disk;
pub mod transfer;
