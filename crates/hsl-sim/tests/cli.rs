//! The `hsl-sim` binary: exit codes, flag validation, recording validity (decoded by the Python mcap
//! packages), signals (SIGINT, SIGTERM, SIGHUP finish the file; SIGKILL leaves it recoverable), never
//! clobbering a recording, broken pipes, the fall rule.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hsl-sim");

fn tmp(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("hsl-sim-cli");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

const DECODE: &str = r#"
import sys
from collections import Counter
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
count = Counter()
names = None
imu_z = []
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    assert reader.get_header().profile == "ros2"
    assert reader.get_summary() is not None, "no summary: the file was not finished"
    for schema, channel, message, m in reader.iter_decoded_messages():
        count[channel.topic] += 1
        if channel.topic == "/joint_states":
            names = list(m.name)
            assert len(m.position) == len(names)
        if channel.topic == "/imu":
            imu_z.append(m.linear_acceleration.z)
# Standing: the specific force is g on the whole. Single samples may not be: the compliant contact's landing
# transient at the start and the accelerometer noise.
if imu_z:
    imu_z.sort()
    median = imu_z[len(imu_z) // 2]
    assert abs(median - 9.8) < 0.5, f"median /imu z {median}"
for topic, n in sorted(count.items()):
    print(topic, n)
print("joints", len(names))
"#;

fn decode(path: &Path) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(DECODE)
        .arg(path)
        .output()
        .expect("python3 with mcap and mcap-ros2-support (pip install mcap mcap-ros2-support)");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "decode failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// Messages a streaming reader gets from a file that may be cut short (it stops at the cut).
const STREAM: &str = r#"
import sys
from mcap.stream_reader import StreamReader
from mcap.records import Message
n = 0
with open(sys.argv[1], "rb") as f:
    try:
        for r in StreamReader(f, skip_magic=False).records:
            n += isinstance(r, Message)
    except Exception:
        pass
print(n)
"#;

fn stream_count(path: &Path) -> usize {
    let out = Command::new("python3")
        .arg("-c")
        .arg(STREAM)
        .arg(path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

fn topic_count(decoded: &str, topic: &str) -> usize {
    decoded
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{topic} ")))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or(0)
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the command, asserts that it succeeded (the message shows both streams) and returns its
/// standard output.
fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    stdout
}

#[test]
fn bad_flag_exits_2_with_usage() {
    let out = Command::new(BIN).arg("--no-such-flag").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Usage"));
    let out = Command::new(BIN).arg("dance").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    // A flag with a closed set of values names the set.
    for cmd in ["stand", "walk", "serve"] {
        let out = Command::new(BIN)
            .args([cmd, "--velocity-products", "implicit"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("expected `semi-implicit` or `explicit`"),
            "{cmd}: {err}"
        );
    }
}

#[test]
fn every_numeric_flag_is_validated_with_exit_code_2() {
    for (args, says) in [
        (&["--seconds", "-5"][..], "-5 s is outside 0..=1000000000 s"),
        (&["--seconds", "nan"], "NaN s is outside"),
        (&["--seconds", "inf"], "inf s is outside"),
        (&["--seconds", "1e10"], "outside"),
        (&["--seconds", "ten"], "`ten` is not a number"),
        (&["--dt", "0"], "0 s is outside 0.000001..=0.05 s"),
        (&["--dt", "0.1"], "0.1 s is outside"),
        (&["--dt", "-0.001"], "outside"),
        (&["--servo-rate", "0"], "0 Hz is outside 10..=100000 Hz"),
        (&["--servo-rate", "1e6"], "outside"),
        (&["--record-rate", "0"], "above 0 Hz"),
        (&["--record-rate", "-1"], "outside"),
        (&["--record-rate", "nan"], "outside"),
        (
            &["--record-rate", "2000"],
            "faster than the step rate 1000 Hz",
        ),
        (
            &["--record-rate", "200", "--dt", "0.01"],
            "faster than the step rate",
        ),
        (&["--solver-iterations", "0"], "0 is not in 1..=50"),
        (&["--solver-iterations", "51"], "51 is not in 1..=50"),
        (&["--seed", "-1"], "--seed"),
        (&["--seed", "1.5"], "invalid digit"),
        (
            &["--start-stamp", "yesterday"],
            "is not `sim`, `now` or a UNIX time",
        ),
        (&["--start-stamp", "1e9"], "is not `sim`"),
        (&["--start-stamp", "0.1234567891"], "at most 9 decimals"),
        (&["--start-stamp", "99999999999"], "beyond the last start"),
        (&["--chunk-seconds", "0"], "outside 0.001..=3600 s"),
        (&["--overwrite"], "--record"),
        (&["--config", "robot.toml"], "--urdf"),
    ] {
        let out = Command::new(BIN).args(args).output().unwrap();
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stdout}{stderr}");
        assert!(
            stderr.contains(says),
            "{args:?}: expected `{says}` in\n{stderr}"
        );
        assert!(!stdout.contains("simulated time"), "{args:?} ran: {stdout}");
    }
    // The valid edge values run.
    let stdout = run_ok(Command::new(BIN).args([
        "--seconds",
        "0",
        "--dt",
        "0.05",
        "--record-rate",
        "20",
        "--start-stamp",
        "now",
    ]));
    assert!(stdout.contains("(0 steps)"), "{stdout}");
}

#[test]
fn an_unwritable_record_path_fails_before_simulating_with_one_message() {
    let out = Command::new(BIN)
        .args([
            "stand",
            "--seconds",
            "100",
            "--record",
            "/nonexistent-dir/x/run.mcap",
        ])
        .output()
        .unwrap();
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    // The path and the reason, each once.
    assert_eq!(
        stderr.matches("/nonexistent-dir/x/run.mcap").count(),
        1,
        "{stderr}"
    );
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    // Nothing simulated: no summary.
    assert!(!stdout.contains("simulated time"));
}

#[test]
fn an_existing_recording_is_never_clobbered() {
    let path = tmp("existing.mcap");
    std::fs::write(&path, "data\n").unwrap();
    // Refused, untouched.
    let out = Command::new(BIN)
        .args(["--seconds", "0.01", "--record"])
        .arg(&path)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("exists") && stderr.contains("--overwrite"),
        "{stderr}"
    );
    assert!(stderr.contains(&path.display().to_string()), "{stderr}");
    assert_eq!(std::fs::read(&path).unwrap(), b"data\n");
    // With --overwrite, a run whose robot does not load leaves the file as it was: the file is created
    // only once the model has loaded.
    let empty = tmp("empty.urdf");
    std::fs::write(&empty, "").unwrap();
    let out = Command::new(BIN)
        .args(["--overwrite", "--urdf"])
        .arg(&empty)
        .arg("--record")
        .arg(&path)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("cannot load the robot"), "{stderr}");
    assert_eq!(std::fs::read(&path).unwrap(), b"data\n");
    // A run that loads replaces it (--force is the same flag).
    run_ok(
        Command::new(BIN)
            .args(["--seconds", "0.05", "--force", "--record"])
            .arg(&path),
    );
    assert_eq!(topic_count(&decode(&path), "/joint_states"), 6);
}

#[test]
fn recorded_stand_decodes_in_python() {
    let path = tmp("stand.mcap");
    let stdout = run_ok(
        Command::new(BIN)
            .args(["stand", "--seconds", "0.5", "--record"])
            .arg(&path),
    );
    assert!(stdout.contains("fell               no"), "{stdout}");
    assert!(stdout.contains("real-time factor"), "{stdout}");
    let decoded = decode(&path);
    println!("{decoded}");
    // 0.5 s at 100 Hz plus the sample at attach.
    for t in [
        "/clock",
        "/joint_states",
        "/encoders",
        "/servo/present",
        "/imu",
        "/imu/raw",
        "/imu/truth",
        "/tf",
        "/foot/right/wrench",
        "/foot/left/fsr",
        "/foot/left/cop",
    ] {
        assert_eq!(topic_count(&decoded, t), 51, "{t}");
    }
    // Written at every sample, and at attach with the first register dump.
    assert_eq!(topic_count(&decoded, "/joint_commands"), 52);
    assert_eq!(topic_count(&decoded, "/servo/command"), 1);
    assert_eq!(topic_count(&decoded, "/robot_description"), 1);
    assert_eq!(topic_count(&decoded, "/tf_static"), 1);
    assert_eq!(
        topic_count(&decoded, "/scene"),
        1,
        "the robot's meshes, once"
    );
    assert!(decoded.contains("joints 20"));
    let view = format!("python -m hsl.view {}", path.display());
    assert!(
        stdout.contains(&view),
        "the summary says how to replay:\n{stdout}"
    );
}

/// Starts a long recorded run and waits until it is under way (the file grows past `bytes`).
/// Bytes of the built-in robot's `/scene` message (its CAD meshes, ~11 MB), which the first chunk holds.
fn scene_bytes() -> u64 {
    let model = hsl_sim::Model::builtin(hsl_sim::SimOptions::default()).unwrap();
    let scene = hsl_sim::scene::scene_of(&model);
    hsl_sim::record::encode_scene_update(0, &scene).len() as u64
}

/// A `stand` run recording to `path`, returned once the file holds `bytes` beyond the scene.
fn start_long_run(path: &Path, bytes: u64) -> Child {
    let bytes = scene_bytes() + bytes;
    let child = Command::new(BIN)
        .args(["stand", "--seconds", "3600", "--record"])
        .arg(path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) < bytes {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the run never got under way"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

fn signal(child: &Child, sig: &str) {
    let status = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// SIGINT (Ctrl-C), SIGTERM and SIGHUP stop a long run, finish the recording (the standard reader, which
/// needs the summary, decodes it) and exit 128 + the signal's number.
#[test]
fn sigint_sigterm_and_sighup_finish_the_recording() {
    for (sig, code, name) in [
        ("INT", 130, "SIGINT (Ctrl-C)"),
        ("TERM", 143, "SIGTERM"),
        ("HUP", 129, "SIGHUP"),
    ] {
        let path = tmp(&format!("signal-{sig}.mcap"));
        let child = start_long_run(&path, 64 * 1024);
        signal(&child, sig);
        let out = child.wait_with_output().unwrap();
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(code), "{sig}: {stdout}{stderr}");
        assert!(
            stdout.contains(&format!("interrupted        yes ({name})")),
            "{stdout}"
        );
        let decoded = decode(&path);
        let n = topic_count(&decoded, "/joint_states");
        assert!(n > 5, "{sig}: {decoded}");
        // Every sample is in the finished file.
        assert!(stdout.contains("messages)"), "{stdout}");
    }
}

/// After `kill -9` a streaming reader reads the file up to its last complete chunk, and `hsl-sim recover`
/// rewrites it into a complete file holding the same messages.
#[test]
fn sigkill_leaves_a_file_that_recover_completes() {
    let path = tmp("killed.mcap");
    // Past the first chunks (1 s of simulated time is ~150 kB), and until a streaming reader reads more than
    // 1000 messages of the live file (a byte count alone raced with the chunk writes on a loaded machine).
    let child = start_long_run(&path, 400 * 1024);
    let start = Instant::now();
    let before = loop {
        let n = stream_count(&path);
        if n > 1000 {
            break n;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "only {n} messages readable after 300 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    signal(&child, "KILL");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), None, "killed by a signal");
    let n = stream_count(&path);
    assert!(
        n >= before,
        "{n} messages readable after kill -9, {before} before it"
    );
    let recovered = tmp("killed.recovered.mcap");
    let stdout = run_ok(Command::new(BIN).arg("recover").arg(&path));
    println!("{stdout}");
    assert!(stdout.contains(&format!("{n} messages")), "{stdout}");
    let decoded = decode(&recovered);
    let total: usize = decoded
        .lines()
        .filter(|l| l.starts_with('/'))
        .map(|l| l.rsplit(' ').next().unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!(total, n, "{decoded}");
    // Never clobber: a second recover refuses the existing output, unless asked.
    let out = Command::new(BIN)
        .arg("recover")
        .arg(&path)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("exists"), "{stderr}");
    let other = tmp("other.mcap");
    run_ok(
        Command::new(BIN)
            .arg("recover")
            .arg(&path)
            .arg("-o")
            .arg(&other)
            .arg("--overwrite"),
    );
    assert_eq!(stream_count(&other), n);
    // Files it cannot recover: typed errors naming the file.
    let junk = tmp("junk.mcap");
    std::fs::write(&junk, "not a recording, definitely not").unwrap();
    let out = Command::new(BIN)
        .arg("recover")
        .arg(&junk)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is not an MCAP recording: bad magic"),
        "{stderr}"
    );
    assert!(!tmp("junk.recovered.mcap").exists());
    let out = Command::new(BIN).arg("recover").output().unwrap();
    assert_eq!(out.status.code(), Some(2), "FILE is required");
}

/// `hsl-sim | head` closes the pipe early: the binary exits quietly, as Unix tools do, with no panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let mut child = Command::new(BIN)
        .args(["wave", "--seconds", "0.05"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before anything is written.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
    // The same through a shell pipe into `head -c 1`.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("'{BIN}' stand --seconds 0.01 | head -c 1"))
        .output()
        .unwrap();
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A base of the given collision box offset and centre of mass, with a two-link arm.
fn robot(name: &str, collision_z: f64, com_x: f64) -> PathBuf {
    let urdf = tmp(name);
    std::fs::write(
        &urdf,
        format!(
            r#"<robot name="arm">
  <link name="base"><inertial><origin xyz="{com_x} 0 0.3"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    <collision><origin xyz="0 0 {collision_z}"/><geometry><box size="0.3 0.3 0.1"/></geometry></collision></link>
  <link name="upper"><inertial><origin xyz="0 0 0.1"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0002"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="8" velocity="5"/></joint>
</robot>"#
        ),
    )
    .unwrap();
    urdf
}

#[test]
fn any_urdf_runs_with_default_servos_and_options() {
    // A two-link arm on a box body (no configuration: every joint an MX-106), at a 2 ms step with
    // the servos at 500 Hz.
    let urdf = robot("arm.urdf", 0.0, 0.0);
    let stdout = run_ok(
        Command::new(BIN)
            .args([
                "stand",
                "--seconds",
                "1",
                "--dt",
                "0.002",
                "--servo-rate",
                "500",
                "--urdf",
            ])
            .arg(&urdf),
    );
    assert!(stdout.contains("(500 steps)"), "{stdout}");
    assert!(stdout.contains("fell               no"), "{stdout}");
    // The scenarios that need the MRL-HSL joints say so.
    let out = Command::new(BIN)
        .args(["squat", "--urdf"])
        .arg(&urdf)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("MRL-HSL joints"));
}

/// "fell" is relative to the start: a robot whose root starts below z = 0 (its collision box sits 0.5 m
/// above its origin) and stays put did not fall; one whose centre of mass is far outside its base tips
/// over and did.
#[test]
fn fell_is_judged_relative_to_the_start() {
    let low = robot("low-root.urdf", 0.5, 0.0);
    let stdout = run_ok(
        Command::new(BIN)
            .args(["stand", "--seconds", "1", "--urdf"])
            .arg(&low),
    );
    assert!(stdout.contains("fell               no"), "{stdout}");
    let tipping = robot("tipping.urdf", 0.0, 0.6);
    let stdout = run_ok(
        Command::new(BIN)
            .args(["stand", "--seconds", "3", "--urdf"])
            .arg(&tipping),
    );
    assert!(stdout.contains("fell               yes"), "{stdout}");
}

/// `benches/mujoco_compare.py`'s replayed scenes, short (the bench itself is a script the README names): MuJoCo
/// replays the goals of hsl's squat from its recording, so its chest must go down the squat's 60 mm (at 2 s the
/// squat is at its bottom), and of a ZMP walk without falling; both print a ratio for hsl's default and
/// explicit velocity products.
#[test]
fn the_mujoco_bench_replays_the_squat_and_the_walk_in_mujoco() {
    let bench = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benches/mujoco_compare.py"
    );
    let chest = |out: &str| -> (f64, f64) {
        let line = out
            .lines()
            .find(|l| l.starts_with("MuJoCo"))
            .unwrap_or_else(|| panic!("no MuJoCo line in\n{out}"));
        let s = line.split("chest z ").nth(1).expect("chest z");
        let mut it = s.split(" -> ");
        let z0: f64 = it.next().unwrap().trim().parse().unwrap();
        let z1: f64 = it
            .next()
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        (z0, z1)
    };
    let run = |args: &[&str]| -> String {
        let out = Command::new("python3")
            .arg(bench)
            .args(args)
            .args(["--hsl-bin", BIN])
            .output()
            .expect("python3 with mujoco and mcap (scripts/test.sh puts .venv on PATH)");
        let (stdout, stderr) = text(&out);
        assert!(out.status.success(), "{args:?}: {stdout}\n{stderr}");
        // hsl both ways (the default `--velocity-products both`), each with its ratio
        for mode in ["semi-implicit", "explicit"] {
            assert!(
                stdout.contains(&format!("ratio hsl ({mode})/MuJoCo: ")),
                "{stdout}"
            );
        }
        stdout
    };
    let squat = run(&["--scene", "squat", "--seconds", "2"]);
    let (z0, z1) = chest(&squat);
    assert!(
        ((z0 - z1) - 0.06).abs() < 0.01,
        "MuJoCo's chest went down {:.4} m of the squat's 0.06 m\n{squat}",
        z0 - z1
    );
    let walk = run(&["--scene", "walk", "--seconds", "2"]);
    let (z0, z1) = chest(&walk);
    assert!(
        !walk.contains("fell at") && (z0 - z1).abs() < 0.06,
        "MuJoCo's replay of the walk: chest {z0} -> {z1} m\n{walk}"
    );
    assert!(walk.contains("(fell: no)"), "{walk}");
}
