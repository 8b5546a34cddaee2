//! The MCAP recorder.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use super::RecordError;
use super::cdr::CdrWriter;
use super::qos::{Durability, QosProfile};
use super::schemas::{MessageType, definition};

/// The topic names (see the [module docs](super) for what each one holds).
pub mod topics {
    /// rosgraph_msgs/msg/Clock: the recording time, at every sample.
    pub const CLOCK: &str = "/clock";
    /// sensor_msgs/msg/JointState: the **true** joint state (exact angle, velocity, drive torque).
    pub const JOINT_STATES: &str = "/joint_states";
    /// sensor_msgs/msg/JointState: the commands as written (goal [rad], moving-speed limit [rad/s]).
    pub const JOINT_COMMANDS: &str = "/joint_commands";
    /// sensor_msgs/msg/JointState: what the servos measure (encoder angle [rad], present speed [rad/s],
    /// present load [N m]).
    pub const ENCODERS: &str = "/encoders";
    /// sensor_msgs/msg/JointState: the servos' present registers in register units (present position
    /// [ticks], present speed [0.114 rpm], present load [0.1 %], signed).
    pub const SERVO_PRESENT: &str = "/servo/present";
    /// diagnostic_msgs/msg/DiagnosticArray: every command-register change, per servo, in register units,
    /// stamped when written.
    pub const SERVO_COMMAND: &str = "/servo/command";
    /// sensor_msgs/msg/Imu: the CM730 measurement (noise and bias, no orientation: REP-145).
    pub const IMU: &str = "/imu";
    /// sensor_msgs/msg/JointState: the CM730's raw counts (registers gyro_x..accel_z as `position`).
    pub const IMU_RAW: &str = "/imu/raw";
    /// sensor_msgs/msg/Imu: the **true** IMU quantities (orientation, rate, specific force; no noise).
    pub const IMU_TRUTH: &str = "/imu/truth";
    /// geometry_msgs/msg/WrenchStamped, right foot: the **true** contact wrench in the sole frame.
    pub const RIGHT_WRENCH: &str = "/foot/right/wrench";
    /// geometry_msgs/msg/WrenchStamped, left foot: the **true** contact wrench in the sole frame.
    pub const LEFT_WRENCH: &str = "/foot/left/wrench";
    /// sensor_msgs/msg/JointState, right foot board: fsr1..fsr4, raw counts as `position`, forces [N] as
    /// `effort`.
    pub const RIGHT_FSR: &str = "/foot/right/fsr";
    /// sensor_msgs/msg/JointState, left foot board: fsr1..fsr4, raw counts as `position`, forces [N] as
    /// `effort`.
    pub const LEFT_FSR: &str = "/foot/left/fsr";
    /// geometry_msgs/msg/PointStamped, right foot: the centre of pressure the FSR board measures [m], sole
    /// frame (NaN with no load).
    pub const RIGHT_COP: &str = "/foot/right/cop";
    /// geometry_msgs/msg/PointStamped, left foot: the centre of pressure the FSR board measures [m], sole
    /// frame (NaN with no load).
    pub const LEFT_COP: &str = "/foot/left/cop";
    /// tf2_msgs/msg/TFMessage: the **true** poses (world → root, parent → child per joint).
    pub const TF: &str = "/tf";
    /// tf2_msgs/msg/TFMessage, latched.
    pub const TF_STATIC: &str = "/tf_static";
    /// std_msgs/msg/String, latched.
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
    /// geometry_msgs/msg/WrenchStamped: external pushes (forces on bodies), one message per push, stamped when
    /// applied; declared on the first push.
    pub const EXTERNAL_WRENCH: &str = "/external_wrench";
    /// nav_msgs/Odometry: the ball's true pose and twist (scenes with a ball).
    pub const BALL: &str = "/ball";
}

/// Which foot a foot topic belongs to: `/foot/right/...`, `/foot/left/...`, or `/foot/<name>/...` for a
/// foot that is neither.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Foot {
    /// The right foot (`/foot/right/...`).
    Right,
    /// The left foot (`/foot/left/...`).
    Left,
    /// Another foot, by its name (`/foot/<name>/...`; characters a ROS name cannot hold become `_`).
    Named(String),
}

impl Foot {
    /// The foot of a configured foot name: `right`, `right_*`, `r_*` are [`Foot::Right`]; `left`, `left_*`,
    /// `l_*` are [`Foot::Left`] (the MRL-HSL's `r_foot` / `l_foot`); any other name is [`Foot::Named`].
    pub fn from_name(name: &str) -> Foot {
        let n = name.to_ascii_lowercase();
        let side = |s: &str, short: &str| {
            n == s || n.starts_with(&format!("{s}_")) || n.starts_with(&format!("{short}_"))
        };
        if side("right", "r") {
            Foot::Right
        } else if side("left", "l") {
            Foot::Left
        } else {
            Foot::Named(name.to_string())
        }
    }

    /// The topic segment after `/foot/`.
    pub fn segment(&self) -> String {
        match self {
            Foot::Right => "right".into(),
            Foot::Left => "left".into(),
            Foot::Named(n) => {
                let mut s: String = n
                    .chars()
                    .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                    .collect();
                if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
                    s.insert(0, 'f');
                }
                s
            }
        }
    }

    /// The topic `/foot/<segment>/<leaf>` (`leaf`: `wrench`, `fsr`, `cop`).
    pub fn topic(&self, leaf: &str) -> String {
        format!("/foot/{}/{leaf}", self.segment())
    }
}

/// One IMU sample in ROS conventions (sensor_msgs/Imu).
#[derive(Debug, Clone, PartialEq)]
pub struct ImuSample {
    /// Frame of the measurement (the IMU link).
    pub frame_id: String,
    /// Orientation of the IMU frame in the world, quaternion in ROS order (x, y, z, w) [-].
    pub orientation_xyzw: [f64; 4],
    /// Row-major covariance of the orientation [rad²]; all 0 = unknown, element 0 = −1: no orientation.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity in the IMU frame [rad/s].
    pub angular_velocity: [f64; 3],
    /// Row-major covariance of the angular velocity [(rad/s)²].
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration (specific force, +9.81 on z at rest) in the IMU frame [m/s²].
    pub linear_acceleration: [f64; 3],
    /// Row-major covariance of the linear acceleration [(m/s²)²].
    pub linear_acceleration_covariance: [f64; 9],
}

/// A diagonal 3 × 3 covariance (row-major) with `variance` on the diagonal.
fn diagonal(variance: f64) -> [f64; 9] {
    let mut c = [0.0; 9];
    c[0] = variance;
    c[4] = variance;
    c[8] = variance;
    c
}

impl ImuSample {
    /// A sample with unknown (zero) covariances.
    pub fn new(
        frame_id: &str,
        orientation_xyzw: [f64; 4],
        angular_velocity: [f64; 3],
        linear_acceleration: [f64; 3],
    ) -> ImuSample {
        ImuSample {
            frame_id: frame_id.to_string(),
            orientation_xyzw,
            orientation_covariance: [0.0; 9],
            angular_velocity,
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration,
            linear_acceleration_covariance: [0.0; 9],
        }
    }

    /// A sample of a sensor with no orientation output, as REP-145 asks: orientation (0, 0, 0, 1) with
    /// `orientation_covariance[0] = −1` ("no estimate"), and diagonal rate and acceleration covariances of the
    /// white-noise standard deviations `gyro_std` [rad/s] and `accel_std` [m/s²] (0: exact or unknown, as ROS
    /// reads an all-zero covariance).
    pub fn without_orientation(
        frame_id: &str,
        angular_velocity: [f64; 3],
        gyro_std: f64,
        linear_acceleration: [f64; 3],
        accel_std: f64,
    ) -> ImuSample {
        let mut orientation_covariance = [0.0; 9];
        orientation_covariance[0] = -1.0;
        ImuSample {
            frame_id: frame_id.to_string(),
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            orientation_covariance,
            angular_velocity,
            angular_velocity_covariance: diagonal(gyro_std * gyro_std),
            linear_acceleration,
            linear_acceleration_covariance: diagonal(accel_std * accel_std),
        }
    }
}

/// One transform for `/tf` or `/tf_static` (geometry_msgs/TransformStamped): `parent_from_child`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformRecord {
    /// Parent frame (`header.frame_id`).
    pub parent: String,
    /// Child frame (`child_frame_id`).
    pub child: String,
    /// Child origin in the parent frame [m].
    pub translation: [f64; 3],
    /// Child orientation in the parent frame, quaternion in ROS order (x, y, z, w) [-].
    pub rotation_xyzw: [f64; 4],
}

/// The register writes to one servo at one time, for `/servo/command` (one DiagnosticStatus: `name` the
/// joint, `hardware_id` `dynamixel:<id>`, one KeyValue per register with its value in register units).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServoWrite {
    /// The joint's name.
    pub joint: String,
    /// The servo's Dynamixel ID.
    pub id: u8,
    /// (control-table register name, value [register units]), e.g. `("goal_position", 2100)`.
    pub registers: Vec<(&'static str, i64)>,
}

/// The time stamp of recording time 0 (see the [module docs](super), "Time").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StartStamp {
    /// Stamps are the simulation time: recording time 0 is stamp 0 (1970-01-01 as a date). The ROS 2
    /// simulator convention: play back with `/clock` (recorded) and `use_sim_time`. The default.
    #[default]
    SimTime,
    /// Recording time 0 is the wall clock (UNIX time) when the recorder is created.
    WallClock,
    /// Recording time 0 is this UNIX time [ns].
    Nanoseconds(u64),
}

impl StartStamp {
    /// The latest start stamp [ns]: a ROS 2 `builtin_interfaces/Time` (int32 seconds) holds a day of
    /// recording after it (2038-01-18).
    pub const LATEST_NS: u64 = (i32::MAX as u64 - 86_400) * 1_000_000_000;
}

/// How a [`Recorder`] creates its file, stamps its messages and cuts its chunks.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Replace an existing file. Default `false`: an existing path is [`RecordError::Exists`] and the file is
    /// left untouched.
    pub overwrite: bool,
    /// The stamp of recording time 0. Default [`StartStamp::SimTime`].
    pub start_stamp: StartStamp,
    /// Longest span of log time in one chunk [s] (recording time). Every completed chunk is flushed to the
    /// file, so a process killed outright loses at most this much plus one sample. Default 1 s.
    pub chunk_duration: f64,
    /// Largest message data in one chunk [bytes]. Default 1 MiB.
    pub chunk_bytes: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            overwrite: false,
            start_stamp: StartStamp::SimTime,
            chunk_duration: 1.0,
            chunk_bytes: 1 << 20,
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages written, all channels.
    pub message_count: u64,
}

#[derive(Debug, Clone, Copy)]
struct Channel {
    id: u16,
    sequence: u32,
    ty: ChannelType,
}

/// A channel's message type: a ROS 2 type of [`MessageType`], or a schema registered by name
/// ([`Recorder::ensure_channel`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ChannelType {
    Ros(MessageType),
    Custom(&'static str),
}

impl ChannelType {
    fn schema_name(self) -> String {
        match self {
            ChannelType::Ros(t) => t.schema_name(),
            ChannelType::Custom(name) => name.to_string(),
        }
    }
}

/// The channels every recording declares when it is created, with their QoS (depth, durability).
const CHANNELS: &[(&str, MessageType, Durability, u32)] = &[
    (topics::CLOCK, MessageType::Clock, Durability::Volatile, 1),
    (
        topics::JOINT_STATES,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::JOINT_COMMANDS,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::ENCODERS,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::SERVO_PRESENT,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::SERVO_COMMAND,
        MessageType::DiagnosticArray,
        Durability::Volatile,
        100,
    ),
    (topics::IMU, MessageType::Imu, Durability::Volatile, 10),
    (
        topics::IMU_RAW,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::IMU_TRUTH,
        MessageType::Imu,
        Durability::Volatile,
        10,
    ),
    (
        topics::RIGHT_WRENCH,
        MessageType::WrenchStamped,
        Durability::Volatile,
        10,
    ),
    (
        topics::LEFT_WRENCH,
        MessageType::WrenchStamped,
        Durability::Volatile,
        10,
    ),
    (
        topics::RIGHT_FSR,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::LEFT_FSR,
        MessageType::JointState,
        Durability::Volatile,
        10,
    ),
    (
        topics::RIGHT_COP,
        MessageType::PointStamped,
        Durability::Volatile,
        10,
    ),
    (
        topics::LEFT_COP,
        MessageType::PointStamped,
        Durability::Volatile,
        10,
    ),
    (
        topics::TF,
        MessageType::TfMessage,
        Durability::Volatile,
        100,
    ),
    (
        topics::TF_STATIC,
        MessageType::TfMessage,
        Durability::TransientLocal,
        1,
    ),
    (
        topics::ROBOT_DESCRIPTION,
        MessageType::String,
        Durability::TransientLocal,
        1,
    ),
];

/// The fsr names of a foot board message.
const FSR_NAMES: [&str; 4] = ["fsr1", "fsr2", "fsr3", "fsr4"];

/// An MCAP recording in the ROS 2 profile; see the [module docs](super).
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: BTreeMap<String, Channel>,
    schema_ids: BTreeMap<MessageType, u16>,
    message_count: u64,
    start_ns: u64,
    chunk_ns: u64,
    chunk_bytes_max: u64,
    /// Log time of the first message of the open chunk [ns]; `None`: no message since the last flush.
    chunk_start: Option<u64>,
    chunk_bytes: u64,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("open", &self.writer.is_some())
            .field("message_count", &self.message_count)
            .field("start_ns", &self.start_ns)
            .finish()
    }
}

/// Nanoseconds since the UNIX epoch now.
fn wall_clock_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

impl Recorder {
    /// Creates the file at `path` with the default [`RecorderOptions`] (an existing file is
    /// [`RecordError::Exists`] and stays untouched; stamps are the simulation time) and writes the header, the
    /// schemas and the channels, so that an unwritable path fails before any simulation runs.
    pub fn create(path: impl AsRef<Path>) -> Result<Recorder, RecordError> {
        Recorder::create_with(path, &RecorderOptions::default())
    }

    /// Creates the file at `path` with `options` and writes the header, the schemas, the channels and the
    /// `hsl` metadata record (start stamp, wall clock at creation), flushed to the file.
    pub fn create_with(
        path: impl AsRef<Path>,
        options: &RecorderOptions,
    ) -> Result<Recorder, RecordError> {
        let path = path.as_ref().to_path_buf();
        let invalid = |name: &'static str, value: f64, reason: &'static str| {
            Err(RecordError::InvalidOption {
                path: path.clone(),
                name,
                value,
                reason,
            })
        };
        if !(options.chunk_duration.is_finite() && options.chunk_duration > 0.0) {
            return invalid(
                "chunk_duration",
                options.chunk_duration,
                "a finite duration > 0 s",
            );
        }
        if options.chunk_bytes == 0 {
            return invalid("chunk_bytes", 0.0, "at least 1 byte");
        }
        let start_ns = match options.start_stamp {
            StartStamp::SimTime => 0,
            StartStamp::WallClock => wall_clock_ns(),
            StartStamp::Nanoseconds(ns) => ns,
        };
        if start_ns > StartStamp::LATEST_NS {
            return invalid(
                "start_stamp",
                start_ns as f64 * 1e-9,
                "a UNIX time [s] that a ROS 2 stamp (int32 seconds) can hold, before 2038-01-18",
            );
        }
        let file = if options.overwrite {
            File::create(&path)
        } else {
            OpenOptions::new().write(true).create_new(true).open(&path)
        }
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                RecordError::Exists { path: path.clone() }
            } else {
                RecordError::Create {
                    path: path.clone(),
                    source,
                }
            }
        })?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("hsl-sim ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            // Chunks are cut by the recorder (duration and size) and each is flushed when complete; in
            // memory until then, so the file never holds half a chunk with a placeholder header.
            .chunk_size(None)
            .disable_seeking(true)
            .create(BufWriter::new(file))
            .map_err(|source| RecordError::Write {
                path: path.clone(),
                topic: "<header>".to_string(),
                source,
            })?;
        let mut rec = Recorder {
            path,
            writer: Some(writer),
            channels: BTreeMap::new(),
            schema_ids: BTreeMap::new(),
            message_count: 0,
            start_ns,
            chunk_ns: (options.chunk_duration * 1e9).round().max(1.0) as u64,
            chunk_bytes_max: options.chunk_bytes,
            chunk_start: None,
            chunk_bytes: 0,
        };
        for &(topic, ty, durability, depth) in CHANNELS {
            rec.declare(topic, ty, QosProfile { depth, durability })?;
        }
        // No wall-clock time in the file unless the stamps are taken from it: the same run, the same bytes.
        rec.write_metadata(
            "hsl",
            &[
                ("start_stamp_ns", start_ns.to_string()),
                (
                    "time",
                    "log time = publish time = header stamp = start_stamp_ns + recording time"
                        .to_string(),
                ),
            ],
        )?;
        rec.flush()?;
        Ok(rec)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// The stamp of recording time 0 [ns since the UNIX epoch].
    pub fn start_stamp_ns(&self) -> u64 {
        self.start_ns
    }

    fn write_err(&self, topic: &str, source: mcap::McapError) -> RecordError {
        RecordError::Write {
            path: self.path.clone(),
            topic: topic.to_string(),
            source,
        }
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, RecordError> {
        self.writer.as_mut().ok_or_else(|| RecordError::Finished {
            path: self.path.clone(),
        })
    }

    /// Declares `topic` with message type `ty` (its schema on first use) and the QoS `qos`.
    fn declare(
        &mut self,
        topic: &str,
        ty: MessageType,
        qos: QosProfile,
    ) -> Result<(), RecordError> {
        let schema_id = match self.schema_ids.get(&ty) {
            Some(&id) => id,
            None => {
                let r = self.writer()?.add_schema(
                    &ty.schema_name(),
                    "ros2msg",
                    definition(ty).as_bytes(),
                );
                let id = r.map_err(|e| self.write_err(topic, e))?;
                self.schema_ids.insert(ty, id);
                id
            }
        };
        self.add_channel(topic, schema_id, ChannelType::Ros(ty), qos)
    }

    /// Adds the channel `topic` (CDR messages of schema `schema_id`, type `ty`) with the QoS `qos`.
    fn add_channel(
        &mut self,
        topic: &str,
        schema_id: u16,
        ty: ChannelType,
        qos: QosProfile,
    ) -> Result<(), RecordError> {
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos.to_yaml())]);
        let r = self
            .writer()?
            .add_channel(schema_id, topic, "cdr", &metadata);
        let id = r.map_err(|e| self.write_err(topic, e))?;
        self.channels.insert(
            topic.to_string(),
            Channel {
                id,
                sequence: 0,
                ty,
            },
        );
        Ok(())
    }

    /// The recording time `t` [s] as a stamp [ns].
    pub(super) fn stamp(&self, topic: &str, t: f64) -> Result<u64, RecordError> {
        let ns = (t * 1e9).round();
        let limit = (i32::MAX as u64 * 1_000_000_000 - self.start_ns) as f64;
        if !(t.is_finite() && t >= 0.0 && ns < limit) {
            return Err(RecordError::InvalidTime {
                path: self.path.clone(),
                topic: topic.to_string(),
                t,
            });
        }
        Ok(self.start_ns + ns as u64)
    }

    /// Registers a channel beyond the ROS 2 message types of [`MessageType`] (a `ros2msg` schema given as text, CDR
    /// messages) if it is not there yet: the hook of additive writers such as
    /// [`Recorder::write_scene`](super::scene_update). Write on it with [`Recorder::write_custom`].
    pub(super) fn ensure_channel(
        &mut self,
        topic: &'static str,
        schema_name: &'static str,
        schema_text: &str,
        qos: QosProfile,
    ) -> Result<(), RecordError> {
        if self.channels.contains_key(topic) {
            return Ok(());
        }
        let r = self
            .writer()?
            .add_schema(schema_name, "ros2msg", schema_text.as_bytes());
        let schema_id = r.map_err(|e| self.write_err(topic, e))?;
        self.add_channel(topic, schema_id, ChannelType::Custom(schema_name), qos)
    }

    /// Writes one message on a channel registered by [`Recorder::ensure_channel`].
    pub(super) fn write_custom(
        &mut self,
        topic: &'static str,
        ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let ty = match self.channels.get(topic) {
            Some(ch) => ch.ty,
            None => panic!("{topic}: write_custom before ensure_channel"),
        };
        self.write_as(topic, ty, ns, data)
    }

    /// Writes one message on `topic` (declared on first use; it must keep its type), cutting the chunk first
    /// when this message would take it beyond the duration or size bound.
    fn write(
        &mut self,
        topic: &str,
        ty: MessageType,
        ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        self.write_as(topic, ChannelType::Ros(ty), ns, data)
    }

    fn write_as(
        &mut self,
        topic: &str,
        ty: ChannelType,
        ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        self.writer()?;
        if let Some(start) = self.chunk_start
            && (ns.saturating_sub(start) > self.chunk_ns
                || self.chunk_bytes + data.len() as u64 > self.chunk_bytes_max)
        {
            self.flush()?;
        }
        let ch = match self.channels.get(topic) {
            Some(ch) if ch.ty == ty => *ch,
            Some(ch) => {
                return Err(RecordError::TopicType {
                    path: self.path.clone(),
                    topic: topic.to_string(),
                    declared: ch.ty.schema_name(),
                    requested: ty.schema_name(),
                });
            }
            None => {
                let ChannelType::Ros(ty) = ty else {
                    unreachable!("a custom channel is declared by ensure_channel")
                };
                let qos = QosProfile {
                    depth: 10,
                    durability: Durability::Volatile,
                };
                self.declare(topic, ty, qos)?;
                self.channels[topic]
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: ch.sequence,
            log_time: ns,
            publish_time: ns,
        };
        let r = self.writer()?.write_to_known_channel(&header, data);
        r.map_err(|e| self.write_err(topic, e))?;
        if let Some(c) = self.channels.get_mut(topic) {
            c.sequence = c.sequence.wrapping_add(1);
        }
        self.message_count += 1;
        self.chunk_start.get_or_insert(ns);
        self.chunk_bytes += data.len() as u64;
        Ok(())
    }

    fn check_len(
        &self,
        topic: &str,
        what: &'static str,
        expected: usize,
        got: usize,
    ) -> Result<(), RecordError> {
        if got == expected || got == 0 && what != "position" {
            Ok(())
        } else {
            Err(RecordError::LengthMismatch {
                path: self.path.clone(),
                topic: topic.to_string(),
                what,
                expected,
                got,
            })
        }
    }

    /// `/clock` at recording time `t` [s].
    pub fn write_clock(&mut self, t: f64) -> Result<(), RecordError> {
        let topic = topics::CLOCK;
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.time(ns);
        self.write(topic, MessageType::Clock, ns, w.as_bytes())
    }

    /// A sensor_msgs/JointState on `topic` at recording time `t` [s]: `names`, `position`, `velocity`,
    /// `effort` (`velocity` and `effort` may be empty, as ROS allows; otherwise one per name). The units are
    /// the topic's (see the [module docs](super)).
    pub fn write_joint_state<S: AsRef<str>>(
        &mut self,
        topic: &str,
        t: f64,
        names: &[S],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<(), RecordError> {
        let ns = self.stamp(topic, t)?;
        self.check_len(topic, "position", names.len(), position.len())?;
        self.check_len(topic, "velocity", names.len(), velocity.len())?;
        self.check_len(topic, "effort", names.len(), effort.len())?;
        let mut w = CdrWriter::new();
        w.header(ns, "");
        w.string_sequence(names);
        w.f64_sequence(position);
        w.f64_sequence(velocity);
        w.f64_sequence(effort);
        self.write(topic, MessageType::JointState, ns, w.as_bytes())
    }

    /// `/joint_states` at recording time `t` [s]: joint `names`, the true `position` [rad], `velocity` [rad/s]
    /// and `effort` [N m] (`velocity` and `effort` may be empty).
    pub fn write_joint_states<S: AsRef<str>>(
        &mut self,
        t: f64,
        names: &[S],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<(), RecordError> {
        self.write_joint_state(topics::JOINT_STATES, t, names, position, velocity, effort)
    }

    /// `/imu` at recording time `t` [s].
    pub fn write_imu(&mut self, t: f64, imu: &ImuSample) -> Result<(), RecordError> {
        self.write_imu_to(topics::IMU, t, imu)
    }

    /// A sensor_msgs/Imu on `topic` (`/imu`, `/imu/truth`) at recording time `t` [s].
    pub fn write_imu_to(
        &mut self,
        topic: &str,
        t: f64,
        imu: &ImuSample,
    ) -> Result<(), RecordError> {
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.header(ns, &imu.frame_id);
        w.quaternion_xyzw(imu.orientation_xyzw);
        w.f64_array(&imu.orientation_covariance);
        w.vector3(imu.angular_velocity);
        w.f64_array(&imu.angular_velocity_covariance);
        w.vector3(imu.linear_acceleration);
        w.f64_array(&imu.linear_acceleration_covariance);
        self.write(topic, MessageType::Imu, ns, w.as_bytes())
    }

    /// A geometry_msgs/WrenchStamped on `topic` in `frame_id`.
    fn write_wrench(
        &mut self,
        topic: &str,
        t: f64,
        frame_id: &str,
        force: [f64; 3],
        torque: [f64; 3],
    ) -> Result<(), RecordError> {
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.header(ns, frame_id);
        w.vector3(force);
        w.vector3(torque);
        self.write(topic, MessageType::WrenchStamped, ns, w.as_bytes())
    }

    /// `/foot/<foot>/wrench` at recording time `t` [s]: the contact `force` [N] and `torque` [N m] on the foot,
    /// in `frame_id` (the sole frame, torque about its origin).
    pub fn write_foot_wrench(
        &mut self,
        t: f64,
        foot: &Foot,
        frame_id: &str,
        force: [f64; 3],
        torque: [f64; 3],
    ) -> Result<(), RecordError> {
        self.write_wrench(&foot.topic("wrench"), t, frame_id, force, torque)
    }

    /// `/foot/<foot>/fsr` at recording time `t` [s] (sensor_msgs/JointState, `header.frame_id` the sole frame):
    /// names fsr1..fsr4 = back-right, back-left, front-left, front-right; `position` the raw counts [counts,
    /// 1 count = 1 mN], `effort` the sensor forces [N]. One force per count, or no forces.
    pub fn write_foot_fsr(
        &mut self,
        t: f64,
        foot: &Foot,
        frame_id: &str,
        raw: &[u16],
        forces: &[f64],
    ) -> Result<(), RecordError> {
        let topic = foot.topic("fsr");
        let ns = self.stamp(&topic, t)?;
        let names = &FSR_NAMES[..raw.len().min(4)];
        self.check_len(&topic, "position", 4, raw.len())?;
        self.check_len(&topic, "effort", 4, forces.len())?;
        let mut w = CdrWriter::new();
        w.header(ns, frame_id);
        w.string_sequence(names);
        let counts: Vec<f64> = raw.iter().map(|&c| f64::from(c)).collect();
        w.f64_sequence(&counts);
        w.f64_sequence(&[]);
        w.f64_sequence(forces);
        self.write(&topic, MessageType::JointState, ns, w.as_bytes())
    }

    /// `/foot/<foot>/cop` at recording time `t` [s]: the centre of pressure the foot board measures, (x, y)
    /// in `frame_id` (the sole frame) [m], z = 0; `None` (no load) is written as NaN.
    pub fn write_foot_cop(
        &mut self,
        t: f64,
        foot: &Foot,
        frame_id: &str,
        cop: Option<[f64; 2]>,
    ) -> Result<(), RecordError> {
        let topic = foot.topic("cop");
        let ns = self.stamp(&topic, t)?;
        let [x, y] = cop.unwrap_or([f64::NAN; 2]);
        let z = if cop.is_some() { 0.0 } else { f64::NAN };
        let mut w = CdrWriter::new();
        w.header(ns, frame_id);
        w.vector3([x, y, z]);
        self.write(&topic, MessageType::PointStamped, ns, w.as_bytes())
    }

    /// `/servo/command` at recording time `t` [s], the time the registers were written: one DiagnosticStatus
    /// per servo in `writes` (level OK, `name` the joint, `hardware_id` `dynamixel:<id>`, `message` `write`,
    /// one KeyValue per register: its control-table name and value [register units]).
    pub fn write_servo_command(
        &mut self,
        t: f64,
        writes: &[ServoWrite],
    ) -> Result<(), RecordError> {
        let topic = topics::SERVO_COMMAND;
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.header(ns, "");
        w.sequence_len(writes.len());
        for s in writes {
            w.u8(0);
            w.string(&s.joint);
            w.string("write");
            w.string(&format!("dynamixel:{}", s.id));
            w.sequence_len(s.registers.len());
            for (k, v) in &s.registers {
                w.string(k);
                w.string(&v.to_string());
            }
        }
        self.write(topic, MessageType::DiagnosticArray, ns, w.as_bytes())
    }

    /// `/external_wrench` at recording time `t` [s], when a push is applied: the `force` [N] and `torque`
    /// [N m] on body `body`, expressed in that body's frame about its origin (`header.frame_id` = `body`).
    pub fn write_external_wrench(
        &mut self,
        t: f64,
        body: &str,
        force: [f64; 3],
        torque: [f64; 3],
    ) -> Result<(), RecordError> {
        self.write_wrench(topics::EXTERNAL_WRENCH, t, body, force, torque)
    }

    /// `/ball` at recording time `t` [s] (nav_msgs/Odometry, zero covariances: the truth): the ball's pose in
    /// `world` (`header.frame_id`, `child_frame_id` `ball`), its `velocity` [m/s] and `angular_velocity` [rad/s]
    /// given in the world frame and written, as nav_msgs/Odometry asks, in the child (ball) frame.
    pub fn write_ball(
        &mut self,
        t: f64,
        position: [f64; 3],
        rotation_xyzw: [f64; 4],
        velocity: [f64; 3],
        angular_velocity: [f64; 3],
    ) -> Result<(), RecordError> {
        let topic = topics::BALL;
        let ns = self.stamp(topic, t)?;
        let [x, y, z, w] = rotation_xyzw;
        let ball_from_world = rapier3d_f64::math::Rotation::from_xyzw(x, y, z, w).inverse();
        let in_ball =
            |v: [f64; 3]| (ball_from_world * rapier3d_f64::math::Vector::from_array(v)).to_array();
        let mut c = CdrWriter::new();
        c.header(ns, "world");
        c.string(crate::scene::BALL_FRAME);
        c.vector3(position);
        c.quaternion_xyzw(rotation_xyzw);
        c.f64_array(&[0.0; 36]);
        c.vector3(in_ball(velocity));
        c.vector3(in_ball(angular_velocity));
        c.f64_array(&[0.0; 36]);
        self.write(topic, MessageType::Odometry, ns, c.as_bytes())
    }

    fn write_tf_on(
        &mut self,
        topic: &'static str,
        t: f64,
        tfs: &[TransformRecord],
    ) -> Result<(), RecordError> {
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.sequence_len(tfs.len());
        for tf in tfs {
            w.header(ns, &tf.parent);
            w.string(&tf.child);
            w.vector3(tf.translation);
            w.quaternion_xyzw(tf.rotation_xyzw);
        }
        self.write(topic, MessageType::TfMessage, ns, w.as_bytes())
    }

    /// `/tf` at recording time `t` [s]: the moving transforms.
    pub fn write_tf(&mut self, t: f64, transforms: &[TransformRecord]) -> Result<(), RecordError> {
        self.write_tf_on(topics::TF, t, transforms)
    }

    /// `/tf_static` at recording time `t` [s]: the fixed transforms (latched; write once).
    pub fn write_tf_static(
        &mut self,
        t: f64,
        transforms: &[TransformRecord],
    ) -> Result<(), RecordError> {
        self.write_tf_on(topics::TF_STATIC, t, transforms)
    }

    /// `/robot_description` at recording time `t` [s]: the URDF text (latched; write once).
    pub fn write_robot_description(&mut self, t: f64, urdf: &str) -> Result<(), RecordError> {
        let topic = topics::ROBOT_DESCRIPTION;
        let ns = self.stamp(topic, t)?;
        let mut w = CdrWriter::new();
        w.string(urdf);
        self.write(topic, MessageType::String, ns, w.as_bytes())
    }

    /// An MCAP metadata record `name` with string `entries` (outside the chunks; it closes the open chunk).
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: &[(&str, String)],
    ) -> Result<(), RecordError> {
        let metadata = mcap::records::Metadata {
            name: name.to_string(),
            metadata: entries
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
        };
        let r = self.writer()?.write_metadata(&metadata);
        r.map_err(|e| self.write_err("<metadata>", e))?;
        self.chunk_start = None;
        self.chunk_bytes = 0;
        Ok(())
    }

    /// Completes the open chunk and flushes the file's buffers (the file stays open; a process killed after
    /// this leaves every message so far readable by a streaming reader and by [`super::recover`]).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        if let Some(w) = self.writer.as_mut() {
            let r = w.flush();
            r.map_err(|e| self.write_err("<flush>", e))?;
        }
        self.chunk_start = None;
        self.chunk_bytes = 0;
        Ok(())
    }

    /// Writes the summary and the footer and closes the file.
    pub fn finish(mut self) -> Result<RecordingSummary, RecordError> {
        self.finish_in_place()?;
        Ok(RecordingSummary {
            path: self.path.clone(),
            message_count: self.message_count,
        })
    }

    fn finish_in_place(&mut self) -> Result<(), RecordError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        let fail = |source: Box<dyn std::error::Error + Send + Sync>| RecordError::Finish {
            path: self.path.clone(),
            source,
        };
        writer.finish().map_err(|e| fail(Box::new(e)))?;
        let buf = writer.into_inner();
        let file = buf
            .into_inner()
            .map_err(|e| fail(Box::new(e.into_error())))?;
        file.sync_all().map_err(|e| fail(Box::new(e)))?;
        Ok(())
    }
}

impl Drop for Recorder {
    /// Finishes a recording that was not finished (errors are ignored here: call [`Recorder::finish`] to see them).
    fn drop(&mut self) {
        let _ = self.finish_in_place();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foot_names_map_to_the_agreed_sides() {
        for (name, foot) in [
            ("r_foot", Foot::Right),
            ("right", Foot::Right),
            ("Right_Foot", Foot::Right),
            ("l_foot", Foot::Left),
            ("left_sole", Foot::Left),
        ] {
            assert_eq!(Foot::from_name(name), foot, "{name}");
        }
        // Not a side: the foot's own name, made a valid ROS name.
        let f = Foot::from_name("rear paw");
        assert_eq!(f, Foot::Named("rear paw".into()));
        assert_eq!(f.topic("fsr"), "/foot/rear_paw/fsr");
        assert_eq!(Foot::from_name("2nd").topic("cop"), "/foot/f2nd/cop");
        assert_eq!(Foot::from_name("lfoot").segment(), "lfoot");
    }
}
