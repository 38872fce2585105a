//! Helpers shared by the end-to-end tests of the binary (each test file is its own crate and
//! uses what it needs).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run the binary with `args`.
pub fn stinv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stinv"))
        .args(args)
        .output()
        .expect("the stinv binary runs")
}

/// A fresh directory for one test's files (`suite` keeps the test binaries apart).
pub fn scratch(suite: &str, test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stinv-{suite}-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

/// Write `text` to `name` in `dir`; the path as a string.
pub fn file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write the file");
    path.to_string_lossy().into_owned()
}
