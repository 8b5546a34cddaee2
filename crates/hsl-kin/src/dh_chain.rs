//! A serial chain in modified (Craig) Denavit-Hartenberg form, its forward kinematics and its TOML form.

use std::path::Path;

use nalgebra::IsometryMatrix3;
use serde::Deserialize;

use crate::error::KinError;
use crate::fast_math::sin_cos;
use crate::frame::Frame4;
use crate::pose::iso_from_parts;

/// One revolute joint of a modified D-H chain:
/// `parent_from_joint(q) = RotX(alpha) * TransX(a) * RotZ(theta_offset + sign * q) * TransZ(d)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DhJoint {
    /// Joint name, as in robot.urdf (e.g. `r_knee`).
    pub name: String,
    /// Twist between the previous and this joint axis, about the previous x axis [rad].
    pub alpha: f64,
    /// Length of the common normal along the previous x axis [m].
    pub a: f64,
    /// Offset along this joint's z axis [m].
    pub d: f64,
    /// D-H angle at q = 0 [rad].
    pub theta_offset: f64,
    /// +1 or -1: the D-H angle is `theta_offset + sign * q`, q the servo angle [1].
    pub sign: f64,
    /// Lower limit of the servo angle q [rad].
    pub lower: f64,
    /// Upper limit of the servo angle q [rad].
    pub upper: f64,
}

impl DhJoint {
    /// The D-H angle for servo angle `q` [rad].
    pub fn theta(&self, q: f64) -> f64 {
        self.theta_offset + self.sign * q
    }
}

/// A serial chain from the chest to a tip frame:
/// `chest_from_tip(q) = base * prod_i parent_from_joint_i(q_i) * tool`.
#[derive(Debug, Clone, PartialEq)]
pub struct DhChain {
    name: String,
    tip: String,
    base: IsometryMatrix3<f64>,
    tool: IsometryMatrix3<f64>,
    joints: Vec<DhJoint>,
    /// The constant part of each joint's transform, specialised at load time.
    steps: Vec<JointStep>,
    /// The tool transform as a frame.
    tool4: Frame4,
}

impl DhChain {
    /// A chain from its parts; checks that every value is finite, signs are +-1 and limits are ordered.
    pub fn new(
        name: impl Into<String>,
        tip: impl Into<String>,
        chest_from_base: IsometryMatrix3<f64>,
        last_from_tool: IsometryMatrix3<f64>,
        joints: Vec<DhJoint>,
    ) -> Result<DhChain, KinError> {
        let name = name.into();
        let bad = |what: String| KinError::Invalid {
            source_name: "<DhChain::new>".into(),
            what,
        };
        if joints.is_empty() {
            return Err(bad(format!("chain {name}: no joints")));
        }
        for t in [&chest_from_base, &last_from_tool] {
            let m = t.to_homogeneous();
            if !m.iter().all(|v| v.is_finite()) {
                return Err(bad(format!(
                    "chain {name}: base/tool has non-finite entries"
                )));
            }
            let r = t.rotation.matrix();
            let dev = (r.transpose() * r - nalgebra::Matrix3::identity())
                .abs()
                .max();
            if dev > 1e-9 || r.determinant() <= 0.0 {
                return Err(bad(format!(
                    "chain {name}: base/tool rotation is not a rotation (|R^T R - I| = {dev:e})"
                )));
            }
        }
        for j in &joints {
            let vals = [j.alpha, j.a, j.d, j.theta_offset, j.lower, j.upper];
            if !vals.iter().all(|v| v.is_finite()) {
                return Err(bad(format!(
                    "chain {name}, joint {}: non-finite parameter",
                    j.name
                )));
            }
            if j.sign != 1.0 && j.sign != -1.0 {
                return Err(bad(format!(
                    "chain {name}, joint {}: sign = {} (must be +1 or -1)",
                    j.name, j.sign
                )));
            }
            if j.lower > j.upper {
                return Err(bad(format!(
                    "chain {name}, joint {}: lower limit {} rad > upper limit {} rad",
                    j.name, j.lower, j.upper
                )));
            }
        }
        let steps = joints.iter().map(JointStep::of).collect();
        Ok(DhChain {
            name,
            tip: tip.into(),
            base: chest_from_base,
            tool: last_from_tool,
            joints,
            tool4: Frame4::from_iso(&last_from_tool),
            steps,
        })
    }

    /// Chain name, e.g. `r_leg`.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Name of the tip frame, e.g. `r_sole`.
    pub fn tip(&self) -> &str {
        &self.tip
    }
    /// `chest_from_base`: the chain's D-H frame 0 in the chest frame.
    pub fn base(&self) -> &IsometryMatrix3<f64> {
        &self.base
    }
    /// `last_from_tool`: the tip frame in the last joint's D-H frame.
    pub fn tool(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }
    /// The joints, from the chest outwards.
    pub fn joints(&self) -> &[DhJoint] {
        &self.joints
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    fn check_q(&self, q: &[f64]) -> Result<(), KinError> {
        if q.len() != self.joints.len() {
            return Err(KinError::BadLength {
                what: "joint angles",
                expected: self.joints.len(),
                got: q.len(),
            });
        }
        if !q.iter().all(|v| v.is_finite()) {
            return Err(KinError::NonFinite {
                chain: self.name.clone(),
                which: "joint angle",
            });
        }
        Ok(())
    }

    /// `chest_from_tip(q)`: the tip pose for servo angles `q` [rad].
    pub fn chest_from_tip(&self, q: &[f64]) -> Result<IsometryMatrix3<f64>, KinError> {
        self.check_q(q)?;
        let mut f = Frame4::from_iso(&self.base);
        for (k, (j, &qi)) in self.joints.iter().zip(q).enumerate() {
            f.step(&self.steps[k], sin_cos(j.theta(qi)));
        }
        Ok(f.compose(&self.tool4).to_iso())
    }

    /// Every D-H joint frame `chest_from_joint_i(q)` into `out` (length = dof), and returns `chest_from_tip(q)`.
    pub fn joint_frames(
        &self,
        q: &[f64],
        out: &mut [IsometryMatrix3<f64>],
    ) -> Result<IsometryMatrix3<f64>, KinError> {
        self.check_q(q)?;
        if out.len() != self.joints.len() {
            return Err(KinError::BadLength {
                what: "joint frame output",
                expected: self.joints.len(),
                got: out.len(),
            });
        }
        let mut f = Frame4::from_iso(&self.base);
        for (k, (j, &qi)) in self.joints.iter().zip(q).enumerate() {
            f.step(&self.steps[k], sin_cos(j.theta(qi)));
            out[k] = f.to_iso();
        }
        Ok(f.compose(&self.tool4).to_iso())
    }

    /// The constants of each joint's transform, specialised (see [`JointStep`]).
    pub(crate) fn steps(&self) -> &[JointStep] {
        &self.steps
    }
}

/// The twist `RotX(alpha)` of a joint: the right angles of the MRL-HSL chains are exact column swaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Twist {
    Zero,
    PlusHalfPi,
    MinusHalfPi,
    /// (sin alpha, cos alpha) [1].
    General(f64, f64),
}

/// The constant part of a joint transform, specialised once when the chain is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointStep {
    pub(crate) twist: Twist,
    /// D-H a [m].
    pub(crate) a: f64,
    /// D-H d [m].
    pub(crate) d: f64,
}

impl JointStep {
    pub(crate) fn of(j: &DhJoint) -> JointStep {
        use std::f64::consts::FRAC_PI_2;
        // exact comparisons: only a twist that is exactly 0 or +-pi/2 as an f64 takes the swap (this is how the
        // assets write them; any other value keeps the general form)
        let twist = if j.alpha == 0.0 {
            Twist::Zero
        } else if j.alpha == FRAC_PI_2 {
            Twist::PlusHalfPi
        } else if j.alpha == -FRAC_PI_2 {
            Twist::MinusHalfPi
        } else {
            let (sa, ca) = j.alpha.sin_cos();
            Twist::General(sa, ca)
        };
        JointStep {
            twist,
            a: j.a,
            d: j.d,
        }
    }
}

// ---- TOML form --------------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDoc {
    chain: Vec<FileChain>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileChain {
    name: String,
    tip: String,
    base: FilePose,
    tool: FilePose,
    joint: Vec<FileJoint>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FilePose {
    pub xyz: [f64; 3],
    pub rot: [[f64; 3]; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileJoint {
    name: String,
    alpha: f64,
    a: f64,
    d: f64,
    theta_offset: f64,
    sign: f64,
    lower: f64,
    upper: f64,
}

/// Parses the chains of a kinematics TOML text (the format of `assets/robots/mrl_hsl/kinematics.toml`).
/// `source_name` names the text in error messages (a path or `<str>`).
pub fn parse_chains(text: &str, source_name: &str) -> Result<Vec<DhChain>, KinError> {
    let doc: FileDoc = toml::from_str(text).map_err(|e| KinError::Toml {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    let mut out = Vec::with_capacity(doc.chain.len());
    for c in doc.chain {
        let joints = c
            .joint
            .into_iter()
            .map(|j| DhJoint {
                name: j.name,
                alpha: j.alpha,
                a: j.a,
                d: j.d,
                theta_offset: j.theta_offset,
                sign: j.sign,
                lower: j.lower,
                upper: j.upper,
            })
            .collect();
        let chain = DhChain::new(
            c.name,
            c.tip,
            iso_from_parts(c.base.xyz, c.base.rot),
            iso_from_parts(c.tool.xyz, c.tool.rot),
            joints,
        )
        .map_err(|e| match e {
            KinError::Invalid { what, .. } => KinError::Invalid {
                source_name: source_name.to_string(),
                what,
            },
            other => other,
        })?;
        if out.iter().any(|o: &DhChain| o.name == chain.name) {
            return Err(KinError::Invalid {
                source_name: source_name.to_string(),
                what: format!("chain {} defined twice", chain.name),
            });
        }
        out.push(chain);
    }
    Ok(out)
}

/// Reads a file as text with a typed error.
pub(crate) fn read_text(path: &Path) -> Result<String, KinError> {
    std::fs::read_to_string(path).map_err(|e| KinError::Io {
        path: path.to_path_buf(),
        kind: e.kind(),
        message: e.to_string(),
    })
}

/// Parses the chains of a kinematics TOML file.
pub fn load_chains(path: impl AsRef<Path>) -> Result<Vec<DhChain>, KinError> {
    let path = path.as_ref();
    parse_chains(&read_text(path)?, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3, Vector3};

    /// The specialised joint steps (right-angle twists as column swaps, zero a/d skipped) equal the textbook
    /// product RotX(alpha) TransX(a) RotZ(theta) TransZ(d) for every kind of twist, including a general one.
    #[test]
    fn specialised_steps_equal_the_textbook_product() {
        let alphas = [
            0.0,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            0.3,
            -2.0,
        ];
        let joints: Vec<DhJoint> = alphas
            .iter()
            .enumerate()
            .map(|(k, &alpha)| DhJoint {
                name: format!("j{k}"),
                alpha,
                a: [0.0, 0.1, -0.2, 0.05, 0.0][k],
                d: [0.0, 0.0, 0.03, -0.07, 0.02][k],
                theta_offset: 0.1 * k as f64,
                sign: if k % 2 == 0 { 1.0 } else { -1.0 },
                lower: -3.0,
                upper: 3.0,
            })
            .collect();
        let base = IsometryMatrix3::from_parts(
            Translation3::new(0.01, -0.02, 0.03),
            Rotation3::from_euler_angles(0.2, -0.4, 1.1),
        );
        let tool = IsometryMatrix3::from_parts(
            Translation3::new(-0.05, 0.0, 0.01),
            Rotation3::from_euler_angles(-1.0, 0.5, 0.1),
        );
        let chain = DhChain::new("t", "tip", base, tool, joints.clone()).unwrap();
        let q = [0.4, -1.2, 2.0, 0.7, -0.3];
        let mut want = base;
        for (j, &qi) in joints.iter().zip(&q) {
            want =
                want * IsometryMatrix3::from_parts(
                    Translation3::identity(),
                    Rotation3::from_axis_angle(&Vector3::x_axis(), j.alpha),
                ) * Translation3::new(j.a, 0.0, 0.0)
                    * Rotation3::from_axis_angle(&Vector3::z_axis(), j.theta(qi))
                    * Translation3::new(0.0, 0.0, j.d);
        }
        want *= tool;
        let got = chain.chest_from_tip(&q).unwrap();
        let e = (got.to_homogeneous() - want.to_homogeneous()).abs().max();
        assert!(e < 1e-15, "error {e:e}");
    }
}
