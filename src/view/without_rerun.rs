//! The view when built without the `rerun` feature: asking for it is an error that says how to
//! get it, and nothing else changes.

use super::{ViewArgs, ViewError};
use crate::gia::Analysis;
use crate::mesh::Mesh;
use crate::serve::{FrameProcessor, GiaProcessor};

/// A view that cannot exist in this build (no value of it can be made).
pub enum Viewer {}

/// See the `rerun` build's `Delivery`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    DropWhenBehind,
    Complete,
}

impl Viewer {
    /// `Ok(None)` when no view was asked for; asking for one is [`ViewError::NotBuilt`].
    pub fn open(args: &ViewArgs) -> Result<Option<Viewer>, ViewError> {
        if args.wanted() {
            Err(ViewError::NotBuilt)
        } else {
            Ok(None)
        }
    }

    /// See the `rerun` build's `Viewer::wrap`.
    pub fn wrap(
        &self,
        _inner: GiaProcessor,
        _stream: &str,
        _delivery: Delivery,
    ) -> Box<dyn FrameProcessor> {
        match *self {}
    }

    /// See the `rerun` build's `Viewer::resolve_iteration`.
    pub fn resolve_iteration(&self, _iteration: usize, _mesh: &Mesh, _analysis: &Analysis) {
        match *self {}
    }

    /// See the `rerun` build's `Viewer::flush`.
    pub fn flush(&self) {
        match *self {}
    }

    /// See the `rerun` build's `Viewer::dropped_frames`.
    pub fn dropped_frames(&self) -> u64 {
        match *self {}
    }
}
