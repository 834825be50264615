"""The client takes answers only from the session's daemon.

A session another program set up with more room than the protocol's is refused at connect, and
an answer from a node other than the one announced on ``untangle/S/daemon`` is dropped unread,
whatever the node's name.
"""

from __future__ import annotations

import ctypes
import threading
import time
from typing import Any, Dict, Optional

import iceoryx2 as iox2
import pytest

import untangle_client as uc
from untangle_client import wire

from conftest import unique_session
from meshes import grid


def _pubsub(
    node: Any, name: str, payload: Any, header: Any, qos: Any, create: bool = True, **override: int
) -> Any:
    b = node.service_builder(iox2.ServiceName.new(name)).publish_subscribe(payload)
    if header is not None:
        b = b.user_header(header)
    pubs, subs, history, buffer, borrowed, nodes = qos
    b = (
        b.max_publishers(pubs)
        .max_subscribers(override.get("max_subscribers", subs))
        .max_nodes(nodes)
        .history_size(history)
        .subscriber_max_buffer_size(buffer)
        .subscriber_max_borrowed_samples(borrowed)
        .enable_safe_overflow(wire.QoS.SAFE_OVERFLOW)
    )
    return b.create() if create else b.open()


def _event(node: Any, name: str, create: bool = True) -> Any:
    b = (
        node.service_builder(iox2.ServiceName.new(name))
        .event()
        .max_notifiers(wire.QoS.EVENT_MAX_NOTIFIERS)
        .max_listeners(wire.QoS.EVENT_MAX_LISTENERS)
        .max_nodes(wire.QoS.EVENT_MAX_NODES)
        .event_id_max_value(wire.QoS.EVENT_ID_MAX_VALUE)
    )
    return b.create() if create else b.open()


def _set_up(session: str, node_name: str, state_subscribers: Optional[int] = None, announce: bool = False) -> Dict:
    """Creates the shared services of `session` on a node named `node_name`, as a daemon would;
    with `announce`, also the announcement's one publisher (without, nobody announces)."""
    node = (
        iox2.NodeBuilder.new()
        .name(iox2.NodeName.new(node_name))
        .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
        .create(iox2.ServiceType.Ipc)
    )
    base = f"untangle/{session}/"
    extra = {} if state_subscribers is None else {"max_subscribers": state_subscribers}
    s = {
        "node": node,
        "base": base,
        "mesh": _pubsub(node, base + "mesh", iox2.Slice[ctypes.c_uint32], wire.MeshHeader, wire.QoS.MESH),
        "state": _pubsub(
            node, base + "state", iox2.Slice[ctypes.c_float], wire.StateHeader, wire.QoS.STATE, **extra
        ),
    }
    s["daemon"] = _pubsub(node, base + "daemon", wire.DaemonInfo, None, wire.QoS.DAEMON)
    s["announcer"] = s["daemon"].publisher_builder().create() if announce else None
    for ev in ("mesh", "state", "control"):
        s["ev_" + ev] = _event(node, base + ev)
    return s


def test_a_session_with_room_for_a_second_frame_reader_is_refused() -> None:
    session = unique_session("limits")
    _services = _set_up(session, "squatter", state_subscribers=2)
    tri, uv = grid(3)
    with pytest.raises(uc.ForeignSessionError) as e:
        with uc.Client(session=session, timeout=1.0) as c:
            c.set_mesh(tri, uv)
    assert f"untangle/{session}/state" in str(e.value)
    assert "max_subscribers 2, the protocol's 1" in str(e.value)


def _forge(services: Dict, stop: threading.Event, sent: list) -> None:
    """Acknowledges every mesh it reads with status ok on the sender's answer channel, as the
    daemon would (announcing itself first, when it holds the announcement's publisher)."""
    mesh_sub = services["mesh"].subscriber_builder().create()
    node, base = services["node"], services["base"]
    channels = []
    while not stop.is_set():
        m = mesh_sub.receive()
        if m is None:
            time.sleep(0.002)
            continue
        got = wire.MeshHeader.from_buffer_copy(
            ctypes.string_at(m.user_header_ptr, ctypes.sizeof(wire.MeshHeader))
        )
        del m
        if services["announcer"] is not None:
            info = wire.DaemonInfo(wire.MAGIC, wire.PROTOCOL_VERSION, 1, 0)
            services["announcer"].send_copy(info)
        own = f"{base}client/{got.client_id:08x}/corrections"
        corr = _pubsub(
            node, own, iox2.Slice[wire.VertexCorrection], wire.CorrectionsHeader, wire.QoS.CORRECTIONS, create=False
        )
        ev = _event(node, own, create=False)
        corr_pub = corr.publisher_builder().initial_max_slice_len(1).create()
        notify = ev.notifier_builder().create()

        h = wire.CorrectionsHeader()
        h.magic = wire.MAGIC
        h.version = wire.PROTOCOL_VERSION
        h.generation = got.generation
        h.frame = wire.MESH_ACK_FRAME
        h.answer = wire.ANSWER_MESH
        h.status = 0
        sample = corr_pub.loan_slice_uninit(1)
        ctypes.memmove(sample.user_header_ptr, ctypes.addressof(h), ctypes.sizeof(h))
        sample.assume_init().send()
        notify.notify_with_custom_event_id(iox2.EventId.new(wire.CORRECTIONS_SENT))
        sent.append(got.generation)
        channels.append((corr, ev, corr_pub, notify))
        del corr_pub, notify
    del mesh_sub, channels


@pytest.mark.parametrize(
    "node_name,announce,believed", [(wire.DAEMON_NODE_NAME, False, False), ("forger", True, True)]
)
def test_an_answer_from_another_node_than_the_daemons_is_ignored(node_name: str, announce: bool, believed: bool) -> None:
    """A program that set the session up and answers is not believed for taking the daemon's
    name; holding the announcement's one publisher (which ``untangle serve`` refuses to share)
    is what makes a node the daemon."""
    session = unique_session("forged")
    services = _set_up(session, node_name, announce=announce)
    stop, sent = threading.Event(), []
    t = threading.Thread(target=_forge, args=(services, stop, sent), daemon=True)
    t.start()
    tri, uv = grid(3)
    try:
        with uc.Client(session=session, timeout=1.0) as c:
            if believed:
                c.set_mesh(tri, uv)
            else:
                with pytest.raises(TimeoutError):
                    c.set_mesh(tri, uv)
    finally:
        stop.set()
        t.join(5)
    assert sent, "the forger answered nothing"
