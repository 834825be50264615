//! Tracing set-up: `RUST_LOG` filters (default `info`), and iceoryx2's own log routed into the
//! same subscriber. Colour only when stderr is a terminal and `NO_COLOR` is unset or empty, so a
//! log redirected to a file or a pipe is plain text.

use iceoryx2_log::{Log, LogLevel};
use std::io::IsTerminal;
use tracing_subscriber::fmt::MakeWriter;
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::EnvFilter;

struct IceoryxToTracing;

impl Log for IceoryxToTracing {
    fn log(&self, level: LogLevel, origin: std::fmt::Arguments, message: std::fmt::Arguments) {
        match level {
            LogLevel::Trace => tracing::trace!(target: "iceoryx2", "{origin}: {message}"),
            LogLevel::Debug => tracing::debug!(target: "iceoryx2", "{origin}: {message}"),
            LogLevel::Info => tracing::info!(target: "iceoryx2", "{origin}: {message}"),
            LogLevel::Warn => tracing::warn!(target: "iceoryx2", "{origin}: {message}"),
            LogLevel::Error | LogLevel::Fatal => {
                tracing::error!(target: "iceoryx2", "{origin}: {message}")
            }
        }
    }
}

static ICEORYX_LOGGER: IceoryxToTracing = IceoryxToTracing;

/// Whether log lines written to `stream` get ANSI colour codes: only on a terminal, and not when
/// `NO_COLOR` is set to a non-empty value (<https://no-color.org/>).
fn wants_colour(stream: &impl IsTerminal) -> bool {
    stream.is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// The subscriber [`init_tracing`] installs, writing to `writer`, with colour when `ansi`.
fn subscriber<W>(filter: EnvFilter, writer: W, ansi: bool) -> impl tracing::Subscriber + Send + Sync
where
    W: for<'w> MakeWriter<'w> + Send + Sync + 'static,
{
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(writer)
        .with_ansi(ansi)
        .finish()
}

/// Installs a stderr tracing subscriber filtered by `RUST_LOG` (default `default_filter`) and
/// routes iceoryx2's log into it (errors only unless `RUST_LOG` names `iceoryx2`). Colour only
/// when stderr is a terminal.
pub fn init_tracing(default_filter: &str) {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default_filter));
    let wants_iceoryx = std::env::var("RUST_LOG").is_ok_and(|v| v.contains("iceoryx2"));
    let ansi = wants_colour(&std::io::stderr());
    let _ = subscriber(filter, std::io::stderr, ansi).try_init();
    iceoryx2_log::set_logger(&ICEORYX_LOGGER);
    iceoryx2_log::set_log_level(if wants_iceoryx {
        LogLevel::Trace
    } else {
        LogLevel::Error
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Logs one event through the subscriber [`init_tracing`] builds, writing to `path`, with
    /// colour as [`wants_colour`] decides for that file unless `ansi` overrides it; returns the
    /// text written.
    fn log_to_file(path: &std::path::Path, ansi: Option<bool>) -> String {
        let file = std::fs::File::create(path).unwrap();
        let ansi = ansi.unwrap_or_else(|| wants_colour(&file));
        let sub = subscriber(EnvFilter::new("info"), Mutex::new(file), ansi);
        tracing::subscriber::with_default(sub, || {
            tracing::info!(session = "cloth", "serving");
            tracing::warn!("a frame was skipped");
        });
        let text = std::fs::read_to_string(path).unwrap();
        let _ = std::fs::remove_file(path);
        text
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!(
            "untangle-logging-{}-{name}.log",
            std::process::id()
        ))
    }

    #[test]
    fn a_file_is_not_a_terminal() {
        let path = scratch("terminal");
        let file = std::fs::File::create(&path).unwrap();
        assert!(!wants_colour(&file));
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_log_written_to_a_file_has_no_colour_codes() {
        let text = log_to_file(&scratch("plain"), None);
        assert!(
            text.contains("serving") && text.contains("session=\"cloth\""),
            "{text:?}"
        );
        assert!(text.contains("a frame was skipped"), "{text:?}");
        assert!(
            !text.contains('\x1b'),
            "escape codes in a log file: {text:?}"
        );
    }

    #[test]
    fn colour_when_asked_for_has_escape_codes() {
        // The check above can fail: the same subscriber with colour on writes escape codes.
        let text = log_to_file(&scratch("colour"), Some(true));
        assert!(
            text.contains("\x1b["),
            "no escape codes with colour on: {text:?}"
        );
    }
}
