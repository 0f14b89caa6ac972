//! Numbers and text as the report writes them: four significant digits, "—" for what is
//! missing or not a number, and the escaping of HTML (well-formed XML) and Markdown.

use posture_study::reproduce::{DelayReading, Estimate, Outcome, Verdict};
use serde_json::Value;

/// Significant digits of every number in the report (the intervals' own precision: a 95%
/// interval over 10 seeds is rarely known to better than a few percent).
pub const SIGNIFICANT_DIGITS: i32 = 4;

/// Shown for a missing value or a NaN.
pub const MISSING: &str = "—";

/// Most characters of a one-line cell of the summary table (the full text is in the claim's
/// section).
pub const SUMMARY_CHARS: usize = 220;

/// `v` with [`SIGNIFICANT_DIGITS`] significant digits, trailing zeros dropped: fixed notation
/// for `1e-3 <= |v| < 1e6`, scientific (`1.234e-5`) otherwise; NaN is [`MISSING`].
pub fn num(v: f64) -> String {
    if v.is_nan() {
        return MISSING.to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "−∞" }.to_string();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (SIGNIFICANT_DIGITS - 1 - a.log10().floor() as i32).max(0) as usize;
        trim_zeros(format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.prec$e}", prec = (SIGNIFICANT_DIGITS - 1) as usize);
        match s.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim_zeros(mantissa.to_string())),
            None => s,
        }
    }
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// An optional number ([`MISSING`] when absent).
pub fn opt_num(v: Option<f64>) -> String {
    v.map_or_else(|| MISSING.to_string(), num)
}

/// An estimate: `mean [low, high], n = N`; a deterministic one (`n <= 1`, zero width) is
/// `value (exact)`; one of no values, `— (n = 0)`; absent, [`MISSING`].
pub fn estimate(e: Option<&Estimate>) -> String {
    match e {
        None => MISSING.to_string(),
        Some(e) if e.n == 0 => format!("{MISSING} (n = 0)"),
        Some(e) if e.n <= 1 && e.ci95_low == e.ci95_high => {
            if e.mean.is_nan() {
                MISSING.to_string()
            } else {
                format!("{} (exact)", num(e.mean))
            }
        }
        Some(e) => format!(
            "{} [{}, {}], n = {}",
            num(e.mean),
            num(e.ci95_low),
            num(e.ci95_high),
            e.n
        ),
    }
}

/// The paper's value of a claim: a number, words, or a structure (written out shallowly).
pub fn value(v: &Value) -> String {
    match v {
        Value::Null => MISSING.to_string(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.to_string(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        Value::String(s) => s.clone(),
        Value::Array(items) => format!(
            "[{}]",
            items.iter().map(value).collect::<Vec<_>>().join(", ")
        ),
        Value::Object(map) => map
            .iter()
            .map(|(k, v)| format!("{k}: {}", value(v)))
            .collect::<Vec<_>>()
            .join("; "),
    }
}

/// `s` cut to at most `max` characters at a word boundary, with `…` when cut.
pub fn truncate(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        return s.to_string();
    }
    let cut: String = s.chars().take(max.saturating_sub(1)).collect();
    let at = cut.rfind(' ').filter(|&i| i > max / 2).unwrap_or(cut.len());
    format!("{}…", cut[..at].trim_end_matches([',', ';', ':', '.', ' ']))
}

/// A duration in s, with minutes when long (`754.2 s (12 min 34 s)`).
pub fn duration(s: f64) -> String {
    if s.is_finite() && s >= 60.0 {
        let total = s.round() as u64;
        match total % 60 {
            0 => format!("{} s ({} min)", num(s), total / 60),
            sec => format!("{} s ({} min {sec} s)", num(s), total / 60),
        }
    } else {
        format!("{} s", num(s))
    }
}

/// A reading of the delay in words (`each way`, `whole loop`, `not applicable`).
pub fn reading_words(r: DelayReading) -> &'static str {
    match r {
        DelayReading::EachWay => "each way",
        DelayReading::Loop => "whole loop",
        DelayReading::NotApplicable => "not applicable",
    }
}

/// A verdict in words (`not reproduced`).
pub fn verdict_words(v: Verdict) -> String {
    v.name().replace('_', " ")
}

/// An outcome's name (`pass`, `fail`, `inconclusive`, `not_testable`).
pub fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Pass => "pass",
        Outcome::Fail => "fail",
        Outcome::Inconclusive => "inconclusive",
        Outcome::NotTestable => "not_testable",
    }
}

/// `s` escaped for HTML text and attribute values (and XML): `& < > " '`.
pub fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            other => out.push(other),
        }
    }
    out
}

/// `s` as Markdown text on one line (a table cell, a list item): characters Markdown would
/// read as markup are escaped, `<` and `>` as entities (so no raw HTML gets through), line
/// breaks become spaces.
pub fn md(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' | '`' | '*' | '_' | '|' | '[' | ']' | '#' => {
                out.push('\\');
                out.push(c);
            }
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '\n' | '\r' => out.push(' '),
            other => out.push(other),
        }
    }
    out
}

/// `s` as a Markdown code span (identifiers), safe inside a table cell.
pub fn md_code(s: &str) -> String {
    format!("`{}`", s.replace('`', "'").replace('|', "\\|"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(num(1.23456), "1.235");
        assert_eq!(num(123.456), "123.5");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(-0.012345), "-0.01235");
        assert_eq!(num(12345.6), "12346");
        assert_eq!(num(1.5e-5), "1.5e-5");
        assert_eq!(num(2.0e7), "2e7");
        assert_eq!(num(f64::NAN), MISSING);
        assert_eq!(num(0.0), "0");
        assert_eq!(opt_num(None), MISSING);
    }

    #[test]
    fn estimates() {
        let e = Estimate {
            mean: 1.0,
            ci95_low: 0.5,
            ci95_high: 1.5,
            n: 10,
        };
        assert_eq!(estimate(Some(&e)), "1 [0.5, 1.5], n = 10");
        assert_eq!(estimate(Some(&Estimate::exact(3.0))), "3 (exact)");
        assert_eq!(estimate(None), MISSING);
        assert_eq!(estimate(Some(&Estimate::proportion(0, 0))), "— (n = 0)");
    }

    #[test]
    fn escaping_and_cutting() {
        assert_eq!(html("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
        assert_eq!(md("a|b_c <x>"), "a\\|b\\_c &lt;x&gt;");
        let t = truncate("one two three four five six", 12);
        assert!(t.chars().count() <= 12 && t.ends_with('…'), "{t}");
        assert_eq!(truncate("short", 12), "short");
        assert_eq!(duration(754.2), "754.2 s (12 min 34 s)");
        assert_eq!(duration(60.0), "60 s (1 min)");
        assert_eq!(duration(7.25), "7.25 s");
        assert_eq!(
            value(&serde_json::json!({"a": 1.0, "b": [1, 2]})),
            "a: 1; b: [1, 2]"
        );
    }
}
