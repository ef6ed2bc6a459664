//! `flexbody.Simulation`: the runtime's `Simulation` facade (flexbody_runtime::simulation)
//! from Python. Stepping runs with the GIL released; `run` steps in chunks so that a progress
//! callback and Ctrl-C are served between chunks without changing a single step.

use std::path::PathBuf;

use flexbody_runtime::simulation::{Simulation as Core, SimulationError as CoreError, Snapshot};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::body::{array, read_only};
use crate::errors::{self, InputError, SceneError, StateError};
use crate::scene::Scene;

/// Calls of the progress callback per `run` (at most): the run is cut into this many chunks.
const PROGRESS_CALLS: usize = 100;

/// A scene being simulated: step it, run it, read its outputs, set its inputs between steps.
///
/// `Simulation(scene)` builds the system of a `Scene` (body files read, markers and joints
/// checked) and starts at t = 0 with consistent accelerations and the first output row
/// recorded. It steps through the same code as `simulate`, so its outputs equal the command's
/// results file bit for bit.
#[pyclass(module = "flexbody", name = "Simulation")]
pub struct Simulation {
    core: Core,
}

/// A saved point of a simulation (`Simulation.save()`), for `Simulation.restore`.
#[pyclass(module = "flexbody", frozen, name = "Snapshot")]
pub struct PySnapshot {
    snapshot: Snapshot,
}

#[pymethods]
impl PySnapshot {
    /// Time of the saved state [s].
    #[getter]
    fn time(&self) -> f64 {
        self.snapshot.time()
    }
}

/// A facade error as the Python exception of its kind.
fn error(e: CoreError) -> PyErr {
    match e {
        CoreError::Scene(s) => SceneError::new_err(s.to_string()),
        CoreError::Failed { .. } => StateError::new_err(e.to_string()),
        CoreError::Runtime(r) => errors::step(r),
        CoreError::Results(r) => crate::errors::Error::new_err(r.to_string()),
        other => InputError::new_err(other.to_string()),
    }
}

#[pymethods]
impl Simulation {
    /// Build the system of `scene` and start at t = 0.
    ///
    /// Raises flexbody.SceneError when the scene does not fit its body files (with
    /// `file:line:col`), flexbody.BodyFileError for an unreadable body file.
    #[new]
    fn new(py: Python<'_>, scene: &Scene) -> PyResult<Simulation> {
        let name = scene.scene.path().display().to_string();
        let s = &scene.scene;
        let built = py
            .detach(|| flexbody_runtime::scene::build(s))
            .map_err(errors::build)?;
        let core = py
            .detach(|| Core::from_built(built, &name))
            .map_err(error)?;
        Ok(Simulation { core })
    }

    /// Time of the present state [s].
    #[getter]
    fn time(&self) -> f64 {
        self.core.time()
    }

    /// Step size h [s].
    #[getter]
    fn step_size(&self) -> f64 {
        self.core.step_size()
    }

    /// The scene's end time [s] (stepping past it is allowed).
    #[getter]
    fn end_time(&self) -> f64 {
        self.core.end_time()
    }

    /// Steps taken since t = 0.
    #[getter]
    fn steps_taken(&self) -> usize {
        self.core.steps_taken()
    }

    /// One step of h (the GIL is released while stepping). Raises flexbody.SimulationError
    /// when the step fails (then flexbody.StateError for every further step until `restore`
    /// or `set_state`).
    fn step(&mut self, py: Python<'_>) -> PyResult<()> {
        let core = &mut self.core;
        py.detach(|| core.step()).map_err(error)
    }

    /// Step until the time `until` [s] (default: the scene's end time), as `simulate` does.
    /// `progress(t)` is called about 100 times per call, between chunks of steps; Ctrl-C
    /// (KeyboardInterrupt) and an exception raised by `progress` stop the run between chunks,
    /// with the state at the end of the last chunk.
    #[pyo3(signature = (until = None, progress = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        until: Option<f64>,
        progress: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let end = until.unwrap_or_else(|| self.core.end_time());
        let h = self.core.step_size();
        if !end.is_finite() || end < self.core.time() - 1e-9 * h {
            // the facade's message for a time it cannot reach
            let core = &mut self.core;
            return py
                .detach(|| core.run_until(end, &mut |_| {}))
                .map_err(error);
        }
        let first = self.core.steps_taken();
        let last = (end / h - 1e-9).ceil().max(0.0) as usize;
        let chunk = (last.saturating_sub(first) / PROGRESS_CALLS).max(1);
        let mut k = first;
        while k < last {
            k = (k + chunk).min(last);
            // the grid time of step k, which run_until rounds back to k
            let t = if k == last { end } else { k as f64 * h };
            let core = &mut self.core;
            py.detach(|| core.run_until(t, &mut |_| {}))
                .map_err(error)?;
            if let Some(cb) = &progress {
                cb.call1((self.core.time(),))?;
            }
            py.check_signals()?;
        }
        Ok(())
    }

    /// Output names, in scene order.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.core
            .output_names()
            .into_iter()
            .map(str::to_string)
            .collect()
    }

    /// The recorded times [s], one per output row (a copy).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.core.times())
    }

    /// The recorded rows of output `name` as a (rows, columns) float64 array (a copy: the
    /// simulation goes on recording). Raises flexbody.InputError for an unknown name.
    fn output(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        let t = self.core.output(name).map_err(error)?;
        let (rows, cols) = (t.rows(), t.columns.len());
        array(py, t.values, &[rows, cols])
    }

    /// The last recorded row of output `name` as a (columns,) float64 array: cheap to call
    /// after every step, unlike `output(name)[-1]`, which copies the whole history.
    /// Raises flexbody.InputError for an unknown name.
    fn latest<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let row = self.core.latest_row(name).map_err(error)?;
        Ok(PyArray1::from_slice(py, row))
    }

    /// Column names of output `name` (e.g. ["x", "y", "z"]).
    fn columns(&self, name: &str) -> PyResult<Vec<String>> {
        Ok(self.core.output(name).map_err(error)?.columns)
    }

    /// Unit of the columns of output `name`.
    fn unit(&self, name: &str) -> PyResult<String> {
        Ok(self.core.output(name).map_err(error)?.unit)
    }

    /// Every output as {name: (rows, columns) array}, plus "time".
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("time", self.times(py))?;
        for t in self.core.outputs() {
            let (rows, cols) = (t.rows(), t.columns.len());
            d.set_item(&t.name, array(py, t.values, &[rows, cols])?)?;
        }
        Ok(d)
    }

    /// The present state as {"time": s, "q", "v", "a", "lambda"} arrays (copies).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.core.state();
        let d = PyDict::new(py);
        d.set_item("time", s.time)?;
        for (k, v) in [("q", &s.q), ("v", &s.v), ("a", &s.a), ("lambda", &s.lambda)] {
            let a = PyArray1::from_slice(py, v.as_slice());
            read_only(a.as_any())?;
            d.set_item(k, a)?;
        }
        Ok(d)
    }

    /// Restart from coordinates `q` and velocities `v` at the present time (consistent
    /// accelerations; the integrator starts afresh). Clears a failure.
    fn set_state(
        &mut self,
        py: Python<'_>,
        q: PyReadonlyArray1<'_, f64>,
        v: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<()> {
        let (q, v) = (q.as_slice()?.to_vec(), v.as_slice()?.to_vec());
        let core = &mut self.core;
        py.detach(|| core.set_state(&q, &v)).map_err(error)
    }

    /// A snapshot of the whole simulation now (state, integrator history, recorded rows, input
    /// values), for `restore`.
    fn save(&mut self) -> PyResult<PySnapshot> {
        let snapshot = self.core.save().map_err(error)?;
        Ok(PySnapshot { snapshot })
    }

    /// Go back to `snapshot` (saved from this simulation); the next step is then the one
    /// taken after the save, bit for bit.
    fn restore(&mut self, snapshot: &PySnapshot) -> PyResult<()> {
        self.core.restore(&snapshot.snapshot).map_err(error)
    }

    /// Names of the settable inputs: point-load components `<load>.fx` … `<load>.tz` (N, N·m)
    /// and drive set-points `<joint>.position` / `.velocity` / `.acceleration`.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.core.inputs().iter().map(|i| i.name.clone()).collect()
    }

    /// Set input `name` to `value` from the next step on (held over each step).
    /// Raises flexbody.InputError for an unknown name or a value that is not finite.
    fn set_input(&mut self, name: &str, value: f64) -> PyResult<()> {
        self.core.set_input(name, value).map_err(error)
    }

    /// The present value of input `name`.
    fn input(&mut self, name: &str) -> PyResult<f64> {
        self.core.input(name).map_err(error)
    }

    /// Set the force [N] (and torque [N·m]) of point load `load` from the next step on, in
    /// the load's frame: the inputs `<load>.fx` … `<load>.tz`. Components not given keep their
    /// values.
    #[pyo3(signature = (load, force = None, torque = None))]
    fn set_load(
        &mut self,
        load: &str,
        force: Option<[f64; 3]>,
        torque: Option<[f64; 3]>,
    ) -> PyResult<()> {
        let names = [["fx", "fy", "fz"], ["tx", "ty", "tz"]];
        for (values, comps) in [force, torque].iter().zip(names) {
            if let Some(v) = values {
                for (x, c) in v.iter().zip(comps) {
                    self.core
                        .set_input(&format!("{load}.{c}"), *x)
                        .map_err(error)?;
                }
            }
        }
        Ok(())
    }

    /// The integrator's counters so far: steps, newton_iterations, factorizations,
    /// rejected_steps, max_constraint.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.core.stats();
        let d = PyDict::new(py);
        d.set_item("steps", s.steps)?;
        d.set_item("newton_iterations", s.newton_iterations)?;
        d.set_item("factorizations", s.factorizations)?;
        d.set_item("rejected_steps", s.rejected_steps)?;
        d.set_item("max_constraint", s.max_constraint)?;
        Ok(d)
    }

    /// Write the outputs and the run summary as `simulate`'s HDF5 results file.
    fn write_results(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let core = &self.core;
        py.detach(|| core.write_results(&path)).map_err(error)
    }

    /// Write one CSV file per output into folder `dir`, as `simulate --csv`.
    fn write_csv(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        let core = &self.core;
        py.detach(|| core.write_csv(&dir)).map_err(error)
    }

    /// The error of the failed step while the simulation is stopped by it, else None.
    #[getter]
    fn failure(&self) -> Option<String> {
        self.core.failure().map(str::to_string)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation('{}', t={} s, outputs={:?})",
            self.core.name(),
            self.core.time(),
            self.output_names()
        )
    }
}
