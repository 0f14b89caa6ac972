//! The LQR with muscle activation in the closed loop (`controller.activation`): the plant's
//! muscles and the predictor's model agree exactly, the controller choice and the estimator
//! are checked, and the predictability floor includes the muscle.

use posture_sim::{
    predictability_floor, run, simulate, BaseOfSupport, ControllerKind, EstimatorKind, NoiseInput,
    NullRecorder, Overrides, PlantKind, Scenario,
};

/// Noise-free prediction error allowed, rad: round-off of the predictor's matrix products
/// over a 60 s run (the estimate is the true state `n_a` steps later when nothing is
/// unknown).
const PREDICTION_TOL_RAD: f64 = 1e-9;

/// The default young adult (LQR with activation) on the linear plant without noise, leaning
/// forward 0.01 rad at the ankle and back 0.01 rad at the hip, held there for `t < 0`.
fn noise_free_linear() -> Scenario {
    default_with(Overrides {
        noise: Some(0.0),
        plant: Some(PlantKind::Linear),
        base_of_support: Some(BaseOfSupport::Ignore),
        initial_state: Some([0.01, -0.01, 0.0, 0.0]),
        duration: Some(20.0),
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn the_default_has_activation_and_its_prediction_is_exact_without_noise() {
    let s = noise_free_linear();
    assert!(s.controller.activation && s.controller.kind == ControllerKind::Lqr);
    let d = s.delays().unwrap();
    let (summary, traj) = simulate(&s).unwrap();
    assert!(!summary.fell);
    let mut worst = 0.0_f64;
    for k in 0..traj.state.len() - d.n_a {
        for j in 0..4 {
            worst = worst.max((traj.estimate[k][j] - traj.state[k + d.n_a][j]).abs());
        }
    }
    assert!(worst < PREDICTION_TOL_RAD, "prediction error {worst:e}");
    // The LQR brings the lean back to upright (the held lean is not an equilibrium).
    let last = traj.state.last().unwrap();
    assert!(last[0].abs() < 1e-3 && last[1].abs() < 1e-3, "{last:?}");
}

#[test]
fn the_muscle_smooths_the_torque() {
    // The same body, delays and noise, with and without the muscle: the torque of a
    // first-order lag changes by at most (1 - e^{-dt/tau}) of its distance to its input per
    // step, so the mean absolute torque increment falls.
    let with = Scenario::default();
    let mut without = with.clone();
    without.controller.activation = false;
    without.controller.q = 4.0;
    let inc = |s: &Scenario| {
        let (r, t) = simulate(s).unwrap();
        assert!(!r.fell);
        t.torque
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).abs())
            .sum::<f64>()
            / t.torque.len() as f64
    };
    let (a, b) = (inc(&with), inc(&without));
    assert!(
        a < 0.5 * b,
        "mean |d torque| {a} N m with the muscle, {b} N m without"
    );
}

/// The default scenario with `o` applied.
fn default_with(o: Overrides) -> Result<Scenario, posture_sim::SimError> {
    o.applied_to(Scenario::default())
}

#[test]
fn nqr_turns_the_activation_off_and_rejects_it_when_asked() {
    let s = default_with(Overrides {
        controller: Some(ControllerKind::Nqr),
        ..Default::default()
    })
    .unwrap();
    assert!(!s.controller.activation);
    let e = default_with(Overrides {
        controller: Some(ControllerKind::Nqr),
        activation: Some(true),
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("controller.activation"),
        "{e}"
    );
}

#[test]
fn the_exact_estimator_is_rejected_with_activation() {
    let e = default_with(Overrides {
        estimator: Some(EstimatorKind::Exact),
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("estimator"),
        "{e}"
    );
}

#[test]
fn the_floor_includes_the_muscle() {
    // The motor noise passes the 0.4 s lag before it moves the body, so less of it is
    // unpredictable across the loop delay than when it acts on the body at once.
    let with = Scenario::default();
    let mut without = with.clone();
    without.controller.activation = false;
    let (fa, fb) = (
        predictability_floor(&with).unwrap(),
        predictability_floor(&without).unwrap(),
    );
    assert!(fa.ankle < fb.ankle && fa.hip < fb.hip, "{fa:?} {fb:?}");
    // And no run of the default sways less than its floor.
    for seed in 0..20 {
        let s = Scenario {
            seed,
            ..with.clone()
        };
        let r = run(&s, &mut NullRecorder, None).unwrap();
        assert!(!r.fell, "seed {seed}");
        assert!(
            r.metrics.ankle.rms_deg >= fa.ankle && r.metrics.hip.rms_deg >= fa.hip,
            "seed {seed}: {:?} below {fa:?}",
            (r.metrics.ankle.rms_deg, r.metrics.hip.rms_deg)
        );
    }
    assert_eq!(with.noise.input, NoiseInput::Torque);
}
