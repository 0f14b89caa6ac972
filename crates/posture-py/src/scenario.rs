//! `posture.Scenario`: a validated closed-loop scenario (the library's `Scenario`).

use numpy::{AllowTypeChange, PyArrayLike1};
use posture_sim::{Overrides, Scenario};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;

use crate::body::{body_arg, reduce_via_toml, PyBody, TomlReduce};
use crate::convert::{state4, to_py};
use crate::errors::{internal, invalid, sim_err};

/// The keyword arguments of `Scenario(...)`, `Scenario.replace(...)` and `simulate(...)` as
/// the library's one override type, [`Overrides`]. `body` (a `Body` or a preset name) and
/// `initial_state` (an array-like of four numbers) are converted here; every other keyword
/// goes through serde by its name, so the list of keywords is the library's and an unknown
/// keyword or a value of the wrong type is a `ValueError` naming it. `None` keeps a value.
pub fn overrides(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Overrides> {
    let mut fields = serde_json::Map::new();
    let mut body = None;
    let mut initial_state = None;
    let mut perturbation = None;
    if let Some(k) = kwargs {
        for (key, value) in k.iter() {
            let key: String = key.extract()?;
            if value.is_none() {
                continue;
            }
            match key.as_str() {
                "body" => body = Some(body_arg(Some(&value))?),
                "initial_state" => {
                    let x: PyArrayLike1<'_, f64, AllowTypeChange> = value
                        .extract()
                        .map_err(|_| invalid("initial_state", value.to_string(), "four numbers"))?;
                    initial_state = Some(state4("initial_state", &x)?);
                }
                "perturbations" => perturbation = Some(crate::perturb::perturbations(&value)?),
                _ => {
                    let shown = value.repr().map_or_else(|_| "?".into(), |r| r.to_string());
                    if let Ok(x) = value.extract::<f64>() {
                        if !x.is_finite() {
                            return Err(invalid(&key, x, "a finite number"));
                        }
                    }
                    let v = py_to_json(&value)
                        .ok_or_else(|| invalid(&key, &shown, "a number, a string or None"))?;
                    // Deserialize the field on its own first, so that the error names it.
                    let one =
                        serde_json::Value::Object([(key.clone(), v.clone())].into_iter().collect());
                    serde_json::from_value::<Overrides>(one).map_err(|e| {
                        let why = e.to_string();
                        if why.starts_with("unknown field") {
                            // As Python does for a keyword a function does not take.
                            PyTypeError::new_err(format!(
                                "Scenario got an unexpected keyword `{key}`: {why}"
                            ))
                        } else {
                            invalid(&key, &shown, &why)
                        }
                    })?;
                    fields.insert(key, v);
                }
            }
        }
    }
    let mut o: Overrides =
        serde_json::from_value(serde_json::Value::Object(fields)).map_err(internal)?;
    o.body = body;
    o.initial_state = initial_state;
    o.perturbation = perturbation;
    Ok(o)
}

/// The serde name of a library enum value (`"nqr"`, `"torque"`, ...).
fn name_of<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// A Python scalar as JSON (`bool`, `int`, `float`, `str`), or `None` for anything else.
fn py_to_json(v: &Bound<'_, PyAny>) -> Option<serde_json::Value> {
    use serde_json::Value;
    if let Ok(b) = v.downcast::<pyo3::types::PyBool>() {
        return Some(Value::Bool(b.is_true()));
    }
    if let Ok(i) = v.extract::<i64>() {
        if v.downcast::<pyo3::types::PyInt>().is_ok() {
            return Some(Value::from(i));
        }
    }
    if let Ok(u) = v.extract::<u64>() {
        return Some(Value::from(u));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Some(
            serde_json::Number::from_f64(x)
                .map_or_else(|| Value::String(x.to_string()), Value::Number),
        );
    }
    v.extract::<String>().ok().map(Value::String)
}

/// A closed-loop scenario, validated by the library. Immutable: :meth:`replace` returns a
/// modified copy. Every keyword is optional and mirrors a ``posture-cli simulate`` flag.
///
/// Args:
///     body: a :class:`Body`, a preset name, or None (``li2012``).
///     delay: sensory and motor delay, s, each (the loop delay is twice this; default 0.1).
///     sensory_delay: sensory delay, s (overrides ``delay``).
///     motor_delay: motor delay, s (overrides ``delay``).
///     noise: process-noise level sigma (dimensionless: with ``noise_input="torque"`` the
///         stationary SD of the motor noise in ``M g L``, default 0.002; with ``"state"`` the
///         paper's ||epsilon|| at dt = 0.1 s).
///     noise_input: ``"torque"`` (default: band-limited motor noise) or ``"state"``.
///     sensor_noise: standard deviation of the white noise on each delayed dimensionless
///         measurement (default 0).
///     noise_tau: time constant of the band-limited motor noise, s (default 2).
///     controller: ``"lqr"`` (default), ``"nqr"`` (quartic-COP MPC; no muscle activation, so
///         choosing it sets ``activation=False``) or ``"lqg"`` (the second paper's LQG; see
///         ``activation_tau``, ``pade_order`` and :func:`lqg`).
///     q, r1, r2: COP, ankle-torque and hip-torque weights (dimensionless; 0.02, 1, 1).
///     cop_power: even power p of the NQR's COP cost (default 4).
///     horizon: NQR look-ahead, s (default 4; a multiple of ``dt``).
///     dt: sampling interval, s (default 0.01; must divide the delays).
///     duration: simulated time, s (default 60).
///     plant: ``"nonlinear"`` (default: RK4, can fall) or ``"linear"`` (the paper's).
///     estimator: ``"kalman"`` (default) or ``"exact"``.
///     seed: seed of the noise generator (integer >= 0, default 0).
///     initial_state: ``[theta1, theta2, theta1_dot, theta2_dot]``, rad and rad/s
///         (default upright at rest).
///     activation: muscle activation for the LQR (default True in the default scenario):
///         a first-order lag ``activation_tau`` between the delayed command and the joint
///         torque, the motor noise on the command, both modelled by the LQR and its Kalman
///         predictor. ``True`` with the NQR is a ValueError.
///     activation_tau: muscle activation time constant, s (default 0.4; the LQG's plant and
///         design, and the LQR's with ``activation``).
///     pade_order: order of the LQG's Padé model of the delay (1-10, default 4; the plant
///         applies the true delay).
///     perturbations: a list of deterministic perturbations, each a string
///         ``"CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]"`` (e.g.
///         ``"ankle:pulse:30:1.0:0.2"``) or a dict with the keys of a TOML
///         ``[[perturbation]]`` table (``kind``, ``channel``, ``magnitude``, ``start_s``,
///         ``duration_s``, ``frequency_hz``); replaces the scenario's. A run's summary then has
///         ``response`` (see :meth:`RunSummary.to_dict`).
///
/// Raises:
///     ValueError: any invalid value; the message names the parameter (by its library
///         name, e.g. ``dt_s``, ``delay_sensory_s``), its value and the valid range.
#[pyclass(name = "Scenario", module = "posture", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyScenario {
    pub inner: Scenario,
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: overrides(kwargs)?
                .applied_to(Scenario::default())
                .map_err(sim_err)?,
        })
    }

    /// A copy with the given fields changed (same keywords as the constructor), validated.
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: overrides(kwargs)?
                .applied_to(self.inner.clone())
                .map_err(sim_err)?,
        })
    }

    /// Parse a scenario from TOML (the keys of :meth:`to_dict`; unknown keys are errors),
    /// validated. ValueError on any problem.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_str(text).map_err(sim_err)?,
        })
    }

    /// A built-in named scenario (``posture-cli scenarios``: ``"young-adult"``,
    /// ``"li2012"``, ``"mihelj2003"``). ValueError for an unknown name (the message lists
    /// the names).
    #[staticmethod]
    fn named(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::named(name).map_err(sim_err)?,
        })
    }

    /// All fields as TOML (loadable by :meth:`from_toml` and ``posture-cli simulate
    /// --scenario``).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// All fields as a dict with the library's names and units (the ``scenario`` object of
    /// ``posture-cli simulate --json``), the sections of the scenario TOML: ``seed``,
    /// ``initial_state``, ``estimator``, ``body``, ``timing`` (``dt_s``, ``duration_s``),
    /// ``delays`` (``sensory_s``, ``motor_s``), ``noise`` (``sigma``, ``input``,
    /// ``sensor_sigma``, ``tau_s``), ``controller`` (``kind``, ``q``, ``r1``, ``r2``,
    /// ``cop_power``, ``horizon_s``, ``nqr``, ``riccati``) and ``plant`` (``kind``,
    /// ``base_of_support``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner)
    }

    /// The body.
    #[getter]
    fn body(&self) -> PyBody {
        PyBody {
            inner: self.inner.body.clone(),
        }
    }
    /// Sensory delay, s.
    #[getter]
    fn sensory_delay(&self) -> f64 {
        self.inner.delays.sensory_s
    }
    /// Motor delay, s.
    #[getter]
    fn motor_delay(&self) -> f64 {
        self.inner.delays.motor_s
    }
    /// Process-noise level sigma (dimensionless, defined at dt = 0.1 s).
    #[getter]
    fn noise(&self) -> f64 {
        self.inner.noise.sigma
    }
    /// ``"state"`` or ``"torque"``.
    #[getter]
    fn noise_input(&self) -> String {
        name_of(&self.inner.noise.input)
    }
    /// Sensor-noise standard deviation (dimensionless).
    #[getter]
    fn sensor_noise(&self) -> f64 {
        self.inner.noise.sensor_sigma
    }
    /// ``"nqr"``, ``"lqr"`` or ``"lqg"``.
    #[getter]
    fn controller(&self) -> String {
        name_of(&self.inner.controller.kind)
    }
    /// COP weight (dimensionless).
    #[getter]
    fn q(&self) -> f64 {
        self.inner.controller.q
    }
    /// Ankle-torque weight (dimensionless).
    #[getter]
    fn r1(&self) -> f64 {
        self.inner.controller.r1
    }
    /// Hip-torque weight (dimensionless).
    #[getter]
    fn r2(&self) -> f64 {
        self.inner.controller.r2
    }
    /// Even power of the NQR's COP cost.
    #[getter]
    fn cop_power(&self) -> u32 {
        self.inner.controller.cop_power
    }
    /// NQR look-ahead, s.
    #[getter]
    fn horizon(&self) -> f64 {
        self.inner.controller.horizon_s
    }
    /// Sampling interval, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.timing.dt_s
    }
    /// Simulated duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.timing.duration_s
    }
    /// ``"linear"`` or ``"nonlinear"``.
    #[getter]
    fn plant(&self) -> String {
        name_of(&self.inner.plant.kind)
    }
    /// ``"kalman"`` or ``"exact"``.
    #[getter]
    fn estimator(&self) -> String {
        name_of(&self.inner.estimator)
    }
    /// Seed of the noise generator.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    /// Initial state ``(theta1, theta2, theta1_dot, theta2_dot)``, rad and rad/s.
    #[getter]
    fn initial_state(&self) -> (f64, f64, f64, f64) {
        let x = self.inner.initial_state;
        (x[0], x[1], x[2], x[3])
    }
    /// Whether the LQR's plant has muscle activation (the LQG always has it).
    #[getter]
    fn activation(&self) -> bool {
        self.inner.controller.activation
    }
    /// Muscle activation time constant, s (LQG, and LQR with ``activation``).
    #[getter]
    fn activation_tau(&self) -> f64 {
        self.inner.controller.activation_tau_s
    }
    /// Order of the LQG's Padé model of the delay.
    #[getter]
    fn pade_order(&self) -> usize {
        self.inner.controller.pade_order
    }
    /// Number of simulated steps ``round(duration / dt)``.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }
    /// Number of NQR decisions ``horizon / dt``.
    #[getter]
    fn horizon_steps(&self) -> usize {
        self.inner.horizon_steps()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scenario(body={:?}, controller={:?}, q={}, r1={}, r2={}, cop_power={}, horizon={}, sensory_delay={}, motor_delay={}, noise={}, noise_input={:?}, sensor_noise={}, dt={}, duration={}, plant={:?}, estimator={:?}, seed={}, initial_state={:?}, activation={}, activation_tau={}, pade_order={}, perturbations={:?})",
            s.body.name,
            name_of(&s.controller.kind),
            s.controller.q,
            s.controller.r1,
            s.controller.r2,
            s.controller.cop_power,
            s.controller.horizon_s,
            s.delays.sensory_s,
            s.delays.motor_s,
            s.noise.sigma,
            name_of(&s.noise.input),
            s.noise.sensor_sigma,
            s.timing.dt_s,
            s.timing.duration_s,
            name_of(&s.plant.kind),
            name_of(&s.estimator),
            s.seed,
            s.initial_state,
            if s.controller.activation { "True" } else { "False" },
            s.controller.activation_tau_s,
            s.controller.pade_order,
            s.perturbation
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<TomlReduce<'py>> {
        reduce_via_toml(slf, slf.get().inner.to_toml_string())
    }
}

/// A scenario argument: a `Scenario`, or `None` plus keyword overrides of the defaults.
pub fn scenario_arg(
    scenario: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scenario> {
    scenario_arg_or(scenario, kwargs, Scenario::default)
}

/// A scenario argument: a `Scenario`, or `None` for the scenario `default` makes, with the
/// keyword overrides applied and the result validated.
pub fn scenario_arg_or(
    scenario: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
    default: impl FnOnce() -> Scenario,
) -> PyResult<Scenario> {
    let base = match scenario {
        Some(s) if !s.is_none() => s.downcast::<PyScenario>()?.get().inner.clone(),
        _ => default(),
    };
    overrides(kwargs)?.applied_to(base).map_err(sim_err)
}
