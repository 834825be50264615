//! The daemon's counters, per client and in total: logged periodically, published to each
//! client on request.

use untangle_proto::{Stats, MAGIC, PROTOCOL_VERSION};

/// What the daemon has seen and done since it started (for one client, or for all).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// State samples received.
    pub frames_in: u64,
    /// Frames answered with status ok.
    pub answered: u64,
    /// Frames dropped because a newer one was waiting.
    pub skipped: u64,
    /// Frames answered with an error status.
    pub bad: u64,
    /// Mesh samples received.
    pub meshes_in: u64,
    /// Meshes rejected.
    pub meshes_bad: u64,
    /// Dead nodes removed by the periodic cleanup.
    pub dead_nodes_cleaned: u64,
}

impl Counters {
    /// Adds `other`'s counts to these.
    pub fn add(&mut self, other: &Counters) {
        self.frames_in += other.frames_in;
        self.answered += other.answered;
        self.skipped += other.skipped;
        self.bad += other.bad;
        self.meshes_in += other.meshes_in;
        self.meshes_bad += other.meshes_bad;
        self.dead_nodes_cleaned += other.dead_nodes_cleaned;
    }

    /// The wire form, with the generation held, the last frame answered and the uptime.
    pub fn to_stats(&self, generation: u64, frame: u64, uptime_ms: u64) -> Stats {
        Stats {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            generation,
            frame,
            frames_in: self.frames_in,
            answered: self.answered,
            skipped: self.skipped,
            bad: self.bad,
            meshes_in: self.meshes_in,
            meshes_bad: self.meshes_bad,
            dead_nodes_cleaned: self.dead_nodes_cleaned,
            uptime_ms,
            reserved: 0,
        }
    }
}
