//! The command files of `src/cli/`, as `untangle::cli` would hold them once wired.

#[path = "../../src/cli/demo.rs"]
pub mod demo;
#[path = "../../src/cli/mock.rs"]
pub mod mock;
#[path = "../../src/cli/replay.rs"]
pub mod replay;
#[path = "../../src/cli/serve.rs"]
pub mod serve;

pub use untangle::cli::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
