//! `hsl._hsl.Sim` over `hsl_sim::Sim` (the mutable data) and its shared `Arc<hsl_sim::Model>`, and
//! `hsl._hsl.Joint`, a live handle on one joint.
//!
//! Per-joint arrays are in Dynamixel ID order (`joint_ids` ascending; index = ID - 1 for the built-in
//! robot, as in hsl.kin), whatever the URDF's joint order. Every array returned is a new numpy array
//! (a copy of the state when read). `step` releases the GIL.

use std::path::PathBuf;
use std::sync::Arc;

use hsl_sim::rapier3d_f64::math::{Pose, Rotation, Vector};
use hsl_sim::record::{Recorder, RecorderOptions};
use hsl_sim::{BodyRef, JointRef, Model, SimOptions, VelocityProducts, Wrench, WrenchFrame};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use crate::errors;

/// The built-in model with default options (with and without sensor noise), shared by every `Sim()`
/// that keeps the default timestep.
static BUILTIN: PyOnceLock<Arc<Model>> = PyOnceLock::new();
static BUILTIN_EXACT: PyOnceLock<Arc<Model>> = PyOnceLock::new();

fn options(origin: &Origin) -> SimOptions {
    let d = SimOptions::default();
    SimOptions {
        dt: origin.dt.unwrap_or(d.dt),
        sensor_noise: origin.noise,
        fixed_base: origin.fixed_base,
        scene: origin.scene.options,
        velocity_products: origin.velocity_products,
        ..d
    }
}

/// The scene keywords of `Sim(...)`: `field`, `goals`, `ball` (x, y) or None, `ball_size`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scene {
    pub(crate) field: bool,
    pub(crate) goals: bool,
    pub(crate) ball: Option<[f64; 2]>,
    pub(crate) ball_size: u8,
    options: hsl_sim::SceneOptions,
}

impl Scene {
    /// The scene of the keywords; `goals` without `field` and a ball of another length than 2 are
    /// `ArgumentError`s, a ball off the ground or a bad size an `InvalidParameterError`.
    pub(crate) fn new(
        py: Python<'_>,
        field: bool,
        goals: bool,
        ball: Option<Vec<f64>>,
        ball_size: u8,
    ) -> PyResult<Scene> {
        if goals && !field {
            return Err(errors::arg_err("goals=True needs field=True"));
        }
        let ball = ball
            .map(|b| {
                <[f64; 2]>::try_from(b.as_slice()).map_err(|_| {
                    errors::arg_err(format!(
                        "ball: expected (x, y) [m] on the ground, got {} numbers",
                        b.len()
                    ))
                })
            })
            .transpose()?;
        let mut options = if field {
            hsl_sim::SceneOptions::field(goals, None)
        } else {
            hsl_sim::SceneOptions::default()
        };
        if let Some(p) = ball {
            options.ball = Some(
                hsl_sim::BallOptions::fifa_size(ball_size, p)
                    .map_err(|e| errors::sim_err(py, &e))?,
            );
        }
        options.validate().map_err(|e| errors::sim_err(py, &e))?;
        Ok(Scene {
            field,
            goals,
            ball,
            ball_size,
            options,
        })
    }

    fn is_default(&self) -> bool {
        self.options == hsl_sim::SceneOptions::default()
    }
}

/// How a Sim's model was made: what unpickling rebuilds it from.
#[derive(Clone, Debug)]
pub(crate) struct Origin {
    /// `None`: the built-in robot; else the URDF and its optional robot.toml (absolute paths).
    pub(crate) urdf: Option<(PathBuf, Option<PathBuf>)>,
    pub(crate) dt: Option<f64>,
    pub(crate) noise: bool,
    pub(crate) fixed_base: bool,
    pub(crate) scene: Scene,
    pub(crate) velocity_products: VelocityProducts,
}

/// The `velocity_products=` keyword: `"semi-implicit"` or `"explicit"`; another string is an
/// `ArgumentError` naming both.
pub(crate) fn velocity_products_arg(s: &str) -> PyResult<VelocityProducts> {
    s.parse()
        .map_err(|e: String| errors::arg_err(format!("velocity_products: {e}")))
}

impl Origin {
    /// The model, shared with every other Sim of the default built-in robot.
    pub(crate) fn model(&self, py: Python<'_>) -> PyResult<Arc<Model>> {
        let o = options(self);
        let r = match &self.urdf {
            Some((path, config)) => py.detach(|| Model::from_urdf(path, config.as_deref(), o)),
            None if self.dt.is_none()
                && !self.fixed_base
                && self.scene.is_default()
                && self.velocity_products == VelocityProducts::default() =>
            {
                let cell = if self.noise { &BUILTIN } else { &BUILTIN_EXACT };
                return cell
                    .get_or_try_init(py, || {
                        Model::builtin(o).map_err(|e| errors::sim_err(py, &e))
                    })
                    .cloned();
            }
            None => Model::builtin(o),
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }
}

/// `[x, y, z]` from a length-3 sequence; another length is a `WrongLengthError`.
fn vec3(py: Python<'_>, what: &'static str, v: Vec<f64>) -> PyResult<[f64; 3]> {
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        let e = hsl_sim::SimError::WrongLength {
            what,
            expected: 3,
            found: v.len(),
        };
        errors::sim_err(py, &e)
    })
}

/// The wrench frame named `frame`: `"world"` or `"body"`.
fn wrench_frame(frame: &str) -> PyResult<WrenchFrame> {
    match frame {
        "world" => Ok(WrenchFrame::World),
        "body" => Ok(WrenchFrame::Body),
        _ => Err(errors::arg_err(format!(
            "frame: expected 'world' or 'body', got {frame:?}"
        ))),
    }
}

/// A body named from Python: a link name (`str`) or a body index (`int`, 0 = the root).
#[derive(FromPyObject)]
pub enum BodyKey {
    /// A URDF link (a body, or a link fixed to one).
    Name(String),
    /// A body index (`body_names` order).
    Index(usize),
}

impl BodyKey {
    fn body_ref(&self) -> BodyRef<'_> {
        match self {
            BodyKey::Name(n) => BodyRef::Name(n),
            BodyKey::Index(i) => BodyRef::Index(*i),
        }
    }
}

fn f64_array(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

fn i32_array(py: Python<'_>, v: Vec<i32>) -> Bound<'_, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

fn shaped<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
}

/// A `seed` argument: any Python integer 0..=2^64-1 (an `ArgumentError` otherwise), `None` for 0.
pub(crate) fn seed_arg(seed: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    seed.map_or(Ok(0), |s| errors::u64_arg(s, "seed"))
}

/// The unit of a goal: `"rad"` or `"ticks"`.
pub(crate) fn ticks_unit(unit: &str) -> PyResult<bool> {
    match unit {
        "rad" => Ok(false),
        "ticks" => Ok(true),
        _ => Err(errors::arg_err(format!(
            "unit: expected 'rad' or 'ticks', got {unit:?}"
        ))),
    }
}

/// One simulation of a robot.
#[pyclass(module = "hsl", name = "Sim")]
pub struct PySim {
    pub(crate) sim: hsl_sim::Sim,
    /// Model joint index of each Python array slot: the joints sorted by Dynamixel ID, so that for the
    /// built-in robot slot = ID - 1 (the order of hsl.kin and docs/overview.md).
    order: Vec<usize>,
    /// How the model was made, to rebuild it when unpickling.
    pub(crate) origin: Origin,
}

impl PySim {
    pub(crate) fn wrap(sim: hsl_sim::Sim, origin: Origin) -> PySim {
        let mut order: Vec<usize> = (0..sim.model().num_joints()).collect();
        order.sort_by_key(|&i| sim.model().joint_params[i].id);
        PySim { sim, order, origin }
    }

    /// A per-joint array in ID order as model order; a wrong length is a `WrongLengthError`.
    fn to_model_order(&self, py: Python<'_>, what: &'static str, v: &[f64]) -> PyResult<Vec<f64>> {
        let n = self.order.len();
        if v.len() != n {
            let e = hsl_sim::SimError::WrongLength {
                what,
                expected: n,
                found: v.len(),
            };
            return Err(errors::sim_err(py, &e));
        }
        let mut out = vec![0.0; n];
        for (k, &i) in self.order.iter().enumerate() {
            out[i] = v[k];
        }
        Ok(out)
    }

    fn copy(&self) -> PySim {
        PySim {
            sim: self.sim.clone(),
            order: self.order.clone(),
            origin: self.origin.clone(),
        }
    }

    /// `f(model index)` for every joint, in array (ID) order.
    fn per_joint<T>(&self, f: impl Fn(usize) -> T) -> Vec<T> {
        self.order.iter().map(|&i| f(i)).collect()
    }
}

/// An MCAP recording attached to a `Sim`.
#[pyclass(module = "hsl", name = "Recorder", frozen)]
pub struct PyRecorder {
    sim: Py<PySim>,
    path: String,
}

/// A joint named or numbered from Python: a name (`str`) or a Dynamixel ID (`int`).
#[derive(FromPyObject)]
pub enum JointKey {
    /// By name.
    Name(String),
    /// By Dynamixel ID.
    Id(i64),
}

impl PySim {
    fn model(&self) -> &Model {
        self.sim.model()
    }

    /// Index of a joint by name or ID.
    pub(crate) fn index(&self, py: Python<'_>, key: &JointKey) -> PyResult<usize> {
        let r = match key {
            JointKey::Name(n) => self.sim.joint_index(JointRef::Name(n)),
            JointKey::Id(id) => match u8::try_from(*id) {
                Ok(id) => self.sim.joint_index(JointRef::Id(id)),
                Err(_) => {
                    let msg = format!("no joint has Dynamixel ID {id}");
                    return Err(errors::err(py, errors::Exc::UnknownJointId, msg));
                }
            },
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }

    fn set_goal_index(
        &mut self,
        py: Python<'_>,
        i: usize,
        value: f64,
        ticks: bool,
    ) -> PyResult<()> {
        let r = if ticks {
            if value.fract() != 0.0 || !value.is_finite() {
                return Err(errors::arg_err(format!(
                    "goal {value} ticks: expected an integer 0..=4095"
                )));
            }
            self.sim.set_goal_ticks(JointRef::Index(i), value as i64)
        } else {
            self.sim.set_goal_rad(JointRef::Index(i), value)
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }

    fn servo_field<T>(&self, i: usize, f: impl Fn(&hsl_sim::Servo) -> T, passive: T) -> T {
        self.sim.servo(i).map_or(passive, f)
    }

    /// The CM730 reading, or a `MissingSensorError` naming the reading `what` for a robot without an IMU.
    fn imu_reading(
        &self,
        py: Python<'_>,
        what: &str,
    ) -> PyResult<&hsl_sim::sensor_raw::ImuReading> {
        self.sim.imu().ok_or_else(|| {
            errors::err(
                py,
                errors::Exc::MissingSensor,
                format!(
                    "{what}: this robot has no IMU (its configuration defines no CM730 frame); \
                     `Sim.has_imu` is False"
                ),
            )
        })
    }
}

#[pymethods]
impl PySim {
    /// The built-in MRL-HSL robot. `seed` seeds the sensor noise; `dt` is the timestep [s] (default the
    /// model's); `noise=False` gives exact sensor readings; `fixed_base=True` holds the chest fixed in
    /// the world (bench tests). `field=True` puts it on the centre mark of a RoboCup KidSize field of
    /// artificial turf (facing +x), `goals=True` adds the goals, `ball=(x, y)` a FIFA ball of
    /// `ball_size` (1..=5) resting there [m]. `velocity_products="explicit"` integrates the Coriolis,
    /// centrifugal and gyroscopic forces of the free motion explicitly, as MuJoCo's `implicitfast` does
    /// (about 14 % less CPU per step; a fast undamped swing then gains energy slowly), instead of
    /// semi-implicitly (`"semi-implicit"`, the default).
    #[new]
    #[pyo3(signature = (seed=None, dt=None, noise=true, fixed_base=false, field=false, goals=false, ball=None, ball_size=1, velocity_products="semi-implicit"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        seed: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
        noise: bool,
        fixed_base: bool,
        field: bool,
        goals: bool,
        ball: Option<Vec<f64>>,
        ball_size: u8,
        velocity_products: &str,
    ) -> PyResult<Self> {
        let seed = seed_arg(seed)?;
        let origin = Origin {
            urdf: None,
            dt,
            noise,
            fixed_base,
            scene: Scene::new(py, field, goals, ball, ball_size)?,
            velocity_products: velocity_products_arg(velocity_products)?,
        };
        let sim =
            hsl_sim::Sim::new(origin.model(py)?, seed).map_err(|e| errors::sim_err(py, &e))?;
        Ok(PySim::wrap(sim, origin))
    }

    /// A robot from a URDF file and optionally its robot.toml configuration (the documented defaults
    /// otherwise: every joint an MX-106, IDs in URDF order). Meshes resolve against the URDF's folder.
    #[staticmethod]
    #[pyo3(signature = (path, config=None, seed=None, dt=None, noise=true, fixed_base=false, field=false, goals=false, ball=None, ball_size=1, velocity_products="semi-implicit"))]
    #[allow(clippy::too_many_arguments)]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        config: Option<PathBuf>,
        seed: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
        noise: bool,
        fixed_base: bool,
        field: bool,
        goals: bool,
        ball: Option<Vec<f64>>,
        ball_size: u8,
        velocity_products: &str,
    ) -> PyResult<Self> {
        let seed = seed_arg(seed)?;
        // Absolute paths, so that an unpickled copy finds the files from any working directory.
        let abs = |p: PathBuf| std::path::absolute(&p).unwrap_or(p);
        let origin = Origin {
            urdf: Some((abs(path), config.map(abs))),
            dt,
            noise,
            fixed_base,
            scene: Scene::new(py, field, goals, ball, ball_size)?,
            velocity_products: velocity_products_arg(velocity_products)?,
        };
        let model = origin.model(py)?;
        let sim = hsl_sim::Sim::new(model, seed).map_err(|e| errors::sim_err(py, &e))?;
        Ok(PySim::wrap(sim, origin))
    }

    /// Advances `n` steps of `dt` with the GIL released. Raises `DivergedError` on divergence.
    /// Interruptible: every ~10 ms of work it returns to Python for its signal handlers, so Ctrl-C
    /// (`KeyboardInterrupt`) stops a long call; the steps already done are kept (`step_count`).
    #[pyo3(signature = (n=None))]
    fn step(&mut self, py: Python<'_>, n: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        const SLICE: std::time::Duration = std::time::Duration::from_millis(10);
        let mut left = n.map_or(Ok(1), |n| errors::u64_arg(n, "n"))?;
        while left > 0 {
            let sim = &mut self.sim;
            let done = py
                .detach(|| -> Result<u64, hsl_sim::SimError> {
                    let t0 = std::time::Instant::now();
                    let mut k = 0;
                    while k < left {
                        sim.step(1)?;
                        k += 1;
                        if k % 8 == 0 && t0.elapsed() >= SLICE {
                            break;
                        }
                    }
                    Ok(k)
                })
                .map_err(|e| errors::sim_err(py, &e))?;
            left -= done;
            if left > 0 {
                py.check_signals()?;
            }
        }
        Ok(())
    }

    /// Back to the initial state; `seed=None` keeps the current seed.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = seed.map(|s| errors::u64_arg(s, "seed")).transpose()?;
        let s = seed.unwrap_or(self.sim.seed());
        self.sim.reset(s).map_err(|e| errors::sim_err(py, &e))
    }

    /// Sets one joint's goal position: `unit="rad"` [rad] or `"ticks"` (the goal-position register,
    /// 0..4095). Raises a `GoalAngleOutOfRangeError` / `RegisterOutOfRangeError` outside the range.
    #[pyo3(signature = (key, value, unit="rad"))]
    fn set_goal(&mut self, py: Python<'_>, key: JointKey, value: f64, unit: &str) -> PyResult<()> {
        let ticks = ticks_unit(unit)?;
        let i = self.index(py, &key)?;
        self.set_goal_index(py, i, value, ticks)
    }

    /// Sets every joint's goal from an (n,) array in ID order, `unit` as in `set_goal`.
    #[pyo3(signature = (values, unit="rad"))]
    fn set_goals(&mut self, py: Python<'_>, values: Vec<f64>, unit: &str) -> PyResult<()> {
        let ticks = ticks_unit(unit)?;
        let n = self.model().num_joints();
        if values.len() != n {
            return Err(errors::arg_err(format!(
                "values: expected {n} goals, got {}",
                values.len()
            )));
        }
        // In model order, applied at once: a bad entry (NaN, out of range, not an integer tick)
        // changes no goal.
        let r = if ticks {
            let mut t = vec![0_i64; n];
            for (k, v) in values.into_iter().enumerate() {
                if v.fract() != 0.0 || !v.is_finite() {
                    return Err(errors::arg_err(format!(
                        "values[{k}]: goal {v} ticks: expected an integer 0..=4095"
                    )));
                }
                t[self.order[k]] = v as i64;
            }
            self.sim.set_goals_ticks(&t)
        } else {
            let mut q = vec![0.0; n];
            for (k, v) in values.into_iter().enumerate() {
                q[self.order[k]] = v;
            }
            self.sim.set_goals_rad(&q)
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }

    /// Starts recording every `every`-th step to the MCAP file at `path` (ROS 2 profile); returns the
    /// `Recorder`, a context manager whose exit (or `close()`) finishes the file. An existing file is
    /// refused unless `overwrite`. A recording already attached is finished once the new file exists.
    /// `every` is an integer >= 1 (`RecordInvalidOptionError` otherwise, before the file is made).
    #[pyo3(signature = (path, every=None, overwrite=false))]
    fn record(
        slf: Bound<'_, Self>,
        path: PathBuf,
        every: Option<&Bound<'_, PyAny>>,
        overwrite: bool,
    ) -> PyResult<PyRecorder> {
        let py = slf.py();
        let every = every.map_or(Ok(1), |e| errors::u64_arg(e, "every"))?;
        if every == 0 {
            let e = hsl_sim::SimError::Record(hsl_sim::RecordError::InvalidOption {
                path: path.clone(),
                name: "every",
                value: 0.0,
                reason: "an integer >= 1 (record every step: 1)",
            });
            return Err(errors::sim_err(py, &e));
        }
        {
            let mut this = slf.try_borrow_mut()?;
            let options = RecorderOptions {
                overwrite,
                ..RecorderOptions::default()
            };
            let rec = Recorder::create_with(&path, &options)
                .map_err(|e| errors::sim_err(py, &e.into()))?;
            if let Some(old) = this.sim.detach_recorder() {
                old.finish().map_err(|e| errors::sim_err(py, &e.into()))?;
            }
            this.sim
                .attach_recorder(rec, every)
                .map_err(|e| errors::sim_err(py, &e))?;
        }
        Ok(PyRecorder {
            sim: slf.unbind(),
            path: path.to_string_lossy().into_owned(),
        })
    }

    /// The joint named `key` or with Dynamixel ID `key`.
    fn joint(slf: Bound<'_, Self>, key: JointKey) -> PyResult<PyJoint> {
        let py = slf.py();
        let index = slf.borrow().index(py, &key)?;
        Ok(PyJoint {
            sim: slf.unbind(),
            index,
        })
    }

    /// Timestep [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.model().options.dt
    }
    /// Simulated time since the last reset [s].
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }
    /// Steps since the last reset.
    #[getter]
    fn step_count(&self) -> u64 {
        self.sim.step_count()
    }
    /// Seed of the last reset.
    #[getter]
    fn seed(&self) -> u64 {
        self.sim.seed()
    }
    /// Number of moving joints.
    #[getter]
    fn num_joints(&self) -> usize {
        self.model().num_joints()
    }
    /// Joint names in ID order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.per_joint(|i| self.model().description.joints[i].name.clone())
    }
    /// Dynamixel IDs, ascending (the order of every per-joint array).
    #[getter]
    fn joint_ids(&self) -> Vec<u32> {
        self.per_joint(|i| u32::from(self.model().joint_params[i].id))
    }
    /// (n, 2) lower and upper joint limits [rad] (+-inf for a continuous joint).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let joints = &self.model().description.joints;
        let v: Vec<f64> = self
            .order
            .iter()
            .flat_map(|&i| {
                let (lo, hi) = joints[i]
                    .limits
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                [lo, hi]
            })
            .collect();
        Ok(PyArray1::from_vec(py, v)
            .reshape([self.model().num_joints(), 2])?
            .into_any())
    }
    /// Mass of the robot [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model().total_mass()
    }
    /// (n,) joint angles [rad] (copy).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.per_joint(|i| self.sim.joint_state(i).position))
    }
    /// (n,) joint velocities [rad/s] (copy).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.per_joint(|i| self.sim.joint_state(i).velocity))
    }
    /// (n,) joint torques the servos applied over the last step (after back-EMF and friction) [N m] (copy).
    #[getter]
    fn effort<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.per_joint(|i| self.sim.joint_state(i).effort))
    }
    /// (n,) goal positions [rad] (copy).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let g = self.sim.goals_rad();
        f64_array(py, self.per_joint(|i| g[i]))
    }
    /// (n,) goal-position registers [ticks] (copy; -1 for a joint without servo).
    #[getter]
    fn goal_ticks<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        i32_array(
            py,
            self.per_joint(|i| {
                self.servo_field(i, |s| i32::from(s.registers().goal_position()), -1)
            }),
        )
    }
    /// (n,) encoder readings: the present-position registers [ticks] (copy).
    #[getter]
    fn encoder_ticks<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let t = self.sim.encoder_ticks();
        i32_array(py, self.per_joint(|i| i32::from(t[i])))
    }
    /// (n,) encoder readings as angles [rad], quantised to one tick (copy; the exact angle for a joint
    /// without servo).
    #[getter]
    fn encoder_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(
            py,
            self.per_joint(|i| {
                self.servo_field(
                    i,
                    |s| s.present_position_rad(),
                    self.sim.joint_state(i).position,
                )
            }),
        )
    }
    /// (n,) stall torque of each joint's servo at its supply voltage [N m] (copy; NaN without servo).
    #[getter]
    fn stall_torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(
            py,
            self.per_joint(|i| self.servo_field(i, |s| s.params().stall_torque, f64::NAN)),
        )
    }
    /// Whether the scene has a ball (`Sim(ball=(x, y))`): without one, the ball calls raise `NoBallError`.
    #[getter]
    fn has_ball(&self) -> bool {
        self.sim.has_ball()
    }
    /// Whether the robot stands on the RoboCup field (`Sim(field=True)`) rather than the flat floor.
    #[getter]
    fn field(&self) -> bool {
        self.model().options.scene.field_options().is_some()
    }
    /// (3,) the ball's centre, world (= field) frame [m] (copy; `NoBallError` without a ball).
    #[getter]
    fn ball_position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.sim.ball_state().map_err(|e| errors::sim_err(py, &e))?;
        Ok(f64_array(py, b.position.to_array().to_vec()))
    }
    /// (3,) the ball's velocity, world frame [m/s] (copy; `NoBallError` without a ball).
    #[getter]
    fn ball_velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.sim.ball_state().map_err(|e| errors::sim_err(py, &e))?;
        Ok(f64_array(py, b.velocity.to_array().to_vec()))
    }
    /// (3,) the ball's angular velocity, world frame [rad/s] (copy; `NoBallError` without a ball).
    #[getter]
    fn ball_angular_velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.sim.ball_state().map_err(|e| errors::sim_err(py, &e))?;
        Ok(f64_array(py, b.angular_velocity.to_array().to_vec()))
    }
    /// (4,) the ball's orientation quaternion x, y, z, w (copy; `NoBallError` without a ball).
    #[getter]
    fn ball_quaternion<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let q = self
            .sim
            .ball_pose()
            .map_err(|e| errors::sim_err(py, &e))?
            .rotation;
        Ok(f64_array(py, vec![q.x, q.y, q.z, q.w]))
    }
    /// Puts the ball at `position` [m]: (x, y) resting on the ground (centre at its radius) or (x, y, z),
    /// with `velocity` [m/s] and `angular_velocity` [rad/s], world frame. `NoBallError` without a ball,
    /// `WrongLengthError` for another length, `SimNonFiniteError` for a NaN, `InvalidParameterError` below
    /// the ground or faster than the divergence bound; nothing changes on an error.
    #[pyo3(signature = (position, velocity=vec![0.0; 3], angular_velocity=vec![0.0; 3]))]
    fn set_ball(
        &mut self,
        py: Python<'_>,
        position: Vec<f64>,
        velocity: Vec<f64>,
        angular_velocity: Vec<f64>,
    ) -> PyResult<()> {
        let state = ball_state_arg(py, self.model(), position, velocity, angular_velocity)?;
        self.sim
            .set_ball_state(&state)
            .map_err(|e| errors::sim_err(py, &e))
    }
    /// Whether the robot has an IMU (a CM730 frame in its configuration): without one, the `imu_*`
    /// readings raise `MissingSensorError`.
    #[getter]
    fn has_imu(&self) -> bool {
        self.sim.imu().is_some()
    }
    /// (3,) accelerometer: specific force in the imu frame [m/s^2], +9.81 on z at rest, with the configured
    /// noise and bias (copy; `MissingSensorError` without an IMU).
    #[getter]
    fn imu_accel<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(f64_array(
            py,
            self.imu_reading(py, "imu_accel")?.accel.to_vec(),
        ))
    }
    /// (3,) gyro: angular velocity in the imu frame [rad/s], with noise and bias (copy).
    #[getter]
    fn imu_gyro<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(f64_array(
            py,
            self.imu_reading(py, "imu_gyro")?.gyro.to_vec(),
        ))
    }
    /// (3,) CM730 accelerometer counts, board channel order (10 bit, 512 = 0) (copy).
    #[getter]
    fn imu_accel_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = self.imu_reading(py, "imu_accel_raw")?;
        Ok(i32_array(py, r.accel_raw.map(i32::from).to_vec()))
    }
    /// (3,) CM730 gyro counts, board channel order (10 bit, 512 = 0) (copy).
    #[getter]
    fn imu_gyro_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = self.imu_reading(py, "imu_gyro_raw")?;
        Ok(i32_array(py, r.gyro_raw.map(i32::from).to_vec()))
    }
    /// (3,) true specific force at the IMU, no noise [m/s^2] (copy).
    #[getter]
    fn imu_accel_true<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.sim.imu_truth().accel.to_vec())
    }
    /// (3,) true angular velocity of the IMU, no noise [rad/s] (copy).
    #[getter]
    fn imu_gyro_true<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.sim.imu_truth().gyro.to_vec())
    }
    /// (k, 4) FSR forces [N], one row per foot (`foot_names`), columns fsr1..fsr4 (back-right, back-left,
    /// front-left, front-right) (copy).
    #[getter]
    fn fsr<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = self.sim.fsr();
        shaped(
            py,
            f.iter().flat_map(|r| r.forces).collect::<Vec<f64>>(),
            [f.len(), 4],
        )
    }
    /// (k, 4) raw FSR counts [1 count = 1 mN] (copy).
    #[getter]
    fn fsr_raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = self.sim.fsr();
        shaped(
            py,
            f.iter()
                .flat_map(|r| r.raw.map(i32::from))
                .collect::<Vec<i32>>(),
            [f.len(), 4],
        )
    }
    /// (k, 2) centre of pressure of each foot in its sole frame [m] (copy; NaN without load).
    #[getter]
    fn cop<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = self.sim.fsr();
        shaped(
            py,
            f.iter()
                .flat_map(|r| r.cop.unwrap_or([f64::NAN; 2]))
                .collect::<Vec<f64>>(),
            [f.len(), 2],
        )
    }
    /// (k, 3) total contact force on each foot, sole frame [N] (copy).
    #[getter]
    fn foot_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let f = self.sim.foot_contacts();
        shaped(
            py,
            f.iter().flat_map(|c| c.force).collect::<Vec<f64>>(),
            [f.len(), 3],
        )
    }
    /// Names of the feet (rows of `fsr`, `foot_forces`).
    #[getter]
    fn foot_names(&self) -> Vec<String> {
        self.model().feet.iter().map(|f| f.name.clone()).collect()
    }
    /// `world_from_frame` (4, 4) of any URDF link or fixed frame (`chest`, `r_sole`, `imu`, ...) [m] (copy).
    /// Raises `KeyError` for an unknown name.
    fn frame_pose<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let p = self.sim.frame_pose(name).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!("no link or frame named {name:?}"))
        })?;
        let (x, y, z, t) = (
            p.rotation * Vector::X,
            p.rotation * Vector::Y,
            p.rotation * Vector::Z,
            p.translation,
        );
        let m = vec![
            x.x, y.x, z.x, t.x, x.y, y.y, z.y, t.y, x.z, y.z, z.z, t.z, 0.0, 0.0, 0.0, 1.0,
        ];
        shaped(py, m, [4, 4])
    }
    /// (3,) chest (root body) origin in the world [m] (copy).
    #[getter]
    fn base_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let p = self.sim.body_pose(0).translation;
        f64_array(py, vec![p.x, p.y, p.z])
    }
    /// (4,) chest orientation in the world as a quaternion (x, y, z, w) (copy).
    #[getter]
    fn base_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let r = self.sim.body_pose(0).rotation;
        f64_array(py, vec![r.x, r.y, r.z, r.w])
    }

    /// Names of the rigid bodies (rows of `body_poses()`), model order; each is also its TF frame.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model()
            .description
            .bodies
            .iter()
            .map(|b| b.name.clone())
            .collect()
    }
    /// (N, 7) `world_from_body` of every body (`body_names` order): x, y, z [m], quaternion x, y, z, w (copy).
    fn body_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::view::body_poses(py, &self.sim)
    }
    /// What a renderer draws (the same entities a recording's `/scene` holds): a list of dicts `{"id",
    /// "frame_id", "primitives"}`, each primitive a dict with `kind` ("mesh", "box", "sphere", "cylinder"),
    /// `position` (3,) [m], `quaternion` (x, y, z, w), `color` (RGBA) and its geometry (copies).
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyList>> {
        crate::view::scene(py, &hsl_sim::scene::scene_of(self.model()))
    }
    /// Opens the live browser view of this sim (`hsl.view.Viewer(self, **kwargs)`; needs `pip install hsl[view]`).
    #[pyo3(signature = (**kwargs))]
    fn view<'py>(
        slf: Bound<'py, Self>,
        kwargs: Option<Bound<'py, pyo3::types::PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let viewer = py.import("hsl.view")?.getattr("Viewer")?;
        viewer.call((slf,), kwargs.as_ref())
    }

    /// Whether the chest is fixed to the world (`fixed_base=True`).
    #[getter]
    fn fixed_base(&self) -> bool {
        self.model().options.fixed_base
    }

    /// How the free motion integrates the velocity-product forces: `"semi-implicit"` (the default) or
    /// `"explicit"` (the `velocity_products=` keyword).
    #[getter]
    fn velocity_products(&self) -> String {
        self.model().options.velocity_products.to_string()
    }

    /// The servo of the joint named `key` or with Dynamixel ID `key`: a live handle on its registers.
    /// A passive joint is an `UnknownServoError`, an unknown name or ID an `UnknownJointError` /
    /// `UnknownJointIdError`.
    fn servo(slf: Bound<'_, Self>, key: JointKey) -> PyResult<crate::servo::PyServo> {
        crate::servo::PyServo::new(slf, key)
    }

    /// Turns torque on or off on every servo (the torque-enable register, address 24); off, the joints
    /// swing with only the gear train's friction.
    #[pyo3(signature = (on=true))]
    fn torque_enable(&mut self, on: bool) {
        self.sim.set_torque_enable_all(on);
    }

    /// The full state as bytes (`SimState::to_bytes`): restoring it with `set_state` reproduces the
    /// continuation bit for bit.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyBytes> {
        pyo3::types::PyBytes::new(py, &self.sim.state().to_bytes())
    }

    /// Restores bytes from `state()` of a Sim of the same model; other bytes are a
    /// `StateMismatchError` and nothing changes. An attached recording stays attached.
    fn set_state(&mut self, py: Python<'_>, state: &[u8]) -> PyResult<()> {
        let s = hsl_sim::SimState::from_bytes(state).map_err(|e| errors::sim_err(py, &e))?;
        self.sim.set_state(&s).map_err(|e| errors::sim_err(py, &e))
    }

    fn __copy__(&self) -> PySim {
        self.copy()
    }

    fn __deepcopy__(&self, _memo: Bound<'_, PyAny>) -> PySim {
        self.copy()
    }

    /// Pickling: rebuilds the model from how it was made (built-in, or the URDF and configuration
    /// paths, with the options), then restores the state bytes. No recording is carried over.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let f = py.import("hsl._hsl")?.getattr("_sim_from_pickle")?;
        let (urdf, config) = match &self.origin.urdf {
            Some((u, c)) => (Some(u.clone()), c.clone()),
            None => (None, None),
        };
        let args = (
            urdf,
            config,
            self.origin.dt,
            self.origin.noise,
            self.origin.fixed_base,
            self.state(py),
            self.origin.scene.field,
            self.origin.scene.goals,
            self.origin.scene.ball.map(|b| b.to_vec()),
            self.origin.scene.ball_size,
            self.origin.velocity_products.to_string(),
        )
            .into_pyobject(py)?;
        Ok((f, args))
    }

    /// Sets the joint angles [rad] from an (n,) array in ID order (a teleport; velocities unchanged).
    /// A wrong length is a `WrongLengthError`, a NaN or infinity a `SimNonFiniteError`; on an error
    /// nothing changes.
    fn set_joint_positions(&mut self, py: Python<'_>, q: Vec<f64>) -> PyResult<()> {
        let q = self.to_model_order(py, "joint positions", &q)?;
        self.sim
            .set_joint_positions(&q)
            .map_err(|e| errors::sim_err(py, &e))
    }

    /// Sets the joint velocities [rad/s] from an (n,) array in ID order; errors as
    /// `set_joint_positions`.
    fn set_joint_velocities(&mut self, py: Python<'_>, qd: Vec<f64>) -> PyResult<()> {
        let qd = self.to_model_order(py, "joint velocities", &qd)?;
        self.sim
            .set_joint_velocities(&qd)
            .map_err(|e| errors::sim_err(py, &e))
    }

    /// (7,) pose of the chest (root body) in the world: x, y, z [m], quaternion x, y, z, w (copy).
    #[getter]
    fn base_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let p = self.sim.base_pose();
        let (t, r) = (p.translation, p.rotation);
        f64_array(py, vec![t.x, t.y, t.z, r.x, r.y, r.z, r.w])
    }

    /// Moves the chest to `position` (3,) [m] with orientation `quaternion` (4,) (x, y, z, w; default
    /// unchanged): a teleport, joint angles and velocities unchanged. Non-finite values are a
    /// `SimNonFiniteError`, a quaternion off unit length by more than 1e-6 an `InvalidParameterError`.
    #[pyo3(signature = (position, quaternion=None))]
    fn set_base_pose(
        &mut self,
        py: Python<'_>,
        position: Vec<f64>,
        quaternion: Option<Vec<f64>>,
    ) -> PyResult<()> {
        let t = vec3(py, "base position", position)?;
        let r = match quaternion {
            None => self.sim.base_pose().rotation,
            Some(q) => {
                let q = <[f64; 4]>::try_from(q.as_slice()).map_err(|_| {
                    let e = hsl_sim::SimError::WrongLength {
                        what: "base quaternion (x, y, z, w)",
                        expected: 4,
                        found: q.len(),
                    };
                    errors::sim_err(py, &e)
                })?;
                Rotation::from_xyzw(q[0], q[1], q[2], q[3])
            }
        };
        let pose = Pose::from_parts(Vector::new(t[0], t[1], t[2]), r);
        self.sim
            .set_base_pose(pose)
            .map_err(|e| errors::sim_err(py, &e))
    }

    /// (6,) twist of the chest, world frame: linear velocity of its origin [m/s], then angular
    /// velocity [rad/s] (copy; zero on a fixed base).
    #[getter]
    fn base_twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let (v, w) = self.sim.base_twist();
        f64_array(py, vec![v.x, v.y, v.z, w.x, w.y, w.z])
    }

    /// Sets the chest's twist, world frame: `linear` (3,) velocity of its origin [m/s], `angular` (3,)
    /// [rad/s]; joint velocities unchanged. A fixed base is a `FixedBaseError`.
    #[pyo3(signature = (linear, angular=vec![0.0; 3]))]
    fn set_base_twist(
        &mut self,
        py: Python<'_>,
        linear: Vec<f64>,
        angular: Vec<f64>,
    ) -> PyResult<()> {
        let v = vec3(py, "base linear velocity", linear)?;
        let w = vec3(py, "base angular velocity", angular)?;
        self.sim
            .set_base_twist(Vector::from(v), Vector::from(w))
            .map_err(|e| errors::sim_err(py, &e))
    }

    /// Applies `force` (3,) [N] and `torque` (3,) [N m] to the body `body` (a link name, or a body
    /// index) for `duration` [s] from the next step on (rounded up to whole steps), or for `steps`
    /// steps, or (neither given) for the next step only. `point` (3,) is where the force acts in the
    /// link's frame [m] (default the body's centre of mass); `frame` is "world" or "body" (the axes of
    /// force and torque). Returns the wrench's id (for `remove_wrench`). Errors: `UnknownBodyError`,
    /// `SimNonFiniteError`, `InvalidParameterError` (duration), `FixedBaseError` (the fixed chest).
    #[pyo3(signature = (body, force, torque=vec![0.0; 3], point=None, frame="world", duration=None, steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn apply_wrench(
        &mut self,
        py: Python<'_>,
        body: BodyKey,
        force: Vec<f64>,
        torque: Vec<f64>,
        point: Option<Vec<f64>>,
        frame: &str,
        duration: Option<f64>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<u64> {
        let steps = steps.map(|s| errors::u64_arg(s, "steps")).transpose()?;
        let w = wrench(py, force, torque, point, frame)?;
        let r = match (duration, steps) {
            (Some(_), Some(_)) => {
                return Err(errors::arg_err(
                    "give either duration [s] or steps, not both",
                ));
            }
            (Some(d), None) => self.sim.apply_wrench(body.body_ref(), w, d),
            (None, s) => self
                .sim
                .apply_wrench_steps(body.body_ref(), w, s.unwrap_or(1)),
        };
        r.map_err(|e| errors::sim_err(py, &e))
    }

    /// Applies an impulse `impulse` (3,) [N s] and angular impulse `angular_impulse` (3,) [N m s] to
    /// `body` over the first physics substep of the next step (its momentum changes by it); `point`,
    /// `frame` and errors as `apply_wrench`. Returns the id.
    #[pyo3(signature = (body, impulse, angular_impulse=vec![0.0; 3], point=None, frame="world"))]
    fn apply_impulse(
        &mut self,
        py: Python<'_>,
        body: BodyKey,
        impulse: Vec<f64>,
        angular_impulse: Vec<f64>,
        point: Option<Vec<f64>>,
        frame: &str,
    ) -> PyResult<u64> {
        let w = wrench(py, impulse, angular_impulse, point, frame)?;
        self.sim
            .apply_impulse(body.body_ref(), w)
            .map_err(|e| errors::sim_err(py, &e))
    }

    /// Removes the wrench `id`; False if it is not acting (never added, or over).
    fn remove_wrench(&mut self, id: u64) -> bool {
        self.sim.remove_wrench(id)
    }

    /// Removes every wrench.
    fn clear_wrenches(&mut self) {
        self.sim.clear_wrenches();
    }

    /// Ids of the wrenches acting on the next step or later, in the order added.
    #[getter]
    fn active_wrenches(&self) -> Vec<u64> {
        self.sim.active_wrenches().iter().map(|w| w.id).collect()
    }

    /// (3,) whole-robot centre of mass in the world [m] (copy).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.sim.center_of_mass().to_array().to_vec())
    }

    /// (3,) velocity of the whole robot's centre of mass, world frame [m/s] (copy).
    #[getter]
    fn com_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        f64_array(py, self.sim.com_velocity().to_array().to_vec())
    }

    /// Kinetic energy of the moving bodies [J].
    #[getter]
    fn kinetic_energy(&self) -> f64 {
        self.sim.kinetic_energy()
    }

    /// Gravitational potential energy of the moving bodies relative to z = 0 [J].
    #[getter]
    fn potential_energy(&self) -> f64 {
        self.sim.potential_energy()
    }

    /// The contact of the foot on `side` ("left" or "right") with the floor during the last step, in
    /// its sole frame: a dict with `force` (3,) [N], `torque` (3,) about the sole origin [N m], `cop`
    /// (2,) [m] (NaN without load), `points` (k, 3) [m] and `point_forces` (k, 3) [N] (copies).
    /// Another side is an `UnknownFootError`.
    fn foot_contact<'py>(
        &self,
        py: Python<'py>,
        side: &str,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let s: hsl_sim::Side = side
            .parse()
            .map_err(|m: String| errors::err(py, errors::Exc::UnknownFoot, m))?;
        let c = self.sim.foot_contact(s).ok_or_else(|| {
            let msg = format!("the robot has no foot on side {side:?}");
            errors::err(py, errors::Exc::UnknownFoot, msg)
        })?;
        let d = pyo3::types::PyDict::new(py);
        let k = c.points.len();
        d.set_item("force", f64_array(py, c.force.to_vec()))?;
        d.set_item("torque", f64_array(py, c.torque.to_vec()))?;
        d.set_item(
            "cop",
            f64_array(py, c.cop.unwrap_or([f64::NAN; 2]).to_vec()),
        )?;
        let pts: Vec<f64> = c.points.iter().flat_map(|p| p.position).collect();
        d.set_item("points", shaped(py, pts, [k, 3])?)?;
        let fs: Vec<f64> = c.points.iter().flat_map(|p| p.force).collect();
        d.set_item("point_forces", shaped(py, fs, [k, 3])?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Sim(robot={:?}, joints={}, dt={} s, time={:.4} s, seed={})",
            self.model().description.name,
            self.model().num_joints(),
            self.model().options.dt,
            self.sim.time(),
            self.sim.seed()
        )
    }
}

/// A `Wrench` from Python arguments.
fn wrench(
    py: Python<'_>,
    force: Vec<f64>,
    torque: Vec<f64>,
    point: Option<Vec<f64>>,
    frame: &str,
) -> PyResult<Wrench> {
    Ok(Wrench {
        force: vec3(py, "force", force)?,
        torque: vec3(py, "torque", torque)?,
        point: point.map(|p| vec3(py, "point", p)).transpose()?,
        frame: wrench_frame(frame)?,
    })
}

/// Unpickles a `Sim` (its `__reduce__`): the model rebuilt from how it was made, then the state.
#[pyfunction]
#[pyo3(signature = (urdf, config, dt, noise, fixed_base, state, field=false, goals=false, ball=None, ball_size=1, velocity_products="semi-implicit"))]
#[allow(clippy::too_many_arguments)]
pub fn _sim_from_pickle(
    py: Python<'_>,
    urdf: Option<PathBuf>,
    config: Option<PathBuf>,
    dt: Option<f64>,
    noise: bool,
    fixed_base: bool,
    state: &[u8],
    field: bool,
    goals: bool,
    ball: Option<Vec<f64>>,
    ball_size: u8,
    velocity_products: &str,
) -> PyResult<PySim> {
    let origin = Origin {
        urdf: urdf.map(|u| (u, config)),
        dt,
        noise,
        fixed_base,
        scene: Scene::new(py, field, goals, ball, ball_size)?,
        velocity_products: velocity_products_arg(velocity_products)?,
    };
    let model = origin.model(py)?;
    let sim = hsl_sim::Sim::from_state_bytes(model, state).map_err(|e| errors::sim_err(py, &e))?;
    Ok(PySim::wrap(sim, origin))
}

/// A live handle on one joint of a `Sim`: every attribute reads the current state.
#[pyclass(module = "hsl", name = "Joint", frozen)]
pub struct PyJoint {
    sim: Py<PySim>,
    index: usize,
}

impl PyJoint {
    /// The Sim, borrowed (a `RuntimeError` while another thread steps it).
    fn get<'py>(&self, py: Python<'py>) -> PyResult<PyRef<'py, PySim>> {
        Ok(self.sim.bind(py).try_borrow()?)
    }
}

#[pymethods]
impl PyJoint {
    /// The joint's name.
    #[getter]
    fn name(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.get(py)?.model().description.joints[self.index]
            .name
            .clone())
    }
    /// The Dynamixel ID.
    #[getter]
    fn id(&self, py: Python<'_>) -> PyResult<u8> {
        Ok(self.get(py)?.model().joint_params[self.index].id)
    }
    /// Slot of this joint in the Sim's joint arrays (ID - 1 for the built-in robot).
    #[getter]
    fn index(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(self
            .get(py)?
            .order
            .iter()
            .position(|&i| i == self.index)
            .unwrap_or(self.index))
    }
    /// Joint angle [rad].
    #[getter]
    fn q(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.get(py)?.sim.joint_state(self.index).position)
    }
    /// Joint velocity [rad/s].
    #[getter]
    fn qd(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.get(py)?.sim.joint_state(self.index).velocity)
    }
    /// Joint torque the servo applied over the last step (after back-EMF and friction) [N m].
    #[getter]
    fn effort(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.get(py)?.sim.joint_state(self.index).effort)
    }
    /// Goal position [rad] (the goal register converted; settable).
    #[getter]
    fn get_goal(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.get(py)?.sim.goals_rad()[self.index])
    }
    #[setter]
    fn set_goal(&self, py: Python<'_>, value: f64) -> PyResult<()> {
        let mut s = self.sim.bind(py).try_borrow_mut()?;
        s.set_goal_index(py, self.index, value, false)
    }
    /// Goal-position register [ticks] (settable, 0..=4095; -1 without servo).
    #[getter]
    fn get_goal_ticks(&self, py: Python<'_>) -> PyResult<i32> {
        Ok(self
            .get(py)?
            .servo_field(self.index, |s| i32::from(s.registers().goal_position()), -1))
    }
    #[setter]
    fn set_goal_ticks(&self, py: Python<'_>, value: i64) -> PyResult<()> {
        let mut s = self.sim.bind(py).try_borrow_mut()?;
        s.set_goal_index(py, self.index, value as f64, true)
    }
    /// Encoder reading: the present-position register [ticks].
    #[getter]
    fn ticks(&self, py: Python<'_>) -> PyResult<i32> {
        Ok(i32::from(self.get(py)?.sim.encoder_ticks()[self.index]))
    }
    /// Encoder reading as an angle [rad] (quantised to one tick).
    #[getter]
    fn encoder_q(&self, py: Python<'_>) -> PyResult<f64> {
        let s = self.get(py)?;
        Ok(s.servo_field(
            self.index,
            |v| v.present_position_rad(),
            s.sim.joint_state(self.index).position,
        ))
    }
    /// Lower and upper joint limit [rad].
    #[getter]
    fn limits(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        Ok(self.get(py)?.model().description.joints[self.index]
            .limits
            .unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Joint({:?}, id={})", self.name(py)?, self.id(py)?))
    }
}

#[pymethods]
impl PyRecorder {
    /// The file being written.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }

    /// Detaches the recorder from its Sim and finishes the file (idempotent).
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        let mut s = self.sim.bind(py).try_borrow_mut()?;
        if let Some(rec) = s.sim.detach_recorder() {
            rec.finish().map_err(|e| errors::sim_err(py, &e.into()))?;
        }
        Ok(())
    }

    fn __enter__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        _exc_type: Option<Bound<'_, PyAny>>,
        _exc: Option<Bound<'_, PyAny>>,
        _tb: Option<Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        self.close(py)?;
        Ok(false)
    }

    fn __repr__(&self) -> String {
        format!("Recorder({:?})", self.path)
    }
}

/// The ball state of `set_ball`'s arguments: `position` (x, y) resting on the ground or (x, y, z), `velocity`
/// and `angular_velocity` (3 each), for a Sim (or VecSim env) of `model`; `NoBallError` without a ball,
/// `WrongLengthError` for another length.
pub(crate) fn ball_state_arg(
    py: Python<'_>,
    model: &Model,
    position: Vec<f64>,
    velocity: Vec<f64>,
    angular_velocity: Vec<f64>,
) -> PyResult<hsl_sim::BallState> {
    let Some(b) = model.options.scene.ball else {
        let e = hsl_sim::SimError::NoBall("set_ball");
        return Err(errors::sim_err(py, &e));
    };
    let p = match position.len() {
        2 => [position[0], position[1], b.radius],
        _ => vec3(py, "ball position (x, y) or (x, y, z)", position)?,
    };
    Ok(hsl_sim::BallState {
        position: Vector::from_array(p),
        velocity: Vector::from_array(vec3(py, "ball velocity", velocity)?),
        angular_velocity: Vector::from_array(vec3(py, "ball angular velocity", angular_velocity)?),
    })
}
