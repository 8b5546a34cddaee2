//! Simulation of the MRL-HSL humanoid robot: URDF → rapier3d multibody (reduced coordinates), driven
//! by Dynamixel MX servo models, with CM730 IMU and FSR foot-board sensors, MCAP recording and the
//! headless `hsl-sim` binary.
//!
//! ```
//! use hsl_sim::{Model, Sim, SimOptions};
//! let model = Model::builtin(SimOptions::default())?; // Arc<Model>: share it between sims
//! let mut sim = Sim::new(model.clone(), 42)?;         // seed of the sensor noise
//! sim.set_goal_rad("r_knee", 0.2)?;                   // by name, radians
//! sim.set_goal_ticks(14u8, 2048 + 50)?;                // by Dynamixel ID, ticks
//! sim.step(10)?;                                       // 10 × dt (1 ms)
//! let knee = sim.joint_state(model.joint_index("r_knee")?);
//! let imu = sim.imu().unwrap();                         // SI + raw counts
//! assert!(imu.accel[2] > 9.0 && knee.position.is_finite());
//! # Ok::<(), hsl_sim::SimError>(())
//! ```
//!
//! # Features
//! - **Model / data**: [`Model`] (immutable: robot tree, per-joint parameters, options, configuration)
//!   is shared through `Arc` by any number of [`Sim`]s (the mutable state: every rapier set, servo
//!   firmware state, sensor state, noise generators). Bit-identical results for the same model, seed
//!   and inputs; [`Sim::reset`] restarts with a new seed.
//! - **Loading** ([`RobotDescription`], [`LoadOptions`]): one pass of a real XML parser (roxmltree),
//!   then validation with typed [`SimError`]s naming the file, element and line (unknown joint
//!   type, missing link, cycle, bad mass or inertia, NaN or negative numbers, unreadable mesh,
//!   inputs beyond [`LoadLimits`]). Fixed joints are merged into their parent body (dummy links of
//!   1e-9 kg with zero inertia included). `package://` resolves through package paths,
//!   `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH` and the URDF's folders; unreadable visual meshes are
//!   left out with a warning ([`Model::warnings`]). A configuration must configure every moving
//!   joint and name existing sensor frames. The chest (URDF root) is the free root
//!   of one rapier multibody; revolute, continuous and prismatic joints. Collision shapes: box,
//!   sphere, cylinder, capsule, and STL meshes (binary — even with a "solid" header — and ASCII,
//!   `scale` honoured) as convex hulls (a degenerate hull is an error); visual meshes are loaded and
//!   kept for renderers. Body pairs that overlap at q = 0 do not collide (a warning). The floor
//!   is a fixed box with its top at z = 0; friction from `contact.friction` (0.6).
//! - **Joints**: URDF limits (a stiff implicit spring, see [Contact and limits](#contact-and-limits)), armature N²·J_rotor on the mass-matrix
//!   diagonal (rapier's per-DoF armature), per-DoF implicit damping and per-DoF dry friction.
//! - **Servos** ([`servo`], by the io module): each configured joint's Dynamixel model runs its firmware
//!   at the servo rate (default 1 kHz) and returns an affine torque law
//!   `τ = torque − damping·q̇ − coulomb·sign(q̇)`. `torque` is applied as an equal and opposite pair on
//!   the parent and child bodies (exactly the joint's generalised force in the multibody); `damping`
//!   (back-EMF N²KtKe/R plus gear viscous friction, 1.65 N m s/rad for the identified MX-106) goes into rapier's
//!   implicit per-DoF damping (M + dt·D on the diagonal), so the stiff electrical damping is
//!   unconditionally stable at any dt; `coulomb` is rapier's per-DoF friction constraint (a bounded
//!   impulse opposing motion, like a velocity motor with target 0 and a force limit). Goals by name,
//!   ID or index, in radians or ticks ([`Sim::set_goal_rad`], [`Sim::set_goal_ticks`]). The servo
//!   parameters are the ones identified on real servos by default, the datasheet's on request
//!   ([`SimOptions::servo_model`], [`servo::ServoModelKind`]); [`JointState::effort`] is the joint
//!   torque the servo applies after back-EMF and friction. A joint left out of the configuration is a
//!   torque-off MX-106: it keeps the servo's armature and gear friction.
//! - **Sensors**: IMU specific force `f = Rᵀ(a − g)` (a from the imu point's velocity change over the
//!   step) and rate in the imu frame ([`Sim::imu_truth`]), CM730 counts with the chips' noise, a
//!   turn-on bias drawn from the seed and their resolution, on by default ([`Sim::imu`];
//!   [`SimOptions::sensor_noise`] `= false` for exact readings); encoders ([`Sim::encoder_ticks`]); per-foot contact points and forces from rapier's
//!   solver impulses between each sole and the floor, in the sole frame, with wrench and centre of
//!   pressure ([`Sim::foot_contacts`]), distributed onto the four FSRs ([`Sim::fsr`]).
//! - **Divergence**: after every physics substep, a NaN or a speed above
//!   [`SimOptions::max_joint_speed`] / [`SimOptions::max_body_speed`] stops the step with
//!   [`SimError::Diverged`] naming the body or joint.
//! - **State** ([`SimState`]): [`Sim::state`] / [`Sim::set_state`], `Clone` and
//!   [`SimState::to_bytes`] / [`Sim::from_state_bytes`] continue bit for bit; joint and base state
//!   get/set, checked and atomic; a fixed base ([`SimOptions::fixed_base`], [`Model::with_options`]).
//! - **The world** ([`field`], [`SimOptions::scene`]): the flat floor (default) or a RoboCup KidSize field of
//!   artificial turf (the rules' dimensions, turf friction, lines drawn, goals as colliders on request), and a ball
//!   (a hollow sphere with rolling resistance, [`ball`]) that the robot can kick: [`Sim::ball_state`],
//!   [`Sim::set_ball_state`], in the state, recorded on `/ball` and in `/tf` and `/scene`.
//! - **Batches** ([`SimBatch`], [`batch`]): N independent sims of one `Arc<Model>` stepped across
//!   threads (bit-identical for any thread count), batched goals (atomic over all envs) and batched
//!   reads into flat caller-provided buffers, per-env reset; errors name the env ([`SimError::InEnv`]).
//! - **Forces** ([`wrench`]): [`Sim::apply_wrench`] (world or body axes, at a point, for a duration),
//!   [`Sim::apply_impulse`], [`Sim::active_wrenches`].
//! - **Recording**: [`Sim::attach_recorder`] with the [`record`] module's MCAP [`Recorder`] (ROS 2
//!   profile): the true state, the commands as written, the measured encoders, IMU and FSRs in SI
//!   and raw counts, the centre of pressure, `/clock`, the scene ([`scene`]: the robot's CAD meshes and
//!   the floor, a `foxglove_msgs/msg/SceneUpdate`); bounded chunks and [`record::recover`].
//! - **Scenarios** ([`scenario`]) and the binary (feature `cli`, default): `stand`, `squat`, `wave`,
//!   `look`; see `hsl-sim --help`.
//! - **Walking** ([`walk`]): hsl-motion's engines (Darwin-OP style, ZMP preview control) drive the robot
//!   through its servo registers every 8 ms, measured against their plan (speed, drift, heading, falls,
//!   stance slip, swing lift, touchdown, torque headroom); `hsl-sim walk`.
//!
//! # Stepping
//! One [`Sim::step`] advances `dt` (default 1 ms). If `dt` is longer than the servo period the step is
//! split into physics substeps of at most one servo period. rapier runs `solver_iterations = 1` by
//! default: each iteration is a substep that rebuilds the multibody's dense mass matrix, so 1 is 3–4×
//! faster than rapier's default 4, and every validation test passes with it. `length_unit = 0.1`
//! gives a 0.5 mm penetration slop. The free motion's Coriolis, centrifugal and gyroscopic forces are
//! integrated semi-implicitly (rapier's `(M + dt·B) a = f`); [`SimOptions::velocity_products`] =
//! [`VelocityProducts::Explicit`] takes them from the step's start instead, as MuJoCo's `implicitfast`
//! does: 14–15 % less CPU per step, the robot's 10 s stand and squat within the integrator's own error
//! of the default (`tests/velocity_products.rs`), but an undamped chaotic swing slowly gains energy
//! (`tests/physics.rs`).
//!
//! # Contact and limits
//! - **Compliant contact.** Every contact is rapier's soft constraint used as an implicit
//!   spring-damper on the penetration, scaled by the contact point's effective mass (MuJoCo's
//!   `solref` idea): natural frequency [`SimOptions::contact_frequency`] (12 Hz; links against links
//!   [`SimOptions::self_contact_frequency`], 25 Hz) and damping ratio
//!   [`SimOptions::contact_damping_ratio`] (1). rapier's second, rigid "stabilisation" pass is off
//!   (`num_internal_stabilization_iterations = 0`): it put every landing into one step (15.9 kN at
//!   dt 1 ms, 46.9 kN at 0.2 ms) and changed the velocities after they had moved the bodies. Now a
//!   0.3 m drop peaks at ≈ 4.1 kN (≈ 64 body weights) over ≈ 3 ms at dt 1 ms and 3.9 kN at 0.2 ms
//!   (6 % apart), the foot force's impulse equals the momentum it removes, the standing robot sinks
//!   0.96 mm (6.7·10⁴ N/m for both soles: carpet or turf), and standing force and COP match MuJoCo
//!   to 0.3 % and 0.1 mm (`tests/mujoco_cross.rs`). The effective mass includes the servos'
//!   armature: with the identified MX-64/MX-106 rotors (3.5–6× the datasheet's armature) the former
//!   25 Hz was 2.4× stiffer and put the drop at 7.2 kN in 2 ms, 9 % apart between the two steps.
//!   The FSRs' raw counts saturate at 65.535 N per
//!   sensor during an impact; [`FsrReading::forces`](sensor_raw::FsrReading::forces) carries the force.
//! - **No stance creep.** rapier 0.36's multibody treats the free root's linear velocity as its
//!   centre of mass's but integrated it as the rigid body's origin's: with the chest COM 56 mm off
//!   the chest origin, a pitching robot moved every body by ω × 56 mm/s more than the solver's
//!   velocities said, and a stance foot held still by friction slid 3.8–6.4 mm per stance. The free
//!   root's rigid body sits at its COM ([`World::body_pose`](world::World::body_pose) maps it back to
//!   the URDF frame). A foot now slips < 0.4 mm per stance walking in place (P gain 32) and < 0.1 mm in 2 s
//!   standing pushed sideways at friction 0.6, with the single solver iteration
//!   (`tests/contact.rs`).
//! - **Velocities in contact** are the ones that moved the bodies: Σ q̇·dt / Σ Δq = 1 to 10⁻¹³ in
//!   a squat, the gyro likewise (it was 1.008 with the stabilisation pass).
//! - **Joint limits** are rapier's implicit per-DoF joint spring (`k·h² = 10 kg m²` on the mass-matrix
//!   diagonal), switched on a substep before the joint would cross the limit and off when it no
//!   longer heads past it: a servo holding a joint against its limit rests on it (< 1 µrad past it,
//!   q̇ = 0), where rapier's limit constraint (enabled only once past the limit) chattered 1 mrad
//!   past it at 0.2–0.4 rad/s.
//!
//! # Units and frames
//! SI (m, kg, s, N, N m, rad). World x forward, y left, z up, gravity 9.80665 m/s² along −z. Joint
//! angle q = servo angle = (ticks − 2048)·2π/4096, q = 0 the straight standing pose. Quaternions are
//! glam's (x, y, z, w).
//!
//! # Limitations
//! - rapier's multibody assembles and factorises a dense mass matrix every step: the simulator runs
//!   at about 0.14–0.24× MuJoCo's speed (CPU time) on the same scene (see `benches/mujoco_compare.py`).
//! - Contact is one compliant law for every pair (12 Hz on the floor, 25 Hz between links, critically
//!   damped), friction one
//!   coefficient for every pair. Its stiffness scales with each contact point's effective mass,
//!   not with the sole's area: the outer corners of a sole (larger effective mass) carry more of
//!   the foot's load, so each standing foot's COP lies 5.8 mm outside its sole's centre (MuJoCo
//!   1.2 mm; the total COP agrees to 0.1 mm). Meshes collide as convex hulls. No closed kinematic loops, no
//!   floating/planar/spherical URDF joints; meshes are STL only (other visual formats are left out
//!   with a warning).
//! - The IMU acceleration is a finite difference over one step (exact for the integrator, but it
//!   carries contact impulses as spikes).
//! - The foot contacts and FSRs see the ground only: a foot on the ball or against a goal post is not in their
//!   readings. The ball's contact with the robot is the link-to-link law (25 Hz); the ball does not bounce.
//! - Self-collision needs one collision-group bit per body: more than 31 bodies with self-collision
//!   on is [`SimError::SelfCollisionLimit`] (turn it off for such robots).
#![warn(missing_docs)]

pub mod ball;
pub mod batch;
pub mod bus;
#[cfg(feature = "cli")]
pub mod cli;
pub mod description;
mod error;
mod fall;
pub mod field;
pub mod load_options;
pub mod model;
pub mod scenario;
pub mod scene;
pub mod sensors;
mod servo_bridge;
pub mod sim;
pub mod state;
mod step_pool;
pub mod stl;
mod urdf;
pub mod walk;
pub mod world;
pub mod wrench;

pub use ball::BallState;
pub use batch::SimBatch;
pub use config::Side;
pub use description::RobotDescription;
pub use error::SimError;
pub use fall::FallDetector;
pub use field::{BallOptions, FieldDimensions, FieldOptions, Ground, SceneOptions};
pub use load_options::{LoadLimits, LoadOptions};
pub use model::{JointParams, Model, SimOptions, VelocityProducts};
pub use sim::{BodyRef, JointDrive, JointRef, JointState, Sim};
pub use state::SimState;
pub use wrench::{AppliedWrench, Wrench, WrenchFrame, WrenchKind};

/// Re-export of the physics engine (rapier3d, f64) for users who inspect the world.
pub use rapier3d_f64;
pub mod config;
pub mod record;
pub mod sensor_raw;
pub mod servo;

pub use config::{ConfigError, RobotConfig};
pub use record::{RecordError, Recorder};
pub use sensor_raw::SensorRawError;
pub use servo::{Servo, ServoError, ServoOutput, ServoParams};
