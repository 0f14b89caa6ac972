//! `report.html`: one self-contained page (inline SVG and a `<style>` block; no scripts, no
//! external files, fonts or links), written as well-formed XML (XHTML syntax, every element
//! closed, text and attributes escaped) so that it can be parsed as XML as well as HTML.
//! Its one DTD construct is the HTML5 doctype `<!DOCTYPE html>`: XML parsers that refuse DTDs
//! by default need it allowed (`roxmltree`: `ParsingOptions { allow_dtd: true, .. }`;
//! Python's `xml.etree` accepts it as it is). Character references are numeric (`&#160;`),
//! never HTML's named entities, which XML does not know.

use posture_study::reproduce::{Estimate, ReproReport, Verdict};

use super::content::{self, Cell, Heading, Para, Renderer, Table, Top, INTERRUPTED, LEAD};
use super::format::{self as f, html as esc};
use super::RenderedFigure;

/// The page's style sheet (no `<` or `&`, so it is valid XML text as it is).
const STYLE: &str = r#"
:root { --fg: #1f2328; --muted: #59636e; --line: #d1d9e0; --head: #f3f5f7; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
  color: var(--fg); line-height: 1.5; max-width: 1180px; margin: 2em auto; padding: 0 1.5em; }
h1 { font-size: 1.8em; margin: 0 0 .2em 0; }
h2 { font-size: 1.4em; border-bottom: 2px solid var(--line); padding-bottom: .25em; margin-top: 2.2em; }
h3 { font-size: 1.15em; margin: 0 0 .5em 0; }
h4 { font-size: 1em; margin: 1.2em 0 .3em 0; }
h5 { font-size: .95em; margin: 1em 0 .3em 0; }
p.lead { color: var(--muted); margin-top: 0; }
code { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; font-size: .92em; }
table { border-collapse: collapse; margin: .5em 0 1em 0; font-size: .9em; }
th, td { border: 1px solid var(--line); padding: .3em .6em; text-align: left; vertical-align: top; }
thead th { background: var(--head); position: sticky; top: 0; }
tbody tr:nth-child(even) { background: #f9fafb; }
td.num { white-space: nowrap; font-variant-numeric: tabular-nums; }
.ci, .n { color: var(--muted); }
.scroll { overflow-x: auto; }
table.kv th { background: var(--head); font-weight: 600; width: 13em; }
.badge { display: inline-block; padding: .05em .6em; border-radius: 1em; font-size: .85em;
  font-weight: 600; color: #fff; white-space: nowrap; vertical-align: middle; }
.v-reproduced { background: #1a7f37; }
.v-partly { background: #b35900; }
.v-not_reproduced { background: #cf222e; }
.v-not_testable { background: #6e7781; }
.o-pass { color: #1a7f37; font-weight: 600; }
.o-fail { color: #cf222e; font-weight: 600; }
.o-inconclusive { color: #b35900; font-weight: 600; }
.o-not_testable { color: #6e7781; }
.tally .badge { margin-right: .4em; }
section.claim { border: 1px solid var(--line); border-radius: 8px; padding: 1em 1.3em; margin: 1.5em 0; }
p.statement { background: #f6f8fa; border-left: 4px solid #8c959f; padding: .5em .9em; margin: .5em 0; }
p.why { margin: .5em 0; }
p.explanation { max-width: 54em; }
details { margin: .6em 0; }
summary { cursor: pointer; font-weight: 600; }
figure { margin: 1em 0; }
figure svg { display: block; max-width: 100%; height: auto; border: 1px solid #eaeef2; }
.banner { background: #fff8c5; border: 1px solid #d4a72c; border-radius: 6px; padding: .6em 1em; }
footer { color: var(--muted); font-size: .85em; margin-top: 3em; border-top: 1px solid var(--line); padding-top: .6em; }
"#;

/// The start and the end of a table of names beside values.
const KV_OPEN: &str = "<table class=\"kv\">\n<tbody>\n";
const KV_CLOSE: &str = "</tbody>\n</table>\n";

fn badge(v: Verdict) -> String {
    format!(
        r#"<span class="badge v-{}">{}</span>"#,
        v.name(),
        esc(&f::verdict_words(v))
    )
}

fn est(e: Option<&Estimate>) -> String {
    match e {
        Some(e) if e.n > 0 && !(e.n <= 1 && e.ci95_low == e.ci95_high) => format!(
            r#"{} <span class="ci">[{}, {}]</span> <span class="n">n = {}</span>"#,
            esc(&f::num(e.mean)),
            esc(&f::num(e.ci95_low)),
            esc(&f::num(e.ci95_high)),
            e.n
        ),
        other => esc(&f::estimate(other)),
    }
}

fn anchor(id: &str) -> String {
    let safe: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '-'
            }
        })
        .collect();
    format!("claim-{safe}")
}

/// The page, with the figures already drawn (`figures`, by name).
pub(super) fn page(report: &ReproReport, figures: &[RenderedFigure]) -> String {
    let mut page = Page {
        h: String::with_capacity(64 * 1024 + figures.iter().map(|f| f.svg.len()).sum::<usize>()),
        figures,
    };
    content::walk(report, &mut page);
    page.h
}

/// The page being written, and the figures it draws inline.
struct Page<'a> {
    h: String,
    figures: &'a [RenderedFigure],
}

/// A cell's content as HTML.
fn inner(c: &Cell<'_>) -> String {
    match c {
        Cell::Text(s) => esc(s),
        Cell::Number(s) => esc(s),
        Cell::Code(s) => format!("<code>{}</code>", esc(s)),
        Cell::ClaimLink(id) => format!(
            "<a href=\"#{}\"><code>{}</code></a>",
            esc(&anchor(id)),
            esc(id)
        ),
        Cell::Verdict(v) => badge(*v),
        Cell::Estimate(e) => est(*e),
        Cell::Outcome(o) => esc(&f::outcome_name(*o).replace('_', " ")),
    }
}

/// A cell as a table's `<td>` (numbers and estimates in the `num` class, outcomes in theirs).
fn td(c: &Cell<'_>) -> String {
    match c {
        Cell::Estimate(_) | Cell::Number(_) => format!("<td class=\"num\">{}</td>", inner(c)),
        Cell::Outcome(o) => format!("<td class=\"o-{}\">{}</td>", f::outcome_name(*o), inner(c)),
        _ => format!("<td>{}</td>", inner(c)),
    }
}

impl Page<'_> {
    /// A row of a `kv` table: the name `key` (HTML) and its value cells.
    fn kv_row(&mut self, key: &str, cells: &[Cell<'_>]) {
        self.h.push_str(&format!("<tr><th>{key}</th>"));
        for c in cells {
            self.h.push_str(&td(c));
        }
        self.h.push_str("</tr>\n");
    }
}

impl Renderer for Page<'_> {
    fn top(&mut self, top: &Top<'_>) {
        let (h, report) = (&mut self.h, top.report);
        let title = format!("Reproduction report: {}", top.papers);
        h.push_str("<!DOCTYPE html>\n");
        h.push_str(r#"<html xmlns="http://www.w3.org/1999/xhtml" lang="en">"#);
        h.push_str("\n<head>\n<meta charset=\"utf-8\"/>\n");
        h.push_str(r#"<meta name="viewport" content="width=device-width, initial-scale=1"/>"#);
        h.push_str(&format!(
            "\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
            esc(&title)
        ));
        h.push_str(&format!("<header>\n<h1>{}</h1>\n", esc(&title)));
        h.push_str(&format!(
            "<p class=\"lead\">{LEAD} {} claims, {} simulation runs, {}.</p>\n",
            report.claims.len(),
            report.runs,
            esc(&f::duration(report.wall_s))
        ));
        if report.interrupted {
            h.push_str(&format!(
                "<p class=\"banner\"><strong>Interrupted:</strong> {INTERRUPTED}</p>\n"
            ));
        }
        h.push_str("<p class=\"tally\">");
        for &(v, n) in &top.tally {
            h.push_str(&format!("{} {n} &#160; ", badge(v)));
        }
        h.push_str("</p>\n</header>\n");
    }

    fn section(&mut self, id: &str, title: &str) {
        self.h
            .push_str(&format!("<section id=\"{id}\">\n<h2>{title}</h2>\n"));
    }

    fn end_section(&mut self) {
        self.h.push_str("</section>\n");
    }

    fn heading(&mut self, heading: Heading<'_>) {
        let text = match heading {
            Heading::Thresholds => "<h4>Verdict thresholds</h4>\n".to_string(),
            Heading::Claim(c) => format!(
                "<section class=\"claim\" id=\"{}\">\n<h3><code>{}</code> {}</h3>\n",
                esc(&anchor(&c.id)),
                esc(&c.id),
                badge(c.verdict)
            ),
            Heading::Conditions => "<h4>Conditions</h4>\n".to_string(),
            Heading::Condition(k) => {
                format!("<h5>{} {}</h5>\n", esc(&k.label), badge(k.verdict))
            }
        };
        self.h.push_str(&text);
    }

    fn paragraph(&mut self, p: Para<'_>) {
        let text = match p {
            Para::Explanation(s) => format!("<p class=\"explanation\">{}</p>\n", esc(s)),
            Para::Statement(s) => format!("<p class=\"statement\">{}</p>\n", esc(s)),
            Para::Why(s) => format!("<p class=\"why\"><strong>Why:</strong> {}</p>\n", esc(s)),
            Para::NoChecks => "<p>No checks.</p>\n".to_string(),
        };
        self.h.push_str(&text);
    }

    fn table(&mut self, kind: Table, header: &[&str], rows: &[Vec<Cell<'_>>]) {
        if kind == Table::Settings {
            // Each name beside its value, without a header.
            self.h.push_str(KV_OPEN);
            for (key, cells) in rows.iter().filter_map(|r| r.split_first()) {
                self.kv_row(&inner(key), cells);
            }
            self.h.push_str(KV_CLOSE);
            return;
        }
        let scroll = kind != Table::Thresholds;
        let h = &mut self.h;
        if scroll {
            h.push_str("<div class=\"scroll\">\n");
        }
        h.push_str("<table>\n<thead><tr>");
        for name in header {
            h.push_str(&format!("<th>{name}</th>"));
        }
        h.push_str("</tr></thead>\n<tbody>\n");
        for row in rows {
            h.push_str("<tr>");
            for c in row {
                h.push_str(&td(c));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n");
        if scroll {
            h.push_str("</div>\n");
        }
    }

    fn facts(&mut self, rows: &[(&str, Cell<'_>)]) {
        self.h.push_str(KV_OPEN);
        for (key, value) in rows {
            self.kv_row(key, std::slice::from_ref(value));
        }
        self.h.push_str(KV_CLOSE);
    }

    fn checks(&mut self, n: usize) {
        self.h.push_str(&format!(
            "<details>\n<summary>Every check ({n})</summary>\n"
        ));
    }

    fn end_checks(&mut self) {
        self.h.push_str("</details>\n");
    }

    fn figure(&mut self, name: &str, _title: &str) {
        if let Some(fig) = self.figures.iter().find(|fig| fig.name == name) {
            self.h.push_str(&format!(
                "<figure id=\"fig-{}\">\n{}</figure>\n",
                esc(&fig.name),
                fig.svg
            ));
        }
    }

    fn end_claim(&mut self) {
        self.h.push_str("</section>\n");
    }

    fn footer(&mut self) {
        self.h.push_str(&format!(
            "<footer>Written by posture-io {} from the study's results; the same numbers are in <code>results.json</code>, the figures in <code>figures/</code>.</footer>\n</body>\n</html>\n",
            env!("CARGO_PKG_VERSION")
        ));
    }
}
