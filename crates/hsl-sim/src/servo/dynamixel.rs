//! The servo: firmware loop and drive train of one Dynamixel MX.

use std::collections::VecDeque;

use super::registers::{POSITION_MAX, decode_signed_1024, encode_signed_1024};
use super::{RegisterWriter, Registers, ServoError, ServoParams};
use crate::config::RobotConfig;

/// The servo's torque on its joint over the coming step, affine in the joint velocity q̇ [rad/s]:
/// `τ(q̇) = torque − damping · q̇ − coulomb · sign(q̇)` [N m].
///
/// Apply `damping` implicitly (the engine's per-DoF joint damping) and `coulomb` as a bounded force opposing the
/// velocity (e.g. a velocity motor with target 0 and maximum force `coulomb`). All values are in the joint's
/// frame (positive = increasing q).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ServoOutput {
    /// Everything but the velocity-proportional and Coulomb terms, evaluated at the start of the step [N m].
    pub torque: f64,
    /// Velocity-proportional damping: back-EMF (the instantaneous part of it with inductance) plus viscous
    /// friction [N m s/rad].
    pub damping: f64,
    /// Dry-friction bound [N m]: Coulomb plus the Stribeck term at the start-of-step velocity.
    pub coulomb: f64,
}

impl ServoOutput {
    /// The total torque at joint velocity `qdot` [rad/s] [N m] (Coulomb friction taken as 0 at `qdot == 0`,
    /// where it is really a bounded reaction).
    pub fn torque_at(&self, qdot: f64) -> f64 {
        let c = if qdot > 0.0 {
            self.coulomb
        } else if qdot < 0.0 {
            -self.coulomb
        } else {
            0.0
        };
        self.torque - self.damping * qdot - c
    }
}

/// One Dynamixel MX servo: registers, firmware state and motor state. See the [module docs](super).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Servo {
    params: ServoParams,
    /// What the controller sees: written commands and the present values.
    bus: Registers,
    /// Command snapshots waiting for the latency to pass: (time written [s], registers).
    pending: VecDeque<(f64, Registers)>,
    /// The last snapshot pushed to `pending` (command registers only).
    last_pushed: Option<Registers>,
    /// The commands the firmware uses.
    active: Registers,
    started: bool,
    /// Time of the first call [s].
    t0: f64,
    /// Firmware ticks run so far.
    ticks_run: u64,
    /// Ramped setpoint [ticks].
    setpoint: f64,
    /// Integral of the error [tick s].
    integral: f64,
    /// Error at the previous tick [ticks].
    prev_error: f64,
    /// Held PWM, in the ticks' direction [PWM units].
    pwm: f64,
    /// Motor current, in the ticks' direction [A].
    current: f64,
    /// Time [s], angle [rad] and interval [s] of the previous call.
    last_t: f64,
    last_q: f64,
    last_h: f64,
    /// Backlash: motor angle / N − output angle, joint frame [rad], within ±backlash/2.
    gap: f64,
    /// Backlash: output-referred rotor speed while the gap is open [rad/s].
    rotor_speed: f64,
    /// Whether the gears are in contact.
    engaged: bool,
    last_output: ServoOutput,
}

impl Servo {
    /// A servo at power-on: torque on, goal 2048, the default gains of `params`. Checks the parameters.
    pub fn new(params: ServoParams) -> Result<Servo, ServoError> {
        params.validate()?;
        let regs = Registers::power_on(
            params.default_p_gain,
            params.default_i_gain,
            params.default_d_gain,
        );
        Ok(Servo {
            params,
            bus: regs,
            pending: VecDeque::new(),
            last_pushed: None,
            active: regs,
            started: false,
            t0: 0.0,
            ticks_run: 0,
            setpoint: 2048.0,
            integral: 0.0,
            prev_error: 0.0,
            pwm: 0.0,
            current: 0.0,
            last_t: 0.0,
            last_q: 0.0,
            last_h: 0.0,
            gap: 0.0,
            rotor_speed: 0.0,
            engaged: true,
            last_output: ServoOutput::default(),
        })
    }

    /// One servo per joint of `config`, in the order of [`RobotConfig::joints`].
    pub fn all_from_config(config: &RobotConfig) -> Result<Vec<Servo>, ServoError> {
        config
            .joints
            .iter()
            .map(|j| Servo::new(ServoParams::from_config(config, j)?))
            .collect()
    }

    /// Back to power-on: registers, firmware and motor state (the parameters stay).
    pub fn reset(&mut self) {
        let params = self.params.clone();
        *self = Servo::new(params).expect("parameters were validated by Servo::new");
    }

    /// The parameters.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// The registers as the controller reads them (commands written and present values).
    pub fn registers(&self) -> &Registers {
        &self.bus
    }

    /// Range-checked register writes; the firmware sees them at its first tick at or after the next
    /// [`Servo::update`] time plus the command latency.
    pub fn registers_mut(&mut self) -> RegisterWriter<'_> {
        RegisterWriter {
            registers: &mut self.bus,
            joint: &self.params.joint,
        }
    }

    /// Writes the goal position of a joint angle `q` [rad] (rounded to the nearest tick), clamped to the
    /// angle limits as the firmware clamps it. A NaN or infinite `q` is [`ServoError::NonFiniteGoal`], one
    /// outside the servo's 0..=4095 ticks [`ServoError::GoalAngleOutOfRange`].
    pub fn set_goal_rad(&mut self, q: f64) -> Result<(), ServoError> {
        let ticks = self.goal_ticks_for_rad(q)?;
        self.registers_mut().set_goal_position(ticks)
    }

    /// The goal-position register value [ticks] that [`Servo::set_goal_rad`] would write for `q` [rad]
    /// (before the angle limits clamp it), or the error it would return; changes nothing.
    pub fn goal_ticks_for_rad(&self, q: f64) -> Result<i64, ServoError> {
        if !q.is_finite() {
            return Err(ServoError::NonFiniteGoal {
                joint: self.params.joint.clone(),
                q,
            });
        }
        let ticks = self.params.tick_map.ticks_from_rad(q).round();
        if !(ticks >= 0.0 && ticks <= f64::from(POSITION_MAX)) {
            return Err(ServoError::GoalAngleOutOfRange {
                joint: self.params.joint.clone(),
                q,
                ticks: ticks as i64,
                max: POSITION_MAX.into(),
            });
        }
        Ok(ticks as i64)
    }

    /// Whether `ticks` may be written to the goal-position register (0..=4095): the error of
    /// `registers_mut().set_goal_position(ticks)` without writing it.
    pub fn check_goal_ticks(&self, ticks: i64) -> Result<(), ServoError> {
        if (0..=i64::from(POSITION_MAX)).contains(&ticks) {
            Ok(())
        } else {
            Err(ServoError::RegisterOutOfRange {
                joint: self.params.joint.clone(),
                register: "goal_position",
                value: ticks,
                unit: "ticks",
                min: 0,
                max: POSITION_MAX.into(),
            })
        }
    }

    /// Present position [ticks].
    pub fn present_position(&self) -> u16 {
        self.bus.present_position
    }

    /// Present position as a joint angle [rad] (quantised).
    pub fn present_position_rad(&self) -> f64 {
        self.params
            .tick_map
            .rad_from_ticks(f64::from(self.bus.present_position))
    }

    /// Present speed register [0.114 rpm units, 0..=1023 CCW, 1024..=2047 CW].
    pub fn present_speed(&self) -> u16 {
        self.bus.present_speed
    }

    /// Present speed as a joint velocity [rad/s] (quantised to the speed unit).
    pub fn present_speed_rad_s(&self) -> f64 {
        decode_signed_1024(self.bus.present_speed) as f64
            * self.params.speed_unit
            * self.params.tick_map.direction
    }

    /// Present load register [about 0.1 % of stall torque, 0..=1023 CCW, 1024..=2047 CW].
    pub fn present_load(&self) -> u16 {
        self.bus.present_load
    }

    /// Present load as a signed fraction of the stall torque in the joint frame [-].
    pub fn present_load_fraction(&self) -> f64 {
        decode_signed_1024(self.bus.present_load) as f64
            * self.params.load_unit
            * self.params.tick_map.direction
    }

    /// Moving flag.
    pub fn moving(&self) -> bool {
        self.bus.moving
    }

    /// The held PWM in the joint frame [PWM units, ±pwm_max].
    pub fn pwm(&self) -> f64 {
        self.pwm * self.params.tick_map.direction
    }

    /// The motor current in the joint frame [A].
    pub fn current(&self) -> f64 {
        self.current * self.params.tick_map.direction
    }

    /// The ramped setpoint the PID tracks [ticks].
    pub fn setpoint_ticks(&self) -> f64 {
        self.setpoint
    }

    /// Number of firmware ticks run so far.
    pub fn firmware_ticks(&self) -> u64 {
        self.ticks_run
    }

    /// The output of the last [`Servo::update`].
    pub fn last_output(&self) -> ServoOutput {
        self.last_output
    }

    /// Advances the servo to time `t` [s], the start of the coming physics step, with the joint at angle `q`
    /// [rad] and velocity `qdot` [rad/s]; returns its torque law over that step.
    ///
    /// Runs every firmware tick due in (previous call, `t`], integrates the motor current (with inductance) and
    /// the backlash gap over the interval since the previous call using `qdot` as the velocity over it. A time
    /// that is not after the previous call runs nothing and returns the torque law again.
    pub fn update(&mut self, t: f64, q: f64, qdot: f64) -> ServoOutput {
        let period = self.params.period();
        let h = if self.started { t - self.last_t } else { 0.0 };
        if !self.started {
            self.started = true;
            self.t0 = t;
            self.last_t = t;
            self.last_q = q;
            self.last_h = period;
        } else if h > 0.0 {
            self.advance_motor(h, qdot);
        }
        let commands = self.bus.commands();
        if self.last_pushed != Some(commands) {
            self.pending.push_back((t, commands));
            self.last_pushed = Some(commands);
        }
        let eps = 1e-6 * period;
        loop {
            let tick_t = self.t0 + self.ticks_run as f64 * period;
            if tick_t > t + eps {
                break;
            }
            let q_k = if h > 0.0 && tick_t < t {
                self.last_q + (q - self.last_q) * ((tick_t - self.last_t) / h).clamp(0.0, 1.0)
            } else {
                q
            };
            self.firmware_tick(tick_t, q_k, qdot);
            self.ticks_run += 1;
        }
        if h > 0.0 {
            self.last_h = h;
        }
        self.last_t = self.last_t.max(t);
        self.last_q = q;
        self.last_output = self.output(qdot);
        self.last_output
    }

    /// [`Servo::update`] and then the total torque at `qdot` [N m] (a convenience for tests).
    pub fn torque_at(&mut self, t: f64, q: f64, qdot: f64) -> f64 {
        self.update(t, q, qdot).torque_at(qdot)
    }

    /// Drive voltage in the ticks' direction [V]: the duty cycle `pwm / pwm_max`, capped at `max_duty`, times
    /// the supply voltage.
    fn voltage(&self) -> f64 {
        if self.active.torque_enable {
            let p = &self.params;
            let duty = (self.pwm / f64::from(p.pwm_max)).clamp(-p.max_duty, p.max_duty);
            duty * p.supply_voltage
        } else {
            0.0
        }
    }

    /// The duty cycle the H-bridge applies, in the joint frame [-, ±max_duty] (0 with torque off).
    pub fn duty(&self) -> f64 {
        self.voltage() / self.params.supply_voltage * self.params.tick_map.direction
    }

    /// Motor speed in the ticks' direction [rad/s, motor side] for joint velocity `qdot` [rad/s].
    fn motor_speed(&self, qdot: f64) -> f64 {
        let output_speed = if self.engaged { qdot } else { self.rotor_speed };
        self.params.gear_ratio * self.params.tick_map.direction * output_speed
    }

    /// Integrates the current and the backlash gap over `h` [s] with `qdot` [rad/s] over the interval.
    fn advance_motor(&mut self, h: f64, qdot: f64) {
        let p = &self.params;
        if p.backlash > 0.0 && !self.engaged {
            let b_emf = p.back_emf_damping();
            let drive = p.torque_per_volt() * self.voltage() * p.tick_map.direction;
            let j = p.armature();
            let w0 = self.rotor_speed;
            let (w1, mean) = if j > 0.0 {
                let ss = drive / b_emf;
                let a = b_emf / j;
                let decay = (-a * h).exp();
                (
                    ss + (w0 - ss) * decay,
                    ss + (w0 - ss) * (1.0 - decay) / (a * h),
                )
            } else {
                // No rotor inertia: the gap closes at once.
                (
                    qdot + drive.signum() * f64::INFINITY,
                    f64::INFINITY * drive.signum(),
                )
            };
            self.rotor_speed = w1;
            let half = 0.5 * p.backlash;
            let g = self.gap + (mean - qdot) * h;
            if g.is_nan() || g.abs() >= half {
                self.gap = if g.is_nan() { 0.0 } else { half * g.signum() };
                self.engaged = true;
                self.rotor_speed = qdot;
            } else {
                self.gap = g;
            }
        }
        let p = &self.params;
        let v = self.voltage();
        let i_ss = if self.active.torque_enable {
            (v - p.back_emf_constant * self.motor_speed(qdot)) / p.resistance
        } else {
            0.0
        };
        let tau_e = p.electrical_time_constant();
        self.current = if tau_e > 0.0 {
            i_ss + (self.current - i_ss) * (-h / tau_e).exp()
        } else {
            i_ss
        };
    }

    /// The torque law over the coming step.
    fn output(&mut self, qdot: f64) -> ServoOutput {
        let p = &self.params;
        let dir = p.tick_map.direction;
        let b_emf = p.back_emf_damping();
        // The dry-friction bound at the velocity of the start of the step (Stribeck: larger near rest).
        let coulomb = p.dry_friction(qdot);
        if !self.active.torque_enable {
            self.current = 0.0;
            return ServoOutput {
                torque: 0.0,
                damping: p.viscous_friction,
                coulomb,
            };
        }
        let v = self.voltage();
        let tau_e = p.electrical_time_constant();
        let phi = if tau_e > 0.0 {
            let x = self.last_h / tau_e;
            if x > 1e-9 {
                (1.0 - (-x).exp()) / x
            } else {
                1.0
            }
        } else {
            0.0
        };
        let kt_n = p.gear_ratio * p.torque_constant;
        let torque = dir * kt_n * ((1.0 - phi) * v / p.resistance + phi * self.current);
        let damping = (1.0 - phi) * b_emf + p.viscous_friction;
        if p.backlash > 0.0 {
            // Contact side: the drive (at the present velocity) pushes into the side the gap rests on.
            let drive = torque - (1.0 - phi) * b_emf * qdot;
            let half = 0.5 * p.backlash;
            if self.engaged {
                let side = if self.gap >= 0.0 { 1.0 } else { -1.0 };
                if drive * side < 0.0 {
                    self.engaged = false;
                    self.rotor_speed = qdot;
                    self.gap = side * half;
                }
            }
            if !self.engaged {
                return ServoOutput {
                    torque: 0.0,
                    damping: p.viscous_friction,
                    coulomb,
                };
            }
        }
        ServoOutput {
            torque,
            damping,
            coulomb,
        }
    }

    /// One firmware tick at time `tick_t` [s] with the joint at `q` [rad] moving at `qdot` [rad/s].
    fn firmware_tick(&mut self, tick_t: f64, q: f64, qdot: f64) {
        let latency = self.params.command_latency;
        let eps = 1e-6 * self.params.period();
        while let Some(&(written, regs)) = self.pending.front() {
            if written + latency <= tick_t + eps {
                self.active = regs;
                self.pending.pop_front();
            } else {
                break;
            }
        }
        let p = &self.params;
        let ticks_per_rev = p.tick_map.ticks_per_revolution;
        let reading = p
            .tick_map
            .ticks_from_rad(q)
            .round()
            .rem_euclid(ticks_per_rev);
        let dt = p.period();
        let goal = f64::from(self.active.goal_position);
        if self.ticks_run == 0 || !self.active.torque_enable {
            self.setpoint = reading;
            self.prev_error = 0.0;
            self.integral = 0.0;
        }
        if self.active.torque_enable {
            if self.active.moving_speed == 0 {
                self.setpoint = goal;
            } else {
                let step = f64::from(self.active.moving_speed) * p.speed_unit
                    / p.tick_map.rad_per_tick()
                    * dt;
                self.setpoint += (goal - self.setpoint).clamp(-step, step);
            }
            let pwm_max = f64::from(p.pwm_max);
            let error = self.setpoint - reading;
            let ki = f64::from(self.active.i_gain) * p.i_gain_scale;
            if ki > 0.0 {
                let bound = pwm_max / ki;
                self.integral = (self.integral + error * dt).clamp(-bound, bound);
            } else {
                self.integral = 0.0;
            }
            let kp = f64::from(self.active.p_gain) * p.p_gain_scale;
            let kd = f64::from(self.active.d_gain) * p.d_gain_scale;
            let derivative = (error - self.prev_error) / dt;
            self.prev_error = error;
            let limit = f64::from(self.active.torque_limit) / 1023.0 * pwm_max;
            self.pwm = (kp * error + ki * self.integral + kd * derivative).clamp(-limit, limit);
        } else {
            self.pwm = 0.0;
        }
        // Present values, as the firmware reports them.
        let dir = p.tick_map.direction;
        let speed_units = (qdot * dir / p.speed_unit).round() as i64;
        let v = self.voltage();
        let current = if p.inductance > 0.0 {
            self.current
        } else if self.active.torque_enable {
            (v - p.back_emf_constant * self.motor_speed(qdot)) / p.resistance
        } else {
            0.0
        };
        let load_fraction = p.gear_ratio * p.torque_constant * current / p.stall_torque;
        let load_units = (load_fraction / p.load_unit).round() as i64;
        self.bus.present_position = reading as u16;
        self.bus.present_speed = encode_signed_1024(speed_units);
        self.bus.present_load = encode_signed_1024(load_units);
        self.bus.moving = self.active.torque_enable
            && (self.setpoint != goal || (goal - reading).abs() > p.moving_threshold_ticks);
    }
}
