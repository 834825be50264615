//! `include/untangle.h` is what cbindgen generates from `src/lib.rs` with `cbindgen.toml`, and
//! its constants are the protocol's (`untangle-proto`, the one definition of the flag bits,
//! units, self-contact values and timing slots; `untangle_status_name` is checked against its
//! status names by a unit test of `src/lib.rs`).
//! `UNTANGLE_UPDATE_HEADER=1 cargo test -p untangle-c --test header` rewrites the header.

use std::collections::BTreeMap;
use std::path::Path;
use untangle_c::*;
use untangle_proto::{flags, self_contact, timing, units};

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn header_is_current() {
    let dir = crate_dir();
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

/// Every `UNTANGLE_*` constant the crate exports: (name, the crate's Rust item, the protocol's
/// value where the protocol defines it). The result codes are the C API's own.
fn exported() -> Vec<(&'static str, i64, Option<i64>)> {
    let own = |name, v: i32| (name, i64::from(v), None);
    let wire = |name, v: u32, p: u32| (name, i64::from(v), Some(i64::from(p)));
    vec![
        own("UNTANGLE_OK", UNTANGLE_OK),
        own("UNTANGLE_ERR_BAD_ARGUMENT", UNTANGLE_ERR_BAD_ARGUMENT),
        own("UNTANGLE_ERR_NO_DAEMON", UNTANGLE_ERR_NO_DAEMON),
        own("UNTANGLE_ERR_TIMEOUT", UNTANGLE_ERR_TIMEOUT),
        own("UNTANGLE_ERR_MESH_REJECTED", UNTANGLE_ERR_MESH_REJECTED),
        own("UNTANGLE_ERR_NO_MESH", UNTANGLE_ERR_NO_MESH),
        own("UNTANGLE_ERR_FRAME_REJECTED", UNTANGLE_ERR_FRAME_REJECTED),
        own("UNTANGLE_ERR_IPC", UNTANGLE_ERR_IPC),
        own("UNTANGLE_ERR_NO_ANSWER", UNTANGLE_ERR_NO_ANSWER),
        own("UNTANGLE_ERR_FOREIGN_SESSION", UNTANGLE_ERR_FOREIGN_SESSION),
        own("UNTANGLE_ERR_SESSION_FULL", UNTANGLE_ERR_SESSION_FULL),
        own("UNTANGLE_ERR_PANIC", UNTANGLE_ERR_PANIC),
        wire("UNTANGLE_FLAG_INSIDE", UNTANGLE_FLAG_INSIDE, flags::INSIDE),
        wire(
            "UNTANGLE_FLAG_NEAR_PATH",
            UNTANGLE_FLAG_NEAR_PATH,
            flags::NEAR_PATH,
        ),
        wire(
            "UNTANGLE_FLAG_BOUNDARY_PUSH",
            UNTANGLE_FLAG_BOUNDARY_PUSH,
            flags::BOUNDARY_PUSH,
        ),
        wire(
            "UNTANGLE_FLAG_SETTLING",
            UNTANGLE_FLAG_SETTLING,
            flags::SETTLING,
        ),
        wire(
            "UNTANGLE_UNITS_RESPONSE",
            UNTANGLE_UNITS_RESPONSE,
            units::RESPONSE,
        ),
        wire(
            "UNTANGLE_UNITS_PHYSICAL",
            UNTANGLE_UNITS_PHYSICAL,
            units::PHYSICAL,
        ),
        wire(
            "UNTANGLE_SELF_CONTACT_SIMULATOR",
            UNTANGLE_SELF_CONTACT_SIMULATOR,
            self_contact::SIMULATOR,
        ),
        wire(
            "UNTANGLE_SELF_CONTACT_DAEMON",
            UNTANGLE_SELF_CONTACT_DAEMON,
            self_contact::DAEMON,
        ),
    ]
}

/// `NAME = value` of each line matching `prefix NAME<sep>value<end>` in `text`.
fn scan(text: &str, prefix: &str, sep: char, end: char) -> BTreeMap<String, String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix(prefix))
        .filter_map(|rest| {
            let (name, value) = rest.split_once(sep)?;
            let value = value.trim();
            let value = value.strip_suffix(end).unwrap_or(value);
            Some((name.trim().to_string(), value.trim().to_string()))
        })
        .collect()
}

/// A constant expression of the protocol crate: a number or a shift (`1 << 3`).
fn eval(expr: &str) -> i64 {
    let num = |s: &str| {
        s.trim()
            .replace('_', "")
            .parse::<i64>()
            .unwrap_or_else(|_| panic!("`{expr}` is not a number or a shift"))
    };
    match expr.split_once("<<") {
        Some((a, b)) => num(a) << num(b),
        None => num(expr),
    }
}

/// The `pub const NAME: TYPE = VALUE;` of `pub mod module { ... }` in proto/src/lib.rs.
fn proto_module(module: &str) -> BTreeMap<String, i64> {
    let path = crate_dir().join("../../proto/src/lib.rs");
    let text = std::fs::read_to_string(&path).expect("proto/src/lib.rs");
    let start = text
        .find(&format!("\npub mod {module} {{"))
        .unwrap_or_else(|| panic!("no `pub mod {module}` in {}", path.display()));
    let body = &text[start..];
    let body = &body[..body.find("\n}").expect("the module's end")];
    scan(body, "pub const ", '=', ';')
        .into_iter()
        .filter_map(|(decl, value)| {
            let (name, ty) = decl.split_once(':')?;
            matches!(ty.trim(), "u32" | "u64" | "usize")
                .then(|| (name.trim().to_string(), eval(&value)))
        })
        .collect()
}

#[test]
fn constants_are_the_protocols() {
    for (name, ours, proto) in exported() {
        if let Some(proto) = proto {
            assert_eq!(ours, proto, "{name} differs from untangle-proto");
        }
    }
    // Every constant of these protocol modules has its UNTANGLE_* twin, of the same value.
    let ours: BTreeMap<_, _> = exported().into_iter().map(|(n, v, _)| (n, v)).collect();
    for (module, prefix) in [
        ("flags", "UNTANGLE_FLAG_"),
        ("units", "UNTANGLE_UNITS_"),
        ("self_contact", "UNTANGLE_SELF_CONTACT_"),
    ] {
        let values = proto_module(module);
        assert!(!values.is_empty(), "no constants in proto's `{module}`");
        for (name, value) in values {
            let c_name = format!("{prefix}{name}");
            assert_eq!(
                ours.get(c_name.as_str()),
                Some(&value),
                "{module}::{name} = {value} in untangle-proto: {c_name} missing or different"
            );
        }
    }
    // The report's timings are the protocol's slots, by index.
    let report = UntangleReport::default();
    assert_eq!(report.timings_ms.len(), timing::NAMES.len());
    let slots = proto_module("timing");
    assert_eq!(slots.len(), timing::NAMES.len());
    for (name, index) in slots {
        assert_eq!(timing::NAMES[index as usize], name.to_ascii_lowercase());
    }
}

#[test]
fn header_defines_the_protocols_values() {
    let path = crate_dir().join("include/untangle.h");
    let text = std::fs::read_to_string(&path).expect("include/untangle.h");
    let defines: BTreeMap<String, i64> = text
        .lines()
        .filter_map(|l| l.strip_prefix("#define UNTANGLE_"))
        .filter_map(|rest| {
            let (name, value) = rest.split_once(' ')?;
            Some((format!("UNTANGLE_{name}"), value.trim().parse().ok()?))
        })
        .collect();
    let exported = exported();
    for (name, ours, proto) in &exported {
        assert_eq!(
            defines.get(*name),
            Some(ours),
            "{name} in {} differs from the crate's",
            path.display()
        );
        if let Some(proto) = proto {
            assert_eq!(defines[*name], *proto, "{name} differs from untangle-proto");
        }
    }
    // And the header defines nothing this test does not check.
    let checked: Vec<&str> = exported.iter().map(|(n, _, _)| *n).collect();
    for name in defines.keys() {
        assert!(
            checked.contains(&name.as_str()),
            "{name} is defined in the header but not tied to the protocol by this test"
        );
    }
    // Every constant of src/lib.rs is in the table.
    let src = std::fs::read_to_string(crate_dir().join("src/lib.rs")).expect("src/lib.rs");
    for name in scan(&src, "pub const ", ':', ';').keys() {
        if name.starts_with("UNTANGLE_") {
            assert!(
                checked.contains(&name.as_str()),
                "{name} is exported but not tied to the protocol by this test"
            );
        }
    }
}
