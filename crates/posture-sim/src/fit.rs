//! Fitting a scenario to force-plate recordings: which controller weight, delay and noise make
//! the simulated person sway like the recorded one.
//!
//! # What is compared
//!
//! Only the antero-posterior COP: the model is sagittal. For each recording and each simulated
//! run the fit computes, from the COP **low-pass filtered** at
//! [`FitSettings::lowpass_hz`] (default [`posture_metrics::BDS_LOWPASS_HZ`], 10 Hz, because the
//! Balance Data Set published its COP filtered so; the simulated COP gets the same zero-phase
//! filter, [`posture_metrics::lowpass_zero_phase`], before anything is computed from it):
//!
//! * the stabilogram diffusion function `S(τ)` on [`SDF_GRID_POINTS`] lags spaced evenly in
//!   `log τ` from [`SDF_GRID_MIN_S`] to [`SDF_GRID_MAX_S`] (log-log interpolation between the
//!   sampled lags),
//! * the RMS about the mean `r` and the mean speed `v` (path length over duration).
//!
//! Recordings are averaged over trials (the mean `S(τ)`, the mean `r`, the mean `v`); simulated
//! runs over seeds, with the **same seeds at every evaluation** (common random numbers: the
//! objective is a deterministic function of the parameters, and the differences between two
//! parameter sets are not swamped by seed-to-seed noise).
//!
//! # The distance
//!
//! ```text
//! J = (1/G) Σ_g [ln S_sim(τ_g) - ln S_rec(τ_g)]²  +  w_r [ln(r_sim / r_rec)]²  +  w_v [ln(v_sim / v_rec)]²
//! ```
//!
//! (weights [`ObjectiveWeights`], default 1 and 1): every term is a squared log ratio, so a
//! factor `e^0.1` (about 10%) off in any one of them costs about 0.01, whatever its unit. A
//! parameter set at which any seed falls costs [`FALL_PENALTY`] times `(1 + fraction fallen)`,
//! more than any standing set.
//!
//! # The search
//!
//! Nelder-Mead (`argmin`'s [`NelderMead`]) on the parameters mapped to the real line by
//! `p = lo + (hi - lo) (1 + sin u) / 2` (on `ln p` for the parameters fitted on a log scale),
//! so every point it tries lies within the bounds ([`FitParam::default_bounds`]). It starts at
//! the base scenario's values (clamped into the bounds) with steps of [`INITIAL_STEP`] in `u`,
//! and stops when the simplex's costs agree within [`SD_TOLERANCE`] or after
//! [`FitSettings::budget`] simulations of the seed set. A delay is rounded to whole steps of
//! `dt`; points that round to the same scenario are simulated once (a cache). The seeds of one
//! evaluation run in parallel on [`FitSettings::threads`] worker threads, and the result is the
//! same for any number of threads.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use posture_metrics::{
    cop_axis_metrics, fit_sdf_default, lowpass_zero_phase, stabilogram_diffusion, SdfCurve,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::closed_loop::{run, Recorder, RunSummary, StepRecord};
use crate::error::{Result, SimError};
use crate::scenario::{NoiseInput, Scenario};

/// Shortest lag of the SDF comparison, s: one sample of a 100 Hz recording.
pub const SDF_GRID_MIN_S: f64 = 0.01;
/// Longest lag of the SDF comparison, s: the first paper's Fig. 8-9 range, and 1/6 of a 60 s
/// trial (longer lags rest on too few independent pairs).
pub const SDF_GRID_MAX_S: f64 = 10.0;
/// Number of log-spaced lags of the SDF comparison (10 per decade).
pub const SDF_GRID_POINTS: usize = 31;
/// Cost of a parameter set at which a seed falls, times `1 + fraction of seeds fallen`: above
/// any standing set's cost (a standing set 100x off in every term costs about 64).
pub const FALL_PENALTY: f64 = 1e3;
/// Initial simplex step in the unbounded coordinate `u` (rad): about a quarter of each
/// parameter's range near the middle of its bounds.
pub const INITIAL_STEP: f64 = 0.5;
/// Nelder-Mead stops when the standard deviation of the simplex's costs falls below this: 1e-4
/// is a 1% change in one log ratio, below the seed-to-seed spread of any metric.
pub const SD_TOLERANCE: f64 = 1e-4;
/// Default number of simulations of the seed set.
pub const DEFAULT_BUDGET: usize = 60;
/// Default number of seeds per evaluation.
pub const DEFAULT_FIT_SEEDS: usize = 10;
/// Largest budget accepted (a typo guard: 10000 evaluations of 10 NQR seeds is days).
pub const MAX_BUDGET: usize = 10_000;

/// A scenario parameter the fit can adjust.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitParam {
    /// The COP weight `q` (dimensionless), log scale.
    Q,
    /// The sensory and the motor delay (each, s; the loop delay is twice this), linear scale,
    /// rounded to whole steps of `dt`.
    Delay,
    /// The process-noise level `σ` (dimensionless, the scenario's noise input), log scale.
    Noise,
    /// The time constant of the band-limited torque noise, s, log scale (torque noise only).
    NoiseTau,
    /// The sensor-noise standard deviation (dimensionless), log scale.
    SensorNoise,
}

impl FitParam {
    /// Every parameter, in the order of their names.
    pub const ALL: [FitParam; 5] = [
        FitParam::Q,
        FitParam::Delay,
        FitParam::Noise,
        FitParam::NoiseTau,
        FitParam::SensorNoise,
    ];

    /// The name used by `--params` and in the reports.
    pub fn name(self) -> &'static str {
        match self {
            FitParam::Q => "q",
            FitParam::Delay => "delay",
            FitParam::Noise => "noise",
            FitParam::NoiseTau => "noise_tau",
            FitParam::SensorNoise => "sensor_noise",
        }
    }

    /// Unit of the value, in words.
    pub fn unit(self) -> &'static str {
        match self {
            FitParam::Q | FitParam::Noise | FitParam::SensorNoise => "dimensionless",
            FitParam::Delay | FitParam::NoiseTau => "s",
        }
    }

    /// Parse a name (as [`FitParam::name`]).
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name.trim())
            .ok_or_else(|| {
                SimError::invalid(
                    "params",
                    name,
                    format!(
                        "a comma-separated list of {}",
                        Self::ALL.map(|p| p.name()).join(", ")
                    ),
                )
            })
    }

    /// Whether the parameter is searched on a log scale.
    pub fn log_scale(self) -> bool {
        !matches!(self, FitParam::Delay)
    }

    /// Default bounds `(lo, hi)` for a scenario sampled at `dt_s`: `q` in [0.01, 1000]; the
    /// delay (each way) in [dt, 0.25] s (a loop delay up to 0.5 s, beyond every published
    /// estimate); `σ` in [1e-5, 0.1]; the torque-noise time constant in [0.01, 100] s (from
    /// white to a drift slower than a 60 s trial); the sensor noise in [1e-6, 0.1].
    pub fn default_bounds(self, dt_s: f64) -> (f64, f64) {
        match self {
            FitParam::Q => (0.01, 1000.0),
            FitParam::Delay => (dt_s, 0.25_f64.max(dt_s)),
            FitParam::Noise => (1e-5, 0.1),
            FitParam::NoiseTau => (0.01, 100.0),
            FitParam::SensorNoise => (1e-6, 0.1),
        }
    }

    /// The parameter's value in a scenario (the delay: the mean of sensory and motor).
    pub fn get(self, s: &Scenario) -> f64 {
        match self {
            FitParam::Q => s.controller.q,
            FitParam::Delay => 0.5 * (s.delays.sensory_s + s.delays.motor_s),
            FitParam::Noise => s.noise.sigma,
            FitParam::NoiseTau => s.noise.tau_s,
            FitParam::SensorNoise => s.noise.sensor_sigma,
        }
    }

    /// Set the parameter in a scenario (a delay rounded to whole steps of `dt`, at least one).
    pub fn set(self, s: &mut Scenario, v: f64) {
        match self {
            FitParam::Q => s.controller.q = v,
            FitParam::Delay => {
                let dt = s.timing.dt_s;
                let d = (v / dt).round().max(1.0) * dt;
                s.delays.sensory_s = d;
                s.delays.motor_s = d;
            }
            FitParam::Noise => s.noise.sigma = v,
            FitParam::NoiseTau => s.noise.tau_s = v,
            FitParam::SensorNoise => s.noise.sensor_sigma = v,
        }
    }
}

/// Parse `--params`: a comma-separated list of distinct names.
pub fn parse_params(list: &str) -> Result<Vec<FitParam>> {
    let mut out = Vec::new();
    for name in list.split(',').filter(|n| !n.trim().is_empty()) {
        let p = FitParam::parse(name)?;
        if out.contains(&p) {
            return Err(SimError::invalid(
                "params",
                list,
                format!("each parameter at most once ({} is repeated)", p.name()),
            ));
        }
        out.push(p);
    }
    if out.is_empty() {
        return Err(SimError::invalid(
            "params",
            list,
            "at least one of q, delay, noise, noise_tau, sensor_noise",
        ));
    }
    Ok(out)
}

/// Weights of the RMS and speed terms of the distance (the SDF term has weight 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveWeights {
    /// Weight `w_r` of `[ln(r_sim / r_rec)]²`. Default 1.
    pub rms: f64,
    /// Weight `w_v` of `[ln(v_sim / v_rec)]²`. Default 1.
    pub speed: f64,
}

impl Default for ObjectiveWeights {
    fn default() -> Self {
        Self {
            rms: 1.0,
            speed: 1.0,
        }
    }
}

/// Settings of [`fit`]; `Default` gives the documented defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// The parameters to fit. Default `q, delay, noise`.
    pub params: Vec<FitParam>,
    /// Bounds per parameter overriding [`FitParam::default_bounds`].
    pub bounds: Vec<(FitParam, f64, f64)>,
    /// Seeds per evaluation (`seed, seed + 1, ...` of the base scenario). Default 10.
    pub seeds: usize,
    /// Largest number of evaluations (simulations of the seed set). Default 60.
    pub budget: usize,
    /// Worker threads for the seeds of one evaluation (0: one per core). Default 0.
    pub threads: usize,
    /// Low-pass cutoff applied to recorded and simulated COP alike before any metric, Hz
    /// (`None`: no filter). Default 10 Hz, the Balance Data Set's.
    pub lowpass_hz: Option<f64>,
    /// Weights of the distance.
    pub weights: ObjectiveWeights,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            params: vec![FitParam::Q, FitParam::Delay, FitParam::Noise],
            bounds: Vec::new(),
            seeds: DEFAULT_FIT_SEEDS,
            budget: DEFAULT_BUDGET,
            threads: 0,
            lowpass_hz: Some(posture_metrics::BDS_LOWPASS_HZ),
            weights: ObjectiveWeights::default(),
        }
    }
}

/// One recorded trial: its AP COP.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedTrial {
    /// Its name (a file path).
    pub name: String,
    /// AP COP, m.
    pub ap_m: Vec<f64>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
}

/// The sway of one series as the fit sees it (after the low-pass filter).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwayFeatures {
    /// RMS about the mean, mm.
    pub rms_mm: f64,
    /// Range, mm.
    pub range_mm: f64,
    /// Mean speed, mm/s.
    pub mean_speed_mm_s: f64,
    /// Mean frequency (Welch), Hz.
    pub mean_freq_hz: f64,
    /// Collins-De Luca critical time, s (None when the fit is impossible).
    pub critical_time_s: Option<f64>,
    /// SDF at the critical point, mm².
    pub critical_msd_mm2: Option<f64>,
    /// The SDF on the comparison grid ([`sdf_grid_s`]), mm².
    pub sdf_grid_mm2: Vec<f64>,
}

/// The log-spaced lags of the SDF comparison, s.
pub fn sdf_grid_s() -> Vec<f64> {
    let (a, b) = (SDF_GRID_MIN_S.ln(), SDF_GRID_MAX_S.ln());
    (0..SDF_GRID_POINTS)
        .map(|i| (a + (b - a) * i as f64 / (SDF_GRID_POINTS - 1) as f64).exp())
        .collect()
}

/// The SDF at lag `tau` by interpolation between the sampled lags, linear in `log S` against
/// `log τ` (the SDF is a power law locally); below the first non-zero lag, the power law of
/// the first two.
pub(crate) fn sdf_at(curve: &SdfCurve, tau: f64) -> f64 {
    let lags = &curve.lags_s;
    let msd = &curve.msd_mm2;
    let floor = f64::MIN_POSITIVE;
    let i = lags.partition_point(|&l| l < tau).clamp(2, lags.len() - 1);
    let (l0, l1) = (lags[i - 1], lags[i]);
    let (s0, s1) = (msd[i - 1].max(floor), msd[i].max(floor));
    let w = (tau.ln() - l0.ln()) / (l1.ln() - l0.ln());
    (s0.ln() + w * (s1.ln() - s0.ln())).exp()
}

/// The sway features of an AP COP series `cop_m` (m) sampled at `rate_hz`, low-pass filtered
/// at `lowpass_hz` first when given.
///
/// # Errors
/// A series shorter than `SDF_GRID_MAX_S` plus one sample, or one a metric rejects.
pub fn sway_features(cop_m: &[f64], rate_hz: f64, lowpass_hz: Option<f64>) -> Result<SwayFeatures> {
    let filtered;
    let x = match lowpass_hz {
        Some(fc) => {
            filtered = lowpass_zero_phase(cop_m, rate_hz, fc)?;
            &filtered[..]
        }
        None => cop_m,
    };
    let dt = 1.0 / rate_hz;
    let record_s = (x.len().saturating_sub(1)) as f64 * dt;
    if record_s <= SDF_GRID_MAX_S {
        return Err(SimError::invalid(
            "recording",
            format!("{record_s} s"),
            format!("longer than the SDF comparison's longest lag, {SDF_GRID_MAX_S} s"),
        ));
    }
    let ax = cop_axis_metrics(x, rate_hz)?;
    let curve = stabilogram_diffusion(x, dt, SDF_GRID_MAX_S)?;
    let fit = fit_sdf_default(&curve).ok();
    Ok(SwayFeatures {
        rms_mm: ax.rms_mm,
        range_mm: ax.range_mm,
        mean_speed_mm_s: ax.mean_speed_mm_s,
        mean_freq_hz: ax.mean_freq_hz,
        critical_time_s: fit.map(|f| f.critical_time_s),
        critical_msd_mm2: fit.map(|f| f.critical_msd_mm2),
        sdf_grid_mm2: sdf_grid_s().iter().map(|&t| sdf_at(&curve, t)).collect(),
    })
}

/// Mean and standard deviation (`n - 1`; 0 for one value) of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Number of values.
    pub n: usize,
}

impl MeanSd {
    /// Of `values` (None when empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Self { mean, sd, n })
    }
}

/// Summary statistics of a set of [`SwayFeatures`] (trials or seeds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureStats {
    /// AP RMS, mm.
    pub rms_mm: MeanSd,
    /// AP range, mm.
    pub range_mm: MeanSd,
    /// AP mean speed, mm/s.
    pub mean_speed_mm_s: MeanSd,
    /// AP mean frequency, Hz.
    pub mean_freq_hz: MeanSd,
    /// Critical time of the SDF fit, s (over the series where it exists).
    pub critical_time_s: Option<MeanSd>,
    /// SDF at the critical point, mm².
    pub critical_msd_mm2: Option<MeanSd>,
    /// Mean SDF on the comparison grid, mm².
    pub sdf_mean_mm2: Vec<f64>,
    /// Smallest and largest SDF of the set at each grid lag, mm² (the band of a figure).
    pub sdf_min_mm2: Vec<f64>,
    /// See `sdf_min_mm2`.
    pub sdf_max_mm2: Vec<f64>,
}

impl FeatureStats {
    /// Of a non-empty set.
    fn of(f: &[SwayFeatures]) -> Self {
        let col = |g: &dyn Fn(&SwayFeatures) -> f64| -> MeanSd {
            MeanSd::of(&f.iter().map(g).collect::<Vec<_>>()).expect("non-empty")
        };
        let opt = |g: &dyn Fn(&SwayFeatures) -> Option<f64>| -> Option<MeanSd> {
            MeanSd::of(&f.iter().filter_map(g).collect::<Vec<_>>())
        };
        let g = SDF_GRID_POINTS;
        let at = |i: usize| f.iter().map(move |x| x.sdf_grid_mm2[i]);
        Self {
            rms_mm: col(&|x| x.rms_mm),
            range_mm: col(&|x| x.range_mm),
            mean_speed_mm_s: col(&|x| x.mean_speed_mm_s),
            mean_freq_hz: col(&|x| x.mean_freq_hz),
            critical_time_s: opt(&|x| x.critical_time_s),
            critical_msd_mm2: opt(&|x| x.critical_msd_mm2),
            sdf_mean_mm2: (0..g)
                .map(|i| at(i).sum::<f64>() / f.len() as f64)
                .collect(),
            sdf_min_mm2: (0..g)
                .map(|i| at(i).fold(f64::INFINITY, f64::min))
                .collect(),
            sdf_max_mm2: (0..g)
                .map(|i| at(i).fold(f64::NEG_INFINITY, f64::max))
                .collect(),
        }
    }
}

/// The terms of the distance at one parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveTerms {
    /// `(1/G) Σ [ln S_sim - ln S_rec]²`.
    pub sdf: f64,
    /// `[ln(r_sim / r_rec)]²` (unweighted).
    pub rms: f64,
    /// `[ln(v_sim / v_rec)]²` (unweighted).
    pub speed: f64,
}

/// The distance between simulated and recorded feature statistics.
pub fn objective(
    sim: &FeatureStats,
    rec: &FeatureStats,
    w: &ObjectiveWeights,
) -> (f64, ObjectiveTerms) {
    let sq = |a: f64, b: f64| {
        (a.max(f64::MIN_POSITIVE) / b.max(f64::MIN_POSITIVE))
            .ln()
            .powi(2)
    };
    let sdf = sim
        .sdf_mean_mm2
        .iter()
        .zip(&rec.sdf_mean_mm2)
        .map(|(&a, &b)| sq(a, b))
        .sum::<f64>()
        / SDF_GRID_POINTS as f64;
    let terms = ObjectiveTerms {
        sdf,
        rms: sq(sim.rms_mm.mean, rec.rms_mm.mean),
        speed: sq(sim.mean_speed_mm_s.mean, rec.mean_speed_mm_s.mean),
    };
    (terms.sdf + w.rms * terms.rms + w.speed * terms.speed, terms)
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedParam {
    /// Its name ([`FitParam::name`]).
    pub name: String,
    /// Fitted value (a delay: whole steps of dt).
    pub value: f64,
    /// Starting value (the base scenario's, clamped into the bounds).
    pub start: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Unit.
    pub unit: String,
    /// Whether the fitted value lies within 1% of the bounds' range of a bound (of the range
    /// of `ln p` for a log-scale parameter): the bound, not the data, may have decided it.
    pub at_bound: bool,
}

/// Joint-angle standard deviations of the fitted scenario, deg (mean over seeds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointSds {
    /// Ankle.
    pub ankle_sd_deg: f64,
    /// Hip.
    pub hip_sd_deg: f64,
}

/// What [`fit`] found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The fitted parameters.
    pub params: Vec<FittedParam>,
    /// The distance at the fitted parameters.
    pub objective: f64,
    /// Its terms.
    pub objective_terms: ObjectiveTerms,
    /// The distance at the starting point.
    pub start_objective: f64,
    /// Evaluations (simulations of the seed set) used.
    pub evaluations: usize,
    /// Why the search ended: `converged` (simplex costs within [`SD_TOLERANCE`]), `budget`
    /// or `interrupted`.
    pub termination: String,
    /// Seeds per evaluation.
    pub seeds: usize,
    /// The low-pass cutoff applied to both sides, Hz.
    pub lowpass_hz: Option<f64>,
    /// The trials fitted.
    pub trials: Vec<String>,
    /// Their features (mean and spread over trials).
    pub recorded: FeatureStats,
    /// The fitted scenario's features (mean and spread over seeds).
    pub fitted: FeatureStats,
    /// The fitted scenario's joint-angle SDs (the recordings have none to compare with).
    pub fitted_joints: JointSds,
    /// Seeds of the fitted evaluation at which the body fell (0 for a valid fit).
    pub fitted_falls: usize,
    /// The comparison grid's lags, s.
    pub sdf_grid_s: Vec<f64>,
    /// The fitted scenario (the base with the fitted values), ready for `simulate --scenario`.
    pub scenario: Scenario,
}

/// Progress of a fit: evaluations so far, the budget, and the best distance so far.
pub type FitProgress<'a> = &'a (dyn Fn(usize, usize, f64) + Sync);

/// One evaluation's outcome.
#[derive(Clone)]
struct Evaluation {
    cost: f64,
    terms: Option<ObjectiveTerms>,
    stats: Option<FeatureStats>,
    joints: Option<JointSds>,
    falls: usize,
}

/// A recorder that keeps only the AP COP, m (the fit's runs and the reproduction study's).
#[derive(Default)]
pub(crate) struct CopOnly(pub(crate) Vec<f64>);

impl Recorder for CopOnly {
    fn record(&mut self, s: &StepRecord) -> std::result::Result<(), String> {
        self.0.push(s.cop_m);
        Ok(())
    }
}

/// Run `scenario` with seeds `seed, seed + 1, ..., + n - 1` on `pool`, keeping each run's
/// summary and COP (the seed set of one evaluation, and of [`scenario_features`]).
pub(crate) fn run_seeds(
    pool: &rayon::ThreadPool,
    scenario: &Scenario,
    n: usize,
    stop: Option<&AtomicBool>,
) -> Result<Vec<(RunSummary, Vec<f64>)>> {
    pool.install(|| {
        (0..n as u64)
            .into_par_iter()
            .map(|i| {
                let sc = Scenario {
                    seed: scenario.seed.wrapping_add(i),
                    ..scenario.clone()
                };
                let mut rec = CopOnly::default();
                let summary = run(&sc, &mut rec, stop)?;
                Ok((summary, rec.0))
            })
            .collect()
    })
}

/// Mean joint-angle SDs of a non-empty set of runs.
fn mean_joint_sds<'r>(runs: impl ExactSizeIterator<Item = &'r RunSummary> + Clone) -> JointSds {
    let n = runs.len() as f64;
    JointSds {
        ankle_sd_deg: runs.clone().map(|r| r.metrics.ankle.sd_deg).sum::<f64>() / n,
        hip_sd_deg: runs.map(|r| r.metrics.hip.sd_deg).sum::<f64>() / n,
    }
}

/// A worker pool of `threads` threads (0: one per core).
pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::invalid("threads", threads, e.to_string()))
}

struct Search<'a> {
    base: &'a Scenario,
    params: &'a [FitParam],
    bounds: Vec<(f64, f64)>,
    settings: &'a FitSettings,
    recorded: &'a FeatureStats,
    pool: rayon::ThreadPool,
    stop: Option<&'a AtomicBool>,
    progress: FitProgress<'a>,
    state: Mutex<SearchState>,
}

#[derive(Default)]
struct SearchState {
    evaluations: usize,
    cache: HashMap<Vec<u64>, Evaluation>,
    best: Option<(Vec<f64>, Evaluation)>,
    first_error: Option<SimError>,
    out_of_budget: bool,
    interrupted: bool,
}

/// Marker error that ends argmin's run when the budget is spent or the fit is interrupted
/// (the search keeps its own best point, so nothing is lost).
#[derive(Debug)]
struct EndSearch;
impl std::fmt::Display for EndSearch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("end of the search")
    }
}
impl std::error::Error for EndSearch {}

impl Search<'_> {
    fn values(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.params)
            .zip(&self.bounds)
            .map(|((&ui, p), &(lo, hi))| {
                let s = 0.5 * (1.0 + ui.sin());
                if p.log_scale() {
                    (lo.ln() + s * (hi.ln() - lo.ln())).exp()
                } else {
                    lo + s * (hi - lo)
                }
            })
            .collect()
    }

    fn unbounded(&self, values: &[f64]) -> Vec<f64> {
        values
            .iter()
            .zip(self.params)
            .zip(&self.bounds)
            .map(|((&v, p), &(lo, hi))| {
                let s = if p.log_scale() {
                    (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
                } else {
                    (v - lo) / (hi - lo)
                };
                (2.0 * s.clamp(0.0, 1.0) - 1.0).asin()
            })
            .collect()
    }

    fn scenario(&self, values: &[f64]) -> Scenario {
        let mut s = self.base.clone();
        for (p, &v) in self.params.iter().zip(values) {
            p.set(&mut s, v);
        }
        s
    }

    /// Simulate the seed set at a scenario (no caching, no counting).
    fn simulate(&self, s: &Scenario) -> Result<Evaluation> {
        s.validate()?;
        let n = self.settings.seeds;
        let runs = run_seeds(&self.pool, s, n, self.stop)?;
        let falls = runs.iter().filter(|(r, _)| r.fell).count();
        if falls > 0 {
            return Ok(Evaluation {
                cost: FALL_PENALTY * (1.0 + falls as f64 / n as f64),
                terms: None,
                stats: None,
                joints: None,
                falls,
            });
        }
        let rate = 1.0 / s.timing.dt_s;
        let features = runs
            .iter()
            .map(|(_, cop)| sway_features(cop, rate, self.settings.lowpass_hz))
            .collect::<Result<Vec<_>>>()?;
        let stats = FeatureStats::of(&features);
        let (cost, terms) = objective(&stats, self.recorded, &self.settings.weights);
        Ok(Evaluation {
            cost,
            terms: Some(terms),
            stats: Some(stats),
            joints: Some(mean_joint_sds(runs.iter().map(|(r, _)| r))),
            falls,
        })
    }

    /// The cost at `values`: cached, counted against the budget.
    fn evaluate(&self, values: &[f64]) -> std::result::Result<Evaluation, EndSearch> {
        let s = self.scenario(values);
        let key: Vec<u64> = self.params.iter().map(|p| p.get(&s).to_bits()).collect();
        {
            let mut st = self.state.lock().expect("fit state");
            if let Some(e) = st.cache.get(&key) {
                return Ok(e.clone());
            }
            if st.evaluations >= self.settings.budget {
                st.out_of_budget = true;
                return Err(EndSearch);
            }
            if self.stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
                st.interrupted = true;
                return Err(EndSearch);
            }
        }
        let e = match self.simulate(&s) {
            Ok(e) => e,
            Err(err) => {
                let mut st = self.state.lock().expect("fit state");
                st.first_error.get_or_insert(err);
                return Err(EndSearch);
            }
        };
        let mut st = self.state.lock().expect("fit state");
        if self.stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
            // A run stopped part-way is not a valid evaluation.
            st.interrupted = true;
            return Err(EndSearch);
        }
        st.evaluations += 1;
        st.cache.insert(key, e.clone());
        let better = st.best.as_ref().is_none_or(|(_, b)| e.cost < b.cost);
        if better {
            st.best = Some((values.to_vec(), e.clone()));
        }
        let best = st.best.as_ref().map_or(e.cost, |(_, b)| b.cost);
        (self.progress)(st.evaluations, self.settings.budget, best);
        Ok(e)
    }
}

/// The cost function argmin sees: the search, by reference (it keeps its own state).
struct Problem<'s, 'a>(&'s Search<'a>);

impl CostFunction for Problem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let values = self.0.values(u);
        self.0
            .evaluate(&values)
            .map(|e| e.cost)
            .map_err(argmin::core::Error::new)
    }
}

fn check_settings(base: &Scenario, settings: &FitSettings, trials: &[RecordedTrial]) -> Result<()> {
    if trials.is_empty() {
        return Err(SimError::invalid(
            "recordings",
            "none",
            "at least one recorded trial",
        ));
    }
    crate::limits::check_seeds("seeds", settings.seeds as u64)?;
    crate::limits::check_threads("threads", settings.threads as u64)?;
    if !(1..=MAX_BUDGET).contains(&settings.budget) {
        return Err(SimError::invalid(
            "budget",
            settings.budget,
            format!("a whole number of evaluations in [1, {MAX_BUDGET}]"),
        ));
    }
    if settings.params.is_empty() {
        return Err(SimError::invalid(
            "params",
            "none",
            "at least one parameter",
        ));
    }
    if settings.params.contains(&FitParam::NoiseTau) && base.noise.input != NoiseInput::Torque {
        return Err(SimError::invalid(
            "params",
            "noise_tau",
            "noise_tau only with torque noise (--noise-input torque): state noise is white",
        ));
    }
    for w in [
        ("rms weight", settings.weights.rms),
        ("speed weight", settings.weights.speed),
    ] {
        if !(w.1.is_finite() && w.1 >= 0.0) {
            return Err(SimError::invalid(w.0, w.1, "a finite number >= 0"));
        }
    }
    let rate = 1.0 / base.timing.dt_s;
    for t in trials {
        if (t.rate_hz - rate).abs() > 1e-6 * rate {
            return Err(SimError::invalid(
                "recording rate",
                format!("{} Hz ({})", t.rate_hz, t.name),
                format!("the simulation's rate 1/dt = {rate} Hz (set the scenario's dt to 1/rate)"),
            ));
        }
    }
    for &(p, lo, hi) in &settings.bounds {
        let ok = lo.is_finite() && hi.is_finite() && lo < hi && (!p.log_scale() || lo > 0.0);
        if !ok {
            return Err(SimError::invalid(
                format!("bounds of {}", p.name()),
                format!("{lo}:{hi}"),
                "finite LO < HI (LO > 0 for a log-scale parameter)",
            ));
        }
    }
    Ok(())
}

/// Fit `settings.params` of `base` to the recorded trials (see the [module](self) docs for the
/// features, the distance and the search). Each simulated run lasts as long as the longest
/// trial; `base.timing.dt_s` must equal one sample of the recordings.
///
/// `progress` is called after each evaluation; `stop` (set from a Ctrl-C handler) ends the
/// search after the evaluation in progress, and the report then says `interrupted`.
///
/// # Errors
/// Bad settings or recordings ([`SimError::InvalidParameter`] naming them); a simulation or a
/// metric that fails; a search that finds no parameter set at which every seed stands within
/// its budget (the error says so, with the best fall fraction).
pub fn fit(
    base: &Scenario,
    trials: &[RecordedTrial],
    settings: &FitSettings,
    progress: FitProgress<'_>,
    stop: Option<&AtomicBool>,
) -> Result<FitReport> {
    check_settings(base, settings, trials)?;
    let recorded = recorded_features(trials, settings.lowpass_hz)?;
    let longest = trials.iter().map(|t| t.ap_m.len()).max().unwrap_or(0);
    let mut base = base.clone();
    base.timing.duration_s = longest as f64 * base.timing.dt_s;
    base.validate()?;
    let params = settings.params.clone();
    let bounds: Vec<(f64, f64)> = params
        .iter()
        .map(|&p| {
            settings
                .bounds
                .iter()
                .find(|b| b.0 == p)
                .map_or_else(|| p.default_bounds(base.timing.dt_s), |b| (b.1, b.2))
        })
        .collect();
    let pool = pool(settings.threads)?;
    let search = Search {
        base: &base,
        params: &params,
        bounds,
        settings,
        recorded: &recorded,
        pool,
        stop,
        progress,
        state: Mutex::new(SearchState::default()),
    };
    let start: Vec<f64> = params
        .iter()
        .zip(&search.bounds)
        .map(|(p, &(lo, hi))| p.get(&base).clamp(lo, hi))
        .collect();
    let u0 = search.unbounded(&start);
    let mut simplex = vec![u0.clone()];
    for i in 0..u0.len() {
        let mut v = u0.clone();
        // Step towards the inside of the range from a point on a bound.
        v[i] += if u0[i] > 0.0 {
            -INITIAL_STEP
        } else {
            INITIAL_STEP
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex.clone())
        .with_sd_tolerance(SD_TOLERANCE)
        .map_err(|e| SimError::invalid("fit", "settings", e.to_string()))?;
    let start_cost = search.evaluate(&start).ok().map(|e| e.cost);
    // Evaluate the initial simplex here: argmin's Nelder-Mead unwraps the costs of its
    // initial simplex, so none of them may be an error there (a spent budget, a failed run or
    // Ctrl-C). Cached, so argmin's own evaluation of them costs nothing.
    let simplex_ready = simplex
        .iter()
        .all(|u| search.evaluate(&search.values(u)).is_ok());
    let outcome = if simplex_ready {
        Executor::new(Problem(&search), solver)
            .configure(|s| s.max_iters(settings.budget as u64 * 4))
            .run()
            .map(|_| ())
    } else {
        Ok(())
    };
    let state = std::mem::take(&mut *search.state.lock().expect("fit state"));
    if let Some(e) = state.first_error {
        return Err(e);
    }
    let termination = if state.interrupted {
        "interrupted"
    } else if state.out_of_budget {
        "budget"
    } else {
        match outcome {
            Ok(_) => "converged",
            Err(e) if e.downcast_ref::<EndSearch>().is_some() => "budget",
            Err(e) => return Err(SimError::invalid("fit", "search", e.to_string())),
        }
    };
    let Some((best_values, best)) = state.best else {
        return Err(SimError::invalid(
            "fit",
            "interrupted",
            "at least one completed evaluation",
        ));
    };
    let (Some(stats), Some(terms), Some(joints)) = (best.stats, best.terms, best.joints) else {
        return Err(SimError::invalid(
            "fit",
            format!(
                "every one of {} parameter sets tried makes a seed fall",
                state.evaluations
            ),
            "a parameter set at which the body stands (widen the bounds, or start from a standing scenario)",
        ));
    };
    let scenario = Scenario {
        perturbation: Vec::new(),
        ..search.scenario(&best_values)
    };
    let fitted_params = params
        .iter()
        .zip(&search.bounds)
        .zip(&start)
        .map(|((&p, &(lo, hi)), &s0)| {
            let v = p.get(&scenario);
            FittedParam {
                name: p.name().into(),
                value: v,
                start: s0,
                lo,
                hi,
                unit: p.unit().into(),
                at_bound: {
                    let (a, b, x) = if p.log_scale() {
                        (lo.ln(), hi.ln(), v.ln())
                    } else {
                        (lo, hi, v)
                    };
                    (x - a).abs() <= 0.01 * (b - a) || (b - x).abs() <= 0.01 * (b - a)
                },
            }
        })
        .collect();
    Ok(FitReport {
        params: fitted_params,
        objective: best.cost,
        objective_terms: terms,
        start_objective: start_cost.unwrap_or(f64::NAN),
        evaluations: state.evaluations,
        termination: termination.into(),
        seeds: settings.seeds,
        lowpass_hz: settings.lowpass_hz,
        trials: trials.iter().map(|t| t.name.clone()).collect(),
        recorded,
        fitted: stats,
        fitted_joints: joints,
        fitted_falls: best.falls,
        sdf_grid_s: sdf_grid_s(),
        scenario,
    })
}

/// The features of `scenario` over `seeds` seeds (`seed, seed + 1, ...`), filtered as a fit
/// filters them: to check a fitted scenario with more seeds than the fit used, or to set any
/// scenario beside recordings. Runs that fall are excluded from the statistics and counted.
///
/// # Errors
/// As [`crate::run`]; an error if every seed falls.
pub fn scenario_features(
    scenario: &Scenario,
    seeds: usize,
    threads: usize,
    lowpass_hz: Option<f64>,
) -> Result<(FeatureStats, JointSds, usize)> {
    crate::limits::check_seeds("seeds", seeds as u64)?;
    crate::limits::check_threads("threads", threads as u64)?;
    scenario.validate()?;
    let runs = run_seeds(&pool(threads)?, scenario, seeds, None)?;
    let standing: Vec<_> = runs.iter().filter(|(r, _)| !r.fell).collect();
    let falls = runs.len() - standing.len();
    if standing.is_empty() {
        return Err(SimError::invalid(
            "scenario",
            format!("{seeds} seeds"),
            "at least one seed that stands",
        ));
    }
    let rate = 1.0 / scenario.timing.dt_s;
    let features = standing
        .iter()
        .map(|(_, cop)| sway_features(cop, rate, lowpass_hz))
        .collect::<Result<Vec<_>>>()?;
    let joints = mean_joint_sds(standing.iter().map(|(r, _)| r));
    Ok((FeatureStats::of(&features), joints, falls))
}

/// The recorded side of a fit alone: the feature statistics of trials, filtered as a fit
/// filters them.
///
/// # Errors
/// As [`sway_features`], naming the trial.
pub fn recorded_features(
    trials: &[RecordedTrial],
    lowpass_hz: Option<f64>,
) -> Result<FeatureStats> {
    if trials.is_empty() {
        return Err(SimError::invalid(
            "recordings",
            "none",
            "at least one recorded trial",
        ));
    }
    let f = trials
        .iter()
        .map(|t| {
            sway_features(&t.ap_m, t.rate_hz, lowpass_hz).map_err(|e| match e {
                SimError::InvalidParameter { name, value, valid } => SimError::InvalidParameter {
                    name: format!("{name} of {}", t.name),
                    value,
                    valid,
                },
                e => e,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(FeatureStats::of(&f))
}
