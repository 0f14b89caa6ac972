//! `report.md`: the page's content in Markdown (GitHub's dialect: pipe tables, `<details>`),
//! every text escaped so that it reads as text, the figures as images `figures/NAME.svg`.

use posture_sim::reproduce::{Claim, Estimate, ReproReport, Verdict};

use super::format::{self as f, md, md_code};
use super::{describe_threshold, papers_title, verdict_counts, FIGURES_DIR};

fn verdict(v: Verdict) -> String {
    let mark = match v {
        Verdict::Reproduced => "✅",
        Verdict::Partly => "🟡",
        Verdict::NotReproduced => "❌",
        Verdict::NotTestable => "⚪",
    };
    format!("{mark} **{}**", f::verdict_words(v))
}

/// An estimate as Markdown: its text is digits, `[`, `]`, `,`, `=`, `(exact)` and `—`, which
/// Markdown leaves alone (no link without a `(` or a definition), so it is not escaped.
fn est(e: Option<&Estimate>) -> String {
    f::estimate(e)
}

/// One table row of already escaped cells.
fn row(h: &mut String, cells: &[String]) {
    h.push_str("| ");
    h.push_str(&cells.join(" | "));
    h.push_str(" |\n");
}

fn header(h: &mut String, names: &[&str]) {
    row(h, &names.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    row(
        h,
        &names.iter().map(|_| "---".to_string()).collect::<Vec<_>>(),
    );
}

pub(super) fn page(r: &ReproReport) -> String {
    let mut h = String::with_capacity(32 * 1024);
    h.push_str(&format!(
        "# Reproduction report: {}\n\n",
        md(papers_title(r))
    ));
    h.push_str(&format!(
        "Every claim of the papers, our number with its 95% interval over seeds, and a verdict computed from the numbers. {} claims, {} simulation runs, {}.\n\n",
        r.claims.len(),
        r.runs,
        md(&f::duration(r.wall_s))
    ));
    if r.interrupted {
        h.push_str("> **Interrupted:** the study was stopped before it finished; claims that were not evaluated are missing from this report.\n\n");
    }
    let tally: Vec<String> = verdict_counts(r)
        .into_iter()
        .map(|(v, n)| format!("{} {n}", verdict(v)))
        .collect();
    if !tally.is_empty() {
        h.push_str(&tally.join(" · "));
        h.push_str("\n\n");
    }

    h.push_str("## Run\n\n");
    header(&mut h, &["Setting", "Value"]);
    for (k, v) in super::run_rows(r) {
        row(&mut h, &[md(k), md(&v)]);
    }
    h.push_str("\n### Verdict thresholds\n\n");
    header(&mut h, &["Threshold", "Value", "Meaning"]);
    for (name, value) in super::thresholds(r) {
        row(
            &mut h,
            &[md_code(&name), md(&value), md(describe_threshold(&name))],
        );
    }
    h.push('\n');

    if !r.explanation.is_empty() {
        h.push_str("## What decides most verdicts\n\n");
        for para in &r.explanation {
            h.push_str(&md(para));
            h.push_str("\n\n");
        }
    }

    h.push_str("## Summary\n\n");
    header(
        &mut h,
        &["Claim", "Paper", "Verdict", "Paper's value", "Ours", "Why"],
    );
    for c in &r.claims {
        row(
            &mut h,
            &[
                md_code(&c.id),
                md(&c.paper),
                verdict(c.verdict),
                md(&f::truncate(&f::value(&c.paper_value), 80)),
                est(c.ours.as_ref()),
                md(&f::truncate(&c.why, f::SUMMARY_CHARS)),
            ],
        );
    }
    h.push('\n');

    h.push_str("## Claims\n\n");
    for c in &r.claims {
        claim(&mut h, c, r);
    }
    let unreferenced: Vec<_> = r
        .figures
        .iter()
        .filter(|fig| !r.claims.iter().any(|c| c.figures.contains(&fig.name)))
        .collect();
    if !unreferenced.is_empty() {
        h.push_str("## Other figures\n\n");
        for fig in unreferenced {
            image(&mut h, &fig.name, &fig.title);
        }
    }
    h.push_str(&format!(
        "---\n\nWritten by posture-io {} from the study's results; the same numbers are in `results.json`, the figures in `{FIGURES_DIR}/`.\n",
        env!("CARGO_PKG_VERSION")
    ));
    h
}

fn image(h: &mut String, name: &str, title: &str) {
    if !super::figure::is_stem(name) {
        // Not drawable under that name (write_report refuses it); named, not linked.
        h.push_str(&format!("(figure {})\n\n", md_code(name)));
        return;
    }
    h.push_str(&format!("![{}]({FIGURES_DIR}/{name}.svg)\n\n", md(title)));
}

fn claim(h: &mut String, c: &Claim, r: &ReproReport) {
    h.push_str(&format!(
        "### {} — {}\n\n",
        md_code(&c.id),
        verdict(c.verdict)
    ));
    h.push_str(&format!("> {}\n\n", md(&c.statement)));
    h.push_str(&format!("- Paper: {}\n", md(&c.paper)));
    h.push_str(&format!(
        "- Paper's value: {}\n",
        md(&f::value(&c.paper_value))
    ));
    h.push_str(&format!(
        "- Ours (first condition): {}\n\n",
        est(c.ours.as_ref())
    ));
    h.push_str(&format!("**Why:** {}\n\n", md(&c.why)));
    if !c.conditions.is_empty() {
        h.push_str("#### Conditions\n\n");
        header(
            h,
            &[
                "Condition",
                "Body",
                "Delay reading",
                "Verdict",
                "Ours",
                "Why",
            ],
        );
        for k in &c.conditions {
            row(
                h,
                &[
                    md(&k.label),
                    md_code(&k.body),
                    md(f::reading_words(k.delay_reading)),
                    verdict(k.verdict),
                    est(k.ours.as_ref()),
                    md(&k.why),
                ],
            );
        }
        let n: usize = c.conditions.iter().map(|k| k.checks.len()).sum();
        h.push_str(&format!(
            "\n<details>\n<summary>Every check ({n})</summary>\n\n"
        ));
        for k in &c.conditions {
            h.push_str(&format!(
                "##### {} — {}\n\n",
                md(&k.label),
                verdict(k.verdict)
            ));
            if k.checks.is_empty() {
                h.push_str("No checks.\n\n");
                continue;
            }
            header(h, &["Check", "Paper", "Ours", "Rule", "Outcome", "Note"]);
            for ch in &k.checks {
                row(
                    h,
                    &[
                        md(&ch.label),
                        md(&f::opt_num(ch.paper_value)),
                        est(ch.ours.as_ref()),
                        md(&ch.rule),
                        md(&f::outcome_name(ch.outcome).replace('_', " ")),
                        md(&ch.note),
                    ],
                );
            }
            h.push('\n');
        }
        h.push_str("</details>\n\n");
    }
    for name in &c.figures {
        let title = r
            .figures
            .iter()
            .find(|fig| &fig.name == name)
            .map_or(name.as_str(), |fig| fig.title.as_str());
        image(h, name, title);
    }
}
