//! Recordings of a stream (mesh and frames) in bincode 2, for `untangle demo --record` and
//! `untangle replay`: a sequence of [`Record`]s, the first a [`Record::Header`].

use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// First bytes of every recording's header record.
pub const RECORDING_MAGIC: [u8; 8] = *b"UNTGREC3";
/// The header magic of recordings whose meshes carry no `self_contact` (read as
/// [`untangle_proto::self_contact::SIMULATOR`]).
pub const RECORDING_MAGIC_2: [u8; 8] = *b"UNTGREC2";
/// Largest record accepted when reading (a hostile file cannot make the reader allocate more).
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// One record of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Record {
    /// Names the stream.
    Header { magic: [u8; 8], scene: String },
    /// A mesh: it applies to the frames after it.
    Mesh {
        triangles: Vec<[u32; 3]>,
        uvs: Vec<[f32; 2]>,
        /// The mass of every vertex the simulator declared (0: none declared).
        mass: f32,
        /// The time step it declared, seconds (0: none).
        dt: f32,
        /// The collision thickness it declared, world units (0: none).
        thickness: f32,
        /// Who it declared keeps the cloth from passing through itself: a
        /// [`untangle_proto::self_contact`] value.
        self_contact: u32,
    },
    /// The positions of one frame.
    Frame {
        frame: u64,
        positions: Vec<[f32; 3]>,
    },
}

/// A record of an [`RECORDING_MAGIC_2`] recording (its meshes have no `self_contact`).
#[derive(Deserialize)]
enum Record2 {
    Header {
        magic: [u8; 8],
        scene: String,
    },
    Mesh {
        triangles: Vec<[u32; 3]>,
        uvs: Vec<[f32; 2]>,
        mass: f32,
        dt: f32,
        thickness: f32,
    },
    Frame {
        frame: u64,
        positions: Vec<[f32; 3]>,
    },
}

impl From<Record2> for Record {
    fn from(r: Record2) -> Record {
        match r {
            Record2::Header { magic, scene } => Record::Header { magic, scene },
            Record2::Mesh {
                triangles,
                uvs,
                mass,
                dt,
                thickness,
            } => Record::Mesh {
                triangles,
                uvs,
                mass,
                dt,
                thickness,
                self_contact: untangle_proto::self_contact::SIMULATOR,
            },
            Record2::Frame { frame, positions } => Record::Frame { frame, positions },
        }
    }
}

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("recording {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("recording {path} is not valid: {message}")]
    Format { path: String, message: String },
}

type Cfg = bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Varint,
    bincode::config::Limit<MAX_RECORD_BYTES>,
>;

fn config() -> Cfg {
    bincode::config::standard().with_limit::<MAX_RECORD_BYTES>()
}

/// Writes records to a file as they come.
pub struct Recorder {
    path: String,
    out: BufWriter<File>,
}

impl Recorder {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, scene: &str) -> Result<Self, RecordError> {
        let p = path.display().to_string();
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: p.clone(),
            source,
        })?;
        let mut r = Recorder {
            path: p,
            out: BufWriter::new(file),
        };
        r.write(&Record::Header {
            magic: RECORDING_MAGIC,
            scene: scene.to_string(),
        })?;
        Ok(r)
    }

    /// Appends one record.
    pub fn write(&mut self, record: &Record) -> Result<(), RecordError> {
        bincode::serde::encode_into_std_write(record, &mut self.out, config()).map_err(|e| {
            RecordError::Format {
                path: self.path.clone(),
                message: e.to_string(),
            }
        })?;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.out.flush().map_err(|source| RecordError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

/// Reads a whole recording, checking its header.
pub fn read_recording(path: &Path) -> Result<(String, Vec<Record>), RecordError> {
    let p = path.display().to_string();
    let file = File::open(path).map_err(|source| RecordError::Io {
        path: p.clone(),
        source,
    })?;
    let mut input = BufReader::new(file);
    let fmt = |message: String| RecordError::Format {
        path: p.clone(),
        message,
    };
    let first: Record = bincode::serde::decode_from_std_read(&mut input, config())
        .map_err(|e| fmt(e.to_string()))?;
    // (The header record is encoded alike in both formats.)
    let (scene, current) = match first {
        Record::Header { magic, scene } if magic == RECORDING_MAGIC => (scene, true),
        Record::Header { magic, scene } if magic == RECORDING_MAGIC_2 => (scene, false),
        _ => {
            return Err(fmt(
                "it does not start with an untangle recording header".into()
            ))
        }
    };
    let mut records = Vec::new();
    loop {
        let next = if current {
            bincode::serde::decode_from_std_read::<Record, _, _>(&mut input, config())
        } else {
            bincode::serde::decode_from_std_read::<Record2, _, _>(&mut input, config())
                .map(Record::from)
        };
        match next {
            Ok(Record::Mesh { self_contact, .. })
                if !matches!(
                    self_contact,
                    untangle_proto::self_contact::SIMULATOR | untangle_proto::self_contact::DAEMON
                ) =>
            {
                return Err(fmt(format!(
                    "a mesh declares unknown self_contact {self_contact}"
                )))
            }
            Ok(r) => records.push(r),
            Err(bincode::error::DecodeError::UnexpectedEnd { .. }) => break,
            Err(bincode::error::DecodeError::Io { inner, .. })
                if inner.kind() == std::io::ErrorKind::UnexpectedEof =>
            {
                break
            }
            Err(e) => return Err(fmt(e.to_string())),
        }
    }
    Ok((scene, records))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back() {
        let dir = std::env::temp_dir().join(format!("untangle-rec-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("a.bin");
        let mut r = Recorder::create(&path, "drape").unwrap();
        let mesh = Record::Mesh {
            triangles: vec![[0, 1, 2]],
            uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            mass: 1e-3,
            dt: 0.01,
            thickness: 0.0,
            self_contact: untangle_proto::self_contact::DAEMON,
        };
        let frame = Record::Frame {
            frame: 3,
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]],
        };
        r.write(&mesh).unwrap();
        r.write(&frame).unwrap();
        r.finish().unwrap();
        let (scene, recs) = read_recording(&path).unwrap();
        assert_eq!(scene, "drape");
        assert_eq!(recs, vec![mesh, frame.clone()]);
        // A recording of the format before: its meshes are kept apart by the simulator.
        let mut old = Vec::new();
        let header = Record::Header {
            magic: RECORDING_MAGIC_2,
            scene: "old".into(),
        };
        bincode::serde::encode_into_std_write(&header, &mut old, config()).unwrap();
        #[derive(Serialize)]
        enum Old {
            _Header,
            Mesh {
                triangles: Vec<[u32; 3]>,
                uvs: Vec<[f32; 2]>,
                mass: f32,
                dt: f32,
                thickness: f32,
            },
        }
        let old_mesh = Old::Mesh {
            triangles: vec![[0, 1, 2]],
            uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            mass: 1e-3,
            dt: 0.01,
            thickness: 0.0,
        };
        bincode::serde::encode_into_std_write(&old_mesh, &mut old, config()).unwrap();
        bincode::serde::encode_into_std_write(&frame, &mut old, config()).unwrap();
        std::fs::write(&path, &old).unwrap();
        let (scene, recs) = read_recording(&path).unwrap();
        assert_eq!(scene, "old");
        assert_eq!(recs.len(), 2);
        assert!(matches!(
            recs[0],
            Record::Mesh {
                self_contact: untangle_proto::self_contact::SIMULATOR,
                mass: 1e-3,
                ..
            }
        ));
        assert_eq!(recs[1], frame);
        std::fs::write(&path, b"garbage!garbage!").unwrap();
        assert!(read_recording(&path).is_err());
    }
}
