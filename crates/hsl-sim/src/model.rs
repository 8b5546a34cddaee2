//! The immutable part of a simulation: robot tree, per-joint parameters, options.

use std::sync::Arc;

use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::SharedShape;

use crate::config::DEFAULT_SERVO_MODEL;
use crate::description::{Frame, RobotDescription};
use crate::servo::{ServoModelKind, ServoParams};
use crate::{LoadOptions, RobotConfig, SimError};

/// The built-in robot's URDF (assets/robots/mrl_hsl/robot.urdf), embedded.
pub const BUILTIN_URDF: &str = include_str!("../../../assets/robots/mrl_hsl/robot.urdf");

/// Per-joint physical parameters (from the robot configuration, or defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct JointParams {
    /// Dynamixel ID (1..=253).
    pub id: u8,
    /// Servo model name (`"MX-106"`), `None` for a passive joint.
    pub servo: Option<String>,
    /// Armature: reflected rotor inertia N²·J_rotor [kg m²], added to the joint's diagonal of the
    /// mass matrix.
    pub armature: f64,
    /// Passive viscous damping at the output [N m s/rad], integrated implicitly.
    pub damping: f64,
    /// Passive Coulomb (dry) friction at the output [N m].
    pub coulomb: f64,
}

/// How a step integrates the velocity-product forces (Coriolis, centrifugal, gyroscopic) of the
/// multibody's free motion ([`SimOptions::velocity_products`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VelocityProducts {
    /// Semi-implicitly (rapier's own integration, the default): the free accelerations solve
    /// `(M + dt·B) a = f`, `B` the derivative of the velocity products with respect to the
    /// velocities. Energy-stable: a chaotic double pendulum without damping never gains energy
    /// (`tests/physics.rs`).
    #[default]
    SemiImplicit,
    /// Explicitly: `M a = f`, the velocity products evaluated at the step's start, as MuJoCo's
    /// `Euler` and `implicitfast` integrators treat them (damping, armature, joint springs and
    /// contacts stay implicit). About 14 % less CPU per step on the MRL-HSL (no `B` to assemble,
    /// one factorization instead of two); the walks of the README's acceptance tables come out the
    /// same to their printed digits or within a few mm and tenths of a degree, but a fast chaotic
    /// swing without damping slowly gains energy (the double pendulum of `tests/physics.rs`: 1.2 %
    /// of its exchanged energy over 10 s).
    Explicit,
}

impl VelocityProducts {
    /// Every choice, in the order the error message names them.
    const ALL: [VelocityProducts; 2] = [VelocityProducts::SemiImplicit, VelocityProducts::Explicit];

    /// The name the CLI, Python and the error messages use.
    pub fn as_str(self) -> &'static str {
        match self {
            VelocityProducts::SemiImplicit => "semi-implicit",
            VelocityProducts::Explicit => "explicit",
        }
    }
}

impl std::str::FromStr for VelocityProducts {
    type Err = String;

    /// `semi-implicit` or `explicit` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim().to_ascii_lowercase();
        Self::ALL
            .into_iter()
            .find(|v| v.as_str() == name)
            .ok_or_else(|| {
                format!(
                    "unknown velocity-product integration {name:?}: expected `semi-implicit` or `explicit`"
                )
            })
    }
}

impl std::fmt::Display for VelocityProducts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Simulation options that every data value of a model shares.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Timestep of one [`crate::Sim::step`] [s]. Default 1 ms.
    pub dt: f64,
    /// Firmware (servo control loop) rate [Hz]. Default 1 kHz. When `dt` is longer than a servo
    /// period the step is split into `ceil(dt·rate)` physics substeps so that the firmware runs at
    /// its rate.
    pub servo_rate: f64,
    /// rapier solver iterations per physics step (each is a substep that rebuilds the multibody's
    /// mass matrix). Default 1, see the crate docs.
    pub solver_iterations: usize,
    /// How the free motion integrates the velocity-product forces: semi-implicitly (the default) or
    /// explicitly, as MuJoCo's `implicitfast` (faster; see [`VelocityProducts`]).
    pub velocity_products: VelocityProducts,
    /// rapier `length_unit` [m]: scales the allowed penetration (0.005·unit) and the prediction
    /// distance. Default 0.1 (0.5 mm slop).
    pub length_unit: f64,
    /// Reuse contact manifolds between steps when bodies barely move (rapier default `true`).
    pub contact_recycling: bool,
    /// Natural frequency of the floor's contacts [Hz] (self-contacts:
    /// [`SimOptions::self_contact_frequency`]). A contact is a
    /// spring-damper on its penetration, integrated implicitly with the rest of the step and
    /// scaled by the contact point's effective mass (MuJoCo's `solref` time constant idea):
    /// stiffness `m_eff·(2πf)²`, damping `2ζ·m_eff·2πf`. Default 12 Hz: the standing MRL-HSL
    /// (identified servos) sinks 0.96 mm (a vertical stiffness of 6.7e4 N/m for both soles, a
    /// carpet or artificial-turf floor); a 0.3 m drop peaks at ≈ 4.1 kN over ≈ 3 ms, within 10 % of
    /// the 0.2 ms step's peak. The effective mass includes the servos' armature, so the same
    /// frequency is stiffer with heavier rotors: at 25 Hz the identified servos (armature 3.5–6×
    /// the datasheet's) put a 0.3 m drop at 7.2 kN in 2 ms, 9 % apart between dt 1 ms and 0.2 ms.
    /// See the crate docs, "Contact and limits".
    pub contact_frequency: f64,
    /// Natural frequency of the robot's self-contacts (link against link) [Hz], the same law as
    /// [`SimOptions::contact_frequency`]. Default 25 Hz: links are hard plastic and aluminium, and
    /// a leg pushed into the other by a P 128 hip servo sinks ≤ 2 mm into it (2.8 mm at 12 Hz).
    pub self_contact_frequency: f64,
    /// Damping ratio ζ of every contact (see [`SimOptions::contact_frequency`]). Default 1
    /// (critically damped: a landing does not bounce).
    pub contact_damping_ratio: f64,
    /// Gravity magnitude [m/s²], acting along −z. Default 9.80665.
    pub gravity: f64,
    /// Coulomb friction coefficient of every contact (floor and self-contact); `None`: the
    /// configuration's `contact.friction` (0.6 for the MRL-HSL, as the authors' floor model).
    pub floor_friction: Option<f64>,
    /// Collide non-adjacent links with each other (minus the excluded pairs).
    pub self_collision: bool,
    /// Enforce the URDF joint limits.
    pub joint_limits: bool,
    /// Pin the root body to the world (for bench tests of single links); default `false`.
    pub fixed_base: bool,
    /// Root (chest) pose at reset; `None`: upright with the lowest collision point on the floor.
    pub initial_root_pose: Option<Pose>,
    /// A joint faster than this is divergence [rad/s or m/s]. Default 200.
    pub max_joint_speed: f64,
    /// A body faster than this is divergence [m/s]. Default 100.
    pub max_body_speed: f64,
    /// Apply the configured sensor noise and bias (`false`: exact readings).
    pub sensor_noise: bool,
    /// The servos' parameter set: measured ([`ServoModelKind::Identified`], the default) or the datasheet read
    /// back ([`ServoModelKind::Datasheet`], for comparison). It sets the armature too.
    pub servo_model: ServoModelKind,
    /// Servo supply voltage [V]; `None`: the configuration's `servo_common.supply_voltage` (12 V).
    pub supply_voltage: Option<f64>,
    /// The world around the robot: the ground (flat floor or RoboCup field) and an optional ball
    /// ([`crate::field`]). Default: the flat floor, no ball.
    pub scene: crate::field::SceneOptions,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: 1e-3,
            servo_rate: 1000.0,
            solver_iterations: 1,
            velocity_products: VelocityProducts::SemiImplicit,
            length_unit: 0.1,
            contact_recycling: true,
            contact_frequency: 12.0,
            self_contact_frequency: 25.0,
            contact_damping_ratio: 1.0,
            gravity: 9.80665,
            floor_friction: None,
            self_collision: true,
            joint_limits: true,
            fixed_base: false,
            initial_root_pose: None,
            max_joint_speed: 200.0,
            max_body_speed: 100.0,
            sensor_noise: true,
            servo_model: ServoModelKind::Identified,
            supply_voltage: None,
            scene: crate::field::SceneOptions::default(),
        }
    }
}

impl SimOptions {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        let p = crate::error::check_parameter;
        p(
            "dt",
            self.dt,
            self.dt > 0.0 && self.dt <= 0.05,
            "0 < dt <= 0.05 s",
        )?;
        p(
            "servo_rate",
            self.servo_rate,
            self.servo_rate >= 10.0 && self.servo_rate <= 1e5,
            "10 Hz <= rate <= 100 kHz",
        )?;
        p(
            "solver_iterations",
            self.solver_iterations as f64,
            (1..=50).contains(&self.solver_iterations),
            "1..=50",
        )?;
        p(
            "length_unit",
            self.length_unit,
            self.length_unit > 0.0,
            "positive",
        )?;
        p(
            "contact_frequency",
            self.contact_frequency,
            self.contact_frequency > 0.0 && self.contact_frequency <= 1e4,
            "0 < f <= 10 kHz",
        )?;
        p(
            "self_contact_frequency",
            self.self_contact_frequency,
            self.self_contact_frequency > 0.0 && self.self_contact_frequency <= 1e4,
            "0 < f <= 10 kHz",
        )?;
        p(
            "contact_damping_ratio",
            self.contact_damping_ratio,
            (0.0..=100.0).contains(&self.contact_damping_ratio),
            "0 <= zeta <= 100",
        )?;
        if let Some(mu) = self.floor_friction {
            p("floor_friction", mu, mu >= 0.0, "non-negative")?;
        }
        if let Some(v) = self.supply_voltage {
            p(
                "supply_voltage",
                v,
                v.is_finite() && v > 0.0 && v <= 100.0,
                "0 < supply voltage <= 100 V",
            )?;
        }
        self.scene.validate()?;
        Ok(())
    }

    /// Physics substeps per step, so that each substep is at most one servo period.
    pub fn substeps(&self) -> usize {
        ((self.dt * self.servo_rate) - 1e-9).ceil().max(1.0) as usize
    }
}

/// An FSR foot board: which frame and body it reads.
#[derive(Clone, Debug)]
pub struct FootModel {
    /// Foot name (`"r_foot"`).
    pub name: String,
    /// Which foot it is (`side` of its `[[sensor.fsr.foot]]`).
    pub side: crate::config::Side,
    /// The sole frame (its z is the sole normal, origin on the sole plane).
    pub sole: Frame,
    /// FSR positions in the sole frame [m] (fsr1..fsr4).
    pub points: Vec<[f64; 3]>,
}

/// The immutable model: robot tree + parameters + options. Share it with [`Arc`] between many
/// [`crate::Sim`]s.
#[derive(Clone, Debug)]
pub struct Model {
    /// The robot tree.
    pub description: RobotDescription,
    /// Per-joint parameters, same order as `description.joints`.
    pub joint_params: Vec<JointParams>,
    /// Options.
    pub options: SimOptions,
    /// Body index pairs that never collide with each other.
    pub exclude_body_pairs: Vec<(usize, usize)>,
    /// The root pose at reset.
    pub initial_root_pose: Pose,
    /// The IMU frame, if the model has one.
    pub imu: Option<Frame>,
    /// The foot boards.
    pub feet: Vec<FootModel>,
    /// The robot configuration (servos, sensors, contact); defaults for a bare URDF.
    pub config: RobotConfig,
    /// Contact friction coefficient in use.
    pub friction: f64,
    /// The collision shape of each body's `collisions` (same order), as rapier builds them.
    pub collision_shapes: Vec<Vec<SharedShape>>,
    /// What the loader and the model assembly left out or changed, one sentence each (skipped
    /// visual meshes, sensors whose frame is missing, body pairs whose self-collision was turned
    /// off because they overlap at q = 0). Print them where a user can see them.
    pub warnings: Vec<String>,
    /// FNV-1a hash of what a state depends on (see [`Model::fingerprint`]).
    fingerprint: u64,
}

/// Most bodies with self-collision: one 32-bit collision-group bit each, one bit is the floor's.
pub const MAX_SELF_COLLISION_BODIES: usize = 31;

impl Model {
    /// The built-in MRL-HSL robot (embedded URDF and robot.toml).
    pub fn builtin(options: SimOptions) -> Result<Arc<Model>, SimError> {
        let d = RobotDescription::from_str_with_base(BUILTIN_URDF, "<builtin robot.urdf>", None)?;
        Self::with_config(d, RobotConfig::builtin(), options)
    }

    /// A URDF file with its configuration file, or with [`RobotConfig::default_for_joints`]
    /// (every joint an MX-106, IDs in URDF order, MRL-HSL sensors where the frames exist), with
    /// the default [`LoadOptions`].
    pub fn from_urdf(
        urdf: &std::path::Path,
        config: Option<&std::path::Path>,
        options: SimOptions,
    ) -> Result<Arc<Model>, SimError> {
        Self::load(urdf, config, options, &LoadOptions::default())
    }

    /// [`Model::from_urdf`] with explicit [`LoadOptions`] (package paths, visual meshes, size
    /// bounds). With a configuration file, every moving joint must be configured and the
    /// configured sensor frames must exist; without one, sensors whose frame the URDF lacks are
    /// left out with a warning ([`Model::warnings`]).
    pub fn load(
        urdf: &std::path::Path,
        config: Option<&std::path::Path>,
        options: SimOptions,
        load: &LoadOptions,
    ) -> Result<Arc<Model>, SimError> {
        let d = RobotDescription::from_file_with(urdf, load)?;
        match config {
            Some(p) => {
                let bytes =
                    crate::load_options::read_bounded(p, load.limits.config_bytes, "config bytes")
                        .map_err(|e| match e {
                            SimError::Io { path, source } => {
                                SimError::Config(crate::ConfigError::Io { path, source })
                            }
                            e => e,
                        })?;
                let text = String::from_utf8(bytes).map_err(|e| SimError::InvalidValue {
                    file: p.display().to_string(),
                    element: "configuration".into(),
                    reason: format!("not UTF-8: {e}"),
                })?;
                let cfg = RobotConfig::from_toml_str(&text, &p.display().to_string())?;
                Self::with_config(d, cfg, options)
            }
            None => {
                let names: Vec<&str> = d.joints.iter().map(|j| j.name.as_str()).collect();
                let cfg = RobotConfig::default_for_joints(&names);
                Self::with_config_inner(d, cfg, options, false)
            }
        }
    }

    /// A model from a description and a configuration: every configured joint is driven by its
    /// servo (armature N²·J_rotor of the selected parameter set, [`SimOptions::servo_model`]; the servo
    /// supplies viscous, back-EMF and dry friction, so the URDF `<dynamics>` of those joints is not used).
    /// A configured joint the URDF does not have is [`SimError::ConfigMismatch`].
    /// A moving joint missing from the configuration is passive, with a warning in [`Model::warnings`]: a
    /// torque-off [`DEFAULT_SERVO_MODEL`] (MX-106, the servo [`RobotConfig::default_for_joints`] assumes for a
    /// joint without configuration) with its armature and gear friction (viscous and Coulomb; a Stribeck term,
    /// which needs the servo's state, is left out), no drive, no goal, an ID counted down from 253, so that it
    /// behaves like a servo with torque disabled; if the configuration has no such servo model the joint keeps
    /// its URDF `<dynamics>` and no armature. The configured IMU and foot frames must exist in the URDF, except
    /// for a configuration of [`RobotConfig::default_for_joints`], whose MRL-HSL sensors are left out with a
    /// warning where the URDF lacks their frames (as [`Model::load`] without a configuration). For a robot of
    /// passive joints only use [`Model::from_description`].
    pub fn with_config(
        description: RobotDescription,
        config: RobotConfig,
        options: SimOptions,
    ) -> Result<Arc<Model>, SimError> {
        let strict_sensors = config.source() != "<defaults>";
        Self::with_config_inner(description, config, options, strict_sensors)
    }

    /// `strict_sensors`: a configured sensor frame that the URDF lacks is an error (else a warning).
    fn with_config_inner(
        description: RobotDescription,
        config: RobotConfig,
        options: SimOptions,
        strict_sensors: bool,
    ) -> Result<Arc<Model>, SimError> {
        config.validate()?;
        for j in &config.joints {
            if description.joint_index(&j.name).is_none() {
                return Err(SimError::ConfigMismatch(format!(
                    "{}: configured joint `{}` (ID {}) is not a moving joint of {}",
                    config.source(),
                    j.name,
                    j.id,
                    description.file
                )));
            }
        }
        let kind = options.servo_model;
        let mut next_free_id = 254u8;
        let mut joint_params = Vec::with_capacity(description.joints.len());
        let mut passive = Vec::new();
        for j in &description.joints {
            let params = match config.joint(&j.name) {
                Some(jc) => {
                    let servo = ServoParams::from_config_as(&config, jc, kind)?;
                    JointParams {
                        id: jc.id,
                        servo: Some(jc.servo.clone()),
                        armature: servo.armature(),
                        damping: 0.0,
                        coulomb: 0.0,
                    }
                }
                None => {
                    next_free_id = next_free_id.saturating_sub(1);
                    passive.push(j.name.clone());
                    match config.servo.get(DEFAULT_SERVO_MODEL) {
                        // A torque-off servo: no current flows (open circuit), only the gear train acts.
                        Some(table) => {
                            let servo = ServoParams::from_tables(
                                &j.name,
                                DEFAULT_SERVO_MODEL,
                                &config.servo_common,
                                table,
                                kind,
                                crate::config::TickMap::MX_DEFAULT,
                            );
                            JointParams {
                                id: next_free_id,
                                servo: None,
                                armature: servo.armature(),
                                damping: servo.viscous_friction,
                                coulomb: servo.coulomb_friction,
                            }
                        }
                        None => JointParams {
                            id: next_free_id,
                            servo: None,
                            armature: 0.0,
                            damping: j.damping,
                            coulomb: j.friction,
                        },
                    }
                }
            };
            joint_params.push(params);
        }
        let mut warnings = description.warnings.clone();
        if !passive.is_empty() {
            warnings.push(format!(
                "{}: moving joint(s) {} of {} not configured: passive (a torque-off {DEFAULT_SERVO_MODEL}'s armature \
                 and gear friction, no servo)",
                config.source(),
                passive
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                description.file
            ));
        }
        let (imu, feet) =
            sensors_from_config(&description, &config, strict_sensors, &mut warnings)?;
        let body_of = |link: &str| -> Result<usize, SimError> {
            description.frames.get(link).map(|f| f.body).ok_or_else(|| {
                SimError::ConfigMismatch(format!(
                    "{}: [collision] exclude_pairs names link `{link}`, which {} does not have",
                    config.source(),
                    description.file
                ))
            })
        };
        let mut excl = Vec::new();
        for [a, b] in &config.collision.exclude_pairs {
            excl.push((body_of(a)?, body_of(b)?));
        }
        let mut options = options;
        if !config.collision.self_collision {
            options.self_collision = false;
        }
        Self::assemble(
            description,
            joint_params,
            options,
            excl,
            imu,
            feet,
            config,
            warnings,
        )
    }

    /// A model from a description with passive joints: IDs 1, 2, … in URDF order (more than 253
    /// joints is [`SimError::LimitExceeded`]: IDs are never clamped or repeated), no servo, the
    /// URDF's `<dynamics>` damping and friction, no armature. IMU and FSR from the sensors of
    /// [`RobotConfig::default_for_joints`] (frames `imu`, `r_sole`, `l_sole`) where the URDF has
    /// them (a missing one is a warning in [`Model::warnings`]).
    pub fn from_description(
        description: RobotDescription,
        options: SimOptions,
    ) -> Result<Arc<Model>, SimError> {
        if description.joints.len() > 253 {
            return Err(SimError::LimitExceeded {
                file: description.file.clone(),
                what: "moving joints for Dynamixel IDs 1..=253",
                limit: 253,
                found: description.joints.len().to_string(),
            });
        }
        let names: Vec<&str> = description.joints.iter().map(|j| j.name.as_str()).collect();
        let mut config = RobotConfig::default_for_joints(&names);
        config.joints.clear();
        let joint_params = description
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| JointParams {
                id: (i + 1) as u8,
                servo: None,
                armature: 0.0,
                damping: j.damping,
                coulomb: j.friction,
            })
            .collect();
        let mut warnings = description.warnings.clone();
        let (imu, feet) = sensors_from_config(&description, &config, false, &mut warnings)?;
        Self::assemble(
            description,
            joint_params,
            options,
            Vec::new(),
            imu,
            feet,
            config,
            warnings,
        )
    }

    /// The same robot with other options (fixed base, timestep, ...): a new model, for
    /// example to build one [`crate::Sim`] with its chest held in the air for a bench test.
    pub fn with_options(&self, options: SimOptions) -> Result<Arc<Model>, SimError> {
        let mut options = options;
        if !self.config.collision.self_collision {
            options.self_collision = false;
        }
        // The pairs found overlapping at q = 0 stay excluded (and their warnings stay).
        Self::assemble(
            self.description.clone(),
            self.joint_params.clone(),
            options,
            self.exclude_body_pairs.clone(),
            self.imu,
            self.feet.clone(),
            self.config.clone(),
            self.warnings.clone(),
        )
    }

    /// Puts the parts together: builds the collision shapes (a degenerate mesh hull is an error),
    /// checks the self-collision bound, excludes body pairs that overlap at q = 0 (with a
    /// warning) and computes and checks the initial root pose.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble(
        description: RobotDescription,
        joint_params: Vec<JointParams>,
        options: SimOptions,
        mut exclude_body_pairs: Vec<(usize, usize)>,
        imu: Option<Frame>,
        feet: Vec<FootModel>,
        config: RobotConfig,
        mut warnings: Vec<String>,
    ) -> Result<Arc<Model>, SimError> {
        options.validate()?;
        if joint_params.len() != description.joints.len() {
            return Err(SimError::ConfigMismatch(format!(
                "{} joint parameter sets for {} joints",
                joint_params.len(),
                description.joints.len()
            )));
        }
        let nb = description.bodies.len();
        if options.self_collision && nb > MAX_SELF_COLLISION_BODIES {
            return Err(SimError::SelfCollisionLimit {
                bodies: nb,
                limit: MAX_SELF_COLLISION_BODIES,
            });
        }
        let mut collision_shapes = Vec::with_capacity(nb);
        for b in &description.bodies {
            let mut v = Vec::with_capacity(b.collisions.len());
            for c in &b.collisions {
                v.push(crate::world::collision_shape(&c.shape).ok_or_else(|| {
                    SimError::Mesh {
                        file: description.file.clone(),
                        link: c.link.clone(),
                        mesh: "<collision mesh>".into(),
                        reason: "its convex hull is degenerate (all vertices on a plane, a line \
                                 or a point): it cannot collide"
                            .into(),
                    }
                })?);
            }
            collision_shapes.push(v);
        }
        if options.self_collision {
            for (a, b) in overlapping_pairs(&description, &collision_shapes, &exclude_body_pairs) {
                warnings.push(format!(
                    "{}: the collision shapes of bodies `{}` and `{}` overlap at q = 0: their \
                     self-collision is turned off (else they push each other apart all the time)",
                    description.file, description.bodies[a].name, description.bodies[b].name
                ));
                exclude_body_pairs.push((a, b));
            }
        }
        let lowest = |root: Pose| -> f64 {
            // Lowest collision-shape point at q = 0.
            let mut zmin = f64::INFINITY;
            for b in &description.bodies {
                for c in &b.collisions {
                    let pose = root * b.world_from_body_zero * c.pose;
                    for p in shape_points(&c.shape) {
                        zmin = zmin.min(pose.transform_point(p).z);
                    }
                }
            }
            zmin
        };
        let initial_root_pose = match options.initial_root_pose {
            Some(p) => {
                let t = p.translation;
                let r = p.rotation;
                if !(t.is_finite() && r.is_finite()) {
                    return Err(SimError::NotFinite {
                        what: format!("SimOptions::initial_root_pose {p:?}"),
                        value: f64::NAN,
                    });
                }
                let z = lowest(p);
                if z < -INITIAL_PENETRATION_MAX {
                    return Err(SimError::InvalidParameter {
                        name: "initial_root_pose",
                        value: z,
                        reason: "the pose puts the robot's lowest collision point (the value, m) \
                                 more than 1 cm below the floor (z = 0)",
                    });
                }
                p
            }
            None => {
                let zmin = lowest(Pose::IDENTITY);
                if zmin.is_finite() {
                    Pose::from_translation(Vector::new(0.0, 0.0, -zmin))
                } else {
                    Pose::IDENTITY
                }
            }
        };
        let friction = options_friction(&options, &config);
        let fingerprint = fnv1a(
            format!(
                "{}\u{0}{:?}\u{0}{:?}\u{0}{:?}\u{0}{:?}\u{0}{:?}",
                description.urdf_text,
                config,
                options,
                joint_params,
                exclude_body_pairs,
                initial_root_pose
            )
            .as_bytes(),
        );
        Ok(Arc::new(Model {
            fingerprint,
            description,
            joint_params,
            options,
            exclude_body_pairs,
            initial_root_pose,
            imu,
            feet,
            friction,
            config,
            collision_shapes,
            warnings,
        }))
    }

    /// A 64-bit fingerprint of the URDF text, the configuration, the options, the joint
    /// parameters, the excluded pairs and the initial pose: two models with equal fingerprints
    /// simulate alike, and a [`crate::SimState`] restores only into a model with its fingerprint.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Index of the body with this name (the URDF link that moves it), or of the body a
    /// fixed link belongs to.
    pub fn body_index(&self, name: &str) -> Result<usize, SimError> {
        self.description
            .frames
            .get(name)
            .map(|f| f.body)
            .ok_or_else(|| SimError::UnknownBody(name.into()))
    }

    /// Body names (the URDF links that move) in model order; 0 is the root.
    pub fn body_names(&self) -> impl Iterator<Item = &str> {
        self.description.bodies.iter().map(|b| b.name.as_str())
    }

    /// Number of moving joints.
    pub fn num_joints(&self) -> usize {
        self.description.joints.len()
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Result<usize, SimError> {
        self.description
            .joint_index(name)
            .ok_or_else(|| SimError::UnknownJoint(name.into()))
    }

    /// Index of the joint with this Dynamixel ID.
    pub fn joint_index_by_id(&self, id: u8) -> Result<usize, SimError> {
        self.joint_params
            .iter()
            .position(|p| p.id == id)
            .ok_or(SimError::UnknownJointId(id))
    }

    /// Joint names in model order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.description.joints.iter().map(|j| j.name.as_str())
    }

    /// Total mass [kg].
    pub fn total_mass(&self) -> f64 {
        self.description.total_mass()
    }
}

/// The IMU frame and the foot boards of `config.sensor`. A frame the URDF lacks is an error
/// when `strict` (a configuration given for this robot), else the sensor is left out with a
/// warning (the default MRL-HSL sensors on another robot).
fn sensors_from_config(
    description: &RobotDescription,
    config: &RobotConfig,
    strict: bool,
    warnings: &mut Vec<String>,
) -> Result<(Option<Frame>, Vec<FootModel>), SimError> {
    let mut missing = |what: &str, frame: &str| -> Result<(), SimError> {
        let msg = format!(
            "{what} frame `{frame}` (configuration {}) is not a link of {}",
            config.source(),
            description.file
        );
        if strict {
            return Err(SimError::ConfigMismatch(msg));
        }
        warnings.push(format!(
            "{msg}: the robot has no {what} (Sim::imu / Sim::fsr leave it out)"
        ));
        Ok(())
    };
    let imu = description.frames.get(&config.sensor.imu.frame).copied();
    if imu.is_none() {
        missing("IMU", &config.sensor.imu.frame)?;
    }
    let mut feet = Vec::new();
    for f in &config.sensor.fsr.foot {
        match description.frames.get(&f.frame) {
            Some(fr) => feet.push(FootModel {
                name: f.name.clone(),
                side: f.side,
                sole: *fr,
                points: f.points.to_vec(),
            }),
            None => missing(&format!("foot `{}`", f.name), &f.frame)?,
        }
    }
    Ok((imu, feet))
}

/// How far [m] the initial pose may put a collision point below the floor.
const INITIAL_PENETRATION_MAX: f64 = 0.01;

/// Pairs of bodies, neither adjacent (joined by a joint) nor excluded, whose collision shapes
/// intersect at q = 0.
fn overlapping_pairs(
    d: &RobotDescription,
    shapes: &[Vec<SharedShape>],
    excluded: &[(usize, usize)],
) -> Vec<(usize, usize)> {
    let skip = |a: usize, b: usize| {
        excluded
            .iter()
            .chain(
                d.joints
                    .iter()
                    .map(|j| (j.parent, j.child))
                    .collect::<Vec<_>>()
                    .iter(),
            )
            .any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b))
    };
    let mut out = Vec::new();
    for a in 0..d.bodies.len() {
        for b in a + 1..d.bodies.len() {
            if skip(a, b) {
                continue;
            }
            let hit = d.bodies[a]
                .collisions
                .iter()
                .zip(&shapes[a])
                .any(|(ca, sa)| {
                    d.bodies[b]
                        .collisions
                        .iter()
                        .zip(&shapes[b])
                        .any(|(cb, sb)| {
                            let pa = d.bodies[a].world_from_body_zero
                                * crate::world::shape_pose(&ca.shape, ca.pose);
                            let pb = d.bodies[b].world_from_body_zero
                                * crate::world::shape_pose(&cb.shape, cb.pose);
                            rapier3d_f64::parry::query::intersection_test(&pa, &*sa.0, &pb, &*sb.0)
                                .map(|r| r.intersecting)
                                .unwrap_or(false)
                        })
                });
            if hit {
                out.push((a, b));
            }
        }
    }
    out
}

/// Corner/extreme points of a shape in its own frame (for the initial height).
pub(crate) fn shape_points(s: &crate::description::Shape) -> Vec<Vector> {
    use crate::description::Shape;
    match s {
        Shape::Cuboid(h) => {
            let mut v = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        v.push(Vector::new(sx * h[0], sy * h[1], sz * h[2]));
                    }
                }
            }
            v
        }
        Shape::Sphere(r) => [-1.0, 1.0]
            .iter()
            .flat_map(|&s| {
                [
                    Vector::new(s * r, 0.0, 0.0),
                    Vector::new(0.0, s * r, 0.0),
                    Vector::new(0.0, 0.0, s * r),
                ]
            })
            .collect(),
        Shape::Cylinder(hh, r) | Shape::Capsule(hh, r) => {
            let e = if matches!(s, Shape::Capsule(..)) {
                hh + r
            } else {
                *hh
            };
            [-1.0, 1.0]
                .iter()
                .flat_map(|&s| {
                    [
                        Vector::new(s * r, 0.0, 0.0),
                        Vector::new(0.0, s * r, 0.0),
                        Vector::new(0.0, 0.0, s * e),
                    ]
                })
                .collect()
        }
        Shape::Mesh(m) => m
            .vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect(),
    }
}

/// 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn options_friction(o: &SimOptions, c: &RobotConfig) -> f64 {
    o.floor_friction.unwrap_or(c.contact.friction)
}
