//! `hsl_sim::walk` and `hsl-sim walk`: the Darwin-style engine walks the simulated robot straight without
//! falling or sliding, bad flags and command files are clear errors, and a seed gives one summary.

use std::path::PathBuf;
use std::process::Command;

use hsl_motion::{Gait, WalkCommand, ZmpParams};
use hsl_sim::walk::{CommandSchedule, WalkDriver, WalkOptions, WalkSummary};
use hsl_sim::{Model, SceneOptions, Sim, SimOptions};

const BIN: &str = env!("CARGO_BIN_EXE_hsl-sim");

fn walk(seed: u64, options: &WalkOptions, command: WalkCommand, seconds: f64) -> WalkSummary {
    let mut sim = Sim::builtin(seed).unwrap();
    let mut w = WalkDriver::new(&mut sim, options, CommandSchedule::constant(command)).unwrap();
    w.run_for(&mut sim, seconds).unwrap();
    w.summary(&sim)
}

/// The walk's default options with the ZMP gait.
fn zmp_options() -> WalkOptions {
    WalkOptions {
        gait: Gait::Zmp,
        ..WalkOptions::default()
    }
}

#[test]
fn darwin_walks_straight_at_0_3_m_s_without_falling_or_sliding() {
    let s = walk(
        1,
        &WalkOptions::default(),
        WalkCommand::walk(0.3, 0.0, 0.0),
        5.0,
    );
    println!("{s}");
    assert_eq!(s.gait, Gait::Darwin);
    assert_eq!(s.fell_at, None, "{s}");
    // The plan covers 1.37 m (5 s at 0.3 m/s less the acceleration ramp); the chest went 1.53 m (seed 1, P 32,
    // the gyro's zero-rate counts measured standing; 1.68 m when its offset was read as a forward pitch rate
    // and leaned the robot). A gait that shuffles or slides in place covers far less, one that runs away far
    // more.
    assert!(
        (1.3..=2.0).contains(&s.displacement[0]),
        "forward {} m\n{s}",
        s.displacement[0]
    );
    assert!(s.lateral_drift.abs() < 0.1, "{s}");
    assert!(s.heading_error.abs() < 5f64.to_radians(), "{s}");
    assert!(s.footsteps >= 12, "{s}");
    assert!(s.stances >= 10, "{s}");
    assert!(s.median_slip.unwrap() < 0.008, "{s}");
    assert!(s.median_lift_ratio.unwrap() > 0.4, "{s}");
}

#[test]
fn a_stance_foot_that_spins_turning_in_place_is_measured() {
    // Turning in place at 0.5 rad/s for 4 s, seed 0: at the walk's P = 32 the loaded stance foot holds its
    // yaw (measured 0.00 deg median, either gait); with servos four times as stiff (P = 128) the Darwin
    // gait's stance foot spins 3.8 deg per stance (and slides 8.6 mm), as a stiff leg passes the swing's
    // reaction to the floor. A yaw-slip measure that missed the turn (or always read zero) fails here.
    let turn = WalkCommand::walk(0.0, 0.0, 0.5);
    let soft = walk(0, &WalkOptions::default(), turn, 4.0);
    let stiff_options = WalkOptions {
        leg_p_gain: 128,
        ..WalkOptions::default()
    };
    let stiff = walk(0, &stiff_options, turn, 4.0);
    println!("{soft}\n{stiff}");
    assert!(soft.stances >= 10 && stiff.stances >= 10, "{soft}\n{stiff}");
    let (a, b) = (
        soft.median_yaw_slip.unwrap(),
        stiff.median_yaw_slip.unwrap(),
    );
    assert!(a < 0.2f64.to_radians(), "P 32: {} deg", a.to_degrees());
    assert!(
        (2f64.to_radians()..6f64.to_radians()).contains(&b),
        "P 128: {} deg",
        b.to_degrees()
    );
}

#[test]
fn darwin_walks_10_m_straight_at_0_4_m_s_and_1_m_backwards_on_seed_0() {
    // Seed 0's gyro reads -4.7, -1.9, -2.0 counts at zero rate. Read against the nominal 512, that offset made
    // the balance terms lean the robot: 0.333 m/s, 1.00 m drift and 16.1° of heading over these 10 m, and a
    // fall at 3.1 s walking backwards. With the zero-rate counts measured standing (as the Darwin-OP framework
    // does) it walks 0.398 m/s, drift 0.11 m, heading 2.8°, and 1.09 m backwards in 8 s. The bands are the
    // issue's targets.
    let s = walk(
        0,
        &WalkOptions::default(),
        WalkCommand::walk(0.4, 0.0, 0.0),
        25.0,
    );
    println!("{s}");
    assert_eq!(s.fell_at, None, "{s}");
    assert!(s.displacement[0] >= 9.5, "{s}");
    assert!(s.mean_speed >= 0.35, "{s}");
    assert!(s.lateral_drift.abs() <= 0.2, "{s}");
    assert!(s.heading_error.abs() <= 10f64.to_radians(), "{s}");
    let s = walk(
        0,
        &WalkOptions::default(),
        WalkCommand::walk(-0.2, 0.0, 0.0),
        8.0,
    );
    println!("{s}");
    assert_eq!(s.fell_at, None, "{s}");
    assert!(s.displacement[0] <= -1.0, "{s}");
    assert!(s.heading_error.abs() <= 10f64.to_radians(), "{s}");
}

/// A walk of `gait` (seed 1, default options) on the KidSize turf field (goals on, a ball 2 m to the side) or on the flat floor.
fn walk_on(turf: bool, gait: Gait, command: WalkCommand, seconds: f64) -> WalkSummary {
    let scene = if turf {
        SceneOptions::field(true, Some([0.0, 2.0]))
    } else {
        SceneOptions::default()
    };
    let model = Model::builtin(SimOptions {
        scene,
        ..SimOptions::default()
    })
    .unwrap();
    let mut sim = Sim::new(model, 1).unwrap();
    let options = WalkOptions {
        gait,
        ..WalkOptions::default()
    };
    let mut w = WalkDriver::new(&mut sim, &options, CommandSchedule::constant(command)).unwrap();
    w.run_for(&mut sim, seconds).unwrap();
    w.summary(&sim)
}

#[test]
fn both_gaits_walk_on_the_turf_field() {
    for gait in [Gait::Darwin, Gait::Zmp] {
        let c = WalkCommand::walk(0.3, 0.0, 0.0);
        let turf = walk_on(true, gait, c, 4.0);
        let floor = walk_on(false, gait, c, 4.0);
        println!("turf\n{turf}floor\n{floor}");
        assert_eq!(floor.fell_at, None, "{floor}");
        assert_eq!(turf.fell_at, None, "{turf}");
        let (lo, hi) = match gait {
            Gait::Darwin => BAND_DARWIN,
            _ => BAND_ZMP,
        };
        assert!(
            (lo..=hi).contains(&turf.displacement[0]),
            "{gait:?}: forward {} m on turf\n{turf}",
            turf.displacement[0]
        );
        assert!(turf.lateral_drift.abs() < 0.15, "{turf}");
        assert!(turf.heading_error.abs() < 10f64.to_radians(), "{turf}");
    }
}

/// Forward distance bands of the 4 s turf walks at 0.3 m/s, seed 1 [m]. Measured: Darwin 1.165 m on the turf
/// (1.193 m on the floor), ZMP 0.904 m (0.910 m), the plans 1.063 m and 0.798 m. A gait that slips on the turf or
/// shuffles in place covers far less, one that runs away far more.
const BAND_DARWIN: (f64, f64) = (1.0, 1.35);
const BAND_ZMP: (f64, f64) = (0.75, 1.05);

#[test]
fn zmp_walks_straight_at_0_3_m_s_and_its_cop_metric_counts_single_support() {
    let options = zmp_options();
    let s = walk(1, &options, WalkCommand::walk(0.3, 0.0, 0.0), 5.0);
    println!("{s}");
    assert_eq!(s.gait, Gait::Zmp);
    assert_eq!(s.fell_at, None, "{s}");
    // Plan 1.08 m; measured 1.15-1.28 m over seeds 0-2.
    assert!((0.9..=1.6).contains(&s.displacement[0]), "{s}");
    // The plan's single support is 0.8 of each 0.4 s step (zmp.toml: dsp_ratio 0.2): 0.32 s per footstep,
    // give or take the step in progress at the end.
    let per_step = 0.8 * 0.4;
    assert!(
        (s.single_support_seconds - per_step * s.footsteps as f64).abs() <= per_step + 1e-9,
        "{} s of single support for {} footsteps\n{s}",
        s.single_support_seconds,
        s.footsteps
    );
    // Measured 94.7 % on seed 1 in these 5 s (85.1 % before the gyro calibration fix, 80 % before the swing
    // left the floor at speed and the chest led the cart): for the first ~20 ms of a single support the robot can still stand on the foot the plan lifts. A metric that never counted (0) or counted everything inside would
    // fail here.
    let cop = s.cop_in_stance_sole.unwrap();
    assert!((0.5..1.0).contains(&cop), "{s}");
}

#[test]
fn a_seed_gives_one_summary() {
    let options = WalkOptions {
        settle: 1.0,
        ..WalkOptions::default()
    };
    let c = WalkCommand::walk(0.2, 0.05, 0.1);
    let a = walk(7, &options, c, 1.0);
    assert_eq!(a, walk(7, &options, c, 1.0));
    // The sensor noise reaches the robot through the gyro feedback: another seed walks differently.
    assert_ne!(a, walk(8, &options, c, 1.0));
}

fn tmp(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("hsl-sim-walk");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn fails(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).arg("walk").args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} succeeded");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn bad_flags_are_usage_errors_naming_the_flag() {
    for (args, needle) in [
        (&["--vx", "3"][..], "--vx"),
        (&["--vx", "-2.5"], "--vx"),
        (&["--vy", "nan"], "--vy"),
        (&["--yaw-rate", "11"], "--yaw-rate"),
        (&["--gait", "trot"], "--gait"),
        (&["--p-gain", "0"], "--p-gain"),
        (&["--p-gain", "255"], "--p-gain"),
        (&["--seconds", "-1"], "--seconds"),
        (&["--settle", "0"], "--settle"),
        (&["--commands", "c.txt", "--vx", "0.1"], "--vx"),
        (&["--record-rate", "0"], "--record-rate"),
        (&["--goals"], "--field"),
        (&["--field", "--ball", "1"], "--ball"),
        (&["--field", "--ball", "x,0"], "--ball"),
        (&["--ball-size", "5"], "--ball"),
        (
            &["--field", "--ball", "0,0", "--ball-size", "6"],
            "--ball-size",
        ),
    ] {
        let (code, err) = fails(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn a_ball_off_the_field_is_an_error_naming_the_flag() {
    let (code, err) = fails(&["--field", "--ball", "9,0", "--seconds", "0.1"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("--ball 9,0") && err.contains("ball x"),
        "{err}"
    );
}

#[test]
fn bad_command_files_and_params_name_the_file_and_line() {
    let missing = tmp("missing.txt");
    let (code, err) = fails(&["--commands", missing.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains(missing.to_str().unwrap()), "{err}");
    let bad = tmp("bad.txt");
    std::fs::write(&bad, "# t vx vy yaw_rate\n0 0.2 0 0\n1 0.2 0\n").unwrap();
    let (code, err) = fails(&["--commands", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("{}:3: ", bad.display())),
        "the file and line 3: {err}"
    );
    let backwards = tmp("backwards.txt");
    std::fs::write(&backwards, "2 0.2 0 0\n1 stop\n").unwrap();
    let (_, err) = fails(&["--commands", backwards.to_str().unwrap()]);
    assert!(err.contains(":2: ") && err.contains("after"), "{err}");
    let params = tmp("walking.ini");
    std::fs::write(&params, "[Walking Config]\nperiod_time = fast\n").unwrap();
    let (code, err) = fails(&["--params", params.to_str().unwrap(), "--seconds", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("walking.ini"), "{err}");
}

#[test]
fn the_binary_walks_a_command_file() {
    let cmds = tmp("cmds.txt");
    std::fs::write(&cmds, "0 0.2 0 0\n0.6 stop\n").unwrap();
    let out = Command::new(BIN)
        .args(["walk", "--settle", "1", "--seconds", "1.2", "--commands"])
        .arg(&cmds)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in [
        "gait               darwin (leg servos P = ",
        "mean speed ",
        "fell               no",
        "stance slip ",
        "touchdown delay ",
        "near stall ",
    ] {
        assert!(stdout.contains(line), "no `{line}` in\n{stdout}");
    }
}

#[test]
fn a_recording_gets_the_plan_every_control_tick() {
    let path = tmp("plan.mcap");
    let _ = std::fs::remove_file(&path);
    let mut sim = Sim::builtin(0).unwrap();
    let options = WalkOptions {
        settle: 0.5,
        ..WalkOptions::default()
    };
    let schedule = CommandSchedule::constant(WalkCommand::walk(0.2, 0.0, 0.0));
    let mut w = WalkDriver::new(&mut sim, &options, schedule).unwrap();
    sim.attach_recorder(hsl_sim::Recorder::create(&path).unwrap(), 10)
        .unwrap();
    w.run_for(&mut sim, 0.5).unwrap();
    sim.detach_recorder().unwrap().finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let plans: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == hsl_sim::walk::PLAN_TOPIC)
        .collect();
    // 1 s at one tick per 8 ms.
    assert_eq!(plans.len(), 125);
    let schema = plans[0].channel.schema.as_ref().unwrap();
    assert_eq!(schema.name, "sensor_msgs/msg/JointState");
    let last = &plans[124].data;
    // The names are in the CDR payload as strings.
    for name in ["cmd_vx", "zmp_ref_y", "chest_yaw"] {
        assert!(
            last.windows(name.len()).any(|w| w == name.as_bytes()),
            "{name}"
        );
    }
}

/// The determinism: the same walk with the same seed records the same file, byte for byte (sensor noise,
/// gyro calibration and the command schedule included); another seed, another file.
#[test]
fn a_seed_gives_one_recording_byte_for_byte() {
    let run = |seed: &str, name: &str| {
        let path = tmp(name);
        let _ = std::fs::remove_file(&path);
        let out = Command::new(BIN)
            .args([
                "walk",
                "--vx",
                "0.3",
                "--vy",
                "0.05",
                "--seconds",
                "0.5",
                "--settle",
                "1",
            ])
            .args(["--seed", seed, "--record", path.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        bytes
    };
    let a = run("3", "det-a.mcap");
    let b = run("3", "det-b.mcap");
    let c = run("4", "det-c.mcap");
    assert!(a.len() > 100_000, "{} bytes", a.len());
    assert!(a == b, "same seed, different bytes");
    assert!(a != c, "another seed, the same bytes");
}

/// The built-in robot on `seed` and a driver of `walker` under `command` (default options).
fn driver(seed: u64, walker: hsl_motion::Walker, command: WalkCommand) -> (Sim, WalkDriver) {
    let mut sim = Sim::builtin(seed).unwrap();
    let schedule = CommandSchedule::constant(command);
    let w = WalkDriver::with_walker(&mut sim, walker, &WalkOptions::default(), schedule).unwrap();
    (sim, w)
}

/// The built-in robot (seed 1) and a driver of `walker`, commanded 0.3 m/s forward (default options).
fn driver_at_0_3(walker: hsl_motion::Walker) -> (Sim, WalkDriver) {
    driver(1, walker, WalkCommand::walk(0.3, 0.0, 0.0))
}

/// The ZMP walk with `params` on the built-in body and settings.
fn zmp_walker(params: ZmpParams) -> hsl_motion::Walker {
    use hsl_motion::{BodyModel, WalkSettings, Walker, ZmpWalk};
    Walker::Zmp(Box::new(
        ZmpWalk::new(
            std::sync::Arc::new(BodyModel::builtin().unwrap()),
            params,
            WalkSettings::builtin(),
        )
        .unwrap(),
    ))
}

/// The built-in robot (seed 1) and a driver of the ZMP walk with `params`, commanded 0.3 m/s forward.
fn zmp_walk_at_0_3(params: ZmpParams) -> (Sim, WalkDriver) {
    driver_at_0_3(zmp_walker(params))
}

/// Mean |encoder - planned angle| of the stance leg's hip roll, knee and ankle roll over the single supports
/// of a ZMP walk at 0.3 m/s (seed 1, 5 s), the plan being the inverse kinematics (`goals - joint_offsets`).
fn zmp_stance_tracking(compliance_gain: f64) -> ([f64; 3], WalkSummary) {
    use hsl_motion::{BodyModel, Support};
    let mut params = ZmpParams::builtin();
    params.compliance.gain = compliance_gain;
    let (mut sim, mut w) = zmp_walk_at_0_3(params);
    let idx = |name: &str| sim.model().joint_index(name).unwrap();
    // chain order hip roll, knee, ankle roll; engine index = ID - 1
    let joints = [
        ["r_hip_roll", "r_knee", "r_ankle_roll"].map(idx),
        ["l_hip_roll", "l_knee", "l_ankle_roll"].map(idx),
    ];
    let ids = [[8, 12, 16], [9, 13, 17]];
    let body = BodyModel::builtin().unwrap();
    assert_eq!(
        [
            ids[0].map(|i| body.joint_name(i)),
            ids[1].map(|i| body.joint_name(i))
        ],
        [
            ["r_hip_roll", "r_knee", "r_ankle_roll"],
            ["l_hip_roll", "l_knee", "l_ankle_roll"]
        ]
    );
    let (mut sum, mut n) = ([0.0; 3], 0usize);
    let total = w.total_steps(&sim, 5.0);
    for _ in 0..total {
        w.step(&mut sim).unwrap();
        let out = w.output().clone();
        let s = match out.support {
            Support::Right => 0,
            Support::Left => 1,
            Support::Double => continue,
        };
        let q = sim.joint_positions();
        for k in 0..3 {
            let plan = out.goals[ids[s][k]] - out.joint_offsets[ids[s][k]];
            sum[k] += (q[joints[s][k]] - plan).abs();
        }
        n += 1;
    }
    (sum.map(|v| v / n as f64), w.summary(&sim))
}

#[test]
fn compliance_compensation_puts_the_stance_leg_where_the_zmp_plan_has_it() {
    let (off, s_off) = zmp_stance_tracking(0.0);
    let (on, s_on) = zmp_stance_tracking(ZmpParams::builtin().compliance.gain);
    println!("off {off:?}\n{s_off}\non {on:?}\n{s_on}");
    // Measured (rad, hip roll / knee / ankle roll): off 0.061 / 0.078 / 0.043, on (gain 0.6) 0.033 / 0.036 /
    // 0.028 (before `zmp_x` 0.005 and `balance.hip_pitch`: off 0.059 / 0.088 / 0.042, on 0.031 / 0.038 / 0.027;
    // before the gyro calibration fix and the gait retuned on it: off 0.052 / 0.101 / 0.041, on 0.037 /
    // 0.048 / 0.032; with the swing foot rising from rest and level, the chest on the cart: off 0.052 / 0.075 /
    // 0.036, on 0.031 / 0.032 / 0.025): the servos sag under the body's weight by tau / stiffness, and 60 % of it is
    // put back. A sign
    // error would double the sag; a compensation that did nothing would leave it.
    assert!(
        on[0] < 0.75 * off[0],
        "hip roll {} rad against {}",
        on[0],
        off[0]
    );
    assert!(
        on[1] < 0.6 * off[1],
        "knee {} rad against {}",
        on[1],
        off[1]
    );
    assert!(
        on[2] < 0.85 * off[2],
        "ankle roll {} rad against {}",
        on[2],
        off[2]
    );
    // With the leg where the plan has it, the weight is on the stance foot sooner: COP in the stance sole
    // 80.7 % of the single support off, 97.9 % on (74.1 and 94.7 % before `zmp_x` 0.005 and
    // `balance.hip_pitch`; 64.2 and 85.1 % before the gyro calibration fix; 65.5 and
    // 80.2 % with the former swing and chest timing).
    let (c_off, c_on) = (
        s_off.cop_in_stance_sole.unwrap(),
        s_on.cop_in_stance_sole.unwrap(),
    );
    assert!(
        c_on > c_off + 0.07,
        "COP in the sole {c_on} on, {c_off} off"
    );
    assert_eq!(s_on.fell_at, None, "{s_on}");
}

#[test]
fn zmp_walks_1_m_backwards_without_falling() {
    let options = zmp_options();
    let s = walk(0, &options, WalkCommand::walk(-0.2, 0.0, 0.0), 14.0);
    println!("{s}");
    assert_eq!(s.fell_at, None, "{s}");
    // Plan 1.63 m back (max_step_backward 0.05 m; at 0.08 it fell after 4.5 s; 1.59 m before the first step
    // followed the command in effect). Measured 1.87 m on seed 0 (1.82 m before that; 1.70 m before the swing
    // and timing terms, seeds 1-5 1.69-1.71 m; 1.64 m before the gyro calibration fix, 1.25 m when the swing
    // foot rose from rest and landed 64 ms early).
    assert!((-2.0..=-0.8).contains(&s.displacement[0]), "{s}");
    assert!(s.heading_error.abs() < 6f64.to_radians(), "{s}");
}

/// The ZMP walk with the swing and timing terms of `zmp.toml` at their values, or all off (the swing foot rising
/// from rest, `swing_lift_off = 0`, and level, `swing_toe_up = 0`; the chest on the cart, `com_lead = 0`;
/// `zmp_lead = 0`), 5 s at 0.3 m/s.
fn zmp_walk_with_timing(on: bool) -> WalkSummary {
    let mut params = ZmpParams::builtin();
    if !on {
        params.swing_lift_off = 0.0;
        params.swing_toe_up = 0.0;
        params.com_lead = 0.0;
        params.zmp_lead = 0.0;
    }
    let (mut sim, mut w) = zmp_walk_at_0_3(params);
    w.run_for(&mut sim, 5.0).unwrap();
    w.summary(&sim)
}

/// Asserts that the walk `on` lifts the swing foot at least `lift.0` of the plan (median) and `lift.1` more than
/// `off`, and keeps the COP in the stance sole at least `cop.0` of the single support and `cop.1` more than `off`.
fn assert_lift_and_cop_gain(
    on: &WalkSummary,
    off: &WalkSummary,
    lift: (f64, f64),
    cop: (f64, f64),
) {
    let (lift_on, lift_off) = (
        on.median_lift_ratio.unwrap(),
        off.median_lift_ratio.unwrap(),
    );
    assert!(
        lift_on >= lift.0 && lift_on > lift_off + lift.1,
        "lift {lift_on} on, {lift_off} off"
    );
    let (cop_on, cop_off) = (
        on.cop_in_stance_sole.unwrap(),
        off.cop_in_stance_sole.unwrap(),
    );
    assert!(
        cop_on >= cop.0 && cop_on > cop_off + cop.1,
        "COP in the sole {cop_on} on, {cop_off} off"
    );
}

#[test]
fn zmp_swing_foot_leaving_at_speed_and_the_chest_leading_lift_higher_and_unload_sooner() {
    let (on, off) = (zmp_walk_with_timing(true), zmp_walk_with_timing(false));
    println!("on\n{on}off\n{off}");
    assert_eq!(on.fell_at, None, "{on}");
    // Measured on seed 1 (median lift of the 50 mm; COP in the stance sole; touchdowns within 20 ms): on 91 %,
    // 97.9 %, 10 of 10; off 61 %, 88.9 %, 8 of 10, median 19 ms late (7 before a touchdown exactly 20 ms late
    // counted as on time; with `zmp_x` 0.005 and `balance.hip_pitch` 0.5; before them
    // on 91 %, 94.7 %, 10 of 10; off 64 %, 85.9 %, 2 of 10; before the gyro calibration fix: on 84 %, 85.1 %, 10 of 10;
    // off 60 %, 78.5 %, 2 of 10; then seeds 0 and 2: on 92 and 89 %, 95.7 and 91.5 %, 10 of 10;
    // off 66 and 63 %, 87.4 and 84.3 %, 9 and 6 of 10). The servos cannot follow a lift that starts at rest
    // (the knee would need 9 rad/s), and a body that lags its goals by ~50 ms still stands on the foot the plan
    // lifts.
    assert_lift_and_cop_gain(&on, &off, (0.8, 0.15), (0.82, 0.04));
    assert!(
        on.touchdowns_within_20ms * 10 >= on.touchdowns * 8
            && on.touchdowns_within_20ms >= off.touchdowns_within_20ms + 2,
        "{} of {} touchdowns within 20 ms\n{on}",
        on.touchdowns_within_20ms,
        on.touchdowns
    );
}

/// Issue 14 on seeds other than 0: seed 1's gyro reads 5 counts of pitch rate above the nominal centre standing
/// still. The ZMP walk applies no balance feedback before the calibration has measured it (against 512 those
/// counts rocked the standing robot and the calibration averaged the sway: 0.7 counts of pitch rate left, seed
/// 0 2.2), and its gait (`torso_pitch`, `balance.swing_pitch`) is tuned on the calibrated robot.
#[test]
fn zmp_walk_meets_the_cop_and_touchdown_targets_on_seed_1() {
    let options = zmp_options();
    let fwd = walk(1, &options, WalkCommand::walk(0.4, 0.0, 0.0), 8.0);
    println!("{fwd}");
    assert_eq!(fwd.fell_at, None, "{fwd}");
    // Measured 98.5 % (seeds 2, 3: 98.1, 98.3 %; with `zmp_x` 0.005 and `balance.hip_pitch` 0.5, before them
    // 95.2, 95.3, 95.4 %); 84.6 % before the calibration fix (seeds 2, 3: 91.6, 93.8 %).
    let cop = fwd.cop_in_stance_sole.unwrap();
    assert!(cop >= 0.94, "COP in the stance sole {cop}\n{fwd}");
    let back = walk(1, &options, WalkCommand::walk(-0.2, 0.0, 0.0), 6.0);
    println!("{back}");
    assert_eq!(back.fell_at, None, "{back}");
    // Measured 13 of 13 within 20 ms, median -1 ms (seed 2 the same; -4 ms before `zmp_x` 0.005); before the
    // calibration fix 2 of 13, -64 ms (seed 2: 3, -51).
    assert!(
        back.touchdowns >= 12 && back.touchdowns_within_20ms * 10 >= back.touchdowns * 9,
        "{} of {} touchdowns within 20 ms\n{back}",
        back.touchdowns_within_20ms,
        back.touchdowns
    );
}

/// The ZMP walk with `params` on `seed` (default options), `seconds` of `command`.
fn zmp_walk_seed(seed: u64, params: ZmpParams, command: WalkCommand, seconds: f64) -> WalkSummary {
    let (mut sim, mut w) = driver(seed, zmp_walker(params), command);
    w.run_for(&mut sim, seconds).unwrap();
    w.summary(&sim)
}

/// The ZMP walk with the built-in parameters changed by `edit`, on `seed`, `seconds` of `command`.
fn zmp_walk_with(
    seed: u64,
    command: WalkCommand,
    seconds: f64,
    edit: impl FnOnce(&mut ZmpParams),
) -> WalkSummary {
    let mut params = ZmpParams::builtin();
    edit(&mut params);
    zmp_walk_seed(seed, params, command, seconds)
}

/// Asserts that `on` did not fall and kept the COP in the stance sole at least `min` of the single support and
/// more than `margin` above `off`.
fn assert_cop_above(on: &WalkSummary, off: &WalkSummary, min: f64, margin: f64) {
    println!("on\n{on}off\n{off}");
    assert_eq!(on.fell_at, None, "{on}");
    let (cop_on, cop_off) = (
        on.cop_in_stance_sole.unwrap(),
        off.cop_in_stance_sole.unwrap(),
    );
    assert!(
        cop_on >= min && cop_on > cop_off + margin,
        "COP in the sole {cop_on} on, {cop_off} off"
    );
}

/// `balance.hip_pitch` (zmp.toml): without it the chest leans 0.03-0.05 rad less than planned and rocks back
/// at each touchdown, and on the 0.2 m/s circle the new stance foot still rests on its heel edge (its COP behind
/// the sole) as its single support begins. The stance hip pitch against the gyro's leaky pitch integral keeps
/// the COP in the sole (seed 0, 10 s of the circle's command; measured 97.3 % on, 95.2 % off; before
/// `compliance.yaw` 97.4 and 95.0 %, and on seeds 1 and 2 96.0 and 97.4 % on, 94.0 and 94.6 % off).
#[test]
fn zmp_stance_hip_pitch_against_the_sensed_chest_pitch_keeps_the_cop_in_the_sole_on_the_circle() {
    let circle = WalkCommand::walk(0.2, 0.0, 0.2);
    let run = |v: f64| zmp_walk_with(0, circle, 10.0, |p| p.balance.hip_pitch = v);
    let builtin = ZmpParams::builtin().balance.hip_pitch;
    assert!(builtin > 0.0, "{builtin}");
    assert_cop_above(&run(builtin), &run(0.0), 0.96, 0.015);
}

/// `balance.pitch_time` (zmp.toml) 1.75 s: the leak of the gyro's pitch integral against which the stance hip
/// pitch leans. With 1 s on seeds 3 and 5 the 1 m circle's COP left the sole for ~20 ms at the start of every
/// single support (the trailing foot still loaded): 94.7 and 93.8 % over 31.4 s (97.2 and 95.9 % at 1.75 s).
/// Seed 5, 10 s of the circle's command (measured 96.3 % at 1.75 s, 94.5 % at 1 s).
#[test]
fn zmp_the_sensed_chest_pitch_leaking_slower_keeps_the_cop_in_the_sole_on_the_circle_on_seed_5() {
    let circle = WalkCommand::walk(0.2, 0.0, 0.2);
    let run = |v: f64| zmp_walk_with(5, circle, 10.0, |p| p.balance.pitch_time = v);
    let builtin = ZmpParams::builtin().balance.pitch_time;
    assert!(builtin >= 1.5, "{builtin}");
    assert_cop_above(&run(builtin), &run(1.0), 0.96, 0.015);
}

/// `compliance.yaw` (zmp.toml): yawing the body on its stance foot, the stance hip yaw servo yields to the body's
/// yaw inertia as the turn slows, so that each swing foot landed about 1 degree further round than planned
/// (turning in place 9 % more than the plan). Against that load the walk turns as planned (seed 0, 6 s at
/// 0.5 rad/s in place; measured 3.0 deg of heading error on, 11.4 off; over 13.6 s 7.7 and 31.1 deg).
#[test]
fn zmp_stance_hip_yaw_against_the_body_yaw_inertia_turns_as_planned() {
    let turn = WalkCommand::walk(0.0, 0.0, 0.5);
    let run = |v: f64| zmp_walk_with(0, turn, 6.0, |p| p.compliance.yaw = v);
    let builtin = ZmpParams::builtin().compliance.yaw;
    assert!(builtin > 0.0, "{builtin}");
    let (on, off) = (run(builtin), run(0.0));
    println!("on\n{on}off\n{off}");
    assert_eq!(on.fell_at, None, "{on}");
    // both turn left, the plan about 127 degrees
    assert!(on.heading > 2.0 && off.heading > 2.0, "{on}{off}");
    let (e_on, e_off) = (
        on.heading_error.to_degrees(),
        off.heading_error.to_degrees(),
    );
    assert!(e_off > 7.0, "the over-turn without the term: {e_off} deg");
    assert!(e_on.abs() < 0.5 * e_off, "{e_on} deg on, {e_off} deg off");
}

/// `swing_land_lead` (zmp.toml): the simulated swing sole trails its planned descent by 7-11 mm, so a step that
/// lands flat (sideways, turning in place) touched down 14-18 ms after the plan, some beyond 20 ms; forward and
/// backward steps land heel first, their soles pitched by the ankle servo's lag, on time. Ending the descent
/// earlier on steps without fore-aft travel lands them on time (seed 0; measured with / without: turning in place
/// 6 s, median 12 / 16 ms, 13 / 11 of 13 within 20 ms; sideways to the right 5 s, 8 / 14 ms, 10 / 9 of 10).
#[test]
fn zmp_steps_without_fore_aft_travel_land_on_time_with_the_descent_led() {
    let run = |v: f64, command: WalkCommand, seconds: f64| {
        zmp_walk_with(0, command, seconds, |p| p.swing_land_lead = v)
    };
    let builtin = ZmpParams::builtin().swing_land_lead;
    assert!(builtin > 0.0, "{builtin}");
    for (command, seconds) in [
        (WalkCommand::walk(0.0, 0.0, 0.5), 6.0),
        (WalkCommand::walk(0.0, -0.1, 0.0), 5.0),
    ] {
        let (on, off) = (run(builtin, command, seconds), run(0.0, command, seconds));
        println!("on\n{on}off\n{off}");
        assert_eq!(on.fell_at, None, "{on}");
        let (d_on, d_off) = (
            on.median_touchdown_delay.unwrap(),
            off.median_touchdown_delay.unwrap(),
        );
        assert!(
            d_on < d_off - 0.003,
            "median delay {d_on} s on, {d_off} off"
        );
        assert!(
            on.touchdowns >= 10 && on.touchdowns_within_20ms == on.touchdowns,
            "{} of {} within 20 ms\n{on}",
            on.touchdowns_within_20ms,
            on.touchdowns
        );
        let cop = on.cop_in_stance_sole.unwrap();
        assert!(cop >= 0.95, "COP in the stance sole {cop}\n{on}");
    }
}

/// The ZMP walk's first step follows the command in effect when its swing starts. It was committed at the start
/// command, on the filter's first tick: an in-place step, so that the second step made up the whole first stride
/// and landed 19-21 ms late at every start. Three starts and stops at 0.3 m/s on seed 3 (measured: 18 of 18
/// within 20 ms, median 7 ms, COP in the sole 98.0 %; before 16 of 18, 11 ms, 96.0 %).
#[test]
fn zmp_starts_land_their_first_steps_on_time() {
    let schedule = CommandSchedule::parse(
        "0 0.3 0 0\n2 stop\n4 0.3 0 0\n6 stop\n8 0.3 0 0\n10 stop\n",
        "starts.txt",
    )
    .unwrap();
    let mut sim = Sim::builtin(3).unwrap();
    let walker = zmp_walker(ZmpParams::builtin());
    let mut w =
        WalkDriver::with_walker(&mut sim, walker, &WalkOptions::default(), schedule).unwrap();
    w.run_for(&mut sim, 12.0).unwrap();
    let s = w.summary(&sim);
    println!("{s}");
    assert_eq!(s.fell_at, None, "{s}");
    assert!(
        s.touchdowns >= 16 && s.touchdowns_within_20ms == s.touchdowns,
        "{} of {} within 20 ms\n{s}",
        s.touchdowns_within_20ms,
        s.touchdowns
    );
    let d = s.median_touchdown_delay.unwrap();
    assert!(d < 0.0095, "median touchdown delay {d} s\n{s}");
    let cop = s.cop_in_stance_sole.unwrap();
    assert!(cop >= 0.97, "COP in the stance sole {cop}\n{s}");
}

/// The Darwin walk with `params` (seed 1, default options), 5 s at 0.3 m/s.
fn darwin_walk_at_0_3(params: hsl_motion::DarwinParams) -> WalkSummary {
    use hsl_motion::{BodyModel, DarwinWalk, WalkSettings, Walker};
    let (mut sim, mut w) = driver_at_0_3(Walker::Darwin(Box::new(
        DarwinWalk::new(
            std::sync::Arc::new(BodyModel::builtin().unwrap()),
            params,
            WalkSettings::builtin(),
        )
        .unwrap(),
    )));
    w.run_for(&mut sim, 5.0).unwrap();
    w.summary(&sim)
}

#[test]
fn darwin_swing_lift_off_and_compliance_compensation_lift_the_swing_foot_to_80_percent() {
    // hsl_extensions.ini's [hsl Walking] (swing_lift_off = 2, compliance_gain = 0.5; off by default) against
    // the built-in gait without them (the ROBOTIS module's). Measured on seed 1 (median lift of the 50 mm; COP in
    // the stance sole; touchdowns within 20 ms): on 81 %, 98.6 %, 16 of 16; off 72 %, 85.0 %, 16 of 16
    // (seeds 0, 2: on 81, 80 %; off 71, 71 %). Without them the stance hip roll sags ~0.08 rad under the
    // body's weight and the swing knee and hip pitch, starting from rest, lag 0.27 and 0.35 rad at mid-swing.
    let on_params = hsl_motion::DarwinParams::builtin_with_extensions();
    assert!(on_params.hsl.compliance.gain > 0.0 && on_params.hsl.swing_lift_off > 0.0);
    let off_params = hsl_motion::DarwinParams::builtin();
    assert_eq!(off_params.hsl, hsl_motion::DarwinExtensions::default());
    let (on, off) = (
        darwin_walk_at_0_3(on_params),
        darwin_walk_at_0_3(off_params),
    );
    println!("on\n{on}off\n{off}");
    assert_eq!(on.fell_at, None, "{on}");
    assert_lift_and_cop_gain(&on, &off, (0.78, 0.06), (0.93, 0.08));
    assert!(
        on.touchdowns_within_20ms * 10 >= on.touchdowns * 9,
        "{} of {} touchdowns within 20 ms\n{on}",
        on.touchdowns_within_20ms,
        on.touchdowns
    );
    assert!(on.lateral_drift.abs() < 0.1, "{on}");
}
