//! Built-in scenes: tangled cloth meshes of every path kind, the benchmark sheets and the default
//! demo scene. Each scene is a function of its size, deterministic.

use crate::mesh::Mesh;

/// Why a scene could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error("unknown scene `{0}` (try `untangle scene --list`)")]
    Unknown(String),
    #[error("scene `{name}` needs a size of at least {min}, got {size}")]
    TooSmall {
        name: &'static str,
        min: usize,
        size: usize,
    },
}

/// Names of the built-in scenes.
pub const NAMES: &[&str] = &[];

/// Builds scene `name`; `size` is its resolution (grid vertices along a side), `None` the default.
pub fn build(name: &str, _size: Option<usize>) -> Result<Mesh, SceneError> {
    Err(SceneError::Unknown(name.to_string()))
}
