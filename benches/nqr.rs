//! NQR solve times: damped Newton (cold and warm start) against Clarabel on the same instance.
//!
//! Instance: the default body (li2012), dimensionless, 0.2 s sensory and motor delay, `q = 10`,
//! `r1 = r2 = 1`, `p = 4`, 4 s look-ahead at dt = 0.1 s (N = 40) and dt = 0.01 s (N = 400).
//! `x0` is the predicted state `x̂(k + n_a | k)` of a fixed lean `[0.02, -0.01, 0, 0]` rad
//! seen `n_s` steps late and propagated through the `n_s + n_a` torques an LQR would have
//! commanded. The warm solve is the next controller step: the previous plan from `x0`,
//! then `x1 = a x0 + b u_0 + δ` with a process-noise-sized `δ` (1 % of `x0` per component,
//! alternating signs), solved from the shifted plan.
//!
//! Before the timings it prints, per size, the Newton iterations of each solve and the time
//! per stage per iteration (the goal: <= 50 ns), measured outside criterion: cold
//! solves repeated, and warm solves along a 200-step closed loop with seeded process noise.

// criterion_group! defines an undocumented `pub fn` (the workspace warns on missing docs).
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::{Vector2, Vector4};
use posture::model::{Body, DelaySteps, DiscreteModel};
use posture::mpc::lqr::{design, LqrWeights};
use posture::mpc::nqr::{NqrSettings, NqrSolver, NqrWeights, Start};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Instance {
    label: &'static str,
    model: DiscreteModel,
    n: usize,
    solver: NqrSolver,
    x0: Vector4<f64>,
    x1: Vector4<f64>,
}

fn instance(label: &'static str, dt_s: f64) -> Instance {
    let body = Body::li2012();
    let (model, _) = DiscreteModel::dimensionless(&body, dt_s).unwrap();
    let n = (4.0 / dt_s).round() as usize;
    let gain = design(&model, &LqrWeights::default()).unwrap().gain;
    let delays = DelaySteps::from_seconds(0.2, 0.2, dt_s).unwrap();
    let xd = Vector4::new(0.02, -0.01, 0.0, 0.0);
    let mut x = xd;
    let mut torques: Vec<Vector2<f64>> = Vec::new();
    for _ in 0..delays.n_s + delays.n_a {
        let u = -(gain * x);
        torques.push(u);
        x = model.a * x + model.b * u;
    }
    let x0 = delays.predict(&model, &xd, &torques).unwrap();
    let mut solver = NqrSolver::new(
        &model,
        NqrWeights::default(),
        n,
        gain,
        NqrSettings::default(),
    )
    .unwrap();
    let u0 = solver
        .solve_newton(&x0, Start::Cold)
        .unwrap()
        .first_command();
    let delta = Vector4::new(1.0, -1.0, 1.0, -1.0).component_mul(&x0) * 0.01;
    let x1 = model.a * x0 + model.b * u0 + delta;
    Instance {
        label,
        model,
        n,
        solver,
        x0,
        x1,
    }
}

/// Mean time of `f` over `reps` calls, seconds.
fn mean_time(reps: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64
}

fn report(inst: &Instance) {
    let mut s = inst.solver.clone();
    let cold = s
        .solve_newton(&inst.x0, Start::Cold)
        .unwrap()
        .status
        .clone();
    let warm = s
        .solve_newton(&inst.x1, Start::Warm)
        .unwrap()
        .status
        .clone();
    assert!(warm.newton.warm_started);
    let clar = s.solve_clarabel(&inst.x0).unwrap().status.clone();
    let reps = 20_000 / inst.n;
    let t_cold = mean_time(reps, || {
        black_box(
            s.solve_newton(black_box(&inst.x0), Start::Cold)
                .unwrap()
                .cost,
        );
    });
    // Warm starts in a closed loop (the controller's steady state): x_{k+1} = a x_k + b u_0 + ε,
    // ε uniform, 1 % of |x0| per component (seeded), 200 steps, every solve warm-started.
    let mut w = inst.solver.clone();
    w.solve_newton(&inst.x0, Start::Cold).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let amp = 0.01 * inst.x0.amax();
    let mut x = inst.x0;
    let (mut it_warm, mut t_warm, steps) = (0usize, 0.0f64, 200usize);
    for _ in 0..steps {
        let t = Instant::now();
        let sol = w.solve_newton(&x, Start::Warm).unwrap();
        t_warm += t.elapsed().as_secs_f64();
        it_warm += sol.status.newton.iterations;
        let u = sol.first_command();
        x = inst.model.a * x
            + inst.model.b * u
            + Vector4::from_fn(|_, _| amp * rng.random_range(-1.0..1.0));
    }
    let it_warm_mean = it_warm as f64 / steps as f64;
    let t_warm = t_warm / steps as f64;
    let per = |t: f64, it: usize| t * 1e9 / (inst.n as f64 * it as f64);
    let cl = clar.clarabel.unwrap();
    println!(
        "nqr {}: N = {}, dt = {:.4} (dimensionless), x0 = {:.4?}",
        inst.label,
        inst.n,
        inst.model.dt,
        inst.x0.as_slice()
    );
    println!(
        "  newton cold: {} iterations, {} backtracks, {:.1} us, {:.1} ns/stage/iteration",
        cold.newton.iterations,
        cold.newton.backtracks,
        t_cold * 1e6,
        per(t_cold, cold.newton.iterations)
    );
    println!(
        "  newton warm (next step): {} iterations, {} backtracks",
        warm.newton.iterations, warm.newton.backtracks
    );
    println!(
        "  newton warm (closed loop, {steps} steps): {:.2} iterations/step, {:.1} us/step, {:.1} ns/stage/iteration",
        it_warm_mean,
        t_warm * 1e6,
        t_warm * 1e9 / (inst.n as f64 * it_warm_mean)
    );
    println!(
        "  clarabel: {} interior-point iterations in {} passes, status {}",
        cl.iterations, cl.passes, cl.status
    );
}

fn bench(c: &mut Criterion) {
    for inst in [instance("N40", 0.1), instance("N400", 0.01)] {
        report(&inst);
        let mut g = c.benchmark_group(format!("nqr_{}", inst.label));
        let mut s = inst.solver.clone();
        g.bench_function("newton_cold", |b| {
            b.iter(|| {
                black_box(
                    s.solve_newton(black_box(&inst.x0), Start::Cold)
                        .unwrap()
                        .cost,
                )
            })
        });
        let mut base = inst.solver.clone();
        base.solve_newton(&inst.x0, Start::Cold).unwrap();
        g.bench_function("newton_warm", |b| {
            b.iter_batched_ref(
                || base.clone(),
                |w| {
                    black_box(
                        w.solve_newton(black_box(&inst.x1), Start::Warm)
                            .unwrap()
                            .cost,
                    )
                },
                BatchSize::SmallInput,
            )
        });
        let mut s = inst.solver.clone();
        g.bench_function("clarabel", |b| {
            b.iter(|| black_box(s.solve_clarabel(black_box(&inst.x0)).unwrap().cost))
        });
        let mut one = inst.solver.clone();
        let mut st = *one.settings();
        st.fallback.refine_scale = false;
        one.set_settings(st).unwrap();
        g.bench_function("clarabel_single_pass", |b| {
            b.iter(|| {
                black_box(
                    one.solve_clarabel(black_box(&inst.x0))
                        .map(|s| s.cost)
                        .unwrap_or(f64::NAN),
                )
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
