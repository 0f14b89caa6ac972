//! The second paper's LQG against the LQR, on the `mihelj2003` body at dt = 0.01 s with a
//! 0.1 s motor delay (the LQG models it with a 4th-order Padé block: 14 states; the LQR's
//! design is the 4-state undelayed DARE, its predictor compensates the delay at run time):
//!
//! - `lqg_design`: the continuous design (regulator CARE with cross term, Kalman–Bucy CARE,
//!   the three eigenvalue problems and the pole tags);
//! - `lqg_runtime`: its discretization at dt (ZOH, Van Loan, the sampled filter's DARE);
//! - `lqr_design`: the LQR's 4 × 4 DARE;
//! - `lqg_step`: one LQG call (filter update, gain, prediction: 14-state matrix-vector
//!   products);
//! - `lqr_step`: one LQR call in the loop, the Kalman filter/predictor update across the
//!   0.1 s delay plus the gain (what the closed loop does per step for `--controller lqr`).
//!
//! `cargo bench --bench lqg -- --quick`

// criterion_group! defines an undocumented `pub fn` (the workspace warns on missing docs).
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Vector2, Vector4};
use posture::model::{Body, DelaySteps, DiscreteModel, ExtendedPlant, ExtendedSettings};
use posture::mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture::mpc::lqg::{LqgDesign, LqgNoise, LqgSettings, LqgWeights};
use posture::mpc::lqr::{design, LqrWeights};
use posture::mpc::{Controller, Lqr};
use posture::sim::noise::state_sigma_per_step;

fn bench(c: &mut Criterion) {
    let body = Body::mihelj2003();
    let dt_s = 0.01;
    let (plant, _) = ExtendedPlant::dimensionless(&body, &ExtendedSettings::default()).unwrap();
    assert_eq!(plant.nx(), 14);
    let (w, noise, settings) = (
        LqgWeights::default(),
        LqgNoise::default(),
        LqgSettings::default(),
    );
    let (model, _) = DiscreteModel::dimensionless(&body, dt_s).unwrap();
    let lw = LqrWeights::default();

    let mut g = c.benchmark_group("lqg_vs_lqr_mihelj2003_dt_0.01s");
    g.sample_size(10);
    g.bench_function("lqg_design", |b| {
        b.iter(|| LqgDesign::new(black_box(&plant), &w, &noise, &settings).unwrap())
    });
    let d = LqgDesign::new(&plant, &w, &noise, &settings).unwrap();
    g.bench_function("lqg_runtime", |b| {
        b.iter(|| black_box(&d).controller(dt_s).unwrap())
    });
    g.bench_function("lqr_design", |b| {
        b.iter(|| design(black_box(&model), black_box(&lw)).unwrap())
    });
    let mut ctrl = d.controller(dt_s).unwrap();
    let y = [1e-3, -2e-3, 1e-4, 0.0, 1e-3];
    g.bench_function("lqg_step", |b| b.iter(|| ctrl.command(black_box(&y))));
    let delays = DelaySteps::from_seconds(0.0, 0.1, dt_s).unwrap();
    let kn = KalmanNoise::state(state_sigma_per_step(0.0006, dt_s), 1e-3);
    let mut kp = KalmanPredictor::new(&model, delays, &kn).unwrap();
    let mut lqr = Lqr::from_gain(design(&model, &lw).unwrap().gain);
    let x = Vector4::new(1e-3, -2e-3, 1e-4, 0.0);
    let mut u = Vector2::zeros();
    g.bench_function("lqr_step", |b| {
        b.iter(|| {
            let xp = kp.update(black_box(&x), &u);
            u = lqr.command(&xp).unwrap().0;
            u
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
