//! Builds `examples/drape.c` with the system C compiler against the static library, and
//! `tests/header_check.cpp` with the C++ compiler against the shared library, then runs them
//! against a real `untangle serve` process.
//!
//! The daemon binary is `$UNTANGLE_BIN`, else the first of `untangle` and
//! `examples/untangle_dev` beside this test's profile directory that has a `serve` command.

mod common;

use common::{artifact, build_c_program, compile, crate_dir, session, Daemon};
use std::process::Command;

#[test]
fn the_c_example_drapes_tangled_sheets_against_a_real_daemon() {
    let exe = build_c_program("examples/drape.c", "drape");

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

/// A small grid: (triangles, uvs, positions), flat arrays as the C API takes them.
fn grid(n: u32) -> (Vec<u32>, Vec<f32>, Vec<f32>) {
    let (mut tris, mut uvs, mut pos) = (vec![], vec![], vec![]);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
            uvs.extend([u, v]);
            pos.extend([u, v, 0.0]);
            if i + 1 < n && j + 1 < n {
                let a = j * n + i;
                tris.extend([a, a + 1, a + n + 1, a, a + n + 1, a + n]);
            }
        }
    }
    (tris, uvs, pos)
}

fn last_error() -> String {
    // SAFETY: untangle_last_error returns a NUL-terminated string valid until the next failing
    // call on this thread; it is copied at once.
    unsafe { std::ffi::CStr::from_ptr(untangle_c::untangle_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn after_a_daemon_restart_set_mesh_resumes() {
    use untangle_c::*;
    let s = session("restart");
    let (tris, uvs, pos) = grid(6);
    let (nt, nv) = (tris.len() / 3, uvs.len() / 2);
    let name = std::ffi::CString::new(s.clone()).unwrap();
    let mut first = Daemon::start(&s);
    let mut c: *mut UntangleClient = std::ptr::null_mut();
    // SAFETY: `name` is NUL-terminated, `c` a valid out pointer; the arrays hold the counts
    // passed; `c` is used from this thread only and freed once at the end.
    unsafe {
        assert_eq!(
            untangle_connect(name.as_ptr(), 1.0, 0, &mut c),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        assert_eq!(
            untangle_set_mesh(c, tris.as_ptr(), nt, uvs.as_ptr(), nv),
            UNTANGLE_OK
        );
        assert_eq!(
            untangle_step(c, 1, pos.as_ptr(), nv),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let mut n = 0usize;
        assert!(!untangle_corrections(c, &mut n).is_null());
        assert_eq!(n, nv);
    }
    first.stop();
    // SAFETY: as above.
    unsafe {
        assert_eq!(untangle_step(c, 2, pos.as_ptr(), nv), UNTANGLE_ERR_TIMEOUT);
        assert!(last_error().contains("no answer"), "{}", last_error());
    }
    let _second = Daemon::start(&s);
    // SAFETY: as above.
    unsafe {
        // Reconnected, but the new daemon has no mesh: the client says to send it again.
        assert_eq!(
            untangle_step(c, 3, pos.as_ptr(), nv),
            UNTANGLE_ERR_NO_MESH,
            "{}",
            last_error()
        );
        assert_eq!(
            untangle_set_mesh(c, tris.as_ptr(), nt, uvs.as_ptr(), nv),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        assert_eq!(
            untangle_step(c, 4, pos.as_ptr(), nv),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let mut report = UntangleReport::default();
        assert_eq!(untangle_get_report(c, &mut report), UNTANGLE_OK);
        assert_eq!(
            (report.frame, report.status, report.vertex_count as usize),
            (4, 0, nv)
        );
        untangle_free(c);
    }
}

#[test]
fn bad_arguments_are_errors_not_crashes() {
    use untangle_c::*;
    // SAFETY: every pointer passed is null or valid; the functions must reject the nulls.
    unsafe {
        let mut c: *mut UntangleClient = std::ptr::null_mut();
        assert_eq!(
            untangle_connect(std::ptr::null(), 1.0, 0, &mut c),
            UNTANGLE_ERR_BAD_ARGUMENT
        );
        assert_eq!(
            untangle_connect(c"bad/name".as_ptr(), 1.0, 0, &mut c),
            UNTANGLE_ERR_BAD_ARGUMENT
        );
        assert_eq!(
            untangle_connect(c"x".as_ptr(), f64::NAN, 0, &mut c),
            UNTANGLE_ERR_BAD_ARGUMENT
        );
        assert!(c.is_null());
        assert_eq!(
            untangle_step(std::ptr::null_mut(), 0, std::ptr::null(), 0),
            UNTANGLE_ERR_BAD_ARGUMENT
        );
        assert!(last_error().contains("NULL"));
        assert!(untangle_corrections(std::ptr::null(), std::ptr::null_mut()).is_null());
        untangle_free(std::ptr::null_mut());
        let name = std::ffi::CStr::from_ptr(untangle_status_name(6))
            .to_str()
            .unwrap();
        assert_eq!(name, "non_finite");
        let unknown = std::ffi::CStr::from_ptr(untangle_status_name(4000))
            .to_str()
            .unwrap();
        assert_eq!(unknown, "unknown");
    }
}
