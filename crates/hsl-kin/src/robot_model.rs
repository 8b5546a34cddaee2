//! The whole robot: its five D-H chains, the URDF link frames on them, and whole-robot forward kinematics.

use std::path::Path;

use nalgebra::IsometryMatrix3;
use serde::Deserialize;

use crate::arm_ik::ArmIk;
use crate::build::Build;
use crate::dh_chain::{DhChain, FilePose, JointStep, parse_chains, read_text};
use crate::error::KinError;
use crate::fast_math::{SIN_COS_LANES_LIMIT, SinCosLanes, sin_cos_array, sin_cos_lanes};
use crate::frame::{Frame, Frame4, Lane4};
use crate::head_ik::HeadIk;
use crate::leg_ik::LegIk;
use crate::pose::{is_identity, iso_from_parts};

/// The built-in robot's D-H chains (`assets/robots/mrl_hsl/kinematics.toml`).
pub const BUILTIN_KINEMATICS_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/kinematics.toml"
));
/// The built-in robot's link frames on the D-H frames (`assets/robots/mrl_hsl/link_frames.toml`).
pub const BUILTIN_LINK_FRAMES_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/link_frames.toml"
));

/// The 20 joints in Darwin-OP ID order: `JOINT_NAMES[id - 1]` is the joint with servo ID `id`. This is the index
/// order of every 20-vector of joint angles in hsl.
pub const JOINT_NAMES: [&str; 20] = [
    "r_shoulder_pitch",
    "l_shoulder_pitch",
    "r_shoulder_roll",
    "l_shoulder_roll",
    "r_elbow",
    "l_elbow",
    "r_hip_yaw",
    "l_hip_yaw",
    "r_hip_roll",
    "l_hip_roll",
    "r_hip_pitch",
    "l_hip_pitch",
    "r_knee",
    "l_knee",
    "r_ankle_pitch",
    "l_ankle_pitch",
    "r_ankle_roll",
    "l_ankle_roll",
    "head_pan",
    "head_tilt",
];

/// Number of actuated joints.
pub const NUM_JOINTS: usize = 20;

/// The five chains, in the order of [`RobotModel::chains`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChainId {
    /// Right leg, chest to `r_sole`.
    RLeg = 0,
    /// Left leg, chest to `l_sole`.
    LLeg = 1,
    /// Right arm, chest to `r_hand`.
    RArm = 2,
    /// Left arm, chest to `l_hand`.
    LArm = 3,
    /// Head, chest to `camera`.
    Head = 4,
}

impl ChainId {
    /// All chains in order.
    pub const ALL: [ChainId; 5] = [
        ChainId::RLeg,
        ChainId::LLeg,
        ChainId::RArm,
        ChainId::LArm,
        ChainId::Head,
    ];
    /// The chain's name in the kinematics file.
    pub fn name(self) -> &'static str {
        ["r_leg", "l_leg", "r_arm", "l_arm", "head"][self as usize]
    }
}

/// Left or right.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The robot's right (-y).
    Right,
    /// The robot's left (+y).
    Left,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkDoc {
    link: Vec<LinkEntry>,
    #[serde(default)]
    fixed: Vec<FixedEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkEntry {
    joint: String,
    link: String,
    dh_from_link: FilePose,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FixedEntry {
    name: String,
    chest_from_frame: FilePose,
}

/// The kinematic model of the robot (immutable; one model serves any number of solves and threads).
///
/// Frame order of [`RobotModel::forward_all`]: index 0 the chest, index `id` (1..=20) the URDF child link of the
/// joint with servo ID `id`, then the five chain tips (r_sole, l_sole, r_hand, l_hand, camera), then the fixed
/// frames on the chest (imu). [`RobotModel::frame_names`] lists them.
#[derive(Debug, Clone)]
pub struct RobotModel {
    chains: Vec<DhChain>,
    /// Per chain, the 20-vector index of each of its joints.
    chain_q_index: Vec<Vec<usize>>,
    fixed: Vec<IsometryMatrix3<f64>>,
    frame_names: Vec<String>,
    /// D-H angle offset per 20-vector index [rad].
    theta_offset: [f64; NUM_JOINTS],
    /// D-H angle sign per 20-vector index [1].
    theta_sign: [f64; NUM_JOINTS],
    /// Whole-robot FK as a flat program: per chain its base, each joint's specialised step and link frame,
    /// and its tool, precompiled at load time.
    fk: Vec<FkChain>,
    /// Which build of the whole-robot FK runs (chosen at load time from the CPU's features).
    fk_build: Build,
    legs: [LegIk; 2],
    arms: [ArmIk; 2],
    head: HeadIk,
}

impl RobotModel {
    /// The built-in MRL-HSL robot (embedded at compile time).
    pub fn builtin() -> Result<RobotModel, KinError> {
        Self::from_strs(
            BUILTIN_KINEMATICS_TOML,
            "kinematics.toml",
            BUILTIN_LINK_FRAMES_TOML,
            "link_frames.toml",
        )
    }

    /// From the two files.
    pub fn from_files(
        kinematics: impl AsRef<Path>,
        link_frames: impl AsRef<Path>,
    ) -> Result<RobotModel, KinError> {
        let (k, l) = (kinematics.as_ref(), link_frames.as_ref());
        Self::from_strs(
            &read_text(k)?,
            &k.display().to_string(),
            &read_text(l)?,
            &l.display().to_string(),
        )
    }

    /// From the texts of the kinematics and link-frame TOML files; the names are used in error messages.
    pub fn from_strs(
        kin: &str,
        kin_name: &str,
        links: &str,
        links_name: &str,
    ) -> Result<RobotModel, KinError> {
        let all = parse_chains(kin, kin_name)?;
        let invalid = |what: String| KinError::Invalid {
            source_name: kin_name.to_string(),
            what,
        };
        let mut chains = Vec::with_capacity(5);
        for id in ChainId::ALL {
            let c = all
                .iter()
                .find(|c| c.name() == id.name())
                .ok_or_else(|| invalid(format!("chain {} missing", id.name())))?;
            chains.push(c.clone());
        }
        let mut chain_q_index = Vec::new();
        let mut seen = [false; NUM_JOINTS];
        for c in &chains {
            let mut idx = Vec::new();
            for j in c.joints() {
                let k = JOINT_NAMES
                    .iter()
                    .position(|n| *n == j.name)
                    .ok_or_else(|| {
                        invalid(format!("chain {}: unknown joint {}", c.name(), j.name))
                    })?;
                if seen[k] {
                    return Err(invalid(format!("joint {} appears twice", j.name)));
                }
                seen[k] = true;
                idx.push(k);
            }
            chain_q_index.push(idx);
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(invalid(format!("joint {} is in no chain", JOINT_NAMES[k])));
        }

        let doc: LinkDoc = toml::from_str(links).map_err(|e| KinError::Toml {
            source_name: links_name.to_string(),
            message: e.to_string(),
        })?;
        let linvalid = |what: String| KinError::Invalid {
            source_name: links_name.to_string(),
            what,
        };
        let mut dh_from_link = vec![None; NUM_JOINTS];
        let mut link_names = vec![String::new(); NUM_JOINTS];
        for e in doc.link {
            let k = JOINT_NAMES
                .iter()
                .position(|n| *n == e.joint)
                .ok_or_else(|| linvalid(format!("unknown joint {}", e.joint)))?;
            let t = iso_from_parts(e.dh_from_link.xyz, e.dh_from_link.rot);
            check_rigid(&t)
                .map_err(|w| linvalid(format!("joint {}: dh_from_link {w}", e.joint)))?;
            if dh_from_link[k].is_some() {
                return Err(linvalid(format!("joint {} listed twice", e.joint)));
            }
            dh_from_link[k] = Some((t, is_identity(&t)));
            link_names[k] = e.link;
        }
        let dh_from_link = dh_from_link
            .into_iter()
            .enumerate()
            .map(|(k, v)| {
                v.ok_or_else(|| linvalid(format!("joint {} has no link entry", JOINT_NAMES[k])))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut fixed = Vec::new();
        let mut frame_names = vec!["chest".to_string()];
        frame_names.extend(link_names);
        frame_names.extend(chains.iter().map(|c| c.tip().to_string()));
        for f in doc.fixed {
            let t = iso_from_parts(f.chest_from_frame.xyz, f.chest_from_frame.rot);
            check_rigid(&t).map_err(|w| linvalid(format!("fixed frame {}: {w}", f.name)))?;
            fixed.push(t);
            frame_names.push(f.name);
        }

        let mut theta_offset = [0.0; NUM_JOINTS];
        let mut theta_sign = [1.0; NUM_JOINTS];
        for (c, idx) in chains.iter().zip(&chain_q_index) {
            for (j, &k) in c.joints().iter().zip(idx) {
                theta_offset[k] = j.theta_offset;
                theta_sign[k] = j.sign;
            }
        }
        if chains.iter().any(|c| c.dof() > 6) {
            return Err(invalid("a chain has more than 6 joints".into()));
        }
        let fk = chains
            .iter()
            .zip(&chain_q_index)
            .map(|(c, idx)| FkChain {
                base: Frame4::from_iso(c.base()),
                joints: c
                    .steps()
                    .iter()
                    .zip(idx)
                    .map(|(st, &k)| FkJoint {
                        q: k,
                        step: *st,
                        link: (!dh_from_link[k].1).then(|| Frame4::from_iso(&dh_from_link[k].0)),
                    })
                    .collect(),
                tool: Frame4::from_iso(c.tool()),
            })
            .collect();
        let legs = [LegIk::new(&chains[0])?, LegIk::new(&chains[1])?];
        let arms = [ArmIk::new(&chains[2])?, ArmIk::new(&chains[3])?];
        let head = HeadIk::new(&chains[4])?;
        Ok(RobotModel {
            chains,
            chain_q_index,
            fixed,
            frame_names,
            theta_offset,
            theta_sign,
            fk,
            fk_build: Build::detect(),
            legs,
            arms,
            head,
        })
    }

    /// The five chains, in [`ChainId`] order.
    pub fn chains(&self) -> &[DhChain] {
        &self.chains
    }
    /// One chain.
    pub fn chain(&self, id: ChainId) -> &DhChain {
        &self.chains[id as usize]
    }
    /// For a chain, the 20-vector index (servo ID - 1) of each of its joints, chest outwards.
    pub fn chain_joint_indices(&self, id: ChainId) -> &[usize] {
        &self.chain_q_index[id as usize]
    }
    /// Lower and upper limit of each joint in ID order [rad].
    pub fn joint_limits(&self) -> [(f64, f64); NUM_JOINTS] {
        let mut out = [(0.0, 0.0); NUM_JOINTS];
        for (c, idx) in self.chains.iter().zip(&self.chain_q_index) {
            for (j, &k) in c.joints().iter().zip(idx) {
                out[k] = (j.lower, j.upper);
            }
        }
        out
    }
    /// The leg IK solver.
    pub fn leg(&self, side: Side) -> &LegIk {
        &self.legs[side as usize]
    }
    /// The arm IK solver.
    pub fn arm(&self, side: Side) -> &ArmIk {
        &self.arms[side as usize]
    }
    /// The head look-at solver.
    pub fn head(&self) -> &HeadIk {
        &self.head
    }
    /// Number of frames [`RobotModel::forward_all`] writes.
    pub fn frame_count(&self) -> usize {
        self.frame_names.len()
    }
    /// Names of the frames [`RobotModel::forward_all`] writes, in order.
    pub fn frame_names(&self) -> &[String] {
        &self.frame_names
    }
    /// Index of a frame by name.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frame_names.iter().position(|n| n == name)
    }

    /// Whole-robot forward kinematics: `chest_from_frame` of every frame (see the type docs for the order) for
    /// the 20 joint angles `q` [rad] in ID order. `out.len()` must be [`RobotModel::frame_count`].
    pub fn forward_all(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [IsometryMatrix3<f64>],
    ) -> Result<(), KinError> {
        if out.len() != self.frame_names.len() {
            return Err(KinError::BadLength {
                what: "frame output",
                expected: self.frame_names.len(),
                got: out.len(),
            });
        }
        match self.fk_build {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx512` is chosen only if the CPU supports AVX-512F/VL, AVX2 and FMA (load time).
            Build::Avx512 => unsafe { self.forward_all_avx512(q, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is chosen only if the running CPU supports AVX2 and FMA (checked at load time).
            Build::Avx2 => unsafe { self.forward_all_avx2(q, out) },
            _ => self.forward_all_impl::<[f64; 4], PortableAngles>(q, out),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_all_avx2(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [IsometryMatrix3<f64>],
    ) -> Result<(), KinError> {
        self.forward_all_impl::<crate::frame::Avx, crate::fast_math::SinCos4>(q, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    fn forward_all_avx512(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [IsometryMatrix3<f64>],
    ) -> Result<(), KinError> {
        self.forward_all_impl::<crate::frame::Avx, crate::fast_math::SinCos8>(q, out)
    }

    /// `out.len()` is the frame count (checked by the caller).
    #[inline(always)]
    fn forward_all_impl<V: Lane4, A: FkAngles>(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [IsometryMatrix3<f64>],
    ) -> Result<(), KinError> {
        let (mut s, mut c) = ([0.0; ANGLES], [0.0; ANGLES]);
        self.angles::<A>(q, &mut s, &mut c)?;
        assert!(out.len() >= FIRST_FIXED);
        out[0] = IsometryMatrix3::identity();
        self.run_fk(
            &s,
            &c,
            #[inline(always)]
            // SAFETY: `run_fk` hands out indices below FIRST_FIXED <= out.len() (asserted above).
            |k, f: &Frame<V>| f.write_iso(unsafe { out.get_unchecked_mut(k) }),
        );
        for (o, f) in out[FIRST_FIXED..].iter_mut().zip(&self.fixed) {
            *o = *f;
        }
        Ok(())
    }

    /// The sines and cosines of the 20 D-H angles `theta_offset + theta_sign * q` (entries 20..24 are padding),
    /// into `s` and `c`, or the error for a non-finite angle: the build's vectorised path where every angle is finite and small
    /// enough for it, the careful portable one otherwise.
    #[inline(always)]
    fn angles<A: FkAngles>(
        &self,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> Result<(), KinError> {
        if A::fast(self, q, s, c) {
            Ok(())
        } else if A::VECTOR {
            self.angles_cold(q, s, c)
        } else {
            self.angles_checked(q, s, c)
        }
    }

    #[cold]
    #[inline(never)]
    fn angles_cold(
        &self,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> Result<(), KinError> {
        self.angles_checked(q, s, c)
    }

    /// The portable [`RobotModel::angles`]: checks that `q` is finite, then [`sin_cos_array`] (which takes any
    /// finite angle).
    #[inline(always)]
    fn angles_checked(
        &self,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> Result<(), KinError> {
        if !all_finite(q) {
            return Err(KinError::NonFinite {
                chain: "robot".into(),
                which: "joint angle",
            });
        }
        let mut theta = [0.0; NUM_JOINTS];
        for k in 0..NUM_JOINTS {
            theta[k] = self.theta_offset[k] + self.theta_sign[k] * q[k];
        }
        let (s20, c20) = sin_cos_array(&theta);
        s[..NUM_JOINTS].copy_from_slice(&s20);
        c[..NUM_JOINTS].copy_from_slice(&c20);
        Ok(())
    }

    /// [`RobotModel::angles`] in lanes of `L`; false if some angle is not finite or too large for
    /// [`sin_cos_lanes`] (the one test covers both: a finite `q` gives a finite angle).
    #[inline(always)]
    fn angles_lanes<L: SinCosLanes>(
        &self,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> bool {
        let mut bad = 0;
        let mut i = 0;
        while i < NUM_JOINTS {
            // sign * q is exact (sign = +-1), so the fused form rounds as `offset + sign * q` does
            let th = L::load_upto(&self.theta_sign[i..])
                .mul_add(L::load_upto(&q[i..]), L::load_upto(&self.theta_offset[i..]));
            bad |= th.not_below(L::splat(SIN_COS_LANES_LIMIT));
            let (sv, cv) = sin_cos_lanes(th);
            sv.store(&mut s[i..]);
            cv.store(&mut c[i..]);
            i += L::N;
        }
        bad == 0
    }

    /// Runs the FK program on the angles' sines `s` and cosines `c`, handing every joint link frame (index
    /// `1 + id - 1`) and chain tip (index `1 + NUM_JOINTS + chain`) to `write`.
    #[inline(always)]
    fn run_fk<V: Lane4>(
        &self,
        s: &[f64; ANGLES],
        c: &[f64; ANGLES],
        mut write: impl FnMut(usize, &Frame<V>),
    ) {
        for (ci, ch) in self.fk.iter().enumerate() {
            let mut f = Frame::<V>::load(&ch.base);
            for j in &ch.joints {
                debug_assert!(j.q < NUM_JOINTS);
                // SAFETY: every `FkJoint::q` is a joint index below NUM_JOINTS (built so in `from_strs`)
                let (st, ct) = unsafe { (s.get_unchecked(j.q), c.get_unchecked(j.q)) };
                f.step_splat(&j.step, V::splat_ref(st), V::splat_ref(ct));
                // the D-H frame is written first and, for a link frame that is not the identity (rare),
                // overwritten: no merge of the two cases on the common path
                write(1 + j.q, &f);
                if let Some(t) = &j.link {
                    write(1 + j.q, &f.compose(t));
                }
            }
            write(1 + NUM_JOINTS + ci, &f.compose(&ch.tool));
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_all_rowmajor_avx2(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [f64],
    ) -> Result<(), KinError> {
        self.forward_all_rowmajor_impl::<crate::frame::Avx, crate::fast_math::SinCos4>(q, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    fn forward_all_rowmajor_avx512(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [f64],
    ) -> Result<(), KinError> {
        self.forward_all_rowmajor_impl::<crate::frame::Avx, crate::fast_math::SinCos8>(q, out)
    }

    /// `out.len()` is 16 times the frame count (checked by the caller).
    #[inline(always)]
    fn forward_all_rowmajor_impl<V: Lane4, A: FkAngles>(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [f64],
    ) -> Result<(), KinError> {
        let (mut s, mut c) = ([0.0; ANGLES], [0.0; ANGLES]);
        self.angles::<A>(q, &mut s, &mut c)?;
        let rows: &mut [[f64; 16]] = out.as_chunks_mut::<16>().0;
        assert!(rows.len() >= FIRST_FIXED);
        rows[0] = crate::pose::to_rowmajor(&IsometryMatrix3::identity());
        self.run_fk(
            &s,
            &c,
            #[inline(always)]
            // SAFETY: `run_fk` hands out indices below FIRST_FIXED <= rows.len() (asserted above).
            |k, f: &Frame<V>| f.write_rowmajor(unsafe { rows.get_unchecked_mut(k) }),
        );
        for (o, f) in rows[FIRST_FIXED..].iter_mut().zip(&self.fixed) {
            *o = crate::pose::to_rowmajor(f);
        }
        Ok(())
    }

    /// [`RobotModel::forward_all`] into a new vector.
    pub fn forward_all_vec(
        &self,
        q: &[f64; NUM_JOINTS],
    ) -> Result<Vec<IsometryMatrix3<f64>>, KinError> {
        let mut out = vec![IsometryMatrix3::identity(); self.frame_count()];
        self.forward_all(q, &mut out)?;
        Ok(out)
    }

    /// [`RobotModel::forward_all`] into a flat buffer of row-major 4x4 matrices (the numpy (F, 4, 4) layout,
    /// `out.len() == 16 * frame_count`), written in place (allocation-free).
    pub fn forward_all_rowmajor(
        &self,
        q: &[f64; NUM_JOINTS],
        out: &mut [f64],
    ) -> Result<(), KinError> {
        let n = self.frame_count();
        if out.len() != 16 * n {
            return Err(KinError::BadLength {
                what: "frame output (F*16)",
                expected: 16 * n,
                got: out.len(),
            });
        }
        match self.fk_build {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx512` is chosen only if the CPU supports AVX-512F/VL, AVX2 and FMA (load time).
            Build::Avx512 => unsafe { self.forward_all_rowmajor_avx512(q, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is chosen only if the running CPU supports AVX2 and FMA (checked at load time).
            Build::Avx2 => unsafe { self.forward_all_rowmajor_avx2(q, out) },
            _ => self.forward_all_rowmajor_impl::<[f64; 4], PortableAngles>(q, out),
        }
    }

    /// Gathers one chain's joint angles out of a 20-vector in ID order.
    pub fn chain_q(&self, id: ChainId, q: &[f64; NUM_JOINTS]) -> Vec<f64> {
        self.chain_q_index[id as usize]
            .iter()
            .map(|&k| q[k])
            .collect()
    }
}

/// Whether every entry is finite: `x * 0` is 0 for finite x and NaN for NaN or +-inf (one vectorisable pass).
#[inline(always)]
fn all_finite(q: &[f64; NUM_JOINTS]) -> bool {
    let mut z = 0.0;
    for v in q {
        z += v * 0.0;
    }
    !z.is_nan()
}

/// Entries of the sine and cosine arrays of the FK (the 20 angles, padded to whole AVX-512 registers).
const ANGLES: usize = 24;
/// Index of the first fixed frame in the FK output (after the chest, the 20 link frames and the 5 chain tips).
const FIRST_FIXED: usize = 1 + NUM_JOINTS + 5;

/// How a build of the FK computes the D-H angles' sines and cosines.
trait FkAngles {
    /// Whether [`FkAngles::fast`] is a vectorised path (a `None` from it is then the rare case).
    const VECTOR: bool;
    /// Writes the sines and cosines and returns true, or returns false where the careful portable path must
    /// decide.
    fn fast(
        model: &RobotModel,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> bool;
}

/// The portable build: always the careful path.
struct PortableAngles;

impl FkAngles for PortableAngles {
    const VECTOR: bool = false;
    #[inline(always)]
    fn fast(
        _: &RobotModel,
        _: &[f64; NUM_JOINTS],
        _: &mut [f64; ANGLES],
        _: &mut [f64; ANGLES],
    ) -> bool {
        false
    }
}

impl<L: SinCosLanes> FkAngles for L {
    const VECTOR: bool = true;
    #[inline(always)]
    fn fast(
        model: &RobotModel,
        q: &[f64; NUM_JOINTS],
        s: &mut [f64; ANGLES],
        c: &mut [f64; ANGLES],
    ) -> bool {
        model.angles_lanes::<L>(q, s, c)
    }
}

/// One chain of the whole-robot FK program.
#[derive(Debug, Clone)]
struct FkChain {
    base: Frame4,
    joints: Vec<FkJoint>,
    tool: Frame4,
}

/// One joint of the whole-robot FK program.
#[derive(Debug, Clone)]
struct FkJoint {
    /// Index of the joint in the 20-vector (servo ID - 1).
    q: usize,
    step: JointStep,
    /// The link frame in the D-H frame, `None` when it is the identity.
    link: Option<Frame4>,
}

fn check_rigid(t: &IsometryMatrix3<f64>) -> Result<(), String> {
    let m = t.to_homogeneous();
    if !m.iter().all(|v| v.is_finite()) {
        return Err("has non-finite entries".into());
    }
    let r = t.rotation.matrix();
    let dev = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if dev > 1e-9 || r.determinant() <= 0.0 {
        return Err(format!(
            "rotation is not a rotation (|R^T R - I| = {dev:e})"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The FK builds the CPU has (AVX-512, AVX2+FMA, portable) and the row-major writer agree (FMA only changes
    /// rounding), the row-major output has the bottom row 0 0 0 1, and every build rejects a non-finite angle
    /// without writing anything.
    #[test]
    fn fk_builds_and_layouts_agree() {
        let mut portable = RobotModel::builtin().unwrap();
        portable.fk_build = Build::Portable;
        // HSL_KIN_PORTABLE / HSL_KIN_NO_AVX512 leave fewer builds; the portable one is compared with itself then
        let builds: Vec<RobotModel> = Build::available()
            .into_iter()
            .map(|b| {
                let mut m = portable.clone();
                m.fk_build = b;
                m
            })
            .collect();
        for fast in &builds {
            fk_build_agrees(fast, &portable);
        }
    }

    fn fk_build_agrees(fast: &RobotModel, portable: &RobotModel) {
        let lim = fast.joint_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = fast.frame_count();
        let mut rows = vec![0.0; 16 * n];
        let mut rows_p = vec![0.0; 16 * n];
        for _ in 0..5_000 {
            let q: [f64; NUM_JOINTS] =
                std::array::from_fn(|i| rng.random_range(lim[i].0 - 1.0..=lim[i].1 + 1.0));
            let a = fast.forward_all_vec(&q).unwrap();
            let b = portable.forward_all_vec(&q).unwrap();
            fast.forward_all_rowmajor(&q, &mut rows).unwrap();
            portable.forward_all_rowmajor(&q, &mut rows_p).unwrap();
            for k in 0..n {
                let (ha, hb) = (a[k].to_homogeneous(), b[k].to_homogeneous());
                assert!((ha - hb).abs().max() < 1e-14, "frame {k}: {ha} vs {hb}");
                for r in 0..4 {
                    for c in 0..4 {
                        assert_eq!(rows[16 * k + 4 * r + c], ha[(r, c)], "frame {k}");
                        assert_eq!(rows_p[16 * k + 4 * r + c], hb[(r, c)], "frame {k}");
                    }
                }
            }
        }
        // angles past the vectorised range take the careful path; non-finite ones are an error, output untouched
        let mut q = [0.1; NUM_JOINTS];
        q[5] = 3.0e5;
        let (a, b) = (
            fast.forward_all_vec(&q).unwrap(),
            portable.forward_all_vec(&q).unwrap(),
        );
        for k in 0..n {
            let e = (a[k].to_homogeneous() - b[k].to_homogeneous()).abs().max();
            assert!(e < 1e-14, "frame {k}: {e:e}");
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in [0, 17, 19] {
                let mut q = [0.2; NUM_JOINTS];
                q[i] = bad;
                let mut frames = vec![IsometryMatrix3::translation(9.0, 9.0, 9.0); n];
                assert!(matches!(
                    fast.forward_all(&q, &mut frames),
                    Err(KinError::NonFinite { .. })
                ));
                assert!(frames.iter().all(|f| f.translation.vector.x == 9.0));
                rows.fill(9.0);
                assert!(fast.forward_all_rowmajor(&q, &mut rows).is_err());
                assert!(rows.iter().all(|&v| v == 9.0));
            }
        }
    }
}
