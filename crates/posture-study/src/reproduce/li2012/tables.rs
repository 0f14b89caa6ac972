//! Tables III-IV: every cell, the orderings the text draws from them, the energies.

use serde_json::json;

use super::*;
use crate::error::Result;
use crate::reproduce::figure::{Figure, Panel, RefLine, Series, SeriesStyle};
use crate::reproduce::stats::Estimate;
use crate::reproduce::verdict::Check;
use crate::reproduce::{Claim, Context, RunId, RunResult, Runs};

pub(super) type TablePlan = [(LiCondition, usize, Vec<RunId>)];

fn cond_rows(
    plan: &TablePlan,
    c: LiCondition,
) -> impl Iterator<Item = &(LiCondition, usize, Vec<RunId>)> {
    plan.iter().filter(move |(pc, _, _)| *pc == c)
}

pub(super) fn table_magnitudes(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &TablePlan,
) -> Result<(Claim, Vec<Figure>)> {
    let f = ctx.settings.thresholds.magnitude_factor;
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    let mut summary = Vec::new();
    let mut noise_needed = Vec::new();
    for c in CONDITIONS {
        let mut checks = Vec::new();
        // Per seed: the logs of ours / paper over the cells it stood in.
        let mut per_seed_logs: Vec<Vec<f64>> = vec![Vec::new(); ctx.seeds];
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut ticks = Vec::new();
        for (_, i, ids) in cond_rows(plan, c) {
            let (d, sigma, kind, ankle_p, hip_p) = TABLES[*i];
            let all = runs.all(ids);
            let ok = standing(&all);
            let table = if d < 0.15 { "III" } else { "IV" };
            ticks.push((
                xs.len() as f64,
                format!("{} {} {}", table, sigma, ctrl_name(kind)),
            ));
            for (ankle, paper) in [(true, ankle_p), (false, hip_p)] {
                for (m, &p) in paper.iter().enumerate() {
                    let label = format!(
                        "Table {table}, noise {sigma}, {}, {}, {}",
                        ctrl_name(kind),
                        if ankle { "ankle" } else { "hip" },
                        TABLE_METRICS[m]
                    );
                    let x = xs.len() as f64;
                    xs.push(x);
                    if ok.is_empty() {
                        checks.push(fell_check(label, Some(p), &all));
                        ys.push(f64::NAN);
                        lo.push(f64::NAN);
                        hi.push(f64::NAN);
                        continue;
                    }
                    let v: Vec<f64> = ok.iter().map(|r| joint_values(r, ankle)[m]).collect();
                    for (k, r) in all.iter().enumerate() {
                        if !r.summary.fell {
                            let val = joint_values(r, ankle)[m];
                            if val > 0.0 && k < per_seed_logs.len() {
                                per_seed_logs[k].push((val / p).ln());
                            }
                        }
                    }
                    let e = Estimate::of(&v);
                    let check = Check::within_factor(label, e, p, f).with_note(falls_note(&all));
                    if let Some(e) = e {
                        ys.push(e.mean / p);
                        lo.push(e.ci95_low / p);
                        hi.push(e.ci95_high / p);
                    } else {
                        ys.push(f64::NAN);
                        lo.push(f64::NAN);
                        hi.push(f64::NAN);
                    }
                    checks.push(check);
                }
            }
        }
        let per_seed: Vec<f64> = per_seed_logs
            .iter()
            .filter(|l| !l.is_empty())
            .map(|l| (l.iter().sum::<f64>() / l.len() as f64).exp())
            .collect();
        let ours = Estimate::geometric(&per_seed);
        let energy: Vec<f64> = checks
            .iter()
            .filter(|c| c.label.ends_with("energy"))
            .filter_map(|c| Some(c.ours?.mean / c.paper_value?))
            .collect();
        let angles: Vec<f64> = checks
            .iter()
            .filter(|c| !c.label.ends_with("energy"))
            .filter_map(|c| Some(c.ours?.mean / c.paper_value?))
            .collect();
        let body = c
            .scenario(ctx, 0.1, 0.01, ControllerKind::Nqr, BaseOfSupport::Ignore)
            .body;
        let mgl = body.total_mass() * body.gravity * body.height;
        let energy_mgl: Vec<f64> = energy.iter().map(|r| r / mgl).collect();
        summary.push(format!(
            "{}: angles {}, energies {} in J, {} in M g L",
            c.label(),
            geo(&angles),
            geo(&energy),
            geo(&energy_mgl)
        ));
        // The LQR on the linear plant is linear in the noise (from rest, with a linear
        // estimator), so its sway scales with sigma exactly: the noise at which our LQR has the
        // paper's (1/N)|phi|_1 at each tabulated condition is sigma * paper / ours.
        let implied: Vec<String> = cond_rows(plan, c)
            .filter(|(_, i, _)| TABLES[*i].2 == ControllerKind::Lqr)
            .filter_map(|(_, i, ids)| {
                let (d, sigma, _, ankle_p, _) = TABLES[*i];
                let all = runs.all(ids);
                let ok = standing(&all);
                if ok.is_empty() {
                    return None;
                }
                let ours =
                    ok.iter().map(|r| joint_values(r, true)[0]).sum::<f64>() / ok.len() as f64;
                Some(format!(
                    "{} for {sigma} at {} ms",
                    crate::reproduce::sig4(sigma * ankle_p[0] / ours),
                    (d * 1000.0).round()
                ))
            })
            .collect();
        if !implied.is_empty() {
            noise_needed.push(format!("{}: {}", c.label(), implied.join(", ")));
        }
        let why = format!(
            "Geometric-mean ratio ours/paper over the cells that stood: {}; angle cells {}, energy cells {} (were the paper's energies in units of M g L = {:.0} J rather than J: {}).",
            ours.map_or("none stood".into(), |e| format!("{:.3}", e.mean)),
            geo_words(&angles),
            geo_words(&energy),
            mgl,
            geo_words(&energy_mgl)
        );
        panels.push(Panel {
            title: c.label(),
            x_label: "cell (table, noise, controller; ankle then hip; 4 quantities each)".into(),
            y_label: "ours / paper".into(),
            y_log: true,
            series: vec![Series {
                label: "ours / paper (95% interval)".into(),
                x: xs,
                y: ys,
                low: Some(lo),
                high: Some(hi),
                style: SeriesStyle::Points,
                color: 0,
                ..Series::default()
            }],
            hlines: vec![
                RefLine {
                    y: 1.0,
                    label: "equal".into(),
                },
                RefLine {
                    y: f,
                    label: format!("x{f}"),
                },
                RefLine {
                    y: 1.0 / f,
                    label: format!("/{f}"),
                },
            ],
            x_ticks: ticks,
            ..Panel::default()
        });
        conditions.push(c.result(ours, why, checks));
    }
    let name = "li2012_table_magnitudes".to_string();
    let mut claim = Claim::from_conditions(
        "li2012.table_magnitudes",
        "li2012",
        "Tables III-IV: the sway norms (1/N)|phi|_1, (1/N)|phi|_2, |phi|_inf (deg) and the joint \
         energy sum |u dphi| of the ankle and hip, for the NQR and the LQR, at noise 0.01, 0.1 and \
         0.5 and delays of 100 and 200 ms (96 cells). Ours is the geometric-mean ratio ours/paper \
         over the cells in which the body stood; each cell is a check within the magnitude factor.",
        json!({"cells": 96, "ratio_if_equal": 1.0}),
        conditions,
        format!(
            "Geometric-mean ratio ours / paper over the cells that stood, {}. The energies are \
             compared in J, the paper's stated unit (kg (m/s)^2), and, as another reading, in \
             units of M g L (joint torque in M g L times angle in rad: the paper's dimensionless \
             model). What noise the paper's LQR ankle sway would need here (the LQR on the linear \
             plant sways in proportion to the noise, so this is exact): {}. {}",
            summary.join("; "),
            if noise_needed.is_empty() {
                "not computable (every LQR run fell)".to_string()
            } else {
                noise_needed.join("; ")
            },
            paper_lqr_linearity()
        ),
    );
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: "Tables III-IV: ours / paper, every cell".into(),
        caption: format!(
            "Each point is one cell of Tables III (100 ms) and IV (200 ms): our mean over {} seeds \
             divided by the paper's value, with its 95% interval; log scale; missing points: every \
             seed fell (diverged). Lines at 1 and at the magnitude factor {f}.",
            ctx.seeds
        ),
        columns: 2,
        panels,
    };
    Ok((claim, vec![fig]))
}

/// What the paper's own LQR rows say about its simulation: an LQR on a linear plant, started
/// at rest, sways exactly in proportion to the noise, but the tabulated sway grows far less.
pub(crate) fn paper_lqr_linearity() -> String {
    let cell = |d: f64, sigma: f64| {
        TABLES
            .iter()
            .find(|r| r.0 == d && r.1 == sigma && r.2 == ControllerKind::Lqr)
            .map(|r| r.3[0])
    };
    let parts: Vec<String> = TABLE_DELAYS
        .iter()
        .filter_map(|&d| {
            let (a, b, c) = (cell(d, 0.01)?, cell(d, 0.1)?, cell(d, 0.5)?);
            Some(format!(
                "at {} ms its LQR ankle (1/N)|phi|_1 is {a}, {b} and {c} deg at noise 0.01, 0.1 and 0.5 ({}x and {}x for 10x and 50x the noise)",
                (d * 1000.0).round(),
                crate::reproduce::sig4(b / a),
                crate::reproduce::sig4(c / a)
            ))
        })
        .collect();
    format!(
        "The paper's own LQR rows cannot come from an unconstrained linear feedback (an LQR) on a linear plant at the stated noise levels, whose sway is proportional to the noise (ours is, to the last digit, while it stands): {}. Active constraints in the paper's solver, runs that were not at the stated noise, or a nonlinear plant would be needed.",
        parts.join("; ")
    )
}

/// The positive finite ratios among `ratios` and their geometric mean; `None` when there is
/// none.
fn positive_geomean(ratios: &[f64]) -> Option<(Vec<f64>, f64)> {
    let pos: Vec<f64> = ratios
        .iter()
        .copied()
        .filter(|r| *r > 0.0 && r.is_finite())
        .collect();
    if pos.is_empty() {
        return None;
    }
    let g = (pos.iter().map(|r| r.ln()).sum::<f64>() / pos.len() as f64).exp();
    Some((pos, g))
}

/// The geometric mean of positive ratios, in words (`n/a` when there is none).
fn geo(ratios: &[f64]) -> String {
    positive_geomean(ratios).map_or_else(|| "n/a".into(), |(_, g)| crate::reproduce::sig4(g))
}

/// The geometric mean of positive ratios with their range, in words (`none stood` when there
/// is none).
fn geo_words(ratios: &[f64]) -> String {
    let Some((pos, g)) = positive_geomean(ratios) else {
        return "none stood".into();
    };
    let min = pos.iter().copied().fold(f64::INFINITY, f64::min);
    let max = pos.iter().copied().fold(0.0, f64::max);
    format!("{g:.3} (range {min:.3} to {max:.3})")
}

/// Points of ours (with their intervals) beside the paper's, one per check, for a panel; every
/// push adds one x (a missing estimate draws nothing there), so the series stay aligned.
#[derive(Default)]
struct PointSet {
    x: Vec<f64>,
    y: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    paper: Vec<f64>,
    ticks: Vec<(f64, String)>,
}

impl PointSet {
    /// Add a point at the next x; returns that x.
    fn push(&mut self, ours: Option<Estimate>, paper: f64) -> f64 {
        let x = self.x.len() as f64;
        self.x.push(x);
        self.paper.push(paper);
        let (m, l, h) = ours.map_or((f64::NAN, f64::NAN, f64::NAN), |e| {
            (e.mean, e.ci95_low, e.ci95_high)
        });
        self.y.push(m);
        self.lo.push(l);
        self.hi.push(h);
        x
    }

    /// A tick label at the next x.
    fn tick(&mut self, label: String) {
        self.ticks.push((self.x.len() as f64, label));
    }

    /// The panel: ours with intervals, the paper's points, a reference line.
    fn panel(
        self,
        title: String,
        x_label: &str,
        y_label: &str,
        ours_label: &str,
        line: RefLine,
    ) -> Panel {
        Panel {
            title,
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_log: true,
            series: vec![
                Series {
                    label: ours_label.into(),
                    x: self.x.clone(),
                    y: self.y,
                    low: Some(self.lo),
                    high: Some(self.hi),
                    style: SeriesStyle::Points,
                    color: 0,
                    ..Series::default()
                },
                Series {
                    label: "paper".into(),
                    x: self.x,
                    y: self.paper,
                    style: SeriesStyle::Points,
                    color: 1,
                    ..Series::default()
                },
            ],
            hlines: vec![line],
            x_ticks: self.ticks,
            ..Panel::default()
        }
    }
}

#[derive(Clone, Copy)]
pub(super) enum Ordering {
    AnkleOverHipSmallNoise,
    NqrHipOverAnkleLarge,
    LqrAnkleOverHip,
}

pub(super) fn ordering(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &TablePlan,
    which: Ordering,
) -> Result<(Claim, Vec<Figure>)> {
    let t = ctx.settings.thresholds.exceed_ratio;
    type Spec = (
        &'static str,
        &'static str,
        bool,
        Box<dyn Fn(f64, ControllerKind) -> bool>,
    );
    let (id, statement, hip_over_ankle, cells): Spec = match which {
        Ordering::AnkleOverHipSmallNoise => (
            "li2012.ankle_exceeds_hip_small_noise",
            "Tables III-IV text (Sec. V-A): at the small noise 0.01, \"no matter what norm is used, \
             the ankle joint angle always has greater movement than the hip joint\", for the NQR \
             and, for these small perturbations, the LQR too; delays 100 and 200 ms. Ours: the \
             ankle/hip ratio of (1/N)|phi|_1 (NQR, 100 ms).",
            false,
            Box::new(|sigma, _| sigma == 0.01),
        ),
        Ordering::NqrHipOverAnkleLarge => (
            "li2012.nqr_hip_exceeds_ankle_large_noise",
            "Table III text (Sec. V-B, Fig. 7): with the NQR, \"the hip angular motion is larger \
             than that of the ankle when the noise level is 0.1 or 0.5\". Ours: the hip/ankle ratio \
             of (1/N)|phi|_1 (noise 0.1, 100 ms).",
            true,
            Box::new(|sigma, k| sigma > 0.05 && k == ControllerKind::Nqr),
        ),
        Ordering::LqrAnkleOverHip => (
            "li2012.lqr_ankle_exceeds_hip_always",
            "Sec. V-B: \"the LQR controller gives ankle angle motion that is larger than that of \
             the hip angle for all choices of noise level and delay\". Ours: the ankle/hip ratio of \
             (1/N)|phi|_1 (noise 0.01, 100 ms).",
            false,
            Box::new(|_, k| k == ControllerKind::Lqr),
        ),
    };
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    let mut paper_ratios = Vec::new();
    for c in CONDITIONS {
        let mut checks = Vec::new();
        let mut headline = None;
        let mut pts = PointSet::default();
        for (_, i, ids) in cond_rows(plan, c) {
            let (d, sigma, kind, ankle_p, hip_p) = TABLES[*i];
            if !cells(sigma, kind) {
                continue;
            }
            let all = runs.all(ids);
            let ok = standing(&all);
            for m in 0..3 {
                let label = format!(
                    "{} / {}, {}, {}, noise {sigma}, {} ms",
                    if hip_over_ankle { "hip" } else { "ankle" },
                    if hip_over_ankle { "ankle" } else { "hip" },
                    TABLE_METRICS[m],
                    ctrl_name(kind),
                    (d * 1000.0).round()
                );
                let paper = if hip_over_ankle {
                    hip_p[m] / ankle_p[m]
                } else {
                    ankle_p[m] / hip_p[m]
                };
                if c == CONDITIONS[0] {
                    paper_ratios.push(paper);
                }
                if m == 0 {
                    pts.tick(format!(
                        "{} {} {}ms",
                        ctrl_name(kind),
                        sigma,
                        (d * 1000.0).round()
                    ));
                }
                if ok.is_empty() {
                    checks.push(fell_check(label, Some(paper), &all));
                    pts.push(None, paper);
                    continue;
                }
                let v: Vec<f64> = ok
                    .iter()
                    .map(|r| {
                        let (a, h) = (joint_values(r, true)[m], joint_values(r, false)[m]);
                        if hip_over_ankle {
                            h / a
                        } else {
                            a / h
                        }
                    })
                    .collect();
                let e = Estimate::of(&v);
                if headline.is_none() {
                    headline = e;
                }
                pts.push(e, paper);
                checks.push(
                    Check::above(label, e, t)
                        .with_paper(paper)
                        .with_note(falls_note(&all)),
                );
            }
        }
        panels.push(pts.panel(
            c.label(),
            "norm ((1/N)|phi|_1, (1/N)|phi|_2, |phi|_inf) per controller, noise, delay",
            if hip_over_ankle {
                "hip / ankle"
            } else {
                "ankle / hip"
            },
            "ours (95% interval)",
            RefLine {
                y: t,
                label: "threshold".into(),
            },
        ));
        conditions.push(c.result(headline, "", checks));
    }
    let name = id.replace('.', "_");
    let paper_value = paper_ratios
        .first()
        .copied()
        .map_or(json!(null), |v| json!(v));
    let mut claim = Claim::from_conditions(id, "li2012", statement, paper_value, conditions, "");
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: format!("{id}: joint ratios, ours against the paper's tables"),
        caption: format!(
            "Ratio of the joints' sway norms, our mean over {} seeds with its 95% interval, beside \
             the ratio of the paper's tabulated values; the claim needs the interval above the \
             threshold {t}. Missing points: every seed fell.",
            ctx.seeds
        ),
        columns: 2,
        panels,
    };
    Ok((claim, vec![fig]))
}

pub(super) fn less_energy(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &TablePlan,
) -> Result<(Claim, Vec<Figure>)> {
    let t = ctx.settings.thresholds.exceed_ratio;
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    let mut first_paper = None;
    for c in CONDITIONS {
        let mut checks = Vec::new();
        let mut headline = None;
        let mut pts = PointSet::default();
        for &d in &TABLE_DELAYS {
            for &sigma in &TABLE_NOISES {
                let find = |k: ControllerKind| {
                    cond_rows(plan, c).find(|(_, i, _)| {
                        let (dd, ss, kk, _, _) = TABLES[*i];
                        dd == d && ss == sigma && kk == k
                    })
                };
                let (Some(nqr), Some(lqr)) = (find(ControllerKind::Nqr), find(ControllerKind::Lqr))
                else {
                    continue;
                };
                let (pn, pl) = (TABLES[nqr.1], TABLES[lqr.1]);
                let paper = (pl.3[3] + pl.4[3]) / (pn.3[3] + pn.4[3]);
                first_paper.get_or_insert(paper);
                let label = format!(
                    "LQR / NQR total energy, noise {sigma}, {} ms",
                    (d * 1000.0).round()
                );
                let (rn, rl) = (runs.all(&nqr.2), runs.all(&lqr.2));
                // Paired by seed: both must have stood.
                let v: Vec<f64> = rn
                    .iter()
                    .zip(&rl)
                    .filter(|(a, b)| !a.summary.fell && !b.summary.fell)
                    .map(|(a, b)| {
                        let e =
                            |r: &RunResult| joint_values(r, true)[3] + joint_values(r, false)[3];
                        e(b) / e(a)
                    })
                    .collect();
                pts.tick(format!("{sigma} {}ms", (d * 1000.0).round()));
                if v.is_empty() {
                    let mut both = rn.clone();
                    both.extend(rl.iter().copied());
                    checks.push(fell_check(label, Some(paper), &both));
                    pts.push(None, paper);
                    continue;
                }
                let e = Estimate::of(&v);
                if headline.is_none() {
                    headline = e;
                }
                pts.push(e, paper);
                checks.push(Check::above(label, e, t).with_paper(paper));
            }
        }
        panels.push(pts.panel(
            c.label(),
            "noise, delay",
            "LQR energy / NQR energy",
            "ours (95% interval, paired seeds)",
            RefLine {
                y: t,
                label: "equal".into(),
            },
        ));
        conditions.push(c.result(headline, "", checks));
    }
    let name = "li2012_nqr_less_energy".to_string();
    let mut claim = Claim::from_conditions(
        "li2012.nqr_less_energy",
        "li2012",
        "Sec. VI, Tables III-IV: \"the energy expended is substantially less than that needed by \
         the directly comparable LQR controller\". Ours: the ratio LQR/NQR of the total joint \
         energy sum |u dphi| (ankle + hip), paired by seed (noise 0.01, 100 ms first).",
        first_paper.map_or(json!(null), |v| json!(v)),
        conditions,
        "",
    );
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: "NQR against LQR energy".into(),
        caption: format!(
            "Total joint energy of the LQR over that of the NQR with the same seed (mean over {} \
             seeds and 95% interval), beside the paper's tabulated ratio; above 1: the NQR spends less.",
            ctx.seeds
        ),
        columns: 2,
        panels,
    };
    Ok((claim, vec![fig]))
}
