//! Per-joint sway norms, energy and COP statistics (`posture_model::metrics`) on hand-computed
//! signals, plus the errors for bad input.

use posture_metrics::MetricsError;
use posture_metrics::{cop_metrics, joint_energy_j, joint_metrics, CopMetrics, JointMetrics};

/// Round-off bound for a handful of f64 operations and a degree/radian round trip on values of
/// order 1-10 (each operation contributes about 1e-16 relative; 1e-12 leaves a wide margin while
/// still catching any wrong formula, whose error would be of order 1).
const ROUNDOFF: f64 = 1e-12;

/// Relative bound for the RMS of a sampled sine over whole periods: the discrete identity
/// `sum_j sin^2(2 pi k j / N) = N / 2` (for `2k` not a multiple of `N`) makes `A / sqrt(2)`
/// exact up to round-off in the 1000-term sum (about 1000 * 1e-16).
const SINE_RMS_REL_TOL: f64 = 1e-12;

/// Absolute bound, mm, on the change of COP RMS/range when a 50 mm offset is added to a
/// 1 mm sway: representing 0.05 m + 0.001 m costs about 1e-17 m = 1e-14 mm per sample.
const COP_OFFSET_TOL_MM: f64 = 1e-9;

fn deg_to_rad(v: &[f64]) -> Vec<f64> {
    v.iter().map(|d| d.to_radians()).collect()
}

fn param(e: MetricsError) -> (String, String, String) {
    match e {
        MetricsError::InvalidParameter(posture_metrics::InvalidParameter {
            name,
            value,
            valid,
        }) => (name, value, valid),
        other => panic!("expected an invalid parameter, got {other:?}"),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn metrics_norms_of_hand_computed_series() {
    // phi = [0, 1, -2, 3] degrees: sum|phi| = 6, sum phi^2 = 14, max |phi| = 3.
    let phi = deg_to_rad(&[0.0, 1.0, -2.0, 3.0]);
    let u = [0.0; 4];
    let m = joint_metrics(&phi, &u).unwrap();
    assert!(close(m.mean_abs_deg, 6.0 / 4.0, ROUNDOFF), "{m:?}");
    assert!(
        close(m.l2_over_n_deg, 14.0_f64.sqrt() / 4.0, ROUNDOFF),
        "{m:?}"
    );
    assert!(close(m.max_abs_deg, 3.0, ROUNDOFF), "{m:?}");
    assert!(close(m.rms_deg, (14.0_f64 / 4.0).sqrt(), ROUNDOFF), "{m:?}");
    // The paper's (1/N)||phi||_2 is the RMS divided by sqrt(N), not the RMS.
    assert!(close(m.l2_over_n_deg * 2.0, m.rms_deg, ROUNDOFF), "{m:?}");
    assert_eq!(m.energy_j, 0.0, "zero torque does no work");
}

#[test]
fn metrics_energy_of_known_torque_and_angle() {
    // Increments 1, -3, 5 degrees under torques 1, 2, 3 N m: |1*1| + |2*(-3)| + |3*5| = 22
    // N m degree = 22 pi / 180 J. The fourth torque has no following angle sample.
    let phi = deg_to_rad(&[0.0, 1.0, -2.0, 3.0]);
    let expected = 22.0_f64.to_radians();
    let full = joint_metrics(&phi, &[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert!(close(full.energy_j, expected, ROUNDOFF), "{full:?}");
    // A torque series one shorter than the angles (u_0 .. u_{N-2}) gives the same energy.
    let short = joint_energy_j(&phi, &[1.0, 2.0, 3.0]).unwrap();
    assert!(close(short, expected, ROUNDOFF), "{short}");
    // Negative work counts as positive: -1 N m over +0.1 rad and +1 N m over -0.1 rad.
    let e = joint_energy_j(&[0.0, 0.1, 0.0], &[-1.0, 1.0]).unwrap();
    assert!(close(e, 0.2, ROUNDOFF), "{e}");
    // One sample: no increment, no energy.
    assert_eq!(joint_energy_j(&[0.3], &[5.0]).unwrap(), 0.0);
}

#[test]
fn metrics_sampled_sine_rms_is_amplitude_over_sqrt2() {
    // 0.5 Hz, 3 degrees amplitude, 100 Hz, 10 s: exactly 5 periods in N = 1000 samples.
    let (amp_deg, f_hz, dt, n) = (3.0_f64, 0.5, 0.01, 1000);
    let phi: Vec<f64> = (0..n)
        .map(|k| amp_deg.to_radians() * (2.0 * std::f64::consts::PI * f_hz * k as f64 * dt).sin())
        .collect();
    // An empty torque series is only valid for N = 1; here it must be rejected.
    assert_eq!(param(joint_metrics(&phi, &[]).unwrap_err()).0, "u");
    let m = joint_metrics(&phi, &vec![0.0; n]).unwrap();
    assert!(
        close(m.rms_deg, amp_deg / 2.0_f64.sqrt(), SINE_RMS_REL_TOL),
        "rms {} vs {}",
        m.rms_deg,
        amp_deg / 2.0_f64.sqrt()
    );
    // The peak is sampled exactly (k = 50: sin(pi/2)).
    assert!(close(m.max_abs_deg, amp_deg, ROUNDOFF), "{m:?}");
}

#[test]
fn metrics_cop_rms_about_mean_and_range() {
    // [1, 2, 3, 4] mm: mean 2.5, deviations +-1.5, +-0.5, variance 1.25 mm^2, range 3 mm.
    let cop = [0.001, 0.002, 0.003, 0.004];
    let c = cop_metrics(&cop).unwrap();
    assert!(close(c.rms_mm, 1.25_f64.sqrt(), ROUNDOFF), "{c:?}");
    assert!(close(c.range_mm, 3.0, ROUNDOFF), "{c:?}");
    // About the mean: a 50 mm forward offset changes neither (RMS about zero would be ~52 mm).
    let shifted: Vec<f64> = cop.iter().map(|c| c + 0.05).collect();
    let s = cop_metrics(&shifted).unwrap();
    assert!(
        (s.rms_mm - c.rms_mm).abs() <= COP_OFFSET_TOL_MM,
        "{s:?} vs {c:?}"
    );
    assert!(
        (s.range_mm - c.range_mm).abs() <= COP_OFFSET_TOL_MM,
        "{s:?} vs {c:?}"
    );
    // A single sample has no sway.
    assert_eq!(
        cop_metrics(&[0.03]).unwrap(),
        CopMetrics {
            rms_mm: 0.0,
            range_mm: 0.0
        }
    );
}

#[test]
fn metrics_result_field_names_serialize_as_specified() {
    let j = JointMetrics {
        mean_abs_deg: 1.0,
        l2_over_n_deg: 2.0,
        max_abs_deg: 3.0,
        rms_deg: 4.0,
        energy_j: 5.0,
        sd_deg: 6.0,
    };
    let text = toml::to_string(&j).unwrap();
    for key in [
        "mean_abs_deg",
        "l2_over_n_deg",
        "max_abs_deg",
        "rms_deg",
        "energy_j",
    ] {
        assert!(
            text.contains(&format!("{key} = ")),
            "{key} missing in {text}"
        );
    }
    let back: JointMetrics = toml::from_str(&text).unwrap();
    assert_eq!(back, j);
    let c = CopMetrics {
        rms_mm: 1.5,
        range_mm: 2.5,
    };
    let text = toml::to_string(&c).unwrap();
    assert!(
        text.contains("rms_mm = ") && text.contains("range_mm = "),
        "{text}"
    );
}

#[test]
fn metrics_joint_bad_input_names_the_parameter() {
    let (name, value, valid) = param(joint_metrics(&[], &[]).unwrap_err());
    assert_eq!(name, "phi");
    assert!(
        value.contains('0') && valid.contains("at least 1"),
        "{value} / {valid}"
    );

    let (name, value, _) = param(joint_metrics(&[0.0, 0.1, f64::NAN], &[0.0; 3]).unwrap_err());
    assert_eq!((name.as_str(), value.as_str()), ("phi[2]", "NaN"));

    let (name, value, valid) = param(joint_metrics(&[0.0; 4], &[0.0; 2]).unwrap_err());
    assert_eq!(name, "u");
    assert!(
        value.contains('2') && valid.contains('4') && valid.contains('3'),
        "{value} / {valid}"
    );

    let (name, value, _) = param(joint_metrics(&[0.0; 3], &[0.0, f64::INFINITY, 0.0]).unwrap_err());
    assert_eq!((name.as_str(), value.as_str()), ("u[1]", "inf"));

    let (name, _, _) = param(joint_energy_j(&[0.0; 3], &[0.0; 5]).unwrap_err());
    assert_eq!(name, "u");

    let (name, _, _) = param(cop_metrics(&[]).unwrap_err());
    assert_eq!(name, "cop");
    let (name, value, _) = param(cop_metrics(&[f64::NEG_INFINITY, 0.0]).unwrap_err());
    assert_eq!((name.as_str(), value.as_str()), ("cop[0]", "-inf"));
}
