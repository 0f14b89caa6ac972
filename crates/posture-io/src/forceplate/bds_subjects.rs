//! The Balance Data Set recordings grouped by subject ([`load_bds_subjects`]): the trials of
//! one vision and surface condition listed in `BDSinfoCOP-subset.tsv`, each read with the BDS
//! reader ([`super::read_bds`], which decides the AP axis), with the subject's height and mass
//! for a body scaled to them. The bundled subset (`data/bds/`) is found by [`crate::data`].

use std::path::{Path, PathBuf};

use posture_study::fit::RecordedTrial;
use posture_study::reproduce::RecordedSubject;

use super::{read_bds, read_text, CopRecording, ForcePlateError, Result};

/// The subject table of a BDS subset, in its folder.
pub const BDS_INFO_FILE: &str = "BDSinfoCOP-subset.tsv";

/// Values of the table's `Vision` column.
pub const BDS_VISIONS: [&str; 2] = ["Open", "Closed"];

/// Values of the table's `Surface` column.
pub const BDS_SURFACES: [&str; 2] = ["Firm", "Foam"];

/// Centimetres per metre (the table's `Height` is in cm).
const CM_PER_M: f64 = 100.0;

impl CopRecording {
    /// The recording as a fit's [`RecordedTrial`]: named by its source (the file path), its
    /// AP COP and rate. The one conversion of a read recording to a trial (the CLI's `fit`,
    /// Python's `posture.fit` and [`load_bds_subjects`] use it).
    pub fn into_recorded_trial(self) -> RecordedTrial {
        RecordedTrial {
            name: self.source.display().to_string(),
            ap_m: self.ap_m,
            rate_hz: self.rate_hz,
        }
    }
}

/// One row of the subject table.
struct Row {
    line: usize,
    trial: String,
    subject: String,
    gender: String,
    age_y: f64,
    height_cm: f64,
    mass_kg: f64,
}

/// The trials of the BDS subset in `dir` (the bundled one is [`crate::data::find_bds_dir`]) with `Vision = vision` and `Surface =
/// surface` (`Open`/`Closed`, `Firm`/`Foam`, case-insensitive; the project's fits use
/// `Open`, `Firm`), grouped by subject in the table's order, each subject labelled
/// `BDS subject 1 (F, 33 y, 157.5 cm, 54.2 kg)` (age in completed years) with its height (m)
/// and mass (kg). The table is `dir/`[`BDS_INFO_FILE`] (tab-separated, with the columns
/// `Trial`, `Subject`, `Vision`, `Surface`, `Age`, `Gender`, `Height` (cm) and `Weight` (kg)
/// among others); each trial is `dir/<Trial>.txt`, read with [`read_bds`].
///
/// # Errors
/// [`ForcePlateError::InvalidOption`] for another `vision` or `surface`;
/// [`ForcePlateError::Io`] for an unreadable table or trial file;
/// [`ForcePlateError::Header`] for a table without one of the columns;
/// [`ForcePlateError::Field`] for a bad value (a trial name that is not a plain file name, a
/// non-finite or non-positive height, mass or age, a subject whose rows disagree on them);
/// [`ForcePlateError::Record`] when no trial has the condition; and those of [`read_bds`].
pub fn load_bds_subjects(dir: &Path, vision: &str, surface: &str) -> Result<Vec<RecordedSubject>> {
    let vision = canonical("vision", vision, &BDS_VISIONS)?;
    let surface = canonical("surface", surface, &BDS_SURFACES)?;
    let table = dir.join(BDS_INFO_FILE);
    let text = read_text(&table)?;
    let rows = parse_rows(&text, &table, vision, surface)?;
    if rows.is_empty() {
        return Err(ForcePlateError::Record {
            path: table,
            message: format!("no trial with Vision = {vision} and Surface = {surface}"),
        });
    }
    let mut subjects: Vec<(Row, Vec<RecordedTrial>)> = Vec::new();
    for row in rows {
        let trial = read_bds(&dir.join(format!("{}.txt", row.trial)))?.into_recorded_trial();
        match subjects.iter_mut().find(|(r, _)| r.subject == row.subject) {
            Some((first, trials)) => {
                same_subject(first, &row, &table)?;
                trials.push(trial);
            }
            None => subjects.push((row, vec![trial])),
        }
    }
    Ok(subjects
        .into_iter()
        .map(|(r, trials)| RecordedSubject {
            label: format!(
                "BDS subject {} ({}, {} y, {} cm, {} kg)",
                r.subject,
                r.gender,
                r.age_y.floor(),
                r.height_cm,
                r.mass_kg
            ),
            height_m: Some(r.height_cm / CM_PER_M),
            mass_kg: Some(r.mass_kg),
            trials,
        })
        .collect())
}

/// `value` as spelled in the table (one of `valid`, compared case-insensitively).
fn canonical(name: &str, value: &str, valid: &[&'static str]) -> Result<&'static str> {
    valid
        .iter()
        .find(|v| v.eq_ignore_ascii_case(value.trim()))
        .copied()
        .ok_or_else(|| {
            ForcePlateError::invalid(name, value, format!("one of {}", valid.join(", ")))
        })
}

/// The rows of the table with the condition.
fn parse_rows(text: &str, table: &Path, vision: &str, surface: &str) -> Result<Vec<Row>> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines
        .next()
        .map(|(_, l)| {
            l.trim_end_matches('\r')
                .split('\t')
                .map(str::trim)
                .collect()
        })
        .unwrap_or_default();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| ForcePlateError::Header {
                path: table.to_path_buf(),
                line: 1,
                message: format!(
                    "no column {name:?}; the subject table needs Trial, Subject, Vision, Surface, Age, Gender, Height (cm) and Weight (kg)"
                ),
            })
    };
    let c_trial = col("Trial")?;
    let c_subject = col("Subject")?;
    let c_vision = col("Vision")?;
    let c_surface = col("Surface")?;
    let c_age = col("Age")?;
    let c_gender = col("Gender")?;
    let c_height = col("Height")?;
    let c_weight = col("Weight")?;
    let mut rows = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split('\t').map(str::trim).collect();
        let field_err = |field: &str, message: String| ForcePlateError::Field {
            path: table.to_path_buf(),
            line: line_no,
            field: field.into(),
            message,
        };
        if fields.len() != header.len() {
            return Err(field_err(
                "(row)",
                format!(
                    "{} fields where the header has {}",
                    fields.len(),
                    header.len()
                ),
            ));
        }
        if fields[c_vision] != vision || fields[c_surface] != surface {
            continue;
        }
        let trial = fields[c_trial];
        if trial.is_empty()
            || !trial
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(field_err(
                "Trial",
                format!("{trial:?} is not a trial file name (letters, digits, _ and - only)"),
            ));
        }
        let positive = |name: &str, c: usize| -> Result<f64> {
            let s = fields[c];
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                _ => Err(field_err(name, format!("{s:?} is not a number > 0"))),
            }
        };
        let subject = fields[c_subject];
        if subject.is_empty() {
            return Err(field_err("Subject", "empty".into()));
        }
        rows.push(Row {
            line: line_no,
            trial: trial.into(),
            subject: subject.into(),
            gender: fields[c_gender].into(),
            age_y: positive("Age", c_age)?,
            height_cm: positive("Height", c_height)?,
            mass_kg: positive("Weight", c_weight)?,
        });
    }
    Ok(rows)
}

/// A subject's later row must describe the same person as its first.
fn same_subject(first: &Row, row: &Row, table: &Path) -> Result<()> {
    let fields = [
        ("Age", first.age_y != row.age_y),
        ("Gender", first.gender != row.gender),
        ("Height", first.height_cm != row.height_cm),
        ("Weight", first.mass_kg != row.mass_kg),
    ];
    if let Some((field, _)) = fields.iter().find(|(_, differs)| *differs) {
        return Err(ForcePlateError::Field {
            path: PathBuf::from(table),
            line: row.line,
            field: (*field).into(),
            message: format!(
                "subject {} has another {field} on line {} (trial {})",
                row.subject, first.line, first.trial
            ),
        });
    }
    Ok(())
}
