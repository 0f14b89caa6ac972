//! The reproduction report writer, on a report built here from a few hand-made claims (the
//! writer is tested, not the study): every file is written, `results.json` reads back and
//! follows `schemas/reproduce.schema.json`, the page parses as XML, embeds every figure as
//! inline SVG and references nothing outside itself, text is escaped, and a figure that
//! cannot be drawn writes nothing.

use std::path::{Path, PathBuf};

use posture_io::report::{figure::validate, HTML_FILE, JSON_FILE, MARKDOWN_FILE};
use posture_io::IoError;
use posture_io::{render_figure, render_html, render_markdown, results_json, write_report};
use posture_study::reproduce::{
    Check, Claim, ConditionResult, DelayReading, Estimate, Figure, Panel, RefLine, ReproReport,
    ReproSettings, Series, SeriesStyle, Thresholds,
};
use serde_json::{json, Value};

/// A statement with every character that must be escaped in HTML and Markdown.
const NASTY: &str = "ankle <&> hip \"quoted\" 'single' | pipe *star* _under_";

fn est(mean: f64, half: f64, n: usize) -> Estimate {
    Estimate {
        mean,
        ci95_low: mean - half,
        ci95_high: mean + half,
        n,
    }
}

/// `v` with every value multiplied by `k` (a series' band edges, a second series).
fn scaled(v: &[f64], k: f64) -> Vec<f64> {
    v.iter().map(|v| v * k).collect()
}

fn lines_figure() -> Figure {
    let lags: Vec<f64> = (0..40).map(|i| 0.01 * 1.15f64.powi(i)).collect();
    let sdf: Vec<f64> = lags.iter().map(|t| 2.0 * t.powf(0.8)).collect();
    let mut with_gaps = sdf.clone();
    with_gaps[5] = f64::NAN;
    with_gaps[6] = 0.0; // not drawable on a log axis
    with_gaps[7] = -1.0;
    Figure {
        name: "fig_lines".into(),
        title: "SDF <by> delay & noise".into(),
        caption: "Mean SDF over seeds with the seeds' 95% band, for two delays; the dashed \
                  line is the recorded subject's; the grey line marks the corner the paper \
                  reports. This caption is long on purpose, so that it has to be wrapped \
                  over more than one line under the grid of panels."
            .into(),
        columns: 2,
        panels: vec![
            Panel {
                title: "log-log, band, dashed, reference".into(),
                x_label: "lag (s)".into(),
                y_label: "MSD (mm²)".into(),
                x_log: true,
                y_log: true,
                series: vec![
                    Series {
                        label: "100 ms".into(),
                        x: lags.clone(),
                        y: with_gaps,
                        low: Some(scaled(&sdf, 0.7)),
                        high: Some(scaled(&sdf, 1.4)),
                        style: SeriesStyle::Line,
                        color: 0,
                        ..Default::default()
                    },
                    Series {
                        label: "recorded".into(),
                        x: lags.clone(),
                        y: scaled(&sdf, 3.0),
                        style: SeriesStyle::Dashed,
                        color: 2,
                        ..Default::default()
                    },
                ],
                hlines: vec![RefLine {
                    y: 1.0,
                    label: "paper's corner".into(),
                }],
                ..Default::default()
            },
            Panel {
                title: "categorical points with error bars".into(),
                x_label: "condition".into(),
                y_label: "ratio ours / paper".into(),
                series: vec![Series {
                    label: "ratio".into(),
                    x: vec![0.0, 1.0, 2.0, 3.0],
                    y: vec![0.8, 1.3, f64::NAN, 2.5],
                    low: Some(vec![0.6, 1.1, 0.4, 2.0]),
                    high: Some(vec![1.0, 1.5, 0.9, 3.1]),
                    style: SeriesStyle::Points,
                    color: 1,
                    ..Default::default()
                }],
                hlines: vec![RefLine {
                    y: 1.0,
                    label: "equal".into(),
                }],
                x_ticks: vec![
                    (0.0, "li2012 each way".into()),
                    (1.0, "li2012 whole loop".into()),
                    (2.0, "winter each way".into()),
                    (3.0, "winter whole loop".into()),
                ],
                ..Default::default()
            },
            Panel {
                title: "every seed fell".into(),
                x_label: "t (s)".into(),
                y_label: "COP (mm)".into(),
                series: vec![Series {
                    label: "nothing".into(),
                    x: vec![0.0, 1.0],
                    y: vec![f64::NAN, f64::NAN],
                    ..Default::default()
                }],
                note: "every seed fell before 1 s".into(),
                ..Default::default()
            },
        ],
    }
}

fn bar_figure(name: &str) -> Figure {
    Figure {
        name: name.into(),
        title: "Poles".into(),
        caption: "Open-loop poles, ours against the paper's.".into(),
        columns: 1,
        panels: vec![Panel {
            title: "real part".into(),
            x_label: "pole".into(),
            y_label: "Re (1/s)".into(),
            series: vec![
                Series {
                    label: "ours".into(),
                    x: vec![0.0, 1.0],
                    y: vec![16.2, -16.2],
                    style: SeriesStyle::Points,
                    color: 0,
                    ..Default::default()
                },
                Series {
                    label: "paper".into(),
                    x: vec![0.0, 1.0],
                    y: vec![16.0, -16.0],
                    style: SeriesStyle::Points,
                    color: 2,
                    ..Default::default()
                },
            ],
            x_ticks: vec![(0.0, "unstable".into()), (1.0, "stable".into())],
            ..Default::default()
        }],
    }
}

fn report() -> ReproReport {
    let t = Thresholds::default();
    let c1 = vec![
        ConditionResult::from_checks(
            "li2012",
            DelayReading::EachWay,
            "printed body, 100 ms each way",
            Some(est(1.2, 0.1, 10)),
            "",
            vec![
                Check::within_factor(
                    "RMS ankle, NQR",
                    Some(est(1.2, 0.1, 10)),
                    1.0,
                    t.magnitude_factor,
                ),
                Check::above("ankle / hip", Some(est(3.0, 0.5, 10)), t.exceed_ratio)
                    .with_paper(2.5),
            ],
        ),
        ConditionResult::from_checks(
            "winter",
            DelayReading::Loop,
            "realistic body, 100 ms whole loop",
            Some(est(10.0, 1.0, 10)),
            "the realistic body sways more",
            vec![Check::within_factor(
                "RMS ankle, NQR",
                Some(est(10.0, 1.0, 10)),
                1.0,
                t.magnitude_factor,
            )
            .with_note("2 of 10 seeds fell")],
        ),
    ];
    let mut a = Claim::from_conditions(
        "li2012.test_magnitudes",
        "li2012",
        NASTY,
        json!(1.0),
        c1,
        "magnitudes hold on the printed body only",
    );
    a.figures = vec!["fig_lines".into()];
    let c2 = vec![ConditionResult::from_checks(
        "mihelj2003",
        DelayReading::NotApplicable,
        "the paper's body",
        None,
        "",
        vec![Check::not_testable(
            "lead of the command",
            "no torque recorded",
        )],
    )];
    let mut b = Claim::from_conditions(
        "mihelj2003.test_poles",
        "mihelj2003",
        "Only the pendulum's poles move (Table 1).",
        json!({"unstable": 16.0, "stable": [-16.0, -3.5]}),
        c2,
        "",
    );
    b.figures = vec!["fig_bars".into()];
    let c = Claim::from_conditions(
        "realdata.test_default",
        "realdata",
        "The default scenario sways like the recordings.",
        json!("within a factor 1.5 of the recordings"),
        vec![ConditionResult::from_checks(
            "winter",
            DelayReading::NotApplicable,
            "default scenario",
            // A NaN mean (written as null), which the schema must accept.
            Some(Estimate {
                mean: f64::NAN,
                ci95_low: 0.0,
                ci95_high: 1.0,
                n: 0,
            }),
            "",
            vec![Check::below("RMS ratio", Some(est(3.0, 0.2, 10)), 1.5)],
        )],
        "",
    );
    ReproReport {
        claims: vec![a, b, c],
        runs: 42,
        wall_s: 75.3,
        settings: ReproSettings::default(),
        seeds: 10,
        duration_s: 60.0,
        explanation: vec![
            "The predictability floor decides most verdicts.".into(),
            "Second paragraph & more <text>.".into(),
        ],
        interrupted: false,
        figures: vec![
            lines_figure(),
            bar_figure("fig_bars"),
            bar_figure("fig_extra"),
        ],
    }
}

/// A fresh directory path under the system's temporary directory (not created).
fn fresh_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("posture-io-report-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn parse(xml: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse_with_options(
        xml,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .expect("well-formed XML")
}

/// The text of an element and its descendants.
fn text_of(n: roxmltree::Node<'_, '_>) -> String {
    n.descendants()
        .filter(|c| c.is_text())
        .filter_map(|c| c.text())
        .collect()
}

#[test]
fn writes_every_file() {
    let r = report();
    let dir = fresh_dir("files");
    let files = write_report(&r, &dir).unwrap();
    assert_eq!(files.html, dir.join(HTML_FILE));
    assert_eq!(files.markdown, dir.join(MARKDOWN_FILE));
    assert_eq!(files.json, dir.join(JSON_FILE));
    let want: Vec<PathBuf> = ["fig_lines", "fig_bars", "fig_extra"]
        .iter()
        .map(|n| dir.join("figures").join(format!("{n}.svg")))
        .collect();
    assert_eq!(files.figures, want);
    for p in [&files.html, &files.markdown, &files.json]
        .into_iter()
        .chain(&files.figures)
    {
        let meta = std::fs::metadata(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(meta.len() > 100, "{} is {} bytes", p.display(), meta.len());
    }
    for p in &files.figures {
        let svg = std::fs::read_to_string(p).unwrap();
        assert_eq!(parse(&svg).root_element().tag_name().name(), "svg");
    }
    // No temporary file is left beside them.
    for d in [dir.clone(), dir.join("figures")] {
        for e in std::fs::read_dir(&d).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().to_string();
            assert!(!name.starts_with('.'), "left behind: {name}");
        }
    }
    // Writing again over the same directory works (the files are replaced).
    write_report(&r, &dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    // To look at: POSTURE_REPORT_SAMPLE=DIR writes this report there.
    if let Some(d) = std::env::var_os("POSTURE_REPORT_SAMPLE") {
        let mut r = r;
        r.figures.push(awkward_figure());
        r.claims[2].figures.push("awkward".into());
        write_report(&r, Path::new(&d)).unwrap();
    }
}

#[test]
fn results_json_reads_back_as_the_same_report() {
    let mut r = report();
    // Every number finite: serde writes a NaN as null, which does not read back as f64.
    r.claims[2].conditions[0].ours = Some(Estimate::proportion(2, 3));
    r.claims[2].ours = r.claims[2].conditions[0].ours;
    let text = results_json(&r);
    let back: ReproReport = serde_json::from_str(&text).expect("reads back");
    assert_eq!(back.claims, r.claims);
    assert_eq!(back.settings, r.settings);
    assert_eq!((back.runs, back.seeds), (r.runs, r.seeds));
    assert!(back.figures.is_empty(), "figures are not in results.json");
    let a: Value = serde_json::from_str(&text).unwrap();
    let b: Value = serde_json::from_str(&results_json(&back)).unwrap();
    assert_eq!(a, b);
    // The documented top-level shape.
    for key in ["claims", "runs", "wall_s"] {
        assert!(a.get(key).is_some(), "{key}");
    }
    let claim = &a["claims"][0];
    for key in [
        "id",
        "paper",
        "statement",
        "conditions",
        "paper_value",
        "ours",
        "verdict",
        "why",
    ] {
        assert!(claim.get(key).is_some(), "claim.{key}");
    }
    assert_eq!(claim["statement"], NASTY);
    assert_eq!(a["claims"][1]["verdict"], "not_testable");
    assert_eq!(a["claims"][2]["verdict"], "not_reproduced");
}

#[test]
fn html_is_well_formed_self_contained_and_embeds_its_figures() {
    let r = report();
    let page = render_html(&r).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>\n"));
    let doc = parse(&page);
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "html");
    // Nothing outside the page: no scripts, images, style sheets, frames, external links.
    for n in doc.descendants().filter(|n| n.is_element()) {
        let tag = n.tag_name().name();
        assert!(
            !matches!(
                tag,
                "script" | "img" | "link" | "iframe" | "object" | "embed" | "image"
            ),
            "<{tag}>"
        );
        for a in n.attributes() {
            assert_ne!(a.name(), "src", "src= on <{tag}>");
            assert!(
                !a.name().starts_with("on"),
                "event handler {} on <{tag}>",
                a.name()
            );
            if a.name() == "href" {
                assert!(a.value().starts_with('#'), "href={} on <{tag}>", a.value());
            }
        }
    }
    assert!(!page.contains("src="));
    assert!(!page.contains("href=\"http"));
    assert!(
        !page.contains("url("),
        "no external resources in the style sheet"
    );
    // Every figure a claim names is inline, once, as an <svg> inside <figure id="fig-NAME">.
    for c in &r.claims {
        for name in &c.figures {
            let id = format!("fig-{name}");
            let figs: Vec<_> = doc
                .descendants()
                .filter(|n| n.attribute("id") == Some(id.as_str()))
                .collect();
            assert_eq!(figs.len(), 1, "{id}");
            assert!(
                figs[0]
                    .children()
                    .any(|k| k.is_element() && k.tag_name().name() == "svg"),
                "{id} has no inline <svg>"
            );
            // Inside its claim's section.
            let section = figs[0]
                .ancestors()
                .find(|a| a.attribute("class") == Some("claim"))
                .expect("in a claim's section");
            assert_eq!(
                section.attribute("id"),
                Some(format!("claim-{}", c.id).as_str())
            );
        }
    }
    let svgs = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "svg")
        .count();
    assert_eq!(
        svgs,
        r.figures.len(),
        "every figure once (fig_extra under other figures)"
    );
    // The statement survives escaping, character for character.
    let statements: Vec<String> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("statement"))
        .map(text_of)
        .collect();
    assert_eq!(statements[0], NASTY);
    // The summary has one row per claim, each with its verdict's badge.
    let summary = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("summary"))
        .unwrap();
    let rows: Vec<_> = summary
        .descendants()
        .filter(|n| n.tag_name().name() == "tr")
        .skip(1)
        .collect();
    assert_eq!(rows.len(), r.claims.len());
    for (row, c) in rows.iter().zip(&r.claims) {
        let class = format!("badge v-{}", c.verdict.name());
        assert!(
            row.descendants()
                .any(|n| n.attribute("class") == Some(class.as_str())),
            "{}",
            c.id
        );
    }
    // Every check is listed in its claim's <details>.
    let details: Vec<_> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "details")
        .collect();
    assert_eq!(details.len(), r.claims.len());
    let checks: usize = r.claims[0].conditions.iter().map(|k| k.checks.len()).sum();
    let check_rows = details[0]
        .descendants()
        .filter(|n| n.tag_name().name() == "tr")
        .filter(|n| n.children().any(|k| k.tag_name().name() == "td"))
        .count();
    assert_eq!(check_rows, checks);
    // The explanation and the run's settings are there; NaN is shown as a dash.
    assert!(page.contains("The predictability floor decides most verdicts."));
    assert!(page.contains("Second paragraph &amp; more &lt;text&gt;."));
    assert!(page.contains("magnitude_factor"));
    assert!(page.contains("75.3 s (1 min 15 s)"));
    assert!(!page.contains("NaN"));
    // A statement with markup does not become markup.
    assert!(!page.contains("<&>"));
}

#[test]
fn markdown_has_the_same_content_and_references_the_figures() {
    let r = report();
    let md = render_markdown(&r);
    for c in &r.claims {
        assert!(md.contains(&format!("`{}`", c.id)), "{}", c.id);
        for name in &c.figures {
            assert!(md.contains(&format!("(figures/{name}.svg)")), "{name}");
        }
    }
    assert!(
        md.contains("(figures/fig_extra.svg)"),
        "unreferenced figure listed"
    );
    assert!(md.contains("ankle &lt;&amp;&gt; hip"), "escaped statement");
    assert!(md.contains("\\| pipe"), "pipes escaped in tables");
    assert!(md.contains("## What decides most verdicts"));
    assert!(md.contains("<details>"));
    assert!(!md.contains("NaN"));
}

#[test]
fn figures_draw_log_axes_bands_ticks_and_notes() {
    let svg = render_figure(&lines_figure()).unwrap();
    let doc = parse(&svg);
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| text_of(n).trim().to_string())
        .collect();
    for want in [
        "SDF <by> delay & noise",
        "li2012 each way",
        "winter whole loop",
        "paper's corner",
        "every seed fell before 1 s",
        "100 ms",
        "recorded",
    ] {
        assert!(texts.iter().any(|t| t == want), "{want} not in {texts:?}");
    }
    // The caption is wrapped over several lines.
    assert!(texts.iter().any(|t| t.starts_with("Mean SDF over seeds")));
    assert!(texts.iter().any(|t| t.contains("grid of panels")));
    // Bands are translucent polygons.
    assert!(doc
        .descendants()
        .any(|n| n.tag_name().name() == "polygon" && n.attribute("opacity").is_some()));
    // The line of the first series is broken where its values are not drawable (NaN, 0
    // and a negative value on log axes): two polylines in its colour.
    let blue = "#1F5ABE";
    let runs = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline" && n.attribute("stroke") == Some(blue))
        .filter(|n| {
            n.attribute("points")
                .is_some_and(|p| p.split_whitespace().count() > 2)
        })
        .count();
    assert_eq!(runs, 2, "one polyline either side of the gap");
}

#[test]
fn bad_figures_are_errors_naming_them() {
    let mut cases: Vec<(Figure, &str)> = Vec::new();
    let mut f = lines_figure();
    f.columns = 0;
    cases.push((f, "columns"));
    let mut f = lines_figure();
    f.panels.clear();
    cases.push((f, "panels"));
    let mut f = lines_figure();
    f.panels[0].series[1].y.pop();
    cases.push((f, "y values"));
    let mut f = lines_figure();
    f.panels[0].series[0].high = None;
    cases.push((f, "both low and high"));
    let mut f = lines_figure();
    f.panels[1].series[0].low = Some(vec![1.0]);
    cases.push((f, "band"));
    let mut f = lines_figure();
    f.name = "../escape".into();
    cases.push((f, "name"));
    let mut f = lines_figure();
    f.panels[1].series[0].y[0] = 1e300;
    cases.push((f, "drawable range"));
    for (f, what) in cases {
        let e = render_figure(&f).expect_err(what);
        let msg = e.to_string();
        assert!(matches!(e, IoError::Figure(_)), "{what}: {msg}");
        assert!(msg.contains(&format!("`{}`", f.name)), "{what}: {msg}");
        assert!(msg.contains(what), "{what}: {msg}");
        if what != "drawable range" {
            assert!(validate(&f).is_err(), "{what}");
        }
    }
}

/// Nothing exists at `dir` (the error came before anything was written).
fn assert_absent(dir: &Path) {
    assert!(!dir.exists(), "{} was created", dir.display());
}

#[test]
fn a_bad_figure_writes_no_report() {
    let dir = fresh_dir("bad");
    let mut r = report();
    r.figures[0].panels[0].series[0].x.push(1.0);
    let e = write_report(&r, &dir).expect_err("mismatched lengths");
    assert!(e.to_string().contains("fig_lines"), "{e}");
    assert_absent(&dir);
    assert!(render_html(&r).is_err());

    // A claim naming a figure the report lacks, and two figures of one name.
    let mut r = report();
    r.claims[0].figures.push("missing".into());
    let e = write_report(&r, &dir).expect_err("missing figure");
    assert!(e.to_string().contains("missing") && e.to_string().contains("li2012.test_magnitudes"));
    assert_absent(&dir);
    let mut r = report();
    r.figures.push(bar_figure("fig_bars"));
    let e = write_report(&r, &dir).expect_err("duplicate");
    assert!(e.to_string().contains("fig_bars"), "{e}");
    assert_absent(&dir);

    // Over an existing report, a failed write leaves the old files as they were.
    let good = report();
    write_report(&good, &dir).unwrap();
    let before = std::fs::read_to_string(dir.join(HTML_FILE)).unwrap();
    let mut bad = report();
    bad.claims[0].statement = "changed".into();
    bad.figures[1].columns = 0;
    assert!(write_report(&bad, &dir).is_err());
    assert_eq!(
        std::fs::read_to_string(dir.join(HTML_FILE)).unwrap(),
        before
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unusable_output_directories_are_named() {
    let base = fresh_dir("unusable");
    std::fs::create_dir_all(&base).unwrap();
    let file = base.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let e = write_report(&report(), &file).unwrap_err();
    assert!(e.is_bad_input());
    assert!(e.to_string().contains("a-file"), "{e}");
    let e = write_report(&report(), &base.join("no/such/parent")).unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("does not exist"),
        "{e}"
    );
    // A directory where report.html goes.
    let dir = base.join("out");
    std::fs::create_dir_all(dir.join(HTML_FILE)).unwrap();
    let e = write_report(&report(), &dir).unwrap_err();
    assert!(e.to_string().contains(HTML_FILE), "{e}");
    assert!(!dir.join(JSON_FILE).exists());
    std::fs::remove_dir_all(&base).unwrap();
}

// ---- schemas/reproduce.schema.json -------------------------------------------------------

fn schema() -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../schemas/reproduce.schema.json");
    let text = std::fs::read_to_string(&path).unwrap();
    serde_json::from_str(&text).expect("the schema is JSON")
}

/// `value` against the part of JSON Schema the schema file uses (`$ref`, `type`, `enum`,
/// `required`, `properties`, `additionalProperties`, `items`, `anyOf`, `minimum`): the full
/// validation is the Python tests' (`jsonschema`); this keeps the schema and the writer in
/// step from Rust. Errors carry the JSON path.
fn conforms(value: &Value, schema: &Value, root: &Value, at: &str) -> Result<(), String> {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").ok_or(format!("{at}: ref {r}"))?;
        return conforms(value, &root["$defs"][name], root, at);
    }
    if let Some(any) = schema.get("anyOf").and_then(Value::as_array) {
        if !any.iter().any(|s| conforms(value, s, root, at).is_ok()) {
            return Err(format!("{at}: matches none of anyOf"));
        }
    }
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => return Err(format!("{at}: bad type keyword")),
        };
        let ok = types.iter().any(|t| match *t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "string" => value.is_string(),
            "number" => value.is_number(),
            "integer" => value.is_u64() || value.is_i64(),
            "boolean" => value.is_boolean(),
            "null" => value.is_null(),
            _ => false,
        });
        if !ok {
            return Err(format!("{at}: {value} is not of type {types:?}"));
        }
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array) {
        if !e.contains(value) {
            return Err(format!("{at}: {value} not in {e:?}"));
        }
    }
    if let (Some(min), Some(v)) = (
        schema.get("minimum").and_then(Value::as_f64),
        value.as_f64(),
    ) {
        if v < min {
            return Err(format!("{at}: {v} < {min}"));
        }
    }
    if let Some(obj) = value.as_object() {
        for k in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .filter_map(Value::as_str)
        {
            if !obj.contains_key(k) {
                return Err(format!("{at}: required `{k}` missing"));
            }
        }
        let props = schema.get("properties").and_then(Value::as_object);
        for (k, v) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(s) => conforms(v, s, root, &format!("{at}.{k}"))?,
                None => match schema.get("additionalProperties") {
                    Some(Value::Bool(false)) => {
                        return Err(format!("{at}: `{k}` is not in the schema"))
                    }
                    Some(s @ Value::Object(_)) => conforms(v, s, root, &format!("{at}.{k}"))?,
                    _ => {}
                },
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), value.as_array()) {
        for (i, v) in arr.iter().enumerate() {
            conforms(v, items, root, &format!("{at}[{i}]"))?;
        }
    }
    Ok(())
}

#[test]
fn results_json_follows_the_schema() {
    let s = schema();
    assert_eq!(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert_eq!(s["required"], json!(["claims", "runs", "wall_s"]));
    assert_eq!(
        s["$defs"]["claim"]["required"],
        json!([
            "id",
            "paper",
            "statement",
            "conditions",
            "paper_value",
            "ours",
            "verdict",
            "why"
        ])
    );
    assert_eq!(
        s["$defs"]["estimate"]["required"],
        json!(["mean", "ci95_low", "ci95_high", "n"])
    );
    assert_eq!(
        s["$defs"]["verdict"]["enum"],
        json!(["reproduced", "partly", "not_reproduced", "not_testable"])
    );
    // The report of this file (with a NaN estimate, written as nulls) conforms, and every key
    // it writes is in the schema (additionalProperties: false everywhere but thresholds).
    let r = report();
    let v: Value = serde_json::from_str(&results_json(&r)).unwrap();
    assert!(v["claims"][2]["conditions"][0]["ours"]["mean"].is_null());
    conforms(&v, &s, &s, "$").unwrap();
    // The check can fail: a missing verdict, an unknown verdict, an extra key, a bad reading.
    let mut broken = v.clone();
    broken["claims"][0]
        .as_object_mut()
        .unwrap()
        .remove("verdict");
    assert!(conforms(&broken, &s, &s, "$")
        .unwrap_err()
        .contains("verdict"));
    let mut broken = v.clone();
    broken["claims"][0]["verdict"] = json!("maybe");
    assert!(conforms(&broken, &s, &s, "$").is_err());
    let mut broken = v.clone();
    broken["claims"][0]["extra"] = json!(1);
    assert!(conforms(&broken, &s, &s, "$")
        .unwrap_err()
        .contains("extra"));
    let mut broken = v.clone();
    broken["claims"][0]["conditions"][0]["delay_reading"] = json!("both");
    assert!(conforms(&broken, &s, &s, "$").is_err());
    let mut broken = v;
    broken["claims"][0]["ours"]["n"] = json!(1.5);
    assert!(conforms(&broken, &s, &s, "$").is_err());
}

/// Panels a study may well produce: many long categorical labels on a log axis, a single
/// point, a band without a line, every value non-positive on a log axis, a reference line
/// and nothing else, a long time series. None panics; the ones without data show a note.
fn awkward_figure() -> Figure {
    let cells: Vec<(f64, String)> = (0..24)
        .map(|i| {
            (
                i as f64,
                format!(
                    "{} {} noise 0.{:02}",
                    ["NQR", "LQR"][i % 2],
                    ["ankle", "hip"][(i / 2) % 2],
                    i
                ),
            )
        })
        .collect();
    let ours: Vec<f64> = (0..24).map(|i| 0.01 * 1.5f64.powi(i)).collect();
    let t: Vec<f64> = (0..60_000).map(|i| i as f64 * 1e-3).collect();
    let cop: Vec<f64> = t
        .iter()
        .map(|t| (7.0 * t).sin() + 0.3 * (53.0 * t).sin())
        .collect();
    Figure {
        name: "awkward".into(),
        title: "Awkward panels".into(),
        caption: String::new(),
        columns: 3,
        panels: vec![
            Panel {
                title: "Table III cells: ours against the paper's".into(),
                x_label: String::new(),
                y_label: "|phi| (rad)".into(),
                y_log: true,
                series: vec![
                    Series {
                        label: "ours".into(),
                        x: cells.iter().map(|c| c.0).collect(),
                        y: ours.clone(),
                        low: Some(scaled(&ours, 0.8)),
                        high: Some(scaled(&ours, 1.25)),
                        style: SeriesStyle::Points,
                        color: 0,
                        ..Default::default()
                    },
                    Series {
                        label: "paper".into(),
                        x: cells.iter().map(|c| c.0).collect(),
                        y: scaled(&ours, 2.0),
                        style: SeriesStyle::Points,
                        color: 2,
                        ..Default::default()
                    },
                ],
                x_ticks: cells,
                ..Default::default()
            },
            Panel {
                title: "one point".into(),
                series: vec![Series {
                    label: "only".into(),
                    x: vec![0.2],
                    y: vec![3.0],
                    ..Default::default()
                }],
                ..Default::default()
            },
            Panel {
                title: "band only".into(),
                series: vec![Series {
                    label: "range over seeds".into(),
                    x: vec![1.0, 2.0, 3.0],
                    y: vec![f64::NAN; 3],
                    low: Some(vec![0.0, 1.0, 2.0]),
                    high: Some(vec![1.0, 2.0, 4.0]),
                    ..Default::default()
                }],
                ..Default::default()
            },
            Panel {
                title: "non-positive on a log axis".into(),
                y_log: true,
                series: vec![Series {
                    label: "fell".into(),
                    x: vec![1.0, 2.0],
                    y: vec![0.0, -2.0],
                    ..Default::default()
                }],
                note: "no positive value to draw on a log axis".into(),
                ..Default::default()
            },
            Panel {
                title: "reference only".into(),
                hlines: vec![RefLine {
                    y: 1.0,
                    label: "paper".into(),
                }],
                ..Default::default()
            },
            Panel {
                title: "60 000 samples".into(),
                x_label: "t (s)".into(),
                y_label: "COP (mm)".into(),
                series: vec![Series {
                    label: "COP".into(),
                    x: t,
                    y: cop,
                    ..Default::default()
                }],
                ..Default::default()
            },
        ],
    }
}

#[test]
fn awkward_panels_draw() {
    let f = awkward_figure();
    let svg = render_figure(&f).unwrap();
    let doc = parse(&svg);
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| text_of(n).trim().to_string())
        .collect();
    assert!(texts
        .iter()
        .any(|t| t == "no positive value to draw on a log axis"));
    assert!(
        texts.iter().any(|t| t == "no data"),
        "reference line alone: {texts:?}"
    );
    // Long series are drawn from their envelope, not sample by sample.
    assert!(svg.len() < 400_000, "{} bytes", svg.len());
}
