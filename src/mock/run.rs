//! The mock simulator's loop, coupled to the daemon through `untangle-client` exactly as an
//! external simulator would be: send the mesh, then each frame publish the positions, wait for
//! the corrections, apply them and honour the CCD flags, step.
//!
//! With physics (the default) the mesh declares the cloth's vertex mass, frame time step and
//! collision thickness (`Client::set_mesh_with`), every frame declares the time step again, and
//! the answer's `velocity` is added to the vertex velocities as sent (the cloth is
//! velocity-based; see `cloth`). `physics: false` (`--no-physics`) declares nothing: the daemon
//! answers in response units and the mock applies `force` with its `force_gain`, as before.
//! Whatever was declared, the mock applies what the answer's `units` says it carries.

use super::cloth::{ClothSettings, External};
use super::record::{Record, RecordError, Recorder};
use super::scene::{build_with, MockScene, MockSceneError};
use super::summary::{FrameLine, Summary, SummaryBuilder};
use std::path::Path;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use untangle_client::{units, Client, ClientError, ClientOptions, Mass, Physics, SelfContact};

/// Options of a mock run.
#[derive(Clone, Debug)]
pub struct MockOptions {
    pub session: String,
    pub scene: String,
    /// Vertices along a side.
    pub size: usize,
    pub frames: u64,
    /// Frames per second to aim for (0: as fast as the daemon answers).
    pub rate_hz: f64,
    /// Apply the daemon's corrections (false: the baseline that stays tangled).
    pub untangle: bool,
    /// Record the stream here.
    pub record: Option<PathBuf>,
    /// Draw the first tangled frame (paths and inside regions, `crate::render`) to this PNG.
    pub picture: Option<PathBuf>,
    /// How long to keep trying to reach the daemon at start.
    pub connect_timeout: Duration,
    /// How long to wait for each answer.
    pub answer_timeout: Duration,
    /// Mass of each vertex, kg.
    pub vertex_mass: f32,
    /// Time step of one frame, seconds.
    pub dt: f32,
    /// Vertex-triangle self-collision after the drop (false: `--no-collision`, the weak
    /// repulsion of before for the whole run).
    pub collision: bool,
    /// Seconds of simulated time before self-collision switches on.
    pub collision_after: f32,
    /// Collision thickness in grid spacings.
    pub thickness: f32,
    /// Declare masses, time step and thickness to the daemon (false: `--no-physics`, response
    /// units).
    pub physics: bool,
}

impl MockOptions {
    /// The cloth settings these options ask for (the rest default).
    pub fn cloth_settings(&self) -> ClothSettings {
        ClothSettings {
            vertex_mass: self.vertex_mass,
            dt: self.dt,
            self_collision: self.collision,
            collision_after: self.collision_after,
            thickness: self.thickness,
            ..ClothSettings::default()
        }
    }

    /// The scene these options ask for.
    pub fn build_scene(&self) -> Result<MockScene, MockSceneError> {
        build_with(&self.scene, self.size, self.cloth_settings())
    }
}

impl Default for MockOptions {
    fn default() -> Self {
        let c = ClothSettings::default();
        MockOptions {
            session: "demo".into(),
            scene: "drape".into(),
            size: 24,
            frames: 600,
            rate_hz: 0.0,
            untangle: true,
            record: None,
            picture: None,
            connect_timeout: Duration::from_secs(10),
            answer_timeout: Duration::from_secs(5),
            vertex_mass: c.vertex_mass,
            dt: c.dt,
            collision: c.self_collision,
            collision_after: c.collision_after,
            thickness: c.thickness,
            physics: true,
        }
    }
}

/// Why a mock run stopped.
#[derive(Debug, thiserror::Error)]
pub enum MockError {
    #[error(transparent)]
    Scene(#[from] MockSceneError),
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("cannot draw the first tangled frame to {path}: {message}")]
    Picture { path: String, message: String },
}

/// Analyses the cloth as it is and draws it to `path` (PNG).
fn draw_picture(scene: &MockScene, path: &Path) -> Result<(), MockError> {
    let err = |message: String| MockError::Picture {
        path: path.display().to_string(),
        message,
    };
    let mesh = scene.mesh();
    let analysis = crate::gia::analyze(&mesh).map_err(|e| err(e.to_string()))?;
    let png = crate::render::render_png(&mesh, &analysis, &crate::render::RenderOptions::default())
        .map_err(|e| err(e.to_string()))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    }
    std::fs::write(path, png).map_err(|e| err(e.to_string()))
}

/// Connects to `session`, retrying until `timeout` (the daemon may still be starting).
pub fn connect_with_retry(
    session: &str,
    options: ClientOptions,
    timeout: Duration,
) -> Result<Client, ClientError> {
    let deadline = Instant::now() + timeout;
    loop {
        match Client::connect(session, options.clone()) {
            Ok(c) => return Ok(c),
            Err(ClientError::NoDaemon { .. }) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => return Err(e),
        }
    }
}

/// Runs the mock; `on_frame` sees every frame's line.
pub fn run_mock(
    opts: &MockOptions,
    mut on_frame: impl FnMut(&FrameLine),
) -> Result<Summary, MockError> {
    let mut scene = opts.build_scene()?;
    let nv = scene.cloth.positions.len();
    let mut client = connect_with_retry(
        &opts.session,
        ClientOptions {
            timeout: opts.answer_timeout,
            expected_vertices: nv,
        },
        opts.connect_timeout,
    )?;
    // Without self-collision of its own, the cloth is kept apart by the daemon (as
    // `declared_physics` declares it in process).
    let self_contact = if scene.cloth.settings.self_collision {
        SelfContact::Simulator
    } else {
        SelfContact::Daemon
    };
    if opts.physics {
        let physics = Physics {
            mass: Mass::Uniform(scene.cloth.settings.vertex_mass),
            dt: scene.cloth.settings.dt,
            thickness: scene.cloth.thickness_world(),
            self_contact,
        };
        client.set_mesh_with(&scene.triangles, &scene.uvs, &physics)?;
        client.set_dt(scene.cloth.settings.dt);
    } else {
        client.set_mesh(&scene.triangles, &scene.uvs)?;
    }
    let mut recorder = match &opts.record {
        Some(path) => {
            let mut r = Recorder::create(path, &scene.name)?;
            let declared = opts.physics;
            r.write(&Record::Mesh {
                triangles: scene.triangles.clone(),
                uvs: scene.uvs.clone(),
                mass: if declared {
                    scene.cloth.settings.vertex_mass
                } else {
                    0.0
                },
                dt: if declared {
                    scene.cloth.settings.dt
                } else {
                    0.0
                },
                thickness: if declared {
                    scene.cloth.thickness_world()
                } else {
                    0.0
                },
                self_contact: if declared { self_contact.code() } else { 0 },
            })?;
            Some(r)
        }
        None => None,
    };
    let mut summary = SummaryBuilder::new(&scene.name, nv, opts.untangle);
    let mut forces = vec![[0.0f32; 3]; nv];
    let mut velocities = vec![[0.0f32; 3]; nv];
    let mut flags = vec![0u32; nv];
    let mut picture = opts.picture.clone();
    let period = (opts.rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / opts.rate_hz));
    let start = Instant::now();
    for frame in 0..opts.frames {
        if let Some(r) = recorder.as_mut() {
            r.write(&Record::Frame {
                frame,
                positions: scene.cloth.positions.clone(),
            })?;
        }
        let t0 = Instant::now();
        let answer = client.step(frame, &scene.cloth.positions)?;
        let rtt = (answer.received_at() - t0).as_secs_f64() * 1e3;
        let h = *answer.header();
        let ok = answer.is_ok();
        let max_force = answer
            .corrections()
            .iter()
            .map(|c| {
                (c.force[0] * c.force[0] + c.force[1] * c.force[1] + c.force[2] * c.force[2]).sqrt()
            })
            .fold(0.0f32, f32::max);
        let physical = h.units == units::PHYSICAL;
        if ok && opts.untangle {
            for (((f, v), g), c) in forces
                .iter_mut()
                .zip(velocities.iter_mut())
                .zip(flags.iter_mut())
                .zip(answer.corrections())
            {
                *f = c.force;
                *v = c.velocity;
                *g = c.flags;
            }
        } else {
            forces.iter_mut().for_each(|f| *f = [0.0; 3]);
            velocities.iter_mut().for_each(|f| *f = [0.0; 3]);
            flags.iter_mut().for_each(|g| *g = 0);
        }
        let line = FrameLine {
            frame,
            status: answer.status().map_or("unknown", |s| s.name()).to_string(),
            intersecting_pairs: h.intersecting_pairs,
            flagged_vertices: h.flagged_vertices,
            round_trip_ms: rtt,
            analysis_ms: h.timings_ms[6],
            max_force,
        };
        drop(answer);
        if ok && h.intersecting_pairs > 0 {
            if let Some(path) = picture.take() {
                draw_picture(&scene, &path)?;
            }
        }
        summary.add(&line, h.frames_skipped);
        on_frame(&line);
        scene.cloth.step_with(External::of(
            opts.untangle,
            physical,
            &forces,
            &velocities,
            &flags,
        ));
        if let Some(p) = period {
            let due = start + p * (frame as u32 + 1);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }
    if let Some(r) = recorder {
        r.finish()?;
    }
    Ok(summary.finish())
}
