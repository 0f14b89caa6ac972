//! The first paper's claims (Li, Levine & Loeb 2012): Tables III-IV, the orderings their text
//! draws from them, standing with 100-300 ms delays (Figs 4-6), the SDF's two regions and
//! its change with delay (Fig. 8), the Fig. 9 match to a recording, and the size-dependent
//! strategy.
//!
//! Every claim is evaluated under four conditions: the printed `li2012` body (Table II) and
//! the realistic `winter` body, each under both readings of "a delay of d"
//! ([`DelayReading::EachWay`]: `d` sensory plus `d` motor; [`DelayReading::Loop`]: `d` in
//! all). Otherwise the paper's conditions: linear plant, dt 0.01 s, NQR with `q = 10`,
//! `r1 = r2 = 1`, 4 s look-ahead, white state noise `||ε||` at the paper's 0.1 s interval
//! (ARCHITECTURE.md section 5), Kalman predictor. The tables' runs let the linear plant go on when
//! the COP leaves the foot, as the paper's did (`base_of_support = ignore`; only a
//! divergence past pi ends them); "stands" is judged with the base of support checked.

mod sdf;
mod standing;
mod strategy;
pub(crate) mod tables;

use sdf::{sdf_delay_effect, sdf_two_regions};
use standing::stands;
use strategy::size_strategy;
use tables::{less_energy, ordering, table_magnitudes, Ordering};

use posture_model::Body;

use super::realdata;
use super::verdict::{Check, Outcome};
use super::{ConditionResult, Context, DelayReading, Estimate, Pending, RunId, RunResult, Study};
use crate::error::Result;
use posture_sim::floor::predictability_floor;
use posture_sim::perturbation::{Perturbation, PerturbationChannel, PerturbationKind};
use posture_sim::scenario::{BaseOfSupport, ControllerKind, PlantKind, Scenario};

/// The paper's record length (Table II: 6000 steps of 0.01 s); the tables' `(1/N) ||phi||_2`
/// and energy are given for it.
pub const PAPER_STEPS: usize = 6000;

/// Which body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LiBody {
    /// The printed Table II body.
    Printed,
    /// The realistic `winter` body.
    Realistic,
}

/// One condition of the first paper's claims.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiCondition {
    /// The body.
    pub body: LiBody,
    /// The reading of the delay.
    pub reading: DelayReading,
}

/// The four conditions, the paper's own reading first.
pub const CONDITIONS: [LiCondition; 4] = [
    LiCondition {
        body: LiBody::Printed,
        reading: DelayReading::EachWay,
    },
    LiCondition {
        body: LiBody::Printed,
        reading: DelayReading::Loop,
    },
    LiCondition {
        body: LiBody::Realistic,
        reading: DelayReading::EachWay,
    },
    LiCondition {
        body: LiBody::Realistic,
        reading: DelayReading::Loop,
    },
];

impl LiCondition {
    fn body_name(self) -> &'static str {
        match self.body {
            LiBody::Printed => "li2012",
            LiBody::Realistic => "winter",
        }
    }

    /// The result of this condition from its checks: its body, delay reading and label, with
    /// our headline number `ours` and the explanation `why`.
    fn result(
        self,
        ours: Option<Estimate>,
        why: impl AsRef<str>,
        checks: Vec<Check>,
    ) -> ConditionResult {
        ConditionResult::from_checks(
            self.body_name(),
            self.reading,
            self.label(),
            ours,
            why,
            checks,
        )
    }

    /// The condition in a few words (`printed body, d each way`); the report's explanation
    /// says what the readings are.
    fn label(self) -> String {
        let b = match self.body {
            LiBody::Printed => "printed body",
            LiBody::Realistic => "winter body",
        };
        let r = match self.reading {
            DelayReading::Loop => "d = whole loop",
            _ => "d each way",
        };
        format!("{b}, {r}")
    }

    fn key(self) -> String {
        format!(
            "{}_{}",
            match self.body {
                LiBody::Printed => "printed",
                LiBody::Realistic => "realistic",
            },
            self.reading.name()
        )
    }

    /// The paper's scenario under this condition: delay `d` (s, read by this condition),
    /// noise `σ`, the controller, the base-of-support rule.
    pub fn scenario(
        self,
        ctx: &Context<'_>,
        d: f64,
        sigma: f64,
        kind: ControllerKind,
        base_of_support: BaseOfSupport,
    ) -> Scenario {
        let mut s = Scenario::named("li2012").unwrap_or_default();
        s.body = match self.body {
            LiBody::Printed => Body::li2012(),
            LiBody::Realistic => Body::winter(),
        };
        let (sensory, motor) = self.reading.split(d);
        s.delays.sensory_s = sensory;
        s.delays.motor_s = motor;
        s.noise.sigma = sigma;
        s.set_controller_kind(kind);
        s.plant.kind = PlantKind::Linear;
        s.plant.base_of_support = base_of_support;
        s.timing.duration_s = ctx.duration_s;
        s
    }
}

/// One row of [`TABLES`]: delay s, noise, controller, ankle and hip quantities.
pub type TableRow = (f64, f64, ControllerKind, [f64; 4], [f64; 4]);

/// The paper's Tables III (100 ms) and IV (200 ms): `(delay s, noise, controller, ankle
/// [(1/N)|phi|_1, (1/N)|phi|_2, |phi|_inf deg, energy], hip [...])`, as printed (the last
/// LQR hip `|phi|_inf` of Table IV reads `14.7995w`; the `w` is dropped).
pub const TABLES: [TableRow; 12] = {
    use ControllerKind::{Lqr, Nqr};
    [
        (
            0.1,
            0.01,
            Nqr,
            [2.1199, 0.0344, 4.6295, 0.1387],
            [1.4037, 0.0229, 4.5665, 0.0696],
        ),
        (
            0.1,
            0.01,
            Lqr,
            [2.0684, 0.0286, 3.9076, 0.3593],
            [0.9683, 0.0172, 3.5982, 0.1907],
        ),
        (
            0.1,
            0.1,
            Nqr,
            [3.9821, 0.0630, 9.7918, 0.2306],
            [4.9274, 0.0688, 8.4569, 0.8044],
        ),
        (
            0.1,
            0.1,
            Lqr,
            [2.9908, 0.0458, 5.0391, 3.5747],
            [2.6929, 0.0401, 5.9931, 1.6208],
        ),
        (
            0.1,
            0.5,
            Nqr,
            [4.5493, 0.0688, 10.3877, 1.1041],
            [9.5799, 0.1432, 11.3503, 2.425],
        ),
        (
            0.1,
            0.5,
            Lqr,
            [3.9821, 0.0630, 10.1757, 10.1377],
            [3.2200, 0.0516, 10.3591, 12.0985],
        ),
        (
            0.2,
            0.01,
            Nqr,
            [5.0535, 0.0745, 8.2076, 1.1767],
            [3.6841, 0.0516, 6.1306, 0.4519],
        ),
        (
            0.2,
            0.01,
            Lqr,
            [3.3747, 0.0573, 8.1589, 2.8265],
            [2.0168, 0.0286, 4.3602, 1.5766],
        ),
        (
            0.2,
            0.1,
            Nqr,
            [5.5691, 0.1203, 19.6009, 3.7584],
            [7.0417, 0.1604, 21.5661, 2.4519],
        ),
        (
            0.2,
            0.1,
            Lqr,
            [3.5638, 0.0917, 15.8079, 4.9491],
            [3.1427, 0.0688, 12.6738, 3.5045],
        ),
        (
            0.2,
            0.5,
            Nqr,
            [8.5600, 0.2063, 25.8576, 5.5766],
            [9.5799, 0.2693, 27.8114, 4.3737],
        ),
        (
            0.2,
            0.5,
            Lqr,
            [4.7326, 0.1547, 16.9137, 16.2654],
            [3.2200, 0.1089, 14.7995, 12.3162],
        ),
    ]
};

/// Names of the four tabulated quantities.
pub const TABLE_METRICS: [&str; 4] = [
    "(1/N)|phi|_1 deg",
    "(1/N)|phi|_2 deg",
    "|phi|_inf deg",
    "energy",
];

/// The tables' delays, s.
pub const TABLE_DELAYS: [f64; 2] = [0.1, 0.2];
/// The tables' noise levels.
pub const TABLE_NOISES: [f64; 3] = [0.01, 0.1, 0.5];
/// Fig. 8's delays, s.
pub const FIG8_DELAYS: [f64; 4] = [0.0, 0.1, 0.2, 0.3];
/// Fig. 8's noise levels.
pub const FIG8_NOISES: [f64; 4] = [0.005, 0.01, 0.1, 0.5];
/// Figs 4-6's delays, s.
pub const STAND_DELAYS: [f64; 3] = [0.1, 0.2, 0.3];
/// Figs 4-6's noise.
pub const STAND_NOISE: f64 = 0.01;
/// Ankle-torque pulse magnitudes of the strategy sweep, N m (0.2 s pulses at 1 s).
pub const SWEEP_MAGNITUDES_NM: [f64; 6] = [1.0, 5.0, 10.0, 20.0, 30.0, 40.0];
/// The strategy sweep's delay (the paper's 100 ms).
pub const SWEEP_DELAY_S: f64 = 0.1;

fn ctrl_name(k: ControllerKind) -> &'static str {
    match k {
        ControllerKind::Nqr => "NQR",
        ControllerKind::Lqr => "LQR",
        ControllerKind::Lqg => "LQG",
    }
}

/// The four tabulated quantities of one joint of one run, for the paper's `N`: the 2-norm
/// from the RMS, the energy from the run's energy per step.
fn joint_values(r: &RunResult, ankle: bool) -> [f64; 4] {
    let m = if ankle {
        &r.summary.metrics.ankle
    } else {
        &r.summary.metrics.hip
    };
    let steps = r.summary.steps.max(1) as f64;
    [
        m.mean_abs_deg,
        m.rms_deg / (PAPER_STEPS as f64).sqrt(),
        m.max_abs_deg,
        m.energy_j * PAPER_STEPS as f64 / steps,
    ]
}

/// Seeds of a set of runs that did not fall.
fn standing<'r>(runs: &[&'r RunResult]) -> Vec<&'r RunResult> {
    runs.iter().copied().filter(|r| !r.summary.fell).collect()
}

/// "k of n seeds fell (first at t s)".
fn falls_note(runs: &[&RunResult]) -> String {
    let fell: Vec<f64> = runs
        .iter()
        .filter(|r| r.summary.fell)
        .filter_map(|r| r.summary.fell_at_s)
        .collect();
    if fell.is_empty() {
        return String::new();
    }
    let first = fell.iter().copied().fold(f64::INFINITY, f64::min);
    format!(
        "{} of {} seeds fell ({}; first at {:.2} s)",
        fell.len(),
        runs.len(),
        runs.iter()
            .find_map(|r| r.summary.fall_kind.map(|k| format!("{k:?}").to_lowercase()))
            .unwrap_or_default(),
        first
    )
}

/// A check that fails because every seed fell before the quantity existed.
fn fell_check(label: String, paper: Option<f64>, runs: &[&RunResult]) -> Check {
    Check {
        label,
        paper_value: paper,
        ours: None,
        rule: "the body stands (the paper's runs did)".into(),
        outcome: Outcome::Fail,
        note: falls_note(runs),
    }
}

/// The predictability floor of a scenario, in words.
fn floor_words(s: &Scenario) -> String {
    match predictability_floor(s) {
        Ok(f) => format!("floor {:.2} / {:.2} deg (ankle / hip)", f.ankle, f.hip),
        Err(e) => format!("floor not computable ({e})"),
    }
}

/// Plan the first paper's claims.
pub fn plan<'a>(ctx: &Context<'_>, study: &mut Study) -> Result<Vec<Pending<'a>>> {
    let n = ctx.seeds;
    let want = |id: &str| ctx.settings.wants(id);
    let mut out: Vec<Pending<'a>> = Vec::new();
    let table_ids = [
        "li2012.table_magnitudes",
        "li2012.ankle_exceeds_hip_small_noise",
        "li2012.nqr_hip_exceeds_ankle_large_noise",
        "li2012.lqr_ankle_exceeds_hip_always",
        "li2012.nqr_less_energy",
    ];
    // Tables III-IV (and the orderings from them): both controllers, base of support ignored.
    let mut table: Vec<(LiCondition, usize, Vec<RunId>)> = Vec::new();
    for c in CONDITIONS
        .into_iter()
        .filter(|_| table_ids.iter().any(|id| want(id)))
    {
        for (i, &(d, sigma, kind, _, _)) in TABLES.iter().enumerate() {
            let s = c.scenario(ctx, d, sigma, kind, BaseOfSupport::Ignore);
            table.push((c, i, study.seeds(&s, n, false)));
        }
    }
    // Figs 4-6: NQR, noise 0.01, base of support checked.
    let mut stand: Vec<StandPlan> = Vec::new();
    for c in CONDITIONS
        .into_iter()
        .filter(|_| want("li2012.stands_with_delays"))
    {
        for d in STAND_DELAYS {
            let s = c.scenario(
                ctx,
                d,
                STAND_NOISE,
                ControllerKind::Nqr,
                BaseOfSupport::Check,
            );
            let ids = study.seeds(&s, n, false);
            let free = c.scenario(
                ctx,
                d,
                STAND_NOISE,
                ControllerKind::Nqr,
                BaseOfSupport::Ignore,
            );
            let free_ids = study.seeds(&free, n, false);
            stand.push(StandPlan {
                cond: c,
                delay_s: d,
                scenario: s,
                checked: ids,
                ignored: free_ids,
            });
        }
    }
    // Fig. 8: NQR, the 4 x 4 grid, as the paper ran it (base of support ignored).
    let mut grid: Vec<(LiCondition, f64, f64, Vec<RunId>)> = Vec::new();
    let grid_wanted = want("li2012.sdf_two_regions") || want("li2012.sdf_delay_effect");
    for c in CONDITIONS.into_iter().filter(|_| grid_wanted) {
        for sigma in FIG8_NOISES {
            for d in FIG8_DELAYS {
                let s = c.scenario(ctx, d, sigma, ControllerKind::Nqr, BaseOfSupport::Ignore);
                grid.push((c, sigma, d, study.seeds(&s, n, false)));
            }
        }
    }
    // Fig. 9: q = 15, 125 ms, noise 0.005, dt 0.0125 s (divides 125 and 62.5 ms).
    let mut fig9: Vec<(LiCondition, Vec<RunId>)> = Vec::new();
    for c in CONDITIONS.into_iter().filter(|_| want("li2012.fig9_fit")) {
        let mut s = c.scenario(
            ctx,
            0.125,
            0.005,
            ControllerKind::Nqr,
            BaseOfSupport::Ignore,
        );
        s.controller.q = 15.0;
        s.timing.dt_s = FIG9_DT_S;
        s.timing.duration_s = ctx.duration_s.max(realdata::recorded_duration_s(ctx));
        fig9.push((c, study.seeds(&s, n, true)));
    }
    // Strategy: noise-free ankle pulses (deterministic: one run each), base of support checked.
    let mut sweep: Vec<strategy::SweepRow> = Vec::new();
    for c in CONDITIONS
        .into_iter()
        .filter(|_| want("li2012.size_dependent_strategy"))
    {
        for kind in [ControllerKind::Nqr, ControllerKind::Lqr] {
            let mut rows = Vec::new();
            for m in SWEEP_MAGNITUDES_NM {
                let mut s = c.scenario(ctx, SWEEP_DELAY_S, 0.0, kind, BaseOfSupport::Check);
                s.timing.duration_s = SWEEP_DURATION_S;
                s.perturbation = vec![Perturbation {
                    kind: PerturbationKind::Pulse,
                    channel: PerturbationChannel::Ankle,
                    magnitude: m,
                    start_s: 1.0,
                    duration_s: 0.2,
                    frequency_hz: None,
                }];
                rows.push((m, study.run(s, false)));
            }
            sweep.push((c, kind, rows));
        }
    }
    if table_ids.iter().any(|id| want(id)) {
        let t = std::sync::Arc::new(table);
        let (t1, t2, t3, t4, t5) = (t.clone(), t.clone(), t.clone(), t.clone(), t);
        out.push(Box::new(move |ctx, runs| table_magnitudes(ctx, runs, &t1)));
        out.push(Box::new(move |ctx, runs| {
            ordering(ctx, runs, &t2, Ordering::AnkleOverHipSmallNoise)
        }));
        out.push(Box::new(move |ctx, runs| {
            ordering(ctx, runs, &t3, Ordering::NqrHipOverAnkleLarge)
        }));
        out.push(Box::new(move |ctx, runs| {
            ordering(ctx, runs, &t4, Ordering::LqrAnkleOverHip)
        }));
        out.push(Box::new(move |ctx, runs| less_energy(ctx, runs, &t5)));
    }
    if want("li2012.stands_with_delays") {
        out.push(Box::new(move |ctx, runs| stands(ctx, runs, &stand)));
    }
    if grid_wanted {
        let g = std::sync::Arc::new(grid);
        let g2 = g.clone();
        out.push(Box::new(move |ctx, runs| sdf_two_regions(ctx, runs, &g)));
        out.push(Box::new(move |ctx, runs| sdf_delay_effect(ctx, runs, &g2)));
    }
    if want("li2012.fig9_fit") {
        out.push(Box::new(move |ctx, runs| {
            realdata::fig9_fit(ctx, runs, &fig9)
        }));
    }
    if want("li2012.size_dependent_strategy") {
        out.push(Box::new(move |ctx, runs| size_strategy(ctx, runs, &sweep)));
    }
    Ok(out)
}

/// Sampling interval of the Fig. 9 runs, s.
pub const FIG9_DT_S: f64 = 0.0125;
/// Length of the strategy sweep's runs, s (the pulse at 1 s, 5 s to settle).
pub const SWEEP_DURATION_S: f64 = 6.0;

/// One delay of `li2012.stands_with_delays`: runs with the base of support checked and
/// ignored (the paper's linear model, where only a divergence ends a run).
#[derive(Clone)]
pub(super) struct StandPlan {
    pub(super) cond: LiCondition,
    pub(super) delay_s: f64,
    pub(super) scenario: Scenario,
    pub(super) checked: Vec<RunId>,
    pub(super) ignored: Vec<RunId>,
}
