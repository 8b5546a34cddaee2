//! Kinematics of the MRL-HSL humanoid robot: modified (Craig) D-H chains loaded from the robot's assets,
//! forward kinematics, and closed-form inverse kinematics.
//!
//! # Features
//! - [`DhChain`]: a chain as data (α, a, d, θ offset, sign, limits per joint; base and tool transforms),
//!   parsed from TOML ([`parse_chains`], [`load_chains`]) with typed errors; per-chain FK of the tip and of
//!   every joint frame.
//! - [`RobotModel`]: the five chains of the built-in robot (embedded from
//!   `assets/robots/mrl_hsl/kinematics.toml`, or loaded from any file), whole-robot FK of every URDF link frame
//!   relative to the chest for a 20-vector of joint angles in Darwin-OP ID order ([`JOINT_NAMES`]).
//! - Closed-form IK, every branch, each flagged inside/outside the joint limits, with nearest-branch selection:
//!   [`LegIk`] (6-DOF sole pose, up to 8 branches), [`ArmIk`] (3-DOF hand position, up to 4), [`HeadIk`]
//!   (2-DOF look-at of the camera optical axis, exact with the pan-tilt offset, up to 2).
//! - Batched, allocation-free entry points over slices of poses, of row-major 4x4 arrays and of flat `f64`
//!   buffers (the numpy layout), with per-row [`IkStatus`] codes; feature `parallel` adds a multi-threaded leg
//!   batch on `std::thread::scope`.
//! - Hot paths use a branch-free atan2 and sin/cos ([`fast_math`], within a few ulp of libm) over fixed-size
//!   arrays that the compiler vectorises; on x86-64 CPUs with AVX2 and FMA (detected at run time, once per
//!   solver) the leg, arm, head and whole-robot FK kernels run an AVX2+FMA build of the same code, and with
//!   AVX-512F/VL as well the leg solver, the leg batch and FK an AVX-512 one (`HSL_KIN_PORTABLE=1` forces the
//!   portable build, `HSL_KIN_NO_AVX512=1` at most the AVX2 one).
//! - Whole-robot FK runs a program precompiled at load time: right-angle D-H twists become signed column swaps,
//!   each frame is four 4-lane columns (one AVX register each in the AVX2 build), and
//!   [`RobotModel::forward_all_rowmajor`] writes the (F, 4, 4) buffer in place.
//! - The batched leg IK ([`LegIk::solve_batch_flat`], [`LegIk::solve_batch_flat_refs`] with one reference per
//!   row) solves one target per SIMD lane: 8 per instruction with AVX-512, 4 with AVX2, through the same generic
//!   closed form as the per-target solver, so each row is bit for bit what [`IkSolutions::nearest`] /
//!   [`IkSolutions::least_violating`] give for that target's full result (`HSL_KIN_NO_AVX512=1` selects the AVX2
//!   build). The portable build computes the same bits with libm's fused multiply-add, slowly.
//! - `examples/icount.rs` is the instruction-count / fastest-round timing harness used to guide the kernels
//!   (`valgrind --tool=callgrind`; instruction counts do not depend on the machine's load).
//! - Never NaN, never a panic: every failure is a [`KinError`] variant (unreachable and by how much, singular,
//!   outside limits with joint and excess, non-finite input, non-rigid target matrix).
//!
//! # Example
//! ```
//! use hsl_kin::{ChainId, RobotModel, Side};
//! let model = RobotModel::builtin()?;
//! // sole pose of a squat, then every leg IK branch for it
//! let q = [0.0, 0.0, -0.6, 1.2, 0.6, 0.0];
//! let chest_from_sole = model.chain(ChainId::RLeg).chest_from_tip(&q)?;
//! let sols = model.leg(Side::Right).solve(&chest_from_sole)?;
//! assert_eq!(sols.len(), 8);
//! let best = sols.nearest(&[0.0; 6]).expect("a branch within the limits");
//! assert!(best.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
//! # Ok::<(), hsl_kin::KinError>(())
//! ```
//!
//! # Conventions
//! SI units, radians. Frames x forward, y left, z up; transforms are named `chest_from_sole` (maps sole
//! coordinates to chest coordinates). Joint angle q = servo angle, positive = increasing ticks, q = 0 the
//! straight standing pose. Row-major 4x4 arrays are `[r00 r01 r02 x r10 r11 r12 y r20 r21 r22 z 0 0 0 1]`.
//!
//! # Limitations
//! - The closed forms assume the MRL-HSL chain structure (intersecting hip axes, parallel knee/ankle pitch,
//!   intersecting ankle axes; intersecting shoulder axes; pan axis ⟂ tilt axis); [`LegIk::new`] and friends check
//!   it and return [`KinError::UnsupportedChain`] otherwise.
//! - Arm IK is position-only (3 DOF); the hand orientation follows.
//! - Targets within 1e-9 of a singularity are reported as [`KinError::Singular`] rather than given an
//!   arbitrary split of the free angle.
//! - Whole-robot FK needs, besides the chains, the pose of each URDF link frame in its joint's D-H frame:
//!   `assets/robots/mrl_hsl/link_frames.toml`, written and checked by `tools/gen_robot_model.py`.
#![warn(missing_docs)]
// Units are written `[rad]`, `[m]` (house style), which rustdoc would otherwise take for links.
#![allow(rustdoc::broken_intra_doc_links)]
// Fixed-size index loops over several arrays at once read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

mod arm_ik;
mod build;
mod dh_chain;
mod error;
pub mod fast_math;
mod frame;
mod head_ik;
mod ik_solutions;
mod leg_batch;
mod leg_ik;
mod pose;
mod real;
#[cfg(target_arch = "x86_64")]
mod real_f32;
mod robot_model;
mod structure;

pub use arm_ik::ArmIk;
pub use dh_chain::{DhChain, DhJoint, load_chains, parse_chains};
pub use error::KinError;
pub use head_ik::HeadIk;
pub use ik_solutions::{
    ArmSolutions, HeadSolutions, IkBranch, IkSolutions, IkStatus, LegSolutions,
};
pub use leg_ik::{LegIk, REACH_TOLERANCE, REACH_TOLERANCE_F32, SINGULAR_TOLERANCE};
pub use pose::{ROTATION_TOLERANCE, to_rowmajor};
pub use robot_model::{
    BUILTIN_KINEMATICS_TOML, BUILTIN_LINK_FRAMES_TOML, ChainId, JOINT_NAMES, NUM_JOINTS,
    RobotModel, Side,
};
