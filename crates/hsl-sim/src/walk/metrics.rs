//! What a walk did, measured on the simulated robot against the engine's plan.

use hsl_motion::{Gait, MotionOutput, Support};
use rapier3d_f64::math::Vector;

use crate::Sim;
use crate::config::Side;
use crate::fall::FallDetector;

/// A foot carries the robot above this normal force [N] (the loaded stance foot).
pub const LOADED: f64 = 30.0;
/// A swinging foot has left the floor below this normal force [N].
pub const LIFTED_OFF: f64 = 1.0;
/// A swinging foot has touched down above this normal force [N].
pub const TOUCHED_DOWN: f64 = 10.0;
/// A leg servo is near its limit above this fraction of its stall torque [-].
pub const NEAR_STALL: f64 = 0.9;
/// Below this total normal force [N] the robot is not standing on anything: its COP is outside every sole.
pub const AIRBORNE: f64 = 5.0;
/// A touchdown later than this after the planned one is not searched for [s].
const TOUCHDOWN_WINDOW: f64 = 0.3;
/// A touchdown is on time within this of the plan, either way [s] (the 20 ms).
pub const TOUCHDOWN_ON_TIME: f64 = 0.02;

/// Whether a touchdown `delay` [s] (simulated time minus planned, both read from [`Sim::time`], steps × dt) is
/// within [`TOUCHDOWN_ON_TIME`]. The delay is a whole number of physics steps, but the clock's rounding leaves
/// it off (5.149 − 5.129 s reads 0.020000000000000462 s): a nanosecond of slack keeps a touchdown exactly
/// 20 ms off on time whatever the rounding, and moves nothing else (steps are ≥ 1 µs).
pub fn on_time(delay: f64) -> bool {
    delay.abs() <= TOUCHDOWN_ON_TIME + 1e-9
}
/// The feet in [`MotionOutput`] order (0 = right, 1 = left).
const FEET: [(Side, &str); 2] = [(Side::Right, "r_sole"), (Side::Left, "l_sole")];

/// One swing of one foot, from the plan lifting it until the simulated foot is down again.
#[derive(Debug, Clone, Copy)]
struct Swing {
    /// Highest planned sole height [m].
    planned_peak: f64,
    /// Highest simulated sole height above where it stood [m].
    peak: f64,
    /// Whether the simulated foot left the floor.
    lifted: bool,
    /// When the plan put the foot down [s].
    planned_end: Option<f64>,
    /// When the simulated foot touched down [s].
    touchdown: Option<f64>,
}

/// A loaded stance of one foot, measured.
#[derive(Debug, Clone, Copy)]
struct Stance {
    /// Where and at what yaw the foot stood when it became the loaded stance foot [m, rad].
    xy: (f64, f64),
    yaw: f64,
    /// The largest distance from there and |yaw change| since [m, rad].
    moved: f64,
    turned: f64,
}

/// The measurements of a walk, updated every physics step from the walk's start until a fall (the
/// summary's displacement is the chest's at the end, fallen or not; its heading and the rest stop at the fall).
#[derive(Debug, Clone)]
pub struct WalkMetrics {
    falls: FallDetector,
    start_time: f64,
    /// Chest position [m] and yaw [rad] at the start, world frame.
    start: (f64, f64, f64),
    /// Planned chest position [m] and yaw [rad] at the start, odometry frame.
    planned_start: (f64, f64, f64),
    start_steps: u64,
    /// Chest yaw turned since the start, unwrapped (a full turn is 2π), and the last yaw [rad].
    turned: (f64, f64),
    /// The same of the plan [rad].
    planned_turned: (f64, f64),
    ground_z: [f64; 2],
    leg_joints: Vec<(usize, f64)>,
    fell_at: Option<f64>,
    /// Each foot's loaded stance so far: where and at what yaw it started, the largest distance and the
    /// largest |yaw change| since [m, rad].
    stance: [Option<Stance>; 2],
    slips: Vec<f64>,
    yaw_slips: Vec<f64>,
    swing: [Option<Swing>; 2],
    lifts: Vec<(f64, f64)>,
    delays: Vec<f64>,
    swings: u64,
    steps: u64,
    near_stall_steps: u64,
    near_stall_by_joint: Vec<u64>,
    /// The soles' contact rectangles, [x_min, x_max, y_min, y_max] in the sole frame [m] (in `FEET` order).
    soles: [Option<[f64; 4]>; 2],
    /// Physics steps of planned single support, and those with the measured COP inside the stance sole.
    single_support_steps: u64,
    cop_inside_steps: u64,
}

/// The contact rectangle of a foot: the extent, in its sole frame, of the lowest face of its body's collision
/// shapes (the points within 1 mm of the lowest), [x_min, x_max, y_min, y_max] [m].
fn sole_rectangle(sim: &Sim, side: Side) -> Option<[f64; 4]> {
    let model = sim.model();
    let foot = model.feet.iter().find(|f| f.side == side)?;
    let body = &model.description.bodies[foot.sole.body];
    let sole_from_body = foot.sole.body_from_frame.inverse();
    let points: Vec<_> = body
        .collisions
        .iter()
        .flat_map(|c| {
            crate::model::shape_points(&c.shape)
                .into_iter()
                .map(move |p| (sole_from_body * c.pose).transform_point(p))
        })
        .collect();
    let z_min = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let mut r = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in points.iter().filter(|p| p.z < z_min + 1e-3) {
        r = [r[0].min(p.x), r[1].max(p.x), r[2].min(p.y), r[3].max(p.y)];
    }
    (r[0] < r[1] && r[2] < r[3]).then_some(r)
}

fn yaw_of(r: &rapier3d_f64::math::Rotation) -> f64 {
    let fwd = *r * Vector::X;
    fwd.y.atan2(fwd.x)
}

fn planned_pose(out: &MotionOutput) -> (f64, f64, f64) {
    let t = &out.odom_from_chest;
    let fwd = t.rotation * nalgebra::Vector3::x();
    (t.translation.x, t.translation.y, fwd.y.atan2(fwd.x))
}

fn median(v: &[f64]) -> Option<f64> {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(v.len() / 2).copied()
}

/// The angle `a` wrapped into (−π, π] [rad].
fn wrap(a: f64) -> f64 {
    hsl_motion::wrap(a)
}

impl WalkMetrics {
    /// Starts measuring now: `out` is the engine's last tick, `leg_joints` the model indices of the leg servos.
    pub fn start(sim: &Sim, out: &MotionOutput, leg_joints: &[usize]) -> WalkMetrics {
        let root = sim.body_pose(0);
        let ground_z = FEET.map(|(_, f)| sim.frame_pose(f).map_or(0.0, |p| p.translation.z));
        let leg_joints: Vec<(usize, f64)> = leg_joints
            .iter()
            .filter_map(|&j| sim.servo(j).map(|s| (j, s.params().stall_torque)))
            .collect();
        WalkMetrics {
            falls: FallDetector::new(sim),
            start_time: sim.time(),
            start: (
                root.translation.x,
                root.translation.y,
                yaw_of(&root.rotation),
            ),
            planned_start: planned_pose(out),
            turned: (0.0, yaw_of(&root.rotation)),
            planned_turned: (0.0, planned_pose(out).2),
            start_steps: out.steps,
            ground_z,
            near_stall_by_joint: vec![0; leg_joints.len()],
            leg_joints,
            fell_at: None,
            stance: [None; 2],
            slips: Vec::new(),
            yaw_slips: Vec::new(),
            swing: [None; 2],
            lifts: Vec::new(),
            delays: Vec::new(),
            swings: 0,
            steps: 0,
            near_stall_steps: 0,
            soles: FEET.map(|(side, _)| sole_rectangle(sim, side)),
            single_support_steps: 0,
            cop_inside_steps: 0,
        }
    }

    /// Whether the measured centre of pressure of both feet together lies inside the stance sole `i`'s
    /// contact rectangle (at the sole's simulated pose); false when nothing carries the robot.
    fn cop_inside(&self, sim: &Sim, i: usize) -> bool {
        let (mut f_sum, mut c) = (0.0, Vector::ZERO);
        for (side, frame) in FEET {
            let (Some(contact), Some(pose)) = (sim.foot_contact(side), sim.frame_pose(frame))
            else {
                continue;
            };
            if let Some([x, y]) = contact.cop {
                let f = contact.normal_force();
                c += f * pose.transform_point(Vector::new(x, y, 0.0));
                f_sum += f;
            }
        }
        let (Some(r), Some(pose)) = (self.soles[i], sim.frame_pose(FEET[i].1)) else {
            return false;
        };
        if f_sum < AIRBORNE {
            return false;
        }
        let p = pose.inverse_transform_point(c / f_sum);
        (r[0]..=r[1]).contains(&p.x) && (r[2]..=r[3]).contains(&p.y)
    }

    /// Takes in the physics step just made; `out` is the engine's tick in effect over it.
    pub fn update(&mut self, sim: &Sim, out: &MotionOutput) {
        let t = sim.time();
        // After a fall the feet and servos say nothing about the gait: the measurement stops there.
        if self.fell_at.is_some() {
            return;
        }
        if self.falls.fell(sim) {
            self.fell_at = Some(t - self.start_time);
            return;
        }
        self.steps += 1;
        for (turned, yaw) in [
            (&mut self.turned, yaw_of(&sim.body_pose(0).rotation)),
            (&mut self.planned_turned, planned_pose(out).2),
        ] {
            turned.0 += wrap(yaw - turned.1);
            turned.1 = yaw;
        }
        let mut near = false;
        for (k, &(j, stall)) in self.leg_joints.iter().enumerate() {
            if sim.joint_state(j).effort.abs() > NEAR_STALL * stall {
                self.near_stall_by_joint[k] += 1;
                near = true;
            }
        }
        self.near_stall_steps += near as u64;
        let stance = match out.support {
            Support::Right => Some(0),
            Support::Left => Some(1),
            Support::Double => None,
        };
        if let Some(i) = stance {
            self.single_support_steps += 1;
            self.cop_inside_steps += self.cop_inside(sim, i) as u64;
        }
        for (i, (side, frame)) in FEET.iter().enumerate() {
            let Some(p) = sim.frame_pose(frame) else {
                continue;
            };
            let force = sim.foot_contact(*side).map_or(0.0, |c| c.normal_force());
            let xy = (p.translation.x, p.translation.y);
            let height = p.translation.z - self.ground_z[i];
            let planned_height = out.odom_from_sole[i].translation.z;
            let role = match (out.support, i) {
                (Support::Right, 0) | (Support::Left, 1) => Some(true),
                (Support::Right, _) | (Support::Left, _) => Some(false),
                (Support::Double, _) => None,
            };
            // Stance slip: how far a loaded stance foot moved over its single support, and turned.
            let yaw = yaw_of(&p.rotation);
            if role == Some(true) && force > LOADED {
                let s = self.stance[i].get_or_insert(Stance {
                    xy,
                    yaw,
                    moved: 0.0,
                    turned: 0.0,
                });
                s.moved = s
                    .moved
                    .max(((xy.0 - s.xy.0).powi(2) + (xy.1 - s.xy.1).powi(2)).sqrt());
                s.turned = s.turned.max(wrap(yaw - s.yaw).abs());
            } else if role != Some(true)
                && let Some(s) = self.stance[i].take()
            {
                self.slips.push(s.moved);
                self.yaw_slips.push(s.turned);
            }
            // Swing: lift reached against the plan's, touchdown against the plan's.
            if role == Some(false) && self.swing[i].is_none_or(|s| s.planned_end.is_some()) {
                if let Some(s) = self.swing[i].take() {
                    self.finish_swing(s);
                }
                self.swing[i] = Some(Swing {
                    planned_peak: 0.0,
                    peak: 0.0,
                    lifted: false,
                    planned_end: None,
                    touchdown: None,
                });
            }
            let Some(s) = self.swing[i].as_mut() else {
                continue;
            };
            if role == Some(false) {
                s.planned_peak = s.planned_peak.max(planned_height);
                s.peak = s.peak.max(height);
            } else if s.planned_end.is_none() {
                s.planned_end = Some(t);
            }
            if force < LIFTED_OFF {
                s.lifted = true;
            } else if s.lifted && force > TOUCHED_DOWN && s.touchdown.is_none() {
                s.touchdown = Some(t);
            }
            let done = match (s.planned_end, s.touchdown) {
                (Some(_), Some(_)) => true,
                (Some(end), None) => t - end > TOUCHDOWN_WINDOW,
                _ => false,
            };
            if done {
                let s = *s;
                self.swing[i] = None;
                self.finish_swing(s);
            }
        }
    }

    fn finish_swing(&mut self, s: Swing) {
        self.swings += 1;
        self.lifts.push((s.peak, s.planned_peak));
        if let (Some(end), Some(down)) = (s.planned_end, s.touchdown) {
            self.delays.push(down - end);
        }
    }

    /// The summary of the walk so far; `out` is the engine's last tick.
    pub fn summary(
        &self,
        sim: &Sim,
        out: &MotionOutput,
        gait: Gait,
        leg_p_gain: u8,
    ) -> WalkSummary {
        let root = sim.body_pose(0);
        let (x0, y0, yaw0) = self.start;
        let (dx, dy) = (root.translation.x - x0, root.translation.y - y0);
        let (c, s) = (yaw0.cos(), yaw0.sin());
        let displacement = [c * dx + s * dy, -s * dx + c * dy];
        let heading = self.turned.0;
        let (px0, py0, pyaw0) = self.planned_start;
        let (px, py, _) = planned_pose(out);
        let (pc, ps) = (pyaw0.cos(), pyaw0.sin());
        let (pdx, pdy) = (px - px0, py - py0);
        let planned_displacement = [pc * pdx + ps * pdy, -ps * pdx + pc * pdy];
        let planned_heading = self.planned_turned.0;
        // The position error in the start frame, split along and across the planned final heading.
        let e = [
            displacement[0] - planned_displacement[0],
            displacement[1] - planned_displacement[1],
        ];
        let lateral_drift = -planned_heading.sin() * e[0] + planned_heading.cos() * e[1];
        let seconds = sim.time() - self.start_time;
        let distance = displacement[0].hypot(displacement[1]);
        let ratios: Vec<f64> = self
            .lifts
            .iter()
            .filter(|(_, p)| *p > 1e-3)
            .map(|(m, p)| m / p)
            .collect();
        let worst = self
            .near_stall_by_joint
            .iter()
            .enumerate()
            .max_by_key(|(_, n)| **n)
            .filter(|(_, n)| **n > 0)
            .map(|(k, &n)| {
                let j = self.leg_joints[k].0;
                (
                    sim.model().description.joints[j].name.clone(),
                    n as f64 / self.steps.max(1) as f64,
                )
            });
        WalkSummary {
            gait,
            leg_p_gain,
            seconds,
            displacement,
            distance,
            mean_speed: if seconds > 0.0 {
                distance / seconds
            } else {
                0.0
            },
            planned_displacement,
            lateral_drift,
            heading,
            heading_error: heading - planned_heading,
            footsteps: out.steps - self.start_steps,
            fell_at: self.fell_at,
            stances: self.slips.len(),
            median_slip: median(&self.slips),
            median_yaw_slip: median(&self.yaw_slips),
            swings: self.swings,
            median_lift: median(&self.lifts.iter().map(|l| l.0).collect::<Vec<_>>()),
            median_planned_lift: median(&self.lifts.iter().map(|l| l.1).collect::<Vec<_>>()),
            median_lift_ratio: median(&ratios),
            touchdowns: self.delays.len(),
            median_touchdown_delay: median(&self.delays),
            touchdowns_within_20ms: self.delays.iter().filter(|&&d| on_time(d)).count(),
            near_stall_fraction: self.near_stall_steps as f64 / self.steps.max(1) as f64,
            worst_near_stall: worst,
            single_support_seconds: self.single_support_steps as f64 * sim.model().options.dt,
            cop_in_stance_sole: (self.single_support_steps > 0)
                .then(|| self.cop_inside_steps as f64 / self.single_support_steps as f64),
        }
    }
}

/// What a walk did (SI units). Positions are of the chest, in the frame of its start (x along its heading,
/// y to its left); "planned" is the engine's odometry of its own plan, taken in its start frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkSummary {
    /// The engine.
    pub gait: Gait,
    /// The P gain register of the leg servos [units].
    pub leg_p_gain: u8,
    /// Walk duration measured [s].
    pub seconds: f64,
    /// Chest displacement, forward and left [m].
    pub displacement: [f64; 2],
    /// Its length [m].
    pub distance: f64,
    /// `distance / seconds` [m/s] (0 for a walk that ends where it started, a full circle).
    pub mean_speed: f64,
    /// The plan's chest displacement, forward and left [m].
    pub planned_displacement: [f64; 2],
    /// Position error to the plan across the plan's final heading, left positive [m].
    pub lateral_drift: f64,
    /// Chest yaw turned, counter-clockwise, unwrapped (a full turn is 2π) [rad].
    pub heading: f64,
    /// Yaw turned minus the plan's [rad].
    pub heading_error: f64,
    /// Footsteps the engine completed [1].
    pub footsteps: u64,
    /// When the robot fell, after the start of the walk [s] ([`FallDetector`]).
    pub fell_at: Option<f64>,
    /// Single supports measured with a loaded stance foot (> [`LOADED`]) [1].
    pub stances: usize,
    /// Median over stances of how far the loaded stance foot moved [m].
    pub median_slip: Option<f64>,
    /// Median over stances of how far the loaded stance foot turned about the vertical (its largest |yaw
    /// change|) [rad].
    pub median_yaw_slip: Option<f64>,
    /// Planned swings measured [1].
    pub swings: u64,
    /// Median over swings of the highest sole height reached [m].
    pub median_lift: Option<f64>,
    /// Median over swings of the plan's highest sole height [m].
    pub median_planned_lift: Option<f64>,
    /// Median over swings of reached / planned lift [-].
    pub median_lift_ratio: Option<f64>,
    /// Swings whose foot left the floor (< [`LIFTED_OFF`]) and touched down again (> [`TOUCHED_DOWN`]) [1].
    pub touchdowns: usize,
    /// Median of touchdown time minus the plan's (the end of its single support) [s], late positive.
    pub median_touchdown_delay: Option<f64>,
    /// Touchdowns within 20 ms of the plan [1].
    pub touchdowns_within_20ms: usize,
    /// Fraction of physics steps with a leg servo above [`NEAR_STALL`] of its stall torque [-].
    pub near_stall_fraction: f64,
    /// The leg joint most often near stall and its fraction of steps.
    pub worst_near_stall: Option<(String, f64)>,
    /// Time in the plan's single support [s].
    pub single_support_seconds: f64,
    /// Fraction of that time with the measured centre of pressure (of both feet's contact forces together)
    /// inside the contact rectangle of the plan's stance sole, at its simulated pose [-]; `None` without
    /// single support. The ZMP gait's balance criterion: the robot rests on the foot the plan stands on.
    pub cop_in_stance_sole: Option<f64>,
}

fn mm(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.1} mm", 1e3 * v))
}

impl std::fmt::Display for WalkSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "gait               {} (leg servos P = {})",
            match self.gait {
                Gait::Darwin => "darwin",
                Gait::Zmp => "zmp",
            },
            self.leg_p_gain
        )?;
        writeln!(f, "walked             {:.3} s", self.seconds)?;
        writeln!(
            f,
            "displacement       {:.3} m forward, {:.3} m left (planned {:.3}, {:.3})",
            self.displacement[0],
            self.displacement[1],
            self.planned_displacement[0],
            self.planned_displacement[1]
        )?;
        writeln!(f, "distance           {:.3} m", self.distance)?;
        writeln!(f, "mean speed         {:.3} m/s", self.mean_speed)?;
        writeln!(
            f,
            "lateral drift      {:.3} m (from the plan)",
            self.lateral_drift
        )?;
        writeln!(
            f,
            "heading            {:.1} deg (error {:.1} deg from the plan)",
            self.heading.to_degrees(),
            self.heading_error.to_degrees()
        )?;
        writeln!(f, "footsteps          {}", self.footsteps)?;
        match self.fell_at {
            Some(t) => writeln!(f, "fell               yes, {t:.3} s into the walk")?,
            None => writeln!(f, "fell               no")?,
        }
        writeln!(
            f,
            "stance slip        {} median over {} loaded stances, turned {} median",
            mm(self.median_slip),
            self.stances,
            self.median_yaw_slip
                .map_or("-".to_string(), |r| format!("{:.2} deg", r.to_degrees()))
        )?;
        writeln!(
            f,
            "swing lift         {} of {} planned, median ratio {} over {} swings",
            mm(self.median_lift),
            mm(self.median_planned_lift),
            self.median_lift_ratio
                .map_or("-".into(), |r| format!("{:.0} %", 100.0 * r)),
            self.swings
        )?;
        writeln!(
            f,
            "touchdown delay    {} median, {} of {} touchdowns within 20 ms",
            self.median_touchdown_delay
                .map_or("-".into(), |d| format!("{:.1} ms", 1e3 * d)),
            self.touchdowns_within_20ms,
            self.touchdowns
        )?;
        write!(
            f,
            "near stall         {:.1} % of steps a leg servo > 90 % of stall torque",
            100.0 * self.near_stall_fraction
        )?;
        if let Some((j, frac)) = &self.worst_near_stall {
            write!(f, " (most: {j}, {:.1} %)", 100.0 * frac)?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "COP in stance sole {} of {:.2} s of single support",
            self.cop_in_stance_sole
                .map_or("-".into(), |r| format!("{:.1} %", 100.0 * r)),
            self.single_support_seconds
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_touchdown_exactly_20_ms_off_on_the_simulation_clock_is_on_time_and_21_ms_is_not() {
        // the simulation's clock at 1 ms steps, as Sim::step keeps it
        let clock: Vec<f64> = (0..10_000).map(|n| n as f64 * 0.001).collect();
        let (mut exact, mut off_by_rounding) = (0, 0);
        for planned in (0..9_000).step_by(7) {
            for (steps, expected) in [
                (20, true),
                (-20, true),
                (19, true),
                (21, false),
                (-21, false),
            ] {
                let delay = clock[(planned as i64 + 30 + steps) as usize] - clock[planned + 30];
                assert_eq!(
                    on_time(delay),
                    expected,
                    "{steps} steps after {planned}: {delay}"
                );
                if steps == 20 {
                    if delay.abs() <= TOUCHDOWN_ON_TIME {
                        exact += 1;
                    } else {
                        off_by_rounding += 1;
                    }
                }
            }
        }
        // the case the slack is for does occur on this clock
        assert!(
            off_by_rounding > 0 && exact > 0,
            "{exact} {off_by_rounding}"
        );
    }
}
