//! `posture.linearize`: the linearization about upright, as `posture-cli linearize --json`.

use posture_model::{LinearModel, Units};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::body::body_arg;
use crate::convert::{complex, matrix, to_py};
use crate::errors::model_err;

/// Linearize ``body`` about upright.
#[pyfunction]
#[pyo3(signature = (body = None, dt = None))]
pub fn linearize<'py>(
    py: Python<'py>,
    body: Option<&Bound<'py, PyAny>>,
    dt: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let body = body_arg(body)?;
    let units = Units::of(&body);
    let si = LinearModel::linearize(&body).map_err(model_err)?;
    let nd = si.nondimensional(&units).map_err(model_err)?;
    let disc = match dt {
        Some(dt) => {
            posture_model::check_dt_s("dt", dt).map_err(model_err)?;
            let d_si = si.discretize(dt).map_err(model_err)?;
            let d_nd = nd.discretize(units.time_to_nd(dt)).map_err(model_err)?;
            Some((dt, d_si, d_nd))
        }
        None => None,
    };
    let d = PyDict::new(py);
    d.set_item("body", to_py(py, &body)?)?;
    d.set_item("total_mass_kg", body.total_mass())?;
    let u = PyDict::new(py);
    u.set_item("beta_s", units.beta)?;
    u.set_item("length_m", units.length)?;
    u.set_item("torque_nm", units.torque)?;
    d.set_item("units", u)?;
    d.set_item(
        "state",
        vec![
            "theta1_rad",
            "theta2_rad",
            "theta1_dot_rad_s",
            "theta2_dot_rad_s",
        ],
    )?;
    d.set_item("input", vec!["u_ankle_nm", "u_hip_nm"])?;
    d.set_item("cop_equilibrium_m", si.cop_equilibrium)?;
    d.set_item("A", matrix(py, &si.a))?;
    d.set_item("B", matrix(py, &si.b))?;
    d.set_item("C", matrix(py, &si.c))?;
    d.set_item("D", matrix(py, &si.d))?;
    d.set_item("poles", complex(py, &si.poles()))?;
    d.set_item("A_nd", matrix(py, &nd.a))?;
    d.set_item("B_nd", matrix(py, &nd.b))?;
    d.set_item("C_nd", matrix(py, &nd.c))?;
    d.set_item("D_nd", matrix(py, &nd.d))?;
    d.set_item("poles_nd", complex(py, &nd.poles()))?;
    let modes: Vec<Bound<'py, PyDict>> = si
        .modes()
        .iter()
        .map(|m| {
            let md = PyDict::new(py);
            md.set_item("lambda_squared_per_s2", m.lambda_squared)?;
            md.set_item("shape_theta1_theta2", m.shape.to_vec())?;
            Ok(md)
        })
        .collect::<PyResult<_>>()?;
    d.set_item("modes", modes)?;
    if let Some((dt, d_si, d_nd)) = disc {
        d.set_item("dt_s", dt)?;
        d.set_item("Abar", matrix(py, &d_si.a))?;
        d.set_item("Bbar", matrix(py, &d_si.b))?;
        d.set_item("dt_nd", d_nd.dt)?;
        d.set_item("Abar_nd", matrix(py, &d_nd.a))?;
        d.set_item("Bbar_nd", matrix(py, &d_nd.b))?;
    }
    Ok(d)
}
