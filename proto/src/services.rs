//! The session's services configured with their QoS ([`crate::qos`]), written once for both
//! sides, so the two can never ask for different settings: the daemon calls `open_or_create()`
//! on the shared ones (`mesh`, `state`, `control`, `daemon`) and clients `open()`; a client calls
//! `create()` on its own answer channel (`corrections`, `stats` and their events) and the daemon
//! `open()`.
//!
//! Each function takes the builder of `node.service_builder(&name)` for the service's name (see
//! [`crate::ServiceNames`] and [`crate::ClientNames`]).

use crate::{
    qos, ClientNames, CorrectionsHeader, DaemonInfo, MeshHeader, ServiceNames, StateHeader, Stats,
    VertexCorrection,
};
use iceoryx2::service::builder::{event, publish_subscribe, Builder};
use iceoryx2::service::static_config;
use iceoryx2::service::Service;

/// Name of the daemon's node, for people listing a session's nodes (`iox2 node list`). A client
/// does not trust a name: it takes answers only from the node that publishes on
/// `untangle/S/daemon` ([`DaemonInfo`]).
pub const DAEMON_NODE_NAME: &str = "untangle-daemon";

/// The limits of a publish-subscribe service of the protocol, as [`crate::qos`] sets them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PubSubLimits {
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub max_nodes: usize,
    pub history_size: usize,
    pub subscriber_max_buffer_size: usize,
    pub subscriber_max_borrowed_samples: usize,
    pub safe_overflow: bool,
}

macro_rules! limits_of {
    ($m:ident) => {
        PubSubLimits {
            max_publishers: qos::$m::MAX_PUBLISHERS,
            max_subscribers: qos::$m::MAX_SUBSCRIBERS,
            max_nodes: qos::$m::MAX_NODES,
            history_size: qos::$m::HISTORY_SIZE,
            subscriber_max_buffer_size: qos::$m::SUBSCRIBER_MAX_BUFFER_SIZE,
            subscriber_max_borrowed_samples: qos::$m::SUBSCRIBER_MAX_BORROWED_SAMPLES,
            safe_overflow: qos::$m::ENABLE_SAFE_OVERFLOW,
        }
    };
}

impl PubSubLimits {
    /// `untangle/S/mesh`.
    pub const MESH: PubSubLimits = limits_of!(mesh);
    /// `untangle/S/state`.
    pub const STATE: PubSubLimits = limits_of!(state);
    /// `untangle/S/client/C/corrections`.
    pub const CORRECTIONS: PubSubLimits = limits_of!(corrections);
    /// `untangle/S/client/C/stats`.
    pub const STATS: PubSubLimits = limits_of!(stats);
    /// `untangle/S/daemon`.
    pub const DAEMON: PubSubLimits = limits_of!(daemon);

    /// The limits an existing service was created with.
    pub fn of(cfg: &static_config::publish_subscribe::StaticConfig) -> PubSubLimits {
        PubSubLimits {
            max_publishers: cfg.max_publishers(),
            max_subscribers: cfg.max_subscribers(),
            max_nodes: cfg.max_nodes(),
            history_size: cfg.history_size(),
            subscriber_max_buffer_size: cfg.subscriber_max_buffer_size(),
            subscriber_max_borrowed_samples: cfg.subscriber_max_borrowed_samples(),
            safe_overflow: cfg.has_safe_overflow(),
        }
    }

    /// `None` when `cfg` has exactly these limits, else what differs ("max_publishers 2, the
    /// protocol's 1"). iceoryx2 opens a service whose limits are at least those asked for, so a
    /// service another program created with more publishers allowed would open; this tells.
    pub fn mismatch(&self, cfg: &static_config::publish_subscribe::StaticConfig) -> Option<String> {
        let got = PubSubLimits::of(cfg);
        let pairs = [
            ("max_publishers", got.max_publishers, self.max_publishers),
            ("max_subscribers", got.max_subscribers, self.max_subscribers),
            ("max_nodes", got.max_nodes, self.max_nodes),
            ("history_size", got.history_size, self.history_size),
            (
                "subscriber_max_buffer_size",
                got.subscriber_max_buffer_size,
                self.subscriber_max_buffer_size,
            ),
            (
                "subscriber_max_borrowed_samples",
                got.subscriber_max_borrowed_samples,
                self.subscriber_max_borrowed_samples,
            ),
            (
                "safe_overflow",
                usize::from(got.safe_overflow),
                usize::from(self.safe_overflow),
            ),
        ];
        let diff: Vec<String> = pairs
            .iter()
            .filter(|(_, g, w)| g != w)
            .map(|(n, g, w)| format!("{n} {g}, the protocol's {w}"))
            .collect();
        (!diff.is_empty()).then(|| diff.join("; "))
    }
}

/// The static configurations of a session's three shared publish-subscribe services.
pub struct SessionConfigs<'a> {
    pub mesh: &'a static_config::publish_subscribe::StaticConfig,
    pub state: &'a static_config::publish_subscribe::StaticConfig,
    pub daemon: &'a static_config::publish_subscribe::StaticConfig,
}

impl SessionConfigs<'_> {
    /// The first service whose limits differ from the protocol's: its name and what differs
    /// (see [`PubSubLimits::mismatch`]). The daemon and the clients both check a session so.
    pub fn mismatch(&self, names: &ServiceNames) -> Option<(String, String)> {
        [
            (&names.mesh, PubSubLimits::MESH.mismatch(self.mesh)),
            (&names.state, PubSubLimits::STATE.mismatch(self.state)),
            (&names.daemon, PubSubLimits::DAEMON.mismatch(self.daemon)),
        ]
        .into_iter()
        .find_map(|(name, m)| m.map(|m| (name.clone(), m)))
    }
}

/// The static configurations of one client's answer channel.
pub struct ClientConfigs<'a> {
    pub corrections: &'a static_config::publish_subscribe::StaticConfig,
    pub stats: &'a static_config::publish_subscribe::StaticConfig,
}

impl ClientConfigs<'_> {
    /// The first service whose limits differ from the protocol's: its name and what differs.
    /// The daemon checks a client's channel so before it answers there.
    pub fn mismatch(&self, names: &ClientNames) -> Option<(String, String)> {
        [
            (
                &names.corrections,
                PubSubLimits::CORRECTIONS.mismatch(self.corrections),
            ),
            (&names.stats, PubSubLimits::STATS.mismatch(self.stats)),
        ]
        .into_iter()
        .find_map(|(name, m)| m.map(|m| (name.clone(), m)))
    }
}

/// `None` when an event service has exactly the protocol's limits ([`qos::event`]), else what
/// differs.
pub fn event_mismatch(cfg: &static_config::event::StaticConfig) -> Option<String> {
    let pairs = [
        (
            "max_notifiers",
            cfg.max_notifiers(),
            qos::event::MAX_NOTIFIERS,
        ),
        (
            "max_listeners",
            cfg.max_listeners(),
            qos::event::MAX_LISTENERS,
        ),
        ("max_nodes", cfg.max_nodes(), qos::event::MAX_NODES),
        (
            "event_id_max_value",
            cfg.event_id_max_value(),
            qos::event::EVENT_ID_MAX_VALUE,
        ),
    ];
    let diff: Vec<String> = pairs
        .iter()
        .filter(|(_, g, w)| g != w)
        .map(|(n, g, w)| format!("{n} {g}, the protocol's {w}"))
        .collect();
    (!diff.is_empty()).then(|| diff.join("; "))
}

/// `untangle/S/mesh`: triangles and uvs, once a generation per client.
pub fn mesh<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<[u32], MeshHeader, S> {
    b.publish_subscribe::<[u32]>()
        .user_header::<MeshHeader>()
        .max_publishers(qos::mesh::MAX_PUBLISHERS)
        .max_subscribers(qos::mesh::MAX_SUBSCRIBERS)
        .max_nodes(qos::mesh::MAX_NODES)
        .history_size(qos::mesh::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::mesh::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::mesh::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::mesh::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/state`: positions, every frame of every client.
pub fn state<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<[f32], StateHeader, S> {
    b.publish_subscribe::<[f32]>()
        .user_header::<StateHeader>()
        .max_publishers(qos::state::MAX_PUBLISHERS)
        .max_subscribers(qos::state::MAX_SUBSCRIBERS)
        .max_nodes(qos::state::MAX_NODES)
        .history_size(qos::state::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::state::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::state::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::state::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/daemon`: the daemon's announcement, whose one publisher is the daemon's.
pub fn daemon<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<DaemonInfo, (), S> {
    b.publish_subscribe::<DaemonInfo>()
        .max_publishers(qos::daemon::MAX_PUBLISHERS)
        .max_subscribers(qos::daemon::MAX_SUBSCRIBERS)
        .max_nodes(qos::daemon::MAX_NODES)
        .history_size(qos::daemon::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::daemon::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::daemon::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::daemon::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/client/C/corrections`: the daemon's answers to client `C`.
pub fn corrections<S: Service>(
    b: Builder<S>,
) -> publish_subscribe::Builder<[VertexCorrection], CorrectionsHeader, S> {
    b.publish_subscribe::<[VertexCorrection]>()
        .user_header::<CorrectionsHeader>()
        .max_publishers(qos::corrections::MAX_PUBLISHERS)
        .max_subscribers(qos::corrections::MAX_SUBSCRIBERS)
        .max_nodes(qos::corrections::MAX_NODES)
        .history_size(qos::corrections::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::corrections::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::corrections::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::corrections::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/client/C/stats`: client `C`'s counters, on request.
pub fn stats<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<Stats, (), S> {
    b.publish_subscribe::<Stats>()
        .max_publishers(qos::stats::MAX_PUBLISHERS)
        .max_subscribers(qos::stats::MAX_SUBSCRIBERS)
        .max_nodes(qos::stats::MAX_NODES)
        .history_size(qos::stats::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::stats::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::stats::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::stats::ENABLE_SAFE_OVERFLOW)
}

/// Any of the session's event services (the four above and `untangle/S/control`).
pub fn event<S: Service>(b: Builder<S>) -> event::Builder<S> {
    b.event()
        .max_notifiers(qos::event::MAX_NOTIFIERS)
        .max_listeners(qos::event::MAX_LISTENERS)
        .max_nodes(qos::event::MAX_NODES)
        .event_id_max_value(qos::event::EVENT_ID_MAX_VALUE)
}
