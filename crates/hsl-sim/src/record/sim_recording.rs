//! What a [`Sim`] writes to its attached [`Recorder`]: the topics of the [module docs](super), read from the
//! simulation's public state.

use rapier3d_f64::math::Pose;

use super::recorder::{Foot, ImuSample, Recorder, ServoWrite, TransformRecord, topics};
use crate::servo::{Registers, decode_signed_1024};
use crate::sim::Sim;
use crate::{RecordError, SimError};

/// A recorder attached to a simulation, with what the sampler remembers between steps.
pub(crate) struct SimRecording {
    pub(crate) recorder: Recorder,
    /// Sample every `every` steps.
    pub(crate) every: u64,
    /// Each joint's command registers as last recorded (`None`: a passive joint).
    commands: Vec<Option<Registers>>,
    /// Added to the simulation time so that the recording time never runs backwards (after a reset or a
    /// restored state) [s].
    offset: f64,
    /// The last simulation time seen [s].
    last_time: f64,
}

/// The command registers of the MX control table, in address order: (name, value [register units]).
fn command_registers(r: &Registers) -> [(&'static str, i64); 7] {
    [
        ("torque_enable", i64::from(r.torque_enable())),
        ("d_gain", i64::from(r.d_gain())),
        ("i_gain", i64::from(r.i_gain())),
        ("p_gain", i64::from(r.p_gain())),
        ("goal_position", i64::from(r.goal_position())),
        ("moving_speed", i64::from(r.moving_speed())),
        ("torque_limit", i64::from(r.torque_limit())),
    ]
}

pub(crate) fn transform_record(parent: &str, child: &str, p: Pose) -> TransformRecord {
    let q = p.rotation;
    TransformRecord {
        parent: parent.into(),
        child: child.into(),
        translation: p.translation.to_array(),
        rotation_xyzw: [q.x, q.y, q.z, q.w],
    }
}

impl SimRecording {
    /// Attaches `recorder` to `sim`: writes the `hsl_sim` metadata record, `/robot_description`,
    /// `/tf_static`, every servo's command registers and a first sample, then flushes, so that the file
    /// holds all of it even if the process is killed right after.
    pub(crate) fn attach(
        sim: &Sim,
        recorder: Recorder,
        every: u64,
    ) -> Result<SimRecording, SimError> {
        if every == 0 {
            return Err(SimError::Record(crate::RecordError::InvalidOption {
                path: recorder.path().to_path_buf(),
                name: "every",
                value: 0.0,
                reason: "an integer >= 1 (record every step: 1)",
            }));
        }
        let model = sim.model();
        let mut rec = SimRecording {
            recorder,
            every,
            commands: vec![None; model.num_joints()],
            offset: 0.0,
            last_time: sim.time(),
        };
        let o = &model.options;
        rec.recorder.write_metadata(
            "hsl_sim",
            &[
                ("robot", model.config.robot.name.clone()),
                ("dt", o.dt.to_string()),
                ("servo_rate", o.servo_rate.to_string()),
                ("seed", sim.seed().to_string()),
                ("record_every_steps", rec.every.to_string()),
                ("record_period", (o.dt * rec.every as f64).to_string()),
                ("sensor_noise", o.sensor_noise.to_string()),
                ("sim_time_at_attach", sim.time().to_string()),
            ],
        )?;
        let t = rec.recording_time(sim.time());
        rec.recorder
            .write_robot_description(t, &model.description.urdf_text)?;
        rec.recorder
            .write_scene(t, &crate::scene::scene_of(model))?;
        rec.recorder.write_tf_static(t, &static_transforms(sim))?;
        rec.commands(sim)?;
        rec.sample(sim)?;
        rec.recorder.flush()?;
        Ok(rec)
    }

    /// One packet of the virtual bus at simulated time `sim_time` [s] (see [`Recorder::write_bus_packet`]).
    pub(crate) fn write_bus_packet(
        &mut self,
        sim_time: f64,
        tx: bool,
        protocol: u8,
        data: &[u8],
    ) -> Result<(), super::RecordError> {
        let t = self.recording_time(sim_time);
        let wall = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        self.recorder.write_bus_packet(t, wall, tx, protocol, data)
    }

    /// The recording time of simulation time `t` [s]: `t` plus the time lost to every earlier jump back.
    pub(crate) fn recording_time(&mut self, t: f64) -> f64 {
        if t < self.last_time {
            self.offset += self.last_time - t;
        }
        self.last_time = t;
        t + self.offset
    }

    /// Records the command registers that changed since the last call (all of them on the first), on
    /// `/servo/command` (the changed registers) and `/joint_commands` (every joint), stamped now: the
    /// simulation time at which they were written. Nothing if nothing changed.
    pub(crate) fn commands(&mut self, sim: &Sim) -> Result<(), SimError> {
        // Called before every step: the one place that sees a jump back of the simulation time as it happens.
        let t = self.recording_time(sim.time());
        let model = sim.model();
        let mut writes = Vec::new();
        for i in 0..model.num_joints() {
            let Some(s) = sim.servo(i) else { continue };
            let now = s.registers().commands();
            let before = self.commands[i].map(|r| command_registers(&r));
            let changed: Vec<(&'static str, i64)> = command_registers(&now)
                .into_iter()
                .enumerate()
                .filter(|(k, r)| before.is_none_or(|b| b[*k] != *r))
                .map(|(_, r)| r)
                .collect();
            if !changed.is_empty() {
                writes.push(ServoWrite {
                    joint: model.description.joints[i].name.clone(),
                    id: model.joint_params[i].id,
                    registers: changed,
                });
                self.commands[i] = Some(now);
            }
        }
        if writes.is_empty() {
            return Ok(());
        }
        self.recorder.write_servo_command(t, &writes)?;
        self.joint_commands(sim, t)?;
        Ok(())
    }

    /// `/joint_commands`: the goal [rad] and the moving-speed limit [rad/s] (0: no limit) of every joint, NaN
    /// for a joint without a servo.
    fn joint_commands(&mut self, sim: &Sim, t: f64) -> Result<(), RecordError> {
        let model = sim.model();
        let n = model.num_joints();
        let (mut goal, mut speed) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            match sim.servo(i) {
                Some(s) => {
                    let r = s.registers();
                    let p = s.params();
                    goal.push(p.tick_map.rad_from_ticks(f64::from(r.goal_position())));
                    speed.push(f64::from(r.moving_speed()) * p.speed_unit);
                }
                None => {
                    goal.push(f64::NAN);
                    speed.push(f64::NAN);
                }
            }
        }
        let names: Vec<&str> = model.joint_names().collect();
        self.recorder
            .write_joint_state(topics::JOINT_COMMANDS, t, &names, &goal, &speed, &[])
    }

    /// One sample of every sampled topic at the simulation's present time.
    pub(crate) fn sample(&mut self, sim: &Sim) -> Result<(), SimError> {
        let t = self.recording_time(sim.time());
        let model = sim.model();
        let rec = &mut self.recorder;
        rec.write_clock(t)?;
        let n = model.num_joints();
        let names: Vec<&str> = model.joint_names().collect();

        // The truth: exact angles, velocities and the drive torque (explicit part minus the implicit damping).
        let states: Vec<_> = (0..n).map(|i| sim.joint_state(i)).collect();
        let q: Vec<f64> = states.iter().map(|s| s.position).collect();
        let v: Vec<f64> = states.iter().map(|s| s.velocity).collect();
        let e: Vec<f64> = (0..n)
            .map(|i| {
                let d = sim.joint_drive(i);
                d.torque - d.damping * v[i]
            })
            .collect();
        rec.write_joint_states(t, &names, &q, &v, &e)?;

        // What the servos measure, in SI and in register units.
        let ticks = sim.encoder_ticks();
        let angles = sim.encoder_positions();
        let mut speed = Vec::with_capacity(n);
        let mut load = Vec::with_capacity(n);
        let mut speed_raw = Vec::with_capacity(n);
        let mut load_raw = Vec::with_capacity(n);
        for i in 0..n {
            match sim.servo(i) {
                Some(s) => {
                    speed.push(s.present_speed_rad_s());
                    load.push(s.present_load_fraction() * s.params().stall_torque);
                    speed_raw.push(decode_signed_1024(s.present_speed()) as f64);
                    load_raw.push(decode_signed_1024(s.present_load()) as f64);
                }
                None => {
                    for x in [&mut speed, &mut load, &mut speed_raw, &mut load_raw] {
                        x.push(f64::NAN);
                    }
                }
            }
        }
        rec.write_joint_state(topics::ENCODERS, t, &names, &angles, &speed, &load)?;
        let ticks: Vec<f64> = ticks.iter().map(|&k| f64::from(k)).collect();
        rec.write_joint_state(
            topics::SERVO_PRESENT,
            t,
            &names,
            &ticks,
            &speed_raw,
            &load_raw,
        )?;
        self.joint_commands(sim, t)?;
        let rec = &mut self.recorder;

        // The CM730: measured (REP-145), raw counts, and the truth.
        if let Some(r) = sim.imu() {
            let cfg = &model.config.sensor.imu;
            let (gyro_std, accel_std) = if model.options.sensor_noise {
                (cfg.gyro_noise_std, cfg.accel_noise_std)
            } else {
                (0.0, 0.0)
            };
            let imu =
                ImuSample::without_orientation(&cfg.frame, r.gyro, gyro_std, r.accel, accel_std);
            rec.write_imu(t, &imu)?;
            let raw: Vec<f64> = r
                .gyro_raw
                .iter()
                .chain(&r.accel_raw)
                .map(|&c| f64::from(c))
                .collect();
            rec.write_joint_state(topics::IMU_RAW, t, &IMU_RAW_NAMES, &raw, &[], &[])?;
            let truth = sim.imu_truth();
            let o = truth.orientation;
            let imu = ImuSample::new(&cfg.frame, [o.x, o.y, o.z, o.w], truth.gyro, truth.accel);
            rec.write_imu_to(topics::IMU_TRUTH, t, &imu)?;
        }

        // The feet: the true contact wrench, the FSR board (raw counts and forces) and its centre of pressure.
        for (k, f) in model.feet.iter().enumerate() {
            let foot = Foot::from_name(&f.name);
            let frame = model
                .config
                .sensor
                .fsr
                .foot
                .iter()
                .find(|c| c.name == f.name)
                .map(|c| c.frame.as_str())
                .unwrap_or(f.name.as_str());
            let c = &sim.foot_contacts()[k];
            rec.write_foot_wrench(t, &foot, frame, c.force, c.torque)?;
            if let Some(r) = sim.fsr().get(k) {
                rec.write_foot_fsr(t, &foot, frame, &r.raw, &r.forces)?;
                rec.write_foot_cop(t, &foot, frame, r.cop)?;
            }
        }

        // The true poses.
        let d = &model.description;
        let mut tf = vec![transform_record(
            "world",
            &d.bodies[0].name,
            sim.body_pose(0),
        )];
        for j in &d.joints {
            let parent_from_child = sim.body_pose(j.parent).inverse() * sim.body_pose(j.child);
            tf.push(transform_record(
                &d.bodies[j.parent].name,
                &d.bodies[j.child].name,
                parent_from_child,
            ));
        }
        // The ball: its pose in /tf (for the scene's ball entity) and its state on /ball.
        if let Ok(b) = sim.ball_state() {
            let pose = sim.ball_pose().expect("a sim with a ball state has a ball");
            tf.push(transform_record("world", crate::scene::BALL_FRAME, pose));
            let q = pose.rotation;
            rec.write_ball(
                t,
                b.position.to_array(),
                [q.x, q.y, q.z, q.w],
                b.velocity.to_array(),
                b.angular_velocity.to_array(),
            )?;
        }
        rec.write_tf(t, &tf)?;
        Ok(())
    }
}

/// The CM730 registers of `/imu/raw`, in order: the raw gyro channels then the raw accelerometer channels
/// (board channel order, `[sensor.imu] gyro_raw_axes` / `accel_raw_axes` map them to the SI axes).
const IMU_RAW_NAMES: [&str; 6] = [
    "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
];

/// Fixed frames (massless links) relative to their parent link.
fn static_transforms(sim: &Sim) -> Vec<TransformRecord> {
    let d = &sim.model().description;
    let mut names: Vec<&String> = d.frames.keys().collect();
    names.sort();
    let mut out = Vec::new();
    for name in names {
        let f = d.frames[name];
        let body = &d.bodies[f.body];
        if &body.name == name {
            continue;
        }
        out.push(transform_record(&body.name, name, f.body_from_frame));
    }
    out
}
