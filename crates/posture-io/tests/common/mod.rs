//! Helpers shared by several of this crate's test files (`mod common;`). Not every file uses
//! every helper, hence the `dead_code` allowances.

use std::path::PathBuf;

use posture_io::forceplate::{CopColumns, Delimiter, RateSource, TableOptions};

/// The bundled BDS subset's directory (`posture_io::data::find_bds_dir`: the repository's
/// `data/bds`, or `$POSTURE_BDS_DIR`). Panics, saying where it looked, when it is not there:
/// the tests that read it never pass without it.
#[allow(dead_code)]
pub fn bds_dir() -> PathBuf {
    posture_io::data::find_bds_dir().unwrap_or_else(|e| panic!("{e}"))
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
