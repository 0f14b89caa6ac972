//! Newton in modal coordinates (the default when `a` has a real, well-conditioned modal
//! basis) and in the original coordinates give the same solution.

mod nqr_support;

use nqr_support::*;
use posture_model::{Body, LinearModel, Units};
use posture_mpc::nqr::{NewtonOutcome, NqrSettings, NqrSolver, NqrWeights, Start};

/// Newton is affine invariant, so the two iterations differ only by rounding, amplified by
/// at most the modal basis' condition number (~10 for li2012) and by the ill-conditioning of
/// the plan's divergent tail; measured 2e-14 .. 2e-13. Commands relative to the largest, cost
/// relative.
const COMMAND_TOL: f64 = 1e-9;
const COST_TOL: f64 = 1e-12;

fn original_coordinates() -> NqrSettings {
    let mut s = NqrSettings::default();
    s.newton.modal = false;
    s
}

#[test]
fn modal_and_original_coordinates_agree() {
    for (dt, n) in [(0.1, 40), (0.01, 400)] {
        let m = model(dt);
        let w = NqrWeights::default();
        let k = lqr_gain(&m, w.q, w.r1, w.r2);
        let mut modal = solver(&m, w, n, NqrSettings::default());
        let mut orig = solver(&m, w, n, original_coordinates());
        assert!(modal.uses_modal_coordinates());
        assert!(!orig.uses_modal_coordinates());
        for (i, amp) in [1e-4, 1e-2, 1e-1].into_iter().enumerate() {
            let x0 = predicted_state(&m, &k, 0.2, dt, amp, 700 + i as u64);
            let a = modal.solve_newton(&x0, Start::Cold).unwrap().clone();
            let b = orig.solve_newton(&x0, Start::Cold).unwrap().clone();
            assert_eq!(a.status.newton.outcome, NewtonOutcome::Converged);
            assert_eq!(b.status.newton.outcome, NewtonOutcome::Converged);
            let (du, dc) = plan_difference(&a, &b);
            assert!(
                du <= COMMAND_TOL,
                "dt {dt} amp {amp}: commands differ by {du:e}"
            );
            assert!(dc <= COST_TOL, "dt {dt} amp {amp}: costs differ by {dc:e}");
            // The states are returned in the original coordinates.
            assert!(dynamics_defect(&m, &a.states, &a.commands) <= 1e-12);
            assert_eq!(a.states[0], x0);
            // Warm starts in both.
            let x1 = m.a * x0 + m.b * b.commands[0];
            let a1 = modal.solve_newton(&x1, Start::Warm).unwrap().clone();
            let b1 = orig.solve_newton(&x1, Start::Warm).unwrap().clone();
            assert!(a1.status.newton.warm_started && b1.status.newton.warm_started);
            let du = max_diff(&a1.commands, &b1.commands) / max_abs(&b1.commands);
            assert!(
                du <= COMMAND_TOL,
                "warm, dt {dt} amp {amp}: commands differ by {du:e}"
            );
        }
    }
}

#[test]
fn every_body_preset_has_a_modal_basis() {
    for name in ["li2012", "winter", "mihelj2003"] {
        let body = Body::preset(name).unwrap();
        let units = Units::of(&body);
        for dt in [0.1, 0.01, 0.001] {
            let m = LinearModel::linearize(&body)
                .unwrap()
                .nondimensional(&units)
                .unwrap()
                .discretize(units.time_to_nd(dt))
                .unwrap();
            let w = NqrWeights::default();
            let k = lqr_gain(&m, w.q, w.r1, w.r2);
            let s = NqrSolver::new(&m, w, 10, k, NqrSettings::default()).unwrap();
            assert!(s.uses_modal_coordinates(), "{name} at dt {dt}");
        }
    }
}
