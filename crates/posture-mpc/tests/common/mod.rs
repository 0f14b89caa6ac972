//! Helpers shared by the integration tests of posture-mpc.
#![allow(dead_code)]

use posture_model::{Body, DiscreteModel, LinearModel, Units};

/// The default body (li2012), linearized, dimensionless, discretized at `dt_s` seconds.
pub fn model(dt_s: f64) -> DiscreteModel {
    let body = Body::default();
    let units = Units::of(&body);
    LinearModel::linearize(&body)
        .unwrap()
        .nondimensional(&units)
        .unwrap()
        .discretize(units.time_to_nd(dt_s))
        .unwrap()
}
