//! `hsl._hsl.VecSim` over `hsl_sim::SimBatch`: N simulations (of one shared model, or of models of one
//! layout, e.g. randomised masses: `VecSim.from_sims`), stepped across threads with the GIL released,
//! batched numpy goals in and readings out.
//!
//! Every per-joint axis is in Dynamixel ID order, like `Sim`'s arrays. Every array returned is a new
//! numpy array (a copy). Input arrays of another float or integer dtype are converted to float64;
//! a wrong shape, a non-numeric dtype or a bad index is an `hsl.ArgumentError` naming the argument.

use hsl_sim::batch::{FSR_PER_FOOT, IMU_WIDTH, POSE_WIDTH, env_seed};
use hsl_sim::{SimBatch, SimError};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors;
use crate::sim::{Origin, PySim, Scene, seed_arg, ticks_unit};

/// N independent simulations of the built-in robot in one process.
#[pyclass(module = "hsl", name = "VecSim")]
pub struct PyVecSim {
    batch: SimBatch,
    /// Model joint index of each array column: the joints sorted by Dynamixel ID.
    order: Vec<usize>,
    /// How each env's model was made (for `sim(i)` and pickling).
    origins: Vec<Origin>,
    /// Each env's seed of its last reset.
    seeds: Vec<u64>,
    /// Scratch buffers (model order), reused by every call.
    buf: Vec<f64>,
    buf_ticks: Vec<u16>,
    buf_goal_ticks: Vec<i64>,
}

/// `obj` as a float64 array of shape `shape` (C order, copied when converted): an `ArgumentError`
/// naming `what` for another shape or a dtype that is not a real number.
fn f64_array_arg<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &[usize],
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.getattr("asarray")?.call1((obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(errors::arg_err(format!(
            "{what}: expected an array of real numbers of shape {shape:?}, got dtype {dtype}"
        )));
    }
    let arr = np
        .getattr("ascontiguousarray")?
        .call1((arr, np.getattr("float64")?))?;
    let a: PyReadonlyArrayDyn<'py, f64> = arr.extract()?;
    if a.shape() != shape {
        return Err(errors::arg_err(format!(
            "{what}: expected shape {shape:?}, got {:?}",
            a.shape()
        )));
    }
    Ok(a)
}

/// Env indices from `None` (all), an int or a 1-D integer array-like, each checked against `n`.
fn indices_arg(obj: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<usize>> {
    let Some(obj) = obj else {
        return Ok((0..n).collect());
    };
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.getattr("asarray")?.call1((obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u") || ndim > 1 {
        return Err(errors::arg_err(format!(
            "indices: expected an int or a 1-D array of ints 0..{n}, got {}",
            obj.repr()?
        )));
    }
    let v: Vec<i64> = np
        .getattr("atleast_1d")?
        .call1((arr,))?
        .call_method1("astype", ("int64",))?
        .call_method0("tolist")?
        .extract()?;
    let mut out = Vec::with_capacity(v.len());
    for (k, &i) in v.iter().enumerate() {
        if i < 0 || i as usize >= n {
            return Err(errors::arg_err(format!(
                "indices[{k}] = {i}: expected an env index 0..{n}"
            )));
        }
        if out.contains(&(i as usize)) {
            return Err(errors::arg_err(format!(
                "indices[{k}] = {i}: env {i} is listed twice"
            )));
        }
        out.push(i as usize);
    }
    Ok(out)
}

/// An env index argument `i` (`what`) checked against `n`.
fn env_arg(i: i64, n: usize, what: &str) -> PyResult<usize> {
    if i < 0 || i as usize >= n {
        return Err(errors::arg_err(format!(
            "{what} = {i}: expected an env index 0..{n}"
        )));
    }
    Ok(i as usize)
}

/// Sets `batch`'s thread count from the optional `threads` argument (an int >= 1; else an `ArgumentError`).
fn set_threads_arg(
    py: Python<'_>,
    batch: &mut SimBatch,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    if let Some(t) = threads {
        let t = errors::u64_arg(t, "threads")?;
        if t == 0 {
            return Err(errors::arg_err("threads = 0: expected at least 1"));
        }
        batch
            .set_threads(t as usize)
            .map_err(|e| errors::sim_err(py, &e))?;
    }
    Ok(())
}

fn shaped<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
}

impl PyVecSim {
    fn nj(&self) -> usize {
        self.order.len()
    }

    /// A model-order batch read `read` as an (n, num_joints) array in ID order.
    fn joints<'py>(
        &mut self,
        py: Python<'py>,
        read: fn(&SimBatch, &mut [f64]) -> Result<(), SimError>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (n, nj) = (self.batch.len(), self.nj());
        read(&self.batch, &mut self.buf).map_err(|e| errors::sim_err(py, &e))?;
        let mut out = Vec::with_capacity(n * nj);
        for row in self.buf.chunks_exact(nj) {
            out.extend(self.order.iter().map(|&i| row[i]));
        }
        shaped(py, out, &[n, nj])
    }

    /// A batch read of `width` values per env as an (n, width) array.
    /// (n, 3) of one ball quantity, env by env; `NoBallError` without a ball.
    fn ball_rows<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&hsl_sim::BallState) -> [f64; 3],
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut v = Vec::with_capacity(3 * self.batch.len());
        for s in self.batch.sims() {
            let b = s.ball_state().map_err(|e| errors::sim_err(py, &e))?;
            v.extend_from_slice(&f(&b));
        }
        shaped(py, v, &[self.batch.len(), 3])
    }

    fn rows(
        &self,
        py: Python<'_>,
        width: usize,
        read: fn(&SimBatch, &mut [f64]) -> Result<(), SimError>,
    ) -> PyResult<Vec<f64>> {
        let mut out = vec![0.0; self.batch.len() * width];
        read(&self.batch, &mut out).map_err(|e| errors::sim_err(py, &e))?;
        Ok(out)
    }

    /// An error for a robot without an IMU, naming the reading.
    fn need_imu(&self, py: Python<'_>, what: &str) -> PyResult<()> {
        if self.batch.model().imu.is_none() {
            return Err(errors::err(
                py,
                errors::Exc::MissingSensor,
                format!("{what}: this robot has no IMU (its configuration defines no CM730 frame)"),
            ));
        }
        Ok(())
    }

    fn from_batch(batch: SimBatch, origins: Vec<Origin>) -> PyVecSim {
        let m = batch.model().clone();
        let mut order: Vec<usize> = (0..m.num_joints()).collect();
        order.sort_by_key(|&i| m.joint_params[i].id);
        let n = batch.len();
        let nj = order.len();
        let seeds = batch.sims().iter().map(|s| s.seed()).collect();
        PyVecSim {
            batch,
            order,
            origins,
            seeds,
            buf: vec![0.0; n * nj],
            buf_ticks: vec![0; n * nj],
            buf_goal_ticks: vec![0; n * nj],
        }
    }
}

#[pymethods]
impl PyVecSim {
    /// `n` simulations of the built-in robot, env `i` seeded `seed + i`, stepped on `threads` OS
    /// threads (default: every core). `dt`, `noise`, `fixed_base`, the scene and `velocity_products` as
    /// in `Sim()`; all envs share one model. The results do not depend on `threads`.
    #[new]
    #[pyo3(signature = (n, seed=None, threads=None, dt=None, noise=true, fixed_base=false, field=false, goals=false, ball=None, ball_size=1, velocity_products="semi-implicit"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
        noise: bool,
        fixed_base: bool,
        field: bool,
        goals: bool,
        ball: Option<Vec<f64>>,
        ball_size: u8,
        velocity_products: &str,
    ) -> PyResult<Self> {
        let n = errors::u64_arg(n, "n")?;
        if n == 0 {
            return Err(errors::arg_err("n = 0: a VecSim has at least one env"));
        }
        let seed = seed_arg(seed)?;
        let origin = Origin {
            urdf: None,
            dt,
            noise,
            fixed_base,
            scene: Scene::new(py, field, goals, ball, ball_size)?,
            velocity_products: crate::sim::velocity_products_arg(velocity_products)?,
        };
        let model = origin.model(py)?;
        let mut batch = py
            .detach(|| SimBatch::new(model, n as usize, seed))
            .map_err(|e| errors::sim_err(py, &e))?;
        set_threads_arg(py, &mut batch, threads)?;
        let origins = vec![origin; n as usize];
        Ok(PyVecSim::from_batch(batch, origins))
    }

    /// A VecSim of copies of `sims` (their full states), env `i` a copy of `sims[i]`. Their models
    /// may differ (e.g. randomised masses or friction, `Sim.from_urdf` of different files) but not
    /// in their joints, feet, IMU, ball or time step (a `StateMismatchError` naming the env and the
    /// difference). `threads` as in the constructor.
    #[staticmethod]
    #[pyo3(signature = (sims, threads=None))]
    fn from_sims(
        py: Python<'_>,
        sims: Vec<PyRef<'_, PySim>>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if sims.is_empty() {
            return Err(errors::arg_err(
                "sims: an empty list (a VecSim has at least one env)",
            ));
        }
        let origins = sims.iter().map(|s| s.origin.clone()).collect();
        let inner = sims.iter().map(|s| s.sim.clone()).collect();
        let mut batch = SimBatch::from_sims(inner).map_err(|e| errors::sim_err(py, &e))?;
        set_threads_arg(py, &mut batch, threads)?;
        Ok(PyVecSim::from_batch(batch, origins))
    }

    /// Replaces env `i` by a copy of `sim` (its full state and seed): e.g. a new episode's robot with
    /// other masses. `sim` must have the envs' layout (as in `from_sims`; a `StateMismatchError`
    /// otherwise); nothing changes on an error.
    fn set_sim(&mut self, py: Python<'_>, i: i64, sim: PyRef<'_, PySim>) -> PyResult<()> {
        let i = env_arg(i, self.batch.len(), "i")?;
        self.batch
            .replace(i, sim.sim.clone())
            .map_err(|e| errors::sim_err(py, &e))?;
        self.origins[i] = sim.origin.clone();
        self.seeds[i] = sim.sim.seed();
        Ok(())
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.len()
    }

    fn __len__(&self) -> usize {
        self.batch.len()
    }

    /// Number of joints per env.
    #[getter]
    fn num_joints(&self) -> usize {
        self.nj()
    }

    /// Timestep [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.batch.model().options.dt
    }

    /// OS threads that `step` uses (settable, >= 1; the results do not depend on it).
    #[getter]
    fn get_threads(&self) -> usize {
        self.batch.threads()
    }

    #[setter]
    fn set_threads(&mut self, threads: &Bound<'_, PyAny>) -> PyResult<()> {
        let t = errors::u64_arg(threads, "threads")?;
        if t == 0 {
            return Err(errors::arg_err("threads = 0: expected at least 1"));
        }
        self.batch
            .set_threads(t as usize)
            .map_err(|e| errors::sim_err(threads.py(), &e))
    }

    /// (n,) seed of each env's last reset (copy).
    #[getter]
    fn seeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        PyArray1::from_vec(py, self.seeds.clone()).into_any()
    }

    /// Joint names in ID order (the columns of every per-joint array).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        let m = self.batch.model();
        self.order
            .iter()
            .map(|&i| m.description.joints[i].name.clone())
            .collect()
    }

    /// Dynamixel IDs, ascending.
    #[getter]
    fn joint_ids(&self) -> Vec<u32> {
        let m = self.batch.model();
        self.order
            .iter()
            .map(|&i| u32::from(m.joint_params[i].id))
            .collect()
    }

    /// Names of the feet (the second axis of `fsr()`).
    #[getter]
    fn foot_names(&self) -> Vec<String> {
        self.batch
            .model()
            .feet
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// Advances every env `n` steps of `dt` (default 1) across threads, with the GIL released; `n` may
    /// be an (n_envs,) integer array, a count per env (0: untouched). Interruptible like `Sim.step`:
    /// about every 10 ms it returns to Python for its signal handlers (Ctrl-C raises
    /// `KeyboardInterrupt`; the steps done are kept). An env that diverges raises the error of that env
    /// (e.g. `DivergedError`, its `env` attribute the index, the message "env i: ...") after every other
    /// env has completed its steps.
    #[pyo3(signature = (n=None))]
    fn step(&mut self, py: Python<'_>, n: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        const SLICE: f64 = 0.010;
        let envs = self.batch.len();
        let mut left: Vec<usize> = match n {
            None => vec![1; envs],
            Some(n) if n.is_instance_of::<pyo3::types::PyInt>() => {
                vec![errors::u64_arg(n, "n")? as usize; envs]
            }
            Some(n) => {
                let a = f64_array_arg(n, "n", &[envs])?;
                let mut v = Vec::with_capacity(envs);
                for (k, &x) in a.as_slice()?.iter().enumerate() {
                    if !(x >= 0.0 && x.fract() == 0.0 && x < 1e15) {
                        return Err(errors::arg_err(format!(
                            "n[{k}] = {x}: expected a step count, an integer >= 0"
                        )));
                    }
                    v.push(x as usize);
                }
                v
            }
        };
        // Steps per call into the batch: one at first, then as many as fit in a slice. An env that fails
        // takes no more steps; the others complete theirs, then the error of the lowest failing env is raised.
        let mut chunk: usize = 1;
        let mut this = vec![0; envs];
        let mut failed: Option<(usize, SimError)> = None;
        while left.iter().any(|&k| k > 0) {
            let batch = &mut self.batch;
            py.detach(|| {
                let t0 = std::time::Instant::now();
                let mut done = 0;
                while left.iter().any(|&k| k > 0) {
                    for (t, l) in this.iter_mut().zip(left.iter_mut()) {
                        *t = chunk.min(*l);
                        *l -= *t;
                    }
                    if let Err(e) = batch.step_each(&this) {
                        let index = match &e {
                            SimError::InEnv { index, .. } => *index,
                            _ => 0,
                        };
                        left[index] = 0;
                        if failed.as_ref().is_none_or(|(i, _)| index < *i) {
                            failed = Some((index, e));
                        }
                    }
                    done += chunk;
                    let el = t0.elapsed().as_secs_f64();
                    if el >= SLICE {
                        break;
                    }
                    let per = el / done as f64;
                    chunk = ((SLICE - el) / per.max(1e-9)).clamp(1.0, 1e6) as usize;
                }
            });
            if left.iter().any(|&k| k > 0) {
                py.check_signals()?;
            }
        }
        match failed {
            Some((_, e)) => Err(errors::sim_err(py, &e)),
            None => Ok(()),
        }
    }

    /// Sets every env's goals from an (n, num_joints) array, ID order: `unit="rad"` [rad] or `"ticks"`
    /// (integers 0..4095). Atomic: a bad entry in any env (NaN, out of range) raises the error of that
    /// env (`GoalNotFiniteError`, ... with `env` set) and changes no goal of any env.
    #[pyo3(signature = (values, unit="rad"))]
    fn set_goals(&mut self, py: Python<'_>, values: &Bound<'_, PyAny>, unit: &str) -> PyResult<()> {
        let ticks = ticks_unit(unit)?;
        let (n, nj) = (self.batch.len(), self.nj());
        let a = f64_array_arg(values, "values", &[n, nj])?;
        let v = a.as_slice()?;
        let r = if ticks {
            for (k, &x) in v.iter().enumerate() {
                if x.fract() != 0.0 || !x.is_finite() {
                    return Err(errors::arg_err(format!(
                        "values[{}, {}]: goal {x} ticks: expected an integer 0..=4095",
                        k / nj,
                        k % nj
                    )));
                }
                self.buf_goal_ticks[(k / nj) * nj + self.order[k % nj]] = x as i64;
            }
            self.batch.set_goals_ticks(&self.buf_goal_ticks)
        } else {
            for (k, &x) in v.iter().enumerate() {
                self.buf[(k / nj) * nj + self.order[k % nj]] = x;
            }
            self.batch.set_goals_rad(&self.buf)
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }

    /// Resets envs to the initial state. `indices`: None (every env), an int or a sequence of distinct
    /// env indices. `seeds`: None (each env keeps the seed of its last reset), an int `s` (env `i` gets
    /// `s + i`, as in the constructor) or one seed per index.
    #[pyo3(signature = (indices=None, seeds=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        indices: Option<&Bound<'_, PyAny>>,
        seeds: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.batch.len();
        let idx = indices_arg(indices, n)?;
        let new_seeds: Vec<u64> = match seeds {
            None => idx.iter().map(|&i| self.seeds[i]).collect(),
            Some(s) if s.is_instance_of::<pyo3::types::PyInt>() => {
                let s = errors::u64_arg(s, "seeds")?;
                idx.iter().map(|&i| env_seed(s, i)).collect()
            }
            Some(s) => {
                let list: Vec<Bound<'_, PyAny>> = s
                    .try_iter()
                    .map_err(|_| {
                        errors::arg_err("seeds: expected None, an int or one int per index")
                    })?
                    .collect::<PyResult<_>>()?;
                if list.len() != idx.len() {
                    return Err(errors::arg_err(format!(
                        "seeds: {} seeds given for {} indices",
                        list.len(),
                        idx.len()
                    )));
                }
                list.iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let s = if s.hasattr("item")? {
                            s.call_method0("item")?
                        } else {
                            s.clone()
                        };
                        errors::u64_arg(&s, &format!("seeds[{k}]"))
                    })
                    .collect::<PyResult<_>>()?
            }
        };
        let batch = &mut self.batch;
        py.detach(|| -> Result<(), SimError> {
            for (&i, &s) in idx.iter().zip(&new_seeds) {
                batch.reset(i, s)?;
            }
            Ok(())
        })
        .map_err(|e| errors::sim_err(py, &e))?;
        for (&i, &s) in idx.iter().zip(&new_seeds) {
            self.seeds[i] = s;
        }
        Ok(())
    }

    /// (n, num_joints) joint angles [rad] (copy).
    fn joint_positions<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.joints(py, SimBatch::read_joint_positions)
    }

    /// (n, num_joints) joint velocities [rad/s] (copy).
    fn joint_velocities<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.joints(py, SimBatch::read_joint_velocities)
    }

    /// (n, num_joints) joint torques the servos applied over the last step [N m] (copy; `Sim.effort`).
    fn efforts<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.joints(py, SimBatch::read_joint_efforts)
    }

    /// (n, num_joints) what the encoders read [rad]: the present-position registers as angles
    /// (`Sim.encoder_q`; the true angle of a joint without servo) (copy).
    fn encoder_q<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.joints(py, SimBatch::read_encoder_rad)
    }

    /// (n, 6) CM730 raw counts (10 bit, 512 = 0, board channel order): accelerometer (3) then gyro
    /// (3), as `Sim.imu_accel_raw` and `Sim.imu_gyro_raw` (int32 copy; `MissingSensorError` without
    /// an IMU).
    fn imu_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.need_imu(py, "imu_raw")?;
        let mut v = vec![0i32; self.batch.len() * IMU_WIDTH];
        self.batch
            .read_imu_raw(&mut v)
            .map_err(|e| errors::sim_err(py, &e))?;
        shaped(py, v, &[self.batch.len(), IMU_WIDTH])
    }

    /// (n, num_joints) encoder readings, the present-position registers [ticks] (int32 copy).
    fn encoder_ticks<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (n, nj) = (self.batch.len(), self.nj());
        self.batch
            .read_encoder_ticks(&mut self.buf_ticks)
            .map_err(|e| errors::sim_err(py, &e))?;
        let mut out = Vec::with_capacity(n * nj);
        for row in self.buf_ticks.chunks_exact(nj) {
            out.extend(self.order.iter().map(|&i| i32::from(row[i])));
        }
        shaped(py, out, &[n, nj])
    }

    /// (n, 6) CM730 readings with the configured noise and bias: specific force [m/s^2] (3) then angular
    /// velocity [rad/s] (3), imu frame (copy; `MissingSensorError` without an IMU).
    fn imu<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.need_imu(py, "imu")?;
        let v = self.rows(py, IMU_WIDTH, SimBatch::read_imu)?;
        shaped(py, v, &[self.batch.len(), IMU_WIDTH])
    }

    /// (n, feet, 4) FSR forces [N], feet in `foot_names` order, columns fsr1..fsr4 (copy).
    fn fsr<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let feet = self.batch.model().feet.len();
        let v = self.rows(py, feet * FSR_PER_FOOT, SimBatch::read_fsr)?;
        shaped(py, v, &[self.batch.len(), feet, FSR_PER_FOOT])
    }

    /// (n, 7) chest (root body) pose in the world: x, y, z [m], quaternion x, y, z, w (copy).
    fn base_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.rows(py, POSE_WIDTH, SimBatch::read_base_poses)?;
        shaped(py, v, &[self.batch.len(), POSE_WIDTH])
    }

    /// (n,) simulated time of each env since its last reset [s] (copy).
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.rows(py, 1, SimBatch::read_times)?;
        shaped(py, v, &[self.batch.len()])
    }

    /// Whether the envs have a ball (`ball=(x, y)` at construction).
    #[getter]
    fn has_ball(&self) -> bool {
        self.batch.model().options.scene.ball.is_some()
    }

    /// (n, 3) the balls' centres [m], world (= field) frame (copy; `NoBallError` without a ball).
    fn ball_position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.ball_rows(py, |b| b.position.to_array())
    }

    /// (n, 3) the balls' velocities [m/s], world frame (copy; `NoBallError` without a ball).
    fn ball_velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.ball_rows(py, |b| b.velocity.to_array())
    }

    /// Puts env `i`'s ball at `position` [m], (x, y) resting on the ground or (x, y, z), with `velocity`
    /// [m/s] and `angular_velocity` [rad/s], as `Sim.set_ball` (the error names the env); nothing changes on
    /// an error.
    #[pyo3(signature = (i, position, velocity=vec![0.0; 3], angular_velocity=vec![0.0; 3]))]
    fn set_ball(
        &mut self,
        py: Python<'_>,
        i: i64,
        position: Vec<f64>,
        velocity: Vec<f64>,
        angular_velocity: Vec<f64>,
    ) -> PyResult<()> {
        let i = env_arg(i, self.batch.len(), "i")?;
        let state = crate::sim::ball_state_arg(
            py,
            self.batch.model(),
            position,
            velocity,
            angular_velocity,
        )?;
        let sim = self.batch.sim_mut(i).map_err(|e| errors::sim_err(py, &e))?;
        sim.set_ball_state(&state)
            .map_err(|e| errors::sim_err(py, &e.in_env(i)))
    }

    /// A copy of env `i` as a `Sim` (its full state; picklable, steps on independently of this VecSim).
    fn sim(&self, i: i64) -> PyResult<PySim> {
        let i = env_arg(i, self.batch.len(), "i")?;
        Ok(PySim::wrap(
            self.batch.sims()[i].clone(),
            self.origins[i].clone(),
        ))
    }

    /// The full state of env `i` as bytes (`Sim.state()`).
    fn state<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyBytes>> {
        let i = env_arg(i, self.batch.len(), "i")?;
        Ok(PyBytes::new(py, &self.batch.sims()[i].state().to_bytes()))
    }

    /// Restores env `i` from bytes of `Sim.state()` / `VecSim.state()` of the same model (a
    /// `StateMismatchError` otherwise; nothing changes).
    fn set_state(&mut self, py: Python<'_>, i: i64, state: &[u8]) -> PyResult<()> {
        let i = env_arg(i, self.batch.len(), "i")?;
        let s = hsl_sim::SimState::from_bytes(state).map_err(|e| errors::sim_err(py, &e))?;
        let sim = self.batch.sim_mut(i).map_err(|e| errors::sim_err(py, &e))?;
        sim.set_state(&s)
            .map_err(|e| errors::sim_err(py, &e.in_env(i)))?;
        self.seeds[i] = sim.seed();
        Ok(())
    }

    /// Pickling: every env as a pickled `Sim` (how its model was made and its state bytes) and the
    /// thread count; the unpickled VecSim continues bit for bit.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let f = py.import("hsl._hsl")?.getattr("_vecsim_from_pickle")?;
        let sims = self
            .batch
            .sims()
            .iter()
            .zip(&self.origins)
            .map(|(s, o)| Py::new(py, PySim::wrap(s.clone(), o.clone())))
            .collect::<PyResult<Vec<_>>>()?;
        let args = (sims, self.batch.threads()).into_pyobject(py)?;
        Ok((f, args))
    }
}

/// Unpickles a `VecSim` (its `__reduce__`): `VecSim.from_sims(sims, threads)`.
#[pyfunction]
pub fn _vecsim_from_pickle(
    py: Python<'_>,
    sims: Vec<PyRef<'_, PySim>>,
    threads: usize,
) -> PyResult<PyVecSim> {
    let t = threads.max(1).into_pyobject(py)?;
    PyVecSim::from_sims(py, sims, Some(t.as_any()))
}
