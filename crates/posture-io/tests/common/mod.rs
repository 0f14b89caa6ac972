//! Helpers shared by several of this crate's test files (`mod common;`). Not every file uses
//! every helper, hence the `dead_code` allowances.

use std::path::{Path, PathBuf};

use posture_io::forceplate::{find_bds_dir, CopColumns, Delimiter, RateSource, TableOptions};

/// The shared BDS subset's directory: [`find_bds_dir`] from the repository's root.
#[allow(dead_code)]
pub fn bds_dir() -> Option<PathBuf> {
    find_bds_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
}

/// As [`bds_dir`]; when there is none, prints that the calling test is skipped (it then
/// returns).
#[allow(dead_code)]
pub fn bds_dir_or_skip() -> Option<PathBuf> {
    let dir = bds_dir();
    if dir.is_none() {
        println!("NOTICE: shared/data/bds not found (set POSTURE_BDS_DIR); test skipped");
    }
    dir
}

/// How a BDS trial's force and moment columns read as a generic table: tab-separated, forces
/// `Fx[N]` .. `Fz[N]` and moments `Mx[Nm]` .. `Mz[Nm]` about the plate's origin, 100 Hz.
#[allow(dead_code)]
pub fn bds_forces_moments_options() -> TableOptions {
    TableOptions {
        delimiter: Delimiter::Tab,
        columns: CopColumns::ForcesMoments {
            forces: ["Fx[N]".into(), "Fy[N]".into(), "Fz[N]".into()],
            moments: ["Mx[Nm]".into(), "My[Nm]".into(), "Mz[Nm]".into()],
            origin_offset_m: [0.0; 3],
        },
        rate: RateSource::Fixed(100.0),
    }
}
