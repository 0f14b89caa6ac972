//! Helpers shared by the top-level tests that read the shared BDS recordings.

use std::path::{Path, PathBuf};

use posture::io::forceplate::{find_bds_dir, read_bds};
use posture::study::fit::RecordedTrial;

/// Where the shared BDS subset is (`$POSTURE_BDS_DIR`, or `shared/data/bds` in or beside the
/// checkout); `None` without it.
pub fn bds_dir() -> Option<PathBuf> {
    find_bds_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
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
