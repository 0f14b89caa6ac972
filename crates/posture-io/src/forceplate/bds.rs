//! The BDS text format (Santos & Duarte 2016, "A public data set of human balance
//! evaluations", PeerJ 4:e2648; the project's `data/bds/`).
//!
//! One header line, [`BDS_HEADER`], tab-separated, then one row per sample: time (s), forces
//! (N), moments (N m) in the force plate's frame, and the COP (cm) as the data set's authors
//! computed it, `COPx = -My/Fz`, `COPy = Mx/Fz` (the reader's tests check this identity on the
//! data).
//!
//! # Which axis is antero-posterior
//!
//! **`COPx` is AP and `COPy` is ML**, with their signs as recorded. Evidence:
//! * the data set's paper reports the COP in the AP and ML directions of the subject, but the
//!   files name the columns only by the plate's axes, so the assignment rests on the signals;
//! * the signals, over the 120 trials of the 10 subjects in `data/bds/` (tested): the path
//!   length of `COPx` exceeds that of `COPy` in 114 (for example trial BDS00001: 334 mm vs
//!   115 mm), in every trial of nine subjects; the six exceptions are all subject 6's, whose ML
//!   sway is unusually large in half of the trials. The horizontal force `Fx` fluctuates more
//!   than `Fy` in 112 (the AP shear that accelerates the body's centre of mass in sagittal
//!   sway; the exceptions are subject 6's and BDS00114), and the SD of `COPx` exceeds that of
//!   `COPy` in 109 (BDS00001: 2.96 mm vs 1.69 mm; the exceptions are mostly on foam, where ML
//!   sway grows, such as BDS00143 and BDS00144 of subject 12 with eyes open); quiet stance with
//!   the feet side by side sways more AP than ML;
//! * consistently, `COPx = -My/Fz` then moves with `My`, the moment about the plate's y (ML)
//!   axis, which is the sagittal-plane moment of ankle plantar/dorsiflexion.
//!
//! Whether positive `COPx` is anterior cannot be decided from the published documentation or
//! from the signals (sway about the mean is nearly symmetric; the mean COP relative to the
//! ankles is unknown because the foot position on the plate is not given), so the sign is kept
//! as recorded. No metric reported by [`super::analyze_recording`] depends on it.

use std::path::Path;

use super::table::{CopColumns, Delimiter, LengthUnit, RateSource, TableOptions};
use super::{open_text, parse_lines, CopRecording, ForcePlateError, Result, TextLines};

/// The exact header of a BDS file (fields separated by tabs).
pub const BDS_HEADER: [&str; 9] = [
    "Time[s]", "Fx[N]", "Fy[N]", "Fz[N]", "Mx[Nm]", "My[Nm]", "Mz[Nm]", "COPx[cm]", "COPy[cm]",
];

/// Read a BDS text file, see [`parse_bds`], line by line with the limits of
/// [`super::read_table`].
///
/// # Errors
/// As [`parse_bds`], and [`ForcePlateError::Io`] for an unreadable file.
pub fn read_bds(path: &Path) -> Result<CopRecording> {
    parse_lines(open_text(path)?, path, &bds_options(), true)
}

/// Parse BDS text: the header must be exactly [`BDS_HEADER`]; AP = `COPx`, ML = `COPy` (cm,
/// converted to m); the rate is that of the `Time[s]` column (100 Hz in the data set), which
/// must be constant.
///
/// # Errors
/// [`ForcePlateError::Header`] (another header), and those of
/// [`super::parse_table`].
pub fn parse_bds(text: &str, source: &Path) -> Result<CopRecording> {
    parse_lines(
        TextLines::new(text.as_bytes(), source),
        source,
        &bds_options(),
        true,
    )
}

/// `first` (the first line of a file) must be [`BDS_HEADER`].
pub(crate) fn check_header(first: &str, source: &Path) -> Result<()> {
    let fields: Vec<&str> = first.split('\t').map(str::trim).collect();
    if fields != BDS_HEADER {
        return Err(ForcePlateError::Header {
            path: source.to_path_buf(),
            line: 1,
            message: format!(
                "not a BDS header: expected the tab-separated columns {:?}, found {:?}",
                BDS_HEADER.join(" "),
                fields.join(" ")
            ),
        });
    }
    Ok(())
}

fn bds_options() -> TableOptions {
    TableOptions {
        delimiter: Delimiter::Tab,
        columns: CopColumns::Cop {
            ap: "COPx[cm]".into(),
            ml: "COPy[cm]".into(),
            units: LengthUnit::Cm,
        },
        rate: RateSource::TimeColumn(Some("Time[s]".into())),
    }
}
