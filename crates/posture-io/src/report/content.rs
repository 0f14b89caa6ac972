//! What the report shows and in which order, once for both renderers: [`walk`] goes through a
//! [`ReproReport`] and hands each part (headings, paragraphs, tables of [`Cell`]s, figures) to
//! a [`Renderer`], which only formats it (`report.html` in [`super::html`], `report.md` in
//! [`super::markdown`]).

use std::borrow::Cow;

use posture_study::reproduce::{Claim, ConditionResult, Estimate, Outcome, ReproReport, Verdict};

use super::format as f;
use super::{describe_threshold, papers_title, run_rows, thresholds, verdict_counts};

/// The lead sentence's fixed part (the counts follow it).
pub(super) const LEAD: &str = "Every claim of the papers, our number with its 95% interval over seeds, and a verdict computed from the numbers.";

/// What the banner of an interrupted study says (after its bold "Interrupted:").
pub(super) const INTERRUPTED: &str = "the study was stopped before it finished; claims that were not evaluated are missing from this report.";

/// One cell of a table (or a value of a claim's facts): what it shows, for the renderer to
/// escape and mark up.
pub(super) enum Cell<'a> {
    /// Plain text.
    Text(Cow<'a, str>),
    /// An identifier, set as code.
    Code(&'a str),
    /// A claim's identifier, linked to its section where the format has links.
    ClaimLink(&'a str),
    /// A verdict.
    Verdict(Verdict),
    /// An estimate (a number with its interval).
    Estimate(Option<&'a Estimate>),
    /// A number, as text.
    Number(String),
    /// A check's outcome.
    Outcome(Outcome),
}

/// The tables of the report, so a renderer can frame each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Table {
    /// The run's settings: (name, value) rows.
    Settings,
    /// The verdict thresholds.
    Thresholds,
    /// One row per claim.
    Summary,
    /// A claim's conditions.
    Conditions,
    /// A condition's checks.
    Checks,
}

/// The headings below the sections.
pub(super) enum Heading<'a> {
    /// "Verdict thresholds", in the run's section.
    Thresholds,
    /// A claim's heading (it opens the claim).
    Claim(&'a Claim),
    /// "Conditions", in a claim.
    Conditions,
    /// A condition, above its checks.
    Condition(&'a ConditionResult),
}

/// The paragraphs of the report.
pub(super) enum Para<'a> {
    /// One paragraph of what decides most verdicts.
    Explanation(&'a str),
    /// A claim's statement.
    Statement(&'a str),
    /// Why a claim has its verdict.
    Why(&'a str),
    /// A condition without checks.
    NoChecks,
}

/// The page's top: its title, the lead's counts, the banner and the tally of verdicts.
pub(super) struct Top<'a> {
    /// The papers, in words.
    pub(super) papers: &'static str,
    /// The report.
    pub(super) report: &'a ReproReport,
    /// How many claims have each verdict.
    pub(super) tally: Vec<(Verdict, usize)>,
}

/// A format of the report: each method writes one part, as [`walk`] hands them over.
pub(super) trait Renderer {
    /// The page's top.
    fn top(&mut self, top: &Top<'_>);
    /// Opens a section `id` titled `title`.
    fn section(&mut self, id: &str, title: &str);
    /// Closes the section last opened.
    fn end_section(&mut self);
    /// A heading below the sections.
    fn heading(&mut self, h: Heading<'_>);
    /// A paragraph.
    fn paragraph(&mut self, p: Para<'_>);
    /// A table of `kind`, with column names `header` and one row of cells per entry.
    fn table(&mut self, kind: Table, header: &[&str], rows: &[Vec<Cell<'_>>]);
    /// A claim's facts: (name, value).
    fn facts(&mut self, rows: &[(&str, Cell<'_>)]);
    /// Opens the block of a claim's `n` checks.
    fn checks(&mut self, n: usize);
    /// Closes the block of checks.
    fn end_checks(&mut self);
    /// The figure `name`, titled `title`.
    fn figure(&mut self, name: &str, title: &str);
    /// Ends a claim.
    fn end_claim(&mut self);
    /// The page's foot.
    fn footer(&mut self);
}

/// Hand the whole report to `out`, part by part, in the order of the page.
pub(super) fn walk(r: &ReproReport, out: &mut impl Renderer) {
    out.top(&Top {
        papers: papers_title(r),
        report: r,
        tally: verdict_counts(r),
    });
    run(r, out);
    if !r.explanation.is_empty() {
        out.section("explanation", "What decides most verdicts");
        for para in &r.explanation {
            out.paragraph(Para::Explanation(para));
        }
        out.end_section();
    }
    summary(r, out);
    out.section("claims", "Claims");
    for c in &r.claims {
        claim(r, c, out);
    }
    out.end_section();
    let unreferenced: Vec<_> = r
        .figures
        .iter()
        .filter(|fig| !r.claims.iter().any(|c| c.figures.contains(&fig.name)))
        .collect();
    if !unreferenced.is_empty() {
        out.section("other-figures", "Other figures");
        for fig in unreferenced {
            out.figure(&fig.name, &fig.title);
        }
        out.end_section();
    }
    out.footer();
}

/// The run's settings and the verdict thresholds.
fn run(r: &ReproReport, out: &mut impl Renderer) {
    out.section("run", "Run");
    let settings = run_rows(r);
    let rows: Vec<Vec<Cell<'_>>> = settings
        .iter()
        .map(|(k, v)| vec![Cell::Text((*k).into()), Cell::Text(v.into())])
        .collect();
    out.table(Table::Settings, &["Setting", "Value"], &rows);
    out.heading(Heading::Thresholds);
    let thresholds = thresholds(r);
    let rows: Vec<Vec<Cell<'_>>> = thresholds
        .iter()
        .map(|(name, value)| {
            vec![
                Cell::Code(name),
                Cell::Number(value.clone()),
                Cell::Text(describe_threshold(name).into()),
            ]
        })
        .collect();
    out.table(Table::Thresholds, &["Threshold", "Value", "Meaning"], &rows);
    out.end_section();
}

/// The summary table: one row per claim.
fn summary(r: &ReproReport, out: &mut impl Renderer) {
    out.section("summary", "Summary");
    let rows: Vec<Vec<Cell<'_>>> = r
        .claims
        .iter()
        .map(|c| {
            vec![
                Cell::ClaimLink(&c.id),
                Cell::Text(c.paper.as_str().into()),
                Cell::Verdict(c.verdict),
                Cell::Text(f::truncate(&f::value(&c.paper_value), 80).into()),
                Cell::Estimate(c.ours.as_ref()),
                Cell::Text(f::truncate(&c.why, f::SUMMARY_CHARS).into()),
            ]
        })
        .collect();
    out.table(
        Table::Summary,
        &["Claim", "Paper", "Verdict", "Paper's value", "Ours", "Why"],
        &rows,
    );
    out.end_section();
}

/// One claim: its heading, statement, facts and reason, its conditions with every check, and
/// its figures.
fn claim(r: &ReproReport, c: &Claim, out: &mut impl Renderer) {
    out.heading(Heading::Claim(c));
    out.paragraph(Para::Statement(&c.statement));
    out.facts(&[
        ("Paper", Cell::Text(c.paper.as_str().into())),
        ("Paper's value", Cell::Text(f::value(&c.paper_value).into())),
        ("Ours (first condition)", Cell::Estimate(c.ours.as_ref())),
    ]);
    out.paragraph(Para::Why(&c.why));
    if !c.conditions.is_empty() {
        out.heading(Heading::Conditions);
        let rows: Vec<Vec<Cell<'_>>> = c
            .conditions
            .iter()
            .map(|k| {
                vec![
                    Cell::Text(k.label.as_str().into()),
                    Cell::Code(&k.body),
                    Cell::Text(f::reading_words(k.delay_reading).into()),
                    Cell::Verdict(k.verdict),
                    Cell::Estimate(k.ours.as_ref()),
                    Cell::Text(k.why.as_str().into()),
                ]
            })
            .collect();
        out.table(
            Table::Conditions,
            &[
                "Condition",
                "Body",
                "Delay reading",
                "Verdict",
                "Ours",
                "Why",
            ],
            &rows,
        );
        out.checks(c.conditions.iter().map(|k| k.checks.len()).sum());
        for k in &c.conditions {
            checks(k, out);
        }
        out.end_checks();
    }
    for name in &c.figures {
        let title = r
            .figures
            .iter()
            .find(|fig| &fig.name == name)
            .map_or(name.as_str(), |fig| fig.title.as_str());
        out.figure(name, title);
    }
    out.end_claim();
}

/// A condition's heading and its checks.
fn checks(k: &ConditionResult, out: &mut impl Renderer) {
    out.heading(Heading::Condition(k));
    if k.checks.is_empty() {
        out.paragraph(Para::NoChecks);
        return;
    }
    let rows: Vec<Vec<Cell<'_>>> = k
        .checks
        .iter()
        .map(|ch| {
            vec![
                Cell::Text(ch.label.as_str().into()),
                Cell::Number(f::opt_num(ch.paper_value)),
                Cell::Estimate(ch.ours.as_ref()),
                Cell::Text(ch.rule.as_str().into()),
                Cell::Outcome(ch.outcome),
                Cell::Text(ch.note.as_str().into()),
            ]
        })
        .collect();
    out.table(
        Table::Checks,
        &["Check", "Paper", "Ours", "Rule", "Outcome", "Note"],
        &rows,
    );
}
