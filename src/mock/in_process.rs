//! The mock's loop without the IPC: the cloth and the daemon's frame processor
//! ([`GiaProcessor`]) in one process. The daemon hands the mock's f32 positions to the processor
//! as they arrive and answers its f32 forces and flags; this does the same, so its frames are the
//! two-process run's frames (`tests/mock_convergence.rs` checks it), in a fraction of the time: for
//! sweeping the response's settings (`examples/mock_sweep.rs`).

use super::scene::MockScene;
use crate::mesh::Topology;
use crate::response::ResponseSettings;
use crate::serve::{FrameProcessor, GiaProcessor};

/// Why an in-process run stopped.
#[derive(Debug, thiserror::Error)]
pub enum InProcessError {
    #[error("the mock scene's mesh is invalid: {0}")]
    Mesh(String),
    #[error("frame {frame}: the daemon's processor rejected it: {message}")]
    Frame { frame: u64, message: String },
}

/// Runs `frames` frames of `scene` against a [`GiaProcessor`] with `settings`, applying its
/// forces and flags when `untangle` (else none, the `--no-untangle` baseline). Returns the
/// intersecting pairs of every frame, as the daemon reports them.
pub fn run_in_process(
    scene: &mut MockScene,
    frames: u64,
    untangle: bool,
    settings: &ResponseSettings,
) -> Result<Vec<u32>, InProcessError> {
    let nv = scene.cloth.positions.len();
    // (The processor loads every frame's positions into it.)
    let mut mesh = scene.mesh();
    let topo = Topology::build(&mesh).map_err(|e| InProcessError::Mesh(e.to_string()))?;
    let mut processor = GiaProcessor::with_settings(settings.clone());
    processor.set_mesh(&mesh, &topo);
    let (mut forces, mut flags) = (vec![[0.0f32; 3]; nv], vec![0u32; nv]);
    let mut flat = Vec::with_capacity(3 * nv);
    let mut pairs = Vec::with_capacity(frames.min(1 << 20) as usize);
    for frame in 0..frames {
        // The frame as the daemon receives it: x, y, z per vertex, f32.
        flat.clear();
        flat.extend(scene.cloth.positions.iter().flatten());
        let out =
            processor
                .process(&flat, &mut mesh, &topo)
                .map_err(|e| InProcessError::Frame {
                    frame,
                    message: e.to_string(),
                })?;
        pairs.push(out.intersecting_pairs);
        if untangle {
            forces.copy_from_slice(&out.forces);
            flags.copy_from_slice(&out.flags);
        }
        scene
            .cloth
            .step(untangle.then_some((&forces[..], &flags[..])));
    }
    Ok(pairs)
}
