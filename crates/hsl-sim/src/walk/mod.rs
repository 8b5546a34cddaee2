//! Walking in the simulator: hsl-motion's engines drive the simulated MRL-HSL through its servo registers, and
//! the walk is measured against the engine's plan (`hsl-sim walk` and its tests run this).
//!
//! Every control tick (the engine's period, 8 ms as on the robot) the engine reads the CM730's raw gyro counts
//! and its 20 joint goals are written to the servos' goal position registers; the leg servos' P gain is set
//! through their registers at the start. The robot first stands for [`WalkOptions::settle`] seconds, the engine
//! blending from the zero pose into its walk-ready pose; the walk and its measurement ([`WalkMetrics`]) start
//! after that.
//!
//! # Example
//! ```no_run
//! use hsl_sim::walk::{CommandSchedule, WalkDriver, WalkOptions};
//! use hsl_motion::WalkCommand;
//! let mut sim = hsl_sim::Sim::builtin(0)?;
//! let schedule = CommandSchedule::constant(WalkCommand::walk(0.3, 0.0, 0.0));
//! let mut walk = WalkDriver::new(&mut sim, &WalkOptions::default(), schedule)?;
//! walk.run_for(&mut sim, 5.0)?;
//! println!("{}", walk.summary(&sim));
//! # Ok::<(), hsl_sim::walk::WalkError>(())
//! ```

mod error;
mod metrics;
mod schedule;

use std::path::PathBuf;
use std::sync::Arc;

use hsl_kin::{JOINT_NAMES, NUM_JOINTS};
use hsl_motion::{
    BodyModel, Gait, MotionOutput, SensorReading, TickInput, WalkCommand, WalkSettings, Walker,
    WalkerState, WalkingEngine,
};

pub use error::WalkError;
pub use metrics::{LIFTED_OFF, LOADED, NEAR_STALL, TOUCHED_DOWN, WalkMetrics, WalkSummary};
pub use schedule::{CommandSchedule, MAX_SPEED, MAX_YAW_RATE};

use crate::Sim;

/// The recording topic of the engine's command and plan, every control tick.
pub const PLAN_TOPIC: &str = "/walk/plan";
/// The names of `/walk/plan`'s values (`position`; `velocity`, `effort` empty): the command given
/// (`cmd_walk` 1 or 0, [m/s], [rad/s]), the command in effect after the engine's limits (`limited_*`), the phase
/// [0, 1), the planned support (0 double, 1 right, 2 left), the footsteps completed, and in the engine's
/// odometry frame the planned centre of mass, ZMP and reference ZMP, sole and chest positions [m] and yaws
/// [rad].
pub const PLAN_FIELDS: [&str; 29] = [
    "cmd_walk",
    "cmd_vx",
    "cmd_vy",
    "cmd_yaw_rate",
    "limited_vx",
    "limited_vy",
    "limited_yaw_rate",
    "phase",
    "support",
    "footsteps",
    "com_x",
    "com_y",
    "com_z",
    "zmp_x",
    "zmp_y",
    "zmp_ref_x",
    "zmp_ref_y",
    "r_sole_x",
    "r_sole_y",
    "r_sole_z",
    "r_sole_yaw",
    "l_sole_x",
    "l_sole_y",
    "l_sole_z",
    "l_sole_yaw",
    "chest_x",
    "chest_y",
    "chest_z",
    "chest_yaw",
];

/// The leg servos' P gain register that walks best here, [units] (see the README's walking section).
pub const DEFAULT_LEG_P_GAIN: u8 = 32;

/// How to walk.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkOptions {
    /// The engine.
    pub gait: Gait,
    /// Its gait parameters: a `config.ini` or `param.yaml` (Darwin), a `zmp.toml` (ZMP); `None`: the
    /// built-in MRL-HSL ones (`assets/robots/mrl_hsl/walking/`).
    pub params: Option<PathBuf>,
    /// The P gain register of the 12 leg servos [units, 0..=254]; arms and head keep theirs.
    pub leg_p_gain: u8,
    /// Standing before the walk starts [s]: the engine blends into its walk-ready pose, then measures the
    /// gyro's zero-rate counts over 0.8 s standing still ([`hsl_motion::GyroCalibration`]; a shorter settle
    /// walks on the board's nominal centre).
    pub settle: f64,
}

impl Default for WalkOptions {
    fn default() -> Self {
        WalkOptions {
            gait: Gait::Darwin,
            params: None,
            leg_p_gain: DEFAULT_LEG_P_GAIN,
            settle: 3.0,
        }
    }
}

/// A walking engine driving a simulation, and the measurement of the walk.
#[derive(Debug)]
pub struct WalkDriver {
    walker: Walker,
    state: WalkerState,
    out: MotionOutput,
    schedule: CommandSchedule,
    options: WalkOptions,
    /// Model joint index of each engine joint (ID order).
    to_model: [usize; NUM_JOINTS],
    goals: Vec<f64>,
    period: f64,
    steps_per_tick: u64,
    steps: u64,
    command: WalkCommand,
    metrics: Option<WalkMetrics>,
}

impl WalkDriver {
    /// Loads the engine of `options` for the robot of `sim` (the MRL-HSL joints) and sets the leg servos' P gain
    /// registers. `sim` should be at its start.
    pub fn new(
        sim: &mut Sim,
        options: &WalkOptions,
        schedule: CommandSchedule,
    ) -> Result<WalkDriver, WalkError> {
        let walker = Walker::load(
            options.gait,
            Arc::new(BodyModel::builtin()?),
            WalkSettings::builtin(),
            options.params.as_deref(),
        )?;
        WalkDriver::with_walker(sim, walker, options, schedule)
    }

    /// As [`WalkDriver::new`], with an engine already made (its parameters set in code, as the Python binding
    /// does); `options.gait` and `options.params` are taken from `walker` and ignored.
    pub fn with_walker(
        sim: &mut Sim,
        walker: Walker,
        options: &WalkOptions,
        schedule: CommandSchedule,
    ) -> Result<WalkDriver, WalkError> {
        let options = WalkOptions {
            gait: walker.gait(),
            ..options.clone()
        };
        let mut to_model = [0; NUM_JOINTS];
        for (k, name) in JOINT_NAMES.iter().enumerate() {
            to_model[k] = sim
                .model()
                .joint_index(name)
                .map_err(|_| WalkError::MissingJoint {
                    joint: (*name).to_string(),
                })?;
        }
        for &m in &to_model[6..18] {
            if let Some(s) = sim.servo_mut(m) {
                s.registers_mut().set_p_gain(options.leg_p_gain.into())?;
            }
        }
        let period = match &walker {
            Walker::Darwin(d) => d.settings().control_period,
            Walker::Zmp(z) => z.settings().control_period,
        };
        let dt = sim.model().options.dt;
        let steps_per_tick = (period / dt).round();
        if steps_per_tick < 1.0 || (steps_per_tick * dt - period).abs() > 1e-9 * period {
            return Err(WalkError::ControlPeriod { period, dt });
        }
        let q = sim.joint_positions();
        let state = walker.new_state_from(&to_model.map(|m| q[m]));
        Ok(WalkDriver {
            walker,
            state,
            out: MotionOutput::default(),
            schedule,
            options,
            to_model,
            goals: sim.goals_rad(),
            period,
            steps_per_tick: steps_per_tick as u64,
            steps: 0,
            command: WalkCommand::stop(),
            metrics: None,
        })
    }

    /// One physics step, preceded by an engine tick on each control tick.
    pub fn step(&mut self, sim: &mut Sim) -> Result<(), WalkError> {
        if self.steps.is_multiple_of(self.steps_per_tick) {
            let walk_time = sim.time() - self.options.settle;
            if walk_time >= -1e-9 && self.metrics.is_none() {
                self.metrics = Some(WalkMetrics::start(sim, &self.out, &self.to_model[6..18]));
            }
            self.command = if walk_time >= -1e-9 {
                self.schedule.at(walk_time.max(0.0))
            } else {
                WalkCommand::stop()
            };
            let input = TickInput {
                dt: self.period,
                command: self.command,
                sensors: SensorReading {
                    gyro_raw: sim.imu().map(|r| r.gyro_raw),
                },
            };
            self.walker.tick(&mut self.state, &input, &mut self.out)?;
            for (k, &m) in self.to_model.iter().enumerate() {
                self.goals[m] = self.out.goals[k];
            }
            sim.set_goals_rad(&self.goals)?;
        }
        let ticked = self.steps.is_multiple_of(self.steps_per_tick);
        sim.step(1)?;
        self.steps += 1;
        if let Some(m) = self.metrics.as_mut() {
            m.update(sim, &self.out);
        }
        if ticked {
            self.record_plan(sim)?;
        }
        Ok(())
    }

    /// `/walk/plan` (a sensor_msgs/JointState of named values, [`PLAN_FIELDS`]) with an attached recorder,
    /// stamped at the end of the step that followed the tick.
    fn record_plan(&self, sim: &mut Sim) -> Result<(), WalkError> {
        let Some((recorder, t)) = sim.recorder_mut() else {
            return Ok(());
        };
        let o = &self.out;
        let yaw = |r: &nalgebra::Rotation3<f64>| {
            let x = r * nalgebra::Vector3::x();
            x.y.atan2(x.x)
        };
        let support = match o.support {
            hsl_motion::Support::Double => 0.0,
            hsl_motion::Support::Right => 1.0,
            hsl_motion::Support::Left => 2.0,
        };
        let c = self.command;
        let [r, l] = &o.odom_from_sole;
        let chest = &o.odom_from_chest;
        let values: [f64; PLAN_FIELDS.len()] = [
            f64::from(u8::from(c.walk)),
            c.vx,
            c.vy,
            c.yaw_rate,
            o.command.vx,
            o.command.vy,
            o.command.yaw_rate,
            o.phase,
            support,
            o.steps as f64,
            o.com.x,
            o.com.y,
            o.com.z,
            o.zmp.x,
            o.zmp.y,
            o.zmp_ref.x,
            o.zmp_ref.y,
            r.translation.x,
            r.translation.y,
            r.translation.z,
            yaw(&r.rotation),
            l.translation.x,
            l.translation.y,
            l.translation.z,
            yaw(&l.rotation),
            chest.translation.x,
            chest.translation.y,
            chest.translation.z,
            yaw(&chest.rotation),
        ];
        recorder
            .write_joint_state(PLAN_TOPIC, t, &PLAN_FIELDS, &values, &[], &[])
            .map_err(crate::SimError::from)?;
        Ok(())
    }

    /// Steps for `seconds` of walking after the settle time (the settle time too, from the start).
    pub fn run_for(&mut self, sim: &mut Sim, seconds: f64) -> Result<(), WalkError> {
        for _ in 0..self.total_steps(sim, seconds) {
            self.step(sim)?;
        }
        Ok(())
    }

    /// Physics steps from the start through `seconds` of walking after the settle time.
    pub fn total_steps(&self, sim: &Sim, seconds: f64) -> u64 {
        ((self.options.settle + seconds) / sim.model().options.dt).round() as u64
    }

    /// Replaces the command schedule (its time still counted from the end of the settle time), e.g. with a
    /// [`CommandSchedule::constant`] command given interactively.
    pub fn set_schedule(&mut self, schedule: CommandSchedule) {
        self.schedule = schedule;
    }

    /// The engine's last tick: goals and plan.
    pub fn output(&self) -> &MotionOutput {
        &self.out
    }

    /// The command given to the engine at its last tick (before its limits: [`MotionOutput::command`]).
    pub fn command(&self) -> WalkCommand {
        self.command
    }

    /// The engine.
    pub fn walker(&self) -> &Walker {
        &self.walker
    }

    /// The gyro's zero-rate counts the engine measured standing ([`hsl_motion::GyroCalibration`]), once
    /// measured [counts].
    pub fn gyro_center(&self) -> Option<[f64; 3]> {
        self.state.gyro_center()
    }

    /// The measurement so far (`None` during the settle time).
    pub fn metrics(&self) -> Option<&WalkMetrics> {
        self.metrics.as_ref()
    }

    /// What the walk did so far (an empty walk during the settle time).
    pub fn summary(&self, sim: &Sim) -> WalkSummary {
        let m = match &self.metrics {
            Some(m) => m.clone(),
            None => WalkMetrics::start(sim, &self.out, &self.to_model[6..18]),
        };
        m.summary(sim, &self.out, self.options.gait, self.options.leg_p_gain)
    }
}
