//! Verdicts, and the checks they are computed from.
//!
//! A claim is evaluated under several **conditions** (body, reading of the delay). Under each
//! condition it is a list of [`Check`]s, each one number with its interval set against a
//! threshold of [`super::Thresholds`]. A check [`Outcome::Pass`]es when the whole 95%
//! interval lies on the paper's side of the threshold, [`Outcome::Fail`]s when the whole
//! interval lies on the other side, and is [`Outcome::Inconclusive`] when the interval
//! straddles it; a check that cannot be computed (every run fell before the quantity
//! existed, no recordings were given) is [`Outcome::NotTestable`].
//!
//! A condition's verdict: every testable check passes, `reproduced`; none passes,
//! `not_reproduced`; some, `partly`; no check testable, `not_testable`. A claim's verdict
//! combines its conditions' verdicts the same way.

use serde::{Deserialize, Serialize};

use super::stats::Estimate;

/// The verdict on a claim, or on a claim under one condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every testable check holds.
    Reproduced,
    /// Some hold, some do not (or are inconclusive).
    Partly,
    /// None holds.
    NotReproduced,
    /// Nothing could be tested.
    NotTestable,
}

impl Verdict {
    /// The name in `results.json` (`reproduced`, `partly`, `not_reproduced`, `not_testable`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Reproduced => "reproduced",
            Self::Partly => "partly",
            Self::NotReproduced => "not_reproduced",
            Self::NotTestable => "not_testable",
        }
    }

    /// Combine verdicts (of checks or of conditions): all reproduced, reproduced; none
    /// reproduced or partly, not reproduced; otherwise partly. `NotTestable` parts are left
    /// out; nothing left, not testable.
    pub fn combine(parts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let (mut yes, mut no, mut some) = (0usize, 0usize, 0usize);
        for v in parts {
            match v {
                Verdict::Reproduced => yes += 1,
                Verdict::NotReproduced => no += 1,
                Verdict::Partly => some += 1,
                Verdict::NotTestable => {}
            }
        }
        match (yes, no, some) {
            (0, 0, 0) => Verdict::NotTestable,
            (_, 0, 0) => Verdict::Reproduced,
            (0, _, 0) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        }
    }
}

/// The outcome of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The interval lies on the paper's side of the threshold.
    Pass,
    /// The interval lies on the other side.
    Fail,
    /// The interval straddles the threshold.
    Inconclusive,
    /// The quantity could not be computed.
    NotTestable,
}

impl Outcome {
    fn verdict(self) -> Verdict {
        match self {
            Self::Pass => Verdict::Reproduced,
            Self::Fail => Verdict::NotReproduced,
            Self::Inconclusive => Verdict::Partly,
            Self::NotTestable => Verdict::NotTestable,
        }
    }
}

/// One number of a claim under one condition, set against a threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is checked, in words (`ankle / hip, mean |phi|, NQR, noise 0.01, 100 ms`).
    pub label: String,
    /// The paper's value of the quantity, where the paper prints one.
    pub paper_value: Option<f64>,
    /// Ours, with its interval (absent when it could not be computed).
    pub ours: Option<Estimate>,
    /// The rule, in words (`> 1`, `within a factor 2 of the paper`).
    pub rule: String,
    /// The outcome.
    pub outcome: Outcome,
    /// A note (why it could not be computed, how many runs fell).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

impl Check {
    /// A check whose quantity must lie above `threshold` (`ours > threshold`).
    pub fn above(label: impl Into<String>, ours: Option<Estimate>, threshold: f64) -> Self {
        let outcome = match ours {
            None => Outcome::NotTestable,
            Some(e) if e.above(threshold) => Outcome::Pass,
            Some(e) if e.below(threshold) => Outcome::Fail,
            Some(_) => Outcome::Inconclusive,
        };
        Self {
            label: label.into(),
            paper_value: None,
            ours,
            rule: format!("> {}", fmt_threshold(threshold)),
            outcome,
            note: String::new(),
        }
    }

    /// A check whose quantity must lie below `threshold` (`ours < threshold`).
    pub fn below(label: impl Into<String>, ours: Option<Estimate>, threshold: f64) -> Self {
        let outcome = match ours {
            None => Outcome::NotTestable,
            Some(e) if e.below(threshold) => Outcome::Pass,
            Some(e) if e.above(threshold) => Outcome::Fail,
            Some(_) => Outcome::Inconclusive,
        };
        Self {
            label: label.into(),
            paper_value: None,
            ours,
            rule: format!("< {}", fmt_threshold(threshold)),
            outcome,
            note: String::new(),
        }
    }

    /// A check that `ours` lies within a factor `factor` (> 1) of `paper`: the interval of the
    /// ratio `ours / paper` inside `[1 / factor, factor]` passes, wholly outside fails.
    pub fn within_factor(
        label: impl Into<String>,
        ours: Option<Estimate>,
        paper: f64,
        factor: f64,
    ) -> Self {
        let outcome = match ours {
            None => Outcome::NotTestable,
            Some(e) => {
                let (lo, hi) = (e.ci95_low / paper, e.ci95_high / paper);
                let (lo, hi) = (lo.min(hi), lo.max(hi));
                if lo >= 1.0 / factor && hi <= factor {
                    Outcome::Pass
                } else if hi < 1.0 / factor || lo > factor {
                    Outcome::Fail
                } else {
                    Outcome::Inconclusive
                }
            }
        };
        Self {
            label: label.into(),
            paper_value: Some(paper),
            ours,
            rule: format!("within a factor {} of the paper", fmt_threshold(factor)),
            outcome,
            note: String::new(),
        }
    }

    /// A check that could not be computed, with the reason.
    pub fn not_testable(label: impl Into<String>, note: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            paper_value: None,
            ours: None,
            rule: String::new(),
            outcome: Outcome::NotTestable,
            note: note.into(),
        }
    }

    /// The same check with the paper's value set.
    pub fn with_paper(mut self, paper: f64) -> Self {
        self.paper_value = Some(paper);
        self
    }

    /// The same check with a note.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }

    /// This check's part of a verdict.
    pub fn verdict(&self) -> Verdict {
        self.outcome.verdict()
    }
}

/// The verdict of a list of checks ([`Verdict::combine`] of their outcomes).
pub fn verdict_of(checks: &[Check]) -> Verdict {
    Verdict::combine(checks.iter().map(Check::verdict))
}

/// A count of the checks by outcome, in words (`10 of 12 hold, 2 fail`).
pub fn tally(checks: &[Check]) -> String {
    let count = |o: Outcome| checks.iter().filter(|c| c.outcome == o).count();
    let testable = checks.len() - count(Outcome::NotTestable);
    let mut s = format!("{} of {} checks hold", count(Outcome::Pass), testable);
    for (o, w) in [
        (Outcome::Fail, "fail"),
        (Outcome::Inconclusive, "inconclusive"),
        (Outcome::NotTestable, "not testable"),
    ] {
        let k = count(o);
        if k > 0 {
            s.push_str(&format!(", {k} {w}"));
        }
    }
    s
}

fn fmt_threshold(t: f64) -> String {
    if t != 0.0 && (t.abs() < 1e-3 || t.abs() >= 1e6) {
        return format!("{t:e}");
    }
    let s = format!("{t:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The strategy-switch check of a perturbation sweep: an ankle strategy at the smallest
/// pulse `m0` (hip/ankle peak ratio `r0 < boundary`) **and** a hip strategy at the largest
/// that stands, `m1` (`r1 > boundary`). Its number is the weaker of the two, `min(r1, boundary^2
/// / r0)`, which lies above `boundary` exactly when both hold; a sweep that is hip-dominated
/// (or ankle-dominated) at every size fails it.
pub fn switch_check(m0: f64, r0: f64, m1: f64, r1: f64, boundary: f64) -> Check {
    let v = r1.min(boundary * boundary / r0);
    Check::above(
        format!(
            "switch from ankle (hip/ankle {r0:.3} at {m0} N m) to hip (hip/ankle {r1:.3} at {m1} N m): min(ratio at the largest, 1 / ratio at the smallest)"
        ),
        Some(super::stats::Estimate::exact(v)),
        boundary,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combine_rules() {
        use Verdict::*;
        assert_eq!(Verdict::combine([Reproduced, Reproduced]), Reproduced);
        assert_eq!(Verdict::combine([Reproduced, NotTestable]), Reproduced);
        assert_eq!(
            Verdict::combine([NotReproduced, NotReproduced]),
            NotReproduced
        );
        assert_eq!(Verdict::combine([Reproduced, NotReproduced]), Partly);
        assert_eq!(Verdict::combine([Partly]), Partly);
        assert_eq!(Verdict::combine([NotTestable]), NotTestable);
        assert_eq!(Verdict::combine([]), NotTestable);
    }

    #[test]
    fn checks_follow_their_interval() {
        let e = Estimate {
            mean: 1.5,
            ci95_low: 1.2,
            ci95_high: 1.8,
            n: 10,
        };
        assert_eq!(Check::above("x", Some(e), 1.0).outcome, Outcome::Pass);
        assert_eq!(
            Check::above("x", Some(e), 1.5).outcome,
            Outcome::Inconclusive
        );
        assert_eq!(Check::above("x", Some(e), 2.0).outcome, Outcome::Fail);
        assert_eq!(Check::below("x", Some(e), 2.0).outcome, Outcome::Pass);
        assert_eq!(
            Check::within_factor("x", Some(e), 1.0, 2.0).outcome,
            Outcome::Pass
        );
        assert_eq!(
            Check::within_factor("x", Some(e), 10.0, 2.0).outcome,
            Outcome::Fail
        );
        assert_eq!(
            Check::within_factor("x", Some(e), 2.0, 1.5).outcome,
            Outcome::Inconclusive
        );
        assert_eq!(Check::above("x", None, 1.0).outcome, Outcome::NotTestable);
    }

    #[test]
    fn a_switch_needs_both_ends() {
        assert_eq!(
            switch_check(1.0, 0.5, 40.0, 2.0, 1.0).outcome,
            Outcome::Pass
        );
        // Hip-dominated at every size: no switch.
        assert_eq!(
            switch_check(1.0, 5.2, 30.0, 5.1, 1.0).outcome,
            Outcome::Fail
        );
        // Ankle-dominated at every size: no switch.
        assert_eq!(
            switch_check(1.0, 0.3, 30.0, 0.6, 1.0).outcome,
            Outcome::Fail
        );
        assert_eq!(fmt_threshold(1e-6), "1e-6");
        assert_eq!(fmt_threshold(1.5), "1.5");
    }
}
