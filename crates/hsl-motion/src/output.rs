//! What one control tick produces: the 20 joint goals and what the engine planned.

use hsl_kin::NUM_JOINTS;
use nalgebra::{IsometryMatrix3, Vector3};

use crate::command::WalkCommand;

/// Which foot carries the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Support {
    /// Both feet on the ground (standing, or the double-support part of a step).
    #[default]
    Double,
    /// The left foot is the stance foot (the right one swings).
    Left,
    /// The right foot is the stance foot (the left one swings).
    Right,
}

impl Support {
    /// `double`, `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Support::Double => "double",
            Support::Left => "left",
            Support::Right => "right",
        }
    }
}

/// How a leg's inverse kinematics served the planned foot pose this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LegStatus {
    /// Reached exactly, within the joint limits.
    #[default]
    Ok,
    /// The foot was farther from the hip than the leg reaches: it was pulled toward the hip along the
    /// hip-ankle line by `by` and then reached exactly [m].
    ReachClamped {
        /// Distance the foot target was moved [m].
        by: f64,
    },
    /// No IK branch is within the joint limits: the least-violating branch was clamped into the limits. The
    /// joint named (ID - 1) was the worst, by `by` [rad]; the foot does not reach its planned pose exactly.
    LimitClamped {
        /// Index (ID - 1) of the joint with the largest violation [1].
        joint: u8,
        /// Its violation before clamping [rad].
        by: f64,
    },
    /// The target was singular for the closed form (hip roll at +-90 deg, or the hip on the ankle roll axis):
    /// the leg kept its previous goals.
    Held,
}

impl LegStatus {
    /// Whether the planned foot pose was reached exactly (`Ok`).
    pub fn is_exact(&self) -> bool {
        matches!(self, LegStatus::Ok)
    }
}

impl std::fmt::Display for LegStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LegStatus::Ok => write!(f, "reached"),
            LegStatus::ReachClamped { by } => {
                write!(f, "foot beyond the leg's reach, pulled in by {by:.4e} m")
            }
            LegStatus::LimitClamped { joint, by } => write!(
                f,
                "no branch within the joint limits: {} clamped by {by:.4e} rad",
                hsl_kin::JOINT_NAMES[*joint as usize]
            ),
            LegStatus::Held => write!(f, "singular target, previous goals held"),
        }
    }
}

/// One control tick's result. Index `[side as usize]` of the per-foot arrays: 0 = right, 1 = left
/// ([`hsl_kin::Side`]).
///
/// Frames: `chest` is the robot's chest (the URDF root); `odom` is the engine's odometry frame, fixed to the
/// ground where the walk started (z = 0 the ground, z up), in which each stance foot is assumed not to slip.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionOutput {
    /// Joint goals in Darwin-OP ID order (`goals[id - 1]`), servo convention q = (ticks − 2048)·2π/4096 [rad].
    pub goals: [f64; NUM_JOINTS],
    /// The joint-space terms included in `goals` that are not part of the planned foot poses: the Darwin
    /// pelvis offset, the gyro balance feedback and the ZMP walk's compliance compensation [rad]. `goals - joint_offsets` is exactly the inverse
    /// kinematics of `chest_from_sole` (and the posture of the arms and head).
    pub joint_offsets: [f64; NUM_JOINTS],
    /// Engine time since it was created or reset [s].
    pub time: f64,
    /// Gait phase in [0, 1): one period is two steps (Darwin), the left foot swinging in the first half.
    pub phase: f64,
    /// Which foot carries the robot by the plan.
    pub support: Support,
    /// Whether the engine is stepping (false: standing still).
    pub walking: bool,
    /// The command in effect after the acceleration and speed limits [m/s, rad/s].
    pub command: WalkCommand,
    /// Planned sole poses in the chest frame, as given to the leg IK (after any reach clamp).
    pub chest_from_sole: [IsometryMatrix3<f64>; 2],
    /// Planned sole poses in the odometry frame.
    pub odom_from_sole: [IsometryMatrix3<f64>; 2],
    /// Planned chest pose in the odometry frame.
    pub odom_from_chest: IsometryMatrix3<f64>,
    /// Planned whole-body centre of mass in the odometry frame, from the masses of the URDF and the forward
    /// kinematics of the planned joint angles [m].
    pub com: Vector3<f64>,
    /// Planned zero-moment point on the ground (z = 0), odometry frame [m]: the cart-table (linear inverted
    /// pendulum) ZMP of the planned motion. ZMP walk: its preview model's output. Darwin walk: `com` minus
    /// `com_height / g` times the planned centre-of-mass acceleration (second difference of `com` over the last
    /// three ticks, so it lags by one tick).
    pub zmp: Vector3<f64>,
    /// The reference ZMP the preview controller tracks (ZMP walk); equal to `zmp` for the Darwin walk [m].
    pub zmp_ref: Vector3<f64>,
    /// How each leg's inverse kinematics served its planned foot.
    pub legs: [LegStatus; 2],
    /// Footsteps completed since the start (touchdowns) [1].
    pub steps: u64,
}

impl Default for MotionOutput {
    fn default() -> Self {
        MotionOutput {
            goals: [0.0; NUM_JOINTS],
            joint_offsets: [0.0; NUM_JOINTS],
            time: 0.0,
            phase: 0.0,
            support: Support::Double,
            walking: false,
            command: WalkCommand::default(),
            chest_from_sole: [IsometryMatrix3::identity(); 2],
            odom_from_sole: [IsometryMatrix3::identity(); 2],
            odom_from_chest: IsometryMatrix3::identity(),
            com: Vector3::zeros(),
            zmp: Vector3::zeros(),
            zmp_ref: Vector3::zeros(),
            legs: [LegStatus::Ok; 2],
            steps: 0,
        }
    }
}

impl MotionOutput {
    /// Whether every goal is finite (always true for an `Ok` tick; for tests and assertions).
    pub fn is_finite(&self) -> bool {
        self.goals.iter().all(|g| g.is_finite())
    }
}
