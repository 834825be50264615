//! `untangle demo`: a daemon and the mock simulator as two processes, the run shown live, the
//! summary at the end.

use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, Stdio};

/// Start `untangle serve` and `untangle mock` as two processes and show the cloth tangling and
/// being untangled.
#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Session name (default: `demo-<pid>`).
    #[arg(long)]
    pub session: Option<String>,
    /// Mock scene: drape or offset.
    #[arg(long, default_value = "drape")]
    pub scene: String,
    /// Vertices along a side.
    #[arg(long, default_value_t = 24)]
    pub size: usize,
    /// Frames to simulate.
    #[arg(long, default_value_t = 600)]
    pub frames: u64,
    /// Frames per second (0: as fast as answers come).
    #[arg(long, default_value_t = 60.0)]
    pub rate: f64,
    /// Ignore the corrections (the baseline).
    #[arg(long)]
    pub no_untangle: bool,
    /// JSON lines instead of the live line.
    #[arg(long)]
    pub json: bool,
    /// Save the whole stream (mesh and frames, bincode 2) for `untangle replay`.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Where to draw the first tangled frame (PNG).
    #[arg(long, default_value = "out/demo-first-tangle.png")]
    pub picture: PathBuf,
    /// Draw no picture.
    #[arg(long)]
    pub no_picture: bool,
    #[command(flatten)]
    pub cloth: super::mock::ClothArgs,
    /// The daemon's view (its flags are handed to `untangle serve`).
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
}

/// Stops the daemon (SIGTERM, then waits) however the demo ends.
struct DaemonGuard(Option<Child>);

impl DaemonGuard {
    fn stop(&mut self) -> Option<std::process::ExitStatus> {
        let mut child = self.0.take()?;
        if let Ok(pid) = i32::try_from(child.id()) {
            // SAFETY: kill(2) on our own child's pid, which we have not yet waited for, so the
            // pid cannot have been reused.
            unsafe {
                libc::kill(pid, libc::SIGTERM);
            }
        }
        child.wait().ok()
    }
}

impl Drop for DaemonGuard {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Runs the demo. Exit 0 when the mock ran to the end and the daemon stopped cleanly.
pub fn run(args: &DemoArgs) -> ExitCode {
    if let Err(e) = args.cloth.check() {
        return fail(e, EXIT_BAD_INPUT);
    }
    if args.view.wanted() && !cfg!(feature = "rerun") {
        return fail(crate::view::ViewError::NotBuilt, EXIT_BAD_INPUT);
    }
    // The daemon writes the recording: a path it cannot write is said here, before it starts.
    if let Some(path) = &args.view.rerun {
        if let Err(e) = std::fs::File::create(path) {
            let e = crate::view::ViewError::File {
                path: path.display().to_string(),
                message: e.to_string(),
            };
            return fail(e, EXIT_BAD_INPUT);
        }
    }
    match demo(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e, EXIT_FAILURE),
    }
}

fn demo(args: &DemoArgs) -> Result<(), Box<dyn std::error::Error>> {
    let exe = std::env::current_exe()?;
    let session = args
        .session
        .clone()
        .unwrap_or_else(|| format!("demo-{}", std::process::id()));
    if !args.json {
        println!(
            "untangle demo: daemon `untangle serve --session {session}` + simulator `untangle mock --scene {} --size {} {}` ({} frames)",
            args.scene,
            args.size,
            args.cloth.to_args().join(" "),
            args.frames
        );
    }
    let daemon = Command::new(&exe)
        .args(["serve", "--session", &session])
        .args(args.view.to_args())
        .env(
            "RUST_LOG",
            std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".to_string()),
        )
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()?;
    let mut guard = DaemonGuard(Some(daemon));
    let mut mock = Command::new(&exe);
    mock.args(["mock", "--session", &session, "--scene", &args.scene])
        .args(["--size", &args.size.to_string()])
        .args(["--frames", &args.frames.to_string()])
        .args(["--rate", &args.rate.to_string()])
        .args(args.cloth.to_args());
    if args.no_untangle {
        mock.arg("--no-untangle");
    }
    if args.json {
        mock.arg("--json");
    }
    if let Some(r) = &args.record {
        mock.arg("--record").arg(r);
    }
    if !args.no_picture {
        let _ = std::fs::remove_file(&args.picture);
        mock.arg("--picture").arg(&args.picture);
    }
    let status = mock.stdin(Stdio::null()).status()?;
    let daemon_status = guard.stop();
    if !status.success() {
        return Err(format!("the mock simulator failed ({status})").into());
    }
    if let Some(s) = daemon_status {
        if !s.success() {
            return Err(format!("the daemon exited with {s}").into());
        }
    }
    if !args.json {
        if !args.no_picture && args.picture.exists() {
            println!("first tangled frame drawn to {}", args.picture.display());
        }
        if let Some(r) = &args.record {
            println!(
                "recorded to {}: replay with `untangle replay {} --session NAME`",
                r.display(),
                r.display()
            );
        }
        if let Some(f) = &args.view.rerun {
            println!(
                "Rerun recording written to {}: open it with `rerun {}` (rerun-sdk {})",
                f.display(),
                f.display(),
                crate::view::RERUN_VERSION
            );
        }
    }
    Ok(())
}
