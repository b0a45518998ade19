//! # spacetime — metrics, observers and null geodesics
//!
//! The physics of light paths and nothing else: it depends on no other crate of ours
//! (physics never imports rendering, files or wgpu), only on num-dual, ellip and strsim.
//!
//! Geometric units throughout: G = c = 1, lengths and times in units of the mass M
//! (or of whatever length the parameters are given in). Coordinates are Cartesian
//! (t, x, y, z) — Kerr–Schild for the Kerr–Newman family, isotropic for the Ellis
//! wormhole — so the polar axis is never singular and the horizon can be crossed.
//!
//! Invariants every part of this crate keeps:
//! - Rays are integrated in Hamiltonian form, H = ½ g^{μν} p_μ p_ν = 0, with the
//!   covariant momentum; no Christoffel symbols are needed.
//! - The integrator never returns NaN: every ray ends with a [`Fate`], `Error` with a
//!   reason included.
//! - This crate knows nothing of images, files or GPUs.
//!
//! Module map: [`kerr_newman`], [`ellis`], [`custom`] (user-typed metrics, with the
//! expression language in [`expr`]) are the metrics; [`Spacetime`] is the closed enum
//! dispatching over them; [`orbits`] has circular orbits; [`observer`] builds tetrads;
//! [`launch`] turns image-plane coordinates into initial momenta; [`integrate`] is the
//! Dormand–Prince integrator and the ray driver; [`kerr_rays`] follows Kerr rays in
//! closed form instead (Gralla & Lupsasca 2020), with [`elliptic`] its special functions.

pub mod custom;
pub mod elliptic;
pub mod ellis;
pub mod equatorial;
pub mod expr;
pub mod integrate;
pub mod kerr_newman;
pub mod kerr_rays;
pub mod launch;
pub mod linalg;
pub mod observer;
pub mod orbits;
mod spacetime;
pub mod suggest;

pub use integrate::{
    trace, trace_many, Fate, FateKind, NullObserver, PathRecorder, RayResult, RayState,
    StepObserver, TraceOptions, DORMAND_PRINCE,
};
pub use launch::{CameraPlacement, LaunchError};
pub use orbits::Direction;
pub use spacetime::{
    Boundaries, Capture, Conserved, CustomSpacetime, InsideFate, Spacetime, SpacetimeError,
    Termination, CAPTURE_SLACK, DEGENERATE_THROAT,
};
