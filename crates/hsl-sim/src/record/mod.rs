//! MCAP recording in the ROS 2 profile, so that `ros2 bag play` (rosbag2_storage_mcap), Foxglove and the
//! `mcap` / `mcap-ros2-support` Python readers take the file.
//!
//! * Profile `ros2`; schemas with encoding `ros2msg` holding the full message definition followed by every
//!   nested type (`\n` + 80 `=` + `\nMSG: pkg/Type\n` + definition), as rosbag2 writes them. Only standard
//!   ROS 2 message types (sensor_msgs, geometry_msgs, std_msgs, tf2_msgs, rosgraph_msgs, diagnostic_msgs), so
//!   that `ros2 bag play` can publish every topic with the packages of a stock ROS 2 install.
//! * Messages CDR-encoded (XCDR1, little endian, encapsulation header `00 01 00 00`), see [`CdrWriter`].
//! * Channel metadata `offered_qos_profiles` in rosbag2's YAML (integer policies: history keep_last, reliability
//!   reliable, durability volatile, or transient_local for `/tf_static` and `/robot_description`; infinite
//!   deadline, lifespan and lease duration; liveliness automatic).
//!
//! # Topics
//! Which is which: **truth** is the simulator's exact state (no sensor model); **measured** is what the
//! robot's own sensors report (quantised, with the configured noise and bias); **command** is what the
//! controller wrote. `sensor_msgs/JointState` also carries named, stamped arrays (the fields' units are the
//! topic's, listed here); joints are in model order, `header.frame_id` empty.
//!
//! | topic | type | when | content |
//! |---|---|---|---|
//! | `/clock` | rosgraph_msgs/Clock | sample | the stamp of the sample |
//! | `/joint_states` | sensor_msgs/JointState | sample | **truth**: `position` q [rad], `velocity` q̇ [rad/s], `effort` the drive torque [N m] |
//! | `/joint_commands` | sensor_msgs/JointState | sample, and when written | **command**: `position` the goal [rad] (the goal-position register through the tick map), `velocity` the moving-speed limit [rad/s] (0 = no limit, as the register), `effort` empty; NaN for a joint without a servo |
//! | `/servo/command` | diagnostic_msgs/DiagnosticArray | when written | **command**, register units: one status per servo whose registers changed (`name` the joint, `hardware_id` `dynamixel:<id>`), one KeyValue per changed register: `torque_enable`, `d_gain`, `i_gain`, `p_gain`, `goal_position`, `moving_speed`, `torque_limit`; every register of every servo at attach |
//! | `/encoders` | sensor_msgs/JointState | sample | **measured**: `position` the encoder angle [rad] (present position, quantised to 2π/4096), `velocity` the present speed [rad/s], `effort` the present load [N m] (fraction × stall torque); NaN speed and load for a joint without a servo |
//! | `/servo/present` | sensor_msgs/JointState | sample | **measured**, register units: `position` present position [ticks], `velocity` present speed [0.114 rpm units], `effort` present load [0.1 % units], the last two signed (the register's direction bit applied: CW negative) |
//! | `/imu` | sensor_msgs/Imu | sample | **measured** (CM730): rate [rad/s] and specific force [m/s²] in the IMU frame with noise and bias; no orientation (REP-145: `orientation_covariance[0] = −1`, orientation (0, 0, 0, 1)); rate and acceleration covariances diagonal, the `[sensor.imu]` noise std² (0 with sensor noise off) |
//! | `/imu/raw` | sensor_msgs/JointState | sample | **measured** CM730 registers: names `gyro_x gyro_y gyro_z accel_x accel_y accel_z`, `position` the counts [0..1023] |
//! | `/imu/truth` | sensor_msgs/Imu | sample | **truth**: the IMU frame's orientation in the world (x, y, z, w), rate, specific force; covariances 0 |
//! | `/foot/{right,left}/wrench` | geometry_msgs/WrenchStamped | sample | **truth**: the floor's contact force [N] and torque [N m] on the foot, sole frame, about its origin (true centre of pressure: (−τy/Fz, τx/Fz)) |
//! | `/foot/{right,left}/fsr` | sensor_msgs/JointState | sample | **measured** foot board, sole frame: names `fsr1..fsr4` (back-right, back-left, front-left, front-right), `position` the raw counts [1 count = 1 mN], `effort` the sensor forces [N] |
//! | `/foot/{right,left}/cop` | geometry_msgs/PointStamped | sample | **measured**: the centre of pressure of the four FSR forces, sole frame [m], z = 0; NaN with no load |
//! | `/tf` | tf2_msgs/TFMessage | sample | **truth**: world → root, and parent → child link of every joint |
//! | `/tf_static` | tf2_msgs/TFMessage | attach (latched) | the fixed frames (imu, soles, ...) relative to their link |
//! | `/robot_description` | std_msgs/String | attach (latched) | the URDF text |
//! | `/external_wrench` | geometry_msgs/WrenchStamped | when applied | reserved for external pushes: force [N] and torque [N m] on the body named in `header.frame_id`, in that body's frame about its origin ([`Recorder::write_external_wrench`]); declared on the first push |
//! | `/ball` | nav_msgs/Odometry | sample | **truth**, scenes with a ball: the ball's pose in `world` (child frame `ball`, also in `/tf`), its velocity [m/s] and angular velocity [rad/s] in the ball frame, as Odometry defines them ([`Recorder::write_ball`]) |
//! | `/walk/plan` | sensor_msgs/JointState | control tick (`hsl-sim walk`) | **command** and plan of the walking engine: `name` the values of [`crate::walk::PLAN_FIELDS`], `position` their values (the command, the phase and support, the planned centre of mass, ZMP, soles and chest in the engine's odometry frame [m, rad]); written by [`crate::walk::WalkDriver`] |
//!
//! A foot whose configured name is not a side (`r_*`/`right*`, `l_*`/`left*`) records under
//! `/foot/<name>/...` ([`Foot::from_name`]). "sample" is every `every`-th step ([`crate::Sim::attach_recorder`]);
//! "when written" is the step at which the controller changed a command register (checked before every
//! step, stamped with the simulation time at which the write happened; a write that changes no register is
//! not a change). `/joint_commands` is also written at every sample, so that a plot of goal against
//! encoder (the paper's Fig. 5) has both at the same stamps; a stamp can then carry two `/joint_commands`: the
//! goals in effect over the step that ended there, then the ones just written.
//!
//! # Time
//! Log time = publish time = every header stamp = `start_stamp + recording time`. The recording time is the
//! simulation time, plus, after a [`crate::Sim::reset`] (or any jump back of the simulation time), the time
//! recorded before it, so that the stamps never run backwards. The start stamp is a [`RecorderOptions`]
//! choice: by default ([`StartStamp::SimTime`]) 0, the ROS 2 convention for a simulator (Gazebo's): the
//! stamps are the simulation time and `/clock` carries them, so a node replaying the bag runs on it with
//! `use_sim_time:=true` (`ros2 bag play run.mcap` republishes the recorded `/clock`; `--clock` makes the
//! player publish the same times); tools that show dates show 1970-01-01 plus the simulation time, on
//! purpose. [`StartStamp::WallClock`] (the binary's `--start-stamp now`) starts at the UNIX time when the
//! recorder is created, for merging with a real robot's bags. Either way the file's `hsl` metadata record
//! holds `start_stamp_ns`, and `hsl_sim` the step, seed and record period. Nothing in a recording depends on the
//! wall clock unless the start stamp is taken from it: the same run with the same seed writes the same file,
//! byte for byte.
//!
//! # Chunks, ending a recording, recovery
//! Chunks are uncompressed, held in memory until complete, and cut when the next message would take them
//! past [`RecorderOptions::chunk_duration`] of log time (1 s) or [`RecorderOptions::chunk_bytes`] (1 MiB);
//! each complete chunk is flushed to the file with its message indexes. [`Recorder::finish`] writes the
//! summary (chunk, message and metadata indexes, statistics) and the footer. A [`Recorder`] dropped
//! without it (an error, a panic that unwinds) finishes in its `Drop`. The binary finishes on SIGINT,
//! SIGTERM and SIGHUP. A process killed outright (`kill -9`, power loss aside) leaves every complete
//! chunk, readable by a streaming reader (`mcap.stream_reader.StreamReader`, which stops at the cut);
//! [`recover`] (`hsl-sim recover FILE`) rewrites such a file into a complete one.
// Units in brackets (`[rad]`, `[N m]`) are the house style, not intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

mod bus_packets;
mod cdr;
mod error;
mod qos;
mod recorder;
mod recover;
mod scene_update;
mod schemas;
pub(crate) mod sim_recording;

pub use bus_packets::{BUS_PACKET_DEFINITION, BUS_PACKET_SCHEMA, BUS_PACKETS};
pub use cdr::CdrWriter;
pub use error::RecordError;
pub use qos::{Durability, QosProfile};
pub use recorder::{
    Foot, ImuSample, Recorder, RecorderOptions, RecordingSummary, ServoWrite, StartStamp,
    TransformRecord, topics,
};
pub use recover::{RecoverySummary, Truncation, recover};
pub use scene_update::{
    SCENE, SCENE_UPDATE_SCHEMA, encode_scene_update, scene_update_definition, stl_bytes,
};
pub use schemas::{MessageType, definition};
