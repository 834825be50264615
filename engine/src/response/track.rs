//! The closed loop: paths followed from frame to frame, a gain per path, and cleared paths held
//! apart until they settle.
//!
//! - **Tracking.** A path of this frame continues the path of the last frame that held most of
//!   the triangles its segments lie in on its side (the same intersection curve, moved a
//!   little, lies in mostly the same triangles). A path that matches none is new.
//! - **Gain.** A path asks for `gain * goal` of its pulls each step. A new path starts at
//!   [`ResponseSettings::gain`]; a path that is not smaller than when last seen (segments plus
//!   inside vertices) has its gain multiplied by [`ResponseSettings::gain_rise`], one that is
//!   smaller by [`ResponseSettings::gain_fall`], within `gain_min..=gain_max`. Whatever the
//!   gain, the step bound of [`super::correct`] caps the move.
//! - **Settling.** When a path vanishes, the inside vertices it pulled keep a flag
//!   ([`untangle_proto::flags::SETTLING`]) and a small separating push away from the point of
//!   the sheet they were pulled through, on the side they are on now, until they are the
//!   thickness apart (the simulator's, or [`ResponseSettings::settle_gap`] local edge lengths
//!   when it declared none) or [`ResponseSettings::settle_frames`] frames have passed, so a
//!   cleared tangle does not snap back.

use super::correct::{point, unit_normal, Corners, Pull};
use super::{Location, ResponseSettings, Target};
use crate::gia::Analysis;
use crate::mesh::Mesh;
use crate::vec3::Vec3;
use rustc_hash::FxHashMap;

/// How one path of this frame relates to the earlier frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTrack {
    /// The path's id in this frame's analysis.
    pub path: usize,
    /// A number that stays the same while the path is followed.
    pub track: u64,
    /// Frames the path has lived (1 on its first frame).
    pub age: u32,
    /// Whether it continues an earlier path and is smaller than when last seen.
    pub shrinking: bool,
    /// Whether it continues an earlier path.
    pub tracked: bool,
    /// Its gain this frame.
    pub gain: f64,
}

#[derive(Clone, Debug)]
struct TrackState {
    age: u32,
    size: usize,
    gain: f64,
    /// The pulled vertices and where on the partner they were pulled through.
    items: Vec<(u32, Location)>,
}

#[derive(Clone, Debug)]
struct Settle {
    frames_left: u32,
    /// Vertex, partner location, and the side (unit normal direction) it is held on once known.
    items: Vec<(u32, Location, Option<[f64; 3]>)>,
}

/// Paths across frames (see the module docs).
#[derive(Default)]
pub(crate) struct Tracker {
    next_id: u64,
    tracks: FxHashMap<u64, TrackState>,
    tri_track: FxHashMap<u32, u64>,
    votes: FxHashMap<u64, u32>,
    pub(crate) current: Vec<PathTrack>,
    settling: Vec<Settle>,
}

impl Tracker {
    /// Follows this frame's paths; `targets` are this frame's targets (their vertices become the
    /// paths' settling items).
    pub(crate) fn update(
        &mut self,
        analysis: &Analysis,
        targets: &[Target],
        settings: &ResponseSettings,
    ) {
        self.current.clear();
        let mut tracks = FxHashMap::default();
        let mut tri_track = FxHashMap::default();
        let mut matched = rustc_hash::FxHashSet::default();
        for path in &analysis.paths {
            self.votes.clear();
            for t in &path.segment_tris {
                if let Some(&id) = self.tri_track.get(t) {
                    *self.votes.entry(id).or_insert(0) += 1;
                }
            }
            let best = self
                .votes
                .iter()
                .max_by_key(|(&id, &n)| (n, std::cmp::Reverse(id)))
                .map(|(&id, _)| id);
            let size = path.segments.len() + path.inside_vertices.len();
            let (id, state, shrinking, tracked) =
                match best.and_then(|id| self.tracks.get(&id).map(|s| (id, s))) {
                    Some((id, old)) => {
                        matched.insert(id);
                        let shrinking = size < old.size;
                        let gain = if shrinking {
                            old.gain * settings.gain_fall
                        } else {
                            old.gain * settings.gain_rise
                        }
                        .clamp(settings.gain_min, settings.gain_max);
                        let id = if tracks.contains_key(&id) {
                            // A path that split: the second part is followed on its own.
                            self.next_id += 1;
                            self.next_id
                        } else {
                            id
                        };
                        (
                            id,
                            TrackState {
                                age: old.age.saturating_add(1),
                                size,
                                gain,
                                items: Vec::new(),
                            },
                            shrinking,
                            true,
                        )
                    }
                    None => {
                        self.next_id += 1;
                        (
                            self.next_id,
                            TrackState {
                                age: 1,
                                size,
                                gain: settings.gain.clamp(settings.gain_min, settings.gain_max),
                                items: Vec::new(),
                            },
                            false,
                            false,
                        )
                    }
                };
            self.current.push(PathTrack {
                path: path.id,
                track: id,
                age: state.age,
                shrinking,
                tracked,
                gain: state.gain,
            });
            for &t in &path.segment_tris {
                tri_track.insert(t, id);
            }
            tracks.insert(id, state);
        }
        for t in targets {
            if let Some(pt) = self.current.get(t.path as usize) {
                if let Some(s) = tracks.get_mut(&pt.track) {
                    s.items.push((t.vertex, t.at));
                }
            }
        }
        // Paths of the last frame that nothing continues have cleared: hold their vertices.
        for (id, old) in self.tracks.drain() {
            if !matched.contains(&id) && !old.items.is_empty() && settings.settle_frames > 0 {
                self.settling.push(Settle {
                    frames_left: settings.settle_frames,
                    items: old.items.into_iter().map(|(v, at)| (v, at, None)).collect(),
                });
            }
        }
        self.tracks = tracks;
        self.tri_track = tri_track;
    }

    /// The gain of path `path` this frame (1 for a settling pull).
    pub(crate) fn gain(&self, path: u32) -> f64 {
        self.current.get(path as usize).map_or(1.0, |t| t.gain)
    }

    /// The separating pulls of cleared paths, and their vertices (flag them). `busy(v)` says
    /// whether a live path already pulls `v` (then it is not held here).
    pub(crate) fn settle_pulls(
        &mut self,
        mesh: &Mesh,
        thickness: f64,
        settings: &ResponseSettings,
        busy: impl Fn(u32) -> bool,
        pulls: &mut Vec<Pull>,
        held: &mut Vec<u32>,
    ) {
        let nt = mesh.triangle_count() as u32;
        let nv = mesh.vertex_count() as u32;
        for s in &mut self.settling {
            let mut active = false;
            for (v, at, side) in &mut s.items {
                if *v >= nv || at.tri >= nt || busy(*v) {
                    continue;
                }
                let n = unit_normal(mesh, at.tri);
                let b = Corners::of_location(mesh, at);
                let p = point(mesh, &b);
                let x = mesh.positions[*v as usize];
                let d = (Vec3(x) - Vec3(p)).0;
                let along = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
                let dir = match side {
                    Some(dir) => *dir,
                    None if along != 0.0 && along.is_finite() => {
                        let dir = n.map(|c| c * along.signum());
                        *side = Some(dir);
                        dir
                    }
                    None => continue,
                };
                let gap_now = d[0] * dir[0] + d[1] * dir[1] + d[2] * dir[2];
                let [ta, tb, tc] = mesh.triangle_points(at.tri as usize);
                let h = ((Vec3(tb) - Vec3(ta)).norm()
                    + (Vec3(tc) - Vec3(tb)).norm()
                    + (Vec3(ta) - Vec3(tc)).norm())
                    / 3.0;
                let gap = if thickness > 0.0 {
                    thickness
                } else {
                    settings.settle_gap * h
                };
                // (A NaN distance holds nothing.)
                if gap_now.partial_cmp(&gap) != Some(std::cmp::Ordering::Less) {
                    continue;
                }
                active = true;
                held.push(*v);
                let g = gap - gap_now;
                pulls.push(Pull {
                    a: Corners::vertex(*v),
                    b,
                    goal: dir.map(|c| c * g),
                    path: u32::MAX,
                    predicted: false,
                });
            }
            s.frames_left = s.frames_left.saturating_sub(1);
            if !active {
                s.frames_left = 0;
            }
        }
        self.settling.retain(|s| s.frames_left > 0);
    }

    /// Whether cleared paths are still being held apart.
    pub(crate) fn is_settling(&self) -> bool {
        !self.settling.is_empty()
    }
}
