//! The Clarabel fallback: forced by making Newton fail (`newton.max_iterations = 0`), it is
//! used automatically, reported, and gives the Newton answer.

mod nqr_support;

use nalgebra::Vector4;
use nqr_support::*;
use posture_mpc::nqr::{NewtonOutcome, Nqr, NqrSettings, NqrWeights, Start};
use posture_mpc::{Backend, Controller};

/// Same tolerances as `nqr_clarabel` (commands relative to the largest planned command,
/// cost relative), for the same reason.
const COMMAND_TOL: f64 = 1e-6;
const COST_TOL: f64 = 1e-9;

fn failing_newton() -> NqrSettings {
    let mut s = NqrSettings::default();
    s.newton.max_iterations = 0;
    s
}

#[test]
fn forced_newton_failure_falls_back_to_clarabel_with_the_same_answer() {
    for (dt, n, amp, seed) in [(0.1, 40, 1e-3, 7), (0.1, 40, 0.1, 8), (0.01, 400, 0.03, 9)] {
        let m = model(dt);
        let w = NqrWeights::default();
        let k = lqr_gain(&m, w.q, w.r1, w.r2);
        let x0 = predicted_state(&m, &k, 0.2, dt, amp, seed);
        let mut normal = solver(&m, w, n, NqrSettings::default());
        let reference = normal.solve(&x0, Start::Cold).unwrap().clone();
        assert_eq!(reference.status.backend, Backend::Newton);
        assert!(!reference.status.fell_back);
        assert!(reference.status.clarabel.is_none());

        let mut failing = solver(&m, w, n, failing_newton());
        let sol = failing.solve(&x0, Start::Cold).unwrap();
        let st = &sol.status;
        assert_eq!(st.backend, Backend::Clarabel);
        assert!(st.fell_back);
        assert_eq!(st.newton.outcome, NewtonOutcome::MaxIterations);
        assert_eq!(st.newton.iterations, 0);
        let cl = st.clarabel.as_ref().expect("Clarabel report");
        assert!(cl.status == "Solved" || cl.status == "AlmostSolved");
        assert!(cl.iterations > 0);
        let cs = st.control_status();
        assert_eq!(cs.backend, Backend::Clarabel);
        assert!(cs.fell_back);
        assert_eq!(cs.iterations, cl.iterations as usize);
        assert!(cs.time_s > 0.0);

        let (du, dc) = plan_difference(sol, &reference);
        assert!(
            du <= COMMAND_TOL,
            "dt {dt} amp {amp}: commands differ by {du:e}"
        );
        assert!(dc <= COST_TOL, "dt {dt} amp {amp}: costs differ by {dc:e}");
    }
}

#[test]
fn controller_reports_the_fallback() {
    let dt = 0.1;
    let m = model(dt);
    let w = NqrWeights::default();
    let k = lqr_gain(&m, w.q, w.r1, w.r2);
    let mut ctl = Nqr::new(&m, w, 40, k, failing_newton()).unwrap();
    let mut reference = Nqr::new(&m, w, 40, k, NqrSettings::default()).unwrap();
    let mut x = Vector4::new(0.02, -0.01, 0.0, 0.01);
    for _ in 0..3 {
        let (u, st) = ctl.command(&x).unwrap();
        let (ur, sr) = reference.command(&x).unwrap();
        assert_eq!(st.backend, Backend::Clarabel);
        assert!(st.fell_back);
        assert_eq!(sr.backend, Backend::Newton);
        assert!(!sr.fell_back);
        assert!(
            (u - ur).amax() <= COMMAND_TOL * ur.amax(),
            "{u:?} vs {ur:?}"
        );
        x = m.a * x + m.b * ur;
    }
}

#[test]
fn disabled_fallback_returns_the_newton_iterate_with_its_outcome() {
    let m = model(0.1);
    let w = NqrWeights::default();
    let k = lqr_gain(&m, w.q, w.r1, w.r2);
    let mut settings = failing_newton();
    settings.fallback.enabled = false;
    let mut s = solver(&m, w, 40, settings);
    let x0 = Vector4::new(0.02, -0.01, 0.0, 0.01);
    let sol = s.solve(&x0, Start::Cold).unwrap();
    assert_eq!(sol.status.backend, Backend::Newton);
    assert!(!sol.status.fell_back);
    assert_eq!(sol.status.newton.outcome, NewtonOutcome::MaxIterations);
    // No Newton step was taken: the plan is the LQR rollout (the cold start; in modal
    // coordinates, so equal up to rounding).
    let lqr = -(k * x0);
    assert!((sol.first_command() - lqr).amax() <= 1e-12 * lqr.amax());
}
