//! Bad input gives `MpcError::InvalidParameter` naming the parameter; nothing panics.

mod nqr_support;

use nalgebra::{Matrix2x4, Vector4};
use nqr_support::*;
use posture_model::{Body, LinearModel};
use posture_mpc::nqr::{
    horizon_steps, NewtonOutcome, Nqr, NqrSettings, NqrSolver, NqrWeights, Start,
};
use posture_mpc::{Controller, MpcError};

fn name_of(e: MpcError) -> String {
    match e {
        MpcError::InvalidParameter(posture_mpc::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

fn new_with(w: NqrWeights) -> Result<NqrSolver, MpcError> {
    let m = model(0.1);
    NqrSolver::new(&m, w, 40, Matrix2x4::zeros(), NqrSettings::default())
}

#[test]
fn bad_weights_are_named() {
    let d = NqrWeights::default();
    let cases = [
        (NqrWeights { q: -1.0, ..d }, "q"),
        (NqrWeights { q: f64::NAN, ..d }, "q"),
        (
            NqrWeights {
                q: f64::INFINITY,
                ..d
            },
            "q",
        ),
        (NqrWeights { r1: 0.0, ..d }, "r1"),
        (NqrWeights { r1: -2.0, ..d }, "r1"),
        (NqrWeights { r2: f64::NAN, ..d }, "r2"),
        (NqrWeights { r2: 0.0, ..d }, "r2"),
        (NqrWeights { p: 3, ..d }, "p"),
        (NqrWeights { p: 0, ..d }, "p"),
        (NqrWeights { p: 1, ..d }, "p"),
    ];
    for (w, name) in cases {
        assert_eq!(name_of(new_with(w).unwrap_err()), name, "{w:?}");
    }
    // q = 0 is valid (no COP cost: the optimum is u = 0).
    let mut s = new_with(NqrWeights { q: 0.0, ..d }).unwrap();
    let sol = s
        .solve(&Vector4::new(0.01, 0.0, 0.0, 0.0), Start::Cold)
        .unwrap();
    assert!(max_abs(&sol.commands) <= 1e-12);
    // Large even p is valid.
    assert!(new_with(NqrWeights { p: 8, ..d }).is_ok());
}

#[test]
fn bad_horizon_model_gain_settings_and_state_are_named() {
    let m = model(0.1);
    let w = NqrWeights::default();
    let k = Matrix2x4::zeros();
    let s = NqrSettings::default();
    assert_eq!(
        name_of(NqrSolver::new(&m, w, 0, k, s).unwrap_err()),
        "horizon"
    );
    let si = LinearModel::linearize(&Body::li2012())
        .unwrap()
        .discretize(0.1)
        .unwrap();
    assert_eq!(
        name_of(NqrSolver::new(&si, w, 40, k, s).unwrap_err()),
        "model.units"
    );
    let mut bad = m;
    bad.a[(0, 0)] = f64::NAN;
    assert_eq!(
        name_of(NqrSolver::new(&bad, w, 40, k, s).unwrap_err()),
        "model"
    );
    let mut kb = k;
    kb[(1, 2)] = f64::INFINITY;
    assert_eq!(
        name_of(NqrSolver::new(&m, w, 40, kb, s).unwrap_err()),
        "cold_gain"
    );
    let with_settings = |change: fn(&mut NqrSettings)| {
        let mut sb = s;
        change(&mut sb);
        name_of(NqrSolver::new(&m, w, 40, k, sb).unwrap_err())
    };
    assert_eq!(
        with_settings(|s| s.line_search.armijo = 0.7),
        "line_search.armijo"
    );
    assert_eq!(
        with_settings(|s| s.line_search.backtrack = 1.0),
        "line_search.backtrack"
    );
    assert_eq!(
        with_settings(|s| s.newton.tolerance = -1.0),
        "newton.tolerance"
    );
    assert_eq!(
        with_settings(|s| s.fallback.tol_feas = 0.0),
        "fallback.tol_feas"
    );

    let mut sb = s;
    sb.fallback.tol_feas = 0.0;
    let mut solver = NqrSolver::new(&m, w, 40, k, s).unwrap();
    assert_eq!(
        name_of(solver.set_settings(sb).unwrap_err()),
        "fallback.tol_feas"
    );
    for x in [
        Vector4::new(f64::NAN, 0.0, 0.0, 0.0),
        Vector4::new(0.0, 0.0, f64::INFINITY, 0.0),
    ] {
        assert_eq!(name_of(solver.solve(&x, Start::Cold).unwrap_err()), "x0");
        assert_eq!(
            name_of(solver.solve_newton(&x, Start::Warm).unwrap_err()),
            "x0"
        );
        assert_eq!(name_of(solver.solve_clarabel(&x).unwrap_err()), "x0");
    }
    let mut ctl = Nqr::new(&m, w, 40, k, s).unwrap();
    assert_eq!(
        name_of(
            ctl.command(&Vector4::new(0.0, f64::NAN, 0.0, 0.0))
                .unwrap_err()
        ),
        "x0"
    );
}

/// Edge cases that are valid: the upright state and a one-step horizon.
#[test]
fn zero_state_and_one_step_horizon() {
    let m = model(0.1);
    let w = NqrWeights::default();
    let k = lqr_gain(&m, w.q, w.r1, w.r2);
    let mut s = solver(&m, w, 40, NqrSettings::default());
    let sol = s.solve(&Vector4::zeros(), Start::Cold).unwrap();
    assert_eq!(sol.status.newton.outcome, NewtonOutcome::Converged);
    assert_eq!(sol.cost, 0.0);
    assert!(sol.commands.iter().all(|u| u.amax() == 0.0));
    let sol = s.solve_clarabel(&Vector4::zeros()).unwrap();
    assert!(max_abs(&sol.commands) <= 1e-9);
    let mut one = NqrSolver::new(&m, w, 1, k, NqrSettings::default()).unwrap();
    let x0 = Vector4::new(0.01, 0.0, 0.0, 0.0);
    let a = one.solve(&x0, Start::Cold).unwrap().clone();
    assert_eq!(a.commands.len(), 1);
    assert_eq!(a.states.len(), 2);
    assert_eq!(a.status.newton.outcome, NewtonOutcome::Converged);
    let b = one.solve_clarabel(&x0).unwrap();
    // Here the optimal torque is tiny (~1e-9 for a 0.01 rad lean: one step of quartic COP cost
    // is not worth more), so compare on the scale of the state, where Clarabel's tolerances
    // (1e-11 on the problem scaled by |x0|) apply, and by cost.
    assert!((a.commands[0] - b.commands[0]).amax() <= 1e-8 * x0.amax());
    assert!(a.cost <= b.cost * (1.0 + 1e-9));
}

#[test]
fn horizon_in_seconds_must_be_whole_steps() {
    assert_eq!(horizon_steps(4.0, 0.1).unwrap(), 40);
    assert_eq!(horizon_steps(4.0, 0.01).unwrap(), 400);
    assert_eq!(name_of(horizon_steps(4.05, 0.1).unwrap_err()), "horizon");
    assert_eq!(name_of(horizon_steps(-4.0, 0.1).unwrap_err()), "horizon");
    assert_eq!(
        name_of(horizon_steps(f64::NAN, 0.1).unwrap_err()),
        "horizon"
    );
    assert_eq!(name_of(horizon_steps(0.001, 0.1).unwrap_err()), "horizon");
    assert_eq!(name_of(horizon_steps(4.0, 0.0).unwrap_err()), "dt");
}
