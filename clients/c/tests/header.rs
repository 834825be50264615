//! `include/untangle.h` is what cbindgen generates from `src/lib.rs` with `cbindgen.toml`.
//! `UNTANGLE_UPDATE_HEADER=1 cargo test -p untangle-c --test header` rewrites it.

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses src/lib.rs")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("UTF-8 header");
    let path = dir.join("include/untangle.h");
    if std::env::var_os("UNTANGLE_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
        return;
    }
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        current == generated,
        "{} is stale: run `UNTANGLE_UPDATE_HEADER=1 cargo test -p untangle-c --test header`",
        path.display()
    );
}
