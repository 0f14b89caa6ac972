//! Time courses reduced for the figures while a run is simulated or read: [`Envelope`], the
//! min/max envelope of a series computed one sample at a time, and [`PlotBuilder`], the
//! [`PlotData`] of a run built step by step (a [`Recorder`]), so that drawing a run of any
//! length (a 24 h run has 8.6 million steps) takes memory of the order of
//! [`MAX_DRAWN_POINTS`], not of the run.

use posture_sim::{Recorder, RunSummary, Scenario, StepRecord};

use super::{active_intervals, PlotData, MAX_DRAWN_POINTS};
use crate::scenario_view;

/// The min/max envelope of a series, one sample at a time: the samples in buckets of
/// `bucket` consecutive samples, of each bucket its first minimum and first maximum, in time
/// order (one point when they are the same sample). With `bucket` =
/// `n.div_ceil(MAX_DRAWN_POINTS / 2)` for `n` samples these are exactly the points of the
/// renderer's [`super::svg::envelope`] of the whole series; with `bucket` = 1 every
/// sample.
#[derive(Debug, Clone)]
pub struct Envelope {
    bucket: usize,
    in_bucket: usize,
    lo: (usize, f64, f64),
    hi: (usize, f64, f64),
    seen: usize,
    points: Vec<(f64, f64)>,
}

impl Envelope {
    /// The envelope of a series of about `n` samples: buckets of `n.div_ceil(MAX_DRAWN_POINTS
    /// / 2)` samples (at least 1), so at most [`MAX_DRAWN_POINTS`] points for `n` samples or
    /// fewer.
    pub fn for_samples(n: usize) -> Self {
        let bucket = if n <= MAX_DRAWN_POINTS {
            1
        } else {
            n.div_ceil(MAX_DRAWN_POINTS / 2)
        };
        Self {
            bucket,
            in_bucket: 0,
            lo: (0, 0.0, 0.0),
            hi: (0, 0.0, 0.0),
            seen: 0,
            points: Vec::new(),
        }
    }

    /// Add the sample `v` at time `t`.
    pub fn push(&mut self, t: f64, v: f64) {
        let i = self.seen;
        self.seen += 1;
        if self.in_bucket == 0 {
            self.lo = (i, t, v);
            self.hi = (i, t, v);
        } else {
            if v < self.lo.2 {
                self.lo = (i, t, v);
            }
            if v > self.hi.2 {
                self.hi = (i, t, v);
            }
        }
        self.in_bucket += 1;
        if self.in_bucket == self.bucket {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.in_bucket == 0 {
            return;
        }
        let (a, b) = if self.lo.0 <= self.hi.0 {
            (self.lo, self.hi)
        } else {
            (self.hi, self.lo)
        };
        self.points.push((a.1, a.2));
        if b.0 != a.0 {
            self.points.push((b.1, b.2));
        }
        self.in_bucket = 0;
    }

    /// The envelope's points `(t, v)`, in time order.
    pub fn finish(mut self) -> Vec<(f64, f64)> {
        self.flush();
        self.points
    }
}

/// The [`PlotData`] of a run built one step at a time (a [`Recorder`]: `simulate --plot`
/// beside the other outputs; `plot` while it reads the MCAP file).
#[derive(Debug, Clone)]
pub struct PlotBuilder {
    data: PlotData,
    series: [Envelope; 6],
    steps: usize,
}

impl PlotBuilder {
    /// For a run of `scenario`, sized for its planned number of steps (a run that falls or
    /// is interrupted has fewer: its envelope then has fewer points, every extreme kept).
    pub fn new(scenario: &Scenario) -> Self {
        Self::with_steps(scenario, scenario.steps())
    }

    /// For a run of `scenario` of about `steps` steps.
    pub fn with_steps(scenario: &Scenario, steps: usize) -> Self {
        let data = PlotData {
            scenario_line: scenario_view::describe(scenario),
            show_linear_cop: scenario_view::nonlinear_plant(scenario),
            t_last_s: f64::NAN,
            perturbed: active_intervals(
                scenario_view::perturbations(scenario),
                scenario_view::duration_s(scenario),
            ),
            ..PlotData::default()
        };
        Self {
            data,
            series: std::array::from_fn(|_| Envelope::for_samples(steps)),
            steps: 0,
        }
    }

    /// Add one step.
    pub fn push(&mut self, r: &StepRecord) {
        let t = r.t_s;
        let values = [
            r.state[0].to_degrees(),
            r.state[1].to_degrees(),
            r.torque[0],
            r.torque[1],
            r.cop_m,
            r.cop_linear_m,
        ];
        for (e, v) in self.series.iter_mut().zip(values) {
            e.push(t, v);
        }
        self.data.t_last_s = t;
        self.steps += 1;
    }

    /// Steps added.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The figures' data, with the run's `summary` (metrics, SDF and its fit).
    pub fn finish(self, summary: &RunSummary) -> PlotData {
        let mut d = self.data;
        let [theta1, theta2, ankle, hip, cop, linear] = self.series.map(Envelope::finish);
        d.theta1_deg = theta1;
        d.theta2_deg = theta2;
        d.ankle_nm = ankle;
        d.hip_nm = hip;
        d.cop_m = cop;
        d.cop_linear_m = linear;
        d.summary = Some(summary.clone());
        d.sdf = summary.sdf_curve.clone();
        d.sdf_fit = summary.metrics.sdf;
        d
    }
}

impl Recorder for PlotBuilder {
    fn record(&mut self, step: &StepRecord) -> std::result::Result<(), String> {
        self.push(step);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streamed envelope is exactly the renderer's envelope of the whole series.
    #[test]
    fn streamed_envelope_is_the_renderers() {
        for n in [5, MAX_DRAWN_POINTS, MAX_DRAWN_POINTS + 1, 12_345, 100_000] {
            let xs: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let ys: Vec<f64> = (0..n).map(|i| (((i * 7919) % 1000) as f64).sin()).collect();
            let mut e = Envelope::for_samples(n);
            for (&x, &y) in xs.iter().zip(&ys) {
                e.push(x, y);
            }
            assert_eq!(
                e.finish(),
                crate::figures::svg::envelope(&xs, &ys),
                "n = {n}"
            );
        }
    }
}
