//! Corrections in physical units over IPC, through the Rust client: a simulator that declares
//! its masses and time step gets one correction per vertex in three consistent forms, bounded
//! and momentum-conserving; bad physics is refused with `bad_physics` and the next good frame is
//! served; a simulator that declares nothing gets response units, and the header says so; who keeps
//! the cloth from passing through itself is declared, and the answer counts what the daemon kept
//! apart.

use crate::common;

use common::ipc::{mesh_words, session, status_name, Daemon, RawPeer, TestMesh};
use untangle_client::{ClientError, Mass, Physics, SelfContact};
use untangle_proto::{self_contact, units, uv_mode, MeshHeader, Status, MESH_ACK_FRAME};

/// The built-in default scene (two sheets tangled through each other), as a client sends it.
fn tangled() -> TestMesh {
    let m = untangle::scenes::build("default", None).unwrap();
    assert!(m.tri_uvs == m.triangles, "per-vertex uvs");
    let pos = m.positions.iter().map(|p| p.map(|x| x as f32)).collect();
    let uvs = m.uvs.iter().map(|u| u.map(|x| x as f32)).collect();
    (m.triangles.clone(), uvs, pos)
}

/// Mean edge length at each vertex.
fn local_edges(tris: &[[u32; 3]], pos: &[[f32; 3]]) -> Vec<f64> {
    let mut edges: Vec<(u32, u32)> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let (mut sum, mut n) = (vec![0.0f64; pos.len()], vec![0u32; pos.len()]);
    for (a, b) in edges {
        let (p, q) = (pos[a as usize], pos[b as usize]);
        let l = (0..3)
            .map(|k| ((p[k] - q[k]) as f64).powi(2))
            .sum::<f64>()
            .sqrt();
        for v in [a, b] {
            sum[v as usize] += l;
            n[v as usize] += 1;
        }
    }
    sum.iter()
        .zip(&n)
        .map(|(s, &c)| s / c.max(1) as f64)
        .collect()
}

#[test]
fn declared_masses_and_step_give_bounded_physical_corrections() {
    let s = session("phys");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = tangled();
    let h = local_edges(&tris, &pos);
    let (mass, dt) = (2.5e-4f32, 1.0f32 / 120.0);
    client
        .set_mesh_with(
            &tris,
            &uvs,
            &Physics {
                mass: Mass::Uniform(mass),
                dt,
                thickness: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
    let answer = client.step(0, &pos).unwrap();
    assert!(answer.is_ok(), "{}", answer.reason());
    let hd = *answer.header();
    assert!(hd.intersecting_pairs > 0);
    assert_eq!(hd.units, units::PHYSICAL);
    assert_eq!(hd.dt, dt);
    assert!(
        hd.max_step > 0.0 && hd.max_step <= 0.25 * (1.0 + 1e-5),
        "{}",
        hd.max_step
    );
    let mut momentum = [0.0f64; 3];
    let mut scale = 0.0f64;
    let mut moved = 0;
    for (v, c) in answer.corrections().iter().enumerate() {
        let d = c.displacement.map(f64::from);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        assert!(
            len <= 0.25 * h[v] * (1.0 + 1e-5),
            "vertex {v}: {len} of {}",
            h[v]
        );
        moved += usize::from(len > 0.0);
        for k in 0..3 {
            let vel = f64::from(c.velocity[k]);
            assert!((vel * dt as f64 - d[k]).abs() <= 1e-5 * d[k].abs().max(1e-12));
            let f = f64::from(c.force[k]);
            let want = mass as f64 * vel / dt as f64;
            assert!(
                (f - want).abs() <= 1e-5 * want.abs().max(1e-20),
                "{f} {want}"
            );
            momentum[k] += mass as f64 * vel;
            scale += (mass as f64 * vel).abs();
        }
    }
    assert!(moved > 0);
    assert!(
        momentum.iter().all(|p| p.abs() <= 1e-5 * scale),
        "{momentum:?}"
    );
    drop(answer);
    // A frame may change the time step.
    client.set_dt(0.002);
    let answer = client.step(1, &pos).unwrap();
    assert_eq!(answer.header().dt, 0.002);
    assert_eq!(answer.header().units, units::PHYSICAL);
    // The path is the same: it is followed (stalled, since nothing moved).
    assert!(answer.header().tracked_paths > 0);
    assert_eq!(answer.header().oldest_path_frames, 2);
}

#[test]
fn a_simulator_that_declares_nothing_is_answered_in_response_units() {
    let s = session("resp");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = tangled();
    client.set_mesh(&tris, &uvs).unwrap();
    let answer = client.step(0, &pos).unwrap();
    assert!(answer.is_ok());
    assert_eq!(answer.header().units, units::RESPONSE);
    assert_eq!(answer.header().dt, 0.0);
    assert!(answer.corrections().iter().any(|c| c.force != [0.0; 3]));
    assert!(answer.corrections().iter().all(|c| c.velocity == [0.0; 3]));
}

#[test]
fn bad_physics_is_refused_by_name_and_the_next_good_frame_is_served() {
    let s = session("badphys");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let (tris, uvs, pos) = tangled();
    let nv = pos.len();
    for (physics, why) in [
        (
            Physics {
                mass: Mass::Uniform(-1.0),
                dt: 0.01,
                thickness: 0.0,
                ..Default::default()
            },
            "mass",
        ),
        (
            Physics {
                mass: Mass::PerVertex(vec![0.0; nv]),
                dt: 0.01,
                thickness: 0.0,
                ..Default::default()
            },
            "pinned",
        ),
        (
            Physics {
                mass: Mass::Uniform(1e-3),
                dt: 2.0,
                thickness: 0.0,
                ..Default::default()
            },
            "time step",
        ),
        (
            Physics {
                mass: Mass::Uniform(1e-3),
                dt: 0.01,
                thickness: f32::NAN,
                ..Default::default()
            },
            "thickness",
        ),
    ] {
        match client.set_mesh_with(&tris, &uvs, &physics) {
            Err(ClientError::MeshRejected { status, reason }) => {
                assert_eq!(status, "bad_physics", "{reason}");
                assert!(reason.contains(why), "{reason}");
            }
            other => panic!("{physics:?} accepted: {:?}", other.map(|_| ())),
        }
    }
    // A good mesh with per-vertex masses, some pinned, then a frame with a bad time step.
    let mut masses = vec![1e-3f32; nv];
    masses[..nv / 2].iter_mut().for_each(|m| *m = 0.0);
    client
        .set_mesh_with(
            &tris,
            &uvs,
            &Physics {
                mass: Mass::PerVertex(masses.clone()),
                dt: 0.004,
                thickness: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
    client.set_dt(-1.0);
    let bad = client.step(5, &pos).unwrap();
    let reason = bad.reason();
    assert_eq!(status_name(bad.header().status), "bad_physics", "{reason}");
    assert!(reason.contains("time step"), "{reason}");
    drop(bad);
    client.set_dt(0.0);
    let ok = client.step(6, &pos).unwrap();
    assert_eq!(ok.header().status, Status::Ok.code());
    drop(ok);
    let answer = client.step(7, &pos).unwrap();
    assert!(answer.is_ok());
    assert_eq!(answer.header().dt, 0.004);
    for (v, c) in answer.corrections().iter().enumerate() {
        if masses[v] == 0.0 {
            assert_eq!(c.displacement, [0.0; 3], "pinned vertex {v} moved");
            assert_eq!(c.force, [0.0; 3]);
        }
    }
    assert!(answer.corrections()[nv / 2..]
        .iter()
        .any(|c| c.displacement != [0.0; 3]));
    assert_ne!(answer.header().frame, MESH_ACK_FRAME);
}

#[test]
fn self_contact_is_declared_and_kept_apart_is_answered() {
    let s = session("selfc");
    let d = Daemon::start(&s, None);
    let (tris, uvs, pos) = tangled();
    let nv = pos.len();
    // An unknown declaration is refused by name.
    let raw = RawPeer::open(&s);
    let mut h = MeshHeader::new(
        41,
        nv as u32,
        tris.len() as u32,
        uvs.len() as u32,
        uv_mode::PER_VERTEX,
    );
    h.self_contact = 7;
    let (st, reason) = raw.send_mesh(h, &mesh_words(&tris, &uvs));
    assert_eq!(status_name(st), "bad_physics", "{reason}");
    assert!(reason.contains("self_contact 7"), "{reason}");
    h.self_contact = self_contact::DAEMON;
    let (st, reason) = raw.send_mesh(h, &mesh_words(&tris, &uvs));
    assert_eq!(st, Status::Ok.code(), "{reason}");
    drop(raw);
    let mut client = d.client();
    for contact in [SelfContact::Simulator, SelfContact::Daemon] {
        let physics = Physics {
            mass: Mass::Uniform(1e-3),
            dt: 0.004,
            self_contact: contact,
            ..Default::default()
        };
        client.set_mesh_with(&tris, &uvs, &physics).unwrap();
        for frame in 0..3 {
            let answer = client.step(frame, &pos).unwrap();
            assert!(answer.is_ok(), "{contact:?}: {}", answer.reason());
            assert!(answer.kept_apart() as usize <= nv);
            if contact == SelfContact::Simulator {
                assert_eq!(answer.kept_apart(), 0);
            }
        }
    }
}

/// Two 9 x 9 sheets, B falling onto A: at frame 0 B is 0.1 above A, at frame 1 0.04 (edges
/// 0.25), so the next step would carry it through. B is offset in x and y so its vertices lie
/// over A's triangles.
fn falling_layers(z: f32) -> TestMesh {
    let n = 9u32;
    let (mut tris, mut uvs, mut pos) = (Vec::new(), Vec::new(), Vec::new());
    for (sheet, dz, dx, du) in [(0u32, 0.0f32, 0.0f32, 0.0f32), (1, z, 0.1, 1.5)] {
        let v0 = sheet * n * n;
        for j in 0..n {
            for i in 0..n {
                let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
                pos.push([2.0 * u + dx, 2.0 * v + 0.7 * dx, dz]);
                uvs.push([u + du, v]);
            }
        }
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let id = |i: u32, j: u32| v0 + j * n + i;
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    (tris, uvs, pos)
}

#[test]
fn a_simulator_without_self_collision_has_its_layers_kept_apart() {
    let s = session("keep");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let nb = 81;
    for contact in [SelfContact::Daemon, SelfContact::Simulator] {
        let (tris, uvs, _) = falling_layers(0.1);
        let physics = Physics {
            mass: Mass::Uniform(1e-3),
            dt: 0.01,
            self_contact: contact,
            ..Default::default()
        };
        client.set_mesh_with(&tris, &uvs, &physics).unwrap();
        let mut last = None;
        for (frame, z) in [(0u64, 0.1f32), (1, 0.04)] {
            let (_, _, pos) = falling_layers(z);
            let answer = client.step(frame, &pos).unwrap();
            assert!(answer.is_ok(), "{}", answer.reason());
            assert_eq!(answer.intersecting_pairs(), 0);
            last = Some(answer);
        }
        let answer = last.unwrap();
        let c = answer.corrections();
        if contact == SelfContact::Daemon {
            assert!(answer.kept_apart() > 40, "{}", answer.kept_apart());
            // B is pushed up, A down, as velocities and as forces alike, and B's inner
            // vertices (over A) all of them.
            assert!(c[..nb].iter().all(|v| v.velocity[2] <= 0.0));
            assert!(c[nb..].iter().all(|v| v.velocity[2] >= 0.0));
            let up = c[nb..].iter().filter(|v| v.velocity[2] > 0.0).count();
            assert!(up >= 49, "{up} of B's vertices pushed up");
            let p: f64 = c.iter().map(|v| 1e-3 * v.velocity[2] as f64).sum();
            let g: f64 = c.iter().map(|v| (1e-3 * v.velocity[2] as f64).abs()).sum();
            assert!(p.abs() <= 1e-5 * g, "momentum {p} of {g}");
            assert!(c.iter().all(|v| v.flags == 0), "nothing is flagged");
        } else {
            assert_eq!(answer.kept_apart(), 0);
            assert!(c.iter().all(|v| v.velocity == [0.0; 3]));
        }
    }
}
