//! The controller registry: the one place where a scenario's controller specification
//! becomes a running [`Controller`]. A new controller is added here (and to
//! [`ControllerKind`]), and nowhere else.

use nalgebra::Matrix2x4;
use posture_model::DiscreteModel;
use posture_mpc::lqr::{self, Lqr};
use posture_mpc::nqr::{Nqr, NqrWeights};
use posture_mpc::Controller;

use crate::error::Result;
use crate::scenario::{ControllerKind, Scenario};

/// The infinite-horizon LQR gain of the undelayed dimensionless model for the scenario's
/// weights (stage cost `q COP² + r1 u1² + r2 u2²`), with the scenario's Riccati settings.
pub fn lqr_gain(scenario: &Scenario, model: &DiscreteModel) -> Result<Matrix2x4<f64>> {
    let c = &scenario.controller;
    Ok(lqr::design_with(model, &c.lqr_weights(), &c.riccati)?.gain)
}

/// Build the scenario's controller on the dimensionless discrete model.
pub fn build(scenario: &Scenario, model: &DiscreteModel) -> Result<Box<dyn Controller>> {
    let c = &scenario.controller;
    let gain = lqr_gain(scenario, model)?;
    Ok(match c.kind {
        ControllerKind::Lqr => Box::new(Lqr::from_gain(gain)),
        ControllerKind::Nqr => {
            let weights = NqrWeights {
                q: c.q,
                r1: c.r1,
                r2: c.r2,
                p: c.cop_power,
            };
            Box::new(Nqr::new(
                model,
                weights,
                scenario.horizon_steps(),
                gain,
                c.nqr,
            )?)
        }
        ControllerKind::Lqg => {
            return Err(crate::error::SimError::invalid(
                "controller.kind",
                "lqg",
                "lqr or nqr: the LQG is output feedback with its own observer, not a feedback \
                 on the predicted state; the closed loop runs it through crate::lqg",
            ))
        }
    })
}
