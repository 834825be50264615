//! Quality of service of every service. The daemon creates the services with these values; a
//! client opens them requiring the same (iceoryx2 refuses to open a service whose QoS is weaker
//! than the one requested), so a mismatch is an error at connect time, not a silent change.
//!
//! Shared memory is preallocated per publisher for `max_subscribers * (buffer + borrowed) +
//! history + loaned` samples, each as large as the largest slice loaned so far (power-of-two
//! growth), so the numbers are kept small on purpose: a 100k-vertex state sample is 1.2 MB.

/// `untangle/S/mesh`: one mesh per generation, rarely sent.
pub mod mesh {
    pub const MAX_PUBLISHERS: usize = 2;
    pub const MAX_SUBSCRIBERS: usize = 2;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/state`: positions every frame. The daemon drains its buffer and answers the
/// newest frame only, counting the others as skipped.
pub mod state {
    pub const MAX_PUBLISHERS: usize = 2;
    pub const MAX_SUBSCRIBERS: usize = 2;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/corrections`: one answer per frame answered, and one per mesh. A client may hold
/// one answer while it receives the next (two borrowed samples).
pub mod corrections {
    pub const MAX_PUBLISHERS: usize = 1;
    pub const MAX_SUBSCRIBERS: usize = 4;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 4;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/stats`: the counters, on request.
pub mod stats {
    pub const MAX_PUBLISHERS: usize = 1;
    pub const MAX_SUBSCRIBERS: usize = 4;
    pub const HISTORY_SIZE: usize = 1;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// Every event service (`mesh`, `state`, `corrections`, `stats`, `control`).
pub mod event {
    pub const MAX_NOTIFIERS: usize = 8;
    pub const MAX_LISTENERS: usize = 8;
    pub const EVENT_ID_MAX_VALUE: usize = super::super::event::MAX;
}
