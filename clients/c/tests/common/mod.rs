//! What the C client's integration tests share: finding the built libraries and the daemon
//! binary, compiling a C program against the static library, and starting and stopping a real
//! `untangle serve`.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `target/<profile>`, from this test's own path (`target/<profile>/deps/<test>-<hash>`).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// A library artifact: cargo leaves them in `deps/` for tests (and copies them up on `build`).
pub fn artifact(name: &str) -> PathBuf {
    let dir = profile_dir();
    [dir.join("deps").join(name), dir.join(name)]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{name} not built in {}", dir.display()))
}

/// This crate's directory.
pub fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn has_serve(bin: &Path) -> bool {
    Command::new(bin)
        .args(["serve", "--help"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The daemon binary: `$UNTANGLE_BIN`, else `untangle` beside this test's profile directory (it
/// must have a `serve` command).
pub fn daemon_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("UNTANGLE_BIN") {
        return PathBuf::from(p);
    }
    let dir = profile_dir();
    let candidates = [dir.join("untangle")];
    candidates
        .iter()
        .find(|p| has_serve(p))
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "no daemon binary with a `serve` command among {candidates:?}: build it \
                 (`cargo build --workspace --all-targets`) or set UNTANGLE_BIN"
            )
        })
}

/// A session name of this test process.
pub fn session(tag: &str) -> String {
    format!("c-{}-{tag}", std::process::id())
}

/// Runs `compiler` with `args`; a failure shows its errors.
pub fn compile(compiler: &str, args: &[&OsStr]) {
    let out = Command::new(compiler)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run {compiler}: {e}"));
    assert!(
        out.status.success(),
        "{compiler} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Compiles the C99 program `source` (a path under this crate) against the static library, with
/// every warning an error, into a temporary executable named after `tag`.
pub fn build_c_program(source: &str, tag: &str) -> PathBuf {
    let lib = artifact("libuntangle_c.a");
    let exe = std::env::temp_dir().join(format!("untangle-{tag}-{}", std::process::id()));
    let include = crate_dir().join("include");
    let src = crate_dir().join(source);
    compile(
        "cc",
        &[
            "-std=c99".as_ref(),
            "-Wall".as_ref(),
            "-Wextra".as_ref(),
            "-Werror".as_ref(),
            "-I".as_ref(),
            include.as_os_str(),
            src.as_os_str(),
            lib.as_os_str(),
            "-lpthread".as_ref(),
            "-ldl".as_ref(),
            "-lm".as_ref(),
            "-o".as_ref(),
            exe.as_os_str(),
        ],
    );
    exe
}

/// Starts `untangle serve --session session` (quiet).
pub fn spawn_daemon(session: &str) -> Child {
    let bin = daemon_bin();
    Command::new(&bin)
        .args(["serve", "--session", session])
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {} serve: {e}", bin.display()))
}

/// Waits until a client can open the session's services (20 s at most); fails at once if
/// `daemon` exits.
pub fn wait_ready(session: &str, daemon: &mut Child) {
    let deadline = Instant::now() + Duration::from_secs(20);
    let opts = untangle_client::ClientOptions::default();
    while let Err(e) = untangle_client::Client::connect(session, opts.clone()) {
        if let Ok(Some(status)) = daemon.try_wait() {
            panic!("the daemon exited with {status}");
        }
        assert!(
            Instant::now() < deadline,
            "the daemon did not open its services: {e} (a binary older than the protocol crate? \
             rebuild it)"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Stops a daemon with SIGTERM (killing it after 10 s).
pub fn stop(mut child: Child) {
    // SAFETY: kill(2) on our own child, not yet waited for (its pid cannot have been reused).
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// A daemon stopped when dropped.
pub struct Daemon(Option<Child>);

impl Daemon {
    /// Starts one and waits until its services are open.
    pub fn start(session: &str) -> Daemon {
        let mut child = spawn_daemon(session);
        wait_ready(session, &mut child);
        Daemon(Some(child))
    }

    /// Stops it now.
    pub fn stop(&mut self) {
        if let Some(child) = self.0.take() {
            stop(child);
        }
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        self.stop();
    }
}
