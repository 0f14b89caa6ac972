//! Response metrics of a run with perturbations: per perturbation the peak joint angles and
//! COP excursion, the times to peak, the settling time and the hip-to-ankle ratio (the
//! strategy measure of the perturbation experiments).
//!
//! # Definitions
//!
//! For a perturbation starting at `start_s` (step `k0`, the first step it acts on):
//!
//! - **Response window**: the samples from `k0` up to (excluding) the first step of the next
//!   perturbation that starts later, or to the end of the samples kept (a fallen run keeps
//!   those before its fall).
//! - **Pre-perturbation segment**: the samples in `[start_s - PRE_WINDOW_S, start_s)`
//!   (clipped at 0). It is taken to be free of other perturbations.
//! - **Baseline** of a signal (`θ1`, `θ2`, COP): its mean over the pre-perturbation segment;
//!   when that is empty (a perturbation at `t = 0`), the upright rest value (0 rad for the
//!   angles, `cop_rest_m` for the COP). Every peak is of the deviation from the baseline.
//! - **Peak** (`peak_ankle_deg`, `peak_hip_deg`, signed, deg; `peak_cop_mm`, signed, mm): the
//!   deviation with the largest magnitude in the response window, with its sign; its time
//!   after `start_s` is the time to peak.
//! - **Noise-only band** of a joint: the largest `|deviation|` over the pre-perturbation
//!   segment (0 without one, and 0 for a noise-free run). The **settling band** is
//!   `max(2 x noise-only band, SETTLING_FRACTION x |peak|)`, the second term making
//!   noise-free runs settle (the 2% criterion of control engineering).
//! - **Settling time**: the time after `start_s` at which both joints are back inside their
//!   settling bands for good (until the end of the window); `None` when the last sample of the
//!   window is still outside (for example a `step`, whose body does not return to the
//!   baseline, or a run that fell).
//! - `hip_ankle_ratio` = `|peak_hip| / |peak_ankle|` over the response window (large: a hip
//!   strategy; small: an ankle strategy).

use serde::{Deserialize, Serialize};

use crate::perturbation::{Perturbation, TIME_TOLERANCE_DT};

/// Length of the pre-perturbation segment, s.
pub const PRE_WINDOW_S: f64 = 2.0;
/// Fraction of the peak below which a deviation counts as settled (besides the noise band).
pub const SETTLING_FRACTION: f64 = 0.02;

/// The response to one perturbation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerturbationResponse {
    /// The perturbation, in its text form `CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]`.
    pub perturbation: String,
    /// Its start, s.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub start_s: f64,
    /// End of the response window, s.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub window_end_s: f64,
    /// Peak ankle angle deviation `θ1`, deg, signed.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub peak_ankle_deg: f64,
    /// Peak hip angle deviation `θ2`, deg, signed.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub peak_hip_deg: f64,
    /// Peak COP excursion, mm, signed (positive anterior).
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub peak_cop_mm: f64,
    /// Time from the start to the ankle peak, s.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub time_to_peak_ankle_s: f64,
    /// Time from the start to the hip peak, s.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub time_to_peak_hip_s: f64,
    /// Time from the start to the COP peak, s.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub time_to_peak_cop_s: f64,
    /// Time from the start until both joints stay inside their settling bands, s.
    pub settling_time_s: Option<f64>,
    /// Noise-only band of the ankle and hip angles (largest pre-perturbation |deviation|), deg.
    pub noise_band_deg: [f64; 2],
    /// `|peak_hip| / |peak_ankle|`.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub hip_ankle_ratio: f64,
}

/// Index of the first step at or after `t` (with the perturbation module's tolerance).
fn first_step_at(t: f64, dt: f64) -> usize {
    ((t / dt) - TIME_TOLERANCE_DT).ceil().max(0.0) as usize
}

/// Signed deviation with the largest magnitude and its index (within `range` of `x`).
fn peak(x: &[f64], base: f64, range: std::ops::Range<usize>) -> (f64, usize) {
    let mut best = (0.0_f64, range.start);
    for k in range {
        let d = x[k] - base;
        if d.abs() > best.0.abs() {
            best = (d, k);
        }
    }
    best
}

fn mean(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64)
}

/// The responses to `perturbations` of a run whose samples (at `dt_s`) are `theta1`,
/// `theta2` (rad) and `cop` (m); `cop_rest_m` is the COP at upright rest (the baseline when a
/// perturbation starts at 0). A perturbation that starts after the last sample has an empty
/// window: its peaks are 0 and its settling time is `None`.
pub fn responses(
    perturbations: &[Perturbation],
    theta1: &[f64],
    theta2: &[f64],
    cop: &[f64],
    cop_rest_m: f64,
    dt_s: f64,
) -> Vec<PerturbationResponse> {
    let n = theta1.len().min(theta2.len()).min(cop.len());
    perturbations
        .iter()
        .map(|p| {
            let k0 = first_step_at(p.start_s, dt_s).min(n);
            let next = perturbations
                .iter()
                .map(|q| q.start_s)
                .filter(|&s| s > p.start_s + TIME_TOLERANCE_DT * dt_s)
                .fold(f64::INFINITY, f64::min);
            let k1 = if next.is_finite() {
                first_step_at(next, dt_s).min(n)
            } else {
                n
            };
            let pre0 = first_step_at((p.start_s - PRE_WINDOW_S).max(0.0), dt_s).min(k0);
            let pre = pre0..k0;
            let b1 = mean(&theta1[pre.clone()]).unwrap_or(0.0);
            let b2 = mean(&theta2[pre.clone()]).unwrap_or(0.0);
            let bc = mean(&cop[pre.clone()]).unwrap_or(cop_rest_m);
            let band = |x: &[f64], b: f64| {
                x[pre.clone()]
                    .iter()
                    .map(|v| (v - b).abs())
                    .fold(0.0, f64::max)
            };
            let (nb1, nb2) = (band(theta1, b1), band(theta2, b2));
            let (p1, i1) = peak(theta1, b1, k0..k1);
            let (p2, i2) = peak(theta2, b2, k0..k1);
            let (pc, ic) = peak(cop, bc, k0..k1);
            let s1 = (2.0 * nb1).max(SETTLING_FRACTION * p1.abs());
            let s2 = (2.0 * nb2).max(SETTLING_FRACTION * p2.abs());
            let last_out = (k0..k1)
                .rev()
                .find(|&k| (theta1[k] - b1).abs() > s1 || (theta2[k] - b2).abs() > s2);
            let settling = match last_out {
                _ if k1 == k0 => None,
                Some(k) if k + 1 == k1 => None,
                Some(k) => Some((k + 1) as f64 * dt_s - p.start_s),
                None => Some(0.0),
            };
            let t = |i: usize| (i as f64 * dt_s - p.start_s).max(0.0);
            PerturbationResponse {
                perturbation: p.to_string(),
                start_s: p.start_s,
                window_end_s: k1 as f64 * dt_s,
                peak_ankle_deg: p1.to_degrees(),
                peak_hip_deg: p2.to_degrees(),
                peak_cop_mm: 1e3 * pc,
                time_to_peak_ankle_s: t(i1),
                time_to_peak_hip_s: t(i2),
                time_to_peak_cop_s: t(ic),
                settling_time_s: settling,
                noise_band_deg: [nb1.to_degrees(), nb2.to_degrees()],
                hip_ankle_ratio: p2.abs() / p1.abs(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_settling_and_ratio_of_a_known_signal() {
        // θ1 a triangle from 1 s peaking at 0.01 rad at 1.5 s, back to 0 at 2 s, θ2 = -2 θ1,
        // constant before 1 s with a noise of ±1.5e-4 rad.
        let dt = 0.01;
        let p: Perturbation = "ankle:pulse:10:1:0.2".parse().unwrap();
        let n = 400;
        let mut th1 = vec![0.0; n];
        for (k, v) in th1.iter_mut().enumerate() {
            let t = k as f64 * dt;
            *v = if t < 1.0 - 1e-12 {
                if k % 2 == 0 {
                    1.5e-4
                } else {
                    -1.5e-4
                }
            } else if t < 1.5 {
                0.02 * (t - 1.0)
            } else if t < 2.0 {
                0.02 * (2.0 - t)
            } else {
                0.0
            };
        }
        let th2: Vec<f64> = th1.iter().map(|v| -2.0 * v).collect();
        let cop: Vec<f64> = th1.iter().map(|v| 0.05 + v).collect();
        let r = &responses(&[p], &th1, &th2, &cop, 0.05, dt)[0];
        assert!((r.peak_ankle_deg - 0.01_f64.to_degrees()).abs() < 1e-9);
        assert!((r.peak_hip_deg + 0.02_f64.to_degrees()).abs() < 1e-9);
        assert!((r.peak_cop_mm - 10.0).abs() < 1e-9);
        assert!((r.time_to_peak_ankle_s - 0.5).abs() < 1e-9);
        assert!((r.hip_ankle_ratio - 2.0).abs() < 1e-12);
        assert!((r.noise_band_deg[0] - 1.5e-4_f64.to_degrees()).abs() < 1e-12);
        // Band: max(2 x 1.5e-4, 0.02 x 0.01) = 3e-4 rad for the ankle (6e-4 for the hip): the
        // triangle is 4e-4 at 1.98 s and 2e-4 at 1.99 s, so the last sample outside is at
        // 1.98 s and the settling time is 1.99 - 1 = 0.99 s.
        assert!((r.settling_time_s.unwrap() - 0.99).abs() < 1e-9, "{r:?}");
        assert_eq!(r.window_end_s, 4.0);
    }

    #[test]
    fn a_response_that_does_not_return_has_no_settling_time() {
        let dt = 0.01;
        let p: Perturbation = "ankle:step:10:0:0.2".parse().unwrap();
        let th1: Vec<f64> = (0..100).map(|k| 1e-3 * k as f64).collect();
        let r = &responses(&[p], &th1, &th1, &th1, 0.0, dt)[0];
        assert_eq!(r.settling_time_s, None);
        assert_eq!(r.noise_band_deg, [0.0, 0.0]);
    }
}
