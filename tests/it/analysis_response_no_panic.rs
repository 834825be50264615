//! The `analyze_respond` fuzz target as a property test, so it runs with every `cargo nextest`:
//! arbitrary small meshes on an integer grid (coplanar and degenerate contacts are common) are
//! validated, analysed and responded to on two frames, with no panic and every invariant of
//! `fuzz/shared/analyze_respond.rs` holding (pairs ordered and the segments' own, mutual
//! partners, indices in range, forces summing to zero, only documented flag bits, incremental
//! analysis equal to a fresh one, a reused responder equal to a fresh one).

#[path = "../../fuzz/shared/analyze_respond.rs"]
mod analyze_respond;

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 50_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_small_meshes_never_panic_and_keep_the_invariants(
        data in prop::collection::vec(any::<u8>(), 0..200),
    ) {
        analyze_respond::run(&data).map_err(TestCaseError::fail)?;
    }
}

/// The seeds kept for the fuzzer (`fuzz/corpus/analyze_respond/`) pass too: each is a valid
/// mesh, and most of them have intersection paths.
#[test]
fn the_fuzz_corpus_seeds_are_valid_tangled_meshes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/analyze_respond");
    let (mut seeds, mut with_paths) = (0, 0);
    for entry in std::fs::read_dir(&dir).expect("the corpus directory exists") {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let outcome =
            analyze_respond::run(&data).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            outcome.valid,
            "{}: seed is not a valid mesh",
            path.display()
        );
        seeds += 1;
        with_paths += usize::from(outcome.paths > 0);
    }
    assert!(seeds >= 3, "only {seeds} seeds in {}", dir.display());
    assert!(
        with_paths * 2 > seeds,
        "{with_paths} of {seeds} seeds have intersection paths"
    );
}

/// The property is only worth something if its inputs get past validation and intersect: of
/// 500 fixed pseudo-random inputs, a fair share must be valid meshes, and of those many must
/// intersect (or the generator has drifted into testing only the validator).
#[test]
fn the_generator_reaches_the_analysis() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        // xorshift64*
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 56) as u8
    };
    let (mut valid, mut tangled, mut with_paths) = (0, 0, 0);
    for _ in 0..500 {
        let len = usize::from(next()) % 200;
        let data: Vec<u8> = (0..len).map(|_| next()).collect();
        let outcome = analyze_respond::run(&data).unwrap_or_else(|e| panic!("{data:?}: {e}"));
        valid += usize::from(outcome.valid);
        tangled += usize::from(outcome.pairs > 0);
        with_paths += usize::from(outcome.paths > 0);
    }
    eprintln!("of 500: {valid} valid, {tangled} intersecting, {with_paths} with paths");
    assert!(valid >= 120, "only {valid} of 500 meshes were valid");
    assert!(tangled >= 60, "only {tangled} of 500 meshes intersected");
    assert!(
        with_paths >= 40,
        "only {with_paths} of 500 meshes had paths"
    );
}
