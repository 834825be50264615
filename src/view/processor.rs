//! The daemon's processor with a view: each answered frame captured after the processor ran
//! and handed to the view's thread.

use super::capture::Capture;
use super::sink::Outbox;
use crate::mesh::{Mesh, Topology};
use crate::response::Physics;
use crate::serve::{FrameError, FrameOutput, FrameProcessor, GiaProcessor};

/// Runs a [`GiaProcessor`] and logs every frame it answers (its errors are not logged: the
/// frame stays out of the view, and the simulator gets the error as always).
pub struct ViewProcessor {
    inner: GiaProcessor,
    capture: Capture,
    outbox: Outbox,
    /// The simulator's number of the next frame.
    frame: u64,
}

impl ViewProcessor {
    pub(super) fn new(inner: GiaProcessor, capture: Capture, outbox: Outbox) -> Self {
        ViewProcessor {
            inner,
            capture,
            outbox,
            frame: 0,
        }
    }
}

impl FrameProcessor for ViewProcessor {
    fn new_client(&self, client: u32) -> Box<dyn FrameProcessor> {
        Box::new(ViewProcessor::new(
            self.inner.fresh(),
            self.capture.for_client(client),
            self.outbox.another(),
        ))
    }

    fn set_mesh(&mut self, mesh: &Mesh, topo: &Topology) {
        self.inner.set_mesh(mesh, topo);
        self.capture.new_generation();
    }

    fn set_physics(&mut self, physics: &Physics) {
        self.inner.set_physics(physics);
    }

    fn set_frame_dt(&mut self, dt: f64) {
        self.inner.set_frame_dt(dt);
    }

    fn set_frame_number(&mut self, frame: u64) {
        self.frame = frame;
        self.inner.set_frame_number(frame);
    }

    fn motion_unknown(&mut self) {
        self.inner.motion_unknown();
    }

    fn process(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        topo: &Topology,
    ) -> Result<&FrameOutput, FrameError> {
        self.inner.process(flat, mesh, topo)?;
        let f = self.capture.take(
            // (Rerun's sequence timelines are i64.)
            i64::try_from(self.frame).unwrap_or(i64::MAX),
            flat,
            mesh,
            self.inner.last_analysis(),
            Some(self.inner.last_output()),
        );
        let had_generation = f.world.as_ref().is_some_and(|w| w.generation.is_some());
        if !self.outbox.send(f) {
            self.capture.world_dropped(had_generation);
        }
        Ok(self.inner.last_output())
    }
}

impl Drop for ViewProcessor {
    /// The client left: the view's thread drops what it kept for its stream.
    fn drop(&mut self) {
        self.outbox.forget(self.capture.stream.clone());
    }
}
