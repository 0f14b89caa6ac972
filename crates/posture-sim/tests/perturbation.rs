//! Perturbation experiments (issue 13): linearity of the linear closed loop, the pulse
//! response as a convolution of an independently computed impulse response, the platform as
//! its equivalent generalized forces, sweeps, TOML, and runs without perturbations unchanged.

use nalgebra::{Vector2, Vector4};
use posture_model::{platform, Body, DiscreteModel, Units};
use posture_sim::sweep::{run_sweep, SweepSpec};
use posture_sim::{
    simulate, BaseOfSupport, ControllerKind, EstimatorKind, Overrides, Perturbation,
    PerturbationChannel, PerturbationKind, PlantKind, Scenario,
};

/// Relative agreement of linear responses that should be exactly proportional: they differ
/// only by the rounding of a few hundred steps of 4x4 arithmetic (~1e-14 relative).
const LINEAR_REL_TOL: f64 = 1e-9;

fn p(text: &str) -> Perturbation {
    text.parse().unwrap()
}

/// Linear plant, LQR without muscle activation, no noise, exact predictor, the realistic
/// body, 4 s.
fn linear_lqr(perturbations: Vec<Perturbation>) -> Scenario {
    Overrides {
        body: Some(Body::winter()),
        controller: Some(ControllerKind::Lqr),
        noise: Some(0.0),
        plant: Some(PlantKind::Linear),
        base_of_support: Some(BaseOfSupport::Ignore),
        estimator: Some(EstimatorKind::Exact),
        activation: Some(false),
        duration: Some(4.0),
        perturbation: Some(perturbations),
        ..Default::default()
    }
    .applied_to(Scenario::default())
    .unwrap()
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn linear_responses_scale_exactly_with_magnitude() {
    let (s1, t1) = simulate(&linear_lqr(vec![p("ankle:pulse:10:1:0.2")])).unwrap();
    let (s2, t2) = simulate(&linear_lqr(vec![p("ankle:pulse:20:1:0.2")])).unwrap();
    let r1 = &s1.response.as_ref().unwrap()[0];
    let r2 = &s2.response.as_ref().unwrap()[0];
    for (a, b) in [
        (r1.peak_ankle_deg, r2.peak_ankle_deg),
        (r1.peak_hip_deg, r2.peak_hip_deg),
        (r1.peak_cop_mm, r2.peak_cop_mm),
    ] {
        assert!((b - 2.0 * a).abs() <= LINEAR_REL_TOL * b.abs(), "{a} {b}");
    }
    assert!((r1.hip_ankle_ratio - r2.hip_ankle_ratio).abs() <= LINEAR_REL_TOL * r1.hip_ankle_ratio);
    assert_eq!(r1.time_to_peak_ankle_s, r2.time_to_peak_ankle_s);
    for j in 0..4 {
        let scale = max_abs(t2.state.iter().map(|x| x[j]));
        let err = max_abs(
            t1.state
                .iter()
                .zip(&t2.state)
                .map(|(x1, x2)| x2[j] - 2.0 * x1[j]),
        );
        assert!(
            err <= LINEAR_REL_TOL * scale,
            "state {j}: {err:e} of {scale:e}"
        );
    }
    assert!(
        r1.peak_ankle_deg.abs() > 0.01,
        "the pulse moved the body: {r1:?}"
    );
}

/// The closed loop written from scratch on the dimensionless model matrices: the plant
/// `x(k+1) = Ā x + B̄ (u_c(k - n_a) + w(k))`, the exact predictor of `x(k + n_a)` from
/// `x(k - n_s)` and the commands, and `u_c = -K x̂`. Returns `[θ1, θ2, COP - COP*]` per step in
/// SI for the torque disturbance `w` (N m, per step).
fn reference_loop(s: &Scenario, w: &[[f64; 2]]) -> Vec<[f64; 3]> {
    let (m, units): (DiscreteModel, Units) =
        DiscreteModel::dimensionless(&s.body, s.timing.dt_s).unwrap();
    let k_gain = posture_sim::controllers::lqr_gain(s, &m).unwrap();
    let d = s.delays().unwrap();
    let (ns, na) = (d.n_s, d.n_a);
    let n = w.len();
    let mut xs: Vec<Vector4<f64>> = Vec::with_capacity(n + 1);
    let mut cmds: Vec<Vector2<f64>> = Vec::with_capacity(n);
    let cmd = |cmds: &Vec<Vector2<f64>>, j: isize| {
        if j < 0 {
            Vector2::zeros()
        } else {
            cmds[j as usize]
        }
    };
    xs.push(Vector4::zeros());
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let kd = k as isize - ns as isize;
        let mut xh = if kd < 0 {
            Vector4::zeros()
        } else {
            xs[kd as usize]
        };
        for j in (kd - na as isize)..(k as isize) {
            xh = m.a * xh + m.b * cmd(&cmds, j);
        }
        cmds.push(-(k_gain * xh));
        let wk = units.input_to_nd(&Vector2::new(w[k][0], w[k][1]));
        let u = cmd(&cmds, k as isize - na as isize) + wk;
        let x = xs[k];
        out.push([x[0], x[1], units.cop_from_nd(m.cop_deviation(&x, &u))]);
        xs.push(m.a * x + m.b * u);
    }
    out
}

#[test]
fn pulse_response_is_the_convolution_of_the_impulse_response() {
    // Tolerance relative to the response's peak: both sides are sums of a few hundred
    // products of the same matrices in different orders (rounding ~1e-14).
    const CONV_REL_TOL: f64 = 1e-9;
    let s = linear_lqr(vec![p("ankle:pulse:25:1:0.2"), p("hip:pulse:-8:2:0.1")]);
    let n = s.steps();
    let mut impulse = vec![[0.0; 2]; n];
    impulse[0] = [1.0, 0.0];
    let h_ankle = reference_loop(&s, &impulse);
    impulse[0] = [0.0, 1.0];
    let h_hip = reference_loop(&s, &impulse);
    let (_, traj) = simulate(&s).unwrap();
    let cop_star = s.body.cop_equilibrium();
    let mut expect = vec![[0.0; 3]; n];
    for (mag, k0, len, h) in [(25.0, 100, 20, &h_ankle), (-8.0, 200, 10, &h_hip)] {
        for (k, e) in expect.iter_mut().enumerate() {
            for j in 0..len {
                if k >= k0 + j {
                    for c in 0..3 {
                        e[c] += mag * h[k - k0 - j][c];
                    }
                }
            }
        }
    }
    let sim: Vec<[f64; 3]> = (0..n)
        .map(|k| [traj.state[k][0], traj.state[k][1], traj.cop_m[k] - cop_star])
        .collect();
    for c in 0..3 {
        let peak = max_abs(expect.iter().map(|e| e[c]));
        assert!(peak > 0.0);
        let err = max_abs(expect.iter().zip(&sim).map(|(e, s)| e[c] - s[c]));
        assert!(
            err <= CONV_REL_TOL * peak,
            "component {c}: error {err:e}, peak {peak:e}"
        );
    }
}

#[test]
fn platform_on_the_linear_plant_is_its_equivalent_joint_torques() {
    // The linear plant takes a platform acceleration `a` as the torques `-a Pᵀ` through B, so
    // the states equal those of ankle and hip pulses of those torques, to rounding; the COP
    // differs by `E a` minus the torques' own feed-through, only while the pulse acts.
    let a = 1.5;
    let body = Body::winter();
    let ueq = platform::equivalent_torque(&body, a);
    let (_, tp) = simulate(&linear_lqr(vec![p(&format!("platform:pulse:{a}:1:0.3"))])).unwrap();
    let torques = vec![
        p(&format!("ankle:pulse:{}:1:0.3", ueq[0])),
        p(&format!("hip:pulse:{}:1:0.3", ueq[1])),
    ];
    let (_, tt) = simulate(&linear_lqr(torques)).unwrap();
    let scale = max_abs(tp.state.iter().map(|x| x[0]));
    assert!(scale > 1e-3, "the platform moved the body");
    for (x, y) in tp.state.iter().zip(&tt.state) {
        for j in 0..4 {
            assert!((x[j] - y[j]).abs() <= LINEAR_REL_TOL * scale);
        }
    }
    // Forward platform acceleration: the body is thrown backward first.
    let first_peak = tp.state[100..160].iter().map(|x| x[0]).fold(0.0, f64::min);
    assert!(first_peak < 0.0);
    // COP: equal outside the window, and inside it differs by (E + u_eq,ankle / (M g)
    // + h_a P M0⁻¹ u_eq / (M g)) a, i.e. cop_platform - cop_torques is constant there.
    let d: Vec<f64> = tp.cop_m.iter().zip(&tt.cop_m).map(|(x, y)| x - y).collect();
    assert!(d[..100].iter().chain(&d[130..]).all(|v| v.abs() < 1e-12));
    let inside = d[100];
    assert!(inside.abs() > 1e-4);
    assert!(d[100..130].iter().all(|v| (v - inside).abs() < 1e-12));
}

#[test]
fn nonlinear_platform_response_agrees_with_the_linear_one_when_small() {
    // The exact generalized forces and COP of the nonlinear plant and their linearization on
    // the linear plant must agree for a small acceleration: differences are of relative order
    // of the angles (~1e-3 rad here) plus RK4 against exact ZOH (~1e-8): tolerance 2e-2 of
    // each signal's peak.
    const SMALL_REL_TOL: f64 = 2e-2;
    let s = |a: f64, plant: PlantKind| {
        Overrides {
            controller: Some(ControllerKind::Lqr),
            noise: Some(0.0),
            estimator: Some(EstimatorKind::Exact),
            activation: Some(false),
            plant: Some(plant),
            duration: Some(3.0),
            perturbation: Some(vec![p(&format!("platform:pulse:{a}:1:0.2"))]),
            ..Default::default()
        }
        .applied_to(Scenario::default())
        .unwrap()
    };
    let (sn, tn) = simulate(&s(0.01, PlantKind::Nonlinear)).unwrap();
    let (sl, tl) = simulate(&s(0.01, PlantKind::Linear)).unwrap();
    assert!(!sn.fell && !sl.fell);
    for j in 0..2 {
        let peak = max_abs(tl.state.iter().map(|x| x[j]));
        let err = max_abs(tn.state.iter().zip(&tl.state).map(|(a, b)| a[j] - b[j]));
        assert!(
            peak > 1e-5 && err <= SMALL_REL_TOL * peak,
            "angle {j}: {err:e} of {peak:e}"
        );
    }
    let cop_star = Body::winter().cop_equilibrium();
    let peak = max_abs(tl.cop_m.iter().map(|c| c - cop_star));
    let err = max_abs(tn.cop_m.iter().zip(&tl.cop_m).map(|(a, b)| a - b));
    assert!(err <= SMALL_REL_TOL * peak, "COP: {err:e} of {peak:e}");
    // A forward acceleration of the support throws the body backward first.
    assert!(tn.state[110][0] < 0.0);
    let (big, _) = simulate(&s(30.0, PlantKind::Nonlinear)).unwrap();
    assert!(big.fell, "30 m/s^2 for 0.2 s is not standable");
}

#[test]
fn zero_magnitude_perturbation_changes_nothing() {
    let base = Overrides {
        duration: Some(2.0),
        ..Default::default()
    }
    .applied_to(Scenario::default())
    .unwrap();
    let (_, t0) = simulate(&base).unwrap();
    let mut s = base.clone();
    s.perturbation = vec![p("ankle:pulse:0:0.5:0.2"), p("platform:sine:0:0.5:1:1")];
    let (sum, t1) = simulate(&s).unwrap();
    assert_eq!(t0.state, t1.state);
    assert_eq!(t0.cop_m, t1.cop_m);
    assert_eq!(sum.response.unwrap().len(), 2);
}

#[test]
fn scenario_toml_round_trips_perturbations_and_defaults_omit_them() {
    let text = r#"
seed = 1
[[perturbation]]
kind = "pulse"
channel = "ankle"
magnitude = 30.0
start_s = 1.0
duration_s = 0.2
[[perturbation]]
kind = "sine"
channel = "platform"
magnitude = 0.5
start_s = 2.0
duration_s = 4.0
frequency_hz = 0.5
"#;
    let s = Scenario::from_toml_str(text).unwrap();
    assert_eq!(s.perturbation.len(), 2);
    assert_eq!(s.perturbation[1].kind, PerturbationKind::Sine);
    assert_eq!(s.perturbation[1].channel, PerturbationChannel::Platform);
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
    let d = Scenario::default();
    assert!(!d.to_toml_string().contains("perturbation"));
    assert!(!serde_json::to_string(&d).unwrap().contains("perturbation"));
    let bad = text.replace("frequency_hz = 0.5", "frequency_hz = 500.0");
    let e = Scenario::from_toml_str(&bad).unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("perturbation[1].frequency_hz"),
        "{e}"
    );
    let e = Scenario::from_toml_str(&text.replace("\"ankle\"", "\"knee\"")).unwrap_err();
    assert!(e.is_bad_input(), "{e}");
}

fn sweep_spec(magnitudes: Vec<f64>, seeds: usize) -> SweepSpec {
    SweepSpec {
        channel: PerturbationChannel::Ankle,
        kind: PerturbationKind::Pulse,
        start_s: 0.5,
        duration_s: 0.2,
        frequency_hz: None,
        magnitudes,
        controllers: vec![ControllerKind::Lqr],
        seeds,
    }
}

#[test]
fn sweep_is_deterministic_and_a_fall_ends_a_row_not_the_sweep() {
    let base = Overrides {
        duration: Some(2.5),
        ..Default::default()
    }
    .applied_to(Scenario::default())
    .unwrap();
    let spec = sweep_spec(vec![5000.0, 10.0, 20.0, 2000.0], 2);
    let a = run_sweep(&base, &spec, 0, true, &|| {}).unwrap();
    let b = run_sweep(&base, &spec, 1, false, &|| {}).unwrap();
    // (Debug strings: a row that fell before any response sample has a NaN ratio.)
    assert_eq!(
        format!("{:?}", a.rows),
        format!("{:?}", b.rows),
        "same seeds, same rows, whatever the threads"
    );
    let mags: Vec<f64> = a.rows.iter().map(|r| r.magnitude).collect();
    assert_eq!(
        mags,
        vec![10.0, 20.0, 2000.0],
        "run in order, stopped after the first fall"
    );
    assert!(!a.rows[0].fell && !a.rows[1].fell && a.rows[2].fell);
    // 2000 N m at the ankle moves the COP by about u / (M g) = 2.7 m at once: a support
    // fall on the pulse's first step.
    assert!(a.rows[2].fell_at_s.unwrap() >= 0.5);
    assert_eq!(a.traces.len(), 3);
    assert!(b.traces.is_empty());
    assert!(a.rows[1].peak_ankle_deg.abs() > a.rows[0].peak_ankle_deg.abs());
}
