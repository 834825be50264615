//! The recording stream (a file or a viewer) and the view's own thread that writes into it:
//! callers hand over what they captured ([`FrameData`]) and go on.

use super::capture::{Capture, FrameData, World};
use super::log_frame::Stream;
use super::processor::ViewProcessor;
use super::{Throttle, ViewArgs, ViewError};
use crate::gia::Analysis;
use crate::mesh::Mesh;
use crate::serve::{FrameProcessor, GiaProcessor};
use rustc_hash::FxHashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Messages queued for the view's thread (plots are small; heavy frames are bounded apart).
const QUEUE: usize = 1024;
/// Bytes of heavy parts that may wait for the view's thread before the daemon's next frames are
/// logged without theirs (about 40 frames of a 100k-vertex cloth; thousands of the demo's).
const HEAVY_BYTES_IN_FLIGHT: usize = 64 << 20;

/// Whether a caller may wait for the view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Never wait (the daemon): when the view's thread is behind, a frame's heavy parts are
    /// dropped (its plots kept, the drops plotted as `view_dropped_frames`).
    DropWhenBehind,
    /// Wait: every frame is logged whole as the throttle says (replay, resolve).
    Complete,
}

enum Msg {
    Frame(Box<FrameData>),
    Flush(mpsc::Sender<()>),
    /// A stream ended (its client left): drop what the thread keeps for it.
    Forget(Arc<str>),
    /// Close the recording (a file gets its footer) and end the thread.
    Close(mpsc::Sender<()>),
}

/// How long closing or flushing waits for the view's thread (a viewer that does not take the
/// stream must not keep the daemon from stopping).
const WAIT: Duration = Duration::from_secs(10);

/// A caller's end of the queue to the view's thread.
pub(crate) struct Outbox {
    tx: SyncSender<Msg>,
    delivery: Delivery,
    heavy: Arc<AtomicUsize>,
    /// Heavy parts dropped since the last frame that got through.
    dropped: u64,
    /// Heavy parts dropped by every caller of the viewer.
    total_dropped: Arc<AtomicU64>,
    warned: bool,
}

impl Outbox {
    pub(crate) fn another(&self) -> Outbox {
        Outbox {
            tx: self.tx.clone(),
            delivery: self.delivery,
            heavy: self.heavy.clone(),
            dropped: 0,
            total_dropped: self.total_dropped.clone(),
            warned: false,
        }
    }

    /// Hands `f` to the view's thread; false when its heavy parts were dropped (the view was
    /// behind), so the caller can log its next frame whole.
    pub(crate) fn send(&mut self, mut f: FrameData) -> bool {
        let had_world = f.world.is_some();
        let bytes = f.world.as_ref().map_or(0, World::bytes);
        let waiting = self.heavy.load(Ordering::Acquire);
        // (A frame goes whole when nothing waits, however large it is.)
        if self.delivery == Delivery::DropWhenBehind
            && bytes > 0
            && waiting > 0
            && waiting + bytes > HEAVY_BYTES_IN_FLIGHT
        {
            f.world = None;
            self.dropped += 1;
            self.total_dropped.fetch_add(1, Ordering::Relaxed);
            if !self.warned {
                tracing::warn!(
                    stream = &*f.stream,
                    "the Rerun view is behind the daemon: frames are logged without their cloth and paths (see --rerun-every)"
                );
                self.warned = true;
            }
        }
        let bytes = f.world.as_ref().map_or(0, World::bytes);
        f.plots.dropped = self.dropped;
        self.heavy.fetch_add(bytes, Ordering::AcqRel);
        let sent = match self.delivery {
            Delivery::Complete => self.tx.send(Msg::Frame(Box::new(f))).is_ok(),
            Delivery::DropWhenBehind => match self.tx.try_send(Msg::Frame(Box::new(f))) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => {
                    self.dropped += 1;
                    self.total_dropped.fetch_add(1, Ordering::Relaxed);
                    false
                }
                Err(TrySendError::Disconnected(_)) => false,
            },
        };
        if sent {
            self.dropped = 0;
        } else {
            self.heavy.fetch_sub(bytes, Ordering::AcqRel);
        }
        !had_world || (sent && bytes > 0)
    }

    /// Tells the view's thread that stream `stream` ended.
    pub(crate) fn forget(&self, stream: Arc<str>) {
        let _ = self.tx.try_send(Msg::Forget(stream));
    }

    /// Waits until everything sent so far is written (at most [`WAIT`] for the queue, and as
    /// long again for the sink).
    pub(crate) fn flush(&self) {
        let (ack, done) = mpsc::channel();
        if send_within(&self.tx, Msg::Flush(ack), WAIT) && done.recv_timeout(2 * WAIT).is_err() {
            tracing::warn!("the Rerun view did not catch up within {WAIT:?}: it may be incomplete");
        }
    }
}

/// The view's thread: logs each frame of each stream, in order.
fn write(rec: rerun::RecordingStream, rx: Receiver<Msg>, heavy: Arc<AtomicUsize>) {
    let mut streams: FxHashMap<Arc<str>, Stream> = FxHashMap::default();
    for msg in rx {
        match msg {
            Msg::Frame(f) => {
                let bytes = f.world.as_ref().map_or(0, World::bytes);
                streams
                    .entry(f.stream.clone())
                    .or_insert_with(|| Stream::new(f.stream.clone()))
                    .log(&rec, &f);
                drop(f);
                heavy.fetch_sub(bytes, Ordering::AcqRel);
            }
            Msg::Flush(ack) => {
                flush(&rec);
                let _ = ack.send(());
            }
            Msg::Forget(stream) => {
                streams.remove(&stream);
            }
            Msg::Close(ack) => {
                flush(&rec);
                drop(rec);
                let _ = ack.send(());
                return;
            }
        }
    }
}

/// Sends `msg`, waiting at most `wait` for room in the queue; false when it could not.
fn send_within(tx: &SyncSender<Msg>, mut msg: Msg, wait: Duration) -> bool {
    let deadline = std::time::Instant::now() + wait;
    loop {
        match tx.try_send(msg) {
            Ok(()) => return true,
            Err(TrySendError::Disconnected(_)) => return false,
            Err(TrySendError::Full(m)) if std::time::Instant::now() < deadline => {
                msg = m;
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(TrySendError::Full(_)) => return false,
        }
    }
}

fn flush(rec: &rerun::RecordingStream) {
    if let Err(e) = rec.flush_with_timeout(WAIT) {
        tracing::warn!("the Rerun recording could not be flushed: {e}");
    }
}

/// A Rerun recording being written (to a file or a viewer) by a thread of its own.
pub struct Viewer {
    outbox: Mutex<Outbox>,
    throttle: Throttle,
    /// The resolve's capture (one resolve a viewer).
    resolve: Mutex<Capture>,
}

impl Viewer {
    /// Opens the view `args` ask for (`Ok(None)` when none was asked for), under the
    /// application id [`APPLICATION_ID`](super::APPLICATION_ID). A file that cannot be created,
    /// or a viewer address that is not one, is an error now, before any work.
    pub fn open(args: &ViewArgs) -> Result<Option<Viewer>, ViewError> {
        let builder = rerun::RecordingStreamBuilder::new(super::APPLICATION_ID);
        let rec = if let Some(path) = &args.rerun {
            let err = |message: String| ViewError::File {
                path: path.display().to_string(),
                message,
            };
            // The file sink reports a bad path on its own thread only: try the path first.
            std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
            builder.save(path).map_err(|e| err(e.to_string()))?
        } else if let Some(addr) = &args.rerun_connect {
            builder
                .connect_grpc_opts(addr.clone())
                .map_err(|e| ViewError::Connect {
                    addr: addr.clone(),
                    message: e.to_string(),
                })?
        } else {
            return Ok(None);
        };
        let throttle = Throttle {
            every: args.rerun_every.max(1),
            paths_only: args.rerun_paths_only,
        };
        let (tx, rx) = mpsc::sync_channel(QUEUE);
        let heavy = Arc::new(AtomicUsize::new(0));
        let h = heavy.clone();
        std::thread::Builder::new()
            .name("untangle-view".into())
            .spawn(move || write(rec, rx, h))
            .map_err(|e| ViewError::File {
                path: "(the view's thread)".into(),
                message: e.to_string(),
            })?;
        Ok(Some(Viewer {
            outbox: Mutex::new(Outbox {
                tx,
                delivery: Delivery::Complete,
                heavy,
                dropped: 0,
                total_dropped: Arc::new(AtomicU64::new(0)),
                warned: false,
            }),
            throttle,
            resolve: Mutex::new(Capture::new("resolve", "iteration", throttle)),
        }))
    }

    /// The daemon's processor `inner` with its frames logged as stream `stream` on the
    /// timeline `frame` (the simulator's frame numbers); as the daemon's model, each client's
    /// processor ([`FrameProcessor::new_client`]) logs as `client_<id>`.
    pub fn wrap(
        &self,
        inner: GiaProcessor,
        stream: &str,
        delivery: Delivery,
    ) -> Box<dyn FrameProcessor> {
        let mut outbox = self.lock().another();
        outbox.delivery = delivery;
        Box::new(ViewProcessor::new(
            inner,
            Capture::new(stream, "frame", self.throttle),
            outbox,
        ))
    }

    /// Logs iteration `iteration` of a resolve: `mesh` and its `analysis`, on the timeline
    /// `iteration`.
    pub fn resolve_iteration(&self, iteration: usize, mesh: &Mesh, analysis: &Analysis) {
        let flat: Vec<f32> = mesh.positions.iter().flatten().map(|&x| x as f32).collect();
        let index = i64::try_from(iteration).unwrap_or(i64::MAX);
        let f = self
            .resolve
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take(index, &flat, mesh, analysis, None);
        self.lock().send(f);
    }

    /// Waits until everything logged so far is written.
    pub fn flush(&self) {
        self.lock().flush();
    }

    /// Frames whose heavy parts were dropped because the view's thread was behind (or, for a
    /// full queue, the whole frame), over every processor of this viewer.
    pub fn dropped_frames(&self) -> u64 {
        self.lock().total_dropped.load(Ordering::Relaxed)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Outbox> {
        self.outbox.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Drop for Viewer {
    /// Closes the recording: what was logged is written (a file gets its footer); frames that
    /// processors still alive log after this are not.
    fn drop(&mut self) {
        let (ack, done) = mpsc::channel();
        let sent = send_within(&self.lock().tx, Msg::Close(ack), WAIT);
        if !sent || done.recv_timeout(2 * WAIT).is_err() {
            tracing::warn!(
                "the Rerun view did not close within {WAIT:?}: the recording may be incomplete"
            );
        }
    }
}
