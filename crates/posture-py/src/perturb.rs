//! Perturbations from Python (`Scenario(perturbations=[...])`) and `posture.perturb_sweep`.

use numpy::PyArray1;
use posture_sim::sweep::{run_sweep_until, SweepSpec};
use posture_sim::{ControllerKind, Perturbation};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{count, to_py, Int};
use crate::errors::{invalid, sim_err};
use crate::interrupt::run_interruptible;
use crate::scenario::{scenario_arg, PyScenario};

/// One perturbation from a string `CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]` or a
/// dict with the keys of a TOML `[[perturbation]]` table (`kind`, `channel`, `magnitude`,
/// `start_s`, `duration_s`, optional `frequency_hz`). `name` is `perturbations[i]`.
fn one(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Perturbation> {
    if let Ok(s) = v.extract::<String>() {
        return s.parse::<Perturbation>().map_err(sim_err);
    }
    let shown = v.repr().map_or_else(|_| "?".into(), |r| r.to_string());
    let d = v.downcast::<PyDict>().map_err(|_| {
        invalid(
            name,
            &shown,
            "a string CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ] or a dict with kind, channel, magnitude, start_s, duration_s[, frequency_hz]",
        )
    })?;
    let mut m = serde_json::Map::new();
    for (k, x) in d.iter() {
        let k: String = k.extract()?;
        let j = if let Ok(s) = x.extract::<String>() {
            serde_json::Value::String(s)
        } else if x.is_none() {
            serde_json::Value::Null
        } else if let Ok(f) = x.extract::<f64>() {
            if !f.is_finite() {
                return Err(invalid(&format!("{name}.{k}"), f, "a finite number"));
            }
            serde_json::Number::from_f64(f)
                .map_or(serde_json::Value::Null, serde_json::Value::Number)
        } else {
            return Err(invalid(
                &format!("{name}.{k}"),
                x.to_string(),
                "a number or a string",
            ));
        };
        m.insert(k, j);
    }
    let p: Perturbation = serde_json::from_value(serde_json::Value::Object(m))
        .map_err(|e| invalid(name, &shown, &e.to_string()))?;
    p.validate(name).map_err(sim_err)?;
    Ok(p)
}

/// The `perturbations` keyword: a list (or tuple) of strings and/or dicts.
pub fn perturbations(v: &Bound<'_, PyAny>) -> PyResult<Vec<Perturbation>> {
    let items: Vec<Bound<'_, PyAny>> = if v.is_instance_of::<pyo3::types::PyString>() {
        vec![v.clone()]
    } else {
        v.try_iter()
            .map_err(|_| invalid("perturbations", v.to_string(), "a list of strings or dicts"))?
            .collect::<PyResult<_>>()?
    };
    items
        .iter()
        .enumerate()
        .map(|(i, x)| one(&format!("perturbations[{i}]"), x))
        .collect()
}

/// Sweep a perturbation's magnitude for several controllers (as ``posture-cli perturb``):
/// for each controller the magnitudes run in increasing ``|magnitude|``, stopping after the
/// first that falls; the seeds ``seed .. seed + seeds - 1`` of the scenario run for each
/// magnitude (rows are then means over seeds). Each run lasts ``start + duration + window``
/// seconds unless ``run_duration`` is given. The GIL is released.
///
/// Args:
///     scenario: the base :class:`Scenario` (default: the young adult); its own
///         perturbations are replaced and its controller is set per row.
///     channel: ``"ankle"``, ``"hip"`` (N m) or ``"platform"`` (m/s^2).
///     magnitudes: the magnitudes.
///     kind: ``"pulse"`` (default), ``"step"``, ``"ramp"`` or ``"sine"``.
///     duration: the perturbation's duration, s (default 0.2).
///     start: its start, s (default 1).
///     frequency: a sine's frequency, Hz.
///     controllers: controller names (default ``("lqr", "nqr")``).
///     seeds: seeds per magnitude (default 1).
///     window: response time after the perturbation, s (default 4).
///     run_duration: each run's duration, s (overrides ``window``).
///     threads: worker threads (0: one per core).
///
/// Returns:
///     dict of numpy arrays, one entry per row, with the keys of ``posture-cli perturb
///     --json``'s ``sweep`` rows: ``magnitude``, ``controller`` (list of str),
///     ``peak_ankle_deg``, ``peak_hip_deg``, ``peak_cop_mm``, ``hip_ankle_ratio``, ``fell``
///     (bool), ``fell_at_s`` (nan when it did not fall), plus ``time_to_peak_ankle_s``,
///     ``time_to_peak_hip_s``, ``settling_time_s`` (nan when not settled) and ``rows`` (the
///     rows as dicts).
///
/// Raises:
///     ValueError: invalid input, naming the parameter.
#[pyfunction]
#[pyo3(signature = (scenario = None, *, channel, magnitudes, kind = "pulse", duration = 0.2, start = 1.0, frequency = None, controllers = vec!["lqr".to_string(), "nqr".to_string()], seeds = Int::Small(1), window = 4.0, run_duration = None, threads = Int::Small(0)),
       text_signature = "(scenario=None, *, channel, magnitudes, kind='pulse', duration=0.2, start=1.0, frequency=None, controllers=..., seeds=1, window=4.0, run_duration=None, threads=0)")]
#[allow(clippy::too_many_arguments)]
pub fn perturb_sweep<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    channel: &str,
    magnitudes: Vec<f64>,
    kind: &str,
    duration: f64,
    start: f64,
    frequency: Option<f64>,
    controllers: Vec<String>,
    seeds: Int,
    window: f64,
    run_duration: Option<f64>,
    threads: Int,
) -> PyResult<Bound<'py, PyDict>> {
    let threads = count("threads", threads, "an integer >= 0 (0: one per core)")?;
    let seeds = count("seeds", seeds, "an integer >= 1")?;
    if let Some(s) = scenario {
        if !s.is_none() && s.downcast::<PyScenario>().is_err() {
            return Err(invalid(
                "scenario",
                s.to_string(),
                "a posture.Scenario or None",
            ));
        }
    }
    let mut base = scenario_arg(scenario, None)?;
    if !(window.is_finite() && window >= 0.0) {
        return Err(invalid("window", window, "a finite number of seconds >= 0"));
    }
    let mut ctl = Vec::new();
    for c in &controllers {
        let k: ControllerKind = serde_json::from_value(serde_json::Value::String(c.clone()))
            .map_err(|_| invalid("controllers", c, "controller names: lqr, nqr"))?;
        if !ctl.contains(&k) {
            ctl.push(k);
        }
    }
    let spec = SweepSpec {
        channel: channel.parse().map_err(sim_err)?,
        kind: kind.parse().map_err(sim_err)?,
        start_s: start,
        duration_s: duration,
        frequency_hz: frequency,
        magnitudes,
        controllers: ctl,
        seeds,
    };
    spec.validate(base.timing.dt_s).map_err(sim_err)?;
    base.timing.duration_s = run_duration.unwrap_or(start + duration + window);
    base.perturbation.clear();
    base.validate().map_err(sim_err)?;
    // Ctrl-C stops the runs within a step (the KeyboardInterrupt is raised within a poll).
    let r = run_interruptible(py, |stop| {
        run_sweep_until(&base, &spec, threads, false, &|| {}, Some(stop))
    })?
    .map_err(sim_err)?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&posture_sim::sweep::SweepRow) -> f64| {
        PyArray1::from_vec(py, r.rows.iter().map(f).collect())
    };
    d.set_item("magnitude", col(&|x| x.magnitude))?;
    d.set_item(
        "controller",
        PyList::new(py, r.rows.iter().map(|x| x.controller.clone()))?,
    )?;
    d.set_item("peak_ankle_deg", col(&|x| x.peak_ankle_deg))?;
    d.set_item("peak_hip_deg", col(&|x| x.peak_hip_deg))?;
    d.set_item("peak_cop_mm", col(&|x| x.peak_cop_mm))?;
    d.set_item("hip_ankle_ratio", col(&|x| x.hip_ankle_ratio))?;
    d.set_item(
        "fell",
        PyArray1::from_vec(py, r.rows.iter().map(|x| x.fell).collect()),
    )?;
    d.set_item("fell_at_s", col(&|x| x.fell_at_s.unwrap_or(f64::NAN)))?;
    d.set_item("time_to_peak_ankle_s", col(&|x| x.time_to_peak_ankle_s))?;
    d.set_item("time_to_peak_hip_s", col(&|x| x.time_to_peak_hip_s))?;
    d.set_item(
        "settling_time_s",
        col(&|x| x.settling_time_s.unwrap_or(f64::NAN)),
    )?;
    d.set_item("rows", to_py(py, &r.rows)?)?;
    Ok(d)
}
