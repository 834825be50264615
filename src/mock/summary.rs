//! Per-frame lines and the final summary of a mock (or replay) run.

use serde::Serialize;

/// One frame as the mock saw it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameLine {
    pub frame: u64,
    pub status: String,
    pub intersecting_pairs: u32,
    pub flagged_vertices: u32,
    pub round_trip_ms: f64,
    pub analysis_ms: f32,
    /// Largest correction force magnitude in the answer.
    pub max_force: f32,
}

/// The summary printed at the end (and as the last `--json` line).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    pub frames: u64,
    pub final_intersecting_pairs: u32,
    pub max_intersecting_pairs: u32,
    pub skipped: u64,
    pub bad: u64,
    pub round_trip_ms_p50: f64,
    pub round_trip_ms_p99: f64,
    pub untangle: bool,
    pub scene: String,
    pub vertices: usize,
}

/// Accumulates frame lines into a summary.
#[derive(Default)]
pub struct SummaryBuilder {
    summary: Summary,
    round_trips: Vec<f64>,
}

impl SummaryBuilder {
    pub fn new(scene: &str, vertices: usize, untangle: bool) -> Self {
        SummaryBuilder {
            summary: Summary {
                scene: scene.to_string(),
                vertices,
                untangle,
                ..Summary::default()
            },
            round_trips: Vec::new(),
        }
    }

    /// Adds a frame; `skipped_so_far` is the daemon's skipped counter from the answer.
    pub fn add(&mut self, line: &FrameLine, skipped_so_far: u64) {
        let s = &mut self.summary;
        s.frames += 1;
        if line.status == "ok" {
            s.final_intersecting_pairs = line.intersecting_pairs;
            s.max_intersecting_pairs = s.max_intersecting_pairs.max(line.intersecting_pairs);
        } else {
            s.bad += 1;
        }
        s.skipped = skipped_so_far;
        self.round_trips.push(line.round_trip_ms);
    }

    /// The summary with the percentiles.
    pub fn finish(mut self) -> Summary {
        self.round_trips.sort_by(f64::total_cmp);
        self.summary.round_trip_ms_p50 = percentile(&self.round_trips, 0.50);
        self.summary.round_trip_ms_p99 = percentile(&self.round_trips, 0.99);
        self.summary
    }
}

/// The `q` quantile of sorted values (nearest rank), 0 when empty.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }

    #[test]
    fn summary_counts_bad_and_max() {
        let mut b = SummaryBuilder::new("drape", 4, true);
        let line = |status: &str, pairs| FrameLine {
            frame: 0,
            status: status.into(),
            intersecting_pairs: pairs,
            flagged_vertices: 0,
            round_trip_ms: 1.0,
            analysis_ms: 0.0,
            max_force: 0.0,
        };
        b.add(&line("ok", 5), 0);
        b.add(&line("non_finite", 0), 1);
        b.add(&line("ok", 2), 1);
        let s = b.finish();
        assert_eq!(
            (
                s.frames,
                s.bad,
                s.max_intersecting_pairs,
                s.final_intersecting_pairs,
                s.skipped
            ),
            (3, 1, 5, 2, 1)
        );
    }
}
