//! Where the repository's bundled data is, from any working directory.
//!
//! The recordings the project is tested and fitted against are part of the repository, in
//! `data/` (`data/README.md` gives their citations and CC BY 4.0 licence): `data/bds/` holds the
//! Balance Data Set subset ([`BDS_INFO_FILE`] and its trials), `data/pds/` the Posture Data Set
//! summaries. This module is the one place that says where that folder is:
//!
//! 1. `$POSTURE_BDS_DIR` ([`BDS_DIR_ENV`]), when set and not empty, names the BDS folder itself;
//! 2. otherwise `$POSTURE_DATA_DIR` ([`DATA_DIR_ENV`]), when set and not empty, names the data
//!    root (the folder holding `bds/` and `pds/`);
//! 3. otherwise the data root is the `data/` folder of the checkout this crate was compiled from
//!    ([`BUILT_DATA_DIR`], `concat!(env!("CARGO_MANIFEST_DIR"), "/../../data")`), an absolute
//!    path fixed at compile time: the binary or wheel finds it whatever the working directory.
//!
//! A binary or wheel moved to a machine without that checkout no longer finds the data there;
//! [`find_bds_dir`]'s error then says where it looked and how to point at a copy (the
//! environment variables above, or the caller's own argument such as `posture-cli reproduce
//! --recordings DIR`). Nothing here reads outside the folders named above.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use crate::forceplate::{ForcePlateError, Result, BDS_INFO_FILE};

/// Environment variable naming the BDS folder (the one holding [`BDS_INFO_FILE`] and the
/// `BDSnnnnn.txt` trials); it takes precedence over [`DATA_DIR_ENV`].
pub const BDS_DIR_ENV: &str = "POSTURE_BDS_DIR";

/// Environment variable naming the data root (the folder holding `bds/` and `pds/`).
pub const DATA_DIR_ENV: &str = "POSTURE_DATA_DIR";

/// The data root of the checkout this crate was compiled from, as written at compile time
/// (`crates/posture-io/../../data`). [`data_dir`] returns it without the `..` components.
pub const BUILT_DATA_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");

/// The BDS folder's name under the data root.
pub const BDS_SUBDIR: &str = "bds";

/// The PDS folder's name under the data root.
pub const PDS_SUBDIR: &str = "pds";

/// How to point at a copy of the data, for messages.
pub const DATA_HINT: &str = "give the recordings directory explicitly (posture-cli reproduce \
    --recordings DIR, Python posture.reproduce(recordings=DIR)) or set POSTURE_BDS_DIR=DIR \
    (the folder holding BDSinfoCOP-subset.tsv), or POSTURE_DATA_DIR=DIR (the folder holding \
    bds/ and pds/)";

/// A folder of the data and how it was chosen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// The folder (it may not exist).
    pub dir: PathBuf,
    /// How it was chosen, in words (`$POSTURE_BDS_DIR`, or the checkout's `data/bds`).
    pub origin: String,
}

/// [`BUILT_DATA_DIR`] without its `..` components (the checkout's root is two levels above
/// this crate's manifest directory).
pub fn built_data_dir() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    match manifest.parent().and_then(Path::parent) {
        Some(root) => root.join("data"),
        None => PathBuf::from(BUILT_DATA_DIR),
    }
}

/// An environment variable's value, unless unset or empty.
fn env_dir(name: &str) -> Option<OsString> {
    std::env::var_os(name).filter(|v| !v.is_empty())
}

/// The data root: `$POSTURE_DATA_DIR` if set and not empty, else [`built_data_dir`]. Whether
/// it exists is not checked.
pub fn data_dir() -> PathBuf {
    locate_data(env_dir(DATA_DIR_ENV)).dir
}

/// The BDS folder ([`locate_bds`]'s folder). Whether it exists is not checked: a caller that
/// needs it uses [`find_bds_dir`].
pub fn bds_dir() -> PathBuf {
    locate_bds().dir
}

/// The PDS folder: `DATA/pds` with `DATA` the [`data_dir`]. Whether it exists is not checked.
pub fn pds_dir() -> PathBuf {
    data_dir().join(PDS_SUBDIR)
}

/// The BDS folder and how it was chosen: `$POSTURE_BDS_DIR`, else `DATA/bds` with `DATA` the
/// [`data_dir`]. Whether it exists is not checked.
pub fn locate_bds() -> Located {
    resolve_bds(env_dir(BDS_DIR_ENV), env_dir(DATA_DIR_ENV))
}

/// The BDS folder, checked: the folder of [`locate_bds`] if it holds [`BDS_INFO_FILE`].
///
/// # Errors
/// [`ForcePlateError::MissingData`] naming the folder, how it was chosen and how to point at
/// the data ([`DATA_HINT`]) when it does not hold the table.
pub fn find_bds_dir() -> Result<PathBuf> {
    let found = locate_bds();
    if found.dir.join(BDS_INFO_FILE).is_file() {
        Ok(found.dir)
    } else {
        Err(missing(found))
    }
}

/// The error for a data folder that is not where it was looked for.
pub fn missing(found: Located) -> ForcePlateError {
    ForcePlateError::MissingData {
        dir: found.dir,
        origin: found.origin,
        hint: DATA_HINT.into(),
    }
}

/// Where a recordings directory that does not exist was looked for, for a warning: `dir` as
/// given by the caller (`origin` `None`), or as [`locate_bds`] chose it (`origin` its
/// [`Located::origin`]). Followed by [`DATA_HINT`] where the caller can act on it.
pub fn where_looked(dir: &Path, origin: Option<&str>) -> String {
    match origin {
        Some(o) => format!("the bundled recordings are not at {} ({o})", dir.display()),
        None => format!("recordings directory {} does not exist", dir.display()),
    }
}

/// The data root from the value of `$POSTURE_DATA_DIR`.
fn locate_data(data_env: Option<OsString>) -> Located {
    match data_env {
        Some(d) => Located {
            dir: PathBuf::from(d),
            origin: format!("${DATA_DIR_ENV}"),
        },
        None => Located {
            dir: built_data_dir(),
            origin: "the data folder of the checkout this program was built from".into(),
        },
    }
}

/// The BDS folder from the values of `$POSTURE_BDS_DIR` and `$POSTURE_DATA_DIR`.
fn resolve_bds(bds_env: Option<OsString>, data_env: Option<OsString>) -> Located {
    if let Some(d) = bds_env {
        return Located {
            dir: PathBuf::from(d),
            origin: format!("${BDS_DIR_ENV}"),
        };
    }
    let root = locate_data(data_env);
    Located {
        dir: root.dir.join(BDS_SUBDIR),
        origin: format!("{BDS_SUBDIR}/ in {}", root.origin),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_folder_is_this_checkouts_data() {
        let d = built_data_dir();
        assert!(d.is_absolute(), "{}", d.display());
        assert!(d.ends_with("data"), "{}", d.display());
        assert!(
            !d.components().any(|c| c.as_os_str() == ".."),
            "{}",
            d.display()
        );
        // The same folder as the compile-time path with its `..`.
        assert_eq!(
            d.canonicalize().unwrap(),
            Path::new(BUILT_DATA_DIR).canonicalize().unwrap()
        );
        assert!(d.join("README.md").is_file());
    }

    #[test]
    fn the_environment_overrides_in_order() {
        let none = resolve_bds(None, None);
        assert_eq!(none.dir, built_data_dir().join("bds"));
        assert!(none.origin.contains("checkout"), "{}", none.origin);
        let root = resolve_bds(None, Some("/elsewhere/data".into()));
        assert_eq!(root.dir, Path::new("/elsewhere/data/bds"));
        assert!(root.origin.contains("$POSTURE_DATA_DIR"), "{}", root.origin);
        let bds = resolve_bds(Some("/mine/bds".into()), Some("/elsewhere/data".into()));
        assert_eq!(bds.dir, Path::new("/mine/bds"));
        assert_eq!(bds.origin, "$POSTURE_BDS_DIR");
    }

    #[test]
    fn where_looked_names_the_folder_and_why_there() {
        let found = resolve_bds(Some("/x/bds".into()), None);
        assert_eq!(
            where_looked(&found.dir, Some(&found.origin)),
            "the bundled recordings are not at /x/bds ($POSTURE_BDS_DIR)"
        );
        assert_eq!(
            where_looked(Path::new("/y"), None),
            "recordings directory /y does not exist"
        );
    }

    #[test]
    fn a_missing_folder_says_where_it_looked_and_how_to_point_at_the_data() {
        let e = missing(resolve_bds(None, Some("/no/such/data".into()))).to_string();
        for part in [
            "/no/such/data/bds",
            "BDSinfoCOP-subset.tsv",
            "$POSTURE_DATA_DIR",
            "--recordings DIR",
            "POSTURE_BDS_DIR=DIR",
        ] {
            assert!(e.contains(part), "{part:?} not in {e}");
        }
        assert!(e.is_ascii() && !e.contains("shared"), "{e}");
    }
}
