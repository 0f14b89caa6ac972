//! Property tests of the MCAP reader (`read_run_bytes`, behind `read_run`, `posture-cli plot`
//! and `posture.read_mcap`) on mutated bytes of the golden file `tests/golden/small.mcap`:
//! never panics; what it refuses is bad input; what it accepts has consistent lengths.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-io --test proptest_mcap` for a long
//! run.

#[path = "../../posture-sim/tests/support/mod.rs"]
mod support;

use std::path::Path;
use std::sync::OnceLock;

use posture_io::read_run_bytes;
use proptest::prelude::*;

fn golden() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small.mcap"))
            .expect("the golden MCAP file")
    })
}

fn check(bytes: &[u8]) {
    match read_run_bytes(bytes, Path::new("mutated.mcap")) {
        Ok(run) => {
            let n = run.len();
            if n > 0 {
                let _ = run.step(n - 1);
            }
        }
        Err(e) => assert!(e.is_bad_input(), "{e}"),
    }
}

proptest! {
    #![proptest_config(support::config())]

    #[test]
    fn edited_golden_files_never_panic(edits in support::edits(8)) {
        check(&support::apply(golden(), &edits));
    }

    #[test]
    fn overwritten_spans_never_panic(at in 0.0..1.0f64, junk in prop::collection::vec(any::<u8>(), 1..64)) {
        let mut b = golden().to_vec();
        let i = ((at * b.len() as f64) as usize).min(b.len() - 1);
        for (k, x) in junk.iter().enumerate() {
            if let Some(slot) = b.get_mut(i + k) {
                *slot = *x;
            }
        }
        check(&b);
    }

    #[test]
    fn truncated_files_never_panic(at in 0.0..1.0f64) {
        let b = golden();
        check(&b[..(at * b.len() as f64) as usize]);
    }

    #[test]
    fn arbitrary_bytes_never_panic(b in prop::collection::vec(any::<u8>(), 0..512)) {
        check(&b);
    }
}

#[test]
fn the_golden_file_reads() {
    let run = read_run_bytes(golden(), Path::new("small.mcap")).unwrap();
    assert!(!run.is_empty());
}
