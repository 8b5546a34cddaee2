//! Robot-side motion software for the MRL-HSL humanoid: walking engines on hsl-kin's closed-form leg IK, with
//! no dependency on the simulator, so the same code can run on the robot's own computer.
//!
//! One control tick in (time step, [`WalkCommand`], [`SensorReading`]), 20 joint goals out (rad, Darwin-OP ID
//! order, the servo convention q = (ticks − 2048)·2π/4096) with what the engine planned: the feet, the
//! chest, the whole-body centre of mass, the ZMP, the phase and the support foot ([`MotionOutput`]).
//!
//! # Features
//! - [`DarwinWalk`]: the ROBOTIS Darwin-OP / OP3 walking module's omnidirectional gait (its phases, foot end
//!   points, body sway, pelvis offset, arm swing and gyro balance terms), its parameters by their own names
//!   ([`DarwinParams`]) read from the files teams keep them in: the Darwin-OP framework's `config.ini`
//!   `[Walking Config]` (mm, degrees, ms) and the OP3 `op3_walking_module` `param.yaml` (m, degrees, ms),
//!   converted to SI once on reading, so a team's tuned file runs unchanged. Gyro feedback from the CM730's
//!   raw counts, as the framework sees them: against zero-rate counts measured standing, as its
//!   `MotionManager` does at start-up ([`GyroCalibration`]). hsl's extensions, off unless a `config.ini`'s
//!   `[hsl Walking]` section sets them ([`DarwinExtensions`]): the swing foot leaving the floor at speed and
//!   the ZMP walk's compliance compensation; off in the built-in gait, on with `hsl_extensions.ini`
//!   ([`DarwinParams::builtin_with_extensions`]).
//! - [`ZmpWalk`]: ZMP preview control on the cart-table model (Kajita et al. 2003: gains from the discrete
//!   Riccati equation, computed once at construction, [`PreviewGains`]) with a footstep planner for the same
//!   command, the whole-body centre of mass (from the URDF's link masses) placed on the cart's.
//! - One interface for both ([`WalkingEngine`]), and [`Walker`] to choose the engine at run time ([`Gait`]).
//! - The command's speed ellipsoid and acceleration limits ([`CommandLimits`]), start and stop (a stop
//!   finishes the step and puts the feet side by side), and the OP3 module's init-pose blend from the robot's
//!   current joint angles into the walk-ready pose.
//! - Every foot goes through hsl-kin's leg IK, branch nearest the previous goals: an unreachable step is pulled
//!   in and reported, an out-of-limit one clamped into the limits and reported ([`LegStatus`]), or, with
//!   [`IkPolicy::Error`], a typed error; never NaN goals.
//! - Explicit state: an engine is immutable, a state ([`DarwinState`], [`ZmpState`]) holds everything a
//!   tick changes, a tick that fails leaves it unchanged. No allocation per tick.
//! - The robot's dimensions come from its description ([`BodyModel`]: `kinematics.toml`, `link_frames.toml`,
//!   the URDF's masses and sole boxes, robot.toml's gyro layout), the gait from parameter files
//!   (`assets/robots/mrl_hsl/walking/`: `walk.toml` shared, `config.ini` for the Darwin walk, `zmp.toml`).
//!
//! # Example
//! ```
//! use hsl_motion::{Gait, MotionOutput, TickInput, WalkCommand, Walker, WalkingEngine};
//! let walker = Walker::builtin(Gait::Darwin)?;
//! let mut state = walker.new_state();
//! let mut out = MotionOutput::default();
//! let input = TickInput { dt: 0.008, command: WalkCommand::walk(0.2, 0.0, 0.0), ..Default::default() };
//! for _ in 0..250 {
//!     walker.tick(&mut state, &input, &mut out)?;
//! }
//! assert!(out.walking && out.goals.iter().all(|g| g.is_finite()));
//! # Ok::<(), hsl_motion::MotionError>(())
//! ```
//!
//! # Conventions
//! SI units, radians; frames x forward, y left, z up; transforms named `chest_from_sole`. Per-foot arrays are
//! indexed by [`hsl_kin::Side`] as usize (0 = right, 1 = left). The odometry frame is the ground where the walk
//! started, in which each stance foot is taken not to slip.
//!
//! # Limitations
//! - Both engines are open loop but for the gyro terms: no state estimation, no step adjustment from sensed
//!   errors, no capture-point feedback. The ZMP walk's cart-table model is of the centre of mass only (no
//!   angular momentum of the swinging limbs), at a constant height.
//! - The Darwin walk follows ROBOTIS's behaviour with the deliberate differences listed in [`darwin_walk`] (the
//!   hip pitch offset as a tilt of the planning frame, an exact-phase clock, acceleration-limited stops,
//!   velocity commands). Its ZMP output is the cart-table ZMP of the planned centre of mass by a second
//!   difference, one tick late.
//! - The ZMP walk ticks only at the control period its preview gains were computed for; its step durations are
//!   whole control periods.
//! - The engines assume the MRL-HSL leg structure (hsl-kin's closed form) and symmetric legs whose soles are
//!   straight below the hips at q = 0; [`BodyModel`] checks this.
//! - Only walking: no kicks, get-up motions, head tracking or keyframe playback yet.
#![warn(missing_docs)]
// Units are written `[rad]`, `[m]` (house style), which rustdoc would otherwise take for links.
#![allow(rustdoc::broken_intra_doc_links)]
#![allow(clippy::needless_range_loop)]

mod balance;
mod body_model;
mod command;
mod common;
mod darwin_params;
pub mod darwin_walk;
mod error;
mod leg_solver;
mod output;
mod param_files;
mod preview;
mod settings;
mod walker;
mod zmp_params;
pub mod zmp_walk;

pub use balance::{
    BalanceGains, GYRO_CALIBRATION_MAX_SD, GYRO_CALIBRATION_WINDOW, GyroCalibration, JointSigns,
    SensorReading, add_balance, add_balance_with_pitch_share, feedback_rates,
};
pub use body_model::{
    BUILTIN_ROBOT_TOML, BUILTIN_URDF, BodyModel, GyroChannel, GyroLayout, MassPoint, SoleRect,
};
pub use command::{CommandFilter, CommandLimits, WalkCommand};
pub use common::{GRAVITY, InitBlend, Planar, wrap};
pub use darwin_params::{
    BUILTIN_CONFIG_INI, CM730_GYRO_COUNTS_PER_RAD_S, DarwinExtensions, DarwinParams,
    HSL_EXTENSIONS_INI, OP3_BALANCE_INTERNAL_GAIN, UnknownKeys,
};
pub use darwin_walk::{DarwinState, DarwinWalk};
pub use error::MotionError;
pub use leg_solver::{REACH_MARGIN, solve_leg};
pub use output::{LegStatus, MotionOutput, Support};
pub use param_files::{HSL_SECTION, WALKING_SECTION};
pub use preview::{CartState, PreviewGains};
pub use settings::{BUILTIN_WALK_TOML, IkPolicy, WalkSettings};
pub use walker::{Gait, TickInput, Walker, WalkerState, WalkingEngine};
pub use zmp_params::{BUILTIN_ZMP_TOML, PreviewParams, ZmpBalance, ZmpParams};
pub use zmp_walk::{ZmpState, ZmpWalk};
