//! `report.html`: one self-contained page (inline SVG and a `<style>` block; no scripts, no
//! external files, fonts or links), written as well-formed XML (XHTML syntax, every element
//! closed, text and attributes escaped) so that it can be parsed as XML as well as HTML.
//! Its one DTD construct is the HTML5 doctype `<!DOCTYPE html>`: XML parsers that refuse DTDs
//! by default need it allowed (`roxmltree`: `ParsingOptions { allow_dtd: true, .. }`;
//! Python's `xml.etree` accepts it as it is). Character references are numeric (`&#160;`),
//! never HTML's named entities, which XML does not know.

use posture_sim::reproduce::{Check, Claim, ConditionResult, Estimate, ReproReport, Verdict};

use super::format::{self as f, html as esc};
use super::{describe_threshold, papers_title, verdict_counts, RenderedFigure};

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
    let mut h =
        String::with_capacity(64 * 1024 + figures.iter().map(|f| f.svg.len()).sum::<usize>());
    let title = format!("Reproduction report: {}", papers_title(report));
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
        "<p class=\"lead\">Every claim of the papers, our number with its 95% interval over seeds, and a verdict computed from the numbers. {} claims, {} simulation runs, {}.</p>\n",
        report.claims.len(),
        report.runs,
        esc(&f::duration(report.wall_s))
    ));
    if report.interrupted {
        h.push_str("<p class=\"banner\"><strong>Interrupted:</strong> the study was stopped before it finished; claims that were not evaluated are missing from this report.</p>\n");
    }
    h.push_str("<p class=\"tally\">");
    for (v, n) in verdict_counts(report) {
        h.push_str(&format!("{} {n} &#160; ", badge(v)));
    }
    h.push_str("</p>\n</header>\n");

    run_info(&mut h, report);

    if !report.explanation.is_empty() {
        h.push_str("<section id=\"explanation\">\n<h2>What decides most verdicts</h2>\n");
        for para in &report.explanation {
            h.push_str(&format!("<p class=\"explanation\">{}</p>\n", esc(para)));
        }
        h.push_str("</section>\n");
    }

    summary(&mut h, report);

    h.push_str("<section id=\"claims\">\n<h2>Claims</h2>\n");
    for claim in &report.claims {
        claim_section(&mut h, claim, figures);
    }
    h.push_str("</section>\n");

    let unreferenced: Vec<&RenderedFigure> = figures
        .iter()
        .filter(|fig| !report.claims.iter().any(|c| c.figures.contains(&fig.name)))
        .collect();
    if !unreferenced.is_empty() {
        h.push_str("<section id=\"other-figures\">\n<h2>Other figures</h2>\n");
        for fig in unreferenced {
            figure(&mut h, fig);
        }
        h.push_str("</section>\n");
    }

    h.push_str(&format!(
        "<footer>Written by posture-io {} from the study's results; the same numbers are in <code>results.json</code>, the figures in <code>figures/</code>.</footer>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION")
    ));
    h
}

fn run_info(h: &mut String, r: &ReproReport) {
    h.push_str("<section id=\"run\">\n<h2>Run</h2>\n<table class=\"kv\">\n<tbody>\n");
    let rows = super::run_rows(r);
    for (k, v) in rows {
        h.push_str(&format!(
            "<tr><th>{}</th><td>{}</td></tr>\n",
            esc(k),
            esc(&v)
        ));
    }
    h.push_str("</tbody>\n</table>\n<h4>Verdict thresholds</h4>\n<table>\n<thead><tr><th>Threshold</th><th>Value</th><th>Meaning</th></tr></thead>\n<tbody>\n");
    for (name, value) in super::thresholds(r) {
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td></tr>\n",
            esc(&name),
            esc(&value),
            esc(describe_threshold(&name))
        ));
    }
    h.push_str("</tbody>\n</table>\n</section>\n");
}

fn summary(h: &mut String, r: &ReproReport) {
    h.push_str("<section id=\"summary\">\n<h2>Summary</h2>\n<div class=\"scroll\">\n<table>\n<thead><tr><th>Claim</th><th>Paper</th><th>Verdict</th><th>Paper's value</th><th>Ours</th><th>Why</th></tr></thead>\n<tbody>\n");
    for c in &r.claims {
        h.push_str(&format!(
            "<tr><td><a href=\"#{}\"><code>{}</code></a></td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
            esc(&anchor(&c.id)),
            esc(&c.id),
            esc(&c.paper),
            badge(c.verdict),
            esc(&f::truncate(&f::value(&c.paper_value), 80)),
            est(c.ours.as_ref()),
            esc(&f::truncate(&c.why, f::SUMMARY_CHARS)),
        ));
    }
    h.push_str("</tbody>\n</table>\n</div>\n</section>\n");
}

fn claim_section(h: &mut String, c: &Claim, figures: &[RenderedFigure]) {
    h.push_str(&format!(
        "<section class=\"claim\" id=\"{}\">\n<h3><code>{}</code> {}</h3>\n",
        esc(&anchor(&c.id)),
        esc(&c.id),
        badge(c.verdict)
    ));
    h.push_str(&format!(
        "<p class=\"statement\">{}</p>\n",
        esc(&c.statement)
    ));
    h.push_str("<table class=\"kv\">\n<tbody>\n");
    h.push_str(&format!(
        "<tr><th>Paper</th><td>{}</td></tr>\n",
        esc(&c.paper)
    ));
    h.push_str(&format!(
        "<tr><th>Paper's value</th><td>{}</td></tr>\n",
        esc(&f::value(&c.paper_value))
    ));
    h.push_str(&format!(
        "<tr><th>Ours (first condition)</th><td class=\"num\">{}</td></tr>\n",
        est(c.ours.as_ref())
    ));
    h.push_str("</tbody>\n</table>\n");
    h.push_str(&format!(
        "<p class=\"why\"><strong>Why:</strong> {}</p>\n",
        esc(&c.why)
    ));
    if !c.conditions.is_empty() {
        h.push_str("<h4>Conditions</h4>\n<div class=\"scroll\">\n<table>\n<thead><tr><th>Condition</th><th>Body</th><th>Delay reading</th><th>Verdict</th><th>Ours</th><th>Why</th></tr></thead>\n<tbody>\n");
        for k in &c.conditions {
            h.push_str(&format!(
                "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
                esc(&k.label),
                esc(&k.body),
                esc(f::reading_words(k.delay_reading)),
                badge(k.verdict),
                est(k.ours.as_ref()),
                esc(&k.why)
            ));
        }
        h.push_str("</tbody>\n</table>\n</div>\n");
        let n: usize = c.conditions.iter().map(|k| k.checks.len()).sum();
        h.push_str(&format!(
            "<details>\n<summary>Every check ({n})</summary>\n"
        ));
        for k in &c.conditions {
            checks_table(h, k);
        }
        h.push_str("</details>\n");
    }
    for name in &c.figures {
        if let Some(fig) = figures.iter().find(|fig| &fig.name == name) {
            figure(h, fig);
        }
    }
    h.push_str("</section>\n");
}

fn checks_table(h: &mut String, k: &ConditionResult) {
    h.push_str(&format!(
        "<h5>{} {}</h5>\n",
        esc(&k.label),
        badge(k.verdict)
    ));
    if k.checks.is_empty() {
        h.push_str("<p>No checks.</p>\n");
        return;
    }
    h.push_str("<div class=\"scroll\">\n<table>\n<thead><tr><th>Check</th><th>Paper</th><th>Ours</th><th>Rule</th><th>Outcome</th><th>Note</th></tr></thead>\n<tbody>\n");
    for ch in &k.checks {
        check_row(h, ch);
    }
    h.push_str("</tbody>\n</table>\n</div>\n");
}

fn check_row(h: &mut String, ch: &Check) {
    let o = f::outcome_name(ch.outcome);
    h.push_str(&format!(
        "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"o-{o}\">{}</td><td>{}</td></tr>\n",
        esc(&ch.label),
        esc(&f::opt_num(ch.paper_value)),
        est(ch.ours.as_ref()),
        esc(&ch.rule),
        esc(&o.replace('_', " ")),
        esc(&ch.note)
    ));
}

fn figure(h: &mut String, fig: &RenderedFigure) {
    h.push_str(&format!(
        "<figure id=\"fig-{}\">\n{}</figure>\n",
        esc(&fig.name),
        fig.svg
    ));
}
