"""The Python client of ``untangle serve``: one connection to one session's daemon."""

from __future__ import annotations

import ctypes
import secrets
import time
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

import iceoryx2 as iox2
import numpy as np

from . import wire

_CONNECT_RETRY_S = 0.05

# iceoryx2 warns on stderr that it found no config file (it uses its defaults, as the daemon
# does); keep its log to errors unless the user chose a level (IOX2_LOG_LEVEL).
iox2.set_log_level_from_env_or(iox2.LogLevel.Error)


class UntangleError(Exception):
    """Base class of the errors this client raises besides ``TimeoutError`` and ``ValueError``."""


class NoDaemonError(UntangleError, TimeoutError):
    """No daemon serves the session (its services do not exist), within the timeout.

    A subclass of ``TimeoutError``: waiting for a daemon that never comes is a timeout.
    """


class MeshRejectedError(UntangleError, ValueError):
    """The daemon rejected the mesh; ``status`` and ``reason`` say why."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(f"the daemon rejected the mesh: {status}: {reason}")
        self.status = status
        self.reason = reason


class ForeignSessionError(UntangleError):
    """The session's services were set up by another program than an untangle daemon.

    The message names the service and what differs. Stop that program or pick another session.
    """


class ProtocolError(UntangleError):
    """The daemon sent a sample that breaks the protocol (a bug in the daemon; please report)."""


class _ArrayView:
    """Exposes raw memory to numpy through the array interface (no copy)."""

    __slots__ = ("__array_interface__",)

    def __init__(self, ptr: int, typestr: str, shape: Tuple[int, ...], writable: bool) -> None:
        self.__array_interface__ = {
            "version": 3,
            "data": (ptr, not writable),
            "typestr": typestr,
            "shape": shape,
        }


def _view(ptr: int, dtype: Any, shape: Tuple[int, ...], writable: bool) -> np.ndarray:
    """A numpy array over ``ptr`` (memory that must outlive the array)."""
    dt = np.dtype(dtype)
    if dt.fields is not None:
        raw = np.asarray(_ArrayView(ptr, "|V%d" % dt.itemsize, shape, writable))
        return raw.view(dt)
    return np.asarray(_ArrayView(ptr, dt.str, shape, writable))


@dataclass
class StepResult:
    """The daemon's answer to one frame.

    ``forces``, ``velocities``, ``displacements`` and ``flags`` are views into one copy of the
    corrections payload, taken before the shared-memory sample is released: they stay valid as
    long as the result is kept. When ``status`` is not ``"ok"`` they are zero (the payload is
    empty), so code that applies them blindly does nothing harmful.

    With ``report["units"] == "physical"`` (the mesh gave masses, and the mesh or the frame a
    time step) the three vectors are one correction in three forms: apply exactly one of them,
    once, this step. With ``"response"`` the forces are in the daemon's response units and the
    velocities are zero.
    """

    frame: int
    """The frame answered: the one asked for, or a newer one when the daemon skipped it."""
    generation: int
    status: str
    """``"ok"``, or the protocol's name of the error (``"non_finite"``, ``"unknown_generation"``...)."""
    reason: str
    """Why the status is not ok (empty when ok)."""
    forces: np.ndarray
    """(V, 3) float32: force to add to each vertex for this one step (mass unit x world unit /
    s^2 in physical units), for force-based integrators."""
    velocities: np.ndarray
    """(V, 3) float32: the same correction as a velocity change (world unit / s), for
    velocity-based integrators; zero in response units."""
    displacements: np.ndarray
    """(V, 3) float32: the same correction as a position change (world units), for
    position-based integrators (added to this step's predicted positions)."""
    flags: np.ndarray
    """(V,) uint32: nonzero = switch continuous collision detection off for this vertex."""
    report: Dict[str, Any] = field(default_factory=dict)
    """``intersecting_pairs``, ``segments``, ``path_counts`` (by kind), ``flagged_vertices``,
    ``frames_skipped``, ``timings_ms`` (by stage), ``units`` (``"physical"`` or
    ``"response"``), ``dt`` (seconds the corrections are for; 0 in response units),
    ``tracked_paths``, ``shrinking_paths``, ``stalled_paths``, ``oldest_path_frames`` (frames),
    ``settling_vertices``, ``max_step`` (the largest displacement in local edge lengths),
    ``kept_apart`` (vertices the daemon pushed apart to keep the cloth from passing through
    itself; 0 unless the mesh declared ``self_contact="daemon"``) and ``roundtrip_ms`` (this
    client's clock)."""

    @property
    def ok(self) -> bool:
        """Whether the frame was analysed."""
        return self.status == "ok"


def _report(h: wire.CorrectionsHeader, roundtrip_ms: float) -> Dict[str, Any]:
    return {
        "intersecting_pairs": int(h.intersecting_pairs),
        "segments": int(h.segments),
        "path_counts": {k: int(h.path_counts[i]) for i, k in enumerate(wire.PATH_KINDS)},
        "flagged_vertices": int(h.flagged_vertices),
        "frames_skipped": int(h.frames_skipped),
        "timings_ms": {k: float(h.timings_ms[i]) for i, k in enumerate(wire.TIMINGS)},
        "units": wire.units_name(h.units),
        "dt": float(h.dt),
        "tracked_paths": int(h.tracked_paths),
        "shrinking_paths": int(h.shrinking_paths),
        "stalled_paths": int(h.stalled_paths),
        "oldest_path_frames": int(h.oldest_path_frames),
        "settling_vertices": int(h.settling_vertices),
        "max_step": float(h.max_step),
        "kept_apart": int(h.kept_apart),
        "roundtrip_ms": roundtrip_ms,
    }


class _Ports:
    """The iceoryx2 node, services and ports of one connection (released together)."""

    def __init__(self, session: str, expected_vertices: int) -> None:
        node = (
            iox2.NodeBuilder.new()
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        self.node = node
        base = f"untangle/{session}/"

        def pubsub(
            name: str, payload: Any, header: Any, qos: Tuple[int, ...], create: bool = False
        ) -> Any:
            b = node.service_builder(iox2.ServiceName.new(base + name)).publish_subscribe(payload)
            if header is not None:
                b = b.user_header(header)
            pubs, subs, history, buffer, borrowed, nodes = qos
            b = (
                b.max_publishers(pubs)
                .max_subscribers(subs)
                .max_nodes(nodes)
                .history_size(history)
                .subscriber_max_buffer_size(buffer)
                .subscriber_max_borrowed_samples(borrowed)
                .enable_safe_overflow(wire.QoS.SAFE_OVERFLOW)
            )
            return b.create() if create else b.open()

        def event(name: str, create: bool = False) -> Any:
            b = (
                node.service_builder(iox2.ServiceName.new(base + name))
                .event()
                .max_notifiers(wire.QoS.EVENT_MAX_NOTIFIERS)
                .max_listeners(wire.QoS.EVENT_MAX_LISTENERS)
                .max_nodes(wire.QoS.EVENT_MAX_NODES)
                .event_id_max_value(wire.QoS.EVENT_ID_MAX_VALUE)
            )
            return b.create() if create else b.open()

        mesh = pubsub("mesh", iox2.Slice[ctypes.c_uint32], wire.MeshHeader, wire.QoS.MESH)
        state = pubsub("state", iox2.Slice[ctypes.c_float], wire.StateHeader, wire.QoS.STATE)
        daemon = pubsub("daemon", wire.DaemonInfo, None, wire.QoS.DAEMON)
        for name, svc, qos in (
            ("mesh", mesh, wire.QoS.MESH),
            ("state", state, wire.QoS.STATE),
            ("daemon", daemon, wire.QoS.DAEMON),
        ):
            _check_limits(session, name, svc.static_config, qos)
        ev_mesh, ev_state, ev_control = (event(n) for n in ("mesh", "state", "control"))
        # The client's own answer channel, under a random client id that no live client uses
        # (creating a service that exists fails: another id is tried).
        last: Optional[Exception] = None
        for _ in range(16):
            client_id = secrets.randbits(32) or 1
            own = f"client/{client_id:08x}/"
            try:
                corr = pubsub(
                    own + "corrections",
                    iox2.Slice[wire.VertexCorrection],
                    wire.CorrectionsHeader,
                    wire.QoS.CORRECTIONS,
                    create=True,
                )
                stats = pubsub(own + "stats", wire.Stats, None, wire.QoS.STATS, create=True)
                ev_corr = event(own + "corrections", create=True)
                ev_stats = event(own + "stats", create=True)
            except (iox2.PublishSubscribeCreateError, iox2.EventCreateError) as e:
                last = e
                corr = stats = ev_corr = ev_stats = None
                continue
            break
        else:
            raise UntangleError(f"no free client id for an answer channel: {last}")
        self.client_id = client_id
        self.corr_service = corr
        # The node that last announced itself as the session's daemon.
        self.daemon_node: Optional[int] = None
        hint = max(1, int(expected_vertices))
        self.mesh_pub = (
            mesh.publisher_builder()
            .initial_max_slice_len(hint * 9)
            .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
            .max_loaned_samples(1)
            .create()
        )
        self.state_pub = (
            state.publisher_builder()
            .initial_max_slice_len(hint * 3)
            .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
            .max_loaned_samples(1)
            .create()
        )
        self.daemon_sub = daemon.subscriber_builder().create()
        self.corr_sub = corr.subscriber_builder().create()
        self.stats_sub = stats.subscriber_builder().create()
        self.mesh_notify = ev_mesh.notifier_builder().create()
        self.state_notify = ev_state.notifier_builder().create()
        self.control_notify = ev_control.notifier_builder().create()
        self.corr_listen = ev_corr.listener_builder().create()
        self.stats_listen = ev_stats.listener_builder().create()
        self._services = [mesh, state, daemon, corr, stats, ev_mesh, ev_state, ev_corr, ev_stats, ev_control]

    def is_daemons(self, node_id: int) -> bool:
        """Whether an answer from the node ``node_id`` is the daemon's: the node that announced
        itself on ``untangle/S/daemon``, a service whose one publisher is the daemon's. A
        restarted daemon announces itself again before it answers, and is found so."""
        if node_id != self.daemon_node:
            while True:
                sample = self.daemon_sub.receive()
                if sample is None:
                    break
                info = wire.DaemonInfo.from_buffer_copy(
                    ctypes.string_at(sample.payload_ptr, ctypes.sizeof(wire.DaemonInfo))
                )
                if info.magic == wire.MAGIC and info.version == wire.PROTOCOL_VERSION:
                    self.daemon_node = sample.header.node_id.value
                del sample
        return node_id == self.daemon_node

    def close(self) -> None:
        """Releases every port, then the services, then the node."""
        for name in (
            "mesh_pub",
            "state_pub",
            "daemon_sub",
            "corr_sub",
            "stats_sub",
            "mesh_notify",
            "state_notify",
            "control_notify",
            "corr_listen",
            "stats_listen",
        ):
            port = self.__dict__.pop(name, None)
            if port is not None:
                port.delete()
        self._services = []
        self.__dict__.pop("node", None)


class Client:
    """A connection to the daemon serving ``session`` (``untangle serve --session NAME``).

    Use it as a context manager, or call :meth:`close`. Not thread-safe: use one client per
    thread.

    >>> with Client(session="demo", timeout=2.0) as c:       # doctest: +SKIP
    ...     c.set_mesh(triangles, uv, mass=vertex_masses, dt=0.002)
    ...     for i in range(600):
    ...         r = c.step(positions, frame=i)
    ...         apply(r.forces, ccd_off=r.flags != 0)

    Args:
        session: the session name (1 to 64 characters of ``A-Z a-z 0-9 - _ .``).
        timeout: seconds to wait for a daemon to serve the session, and for each answer.
        expected_vertices: sizes the first shared-memory segments (they grow as needed).

    Raises:
        ValueError: a bad session name or timeout.
        TimeoutError: (:class:`NoDaemonError`) no daemon serves the session within ``timeout``.
    """

    def __init__(self, session: str, timeout: float = 2.0, expected_vertices: int = 1024) -> None:
        if not (
            isinstance(session, str)
            and 1 <= len(session) <= 64
            and all(ch.isascii() and (ch.isalnum() or ch in "-_.") for ch in session)
        ):
            raise ValueError(
                f"bad session name {session!r}: use 1 to 64 characters from A-Z a-z 0-9 - _ ."
            )
        if not (isinstance(timeout, (int, float)) and timeout > 0 and np.isfinite(timeout)):
            raise ValueError(f"timeout must be a positive number of seconds, not {timeout!r}")
        self.session = session
        self.timeout = float(timeout)
        self._expected = max(1, int(expected_vertices))
        self._ports: Optional[_Ports] = None
        self._generation: Optional[int] = None
        self._vertices = 0
        self._sequence = 0
        self._next_generation = secrets.randbits(62) * 2 + 1
        self._next_frame = 0
        self._header = wire.StateHeader()
        self._connect(time.monotonic() + self.timeout)

    # -- connection -----------------------------------------------------------------------

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - never raise from a finalizer
            pass

    @property
    def connected(self) -> bool:
        """Whether the client holds the session's ports (it lets them go after a timeout)."""
        return self._ports is not None

    @property
    def generation(self) -> Optional[int]:
        """The mesh generation last accepted by the daemon, or ``None``."""
        return self._generation

    @property
    def vertex_count(self) -> int:
        """Vertices of the mesh last accepted (0 before any)."""
        return self._vertices

    def close(self) -> None:
        """Releases the shared-memory ports. The client can reconnect by calling :meth:`set_mesh`."""
        ports, self._ports = self._ports, None
        if ports is not None:
            ports.close()

    def _connect(self, deadline: float) -> _Ports:
        """Opens the session's services, retrying until ``deadline`` while they do not exist."""
        if self._ports is not None:
            return self._ports
        last = "never tried"
        while True:
            try:
                self._ports = _Ports(self.session, self._expected)
                return self._ports
            except (iox2.PublishSubscribeOpenError, iox2.EventOpenError) as e:
                # Keep the text only: the exception's traceback holds the frame of the failed
                # _Ports, whose services opened so far would stay open (and keep a stopped
                # daemon's session from being created again) until the garbage collector ran.
                last = f"{type(e).__name__}: {e}"
            if time.monotonic() >= deadline:
                raise NoDaemonError(
                    f"no daemon serves session {self.session!r} within {self.timeout} s "
                    f"(start `untangle serve --session {self.session}`): {last}"
                )
            # The services' existence has no event to wait on: retry at a coarse interval.
            time.sleep(_CONNECT_RETRY_S)

    def _lost(self, what: str) -> TimeoutError:
        """Lets the ports go (a new daemon can then create the session) and says what timed out."""
        self.close()
        return TimeoutError(
            f"no answer from the daemon of session {self.session!r} within {self.timeout} s "
            f"for {what}: is it running? When it is back, call set_mesh again"
        )

    # -- mesh ------------------------------------------------------------------------------

    def set_mesh(
        self,
        triangles: Any,
        uv: Any,
        *,
        uv_indices: Any = None,
        vertex_count: Optional[int] = None,
        mass: Any = None,
        dt: Optional[float] = None,
        thickness: Optional[float] = None,
        self_contact: str = "simulator",
    ) -> None:
        """Sends the mesh and waits until the daemon accepts it.

        Call it again (with the same or another mesh) after a daemon restart, or when the mesh
        changes: every call is a new mesh generation.

        With ``mass`` and a time step (``dt`` here, or per frame in :meth:`step`) the daemon
        answers in physical units (``report["units"] == "physical"``); without them, in its
        response units.

        Args:
            triangles: (T, 3) integer array of vertex indices, counter-clockwise from the front.
            uv: (V, 2) float array, one uv per vertex; or with ``uv_indices`` a (U, 2) uv table.
            uv_indices: optional (T, 3) integer array: per-corner indices into ``uv`` (keeps uv
                seams); then ``vertex_count`` is required.
            vertex_count: number of vertices when ``uv_indices`` is given.
            mass: the vertex masses in the simulator's mass unit: one number ``> 0`` for every
                vertex, or a (V,) array of numbers ``>= 0``, at least one ``> 0`` (``0``: a
                pinned or kinematic vertex, never moved; its partner takes the whole
                correction). ``None``: no masses.
            dt: the simulator's time step in seconds (``None`` or ``0``: not given).
            thickness: the simulator's collision thickness in world units (``None`` or ``0``:
                not given).
            self_contact: ``"simulator"`` (the simulator has cloth-cloth self-collision of its
                own; the daemon only untangles) or ``"daemon"`` (it has none: besides
                untangling, the daemon pushes apart vertices about to come closer than the
                thickness, or a fraction of the local edge length without one, to a triangle
                of the cloth; ``report["kept_apart"]`` counts them).

        Raises:
            ValueError: arrays of the wrong shape or dtype, indices that do not fit u32, or a
                mass, ``dt`` or ``thickness`` that is negative, not finite or of the wrong
                shape, or a ``self_contact`` other than ``"simulator"`` and ``"daemon"``.
            MeshRejectedError: (a ``ValueError``) the daemon rejected the mesh; its ``status``
                and ``reason`` say why.
            TimeoutError: no daemon answered within the timeout.
        """
        tri = _as_index_array(triangles, "triangles")
        uvs = _as_float_array(uv, "uv", 2)
        if uv_indices is None:
            if vertex_count is not None and int(vertex_count) != uvs.shape[0]:
                raise ValueError(
                    f"vertex_count {vertex_count} differs from the {uvs.shape[0]} per-vertex uvs"
                )
            nv, mode, corners = uvs.shape[0], wire.UV_PER_VERTEX, None
        else:
            corners = _as_index_array(uv_indices, "uv_indices")
            if corners.shape != tri.shape:
                raise ValueError(
                    f"uv_indices has shape {corners.shape}, triangles {tri.shape}: one uv index per corner"
                )
            if vertex_count is None:
                raise ValueError("vertex_count is required with per-corner uv_indices")
            nv, mode = int(vertex_count), wire.UV_PER_CORNER
        nt, nu = tri.shape[0], uvs.shape[0]
        for what, n in (("vertex count", nv), ("triangle count", nt), ("uv count", nu)):
            if not 0 <= n <= 0xFFFF_FFFF:
                raise ValueError(f"{what} {n} does not fit the protocol's u32 counts")
        mass_mode, uniform_mass, masses = _as_masses(mass, nv)
        dt32 = _as_nonnegative_f32(dt, "dt", "seconds")
        thickness32 = _as_nonnegative_f32(thickness, "thickness", "world units")
        if not isinstance(self_contact, str) or self_contact not in wire.SELF_CONTACT_NAMES:
            raise ValueError(f'self_contact {self_contact!r}: expected "simulator" or "daemon"')
        contact = wire.SELF_CONTACT_NAMES[self_contact]
        t3 = 3 * nt
        c3 = t3 if corners is not None else 0
        u2 = 2 * nu
        words = t3 + c3 + u2 + (nv if masses is not None else 0)

        deadline = time.monotonic() + self.timeout
        ports = self._connect(deadline)
        generation = self._next_generation
        self._next_generation = (self._next_generation + 2) % (1 << 64) or 1
        self._generation = None
        self._drain(ports)
        sample = ports.mesh_pub.loan_slice_uninit(max(words, 1))
        h = sample.user_header().contents
        h.magic, h.version, h.generation, h.frame = wire.MAGIC, wire.PROTOCOL_VERSION, generation, 0
        h.vertex_count, h.triangle_count, h.uv_count, h.uv_mode = nv, nt, nu, mode
        h.mass_mode, h.mass, h.dt, h.thickness = mass_mode, uniform_mass, dt32, thickness32
        h.self_contact, h.client_id = contact, ports.client_id
        payload = _view(sample.payload_ptr, "<u4", (max(words, 1),), writable=True)
        payload[:t3] = tri.reshape(-1)
        if corners is not None:
            payload[t3 : t3 + c3] = corners.reshape(-1)
        payload[t3 + c3 : t3 + c3 + u2] = uvs.astype("<f4").view("<u4").reshape(-1)
        if masses is not None:
            payload[t3 + c3 + u2 : words] = masses.view("<u4")
        del payload
        # A zero-triangle, zero-uv mesh still needs a one-word sample; the header says 0 words
        # and the daemon answers invalid_mesh (empty) or payload_size_mismatch.
        sample.assume_init().send()
        # No iceoryx2 object may outlive the exchange in this frame: an exception's traceback
        # keeps frames alive, and a lingering sample would keep the service from being removed.
        del sample
        ports.mesh_notify.notify_with_custom_event_id(iox2.EventId.new(wire.MESH_SENT))
        got = self._wait_for(ports, generation, None, deadline, "the mesh")
        h, _ = got
        if h.status != 0:
            raise MeshRejectedError(wire.status_name(h.status), h.reason_text())
        self._generation = generation
        self._vertices = nv
        self._sequence = 0

    # -- frames ----------------------------------------------------------------------------

    def step(
        self, positions: Any, frame: Optional[int] = None, dt: Optional[float] = None
    ) -> StepResult:
        """Publishes the positions of one frame and waits for its answer.

        The positions are written straight into the loaned shared-memory sample (converted to
        float32 on the way, the only copy).

        Args:
            positions: (V, 3) array of real numbers (any float or integer dtype), V the vertex
                count of the mesh.
            frame: the frame number (0 to 2**64 - 2); by default one more than the last.
            dt: the time step in seconds the simulator takes after these positions (``None``
                or ``0``: the mesh's ``dt``).

        Returns:
            The answer: forces, velocities, displacements, flags, status and report.

        Raises:
            ValueError: the array has the wrong shape or a dtype that cannot be converted, or
                ``dt`` is negative or not finite.
            RuntimeError: no mesh was accepted yet (call :meth:`set_mesh`).
            TimeoutError: no answer within the timeout (the client lets its ports go; call
                :meth:`set_mesh` again once the daemon is back).
        """
        if self._generation is None:
            raise RuntimeError("no mesh accepted yet: call set_mesh before step")
        nv = self._vertices
        pos = _as_float_array(positions, "positions", 3)
        if pos.shape[0] != nv:
            raise ValueError(f"positions has {pos.shape[0]} rows for a mesh of {nv} vertices")
        if frame is None:
            frame = self._next_frame
        frame = int(frame)
        if not 0 <= frame < wire.MESH_ACK_FRAME:
            raise ValueError(f"frame {frame} is outside 0..2**64-2")
        dt32 = _as_nonnegative_f32(dt, "dt", "seconds")
        self._next_frame = frame + 1

        deadline = time.monotonic() + self.timeout
        ports = self._connect(deadline)
        self._sequence = self._sequence + 1 if self._sequence < 0xFFFF_FFFF else 1
        sent_ns = time.monotonic_ns()
        sample = ports.state_pub.loan_slice_uninit(max(3 * nv, 1))
        hdr = self._header
        hdr.magic, hdr.version, hdr.generation, hdr.frame = (
            wire.MAGIC,
            wire.PROTOCOL_VERSION,
            self._generation,
            frame,
        )
        hdr.vertex_count, hdr.sequence, hdr.client_time_ns = nv, self._sequence, sent_ns
        hdr.dt, hdr.client_id = dt32, ports.client_id
        ctypes.memmove(sample.user_header_ptr, ctypes.addressof(hdr), ctypes.sizeof(hdr))
        view = _view(sample.payload_ptr, "<f4", (nv, 3), writable=True)
        np.copyto(view, pos, casting="same_kind")
        del view
        sample.assume_init().send()
        del sample  # see set_mesh
        ports.state_notify.notify_with_custom_event_id(iox2.EventId.new(wire.STATE_SENT))
        h, payload = self._wait_for(ports, self._generation, frame, deadline, f"frame {frame}")
        roundtrip_ms = (time.monotonic_ns() - sent_ns) / 1e6
        status = wire.status_name(h.status)
        if h.status == 0:
            if payload is None or payload.shape[0] != nv:
                raise ProtocolError(
                    f"answer to frame {h.frame} holds {0 if payload is None else payload.shape[0]} "
                    f"corrections for a mesh of {nv} vertices"
                )
            corr = payload
        else:
            corr = np.zeros(nv, dtype=wire.CORRECTION_DTYPE)
        return StepResult(
            frame=int(h.frame),
            generation=int(h.generation),
            status=status,
            reason=h.reason_text(),
            forces=corr["force"],
            velocities=corr["velocity"],
            displacements=corr["displacement"],
            flags=corr["flags"],
            report=_report(h, roundtrip_ms),
        )

    def stats(self) -> Dict[str, int]:
        """Asks the daemon for its counters (``frames_in``, ``answered``, ``skipped``, ...).

        Raises:
            TimeoutError: no answer within the timeout.
        """
        deadline = time.monotonic() + self.timeout
        ports = self._connect(deadline)
        while ports.stats_sub.receive() is not None:
            pass
        ports.stats_listen.try_wait()
        ports.control_notify.notify_with_custom_event_id(iox2.EventId.new(wire.STATS_REQUEST))
        while True:
            s = ports.stats_sub.receive()
            if s is not None:
                out = wire.Stats.from_buffer_copy(
                    ctypes.string_at(s.payload_ptr, ctypes.sizeof(wire.Stats))
                )
                del s
                return out.as_dict()
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._lost("the counters")
            ports.stats_listen.timed_wait(iox2.Duration.from_secs_f64(left))

    # -- internals -------------------------------------------------------------------------

    @staticmethod
    def _drain(ports: _Ports) -> None:
        while ports.corr_sub.receive() is not None:
            pass
        ports.corr_listen.try_wait()

    def _wait_for(
        self, ports: _Ports, generation: int, frame: Optional[int], deadline: float, what: str
    ) -> Tuple[wire.CorrectionsHeader, Optional[np.ndarray]]:
        """Waits for the answer to the mesh of ``generation`` (``frame`` None) or to that frame;
        older answers are dropped. A mesh's answer is told from a frame's by the header's
        ``answer`` field, not by the frame number.

        For a frame, an answer to a newer frame of the same generation also counts (the daemon
        skipped this one). Returns the header (copied) and the payload (one copy) if ok.
        """
        is_mesh = frame is None
        while True:
            while True:
                sample = ports.corr_sub.receive()
                if sample is None:
                    break
                if not ports.is_daemons(sample.header.node_id.value):
                    del sample
                    continue
                h = wire.CorrectionsHeader.from_buffer_copy(
                    ctypes.string_at(sample.user_header_ptr, ctypes.sizeof(wire.CorrectionsHeader))
                )
                if is_mesh:
                    matches = h.generation == generation and h.answer == wire.ANSWER_MESH
                else:
                    matches = (
                        h.generation == generation
                        and h.answer == wire.ANSWER_FRAME
                        and h.frame >= frame
                    )
                if not matches:
                    del sample
                    continue
                payload = None
                if h.status == 0 and not is_mesh:
                    n = int(h.vertex_count)
                    # iceoryx2 0.10.0 Python reports a slice sample's length in bytes (#1533).
                    available = int(sample.payload().len())
                    if n * wire.CORRECTION_DTYPE.itemsize > available:
                        raise ProtocolError(
                            f"corrections header says {n} vertices, the sample holds {available} bytes"
                        )
                    payload = _view(sample.payload_ptr, wire.CORRECTION_DTYPE, (n,), False).copy()
                del sample
                return h, payload
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._lost(what)
            ports.corr_listen.timed_wait(iox2.Duration.from_secs_f64(left))


def _check_limits(session: str, name: str, cfg: Any, qos: Tuple[int, ...]) -> None:
    """Raises ForeignSessionError unless an opened service has exactly the protocol's limits
    (iceoryx2 opens a service whose limits are at least those asked for)."""
    pubs, subs, history, buffer, borrowed, nodes = qos
    pairs = (
        ("max_publishers", cfg.max_publishers, pubs),
        ("max_subscribers", cfg.max_subscribers, subs),
        ("max_nodes", cfg.max_nodes, nodes),
        ("history_size", cfg.history_size, history),
        ("subscriber_max_buffer_size", cfg.subscriber_max_buffer_size, buffer),
        ("subscriber_max_borrowed_samples", cfg.subscriber_max_borrowed_samples, borrowed),
        ("safe_overflow", int(cfg.has_safe_overflow), int(wire.QoS.SAFE_OVERFLOW)),
    )
    diff = [f"{n} {got}, the protocol's {want}" for n, got, want in pairs if got != want]
    if diff:
        raise ForeignSessionError(
            f"session {session!r} is not an untangle daemon's: service untangle/{session}/{name} "
            f"has other limits than the protocol's ({'; '.join(diff)}); stop the program that "
            "holds it, or pick another session"
        )


def _as_float_array(a: Any, name: str, columns: int) -> np.ndarray:
    """``a`` as an (N, columns) array of real numbers (no copy when it already is one)."""
    try:
        arr = np.asarray(a)
    except Exception as e:  # noqa: BLE001 - ragged lists and the like
        raise ValueError(f"{name} cannot be converted to an (N, {columns}) array: {e}") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(
            f"{name} has dtype {arr.dtype}: expected an (N, {columns}) array of real numbers"
        )
    if arr.ndim != 2 or arr.shape[1] != columns:
        raise ValueError(f"{name} has shape {arr.shape}: expected (N, {columns})")
    return arr


def _as_index_array(a: Any, name: str) -> np.ndarray:
    """``a`` as a (T, 3) uint32 array; negative or too large indices are a ``ValueError``."""
    try:
        arr = np.asarray(a)
    except Exception as e:  # noqa: BLE001
        raise ValueError(f"{name} cannot be converted to a (T, 3) integer array: {e}") from None
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name} has dtype {arr.dtype}: expected a (T, 3) integer array")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} has shape {arr.shape}: expected (T, 3)")
    if arr.size and (arr.min() < 0 or arr.max() > 0xFFFF_FFFF):
        raise ValueError(f"{name} has indices outside 0..2**32-1")
    return arr.astype("<u4", copy=False)


def _real_scalar(value: Any) -> Optional[float]:
    """``value`` as a Python float if it is one real number (not a bool), else ``None``."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    return None


def _to_f32(values: Any) -> Any:
    """float32 of ``values``; what float32 cannot hold becomes infinite, without a warning."""
    with np.errstate(over="ignore"):
        return np.asarray(values, dtype="<f4") if np.ndim(values) else np.float32(values)


def _as_nonnegative_f32(value: Any, name: str, unit: str) -> float:
    """``value`` (``None`` = 0) as the float32 the header carries: a finite number ``>= 0``."""
    if value is None:
        return 0.0
    v = _real_scalar(value)
    if v is None:
        raise ValueError(f"{name} must be a number of {unit}, not {value!r}")
    v32 = _to_f32(v)
    if not (np.isfinite(v32) and v32 >= 0):
        raise ValueError(f"{name} must be a finite number of {unit} >= 0, not {value!r}")
    return float(v32)


def _as_masses(mass: Any, vertices: int) -> Tuple[int, float, Optional[np.ndarray]]:
    """``mass`` as ``(mass_mode, uniform mass, per-vertex float32 masses or None)``."""
    if mass is None:
        return wire.MASS_NONE, 0.0, None
    uniform = _real_scalar(mass)
    if uniform is not None:
        m = _to_f32(uniform)
        if not (np.isfinite(m) and m > 0):
            raise ValueError(
                f"a uniform mass must be a finite number > 0, not {mass!r} "
                "(to pin vertices, give one mass per vertex with 0 at the pinned ones)"
            )
        return wire.MASS_UNIFORM, float(m), None
    try:
        arr = np.asarray(mass)
    except Exception as e:  # noqa: BLE001 - ragged lists and the like
        raise ValueError(f"mass cannot be converted to a ({vertices},) array: {e}") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(
            f"mass has dtype {arr.dtype}: expected a number or a ({vertices},) array of real numbers"
        )
    if arr.shape != (vertices,):
        raise ValueError(f"mass has shape {arr.shape}: expected one mass per vertex, ({vertices},)")
    m32 = _to_f32(arr)
    bad = ~np.isfinite(m32) | (m32 < 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"mass of vertex {i} is {float(arr[i])}: masses must be finite and >= 0")
    lost = (arr > 0) & (m32 == 0)
    if lost.any():
        i = int(np.flatnonzero(lost)[0])
        raise ValueError(f"mass of vertex {i} ({float(arr[i])}) is 0 in float32: it would pin the vertex")
    if vertices and not (m32 > 0).any():
        raise ValueError("every mass is 0: at least one vertex must have a mass > 0")
    return wire.MASS_PER_VERTEX, 0.0, m32
