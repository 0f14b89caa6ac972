//! Issue #32, class 1: a stop flag reaches inside the NQR solve (checked before every Newton
//! iteration and before the Clarabel fallback), and an unset flag changes nothing.

mod nqr_support;

use std::sync::atomic::AtomicBool;

use nalgebra::Vector4;
use nqr_support::*;
use posture_mpc::nqr::{NqrSettings, NqrWeights, Start};
use posture_mpc::{Cancel, Controller, ErrorKind, MpcError, Nqr};

#[test]
fn a_set_flag_stops_the_solve_before_its_first_newton_iteration() {
    let m = model(0.1);
    let w = NqrWeights::default();
    let x0 = Vector4::new(0.02, -0.01, 0.0, 0.0);
    let set = AtomicBool::new(true);
    for fallback in [true, false] {
        let mut settings = NqrSettings::default();
        settings.fallback.enabled = fallback;
        let mut s = solver(&m, w, 40, settings);
        let e = s
            .solve_cancellable(&x0, Start::Cold, Cancel::new(&set))
            .unwrap_err();
        assert!(matches!(e, MpcError::Interrupted(_)), "{e:?}");
        assert_eq!(e.kind(), ErrorKind::Interrupted);
        // A stopped solve leaves no warm start: the next solve is the cold one.
        let after = s.solve(&x0, Start::Warm).unwrap().clone();
        let cold = solver(&m, w, 40, settings)
            .solve(&x0, Start::Cold)
            .unwrap()
            .clone();
        assert_eq!(after.commands, cold.commands);
    }
    // The controller form goes through the same solve.
    let mut c = Nqr::new(
        &m,
        w,
        40,
        lqr_gain(&m, w.q, w.r1, w.r2),
        NqrSettings::default(),
    )
    .unwrap();
    let e = c.command_cancellable(&x0, Cancel::new(&set)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Interrupted);
}

#[test]
fn an_unset_flag_gives_the_solution_bit_for_bit() {
    let m = model(0.1);
    let w = NqrWeights::default();
    let x0 = Vector4::new(0.02, -0.01, 0.0, 0.0);
    let unset = AtomicBool::new(false);
    let mut a = solver(&m, w, 40, NqrSettings::default());
    let mut b = solver(&m, w, 40, NqrSettings::default());
    for _ in 0..3 {
        let sa = a.solve(&x0, Start::Warm).unwrap().clone();
        let sb = b
            .solve_cancellable(&x0, Start::Warm, Cancel::new(&unset))
            .unwrap()
            .clone();
        assert_eq!(sa.commands, sb.commands);
        assert_eq!(sa.cost.to_bits(), sb.cost.to_bits());
        assert_eq!(sa.status.newton, sb.status.newton);
    }
}
