//! The second paper's LQG in the closed loop (issue 12): the `mihelj2003` scenario stands,
//! rejects a push, and its applied ankle torque follows the command by at least the motor
//! delay; the plant's delay and activation path is the true pure delay followed by the
//! exactly discretized first-order activation; the two plants agree at small amplitude.
//!
//! The figures the report quotes are printed (`cargo test --release -p posture-sim --test
//! lqg_loop -- --nocapture`).

use posture_metrics::cross_correlation_peak;
use posture_sim::{simulate, ControllerKind, Overrides, PlantKind, Scenario};

/// The activation recursion `a(k+1) = α a(k) + (1 − α) u_c(k − n_a)` is checked on the
/// recorded torques to this relative accuracy (round-off of the N m conversion only).
const ACTIVATION_TOL: f64 = 1e-10;

/// A push that the body must recover from: after `RECOVERY_S` the angles must be below this
/// fraction of their peak.
const RECOVERED_FRACTION: f64 = 0.05;
const RECOVERY_S: f64 = 8.0;

/// Linear and nonlinear plants under the same LQG from a small push (peak ~0.1 deg) differ by
/// the neglected nonlinearity, second order in the amplitude: well below 2 % of the peak.
const PLANT_AGREEMENT: f64 = 0.02;

/// Quiet standing at the small default noise stays in the small-angle regime (sin x = x to
/// 0.5 % below 10 deg), far from a fall. Measured: about 5.4 deg peak, from the hip, which
/// the COP cost with r2 = 1 hardly penalises (ankle RMS 0.30 deg, hip RMS 1.43 deg).
const MAX_QUIET_ANGLE_DEG: f64 = 10.0;

fn mihelj(o: Overrides) -> Scenario {
    o.applied_to(Scenario::named("mihelj2003").unwrap())
        .unwrap()
}

fn cop_rms_mm(s: &Scenario) -> (bool, f64) {
    let (summary, _) = simulate(s).unwrap();
    (summary.fell, summary.metrics.cop.rms_mm)
}

#[test]
fn mihelj2003_is_the_papers_setting() {
    let s = Scenario::named("mihelj2003").unwrap();
    assert_eq!(s.controller.kind, ControllerKind::Lqg);
    assert_eq!(s.body.name, "mihelj2003");
    assert_eq!((s.delays.sensory_s, s.delays.motor_s), (0.0, 0.1));
    assert_eq!(s.controller.activation_tau_s, 0.1);
    assert_eq!(s.controller.pade_order, 4);
    assert_eq!(s.plant.kind, PlantKind::Nonlinear);
    assert!(posture_sim::NAMED_SCENARIOS
        .iter()
        .any(|(n, _)| *n == "mihelj2003"));
    // Round trip through TOML keeps the LQG fields.
    let back = Scenario::from_toml_str(&s.to_toml_string()).unwrap();
    assert_eq!(back, s);
}

#[test]
fn mihelj2003_stands_60_s_on_the_nonlinear_plant() {
    let s = mihelj(Overrides::default());
    assert_eq!(s.timing.duration_s, 60.0);
    let (summary, traj) = simulate(&s).unwrap();
    assert!(!summary.fell, "{:?}", summary.fall_reason);
    assert_eq!(summary.steps, 6000);
    assert_eq!(summary.solver.controller, ControllerKind::Lqg);
    let max_deg = traj
        .state
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()).to_degrees())
        .fold(0.0, f64::max);
    println!(
        "mihelj2003 60 s: COP RMS {:.3} mm, ankle RMS {:.4} deg, hip RMS {:.4} deg, max |angle| {:.3} deg",
        summary.metrics.cop.rms_mm,
        summary.metrics.ankle.rms_deg,
        summary.metrics.hip.rms_deg,
        max_deg
    );
    assert!(
        max_deg < MAX_QUIET_ANGLE_DEG,
        "quiet standing stays in the small-angle regime: {max_deg}"
    );
    // With sensor noise and with band-limited torque noise it stands too.
    for o in [
        Overrides {
            sensor_noise: Some(1e-3),
            ..Default::default()
        },
        Overrides {
            noise_input: Some(posture_sim::NoiseInput::Torque),
            noise: Some(0.002),
            ..Default::default()
        },
    ] {
        let (fell, rms) = cop_rms_mm(&mihelj(o.clone()));
        println!("mihelj2003 with {o:?}: COP RMS {rms:.3} mm");
        assert!(!fell, "{o:?}");
    }
}

/// An ankle push: the perturbation inputs are not on this branch, so the pulse is given as
/// the angular velocity an ankle-torque pulse leaves behind (`initial_state` rates start at
/// t = 0, after the body was held still).
#[test]
fn an_ankle_push_is_rejected() {
    let s = mihelj(Overrides {
        noise: Some(0.0),
        initial_state: Some([0.0, 0.0, 0.05, 0.0]),
        duration: Some(12.0),
        ..Default::default()
    });
    let (summary, traj) = simulate(&s).unwrap();
    assert!(!summary.fell, "{:?}", summary.fall_reason);
    let peak = traj.state.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    let k_rec = (RECOVERY_S / s.timing.dt_s) as usize;
    let late = traj.state[k_rec..]
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max);
    let cop_peak = traj.cop_m.iter().map(|c| c.abs()).fold(0.0, f64::max);
    println!(
        "push 0.05 rad/s at the ankle: peak theta1 {:.3} deg, COP peak {:.1} mm, max |angle| after {RECOVERY_S} s {:.2e} deg",
        peak.to_degrees(),
        1e3 * cop_peak,
        late.to_degrees()
    );
    assert!(late < RECOVERED_FRACTION * peak, "{late} vs peak {peak}");
}

/// A real ankle-torque pulse (issue 13's perturbations): 10 N m for 0.2 s at 1 s, not known
/// to the controller, on the nonlinear plant without noise. The LQG stands and the body
/// returns to upright; the run's `response` reports the peaks.
#[test]
fn an_ankle_torque_pulse_is_rejected() {
    let pulse: posture_sim::Perturbation = "ankle:pulse:10:1.0:0.2".parse().unwrap();
    let s = mihelj(Overrides {
        noise: Some(0.0),
        duration: Some(12.0),
        perturbation: Some(vec![pulse]),
        ..Default::default()
    });
    let (summary, traj) = simulate(&s).unwrap();
    assert!(!summary.fell, "{:?}", summary.fall_reason);
    let r = &summary
        .response
        .as_ref()
        .expect("a run with a perturbation has a response")[0];
    let peak = traj
        .state
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max);
    assert!(peak > 0.0);
    let k_rec = ((1.0 + RECOVERY_S) / s.timing.dt_s) as usize;
    let late = traj.state[k_rec..]
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max);
    println!(
        "LQG, ankle pulse 10 N m x 0.2 s: peak ankle {:.3} deg, hip {:.3} deg, COP {:.1} mm, ratio {:.2}, max |angle| {RECOVERY_S} s after {:.2e} deg",
        r.peak_ankle_deg, r.peak_hip_deg, r.peak_cop_mm, r.hip_ankle_ratio, late.to_degrees()
    );
    assert!(late < RECOVERED_FRACTION * peak, "{late} vs peak {peak}");
}

/// The plant's torque path: true pure motor delay, then the activation integrated exactly.
#[test]
fn applied_torque_is_the_delayed_command_through_the_activation() {
    for plant in [PlantKind::Linear, PlantKind::Nonlinear] {
        let s = mihelj(Overrides {
            noise: Some(0.0),
            plant: Some(plant),
            initial_state: Some([0.0, 0.0, 0.05, 0.0]),
            duration: Some(3.0),
            ..Default::default()
        });
        let (_, t) = simulate(&s).unwrap();
        let n_a = 10;
        let alpha = (-s.timing.dt_s / s.controller.activation_tau_s).exp();
        let scale = t.torque.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for k in n_a..t.torque.len() - 1 {
            for j in 0..2 {
                let want = alpha * t.torque[k][j] + (1.0 - alpha) * t.command[k - n_a][j];
                let err = (t.torque[k + 1][j] - want).abs() / scale;
                assert!(err < ACTIVATION_TOL, "{plant:?} k {k} joint {j}: {err}");
            }
        }
        // Nothing reaches the body before the delay has passed (held still, zero torque).
        for k in 0..=n_a {
            assert_eq!(t.torque[k], [0.0, 0.0], "{plant:?} k {k}");
        }
    }
}

#[test]
fn linear_and_nonlinear_plants_agree_at_small_amplitude() {
    let run = |plant| {
        let s = mihelj(Overrides {
            noise: Some(0.0),
            plant: Some(plant),
            initial_state: Some([0.0, 0.0, 0.005, 0.0]),
            duration: Some(5.0),
            ..Default::default()
        });
        simulate(&s).unwrap().1
    };
    let (lin, non) = (run(PlantKind::Linear), run(PlantKind::Nonlinear));
    let peak = lin.state.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    let diff = lin
        .state
        .iter()
        .zip(&non.state)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    println!(
        "linear vs nonlinear, peak {:.4} deg: max difference {:.2e} of the peak",
        peak.to_degrees(),
        diff / peak
    );
    assert!(diff < PLANT_AGREEMENT * peak, "{diff} vs {peak}");
}

/// The paper: the command leads the measured ankle torque by about the activation time.
#[test]
fn command_leads_applied_ankle_torque() {
    let s = mihelj(Overrides::default());
    let (summary, t) = simulate(&s).unwrap();
    assert!(!summary.fell);
    let cmd: Vec<f64> = t.command.iter().map(|u| u[0]).collect();
    let tq: Vec<f64> = t.torque.iter().map(|u| u[0]).collect();
    let p = cross_correlation_peak(&cmd, &tq, 100, s.timing.dt_s).unwrap();
    println!(
        "command -> applied ankle torque: peak lag {:.3} s (r = {:.4}); motor delay {} s, activation {} s",
        p.lag_s, p.correlation, s.delays.motor_s, s.controller.activation_tau_s
    );
    // At least the pure delay; the activation's lag adds to it.
    assert!(p.lag_s >= s.delays.motor_s - 1e-12, "{}", p.lag_s);
    assert!(
        p.lag_s <= s.delays.motor_s + s.controller.activation_tau_s + 0.05,
        "{}",
        p.lag_s
    );
}

/// A sensory delay is handled: the LQG models the whole loop delay (see posture_sim::lqg).
#[test]
fn sensory_delay_is_handled_and_bad_fields_are_named() {
    let s = mihelj(Overrides {
        sensory_delay: Some(0.05),
        motor_delay: Some(0.05),
        duration: Some(20.0),
        ..Default::default()
    });
    let d = posture_sim::lqg::design(&s).unwrap();
    assert!((d.plant.settings.motor_delay_s - 0.1).abs() < 1e-12);
    let (summary, _) = simulate(&s).unwrap();
    assert!(!summary.fell, "{:?}", summary.fall_reason);
    for (o, name) in [
        (
            Overrides {
                pade_order: Some(0),
                ..Default::default()
            },
            "controller.pade_order",
        ),
        (
            Overrides {
                pade_order: Some(11),
                ..Default::default()
            },
            "controller.pade_order",
        ),
        (
            Overrides {
                activation_tau: Some(-0.1),
                ..Default::default()
            },
            "controller.activation_tau_s",
        ),
        (
            Overrides {
                activation_tau: Some(f64::NAN),
                ..Default::default()
            },
            "controller.activation_tau_s",
        ),
    ] {
        let e = o
            .applied_to(Scenario::named("mihelj2003").unwrap())
            .unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains(name), "{e}");
    }
}

/// The LQG's measured ankle torque and the recorded one: the controller's own estimate of
/// the pendulum converges to the true state.
#[test]
fn lqg_estimate_tracks_the_state() {
    let s = mihelj(Overrides {
        noise: Some(0.0),
        plant: Some(PlantKind::Linear),
        initial_state: Some([0.0, 0.0, 0.05, 0.0]),
        duration: Some(4.0),
        ..Default::default()
    });
    let (_, t) = simulate(&s).unwrap();
    let peak = t.state.iter().map(|x| x[2].abs()).fold(0.0, f64::max);
    let k = t.state.len() - 1;
    let err = (0..4)
        .map(|i| (t.state[k][i] - t.estimate[k][i]).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-3 * peak, "{err} vs {peak}");
}
