//! A Kalman step allocates nothing: the torque history is a ring buffer allocated once.
//! A counting global allocator records the allocations made by this test's thread.

mod common;
mod counting_alloc;

use common::model;
use counting_alloc::allocations_during;
use nalgebra::{Matrix4, Vector2, Vector4};
use posture_model::DelaySteps;
use posture_mpc::kalman::{KalmanNoise, KalmanPredictor};

#[test]
fn kalman_steps_do_not_allocate() {
    let m = model(0.01);
    let delays = DelaySteps::from_seconds(0.3, 0.3, 0.01).unwrap();
    for noise in [
        KalmanNoise::state(1e-3, 1e-3),
        KalmanNoise::state(1e-3, 0.0),
        KalmanNoise::state(1e-3, 1e-3).time_varying(Matrix4::identity() * 1e-4),
    ] {
        let mut kp = KalmanPredictor::new(&m, delays, &noise).unwrap();
        let (acc, count) = allocations_during(|| {
            let mut acc = 0.0;
            for k in 0..1000 {
                let s = (k as f64 * 0.01).sin() * 1e-3;
                let y = Vector4::new(s, -s, 0.5 * s, 0.0);
                let x = kp.update(&y, &Vector2::new(s, 0.1 * s));
                kp.commanded(&Vector2::new(0.0, s));
                let x2 = kp.predict_from(&y).unwrap();
                acc += x[0] + x2[1];
            }
            acc
        });
        assert!(acc.is_finite());
        assert_eq!(count, 0, "{count} allocations in 2000 Kalman steps");
    }
}
