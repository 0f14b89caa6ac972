//! Runs a researcher can trust (issue 11): the predictability floor against a Monte Carlo,
//! no controller below the floor, falls reported as falls, band-limited motor noise whose
//! COP RMS does not depend on `dt` (and why the energy still does).

use posture_model::Body;
use posture_sim::{
    predictability_floor, run, simulate, BaseOfSupport, ControllerKind, FallKind, NoiseInput,
    NullRecorder, Overrides, PlantKind, Scenario,
};

/// The base these tests were written for: the default young adult's body, delays and plant
/// with the NQR (q = 10) and white state noise (the default now has the LQR and band-limited
/// motor noise fitted to recordings); each test sets what it varies.
fn scenario(o: Overrides) -> Scenario {
    let base = Scenario {
        controller: posture_sim::ControllerSpec::default(),
        noise: posture_sim::Noise {
            sigma: posture_sim::SMALL_STATE_NOISE,
            ..posture_sim::Noise::default()
        },
        ..Scenario::default()
    };
    o.applied_to(base).expect("valid scenario")
}

/// A standable scenario on the realistic body and the paper's linear plant.
fn winter(noise: f64, input: NoiseInput, sensor: f64, controller: ControllerKind) -> Scenario {
    scenario(Overrides {
        body: Some(Body::winter()),
        controller: Some(controller),
        delay: Some(0.1),
        noise: Some(noise),
        noise_input: Some(input),
        sensor_noise: Some(sensor),
        plant: Some(PlantKind::Linear),
        base_of_support: Some(BaseOfSupport::Ignore),
        ..Default::default()
    })
}

/// [`winter`] with the LQR's muscle activation (the default young adult's 0.4 s).
fn with_muscle(mut s: Scenario) -> Scenario {
    s.controller.activation = true;
    s.controller.activation_tau_s = posture_sim::DEFAULT_ACTIVATION_TAU_S;
    s.validate().expect("valid scenario");
    s
}

/// Relative agreement asked of the floor against the Monte Carlo: 2% (the figure).
/// The Monte Carlo has 4000 runs of 8 error samples each; with 2000 runs (the figure)
/// the spread between seed sets was up to 2.5% on one joint, more than the 0.56% that
/// independent samples would give, so the samples within a run are not independent and the
/// run count is doubled (observed spread then within 1.5%).
const FLOOR_MC_REL_TOL: f64 = 0.02;
/// Runs of the Monte Carlo.
const MC_RUNS: u64 = 4000;
/// Error samples per run, spaced by more than the loop delay plus the filter's memory.
const MC_SAMPLE_TIMES_S: [f64; 8] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5];

/// Standard deviation per joint (deg) of the prediction error `x(k + n_a) - x̂(k + n_a | k)`
/// over `MC_RUNS` seeded closed-loop runs (the commands are known to the predictor, so the
/// LQR that keeps the states bounded does not change the error's statistics).
fn monte_carlo_floor(s: &Scenario) -> [f64; 2] {
    let d = s.delays().unwrap();
    let dt = s.timing.dt_s;
    let mut sum = [0.0; 2];
    let mut n = 0.0;
    for seed in 0..MC_RUNS {
        let sc = Scenario {
            seed: 1000 + seed,
            ..s.clone()
        };
        let mut sc = sc;
        sc.timing.duration_s = 5.0;
        let (summary, traj) = simulate(&sc).unwrap();
        assert!(!summary.fell);
        for t in MC_SAMPLE_TIMES_S {
            let k = (t / dt).round() as usize;
            let e0 = traj.state[k + d.n_a][0] - traj.estimate[k][0];
            let e1 = traj.state[k + d.n_a][1] - traj.estimate[k][1];
            sum[0] += e0 * e0;
            sum[1] += e1 * e1;
            n += 1.0;
        }
    }
    [
        (sum[0] / n).sqrt().to_degrees(),
        (sum[1] / n).sqrt().to_degrees(),
    ]
}

#[test]
fn the_floor_matches_a_monte_carlo_of_the_best_predictor() {
    let mut bad = Vec::new();
    for (name, s) in [
        (
            "state noise, exact measurements",
            winter(0.005, NoiseInput::State, 0.0, ControllerKind::Lqr),
        ),
        (
            "state noise, sensor noise",
            winter(0.005, NoiseInput::State, 0.002, ControllerKind::Lqr),
        ),
        (
            "band-limited torque noise",
            winter(0.01, NoiseInput::Torque, 0.0, ControllerKind::Lqr),
        ),
        (
            "motor noise through the muscle activation",
            with_muscle(winter(0.01, NoiseInput::Torque, 0.0, ControllerKind::Lqr)),
        ),
    ] {
        let floor = predictability_floor(&s).unwrap();
        let mc = monte_carlo_floor(&s);
        for (joint, f, m) in [("ankle", floor.ankle, mc[0]), ("hip", floor.hip, mc[1])] {
            let rel = (f - m).abs() / m;
            println!("{name}: {joint} floor {f:.5} deg, Monte Carlo {m:.5} deg ({rel:.4})");
            bad.push((name, joint, f, m, rel));
        }
    }
    bad.retain(|b| b.4 >= FLOOR_MC_REL_TOL);
    assert!(bad.is_empty(), "{bad:?}");
}

#[test]
fn no_controller_sways_less_than_the_floor() {
    for (controller, muscle) in [
        (ControllerKind::Lqr, false),
        (ControllerKind::Nqr, false),
        (ControllerKind::Lqr, true),
    ] {
        let base = winter(0.005, NoiseInput::State, 0.0, controller);
        let base = if muscle { with_muscle(base) } else { base };
        let floor = predictability_floor(&base).unwrap();
        for seed in 0..20 {
            let mut s = Scenario {
                seed,
                ..base.clone()
            };
            s.timing.duration_s = 20.0;
            let r = run(&s, &mut NullRecorder, None).unwrap();
            assert!(!r.fell);
            assert!(
                r.metrics.ankle.rms_deg >= floor.ankle && r.metrics.hip.rms_deg >= floor.hip,
                "{controller:?} seed {seed}: rms {} / {} deg below the floor {} / {}",
                r.metrics.ankle.rms_deg,
                r.metrics.hip.rms_deg,
                floor.ankle,
                floor.hip
            );
        }
    }
}

#[test]
fn the_papers_large_noise_case_falls_and_says_no_controller_could_stand() {
    let s = scenario(Overrides {
        delay: Some(0.2),
        noise: Some(0.1),
        body: Some(Body::li2012()),
        ..Default::default()
    });
    let r = run(&s, &mut NullRecorder, None).unwrap();
    assert!(r.fell && r.fell_at_s.unwrap() < 1.0, "{r:?}");
    assert!(r.metrics_until_s < r.fell_at_s.unwrap() + 1e-12);
    assert!(r.predictability_floor_deg.max_deg() > 11.0);
    let v = r.floor_verdict.expect("a verdict");
    assert!(v.contains("no controller could have stood"), "{v}");
    // Linear plant, base of support checked: the COP leaves the foot.
    let mut lin = s.clone();
    lin.plant.kind = PlantKind::Linear;
    let r = run(&lin, &mut NullRecorder, None).unwrap();
    assert!(matches!(
        r.fall_kind,
        Some(FallKind::Support) | Some(FallKind::Diverged)
    ));
}

#[test]
fn the_linear_plant_checks_the_base_of_support_unless_told_not_to() {
    // The printed body at the paper's conditions: its COP passes the toes early.
    let mut s = Scenario::named("li2012").unwrap();
    s.timing.duration_s = 20.0;
    let ignored = s.clone();
    s.plant.base_of_support = BaseOfSupport::Check;
    let checked = run(&s, &mut NullRecorder, None).unwrap();
    assert_eq!(checked.fall_kind, Some(FallKind::Support), "{checked:?}");
    let r = run(&ignored, &mut NullRecorder, None).unwrap();
    assert!(!r.fell);
    assert_eq!(r.base_of_support, BaseOfSupport::Ignore);
    // Metrics of a fall are those of the samples before it.
    assert!((checked.metrics_until_s - checked.fell_at_s.unwrap()).abs() < 1e-9);
}

/// Band-limited motor noise: the COP RMS does not depend on `dt` (5%, 20 seeds of 120 s).
///
/// The energy `sum |u dphi|` is printed, not asserted: it still grows with `dt` (8282 J at
/// dt 0.005 s against 8905 J at 0.01 s here), because the sampled loop's information delay is
/// the nominal delay plus about one `dt` (see
/// [`energy_dt_dependence_is_one_sample_of_extra_delay`]). A finding, stated in the README.
#[test]
fn band_limited_torque_noise_gives_the_same_sway_at_every_dt() {
    const REL_TOL: f64 = 0.05;
    let mean = |dt: f64| -> (f64, f64) {
        let (mut cop, mut energy) = (0.0, 0.0);
        for seed in 0..20 {
            let s = scenario(Overrides {
                body: Some(Body::winter()),
                controller: Some(ControllerKind::Lqr),
                delay: Some(0.1),
                noise: Some(0.01),
                noise_input: Some(NoiseInput::Torque),
                plant: Some(PlantKind::Linear),
                base_of_support: Some(BaseOfSupport::Ignore),
                dt: Some(dt),
                duration: Some(120.0),
                seed: Some(seed),
                ..Default::default()
            });
            let r = run(&s, &mut NullRecorder, None).unwrap();
            assert!(!r.fell);
            cop += r.metrics.cop.rms_mm / 20.0;
            energy += (r.metrics.ankle.energy_j + r.metrics.hip.energy_j) / 20.0;
        }
        (cop, energy)
    };
    let reference = mean(0.01);
    for dt in [0.005, 0.02] {
        let m = mean(dt);
        println!(
            "dt {dt}: COP rms {:.3} mm, energy {:.3} J (dt 0.01: {:.3}, {:.3})",
            m.0, m.1, reference.0, reference.1
        );
        assert!(
            (m.0 - reference.0).abs() / reference.0 < REL_TOL,
            "COP rms at dt {dt}: {m:?} vs {reference:?}"
        );
    }
}

/// Why the energy depends on `dt` (#11 point 4 does not hold for it): a sampled observer learns
/// the torque that acted during a step only from the next measurement, so the loop's
/// information delay is the nominal delay plus about one sample. On the default scenario with
/// a smooth torque noise (`tau` 1 s, whose seed-to-seed spread is small: the standard error of
/// a 20-seed mean energy is about 1.5%), the energy at dt 0.02 s lies between the energies at
/// dt 0.005 s with the same delays and with `EXTRA_DELAY_S` more sensory delay, at the delay
/// that interpolates it linearly `dt 0.02 - 0.005 = 15 ms` apart within a factor of 2
/// (measured with the CLI, 30 seeds: 145, 180 and 197 J, an interpolated 13.5 ms). The
/// energy difference is far beyond the 5% the issue asks for.
#[test]
fn energy_dt_dependence_is_one_sample_of_extra_delay() {
    /// Sensory delay added at the fine `dt`, s.
    const EXTRA_DELAY_S: f64 = 0.02;
    /// Fine sampling interval, s.
    const FINE_DT: f64 = 0.005;
    /// Coarse sampling interval, s.
    const COARSE_DT: f64 = 0.02;
    /// Accepted ratio of the interpolated extra delay to `COARSE_DT - FINE_DT`.
    const RATIO_RANGE: (f64, f64) = (0.5, 2.0);
    let energy = |dt: f64, extra: f64| -> f64 {
        let mut e = 0.0;
        for seed in 0..20 {
            let s = Overrides {
                noise_tau: Some(1.0),
                sensory_delay: Some(0.1 + extra),
                motor_delay: Some(0.1),
                dt: Some(dt),
                duration: Some(120.0),
                seed: Some(seed),
                ..Default::default()
            }
            .applied_to(Scenario::default())
            .expect("valid scenario");
            let r = run(&s, &mut NullRecorder, None).unwrap();
            assert!(!r.fell, "dt {dt}, extra delay {extra}, seed {seed} fell");
            e += (r.metrics.ankle.energy_j + r.metrics.hip.energy_j) / 20.0;
        }
        e
    };
    let fine = energy(FINE_DT, 0.0);
    let coarse = energy(COARSE_DT, 0.0);
    let fine_delayed = energy(FINE_DT, EXTRA_DELAY_S);
    println!(
        "energy: dt {FINE_DT} {fine:.2} J, dt {COARSE_DT} {coarse:.2} J, \
         dt {FINE_DT} with {EXTRA_DELAY_S} s more delay {fine_delayed:.2} J"
    );
    assert!(
        fine < coarse && coarse < fine_delayed,
        "{fine} < {coarse} < {fine_delayed}"
    );
    let extra = EXTRA_DELAY_S * (coarse - fine) / (fine_delayed - fine);
    let ratio = extra / (COARSE_DT - FINE_DT);
    assert!(
        ratio > RATIO_RANGE.0 && ratio < RATIO_RANGE.1,
        "interpolated extra delay {extra} s"
    );
}
