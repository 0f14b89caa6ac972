//! Padé delay block, activation and the extended plant of the second paper.

use nalgebra::{Complex, DMatrix};
use posture_model::{
    pade_coefficients, Body, ExtendedPlant, ExtendedSettings, ModelError, Pade, StateBlock,
};

/// Coefficients are products of at most 2n small rationals: a few ulps each.
const COEFF_TOL: f64 = 1e-14;
/// `|H(jω)| = 1` from a complex LU solve of an order-one-scaled realization: rounding only.
const ALLPASS_TOL: f64 = 1e-12;
/// Realization vs closed-form transfer function and DC gain: rounding of an n ≤ 6 solve.
const TF_TOL: f64 = 1e-11;
/// Step responses: matrix exponential vs partial fractions with iterated roots, both
/// backward stable for these well-separated simple poles.
const STEP_TOL: f64 = 1e-9;
/// Eigenvalues of the block-triangular extended `A` vs those of its blocks, relative to
/// `max(1, |λ|)`: all blocks are semisimple and well separated, so errors stay near `ε·cond`.
const POLE_TOL: f64 = 1e-9;

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

#[test]
fn pade_coefficients_match_closed_form_orders_1_to_6() {
    for n in 1..=6 {
        let c = pade_coefficients(n).unwrap();
        assert_eq!(c.len(), n + 1);
        for (k, ck) in c.iter().enumerate() {
            let exact = factorial(2 * n - k) * factorial(n)
                / (factorial(2 * n) * factorial(k) * factorial(n - k));
            assert!(
                (ck - exact).abs() <= COEFF_TOL * exact,
                "n = {n}, k = {k}: {ck} vs {exact}"
            );
        }
    }
    // Textbook values.
    let c4 = pade_coefficients(4).unwrap();
    let want = [1.0, 0.5, 3.0 / 28.0, 1.0 / 84.0, 1.0 / 1680.0];
    for (a, b) in c4.iter().zip(want) {
        assert!((a - b).abs() <= COEFF_TOL * b);
    }
}

#[test]
fn pade_order_out_of_range_is_an_error_naming_it() {
    for n in [0, 11, 100] {
        match Pade::new(n, 0.1) {
            Err(ModelError::InvalidParameter(posture_model::InvalidParameter {
                name,
                value,
                ..
            })) => {
                assert_eq!(name, "pade_order");
                assert_eq!(value, n.to_string());
            }
            other => panic!("order {n}: {other:?}"),
        }
    }
    assert!(Pade::new(10, 0.1).is_ok());
    for t in [0.0, -0.1, f64::NAN] {
        match Pade::new(4, t) {
            Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
                assert_eq!(name, "pade_delay")
            }
            other => panic!("delay {t}: {other:?}"),
        }
    }
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

#[test]
fn pade_is_all_pass_and_matches_its_transfer_function() {
    let t = 0.1;
    let grid = log_grid(1e-3 / t, 1e3 / t, 400);
    for n in 1..=6 {
        let p = Pade::new(n, t).unwrap();
        for (&w, h) in grid.iter().zip(p.frequency_response_grid(&grid)) {
            assert!(
                (h.norm() - 1.0).abs() <= ALLPASS_TOL,
                "n = {n}, ω = {w}: |H| - 1 = {:e}",
                h.norm() - 1.0
            );
            let tf = p.transfer_function(Complex::new(0.0, w));
            assert!((h - tf).norm() <= TF_TOL, "n = {n}, ω = {w}: {h} vs {tf}");
        }
    }
}

#[test]
fn pade_dc_gain_is_one() {
    for n in 1..=10 {
        let p = Pade::new(n, 0.25).unwrap();
        assert!(
            (p.dc_gain() - 1.0).abs() <= TF_TOL,
            "n = {n}: {}",
            p.dc_gain()
        );
        assert!((p.frequency_response(0.0) - 1.0).norm() <= TF_TOL);
    }
}

#[test]
fn pade_order_4_phase_error_below_one_degree_up_to_omega_t_4() {
    let t = 0.1;
    let p = Pade::new(4, t).unwrap();
    let mut prev = 0.0;
    let mut unwrapped = 0.0;
    let mut worst: f64 = 0.0;
    let steps = 4000;
    for i in 1..=steps {
        let wt = 4.0 * i as f64 / steps as f64;
        let arg = p.frequency_response(wt / t).arg();
        let mut d = arg - prev;
        while d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        }
        while d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        unwrapped += d;
        prev = arg;
        worst = worst.max((unwrapped + wt).abs().to_degrees());
    }
    eprintln!("order 4: worst phase error up to ωT = 4: {worst:.4} deg");
    assert!(worst < 1.0, "phase error {worst} deg");
}

#[test]
fn pade_low_order_poles_match_closed_form() {
    let t = 0.2;
    let p1 = Pade::new(1, t).unwrap().poles();
    assert!((p1[0] - Complex::new(-2.0 / t, 0.0)).norm() <= 1e-12 / t);
    // Q_2(p) = 1 + p/2 + p²/12: p = -3 ± i√3.
    let p2 = Pade::new(2, t).unwrap().poles();
    let s3 = 3f64.sqrt();
    assert!((p2[0] - Complex::new(-3.0 / t, s3 / t)).norm() <= 1e-12 / t);
    assert!((p2[1] - Complex::new(-3.0 / t, -s3 / t)).norm() <= 1e-12 / t);
}

/// Roots of `Σ c_k x^k` by the Durand–Kerner iteration (independent of any eigen-solver).
fn polynomial_roots(c: &[f64]) -> Vec<Complex<f64>> {
    let n = c.len() - 1;
    let lead = c[n];
    let monic: Vec<f64> = c.iter().map(|v| v / lead).collect();
    let eval = |x: Complex<f64>| {
        monic
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &ck| acc * x + ck)
    };
    let radius = 1.0 + monic[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let seed = Complex::new(0.4, 0.9);
    let mut z: Vec<Complex<f64>> = (0..n).map(|k| seed.powu(k as u32) * radius).collect();
    for _ in 0..2000 {
        let mut delta: f64 = 0.0;
        for i in 0..n {
            let mut den = Complex::new(1.0, 0.0);
            for j in 0..n {
                if i != j {
                    den *= z[i] - z[j];
                }
            }
            let step = eval(z[i]) / den;
            z[i] -= step;
            delta = delta.max(step.norm());
        }
        if delta < 1e-15 * radius {
            break;
        }
    }
    // Newton polish.
    let deriv: Vec<f64> = (1..=n).map(|k| k as f64 * monic[k]).collect();
    for zi in z.iter_mut() {
        for _ in 0..3 {
            let f = eval(*zi);
            let df = deriv
                .iter()
                .rev()
                .fold(Complex::new(0.0, 0.0), |acc, &ck| acc * *zi + ck);
            *zi -= f / df;
        }
    }
    z
}

#[test]
fn pade_step_response_matches_transfer_function_partial_fractions() {
    let t = 0.1;
    for n in 1..=6 {
        let p = Pade::new(n, t).unwrap();
        let c = &p.coefficients;
        // Poles of Q_n(sT): roots in p = sT, divided by T.
        let roots: Vec<Complex<f64>> = polynomial_roots(c).into_iter().map(|r| r / t).collect();
        let q = |s: Complex<f64>| {
            c.iter()
                .rev()
                .fold(Complex::new(0.0, 0.0), |acc, &ck| acc * (s * t) + ck)
        };
        let dq = |s: Complex<f64>| {
            (1..=n).rev().fold(Complex::new(0.0, 0.0), |acc, k| {
                acc * (s * t) + c[k] * k as f64
            }) * t
        };
        // y(t) = 1 + Σ Q(-p_i) / (p_i Q'(p_i)) e^{p_i t}.
        let step_tf = |time: f64| {
            let mut y = Complex::new(1.0, 0.0);
            for &r in &roots {
                y += q(-r) / (r * dq(r)) * (r * time).exp();
            }
            y.re
        };
        // Realization: y(t) = D + C A⁻¹ (e^{At} − I) B.
        let ainv_b = p.a.clone().lu().solve(&p.b).unwrap();
        for i in 0..=40 {
            let time = 4.0 * t * i as f64 / 40.0;
            let e = (&p.a * time).exp();
            let y_ss = p.d + (&p.c * (&e * &ainv_b - &ainv_b))[(0, 0)];
            let y_tf = step_tf(time);
            assert!(
                (y_ss - y_tf).abs() <= STEP_TOL,
                "n = {n}, t = {time}: {y_ss} vs {y_tf}"
            );
        }
    }
}

fn max_matched_distance(actual: &[Complex<f64>], expected: &[Complex<f64>]) -> f64 {
    assert_eq!(actual.len(), expected.len());
    let mut used = vec![false; actual.len()];
    let mut worst: f64 = 0.0;
    for e in expected {
        let (i, d) = actual
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(i, a)| (i, (a - e).norm() / e.norm().max(1.0)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        used[i] = true;
        worst = worst.max(d);
    }
    worst
}

#[test]
fn extended_plant_structure_on_mihelj2003() {
    let body = Body::mihelj2003();
    let settings = ExtendedSettings::default();
    let (plant, units) = ExtendedPlant::dimensionless(&body, &settings).unwrap();
    assert_eq!(plant.nx(), 14);
    assert_eq!(plant.time_unit_s, units.beta);
    let count = |b| plant.blocks.iter().filter(|&&x| x == b).count();
    assert_eq!(count(StateBlock::Pendulum), 4);
    assert_eq!(count(StateBlock::Activation), 2);
    assert_eq!(count(StateBlock::Delay), 8);
    assert!(plant.d_cop.iter().all(|&v| v == 0.0));
    assert!(plant.d_meas.iter().all(|&v| v == 0.0));
    for j in 0..4 {
        assert_eq!(plant.c_cop[(0, j)], plant.pendulum.c[j]);
        assert_eq!(plant.c_meas[(j, j)], 1.0);
    }
    assert_eq!(plant.c_cop[(0, 4)], plant.pendulum.d[0]);
    assert_eq!(plant.c_cop[(0, 5)], plant.pendulum.d[1]);
    assert_eq!(plant.c_meas[(4, 4)], 1.0);
    assert_eq!(plant.c_meas.iter().filter(|&&v| v != 0.0).count(), 5);
    // Static consistency: a constant command u reaches the activation unchanged (DC gain 1
    // of delay and activation), so the steady activation equals u.
    let n = plant.nx();
    let mut sub = DMatrix::zeros(10, 10);
    sub.copy_from(&plant.a.view((4, 4), (n - 4, n - 4)));
    let rhs = -plant.b.view((4, 0), (n - 4, 2)).into_owned();
    let xs = sub.lu().solve(&rhs).unwrap();
    assert!((xs[(0, 0)] - 1.0).abs() < 1e-12 && xs[(1, 0)].abs() < 1e-12);
    assert!((xs[(1, 1)] - 1.0).abs() < 1e-12 && xs[(0, 1)].abs() < 1e-12);
}

#[test]
fn extended_plant_poles_are_the_union_of_block_poles() {
    let body = Body::mihelj2003();
    for order in 1..=6 {
        let settings = ExtendedSettings {
            pade_order: order,
            ..ExtendedSettings::default()
        };
        let (plant, _) = ExtendedPlant::dimensionless(&body, &settings).unwrap();
        let expected: Vec<Complex<f64>> = plant.block_poles().iter().map(|b| b.1).collect();
        let d = max_matched_distance(&plant.poles(), &expected);
        assert!(d <= POLE_TOL, "order {order}: {d:e}");
        // SI and dimensionless agree: λ_nd / β = λ_si.
        let si = ExtendedPlant::si(&body, &settings).unwrap();
        let nd_per_s: Vec<Complex<f64>> = plant
            .poles()
            .iter()
            .map(|p| p / plant.time_unit_s)
            .collect();
        let d = max_matched_distance(&nd_per_s, &si.poles());
        assert!(d <= POLE_TOL, "order {order}: SI vs nd {d:e}");
    }
    // Report n = 4 (paper's setting), in 1/s.
    let (plant, _) = ExtendedPlant::dimensionless(&body, &ExtendedSettings::default()).unwrap();
    let expected = plant.block_poles();
    let actual = plant.poles();
    for (block, p) in &expected {
        let s = p / plant.time_unit_s;
        eprintln!(
            "mihelj2003 open loop {:>10}: {:>10.4} {:+10.4}i 1/s",
            block.as_str(),
            s.re,
            s.im
        );
    }
    let want: Vec<Complex<f64>> = expected.iter().map(|b| b.1).collect();
    assert!(max_matched_distance(&actual, &want) <= POLE_TOL);
    // Activation: -1/0.1 s = -10 1/s, twice.
    let act: Vec<_> = expected
        .iter()
        .filter(|b| b.0 == StateBlock::Activation)
        .collect();
    assert_eq!(act.len(), 2);
    for (_, p) in act {
        assert!((p.re / plant.time_unit_s + 10.0).abs() < 1e-12 && p.im == 0.0);
    }
    // Two pendulum poles in the right half plane, everything else stable.
    assert_eq!(actual.iter().filter(|p| p.re > 0.0).count(), 2);
}

#[test]
fn extended_plant_zero_delay_and_bad_settings() {
    let body = Body::mihelj2003();
    let s = ExtendedSettings {
        motor_delay_s: 0.0,
        ..ExtendedSettings::default()
    };
    let p = ExtendedPlant::si(&body, &s).unwrap();
    assert_eq!(p.nx(), 6);
    assert_eq!(p.pade_order(), 0);
    let bad = ExtendedSettings {
        activation_tau_s: -1.0,
        ..ExtendedSettings::default()
    };
    match ExtendedPlant::si(&body, &bad) {
        Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
            assert_eq!(name, "activation_tau")
        }
        other => panic!("{other:?}"),
    }
    let bad = ExtendedSettings {
        pade_order: 0,
        ..ExtendedSettings::default()
    };
    match ExtendedPlant::si(&body, &bad) {
        Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
            assert_eq!(name, "pade_order")
        }
        other => panic!("{other:?}"),
    }
}
