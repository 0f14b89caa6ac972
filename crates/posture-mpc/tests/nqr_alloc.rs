//! The Newton solve loop does not allocate: a counting global allocator sees no allocation
//! on this thread during cold and warm Newton solves and controller calls (after
//! construction).

mod counting_alloc;
mod nqr_support;

use counting_alloc::{allocations, allocations_during};
use nalgebra::Vector4;
use nqr_support::*;
use posture_mpc::nqr::{NewtonOutcome, Nqr, NqrSettings, NqrWeights, Start};
use posture_mpc::Controller;

#[test]
fn newton_solves_do_not_allocate() {
    let m = model(0.01);
    let w = NqrWeights::default();
    let k = lqr_gain(&m, w.q, w.r1, w.r2);
    let mut settings = NqrSettings::default();
    settings.newton.trace = true;
    let mut s = solver(&m, w, 400, settings);
    let x0 = Vector4::new(0.03, -0.02, 0.01, 0.0);
    let x1 = m.a * x0 - m.b * (k * x0);

    let ((ok1, ok2, ok3), during) = allocations_during(|| {
        let ok1 = s
            .solve_newton(&x0, Start::Cold)
            .unwrap()
            .status
            .newton
            .outcome;
        let ok2 = s
            .solve_newton(&x1, Start::Warm)
            .unwrap()
            .status
            .newton
            .outcome;
        let ok3 = s.solve(&x1, Start::Warm).unwrap().status.newton.outcome;
        (ok1, ok2, ok3)
    });
    assert_eq!(
        (ok1, ok2, ok3),
        (
            NewtonOutcome::Converged,
            NewtonOutcome::Converged,
            NewtonOutcome::Converged
        )
    );
    assert!(!s.solution().cost_trace.is_empty());
    assert_eq!(during, 0, "{during} allocations inside Newton solves");

    let mut ctl = Nqr::new(&m, w, 400, k, NqrSettings::default()).unwrap();
    let mut x = x0;
    let ((), during) = allocations_during(|| {
        for _ in 0..5 {
            let (u, _) = ctl.command(&x).unwrap();
            x = m.a * x + m.b * u;
        }
    });
    assert_eq!(during, 0, "{during} allocations inside controller calls");

    // The counter does count: a Clarabel solve allocates.
    let before = allocations();
    s.solve_clarabel(&x0).unwrap();
    assert!(allocations() > before);
}
