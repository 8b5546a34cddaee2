//! The parameters of the ZMP preview-control walk (`assets/robots/mrl_hsl/walking/zmp.toml`), SI units.

use std::path::Path;

use serde::Deserialize;

use crate::error::MotionError;
use crate::settings::{toml_error, toml_key_line};

/// The line of `key` in `text`, `table.key` looked for after the `[table]` header (1-based).
fn toml_dotted_key_line(text: &str, key: &str) -> Option<usize> {
    let Some((table, k)) = key.split_once('.') else {
        return toml_key_line(text, key);
    };
    let header = text.lines().position(|l| {
        l.trim_start()
            .strip_prefix('[')
            .and_then(|r| r.split(']').next())
            .is_some_and(|t| t.trim() == table)
    })?;
    let rest: String = text
        .lines()
        .skip(header + 1)
        .take_while(|l| !l.trim_start().starts_with('['))
        .collect::<Vec<_>>()
        .join("\n");
    toml_key_line(&rest, k).map(|l| l + header + 1)
}

/// The built-in MRL-HSL ZMP walk (`assets/robots/mrl_hsl/walking/zmp.toml`).
pub const BUILTIN_ZMP_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/mrl_hsl/walking/zmp.toml"
));

/// Preview controller weights and horizon (Kajita et al. 2003).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreviewParams {
    /// How far ahead the controller reads the ZMP reference [s].
    pub horizon: f64,
    /// Weight of the ZMP tracking error [1/m^2].
    pub q_error: f64,
    /// Weight of the COM jerk [s^6/m^2].
    pub r_jerk: f64,
}

/// Gyro balance gains of the ZMP walk: joint offset per chest rate, as the Darwin module's [s].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZmpBalance {
    /// Knee offset per rad/s of pitch rate [s].
    pub knee: f64,
    /// Ankle pitch offset per rad/s of pitch rate [s].
    pub ankle_pitch: f64,
    /// Hip roll offset per rad/s of roll rate [s].
    pub hip_roll: f64,
    /// Ankle roll offset per rad/s of roll rate [s].
    pub ankle_roll: f64,
    /// Share of the knee and ankle pitch terms the swing leg gets in single support (1 in a file without it:
    /// both legs, as the ROBOTIS module; the stance leg and both legs in double support always get them all).
    /// The swing foot pitched with the sensed pitch rate and met the floor heel first, up to 65 ms early,
    /// walking backwards [1].
    #[serde(default = "one")]
    pub swing_pitch: f64,
    /// Stance hip pitch offset per rad of the chest's sensed pitch (0 in a file without it: off) [1]. The
    /// chest's pitch is the gyro's pitch rate integrated with a leak over `pitch_time`: its pitch about its
    /// slow mean (the leak forgets a steady lean, and a residual zero-rate offset `b` gives a constant
    /// `b · pitch_time`, not a ramp). The offset, on the stance leg in single support and on both legs in
    /// double support, pitches the chest against its swings; it is scaled by the step's share of
    /// `max_step_forward` (none stepping sideways, back or in place) and, as a balance term, off with the
    /// gyro feedback. The chest of the walk without it leans 0.03-0.05 rad less than planned and rocks back
    /// at each touchdown, so that at 0.2-0.25 m/s the new stance foot still rests on its heel edge as its
    /// single support begins.
    #[serde(default)]
    pub hip_pitch: f64,
    /// Time constant of the leak of that pitch integral [s] (1 in a file without it).
    #[serde(default = "one")]
    pub pitch_time: f64,
}

fn one() -> f64 {
    1.0
}

/// Compliance compensation of the ZMP walk: each leg goal is offset by `gain · τ / stiffness`, where `τ` is the
/// torque the servo must apply to carry the planned quasi-static load (the robot's weight and the COM's planned
/// acceleration through the soles, the legs' own weight) and `stiffness` the servo's torque per rad of position
/// error at the gains the walk runs with. A position servo holding a load sags by `τ / stiffness`; this puts
/// the joint where the plan has it. Missing in a file: off (`gain = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZmpCompliance {
    /// Fraction of the expected deflection added to the goals (0: off) [1].
    pub gain: f64,
    /// Hip yaw servo stiffness [N m/rad].
    pub hip_yaw: f64,
    /// Hip roll servo stiffness [N m/rad].
    pub hip_roll: f64,
    /// Hip pitch servo stiffness [N m/rad].
    pub hip_pitch: f64,
    /// Knee servo stiffness [N m/rad].
    pub knee: f64,
    /// Ankle pitch servo stiffness [N m/rad].
    pub ankle_pitch: f64,
    /// Ankle roll servo stiffness [N m/rad].
    pub ankle_roll: f64,
    /// Share of the stance hip yaw's inertial load added, apart from `gain` (0 in a file without it: off) [1]:
    /// yawing the body on its stance foot, the stance hip yaw servo carries `I α`, `I` the yaw inertia of
    /// everything but that leg about its hip yaw axis ([`crate::BodyModel::hip_yaw_inertia`]) and `α` the
    /// planned yaw acceleration of the chest; a servo of stiffness `hip_yaw` yields `I α / hip_yaw` to it, in
    /// the direction of the motion as it slows, so that the swing foot lands turned further than planned.
    /// The goal gets `yaw · I α / hip_yaw` against it.
    #[serde(default)]
    pub yaw: f64,
}

impl ZmpCompliance {
    /// Adds `gain · ramp · τ / stiffness` to each leg joint's offset: `tau` the legs' load torques in chain
    /// order ([`crate::BodyModel::leg_load_torques`], index [`Side`] as usize), `ramp` in [0, 1].
    pub fn add_offsets(
        &self,
        body: &crate::BodyModel,
        tau: &[[f64; 6]; 2],
        ramp: f64,
        offsets: &mut [f64; hsl_kin::NUM_JOINTS],
    ) {
        let k = self.stiffness();
        let gain = self.gain * ramp;
        for side in [hsl_kin::Side::Right, hsl_kin::Side::Left] {
            let s = side as usize;
            for (m, &j) in body.leg_joints(side).iter().enumerate() {
                offsets[j] += gain * tau[s][m] / k[m];
            }
        }
    }

    /// The stiffness of the leg joints in chain order (hip yaw .. ankle roll) [N m/rad].
    pub fn stiffness(&self) -> [f64; 6] {
        [
            self.hip_yaw,
            self.hip_roll,
            self.hip_pitch,
            self.knee,
            self.ankle_pitch,
            self.ankle_roll,
        ]
    }
}

impl Default for ZmpCompliance {
    /// Off (`gain = 0`), with the stiffness of an MX-106 at P = 32 (42.8 N m/rad, see `zmp.toml`).
    fn default() -> ZmpCompliance {
        let k = 42.8;
        ZmpCompliance {
            gain: 0.0,
            hip_yaw: k,
            hip_roll: k,
            hip_pitch: k,
            knee: k,
            ankle_pitch: k,
            ankle_roll: k,
            yaw: 0.0,
        }
    }
}

fn half() -> f64 {
    0.5
}

/// The ZMP walk's parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZmpParams {
    /// One step: single support then double support (rounded to whole control periods) [s].
    pub step_period: f64,
    /// Fraction of a step in double support [1].
    pub dsp_ratio: f64,
    /// Height of the centre of mass above the ground: the cart-table model's height [m].
    pub com_height: f64,
    /// Lateral distance between the sole frames standing and in straight walking [m].
    pub foot_separation: f64,
    /// Peak lift of the swing foot [m].
    pub foot_height: f64,
    /// Fraction of the single support at its start and at its end in which the swing foot only lifts / lands,
    /// without moving over the ground [1].
    pub swing_flat: f64,
    /// When the swing foot's lift peaks, as a fraction of the single support (0.5 in a file without it: the
    /// symmetric `foot_height sin²(π τ)`) [1].
    #[serde(default = "half")]
    pub swing_peak: f64,
    /// How fast the swing foot leaves the ground: the rise to the peak is `(1 − a) s² + a s`, `s = sin(π u / 2)`
    /// of the rise's fraction `u`, from at rest (`a = 0`, in a file without it) through the peak's mean speed at
    /// once (`a = 1`) to twice that (`a = 2`; beyond it the rise would overshoot the peak), so that the goals
    /// pull the foot off the floor before the stance leg's sag lets it down again; the descent is always
    /// `sin²`, landing at rest [1].
    #[serde(default)]
    pub swing_lift_off: f64,
    /// How much earlier the swing foot's descent ends, as a fraction of the single support, on a step whose
    /// swing foot does not travel fore and aft (sideways, turning, in place): its goal then rests on the floor
    /// for the rest of the single support, since the simulated sole trails its planned descent by 7–11 mm and
    /// a flat sole landed 15–24 ms late. The lead shrinks in proportion to the swing foot's fore-aft travel, to
    /// none at `max_step_forward`: on such a step the ankle pitch servo's lag leaves the sole pitched and its
    /// heel lands first, on time (0 in a file without it; below `1 − swing_peak`) [1].
    #[serde(default)]
    pub swing_land_lead: f64,
    /// Toe-up pitch of the swing sole at the top of the lift of a full step forward, in proportion to the lift
    /// (level at lift-off and at touchdown) and to the step's share of `max_step_forward` (none stepping back
    /// or in place; 0 in a file without it) [rad].
    #[serde(default)]
    pub swing_toe_up: f64,
    /// Forward lean of the chest [rad].
    pub torso_pitch: f64,
    /// ZMP target forward of the sole frame's origin [m].
    pub zmp_x: f64,
    /// ZMP target inward (toward the other foot) of the sole frame's origin [m].
    pub zmp_y: f64,
    /// Duration of the first weight shift onto the first stance foot, and of the last one back to the middle
    /// (rounded to whole control periods) [s].
    pub shift_time: f64,
    /// Time from a start command to the first weight shift, the ZMP reference held between the feet (so that
    /// the preview can set the centre of mass moving first) [s].
    pub start_delay: f64,
    /// How long before the end of each double support the ZMP reference reaches the next stance foot, so
    /// that the weight is on it when the other foot lifts despite the servos' lag (at most the double support
    /// less one control period; 0 in a file without it) [s].
    #[serde(default)]
    pub zmp_lead: f64,
    /// How far ahead of the cart the chest is placed sideways: across the chest's heading the whole-body
    /// centre of mass goes where the preview controller's cart will be this long from now (its own
    /// prediction, along the ZMP reference), while the feet keep their timing, so that the body, which lags
    /// its goals through the servos, sways in time with the steps (0 in a file without it; whole control
    /// periods, at most a step) [s].
    #[serde(default)]
    pub com_lead: f64,
    /// Largest step forward, per step [m].
    pub max_step_forward: f64,
    /// Largest step backward, per step (positive) [m].
    pub max_step_backward: f64,
    /// Largest sideways opening of a step beyond the separation [m].
    pub max_step_side: f64,
    /// Largest turn of a step [rad].
    pub max_step_turn: f64,
    /// Shoulder pitch swing per metre of fore-aft distance between the feet [rad/m].
    pub arm_swing_gain: f64,
    /// Preview controller.
    pub preview: PreviewParams,
    /// Gyro balance feedback gains.
    pub balance: ZmpBalance,
    /// Compliance compensation of the leg servos (off when the file has no `[compliance]` table).
    #[serde(default)]
    pub compliance: ZmpCompliance,
}

impl ZmpParams {
    /// The built-in MRL-HSL ZMP walk.
    pub fn builtin() -> ZmpParams {
        ZmpParams::from_toml_str(BUILTIN_ZMP_TOML, "zmp.toml")
            .expect("the built-in zmp.toml is valid (tested)")
    }

    /// Parameters from a `zmp.toml` file.
    pub fn load(path: impl AsRef<Path>) -> Result<ZmpParams, MotionError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| MotionError::io(p, &e))?;
        ZmpParams::from_toml_str(&text, &p.display().to_string())
    }

    /// Parameters from `zmp.toml` text; `source_name` names it in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<ZmpParams, MotionError> {
        let p: ZmpParams = toml::from_str(text).map_err(|e| toml_error(source_name, text, &e))?;
        p.validate_in(source_name, Some(text))?;
        Ok(p)
    }

    /// The parameter names as `zmp.toml` writes them (tables dotted: `preview.horizon`, `balance.knee`), with
    /// their SI units.
    pub const NAMES: [(&'static str, &'static str); 40] = [
        ("step_period", "s"),
        ("dsp_ratio", ""),
        ("com_height", "m"),
        ("foot_separation", "m"),
        ("foot_height", "m"),
        ("swing_flat", ""),
        ("swing_peak", ""),
        ("swing_lift_off", ""),
        ("swing_land_lead", ""),
        ("swing_toe_up", "rad"),
        ("torso_pitch", "rad"),
        ("zmp_x", "m"),
        ("zmp_y", "m"),
        ("shift_time", "s"),
        ("start_delay", "s"),
        ("zmp_lead", "s"),
        ("com_lead", "s"),
        ("max_step_forward", "m"),
        ("max_step_backward", "m"),
        ("max_step_side", "m"),
        ("max_step_turn", "rad"),
        ("arm_swing_gain", "rad/m"),
        ("preview.horizon", "s"),
        ("preview.q_error", "1/m^2"),
        ("preview.r_jerk", "s^6/m^2"),
        ("balance.knee", "s"),
        ("balance.ankle_pitch", "s"),
        ("balance.hip_roll", "s"),
        ("balance.ankle_roll", "s"),
        ("balance.swing_pitch", ""),
        ("balance.hip_pitch", ""),
        ("balance.pitch_time", "s"),
        ("compliance.gain", ""),
        ("compliance.hip_yaw", "N m/rad"),
        ("compliance.hip_roll", "N m/rad"),
        ("compliance.hip_pitch", "N m/rad"),
        ("compliance.knee", "N m/rad"),
        ("compliance.ankle_pitch", "N m/rad"),
        ("compliance.ankle_roll", "N m/rad"),
        ("compliance.yaw", ""),
    ];

    fn field_mut(&mut self, name: &str) -> Result<&mut f64, MotionError> {
        Ok(match name {
            "step_period" => &mut self.step_period,
            "dsp_ratio" => &mut self.dsp_ratio,
            "com_height" => &mut self.com_height,
            "foot_separation" => &mut self.foot_separation,
            "foot_height" => &mut self.foot_height,
            "swing_flat" => &mut self.swing_flat,
            "swing_peak" => &mut self.swing_peak,
            "swing_lift_off" => &mut self.swing_lift_off,
            "swing_land_lead" => &mut self.swing_land_lead,
            "swing_toe_up" => &mut self.swing_toe_up,
            "torso_pitch" => &mut self.torso_pitch,
            "zmp_x" => &mut self.zmp_x,
            "zmp_y" => &mut self.zmp_y,
            "shift_time" => &mut self.shift_time,
            "start_delay" => &mut self.start_delay,
            "zmp_lead" => &mut self.zmp_lead,
            "com_lead" => &mut self.com_lead,
            "max_step_forward" => &mut self.max_step_forward,
            "max_step_backward" => &mut self.max_step_backward,
            "max_step_side" => &mut self.max_step_side,
            "max_step_turn" => &mut self.max_step_turn,
            "arm_swing_gain" => &mut self.arm_swing_gain,
            "preview.horizon" => &mut self.preview.horizon,
            "preview.q_error" => &mut self.preview.q_error,
            "preview.r_jerk" => &mut self.preview.r_jerk,
            "balance.knee" => &mut self.balance.knee,
            "balance.ankle_pitch" => &mut self.balance.ankle_pitch,
            "balance.hip_roll" => &mut self.balance.hip_roll,
            "balance.ankle_roll" => &mut self.balance.ankle_roll,
            "balance.swing_pitch" => &mut self.balance.swing_pitch,
            "balance.hip_pitch" => &mut self.balance.hip_pitch,
            "balance.pitch_time" => &mut self.balance.pitch_time,
            "compliance.gain" => &mut self.compliance.gain,
            "compliance.hip_yaw" => &mut self.compliance.hip_yaw,
            "compliance.hip_roll" => &mut self.compliance.hip_roll,
            "compliance.hip_pitch" => &mut self.compliance.hip_pitch,
            "compliance.knee" => &mut self.compliance.knee,
            "compliance.ankle_pitch" => &mut self.compliance.ankle_pitch,
            "compliance.ankle_roll" => &mut self.compliance.ankle_roll,
            "compliance.yaw" => &mut self.compliance.yaw,
            _ => {
                return Err(MotionError::UnknownParam {
                    engine: "zmp",
                    key: name.into(),
                    known: ZmpParams::NAMES.map(|(n, _)| n).join(", "),
                });
            }
        })
    }

    /// The parameter `name` ([`ZmpParams::NAMES`]) [SI]; an [`MotionError::UnknownParam`] for another name.
    pub fn get_by_name(&self, name: &str) -> Result<f64, MotionError> {
        let mut p = self.clone();
        Ok(*p.field_mut(name)?)
    }

    /// Sets the parameter `name` ([`ZmpParams::NAMES`]) from an SI value and checks the whole set
    /// ([`ZmpParams::validate`]); on an error the parameters are left unchanged.
    pub fn set_by_name(&mut self, name: &str, value: f64) -> Result<(), MotionError> {
        let old = std::mem::replace(self.field_mut(name)?, value);
        if let Err(e) = self.validate() {
            *self.field_mut(name)? = old;
            return Err(e);
        }
        Ok(())
    }

    /// Checks every value's range (an [`MotionError::InvalidParam`] naming the key).
    pub fn validate(&self) -> Result<(), MotionError> {
        self.validate_in("parameters", None)
    }

    fn validate_in(&self, source_name: &str, text: Option<&str>) -> Result<(), MotionError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let finite = |v: f64| v.is_finite();
        let cp = &self.compliance;
        let checks: [(&str, f64, &'static str, bool, &str); 40] = [
            (
                "step_period",
                self.step_period,
                "s",
                positive(self.step_period),
                "must be > 0",
            ),
            (
                "dsp_ratio",
                self.dsp_ratio,
                "",
                (0.0..1.0).contains(&self.dsp_ratio),
                "must be in [0, 1)",
            ),
            (
                "com_height",
                self.com_height,
                "m",
                positive(self.com_height),
                "must be > 0",
            ),
            (
                "foot_separation",
                self.foot_separation,
                "m",
                positive(self.foot_separation),
                "must be > 0",
            ),
            (
                "foot_height",
                self.foot_height,
                "m",
                nonneg(self.foot_height),
                "must be >= 0",
            ),
            (
                "swing_flat",
                self.swing_flat,
                "",
                (0.0..0.5).contains(&self.swing_flat),
                "must be in [0, 0.5)",
            ),
            (
                "swing_peak",
                self.swing_peak,
                "",
                self.swing_peak > 0.0 && self.swing_peak < 1.0,
                "must be in (0, 1)",
            ),
            (
                "swing_lift_off",
                self.swing_lift_off,
                "",
                (0.0..=2.0).contains(&self.swing_lift_off),
                "must be in [0, 2]",
            ),
            (
                "swing_land_lead",
                self.swing_land_lead,
                "",
                self.swing_land_lead >= 0.0 && self.swing_land_lead < 1.0 - self.swing_peak,
                "must be in [0, 1 - swing_peak)",
            ),
            (
                "swing_toe_up",
                self.swing_toe_up,
                "rad",
                self.swing_toe_up.is_finite() && self.swing_toe_up.abs() <= 0.5,
                "must be in [-0.5, 0.5]",
            ),
            (
                "torso_pitch",
                self.torso_pitch,
                "rad",
                finite(self.torso_pitch),
                "must be finite",
            ),
            (
                "zmp_x",
                self.zmp_x,
                "m",
                finite(self.zmp_x),
                "must be finite",
            ),
            (
                "zmp_y",
                self.zmp_y,
                "m",
                finite(self.zmp_y),
                "must be finite",
            ),
            (
                "shift_time",
                self.shift_time,
                "s",
                positive(self.shift_time),
                "must be > 0",
            ),
            (
                "start_delay",
                self.start_delay,
                "s",
                nonneg(self.start_delay),
                "must be >= 0",
            ),
            (
                "zmp_lead",
                self.zmp_lead,
                "s",
                nonneg(self.zmp_lead),
                "must be >= 0",
            ),
            (
                "com_lead",
                self.com_lead,
                "s",
                nonneg(self.com_lead) && self.com_lead <= self.step_period,
                "must be in [0, step_period]",
            ),
            (
                "max_step_forward",
                self.max_step_forward,
                "m",
                nonneg(self.max_step_forward),
                "must be >= 0",
            ),
            (
                "max_step_backward",
                self.max_step_backward,
                "m",
                nonneg(self.max_step_backward),
                "must be >= 0",
            ),
            (
                "max_step_side",
                self.max_step_side,
                "m",
                nonneg(self.max_step_side),
                "must be >= 0",
            ),
            (
                "max_step_turn",
                self.max_step_turn,
                "rad",
                nonneg(self.max_step_turn),
                "must be >= 0",
            ),
            (
                "arm_swing_gain",
                self.arm_swing_gain,
                "rad/m",
                finite(self.arm_swing_gain),
                "must be finite",
            ),
            (
                "preview.horizon",
                self.preview.horizon,
                "s",
                self.preview.horizon.is_finite()
                    && self.preview.horizon > 0.0
                    && self.preview.horizon <= 10.0,
                "must be in (0, 10]",
            ),
            (
                "preview.q_error",
                self.preview.q_error,
                "",
                positive(self.preview.q_error),
                "must be > 0",
            ),
            (
                "preview.r_jerk",
                self.preview.r_jerk,
                "",
                positive(self.preview.r_jerk),
                "must be > 0",
            ),
            (
                "balance.knee",
                self.balance.knee,
                "s",
                finite(self.balance.knee),
                "must be finite",
            ),
            (
                "balance.ankle_pitch",
                self.balance.ankle_pitch,
                "s",
                finite(self.balance.ankle_pitch),
                "must be finite",
            ),
            (
                "balance.hip_roll",
                self.balance.hip_roll,
                "s",
                finite(self.balance.hip_roll),
                "must be finite",
            ),
            (
                "balance.ankle_roll",
                self.balance.ankle_roll,
                "s",
                finite(self.balance.ankle_roll),
                "must be finite",
            ),
            (
                "balance.swing_pitch",
                self.balance.swing_pitch,
                "",
                (0.0..=1.0).contains(&self.balance.swing_pitch),
                "must be in [0, 1]",
            ),
            (
                "balance.hip_pitch",
                self.balance.hip_pitch,
                "",
                (0.0..=5.0).contains(&self.balance.hip_pitch),
                "must be in [0, 5]",
            ),
            (
                "balance.pitch_time",
                self.balance.pitch_time,
                "s",
                self.balance.pitch_time.is_finite()
                    && (0.01..=100.0).contains(&self.balance.pitch_time),
                "must be in [0.01, 100]",
            ),
            (
                "compliance.gain",
                cp.gain,
                "",
                cp.gain.is_finite() && (0.0..=2.0).contains(&cp.gain),
                "must be in [0, 2]",
            ),
            (
                "compliance.hip_yaw",
                cp.hip_yaw,
                "N m/rad",
                positive(cp.hip_yaw),
                "must be > 0",
            ),
            (
                "compliance.hip_roll",
                cp.hip_roll,
                "N m/rad",
                positive(cp.hip_roll),
                "must be > 0",
            ),
            (
                "compliance.hip_pitch",
                cp.hip_pitch,
                "N m/rad",
                positive(cp.hip_pitch),
                "must be > 0",
            ),
            (
                "compliance.knee",
                cp.knee,
                "N m/rad",
                positive(cp.knee),
                "must be > 0",
            ),
            (
                "compliance.ankle_pitch",
                cp.ankle_pitch,
                "N m/rad",
                positive(cp.ankle_pitch),
                "must be > 0",
            ),
            (
                "compliance.ankle_roll",
                cp.ankle_roll,
                "N m/rad",
                positive(cp.ankle_roll),
                "must be > 0",
            ),
            (
                "compliance.yaw",
                cp.yaw,
                "",
                (0.0..=2.0).contains(&cp.yaw),
                "must be in [0, 2]",
            ),
        ];
        for (key, value, unit, ok, what) in checks {
            if !ok {
                return Err(MotionError::InvalidParam {
                    source_name: source_name.to_string(),
                    line: text.and_then(|t| toml_dotted_key_line(t, key)),
                    key: key.to_string(),
                    value,
                    unit,
                    what: what.to_string(),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_by_name_reaches_every_field_and_refuses_bad_values() {
        let base = ZmpParams::builtin();
        for (name, _) in ZmpParams::NAMES {
            let mut p = base.clone();
            let v = p.get_by_name(name).unwrap();
            p.set_by_name(name, v * 0.5 + 0.001).unwrap();
            assert_ne!(p, base, "{name} reaches no field");
            assert_eq!(p.get_by_name(name).unwrap(), v * 0.5 + 0.001);
            let before = p.clone();
            let e = p.set_by_name(name, f64::NAN).unwrap_err();
            assert!(matches!(e, MotionError::InvalidParam { .. }), "{name}: {e}");
            assert_eq!(p, before);
        }
        let mut p = base.clone();
        assert!(p.set_by_name("dsp_ratio", 1.0).is_err() && p == base);
        let e = p.set_by_name("horizon", 1.0).unwrap_err();
        assert!(e.to_string().contains("preview.horizon"), "{e}");
    }

    #[test]
    fn a_file_without_compliance_runs_without_it_and_table_keys_name_their_own_line() {
        let start = BUILTIN_ZMP_TOML.find("[compliance]").unwrap();
        let old = &BUILTIN_ZMP_TOML[..start];
        let p = ZmpParams::from_toml_str(old, "old.toml").unwrap();
        assert_eq!(p.compliance, ZmpCompliance::default());
        assert_eq!(p.compliance.gain, 0.0);
        assert!(ZmpParams::builtin().compliance.gain > 0.0);
        // `knee` is a key of [balance] and of [compliance]: the error points into the right table
        let t = BUILTIN_ZMP_TOML.replace("knee = 42.8", "knee = -1.0");
        assert_ne!(t, BUILTIN_ZMP_TOML);
        let e = ZmpParams::from_toml_str(&t, "z.toml").unwrap_err();
        let MotionError::InvalidParam { key, line, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!(key, "compliance.knee");
        let want = t
            .lines()
            .position(|l| l.starts_with("knee = -1.0"))
            .unwrap()
            + 1;
        assert_eq!(*line, Some(want), "{e}");
        assert!(
            want > toml_key_line(&t, "knee").unwrap(),
            "the balance knee comes first"
        );
    }

    #[test]
    fn builtin_parses() {
        let p = ZmpParams::builtin();
        assert!(p.step_period > 0.2 && p.com_height > 0.2);
    }

    #[test]
    fn bad_value_names_key_and_line() {
        let t = BUILTIN_ZMP_TOML.replace("dsp_ratio = 0.2", "dsp_ratio = 1.5");
        assert_ne!(t, BUILTIN_ZMP_TOML);
        let e = ZmpParams::from_toml_str(&t, "z.toml").unwrap_err();
        let MotionError::InvalidParam { key, line, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!(key, "dsp_ratio");
        assert_eq!(*line, toml_key_line(&t, "dsp_ratio"));
        let t = BUILTIN_ZMP_TOML.replace("dsp_ratio = 0.2", "dsp_ratio = \"x\"");
        let e = ZmpParams::from_toml_str(&t, "z.toml").unwrap_err();
        let MotionError::Syntax { line, .. } = &e else {
            panic!("{e}")
        };
        assert_eq!(Some(*line), toml_key_line(&t, "dsp_ratio"));
    }
}
