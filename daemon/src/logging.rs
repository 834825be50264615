//! Tracing set-up: `RUST_LOG` filters (default `info`), and iceoryx2's own log routed into the
//! same subscriber.

use iceoryx2_log::{Log, LogLevel};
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

/// Installs a stderr tracing subscriber filtered by `RUST_LOG` (default `default_filter`) and
/// routes iceoryx2's log into it (errors only unless `RUST_LOG` names `iceoryx2`).
pub fn init_tracing(default_filter: &str) {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default_filter));
    let wants_iceoryx = std::env::var("RUST_LOG").is_ok_and(|v| v.contains("iceoryx2"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    iceoryx2_log::set_logger(&ICEORYX_LOGGER);
    iceoryx2_log::set_log_level(if wants_iceoryx {
        LogLevel::Trace
    } else {
        LogLevel::Error
    });
}
