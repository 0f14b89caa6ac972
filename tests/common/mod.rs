//! Helpers shared by the top-level tests that read the bundled BDS recordings.

use std::path::{Path, PathBuf};

use posture::io::forceplate::read_bds;
use posture::study::fit::RecordedTrial;

/// Where the bundled BDS subset is (`posture_io::data::find_bds_dir`: the repository's
/// `data/bds`, or `$POSTURE_BDS_DIR`). Panics, saying where it looked, when it is not there:
/// the tests that read it never pass without it.
pub fn bds_dir() -> PathBuf {
    posture::io::data::find_bds_dir().unwrap_or_else(|e| panic!("{e}"))
}

/// The trial files `names` of the BDS directory `dir` as recorded trials, each named by its
/// file name. Panics on a file that cannot be read.
pub fn bds_trials(dir: &Path, names: &[&str]) -> Vec<RecordedTrial> {
    names
        .iter()
        .map(|n| {
            let r = read_bds(&dir.join(n)).expect("a BDS trial");
            RecordedTrial {
                name: n.to_string(),
                ap_m: r.ap_m,
                rate_hz: r.rate_hz,
            }
        })
        .collect()
}
