//! A live view of the analysis in a Rerun viewer (`--rerun FILE.rrd`, `--rerun-connect[=ADDR]`
//! on `serve`, `demo`, `resolve` and `replay`): per frame the cloth, each path as a line strip in
//! its kind's colour, the inside regions, the loop vertices, the corrections as arrows, the
//! vertices with CCD switched off, and as plots the intersecting pairs, the paths by kind and
//! the analysis and response times.
//!
//! Built with the `rerun` cargo feature (`cargo build --release --features rerun`); without it
//! the flags are there and say so. The crate is `rerun` 0.36.3: open the files with the viewer
//! of the same version (`pip install rerun-sdk==0.36.3`, then `rerun FILE.rrd`).
//!
//! A frame goes one way: the daemon's processor (or the resolve) answers it, `capture` copies out
//! what the throttle keeps, and the view's own thread logs it, so the daemon never waits on the
//! view (when that thread falls behind, frames go without their heavy parts).
//!
//! - `processor`: a [`FrameProcessor`](crate::serve::FrameProcessor) that runs the daemon's own
//!   processor and captures what it found, so the daemon's frame loop does not know the view.
//! - `capture`: the throttle, and what of a frame is copied out for the view.
//! - `log_frame`: what one frame or one resolve iteration logs, entity by entity.
//! - `sink`: the recording stream (a file or a viewer) and the view's thread that writes it.

#[cfg(feature = "rerun")]
mod capture;
#[cfg(feature = "rerun")]
mod log_frame;
#[cfg(feature = "rerun")]
mod processor;
#[cfg(feature = "rerun")]
mod sink;
#[cfg(not(feature = "rerun"))]
mod without_rerun;

#[cfg(feature = "rerun")]
pub use sink::{Delivery, Viewer};
#[cfg(not(feature = "rerun"))]
pub use without_rerun::{Delivery, Viewer};

use std::path::PathBuf;

/// The version of the `rerun` crate the view is built with; the viewer (`rerun-sdk` on PyPI)
/// must be the same to open its files.
pub const RERUN_VERSION: &str = "0.36.3";

/// The recordings' application id (a blueprint saved for it applies to all of them).
pub const APPLICATION_ID: &str = "untangle";

/// Where a viewer listens by default (`rerun` started with no arguments).
pub const DEFAULT_VIEWER_ADDR: &str = "rerun+http://127.0.0.1:9876/proxy";

/// The view's command-line flags, shared by every command that has a view.
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct ViewArgs {
    /// Write a Rerun recording of the run (open it with `rerun FILE.rrd`, rerun-sdk 0.36.3).
    #[arg(long, value_name = "FILE.rrd", conflicts_with = "rerun_connect")]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running Rerun viewer: `--rerun-connect` for the default address
    /// (rerun+http://127.0.0.1:9876/proxy), `--rerun-connect=ADDR` for another.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = DEFAULT_VIEWER_ADDR)]
    pub rerun_connect: Option<String>,
    /// Log the cloth, paths, regions, arrows and flags of every Nth frame only (the plots get
    /// every frame).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub rerun_every: u64,
    /// Log the cloth, paths, regions, arrows and flags only of frames with paths (and of the
    /// first clean frame after them).
    #[arg(long)]
    pub rerun_paths_only: bool,
}

impl ViewArgs {
    /// Whether a view was asked for.
    pub fn wanted(&self) -> bool {
        self.rerun.is_some() || self.rerun_connect.is_some()
    }

    /// The flags again, as a command line (for the daemon `untangle demo` starts).
    pub fn to_args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(f) = &self.rerun {
            a.push("--rerun".into());
            a.push(f.display().to_string());
        }
        if let Some(addr) = &self.rerun_connect {
            a.push(format!("--rerun-connect={addr}"));
        }
        if self.wanted() {
            a.push(format!("--rerun-every={}", self.rerun_every));
            if self.rerun_paths_only {
                a.push("--rerun-paths-only".into());
            }
        }
        a
    }
}

/// Why the view could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("this untangle was built without the Rerun view: rebuild with `cargo build --release --features rerun`")]
    NotBuilt,
    #[error("cannot write the Rerun recording {path}: {message}")]
    File { path: String, message: String },
    #[error("cannot stream to the Rerun viewer at {addr}: {message}")]
    Connect { addr: String, message: String },
}

/// Which of a stream's frames get their heavy parts logged (the plots get every frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Throttle {
    /// Every Nth frame (1: all).
    pub every: u64,
    /// Only frames with paths, and the first clean frame after them (which clears them).
    pub paths_only: bool,
}

impl Throttle {
    /// Whether frame number `count` (0-based, per stream) is logged whole, given whether it
    /// has paths and whether the last frame logged whole had.
    pub fn logs(&self, count: u64, has_paths: bool, last_logged_had_paths: bool) -> bool {
        count.is_multiple_of(self.every.max(1))
            && (!self.paths_only || has_paths || last_logged_had_paths)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn throttle_keeps_every_nth_frame_and_the_clearing_one() {
        let all = Throttle {
            every: 1,
            paths_only: false,
        };
        assert!((0..5).all(|c| all.logs(c, false, false)));
        let third = Throttle {
            every: 3,
            paths_only: false,
        };
        let kept: Vec<u64> = (0..10).filter(|&c| third.logs(c, true, true)).collect();
        assert_eq!(kept, [0, 3, 6, 9]);
        let paths = Throttle {
            every: 1,
            paths_only: true,
        };
        assert!(!paths.logs(0, false, false));
        assert!(paths.logs(1, true, false));
        // The first clean frame after a tangled one clears the paths in the view.
        assert!(paths.logs(2, false, true));
        assert!(!paths.logs(3, false, false));
    }

    #[test]
    fn connect_takes_its_address_only_after_an_equals_sign() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            file: Option<String>,
            #[command(flatten)]
            view: ViewArgs,
        }
        let c = Cli::parse_from(["x", "--rerun-connect", "in.obj"]);
        assert_eq!(c.view.rerun_connect.as_deref(), Some(DEFAULT_VIEWER_ADDR));
        assert_eq!(c.file.as_deref(), Some("in.obj"));
        let c = Cli::parse_from(["x", "--rerun-connect=rerun+http://h:1/proxy"]);
        assert_eq!(
            c.view.rerun_connect.as_deref(),
            Some("rerun+http://h:1/proxy")
        );
        assert!(Cli::try_parse_from(["x", "--rerun", "a.rrd", "--rerun-connect"]).is_err());
    }

    #[test]
    fn demo_hands_the_flags_to_its_daemon() {
        let v = ViewArgs {
            rerun: Some("d.rrd".into()),
            rerun_every: 4,
            rerun_paths_only: true,
            ..Default::default()
        };
        assert_eq!(
            v.to_args(),
            ["--rerun", "d.rrd", "--rerun-every=4", "--rerun-paths-only"]
        );
        assert!(ViewArgs::default().to_args().is_empty());
    }
}
