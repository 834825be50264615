//! C API of the untangle client (`include/untangle.h`, generated from this file by cbindgen).
//!
//! Every function returns an `int` result code (`UNTANGLE_OK` or one of the `UNTANGLE_ERR_*`
//! codes) and, on failure, leaves a message for [`untangle_last_error`] (per thread). No panic
//! crosses the boundary: each entry point runs under `catch_unwind` and turns a panic into
//! `UNTANGLE_ERR_PANIC`.
//!
//! ```c
//! untangle_client *c = NULL;
//! if (untangle_connect("demo", 2.0, 0, &c) != UNTANGLE_OK) { puts(untangle_last_error()); return 1; }
//! untangle_physics physics = {0};
//! physics.mass = 0.001f; /* 1 g a vertex */
//! physics.dt = 0.002f;   /* a 2 ms step */
//! untangle_set_mesh_with(c, triangles, triangle_count, uvs, vertex_count, &physics);
//! for (uint64_t frame = 0; frame < 600; frame++) {
//!     if (untangle_step(c, frame, positions, vertex_count) == UNTANGLE_OK) {
//!         /* add forces[v] for this one step; CCD off where flags[v] != 0 */
//!         untangle_copy_corrections(c, forces, NULL, NULL, flags, vertex_count);
//!     }
//! }
//! untangle_free(c);
//! ```
//!
//! A client is not thread-safe: use it from one thread at a time.

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};
use untangle_client::{Answer, Client, ClientError, ClientOptions, Mass, Physics, SelfContact};
use untangle_proto::{Status, VertexCorrection};

/// Success.
pub const UNTANGLE_OK: i32 = 0;
/// A null pointer, a misaligned array, a bad session name or counts that do not fit.
pub const UNTANGLE_ERR_BAD_ARGUMENT: i32 = 1;
/// No daemon serves the session (within the timeout).
pub const UNTANGLE_ERR_NO_DAEMON: i32 = 2;
/// No answer within the timeout. The client lets its ports go (so a restarted daemon can
/// create the session again); the next call reconnects, then send the mesh again.
pub const UNTANGLE_ERR_TIMEOUT: i32 = 3;
/// The daemon rejected the mesh (the message says why).
pub const UNTANGLE_ERR_MESH_REJECTED: i32 = 4;
/// No mesh accepted yet (or the client reconnected after a timeout): call `untangle_set_mesh`.
pub const UNTANGLE_ERR_NO_MESH: i32 = 5;
/// The daemon answered the frame with an error status (see `untangle_get_report`'s `status`).
pub const UNTANGLE_ERR_FRAME_REJECTED: i32 = 6;
/// An iceoryx2 operation failed.
pub const UNTANGLE_ERR_IPC: i32 = 7;
/// No answer is held (no successful step yet).
pub const UNTANGLE_ERR_NO_ANSWER: i32 = 8;
/// The session's services were set up by another program than an untangle daemon (the
/// message names the service and what differs): stop that program or pick another session.
pub const UNTANGLE_ERR_FOREIGN_SESSION: i32 = 9;
/// The session holds as many clients as the protocol allows: free a client, or use another
/// session.
pub const UNTANGLE_ERR_SESSION_FULL: i32 = 10;
/// A bug in the library: it panicked (the message says where). The client should be freed.
pub const UNTANGLE_ERR_PANIC: i32 = 99;

/// Any nonzero correction `flags` means: switch CCD off for this vertex this step. Bits:
/// the vertex lies in an inside region.
pub const UNTANGLE_FLAG_INSIDE: u32 = 1;
/// The vertex is in the band around an intersection line.
pub const UNTANGLE_FLAG_NEAR_PATH: u32 = 2;
/// The vertex receives a boundary-push force.
pub const UNTANGLE_FLAG_BOUNDARY_PUSH: u32 = 4;
/// The vertex belongs to a path that cleared in the last frames: it is still held apart from
/// the sheet it crossed (CCD off, a small separating push).
pub const UNTANGLE_FLAG_SETTLING: u32 = 8;

/// `untangle_report.units`: response units (the mesh declared no masses, or no time step is
/// known). `force` is `stiffness x distance` capped per contribution, for the simulator to
/// scale; `velocity` is zero; `displacement` is a direct-separation suggestion (world units).
pub const UNTANGLE_UNITS_RESPONSE: u32 = 0;
/// `untangle_report.units`: physical units (masses and a time step declared). `force`,
/// `velocity` and `displacement` are one correction in three forms: apply exactly one, once,
/// this step (`force = mass * velocity / dt`, `displacement = velocity * dt`).
pub const UNTANGLE_UNITS_PHYSICAL: u32 = 1;

/// `untangle_physics.self_contact`: the simulator has cloth-cloth (self-)collision of its own;
/// the daemon only untangles.
pub const UNTANGLE_SELF_CONTACT_SIMULATOR: u32 = 0;
/// `untangle_physics.self_contact`: the simulator has no self-collision. Besides untangling,
/// the daemon pushes apart vertices about to come closer than the thickness (`thickness`, or a
/// fraction of the local edge length when 0) to a triangle of the cloth
/// (`untangle_report.kept_apart` counts them).
pub const UNTANGLE_SELF_CONTACT_DAEMON: u32 = 1;

/// A connection to the daemon of one session (opaque).
pub struct UntangleClient {
    session: String,
    options: ClientOptions,
    /// `None` after a timeout (ports let go) until the next call reconnects.
    client: Option<Client>,
    /// The last answer: a borrowed shared-memory sample, released before the next exchange.
    answer: Option<Answer>,
    reason: CString,
    /// When the last exchange began (for the round-trip time).
    sent_at: Instant,
    /// The time step the frames declare (`untangle_set_dt`; 0: the mesh's). Kept here so it
    /// survives a reconnect.
    frame_dt: f32,
}

/// What the daemon needs to know of the simulator for corrections in physical units, given to
/// `untangle_set_mesh_with`. A zeroed struct (`untangle_physics p = {0};`) declares nothing.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct UntanglePhysics {
    /// One mass per vertex (`vertex_count` floats, the simulator's mass unit, each `>= 0`;
    /// `0` pins a vertex: no correction moves it, its partner takes the whole correction), or
    /// NULL.
    pub masses: *const f32,
    /// With `masses` NULL: the mass of every vertex (`> 0`), or 0 for no masses (response
    /// units). Must be 0 when `masses` is given.
    pub mass: f32,
    /// The simulator's time step in seconds (0: not given; `untangle_set_dt` gives it per frame).
    pub dt: f32,
    /// The simulator's collision thickness in world units (0: not given).
    pub thickness: f32,
    /// Who keeps the cloth from passing through itself: `UNTANGLE_SELF_CONTACT_SIMULATOR` (0)
    /// or `UNTANGLE_SELF_CONTACT_DAEMON`.
    pub self_contact: u32,
}

/// The correction of one vertex: the protocol's `VertexCorrection` (40 bytes). With
/// `UNTANGLE_UNITS_PHYSICAL` the three vectors are one correction: a simulator applies the one
/// its integrator takes, once, this step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UntangleCorrection {
    /// Force to add to the vertex for this one step (physical units: mass unit x world unit /
    /// s^2), for force-based integrators.
    pub force: [f32; 3],
    /// The same correction as a velocity change (world unit / s), for velocity-based
    /// integrators; zero in response units.
    pub velocity: [f32; 3],
    /// The same correction as a position change (world units), added to the predicted position
    /// by position-based integrators (PBD, XPBD, VBD).
    pub displacement: [f32; 3],
    /// Nonzero: switch continuous collision detection off for this vertex (`UNTANGLE_FLAG_*`).
    pub flags: u32,
}

// The corrections are handed out in place: both layouts must be the same.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(size_of::<UntangleCorrection>() == size_of::<VertexCorrection>());
    assert!(align_of::<UntangleCorrection>() == align_of::<VertexCorrection>());
    assert!(offset_of!(UntangleCorrection, force) == offset_of!(VertexCorrection, force));
    assert!(offset_of!(UntangleCorrection, velocity) == offset_of!(VertexCorrection, velocity));
    assert!(
        offset_of!(UntangleCorrection, displacement) == offset_of!(VertexCorrection, displacement)
    );
    assert!(offset_of!(UntangleCorrection, flags) == offset_of!(VertexCorrection, flags));
};

/// The numbers of the last answer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UntangleReport {
    /// Mesh generation answered.
    pub generation: u64,
    /// Frame answered (the one stepped, or a newer one if the daemon skipped it).
    pub frame: u64,
    /// Status code: 0 ok, else see `untangle_status_name`.
    pub status: u32,
    /// Corrections held (the vertex count when ok, else 0).
    pub vertex_count: u32,
    /// Intersecting triangle pairs.
    pub intersecting_pairs: u32,
    /// Intersection segments.
    pub segments: u32,
    /// Paths per kind: CLOSED, LL, BLI, BLB, BB, BI, II, reserved.
    pub path_counts: [u32; 8],
    /// Vertices with nonzero flags.
    pub flagged_vertices: u32,
    /// Vertices the daemon pushed apart this frame to keep the cloth from passing through itself
    /// (0 unless the mesh declared `UNTANGLE_SELF_CONTACT_DAEMON`).
    pub kept_apart: u32,
    /// Frames the daemon has skipped so far.
    pub frames_skipped: u64,
    /// Milliseconds: load (positions widened and checked), broad phase, narrow phase, paths,
    /// regions, response, analysis total, daemon total.
    pub timings_ms: [f32; 8],
    /// Milliseconds from publishing the frame to receiving its answer, on this client's clock.
    pub roundtrip_ms: f64,
    /// What the corrections are measured in: `UNTANGLE_UNITS_RESPONSE` or
    /// `UNTANGLE_UNITS_PHYSICAL`.
    pub units: u32,
    /// The time step (seconds) the corrections are for (0 in response units).
    pub dt: f32,
    /// Paths of this frame that continue a path of an earlier frame.
    pub tracked_paths: u32,
    /// Paths smaller than when last seen (their gain falls).
    pub shrinking_paths: u32,
    /// Paths not smaller than when last seen (their gain rises, within the step bound).
    pub stalled_paths: u32,
    /// Frames the oldest path of this frame has lived.
    pub oldest_path_frames: u32,
    /// Vertices with `UNTANGLE_FLAG_SETTLING`.
    pub settling_vertices: u32,
    /// The largest `displacement` of this answer, in local edge lengths (the daemon's step
    /// bound caps it).
    pub max_step: f32,
}

// The layouts `include/untangle.h` declares (`tests/header_check.cpp` checks the C side).
const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(size_of::<UntanglePhysics>() == 24);
    assert!(offset_of!(UntanglePhysics, thickness) == 16);
    assert!(offset_of!(UntanglePhysics, self_contact) == 20);
    assert!(offset_of!(UntangleReport, kept_apart) == 68);
    assert!(offset_of!(UntangleReport, max_step) == 148);
    assert!(size_of::<UntangleReport>() == 152);
};

/// Called by `untangle_step_with` to write the positions (3 floats per vertex, zeroed) straight
/// into the shared-memory sample. Must not unwind (no C++ exception may leave it).
pub type UntangleFillFn =
    Option<unsafe extern "C" fn(user: *mut c_void, positions: *mut f32, vertex_count: usize)>;

struct FfiError {
    code: i32,
    message: String,
}

impl FfiError {
    fn bad(message: impl Into<String>) -> Self {
        FfiError {
            code: UNTANGLE_ERR_BAD_ARGUMENT,
            message: message.into(),
        }
    }
}

impl From<ClientError> for FfiError {
    fn from(e: ClientError) -> Self {
        let code = match &e {
            ClientError::BadSession(_) | ClientError::BadInput(_) => UNTANGLE_ERR_BAD_ARGUMENT,
            ClientError::NoDaemon { .. } => UNTANGLE_ERR_NO_DAEMON,
            ClientError::ForeignSession { .. } => UNTANGLE_ERR_FOREIGN_SESSION,
            ClientError::SessionFull { .. } => UNTANGLE_ERR_SESSION_FULL,
            ClientError::Timeout { .. } => UNTANGLE_ERR_TIMEOUT,
            ClientError::MeshRejected { .. } => UNTANGLE_ERR_MESH_REJECTED,
            ClientError::NoMesh => UNTANGLE_ERR_NO_MESH,
            ClientError::Ipc(_) => UNTANGLE_ERR_IPC,
        };
        FfiError {
            code,
            message: e.to_string(),
        }
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|l| *l.borrow_mut() = text);
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f`, turning its error or panic into a result code and the last-error message.
fn guard<F: FnOnce() -> Result<(), FfiError>>(f: F) -> i32 {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => UNTANGLE_OK,
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.code
        }
        Err(p) => {
            set_last_error(&format!(
                "untangle: internal error (panic): {}",
                panic_text(&*p)
            ));
            UNTANGLE_ERR_PANIC
        }
    }
}

/// A slice over `count * N` elements at `ptr`, or an error naming `what`.
///
/// # Safety
/// When `count > 0`, `ptr` must point to `count * N` initialized `T`s, valid and not written
/// for the lifetime `'a`.
unsafe fn chunks<'a, T, const N: usize>(
    ptr: *const T,
    count: usize,
    what: &str,
) -> Result<&'a [[T; N]], FfiError> {
    if count == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(FfiError::bad(format!(
            "{what} is NULL with a count of {count}"
        )));
    }
    if !ptr.is_aligned() {
        return Err(FfiError::bad(format!(
            "{what} is not aligned for its element type"
        )));
    }
    let bytes = count
        .checked_mul(N * std::mem::size_of::<T>())
        .filter(|&b| b <= isize::MAX as usize)
        .ok_or_else(|| FfiError::bad(format!("{what}: count {count} is too large")))?;
    debug_assert!(bytes > 0);
    // SAFETY: `ptr` is non-null and aligned, and the caller guarantees `count * N` initialized
    // elements live for 'a; the byte size fits isize (checked). `[T; N]` has T's alignment.
    Ok(unsafe { std::slice::from_raw_parts(ptr.cast::<[T; N]>(), count) })
}

/// # Safety
/// `c` must be null or a pointer returned by `untangle_connect` and not yet freed, not used by
/// another thread meanwhile.
unsafe fn client_mut<'a>(c: *mut UntangleClient) -> Result<&'a mut UntangleClient, FfiError> {
    // SAFETY: per the caller's contract, a non-null `c` is a live, exclusively used client.
    unsafe { c.as_mut() }.ok_or_else(|| FfiError::bad("the client is NULL"))
}

/// # Safety
/// As [`client_mut`], shared.
unsafe fn client_ref<'a>(c: *const UntangleClient) -> Result<&'a UntangleClient, FfiError> {
    // SAFETY: per the caller's contract, a non-null `c` is a live client.
    unsafe { c.as_ref() }.ok_or_else(|| FfiError::bad("the client is NULL"))
}

fn connect_until(
    session: &str,
    options: &ClientOptions,
    deadline: Instant,
) -> Result<Client, FfiError> {
    loop {
        match Client::connect(session, options.clone()) {
            Ok(c) => return Ok(c),
            Err(ClientError::NoDaemon { .. }) if Instant::now() < deadline => {
                // The services' existence has no event to wait on: retry at a coarse interval.
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => return Err(e.into()),
        }
    }
}

impl UntangleClient {
    /// The connected client, reconnecting after a timeout let the ports go.
    fn live(&mut self) -> Result<&mut Client, FfiError> {
        if self.client.is_none() {
            let deadline = Instant::now() + self.options.timeout;
            self.client = Some(connect_until(&self.session, &self.options, deadline)?);
        }
        Ok(self.client.as_mut().expect("connected just above"))
    }

    /// Records a failed exchange: a timeout lets the ports go.
    fn failed(&mut self, e: ClientError) -> FfiError {
        if matches!(e, ClientError::Timeout { .. }) {
            self.client = None;
        }
        e.into()
    }

    fn set_answer(&mut self, answer: Answer) -> Result<(), FfiError> {
        let ok = answer.is_ok();
        let status = answer.header().status;
        self.reason = CString::new(answer.reason().replace('\0', " ")).unwrap_or_default();
        self.answer = Some(answer);
        if ok {
            Ok(())
        } else {
            Err(FfiError {
                code: UNTANGLE_ERR_FRAME_REJECTED,
                message: format!(
                    "the daemon answered the frame with {}: {}",
                    status_text(status),
                    self.reason.to_string_lossy()
                ),
            })
        }
    }
}

fn status_text(code: u32) -> String {
    Status::from_code(code).map_or_else(|| code.to_string(), |s| s.name().to_string())
}

/// iceoryx2 warns on stderr that it found no config file (it uses its defaults, as the daemon
/// does): keep its log to errors unless the user chose a level (`IOX2_LOG_LEVEL`).
fn quiet_iceoryx2_log() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error)
    });
}

/// Connects to the daemon serving `session` (`untangle serve --session NAME`), waiting up to
/// `timeout_s` seconds for it to appear; `timeout_s` is also how long each later call waits for
/// an answer. `expected_vertices` sizes the first shared-memory segments (0: a default; they
/// grow as needed). On success `*out` holds the client (free it with `untangle_free`).
///
/// # Safety
/// `session` must be a NUL-terminated string; `out` a valid pointer to write to.
#[no_mangle]
pub unsafe extern "C" fn untangle_connect(
    session: *const c_char,
    timeout_s: f64,
    expected_vertices: usize,
    out: *mut *mut UntangleClient,
) -> i32 {
    guard(|| {
        quiet_iceoryx2_log();
        if out.is_null() {
            return Err(FfiError::bad("out is NULL"));
        }
        if session.is_null() {
            return Err(FfiError::bad("session is NULL"));
        }
        // SAFETY: non-null, and the caller guarantees a NUL-terminated string.
        let session = unsafe { CStr::from_ptr(session) }
            .to_str()
            .map_err(|_| FfiError::bad("session is not UTF-8"))?
            .to_string();
        if !(timeout_s.is_finite() && timeout_s > 0.0 && timeout_s < 1e9) {
            return Err(FfiError::bad(format!(
                "timeout_s must be a positive number of seconds, not {timeout_s}"
            )));
        }
        let options = ClientOptions {
            timeout: Duration::from_secs_f64(timeout_s),
            expected_vertices: if expected_vertices == 0 {
                ClientOptions::default().expected_vertices
            } else {
                expected_vertices
            },
        };
        let client = connect_until(&session, &options, Instant::now() + options.timeout)?;
        let boxed = Box::new(UntangleClient {
            session,
            options,
            client: Some(client),
            answer: None,
            reason: CString::default(),
            sent_at: Instant::now(),
            frame_dt: 0.0,
        });
        // SAFETY: `out` is non-null and the caller guarantees it is valid for a write.
        unsafe { out.write(Box::into_raw(boxed)) };
        Ok(())
    })
}

/// The [`Physics`] that `physics` (NULL: none) declares for a mesh of `vertex_count` vertices.
///
/// # Safety
/// `physics` null or valid for a read; its `masses` null or valid for `vertex_count` floats.
unsafe fn physics_from(
    physics: *const UntanglePhysics,
    vertex_count: usize,
) -> Result<Physics, FfiError> {
    // SAFETY: per the caller's contract, a non-null `physics` is valid for a read.
    let Some(p) = (unsafe { physics.as_ref() }) else {
        return Ok(Physics::default());
    };
    let mass = if p.masses.is_null() {
        if p.mass == 0.0 {
            Mass::Unknown
        } else {
            Mass::Uniform(p.mass)
        }
    } else {
        if p.mass != 0.0 {
            return Err(FfiError::bad(format!(
                "physics gives both masses and mass = {}: set mass to 0 with per-vertex masses",
                p.mass
            )));
        }
        // SAFETY: the caller guarantees `vertex_count` floats at `masses`.
        let m = unsafe { chunks::<f32, 1>(p.masses, vertex_count, "physics.masses")? };
        Mass::PerVertex(m.as_flattened().to_vec())
    };
    let self_contact = SelfContact::from_code(p.self_contact).ok_or_else(|| {
        FfiError::bad(format!(
            "unknown physics.self_contact {}: UNTANGLE_SELF_CONTACT_SIMULATOR (0) or \
             UNTANGLE_SELF_CONTACT_DAEMON (1)",
            p.self_contact
        ))
    })?;
    Ok(Physics {
        mass,
        dt: p.dt,
        thickness: p.thickness,
        self_contact,
    })
}

/// Sends the mesh (per-vertex uvs) and waits until the daemon accepts it. `triangles` holds
/// `3 * triangle_count` vertex indices (counter-clockwise from the front), `uvs` holds
/// `2 * vertex_count` floats. It declares no masses: the corrections come in response units
/// (`untangle_set_mesh_with` declares them). Call it again after a daemon restart (after
/// `UNTANGLE_ERR_TIMEOUT` or `UNTANGLE_ERR_NO_MESH`) to resume.
///
/// # Safety
/// `c` from `untangle_connect`; the arrays valid for the given counts (NULL allowed for 0).
#[no_mangle]
pub unsafe extern "C" fn untangle_set_mesh(
    c: *mut UntangleClient,
    triangles: *const u32,
    triangle_count: usize,
    uvs: *const f32,
    vertex_count: usize,
) -> i32 {
    // SAFETY: the caller's contract, with no physics.
    unsafe {
        untangle_set_mesh_with(
            c,
            triangles,
            triangle_count,
            uvs,
            vertex_count,
            std::ptr::null(),
        )
    }
}

/// Like `untangle_set_mesh`, declaring the simulator's masses, time step, thickness and
/// self-contact (`physics`; NULL declares nothing). With masses and a time step (here or from
/// `untangle_set_dt`) the corrections come in physical units (`UNTANGLE_UNITS_PHYSICAL`). A
/// mass, time step or thickness out of range is `UNTANGLE_ERR_MESH_REJECTED` (`bad_physics`);
/// an unknown `self_contact` is `UNTANGLE_ERR_BAD_ARGUMENT`.
///
/// # Safety
/// As `untangle_set_mesh`; `physics` NULL or valid, its `masses` NULL or `vertex_count` floats.
#[no_mangle]
pub unsafe extern "C" fn untangle_set_mesh_with(
    c: *mut UntangleClient,
    triangles: *const u32,
    triangle_count: usize,
    uvs: *const f32,
    vertex_count: usize,
    physics: *const UntanglePhysics,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_mut(c)? };
        // SAFETY: the caller guarantees 3 * triangle_count indices at `triangles`.
        let tris = unsafe { chunks::<u32, 3>(triangles, triangle_count, "triangles")? };
        // SAFETY: the caller guarantees 2 * vertex_count floats at `uvs`.
        let uvs = unsafe { chunks::<f32, 2>(uvs, vertex_count, "uvs")? };
        // SAFETY: the caller guarantees a valid `physics` (or NULL) for `vertex_count` vertices.
        let physics = unsafe { physics_from(physics, vertex_count)? };
        c.answer = None;
        let r = c.live()?.set_mesh_with(tris, uvs, &physics);
        r.map_err(|e| c.failed(e))
    })
}

/// Sends a mesh with per-corner uvs, which keeps uv seams: `uv_indices` holds 3 indices into
/// the `uv_count` entries of `uvs` (2 floats each) per triangle. It declares no masses
/// (`untangle_set_mesh_per_corner_with` does).
///
/// # Safety
/// As `untangle_set_mesh`; `uv_indices` holds `3 * triangle_count` indices, `uvs`
/// `2 * uv_count` floats.
#[no_mangle]
pub unsafe extern "C" fn untangle_set_mesh_per_corner(
    c: *mut UntangleClient,
    vertex_count: usize,
    triangles: *const u32,
    uv_indices: *const u32,
    triangle_count: usize,
    uvs: *const f32,
    uv_count: usize,
) -> i32 {
    // SAFETY: the caller's contract, with no physics.
    unsafe {
        untangle_set_mesh_per_corner_with(
            c,
            vertex_count,
            triangles,
            uv_indices,
            triangle_count,
            uvs,
            uv_count,
            std::ptr::null(),
        )
    }
}

/// Like `untangle_set_mesh_per_corner`, declaring the simulator's physics as
/// `untangle_set_mesh_with` does.
///
/// # Safety
/// As `untangle_set_mesh_per_corner`; `physics` NULL or valid, its `masses` NULL or
/// `vertex_count` floats.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn untangle_set_mesh_per_corner_with(
    c: *mut UntangleClient,
    vertex_count: usize,
    triangles: *const u32,
    uv_indices: *const u32,
    triangle_count: usize,
    uvs: *const f32,
    uv_count: usize,
    physics: *const UntanglePhysics,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_mut(c)? };
        // SAFETY: the caller guarantees 3 * triangle_count indices at each array.
        let tris = unsafe { chunks::<u32, 3>(triangles, triangle_count, "triangles")? };
        // SAFETY: as above.
        let corners = unsafe { chunks::<u32, 3>(uv_indices, triangle_count, "uv_indices")? };
        // SAFETY: the caller guarantees 2 * uv_count floats at `uvs`.
        let uvs = unsafe { chunks::<f32, 2>(uvs, uv_count, "uvs")? };
        // SAFETY: the caller guarantees a valid `physics` (or NULL) for `vertex_count` vertices.
        let physics = unsafe { physics_from(physics, vertex_count)? };
        c.answer = None;
        let r = c
            .live()?
            .set_mesh_per_corner_with(vertex_count, tris, corners, uvs, &physics);
        r.map_err(|e| c.failed(e))
    })
}

/// Sets the time step (seconds) that the frames published from now on declare: the step the
/// simulator takes after those positions (0: the mesh's `dt`). It stays until changed, across
/// meshes and reconnects.
///
/// # Safety
/// `c` from `untangle_connect`.
#[no_mangle]
pub unsafe extern "C" fn untangle_set_dt(c: *mut UntangleClient, dt: f32) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_mut(c)? };
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(FfiError::bad(format!(
                "dt must be a time step in seconds (>= 0), not {dt}"
            )));
        }
        c.frame_dt = dt;
        Ok(())
    })
}

/// Publishes frame `frame` (`positions`: `3 * vertex_count` floats, x y z per vertex, copied
/// into the shared-memory sample) and waits for its answer. `UNTANGLE_OK`: the corrections are
/// held until the next call on this client (`untangle_corrections`, `untangle_copy_corrections`,
/// `untangle_get_report`). `UNTANGLE_ERR_FRAME_REJECTED`: the daemon answered with an error status
/// (`untangle_get_report` still works, `untangle_result_reason` says why).
///
/// # Safety
/// `c` from `untangle_connect`; `positions` valid for `3 * vertex_count` floats.
#[no_mangle]
pub unsafe extern "C" fn untangle_step(
    c: *mut UntangleClient,
    frame: u64,
    positions: *const f32,
    vertex_count: usize,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_mut(c)? };
        // SAFETY: the caller guarantees 3 * vertex_count floats at `positions`.
        let pos = unsafe { chunks::<f32, 3>(positions, vertex_count, "positions")? };
        c.answer = None;
        c.sent_at = Instant::now();
        let dt = c.frame_dt;
        let client = c.live()?;
        client.set_dt(dt);
        let r = client.step(frame, pos);
        let answer = r.map_err(|e| c.failed(e))?;
        c.set_answer(answer)
    })
}

/// Like `untangle_step`, but `fill(user, positions, vertex_count)` writes the positions
/// straight into the loaned shared-memory sample (3 floats per vertex, zeroed before the call):
/// no copy at all.
///
/// # Safety
/// `c` from `untangle_connect`; `fill` must write at most `3 * vertex_count` floats and must not
/// unwind.
#[no_mangle]
pub unsafe extern "C" fn untangle_step_with(
    c: *mut UntangleClient,
    frame: u64,
    fill: UntangleFillFn,
    user: *mut c_void,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_mut(c)? };
        let fill = fill.ok_or_else(|| FfiError::bad("fill is NULL"))?;
        c.answer = None;
        c.sent_at = Instant::now();
        let dt = c.frame_dt;
        let client = c.live()?;
        client.set_dt(dt);
        let r = client.step_with(frame, |p| {
            let flat = p.as_flattened_mut();
            // SAFETY: `flat` is the loaned sample, 3 * V initialized floats; the caller's
            // callback writes within it and does not unwind.
            unsafe { fill(user, flat.as_mut_ptr(), p.len()) }
        });
        let answer = r.map_err(|e| c.failed(e))?;
        c.set_answer(answer)
    })
}

/// Writes the numbers of the last answer to `*out`.
///
/// # Safety
/// `c` from `untangle_connect`; `out` valid for a write.
#[no_mangle]
pub unsafe extern "C" fn untangle_get_report(
    c: *const UntangleClient,
    out: *mut UntangleReport,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_ref(c)? };
        if out.is_null() {
            return Err(FfiError::bad("out is NULL"));
        }
        let a = c.answer.as_ref().ok_or(FfiError {
            code: UNTANGLE_ERR_NO_ANSWER,
            message: "no answer held: step first".into(),
        })?;
        let h = a.header();
        let report = UntangleReport {
            generation: h.generation,
            frame: h.frame,
            status: h.status,
            vertex_count: a.corrections().len() as u32,
            intersecting_pairs: h.intersecting_pairs,
            segments: h.segments,
            path_counts: h.path_counts,
            flagged_vertices: h.flagged_vertices,
            kept_apart: h.kept_apart,
            frames_skipped: h.frames_skipped,
            timings_ms: h.timings_ms,
            roundtrip_ms: a
                .received_at()
                .saturating_duration_since(c.sent_at)
                .as_secs_f64()
                * 1e3,
            units: h.units,
            dt: h.dt,
            tracked_paths: h.tracked_paths,
            shrinking_paths: h.shrinking_paths,
            stalled_paths: h.stalled_paths,
            oldest_path_frames: h.oldest_path_frames,
            settling_vertices: h.settling_vertices,
            max_step: h.max_step,
        };
        // SAFETY: `out` is non-null and the caller guarantees it is valid for a write.
        unsafe { out.write(report) };
        Ok(())
    })
}

/// The corrections of the last answer, in place in shared memory (one per vertex; `*count`
/// receives how many). Valid until the next call on this client; NULL when none is held.
///
/// # Safety
/// `c` from `untangle_connect`; `count` null or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn untangle_corrections(
    c: *const UntangleClient,
    count: *mut usize,
) -> *const UntangleCorrection {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL).
        let c = unsafe { c.as_ref() }?;
        let corr = c.answer.as_ref()?.corrections();
        Some((corr.as_ptr().cast::<UntangleCorrection>(), corr.len()))
    }));
    let (ptr, n) = match r {
        Ok(Some(x)) => x,
        _ => (std::ptr::null(), 0),
    };
    if !count.is_null() {
        // SAFETY: non-null, and the caller guarantees it is valid for a write.
        unsafe { count.write(n) };
    }
    ptr
}

/// Copies the last answer's corrections into the caller's arrays, each optional (NULL: skip):
/// `forces`, `velocities` and `displacements` get `3 * vertex_count` floats, `flags`
/// `vertex_count` values. `vertex_count` must be the mesh's.
///
/// # Safety
/// `c` from `untangle_connect`; each non-null array valid for the writes above.
#[no_mangle]
pub unsafe extern "C" fn untangle_copy_corrections(
    c: *const UntangleClient,
    forces: *mut f32,
    velocities: *mut f32,
    displacements: *mut f32,
    flags: *mut u32,
    vertex_count: usize,
) -> i32 {
    guard(|| {
        // SAFETY: the caller passes a client from untangle_connect (or NULL, an error).
        let c = unsafe { client_ref(c)? };
        let a = c.answer.as_ref().ok_or(FfiError {
            code: UNTANGLE_ERR_NO_ANSWER,
            message: "no answer held: step first".into(),
        })?;
        let corr = a.corrections();
        if corr.len() != vertex_count {
            return Err(FfiError::bad(format!(
                "the answer holds {} corrections, not {vertex_count}",
                corr.len()
            )));
        }
        type Vector = fn(&VertexCorrection) -> [f32; 3];
        let vectors: [(*mut f32, &str, Vector); 3] = [
            (forces, "forces", |k| k.force),
            (velocities, "velocities", |k| k.velocity),
            (displacements, "displacements", |k| k.displacement),
        ];
        for (ptr, what, _) in vectors {
            if !ptr.is_null() && !ptr.is_aligned() {
                return Err(FfiError::bad(format!("{what} is not aligned")));
            }
        }
        if !flags.is_null() && !flags.is_aligned() {
            return Err(FfiError::bad("flags is not aligned"));
        }
        for (ptr, _, get) in vectors {
            if ptr.is_null() {
                continue;
            }
            // SAFETY: non-null, aligned, and the caller guarantees 3 * vertex_count floats;
            // the output does not alias the shared-memory sample (it is read-only to us).
            let out =
                unsafe { std::slice::from_raw_parts_mut(ptr.cast::<[f32; 3]>(), vertex_count) };
            for (o, k) in out.iter_mut().zip(corr) {
                *o = get(k);
            }
        }
        if !flags.is_null() {
            // SAFETY: non-null, aligned, and the caller guarantees vertex_count u32s.
            let out = unsafe { std::slice::from_raw_parts_mut(flags, vertex_count) };
            for (o, k) in out.iter_mut().zip(corr) {
                *o = k.flags;
            }
        }
        Ok(())
    })
}

/// Why the last answer's status is not ok (empty when it is, or none is held). Valid until the
/// next call on this client.
///
/// # Safety
/// `c` from `untangle_connect` or NULL.
#[no_mangle]
pub unsafe extern "C" fn untangle_result_reason(c: *const UntangleClient) -> *const c_char {
    // SAFETY: the caller passes a client from untangle_connect (or NULL).
    match unsafe { c.as_ref() } {
        Some(c) if c.answer.is_some() => c.reason.as_ptr(),
        _ => c"".as_ptr(),
    }
}

/// The protocol's name of status `code` (`"ok"`, `"non_finite"`, ...); `"unknown"` for a code
/// from a newer daemon. A static string.
#[no_mangle]
pub extern "C" fn untangle_status_name(code: u32) -> *const c_char {
    const NAMES: [&CStr; 15] = [
        c"ok",
        c"bad_magic",
        c"bad_version",
        c"unknown_generation",
        c"vertex_count_mismatch",
        c"payload_size_mismatch",
        c"non_finite",
        c"index_out_of_range",
        c"mesh_too_large",
        c"invalid_mesh",
        c"analysis_failed",
        c"bad_uv_mode",
        c"bad_physics",
        c"bad_generation",
        c"too_many_clients",
    ];
    NAMES
        .get(code as usize)
        .copied()
        .unwrap_or(c"unknown")
        .as_ptr()
}

/// The message of the last failed call on this thread (empty if none). Valid until the next
/// failing call on this thread.
#[no_mangle]
pub extern "C" fn untangle_last_error() -> *const c_char {
    LAST_ERROR
        .try_with(|l| l.borrow().as_ptr())
        .unwrap_or(c"".as_ptr())
}

/// Frees a client (NULL is fine), releasing its shared-memory ports.
///
/// # Safety
/// `c` from `untangle_connect`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn untangle_free(c: *mut UntangleClient) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in untangle_connect and is freed once (caller's contract).
    let boxed = unsafe { Box::from_raw(c) };
    // Dropping the ports must not unwind into C.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_are_the_protocols() {
        for s in Status::ALL {
            // SAFETY: untangle_status_name returns a static NUL-terminated string.
            let name = unsafe { CStr::from_ptr(untangle_status_name(s.code())) };
            assert_eq!(name.to_str().unwrap(), s.name());
        }
        let past = Status::ALL.len() as u32;
        // SAFETY: as above.
        let name = unsafe { CStr::from_ptr(untangle_status_name(past)) };
        assert_eq!(name.to_str().unwrap(), "unknown");
    }

    #[test]
    fn physics_maps_to_the_clients() {
        let none = UntanglePhysics {
            masses: std::ptr::null(),
            mass: 0.0,
            dt: 0.0,
            thickness: 0.0,
            self_contact: UNTANGLE_SELF_CONTACT_SIMULATOR,
        };
        // SAFETY: the pointers are null or point to `masses` (3 floats, for 3 vertices).
        unsafe {
            assert_eq!(
                physics_from(std::ptr::null(), 3).ok(),
                Some(Physics::default())
            );
            assert_eq!(physics_from(&none, 3).ok(), Some(Physics::default()));
            let uniform = UntanglePhysics {
                mass: 0.5,
                dt: 0.01,
                thickness: 0.002,
                ..none
            };
            let p = physics_from(&uniform, 3).ok().unwrap();
            assert_eq!(
                (p.mass, p.dt, p.thickness),
                (Mass::Uniform(0.5), 0.01, 0.002)
            );
            let masses = [1.0f32, 0.0, 2.0];
            let each = UntanglePhysics {
                masses: masses.as_ptr(),
                ..none
            };
            let p = physics_from(&each, 3).ok().unwrap();
            assert_eq!(p.mass, Mass::PerVertex(masses.to_vec()));
            let both = UntanglePhysics { mass: 1.0, ..each };
            let e = physics_from(&both, 3).err().unwrap();
            assert_eq!(e.code, UNTANGLE_ERR_BAD_ARGUMENT);
            let daemon = UntanglePhysics {
                self_contact: UNTANGLE_SELF_CONTACT_DAEMON,
                ..none
            };
            let p = physics_from(&daemon, 3).ok().unwrap();
            assert_eq!(p.self_contact, SelfContact::Daemon);
            let unknown = UntanglePhysics {
                self_contact: 2,
                ..none
            };
            let e = physics_from(&unknown, 3).err().unwrap();
            assert_eq!(e.code, UNTANGLE_ERR_BAD_ARGUMENT);
            assert!(e.message.contains("self_contact 2"), "{}", e.message);
        }
    }
}
