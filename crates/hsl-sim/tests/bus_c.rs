//! A C client on the virtual bus: `tests/c/darwin_squat.c` (POSIX: a serial port through termios, as the
//! Darwin-OP framework opens its CM730, or a TCP socket; Protocol 1.0 SYNC_WRITE of 20 goals + BULK_READ of the
//! servos, the CM730 and the FSR boards every cycle, the framework's pattern) is compiled with the system's `cc`
//! and run against `hsl-sim serve` in lockstep, over the pseudo-terminal and over TCP: the robot squats, and the
//! knee's encoder follows the commanded squat.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use hsl_sim::scenario::{SQUAT_LEG_P_GAIN, Scenario, ScenarioKind};
use hsl_sim::{Model, SimOptions};

const SOURCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/c/darwin_squat.c");

#[test]
fn a_c_client_makes_the_robot_squat_in_lockstep_over_tcp() {
    squat_with_the_c_client(Transport::Tcp);
}

#[test]
fn a_c_client_makes_the_robot_squat_in_lockstep_over_the_pty() {
    squat_with_the_c_client(Transport::Pty);
}

#[derive(Clone, Copy, Debug)]
enum Transport {
    Tcp,
    Pty,
}

fn squat_with_the_c_client(transport: Transport) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("hsl-sim-bus-c-{transport:?}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("darwin_squat");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let built = match Command::new(&cc)
        .args([
            "-std=c99",
            "-D_POSIX_C_SOURCE=200809L",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O1",
            "-o",
        ])
        .arg(&exe)
        .arg(SOURCE)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            eprintln!(
                "\n\n*** SKIPPED: no C compiler (`{cc}`: {e}); set CC to run the C client test ***\n\n"
            );
            return;
        }
    };
    assert!(
        built.status.success(),
        "{cc} failed:\n{}",
        String::from_utf8_lossy(&built.stderr)
    );

    // The plan: the squat scenario's goals per 8 ms cycle, in ticks, as the robot's own code computes them.
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut squat = Scenario::new(ScenarioKind::Squat, &model).unwrap();
    let joints: Vec<(usize, u8, f64, f64)> = model
        .description
        .joints
        .iter()
        .enumerate()
        .filter_map(|(i, j)| {
            let c = model.config.joint(&j.name)?;
            Some((
                i,
                c.id,
                2048.0 + f64::from(c.zero_offset_ticks),
                f64::from(c.direction),
            ))
        })
        .collect();
    assert_eq!(joints.len(), 20);
    let legs: Vec<String> = joints
        .iter()
        .filter(|&&(i, ..)| {
            let n = &model.description.joints[i].name;
            n.contains("hip") || n.contains("knee") || n.contains("ankle")
        })
        .map(|&(_, id, ..)| id.to_string())
        .collect();
    let cycles = 300;
    let mut plan = format!(
        "{} {}\n{} {} {}\n{cycles}\n",
        joints.len(),
        joints
            .iter()
            .map(|j| j.1.to_string())
            .collect::<Vec<_>>()
            .join(" "),
        legs.len(),
        SQUAT_LEG_P_GAIN,
        legs.join(" ")
    );
    let knee = joints
        .iter()
        .position(|&(i, ..)| model.description.joints[i].name == "r_knee")
        .unwrap();
    let mut knee_goals = Vec::new();
    for k in 0..cycles {
        let q = squat.goals(k as f64 * 0.008, model.num_joints()).unwrap();
        let ticks: Vec<i64> = joints
            .iter()
            .map(|&(i, _, center, dir)| {
                (center + q[i] * dir * 4096.0 / std::f64::consts::TAU).round() as i64
            })
            .collect();
        knee_goals.push(ticks[knee]);
        plan.push_str(
            &ticks
                .iter()
                .map(i64::to_string)
                .collect::<Vec<_>>()
                .join(" "),
        );
        plan.push('\n');
    }
    let plan_path = dir.join("plan.txt");
    std::fs::write(&plan_path, plan).unwrap();

    // The server: lockstep, 8 steps of 1 ms per SYNC_WRITE, on a pseudo-terminal or any free TCP port.
    let transport_args: &[&str] = match transport {
        Transport::Tcp => &["--tcp", "0"],
        Transport::Pty => &["--pty"],
    };
    let mut server = Command::new(env!("CARGO_BIN_EXE_hsl-sim"))
        .args(["serve", "--exact-sensors"])
        .args(transport_args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(server.stdout.take().unwrap());
    let mut at = None;
    for _ in 0..5 {
        let mut line = String::new();
        if stdout.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("listening on ") {
            at = Some(a.to_string());
            break;
        }
    }
    let at = at.expect("the server did not start");
    let mut client = Command::new(&exe);
    match transport {
        Transport::Tcp => {
            let (host, port) = at.strip_prefix("TCP ").unwrap().rsplit_once(':').unwrap();
            client.args([host, port]);
        }
        // The pseudo-terminal's slave path, as a robot program opens /dev/ttyUSB0.
        Transport::Pty => {
            let path = at.split(' ').next().unwrap();
            assert!(path.starts_with("/dev/"), "a pty path: {at}");
            client.arg(path);
        }
    }
    let out = client.arg(&plan_path).output().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the C client failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<Vec<i64>> = stdout
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), cycles);
    // The knee follows its goal: the squat's range is covered, and after the first 0.4 s the encoder stays
    // within a twentieth of that range of the goal (the servo's lag).
    let present: Vec<i64> = rows.iter().map(|r| r[knee]).collect();
    let goal_range = knee_goals.iter().max().unwrap() - knee_goals.iter().min().unwrap();
    let seen_range = present.iter().max().unwrap() - present.iter().min().unwrap();
    assert!(
        goal_range > 100,
        "the squat moves the knee: {goal_range} ticks"
    );
    assert!(
        seen_range as f64 > 0.8 * goal_range as f64,
        "the knee moved {seen_range} of {goal_range} ticks"
    );
    let worst = (50..cycles)
        .map(|k| (present[k] - knee_goals[k]).abs())
        .max()
        .unwrap();
    assert!(
        (worst as f64) < 0.05 * goal_range as f64 + 10.0,
        "the knee is {worst} ticks off its goal at worst (range {goal_range})"
    );
    // The feet carry the robot (FSR counts of 1 mN).
    let weight = rows.last().unwrap()[20] as f64 / 1000.0;
    eprintln!(
        "{transport:?}: right knee: goal range {goal_range} ticks, encoder range {seen_range}, worst lag {worst} ticks; feet \
         {weight:.1} N"
    );
    assert!(weight > 20.0, "the feet carry {weight:.1} N");
    std::fs::remove_dir_all(&dir).unwrap();
}
