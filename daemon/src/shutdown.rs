//! A shutdown request passed into the daemon, so tests (and embedders) can stop it without a
//! signal. SIGINT and SIGTERM stop it as well (iceoryx2's WaitSet reports them).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A cloneable shutdown flag. The daemon checks it every time it wakes (at least every
/// `housekeeping_interval_ms`).
#[derive(Clone, Debug, Default)]
pub struct Shutdown(Arc<AtomicBool>);

impl Shutdown {
    /// A flag not yet triggered.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks the daemon to stop.
    pub fn trigger(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// Whether a stop was asked for.
    pub fn is_triggered(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
