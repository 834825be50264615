//! A session belongs to its daemon: `untangle serve` refuses a session whose services another
//! live program created with other limits, or in which it holds a port that is the daemon's.

mod common;

use common::ipc::{bin, session, wait_exit};
use iceoryx2::prelude::*;
use std::process::{Command, Stdio};
use std::time::Duration;
use untangle_proto::{services, ServiceNames};

/// Runs `untangle serve` on `session`; it must exit with an error within 20 s. Returns stderr.
fn serve_must_refuse(session: &str) -> String {
    let mut child = Command::new(bin())
        .args(["serve", "--session", session])
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn untangle serve");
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

/// The attack: corrections created first with room for two publishers, one of them a squatter
/// that would answer the client before the daemon does.
#[test]
fn corrections_created_with_room_for_a_second_publisher_are_refused() {
    let s = session("squat-limits");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let corr = services::corrections(node.service_builder(&name(&names.corrections)))
        .max_publishers(2)
        .create()
        .unwrap();
    let _forger = corr.publisher_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.corrections), "{err}");
    assert!(err.contains("max_publishers 2, the protocol's 1"), "{err}");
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

    // A publisher of answers, with the protocol's single publisher slot.
    let s = session("squat-writer");
    let names = ServiceNames::new(&s).unwrap();
    let corr = services::corrections(node.service_builder(&name(&names.corrections)))
        .create()
        .unwrap();
    let _forger = corr.publisher_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains(&names.corrections), "{err}");
    assert!(err.contains("1 live publisher(s) write it"), "{err}");

    // A notifier of the answers' wake-up.
    let s = session("squat-notifier");
    let names = ServiceNames::new(&s).unwrap();
    let ev = services::event(node.service_builder(&name(&names.corrections)))
        .create()
        .unwrap();
    let _notifier = ev.notifier_builder().create().unwrap();
    let err = serve_must_refuse(&s);
    assert!(err.contains("1 live notifier(s) use it"), "{err}");
}

/// What a client leaves is not foreign: a session whose services a live client still holds (its
/// publishers of mesh and frames, its subscriber of answers) is served.
#[test]
fn a_session_a_client_holds_is_served() {
    let s = session("client-held");
    let names = ServiceNames::new(&s).unwrap();
    let node = node();
    let mesh = services::mesh(node.service_builder(&name(&names.mesh)))
        .create()
        .unwrap();
    let _mesh_pub = mesh.publisher_builder().create().unwrap();
    let corr = services::corrections(node.service_builder(&name(&names.corrections)))
        .create()
        .unwrap();
    let _corr_sub = corr.subscriber_builder().create().unwrap();
    let mut d = common::ipc::Daemon::start(&s, None);
    assert!(d.stop().expect("the daemon stops").success());
}
