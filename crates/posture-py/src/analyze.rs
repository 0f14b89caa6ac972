//! Posturography of a force-plate recording (a file or arrays): a thin wrapper of
//! `posture_io::forceplate` (readers and `analyze_recording`), with the keys of
//! `posture-cli analyze --json`.

use std::path::PathBuf;

use posture_io::forceplate::{
    analyze_recording_cancellable, detect_format, read_bds, read_c3d, read_table, CopColumns,
    CopRecording, Delimiter, FileFormat, ForcePlateError, LengthUnit, RateSource, TableOptions,
};
use pyo3::prelude::*;

use crate::convert::{series, to_py, Int};
use crate::errors::invalid;

/// Largest `plate`: C3D's FORCE_PLATFORM:USED is a 16-bit signed integer.
const MAX_PLATE: i64 = i16::MAX as i64;

fn io_err(e: ForcePlateError) -> PyErr {
    crate::errors::forceplate_err(e)
}

/// Posturography of one force-plate recording.
///
/// Args:
///     source: a file path (BDS text, CSV, TSV or C3D), or the antero-posterior COP in m
///         (1-D array) with ``ml`` and ``rate``.
///     ml: medio-lateral COP, m (arrays only).
///     rate: sampling rate, Hz (required for arrays; for files instead of a time column).
///     format: ``"bds"``, ``"csv"``, ``"tsv"`` or ``"c3d"``; default: c3d for ``.c3d`` or a
///         C3D header, bds if the first line is the BDS header, else csv for ``.csv`` and tsv
///         otherwise.
///     plate: the force platform of a C3D file, 1-based (default 1); types 2 and 4; AP is the
///         plate's x axis.
///     cop_ap, cop_ml: COP column names (csv/tsv), in ``units`` (``"m"``, ``"cm"``, ``"mm"``;
///         default mm).
///     forces, moments: 3 column names each (Fx, Fy, Fz in N; Mx, My, Mz in N m; plate x AP).
///     origin_offset: (dx, dy, dz) in m, with ``forces``.
///     time: time column (s); default: the first column whose name starts with ``time``.
///     The csv/tsv options (``cop_ap`` ... ``time``, ``rate``) are refused for BDS and C3D
///     files, and ``plate`` for non-C3D files, as by ``posture-cli analyze``.
///
/// Returns:
///     dict with ``file``, ``n``, ``rate_hz``, ``cop`` (``area_cm2``, ``mean_speed_cm_s``,
///     ``mean_freq_hz``), ``ap`` (``rms_mm``, ``range_mm``, ``mean_speed_mm_s``,
///     ``mean_freq_hz``) and ``sdf_ap`` (``critical_time_s``, ``critical_msd_mm2``,
///     ``d_short_mm2_s``, ``d_long_mm2_s``; None if the fit is impossible).
///
/// Raises:
///     ValueError: an unreadable file, a wrong header or column, a bad number (the message
///         names the file, line and field), a non-constant rate, too few samples; for C3D a
///         truncated file, a missing FORCE_PLATFORM group or parameter, a plate out of range
///         (the message names the file and the field).
#[pyfunction]
#[pyo3(signature = (source, *, ml=None, rate=None, format=None, cop_ap=None, cop_ml=None,
                    forces=None, moments=None, origin_offset=None, units=None, time=None,
                    plate=None))]
#[allow(clippy::too_many_arguments)]
pub fn analyze<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    ml: Option<Bound<'py, PyAny>>,
    rate: Option<f64>,
    format: Option<&str>,
    cop_ap: Option<String>,
    cop_ml: Option<String>,
    forces: Option<[String; 3]>,
    moments: Option<[String; 3]>,
    origin_offset: Option<[f64; 3]>,
    units: Option<&str>,
    time: Option<String>,
    plate: Option<Int>,
) -> PyResult<Bound<'py, PyAny>> {
    // Invalid values are refused whatever the file (a units of "furlong" is never valid).
    let units = match units {
        None => None,
        Some("m") => Some(LengthUnit::M),
        Some("cm") => Some(LengthUnit::Cm),
        Some("mm") => Some(LengthUnit::Mm),
        Some(other) => return Err(invalid("units", other, "one of \"m\", \"cm\", \"mm\"")),
    };
    let plate = match plate {
        None => None,
        Some(Int::Small(p @ 1..=MAX_PLATE)) => Some(p as usize),
        Some(p) => {
            return Err(invalid(
                "plate",
                p,
                "a force platform number, 1-based (at most 32767, C3D's largest)",
            ))
        }
    };
    let rec = if let Ok(path) = source.extract::<PathBuf>() {
        posture_io::forceplate::check_file(&path).map_err(io_err)?;
        let fmt = match format {
            None => detect_format(&path),
            Some("bds") => FileFormat::Bds,
            Some("csv") => FileFormat::Csv,
            Some("tsv") => FileFormat::Tsv,
            Some("c3d") => FileFormat::C3d,
            Some(other) => {
                return Err(invalid(
                    "format",
                    other,
                    "one of \"bds\", \"csv\", \"tsv\", \"c3d\"",
                ))
            }
        };
        // A reading option that does not apply to the file's format is refused, as the CLI
        // does (library: check_option_applies).
        let three = |v: &Option<[String; 3]>| v.as_ref().map(|v| v.join(","));
        for (name, value, table) in [
            ("cop_ap", cop_ap.clone(), true),
            ("cop_ml", cop_ml.clone(), true),
            ("forces", three(&forces), true),
            ("moments", three(&moments), true),
            (
                "origin_offset",
                origin_offset.map(|d| format!("{d:?}")),
                true,
            ),
            (
                "units",
                units.map(|u| format!("{u:?}").to_lowercase()),
                true,
            ),
            ("time", time.clone(), true),
            ("rate", rate.map(|r| r.to_string()), true),
            ("plate", plate.map(|p| p.to_string()), false),
        ] {
            if let Some(value) = value {
                posture_io::forceplate::check_option_applies(&path, fmt, name, value, table)
                    .map_err(io_err)?;
            }
        }
        match fmt {
            FileFormat::C3d => py
                .allow_threads(|| read_c3d(&path, plate.unwrap_or(1)))
                .map_err(io_err)?,
            FileFormat::Bds => read_bds(&path).map_err(io_err)?,
            FileFormat::Csv | FileFormat::Tsv => {
                let delimiter = if fmt == FileFormat::Csv {
                    Delimiter::Comma
                } else {
                    Delimiter::Tab
                };
                let units = units.unwrap_or(LengthUnit::Mm);
                let columns = match (cop_ap, cop_ml, forces, moments) {
                    (Some(ap), Some(ml), None, None) => CopColumns::Cop { ap, ml, units },
                    (None, None, Some(forces), Some(moments)) => CopColumns::ForcesMoments {
                        forces,
                        moments,
                        origin_offset_m: origin_offset.unwrap_or([0.0; 3]),
                    },
                    _ => {
                        return Err(invalid(
                            "columns",
                            "(missing)",
                            "cop_ap and cop_ml, or forces and moments, for csv/tsv",
                        ))
                    }
                };
                let rate = match rate {
                    Some(r) => RateSource::Fixed(r),
                    None => RateSource::TimeColumn(time),
                };
                read_table(
                    &path,
                    &TableOptions {
                        delimiter,
                        columns,
                        rate,
                    },
                )
                .map_err(io_err)?
            }
        }
    } else {
        let ap = crate::convert::real_array1("source", source)?;
        let Some(ml) = ml else {
            return Err(invalid(
                "ml",
                "None",
                "the ML COP array, m, with an AP array",
            ));
        };
        let Some(rate) = rate else {
            return Err(invalid(
                "rate",
                "None",
                "the sampling rate in Hz, with arrays",
            ));
        };
        let ml = crate::convert::real_array1("ml", &ml)?;
        CopRecording::new("<arrays>", rate, series(&ap), series(&ml)).map_err(io_err)?
    };
    let a = crate::interrupt::run_interruptible(py, |stop| {
        analyze_recording_cancellable(&rec, posture_core::Cancel::new(stop))
    })?
    .map_err(io_err)?;
    to_py(py, &a)
}
