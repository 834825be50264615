//! The mock simulator's scenes: a square sheet above a sphere, deterministic for a given size.

use super::cloth::{Cloth, ClothSettings};

/// Names of the mock scenes.
pub const MOCK_SCENES: &[&str] = &["drape", "offset"];

/// Why a mock scene could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MockSceneError {
    #[error("unknown mock scene `{0}`: choose one of drape, offset")]
    Unknown(String),
    #[error("mock size {0} is out of range: use 4 to 1000 vertices along a side")]
    BadSize(usize),
}

/// A mock scene: the mesh sent to the daemon and the cloth that moves it.
pub struct MockScene {
    pub name: String,
    pub triangles: Vec<[u32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub cloth: Cloth,
}

impl MockScene {
    /// The scene's mesh as the analysis sees it: the cloth's current positions and the uvs,
    /// widened to f64 exactly.
    pub fn mesh(&self) -> crate::mesh::Mesh {
        crate::mesh::Mesh {
            positions: self
                .cloth
                .positions
                .iter()
                .map(|p| p.map(f64::from))
                .collect(),
            uvs: self.uvs.iter().map(|u| u.map(f64::from)).collect(),
            triangles: self.triangles.clone(),
            tri_uvs: self.triangles.clone(),
        }
    }
}

/// Builds scene `name` with `size` vertices along a side and the default cloth settings.
pub fn build(name: &str, size: usize) -> Result<MockScene, MockSceneError> {
    build_with(name, size, ClothSettings::default())
}

/// Builds scene `name` with `size` vertices along a side and the given cloth settings.
///
/// - `drape`: a 2 x 2 sheet dropped onto a sphere of radius 0.45 slightly off its centre; the
///   skirt buckles into folds that pass through each other.
/// - `offset`: the sheet dropped with the sphere under one quarter: most of it slides off and
///   folds over itself.
pub fn build_with(
    name: &str,
    size: usize,
    settings: ClothSettings,
) -> Result<MockScene, MockSceneError> {
    if !(4..=1000).contains(&size) {
        return Err(MockSceneError::BadSize(size));
    }
    let (shift, height) = match name {
        "drape" => ([0.031f32, 0.017f32], 0.6f32),
        "offset" => ([0.55, 0.42], 0.6),
        _ => return Err(MockSceneError::Unknown(name.to_string())),
    };
    let n = size;
    let side = 2.0f32;
    let spacing = side / (n - 1) as f32;
    let mut positions = Vec::with_capacity(n * n);
    let mut uvs = Vec::with_capacity(n * n);
    let mut grid = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
            // A small deterministic ripple breaks the symmetry of the fall.
            let ripple = 0.01 * ((i * 7 + j * 13) % 11) as f32 / 11.0;
            positions.push([
                (u - 0.5) * side + shift[0],
                (v - 0.5) * side + shift[1],
                height + ripple,
            ]);
            uvs.push([u, v]);
            grid.push([i as i32, j as i32]);
        }
    }
    let mut triangles = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32 + 1, a + n as u32);
            if (i + j) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    let cloth = Cloth::new(settings, positions, &triangles, grid, spacing);
    Ok(MockScene {
        name: name.to_string(),
        triangles,
        uvs,
        cloth,
    })
}
