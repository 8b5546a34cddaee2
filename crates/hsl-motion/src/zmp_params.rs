//! The parameters of the ZMP preview-control walk (`assets/robots/mrl_hsl/walking/zmp.toml`), SI units.

use std::path::Path;

use serde::Deserialize;

use crate::error::MotionError;
use crate::settings::{toml_error, toml_key_line};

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
    pub const NAMES: [(&'static str, &'static str); 23] = [
        ("step_period", "s"),
        ("dsp_ratio", ""),
        ("com_height", "m"),
        ("foot_separation", "m"),
        ("foot_height", "m"),
        ("swing_flat", ""),
        ("torso_pitch", "rad"),
        ("zmp_x", "m"),
        ("zmp_y", "m"),
        ("shift_time", "s"),
        ("start_delay", "s"),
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
    ];

    fn field_mut(&mut self, name: &str) -> Result<&mut f64, MotionError> {
        Ok(match name {
            "step_period" => &mut self.step_period,
            "dsp_ratio" => &mut self.dsp_ratio,
            "com_height" => &mut self.com_height,
            "foot_separation" => &mut self.foot_separation,
            "foot_height" => &mut self.foot_height,
            "swing_flat" => &mut self.swing_flat,
            "torso_pitch" => &mut self.torso_pitch,
            "zmp_x" => &mut self.zmp_x,
            "zmp_y" => &mut self.zmp_y,
            "shift_time" => &mut self.shift_time,
            "start_delay" => &mut self.start_delay,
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
        let checks: [(&str, f64, &'static str, bool, &str); 23] = [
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
                "horizon",
                self.preview.horizon,
                "s",
                self.preview.horizon.is_finite()
                    && self.preview.horizon > 0.0
                    && self.preview.horizon <= 10.0,
                "must be in (0, 10]",
            ),
            (
                "q_error",
                self.preview.q_error,
                "",
                positive(self.preview.q_error),
                "must be > 0",
            ),
            (
                "r_jerk",
                self.preview.r_jerk,
                "",
                positive(self.preview.r_jerk),
                "must be > 0",
            ),
            (
                "knee",
                self.balance.knee,
                "s",
                finite(self.balance.knee),
                "must be finite",
            ),
            (
                "ankle_pitch",
                self.balance.ankle_pitch,
                "s",
                finite(self.balance.ankle_pitch),
                "must be finite",
            ),
            (
                "hip_roll",
                self.balance.hip_roll,
                "s",
                finite(self.balance.hip_roll),
                "must be finite",
            ),
            (
                "ankle_roll",
                self.balance.ankle_roll,
                "s",
                finite(self.balance.ankle_roll),
                "must be finite",
            ),
        ];
        for (key, value, unit, ok, what) in checks {
            if !ok {
                return Err(MotionError::InvalidParam {
                    source_name: source_name.to_string(),
                    line: text.and_then(|t| toml_key_line(t, key)),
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
