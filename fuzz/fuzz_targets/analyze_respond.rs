//! The whole analysis and response on arbitrary small meshes (see `fuzz/shared/analyze_respond.rs`
//! for how the bytes become a mesh and which invariants are checked): no panic, and every
//! invariant holds (a broken one panics with its description, so libFuzzer saves the input).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../shared/analyze_respond.rs"]
mod analyze_respond;

fuzz_target!(|data: &[u8]| {
    if let Err(broken) = analyze_respond::run(data) {
        panic!("invariant broken: {broken}");
    }
});
