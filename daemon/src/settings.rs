//! The daemon's settings: limits, intervals, sizing hints. Loadable from a TOML file.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Size limits checked against every mesh header before anything is allocated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Most vertices a mesh may have.
    pub max_vertices: u32,
    /// Most triangles a mesh may have.
    pub max_triangles: u32,
    /// Most entries of a mesh's uv table.
    pub max_uvs: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_vertices: 2_000_000,
            max_triangles: 4_000_000,
            max_uvs: 4_000_000,
        }
    }
}

/// Settings of `untangle serve`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServeSettings {
    /// Mesh size limits.
    pub limits: Limits,
    /// How often the daemon wakes without traffic to clean up dead nodes and check for shutdown.
    pub housekeeping_interval_ms: u64,
    /// How often the counters are logged (at `info`), while frames arrive.
    pub log_interval_ms: u64,
    /// Vertices expected, to size each client's corrections segment up front (it grows as
    /// needed).
    pub expected_vertices: usize,
    /// Most clients served at a time (at most the protocol's `untangle_proto::qos::MAX_CLIENTS`,
    /// 128). A client beyond it has its mesh and frames answered `too_many_clients`.
    pub max_clients: usize,
    /// Run the analysis' load of large frames (the positions widened, checked and compared with
    /// the last frame; 32k vertices or more) on the rayon pool instead of the daemon's thread.
    /// The pass is bound by one core's memory bandwidth, so with a core to spare this can speed
    /// it up; on a machine whose cores are all busy a preempted helper stalls the frame (the
    /// daemon benchmark in `docs/benchmarks.md` has both). Off by default.
    pub parallel_load: bool,
    /// Gains of the response (the `[response]` table; see `ResponseSettings`). Forces are in the
    /// simulator's units; set your simulator's in `[response]` (the bundled mock scales what it
    /// receives by its own `force_gain`).
    pub response: untangle_engine::response::ResponseSettings,
}

impl Default for ServeSettings {
    fn default() -> Self {
        ServeSettings {
            limits: Limits::default(),
            housekeeping_interval_ms: 200,
            log_interval_ms: 5000,
            expected_vertices: 1024,
            max_clients: 64,
            parallel_load: false,
            response: Default::default(),
        }
    }
}

/// Why a settings file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("cannot read settings file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("settings file {path} is not valid: {message} (see `ServeSettings` for the keys)")]
    Parse { path: String, message: String },
}

impl ServeSettings {
    /// Reads settings from a TOML file; keys left out keep their defaults. An unknown key, at the
    /// top level or in any table (`[limits]`, `[response]`), is an error that names it.
    pub fn from_toml_file(path: &Path) -> Result<Self, SettingsError> {
        let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text).map_err(|message| SettingsError::Parse {
            path: path.display().to_string(),
            message,
        })
    }

    /// Parses settings from TOML text (unknown keys are errors, as for
    /// [`Self::from_toml_file`]).
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_file_keeps_defaults_and_unknown_keys_are_refused() {
        let s = ServeSettings::from_toml_str(
            "housekeeping_interval_ms = 50\n[limits]\nmax_vertices = 10\n",
        )
        .unwrap();
        assert_eq!(s.housekeeping_interval_ms, 50);
        assert_eq!(s.limits.max_vertices, 10);
        assert_eq!(s.limits.max_triangles, Limits::default().max_triangles);
        assert!(ServeSettings::from_toml_str("max_vertexes = 3").is_err());
    }

    #[test]
    fn unknown_keys_are_named_at_every_level() {
        let s =
            ServeSettings::from_toml_str("[response]\nstiffness = 50.0\ngain = 0.25\n").unwrap();
        assert_eq!((s.response.stiffness, s.response.gain), (50.0, 0.25));
        for (text, key) in [
            ("log_interval = 3\n", "log_interval"),
            ("[limits]\nmax_vertexes = 3\n", "max_vertexes"),
            ("[response]\nstifness = 50.0\n", "stifness"),
            // The offline resolve's own keys are no response settings.
            ("[response]\nrelax_iterations = 20\n", "relax_iterations"),
            ("[response]\npolish_rounds = 3\n", "polish_rounds"),
            ("[responce]\nstiffness = 50.0\n", "responce"),
        ] {
            let e = ServeSettings::from_toml_str(text).unwrap_err();
            assert!(e.contains(key), "{text:?}: {e}");
        }
    }
}
