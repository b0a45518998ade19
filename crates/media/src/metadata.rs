//! What every image file says about itself: the resolved scene, the program and the
//! back end that rendered it (PNG text chunks, EXR attributes, FITS header cards; read
//! back by `crate::output::read_metadata`). A module of its own so that every format
//! (`output`, `fits`, `movie`) uses it and none uses another for it.

use scene::Scene;

/// The program that writes the files, as their `Software` entry (every crate of the
/// workspace shares the version of the `gargantua` binary).
pub const SOFTWARE: &str = concat!("gargantua ", env!("CARGO_PKG_VERSION"));
/// PNG iTXt keyword and EXR attribute name of the resolved scene TOML.
pub const SCENE_KEY: &str = "gargantua:scene";
/// PNG iTXt keyword and EXR attribute name of the back end that rendered the image.
pub const BACKEND_KEY: &str = "gargantua:backend";

/// What an image file says about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageMetadata {
    /// The resolved scene as TOML (as `gargantua scene` prints it): the image's actual
    /// size, spp, overrides and, for an animation frame, its time.
    pub scene: String,
    /// "gargantua VERSION" ([`SOFTWARE`]).
    pub software: String,
    /// What rendered it: `cpu`, `cpu, ray cache (tolerance T)`, `gpu: DEVICE`.
    pub backend: String,
}

impl ImageMetadata {
    /// The metadata of an image of `scene` rendered by `backend`.
    pub fn new(scene: &Scene, backend: impl Into<String>) -> ImageMetadata {
        ImageMetadata {
            scene: scene.resolved().to_toml(),
            software: SOFTWARE.to_string(),
            backend: backend.into(),
        }
    }
}
