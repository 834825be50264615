//! The daemon's iceoryx2 services and ports: it creates every service of its session (with the
//! QoS of `untangle_proto::qos`, through the builders of `untangle_proto::services` that the
//! clients open with) and holds one port on each.
//!
//! Restart takeover: a daemon killed (SIGKILL) while a client still holds the session's ports
//! leaves the services alive (the client's node keeps them). The services are therefore opened
//! when they exist (`open_or_create`, same QoS, so a mismatch fails), after the dead daemon's
//! node and ports were removed (`try_cleanup_dead_nodes` in `serve`). The corrections and stats
//! services admit one publisher each, so a second daemon while the first is alive fails to
//! create its corrections publisher and stops with [`ServeError::Create`]: only a dead daemon is
//! taken over.
//!
//! A session another program prepared is refused: every service must have exactly the
//! protocol's limits (iceoryx2 would open one that allows more publishers), and no live port may
//! hold a place that is the daemon's (a subscriber of the mesh or the frames, a publisher of the
//! answers or counters, a listener of the simulator's wake-ups, a notifier of the answers).

use crate::ServeError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use untangle_proto::services::SessionConfigs;
use untangle_proto::{
    services, CorrectionsHeader, MeshHeader, ServiceNames, StateHeader, Stats, VertexCorrection,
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

/// Every other port the daemon holds.
pub struct DaemonPorts {
    pub mesh_sub: Subscriber<ipc::Service, [u32], MeshHeader>,
    pub state_sub: Subscriber<ipc::Service, [f32], StateHeader>,
    pub corr_pub: Publisher<ipc::Service, [VertexCorrection], CorrectionsHeader>,
    pub corr_notify: Notifier<ipc::Service>,
    pub stats_pub: Publisher<ipc::Service, Stats, ()>,
    pub stats_notify: Notifier<ipc::Service>,
}

impl DaemonPorts {
    /// Creates the session's services, or opens them when a client still holds them after the
    /// previous daemon died. Fails if another daemon is alive (the corrections publisher slot is
    /// taken).
    pub fn create(
        node: &Node<ipc::Service>,
        names: &ServiceNames,
        expected_vertices: usize,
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
        let taken = |name: &str| {
            let name = name.to_string();
            move |e: iceoryx2::port::publisher::PublisherCreateError| ServeError::Create {
                service: name,
                detail: format!("publisher: {e:?} (another daemon holds it)"),
            }
        };
        let event = |name: &str| -> Result<_, ServeError> {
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
            Ok(svc)
        };
        // The daemon is the only listener of the simulator's wake-ups and the only notifier of
        // its answers.
        let own_event = |name: &str, listens: bool| -> Result<_, ServeError> {
            let svc = event(name)?;
            let d = svc.dynamic_config();
            let (n, what) = if listens {
                (d.number_of_listeners(), "listener")
            } else {
                (d.number_of_notifiers(), "notifier")
            };
            if n > 0 {
                return Err(foreign(
                    &format!("{name} (event)"),
                    format!("{n} live {what}(s) use it"),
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
        let corr_svc = services::corrections(node.service_builder(&sname(&names.corrections)?))
            .open_or_create()
            .map_err(exists(&names.corrections))?;
        let stats_svc = services::stats(node.service_builder(&sname(&names.stats)?))
            .open_or_create()
            .map_err(exists(&names.stats))?;
        let configs = SessionConfigs {
            mesh: mesh_svc.static_config(),
            state: state_svc.static_config(),
            corrections: corr_svc.static_config(),
            stats: stats_svc.static_config(),
        };
        if let Some((name, m)) = configs.mismatch(names) {
            return Err(foreign(&name, format!("it exists with other limits ({m})")));
        }
        // Only the daemon reads the simulator's mesh and frames and writes answers; dead
        // daemons' ports were removed before this, so any such port left is alive and foreign.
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
        for (name, writers) in [
            (
                &names.corrections,
                corr_svc.dynamic_config().number_of_publishers(),
            ),
            (
                &names.stats,
                stats_svc.dynamic_config().number_of_publishers(),
            ),
        ] {
            if writers > 0 {
                return Err(foreign(
                    name,
                    format!("{writers} live publisher(s) write it"),
                ));
            }
        }

        // The single-publisher ports first: they fail when another daemon is alive.
        let corr_pub = corr_svc
            .publisher_builder()
            .initial_max_slice_len(expected_vertices.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(taken(&names.corrections))?;
        let stats_pub = stats_svc
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(taken(&names.stats))?;
        let mesh_sub = mesh_svc
            .subscriber_builder()
            .create()
            .map_err(ipc_err("mesh subscriber"))?;
        let state_sub = state_svc
            .subscriber_builder()
            .create()
            .map_err(ipc_err("state subscriber"))?;
        let mesh_listen = own_event(&names.mesh, true)?
            .listener_builder()
            .create()
            .map_err(ipc_err("mesh listener"))?;
        let state_listen = own_event(&names.state, true)?
            .listener_builder()
            .create()
            .map_err(ipc_err("state listener"))?;
        let control_listen = own_event(&names.control, true)?
            .listener_builder()
            .create()
            .map_err(ipc_err("control listener"))?;
        let corr_notify = own_event(&names.corrections, false)?
            .notifier_builder()
            .create()
            .map_err(ipc_err("corrections notifier"))?;
        let stats_notify = own_event(&names.stats, false)?
            .notifier_builder()
            .create()
            .map_err(ipc_err("stats notifier"))?;
        let listeners = DaemonListeners {
            mesh: mesh_listen,
            state: state_listen,
            control: control_listen,
        };
        Ok((
            listeners,
            DaemonPorts {
                mesh_sub,
                state_sub,
                corr_pub,
                corr_notify,
                stats_pub,
                stats_notify,
            },
        ))
    }
}
