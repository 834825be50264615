//! The session's services configured with their QoS ([`crate::qos`]), written once for both
//! sides: the daemon calls `open_or_create()` on these builders, clients call `open()`, so the two
//! can never ask for different settings.
//!
//! Each function takes the builder of `node.service_builder(&name)` for the service's name (see
//! [`crate::ServiceNames`]).

use crate::{qos, CorrectionsHeader, MeshHeader, StateHeader, Stats, VertexCorrection};
use iceoryx2::service::builder::{event, publish_subscribe, Builder};
use iceoryx2::service::Service;

/// `untangle/S/mesh`: triangles and uvs, once a generation.
pub fn mesh<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<[u32], MeshHeader, S> {
    b.publish_subscribe::<[u32]>()
        .user_header::<MeshHeader>()
        .max_publishers(qos::mesh::MAX_PUBLISHERS)
        .max_subscribers(qos::mesh::MAX_SUBSCRIBERS)
        .history_size(qos::mesh::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::mesh::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::mesh::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::mesh::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/state`: positions, every frame.
pub fn state<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<[f32], StateHeader, S> {
    b.publish_subscribe::<[f32]>()
        .user_header::<StateHeader>()
        .max_publishers(qos::state::MAX_PUBLISHERS)
        .max_subscribers(qos::state::MAX_SUBSCRIBERS)
        .history_size(qos::state::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::state::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::state::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::state::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/corrections`: the daemon's answers.
pub fn corrections<S: Service>(
    b: Builder<S>,
) -> publish_subscribe::Builder<[VertexCorrection], CorrectionsHeader, S> {
    b.publish_subscribe::<[VertexCorrection]>()
        .user_header::<CorrectionsHeader>()
        .max_publishers(qos::corrections::MAX_PUBLISHERS)
        .max_subscribers(qos::corrections::MAX_SUBSCRIBERS)
        .history_size(qos::corrections::HISTORY_SIZE)
        .subscriber_max_buffer_size(qos::corrections::SUBSCRIBER_MAX_BUFFER_SIZE)
        .subscriber_max_borrowed_samples(qos::corrections::SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .enable_safe_overflow(qos::corrections::ENABLE_SAFE_OVERFLOW)
}

/// `untangle/S/stats`: the daemon's counters, on request.
pub fn stats<S: Service>(b: Builder<S>) -> publish_subscribe::Builder<Stats, (), S> {
    b.publish_subscribe::<Stats>()
        .max_publishers(qos::stats::MAX_PUBLISHERS)
        .max_subscribers(qos::stats::MAX_SUBSCRIBERS)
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
        .event_id_max_value(qos::event::EVENT_ID_MAX_VALUE)
}
