//! The robot configuration file (`robot.toml`): what a URDF cannot hold.
//!
//! [`RobotConfig`] mirrors the whole file: `[robot]`, `[servo_common]`, `[servo."MX-28"]` (and the other
//! models), the `[[joint]]` table, `[sensor.imu]`, `[sensor.fsr]` with its `[[sensor.fsr.foot]]`, `[contact]`
//! and `[collision]`. Unknown keys are rejected (a typo must not silently fall back to a default), and
//! [`RobotConfig::validate`] checks every number (finite, positive where a physical quantity must be), the joint
//! IDs (1..=253, unique), the servo model names, the direction signs, the IMU axis maps and the FSR rectangle.
//! Every error names the file and the key.
//!
//! Units are SI unless a key says otherwise (ticks, counts, register units).
//!
//! # Joint-angle convention
//! A joint angle `q` [rad] and a Dynamixel position `ticks` relate by
//! `q = (ticks − center_ticks − zero_offset_ticks) · 2π / ticks_per_revolution · direction`
//! (see [`TickMap`]).
//!
//! # Defaults for a URDF without a configuration
//! [`RobotConfig::default_for_joints`] gives every joint an MX-106 (the strongest servo, the one of the legs) with
//! IDs 1, 2, … in the order given, no zero offset, direction +1 and paper sign +1; everything else (servo
//! datasheets, sensors, contact, collision) is copied from the built-in MRL-HSL file, so the sensor frames
//! (`imu`, `r_sole`, `l_sole`) must exist in that URDF for the sensors to be attached.
// Units in brackets (`[rad]`, `[N m]`) are the house style, not intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The built-in MRL-HSL configuration text (`assets/robots/mrl_hsl/robot.toml`).
pub const BUILTIN_ROBOT_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/robot.toml"
));

/// The name used as the file of the built-in configuration in errors.
pub const BUILTIN_SOURCE: &str = "<builtin>/assets/robots/mrl_hsl/robot.toml";

/// The servo model that [`RobotConfig::default_for_joints`] gives every joint.
pub const DEFAULT_SERVO_MODEL: &str = "MX-106";

/// Errors of reading or validating a robot configuration.
#[derive(Debug, thiserror::Error, strum::IntoStaticStr, strum::VariantNames)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read robot configuration {path}: {source}")]
    Io {
        /// The file that was read.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the expected layout (missing key, wrong type, unknown key).
    #[error("{file}: {source}")]
    Parse {
        /// The file (or `<builtin>` / `<string>`).
        file: String,
        /// The TOML error, with line, column and key.
        #[source]
        source: Box<toml::de::Error>,
    },
    /// A number is NaN, infinite, or outside the range its quantity allows.
    #[error("{file}: key `{key}` = {value} {unit}: {reason}")]
    InvalidValue {
        /// The file.
        file: String,
        /// The full key, e.g. `servo."MX-28".resistance`.
        key: String,
        /// The value as read.
        value: f64,
        /// The unit of the value, e.g. `Ohm`.
        unit: &'static str,
        /// What is wrong, e.g. `must be > 0`.
        reason: &'static str,
    },
    /// A joint names a servo model that has no `[servo."…"]` table.
    #[error(
        "{file}: joint `{joint}`: key `servo` = {model:?} is not a known servo model (known: {known})"
    )]
    UnknownServoModel {
        /// The file.
        file: String,
        /// The joint name.
        joint: String,
        /// The model name as written.
        model: String,
        /// The models that are defined, comma separated.
        known: String,
    },
    /// Two joints share a Dynamixel ID.
    #[error("{file}: joints `{first}` and `{second}` share key `id` = {id}")]
    DuplicateJointId {
        /// The file.
        file: String,
        /// The Dynamixel ID [1..=253].
        id: i64,
        /// The first joint with this ID.
        first: String,
        /// The second joint with this ID.
        second: String,
    },
    /// Two joints share a name.
    #[error("{file}: joint name `{name}` appears twice in [[joint]]")]
    DuplicateJointName {
        /// The file.
        file: String,
        /// The joint name.
        name: String,
    },
    /// A Dynamixel ID is outside 1..=253 (0 is unused by convention here, 254 is broadcast).
    #[error("{file}: joint `{joint}`: key `id` = {id} is outside 1..=253")]
    JointIdOutOfRange {
        /// The file.
        file: String,
        /// The joint name.
        joint: String,
        /// The ID as written.
        id: i64,
    },
    /// A sign key (`direction`, `paper_sign`) is not +1 or −1.
    #[error("{file}: joint `{joint}`: key `{key}` = {value} must be +1 or -1")]
    InvalidSign {
        /// The file.
        file: String,
        /// The joint name.
        joint: String,
        /// The key (`direction` or `paper_sign`).
        key: &'static str,
        /// The value as written.
        value: i64,
    },
    /// A zero offset is so large that q = 0 is outside 0..=4095 ticks.
    #[error(
        "{file}: joint `{joint}`: key `zero_offset_ticks` = {value} ticks puts q = 0 outside 0..{ticks_per_rev}"
    )]
    ZeroOffsetOutOfRange {
        /// The file.
        file: String,
        /// The joint name.
        joint: String,
        /// The offset [ticks].
        value: i64,
        /// Ticks per revolution.
        ticks_per_rev: i64,
    },
    /// An IMU axis map entry is not one of `+x`, `-x`, `+y`, `-y`, `+z`, `-z`, or the three entries do not use
    /// each axis once.
    #[error(
        "{file}: key `{key}` = {value:?}: expected three distinct entries of +x, -x, +y, -y, +z, -z"
    )]
    InvalidAxisMap {
        /// The file.
        file: String,
        /// The key, e.g. `sensor.imu.gyro_raw_axes`.
        key: String,
        /// The entries as written.
        value: Vec<String>,
    },
    /// The four FSR points of a foot are not an axis-aligned rectangle in the order back-right, back-left,
    /// front-left, front-right.
    #[error("{file}: foot `{foot}`: key `sensor.fsr.foot.points`: {reason}")]
    InvalidFsrLayout {
        /// The file.
        file: String,
        /// The foot name.
        foot: String,
        /// What is wrong.
        reason: String,
    },
    /// An integer register value is out of its range.
    #[error("{file}: key `{key}` = {value} is outside {min}..={max}")]
    IntegerOutOfRange {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// The value as written.
        value: i64,
        /// Smallest allowed value.
        min: i64,
        /// Largest allowed value.
        max: i64,
    },
}

/// `[robot]`: names and files of the robot.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// Robot name.
    pub name: String,
    /// URDF file, relative to the configuration file.
    pub urdf: String,
    /// Kinematics file (D-H chains), relative to the configuration file.
    pub kinematics: String,
    /// Name of the free-floating root link.
    pub base_link: String,
    /// Height of the base link origin above the floor with both soles on the floor at q = 0 [m].
    pub standing_height: f64,
}

/// `[servo_common]`: what all Dynamixel MX servos share (Protocol 1.0 e-Manual).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoCommon {
    /// Supply voltage [V].
    pub supply_voltage: f64,
    /// Encoder resolution [ticks per revolution].
    pub ticks_per_revolution: u32,
    /// Position of q = 0 before the zero offset [ticks].
    pub center_ticks: u32,
    /// Full-scale PWM and torque-limit register value [PWM units] (1023).
    pub pwm_max: u32,
    /// Firmware control loop rate [Hz].
    pub rate: f64,
    /// Moving / present speed unit [rad/s per unit].
    pub speed_unit: f64,
    /// Present load unit [fraction of the maximum torque per unit].
    pub load_unit: f64,
    /// Position error at or below which the Moving flag clears [ticks].
    pub moving_threshold_ticks: f64,
    /// P gain scale [PWM per tick per P_gain unit] (e-Manual Kp = P_gain / 8).
    pub p_gain_scale: f64,
    /// I gain scale [PWM per tick·second per I_gain unit] (e-Manual Ki = I_gain · 1000 / 2048).
    pub i_gain_scale: f64,
    /// D gain scale [PWM per tick/second per D_gain unit] (e-Manual Kd = D_gain · 4 / 1000).
    pub d_gain_scale: f64,
    /// Factory P gain [register units].
    pub default_p_gain: u8,
    /// Factory I gain [register units].
    pub default_i_gain: u8,
    /// Factory D gain [register units].
    pub default_d_gain: u8,
    /// Dead band of the gear train [rad].
    pub backlash: f64,
    /// Whether the backlash is modelled.
    pub backlash_enabled: bool,
    /// Bus latency between a register write and the firmware seeing it [s].
    pub command_latency: f64,
}

/// `[servo."MODEL"]`: the datasheet and derived DC-motor parameters of one servo model (the *datasheet model*),
/// with the parameters identified from measurements in the optional sub-table `[servo."MODEL".identified]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoModelParams {
    /// Gear reduction N [motor rad per output rad].
    pub gear_ratio: f64,
    /// Stall torque at the supply voltage [N m].
    pub stall_torque: f64,
    /// Stall current at the supply voltage [A].
    pub stall_current: f64,
    /// No-load speed at the supply voltage [rad/s].
    pub no_load_speed: f64,
    /// Winding resistance [Ohm].
    pub resistance: f64,
    /// Torque constant, motor side [N m/A].
    pub torque_constant: f64,
    /// Back-EMF constant, motor side [V s/rad].
    pub back_emf_constant: f64,
    /// Winding inductance [H]; 0 = not modelled.
    pub inductance: f64,
    /// Rotor inertia, motor side [kg m²].
    pub rotor_inertia: f64,
    /// Viscous friction at the output [N m s/rad].
    pub viscous_friction: f64,
    /// Coulomb friction at the output [N m].
    pub coulomb_friction: f64,
    /// Servo mass [kg].
    pub mass: f64,
    /// `[servo."MODEL".identified]`: the parameters identified from measurements (the *identified model*,
    /// [`crate::servo::ServoModelKind::Identified`]); `None`: the model has no measurement and the identified
    /// model is the datasheet one.
    #[serde(default)]
    pub identified: Option<ServoIdentified>,
}

/// `[servo."MODEL".identified]`: the drive train and firmware of one servo model as measured (values and
/// sources in `robot.toml` and `docs/model-discrepancies.md`). The gear ratio, stall torque (the present-load
/// unit), mass and the firmware's I and D scaling stay those of the datasheet table.
///
/// Friction at the output: `τ_f = −viscous·q̇ − (coulomb + stribeck·exp(−|q̇/stribeck_velocity|^stribeck_exponent))
/// ·sign(q̇)`, a bounded reaction at rest (Coulomb with a Stribeck rise at low speed, the BAM M2 form; `stribeck = 0`
/// is BAM's M1, Coulomb + viscous).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoIdentified {
    /// Winding resistance R [Ohm].
    pub resistance: f64,
    /// Torque constant Kt, motor side [N m/A].
    pub torque_constant: f64,
    /// Back-EMF constant Ke, motor side [V s/rad].
    pub back_emf_constant: f64,
    /// Winding inductance [H]; 0 = not modelled.
    pub inductance: f64,
    /// Rotor inertia, motor side [kg m²] (the joint armature is `rotor_inertia · gear_ratio²`).
    pub rotor_inertia: f64,
    /// Viscous friction at the output [N m s/rad].
    pub viscous_friction: f64,
    /// Coulomb friction at the output [N m].
    pub coulomb_friction: f64,
    /// Extra dry friction at rest, fading with speed (Stribeck) [N m]; 0 = none.
    #[serde(default)]
    pub stribeck_friction: f64,
    /// Stribeck velocity [rad/s].
    #[serde(default = "default_stribeck_velocity")]
    pub stribeck_velocity: f64,
    /// Stribeck exponent [-].
    #[serde(default = "default_stribeck_exponent")]
    pub stribeck_exponent: f64,
    /// The firmware's PWM per tick of position error per P-gain unit [PWM per tick per P unit].
    pub p_gain_scale: f64,
    /// The largest duty cycle the H-bridge delivers [-] (0..=1): `V = min(|PWM|/pwm_max, max_duty) · V_supply`.
    pub max_duty: f64,
}

fn default_stribeck_velocity() -> f64 {
    1.0
}

fn default_stribeck_exponent() -> f64 {
    2.0
}

impl ServoModelParams {
    /// The reflected rotor inertia at the output, `rotor_inertia · gear_ratio²` [kg m²]: the joint armature.
    pub fn armature(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }

    /// The back-EMF damping at the output, `N² · Kt · Ke / R` [N m s/rad] (valid with no inductance).
    pub fn back_emf_damping(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.torque_constant * self.back_emf_constant
            / self.resistance
    }

    /// The stall torque the motor constants give at `voltage` [V], `N · Kt · V / R` [N m].
    pub fn model_stall_torque(&self, voltage: f64) -> f64 {
        self.gear_ratio * self.torque_constant * voltage / self.resistance
    }
}

/// `[[joint]]`: one actuated joint.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    /// URDF joint name.
    pub name: String,
    /// Dynamixel ID [1..=253].
    pub id: u8,
    /// Servo model, a key of `[servo]` (e.g. `MX-106`).
    pub servo: String,
    /// Calibration offset added to the center for q = 0 [ticks].
    pub zero_offset_ticks: i32,
    /// +1: positive q = increasing ticks; −1: the reverse.
    pub direction: i8,
    /// q_paper = paper_sign · q (the paper's D-H convention) [±1].
    pub paper_sign: i8,
}

/// The affine map between a joint angle and Dynamixel position ticks for one joint:
/// `q = (ticks − center − zero_offset) · 2π / ticks_per_rev · direction`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct TickMap {
    /// Position of q = 0 before the offset [ticks].
    pub center_ticks: f64,
    /// Calibration offset [ticks].
    pub zero_offset_ticks: f64,
    /// +1 or −1.
    pub direction: f64,
    /// Encoder resolution [ticks per revolution].
    pub ticks_per_revolution: f64,
}

impl TickMap {
    /// The MX default: 4096 ticks per revolution, centre 2048, no offset, direction +1.
    pub const MX_DEFAULT: TickMap = TickMap {
        center_ticks: 2048.0,
        zero_offset_ticks: 0.0,
        direction: 1.0,
        ticks_per_revolution: 4096.0,
    };

    /// Radians per tick [rad].
    pub fn rad_per_tick(&self) -> f64 {
        std::f64::consts::TAU / self.ticks_per_revolution
    }

    /// Joint angle [rad] of a (possibly fractional) position [ticks].
    pub fn rad_from_ticks(&self, ticks: f64) -> f64 {
        (ticks - self.center_ticks - self.zero_offset_ticks) * self.rad_per_tick() * self.direction
    }

    /// Position [ticks] (fractional, not rounded or clamped) of a joint angle `q` [rad].
    pub fn ticks_from_rad(&self, q: f64) -> f64 {
        q * self.direction / self.rad_per_tick() + self.center_ticks + self.zero_offset_ticks
    }

    /// Nearest integer position [ticks] of a joint angle `q` [rad], not clamped to 0..=4095.
    pub fn ticks_from_rad_rounded(&self, q: f64) -> i64 {
        self.ticks_from_rad(q).round() as i64
    }
}

/// One signed axis of an axis map: raw channel = `sign` · SI component `axis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SignedAxis {
    /// SI axis index: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// +1 or −1.
    pub sign: i8,
}

impl SignedAxis {
    fn parse(s: &str) -> Option<SignedAxis> {
        let mut chars = s.trim().chars();
        let sign = match chars.next()? {
            '+' => 1,
            '-' => -1,
            _ => return None,
        };
        let axis = match chars.next()? {
            'x' | 'X' => 0,
            'y' | 'Y' => 1,
            'z' | 'Z' => 2,
            _ => return None,
        };
        chars.next().is_none().then_some(SignedAxis { axis, sign })
    }
}

/// `[sensor.imu]`: the CM730 accelerometer and gyro.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImuConfig {
    /// URDF frame of the board (x forward, y left, z up).
    pub frame: String,
    /// Accelerometer full scale [m/s²] (±4 g).
    pub accel_range: f64,
    /// Accelerometer scale [counts per m/s²].
    pub accel_counts_per_unit: f64,
    /// Gyro full scale [rad/s].
    pub gyro_range: f64,
    /// Gyro scale [counts per rad/s].
    pub gyro_counts_per_unit: f64,
    /// Raw value of zero [counts] (512).
    pub raw_center: u16,
    /// Largest raw value [counts] (1023).
    pub raw_max: u16,
    /// Raw accelerometer channel i = sign · SI axis, as `["+x", "+y", "+z"]`.
    pub accel_raw_axes: Vec<String>,
    /// Raw gyro channel i = sign · SI axis, as `["+y", "-x", "+z"]`.
    pub gyro_raw_axes: Vec<String>,
    /// Accelerometer white noise, standard deviation per sample [m/s²].
    pub accel_noise_std: f64,
    /// Accelerometer bias in the IMU frame [m/s²].
    pub accel_bias: [f64; 3],
    /// Gyro white noise, standard deviation per sample [rad/s].
    pub gyro_noise_std: f64,
    /// Gyro bias in the IMU frame [rad/s].
    pub gyro_bias: [f64; 3],
    /// Accelerometer turn-on bias: each axis draws a constant offset with this standard deviation from the
    /// seed, on top of `accel_bias` [m/s²] (0 = none).
    #[serde(default)]
    pub accel_bias_std: f64,
    /// Gyro turn-on bias (zero-rate level), drawn per axis from the seed, on top of `gyro_bias` [rad/s]
    /// (0 = none).
    #[serde(default)]
    pub gyro_bias_std: f64,
    /// The accelerometer chip's resolution: SI readings are rounded to multiples of it [m/s²] (0 = none).
    #[serde(default)]
    pub accel_resolution: f64,
    /// The gyro chip's resolution: SI readings are rounded to multiples of it [rad/s] (0 = none).
    #[serde(default)]
    pub gyro_resolution: f64,
    /// Sample rate [Hz].
    pub rate: f64,
}

impl ImuConfig {
    /// The parsed accelerometer axis map (validated by [`RobotConfig::validate`]; identity if malformed).
    pub fn accel_axes(&self) -> [SignedAxis; 3] {
        parse_axes(&self.accel_raw_axes).unwrap_or(IDENTITY_AXES)
    }

    /// The parsed gyro axis map (validated by [`RobotConfig::validate`]; identity if malformed).
    pub fn gyro_axes(&self) -> [SignedAxis; 3] {
        parse_axes(&self.gyro_raw_axes).unwrap_or(IDENTITY_AXES)
    }
}

const IDENTITY_AXES: [SignedAxis; 3] = [
    SignedAxis { axis: 0, sign: 1 },
    SignedAxis { axis: 1, sign: 1 },
    SignedAxis { axis: 2, sign: 1 },
];

fn parse_axes(v: &[String]) -> Option<[SignedAxis; 3]> {
    if v.len() != 3 {
        return None;
    }
    let a = [
        SignedAxis::parse(&v[0])?,
        SignedAxis::parse(&v[1])?,
        SignedAxis::parse(&v[2])?,
    ];
    let mut seen = [false; 3];
    for s in &a {
        if seen[s.axis] {
            return None;
        }
        seen[s.axis] = true;
    }
    Some(a)
}

/// A side of the robot: which foot, leg or arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The robot's left (+y).
    Left,
    /// The robot's right (−y).
    Right,
}

impl Side {
    /// `"left"` or `"right"`, the one spelling of the API, the configuration and the topics.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

impl FromStr for Side {
    type Err = String;

    /// `"left"` or `"right"`; anything else is an error that lists them.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "left" => Ok(Side::Left),
            "right" => Ok(Side::Right),
            _ => Err(format!(
                "unknown side `{s}` (expected \"left\" or \"right\")"
            )),
        }
    }
}

/// `[[sensor.fsr.foot]]`: the four force sensors of one foot.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FsrFoot {
    /// Foot name (`r_foot`, `l_foot`).
    pub name: String,
    /// Which foot (`"left"` or `"right"`); each side at most once.
    pub side: Side,
    /// URDF sole frame the points are given in.
    pub frame: String,
    /// Dynamixel ID of the foot board.
    pub board_id: u8,
    /// Sensor positions in the sole frame [m], order fsr1..fsr4 = back-right, back-left, front-left, front-right.
    pub points: [[f64; 3]; 4],
}

/// `[sensor.fsr]`: the foot force sensors.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FsrConfig {
    /// Scale [counts per N] (1000: 1 count = 1 mN).
    pub counts_per_newton: f64,
    /// Saturation [counts] (65535).
    pub max_counts: u16,
    /// Full scale of fsr_x / fsr_y [counts] (254).
    pub cop_max: u8,
    /// fsr_x / fsr_y with no load [counts] (255).
    pub cop_no_load: u8,
    /// White noise per sensor, standard deviation per sample [N].
    pub noise_std: f64,
    /// White noise per sensor proportional to its force, standard deviation per sample as a fraction of
    /// the force [-] (0 = none).
    #[serde(default)]
    pub noise_fraction: f64,
    /// Sample rate [Hz].
    pub rate: f64,
    /// The feet.
    pub foot: Vec<FsrFoot>,
}

/// `[sensor]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// The CM730 IMU.
    pub imu: ImuConfig,
    /// The foot force sensors.
    pub fsr: FsrConfig,
}

/// `[contact]`: floor contact.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Coulomb friction coefficient [-].
    pub friction: f64,
    /// Restitution coefficient [-].
    pub restitution: f64,
}

/// `[collision]`: self collision.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Whether links collide with each other.
    pub self_collision: bool,
    /// Link pairs never tested against each other (besides adjacent links).
    pub exclude_pairs: Vec<[String; 2]>,
}

/// The whole robot configuration (`robot.toml`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// `[robot]`.
    pub robot: RobotSection,
    /// `[servo_common]`.
    pub servo_common: ServoCommon,
    /// `[servo."MODEL"]`, by model name.
    pub servo: BTreeMap<String, ServoModelParams>,
    /// `[[joint]]`, in file order.
    #[serde(rename = "joint")]
    pub joints: Vec<JointConfig>,
    /// `[sensor]`.
    pub sensor: SensorConfig,
    /// `[contact]`.
    pub contact: ContactConfig,
    /// `[collision]`.
    pub collision: CollisionConfig,
    /// The file this came from (for error messages).
    #[serde(skip)]
    source: String,
}

impl FromStr for RobotConfig {
    type Err = ConfigError;

    /// Parses and validates a configuration text; errors name the file `<string>`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Self::from_toml_str(text, "<string>")
    }
}

impl RobotConfig {
    /// The built-in MRL-HSL configuration (embedded at compile time; parsed and validated once, then cloned).
    ///
    /// # Panics
    /// Never for the shipped file: a unit test checks that it parses and validates.
    pub fn builtin() -> RobotConfig {
        static BUILTIN: std::sync::OnceLock<RobotConfig> = std::sync::OnceLock::new();
        BUILTIN
            .get_or_init(|| {
                Self::from_toml_str(BUILTIN_ROBOT_TOML, BUILTIN_SOURCE)
                    .expect("the built-in robot.toml is valid (checked by a unit test)")
            })
            .clone()
    }

    /// Reads, parses and validates a configuration file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<RobotConfig, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates a configuration text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<RobotConfig, ConfigError> {
        let mut cfg: RobotConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.to_string(),
            source: Box::new(e),
        })?;
        cfg.source = file.to_string();
        cfg.validate()?;
        Ok(cfg)
    }

    /// Defaults for a URDF given without a configuration: every joint in `names` gets an
    /// [`DEFAULT_SERVO_MODEL`] (MX-106) with ID 1, 2, … in the order given, zero offset 0, direction +1 and paper
    /// sign +1. Servo datasheets, `[servo_common]`, sensors, contact and collision are those of the built-in
    /// MRL-HSL file (its IMU frame `imu` and sole frames `r_sole` / `l_sole` may not exist in another URDF: the
    /// simulator then leaves those sensors out). `[robot]` names are left empty, except the standing height.
    ///
    /// More than 253 joints cannot have distinct IDs: the result then fails [`RobotConfig::validate`].
    pub fn default_for_joints<S: AsRef<str>>(names: &[S]) -> RobotConfig {
        let mut cfg = Self::builtin();
        cfg.source = "<defaults>".to_string();
        cfg.robot = RobotSection {
            name: String::new(),
            urdf: String::new(),
            kinematics: String::new(),
            base_link: String::new(),
            standing_height: cfg.robot.standing_height,
        };
        cfg.collision.exclude_pairs.clear();
        cfg.joints = names
            .iter()
            .enumerate()
            .map(|(i, n)| JointConfig {
                name: n.as_ref().to_string(),
                id: u8::try_from(i + 1).unwrap_or(0),
                servo: DEFAULT_SERVO_MODEL.to_string(),
                zero_offset_ticks: 0,
                direction: 1,
                paper_sign: 1,
            })
            .collect();
        cfg
    }

    /// The file this configuration came from (`<builtin>…`, `<string>`, `<defaults>` or a path).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&JointConfig> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The joint with Dynamixel ID `id`.
    pub fn joint_by_id(&self, id: u8) -> Option<&JointConfig> {
        self.joints.iter().find(|j| j.id == id)
    }

    /// The index of the joint called `name` in [`RobotConfig::joints`].
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The datasheet of the servo of `joint` (validated to exist).
    pub fn servo_params(&self, joint: &JointConfig) -> Option<&ServoModelParams> {
        self.servo.get(&joint.servo)
    }

    /// The tick ↔ radian map of `joint`.
    pub fn tick_map(&self, joint: &JointConfig) -> TickMap {
        TickMap {
            center_ticks: f64::from(self.servo_common.center_ticks),
            zero_offset_ticks: f64::from(joint.zero_offset_ticks),
            direction: f64::from(joint.direction),
            ticks_per_revolution: f64::from(self.servo_common.ticks_per_revolution),
        }
    }

    /// Joint angle [rad] of `joint` at position `ticks` [ticks].
    pub fn rad_from_ticks(&self, joint: &JointConfig, ticks: f64) -> f64 {
        self.tick_map(joint).rad_from_ticks(ticks)
    }

    /// Position [ticks] (fractional) of `joint` at angle `q` [rad].
    pub fn ticks_from_rad(&self, joint: &JointConfig, q: f64) -> f64 {
        self.tick_map(joint).ticks_from_rad(q)
    }

    /// The FSR foot called `name`.
    pub fn fsr_foot(&self, name: &str) -> Option<&FsrFoot> {
        self.sensor.fsr.foot.iter().find(|f| f.name == name)
    }

    /// Checks every value; see the module docs. Called by every loader.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let file = self.source.as_str();
        let v = Validator { file };
        let r = &self.robot;
        v.finite("robot.standing_height", r.standing_height, "m")?;

        let c = &self.servo_common;
        v.positive("servo_common.supply_voltage", c.supply_voltage, "V")?;
        v.int_range(
            "servo_common.ticks_per_revolution",
            c.ticks_per_revolution.into(),
            2,
            1 << 20,
        )?;
        v.int_range(
            "servo_common.center_ticks",
            c.center_ticks.into(),
            0,
            i64::from(c.ticks_per_revolution) - 1,
        )?;
        v.int_range("servo_common.pwm_max", c.pwm_max.into(), 1, 65535)?;
        v.positive("servo_common.rate", c.rate, "Hz")?;
        v.positive("servo_common.speed_unit", c.speed_unit, "rad/s")?;
        v.positive("servo_common.load_unit", c.load_unit, "1")?;
        v.non_negative(
            "servo_common.moving_threshold_ticks",
            c.moving_threshold_ticks,
            "ticks",
        )?;
        v.non_negative("servo_common.p_gain_scale", c.p_gain_scale, "PWM/tick")?;
        v.non_negative("servo_common.i_gain_scale", c.i_gain_scale, "PWM/(tick s)")?;
        v.non_negative("servo_common.d_gain_scale", c.d_gain_scale, "PWM s/tick")?;
        v.non_negative("servo_common.backlash", c.backlash, "rad")?;
        v.non_negative("servo_common.command_latency", c.command_latency, "s")?;

        for (name, s) in &self.servo {
            let k = |f: &str| format!("servo.{name:?}.{f}");
            v.positive(&k("gear_ratio"), s.gear_ratio, "1")?;
            v.positive(&k("stall_torque"), s.stall_torque, "N m")?;
            v.positive(&k("stall_current"), s.stall_current, "A")?;
            v.positive(&k("no_load_speed"), s.no_load_speed, "rad/s")?;
            v.positive(&k("resistance"), s.resistance, "Ohm")?;
            v.positive(&k("torque_constant"), s.torque_constant, "N m/A")?;
            v.positive(&k("back_emf_constant"), s.back_emf_constant, "V s/rad")?;
            v.non_negative(&k("inductance"), s.inductance, "H")?;
            v.non_negative(&k("rotor_inertia"), s.rotor_inertia, "kg m^2")?;
            v.non_negative(&k("viscous_friction"), s.viscous_friction, "N m s/rad")?;
            v.non_negative(&k("coulomb_friction"), s.coulomb_friction, "N m")?;
            v.non_negative(&k("mass"), s.mass, "kg")?;
            if let Some(m) = &s.identified {
                let k = |f: &str| format!("servo.{name:?}.identified.{f}");
                v.positive(&k("resistance"), m.resistance, "Ohm")?;
                v.positive(&k("torque_constant"), m.torque_constant, "N m/A")?;
                v.positive(&k("back_emf_constant"), m.back_emf_constant, "V s/rad")?;
                v.non_negative(&k("inductance"), m.inductance, "H")?;
                v.non_negative(&k("rotor_inertia"), m.rotor_inertia, "kg m^2")?;
                v.non_negative(&k("viscous_friction"), m.viscous_friction, "N m s/rad")?;
                v.non_negative(&k("coulomb_friction"), m.coulomb_friction, "N m")?;
                v.non_negative(&k("stribeck_friction"), m.stribeck_friction, "N m")?;
                v.positive(&k("stribeck_velocity"), m.stribeck_velocity, "rad/s")?;
                v.positive(&k("stribeck_exponent"), m.stribeck_exponent, "1")?;
                v.non_negative(&k("p_gain_scale"), m.p_gain_scale, "PWM/tick")?;
                v.positive(&k("max_duty"), m.max_duty, "1")?;
                if m.max_duty > 1.0 {
                    return Err(v.fail(&k("max_duty"), m.max_duty, "1", "must be <= 1"));
                }
            }
        }

        let mut by_id: BTreeMap<u8, &str> = BTreeMap::new();
        let mut names: BTreeMap<&str, ()> = BTreeMap::new();
        for j in &self.joints {
            if names.insert(j.name.as_str(), ()).is_some() {
                return Err(ConfigError::DuplicateJointName {
                    file: file.to_string(),
                    name: j.name.clone(),
                });
            }
            if !(1..=253).contains(&j.id) {
                return Err(ConfigError::JointIdOutOfRange {
                    file: file.to_string(),
                    joint: j.name.clone(),
                    id: j.id.into(),
                });
            }
            if let Some(first) = by_id.insert(j.id, &j.name) {
                return Err(ConfigError::DuplicateJointId {
                    file: file.to_string(),
                    id: j.id.into(),
                    first: first.to_string(),
                    second: j.name.clone(),
                });
            }
            if !self.servo.contains_key(&j.servo) {
                return Err(ConfigError::UnknownServoModel {
                    file: file.to_string(),
                    joint: j.name.clone(),
                    model: j.servo.clone(),
                    known: self.servo.keys().cloned().collect::<Vec<_>>().join(", "),
                });
            }
            for (key, value) in [("direction", j.direction), ("paper_sign", j.paper_sign)] {
                if value != 1 && value != -1 {
                    return Err(ConfigError::InvalidSign {
                        file: file.to_string(),
                        joint: j.name.clone(),
                        key,
                        value: value.into(),
                    });
                }
            }
            let zero = i64::from(c.center_ticks) + i64::from(j.zero_offset_ticks);
            if !(0..i64::from(c.ticks_per_revolution)).contains(&zero) {
                return Err(ConfigError::ZeroOffsetOutOfRange {
                    file: file.to_string(),
                    joint: j.name.clone(),
                    value: j.zero_offset_ticks.into(),
                    ticks_per_rev: c.ticks_per_revolution.into(),
                });
            }
        }

        let imu = &self.sensor.imu;
        v.positive("sensor.imu.accel_range", imu.accel_range, "m/s^2")?;
        v.positive(
            "sensor.imu.accel_counts_per_unit",
            imu.accel_counts_per_unit,
            "counts/(m/s^2)",
        )?;
        v.positive("sensor.imu.gyro_range", imu.gyro_range, "rad/s")?;
        v.positive(
            "sensor.imu.gyro_counts_per_unit",
            imu.gyro_counts_per_unit,
            "counts/(rad/s)",
        )?;
        v.int_range(
            "sensor.imu.raw_center",
            imu.raw_center.into(),
            0,
            imu.raw_max.into(),
        )?;
        v.non_negative("sensor.imu.accel_noise_std", imu.accel_noise_std, "m/s^2")?;
        v.non_negative("sensor.imu.gyro_noise_std", imu.gyro_noise_std, "rad/s")?;
        for (i, b) in imu.accel_bias.iter().enumerate() {
            v.finite(&format!("sensor.imu.accel_bias[{i}]"), *b, "m/s^2")?;
        }
        for (i, b) in imu.gyro_bias.iter().enumerate() {
            v.finite(&format!("sensor.imu.gyro_bias[{i}]"), *b, "rad/s")?;
        }
        v.non_negative("sensor.imu.accel_bias_std", imu.accel_bias_std, "m/s^2")?;
        v.non_negative("sensor.imu.gyro_bias_std", imu.gyro_bias_std, "rad/s")?;
        v.non_negative("sensor.imu.accel_resolution", imu.accel_resolution, "m/s^2")?;
        v.non_negative("sensor.imu.gyro_resolution", imu.gyro_resolution, "rad/s")?;
        v.positive("sensor.imu.rate", imu.rate, "Hz")?;
        for (key, axes) in [
            ("sensor.imu.accel_raw_axes", &imu.accel_raw_axes),
            ("sensor.imu.gyro_raw_axes", &imu.gyro_raw_axes),
        ] {
            if parse_axes(axes).is_none() {
                return Err(ConfigError::InvalidAxisMap {
                    file: file.to_string(),
                    key: key.to_string(),
                    value: axes.clone(),
                });
            }
        }

        let fsr = &self.sensor.fsr;
        v.positive(
            "sensor.fsr.counts_per_newton",
            fsr.counts_per_newton,
            "counts/N",
        )?;
        v.non_negative("sensor.fsr.noise_std", fsr.noise_std, "N")?;
        v.non_negative("sensor.fsr.noise_fraction", fsr.noise_fraction, "1")?;
        v.positive("sensor.fsr.rate", fsr.rate, "Hz")?;
        for (k, foot) in fsr.foot.iter().enumerate() {
            if let Some(first) = fsr.foot[..k].iter().find(|f| f.side == foot.side) {
                return Err(ConfigError::InvalidFsrLayout {
                    file: file.to_string(),
                    foot: foot.name.clone(),
                    reason: format!(
                        "side = \"{}\" is already foot `{}`'s",
                        foot.side.name(),
                        first.name
                    ),
                });
            }
            for (i, p) in foot.points.iter().enumerate() {
                for (a, x) in p.iter().enumerate() {
                    v.finite(
                        &format!("sensor.fsr.foot[{}].points[{i}][{a}]", foot.name),
                        *x,
                        "m",
                    )?;
                }
            }
            check_fsr_rectangle(file, foot)?;
        }

        v.non_negative("contact.friction", self.contact.friction, "1")?;
        v.non_negative("contact.restitution", self.contact.restitution, "1")?;
        Ok(())
    }
}

/// Checks that the FSR points are an axis-aligned rectangle: back-right, back-left, front-left, front-right.
fn check_fsr_rectangle(file: &str, foot: &FsrFoot) -> Result<(), ConfigError> {
    let [br, bl, fl, fr] = foot.points;
    let err = |reason: String| ConfigError::InvalidFsrLayout {
        file: file.to_string(),
        foot: foot.name.clone(),
        reason,
    };
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    if !(same(br[0], bl[0]) && same(fl[0], fr[0]) && same(br[1], fr[1]) && same(bl[1], fl[1])) {
        return Err(err(format!(
            "points {:?} are not an axis-aligned rectangle (back x, left y shared)",
            foot.points
        )));
    }
    if fl[0] <= br[0] {
        return Err(err(format!(
            "front x = {} m must be greater than back x = {} m",
            fl[0], br[0]
        )));
    }
    if bl[1] <= br[1] {
        return Err(err(format!(
            "left y = {} m must be greater than right y = {} m",
            bl[1], br[1]
        )));
    }
    Ok(())
}

struct Validator<'a> {
    file: &'a str,
}

impl Validator<'_> {
    fn fail(&self, key: &str, value: f64, unit: &'static str, reason: &'static str) -> ConfigError {
        ConfigError::InvalidValue {
            file: self.file.to_string(),
            key: key.to_string(),
            value,
            unit,
            reason,
        }
    }

    fn finite(&self, key: &str, value: f64, unit: &'static str) -> Result<(), ConfigError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(self.fail(key, value, unit, "must be finite"))
        }
    }

    fn positive(&self, key: &str, value: f64, unit: &'static str) -> Result<(), ConfigError> {
        self.finite(key, value, unit)?;
        if value > 0.0 {
            Ok(())
        } else {
            Err(self.fail(key, value, unit, "must be > 0"))
        }
    }

    fn non_negative(&self, key: &str, value: f64, unit: &'static str) -> Result<(), ConfigError> {
        self.finite(key, value, unit)?;
        if value >= 0.0 {
            Ok(())
        } else {
            Err(self.fail(key, value, unit, "must be >= 0"))
        }
    }

    fn int_range(&self, key: &str, value: i64, min: i64, max: i64) -> Result<(), ConfigError> {
        if (min..=max).contains(&value) {
            Ok(())
        } else {
            Err(ConfigError::IntegerOutOfRange {
                file: self.file.to_string(),
                key: key.to_string(),
                value,
                min,
                max,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(replace: &str, by: &str) -> Result<RobotConfig, ConfigError> {
        assert!(BUILTIN_ROBOT_TOML.contains(replace), "fixture: {replace}");
        RobotConfig::from_toml_str(&BUILTIN_ROBOT_TOML.replacen(replace, by, 1), "test.toml")
    }

    #[test]
    fn builtin_parses_and_validates() {
        let c = RobotConfig::builtin();
        assert_eq!(c.joints.len(), 20);
        assert_eq!(c.servo.len(), 3);
        assert_eq!(c.joint_by_id(13).unwrap().name, "r_knee");
        assert_eq!(c.joint("head_tilt").unwrap().servo, "MX-28");
        assert_eq!(c.joint_index("l_shoulder_pitch"), Some(1));
        assert_eq!(c.sensor.fsr.foot.len(), 2);
        assert_eq!(
            c.sensor.imu.gyro_axes()[1],
            SignedAxis { axis: 0, sign: -1 }
        );
        assert_eq!(c.source(), BUILTIN_SOURCE);
    }

    #[test]
    fn motor_constants_reproduce_the_datasheet_with_the_gear_friction() {
        // Ke is derived net of the output viscous friction: stall / (b_emf + b_visc) = no-load speed.
        let c = RobotConfig::builtin();
        for (m, b, rpm) in [
            ("MX-28", 0.384, 55.0),
            ("MX-64", 0.859, 63.0),
            ("MX-106", 1.733, 45.0),
        ] {
            let s = &c.servo[m];
            let d = s.back_emf_damping();
            assert!((d - b).abs() < 2e-3, "{m}: {d} N m s/rad");
            let stall = s.model_stall_torque(12.0);
            assert!((stall / s.stall_torque - 1.0).abs() < 1e-6, "{m}");
            let w = stall / (d + s.viscous_friction);
            assert!(
                (w * 30.0 / std::f64::consts::PI / rpm - 1.0).abs() < 1e-6,
                "{m}: {w} rad/s"
            );
        }
    }

    #[test]
    fn ticks_round_trip_with_offset_and_direction() {
        let mut c = RobotConfig::builtin();
        c.joints[0].zero_offset_ticks = 100;
        c.joints[0].direction = -1;
        let j = c.joints[0].clone();
        // q = (ticks − 2048 − 100)·2π/4096·(−1)
        let q = c.rad_from_ticks(&j, 2148.0 + 1024.0);
        assert!((q + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((c.ticks_from_rad(&j, q) - 3172.0).abs() < 1e-9);
        let m = TickMap::MX_DEFAULT;
        assert_eq!(m.ticks_from_rad_rounded(0.0), 2048);
        assert!((m.rad_from_ticks(4096.0) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn defaults_for_a_bare_urdf() {
        let c = RobotConfig::default_for_joints(&["a", "b", "c"]);
        assert_eq!(c.joints.len(), 3);
        assert_eq!(c.joint("c").unwrap().id, 3);
        assert!(c.joints.iter().all(|j| j.servo == DEFAULT_SERVO_MODEL));
        c.validate().unwrap();
        let many: Vec<String> = (0..254).map(|i| format!("j{i}")).collect();
        assert!(RobotConfig::default_for_joints(&many).validate().is_err());
    }

    #[test]
    fn unknown_servo_model_names_file_and_joint() {
        let e = with("servo = \"MX-28\"", "servo = \"MX-12\"").unwrap_err();
        let s = e.to_string();
        assert!(matches!(e, ConfigError::UnknownServoModel { .. }), "{s}");
        assert!(
            s.contains("test.toml") && s.contains("head_pan") && s.contains("MX-12"),
            "{s}"
        );
    }

    #[test]
    fn duplicate_and_out_of_range_ids() {
        let e = with("id = 2\n", "id = 1\n").unwrap_err();
        assert!(
            matches!(e, ConfigError::DuplicateJointId { id: 1, .. }),
            "{e}"
        );
        let e = with("id = 2\n", "id = 254\n").unwrap_err();
        assert!(
            matches!(e, ConfigError::JointIdOutOfRange { id: 254, .. }),
            "{e}"
        );
        let e = with("id = 2\n", "id = 0\n").unwrap_err();
        assert!(
            matches!(e, ConfigError::JointIdOutOfRange { id: 0, .. }),
            "{e}"
        );
    }

    #[test]
    fn negative_resistance_and_nan_name_the_key() {
        let e = with("resistance = 8.5714", "resistance = -8.5714").unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("servo.\"MX-28\".resistance") && s.contains("Ohm"),
            "{s}"
        );
        let e = with("stall_torque = 6.0", "stall_torque = nan").unwrap_err();
        assert!(
            matches!(e, ConfigError::InvalidValue { ref key, .. } if key == "servo.\"MX-64\".stall_torque"),
            "{e}"
        );
    }

    #[test]
    fn bad_sign_axis_fsr_and_unknown_key() {
        let e = with("direction = 1 ", "direction = 2 ").unwrap_err();
        assert!(matches!(e, ConfigError::InvalidSign { .. }), "{e}");
        let e = with("\"+y\", \"-x\", \"+z\"", "\"+y\", \"-y\", \"+z\"").unwrap_err();
        assert!(matches!(e, ConfigError::InvalidAxisMap { .. }), "{e}");
        let e = with(
            "[0.087, 0.037, 0], [0.087, -0.057, 0]",
            "[0.087, 0.037, 0], [0.08, -0.057, 0]",
        )
        .unwrap_err();
        assert!(matches!(e, ConfigError::InvalidFsrLayout { .. }), "{e}");
        let e = with("restitution = 0.0", "restitution = 0.0\nrestitutoin = 1.0").unwrap_err();
        assert!(
            matches!(e, ConfigError::Parse { .. }) && e.to_string().contains("test.toml"),
            "{e}"
        );
    }

    #[test]
    fn identified_tables_parse_and_are_validated() {
        let c = RobotConfig::builtin();
        for m in ["MX-28", "MX-64", "MX-106"] {
            let id = c.servo[m].identified.as_ref().expect(m);
            assert_eq!((id.p_gain_scale, id.max_duty), (0.25, 0.9625), "{m}");
        }
        // The BAM MX-106 armature, N^2 J_rotor.
        let mx106 = c.servo["MX-106"].identified.as_ref().unwrap();
        assert!((mx106.rotor_inertia * 225.0 * 225.0 - 0.026609234235148084).abs() < 1e-15);
        let e = with("max_duty = 0.9625", "max_duty = 1.5").unwrap_err();
        assert!(
            e.to_string()
                .contains("servo.\"MX-28\".identified.max_duty"),
            "{e}"
        );
        let e = with("resistance = 8.3", "resistance = 0.0").unwrap_err();
        assert!(matches!(e, ConfigError::InvalidValue { .. }), "{e}");
        // A model without measurements parses (the identified set is then the datasheet's).
        let start = BUILTIN_ROBOT_TOML
            .find("[servo.\"MX-28\".identified]")
            .unwrap();
        let end = start + BUILTIN_ROBOT_TOML[start..].find("\n\n").unwrap();
        let text = format!(
            "{}{}",
            &BUILTIN_ROBOT_TOML[..start],
            &BUILTIN_ROBOT_TOML[end..]
        );
        let bare = RobotConfig::from_toml_str(&text, "t.toml").unwrap();
        assert!(bare.servo["MX-28"].identified.is_none());
        assert!(bare.servo["MX-64"].identified.is_some());
    }

    #[test]
    fn missing_file_is_io_error_with_path() {
        let e = RobotConfig::from_file("/nonexistent/robot.toml").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/robot.toml"), "{e}");
    }
}
