//! Runs the servo models (firmware + motor) and turns their output into joint drives.

use crate::SimError;
use crate::model::Model;
use crate::servo::{Servo, ServoParams};
use crate::sim::{JointDrive, JointState};

/// The servos of a simulation: one per configured joint, `None` for passive joints.
pub(crate) struct ServoBank {
    pub(crate) servos: Vec<Option<Servo>>,
}

impl ServoBank {
    /// Servos in their power-on state (torque enabled, goal = centre = q 0), running at the
    /// model's servo rate, with the model's parameter set and supply voltage.
    pub(crate) fn new(model: &Model) -> Result<Self, SimError> {
        let mut servos = Vec::with_capacity(model.num_joints());
        for (j, p) in model.description.joints.iter().zip(&model.joint_params) {
            if p.servo.is_none() {
                servos.push(None);
                continue;
            }
            let jc = model
                .config
                .joint(&j.name)
                .ok_or_else(|| SimError::ConfigMismatch(format!("no joint `{}`", j.name)))?;
            let mut params =
                ServoParams::from_config_as(&model.config, jc, model.options.servo_model)?;
            params.rate = model.options.servo_rate;
            if let Some(v) = model.options.supply_voltage {
                params.supply_voltage = v;
            }
            let mut s = Servo::new(params)?;
            // The EEPROM angle limits as a team sets them on its robot: the joint's range (the URDF
            // limits, in ticks, rounded inward), so a goal beyond the range is clamped to it as the
            // firmware clamps it. A joint without limits keeps the factory 0..4095.
            if let Some((cw, ccw)) = j.limits.and_then(|l| angle_limits(&s, l)) {
                s.registers_mut().set_angle_limits(cw, ccw)?;
            }
            // Power on with torque enabled, holding the zero pose.
            s.registers_mut().set_torque_enable(true);
            s.set_goal_rad(0.0)?;
            servos.push(Some(s));
        }
        Ok(ServoBank { servos })
    }

    /// Advances every servo to time `t` [s] with the joint states at `t` (`state(i)` of joint `i`,
    /// read only for servo-driven joints), and writes the drives for the coming physics step. The
    /// servo runs its firmware ticks at its own rate.
    pub(crate) fn update(
        &mut self,
        t: f64,
        state: impl Fn(usize) -> JointState,
        drives: &mut [JointDrive],
    ) {
        for (i, s) in self.servos.iter_mut().enumerate() {
            if let Some(s) = s {
                let JointState {
                    position, velocity, ..
                } = state(i);
                let out = s.update(t, position, velocity);
                drives[i] = JointDrive {
                    torque: out.torque,
                    damping: out.damping,
                    coulomb: out.coulomb,
                };
            }
        }
    }
}

/// The CW/CCW angle limit registers [ticks] of a joint range `(lower, upper)` [rad]: the range's ends in
/// ticks rounded inward (the goal never leaves the range), within 0..=4095. `None` for a range that
/// maps to less than one tick or is not finite.
fn angle_limits(s: &Servo, (lower, upper): (f64, f64)) -> Option<(u16, u16)> {
    let map = &s.params().tick_map;
    let (a, b) = (map.ticks_from_rad(lower), map.ticks_from_rad(upper));
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    let max = f64::from(crate::servo::POSITION_MAX);
    let cw = a.min(b).ceil().clamp(0.0, max);
    let ccw = a.max(b).floor().clamp(0.0, max);
    (cw < ccw).then_some((cw as u16, ccw as u16))
}
