//! The reproduction report (`posture-cli reproduce`, `posture.reproduce`): a
//! [`ReproReport`] of `posture_study::reproduce` written as files a reviewer reads.
//!
//! [`write_report`] writes, into one directory:
//!
//! | file                | content |
//! | ------------------- | ------- |
//! | `report.html`       | the whole report on one self-contained page ([`render_html`]): run settings and thresholds, the explanation of what decides most verdicts, a summary table of every claim, then one section per claim with its conditions, every check (collapsed) and its figures as inline SVG. No scripts, no external files, fonts or links; well-formed XML with an HTML5 doctype |
//! | `report.md`         | the same in Markdown ([`render_markdown`]), the figures as `figures/NAME.svg` images |
//! | `results.json`      | the numbers ([`results_json`]): the serde form of the [`ReproReport`], described by `schemas/reproduce.schema.json` |
//! | `figures/NAME.svg`  | every figure of the report ([`render_figure`]) |
//!
//! Everything is drawn and formatted before anything is written, so a figure that cannot be
//! drawn (an [`IoError::Figure`] naming it) writes nothing; each file is then written under a
//! temporary name and renamed into place once all of them are complete ([`crate::atomic`]).
//!
//! Numbers have four significant digits ([`format::SIGNIFICANT_DIGITS`]); a missing value or
//! a NaN is shown as "—". In `results.json` a non-finite number is `null` (JSON has no NaN;
//! the schema allows `null` for every number of an estimate), so such a file is read back by
//! a JSON reader but not as a `ReproReport`, whose numbers are plain `f64`.

mod content;
/// The report's figures are drawn by the crate's one renderer ([`crate::figures::svg`]);
/// this path stays for its users (`report::figure::validate`, ...).
pub use crate::figures::svg as figure;
pub mod format;
mod html;
mod markdown;

use std::io::Write;
use std::path::{Path, PathBuf};

use posture_study::reproduce::{PaperSelection, ReproReport, Verdict};

use crate::atomic::{check_output_dir, check_output_file, AtomicFile};
use crate::error::{IoError, Result};

pub use figure::render_figure;

/// Name of the page.
pub const HTML_FILE: &str = "report.html";
/// Name of the Markdown report.
pub const MARKDOWN_FILE: &str = "report.md";
/// Name of the numbers.
pub const JSON_FILE: &str = "results.json";
/// Directory of the figures.
pub const FIGURES_DIR: &str = "figures";

/// The files [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `DIR/report.html`.
    pub html: PathBuf,
    /// `DIR/report.md`.
    pub markdown: PathBuf,
    /// `DIR/results.json`.
    pub json: PathBuf,
    /// `DIR/figures/NAME.svg`, in the order of the report's figures.
    pub figures: Vec<PathBuf>,
}

/// A figure drawn.
pub(crate) struct RenderedFigure {
    pub(crate) name: String,
    pub(crate) svg: String,
}

/// `results.json`: the report's serde form, pretty-printed (the figures' data is not in it).
/// A non-finite number is written as `null`.
pub fn results_json(report: &ReproReport) -> String {
    // A ReproReport holds only strings, numbers, booleans, sequences and string-keyed maps
    // (serde_json::Value), so serializing it cannot fail.
    let mut s = serde_json::to_string_pretty(report)
        .expect("a ReproReport serializes to JSON (no map with non-string keys)");
    s.push('\n');
    s
}

/// `report.html` (see the module docs), with every figure drawn inline.
///
/// # Errors
/// [`IoError::Figure`] naming a figure that cannot be drawn, a figure a claim names that the
/// report does not have, or two figures of the same name.
pub fn render_html(report: &ReproReport) -> Result<String> {
    let figures = render_figures(report)?;
    Ok(html::page(report, &figures))
}

/// `report.md` (see the module docs); the figures are referenced as `figures/NAME.svg`.
pub fn render_markdown(report: &ReproReport) -> String {
    markdown::page(report)
}

/// Write `report.html`, `report.md`, `results.json` and `figures/NAME.svg` for every figure
/// into `dir` (created if missing; its parent must exist). The paths written, figures in the
/// order of the report's.
///
/// The output paths are checked and everything is drawn first, so bad input writes nothing
/// (not even `dir`). Then every file is written under a temporary name; an error there leaves
/// no report file behind (a directory created for it may remain, empty). Only once all are
/// complete are they renamed into place, figures first and the page last; a failing rename
/// (rare: every byte is already on disk) leaves the files renamed before it. Files of an
/// earlier report that this one does not write (figures of other names) are left alone.
///
/// # Errors
/// [`IoError::InvalidOutput`] naming `dir` (or a file in it) when it cannot be used;
/// [`IoError::Figure`] as [`render_html`]; [`IoError::Write`] naming the file on a failed
/// write.
pub fn write_report(report: &ReproReport, dir: &Path) -> Result<ReportFiles> {
    check_output_dir("dir", dir)?;
    let fig_dir = dir.join(FIGURES_DIR);
    let html_path = dir.join(HTML_FILE);
    let md_path = dir.join(MARKDOWN_FILE);
    let json_path = dir.join(JSON_FILE);
    if dir.exists() {
        for p in [&html_path, &md_path, &json_path] {
            check_output_file("dir", p)?;
        }
        if fig_dir.exists() {
            check_output_dir("dir", &fig_dir)?;
        } else if fig_dir.symlink_metadata().is_ok() {
            return Err(IoError::InvalidOutput {
                name: "dir".into(),
                path: fig_dir,
                reason: "a symbolic link to nothing where the figures' directory goes".into(),
            });
        }
    }
    let figures = render_figures(report)?;
    let page = html::page(report, &figures);
    let md = markdown::page(report);
    let json = results_json(report);

    std::fs::create_dir_all(&fig_dir)
        .map_err(|e| IoError::write("create the directory", &fig_dir, e))?;
    let mut staged: Vec<AtomicFile> = Vec::new();
    let mut stage = |path: &Path, text: &str| -> Result<()> {
        let mut f = AtomicFile::create(path)?;
        f.write_all(text.as_bytes())
            .map_err(|e| IoError::write("write", path, e))?;
        staged.push(f);
        Ok(())
    };
    let mut fig_paths = Vec::new();
    for fig in &figures {
        let path = fig_dir.join(format!("{}.svg", fig.name));
        stage(&path, &fig.svg)?;
        fig_paths.push(path);
    }
    stage(&json_path, &json)?;
    stage(&md_path, &md)?;
    stage(&html_path, &page)?;
    // The page last: once it is in place, everything it describes is.
    for f in staged {
        f.commit()?;
    }
    Ok(ReportFiles {
        html: html_path,
        markdown: md_path,
        json: json_path,
        figures: fig_paths,
    })
}

/// Every figure of the report, drawn, after checking that names are unique and that every
/// figure a claim names exists.
fn render_figures(report: &ReproReport) -> Result<Vec<RenderedFigure>> {
    for (i, fig) in report.figures.iter().enumerate() {
        if report.figures[..i].iter().any(|g| g.name == fig.name) {
            return Err(IoError::Figure(format!(
                "figure `{}`: two figures of the report have this name",
                fig.name
            )));
        }
    }
    for c in &report.claims {
        for name in &c.figures {
            if !report.figures.iter().any(|g| &g.name == name) {
                return Err(IoError::Figure(format!(
                    "figure `{name}`: claim `{}` names it but the report has no figure of that name",
                    c.id
                )));
            }
        }
    }
    report
        .figures
        .iter()
        .map(|fig| {
            Ok(RenderedFigure {
                name: fig.name.clone(),
                svg: render_figure(fig)?,
            })
        })
        .collect()
}

/// The papers of the report, in words.
fn papers_title(report: &ReproReport) -> &'static str {
    match report.settings.paper {
        PaperSelection::Li2012 => "Li, Levine and Loeb (2012)",
        PaperSelection::Mihelj2003 => "Mihelj, Munih and Ponikvar (2003)",
        PaperSelection::All => {
            "Li, Levine and Loeb (2012), Mihelj, Munih and Ponikvar (2003), and the recordings"
        }
    }
}

/// How many claims have each verdict (verdicts no claim has are left out).
fn verdict_counts(report: &ReproReport) -> Vec<(Verdict, usize)> {
    [
        Verdict::Reproduced,
        Verdict::Partly,
        Verdict::NotReproduced,
        Verdict::NotTestable,
    ]
    .into_iter()
    .map(|v| (v, report.claims.iter().filter(|c| c.verdict == v).count()))
    .filter(|(_, n)| *n > 0)
    .collect()
}

/// The run's settings as (name, value) rows, for the page and the Markdown alike.
pub(crate) fn run_rows(r: &ReproReport) -> [(&'static str, String); 7] {
    let s = &r.settings;
    let threads = if s.threads == 0 {
        "one per core".to_string()
    } else {
        s.threads.to_string()
    };
    [
        ("Papers", s.paper.name().to_string()),
        ("Seeds per condition", r.seeds.to_string()),
        (
            "Run length",
            format!(
                "{}{}",
                format::duration(r.duration_s),
                if s.quick { " (quick study)" } else { "" }
            ),
        ),
        ("Simulation runs", r.runs.to_string()),
        ("Wall-clock time", format::duration(r.wall_s)),
        ("Worker threads", threads),
        (
            "Recordings fit budget",
            format!("{} evaluations", s.fit_budget()),
        ),
    ]
}

/// The thresholds the verdicts were computed with, as `(name, value)`, from their serde form
/// (so a threshold added to the study appears without a change here).
fn thresholds(report: &ReproReport) -> Vec<(String, String)> {
    match serde_json::to_value(report.settings.thresholds) {
        Ok(serde_json::Value::Object(map)) => map
            .into_iter()
            .map(|(k, v)| (k, format::value(&v)))
            .collect(),
        _ => Vec::new(),
    }
}

/// A threshold's meaning in a few words (the full documentation is
/// `posture_study::reproduce::Thresholds`); empty for one not known here.
fn describe_threshold(name: &str) -> &'static str {
    match name {
        "magnitude_factor" => "a tabulated magnitude holds when ours lies within this factor of the paper's",
        "exceed_ratio" => "\"A exceeds B\" holds when the interval of A / B lies above this",
        "stand_fraction" => "a condition stands when the interval of the fraction of seeds that stood lies above this",
        "two_region_fraction" => "the SDF has two regions when the interval of the fraction of seeds whose fit has a critical point with a steeper short-term slope lies above this",
        "sdf_match_factor" => "a simulated SDF matches a recorded one when the RMS of ln(sim / rec) over the lags lies below ln of this",
        "strategy_growth" => "a strategy changes with size when the hip / ankle peak ratio grows by this factor from the smallest to the largest perturbation that stands",
        "realdata_factor" => "a default-scenario metric matches the recordings within this factor",
        "pole_rel_tol" => "a pole matches the paper's within this relative distance",
        "pole_move_tol" => "a pole does not move when it moves by less than this relative distance",
        "lead_min_s" => "the command leads the torque by at least this lag, s",
        _ => "",
    }
}
