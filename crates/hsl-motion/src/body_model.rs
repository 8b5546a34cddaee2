//! What the motion software knows of the robot's body: its kinematics (hsl-kin), the masses of its links (for
//! the centre of mass), the soles' support rectangles and the CM730 gyro's channel layout. All of it is read
//! from the robot description in `assets/robots/mrl_hsl/`, none of it is a constant in this crate.

use std::path::Path;

use hsl_kin::{ChainId, JOINT_NAMES, NUM_JOINTS, RobotModel, Side};
use nalgebra::{IsometryMatrix3, Matrix3, Point3, Rotation3, Vector3};

use crate::error::MotionError;

/// The built-in robot's URDF (`assets/robots/mrl_hsl/robot.urdf`): the link masses and centres of mass, and the
/// feet's collision boxes.
pub const BUILTIN_URDF: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/robot.urdf"
));
/// The built-in robot's configuration (`assets/robots/mrl_hsl/robot.toml`): its `[sensor.imu]` section.
pub const BUILTIN_ROBOT_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/robot.toml"
));

/// One link's mass, placed on a frame of [`RobotModel::forward_all`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassPoint {
    /// Index into the frames of [`RobotModel::forward_all`] [1].
    pub frame: usize,
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass in the link frame [m].
    pub com: Vector3<f64>,
}

/// The sole's support rectangle in the sole frame (x forward, y left, the sole plane z = 0) [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoleRect {
    /// Rear edge [m].
    pub x_min: f64,
    /// Front edge [m].
    pub x_max: f64,
    /// Right edge [m].
    pub y_min: f64,
    /// Left edge [m].
    pub y_max: f64,
}

impl SoleRect {
    /// Centre of the rectangle [m].
    pub fn center(&self) -> (f64, f64) {
        (
            0.5 * (self.x_min + self.x_max),
            0.5 * (self.y_min + self.y_max),
        )
    }
    /// The four corners, counter-clockwise from the rear right [m].
    pub fn corners(&self) -> [(f64, f64); 4] {
        [
            (self.x_min, self.y_min),
            (self.x_max, self.y_min),
            (self.x_max, self.y_max),
            (self.x_min, self.y_max),
        ]
    }
}

/// One raw gyro channel of the CM730: it counts `sign * omega[axis]` of the IMU frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GyroChannel {
    /// Axis of the IMU frame (0 = x, 1 = y, 2 = z) [1].
    pub axis: usize,
    /// +1 or -1 [1].
    pub sign: i8,
}

/// How the CM730's raw gyro counts map to angular velocity (`[sensor.imu]` of robot.toml).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroLayout {
    /// Counts per rad/s [counts s/rad].
    pub counts_per_rad_s: f64,
    /// Count of zero rate [counts].
    pub center: f64,
    /// Largest count [counts].
    pub max: u16,
    /// Channel i of the board measures `sign * omega[axis]` (the robot.toml `gyro_raw_axes`).
    pub channels: [GyroChannel; 3],
    /// Rotation of the IMU frame in the chest frame.
    pub chest_from_imu: Rotation3<f64>,
}

impl GyroLayout {
    /// The chest's angular velocity [rad/s] in the chest frame from raw counts measured against the zero-rate
    /// counts `center` [counts].
    pub fn chest_rate(&self, raw: &[u16; 3], center: &[f64; 3]) -> Vector3<f64> {
        let mut w = Vector3::zeros();
        for (i, ch) in self.channels.iter().enumerate() {
            w[ch.axis] =
                f64::from(ch.sign) * (f64::from(raw[i]) - center[i]) / self.counts_per_rad_s;
        }
        self.chest_from_imu * w
    }
}

/// The robot as the motion software sees it: the kinematic model and the data derived from the description.
///
/// Immutable; one body model serves any number of engines and states.
#[derive(Debug, Clone)]
pub struct BodyModel {
    kin: RobotModel,
    /// Hip centre (intersection of the three hip axes) in the chest frame, per side (index [`Side`] as usize) [m].
    hip: [Vector3<f64>; 2],
    /// Vertical distance from the hip centre to the sole with straight legs [m].
    leg_length: f64,
    /// Thigh + tibia, the largest hip-ankle distance [m].
    reach: f64,
    /// The ankle centre (intersection of the ankle axes) in the sole frame, per side [m].
    ankle_in_sole: [Vector3<f64>; 2],
    masses: Vec<MassPoint>,
    /// Per leg (index [`Side`] as usize), its mass points in [`BodyModel::masses`] order: (index into
    /// `masses`, position of the link in the leg chain, 0 = hip yaw's child).
    leg_masses: [Vec<(usize, usize)>; 2],
    total_mass: f64,
    soles: [SoleRect; 2],
    gyro: GyroLayout,
    /// Unit rotation axis of +q of every joint in the chest frame at q = 0, ID order.
    axes: [Vector3<f64>; NUM_JOINTS],
    /// The leg chains' joint indices (ID - 1), chest outwards, per side.
    leg_joints: [[usize; 6]; 2],
    /// The arm chains' joint indices, per side.
    arm_joints: [[usize; 3]; 2],
    head_joints: [usize; 2],
    limits: [(f64, f64); NUM_JOINTS],
    /// Per side, the moment of inertia about that leg's hip yaw axis of everything but that leg [kg m^2]
    /// ([`BodyModel::hip_yaw_inertia`]).
    hip_yaw_inertia: [f64; 2],
}

fn chain_of(side: Side) -> ChainId {
    match side {
        Side::Right => ChainId::RLeg,
        Side::Left => ChainId::LLeg,
    }
}

fn arm_chain_of(side: Side) -> ChainId {
    match side {
        Side::Right => ChainId::RArm,
        Side::Left => ChainId::LArm,
    }
}

fn robot_err(source_name: &str, what: impl Into<String>) -> MotionError {
    MotionError::Robot {
        source_name: source_name.to_string(),
        what: what.into(),
    }
}

fn read(path: &Path) -> Result<String, MotionError> {
    std::fs::read_to_string(path).map_err(|e| MotionError::io(path, &e))
}

fn iso_of(origin: &urdf_rs::Pose) -> IsometryMatrix3<f64> {
    let [x, y, z] = *origin.xyz;
    let [r, p, yw] = *origin.rpy;
    IsometryMatrix3::from_parts(
        nalgebra::Translation3::new(x, y, z),
        Rotation3::from_euler_angles(r, p, yw),
    )
}

impl BodyModel {
    /// The built-in MRL-HSL: `assets/robots/mrl_hsl/{kinematics.toml, link_frames.toml, robot.urdf, robot.toml}`
    /// as embedded at build time.
    pub fn builtin() -> Result<BodyModel, MotionError> {
        BodyModel::from_parts(
            RobotModel::builtin()?,
            BUILTIN_URDF,
            "<builtin robot.urdf>",
            BUILTIN_ROBOT_TOML,
            "<builtin robot.toml>",
        )
    }

    /// A robot from its files: the D-H chains and link frames (hsl-kin's formats), the URDF (masses, feet) and
    /// robot.toml (`[sensor.imu]`).
    pub fn from_files(
        kinematics: impl AsRef<Path>,
        link_frames: impl AsRef<Path>,
        urdf: impl AsRef<Path>,
        robot_toml: impl AsRef<Path>,
    ) -> Result<BodyModel, MotionError> {
        let kin = RobotModel::from_files(kinematics.as_ref(), link_frames.as_ref())?;
        let (u, t) = (urdf.as_ref(), robot_toml.as_ref());
        BodyModel::from_parts(
            kin,
            &read(u)?,
            &u.display().to_string(),
            &read(t)?,
            &t.display().to_string(),
        )
    }

    /// A robot from a kinematic model and the text of its URDF and robot.toml.
    pub fn from_parts(
        kin: RobotModel,
        urdf_text: &str,
        urdf_name: &str,
        robot_toml: &str,
        toml_name: &str,
    ) -> Result<BodyModel, MotionError> {
        let robot = urdf_rs::read_from_string(urdf_text)
            .map_err(|e| robot_err(urdf_name, format!("not a valid URDF: {e}")))?;
        let zero = kin.forward_all_vec(&[0.0; NUM_JOINTS])?;
        // masses on the FK frames
        let mut masses = Vec::new();
        // each mass point's inertia tensor about its centre of mass, in its link frame [kg m^2]
        let mut inertias: Vec<Matrix3<f64>> = Vec::new();
        for link in &robot.links {
            let m = link.inertial.mass.value;
            if m <= 0.0 {
                continue;
            }
            if !m.is_finite() {
                return Err(robot_err(
                    urdf_name,
                    format!("link {}: mass {m} kg is not finite", link.name),
                ));
            }
            let frame = kin.frame_index(&link.name).ok_or_else(|| {
                robot_err(
                    urdf_name,
                    format!(
                        "link {} has a mass but no frame in the kinematic model, so the centre of mass would be wrong",
                        link.name
                    ),
                )
            })?;
            let [x, y, z] = *link.inertial.origin.xyz;
            masses.push(MassPoint {
                frame,
                mass: m,
                com: Vector3::new(x, y, z),
            });
            let i = &link.inertial.inertia;
            let tensor = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            if tensor.iter().any(|v| !v.is_finite()) {
                return Err(robot_err(
                    urdf_name,
                    format!("link {}: an inertia entry is not finite", link.name),
                ));
            }
            let [r, p, yw] = *link.inertial.origin.rpy;
            let rot = Rotation3::from_euler_angles(r, p, yw);
            inertias.push(rot.matrix() * tensor * rot.matrix().transpose());
        }
        let total_mass: f64 = masses.iter().map(|p| p.mass).sum();
        if total_mass <= 0.0 {
            return Err(robot_err(urdf_name, "no link has a mass"));
        }
        let mut hip = [Vector3::zeros(); 2];
        let mut ankle_in_sole = [Vector3::zeros(); 2];
        let mut soles = [SoleRect {
            x_min: 0.0,
            x_max: 0.0,
            y_min: 0.0,
            y_max: 0.0,
        }; 2];
        let mut leg_lengths = [0.0; 2];
        let mut reach = [0.0; 2];
        for side in [Side::Right, Side::Left] {
            let s = side as usize;
            let chain = kin.chain(chain_of(side));
            hip[s] = chain.base().translation.vector;
            let tool_inv = chain.tool().inverse();
            ankle_in_sole[s] = tool_inv.translation.vector;
            let j = chain.joints();
            reach[s] = j[3].a.abs() + j[4].a.abs();
            let sole0 = chain.chest_from_tip(&[0.0; 6])?;
            let d = sole0.translation.vector - hip[s];
            if d.x.abs() > 1e-6 || d.y.abs() > 1e-6 || d.z >= 0.0 {
                return Err(robot_err(
                    "<kinematics>",
                    format!(
                        "chain {}: the sole is not straight below the hip at q = 0 (offset {:.4} {:.4} {:.4} m); the walking engines assume it is",
                        chain.name(),
                        d.x,
                        d.y,
                        d.z
                    ),
                ));
            }
            if (sole0.rotation.matrix() - Matrix3::identity()).abs().max() > 1e-9 {
                return Err(robot_err(
                    "<kinematics>",
                    format!(
                        "chain {}: the sole frame is not aligned with the chest at q = 0",
                        chain.name()
                    ),
                ));
            }
            leg_lengths[s] = -d.z;
            soles[s] = sole_rect(&robot, &kin, &zero, side, urdf_name)?;
        }
        if (leg_lengths[0] - leg_lengths[1]).abs() > 1e-9 || (reach[0] - reach[1]).abs() > 1e-9 {
            return Err(robot_err(
                "<kinematics>",
                "the two legs differ in length; the walking engines assume symmetric legs",
            ));
        }
        let gyro = gyro_layout(robot_toml, toml_name, &kin, &zero)?;
        let mut axes = [Vector3::zeros(); NUM_JOINTS];
        for id in ChainId::ALL {
            let chain = kin.chain(id);
            let idx = kin.chain_joint_indices(id);
            let mut frames = vec![IsometryMatrix3::identity(); chain.dof()];
            chain.joint_frames(&vec![0.0; chain.dof()], &mut frames)?;
            for (k, (f, jnt)) in frames.iter().zip(chain.joints()).enumerate() {
                axes[idx[k]] = f.rotation.matrix().column(2) * jnt.sign;
            }
        }
        let gather = |id: ChainId| -> Vec<usize> { kin.chain_joint_indices(id).to_vec() };
        let leg = |side: Side| -> Result<[usize; 6], MotionError> {
            gather(chain_of(side))
                .try_into()
                .map_err(|_| robot_err("<kinematics>", "a leg chain without 6 joints"))
        };
        let arm = |side: Side| -> Result<[usize; 3], MotionError> {
            gather(arm_chain_of(side))
                .try_into()
                .map_err(|_| robot_err("<kinematics>", "an arm chain without 3 joints"))
        };
        let head: [usize; 2] = gather(ChainId::Head)
            .try_into()
            .map_err(|_| robot_err("<kinematics>", "a head chain without 2 joints"))?;
        let leg_joints = [leg(Side::Right)?, leg(Side::Left)?];
        // frame `id` (1..=20) of forward_all is the child link of the joint with servo ID `id`
        let leg_masses = [0, 1].map(|s: usize| {
            masses
                .iter()
                .enumerate()
                .filter_map(|(i, p)| {
                    leg_joints[s]
                        .iter()
                        .position(|&j| j + 1 == p.frame)
                        .map(|m| (i, m))
                })
                .collect::<Vec<_>>()
        });
        if let Some(n) = leg_masses
            .iter()
            .map(Vec::len)
            .find(|&n| n > MAX_LEG_MASSES)
        {
            return Err(robot_err(
                "<masses>",
                format!("a leg carries {n} mass points, more than the {MAX_LEG_MASSES} supported"),
            ));
        }
        // the yaw inertia a stance hip yaw servo turns: every mass point but its own leg's, about the hip yaw axis
        // through the hip centre, in the zero pose
        let hip_yaw_inertia = [0, 1].map(|s: usize| {
            let a = axes[leg_joints[s][0]];
            masses
                .iter()
                .zip(&inertias)
                .enumerate()
                .filter(|(i, _)| !leg_masses[s].iter().any(|&(k, _)| k == *i))
                .map(|(_, (p, tensor))| {
                    let f = &zero[p.frame];
                    let r = f * Point3::from(p.com) - Point3::from(hip[s]);
                    let along = r.dot(&a);
                    let d2 = (r.norm_squared() - along * along).max(0.0);
                    let n = f.rotation.inverse() * a;
                    p.mass * d2 + n.dot(&(tensor * n))
                })
                .sum::<f64>()
        });
        Ok(BodyModel {
            hip_yaw_inertia,
            leg_joints,
            leg_masses,
            arm_joints: [arm(Side::Right)?, arm(Side::Left)?],
            head_joints: head,
            limits: kin.joint_limits(),
            kin,
            hip,
            leg_length: leg_lengths[0],
            reach: reach[0],
            ankle_in_sole,
            masses,
            total_mass,
            soles,
            gyro,
            axes,
        })
    }

    /// The kinematic model.
    pub fn kin(&self) -> &RobotModel {
        &self.kin
    }
    /// Hip centre (the three hip axes' intersection) of a leg in the chest frame [m].
    pub fn hip(&self, side: Side) -> Vector3<f64> {
        self.hip[side as usize]
    }
    /// Midpoint of the two hip centres in the chest frame [m].
    pub fn hip_mid(&self) -> Vector3<f64> {
        0.5 * (self.hip[0] + self.hip[1])
    }
    /// Lateral distance between the hip centres [m].
    pub fn hip_width(&self) -> f64 {
        (self.hip[1] - self.hip[0]).y
    }
    /// Hip centre to sole with straight legs (the Darwin framework's `LEG_LENGTH`) [m].
    pub fn leg_length(&self) -> f64 {
        self.leg_length
    }
    /// Thigh + tibia: the largest hip-ankle distance [m].
    pub fn reach(&self) -> f64 {
        self.reach
    }
    /// The ankle centre in the sole frame [m].
    pub fn ankle_in_sole(&self, side: Side) -> Vector3<f64> {
        self.ankle_in_sole[side as usize]
    }
    /// The link masses.
    pub fn masses(&self) -> &[MassPoint] {
        &self.masses
    }
    /// Total mass [kg].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
    /// The support rectangle of a sole in its sole frame [m].
    pub fn sole(&self, side: Side) -> &SoleRect {
        &self.soles[side as usize]
    }
    /// The CM730 gyro's channel layout.
    pub fn gyro(&self) -> &GyroLayout {
        &self.gyro
    }
    /// Rotation axis of +q of a joint (index = ID - 1) in the chest frame at q = 0 (unit).
    pub fn joint_axis(&self, joint: usize) -> Vector3<f64> {
        self.axes[joint]
    }
    /// A leg's joint indices (ID - 1): hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll.
    pub fn leg_joints(&self, side: Side) -> &[usize; 6] {
        &self.leg_joints[side as usize]
    }
    /// An arm's joint indices: shoulder pitch, shoulder roll, elbow.
    pub fn arm_joints(&self, side: Side) -> &[usize; 3] {
        &self.arm_joints[side as usize]
    }
    /// The head's joint indices: pan, tilt.
    pub fn head_joints(&self) -> &[usize; 2] {
        &self.head_joints
    }
    /// Lower and upper limit of every joint, ID order [rad].
    pub fn limits(&self) -> &[(f64, f64); NUM_JOINTS] {
        &self.limits
    }
    /// Frames buffer length for [`BodyModel::com_in_chest`].
    pub fn frame_count(&self) -> usize {
        self.kin.frame_count()
    }

    /// Whole-body centre of mass in the chest frame for joint angles `q` [rad] [m]. `frames` is scratch of
    /// length [`BodyModel::frame_count`] (no allocation).
    pub fn com_in_chest(
        &self,
        q: &[f64; NUM_JOINTS],
        frames: &mut [IsometryMatrix3<f64>],
    ) -> Result<Vector3<f64>, MotionError> {
        self.kin.forward_all(q, frames)?;
        let mut c = Vector3::zeros();
        for p in &self.masses {
            c += p.mass * (frames[p.frame] * Point3::from(p.com)).coords;
        }
        Ok(c / self.total_mass)
    }

    /// Both soles in the chest frame, `[right, left]`, by the forward kinematics of the leg joints of `q` (ID
    /// order) [rad].
    pub fn chest_from_soles(
        &self,
        q: &[f64; NUM_JOINTS],
    ) -> Result<[IsometryMatrix3<f64>; 2], MotionError> {
        let mut soles = [IsometryMatrix3::identity(); 2];
        for side in [Side::Right, Side::Left] {
            let idx = self.leg_joints(side);
            let ql: [f64; 6] = std::array::from_fn(|k| q[idx[k]]);
            soles[side as usize] = self.kin.chain(chain_of(side)).chest_from_tip(&ql)?;
        }
        Ok(soles)
    }

    /// The torque each leg servo must apply to hold its leg still under gravity and a ground force on each
    /// sole, `[right, left]`, joints in chain order (hip yaw .. ankle roll) [N m, about +q].
    ///
    /// `frames` is [`RobotModel::forward_all`] of `q` (as [`BodyModel::com_in_chest`] leaves it), `down` the
    /// gravity direction in the chest frame (unit), `grf[s] = (force, point)` the ground's force on sole `s`
    /// and where it acts, in the chest frame [N, m]. Each joint carries the moment, about its axis, of what acts
    /// on the links beyond it: the ground force and the weights of those links (their accelerations are left
    /// out: a quasi-static load). Joint `k` moves by `-torque / stiffness` when a servo of that stiffness holds
    /// its goal, which is what compliance compensation adds back.
    pub fn leg_load_torques(
        &self,
        q: &[f64; NUM_JOINTS],
        frames: &[IsometryMatrix3<f64>],
        down: &Vector3<f64>,
        grf: &[(Vector3<f64>, Vector3<f64>); 2],
    ) -> Result<[[f64; 6]; 2], MotionError> {
        const G: f64 = 9.80665;
        let mut out = [[0.0; 6]; 2];
        for side in [Side::Right, Side::Left] {
            let s = side as usize;
            let idx = &self.leg_joints[s];
            let chain = self.kin.chain(chain_of(side));
            let ql: [f64; 6] = std::array::from_fn(|k| q[idx[k]]);
            let mut jf = [IsometryMatrix3::identity(); 6];
            chain.joint_frames(&ql, &mut jf)?;
            // each leg link's centre of mass and weight, computed once for the joints it loads
            let leg = &self.leg_masses[s];
            let mut loads = [(Vector3::zeros(), Vector3::zeros(), 0); MAX_LEG_MASSES];
            for (slot, &(i, m)) in loads.iter_mut().zip(leg) {
                let p = &self.masses[i];
                *slot = (
                    (frames[p.frame] * Point3::from(p.com)).coords,
                    down * (p.mass * G),
                    m,
                );
            }
            let loads = &loads[..leg.len()];
            for (k, f) in jf.iter().enumerate() {
                let o = f.translation.vector;
                let axis = f.rotation.matrix().column(2) * chain.joints()[k].sign;
                let (force, at) = &grf[s];
                let mut moment = (at - o).cross(force);
                for (c, w, m) in loads {
                    if *m >= k {
                        moment += (c - o).cross(w);
                    }
                }
                out[s][k] = -axis.dot(&moment);
            }
        }
        Ok(out)
    }

    /// The moment of inertia [kg m^2] that the hip yaw servo of a standing leg `side` turns when it yaws the body
    /// on that foot: every link but that leg's, about its hip yaw axis (through the hip centre), in the zero
    /// pose (the walk's poses move it by a few percent), from the URDF's masses, centres of mass and inertias.
    pub fn hip_yaw_inertia(&self, side: Side) -> f64 {
        self.hip_yaw_inertia[side as usize]
    }

    /// The name of joint `index` (ID - 1).
    pub fn joint_name(&self, index: usize) -> &'static str {
        JOINT_NAMES[index]
    }
}

/// The most mass points one leg's links may carry ([`BodyModel::leg_load_torques`] keeps them on the stack).
const MAX_LEG_MASSES: usize = 16;

/// The bottom face of a foot link's collision box, in the sole frame.
fn sole_rect(
    robot: &urdf_rs::Robot,
    kin: &RobotModel,
    zero: &[IsometryMatrix3<f64>],
    side: Side,
    urdf_name: &str,
) -> Result<SoleRect, MotionError> {
    let (foot_name, sole_name) = match side {
        Side::Right => ("r_foot", "r_sole"),
        Side::Left => ("l_foot", "l_sole"),
    };
    let foot = robot
        .links
        .iter()
        .find(|l| l.name == foot_name)
        .ok_or_else(|| robot_err(urdf_name, format!("no link {foot_name}")))?;
    let (fi, si) = match (kin.frame_index(foot_name), kin.frame_index(sole_name)) {
        (Some(f), Some(s)) => (f, s),
        _ => {
            return Err(robot_err(
                "<kinematics>",
                format!("no frame {foot_name} or {sole_name}"),
            ));
        }
    };
    let sole_from_foot = zero[si].inverse() * zero[fi];
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    let mut any = false;
    for c in &foot.collision {
        let urdf_rs::Geometry::Box { size } = &c.geometry else {
            continue;
        };
        any = true;
        let t = sole_from_foot * iso_of(&c.origin);
        for k in 0..8 {
            let corner = Point3::new(
                if k & 1 == 0 { -0.5 } else { 0.5 } * size[0],
                if k & 2 == 0 { -0.5 } else { 0.5 } * size[1],
                if k & 4 == 0 { -0.5 } else { 0.5 } * size[2],
            );
            let p = t * corner;
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
    }
    if !any {
        return Err(robot_err(
            urdf_name,
            format!("link {foot_name} has no box collision shape to take the sole from"),
        ));
    }
    if lo.z.abs() > 1e-4 {
        return Err(robot_err(
            urdf_name,
            format!(
                "the collision box of {foot_name} ends {:.4} m from the {sole_name} plane, not on it",
                lo.z
            ),
        ));
    }
    Ok(SoleRect {
        x_min: lo.x,
        x_max: hi.x,
        y_min: lo.y,
        y_max: hi.y,
    })
}

/// `[sensor.imu]` of robot.toml: the gyro's scale, centre, range and channel axes.
fn gyro_layout(
    text: &str,
    name: &str,
    kin: &RobotModel,
    zero: &[IsometryMatrix3<f64>],
) -> Result<GyroLayout, MotionError> {
    let doc: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| robot_err(name, format!("invalid TOML: {e}")))?;
    let imu = doc
        .get("sensor")
        .and_then(|s| s.get("imu"))
        .and_then(|v| v.as_table())
        .ok_or_else(|| robot_err(name, "no [sensor.imu] section"))?;
    let num = |key: &str| -> Result<f64, MotionError> {
        match imu.get(key) {
            Some(toml::Value::Float(f)) => Ok(*f),
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            _ => Err(robot_err(
                name,
                format!("[sensor.imu] {key} missing or not a number"),
            )),
        }
    };
    let counts_per_rad_s = num("gyro_counts_per_unit")?;
    let center = num("raw_center")?;
    let max = num("raw_max")?;
    if !(counts_per_rad_s.is_finite() && counts_per_rad_s > 0.0) {
        return Err(robot_err(
            name,
            format!("[sensor.imu] gyro_counts_per_unit = {counts_per_rad_s} must be > 0"),
        ));
    }
    if !(0.0..=65535.0).contains(&max) || max.fract() != 0.0 || !(0.0..=max).contains(&center) {
        return Err(robot_err(
            name,
            format!(
                "[sensor.imu] raw_center = {center}, raw_max = {max}: need 0 <= center <= max <= 65535, max an integer"
            ),
        ));
    }
    let axes = imu
        .get("gyro_raw_axes")
        .and_then(|v| v.as_array())
        .ok_or_else(|| robot_err(name, "[sensor.imu] gyro_raw_axes missing"))?;
    if axes.len() != 3 {
        return Err(robot_err(
            name,
            "[sensor.imu] gyro_raw_axes needs 3 entries",
        ));
    }
    let mut channels = [GyroChannel { axis: 0, sign: 1 }; 3];
    let mut seen = [false; 3];
    for (i, a) in axes.iter().enumerate() {
        let s = a.as_str().unwrap_or("");
        let mut ch = s.chars();
        let sign = match ch.next() {
            Some('+') => 1,
            Some('-') => -1,
            _ => 0,
        };
        let axis = match (ch.next(), ch.next()) {
            (Some('x'), None) => 0,
            (Some('y'), None) => 1,
            (Some('z'), None) => 2,
            _ => 3,
        };
        if sign == 0 || axis == 3 || seen[axis] {
            return Err(robot_err(
                name,
                format!(
                    "[sensor.imu] gyro_raw_axes[{i}] = {a}: need a permutation of +-x, +-y, +-z"
                ),
            ));
        }
        seen[axis] = true;
        channels[i] = GyroChannel { axis, sign };
    }
    let frame = imu.get("frame").and_then(|v| v.as_str()).unwrap_or("imu");
    let fi = kin.frame_index(frame).ok_or_else(|| {
        robot_err(
            name,
            format!("[sensor.imu] frame {frame} is not a frame of the kinematic model"),
        )
    })?;
    Ok(GyroLayout {
        counts_per_rad_s,
        center,
        max: max as u16,
        channels,
        chest_from_imu: zero[fi].rotation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The load torques against virtual work: holding the chest still, the servo torque that balances
    /// constant forces is `tau_k = -sum_i F_i . d r_i / d q_k` (r_i where force i acts, moving with the leg),
    /// by central differences of the forward kinematics.
    #[test]
    fn leg_load_torques_equal_the_virtual_work_of_the_forces() {
        let b = BodyModel::builtin().unwrap();
        let mut q = [0.0; NUM_JOINTS];
        for (k, v) in q.iter_mut().enumerate() {
            *v = 0.3 * ((k as f64) * 1.7).sin();
        }
        let down = Vector3::new(0.1, -0.2, -1.0).normalize();
        // ground forces at points fixed in each sole frame
        let in_sole = [
            Vector3::new(0.02, 0.01, 0.0),
            Vector3::new(-0.01, -0.015, 0.0),
        ];
        let forces = [Vector3::new(3.0, -1.0, 40.0), Vector3::new(-2.0, 4.0, 25.0)];
        let points = |q: &[f64; NUM_JOINTS]| -> [Vector3<f64>; 2] {
            let soles = b.chest_from_soles(q).unwrap();
            [0, 1].map(|s| (soles[s] * Point3::from(in_sole[s])).coords)
        };
        let work = |q: &[f64; NUM_JOINTS]| -> f64 {
            let frames = b.kin().forward_all_vec(q).unwrap();
            let p = points(q);
            let mut w = forces[0].dot(&p[0]) + forces[1].dot(&p[1]);
            for &(i, _) in b.leg_masses.iter().flatten() {
                let m = &b.masses[i];
                let c = (frames[m.frame] * Point3::from(m.com)).coords;
                w += (down * (m.mass * 9.80665)).dot(&c);
            }
            w
        };
        let frames = b.kin().forward_all_vec(&q).unwrap();
        let p = points(&q);
        let tau = b
            .leg_load_torques(&q, &frames, &down, &[(forces[0], p[0]), (forces[1], p[1])])
            .unwrap();
        let h = 1e-6;
        for side in [Side::Right, Side::Left] {
            for (k, &j) in b.leg_joints(side).iter().enumerate() {
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let expect = -(work(&qp) - work(&qm)) / (2.0 * h);
                let got = tau[side as usize][k];
                assert!(
                    (got - expect).abs() < 1e-6 * (1.0 + expect.abs()),
                    "{side:?} joint {k}: {got} against {expect}"
                );
                assert!(
                    expect.abs() > 1e-3,
                    "{side:?} joint {k} carries no load: a weak test"
                );
            }
        }
    }

    #[test]
    fn builtin_body_has_the_documented_dimensions() {
        let b = BodyModel::builtin().unwrap();
        assert!(
            (b.total_mass() - 6.57269).abs() < 1e-4,
            "{}",
            b.total_mass()
        );
        assert!((b.leg_length() - 0.3726).abs() < 1e-9);
        assert!((b.reach() - 0.32).abs() < 1e-9);
        assert!((b.hip_width() - 0.122).abs() < 1e-9);
        let r = b.sole(Side::Right);
        assert!((r.x_max - r.x_min - 0.175).abs() < 1e-9, "{r:?}");
        assert!((r.y_max - r.y_min - 0.094).abs() < 1e-9, "{r:?}");
        // the right foot's box is offset outwards (to -y), the left one to +y
        assert!(r.center().1 < 0.0 && b.sole(Side::Left).center().1 > 0.0);
        assert_eq!(b.masses().len(), 21);
    }

    #[test]
    fn gyro_layout_reads_robot_toml() {
        let b = BodyModel::builtin().unwrap();
        let g = b.gyro();
        // the gyro_x channel counts the pitch rate, gyro_y minus the roll rate
        let raw = [512 + 18, 512, 512];
        let w = g.chest_rate(&raw, &[512.0; 3]);
        assert!((w.y - 18.0 / g.counts_per_rad_s).abs() < 1e-12 && w.x.abs() < 1e-12);
        let w = g.chest_rate(&[512, 530, 512], &[512.0; 3]);
        assert!((w.x + 18.0 / g.counts_per_rad_s).abs() < 1e-12);
    }

    #[test]
    fn pitch_joints_turn_about_y_and_roll_joints_about_x() {
        let b = BodyModel::builtin().unwrap();
        for side in [Side::Right, Side::Left] {
            let j = b.leg_joints(side);
            assert!(b.joint_axis(j[0]).z.abs() > 0.999);
            for k in [1, 5] {
                assert!(b.joint_axis(j[k]).x.abs() > 0.999);
            }
            for k in [2, 3, 4] {
                assert!(b.joint_axis(j[k]).y.abs() > 0.999);
            }
        }
    }

    #[test]
    fn com_is_near_the_hips() {
        // standing straight, the whole-body COM of the URDF masses is within 1 cm of the hip line, 0.365 m above
        // the soles (a consistency check of the mass bookkeeping, not a validation)
        let b = BodyModel::builtin().unwrap();
        let mut frames = vec![IsometryMatrix3::identity(); b.frame_count()];
        let c = b.com_in_chest(&[0.0; NUM_JOINTS], &mut frames).unwrap();
        let h = b.hip_mid();
        assert!(
            c.y.abs() < 0.002 && (c.z - h.z).abs() < 0.01 && (c.x - h.x).abs() < 0.01,
            "{c}"
        );
    }
}
