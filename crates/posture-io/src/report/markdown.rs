//! `report.md`: the page's content in Markdown (GitHub's dialect: pipe tables, `<details>`),
//! every text escaped so that it reads as text, the figures as images `figures/NAME.svg`.

use posture_study::reproduce::{Estimate, ReproReport, Verdict};

use super::content::{self, Cell, Heading, Para, Renderer, Table, Top, INTERRUPTED, LEAD};
use super::format::{self as f, md, md_code};
use super::FIGURES_DIR;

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

/// A cell as Markdown.
fn cell(c: &Cell<'_>) -> String {
    match c {
        Cell::Text(s) => md(s),
        Cell::Number(s) => md(s),
        Cell::Code(s) | Cell::ClaimLink(s) => md_code(s),
        Cell::Verdict(v) => verdict(*v),
        Cell::Estimate(e) => est(*e),
        Cell::Outcome(o) => md(&f::outcome_name(*o).replace('_', " ")),
    }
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
    let mut doc = Doc {
        h: String::with_capacity(32 * 1024),
    };
    content::walk(r, &mut doc);
    doc.h
}

/// The Markdown being written.
struct Doc {
    h: String,
}

impl Renderer for Doc {
    fn top(&mut self, top: &Top<'_>) {
        let (h, r) = (&mut self.h, top.report);
        h.push_str(&format!("# Reproduction report: {}\n\n", md(top.papers)));
        h.push_str(&format!(
            "{LEAD} {} claims, {} simulation runs, {}.\n\n",
            r.claims.len(),
            r.runs,
            md(&f::duration(r.wall_s))
        ));
        if r.interrupted {
            h.push_str(&format!("> **Interrupted:** {INTERRUPTED}\n\n"));
        }
        let tally: Vec<String> = top
            .tally
            .iter()
            .map(|&(v, n)| format!("{} {n}", verdict(v)))
            .collect();
        if !tally.is_empty() {
            h.push_str(&tally.join(" · "));
            h.push_str("\n\n");
        }
    }

    fn section(&mut self, _id: &str, title: &str) {
        self.h.push_str(&format!("## {title}\n\n"));
    }

    fn end_section(&mut self) {}

    fn heading(&mut self, heading: Heading<'_>) {
        let text = match heading {
            Heading::Thresholds => "### Verdict thresholds\n\n".to_string(),
            Heading::Claim(c) => format!("### {} — {}\n\n", md_code(&c.id), verdict(c.verdict)),
            Heading::Conditions => "#### Conditions\n\n".to_string(),
            Heading::Condition(k) => format!("##### {} — {}\n\n", md(&k.label), verdict(k.verdict)),
        };
        self.h.push_str(&text);
    }

    fn paragraph(&mut self, p: Para<'_>) {
        let text = match p {
            Para::Explanation(s) => format!("{}\n\n", md(s)),
            Para::Statement(s) => format!("> {}\n\n", md(s)),
            Para::Why(s) => format!("**Why:** {}\n\n", md(s)),
            Para::NoChecks => "No checks.\n\n".to_string(),
        };
        self.h.push_str(&text);
    }

    fn table(&mut self, _kind: Table, names: &[&str], rows: &[Vec<Cell<'_>>]) {
        header(&mut self.h, names);
        for r in rows {
            row(&mut self.h, &r.iter().map(cell).collect::<Vec<_>>());
        }
        self.h.push('\n');
    }

    fn facts(&mut self, rows: &[(&str, Cell<'_>)]) {
        for (name, value) in rows {
            self.h.push_str(&format!("- {name}: {}\n", cell(value)));
        }
        self.h.push('\n');
    }

    fn checks(&mut self, n: usize) {
        self.h.push_str(&format!(
            "<details>\n<summary>Every check ({n})</summary>\n\n"
        ));
    }

    fn end_checks(&mut self) {
        self.h.push_str("</details>\n\n");
    }

    fn figure(&mut self, name: &str, title: &str) {
        if !super::figure::is_stem(name) {
            // Not drawable under that name (write_report refuses it); named, not linked.
            self.h.push_str(&format!("(figure {})\n\n", md_code(name)));
            return;
        }
        self.h
            .push_str(&format!("![{}]({FIGURES_DIR}/{name}.svg)\n\n", md(title)));
    }

    fn end_claim(&mut self) {}

    fn footer(&mut self) {
        self.h.push_str(&format!(
            "---\n\nWritten by posture-io {} from the study's results; the same numbers are in `results.json`, the figures in `{FIGURES_DIR}/`.\n",
            env!("CARGO_PKG_VERSION")
        ));
    }
}
