//! Quality of service of every service. The daemon creates the session's shared services with
//! these values and each client its own answer channel; the other side opens them requiring the
//! same and checks the limits are exactly these (iceoryx2 opens a service whose limits are at
//! least those requested), so a mismatch is an error at connect time, not a silent change.
//!
//! Shared memory is preallocated per publisher for `max_subscribers * (buffer + borrowed) +
//! history + loaned` samples, each as large as the largest slice loaned so far (power-of-two
//! growth), so the numbers are kept small on purpose: a 100k-vertex state sample is 1.2 MB.

/// Clients one session can hold at a time: the publisher slots of `mesh` and `state` (the
/// daemon's `max_clients` setting may allow fewer).
pub const MAX_CLIENTS: usize = 128;

/// Nodes that may open a shared service: every client's, the daemon's, and a few dead ones not
/// yet cleaned up.
pub const SHARED_MAX_NODES: usize = MAX_CLIENTS + 8;

/// Nodes that may open one client's answer channel: the client's, the daemon's, and a dead
/// daemon's not yet cleaned up.
pub const CLIENT_MAX_NODES: usize = 4;

/// `untangle/S/mesh`: one mesh per generation from each client, rarely sent. One subscriber:
/// the daemon's.
pub mod mesh {
    pub const MAX_PUBLISHERS: usize = 128;
    pub const MAX_SUBSCRIBERS: usize = 1;
    pub const MAX_NODES: usize = 136;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/state`: positions every frame from each client. The buffer is per publisher (per
/// client); the daemon drains it and answers each client's newest frame, counting the others as
/// skipped.
pub mod state {
    pub const MAX_PUBLISHERS: usize = 128;
    pub const MAX_SUBSCRIBERS: usize = 1;
    pub const MAX_NODES: usize = 136;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/client/C/corrections`: one answer per frame answered, and one per mesh, for
/// client `C` only. The client may hold one answer while it receives the next (two borrowed
/// samples).
pub mod corrections {
    pub const MAX_PUBLISHERS: usize = 1;
    pub const MAX_SUBSCRIBERS: usize = 1;
    pub const MAX_NODES: usize = 4;
    pub const HISTORY_SIZE: usize = 0;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 4;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/client/C/stats`: client `C`'s counters, on request.
pub mod stats {
    pub const MAX_PUBLISHERS: usize = 1;
    pub const MAX_SUBSCRIBERS: usize = 1;
    pub const MAX_NODES: usize = 4;
    pub const HISTORY_SIZE: usize = 1;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 2;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// `untangle/S/daemon`: the daemon's announcement. One publisher, the daemon's, so its node is
/// the one clients take answers from; a subscriber for every client and a few dead ones.
pub mod daemon {
    pub const MAX_PUBLISHERS: usize = 1;
    pub const MAX_SUBSCRIBERS: usize = 136;
    pub const MAX_NODES: usize = 136;
    pub const HISTORY_SIZE: usize = 1;
    pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 1;
    pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 1;
    pub const ENABLE_SAFE_OVERFLOW: bool = true;
}

/// Every event service (`mesh`, `state`, `control`, and each client's `corrections` and
/// `stats`).
pub mod event {
    pub const MAX_NOTIFIERS: usize = 136;
    pub const MAX_LISTENERS: usize = 8;
    pub const MAX_NODES: usize = 136;
    pub const EVENT_ID_MAX_VALUE: usize = 7;
}

#[cfg(test)]
mod tests {
    /// The numbers are written out (other languages read this file); they are the ones the
    /// client count implies.
    #[test]
    fn limits_follow_the_client_count() {
        for (publishers, nodes) in [
            (super::mesh::MAX_PUBLISHERS, super::mesh::MAX_NODES),
            (super::state::MAX_PUBLISHERS, super::state::MAX_NODES),
        ] {
            assert_eq!(publishers, super::MAX_CLIENTS);
            assert_eq!(nodes, super::SHARED_MAX_NODES);
        }
        assert_eq!(super::daemon::MAX_SUBSCRIBERS, super::SHARED_MAX_NODES);
        assert_eq!(super::daemon::MAX_NODES, super::SHARED_MAX_NODES);
        assert_eq!(super::corrections::MAX_NODES, super::CLIENT_MAX_NODES);
        assert_eq!(super::stats::MAX_NODES, super::CLIENT_MAX_NODES);
        assert_eq!(super::event::MAX_NOTIFIERS, super::MAX_CLIENTS + 8);
        assert_eq!(super::event::MAX_NODES, super::SHARED_MAX_NODES);
        assert_eq!(super::event::EVENT_ID_MAX_VALUE, crate::event::MAX);
    }
}
