//! LQR design with 0.3 s sensory and motor delays at dt = 0.01 s (augmented state of
//! dimension 4 (30 + 1) + 2 · 30 = 184): the structured design (4 × 4 fixed-size DARE; the
//! delays are handled by the predictor at run time) against the dense DARE on the explicit
//! augmented system, and one Kalman filter/predictor step (filter update plus the 60-step
//! exact prediction).
//!
//! `cargo bench --bench lqr -- --warm-up-time 1 --measurement-time 3`

// criterion_group! defines an undocumented `pub fn` (the workspace warns on missing docs).
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Vector2, Vector4};
use posture::model::{Body, DelaySteps, DiscreteModel};
use posture::mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture::mpc::lqr::{design, design_dense, LqrWeights};
use posture::sim::noise::state_sigma_per_step;

fn bench(c: &mut Criterion) {
    let body = Body::default();
    let dt_s = 0.01;
    let (model, _) = DiscreteModel::dimensionless(&body, dt_s).unwrap();
    let delays = DelaySteps::from_seconds(0.3, 0.3, dt_s).unwrap();
    let weights = LqrWeights::default();
    let sys = delays.augment(&model);
    assert_eq!(sys.dim(), 184);

    let mut g = c.benchmark_group("lqr_delay_0.3s_dt_0.01s");
    g.sample_size(10);
    g.bench_function("structured_4x4", |b| {
        b.iter(|| design(black_box(&model), black_box(&weights)).unwrap())
    });
    g.bench_function("dense_184", |b| {
        b.iter(|| design_dense(black_box(&sys), black_box(&weights)).unwrap())
    });
    let noise = KalmanNoise::state(state_sigma_per_step(0.01, dt_s), 1e-3);
    let mut kp = KalmanPredictor::new(&model, delays, &noise).unwrap();
    let y = Vector4::new(1e-3, -2e-3, 1e-4, 0.0);
    let u = Vector2::new(1e-3, -1e-3);
    g.bench_function("kalman_step", |b| {
        b.iter(|| kp.update(black_box(&y), black_box(&u)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
