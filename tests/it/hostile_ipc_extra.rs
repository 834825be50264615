//! Hostile samples over IPC from a raw iceoryx2 publisher, the cases
//! `serve_e2e.rs` does not send: zero-area triangles (repeated corners in a mesh sample, and
//! collinear or coincident corners in a state frame), and headers that claim more vertices or
//! triangles than the daemon's limit over a short payload. Each gets an error status naming the
//! reason, is counted, and the daemon answers the next good sample.

use crate::common;

use common::ipc::{grid, mesh_words, session, status_name, vm_rss_kib, Daemon, RawPeer};
use untangle_proto::{uv_mode, MeshHeader, StateHeader};

#[test]
fn zero_area_triangles_get_an_error_status_naming_the_triangle_and_are_counted() {
    let s = session("zero-area");
    let d = Daemon::start(&s, None);
    let mut client = d.client();
    let raw = RawPeer::open(&s);
    let (tris, uvs, pos) = grid();

    // A mesh sample whose triangle 3 repeats a corner: zero area whatever the positions.
    let mut bad = tris.clone();
    bad[3] = [1, 1, 4];
    let (st, reason) = raw.send_mesh(
        MeshHeader::new(11, 9, 8, 9, uv_mode::PER_VERTEX),
        &mesh_words(&bad, &uvs),
    );
    assert_eq!(status_name(st), "invalid_mesh", "{reason}");
    assert!(reason.contains("zero area"), "{reason}");
    assert!(reason.contains("triangle 3"), "{reason}");

    // The same raw publisher's good mesh is then accepted, and its frames answered.
    let (st, reason) = raw.send_mesh(
        MeshHeader::new(13, 9, 8, 9, uv_mode::PER_VERTEX),
        &mesh_words(&tris, &uvs),
    );
    assert_eq!(status_name(st), "ok", "{reason}");
    let flat: Vec<f32> = pos.iter().flatten().copied().collect();
    let frame = |f| StateHeader::new(13, f, 9, f as u32, 0);
    assert_eq!(status_name(raw.send_state(frame(1), &flat).0), "ok");

    // A state frame that makes triangle 0 ([0, 1, 4]) degenerate: vertex 4 moved onto the line
    // through vertices 0 and 1 (collinear, decided exactly).
    let mut collinear = flat.clone();
    collinear[12..15].copy_from_slice(&[0.5, 0.0, 0.0]);
    let (st, reason) = raw.send_state(frame(2), &collinear);
    assert_eq!(status_name(st), "invalid_mesh", "{reason}");
    assert!(reason.contains("zero area"), "{reason}");
    assert!(reason.contains("triangle 0"), "{reason}");

    // Two corners at the same point: vertex 4 onto vertex 0.
    let mut coincident = flat.clone();
    coincident[12..15].copy_from_slice(&[0.0, 0.0, 0.0]);
    let (st, reason) = raw.send_state(frame(3), &coincident);
    assert_eq!(status_name(st), "invalid_mesh", "{reason}");
    assert!(reason.contains("zero area"), "{reason}");

    // A sliver that is not degenerate (vertex 4 a hair off that line, and lifted) is a valid frame.
    let mut sliver = flat.clone();
    sliver[12..15].copy_from_slice(&[0.5, 1e-6, 0.3]);
    let (st, reason) = raw.send_state(frame(4), &sliver);
    assert_eq!(status_name(st), "ok", "{reason}");

    // The daemon kept serving: the next good frame is answered.
    assert_eq!(status_name(raw.send_state(frame(5), &flat).0), "ok");

    let stats = raw.stats();
    assert_eq!((stats.meshes_in, stats.meshes_bad), (2, 1), "{stats:?}");
    assert_eq!(
        (stats.frames_in, stats.bad, stats.answered),
        (5, 2, 3),
        "{stats:?}"
    );

    // And a client's own mesh and frames still work.
    client.set_mesh(&tris, &uvs).unwrap();
    let a = client.step(0, &pos).unwrap();
    assert!(a.is_ok(), "{}", a.reason());
}

#[test]
fn headers_claiming_more_than_the_limit_over_a_short_payload_are_refused_before_allocating() {
    let s = session("claims");
    let d = Daemon::start(
        &s,
        Some("[limits]\nmax_vertices = 1000\nmax_triangles = 2000\n"),
    );
    let raw = RawPeer::open(&s);
    let (tris, uvs, pos) = grid();
    let good = mesh_words(&tris, &uvs);
    let rss0 = vm_rss_kib(d.pid());

    // Mesh headers claiming far more than the limit (up to u32::MAX) over a 9-vertex payload.
    for (generation, nv, nt, what) in [
        (21u64, 1001u32, 8u32, "vertices"),
        (23, u32::MAX, 8, "vertices"),
        (25, 9, u32::MAX, "triangles"),
    ] {
        let (st, reason) = raw.send_mesh(
            MeshHeader::new(generation, nv, nt, nv.min(9), uv_mode::PER_CORNER),
            &good,
        );
        assert_eq!(status_name(st), "mesh_too_large", "{reason}");
        assert!(reason.contains(what), "{reason}");
        assert!(reason.contains("limit"), "{reason}");
    }
    // Within the limits but claiming more than the payload holds.
    let (st, reason) = raw.send_mesh(
        MeshHeader::new(27, 900, 1800, 900, uv_mode::PER_VERTEX),
        &good,
    );
    assert_eq!(status_name(st), "payload_size_mismatch", "{reason}");

    // State frames whose header claims more vertices than the mesh (and than the limit) over a
    // short payload.
    let (st, reason) = raw.send_mesh(MeshHeader::new(29, 9, 8, 9, uv_mode::PER_VERTEX), &good);
    assert_eq!(status_name(st), "ok", "{reason}");
    let flat: Vec<f32> = pos.iter().flatten().copied().collect();
    for (f, nv) in [(1u64, 1001u32), (2, u32::MAX)] {
        let (st, reason) = raw.send_state(StateHeader::new(29, f, nv, f as u32, 0), &flat[..6]);
        assert_eq!(status_name(st), "vertex_count_mismatch", "{reason}");
        assert!(reason.contains(&nv.to_string()), "{reason}");
    }
    let (st, reason) = raw.send_state(StateHeader::new(29, 3, 9, 3, 0), &flat);
    assert_eq!(status_name(st), "ok", "{reason}");

    // Nothing sized by those headers was allocated: 4e9 vertices would be tens of GiB.
    let rss1 = vm_rss_kib(d.pid());
    assert!(
        rss1 < rss0 + 64 * 1024,
        "the daemon grew from {rss0} KiB to {rss1} KiB"
    );
    let stats = raw.stats();
    assert_eq!((stats.meshes_in, stats.meshes_bad), (5, 4), "{stats:?}");
    assert_eq!(
        (stats.frames_in, stats.bad, stats.answered),
        (3, 2, 1),
        "{stats:?}"
    );
}

/// What one client could get wrong without harming anyone: a mesh of generation 0 (the wire's
/// "none held") is refused with its own status; a sequence number that jumps by four billion
/// does not add four billion to the skipped counter; a frame numbered `u64::MAX` is answered as
/// a frame, told apart from a mesh's answer by the header's `answer` field.
#[test]
fn generation_zero_sequence_jumps_and_the_last_frame_number_are_handled() {
    use untangle_proto::answer;
    let s = session("small-ones");
    let _d = Daemon::start(&s, None);
    let raw = RawPeer::open(&s);
    let (tris, uvs, pos) = grid();
    let words = mesh_words(&tris, &uvs);

    let (st, reason) = raw.send_mesh(MeshHeader::new(0, 9, 8, 9, uv_mode::PER_VERTEX), &words);
    assert_eq!(status_name(st), "bad_generation", "{reason}");
    assert!(reason.contains("generation 0"), "{reason}");

    raw.publish_mesh(MeshHeader::new(7, 9, 8, 9, uv_mode::PER_VERTEX), &words);
    let ack = raw.answer_header(7, None);
    assert_eq!(status_name(ack.status), "ok", "{}", ack.reason());
    assert_eq!(ack.answer, answer::MESH);

    let flat: Vec<f32> = pos.iter().flatten().copied().collect();
    assert_eq!(
        status_name(raw.send_state(StateHeader::new(7, 1, 9, 1, 0), &flat).0),
        "ok"
    );
    assert_eq!(
        status_name(
            raw.send_state(StateHeader::new(7, 2, 9, 0xFFFF_FFFE, 0), &flat)
                .0
        ),
        "ok"
    );
    assert_eq!(
        status_name(
            raw.send_state(StateHeader::new(7, 3, 9, 0xFFFF_FFFF, 0), &flat)
                .0
        ),
        "ok"
    );
    let stats = raw.stats();
    assert!(stats.skipped < 1000, "skipped {}", stats.skipped);

    raw.publish_state(StateHeader::new(7, u64::MAX, 9, 1, 0), &flat);
    let last = raw.answer_header(7, Some(u64::MAX));
    assert_eq!(last.answer, answer::FRAME);
    assert_eq!(status_name(last.status), "ok", "{}", last.reason());
    assert_eq!(last.vertex_count, 9);
}
