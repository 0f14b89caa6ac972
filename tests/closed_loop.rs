//! End-to-end tests of the closed loop (plant + noise + delays + estimator + controller).

use posture::sim::{
    simulate, BaseOfSupport, ControllerKind, EstimatorKind, Overrides, PlantKind, RunSummary,
    Scenario, Trajectory,
};

/// The scenario these tests were written for: the default young adult's body, delays and
/// plant with the NQR (q = 10) and white state noise, as the first paper defines its noise (the
/// default itself now has the LQR and band-limited motor noise fitted to recordings).
fn state_noise_base() -> Scenario {
    Scenario {
        controller: posture::sim::ControllerSpec::default(),
        noise: posture::sim::Noise {
            sigma: posture::sim::SMALL_STATE_NOISE,
            ..posture::sim::Noise::default()
        },
        ..Scenario::default()
    }
}

/// `s` with the overrides applied (validated).
fn with(s: Scenario, o: Overrides) -> Scenario {
    o.applied_to(s).unwrap()
}

/// The printed li2012 body on the paper's linear plant, the COP not checked against the foot
/// (as the paper simulated it): these tests are about the controllers and the predictor.
fn base(controller: ControllerKind, delay: f64) -> Scenario {
    with(
        state_noise_base(),
        Overrides {
            body: Some(posture::model::Body::li2012()),
            controller: Some(controller),
            sensory_delay: Some(delay),
            motor_delay: Some(delay),
            duration: Some(20.0),
            plant: Some(PlantKind::Linear),
            base_of_support: Some(BaseOfSupport::Ignore),
            ..Default::default()
        },
    )
}

/// Simulate `s`, asserting that the body stood (`what` names the case in the message).
fn simulate_standing(s: &Scenario, what: &str) -> (RunSummary, Trajectory) {
    let (summary, traj) = simulate(s).unwrap();
    assert!(!summary.fell, "{what}: {:?}", summary.fall_reason);
    (summary, traj)
}

/// The largest |theta1| or |theta2| of a run, rad.
fn max_abs_angle(traj: &Trajectory) -> f64 {
    traj.state
        .iter()
        .map(|x| x[0].abs().max(x[1].abs()))
        .fold(0.0, f64::max)
}

/// "Bounded" means no angle ever exceeds 0.2 rad (11.5°), where the small-angle model stops
/// meaning anything.
const BOUND_RAD: f64 = 0.2;

/// Standard deviation (rad) of the error of the best possible prediction of `theta2` across
/// the loop delay `n_s + n_a`: the process noise drawn inside that window has not been seen
/// by any measurement yet, so no causal controller can do better than
/// `P = Σ_{j < n_s + n_a} Ā^j W Ā^jᵀ` (W the per-step noise covariance).
fn prediction_error_std(s: &Scenario) -> f64 {
    let (model, _) = posture::sim::closed_loop::discrete_model(s).unwrap();
    let d = s.delays().unwrap();
    let sigma = s.state_noise_per_step();
    let mut p = nalgebra::Matrix4::<f64>::zeros();
    let mut aj = nalgebra::Matrix4::<f64>::identity();
    for _ in 0..d.n_s + d.n_a {
        p += sigma * sigma * aj * aj.transpose();
        aj = model.a * aj;
    }
    p[(0, 0)].max(p[(1, 1)]).sqrt()
}

/// Noise-free, from a 1° lean: both controllers bring the default body back for every delay
/// of the paper (closed-loop stability through the delay predictor).
#[test]
fn lqr_and_nqr_stabilize_the_default_body_for_delays_0p1_to_0p3() {
    for controller in [ControllerKind::Lqr, ControllerKind::Nqr] {
        for delay in [0.1, 0.2, 0.3] {
            let s = with(
                base(controller, delay),
                Overrides {
                    noise: Some(0.0),
                    initial_state: Some([1f64.to_radians(), 0.0, 0.0, 0.0]),
                    ..Default::default()
                },
            );
            let (summary, traj) = simulate_standing(&s, &format!("{controller:?} delay {delay}"));
            assert_eq!(summary.steps, 2000);
            let worst = max_abs_angle(&traj);
            assert!(
                worst < BOUND_RAD,
                "{controller:?} delay {delay}: max |angle| {worst}"
            );
            assert_eq!(summary.solver.fallbacks, 0, "{controller:?} delay {delay}");
        }
    }
}

/// With noise, on the default body, for each delay at a noise level for which the physics
/// allows bounded sway: the level is chosen so that the unavoidable prediction error
/// ([`prediction_error_std`]) is 0.5°; the closed loop must then stay within the bound, and its
/// sway must not be smaller than that lower bound (a controller cannot beat it).
#[test]
fn lqr_and_nqr_keep_the_noisy_linear_plant_bounded_for_delays_0p1_to_0p3() {
    for controller in [ControllerKind::Lqr, ControllerKind::Nqr] {
        for delay in [0.1, 0.2, 0.3] {
            let mut s = with(
                base(controller, delay),
                Overrides {
                    noise: Some(1.0),
                    ..Default::default()
                },
            );
            s.noise.sigma = 0.5f64.to_radians() / prediction_error_std(&s);
            let (summary, traj) = simulate_standing(&s, &format!("{controller:?} delay {delay}"));
            let worst = max_abs_angle(&traj);
            assert!(
                worst < BOUND_RAD,
                "{controller:?} delay {delay} noise {}: max |angle| {worst}",
                s.noise.sigma
            );
            // Regression: a warm start from the all-zero plan of the first steps (inside the
            // quartic's dead zone) used to blow up and fall back to Clarabel.
            assert_eq!(summary.solver.fallbacks, 0, "{controller:?} delay {delay}");
            let rms = |i: usize| {
                (traj.state.iter().map(|x| x[i] * x[i]).sum::<f64>() / traj.state.len() as f64)
                    .sqrt()
            };
            let rms_max = rms(0).max(rms(1));
            // The bound is on the larger of the two angles' std; allow 20 % for the finite
            // sample (2000 correlated steps).
            assert!(
                rms_max > 0.8 * 0.5f64.to_radians(),
                "{controller:?} delay {delay}: rms {rms_max} below the lower bound"
            );
        }
    }
}

/// The printed li2012 body has a 16 1/s hip mode: at the paper's noise level 0.01 and 0.2 s
/// delays (0.4 s loop), the unavoidable prediction error alone is tens of degrees, so no
/// controller can keep it upright. This records that finding (see the README).
#[test]
fn the_printed_body_cannot_stand_the_papers_noise_with_0p2_s_delays() {
    let s = with(
        base(ControllerKind::Lqr, 0.2),
        Overrides {
            noise: Some(0.01),
            ..Default::default()
        },
    );
    assert!(
        prediction_error_std(&s) > 0.5,
        "{}",
        prediction_error_std(&s)
    );
    let (summary, _) = simulate(&s).unwrap();
    assert!(summary.fell || summary.left_small_angle_range_at_s.is_some());
}

#[test]
fn noise_free_run_from_upright_stays_exactly_upright() {
    for controller in [ControllerKind::Lqr, ControllerKind::Nqr] {
        for estimator in [EstimatorKind::Kalman, EstimatorKind::Exact] {
            for plant in [PlantKind::Linear, PlantKind::Nonlinear] {
                let s = with(
                    state_noise_base(),
                    Overrides {
                        noise: Some(0.0),
                        duration: Some(5.0),
                        controller: Some(controller),
                        estimator: Some(estimator),
                        plant: Some(plant),
                        ..Default::default()
                    },
                );
                let (summary, traj) = simulate(&s).unwrap();
                assert!(!summary.fell);
                for (k, x) in traj.state.iter().enumerate() {
                    assert_eq!(
                        *x, [0.0; 4],
                        "{controller:?}/{estimator:?}/{plant:?} step {k}"
                    );
                }
                for u in &traj.torque {
                    assert_eq!(*u, [0.0; 2]);
                }
            }
        }
    }
}

#[test]
fn an_initial_lean_decays() {
    for controller in [ControllerKind::Lqr, ControllerKind::Nqr] {
        for plant in [PlantKind::Linear, PlantKind::Nonlinear] {
            let s = with(
                state_noise_base(),
                Overrides {
                    noise: Some(0.0),
                    duration: Some(30.0),
                    controller: Some(controller),
                    plant: Some(plant),
                    initial_state: Some([0.02, 0.0, 0.0, 0.0]),
                    ..Default::default()
                },
            );
            let (_, traj) = simulate_standing(&s, &format!("{controller:?}/{plant:?}"));
            let last = traj.state.last().unwrap();
            // The quartic cost barely charges small COP deviations (its dead zone), so the NQR
            // returns to upright more slowly than the LQR; both must have removed most of the
            // lean after 30 s.
            assert!(
                last[0].abs() < 0.1 * 0.02,
                "{controller:?}/{plant:?}: theta1 at the end {}",
                last[0]
            );
            assert!(
                last[1].abs() < 0.1 * 0.02,
                "{controller:?}/{plant:?}: theta2 at the end {}",
                last[1]
            );
        }
    }
}

#[test]
fn same_seed_is_bit_identical_and_different_seeds_differ() {
    let s = with(
        state_noise_base(),
        Overrides {
            duration: Some(5.0),
            noise: Some(0.1),
            sensor_noise: Some(0.001),
            ..Default::default()
        },
    );
    let (_, a) = simulate(&s).unwrap();
    let (_, b) = simulate(&s).unwrap();
    assert_eq!(a.state, b.state);
    assert_eq!(a.torque, b.torque);
    assert_eq!(a.cop_m, b.cop_m);
    assert_eq!(a.process_noise, b.process_noise);
    let (_, c) = simulate(&with(
        s.clone(),
        Overrides {
            seed: Some(1),
            ..Default::default()
        },
    ))
    .unwrap();
    assert_ne!(a.state, c.state);
}

#[test]
fn the_nonlinear_plant_falls_and_stops_there() {
    // A 20° lean with a 0.3 s loop delay each way cannot be recovered within the foot.
    let s = with(
        state_noise_base(),
        Overrides {
            noise: Some(0.0),
            duration: Some(10.0),
            plant: Some(PlantKind::Nonlinear),
            controller: Some(ControllerKind::Lqr),
            sensory_delay: Some(0.3),
            motor_delay: Some(0.3),
            initial_state: Some([0.35, 0.0, 0.0, 0.0]),
            ..Default::default()
        },
    );
    let (summary, traj) = simulate(&s).unwrap();
    assert!(summary.fell);
    let t = summary.fell_at_s.unwrap();
    assert!(t < 10.0);
    assert_eq!(traj.t_s.len(), summary.steps);
    assert_eq!(*traj.t_s.last().unwrap(), t);
    let reason = summary.fall_reason.unwrap();
    assert!(
        reason.contains("base of support") || reason.contains("limit"),
        "{reason}"
    );
}

/// An ensemble run in parallel gives, seed by seed, exactly the single runs, and its
/// statistics are the mean and sample standard deviation of those runs.
#[test]
fn ensemble_equals_single_runs_and_its_statistics() {
    let s = with(
        state_noise_base(),
        Overrides {
            body: Some(posture::model::Body::winter()),
            controller: Some(ControllerKind::Lqr),
            noise: Some(0.005),
            duration: Some(5.0),
            seed: Some(11),
            ..Default::default()
        },
    );
    let runs = posture::sim::run_ensemble(&s, 3, 2, &|| {}).unwrap();
    let mut ankle = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        let (single, _) = simulate(&with(
            s.clone(),
            Overrides {
                seed: Some(11 + i as u64),
                ..Default::default()
            },
        ))
        .unwrap();
        assert_eq!(r.metrics, single.metrics, "seed {}", 11 + i);
        ankle.push(single.metrics.ankle.mean_abs_deg);
    }
    let mean = ankle.iter().sum::<f64>() / 3.0;
    let std = (ankle.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let st = posture::sim::EnsembleStats::of(&runs);
    let got_mean = st.mean.ankle.mean_abs_deg;
    let got_std = st.std.ankle.mean_abs_deg;
    // Same arithmetic up to summation order.
    assert!((got_mean - mean).abs() <= 1e-12 * mean.abs());
    assert!((got_std - std).abs() <= 1e-9 * std.abs().max(1e-300));
    assert!(std > 0.0, "different seeds must differ");
}
