//! Helpers shared by the integration tests of `posture-cli`: the built binary and a run of it,
//! a fresh temporary directory and its entries, the bundled BDS subset, and the checks of a
//! run's exit status. Each test file includes it with `mod common;`; an item that some test
//! binary does not use is marked `#[allow(dead_code)]`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The built `posture-cli` binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_posture-cli"))
}

/// Runs the binary with `args` and waits for its output.
#[allow(dead_code)]
pub fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("run posture-cli")
}

/// A fresh, empty directory `TMP/posture-cli-TAG-PID` (whatever was there is removed first).
#[allow(dead_code)]
pub fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("posture-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names of the entries of `dir`, sorted.
#[allow(dead_code)]
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The bundled BDS subset (`posture_io::data::find_bds_dir`: the repository's `data/bds`, or
/// `$POSTURE_BDS_DIR`). Panics, saying where it looked, when it is not there: the tests that
/// read it never pass without it.
#[allow(dead_code)]
pub fn bds_dir() -> PathBuf {
    posture_io::data::find_bds_dir().unwrap_or_else(|e| panic!("{e}"))
}

/// What the run wrote to standard error, as text.
#[allow(dead_code)]
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run succeeded (else fail showing its standard error).
#[allow(dead_code)]
#[track_caller]
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The run exited with `code` (else fail showing its standard error).
#[allow(dead_code)]
#[track_caller]
pub fn assert_exit(out: &Output, code: i32) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The run succeeded (see [`assert_success`]); its standard output parsed as JSON.
#[allow(dead_code)]
#[track_caller]
pub fn success_json(out: &Output) -> serde_json::Value {
    assert_success(out);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The run exited with code 2 and its standard error contains `word`.
#[allow(dead_code)]
#[track_caller]
pub fn assert_exit_2_naming(out: &Output, word: &str) {
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(word));
}

/// The text content of `node` and its descendants, concatenated.
#[allow(dead_code)]
pub fn text_of(node: roxmltree::Node) -> String {
    node.descendants()
        .filter(|c| c.is_text())
        .filter_map(|c| c.text())
        .collect()
}
