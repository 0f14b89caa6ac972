//! Generic delimited tables (CSV, TSV) with a header line naming the columns.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{read_text, CopRecording, ForcePlateError, Result, RATE_REL_TOL};

/// Field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Delimiter {
    /// `,`
    Comma,
    /// A tab.
    Tab,
}

impl Delimiter {
    fn char(self) -> char {
        match self {
            Delimiter::Comma => ',',
            Delimiter::Tab => '\t',
        }
    }
}

/// Unit of COP columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum LengthUnit {
    /// Metres.
    #[cfg_attr(feature = "clap", value(help = "Metres"))]
    M,
    /// Centimetres.
    #[cfg_attr(feature = "clap", value(help = "Centimetres"))]
    Cm,
    /// Millimetres.
    #[cfg_attr(feature = "clap", value(help = "Millimetres"))]
    Mm,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn to_m(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Cm => 1e-2,
            LengthUnit::Mm => 1e-3,
        }
    }
}

/// Where the COP comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CopColumns {
    /// Two COP columns, AP and ML, in `units`; taken with their signs as they are.
    Cop {
        /// AP column name.
        ap: String,
        /// ML column name.
        ml: String,
        /// Their unit.
        units: LengthUnit,
    },
    /// Force `(Fx, Fy, Fz)` (N) and moment `(Mx, My, Mz)` (N m) columns in the plate's
    /// right-handed frame whose **x axis is AP** and y axis ML; the COP follows from
    /// [`cop_from_forces`] with `origin_offset_m`.
    ForcesMoments {
        /// Column names of Fx, Fy, Fz.
        forces: [String; 3],
        /// Column names of Mx, My, Mz.
        moments: [String; 3],
        /// `(dx, dy, dz)`, m: see [`cop_from_forces`]. Zero for a plate whose moments are
        /// about the centre of its surface (the COP is then `(-My/Fz, Mx/Fz)`).
        origin_offset_m: [f64; 3],
    },
}

/// Where the sampling rate comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RateSource {
    /// A known rate, Hz (any time column is ignored).
    Fixed(f64),
    /// A time column in s: the named one, or with `None` the first column whose name starts
    /// with `time` (any case). Its steps must be constant within [`RATE_REL_TOL`].
    TimeColumn(Option<String>),
}

/// How to read a table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableOptions {
    /// Field separator.
    pub delimiter: Delimiter,
    /// COP columns, or force and moment columns.
    pub columns: CopColumns,
    /// Sampling rate.
    pub rate: RateSource,
}

/// COP on the plate surface from the force `F` and the moment `M` about the plate's origin, in
/// the plate's right-handed frame (x AP, y ML, z up or down: the result does not depend on it).
///
/// The resultant force acts at the point `P = (px, py, dz)` on the surface plane `z = dz`, with
/// a free moment `Tz` about z only, so `M = P x F + (0, 0, Tz)`:
/// `Mx = py Fz - dz Fy` and `My = dz Fx - px Fz`, hence
///
/// `px = (dz Fx - My) / Fz`, `py = (Mx + dz Fy) / Fz`,
///
/// and the COP is reported relative to the surface point `(dx, dy)`:
/// `(ap, ml) = (px - dx, py - dy)`. With a zero offset this is `(-My/Fz, Mx/Fz)`, the BDS files'
/// own `COPx = -My/Fz`, `COPy = Mx/Fz` (checked against their columns in the tests). Reversing
/// the sign of all forces and moments (a plate reporting the action on the plate instead of
/// the reaction on the body) leaves the COP unchanged. `None` when `Fz = 0` or the result is
/// not finite.
pub fn cop_from_forces(f: [f64; 3], m: [f64; 3], origin_offset_m: [f64; 3]) -> Option<(f64, f64)> {
    let [dx, dy, dz] = origin_offset_m;
    let px = (dz * f[0] - m[1]) / f[2];
    let py = (m[0] + dz * f[1]) / f[2];
    let (ap, ml) = (px - dx, py - dy);
    (f[2] != 0.0 && ap.is_finite() && ml.is_finite()).then_some((ap, ml))
}

/// Read a table file, see [`parse_table`].
///
/// # Errors
/// As [`parse_table`], and [`ForcePlateError::Io`] for an unreadable file.
pub fn read_table(path: &Path, options: &TableOptions) -> Result<CopRecording> {
    parse_table(&read_text(path)?, path, options)
}

/// Parse a delimited table: the first line that is neither empty nor a `#` comment is the
/// header (fields trimmed, surrounding double quotes removed); every following non-empty line
/// is a row with as many fields as the header. Only the columns asked for are parsed; each must
/// be a finite number.
///
/// # Errors
/// [`ForcePlateError::Header`] (a column asked for is absent), [`ForcePlateError::Field`]
/// (text, NaN or infinity in a number, a row with the wrong number of fields, `Fz = 0`),
/// [`ForcePlateError::Record`] (fewer than 3 samples, a non-constant or non-increasing time
/// column), [`ForcePlateError::InvalidOption`] (a rate or offset that is not finite).
pub fn parse_table(text: &str, source: &Path, options: &TableOptions) -> Result<CopRecording> {
    let text = super::without_bom(text);
    let path = source.to_path_buf();
    let delim = options.delimiter.char();
    let split = |line: &str| -> Vec<String> {
        line.split(delim)
            .map(|f| f.trim().trim_matches('"').to_string())
            .collect()
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(ForcePlateError::Record {
            path,
            message: "no header line: the file is empty".into(),
        });
    };
    let names = split(header);
    let find = |col: &str| -> Result<usize> {
        names
            .iter()
            .position(|n| n == col)
            .ok_or_else(|| ForcePlateError::Header {
                path: path.clone(),
                line: header_line,
                message: format!(
                    "no column named {col:?}; the columns are {}",
                    names
                        .iter()
                        .map(|n| format!("{n:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    };
    // Columns to parse: AP/ML (or 6 force/moment columns), then the optional time column.
    let value_cols: Vec<usize> = match &options.columns {
        CopColumns::Cop { ap, ml, .. } => vec![find(ap)?, find(ml)?],
        CopColumns::ForcesMoments {
            forces,
            moments,
            origin_offset_m,
        } => {
            if let Some(v) = origin_offset_m.iter().find(|v| !v.is_finite()) {
                return Err(ForcePlateError::invalid(
                    "origin_offset",
                    v,
                    "finite offsets in m",
                ));
            }
            forces
                .iter()
                .chain(moments)
                .map(|c| find(c))
                .collect::<Result<_>>()?
        }
    };
    let time_col = match &options.rate {
        RateSource::Fixed(r) => {
            if !(r.is_finite() && *r > 0.0 && *r <= super::MAX_RATE_HZ) {
                return Err(ForcePlateError::invalid(
                    "rate",
                    r,
                    format!(
                        "a sampling rate in (0, {}] Hz (MAX_RATE_HZ)",
                        posture_core::Num(super::MAX_RATE_HZ)
                    ),
                ));
            }
            None
        }
        RateSource::TimeColumn(Some(c)) => Some(find(c)?),
        RateSource::TimeColumn(None) => Some(
            names
                .iter()
                .position(|n| n.to_ascii_lowercase().starts_with("time"))
                .ok_or_else(|| ForcePlateError::Header {
                    path: path.clone(),
                    line: header_line,
                    message: "no time column (a name starting with \"time\") and no rate given: \
                              name the time column or give the rate"
                        .into(),
                })?,
        ),
    };

    let (mut ap, mut ml, mut time) = (Vec::new(), Vec::new(), Vec::new());
    let mut vals = vec![0.0; value_cols.len()];
    for (line_no, line) in lines {
        let fields = split(line);
        if fields.len() != names.len() {
            return Err(ForcePlateError::Field {
                path,
                line: line_no,
                field: format!("{}", fields.len()),
                message: format!(
                    "{} fields where the header has {}",
                    fields.len(),
                    names.len()
                ),
            });
        }
        let num = |c: usize| -> Result<f64> {
            let s = &fields[c];
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(ForcePlateError::Field {
                    path: path.clone(),
                    line: line_no,
                    field: names[c].clone(),
                    message: format!("{s:?} is not a finite number"),
                }),
            }
        };
        for (v, &c) in vals.iter_mut().zip(&value_cols) {
            *v = num(c)?;
        }
        match &options.columns {
            CopColumns::Cop { units, .. } => {
                ap.push(vals[0] * units.to_m());
                ml.push(vals[1] * units.to_m());
            }
            CopColumns::ForcesMoments {
                origin_offset_m, ..
            } => {
                let (a, m) = cop_from_forces(
                    [vals[0], vals[1], vals[2]],
                    [vals[3], vals[4], vals[5]],
                    *origin_offset_m,
                )
                .ok_or_else(|| ForcePlateError::Field {
                    path: path.clone(),
                    line: line_no,
                    field: names[value_cols[2]].clone(),
                    message: format!(
                        "vertical force {} N gives no finite COP (nobody on the plate?)",
                        vals[2]
                    ),
                })?;
                ap.push(a);
                ml.push(m);
            }
        }
        if let Some(c) = time_col {
            time.push((line_no, num(c)?));
        }
    }
    let rate_hz = match &options.rate {
        RateSource::Fixed(r) => *r,
        RateSource::TimeColumn(_) => rate_from_time(&path, &time)?,
    };
    CopRecording::new(path, rate_hz, ap, ml)
}

/// The rate of a time column `(line, t)`: `(N - 1) / (t_last - t_first)`, every step within
/// [`RATE_REL_TOL`] of the first step.
fn rate_from_time(path: &std::path::Path, time: &[(usize, f64)]) -> Result<f64> {
    if time.len() < 2 {
        return Err(ForcePlateError::Record {
            path: path.to_path_buf(),
            message: format!(
                "{} sample(s): a recording needs at least {}",
                time.len(),
                super::MIN_SAMPLES
            ),
        });
    }
    let span = time[time.len() - 1].1 - time[0].1;
    let step = span / (time.len() - 1) as f64;
    if !(step > 0.0 && time[1].1 > time[0].1) {
        return Err(ForcePlateError::Record {
            path: path.to_path_buf(),
            message: format!(
                "the time column does not increase ({} s to {} s)",
                time[0].1,
                time[time.len() - 1].1
            ),
        });
    }
    let first = time[1].1 - time[0].1;
    for w in time.windows(2) {
        let d = w[1].1 - w[0].1;
        if (d - first).abs() > RATE_REL_TOL * first {
            return Err(ForcePlateError::Record {
                path: path.to_path_buf(),
                message: format!(
                    "non-constant sampling rate: the time step from line {} to line {} is {d} s, \
                     the first step is {first} s (give the rate \
                     explicitly if the time column is rounded)",
                    w[0].0, w[1].0
                ),
            });
        }
    }
    Ok(1.0 / step)
}
