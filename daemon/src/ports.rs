//! The daemon's iceoryx2 services and ports: it creates the shared services of its session
//! (`mesh`, `state`, `control`, with the QoS of `untangle_proto::qos`, through the builders of
//! `untangle_proto::services` that the clients open with) and holds one port on each; it opens
//! each client's answer channel (which the client created) when the client first shows up.
//!
//! Restart takeover: a daemon killed (SIGKILL) while a client still holds the session's ports
//! leaves the services alive (the client's node keeps them). The services are therefore opened
//! when they exist (`open_or_create`, same QoS, so a mismatch fails), after the dead daemon's
//! node and ports were removed (`try_cleanup_dead_nodes` in `serve`). The mesh and state
//! services admit one subscriber each, so a second daemon while the first is alive finds it
//! and stops with [`ServeError::Create`]: only a dead daemon is taken over.
//!
//! A session another program prepared is refused: every service must have exactly the
//! protocol's limits (iceoryx2 would open one that allows more), and no live port may hold a
//! place that is the daemon's (a subscriber of the mesh or the frames, a listener of the
//! simulators' wake-ups, the publisher of the daemon's announcement). A client's answer channel
//! is used only when it has the protocol's limits and no live publisher or notifier (those
//! places are the daemon's).

use crate::ServeError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use untangle_proto::services::{ClientConfigs, SessionConfigs};
use untangle_proto::{
    services, ClientNames, CorrectionsHeader, DaemonInfo, MeshHeader, ServiceNames, StateHeader,
    Stats, VertexCorrection,
};

/// A session whose services another program created or holds: the daemon refuses it.
fn foreign(service: &str, why: String) -> ServeError {
    ServeError::Create {
        service: service.to_string(),
        detail: format!("{why}: another program holds this session"),
    }
}

pub(crate) fn ipc_err<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> ServeError {
    move |e| ServeError::Ipc(format!("{what}: {e:?}"))
}

/// The listeners the daemon's WaitSet waits on.
pub struct DaemonListeners {
    pub mesh: Listener<ipc::Service>,
    pub state: Listener<ipc::Service>,
    pub control: Listener<ipc::Service>,
}

/// The daemon's ports on the shared services: its readers of meshes and frames, and the one
/// publisher of its announcement.
pub struct DaemonPorts {
    pub mesh_sub: Subscriber<ipc::Service, [u32], MeshHeader>,
    pub state_sub: Subscriber<ipc::Service, [f32], StateHeader>,
    announce: Publisher<ipc::Service, DaemonInfo, ()>,
    info: DaemonInfo,
}

impl DaemonPorts {
    /// Creates the session's shared services, or opens them when a client still holds them
    /// after the previous daemon died, and announces this daemon (serving up to `max_clients`).
    /// Fails if another daemon is alive or another program holds the session.
    pub fn create(
        node: &Node<ipc::Service>,
        names: &ServiceNames,
        max_clients: usize,
    ) -> Result<(DaemonListeners, Self), ServeError> {
        let sname = |s: &str| -> Result<ServiceName, ServeError> {
            s.try_into().map_err(ipc_err("service name"))
        };
        let exists = |name: &str| {
            let name = name.to_string();
            move |e: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError| {
                ServeError::Create {
                    service: name,
                    detail: format!("{e:?}"),
                }
            }
        };
        // The daemon is the only listener of the simulators' wake-ups.
        let own_event = |name: &str| -> Result<_, ServeError> {
            let svc = services::event(node.service_builder(&sname(name)?))
                .open_or_create()
                .map_err(|e| ServeError::Create {
                    service: format!("{name} (event)"),
                    detail: format!("{e:?}"),
                })?;
            if let Some(m) = services::event_mismatch(svc.static_config()) {
                return Err(foreign(
                    &format!("{name} (event)"),
                    format!("it exists with other limits ({m})"),
                ));
            }
            let n = svc.dynamic_config().number_of_listeners();
            if n > 0 {
                return Err(foreign(
                    &format!("{name} (event)"),
                    format!("{n} live listener(s) use it"),
                ));
            }
            Ok(svc)
        };
        let mesh_svc = services::mesh(node.service_builder(&sname(&names.mesh)?))
            .open_or_create()
            .map_err(exists(&names.mesh))?;
        let state_svc = services::state(node.service_builder(&sname(&names.state)?))
            .open_or_create()
            .map_err(exists(&names.state))?;
        let daemon_svc = services::daemon(node.service_builder(&sname(&names.daemon)?))
            .open_or_create()
            .map_err(exists(&names.daemon))?;
        let configs = SessionConfigs {
            mesh: mesh_svc.static_config(),
            state: state_svc.static_config(),
            daemon: daemon_svc.static_config(),
        };
        if let Some((name, m)) = configs.mismatch(names) {
            return Err(foreign(&name, format!("it exists with other limits ({m})")));
        }
        // Only the daemon reads the simulators' meshes and frames; dead daemons' ports were
        // removed before this, so any such port left is alive and foreign.
        for (name, readers) in [
            (
                &names.mesh,
                mesh_svc.dynamic_config().number_of_subscribers(),
            ),
            (
                &names.state,
                state_svc.dynamic_config().number_of_subscribers(),
            ),
        ] {
            if readers > 0 {
                return Err(foreign(
                    name,
                    format!("{readers} live subscriber(s) read it"),
                ));
            }
        }
        // Only the daemon announces itself.
        let announcers = daemon_svc.dynamic_config().number_of_publishers();
        if announcers > 0 {
            return Err(foreign(
                &names.daemon,
                format!("{announcers} live publisher(s) announce on it"),
            ));
        }
        let taken = |name: &str| {
            let name = name.to_string();
            move |e: iceoryx2::port::subscriber::SubscriberCreateError| ServeError::Create {
                service: name,
                detail: format!("subscriber: {e:?} (another daemon holds it)"),
            }
        };
        let mesh_sub = mesh_svc
            .subscriber_builder()
            .create()
            .map_err(taken(&names.mesh))?;
        let state_sub = state_svc
            .subscriber_builder()
            .create()
            .map_err(taken(&names.state))?;
        let mesh_listen = own_event(&names.mesh)?
            .listener_builder()
            .create()
            .map_err(ipc_err("mesh listener"))?;
        let state_listen = own_event(&names.state)?
            .listener_builder()
            .create()
            .map_err(ipc_err("state listener"))?;
        let control_listen = own_event(&names.control)?
            .listener_builder()
            .create()
            .map_err(ipc_err("control listener"))?;
        let announce = daemon_svc
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| ServeError::Create {
                service: names.daemon.clone(),
                detail: format!("publisher: {e:?} (another daemon holds it)"),
            })?;
        let listeners = DaemonListeners {
            mesh: mesh_listen,
            state: state_listen,
            control: control_listen,
        };
        let ports = DaemonPorts {
            mesh_sub,
            state_sub,
            announce,
            info: DaemonInfo::new(u32::try_from(max_clients).unwrap_or(u32::MAX)),
        };
        ports.announce()?;
        Ok((listeners, ports))
    }

    /// Sends the announcement again, to every client subscribed since (the daemon calls this
    /// when it takes a client's answer channel, before the client's first answer).
    pub fn announce(&self) -> Result<(), ServeError> {
        self.announce
            .send_copy(self.info)
            .map(|_| ())
            .map_err(ipc_err("announce"))
    }
}

/// The daemon's ports on one client's answer channel.
pub struct ClientPorts {
    pub corr_pub: Publisher<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    pub corr_notify: Notifier<ipc::Service>,
    pub stats_pub: Publisher<ipc::Service, Stats, ()>,
    pub stats_notify: Notifier<ipc::Service>,
    corr_svc: PubSubFactory<ipc::Service, [VertexCorrection], CorrectionsHeader>,
}

impl ClientPorts {
    /// Opens the answer channel client `names` created and takes the daemon's places on it.
    /// `Err` says why it cannot be used (it does not exist, has other limits, or another
    /// program holds a daemon's place on it).
    pub fn open(
        node: &Node<ipc::Service>,
        names: &ClientNames,
        expected_vertices: usize,
    ) -> Result<ClientPorts, String> {
        let sname = |s: &str| -> Result<ServiceName, String> {
            s.try_into().map_err(|e| format!("service name {s}: {e:?}"))
        };
        let corr_svc = services::corrections(node.service_builder(&sname(&names.corrections)?))
            .open()
            .map_err(|e| format!("{}: {e:?}", names.corrections))?;
        let stats_svc = services::stats(node.service_builder(&sname(&names.stats)?))
            .open()
            .map_err(|e| format!("{}: {e:?}", names.stats))?;
        let configs = ClientConfigs {
            corrections: corr_svc.static_config(),
            stats: stats_svc.static_config(),
        };
        if let Some((name, m)) = configs.mismatch(names) {
            return Err(format!("{name} has other limits than the protocol's ({m})"));
        }
        for (name, n) in [
            (
                &names.corrections,
                corr_svc.dynamic_config().number_of_publishers(),
            ),
            (
                &names.stats,
                stats_svc.dynamic_config().number_of_publishers(),
            ),
        ] {
            if n > 0 {
                return Err(format!("{name} has {n} live publisher(s) already"));
            }
        }
        let event = |name: &str| -> Result<_, String> {
            let svc = services::event(node.service_builder(&sname(name)?))
                .open()
                .map_err(|e| format!("{name} (event): {e:?}"))?;
            if let Some(m) = services::event_mismatch(svc.static_config()) {
                return Err(format!("{name} (event) has other limits ({m})"));
            }
            let n = svc.dynamic_config().number_of_notifiers();
            if n > 0 {
                return Err(format!("{name} (event) has {n} live notifier(s) already"));
            }
            Ok(svc)
        };
        let corr_pub = corr_svc
            .publisher_builder()
            .initial_max_slice_len(expected_vertices.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| format!("{} publisher: {e:?}", names.corrections))?;
        let stats_pub = stats_svc
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| format!("{} publisher: {e:?}", names.stats))?;
        let corr_notify = event(&names.corrections)?
            .notifier_builder()
            .create()
            .map_err(|e| format!("{} notifier: {e:?}", names.corrections))?;
        let stats_notify = event(&names.stats)?
            .notifier_builder()
            .create()
            .map_err(|e| format!("{} notifier: {e:?}", names.stats))?;
        Ok(ClientPorts {
            corr_pub,
            corr_notify,
            stats_pub,
            stats_notify,
            corr_svc,
        })
    }

    /// Whether the client still reads its answers (its subscriber lives; a killed client's is
    /// removed with its dead node).
    pub fn client_attached(&self) -> bool {
        self.corr_svc.dynamic_config().number_of_subscribers() > 0
    }
}
