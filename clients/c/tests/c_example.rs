//! Builds `examples/drape.c` with the system C compiler against the static library, and
//! `tests/header_check.cpp` with the C++ compiler against the shared library, then runs them
//! against a real `untangle serve` process.
//!
//! The daemon binary is `$UNTANGLE_BIN`, else the first of `untangle` and
//! `examples/untangle_dev` beside this test's profile directory that has a `serve` command.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn profile_dir() -> PathBuf {
    // target/<profile>/deps/c_example-<hash>
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// A library artifact: cargo leaves them in `deps/` for tests (and copies them up on `build`).
fn artifact(name: &str) -> PathBuf {
    let dir = profile_dir();
    [dir.join("deps").join(name), dir.join(name)]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{name} not built in {}", dir.display()))
}

fn has_serve(bin: &Path) -> bool {
    Command::new(bin)
        .args(["serve", "--help"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn daemon_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("UNTANGLE_BIN") {
        return PathBuf::from(p);
    }
    let dir = profile_dir();
    let candidates = [dir.join("untangle"), dir.join("examples/untangle_dev")];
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

fn session(tag: &str) -> String {
    format!("c-{}-{tag}", std::process::id())
}

struct Daemon(Child);

impl Daemon {
    fn start(session: &str) -> Daemon {
        let child = Command::new(daemon_bin())
            .args(["serve", "--session", session])
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn untangle serve");
        let deadline = Instant::now() + Duration::from_secs(20);
        let opts = untangle_client::ClientOptions::default();
        while untangle_client::Client::connect(session, opts.clone()).is_err() {
            assert!(Instant::now() < deadline, "daemon did not come up");
            std::thread::sleep(Duration::from_millis(50));
        }
        Daemon(child)
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        // SAFETY: kill(2) on our own child, not yet waited for (its pid cannot be reused).
        unsafe {
            libc::kill(self.0.id() as i32, libc::SIGTERM);
        }
        let _ = self.0.wait();
    }
}

fn compile(compiler: &str, args: &[&std::ffi::OsStr]) {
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

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_c_example_drapes_tangled_sheets_against_a_real_daemon() {
    let lib = artifact("libuntangle_c.a");
    let exe = std::env::temp_dir().join(format!("untangle-drape-{}", std::process::id()));
    let include = crate_dir().join("include");
    compile(
        "cc",
        &[
            "-std=c99".as_ref(),
            "-Wall".as_ref(),
            "-Wextra".as_ref(),
            "-Werror".as_ref(),
            "-I".as_ref(),
            include.as_os_str(),
            crate_dir().join("examples/drape.c").as_os_str(),
            lib.as_os_str(),
            "-lpthread".as_ref(),
            "-ldl".as_ref(),
            "-lm".as_ref(),
            "-o".as_ref(),
            exe.as_os_str(),
        ],
    );

    // No daemon: a clear error, exit 1.
    let lonely = session("none");
    let out = Command::new(&exe).args([&lonely, "5"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no daemon serves session"), "{err}");

    let s = session("drape");
    let _daemon = Daemon::start(&s);
    let out = Command::new(&exe).args([&s, "30"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "drape failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frames: Vec<&str> = stdout.lines().filter(|l| l.starts_with("frame ")).collect();
    assert_eq!(frames.len(), 30, "{stdout}");
    assert!(frames.iter().all(|l| l.contains("status ok")), "{stdout}");
    // The sheets start tangled, and the daemon says so.
    let first_pairs: u32 = frames[0]
        .split_whitespace()
        .skip_while(|w| *w != "pairs")
        .nth(1)
        .and_then(|w| w.parse().ok())
        .expect("pairs on the first frame line");
    assert!(first_pairs > 0, "{stdout}");
    let _ = std::fs::remove_file(&exe);
}

#[test]
fn the_header_works_from_cpp_with_the_shared_library() {
    let so = artifact("libuntangle_c.so");
    let dir = so.parent().unwrap();
    let exe = std::env::temp_dir().join(format!("untangle-hdr-{}", std::process::id()));
    let include = crate_dir().join("include");
    let rpath = format!("-Wl,-rpath,{}", dir.display());
    compile(
        "c++",
        &[
            "-std=c++11".as_ref(),
            "-Wall".as_ref(),
            "-Werror".as_ref(),
            "-I".as_ref(),
            include.as_os_str(),
            crate_dir().join("tests/header_check.cpp").as_os_str(),
            "-L".as_ref(),
            dir.as_os_str(),
            "-luntangle_c".as_ref(),
            rpath.as_ref(),
            "-o".as_ref(),
            exe.as_os_str(),
        ],
    );
    let out = Command::new(&exe).arg(session("cpp")).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let _ = std::fs::remove_file(&exe);
}
