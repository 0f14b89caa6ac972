//! The continuous-time LQG of the second paper on the extended plant (mihelj2003, 0.1 s
//! delay, 0.1 s activation, Padé order 4) and its discrete runtime.
//!
//! Run with `--nocapture` to see the poles.

mod counting_alloc;

use counting_alloc::allocations_during;
use faer::Mat;
use nalgebra::{Complex, DMatrix, DVector};
use posture_model::{Body, ExtendedPlant, ExtendedSettings, StateBlock};
use posture_mpc::riccati::{solve_care, RiccatiSettings};
use posture_mpc::{
    LoopPart, LqgController, LqgDesign, LqgNoise, LqgSettings, LqgWeights, MpcError,
};

/// Scalar CARE vs its closed form: both are a handful of flops, so rounding only.
const SCALAR_TOL: f64 = 1e-12;
/// Relative CARE residual (terms that cancel, see `riccati`): a backward-stable solve of a
/// 14-state problem gives `O(n ε) ≈ 3e-15`; 1e-10 leaves room for the conditioning of the
/// extended plant (pole magnitudes from 1 to 40 per τ) without admitting a wrong solution.
const RESIDUAL_TOL: f64 = 1e-10;
/// Closed-loop (28 states) vs regulator ∪ observer spectra, relative to `max(1, |λ|)`, for
/// simple poles and for the means of clusters of multiple poles (`separation_error`): both
/// are well-conditioned quantities, so rounding times a modest condition number.
const SEPARATION_TOL: f64 = 1e-8;
/// Individual members of the fourfold Padé poles (two joints, regulator and observer) of the
/// closed loop: a multiple eigenvalue of a non-normal matrix is split by rounding by up to
/// `O(ε^{1/m})` (`ε^{1/2} ≈ 1.5e-8`, `ε^{1/3} ≈ 6e-6`); observed ≈ 7e-7.
const MULTIPLE_POLE_TOL: f64 = 1e-5;
/// A pole "does not move" when it stays within this distance (1/τ, relative to
/// `max(1, |λ|)`) of its open-loop position: the invariance is exact in exact arithmetic
/// (see `delay_poles_stay_put_activation_poles_move`), so only eigenvalue rounding remains.
const UNMOVED_TOL: f64 = 1e-7;
/// The noise-free discrete closed loop from a 1° lean must decay below this fraction of the
/// initial state norm within 20 s: the slowest closed-loop pole has a time constant well under
/// 2 s, so 20 s is over 10 of them (e^{-10} ≈ 4.5e-5).
const DECAY_FRACTION: f64 = 1e-4;

fn paper_plant() -> ExtendedPlant {
    let settings = ExtendedSettings {
        pade_order: 4,
        motor_delay_s: 0.1,
        activation_tau_s: 0.1,
    };
    ExtendedPlant::dimensionless(&Body::mihelj2003(), &settings)
        .unwrap()
        .0
}

fn paper_design() -> LqgDesign {
    LqgDesign::new(
        &paper_plant(),
        &LqgWeights::default(),
        &LqgNoise::default(),
        &LqgSettings::default(),
    )
    .unwrap()
}

fn mat1(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

#[test]
fn care_with_cross_term_matches_scalar_closed_form() {
    // 2aX − (Xb + n)²/r + q = 0: with ã = a − bn/r, q̃ = q − n²/r,
    // X = r (ã + sqrt(ã² + b² q̃ / r)) / b², K = (bX + n)/r.
    for &(a, b, q, r, n) in &[
        (1.0, 1.0, 1.0, 1.0, 0.5),
        (2.5, 0.3, 4.0, 0.2, -0.6),
        (-1.0, 2.0, 3.0, 1.5, 1.0),
    ] {
        let s = solve_care(
            mat1(a).as_ref(),
            mat1(b).as_ref(),
            mat1(q).as_ref(),
            mat1(r).as_ref(),
            Some(mat1(n).as_ref()),
            &RiccatiSettings::default(),
        )
        .unwrap();
        let at = a - b * n / r;
        let qt = q - n * n / r;
        let x = r * (at + (at * at + b * b * qt / r).sqrt()) / (b * b);
        let k = (b * x + n) / r;
        assert!(
            (s.x[(0, 0)] - x).abs() <= SCALAR_TOL * x.abs().max(1.0),
            "{} vs {x}",
            s.x[(0, 0)]
        );
        assert!((s.k[(0, 0)] - k).abs() <= SCALAR_TOL * k.abs().max(1.0));
        assert!(a - b * k < 0.0);
    }
}

fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let rinv = r.clone().try_inverse().unwrap();
    let xb_n = x * b + n;
    let xa = x * a;
    let lk = &xb_n * &rinv * xb_n.transpose();
    let res = xa.transpose() + &xa - &lk + q;
    res.norm() / (q.norm() + 2.0 * xa.norm() + lk.norm())
}

#[test]
fn lqg_regulator_care_residual_with_and_without_cross_term() {
    let design = paper_design();
    let p = &design.plant;
    // On the project's plant the COP has no feed-through: Rxu = 0, Ruu = diag(r).
    assert!(design.rxu.iter().all(|&v| v == 0.0));
    assert_eq!(design.ruu[(0, 0)], 1.0);
    assert_eq!(design.ruu[(1, 1)], 1.0);
    let res = care_residual(
        &p.a,
        &p.b,
        &design.rxx,
        &design.ruu,
        &design.rxu,
        &design.riccati,
    );
    eprintln!(
        "regulator CARE residual {res:e} (solver {:e})",
        design.riccati_residual
    );
    assert!(res <= RESIDUAL_TOL);
    // K = Ruu⁻¹ (BᵀP + Rxuᵀ).
    let k = design.ruu.clone().try_inverse().unwrap()
        * (p.b.transpose() * &design.riccati + design.rxu.transpose());
    assert!((&k - &design.gain).norm() <= 1e-10 * design.gain.norm());
    // Observer: AΣ + ΣAᵀ + B Sw Bᵀ − Σ C_yᵀ Sv⁻¹ C_y Σ = 0, L = Σ C_yᵀ Sv⁻¹.
    let w = &p.b * design.noise.sw() * p.b.transpose();
    let res_o = care_residual(
        &p.a.transpose(),
        &p.c_meas.transpose(),
        &w,
        &design.noise.sv(),
        &DMatrix::zeros(p.nx(), 5),
        &design.observer_riccati,
    );
    eprintln!(
        "observer CARE residual {res_o:e} (solver {:e})",
        design.observer_residual
    );
    assert!(res_o <= RESIDUAL_TOL);
    let l =
        &design.observer_riccati * p.c_meas.transpose() * design.noise.sv().try_inverse().unwrap();
    assert!((&l - &design.observer_gain).norm() <= 1e-10 * l.norm());

    // A COP feed-through (as if the COP saw the command directly) gives a real cross term:
    // the CARE with cross term equals the transformed problem without it.
    let mut plant = p.clone();
    plant.d_cop[(0, 0)] = -0.05;
    plant.d_cop[(0, 1)] = 0.02;
    let d2 = LqgDesign::new(
        &plant,
        &LqgWeights::default(),
        &LqgNoise::default(),
        &LqgSettings::default(),
    )
    .unwrap();
    assert!(d2.rxu.norm() > 0.0);
    let res = care_residual(&plant.a, &plant.b, &d2.rxx, &d2.ruu, &d2.rxu, &d2.riccati);
    assert!(res <= RESIDUAL_TOL, "{res:e}");
    let ruu_inv = d2.ruu.clone().try_inverse().unwrap();
    let ar = &plant.a - &plant.b * &ruu_inv * d2.rxu.transpose();
    let qr = &d2.rxx - &d2.rxu * &ruu_inv * d2.rxu.transpose();
    let s = solve_care(
        to_faer(&ar).as_ref(),
        to_faer(&plant.b).as_ref(),
        to_faer(&((&qr + qr.transpose()) * 0.5)).as_ref(),
        to_faer(&d2.ruu).as_ref(),
        None,
        &RiccatiSettings::default(),
    )
    .unwrap();
    let x = DMatrix::from_fn(plant.nx(), plant.nx(), |i, j| s.x[(i, j)]);
    assert!((&x - &d2.riccati).norm() <= 1e-8 * x.norm());
}

fn print_poles(design: &LqgDesign) {
    let t = design.time_unit_s;
    for (block, p) in &design.open_loop_poles {
        let s = p / t;
        eprintln!(
            "open loop  {:>10}: {:>10.4} {:+9.4}i 1/s",
            block.as_str(),
            s.re,
            s.im
        );
    }
    for (name, poles) in [
        ("regulator", &design.regulator_poles),
        ("observer", &design.observer_poles),
    ] {
        for p in poles {
            let s = p.per_second(t);
            let o = p.open_loop / t;
            eprintln!(
                "{name:<10} {:>10}: {:>10.4} {:+9.4}i 1/s   (open loop {:>9.4} {:+9.4}i, shift {:.3e} 1/s)",
                p.block.as_str(),
                s.re,
                s.im,
                o.re,
                o.im,
                p.shift() / t
            );
        }
    }
}

#[test]
fn separation_principle_closed_loop_is_union_of_regulator_and_observer() {
    let design = paper_design();
    print_poles(&design);
    let nx = design.plant.nx();
    assert_eq!(nx, 14);
    assert_eq!(design.closed_loop_poles.len(), 2 * nx);
    let sep = design.separation_error();
    let raw = design.max_pole_mismatch();
    eprintln!("separation error (clusters) {sep:e}, largest single-pole mismatch {raw:e}");
    assert!(sep <= SEPARATION_TOL, "{sep:e}");
    assert!(raw <= MULTIPLE_POLE_TOL, "{raw:e}");
    // Poles that are not Padé poles are simple: each matches on its own.
    for p in &design.closed_loop_poles {
        let rel = p.mismatch / p.value.norm().max(1.0);
        if p.block != StateBlock::Delay {
            assert!(rel <= SEPARATION_TOL, "{:?}: {rel:e}", p);
        }
    }
    let reg = design
        .closed_loop_poles
        .iter()
        .filter(|p| p.part == LoopPart::Regulator)
        .count();
    assert_eq!(reg, nx);
    for p in design
        .regulator_poles
        .iter()
        .chain(design.observer_poles.iter())
    {
        assert!(p.value.re < 0.0);
    }
    // Independent check: the closed-loop matrix in (x, e = x − x̂) coordinates is block
    // triangular [[A − BK, BK], [0, A − LC]], i.e. a similarity of the one in the design.
    let p = &design.plant;
    let bk = &p.b * &design.gain;
    let lc = &design.observer_gain * &p.c_meas;
    let acl_e = &p.a - &lc;
    let mut full = DMatrix::zeros(2 * nx, 2 * nx);
    full.view_mut((0, 0), (nx, nx)).copy_from(&p.a);
    full.view_mut((0, nx), (nx, nx)).copy_from(&(-&bk));
    full.view_mut((nx, 0), (nx, nx)).copy_from(&lc);
    full.view_mut((nx, nx), (nx, nx))
        .copy_from(&(&p.a - &bk - &lc));
    let mut t = DMatrix::<f64>::identity(2 * nx, 2 * nx);
    for i in 0..nx {
        t[(nx + i, i)] = 1.0;
        t[(nx + i, nx + i)] = -1.0;
    }
    // T maps (x, x̂) to (x, e); T is its own inverse.
    let tri = &t * &full * &t;
    assert!(tri.view((nx, 0), (nx, nx)).norm() <= 1e-10 * full.norm());
    assert!((tri.view((nx, nx), (nx, nx)) - &acl_e).norm() <= 1e-10 * full.norm());
}

#[test]
fn delay_poles_stay_put_activation_poles_move() {
    // Finding on mihelj2003 (0.1 s delay, 0.1 s activation, Padé order 4), q = 10, r = 1,
    // default noise:
    //
    // - Delay (Padé) poles: unchanged by the regulator and by the observer, all eight. The
    //   Padé block is the same scalar all-pass P(s) on both joints, P(s)P(−s) = 1, so it
    //   cancels from the return-difference identity Ruu + Gᵀ(−s) Rxx G(s) of the LQR (and,
    //   with the noise on the commands, from G(s) Sw Gᵀ(−s) of the filter); the stable root
    //   of each Padé factor of the Hamiltonian's characteristic polynomial is the Padé pole.
    // - Activation poles: the regulator keeps exactly one at −1/τ_a and moves the other.
    //   The COP cost has rank one, so det(Ruu + q Gᵀ(−s) cᵀc G(s)) is a scalar
    //   1 + q Σ_j g_j(−s) g_j(s) / r_j whose common denominator carries one factor
    //   (1 + τ_a s)(1 − τ_a s); the other such factor of the open-loop polynomial survives.
    //   The observer (rank-5 measurement) moves both.
    //
    // The paper (figs. 3 and 6) says that activation and delay poles both stay: true for the
    // delay, half true for the activation under the regulator, not for its observer.
    let design = paper_design();
    let t = design.time_unit_s;
    let tau = design.plant.activation.tau;
    let pade = design.plant.pade.as_ref().unwrap().poles();
    let near = |poles: &[posture_mpc::TaggedPole], z: Complex<f64>| {
        poles
            .iter()
            .filter(|p| (p.value - z).norm() <= UNMOVED_TOL * z.norm().max(1.0))
            .count()
    };
    for (name, poles) in [
        ("regulator", &design.regulator_poles),
        ("observer", &design.observer_poles),
    ] {
        for &z in &pade {
            assert_eq!(near(poles, z), 2, "{name}: Padé pole {} 1/s", z / t);
        }
        let at_act = near(poles, Complex::new(-1.0 / tau, 0.0));
        let non_pade: Vec<String> = poles
            .iter()
            .filter(|p| {
                pade.iter()
                    .all(|&z| (p.value - z).norm() > UNMOVED_TOL * z.norm())
            })
            .map(|p| format!("{:.4}", p.per_second(t)))
            .collect();
        eprintln!(
            "{name}: poles at -1/tau_a = {} 1/s: {at_act}; the others (1/s): {}",
            -1.0 / (tau * t),
            non_pade.join(", ")
        );
        let want = if name == "regulator" { 1 } else { 0 };
        assert_eq!(at_act, want, "{name}");
        // Pendulum poles all move (the unstable ones must).
        assert!(poles.iter().all(|p| p.value.re < 0.0));
    }
}

fn discrete_closed_loop(ctrl: &LqgController) -> DMatrix<f64> {
    // (x, x̂(k|k−1)) with x(k+1) = Ā x − B̄ K x̂(k|k), x̂(k|k) = x̂ + M C (x − x̂).
    let nx = ctrl.nx();
    let eye = DMatrix::<f64>::identity(nx, nx);
    let mc = &ctrl.filter_gain * &ctrl.c_meas;
    let bk = &ctrl.bd * &ctrl.gain;
    let mut m = DMatrix::zeros(2 * nx, 2 * nx);
    m.view_mut((0, 0), (nx, nx))
        .copy_from(&(&ctrl.ad - &bk * &mc));
    m.view_mut((0, nx), (nx, nx))
        .copy_from(&(-&bk * (&eye - &mc)));
    m.view_mut((nx, 0), (nx, nx))
        .copy_from(&((&ctrl.ad - &bk) * &mc));
    m.view_mut((nx, nx), (nx, nx))
        .copy_from(&((&ctrl.ad - &bk) * (&eye - &mc)));
    m
}

#[test]
fn discrete_lqg_from_an_initial_lean_decays_to_zero() {
    let design = paper_design();
    let mut ctrl = design.controller(0.01).unwrap();
    assert_eq!(ctrl.nx(), 14);
    let rho_r = ctrl
        .regulator_poles
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let rho_o = ctrl
        .observer_poles
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    eprintln!("discrete dt = 0.01 s: spectral radius regulator {rho_r:.6}, observer {rho_o:.6}");
    assert!(rho_r < 1.0 && rho_o < 1.0);
    // Discrete separation: the sampled loop's spectrum is the union of the two.
    let cl: Vec<Complex<f64>> = discrete_closed_loop(&ctrl)
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    let rho = cl.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(
        (rho - rho_r.max(rho_o)).abs() < 1e-8,
        "{rho} vs {rho_r}, {rho_o}"
    );

    // Noise-free simulation of the design model, 1° forward lean, observer starting at 0.
    let nx = ctrl.nx();
    let mut x = DVector::zeros(nx);
    x[0] = 1f64.to_radians();
    let x0 = x.norm();
    let mut peak_cop: f64 = 0.0;
    let p = &design.plant;
    let steps = 2000; // 20 s
    let mut norms = Vec::with_capacity(steps);
    for _ in 0..steps {
        let y = &p.c_meas * &x;
        let u = ctrl.try_command(y.as_slice()).unwrap();
        let u = DVector::from_column_slice(&u);
        peak_cop = peak_cop.max(p.cop_deviation(&x, &u).abs());
        x = &ctrl.ad * &x + &ctrl.bd * &u;
        norms.push(x.norm());
        assert!(x.iter().all(|v| v.is_finite()));
    }
    let last = *norms.last().unwrap();
    eprintln!(
        "state norm after 20 s: {:.3e} of initial; peak |COP| {:.4} L; estimate error {:.3e}",
        last / x0,
        peak_cop,
        (ctrl.estimate() - &x).norm()
    );
    assert!(last <= DECAY_FRACTION * x0, "{}", last / x0);
    // After reset the controller is back at its initial state.
    ctrl.reset();
    assert!(ctrl.prediction().iter().all(|&v| v == 0.0));
    assert_eq!(ctrl.command(&[0.0; 5]), [0.0, 0.0]);
}

#[test]
fn lqg_steps_do_not_allocate() {
    let design = paper_design();
    let mut ctrl = design.controller(0.01).unwrap();
    let (acc, count) = allocations_during(|| {
        let mut acc = 0.0;
        for k in 0..1000 {
            let s = (k as f64 * 0.01).sin() * 1e-3;
            let u = ctrl.command(&[s, -s, 0.5 * s, 0.0, 0.1 * s]);
            ctrl.set_applied([u[0], 0.9 * u[1]]);
            acc += u[0] + u[1];
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(count, 0, "{count} allocations in 1000 LQG steps");
}

#[test]
fn lqg_rejects_bad_input() {
    let body = Body::mihelj2003();
    let si = ExtendedPlant::si(&body, &ExtendedSettings::default()).unwrap();
    let e = LqgDesign::new(
        &si,
        &LqgWeights::default(),
        &LqgNoise::default(),
        &LqgSettings::default(),
    );
    assert!(
        matches!(e, Err(MpcError::InvalidParameter(posture_mpc::InvalidParameter { ref name, .. })) if name == "lqg plant units")
    );
    let plant = paper_plant();
    let bad = LqgWeights {
        r1: 0.0,
        ..LqgWeights::default()
    };
    let e = LqgDesign::new(&plant, &bad, &LqgNoise::default(), &LqgSettings::default());
    assert!(
        matches!(e, Err(MpcError::InvalidParameter(posture_mpc::InvalidParameter { ref name, .. })) if name == "r1")
    );
    let bad = LqgNoise {
        measurement: [1e-6, 1e-6, -1.0, 1e-6, 1e-6],
        ..LqgNoise::default()
    };
    let e = LqgDesign::new(
        &plant,
        &LqgWeights::default(),
        &bad,
        &LqgSettings::default(),
    );
    assert!(
        matches!(e, Err(MpcError::InvalidParameter(posture_mpc::InvalidParameter { ref name, .. })) if name == "lqg measurement noise[2]")
    );
    let design = paper_design();
    assert!(
        matches!(design.controller(0.0), Err(MpcError::InvalidParameter(posture_mpc::InvalidParameter { ref name, .. })) if name == "dt")
    );
    let mut ctrl = design.controller(0.01).unwrap();
    assert!(matches!(
        ctrl.try_command(&[0.0; 4]),
        Err(MpcError::DimensionMismatch { .. })
    ));
}
