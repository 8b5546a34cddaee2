//! The walking module's parameter files: the Darwin-OP framework's config.ini and the OP3 param.yaml parse to
//! the same SI values the ROBOTIS code computes from them, and bad files give typed errors naming key and line.

use std::f64::consts::PI;
use std::path::PathBuf;

use hsl_motion::{
    CM730_GYRO_COUNTS_PER_RAD_S, DarwinExtensions, DarwinParams, MotionError, UnknownKeys,
};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read(name: &str) -> String {
    std::fs::read_to_string(data(name)).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn darwin_default_config_ini_is_the_frameworks_defaults() {
    let p = DarwinParams::load(
        data("darwin_default_config.ini"),
        &DarwinParams::darwin_op(),
        UnknownKeys::Reject,
    )
    .unwrap();
    assert_eq!(p, DarwinParams::darwin_op());
    // the conversions, written out: mm -> m, deg -> rad, ms -> s
    assert!(close(p.x_offset, -0.010) && close(p.z_offset, 0.020));
    assert!(close(p.hip_pitch_offset, 13.0 * PI / 180.0));
    assert!(close(p.period_time, 0.6) && close(p.dsp_ratio, 0.1));
    assert!(close(p.foot_height, 0.040) && close(p.swing_right_left, 0.020));
    assert!(close(p.pelvis_offset, 3.0 * PI / 180.0));
    // Walking.cpp: shoulder [deg] = X_MOVE_AMPLITUDE [mm] * gain
    assert!(close(p.arm_swing_gain, 1.5 * (PI / 180.0) / 1e-3));
    // Walking.cpp: ankle pitch value -= FB_GYRO [counts] * gain * 4 [MX-28 units, 2 pi / 4096 rad]
    let per_count = 0.9 * 4.0 * 2.0 * PI / 4096.0;
    assert!(close(
        p.balance_ankle_pitch_gain,
        per_count * CM730_GYRO_COUNTS_PER_RAD_S
    ));
    assert_eq!((p.p_gain, p.i_gain, p.d_gain), (32, 0, 0));
}

#[test]
fn op3_param_yaml_converts_as_the_op3_module_does() {
    let p = DarwinParams::load(
        data("op3_param.yaml"),
        &DarwinParams::darwin_op(),
        UnknownKeys::Reject,
    )
    .unwrap();
    assert!(close(p.x_offset, -0.02) && close(p.y_offset, 0.015) && close(p.z_offset, 0.035));
    assert!(close(p.hip_pitch_offset, 7.0 * PI / 180.0));
    assert!(close(p.period_time, 0.6) && close(p.dsp_ratio, 0.2));
    assert!(close(p.foot_height, 0.06) && close(p.swing_top_down, 0.006));
    assert!(close(p.pelvis_offset, 0.5 * PI / 180.0));
    // computeArmAngle: x_move [m] * gain * 1000 [deg]
    assert!(close(p.arm_swing_gain, 0.2 * 1000.0 * PI / 180.0));
    // sensoryFeedback: 0.05 * gyro [rad/s] * gain [rad]
    assert!(close(p.balance_hip_roll_gain, 0.05 * 0.35));
    assert!(close(p.balance_ankle_pitch_gain, 0.05 * 0.9));
}

#[test]
fn builtin_files_parse() {
    let p = DarwinParams::builtin();
    p.validate().unwrap();
    hsl_motion::ZmpParams::builtin().validate().unwrap();
    hsl_motion::WalkSettings::builtin();
}

fn ini_err(text: &str) -> MotionError {
    DarwinParams::from_config_ini(
        text,
        "c.ini",
        &DarwinParams::darwin_op(),
        UnknownKeys::Reject,
    )
    .unwrap_err()
}

fn yaml_err(text: &str) -> MotionError {
    DarwinParams::from_param_yaml(text, "p.yaml", UnknownKeys::Reject).unwrap_err()
}

#[test]
fn ini_errors_name_the_key_and_line() {
    let base = read("darwin_default_config.ini");
    // not a number
    let t = base.replace("dsp_ratio                = 0.1", "dsp_ratio = 0,1");
    match ini_err(&t) {
        MotionError::NotANumber {
            key, line, text, ..
        } => {
            assert_eq!(key, "dsp_ratio");
            assert_eq!(text, "0,1");
            assert_eq!(
                line,
                t.lines().position(|l| l.starts_with("dsp_ratio")).unwrap() + 1
            );
        }
        e => panic!("{e}"),
    }
    // out of range, in the file's unit
    let t = base.replace("period_time              = 600.0", "period_time = -600");
    match ini_err(&t) {
        MotionError::InvalidParam {
            key,
            line,
            value,
            unit,
            ..
        } => {
            assert_eq!(key, "period_time");
            assert_eq!((value, unit), (-600.0, "ms"));
            assert_eq!(
                line,
                t.lines()
                    .position(|l| l.starts_with("period_time"))
                    .map(|i| i + 1)
            );
        }
        e => panic!("{e}"),
    }
    // misspelt key: rejected by default, skipped on request
    let t = base.replace("foot_height", "foot_heigth");
    match ini_err(&t) {
        MotionError::UnknownKey {
            key, line, section, ..
        } => {
            assert_eq!(key, "foot_heigth");
            assert_eq!(section, "[Walking Config]");
            assert_eq!(
                line,
                t.lines()
                    .position(|l| l.starts_with("foot_heigth"))
                    .unwrap()
                    + 1
            );
        }
        e => panic!("{e}"),
    }
    let p =
        DarwinParams::from_config_ini(&t, "c.ini", &DarwinParams::darwin_op(), UnknownKeys::Ignore)
            .unwrap();
    assert_eq!(p.foot_height, DarwinParams::darwin_op().foot_height);
    // duplicate key, register out of range, no section, malformed line
    let t = base.replace(
        "yaw_offset               = 0.0     ; deg",
        "yaw_offset = 0\nYAW_OFFSET = 1",
    );
    assert!(
        matches!(ini_err(&t), MotionError::DuplicateKey { first_line, line, .. } if line == first_line + 1)
    );
    let t = base.replace("p_gain                   = 32", "p_gain = 300");
    assert!(matches!(ini_err(&t), MotionError::NotANumber { key, .. } if key == "p_gain"));
    let t = base.replace("[Walking Config]", "[Walking]");
    assert!(matches!(ini_err(&t), MotionError::MissingSection { .. }));
    let t = base.replace(
        "swing_top_down           = 5.0     ; mm",
        "swing_top_down 5.0",
    );
    assert!(
        matches!(ini_err(&t), MotionError::Syntax { line, .. } if line == t.lines().position(|l| l.starts_with("swing_top_down")).unwrap() + 1)
    );
}

#[test]
fn hsl_walking_section_sets_the_extensions_and_a_file_without_it_runs_the_robotis_gait() {
    let base = read("darwin_default_config.ini");
    // the built-in gait has them off, hsl_extensions.ini on top of it on; a team's file read on top of that
    // (base) has them off again
    assert_eq!(DarwinParams::builtin().hsl, DarwinExtensions::default());
    let mrl = DarwinParams::builtin_with_extensions();
    assert!(mrl.hsl.swing_lift_off > 0.0 && mrl.hsl.compliance.gain > 0.0);
    assert_eq!(
        (mrl.foot_height, mrl.period_time),
        (
            DarwinParams::builtin().foot_height,
            DarwinParams::builtin().period_time
        ),
        "hsl_extensions.ini keeps the built-in walking values"
    );
    let team = DarwinParams::from_config_ini(&base, "c.ini", &mrl, UnknownKeys::Reject).unwrap();
    assert_eq!(team.hsl, DarwinExtensions::default());
    assert_eq!(team.hsl.compliance.gain, 0.0);
    assert_eq!(team.hsl.swing_lift_off, 0.0);
    // values, case-insensitive keys, the section in either order with [Walking Config]
    let t = format!(
        "[HSL walking]\nSwing_Lift_Off = 1.5 ; x\ncompliance_gain = 0.4\ncompliance_knee = 40\n\n{base}"
    );
    let p =
        DarwinParams::from_config_ini(&t, "c.ini", &DarwinParams::darwin_op(), UnknownKeys::Ignore)
            .unwrap();
    assert_eq!(p.hsl.swing_lift_off, 1.5);
    assert_eq!(p.hsl.compliance.gain, 0.4);
    assert_eq!(p.hsl.compliance.knee, 40.0);
    assert_eq!(
        p.hsl.compliance.hip_roll, 42.8,
        "unlisted stiffness keeps its default"
    );
    assert_eq!(p.foot_height, 0.04, "[Walking Config] read as before");
    let line = |t: &str, key: &str| t.lines().position(|l| l.starts_with(key)).unwrap() + 1;
    // an unknown key is an error even with UnknownKeys::Ignore (the section is hsl's own)
    let t = format!("{base}\n[hsl Walking]\nswing_liftoff = 1\n");
    match DarwinParams::from_config_ini(
        &t,
        "c.ini",
        &DarwinParams::darwin_op(),
        UnknownKeys::Ignore,
    )
    .unwrap_err()
    {
        MotionError::UnknownKey {
            key,
            line: l,
            section,
            known,
            ..
        } => {
            assert_eq!(key, "swing_liftoff");
            assert_eq!(l, line(&t, "swing_liftoff"));
            assert_eq!(section, "[hsl Walking]");
            assert!(known.contains("swing_lift_off") && known.contains("compliance_ankle_roll"));
        }
        e => panic!("{e}"),
    }
    // out of range, with its line; not a number; duplicate
    for (kv, key) in [
        ("swing_lift_off = 2.5", "swing_lift_off"),
        ("swing_lift_off = -0.1", "swing_lift_off"),
        ("compliance_gain = 2", "compliance_gain"),
        ("compliance_hip_roll = 0", "compliance_hip_roll"),
    ] {
        let t = format!("{base}\n[hsl Walking]\n{kv}\n");
        match ini_err(&t) {
            MotionError::InvalidParam {
                key: k, line: l, ..
            } => {
                assert_eq!(k, key, "{kv}");
                assert_eq!(l, Some(line(&t, key)), "{kv}");
            }
            e => panic!("{kv}: {e}"),
        }
    }
    let t = format!("{base}\n[hsl Walking]\ncompliance_gain = half\n");
    assert!(matches!(ini_err(&t), MotionError::NotANumber { key, .. } if key == "compliance_gain"));
    let t = format!("{base}\n[hsl Walking]\nswing_lift_off = 1\nSWING_LIFT_OFF = 2\n");
    assert!(
        matches!(ini_err(&t), MotionError::DuplicateKey { first_line, line, .. } if line == first_line + 1)
    );
    // a bad value set in code is caught by validate
    let mut p = DarwinParams::darwin_op();
    p.hsl.swing_lift_off = f64::NAN;
    assert!(
        matches!(p.validate(), Err(MotionError::InvalidParam { key, .. }) if key == "swing_lift_off")
    );
}

#[test]
fn ini_is_read_like_minini() {
    // case-insensitive section and keys, ':' separators, trailing ';' (as some team files have), partial
    // sections keep the base's values
    let t = "[walking config]\nX_OFFSET: -12.5;\nperiod_time = 650 # ms\n";
    let p =
        DarwinParams::from_config_ini(t, "c.ini", &DarwinParams::darwin_op(), UnknownKeys::Reject)
            .unwrap();
    assert!(close(p.x_offset, -0.0125) && close(p.period_time, 0.65));
    assert_eq!(p.foot_height, DarwinParams::darwin_op().foot_height);
}

#[test]
fn yaml_errors_name_the_key_and_line() {
    let base = read("op3_param.yaml");
    let line_of = |t: &str, k: &str| t.lines().position(|l| l.starts_with(k)).unwrap() + 1;
    let t = base.replace("foot_height: 0.06", "foot_height: high");
    assert!(
        matches!(yaml_err(&t), MotionError::NotANumber { key, line, .. } if key == "foot_height" && line == line_of(&t, "foot_height"))
    );
    let t = base.replace("dsp_ratio: 0.2\n", "");
    assert!(matches!(yaml_err(&t), MotionError::MissingKey { key, .. } if key == "dsp_ratio"));
    let t = base.replace("dsp_ratio: 0.2", "dsp_ratio: 1.0");
    assert!(
        matches!(yaml_err(&t), MotionError::InvalidParam { key, line: Some(l), .. } if key == "dsp_ratio" && l == line_of(&t, "dsp_ratio"))
    );
    let t = base.replace("swing_top_down: 0.006", "swing_top_down:\n  value: 0.006");
    assert!(
        matches!(yaml_err(&t), MotionError::Syntax { line, .. } if line == line_of(&t, "swing_top_down"))
    );
    let t = format!("{base}\nbalance_enable: 1\n");
    assert!(matches!(yaml_err(&t), MotionError::UnknownKey { key, .. } if key == "balance_enable"));
    let t = base.replace("x_offset: -0.02", "x_offset: -0.02\nx_offset: 0.0");
    assert!(matches!(yaml_err(&t), MotionError::DuplicateKey { .. }));
    // the file type is checked by extension
    let e = DarwinParams::load(
        data("formats_dummy.txt"),
        &DarwinParams::darwin_op(),
        UnknownKeys::Reject,
    )
    .unwrap_err();
    assert!(matches!(e, MotionError::Io { .. }), "{e}");
}

#[test]
fn messages_read_well() {
    let base = read("op3_param.yaml");
    let t = base.replace("foot_height: 0.06", "foot_height: high");
    let m = yaml_err(&t).to_string();
    assert!(
        m.starts_with("p.yaml:") && m.contains("foot_height") && m.contains("`high`"),
        "{m}"
    );
}
