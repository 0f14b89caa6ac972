//! Per-joint sway norms and energy (the first paper's Tables III-IV).

use serde::{Deserialize, Serialize};

use crate::error::{check_series, invalid, Result};

/// Sway and energy metrics of one joint (one row half of the first paper's Tables III-IV).
///
/// For an angle series `phi_k` (rad), `k = 0 .. N-1`, and a torque series `u_k` (N m):
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointMetrics {
    /// `(1/N) ||phi||_1 = (1/N) sum_k |phi_k|`, degrees: the mean absolute angle.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub mean_abs_deg: f64,
    /// `(1/N) ||phi||_2 = (1/N) sqrt(sum_k phi_k^2)`, degrees, exactly as the paper tabulates
    /// it. Not the RMS: it equals `rms_deg / sqrt(N)` and so depends on the record length.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub l2_over_n_deg: f64,
    /// `||phi||_inf = max_k |phi_k|`, degrees.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub max_abs_deg: f64,
    /// `sqrt((1/N) sum_k phi_k^2)`, degrees: the RMS about zero (upright), not about the mean.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub rms_deg: f64,
    /// `sum_k |u_k (phi_{k+1} - phi_k)|`, J (N m rad): the work of the joint torque over each
    /// sampling interval, counted positive whatever its sign (the paper's assumption that
    /// negative work is not recovered). With the torque held over each step (zero-order hold)
    /// `u_k (phi_{k+1} - phi_k)` is the exact work of step `k`; the absolute value is taken per
    /// step, so a sign reversal of the angular velocity within a step is not resolved.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub energy_j: f64,
    /// Standard deviation about the mean, degrees (population `1/N`, see [`sd_deg`]): the
    /// joint-angle spread that recordings report.
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub sd_deg: f64,
}

/// Sway norms and energy of one joint, see [`JointMetrics`] for each definition.
///
/// `phi_rad`: joint angle samples `phi_0 .. phi_{N-1}`, rad, `N >= 1`.
/// `u_nm`: joint torque samples, N m, of length `N` or `N - 1` (the torque `u_k` acting over
/// the interval from `phi_k` to `phi_{k+1}`; with length `N` the last torque, which has no
/// following angle sample, does not enter the energy). For `N = 1` the energy is 0.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `phi` or `u` for an empty `phi`, a torque
/// series of another length, or a non-finite sample (named as `phi[i]` / `u[i]`).
pub fn joint_metrics(phi_rad: &[f64], u_nm: &[f64]) -> Result<JointMetrics> {
    check_series("phi", phi_rad, 1, "angle in rad")?;
    let energy_j = joint_energy_j(phi_rad, u_nm)?;
    let n = phi_rad.len() as f64;
    let (mut l1, mut sq, mut inf) = (0.0_f64, 0.0_f64, 0.0_f64);
    for &p in phi_rad {
        let a = p.abs();
        l1 += a;
        sq += p * p;
        inf = inf.max(a);
    }
    Ok(JointMetrics {
        mean_abs_deg: (l1 / n).to_degrees(),
        l2_over_n_deg: (sq.sqrt() / n).to_degrees(),
        max_abs_deg: inf.to_degrees(),
        rms_deg: (sq / n).sqrt().to_degrees(),
        energy_j,
        sd_deg: sd_deg(phi_rad)?,
    })
}

/// Energy `sum_k |u_k (phi_{k+1} - phi_k)|`, J, alone; same input rules as [`joint_metrics`].
///
/// # Errors
/// As [`joint_metrics`].
pub fn joint_energy_j(phi_rad: &[f64], u_nm: &[f64]) -> Result<f64> {
    check_series("phi", phi_rad, 1, "angle in rad")?;
    let n = phi_rad.len();
    if u_nm.len() != n && u_nm.len() + 1 != n {
        return Err(invalid(
            "u",
            format!("a series of {} samples", u_nm.len()),
            format!(
                "as many samples as phi ({n}) or one fewer ({})",
                n.saturating_sub(1)
            ),
        ));
    }
    check_series("u", u_nm, 0, "torque in N m")?;
    Ok(phi_rad
        .windows(2)
        .zip(u_nm)
        .map(|(w, u)| (u * (w[1] - w[0])).abs())
        // fold from +0 (an empty sum of f64 is -0, printed "-0"); same value otherwise.
        .fold(0.0, |a, b| a + b))
}

/// Standard deviation of an angle series about its mean, degrees, with the **population**
/// normalisation `sqrt((1/N) sum_k (phi_k - mean(phi))^2)` (as [`crate::CopMetrics::rms_mm`];
/// multiply by `sqrt(N / (N - 1))` for the sample SD). Unlike [`JointMetrics::rms_deg`] (about
/// zero, upright) it does not include the mean lean.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `phi` (empty) or `phi[i]` (non-finite).
pub fn sd_deg(phi_rad: &[f64]) -> Result<f64> {
    check_series("phi", phi_rad, 1, "angle in rad")?;
    let n = phi_rad.len() as f64;
    let mean = phi_rad.iter().sum::<f64>() / n;
    let var = phi_rad.iter().map(|p| (p - mean) * (p - mean)).sum::<f64>() / n;
    Ok(var.sqrt().to_degrees())
}
