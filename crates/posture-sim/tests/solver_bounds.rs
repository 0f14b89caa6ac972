//! Issue 32, class 9: values that used to be accepted and then fail as a "solver failure"
//! are refused up front as bad input naming the setting; and a sweep over the extremes of
//! every setting's accepted range (with the extremes of `dt` and the delays) never ends in a
//! solver failure: each run either runs or is refused as bad input.

use posture_sim::settings::{Limit, Range, Value, SETTINGS};
use posture_sim::{run, ControllerKind, NoiseInput, NullRecorder, Overrides, Scenario};

fn short(mut s: Scenario) -> Scenario {
    s.timing.duration_s = 3.0 * s.timing.dt_s;
    s
}

/// `s` is refused as bad input, by `validate` or at the latest before its first step, with
/// an error naming `key`.
#[track_caller]
fn refused(s: &Scenario, key: &str) {
    let e = run(s, &mut NullRecorder, None).expect_err("accepted");
    assert!(e.is_bad_input(), "not bad input: {e}");
    assert!(e.to_string().contains(key), "does not name {key}: {e}");
}

/// The default scenario with the fields `o` names set (not validated: that is the test).
fn with(o: Overrides) -> Scenario {
    let mut s = Scenario::default();
    for setting in SETTINGS {
        if let Some(v) = setting.overridden(&o) {
            setting.set(&mut s, v).unwrap();
        }
    }
    if let Some(d) = o.delay {
        s.delays.sensory_s = d;
        s.delays.motor_s = d;
    }
    short(s)
}

#[test]
fn a_subnormal_q_is_refused() {
    let s = with(Overrides {
        q: Some(1e-320),
        ..Default::default()
    });
    assert!(s.validate().is_err());
    refused(&s, "controller.q");
    for q in [0.0, posture_mpc::MIN_COP_WEIGHT] {
        for kind in [
            ControllerKind::Lqr,
            ControllerKind::Lqg,
            ControllerKind::Nqr,
        ] {
            let mut s = with(Overrides {
                q: Some(q),
                ..Default::default()
            });
            s.set_controller_kind(kind);
            run(&s, &mut NullRecorder, None).unwrap_or_else(|e| panic!("{kind:?} q={q}: {e}"));
        }
    }
}

#[test]
fn tiny_activation_time_constants_are_refused() {
    for tau in [1e-320, 1e-50] {
        let s = with(Overrides {
            activation_tau: Some(tau),
            ..Default::default()
        });
        assert!(s.validate().is_err(), "{tau}");
        refused(&s, "controller.activation_tau_s");
    }
    let s = with(Overrides {
        controller: Some(ControllerKind::Lqg),
        activation_tau: Some(1e-6),
        ..Default::default()
    });
    refused(&s, "controller.activation_tau_s");
    // The LQG's dt / tau bound: 1 ms at dt 0.1 s is refused up front.
    let s = with(Overrides {
        controller: Some(ControllerKind::Lqg),
        activation_tau: Some(1e-3),
        dt: Some(0.1),
        horizon: Some(4.0),
        delay: Some(0.0),
        ..Default::default()
    });
    assert!(s.validate().is_err());
    refused(&s, "controller.activation_tau_s");
}

#[test]
fn a_dt_too_long_for_the_body_is_refused() {
    let s = with(Overrides {
        dt: Some(1.0),
        delay: Some(0.0),
        ..Default::default()
    });
    assert!(s.validate().is_err());
    refused(&s, "timing.dt_s");
    // With white state noise (no torque-noise predictor) it runs.
    let s = with(Overrides {
        dt: Some(1.0),
        delay: Some(0.0),
        noise_input: Some(NoiseInput::State),
        ..Default::default()
    });
    run(&s, &mut NullRecorder, None).unwrap();
}

#[test]
fn a_far_cayley_shift_is_refused() {
    let s: Scenario = toml::from_str(
        "[controller]\nkind = \"lqg\"\nactivation = true\nactivation_tau_s = 0.1\n[controller.riccati]\ncayley_shift = 1e308\n",
    )
    .unwrap();
    refused(&short(s), "cayley_shift");
    let s: Scenario = toml::from_str(
        "[controller]\nkind = \"lqg\"\nactivation = true\nactivation_tau_s = 0.1\n[controller.riccati]\ncayley_shift = 10.0\n",
    )
    .unwrap();
    run(&short(s), &mut NullRecorder, None).unwrap();
}

#[test]
fn a_pade_order_the_delay_cannot_take_is_refused() {
    let s = with(Overrides {
        controller: Some(ControllerKind::Lqg),
        pade_order: Some(10),
        delay: Some(2.0),
        ..Default::default()
    });
    refused(&s, "controller.pade_order");
    let e = posture_sim::lqg::design(&s).unwrap_err();
    assert!(e.is_bad_input() && e.to_string().contains("1, 2, 3"), "{e}");
}

/// The extremes of a setting's accepted range (an open end approached from inside).
fn extremes(r: &Range, dt: f64) -> Vec<Value> {
    match *r {
        Range::Real {
            lo,
            lo_open,
            hi,
            hi_open,
        } => {
            let at = |l: Limit| match l {
                Limit::Num(v) => v,
                Limit::Dt => dt,
            };
            let (lo, hi) = (at(lo), at(hi));
            let lo = if lo_open { lo + 1e-9 * (hi - lo) } else { lo };
            let hi = if hi_open { hi * (1.0 - 1e-9) } else { hi };
            vec![Value::Real(lo), Value::Real(hi)]
        }
        Range::Int { lo, hi, .. } => vec![Value::Int(lo), Value::Int(hi)],
        Range::Delay { max } => vec![Value::Real(0.0), Value::Real(max)],
        Range::Any => vec![],
    }
}

#[test]
fn no_accepted_extreme_fails_later_as_a_solver_failure() {
    let mut failures = Vec::new();
    let mut ran = 0;
    for kind in [
        ControllerKind::Lqr,
        ControllerKind::Lqg,
        ControllerKind::Nqr,
    ] {
        for (dt, delay) in [
            (0.01, 0.1),
            (0.01, 0.0),
            (0.001, 0.05),
            (0.1, 0.2),
            (0.25, 0.0),
        ] {
            for setting in SETTINGS {
                if setting.name == "duration" || setting.name == "dt" {
                    continue;
                }
                for v in extremes(&setting.range, dt) {
                    let mut s = Scenario::default();
                    s.set_controller_kind(kind);
                    s.timing.dt_s = dt;
                    s.delays.sensory_s = delay;
                    s.delays.motor_s = delay;
                    s.controller.horizon_s = 20.0 * dt;
                    s.controller.activation = kind == ControllerKind::Lqr;
                    setting.set(&mut s, v).unwrap();
                    let s = short(s);
                    if s.validate().is_err() {
                        continue;
                    }
                    ran += 1;
                    if let Err(e) = run(&s, &mut NullRecorder, None) {
                        if !e.is_bad_input() {
                            failures.push(format!(
                                "{kind:?} dt {dt} delay {delay} {} = {v}: {e}",
                                setting.key
                            ));
                        }
                    }
                }
            }
        }
    }
    assert!(ran > 100, "only {ran} accepted cases ran");
    assert!(
        failures.is_empty(),
        "{} accepted values failed later:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
