//! `StagedDir`: an output directory that is complete or absent, which replaces only what an
//! earlier output left there.

use std::path::PathBuf;

use posture_io::atomic::{StagedDir, REPORT_DIR_ENTRIES};
use posture_io::IoError;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("posture-staged-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn entries(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_new_directory_appears_only_at_commit() {
    let root = scratch("new");
    let dest = root.join("out");
    let staged = StagedDir::create("-o", &dest, &REPORT_DIR_ENTRIES).unwrap();
    std::fs::write(staged.path().join("report.md"), "x").unwrap();
    assert!(!dest.exists());
    staged.commit().unwrap();
    assert_eq!(entries(&dest), ["report.md"]);
    assert_eq!(entries(&root), ["out"], "no temporary directory left");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn dropped_without_commit_leaves_nothing() {
    let root = scratch("drop");
    let dest = root.join("out");
    {
        let staged = StagedDir::create("-o", &dest, &REPORT_DIR_ENTRIES).unwrap();
        std::fs::create_dir(staged.path().join("figures")).unwrap();
        std::fs::write(staged.path().join("figures/a.svg"), "x").unwrap();
    }
    assert!(entries(&root).is_empty());
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn an_earlier_output_is_replaced_as_a_whole() {
    let root = scratch("replace");
    let dest = root.join("out");
    std::fs::create_dir_all(dest.join("figures")).unwrap();
    std::fs::write(dest.join("results.json"), "old").unwrap();
    std::fs::write(dest.join("figures/old.svg"), "old").unwrap();
    let staged = StagedDir::create("-o", &dest, &REPORT_DIR_ENTRIES).unwrap();
    std::fs::write(staged.path().join("results.json"), "new").unwrap();
    staged.commit().unwrap();
    assert_eq!(entries(&dest), ["results.json"]);
    assert_eq!(
        std::fs::read_to_string(dest.join("results.json")).unwrap(),
        "new"
    );
    assert_eq!(entries(&root), ["out"]);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_foreign_entry_is_refused_and_kept() {
    let root = scratch("foreign");
    let dest = root.join("out");
    std::fs::create_dir_all(dest.join("figures")).unwrap();
    std::fs::write(dest.join("figures/notes.txt"), "mine").unwrap();
    let e = StagedDir::create("-o", &dest, &REPORT_DIR_ENTRIES).unwrap_err();
    assert!(e.is_bad_input(), "{e}");
    assert!(e.to_string().contains("it holds figures/notes.txt"), "{e}");
    assert_eq!(entries(&root), ["out"], "no temporary directory left");
    // A foreign file that appears while the output is written: the commit refuses, the new
    // output stays in the temporary directory the error names, the user's file is kept.
    std::fs::remove_file(dest.join("figures/notes.txt")).unwrap();
    let staged = StagedDir::create("-o", &dest, &REPORT_DIR_ENTRIES).unwrap();
    let tmp = staged.path().to_path_buf();
    std::fs::write(dest.join("mine.txt"), "mine").unwrap();
    let e = staged.commit().unwrap_err();
    assert!(matches!(e, IoError::InvalidOutput { .. }), "{e}");
    assert!(e.to_string().contains(&tmp.display().to_string()), "{e}");
    assert!(tmp.is_dir());
    assert!(dest.join("mine.txt").is_file());
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_file_or_a_missing_parent_is_refused() {
    let root = scratch("file");
    let f = root.join("file");
    std::fs::write(&f, "x").unwrap();
    let e = StagedDir::create("-o", &f, &REPORT_DIR_ENTRIES).unwrap_err();
    assert!(e.to_string().contains("not a directory"), "{e}");
    let e = StagedDir::create("-o", &root.join("a/b"), &REPORT_DIR_ENTRIES).unwrap_err();
    assert!(e.to_string().contains("parent directory"), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}
