//! Independent checks of the delays (`delay`), issue #2:
//!
//! - the explicit augmented system (`DelaySteps::augment`) reproduces, step for step, a plain
//!   simulation of the discrete model whose commands pass through a motor delay line of
//!   `n_a` steps and whose measurements pass through a sensory delay line of `n_s` steps
//!   (ring buffers written here): x(k), y(k), COP(k), with process noise, for
//!   (n_s, n_a) in {(0,0), (0,3), (2,0), (3,5), (20,20)}, all presets;
//! - `DelaySteps::predict` equals the true x(k + n_a);
//! - delays in seconds: whole multiples accepted despite floating point, others rejected with
//!   the nearest valid delays, bad values named.

use faer::Mat;
use nalgebra::{Vector2, Vector4};
use posture_model::{
    delay_steps, Body, DelayLine, DelaySteps, DiscreteModel, LinearModel, ModelError,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn presets() -> [Body; 3] {
    [Body::li2012(), Body::winter(), Body::mihelj2003()]
}

/// Delay pairs (n_s, n_a) of issue #2.
const DELAYS: [(usize, usize); 5] = [(0, 0), (0, 3), (2, 0), (3, 5), (20, 20)];
/// Sampling interval, s.
const DT: f64 = 0.01;
/// Steps simulated (1.2 s: the open loop grows by e^{16 * 1.2} ~ 2e8 for li2012, e^{7.4 * 1.2}
/// ~ 7e3 otherwise, so the comparisons are relative to the running state size).
const STEPS: usize = 120;
/// The two simulations do the same products in a different order (the augmented one sums
/// over all nz columns, zeros included): ~1 ulp per step, carried by the dynamics (relative
/// errors of an unstable linear recurrence stay ~ k eps cond(V) ~ 120 * 2e-16 * 10). Relative
/// to the running maximum of the state: 1e-12. A misplaced block (e.g. a command acting one
/// step early) gives O(1) differences.
const SIM_TOL: f64 = 1e-12;

fn matvec(a: &Mat<f64>, z: &[f64]) -> Vec<f64> {
    assert_eq!(a.ncols(), z.len());
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)] * z[j]).sum())
        .collect()
}

fn model(body: &Body) -> DiscreteModel {
    LinearModel::linearize(body)
        .unwrap()
        .discretize(DT)
        .unwrap()
}

/// Commands u_c(j) for j = -(n_s + n_a) .. STEPS - 1, stored at index j + n_s + n_a.
fn commands(rng: &mut ChaCha8Rng, ns: usize, na: usize) -> Vec<Vector2<f64>> {
    (0..ns + na + STEPS)
        .map(|_| {
            Vector2::new(
                rng.random_range(-20.0..=20.0),
                rng.random_range(-10.0..=10.0),
            )
        })
        .collect()
}

/// True states x(j) for j = -n_s .. 0 (index j + n_s) of a noise-free history started at
/// `x_start` = x(-n_s), with the torque u(j) = u_c(j - n_a) acting during step j; u_c(j - n_a)
/// is stored at index j - n_a + n_s + n_a = j + n_s, i.e. uc[0 .. n_s] for j = -n_s .. -1.
fn history(
    m: &DiscreteModel,
    x_start: Vector4<f64>,
    uc: &[Vector2<f64>],
    ns: usize,
) -> Vec<Vector4<f64>> {
    let mut xs = vec![x_start];
    for u in &uc[..ns] {
        xs.push(m.step(xs.last().unwrap(), u));
    }
    xs
}

#[test]
fn augmented_system_reproduces_delayed_simulation() {
    let mut rng = ChaCha8Rng::seed_from_u64(30);
    for body in presets() {
        let m = model(&body);
        for (ns, na) in DELAYS {
            let delays = DelaySteps { n_s: ns, n_a: na };
            let aug = delays.augment(&m);
            let nz = 4 * (ns + 1) + 2 * na;
            assert_eq!(aug.dim(), nz);
            assert_eq!(delays.augmented_dim(), nz);
            assert_eq!((aug.a.nrows(), aug.a.ncols()), (nz, nz));
            assert_eq!((aug.b.nrows(), aug.b.ncols()), (nz, 2));
            assert_eq!((aug.c_meas.nrows(), aug.c_meas.ncols()), (4 + 2 * na, nz));
            assert_eq!((aug.c_cop.nrows(), aug.c_cop.ncols()), (1, nz));
            assert_eq!((aug.d_cop.nrows(), aug.d_cop.ncols()), (1, 2));
            assert_eq!((aug.e_noise.nrows(), aug.e_noise.ncols()), (nz, 4));
            assert_eq!(aug.delays, delays);

            let off = ns + na; // index of u_c(0)
            let uc = commands(&mut rng, ns, na);
            let x_start = Vector4::new(0.01, -0.01, 0.02, -0.03);
            let hist = history(&m, x_start, &uc, ns);
            // Plain simulation state and delay lines.
            let mut x = *hist.last().unwrap();
            let mut sensor = DelayLine::from_history(hist[..ns].to_vec()); // x(-ns) .. x(-1)
            let mut motor = DelayLine::from_history(uc[off - na..off].to_vec()); // u_c(-na) .. u_c(-1)
                                                                                 // Augmented state z(0) = [x(-ns); ...; x(0); u_c(-na); ...; u_c(-1)].
            let mut z: Vec<f64> = hist.iter().flat_map(|v| v.iter().copied()).collect();
            z.extend(uc[off - na..off].iter().flat_map(|v| v.iter().copied()));
            assert_eq!(z.len(), nz);
            let mut scale = x.amax();
            for k in 0..STEPS {
                let u_cmd = uc[off + k];
                let y_true = sensor.push(x); // x(k - n_s)
                let u_act = motor.push(u_cmd); // u_c(k - n_a)
                let cop_true = m.cop_deviation(&x, &u_act);
                // Augmented outputs.
                let xz = Vector4::from_column_slice(&z[4 * ns..4 * ns + 4]);
                let y = matvec(&aug.c_meas, &z);
                let cop_z = matvec(&aug.c_cop, &z)[0]
                    + aug.d_cop[(0, 0)] * u_cmd[0]
                    + aug.d_cop[(0, 1)] * u_cmd[1];
                let what = format!("{} (n_s, n_a) = ({ns}, {na}), k = {k}", body.name);
                assert!((xz - x).amax() <= SIM_TOL * scale, "{what}: x {xz} vs {x}");
                for i in 0..4 {
                    assert!((y[i] - y_true[i]).abs() <= SIM_TOL * scale, "{what}: y");
                }
                // The command part of y: the commands issued but not yet acting, oldest first.
                for j in 0..na {
                    let want = uc[off + k - na + j];
                    assert_eq!(
                        (y[4 + 2 * j], y[5 + 2 * j]),
                        (want[0], want[1]),
                        "{what}: y commands"
                    );
                }
                let cop_scale = (m.c.abs() * x.abs())[0] + (m.d.abs() * u_act.abs())[0];
                assert!(
                    (cop_z - cop_true).abs() <= SIM_TOL * cop_scale.max(1e-300),
                    "{what}: COP {cop_z} vs {cop_true}"
                );
                // Step both, with the same process noise on the newest state.
                let v = Vector4::from_fn(|_, _| rng.random_range(-1e-3..=1e-3));
                x = m.step(&x, &u_act) + v;
                let az = matvec(&aug.a, &z);
                let bz = matvec(&aug.b, u_cmd.as_slice());
                let ez = matvec(&aug.e_noise, v.as_slice());
                z = (0..nz).map(|i| az[i] + bz[i] + ez[i]).collect();
                scale = scale.max(x.amax());
            }
            // d_cop is the feed-through of the command issued now: only without motor delay.
            let d_norm = aug.d_cop[(0, 0)].abs() + aug.d_cop[(0, 1)].abs();
            if na == 0 {
                assert!(d_norm > 0.0);
            } else {
                assert_eq!(d_norm, 0.0);
            }
        }
    }
}

#[test]
fn predictor_gives_the_state_when_the_command_acts() {
    // Noise-free run from x(-n_s); at each k the controller knows y(k) = x(k - n_s) and the
    // commands u_c(k - n_s - n_a) .. u_c(k - 1) that act during steps k - n_s .. k + n_a - 1,
    // so it can predict x(k + n_a) exactly.
    /// Same model.step products in the same order as the reference: a few ulp at most.
    const PRED_TOL: f64 = 1e-13;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for body in presets() {
        let m = model(&body);
        for (ns, na) in DELAYS {
            let delays = DelaySteps { n_s: ns, n_a: na };
            let off = ns + na;
            let uc = commands(&mut rng, ns, na);
            // True states x(j), j = -n_s .. STEPS, at index j + n_s; u(j) = u_c(j - n_a).
            let mut xs = vec![Vector4::new(-0.02, 0.03, 0.0, 0.01)];
            for j in -(ns as i64)..STEPS as i64 {
                let u = uc[(j - na as i64 + off as i64) as usize];
                xs.push(m.step(xs.last().unwrap(), &u));
            }
            let x_at = |j: i64| xs[(j + ns as i64) as usize];
            for k in 0..=(STEPS - na) as i64 {
                let acting = &uc
                    [(k - ns as i64 - na as i64 + off as i64) as usize..(k + off as i64) as usize];
                let p = delays.predict(&m, &x_at(k - ns as i64), acting).unwrap();
                // The same history in a DelayLine gives the same bits.
                let mut line = DelayLine::new(ns + na, Vector2::zeros());
                for u in acting {
                    line.push(*u);
                }
                let pl = delays
                    .predict_line(&m, &x_at(k - ns as i64), &line)
                    .unwrap();
                assert_eq!(p, pl);
                let want = x_at(k + na as i64);
                assert!(
                    (p - want).amax() <= PRED_TOL * want.amax(),
                    "{} ({ns}, {na}) k = {k}: {p} vs {want}",
                    body.name
                );
                // Not vacuous: unless there is no delay, the measured state is stale.
                if ns + na > 0 && k > 0 {
                    assert!((x_at(k - ns as i64) - want).amax() > 1e-6 * want.amax());
                }
            }
            // Wrong number of torques is an error naming the argument.
            let bad = vec![Vector2::zeros(); ns + na + 1];
            match delays.predict(&m, &Vector4::zeros(), &bad) {
                Err(ModelError::InvalidParameter(posture_model::InvalidParameter {
                    name, ..
                })) => {
                    assert_eq!(name, "acting_torques.len()")
                }
                other => panic!("{other:?}"),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Delays in seconds
// ---------------------------------------------------------------------------------------------

#[test]
fn whole_multiples_are_accepted_despite_floating_point() {
    // 0.3 / 0.1 is 2.9999999999999996 in binary floating point: still 3 steps.
    assert_ne!(0.3 / 0.1, 3.0);
    assert_eq!(delay_steps("sensory_delay", 0.3, 0.1).unwrap(), 3);
    assert_eq!(
        DelaySteps::from_seconds(0.3, 0.3, 0.1).unwrap(),
        DelaySteps { n_s: 3, n_a: 3 }
    );
    assert_eq!(
        DelaySteps::from_seconds(0.1, 0.2, 0.01).unwrap(),
        DelaySteps { n_s: 10, n_a: 20 }
    );
    assert_eq!(
        DelaySteps::from_seconds(0.0, 0.0, 0.01).unwrap(),
        DelaySteps::default()
    );
    // Every decimal delay k/100 s (as parsed from text) at dt = 0.01 s and at dt = 0.005 s,
    // up to MAX_DELAY_S = 2 s (longer delays are refused, issue 17).
    for k in 0..=200u32 {
        let d: f64 = format!("{}.{:02}", k / 100, k % 100).parse().unwrap();
        assert_eq!(
            delay_steps("motor_delay", d, 0.01).unwrap(),
            k as usize,
            "{d}"
        );
        assert_eq!(
            delay_steps("motor_delay", d, 0.005).unwrap(),
            2 * k as usize,
            "{d}"
        );
    }
}

#[test]
fn non_multiples_name_the_nearest_valid_delays() {
    /// below/above are n dt products: exact or within an ulp of the decimal value.
    const NEAR_TOL: f64 = 1e-15;
    for (name, value, dt, below, above) in [
        ("sensory_delay", 0.015, 0.01, 0.01, 0.02),
        ("motor_delay", 0.015, 0.01, 0.01, 0.02),
        ("sensory_delay", 0.25, 0.1, 0.2, 0.3),
        ("motor_delay", 0.0149, 0.01, 0.01, 0.02),
        ("motor_delay", 0.005, 0.01, 0.0, 0.01),
        ("sensory_delay", 0.1000001, 0.01, 0.1, 0.11),
    ] {
        match delay_steps(name, value, dt) {
            Err(ModelError::DelayNotMultiple {
                name: n,
                value_s,
                dt_s,
                below_s,
                above_s,
            }) => {
                assert_eq!(n, name);
                assert_eq!((value_s, dt_s), (value, dt));
                assert!(
                    (below_s - below).abs() <= NEAR_TOL,
                    "{value}: below {below_s}"
                );
                assert!(
                    (above_s - above).abs() <= NEAR_TOL,
                    "{value}: above {above_s}"
                );
            }
            other => panic!("{name} = {value} at dt = {dt}: {other:?}"),
        }
    }
    // The message carries the name and both neighbours.
    let msg = delay_steps("motor_delay", 0.015, 0.01)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("motor_delay") && msg.contains("0.01") && msg.contains("0.02"),
        "{msg}"
    );
    // from_seconds names the right one.
    match DelaySteps::from_seconds(0.1, 0.015, 0.01) {
        Err(ModelError::DelayNotMultiple { name, .. }) => assert_eq!(name, "motor_delay"),
        other => panic!("{other:?}"),
    }
    match DelaySteps::from_seconds(0.015, 0.1, 0.01) {
        Err(ModelError::DelayNotMultiple { name, .. }) => assert_eq!(name, "sensory_delay"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_delays_and_dt_are_named() {
    for (value, dt, want) in [
        (-0.1, 0.01, "sensory_delay"),
        (f64::NAN, 0.01, "sensory_delay"),
        (f64::INFINITY, 0.01, "sensory_delay"),
        (-0.0001, 0.01, "sensory_delay"),
        (0.1, 0.0, "dt"),
        (0.1, -0.01, "dt"),
        (0.1, f64::NAN, "dt"),
        (0.1, f64::INFINITY, "dt"),
    ] {
        match delay_steps("sensory_delay", value, dt) {
            Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
                assert_eq!(name, want, "{value} at {dt}")
            }
            other => panic!("{value} at dt {dt}: {other:?}"),
        }
    }
    match DelaySteps::from_seconds(0.1, -0.1, 0.01) {
        Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
            assert_eq!(name, "motor_delay")
        }
        other => panic!("{other:?}"),
    }
}
