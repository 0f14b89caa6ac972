//! Newton and Clarabel (the second-order-cone form) agree on seeded instances.
//!
//! Clarabel runs with the solver's default fallback tolerances `tol_gap_abs = tol_gap_rel =
//! tol_feas = 1e-11` on the rescaled problem (DESIGN: `FallbackSettings`), three orders
//! tighter than Clarabel's defaults, which is what the 1e-6 command agreement needs.

mod nqr_support;

use nqr_support::*;
use posture_mpc::nqr::{NewtonOutcome, NqrSettings, NqrWeights, Start};
use posture_mpc::Backend;

/// Commands, max-norm difference relative to the largest planned command (`p = 4` and
/// `p = 2`), as asked by the issue. Measured on these instances: 6e-11 .. 4e-8 (`p = 4`, the
/// largest for the smallest leans, where Clarabel needs the most iterations), 3e-13 (`p = 2`).
const COMMAND_TOL: f64 = 1e-6;

/// Cost, relative (`p = 4`, `p = 2`). Measured 5e-15 .. 1.3e-10.
const COST_TOL: f64 = 1e-9;

/// `p = 6`: Clarabel's power cone (a nonsymmetric cone, without Nesterov-Todd scaling)
/// stops further from the optimum at the same tolerances: measured up to 4.6e-7 in the
/// commands and 9e-10 in the cost, so a 20x margin each.
const P6_COMMAND_TOL: f64 = 1e-5;
const P6_COST_TOL: f64 = 2e-8;

/// Dynamics defect of Clarabel's trajectory relative to the largest state (its primal
/// residual is below 1e-11 on the rescaled problem).
const DEFECT_TOL: f64 = 1e-9;

#[allow(clippy::too_many_arguments)]
fn compare_with(
    p: u32,
    dt: f64,
    n: usize,
    delay: f64,
    amps: &[f64],
    seed: u64,
    command_tol: f64,
    cost_tol: f64,
) {
    let m = model(dt);
    let w = NqrWeights {
        p,
        ..NqrWeights::default()
    };
    let k = lqr_gain(&m, w.q, w.r1, w.r2);
    let mut s = solver(&m, w, n, NqrSettings::default());
    for (i, &amp) in amps.iter().enumerate() {
        let x0 = predicted_state(&m, &k, delay, dt, amp, seed + i as u64);
        let newton = s.solve_newton(&x0, Start::Cold).unwrap().clone();
        assert_eq!(newton.status.newton.outcome, NewtonOutcome::Converged);
        let clar = s.solve_clarabel(&x0).unwrap().clone();
        assert_eq!(clar.status.backend, Backend::Clarabel);
        let (du, dc) = plan_difference(&clar, &newton);
        let tag = format!("p {p} dt {dt} N {n} delay {delay} amp {amp}");
        assert!(du <= command_tol, "{tag}: commands differ by {du:e} (rel)");
        assert!(
            dc <= cost_tol,
            "{tag}: costs {} vs {} (rel {dc:e})",
            newton.cost,
            clar.cost
        );
        // Clarabel's cost is that of its own state trajectory, which satisfies the dynamics.
        let defect = dynamics_defect(&m, &clar.states, &clar.commands);
        assert!(
            defect <= DEFECT_TOL,
            "{tag}: Clarabel dynamics defect {defect:e}"
        );
        assert!((clar.states[0] - x0).amax() <= DEFECT_TOL * x0.amax());
        // Newton's optimum is no worse than Clarabel's point (both feasible).
        assert!(newton.cost <= clar.cost * (1.0 + cost_tol));
    }
}

fn compare(p: u32, dt: f64, n: usize, delay: f64, amps: &[f64], seed: u64) {
    compare_with(p, dt, n, delay, amps, seed, COMMAND_TOL, COST_TOL);
}

const AMPS: [f64; 4] = [1e-4, 1e-3, 1e-2, 1e-1];

#[test]
fn quartic_dt_0_1_no_delay() {
    compare(4, 0.1, 40, 0.0, &AMPS, 1000);
}

#[test]
fn quartic_dt_0_1_delay_0_2() {
    compare(4, 0.1, 40, 0.2, &AMPS, 2000);
}

#[test]
fn quartic_dt_0_01_no_delay() {
    compare(4, 0.01, 400, 0.0, &AMPS, 3000);
}

#[test]
fn quartic_dt_0_01_delay_0_2() {
    compare(4, 0.01, 400, 0.2, &AMPS, 4000);
}

/// `p = 2` (Clarabel: equality-constrained QP) and `p = 6` (Clarabel: SOC + power cone).
#[test]
fn other_powers_dt_0_1() {
    compare(2, 0.1, 40, 0.2, &[1e-3, 1e-1], 5000);
    compare_with(
        6,
        0.1,
        40,
        0.2,
        &[1e-3, 1e-2, 1e-1],
        6000,
        P6_COMMAND_TOL,
        P6_COST_TOL,
    );
}
