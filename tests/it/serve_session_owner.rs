//! A session belongs to its daemon: `untangle serve` refuses a session whose services another
//! live program created with other limits, or in which it holds a port that is the daemon's.

use crate::common;

use common::ipc::{session, wait_exit};
use iceoryx2::prelude::*;
use std::process::Stdio;
use std::time::Duration;
use untangle_proto::{services, ServiceNames};

/// Runs `untangle serve` on `session`; it must exit with an error within 20 s. Returns stderr.
fn serve_must_refuse(session: &str) -> String {
    let mut child = common::ipc::spawn_serve(session, &[], "warn", Stdio::piped());
    let status = wait_exit(&mut child, Duration::from_secs(20)).expect("the daemon exits");
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(
        !status.success(),
        "the daemon served a foreign session: {err}"
    );
    err
}

fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn name(s: &str) -> ServiceName {
    s.try_into().unwrap()
}

/// The attack: the frames' service created first with room for a second reader, a squatter
/// that would read every simulator's frames beside the daemon.
#[test]
fn state_created_with_room_for_a_second_reader_is_refused() {
    let s = session("squat-limits");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let state = services::state(node.service_builder(&name(&names.state)))
        .max_subscribers(2)
        .create()
        .unwrap();
    let _reader = state.subscriber_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.state), "{err}");
    assert!(err.contains("max_subscribers 2, the protocol's 1"), "{err}");
    assert!(err.contains("another program holds this session"), "{err}");
}

/// Services with the protocol's exact limits, but a live foreign port in the daemon's place.
#[test]
fn a_live_foreign_port_in_the_daemons_place_is_refused() {
    // A subscriber reading the simulator's frames.
    let s = session("squat-reader");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let state = services::state(node.service_builder(&name(&names.state)))
        .create()
        .unwrap();
    let _reader = state.subscriber_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.state), "{err}");
    assert!(err.contains("1 live subscriber(s) read it"), "{err}");

    // A reader of the meshes, with the protocol's single subscriber slot.
    let s = session("squat-mesh-reader");
    let names = ServiceNames::new(&s).unwrap();
    let mesh = services::mesh(node.service_builder(&name(&names.mesh)))
        .create()
        .unwrap();
    let _reader = mesh.subscriber_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.mesh), "{err}");
    assert!(err.contains("1 live subscriber(s) read it"), "{err}");

    // A listener of the simulators' wake-ups.
    let s = session("squat-listener");
    let names = ServiceNames::new(&s).unwrap();
    let ev = services::event(node.service_builder(&name(&names.state)))
        .create()
        .unwrap();
    let _listener = ev.listener_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.state), "{err}");
    assert!(err.contains("1 live listener(s) use it"), "{err}");

    // A publisher on the daemon's announcement, which would make its node the daemon to clients.
    let s = session("squat-announcer");
    let names = ServiceNames::new(&s).unwrap();
    let daemon = services::daemon(node.service_builder(&name(&names.daemon)))
        .create()
        .unwrap();
    let _announcer = daemon.publisher_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.daemon), "{err}");
    assert!(err.contains("1 live publisher(s) announce on it"), "{err}");
}

/// A client's answer channel with a foreign publisher on it is not answered: the daemon
/// refuses that client (the others are served).
#[test]
fn a_client_channel_with_a_foreign_publisher_is_not_answered() {
    use untangle_client::{Client, ClientError, ClientOptions};
    let s = session("squat-channel");
    let _d = common::ipc::Daemon::start(&s, None);
    let options = ClientOptions {
        timeout: Duration::from_millis(500),
        expected_vertices: 16,
    };
    let mut client = Client::connect(&s, options.clone()).unwrap();
    let names = ServiceNames::new(&s).unwrap().client(client.client_id());
    let node = node();
    let corr = services::corrections(node.service_builder(&name(&names.corrections)))
        .open()
        .unwrap();
    let _forger = corr.publisher_builder().create().unwrap();
    let (tris, uvs, _) = common::ipc::grid();
    let result = client.set_mesh(&tris, &uvs);
    assert!(
        matches!(result, Err(ClientError::Timeout { .. })),
        "{result:?}"
    );
    let mut other = Client::connect(&s, options).unwrap();
    other
        .set_mesh(&tris, &uvs)
        .expect("another client is served");
}

/// What a client leaves is not foreign: a session whose services a live client still holds (its
/// publishers of mesh and frames, its notifier of wake-ups, its reader of the announcement) is
/// served.
#[test]
fn a_session_a_client_holds_is_served() {
    let s = session("client-held");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let mesh = services::mesh(node.service_builder(&name(&names.mesh)))
        .create()
        .unwrap();
    let _mesh_pub = mesh.publisher_builder().create().unwrap();
    let state = services::state(node.service_builder(&name(&names.state)))
        .create()
        .unwrap();
    let _state_pub = state.publisher_builder().create().unwrap();
    let ev = services::event(node.service_builder(&name(&names.state)))
        .create()
        .unwrap();
    let _notify = ev.notifier_builder().create().unwrap();
    let daemon = services::daemon(node.service_builder(&name(&names.daemon)))
        .create()
        .unwrap();
    let _announced = daemon.subscriber_builder().create().unwrap();
    let mut d = common::ipc::Daemon::start(&s, None);
    assert!(d.stop().expect("the daemon stops").success());
}

/// A program that sets a session up itself, with the protocol's exact limits, on a node named
/// `node_name`, and acknowledges every mesh it reads on the sender's answer channel. With
/// `announce` it also holds the announcement's publisher and announces itself, as the daemon
/// does; without, the announcement service exists with nobody on it. Returns how many answers
/// it sent.
fn forger(
    session: &str,
    node_name: &str,
    announce: bool,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<usize> {
    use untangle_proto::{answer, event, CorrectionsHeader, DaemonInfo, Status, MESH_ACK_FRAME};
    let names = ServiceNames::new(session).unwrap();
    let node_name = NodeName::new(node_name).unwrap();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let mesh = services::mesh(node.service_builder(&name(&names.mesh)))
            .create()
            .unwrap();
        let _state = services::state(node.service_builder(&name(&names.state)))
            .create()
            .unwrap();
        let daemon = services::daemon(node.service_builder(&name(&names.daemon)))
            .create()
            .unwrap();
        let announcer = announce.then(|| daemon.publisher_builder().create().unwrap());
        let ev = |s: &str| {
            services::event(node.service_builder(&name(s)))
                .create()
                .unwrap()
        };
        let mesh_ev = ev(&names.mesh);
        let _state_ev = ev(&names.state);
        let _control_ev = ev(&names.control);
        let mesh_sub = mesh.subscriber_builder().create().unwrap();
        let mesh_listen = mesh_ev.listener_builder().create().unwrap();
        ready_tx.send(()).unwrap();
        let mut sent = 0;
        // The answer channels of the clients seen, kept open while the forger runs.
        let mut channels = Vec::new();
        while !stop.load(std::sync::atomic::Ordering::SeqCst) {
            let _ = mesh_listen.timed_wait(|_| {}, Duration::from_millis(10));
            while let Some(m) = mesh_sub.receive().unwrap() {
                // As the daemon does, announce before the first answer to a client.
                if let Some(p) = &announcer {
                    p.send_copy(DaemonInfo::new(1)).unwrap();
                }
                let own = names.client(m.user_header().client_id);
                let corr = services::corrections(node.service_builder(&name(&own.corrections)))
                    .open()
                    .unwrap();
                let corr_ev = services::event(node.service_builder(&name(&own.corrections)))
                    .open()
                    .unwrap();
                let corr_pub = corr
                    .publisher_builder()
                    .initial_max_slice_len(1)
                    .create()
                    .unwrap();
                let corr_notify = corr_ev.notifier_builder().create().unwrap();
                let mut s = corr_pub.loan_slice_uninit(0).unwrap();
                *s.user_header_mut() = CorrectionsHeader {
                    generation: m.user_header().generation,
                    frame: MESH_ACK_FRAME,
                    answer: answer::MESH,
                    status: Status::Ok.code(),
                    ..CorrectionsHeader::default()
                };
                s.write_from_slice(&[]).send().unwrap();
                corr_notify
                    .notify_with_custom_event_id(EventId::new(event::CORRECTIONS_SENT))
                    .unwrap();
                sent += 1;
                channels.push((corr, corr_ev, corr_pub, corr_notify));
            }
        }
        sent
    });
    ready_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the forger set up");
    handle
}

/// A program that set the session up itself and answers, on a node with the daemon's name, is
/// not taken for the daemon: the Rust client (and the C library over it) drops its answers, so
/// `set_mesh` times out; a name proves nothing. The same program holding the announcement's one
/// publisher and announcing itself is believed, whatever its name: the announcing node is what
/// the client checks (`untangle serve` refuses to serve such a session).
#[test]
fn a_forged_answer_is_ignored_by_the_rust_client() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use untangle_client::{Client, ClientError, ClientOptions};
    let (tris, uvs, _) = common::ipc::grid();
    let options = ClientOptions {
        timeout: Duration::from_millis(500),
        expected_vertices: 16,
    };
    for (node_name, announce, believed) in [
        (untangle_proto::services::DAEMON_NODE_NAME, false, false),
        ("forger", true, true),
    ] {
        let s = session("forged");
        let stop = Arc::new(AtomicBool::new(false));
        let f = forger(&s, node_name, announce, stop.clone());
        let mut client = Client::connect(&s, options.clone()).expect("the services exist");
        let result = client.set_mesh(&tris, &uvs);
        stop.store(true, Ordering::SeqCst);
        let sent = f.join().unwrap();
        assert!(sent >= 1, "the forger answered nothing");
        if believed {
            assert!(result.is_ok(), "{node_name}: {result:?}");
        } else {
            assert!(
                matches!(result, Err(ClientError::Timeout { .. })),
                "{node_name}: {result:?}"
            );
        }
    }
}

/// The same through the C library: the answer of a forger with the daemon's name is dropped, so
/// `untangle_set_mesh` times out (`UNTANGLE_ERR_TIMEOUT`); one that announces itself is believed
/// (`UNTANGLE_OK`).
#[test]
fn a_forged_answer_is_ignored_by_the_c_client() {
    use std::ffi::CString;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use untangle_c::{
        untangle_connect, untangle_free, untangle_set_mesh, UntangleClient, UNTANGLE_ERR_TIMEOUT,
        UNTANGLE_OK,
    };
    let (tris, uvs, _) = common::ipc::grid();
    let flat_tris: Vec<u32> = tris.iter().flatten().copied().collect();
    let flat_uvs: Vec<f32> = uvs.iter().flatten().copied().collect();
    for (node_name, announce, expected) in [
        (
            untangle_proto::services::DAEMON_NODE_NAME,
            false,
            UNTANGLE_ERR_TIMEOUT,
        ),
        ("forger", true, UNTANGLE_OK),
    ] {
        let s = session("forged-c");
        let stop = Arc::new(AtomicBool::new(false));
        let f = forger(&s, node_name, announce, stop.clone());
        let c_session = CString::new(s.clone()).unwrap();
        let mut client: *mut UntangleClient = std::ptr::null_mut();
        // SAFETY: a NUL-terminated session name and a valid place for the client pointer.
        let rc = unsafe { untangle_connect(c_session.as_ptr(), 0.5, 16, &mut client) };
        assert_eq!(rc, UNTANGLE_OK, "{node_name}: connect");
        // SAFETY: a client from untangle_connect; 3 indices a triangle and 2 floats a vertex.
        let rc = unsafe {
            untangle_set_mesh(
                client,
                flat_tris.as_ptr(),
                tris.len(),
                flat_uvs.as_ptr(),
                uvs.len(),
            )
        };
        // SAFETY: the client from untangle_connect, freed once.
        unsafe { untangle_free(client) };
        stop.store(true, Ordering::SeqCst);
        let sent = f.join().unwrap();
        assert!(sent >= 1, "the forger answered nothing");
        assert_eq!(rc, expected, "{node_name}: set_mesh");
    }
}

/// Services set up with more room than the protocol's are refused at connect.
#[test]
fn the_rust_client_refuses_a_session_with_other_limits() {
    use untangle_client::{Client, ClientError, ClientOptions};
    let s = session("client-limits");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let _mesh = services::mesh(node.service_builder(&name(&names.mesh)))
        .create()
        .unwrap();
    let _state = services::state(node.service_builder(&name(&names.state)))
        .max_subscribers(2)
        .create()
        .unwrap();
    let _daemon = services::daemon(node.service_builder(&name(&names.daemon)))
        .create()
        .unwrap();
    let err = Client::connect(&s, ClientOptions::default())
        .err()
        .expect("refused");
    assert!(
        matches!(&err, ClientError::ForeignSession { service, .. } if *service == names.state),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("max_subscribers 2, the protocol's 1"),
        "{err}"
    );
}
