//! `untangle mock`: the bundled cloth simulator, coupled to a daemon like an external simulator.

use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::mock::{run_mock, ClothSettings, FrameLine, MockError, MockOptions, Summary};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Run the bundled mock simulator against `untangle serve --session NAME`.
#[derive(clap::Args, Debug, Clone)]
pub struct MockArgs {
    /// Session of the daemon to couple to.
    #[arg(long)]
    pub session: String,
    /// Scene: drape (a sheet onto a sphere) or offset (the sphere under one corner).
    #[arg(long, default_value = "drape")]
    pub scene: String,
    /// Vertices along a side of the sheet.
    #[arg(long, default_value_t = 24)]
    pub size: usize,
    /// Frames to simulate.
    #[arg(long, default_value_t = 600)]
    pub frames: u64,
    /// Frames per second to aim for (0: as fast as answers come).
    #[arg(long, default_value_t = 0.0)]
    pub rate: f64,
    /// Ignore the daemon's corrections (the baseline that stays tangled).
    #[arg(long)]
    pub no_untangle: bool,
    /// One JSON object per frame and a final summary object, on stdout.
    #[arg(long)]
    pub json: bool,
    /// Record the stream (mesh and frames, bincode 2) to this file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Draw the first tangled frame (paths, inside regions) to this PNG.
    #[arg(long)]
    pub picture: Option<PathBuf>,
    /// Seconds to wait for each answer (and for the daemon at start).
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
    #[command(flatten)]
    pub cloth: ClothArgs,
}

/// The cloth's physics and collision (shared by `untangle mock` and `untangle demo`).
#[derive(clap::Args, Debug, Clone)]
pub struct ClothArgs {
    /// Mass of each vertex, kg (declared to the daemon).
    #[arg(long, default_value_t = ClothSettings::default().vertex_mass)]
    pub vertex_mass: f32,
    /// Time step of one frame, seconds (declared to the daemon).
    #[arg(long, default_value_t = ClothSettings::default().dt)]
    pub dt: f32,
    /// No self-collision: only the weak vertex/vertex repulsion, for the whole run (declared to
    /// the daemon as `self_contact` daemon: it keeps the layers apart).
    #[arg(long)]
    pub no_collision: bool,
    /// Seconds of simulated time the cloth falls with self-collision off (the drop that
    /// tangles it) before collision switches on.
    #[arg(long, default_value_t = ClothSettings::default().collision_after)]
    pub collision_after: f32,
    /// Collision thickness, in grid spacings.
    #[arg(long, default_value_t = ClothSettings::default().thickness)]
    pub thickness: f32,
    /// Declare no masses or time step: corrections in response units, applied as forces.
    #[arg(long)]
    pub no_physics: bool,
}

impl ClothArgs {
    /// Checks the values (exit 2 on a bad one).
    pub fn check(&self) -> Result<(), String> {
        let ok = |x: f32| x.is_finite() && x > 0.0;
        if !ok(self.vertex_mass) {
            return Err(format!(
                "--vertex-mass {} must be > 0 (kg)",
                self.vertex_mass
            ));
        }
        if !(ok(self.dt) && self.dt <= 1.0) {
            return Err(format!("--dt {} must be in (0, 1] seconds", self.dt));
        }
        if !(self.collision_after.is_finite() && self.collision_after >= 0.0) {
            return Err(format!(
                "--collision-after {} must be >= 0",
                self.collision_after
            ));
        }
        if !(self.thickness.is_finite() && self.thickness >= 0.0 && self.thickness < 1.0) {
            return Err(format!(
                "--thickness {} must be in [0, 1) grid spacings",
                self.thickness
            ));
        }
        Ok(())
    }

    /// The arguments again, for a child `untangle mock`.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec![
            "--vertex-mass".to_string(),
            self.vertex_mass.to_string(),
            "--dt".to_string(),
            self.dt.to_string(),
            "--collision-after".to_string(),
            self.collision_after.to_string(),
            "--thickness".to_string(),
            self.thickness.to_string(),
        ];
        if self.no_collision {
            a.push("--no-collision".to_string());
        }
        if self.no_physics {
            a.push("--no-physics".to_string());
        }
        a
    }
}

/// Prints a frame line: JSON, a live line on a terminal, or nothing.
pub(crate) fn print_line(line: &FrameLine, json: bool, live: bool) {
    let mut out = std::io::stdout().lock();
    if json {
        let _ = writeln!(out, "{}", serde_json::to_string(line).unwrap_or_default());
    } else if live {
        let _ = write!(
            out,
            "\rframe {:>6}  intersecting pairs {:>6}  flagged {:>6}  round trip {:>7.3} ms  {:<12}",
            line.frame,
            line.intersecting_pairs,
            line.flagged_vertices,
            line.round_trip_ms,
            line.status
        );
        let _ = out.flush();
    }
}

/// Prints the summary: a JSON object or a short table.
pub(crate) fn print_summary(s: &Summary, json: bool, live: bool) {
    let mut out = std::io::stdout().lock();
    if json {
        let _ = writeln!(out, "{}", serde_json::to_string(s).unwrap_or_default());
        return;
    }
    if live {
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "{} frames of `{}` ({} vertices, untangling {}): intersecting pairs final {}, max {}; skipped {}, bad {}; round trip p50 {:.3} ms, p99 {:.3} ms",
        s.frames,
        s.scene,
        s.vertices,
        if s.untangle { "on" } else { "off" },
        s.final_intersecting_pairs,
        s.max_intersecting_pairs,
        s.skipped,
        s.bad,
        s.round_trip_ms_p50,
        s.round_trip_ms_p99
    );
}

/// Runs the mock. Exit 0 when every frame was answered, 2 on a bad scene or size, 1 when the
/// daemon cannot be reached or stops answering (a timeout, never a hang).
pub fn run(args: &MockArgs) -> ExitCode {
    crate::serve::init_tracing("warn");
    if let Err(e) = args.cloth.check() {
        return fail(e, EXIT_BAD_INPUT);
    }
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let opts = MockOptions {
        session: args.session.clone(),
        scene: args.scene.clone(),
        size: args.size,
        frames: args.frames,
        rate_hz: args.rate,
        untangle: !args.no_untangle,
        record: args.record.clone(),
        picture: args.picture.clone(),
        connect_timeout: timeout.max(Duration::from_secs(10)),
        answer_timeout: timeout,
        vertex_mass: args.cloth.vertex_mass,
        dt: args.cloth.dt,
        collision: !args.cloth.no_collision,
        collision_after: args.cloth.collision_after,
        thickness: args.cloth.thickness,
        physics: !args.cloth.no_physics,
    };
    let live = !args.json && std::io::stdout().is_terminal();
    match run_mock(&opts, |line| print_line(line, args.json, live)) {
        Ok(summary) => {
            print_summary(&summary, args.json, live);
            ExitCode::SUCCESS
        }
        Err(e @ MockError::Scene(_)) => fail(e, EXIT_BAD_INPUT),
        Err(e) => {
            if live {
                println!();
            }
            fail(e, EXIT_FAILURE)
        }
    }
}
