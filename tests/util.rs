//! Helpers shared by the end-to-end tests: paths to the repository, to `../shared/` and a command
//! builder for the `idtool` binary.
#![allow(dead_code)]

use std::path::PathBuf;

/// The repository root (where Cargo.toml of the `idtool` package is).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/` beside the repository: seeds, anchors and external data.
pub fn shared() -> PathBuf {
    let p = repo().join("..").join("shared");
    assert!(p.is_dir(), "../shared/ not found beside the repository at {}", p.display());
    p
}

/// A file of `../shared/data/external/`.
pub fn external(name: &str) -> PathBuf {
    shared().join("data").join("external").join(name)
}

/// The `idtool` binary built for this test run, started in the repository root.
pub fn idtool() -> assert_cmd::Command {
    let mut cmd = assert_cmd::Command::cargo_bin("idtool").expect("the idtool binary is built");
    cmd.current_dir(repo());
    cmd
}
