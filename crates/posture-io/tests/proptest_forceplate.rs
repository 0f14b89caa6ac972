//! Property tests of the force-plate readers (`parse_bds`, `parse_table`, `parse_c3d`, and the
//! analysis of what they return): on any text, or any edit of a C3D file's header and
//! parameters and any cut of it, they never panic; what they refuse is bad input.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-io --test proptest_forceplate` for
//! a long run.

#[path = "../../posture-sim/tests/support/mod.rs"]
mod support;

mod common;

use std::path::Path;

use posture_io::forceplate::{
    analyze_recording, parse_bds, parse_c3d, parse_table, CopColumns, CopRecording, Delimiter,
    LengthUnit, RateSource, TableOptions, BDS_HEADER,
};
use proptest::prelude::*;

/// A small valid BDS text: `n` samples at 100 Hz of a slow sway.
fn bds_text(n: usize) -> String {
    let mut s = BDS_HEADER.join("\t");
    for k in 0..n {
        let t = k as f64 * 0.01;
        let (fz, my, mx) = (700.0, -7.0 * (t * 3.0).sin(), 3.5 * (t * 2.0).cos());
        let (copx, copy) = (100.0 * (-my / fz), 100.0 * (mx / fz));
        s += &format!("\n{t}\t1\t2\t{fz}\t{mx}\t{my}\t0.1\t{copx}\t{copy}");
    }
    s
}

fn csv_text(n: usize) -> String {
    let mut s = "time,copx,copy".to_string();
    for k in 0..n {
        let t = k as f64 * 0.01;
        s += &format!("\n{t},{},{}", (t * 3.0).sin(), (t * 2.0).cos());
    }
    s
}

fn cop_options() -> TableOptions {
    TableOptions {
        delimiter: Delimiter::Comma,
        columns: CopColumns::Cop {
            ap: "copx".into(),
            ml: "copy".into(),
            units: LengthUnit::Cm,
        },
        rate: RateSource::TimeColumn(None),
    }
}

fn forces_options() -> TableOptions {
    common::bds_forces_moments_options()
}

fn analyze(r: posture_io::forceplate::Result<CopRecording>, text: &str) {
    match r {
        Ok(rec) => {
            // The analysis of anything a reader accepts is a result or an error, never a panic.
            if let Err(e) = analyze_recording(&rec) {
                assert!(!e.to_string().is_empty(), "{text:?}");
            }
        }
        Err(e) => assert!(e.is_bad_input(), "{text:?}: {e}"),
    }
}

fn check_all(text: &str) {
    analyze(parse_bds(text, Path::new("t.txt")), text);
    analyze(parse_table(text, Path::new("t.csv"), &cop_options()), text);
    analyze(
        parse_table(text, Path::new("t.tsv"), &forces_options()),
        text,
    );
}

/// A C3D fixture (two plates, types 2 and 4) and the length of its header and parameter
/// sections (four 512-byte blocks, data from block 5), where edits reach c3dio's parser and ours.
const C3D: &[u8] = include_bytes!("fixtures/c3d/bds_two_plates_type4.c3d");
const C3D_HEAD: usize = 4 * 512;

proptest! {
    #![proptest_config(support::config())]

    #[test]
    fn edited_or_cut_c3d_files_never_panic(
        edits in support::edits(10),
        cut in 0.0..1.0f64,
        keep_all in any::<bool>(),
    ) {
        let mut bytes = support::apply(&C3D[..C3D_HEAD], &edits);
        bytes.extend_from_slice(&C3D[C3D_HEAD..]);
        if !keep_all {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        for plate in [1, 2] {
            analyze(parse_c3d(&bytes, Path::new("t.c3d"), plate), "an edited C3D file");
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        check_all(&text);
    }

    #[test]
    fn edited_bds_files_never_panic(n in 0usize..300, edits in support::edits(10)) {
        check_all(&support::apply_text(&bds_text(n), &edits));
    }

    #[test]
    fn edited_csv_files_never_panic(n in 0usize..300, edits in support::edits(10)) {
        check_all(&support::apply_text(&csv_text(n), &edits));
    }

    #[test]
    fn numeric_junk_in_valid_columns_never_panics(
        cells in prop::collection::vec(prop::sample::select(support::VALUES.to_vec()), 3..60),
    ) {
        let mut s = "time,copx,copy".to_string();
        for row in cells.chunks(3) {
            s += "\n";
            s += &row.join(",");
        }
        check_all(&s);
    }
}

#[test]
fn the_generators_reach_the_readers() {
    // Valid texts parse, so the edits above start from files the readers accept.
    assert!(parse_bds(&bds_text(200), Path::new("t.txt")).is_ok());
    assert!(parse_table(&csv_text(200), Path::new("t.csv"), &cop_options()).is_ok());
    assert!(parse_table(&bds_text(200), Path::new("t.tsv"), &forces_options()).is_ok());
    assert!(parse_c3d(C3D, Path::new("t.c3d"), 2).is_ok());
}
