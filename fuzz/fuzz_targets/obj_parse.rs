//! The OBJ and PLY readers (`untangle_engine::io::read_obj`, `read_ply`) on arbitrary bytes: no panic,
//! no hang, no allocation beyond libFuzzer's limit (`-rss_limit_mb`, `-malloc_limit_mb`). Every
//! input goes through both readers. What a reader accepts is a valid mesh (it validates and its
//! topology builds), and writing it as OBJ and reading that back gives the same mesh bit for bit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use untangle_engine::io::{read_obj, read_ply, write_obj};
use untangle_engine::mesh::{validate, Topology};

fuzz_target!(|data: &[u8]| {
    let results = [read_obj(data, "fuzz.obj"), read_ply(data, "fuzz.ply")];
    for result in results {
        match result {
            Ok(mesh) => {
                validate(&mesh).expect("a mesh the reader accepted fails validation");
                Topology::build(&mesh).expect("a mesh the reader accepted has no topology");
                let mut text = Vec::new();
                write_obj(&mesh, &mut text).expect("writing to memory cannot fail");
                let back = read_obj(&text[..], "back.obj").expect("written OBJ reads back");
                assert_eq!(back, mesh, "write then read is not bit exact");
            }
            Err(e) => {
                // The message names the problem; building it must not panic either.
                assert!(!e.to_string().is_empty());
            }
        }
    }
});
