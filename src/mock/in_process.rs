//! The mock's loop without the IPC: the cloth and the daemon's frame processor
//! ([`GiaProcessor`]) in one process. The daemon hands the mock's f32 positions to the processor
//! as they arrive, with the physics the mesh declared ([`FrameProcessor::set_physics`]) and each
//! frame's time step ([`FrameProcessor::set_frame_dt`]), and answers its corrections and flags;
//! this does the same, so its frames are the two-process run's frames
//! (`tests/it/mock_convergence.rs` checks it), in a fraction of the time: for sweeping the
//! response's settings (`examples/mock_sweep.rs`) and the convergence matrix.

use super::cloth::External;
use super::scene::MockScene;
use crate::mesh::Topology;
use crate::response::{Masses, Physics, ResponseSettings, SelfContact};
use crate::serve::{FrameProcessor, GiaProcessor};

/// Why an in-process run stopped.
#[derive(Debug, thiserror::Error)]
pub enum InProcessError {
    #[error("the mock scene's mesh is invalid: {0}")]
    Mesh(String),
    #[error("frame {frame}: the daemon's processor rejected it: {message}")]
    Frame { frame: u64, message: String },
}

/// What an in-process run does; the cloth's own settings (mass, time step, collision) are the
/// scene's (`build_scene_with`, or `MockOptions::build_scene`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InProcessOptions {
    pub frames: u64,
    /// Apply the corrections and flags (false: the `--no-untangle` baseline).
    pub untangle: bool,
    /// Declare the cloth's masses, time step and thickness and apply the velocities (false:
    /// `--no-physics`, response-unit forces).
    pub physics: bool,
}

/// The physics the mock declares for `scene`, widened from the f32 the client sends.
pub fn declared_physics(scene: &MockScene) -> Physics {
    let s = &scene.cloth.settings;
    Physics {
        masses: Masses::Uniform(f64::from(s.vertex_mass)),
        dt: f64::from(s.dt),
        thickness: f64::from(scene.cloth.thickness_world()),
        self_contact: if s.self_collision {
            SelfContact::Simulator
        } else {
            SelfContact::Daemon
        },
    }
}

/// Runs `frames` frames of `scene` against a [`GiaProcessor`] with `settings`, with physics,
/// applying its corrections and flags when `untangle` (else none). Returns the intersecting
/// pairs of every frame, as the daemon reports them.
pub fn run_in_process(
    scene: &mut MockScene,
    frames: u64,
    untangle: bool,
    settings: &ResponseSettings,
) -> Result<Vec<u32>, InProcessError> {
    run_in_process_with(
        scene,
        &InProcessOptions {
            frames,
            untangle,
            physics: true,
        },
        settings,
    )
}

/// [`run_in_process`] with all its options.
pub fn run_in_process_with(
    scene: &mut MockScene,
    opts: &InProcessOptions,
    settings: &ResponseSettings,
) -> Result<Vec<u32>, InProcessError> {
    let nv = scene.cloth.positions.len();
    // (The processor loads every frame's positions into it.)
    let mut mesh = scene.mesh();
    let topo = Topology::build(&mesh).map_err(|e| InProcessError::Mesh(e.to_string()))?;
    let mut processor = GiaProcessor::with_settings(settings.clone());
    processor.set_mesh(&mesh, &topo);
    if opts.physics {
        processor.set_physics(&declared_physics(scene));
    }
    let (mut forces, mut velocities, mut flags) =
        (vec![[0.0f32; 3]; nv], vec![[0.0f32; 3]; nv], vec![0u32; nv]);
    let mut flat = Vec::with_capacity(3 * nv);
    let mut pairs = Vec::with_capacity(opts.frames.min(1 << 20) as usize);
    for frame in 0..opts.frames {
        // The frame as the daemon receives it: x, y, z per vertex, f32, and its time step.
        flat.clear();
        flat.extend(scene.cloth.positions.iter().flatten());
        if opts.physics {
            processor.set_frame_dt(f64::from(scene.cloth.settings.dt));
        }
        let out =
            processor
                .process(&flat, &mut mesh, &topo)
                .map_err(|e| InProcessError::Frame {
                    frame,
                    message: e.to_string(),
                })?;
        pairs.push(out.intersecting_pairs);
        if opts.untangle {
            forces.fill([0.0; 3]);
            velocities.fill([0.0; 3]);
            flags.fill(0);
            for c in &out.corrections {
                let i = c.vertex as usize;
                forces[i] = c.value.force;
                velocities[i] = c.value.velocity;
                flags[i] = c.value.flags;
            }
        }
        scene.cloth.step_with(External::of(
            opts.untangle,
            opts.physics,
            &forces,
            &velocities,
            &flags,
        ));
    }
    Ok(pairs)
}
