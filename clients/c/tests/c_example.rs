//! Builds `examples/drape.c` and `examples/from_obj.c` with the system C compiler against the static library, and
//! `tests/header_check.cpp` with the C++ compiler against the shared library, then runs them
//! against a real `untangle serve` process.
//!
//! The daemon binary is `$UNTANGLE_BIN`, else `untangle` beside this test's profile directory.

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
    // It declares its mass and time step: every answer is in physical units.
    assert!(
        frames.iter().all(|l| l.contains("units physical")),
        "{stdout}"
    );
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

/// Two 3 x 3 vertex sheets as OBJ text with quads and `v/vt/vn` corners: A flat at z = 0, B
/// upright through A's middle (they intersect).
fn crossing_sheets_obj() -> String {
    let mut obj = String::from("# two crossing sheets\nvn 0 0 1\n");
    for s in 0..2 {
        for j in 0..3 {
            for i in 0..3 {
                let (u, w) = (i as f32 / 2.0, j as f32 / 2.0);
                let p = if s == 0 {
                    [u, w, 0.0]
                } else {
                    [0.2 + 0.6 * u, 0.513, -0.43 + 0.96 * w]
                };
                obj += &format!(
                    "v {} {} {}\nvt {} {}\n",
                    p[0],
                    p[1],
                    p[2],
                    u + 2.0 * s as f32,
                    w
                );
            }
        }
    }
    for s in 0..2 {
        for j in 0..2 {
            for i in 0..2 {
                let a = 1 + 9 * s + 3 * j + i;
                let q = [a, a + 1, a + 4, a + 3];
                obj += "f";
                for c in q {
                    obj += &format!(" {c}/{c}/1");
                }
                obj += "\n";
            }
        }
    }
    obj
}

#[test]
fn the_obj_example_reads_a_file_and_runs_against_a_real_daemon() {
    let exe = build_c_program("examples/from_obj.c", "from-obj");
    let dir = std::env::temp_dir();
    let obj = dir.join(format!("untangle-from-obj-{}.obj", std::process::id()));
    std::fs::write(&obj, crossing_sheets_obj()).unwrap();

    // A face without uvs: the line is named, exit 1, before any connection.
    let bad = dir.join(format!("untangle-from-obj-bad-{}.obj", std::process::id()));
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out = Command::new(&exe).arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{}:4: cannot read", bad.display())),
        "{err}"
    );

    // No daemon: a clear error, exit 1.
    let out = Command::new(&exe)
        .args([obj.as_os_str(), session("none").as_ref(), "5".as_ref()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no daemon serves session"), "{err}");

    let s = session("from-obj");
    let _daemon = Daemon::start(&s);
    let out = Command::new(&exe)
        .args([obj.as_os_str(), s.as_ref(), "41".as_ref()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "from_obj failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 18 vertices and 8 quads, each split into 2 triangles.
    assert!(
        stdout.contains(": 18 vertices, 16 triangles, 18 uvs"),
        "{stdout}"
    );
    let frames: Vec<&str> = stdout.lines().filter(|l| l.starts_with("frame ")).collect();
    assert_eq!(frames.len(), 3, "frames 0, 20 and 40: {stdout}");
    assert!(
        frames
            .iter()
            .all(|l| l.contains("status ok") && l.contains("units physical")),
        "{stdout}"
    );
    let first_pairs: u32 = frames[0]
        .split_whitespace()
        .skip_while(|w| *w != "pairs")
        .nth(1)
        .and_then(|w| w.parse().ok())
        .expect("pairs on the first frame line");
    assert!(first_pairs > 0, "the sheets cross: {stdout}");
    assert!(stdout.contains("summary first_pairs"), "{stdout}");
    for f in [&exe, &obj, &bad] {
        let _ = std::fs::remove_file(f);
    }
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

/// Two sheets of `n x n` vertices, flat arrays as the C API takes them: A lies in z = 0 over
/// the unit square, B stands upright (x from 0.21 to 0.79, z from -0.3 to 0.3 at y = 0.513)
/// and pierces A's interior. Vertices of A first.
fn crossing_sheets(n: u32) -> (Vec<u32>, Vec<f32>, Vec<f32>) {
    let (mut tris, mut uvs, mut pos) = (vec![], vec![], vec![]);
    for s in 0..2 {
        for j in 0..n {
            for i in 0..n {
                let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
                uvs.extend([u + 2.0 * s as f32, v]);
                if s == 0 {
                    pos.extend([u, v, 0.0]);
                } else {
                    pos.extend([0.21 + 0.58 * u, 0.513, -0.3 + 0.6 * v]);
                }
                if i + 1 < n && j + 1 < n {
                    let a = s * n * n + j * n + i;
                    tris.extend([a, a + 1, a + n + 1, a, a + n + 1, a + n]);
                }
            }
        }
    }
    (tris, uvs, pos)
}

/// The corrections held, copied out through `untangle_copy_corrections` (checked against the
/// in-place records of `untangle_corrections`), with the report.
///
/// # Safety
/// `c` a live client from `untangle_connect`, used from this thread only.
unsafe fn answer(
    c: *mut untangle_c::UntangleClient,
    nv: usize,
) -> (
    untangle_c::UntangleReport,
    Vec<untangle_c::UntangleCorrection>,
) {
    use untangle_c::*;
    let mut report = UntangleReport::default();
    let (mut f, mut v, mut d, mut k) = (
        vec![0f32; 3 * nv],
        vec![0f32; 3 * nv],
        vec![0f32; 3 * nv],
        vec![0u32; nv],
    );
    // SAFETY: the caller's client; each array holds what the call writes.
    unsafe {
        assert_eq!(
            untangle_get_report(c, &mut report),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        assert_eq!(
            untangle_copy_corrections(
                c,
                f.as_mut_ptr(),
                v.as_mut_ptr(),
                d.as_mut_ptr(),
                k.as_mut_ptr(),
                nv
            ),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let mut n = 0usize;
        let ptr = untangle_corrections(c, &mut n);
        assert!(!ptr.is_null());
        assert_eq!(n, nv);
        let held = std::slice::from_raw_parts(ptr, n).to_vec();
        for (i, h) in held.iter().enumerate() {
            assert_eq!(h.force, [f[3 * i], f[3 * i + 1], f[3 * i + 2]]);
            assert_eq!(h.velocity, [v[3 * i], v[3 * i + 1], v[3 * i + 2]]);
            assert_eq!(h.displacement, [d[3 * i], d[3 * i + 1], d[3 * i + 2]]);
            assert_eq!(h.flags, k[i]);
        }
        (report, held)
    }
}

fn norm(a: [f32; 3]) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `force = m * velocity / dt` and `displacement = velocity * dt`, for every vertex (relative
/// tolerance, f32 arithmetic).
fn assert_one_correction(corr: &[untangle_c::UntangleCorrection], masses: &[f32], dt: f32) {
    for (i, (k, &m)) in corr.iter().zip(masses).enumerate() {
        for a in 0..3 {
            let f = m * k.velocity[a] / dt;
            let x = k.velocity[a] * dt;
            assert!(
                (k.force[a] - f).abs() <= 1e-3 * norm(k.force) + 1e-9,
                "vertex {i}: force {:?}, m v / dt {f} (m {m}, v {:?})",
                k.force,
                k.velocity
            );
            assert!(
                (k.displacement[a] - x).abs() <= 1e-3 * norm(k.displacement) + 1e-9,
                "vertex {i}: displacement {:?}, v dt {x} (v {:?})",
                k.displacement,
                k.velocity
            );
        }
    }
}

#[test]
fn a_mesh_with_masses_and_dt_is_answered_in_physical_units() {
    use untangle_c::*;
    let s = session("physics");
    let (tris, uvs, pos) = crossing_sheets(6);
    let (nt, nv) = (tris.len() / 3, uvs.len() / 2);
    let name = std::ffi::CString::new(s.clone()).unwrap();
    let _daemon = Daemon::start(&s);
    let mut c: *mut UntangleClient = std::ptr::null_mut();
    let none = UntanglePhysics {
        masses: std::ptr::null(),
        mass: 0.0,
        dt: 0.0,
        thickness: 0.0,
        self_contact: UNTANGLE_SELF_CONTACT_SIMULATOR,
    };
    let mut frame = 0u64;
    // SAFETY: `name` is NUL-terminated, `c` a valid out pointer; the arrays hold the counts
    // passed (`masses` nv floats); `c` is used from this thread only and freed once at the end.
    unsafe {
        assert_eq!(
            untangle_connect(name.as_ptr(), 5.0, nv, &mut c),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let mut step = |c: *mut UntangleClient| {
            frame += 1;
            assert_eq!(
                untangle_step(c, frame, pos.as_ptr(), nv),
                UNTANGLE_OK,
                "{}",
                last_error()
            );
            answer(c, nv)
        };

        // No masses: response units, no velocity.
        assert_eq!(
            untangle_set_mesh(c, tris.as_ptr(), nt, uvs.as_ptr(), nv),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let (r, corr) = step(c);
        assert!(r.intersecting_pairs > 0, "{r:?}");
        assert_eq!((r.units, r.dt), (UNTANGLE_UNITS_RESPONSE, 0.0), "{r:?}");
        assert!(corr.iter().all(|k| k.velocity == [0.0; 3]));
        assert!(corr.iter().any(|k| norm(k.force) > 0.0));

        // One mass for all and a 4 ms step: physical units, one correction in three forms,
        // bounded, momentum conserved.
        let (m, dt) = (0.001f32, 0.004f32);
        let uniform = UntanglePhysics {
            mass: m,
            dt,
            ..none
        };
        assert_eq!(
            untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &uniform),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let (r, corr) = step(c);
        assert_eq!(
            (r.status, r.units, r.dt),
            (0, UNTANGLE_UNITS_PHYSICAL, dt),
            "{r:?}"
        );
        assert!(
            corr.iter().any(|k| norm(k.velocity) > 0.0),
            "no correction: {r:?}"
        );
        assert_one_correction(&corr, &vec![m; nv], dt);
        assert!(r.max_step > 0.0 && r.max_step <= 0.25 * 1.001, "{r:?}");
        let (mut p, mut scale) = ([0f64; 3], 0f64);
        for k in &corr {
            for (p, v) in p.iter_mut().zip(k.velocity) {
                *p += f64::from(m * v);
            }
            scale += f64::from(m * norm(k.velocity));
        }
        assert!(
            p.iter().all(|x| x.abs() <= 1e-3 * scale),
            "momentum {p:?} of {scale}"
        );

        // The frame's own time step overrides the mesh's.
        assert_eq!(untangle_set_dt(c, 0.008), UNTANGLE_OK);
        let (r, corr) = step(c);
        assert_eq!((r.units, r.dt), (UNTANGLE_UNITS_PHYSICAL, 0.008), "{r:?}");
        assert_one_correction(&corr, &vec![m; nv], 0.008);
        assert_eq!(untangle_set_dt(c, 0.0), UNTANGLE_OK);

        // Masses but no time step yet: response units until a frame gives one.
        let massy = UntanglePhysics { mass: m, ..none };
        assert_eq!(
            untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &massy),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let (r, _) = step(c);
        assert_eq!(r.units, UNTANGLE_UNITS_RESPONSE, "{r:?}");
        assert_eq!(untangle_set_dt(c, dt), UNTANGLE_OK);
        let (r, _) = step(c);
        assert_eq!((r.units, r.dt), (UNTANGLE_UNITS_PHYSICAL, dt), "{r:?}");
        assert_eq!(untangle_set_dt(c, 0.0), UNTANGLE_OK);

        // One mass per vertex: sheet A pinned (0), sheet B 2 g. No correction moves A; B takes
        // the whole correction.
        let per_sheet = nv / 2;
        let masses: Vec<f32> = (0..nv)
            .map(|i| if i < per_sheet { 0.0 } else { 0.002 })
            .collect();
        let each = UntanglePhysics {
            masses: masses.as_ptr(),
            dt,
            thickness: 0.005,
            ..none
        };
        assert_eq!(
            untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &each),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let (r, corr) = step(c);
        assert_eq!((r.units, r.dt), (UNTANGLE_UNITS_PHYSICAL, dt), "{r:?}");
        assert!(corr[..per_sheet]
            .iter()
            .all(|k| k.velocity == [0.0; 3] && k.displacement == [0.0; 3]));
        assert!(
            corr[per_sheet..].iter().any(|k| norm(k.displacement) > 0.0),
            "{r:?}"
        );
        assert_one_correction(&corr[per_sheet..], &masses[per_sheet..], dt);

        // Out of range: the daemon rejects the mesh (bad_physics); the client rejects a bad
        // argument itself.
        for bad in [
            UntanglePhysics {
                mass: -1.0,
                dt,
                ..none
            },
            UntanglePhysics {
                mass: m,
                dt: 2.0,
                ..none
            },
            UntanglePhysics {
                mass: m,
                thickness: -0.1,
                ..none
            },
        ] {
            assert_eq!(
                untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &bad),
                UNTANGLE_ERR_MESH_REJECTED,
                "{bad:?}"
            );
            assert!(last_error().contains("bad_physics"), "{}", last_error());
        }
        let zeros = vec![0.0f32; nv];
        let all_pinned = UntanglePhysics {
            masses: zeros.as_ptr(),
            dt,
            ..none
        };
        assert_eq!(
            untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &all_pinned),
            UNTANGLE_ERR_MESH_REJECTED
        );
        assert!(last_error().contains("bad_physics"), "{}", last_error());
        let both = UntanglePhysics { mass: m, ..each };
        assert_eq!(
            untangle_set_mesh_with(c, tris.as_ptr(), nt, uvs.as_ptr(), nv, &both),
            UNTANGLE_ERR_BAD_ARGUMENT
        );
        assert_eq!(untangle_set_dt(c, f32::NAN), UNTANGLE_ERR_BAD_ARGUMENT);
        assert_eq!(untangle_set_dt(c, -0.001), UNTANGLE_ERR_BAD_ARGUMENT);

        // Per-corner uvs with physics.
        let corners: Vec<u32> = tris.clone();
        assert_eq!(
            untangle_set_mesh_per_corner_with(
                c,
                nv,
                tris.as_ptr(),
                corners.as_ptr(),
                nt,
                uvs.as_ptr(),
                nv,
                &uniform
            ),
            UNTANGLE_OK,
            "{}",
            last_error()
        );
        let (r, _) = step(c);
        assert_eq!((r.units, r.dt), (UNTANGLE_UNITS_PHYSICAL, dt), "{r:?}");
        untangle_free(c);
    }
}
