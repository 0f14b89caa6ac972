//! The summary of a run: falls, the predictability floor, metrics and solver statistics.

use posture_metrics::{self as metrics, CopAxisMetrics, JointMetrics, SdfCurve, SdfFit};
use posture_mpc::{Backend, ControlStatus};
use serde::{Deserialize, Serialize};

use nalgebra::{Vector2, Vector4};

use crate::error::Result;
use crate::floor::{PredictabilityFloor, Standable};
use crate::scenario::{BaseOfSupport, ControllerKind};

/// Why a run ended before its duration (ARCHITECTURE.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallKind {
    /// The COP left the base of support (heel to toe), on either plant.
    Support,
    /// An angle passed the body's joint limits (nonlinear plant).
    Angle,
    /// The linear model's state left any meaningful range (|angle| > π).
    Diverged,
}

/// The sentence a fallen run's summary carries when its predictability floor exceeds the
/// small-angle range: no controller could have stood, and what would have been standable.
pub fn unstandable_sentence(floor: &PredictabilityFloor, st: &Standable, kind: FallKind) -> String {
    let delay = match st.max_delay_each_s {
        Some(d) if d > 0.0 => format!("a delay of at most {d:.3} s each way at this noise"),
        Some(_) => {
            "no delay at all at this noise (one sampling interval each way already exceeds it)"
                .to_string()
        }
        None => "not even zero delay at this noise".to_string(),
    };
    let kind = match kind {
        FallKind::Support => "support",
        FallKind::Angle => "angle",
        FallKind::Diverged => "diverged",
    };
    format!(
        "fell ({kind}); no controller could have stood: the predictability floor is {:.1} deg (ankle) / {:.1} deg (hip), beyond the small-angle range; a floor of {} deg needs a noise of at most {:.2e} at these delays, or {delay}",
        floor.ankle, floor.hip, st.target_deg, st.max_noise
    )
}

/// Sway and COP metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Ankle (`θ1`) metrics with the ankle torque.
    pub ankle: JointMetrics,
    /// Hip (`θ2`) metrics with the hip torque.
    pub hip: JointMetrics,
    /// AP COP RMS (about the mean), range, mean speed and mean frequency: the same
    /// definitions as for force-plate recordings (`posture_metrics::cop_axis_metrics`).
    pub cop: CopAxisMetrics,
    /// Two-region fit of the stabilogram diffusion function (absent when the run is too short
    /// to fit it).
    pub sdf: Option<SdfFit>,
}

/// Solver statistics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverStats {
    /// The controller's kind (`"nqr"`, `"lqr"` or `"lqg"` in JSON, as in the scenario; the
    /// LQR with muscle activation is `"lqr"`).
    pub controller: ControllerKind,
    /// Mean Newton iterations per step (0 for the LQR).
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub newton_iterations_mean: f64,
    /// Steps at which Newton failed and Clarabel was used.
    pub fallbacks: usize,
    /// Mean wall-clock time of the controller per step, µs.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub time_per_step_us: f64,
    /// Longest controller time of one step, µs.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub max_time_per_step_us: f64,
}

/// What a run produced besides the per-step records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Steps simulated (and recorded).
    pub steps: usize,
    /// The body fell (or the linear model diverged); the run stopped there.
    pub fell: bool,
    /// Time of the fall, s.
    pub fell_at_s: Option<f64>,
    /// Which kind of fall.
    pub fall_kind: Option<FallKind>,
    /// Why it fell, in words.
    pub fall_reason: Option<String>,
    /// The metrics are those of the samples before this time, s (the whole run when it did
    /// not fall; the fall's sample is excluded).
    pub metrics_until_s: f64,
    /// The predictability floor of the scenario, per joint, deg (see [`crate::floor`]).
    pub predictability_floor_deg: PredictabilityFloor,
    /// For a fall whose floor exceeds the small-angle range: that no controller could have
    /// stood, and what would have been standable.
    pub floor_verdict: Option<String>,
    /// Whether the COP leaving the foot ended the run (`ignore`: the linear plant went on).
    pub base_of_support: BaseOfSupport,
    /// First time an angle left the small-angle range (linear plant), s.
    pub left_small_angle_range_at_s: Option<f64>,
    /// The run was stopped from outside before its end (for example Ctrl-C).
    pub truncated: bool,
    /// Metrics.
    pub metrics: Metrics,
    /// The SDF curve itself (lags and mean squared displacement).
    #[serde(skip)]
    pub sdf_curve: Option<SdfCurve>,
    /// Solver statistics.
    pub solver: SolverStats,
    /// Response metrics, one per perturbation of the scenario (absent when it has none; see
    /// [`crate::response`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<Vec<crate::response::PerturbationResponse>>,
}

/// The columns the summary metrics need.
pub(crate) struct Columns {
    th1: Vec<f64>,
    th2: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    cop: Vec<f64>,
}

impl Columns {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            th1: Vec::with_capacity(n),
            th2: Vec::with_capacity(n),
            u1: Vec::with_capacity(n),
            u2: Vec::with_capacity(n),
            cop: Vec::with_capacity(n),
        }
    }
    pub(crate) fn len(&self) -> usize {
        self.cop.len()
    }
    pub(crate) fn push(&mut self, x: &Vector4<f64>, u: &Vector2<f64>, cop: f64) {
        self.th1.push(x[0]);
        self.th2.push(x[1]);
        self.u1.push(u[0]);
        self.u2.push(u[1]);
        self.cop.push(cop);
    }
    /// Response metrics of each perturbation over the samples kept (those before a fall).
    pub(crate) fn responses(
        &self,
        perturbations: &[crate::perturbation::Perturbation],
        cop_rest_m: f64,
        dt_s: f64,
    ) -> Vec<crate::response::PerturbationResponse> {
        crate::response::responses(
            perturbations,
            &self.th1,
            &self.th2,
            &self.cop,
            cop_rest_m,
            dt_s,
        )
    }
    pub(crate) fn metrics(&self, dt_s: f64) -> Result<(Metrics, Option<SdfCurve>)> {
        if self.cop.is_empty() {
            // Stopped before the first step: there is nothing to measure (NaN, null in JSON).
            let nan = JointMetrics {
                mean_abs_deg: f64::NAN,
                l2_over_n_deg: f64::NAN,
                max_abs_deg: f64::NAN,
                rms_deg: f64::NAN,
                energy_j: f64::NAN,
                sd_deg: f64::NAN,
            };
            let cop = CopAxisMetrics {
                rms_mm: f64::NAN,
                range_mm: f64::NAN,
                mean_speed_mm_s: f64::NAN,
                mean_freq_hz: f64::NAN,
            };
            return Ok((
                Metrics {
                    ankle: nan,
                    hip: nan,
                    cop,
                    sdf: None,
                },
                None,
            ));
        }
        let ankle = metrics::joint_metrics(&self.th1, &self.u1)?;
        let hip = metrics::joint_metrics(&self.th2, &self.u2)?;
        let cop = cop_axis(&self.cop, dt_s)?;
        let duration = self.cop.len() as f64 * dt_s;
        let max_lag = metrics::max_lag_for_record(duration);
        let (sdf, curve) = match metrics::stabilogram_diffusion(&self.cop, dt_s, max_lag) {
            Ok(curve) => (metrics::fit_sdf_default(&curve).ok(), Some(curve)),
            Err(_) => (None, None),
        };
        Ok((
            Metrics {
                ankle,
                hip,
                cop,
                sdf,
            },
            curve,
        ))
    }
}

#[derive(Default)]
pub(crate) struct SolverAccumulator {
    steps: usize,
    newton_iterations: usize,
    fallbacks: usize,
    time_s: f64,
    max_time_s: f64,
}

impl SolverAccumulator {
    pub(crate) fn add(&mut self, s: &ControlStatus) {
        self.steps += 1;
        if s.backend == Backend::Newton || s.fell_back {
            self.newton_iterations += if s.backend == Backend::Newton {
                s.iterations
            } else {
                0
            };
        }
        if s.fell_back {
            self.fallbacks += 1;
        }
        self.time_s += s.time_s;
        self.max_time_s = self.max_time_s.max(s.time_s);
    }
    pub(crate) fn finish(&self, controller: ControllerKind) -> SolverStats {
        let n = self.steps.max(1) as f64;
        SolverStats {
            controller,
            newton_iterations_mean: self.newton_iterations as f64 / n,
            fallbacks: self.fallbacks,
            time_per_step_us: 1e6 * self.time_s / n,
            max_time_per_step_us: 1e6 * self.max_time_s,
        }
    }
}

/// AP COP metrics of a run; mean frequency needs at least 3 samples (NaN, `null` in JSON,
/// for shorter runs).
fn cop_axis(cop: &[f64], dt_s: f64) -> Result<CopAxisMetrics> {
    if cop.len() >= 3 {
        return Ok(metrics::cop_axis_metrics(cop, 1.0 / dt_s)?);
    }
    let m = metrics::cop_metrics(cop)?;
    Ok(CopAxisMetrics {
        rms_mm: m.rms_mm,
        range_mm: m.range_mm,
        mean_speed_mm_s: if cop.len() >= 2 {
            metrics::mean_speed_mm_s(cop, 1.0 / dt_s)?
        } else {
            f64::NAN
        },
        mean_freq_hz: f64::NAN,
    })
}
