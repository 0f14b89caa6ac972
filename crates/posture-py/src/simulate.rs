//! `posture.simulate`, `simulate_many`, `simulate_ensemble`: closed-loop runs and their
//! results as numpy arrays and dicts.

use numpy::{PyArray1, PyArray2};
use posture_metrics::sdf::SdfCurve;
use posture_sim::{EnsembleStats, RunSummary, Scenario, Trajectory};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};
use serde::{Deserialize, Serialize};

use crate::convert::{columns, count, rows, to_py, Int};
use crate::errors::sim_err;
use crate::interrupt::run_interruptible;
use crate::scenario::{scenario_arg, PyScenario};
use crate::state::{from_state, to_state};

/// The serde form of a [`PyRunSummary`] (its pickle state): the scenario, the library's
/// summary and its SDF curve (which the summary's own serde form skips).
#[derive(Serialize)]
struct SummaryStateRef<'a> {
    scenario: &'a Scenario,
    summary: &'a RunSummary,
    sdf_curve: &'a Option<SdfCurve>,
}

/// [`SummaryStateRef`], read back.
#[derive(Deserialize)]
struct SummaryState {
    scenario: Scenario,
    summary: RunSummary,
    sdf_curve: Option<SdfCurve>,
}

/// The serde form of a [`PySimulationResult`]: its summary's and its trajectory's.
#[derive(Serialize)]
struct ResultStateRef<'a> {
    base: SummaryStateRef<'a>,
    trajectory: &'a Trajectory,
}

/// [`ResultStateRef`], read back.
#[derive(Deserialize)]
struct ResultState {
    base: SummaryState,
    trajectory: Trajectory,
}

impl SummaryState {
    /// The summary with its SDF curve put back, and the scenario.
    fn into_parts(self) -> (RunSummary, Scenario) {
        let mut summary = self.summary;
        summary.sdf_curve = self.sdf_curve;
        (summary, self.scenario)
    }
}

/// `(constructor, (state,))`: what `__reduce__` returns for a pickle state.
fn reduce_to<'py>(
    ctor: Bound<'py, PyAny>,
    state: &[u8],
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
    let py = ctor.py();
    let args = PyTuple::new(py, [PyBytes::new(py, state)])?;
    Ok((ctor, args))
}

/// The summary of one closed-loop run (what ``simulate_many`` returns per scenario, and the
/// base of :class:`SimulationResult`).
///
/// Attributes:
///     scenario: the :class:`Scenario` that was run.
///     steps: steps simulated.
///     fell: the nonlinear plant fell (COP outside the base of support or a joint limit
///         passed), or the linear one diverged.
///     fell_at_s: time of the fall, s (None if it did not fall).
///     fall_reason: why, in words (None if it did not fall).
///     left_small_angle_range_at_s: first time an angle left the linear model's small-angle
///         range, s (linear plant; None if never).
///     truncated: the run was stopped before its end.
///     metrics: dict with the keys of ``posture-cli simulate --json``'s ``metrics``:
///         ``ankle`` and ``hip`` (``mean_abs_deg``, ``l2_over_n_deg``, ``max_abs_deg``,
///         ``rms_deg`` in degrees, ``energy_j`` in J), ``cop`` (``rms_mm``, ``range_mm``) and
///         ``sdf`` (the two-region fit, see :func:`fit_sdf`; None when the run is too short).
///     solver: dict ``controller`` (``"lqr"``/``"nqr"``), ``newton_iterations_mean``,
///         ``fallbacks`` (steps solved by the Clarabel fallback), ``time_per_step_us``,
///         ``max_time_per_step_us`` (controller wall-clock time, microseconds).
///     sdf_lags_s, sdf_msd_mm2: the stabilogram diffusion function of the COP (lags in s,
///         mean squared displacement in mm^2), or None when the run is too short.
#[pyclass(name = "RunSummary", module = "posture", frozen, subclass)]
pub struct PyRunSummary {
    pub inner: RunSummary,
    #[pyo3(get)]
    pub(crate) scenario: Py<PyScenario>,
    #[pyo3(get)]
    metrics: PyObject,
    #[pyo3(get)]
    solver: PyObject,
    #[pyo3(get)]
    sdf_lags_s: Option<Py<PyArray1<f64>>>,
    #[pyo3(get)]
    sdf_msd_mm2: Option<Py<PyArray1<f64>>>,
}

impl PyRunSummary {
    /// The serde form of this summary.
    fn state_ref(&self) -> SummaryStateRef<'_> {
        SummaryStateRef {
            scenario: &self.scenario.get().inner,
            summary: &self.inner,
            sdf_curve: &self.inner.sdf_curve,
        }
    }

    fn new(py: Python<'_>, summary: RunSummary, scenario: Scenario) -> PyResult<Self> {
        let metrics = to_py(py, &summary.metrics)?.unbind();
        let solver = to_py(py, &summary.solver)?.unbind();
        let (lags, msd) = match &summary.sdf_curve {
            Some(c) => (
                Some(PyArray1::from_slice(py, &c.lags_s).unbind()),
                Some(PyArray1::from_slice(py, &c.msd_mm2).unbind()),
            ),
            None => (None, None),
        };
        Ok(Self {
            inner: summary,
            scenario: Py::new(py, PyScenario { inner: scenario })?,
            metrics,
            solver,
            sdf_lags_s: lags,
            sdf_msd_mm2: msd,
        })
    }
}

#[pymethods]
impl PyRunSummary {
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps
    }
    #[getter]
    fn fell(&self) -> bool {
        self.inner.fell
    }
    #[getter]
    fn fell_at_s(&self) -> Option<f64> {
        self.inner.fell_at_s
    }
    #[getter]
    fn fall_reason(&self) -> Option<String> {
        self.inner.fall_reason.clone()
    }
    #[getter]
    fn left_small_angle_range_at_s(&self) -> Option<f64> {
        self.inner.left_small_angle_range_at_s
    }
    #[getter]
    fn truncated(&self) -> bool {
        self.inner.truncated
    }
    /// Response metrics per perturbation (a list of dicts with the keys of ``posture-cli
    /// simulate --json``'s ``response``: ``perturbation``, ``peak_ankle_deg``, ``peak_hip_deg``,
    /// ``peak_cop_mm``, ``time_to_peak_*_s``, ``settling_time_s``, ``hip_ankle_ratio``, ...),
    /// or None for a run without perturbations.
    #[getter]
    fn response<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.response)
    }

    /// The run as the object ``posture-cli simulate --json`` prints: ``fell``,
    /// ``fell_at_s``, ``fall_reason``, ``left_small_angle_range_at_s``, ``truncated``,
    /// ``steps``, ``metrics``, ``solver`` and ``scenario`` (fresh dicts).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = to_py(py, &self.inner)?.downcast_into::<PyDict>()?;
        d.set_item("scenario", to_py(py, &self.scenario.get().inner)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.metrics;
        format!(
            "{}(steps={}, fell={}, ankle_rms_deg={:.4}, hip_rms_deg={:.4}, cop_rms_mm={:.4})",
            "RunSummary",
            self.inner.steps,
            self.inner.fell,
            m.ankle.rms_deg,
            m.hip.rms_deg,
            m.cop.rms_mm
        )
    }

    /// Equal when both are summaries of the same type with the same serde form (scenario,
    /// summary with its solver timings, SDF curve), compared bit for bit (so NaN metrics of
    /// two copies compare equal). A :class:`SimulationResult` is never equal to a plain
    /// :class:`RunSummary`.
    fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        if !slf.get_type().is(other.get_type()) {
            return Ok(false);
        }
        let other = other.downcast::<Self>()?;
        Ok(to_state(&slf.get().state_ref())? == to_state(&other.get().state_ref())?)
    }

    /// Pickle through the serde form: ``(RunSummary._from_state, (bytes,))``.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let state = to_state(&slf.get().state_ref())?;
        reduce_to(slf.get_type().getattr("_from_state")?, &state)
    }

    /// The summary whose pickle state is ``state`` (the bytes of :meth:`__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &[u8]) -> PyResult<Self> {
        let (summary, scenario) = from_state::<SummaryState>("RunSummary", state)?.into_parts();
        Self::new(py, summary, scenario)
    }
}

/// One closed-loop run with its whole trajectory (a :class:`RunSummary` plus arrays). Row
/// ``k`` of every array is step ``k`` at time ``t[k] = k dt``; SI units throughout.
///
/// Attributes:
///     t: time, s, shape (N,).
///     state: true state ``[theta1, theta2, theta1_dot, theta2_dot]``, rad and rad/s, (N, 4).
///     angles: ``state[:, :2]`` (leg from vertical, trunk relative to leg), rad, (N, 2).
///     rates: ``state[:, 2:]``, rad/s, (N, 2).
///     estimate: the controller's estimate of the state at which its command acts
///         (``x(k + n_a)`` predicted at step k), rad and rad/s, (N, 4).
///     measurement: the delayed, noisy measurement of ``x(k - n_s)``, rad and rad/s, (N, 4).
///     commands: commands ``[u_ankle, u_hip]`` issued at step k (acting at ``k + n_a``),
///         N m, (N, 2).
///     torques: torques acting during step k (delayed commands plus torque noise), N m,
///         (N, 2).
///     cop: centre of pressure of the simulated plant, m from the ankle, positive anterior,
///         (N,).
///     cop_linear: linearized COP ``COP* + C x + D u``, m, (N,) (equal to ``cop`` for the
///         linear plant).
///     process_noise: process noise drawn at each step (dimensionless), (N, 4).
///     sensor_noise: sensor noise drawn at each step (dimensionless), (N, 4).
///     solver_iterations: iterations of the controller's backend at each step, (N,).
///     solver_fell_back: whether the NQR fell back to Clarabel at each step, (N,) bool.
#[pyclass(name = "SimulationResult", module = "posture", frozen, extends = PyRunSummary)]
pub struct PySimulationResult {
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    #[pyo3(get)]
    state: Py<PyArray2<f64>>,
    #[pyo3(get)]
    angles: Py<PyArray2<f64>>,
    #[pyo3(get)]
    rates: Py<PyArray2<f64>>,
    #[pyo3(get)]
    estimate: Py<PyArray2<f64>>,
    #[pyo3(get)]
    measurement: Py<PyArray2<f64>>,
    #[pyo3(get)]
    commands: Py<PyArray2<f64>>,
    #[pyo3(get)]
    torques: Py<PyArray2<f64>>,
    #[pyo3(get)]
    cop: Py<PyArray1<f64>>,
    #[pyo3(get)]
    cop_linear: Py<PyArray1<f64>>,
    #[pyo3(get)]
    process_noise: Py<PyArray2<f64>>,
    #[pyo3(get)]
    sensor_noise: Py<PyArray2<f64>>,
    #[pyo3(get)]
    solver_iterations: Py<PyArray1<u64>>,
    #[pyo3(get)]
    solver_fell_back: Py<PyArray1<bool>>,
    /// The run's steps, as the closed loop recorded them (for `write_mcap` and `plot`).
    pub(crate) trajectory: Trajectory,
}

impl PySimulationResult {
    fn new(py: Python<'_>, tr: Trajectory) -> Self {
        let iterations: Vec<u64> = tr.status.iter().map(|s| s.iterations as u64).collect();
        let fell_back: Vec<bool> = tr.status.iter().map(|s| s.fell_back).collect();
        Self {
            t: PyArray1::from_slice(py, &tr.t_s).unbind(),
            state: rows(py, &tr.state).unbind(),
            angles: columns(py, &tr.state, 0, 2).unbind(),
            rates: columns(py, &tr.state, 2, 4).unbind(),
            estimate: rows(py, &tr.estimate).unbind(),
            measurement: rows(py, &tr.measurement).unbind(),
            commands: rows(py, &tr.command).unbind(),
            torques: rows(py, &tr.torque).unbind(),
            cop: PyArray1::from_slice(py, &tr.cop_m).unbind(),
            cop_linear: PyArray1::from_slice(py, &tr.cop_linear_m).unbind(),
            process_noise: rows(py, &tr.process_noise).unbind(),
            sensor_noise: rows(py, &tr.sensor_noise).unbind(),
            solver_iterations: PyArray1::from_vec(py, iterations).unbind(),
            solver_fell_back: PyArray1::from_vec(py, fell_back).unbind(),
            trajectory: tr,
        }
    }
}

#[pymethods]
impl PySimulationResult {
    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let base = slf.as_super();
        let m = &base.inner.metrics;
        format!(
            "SimulationResult(steps={}, fell={}, ankle_rms_deg={:.4}, hip_rms_deg={:.4}, cop_rms_mm={:.4})",
            base.inner.steps, base.inner.fell, m.ankle.rms_deg, m.hip.rms_deg, m.cop.rms_mm
        )
    }

    /// Equal when the other is a :class:`SimulationResult` with the same serde form (summary
    /// as :meth:`RunSummary.__eq__`, and every step of the trajectory), bit for bit.
    fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.downcast::<Self>() else {
            return Ok(false);
        };
        Ok(state_of(slf)? == state_of(other)?)
    }

    /// Pickle through the serde form: ``(SimulationResult._from_state, (bytes,))``.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let state = state_of(slf)?;
        reduce_to(slf.get_type().getattr("_from_state")?, &state)
    }

    /// The result whose pickle state is ``state`` (the bytes of :meth:`__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &[u8]) -> PyResult<Py<Self>> {
        let s = from_state::<ResultState>("SimulationResult", state)?;
        let (summary, scenario) = s.base.into_parts();
        result_object(py, summary, s.trajectory, scenario)
    }
}

/// A run as a Python `SimulationResult`.
pub(crate) fn result_object(
    py: Python<'_>,
    summary: RunSummary,
    trajectory: Trajectory,
    scenario: Scenario,
) -> PyResult<Py<PySimulationResult>> {
    let sub = PySimulationResult::new(py, trajectory);
    let base = PyRunSummary::new(py, summary, scenario)?;
    Py::new(py, PyClassInitializer::from(base).add_subclass(sub))
}

/// The pickle state of a [`PySimulationResult`].
fn state_of(r: &Bound<'_, PySimulationResult>) -> PyResult<Vec<u8>> {
    let sub = r.get();
    let base = r.as_super().get();
    to_state(&ResultStateRef {
        base: base.state_ref(),
        trajectory: &sub.trajectory,
    })
}

/// Run one closed-loop simulation and keep its trajectory.
///
/// ``simulate(scenario)`` runs a :class:`Scenario`; ``simulate(**kwargs)`` (or
/// ``simulate(scenario, **kwargs)``) first builds (or modifies) one with the keywords of
/// :class:`Scenario`. Releases the GIL while it runs, so Python threads run simulations in
/// parallel. Returns a :class:`SimulationResult`.
///
/// Raises:
///     ValueError: an invalid scenario (the message names the parameter).
///     SolverError: a controller or estimator design without solution, or an NQR solve
///         where both Newton and the Clarabel fallback failed.
#[pyfunction]
#[pyo3(signature = (scenario = None, **kwargs))]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PySimulationResult>> {
    let sc = scenario_arg(scenario, kwargs)?;
    posture_sim::limits::check_kept_steps("duration", &sc).map_err(sim_err)?;
    let (summary, traj) = run_interruptible(py, |stop| {
        let mut traj = Trajectory::default();
        posture_sim::run(&sc, &mut traj, Some(stop)).map(|s| (s, traj))
    })?
    .map_err(sim_err)?;
    result_object(py, summary, traj, sc)
}

fn summaries(
    py: Python<'_>,
    runs: Vec<RunSummary>,
    scenarios: Vec<Scenario>,
) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for (r, s) in runs.into_iter().zip(scenarios) {
        list.append(Py::new(py, PyRunSummary::new(py, r, s)?)?)?;
    }
    Ok(list)
}

/// Run several scenarios in parallel on ``threads`` worker threads (0: one per core), with
/// the GIL released. Returns one :class:`SimulationResult` per scenario (arrays, metrics and
/// status, identical to ``simulate`` of that scenario), in input order.
///
/// Raises:
///     ValueError: an invalid scenario or a negative ``threads``.
///     SolverError: as :func:`simulate`.
#[pyfunction]
#[pyo3(signature = (scenarios, threads = Int::Small(0)), text_signature = "(scenarios, threads=0)")]
pub fn simulate_many<'py>(
    py: Python<'py>,
    scenarios: Vec<PyRef<'py, PyScenario>>,
    threads: Int,
) -> PyResult<Bound<'py, PyList>> {
    let threads = count("threads", threads, "an integer >= 0 (0: one per core)")?;
    let threads = posture_sim::limits::check_threads("threads", threads as u64).map_err(sim_err)?;
    let scs: Vec<Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    drop(scenarios);
    for sc in &scs {
        posture_sim::limits::check_kept_steps("duration", sc).map_err(sim_err)?;
    }
    let runs = run_interruptible(py, |stop| {
        posture_sim::simulate_many_until(&scs, threads, &|| {}, Some(stop))
    })?
    .map_err(sim_err)?;
    let list = PyList::empty(py);
    for ((summary, traj), sc) in runs.into_iter().zip(scs) {
        list.append(result_object(py, summary, traj, sc)?)?;
    }
    Ok(list)
}

/// Run ``scenario`` with the seeds ``scenario.seed, scenario.seed + 1, ..,
/// scenario.seed + n - 1`` in parallel on ``threads`` worker threads (0: one per core), with
/// the GIL released (as ``posture-cli simulate --seeds n``). Returns the :class:`RunSummary`
/// of each seed, in seed order.
///
/// Raises:
///     ValueError: an invalid scenario, ``n < 1`` or a negative ``threads``.
///     SolverError: as :func:`simulate`.
#[pyfunction]
#[pyo3(signature = (scenario, n, threads = Int::Small(0)), text_signature = "(scenario, n, threads=0)")]
pub fn simulate_ensemble<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    n: Int,
    threads: Int,
) -> PyResult<Bound<'py, PyList>> {
    let threads = count("threads", threads, "an integer >= 0 (0: one per core)")?;
    let threads = posture_sim::limits::check_threads("threads", threads as u64).map_err(sim_err)?;
    let n = count(
        "n",
        n,
        &format!("an integer in [1, {}]", posture_sim::limits::MAX_SEEDS),
    )?;
    let n = posture_sim::limits::check_seeds("n", n as u64).map_err(sim_err)?;
    let sc = scenario.inner.clone();
    drop(scenario);
    let runs = run_interruptible(py, |stop| {
        posture_sim::run_ensemble_until(&sc, n, threads, &|| {}, Some(stop))
    })?
    .map_err(sim_err)?;
    let scs = (0..n as u64)
        .map(|i| Scenario {
            seed: sc.seed.wrapping_add(i),
            ..sc.clone()
        })
        .collect();
    summaries(py, runs, scs)
}

/// Mean and sample standard deviation of every metric over runs (as ``posture-cli simulate
/// --seeds``): dict ``runs``, ``fell`` (how many fell), ``fell_at_s``, ``sdf_runs`` (runs with
/// an SDF fit), ``mean`` and ``std`` (dicts with the keys of :attr:`RunSummary.metrics`; ``sdf``
/// holds the fit's four scalars, over the runs that have a fit, or None).
#[pyfunction]
pub fn ensemble_stats<'py>(
    py: Python<'py>,
    runs: Vec<PyRef<'py, PyRunSummary>>,
) -> PyResult<Bound<'py, PyAny>> {
    let rs: Vec<RunSummary> = runs.iter().map(|r| r.inner.clone()).collect();
    to_py(py, &EnsembleStats::of(&rs))
}
