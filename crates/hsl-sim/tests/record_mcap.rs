//! Recordings read back by the Python `mcap` and `mcap-ros2-support` packages (what Foxglove and rosbag2's
//! tooling use), decoding every message; what a simulation records (commands, encoders, raw counts, COP,
//! /clock, REP-145 IMU) checked against the simulation; bounded chunks, a process killed outright, and
//! `record::recover`.

use std::path::{Path, PathBuf};
use std::process::Command;

use hsl_sim::record::{
    self, Foot, ImuSample, RecordError, Recorder, RecorderOptions, ServoWrite, StartStamp,
    TransformRecord, topics,
};
use hsl_sim::{Model, Sim, SimOptions};

/// A fresh folder under the system temp dir for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("hsl-sim-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a Python script with `args`; fails with the install hint when the packages are missing, and with
/// both streams when the script fails. Returns its standard output.
fn python(script: &str, args: &[&str]) -> String {
    let prelude = r#"
import sys
try:
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as e:
    print(f"missing python package ({e}): pip install mcap mcap-ros2-support")
    sys.exit(3)
"#;
    // From a file, so that a traceback shows the failing line.
    let file = std::env::temp_dir().join(format!(
        "hsl-sim-check-{}-{:?}.py",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&file, format!("{prelude}\n{script}")).unwrap();
    let out = Command::new("python3")
        .arg(&file)
        .args(args)
        .output()
        .expect("python3 must be on PATH for this test (pip install mcap mcap-ros2-support)");
    let _ = std::fs::remove_file(&file);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() != Some(3),
        "the Python packages are missing: pip install mcap mcap-ros2-support\n{stdout}{stderr}"
    );
    assert!(
        out.status.success(),
        "python check failed:\n{stdout}\n{stderr}"
    );
    stdout
}

const CHECK: &str = r#"
import math
path, steps, start_ns = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    header = reader.get_header()
    assert header.profile == "ros2", header.profile
    summary = reader.get_summary()
    assert summary is not None, "no summary section"
    for ch in summary.channels.values():
        assert ch.message_encoding == "cdr", ch
        sc = summary.schemas[ch.schema_id]
        assert sc.encoding == "ros2msg", sc
        qos = ch.metadata["offered_qos_profiles"]
        assert "reliability: 1" in qos and "history: 1" in qos and "liveliness_lease_duration:" in qos, qos
        latched = ch.topic in ("/tf_static", "/robot_description")
        assert ("durability: 1" in qos) == latched, (ch.topic, qos)
    meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert int(meta["hsl"]["start_stamp_ns"]) == start_ns, meta
    count = {}
    for schema, channel, message, m in reader.iter_decoded_messages():
        t = channel.topic
        count[t] = count.get(t, 0) + 1
        k = count[t] - 1
        assert message.log_time == message.publish_time
        if hasattr(m, "header"):
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == message.log_time, (t, m.header)
        if t == "/clock":
            assert m.clock.sec * 10**9 + m.clock.nanosec == message.log_time
            assert message.log_time == start_ns + round((1.5 + 0.001 * k) * 1e9), message.log_time
        elif t == "/joint_states":
            assert list(m.name) == ["r_knee", "l_knee", "head_pan"], m.name
            assert list(m.position) == [0.1 * k, -0.2, 0.3], m.position
            assert list(m.velocity) == [1.0, 2.0, 3.0]
            assert len(m.effort) == 0
        elif t == "/encoders":
            assert list(m.position) == [0.0015339807878856412, 0.0, -1.0], m.position
            assert math.isnan(m.velocity[2]) and list(m.effort) == [0.5, 0.0, 0.0]
        elif t == "/imu":
            o = m.orientation
            assert (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 1.0), o
            assert m.header.frame_id == "imu"
            assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == (0.01, -0.02, 0.5)
            assert m.linear_acceleration.z == 9.80665
            assert m.orientation_covariance[0] == -1.0
            assert list(m.angular_velocity_covariance) == [0.015625, 0, 0, 0, 0.015625, 0, 0, 0, 0.015625]
            assert list(m.linear_acceleration_covariance) == [0.0625, 0, 0, 0, 0.0625, 0, 0, 0, 0.0625]
        elif t == "/imu/raw":
            assert list(m.name) == ["gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"], m.name
            assert list(m.position) == [512, 513, 514, 600, 601, 640]
        elif t in ("/foot/right/wrench", "/foot/left/wrench"):
            right = t == "/foot/right/wrench"
            assert m.header.frame_id == ("r_sole" if right else "l_sole")
            assert m.wrench.force.z == (32.5 if right else 31.0), m.wrench.force
            assert (m.wrench.torque.x, m.wrench.torque.y) == (0.25, -0.5)
        elif t in ("/foot/right/fsr", "/foot/left/fsr"):
            right = t == "/foot/right/fsr"
            assert list(m.name) == ["fsr1", "fsr2", "fsr3", "fsr4"]
            assert list(m.position) == ([8000, 9000, 7000, 65535] if right else [1, 2, 3, 4]), m.position
            assert list(m.effort) == ([8.0, 9.0, 7.0, 65.535] if right else []), m.effort
        elif t in ("/foot/right/cop", "/foot/left/cop"):
            if t == "/foot/right/cop":
                assert (m.point.x, m.point.y, m.point.z) == (0.01, -0.02, 0.0), m.point
            else:
                assert math.isnan(m.point.x) and math.isnan(m.point.y), m.point
        elif t == "/foot/rear_paw/wrench":
            assert m.wrench.force.z == 1.0
        elif t == "/servo/command":
            assert [s.name for s in m.status] == ["r_knee", "l_knee"], m.status
            s = m.status[0]
            assert s.hardware_id == "dynamixel:14" and s.level == 0, s
            assert [(v.key, v.value) for v in s.values] == [("p_gain", "128"), ("goal_position", "2100")]
        elif t == "/external_wrench":
            assert m.header.frame_id == "chest" and m.wrench.force.x == 20.0
        elif t == "/tf":
            assert [(x.header.frame_id, x.child_frame_id) for x in m.transforms] == [("world", "chest"), ("chest", "head")]
            r = m.transforms[0].transform.rotation
            assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, 0.6, 0.8), r
            assert m.transforms[0].transform.translation.z == 0.5126
            assert m.transforms[0].header.stamp.sec * 10**9 + m.transforms[0].header.stamp.nanosec == message.log_time
        elif t == "/tf_static":
            assert [(x.header.frame_id, x.child_frame_id) for x in m.transforms] == [("chest", "imu")]
        elif t == "/robot_description":
            assert m.data == "<robot name=\"mrl_hsl\">ünïcode</robot>", m.data
        else:
            raise AssertionError(f"unexpected topic {t}")
    sampled = ["/clock", "/joint_states", "/encoders", "/imu", "/imu/raw", "/foot/right/wrench",
               "/foot/left/wrench", "/foot/right/fsr", "/foot/left/fsr", "/foot/right/cop",
               "/foot/left/cop", "/foot/rear_paw/wrench", "/tf"]
    expected = {t: steps for t in sampled}
    expected.update({"/tf_static": 1, "/robot_description": 1, "/servo/command": 1, "/external_wrench": 1})
    assert count == expected, count
print("decoded", sum(count.values()), "messages")
"#;

/// Runs the Python check on `path`.
fn check_with_python(path: &Path, steps: usize, start_ns: u64) {
    let out = python(
        CHECK,
        &[
            path.to_str().unwrap(),
            &steps.to_string(),
            &start_ns.to_string(),
        ],
    );
    println!("{}", out.trim());
}

/// Messages of one sample in [`record`].
const PER_SAMPLE: u64 = 13;

fn record(rec: &mut Recorder, steps: usize) -> Result<(), RecordError> {
    rec.write_robot_description(1.5, "<robot name=\"mrl_hsl\">ünïcode</robot>")?;
    rec.write_tf_static(
        1.5,
        &[TransformRecord {
            parent: "chest".into(),
            child: "imu".into(),
            translation: [0.0, 0.0, 0.1],
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }],
    )?;
    rec.write_servo_command(
        1.5,
        &[
            ServoWrite {
                joint: "r_knee".into(),
                id: 14,
                registers: vec![("p_gain", 128), ("goal_position", 2100)],
            },
            ServoWrite {
                joint: "l_knee".into(),
                id: 13,
                registers: vec![("torque_enable", 0)],
            },
        ],
    )?;
    rec.write_external_wrench(1.5, "chest", [20.0, 0.0, 0.0], [0.0; 3])?;
    for k in 0..steps {
        let t = 1.5 + 0.001 * k as f64;
        rec.write_clock(t)?;
        let names = ["r_knee", "l_knee", "head_pan"];
        rec.write_joint_states(
            t,
            &names,
            &[0.1 * k as f64, -0.2, 0.3],
            &[1.0, 2.0, 3.0],
            &[],
        )?;
        rec.write_joint_state(
            topics::ENCODERS,
            t,
            &names,
            &[std::f64::consts::TAU / 4096.0, 0.0, -1.0],
            &[0.0, 0.0, f64::NAN],
            &[0.5, 0.0, 0.0],
        )?;
        let imu = ImuSample::without_orientation(
            "imu",
            [0.01, -0.02, 0.5],
            0.125,
            [0.0, 0.0, 9.80665],
            0.25,
        );
        rec.write_imu(t, &imu)?;
        let raw_names = [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z",
        ];
        rec.write_joint_state(
            topics::IMU_RAW,
            t,
            &raw_names,
            &[512.0, 513.0, 514.0, 600.0, 601.0, 640.0],
            &[],
            &[],
        )?;
        rec.write_foot_wrench(
            t,
            &Foot::Right,
            "r_sole",
            [0.0, 0.0, 32.5],
            [0.25, -0.5, 0.0],
        )?;
        rec.write_foot_wrench(
            t,
            &Foot::Left,
            "l_sole",
            [0.0, 0.0, 31.0],
            [0.25, -0.5, 0.0],
        )?;
        rec.write_foot_wrench(
            t,
            &Foot::from_name("rear paw"),
            "paw",
            [0.0, 0.0, 1.0],
            [0.0; 3],
        )?;
        rec.write_foot_fsr(
            t,
            &Foot::Right,
            "r_sole",
            &[8000, 9000, 7000, 65535],
            &[8.0, 9.0, 7.0, 65.535],
        )?;
        rec.write_foot_fsr(t, &Foot::Left, "l_sole", &[1, 2, 3, 4], &[])?;
        rec.write_foot_cop(t, &Foot::Right, "r_sole", Some([0.01, -0.02]))?;
        rec.write_foot_cop(t, &Foot::Left, "l_sole", None)?;
        rec.write_tf(
            t,
            &[
                TransformRecord {
                    parent: "world".into(),
                    child: "chest".into(),
                    translation: [0.0, 0.0, 0.5126],
                    rotation_xyzw: [0.0, 0.0, 0.6, 0.8],
                },
                TransformRecord {
                    parent: "chest".into(),
                    child: "head".into(),
                    translation: [0.0, 0.0, 0.2],
                    rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
                },
            ],
        )?;
    }
    Ok(())
}

#[test]
fn every_channel_decodes_in_python() {
    let dir = temp_dir("record-all");
    let path = dir.join("run.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    record(&mut rec, 25).unwrap();
    let summary = rec.finish().unwrap();
    assert_eq!(summary.message_count, 4 + 25 * PER_SAMPLE);
    check_with_python(&path, 25, 0);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_start_stamp_offsets_every_stamp() {
    let dir = temp_dir("record-stamp");
    // A fixed UNIX time.
    let path = dir.join("fixed.mcap");
    let start = 1_700_000_000_123_456_789;
    let opts = RecorderOptions {
        start_stamp: StartStamp::Nanoseconds(start),
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::create_with(&path, &opts).unwrap();
    assert_eq!(rec.start_stamp_ns(), start);
    record(&mut rec, 3).unwrap();
    rec.finish().unwrap();
    check_with_python(&path, 3, start);
    // The wall clock at creation.
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let opts = RecorderOptions {
        start_stamp: StartStamp::WallClock,
        ..RecorderOptions::default()
    };
    let rec = Recorder::create_with(dir.join("now.mcap"), &opts).unwrap();
    let after = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    assert!((before..=after).contains(&rec.start_stamp_ns()));
    // Beyond what an int32-seconds ROS stamp holds.
    let opts = RecorderOptions {
        start_stamp: StartStamp::Nanoseconds(StartStamp::LATEST_NS + 1),
        ..RecorderOptions::default()
    };
    let e = Recorder::create_with(dir.join("late.mcap"), &opts).unwrap_err();
    assert!(
        matches!(
            e,
            RecordError::InvalidOption {
                name: "start_stamp",
                ..
            }
        ),
        "{e}"
    );
    assert!(
        !dir.join("late.mcap").exists(),
        "a rejected option creates no file"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_dropped_recorder_leaves_a_valid_file() {
    let dir = temp_dir("record-drop");
    let path = dir.join("interrupted.mcap");
    {
        let mut rec = Recorder::create(&path).unwrap();
        record(&mut rec, 3).unwrap();
        // Dropped here without finish(), as on an error path.
    }
    check_with_python(&path, 3, 0);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_existing_file_is_never_clobbered_unless_asked() {
    let dir = temp_dir("record-exists");
    let path = dir.join("p.mcap");
    std::fs::write(&path, "data\n").unwrap();
    let e = Recorder::create(&path).unwrap_err();
    assert!(
        matches!(&e, RecordError::Exists { path: p } if p == &path),
        "{e}"
    );
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), b"data\n");
    let opts = RecorderOptions {
        overwrite: true,
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::create_with(&path, &opts).unwrap();
    record(&mut rec, 2).unwrap();
    rec.finish().unwrap();
    check_with_python(&path, 2, 0);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_unwritable_path_is_a_typed_error_naming_it() {
    let dir = temp_dir("record-bad");
    let path = dir.join("no/such/folder/run.mcap");
    let e = Recorder::create(&path).unwrap_err();
    assert!(matches!(e, RecordError::Create { .. }), "{e}");
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    // A directory is not a file either.
    let e = Recorder::create(&dir).unwrap_err();
    assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_is_a_typed_error() {
    let dir = temp_dir("record-input");
    let mut rec = Recorder::create(dir.join("x.mcap")).unwrap();
    let e = rec
        .write_joint_states(0.0, &["a", "b"], &[1.0], &[], &[])
        .unwrap_err();
    assert!(
        matches!(
            e,
            RecordError::LengthMismatch {
                what: "position",
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = rec
        .write_foot_fsr(0.0, &Foot::Left, "l_sole", &[1, 2, 3], &[])
        .unwrap_err();
    assert!(e.to_string().contains("/foot/left/fsr"), "{e}");
    let e = rec.write_robot_description(-1.0, "x").unwrap_err();
    assert!(matches!(e, RecordError::InvalidTime { .. }), "{e}");
    let e = rec.write_tf(f64::NAN, &[]).unwrap_err();
    assert!(e.to_string().contains("/tf"), "{e}");
    // Beyond an int32-seconds ROS stamp (2038).
    let e = rec.write_clock(3e9).unwrap_err();
    assert!(matches!(e, RecordError::InvalidTime { .. }), "{e}");
    // A topic keeps its type.
    let e = rec
        .write_joint_state(topics::IMU, 0.0, &["a"], &[1.0], &[], &[])
        .unwrap_err();
    assert!(
        matches!(&e, RecordError::TopicType { topic, declared, .. }
            if topic == "/imu" && declared == "sensor_msgs/msg/Imu"),
        "{e}"
    );
    rec.finish().unwrap();
    for (name, opts) in [
        (
            "chunk_duration",
            RecorderOptions {
                chunk_duration: 0.0,
                ..RecorderOptions::default()
            },
        ),
        (
            "chunk_duration",
            RecorderOptions {
                chunk_duration: f64::NAN,
                ..RecorderOptions::default()
            },
        ),
        (
            "chunk_bytes",
            RecorderOptions {
                chunk_bytes: 0,
                ..RecorderOptions::default()
            },
        ),
    ] {
        let e = Recorder::create_with(dir.join("y.mcap"), &opts).unwrap_err();
        assert!(
            matches!(&e, RecordError::InvalidOption { name: n, .. } if *n == name),
            "{e}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The chunk index of a finished file: (first, last) log time [ns] of each chunk.
fn chunk_spans(path: &Path) -> Vec<(u64, u64)> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    summary
        .chunk_indexes
        .iter()
        .map(|c| (c.message_start_time, c.message_end_time))
        .collect()
}

#[test]
fn chunks_hold_at_most_the_chunk_duration() {
    let dir = temp_dir("record-chunks");
    let path = dir.join("chunks.mcap");
    let opts = RecorderOptions {
        chunk_duration: 0.01,
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::create_with(&path, &opts).unwrap();
    record(&mut rec, 100).unwrap();
    rec.finish().unwrap();
    let spans = chunk_spans(&path);
    // 0.1 s of samples at 1 ms in chunks of at most 10 ms: at least 10 chunks with messages.
    let with_messages: Vec<_> = spans.iter().filter(|(a, b)| b >= a).collect();
    assert!(with_messages.len() >= 10, "{spans:?}");
    for (a, b) in &spans {
        assert!(b - a <= 10_000_000, "a chunk spans {} ns", b - a);
    }
    // Samples are not split: each chunk ends with a whole sample (13 messages per 1 ms stamp).
    check_with_python(&path, 100, 0);
    std::fs::remove_dir_all(dir).unwrap();
}

/// Counts what a streaming reader gets from a file cut anywhere, up to the error at the cut:
/// prints `messages N last_clock_ns T error E`.
const STREAM: &str = r#"
from mcap.records import Message, Channel
path = sys.argv[1]
n, last, err, channels = 0, -1, "none", {}
with open(path, "rb") as f:
    try:
        for r in StreamReader(f, skip_magic=False).records:
            if isinstance(r, Channel):
                channels[r.id] = r.topic
            if isinstance(r, Message):
                n += 1
                if channels.get(r.channel_id) == "/clock":
                    last = max(last, r.log_time)
    except Exception as e:
        err = type(e).__name__
print("messages", n, "last_clock_ns", last, "error", err)
"#;

fn stream(path: &Path) -> (u64, i64, String) {
    let out = python(STREAM, &[path.to_str().unwrap()]);
    let w: Vec<&str> = out.split_whitespace().collect();
    assert_eq!(w.len(), 6, "{out}");
    (
        w[1].parse().unwrap(),
        w[3].parse().unwrap(),
        w[5].to_string(),
    )
}

/// Counts the messages of a complete file through the summary-using reader; prints `messages N`.
const COMPLETE: &str = r#"
path = sys.argv[1]
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    assert reader.get_summary() is not None, "no summary"
    n = sum(1 for _ in reader.iter_decoded_messages())
    stats = reader.get_summary().statistics
    assert stats.message_count == n, (stats.message_count, n)
print("messages", n)
"#;

fn complete_count(path: &Path) -> u64 {
    let out = python(COMPLETE, &[path.to_str().unwrap()]);
    out.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// Set (to the recording's path) in the child process of [`a_recording_killed_outright_is_readable_and_recoverable`].
const KILLED_CHILD: &str = "HSL_SIM_TEST_RECORD_KILLED_CHILD";

/// A child writes 3.5 s of samples (chunks of 1 s) and is killed with SIGKILL: a streaming reader gets
/// every sample up to the last complete chunk, and `recover` turns the file into a complete one with the
/// same messages.
#[cfg(unix)]
#[test]
fn a_recording_killed_outright_is_readable_and_recoverable() {
    if let Some(path) = std::env::var_os(KILLED_CHILD) {
        let mut rec = Recorder::create(PathBuf::from(path)).unwrap();
        let mut t = 0.0;
        while t <= 3.5 {
            rec.write_clock(t).unwrap();
            rec.write_joint_states(t, &["a"], &[t], &[], &[]).unwrap();
            t += 0.01;
        }
        let me = std::process::id().to_string();
        let _ = Command::new("kill").args(["-KILL", &me]).status();
        std::thread::sleep(std::time::Duration::from_secs(60));
        unreachable!("not killed");
    }
    let dir = temp_dir("record-killed");
    let path = dir.join("killed.mcap");
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_recording_killed_outright_is_readable_and_recoverable",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(KILLED_CHILD, &path)
        .output()
        .unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(9), "{out:?}");
    let (n, last, err) = stream(&path);
    // Chunks of at most 1 s: the samples up to at least 3.5 − 1 − 0.01 s are in complete chunks.
    assert!(
        last >= 2_490_000_000,
        "last /clock {last} ns, {n} messages, {err}"
    );
    assert!(
        last < 3_500_000_000,
        "the open chunk cannot be in the file: {last}"
    );
    assert_ne!(
        err, "none",
        "a killed file has no footer: the reader stops with an error"
    );
    let out_path = dir.join("killed.recovered.mcap");
    let s = record::recover(&path, &out_path, false).unwrap();
    println!("{s}");
    assert_eq!(s.messages, n);
    let t = s.truncated.as_ref().expect("the input was not complete");
    assert_eq!(
        t.bytes_dropped,
        std::fs::metadata(&path).unwrap().len() - t.offset
    );
    assert_eq!(complete_count(&out_path), n);
    // The recovered file is complete: recovering it again changes nothing and reports it complete.
    let again = record::recover(&out_path, dir.join("again.mcap"), false).unwrap();
    assert_eq!(again.messages, n);
    assert_eq!(again.truncated, None);
    std::fs::remove_dir_all(dir).unwrap();
}

/// A finished file cut at every 1 kB: recovery never fails, keeps exactly what a streaming reader reads,
/// and keeps more the later the cut.
#[test]
fn recovery_of_a_file_cut_anywhere_keeps_every_complete_chunk() {
    let dir = temp_dir("record-cut");
    let path = dir.join("full.mcap");
    let opts = RecorderOptions {
        chunk_duration: 0.004,
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::create_with(&path, &opts).unwrap();
    record(&mut rec, 40).unwrap();
    let total = rec.finish().unwrap().message_count;
    let bytes = std::fs::read(&path).unwrap();
    let mut previous = 0;
    let mut cut_at = 1024;
    while cut_at < bytes.len() {
        let cut = dir.join("cut.mcap");
        std::fs::write(&cut, &bytes[..cut_at]).unwrap();
        let out = dir.join("cut.recovered.mcap");
        let s = record::recover(&cut, &out, true).unwrap();
        assert!(s.messages >= previous, "cut at {cut_at}: {s}");
        assert!(s.truncated.is_some(), "cut at {cut_at}: {s}");
        previous = s.messages;
        cut_at += 1024;
    }
    assert!(previous > total / 2, "{previous} of {total}");
    // One cut checked against the streaming reader.
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (n, _, _) = stream(&cut);
    let s = record::recover(&cut, dir.join("cut2.mcap"), false).unwrap();
    assert_eq!(s.messages, n);
    assert_eq!(complete_count(&dir.join("cut2.mcap")), n);
    // The complete file: everything, nothing dropped.
    let s = record::recover(&path, dir.join("copy.mcap"), false).unwrap();
    assert_eq!((s.messages, s.truncated), (total, None));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn files_that_cannot_be_recovered_are_typed_errors() {
    let dir = temp_dir("record-unrecoverable");
    let out = dir.join("out.mcap");
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let text = dir.join("text.mcap");
    std::fs::write(&text, b"this is not an mcap file at all\n").unwrap();
    for (input, what) in [(&empty, "bytes"), (&text, "bad magic"), (&dir, "directory")] {
        let e = record::recover(input, &out, false).unwrap_err();
        assert!(matches!(e, RecordError::NotMcap { .. }), "{e}");
        assert!(e.to_string().contains(what), "{e}");
        assert!(e.to_string().contains(&input.display().to_string()), "{e}");
        assert!(!out.exists());
    }
    let e = record::recover(dir.join("missing.mcap"), &out, false).unwrap_err();
    assert!(matches!(e, RecordError::Open { .. }), "{e}");
    // A good input: the output must be another, new file.
    let good = dir.join("good.mcap");
    let mut rec = Recorder::create(&good).unwrap();
    record(&mut rec, 2).unwrap();
    rec.finish().unwrap();
    let e = record::recover(&good, &good, true).unwrap_err();
    assert!(matches!(e, RecordError::SamePath { .. }), "{e}");
    std::fs::write(&out, b"keep me").unwrap();
    let e = record::recover(&good, &out, false).unwrap_err();
    assert!(matches!(e, RecordError::Exists { .. }), "{e}");
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
    // Compressed chunks (written by other tools) are refused, not silently dropped: the magic, a header
    // record and a chunk record whose compression is "zstd".
    let mut b = b"\x89MCAP0\r\n".to_vec();
    let string = |s: &str| {
        [
            (s.len() as u32).to_le_bytes().to_vec(),
            s.as_bytes().to_vec(),
        ]
        .concat()
    };
    let header = [string("ros2"), string("other")].concat();
    b.push(0x01);
    b.extend((header.len() as u64).to_le_bytes());
    b.extend(header);
    let data = [7u8; 16];
    let mut chunk = Vec::new();
    for v in [0u64, 0, 64] {
        chunk.extend(v.to_le_bytes());
    }
    chunk.extend(0u32.to_le_bytes());
    chunk.extend(string("zstd"));
    chunk.extend((data.len() as u64).to_le_bytes());
    chunk.extend(data);
    b.push(0x06);
    b.extend((chunk.len() as u64).to_le_bytes());
    b.extend(chunk);
    let zstd = dir.join("zstd.mcap");
    std::fs::write(&zstd, &b).unwrap();
    let fresh = dir.join("fresh.mcap");
    let e = record::recover(&zstd, &fresh, false).unwrap_err();
    assert!(matches!(e, RecordError::Unsupported { .. }), "{e}");
    assert!(e.to_string().contains("zstd"), "{e}");
    assert!(!fresh.exists(), "a failed recovery leaves no output");
    std::fs::remove_dir_all(dir).unwrap();
}

/// What a simulation records, checked against itself and against physics: Fig. 5 (goal against encoder)
/// from the bag, encoders quantised within half a tick of the true angle, raw counts consistent with SI,
/// the weight on the FSRs, the centre of pressure, REP-145 covariances from the configuration.
const SIM_CHECK: &str = r#"
import json, math
path, cfg = sys.argv[1], json.loads(sys.argv[2])
tick = 2 * math.pi / 4096
topics = {}
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, m in reader.iter_decoded_messages():
        if hasattr(m, "header"):
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == message.log_time, channel.topic
        topics.setdefault(channel.topic, []).append((message.log_time, m))
clock = [t for t, _ in topics["/clock"]]
assert clock == sorted(clock) and clock[0] == 0, clock[:3]
assert all(m.clock.sec * 10**9 + m.clock.nanosec == t for t, m in topics["/clock"])
period = round(cfg["record_period"] * 1e9)
assert all(b - a == period for a, b in zip(clock, clock[1:])), "samples every record period"
for topic in ["/joint_states", "/encoders", "/servo/present", "/imu", "/imu/raw", "/imu/truth", "/tf",
              "/foot/right/wrench", "/foot/left/fsr", "/foot/right/cop"]:
    assert [t for t, _ in topics[topic]] == clock, topic
names = list(topics["/joint_states"][0][1].name)
assert len(names) == 20
# Fig. 5 from the bag: the goal in effect and the encoder at every sample stamp, per joint.
goal_at = {}
for t, m in topics["/joint_commands"]:
    assert list(m.name) == names
    goal_at.setdefault(t, m)  # the first at a stamp: the goals in effect over the step that ended there
encoders = {t: m for t, m in topics["/encoders"]}
truth = {t: m for t, m in topics["/joint_states"]}
present = {t: m for t, m in topics["/servo/present"]}
worst_tracking, worst_quant = 0.0, 0.0
for t in clock:
    g, e, q, p = goal_at[t], encoders[t], truth[t], present[t]
    for j, name in enumerate(names):
        c, o, d = cfg["tick_maps"][name]
        assert e.position[j] == (p.position[j] - c - o) * tick * d, (name, e.position[j], p.position[j])
        assert p.position[j] == int(p.position[j])
        worst_quant = max(worst_quant, abs(e.position[j] - q.position[j]) - abs(q.velocity[j]) * cfg["dt"])
        worst_tracking = max(worst_tracking, abs(g.position[j] - e.position[j]))
        assert abs(e.velocity[j] - p.velocity[j] * cfg["speed_unit"][name] * d) < 1e-12
# The encoder is the true angle rounded to a tick, read at the firmware tick at the start of the step: within
# half a tick plus the motion over the step (|v| dt, and 1e-5 rad for the velocity's change over it).
assert worst_quant <= 0.5 * tick + 1e-5, worst_quant
# The squat's commanded knee travel: the goals moved, and the encoders followed within 0.1 rad.
knee = names.index("r_knee")
gk = [goal_at[t].position[knee] for t in clock]
assert max(gk) - min(gk) > 0.05, (min(gk), max(gk))
assert worst_tracking < 0.1, worst_tracking
# The writes: the squat's P gain at attach, then goal changes stamped at the steps they were written.
writes = topics["/servo/command"]
first = {s.name: {v.key: int(v.value) for v in s.values} for s in writes[0][1].status}
assert writes[0][0] == 0 and len(first) == 20 and first["r_knee"]["p_gain"] == 128, first["r_knee"]
assert first["r_knee"]["torque_enable"] == 1 and first["r_knee"]["goal_position"] == 2048, first["r_knee"]
later = [t for t, m in writes[1:]]
assert len(later) > 10 and any(t % period for t in later), "written between samples, stamped when written"
for t, m in writes[1:]:
    for s in m.status:
        assert [v.key for v in s.values] == ["goal_position"], s
        assert s.hardware_id == "dynamixel:%d" % cfg["ids"][s.name]
# Every write is also a /joint_commands at its stamp, with the written goal.
commands = {}
for t, m in topics["/joint_commands"]:
    commands.setdefault(t, []).append(m)
for t, m in writes[1:]:
    for s in m.status:
        j = names.index(s.name)
        c, o, d = cfg["tick_maps"][s.name]
        goal = (int(s.values[0].value) - c - o) * tick * d
        assert commands[t][-1].position[j] == goal, (t, s.name)
# The IMU: REP-145 (no orientation), covariances from the configured noise, raw counts consistent.
for t, m in topics["/imu"]:
    assert m.orientation_covariance[0] == -1.0
    assert m.angular_velocity_covariance[0] == cfg["gyro_var"] == m.angular_velocity_covariance[8]
    assert m.linear_acceleration_covariance[4] == cfg["accel_var"]
raw = {t: m for t, m in topics["/imu/raw"]}
for t, m in topics["/imu"]:
    r = raw[t].position
    az = 512 + cfg["accel_counts_per_unit"] * m.linear_acceleration.z
    assert abs(r[5] - min(1023, max(0, round(az)))) <= 1, (r[5], az)
truth_imu = topics["/imu/truth"][-1][1]
assert abs(truth_imu.orientation.w) > 0.99 and abs(truth_imu.linear_acceleration.z - 9.81) < 1.5
# The feet: the FSR forces carry the true normal force, the weight is on the feet, the COP is under them.
weight = cfg["mass"] * 9.80665
for t in clock[len(clock) // 2:]:
    fz = 0.0
    for side in ("right", "left"):
        w = dict(topics["/foot/%s/wrench" % side])[t].wrench
        fsr = dict(topics["/foot/%s/fsr" % side])[t]
        assert list(fsr.name) == ["fsr1", "fsr2", "fsr3", "fsr4"]
        assert all(abs(c - round(1000 * f)) <= 1 for c, f in zip(fsr.position, fsr.effort))
        assert abs(sum(fsr.effort) - w.force.z) < 0.02 * weight + 0.5, (side, sum(fsr.effort), w.force.z)
        cop = dict(topics["/foot/%s/cop" % side])[t].point
        true_cop = (-w.torque.y / w.force.z, w.torque.x / w.force.z)
        assert abs(cop.x - true_cop[0]) < 0.01 and abs(cop.y - true_cop[1]) < 0.01, (side, cop, true_cop)
        assert -0.09 < cop.x < 0.09 and -0.06 < cop.y < 0.06, (side, cop)
        fz += w.force.z
    assert abs(fz - weight) < 0.1 * weight, (fz, weight)
print("samples", len(clock), "writes", len(writes), "worst tracking", worst_tracking, "quantisation", worst_quant)
"#;

#[test]
fn a_simulated_squat_records_commands_encoders_raw_counts_and_cop() {
    use hsl_sim::scenario::{Scenario, ScenarioKind};
    let dir = temp_dir("record-sim");
    let path = dir.join("squat.mcap");
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut sim = Sim::new(model.clone(), 7).unwrap();
    let mut squat = Scenario::new(ScenarioKind::Squat, &model).unwrap();
    squat.configure(&mut sim).unwrap();
    // 100 Hz.
    sim.attach_recorder(Recorder::create(&path).unwrap(), 10)
        .unwrap();
    let n = model.num_joints();
    for _ in 0..1500 {
        let g = squat.goals(sim.time(), n).unwrap();
        sim.set_goals_rad(&g).unwrap();
        sim.step(1).unwrap();
    }
    let summary = sim.detach_recorder().unwrap().finish().unwrap();
    println!("{} messages", summary.message_count);
    let cfg = &model.config;
    let imu = &cfg.sensor.imu;
    let joints: Vec<&str> = model.joint_names().collect();
    let json_map = |f: &dyn Fn(usize) -> String| {
        let items: Vec<String> = joints
            .iter()
            .enumerate()
            .map(|(i, name)| format!("\"{name}\": {}", f(i)))
            .collect();
        format!("{{{}}}", items.join(", "))
    };
    let tick_maps = json_map(&|i| {
        let m = sim.servo(i).unwrap().params().tick_map;
        format!(
            "[{}, {}, {}]",
            m.center_ticks, m.zero_offset_ticks, m.direction
        )
    });
    let speed_units = json_map(&|i| format!("{:e}", sim.servo(i).unwrap().params().speed_unit));
    let ids = json_map(&|i| model.joint_params[i].id.to_string());
    let (gyro_std, accel_std) = if model.options.sensor_noise {
        (imu.gyro_noise_std, imu.accel_noise_std)
    } else {
        (0.0, 0.0)
    };
    let cfg_json = format!(
        "{{\"record_period\": 0.01, \"dt\": {}, \"tick_maps\": {tick_maps}, \"speed_unit\": {speed_units}, \
         \"ids\": {ids}, \"gyro_var\": {:e}, \"accel_var\": {:e}, \"accel_counts_per_unit\": {}, \"mass\": {}}}",
        model.options.dt,
        gyro_std * gyro_std,
        accel_std * accel_std,
        imu.accel_counts_per_unit,
        sim.model()
            .description
            .bodies
            .iter()
            .map(|b| b.mass)
            .sum::<f64>(),
    );
    let out = python(SIM_CHECK, &[path.to_str().unwrap(), &cfg_json]);
    println!("{}", out.trim());
    // The example that draws Fig. 5 from a bag runs on it and reports the knee's tracking.
    let png = dir.join("fig5.png");
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/fig5_from_bag.py"
    );
    let out = Command::new("python3")
        .arg(example)
        .arg(&path)
        .arg("--out")
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let knee = stdout
        .lines()
        .find(|l| l.starts_with("r_knee "))
        .expect("a line per joint");
    assert!(knee.contains(" rms 0.0"), "{knee}");
    assert!(stdout.contains("151 samples"), "{stdout}");
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    std::fs::remove_dir_all(dir).unwrap();
}

/// A reset restarts the simulation time; the recording's time keeps running.
#[test]
fn stamps_never_run_backwards_across_a_reset() {
    let dir = temp_dir("record-reset");
    let path = dir.join("reset.mcap");
    let mut sim = Sim::builtin(0).unwrap();
    sim.attach_recorder(Recorder::create(&path).unwrap(), 10)
        .unwrap();
    sim.step(50).unwrap();
    sim.reset(1).unwrap();
    sim.step(50).unwrap();
    sim.detach_recorder().unwrap().finish().unwrap();
    let out = python(
        r#"
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    clock = [m.log_time for _, c, m in reader.iter_messages(topics=["/clock"])]
assert clock == sorted(clock), clock
assert clock[-1] == 100 * 10**6, clock
print(len(clock), "clock messages")
"#,
        &[path.to_str().unwrap()],
    );
    println!("{}", out.trim());
    std::fs::remove_dir_all(dir).unwrap();
}

/// Set (to the recording's path) in the child process of
/// [`a_write_failing_mid_run_is_a_typed_error_naming_the_path`].
const FULL_DISK_CHILD: &str = "HSL_SIM_TEST_RECORD_FULL_DISK_CHILD";

/// Runs in a child process whose file-size limit (`ulimit -f`, with SIGXFSZ ignored so that the
/// write returns EFBIG instead of killing the process) is reached mid-run, as a full disk would be.
#[cfg(unix)]
#[test]
fn a_write_failing_mid_run_is_a_typed_error_naming_the_path() {
    if let Some(path) = std::env::var_os(FULL_DISK_CHILD) {
        let path = PathBuf::from(path);
        // The header, schemas and channels fit under the limit ...
        let mut rec = Recorder::create(&path).unwrap();
        // ... the messages do not.
        let e = (0..100_000)
            .find_map(|_| record(&mut rec, 1).err())
            .expect("no write failed under the file-size limit");
        assert!(rec.message_count() > 0, "failed before any message: {e}");
        match &e {
            RecordError::Write {
                path: p,
                topic,
                source: mcap::McapError::Io(io),
            } => {
                assert_eq!(p, &path);
                assert!(topic.starts_with('/') || topic == "<flush>", "{e}");
                assert_eq!(io.kind(), std::io::ErrorKind::FileTooLarge, "{e}");
            }
            other => panic!("not a Write I/O error: {other:?}"),
        }
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        println!("CHILD-OK after {} messages: {e}", rec.message_count());
        return;
    }
    let dir = temp_dir("record-full");
    let path = dir.join("full.mcap");
    let out = Command::new("sh")
        .arg("-c")
        .arg(r#"trap '' XFSZ; ulimit -f 256 && exec "$0" "$@""#)
        .arg(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_write_failing_mid_run_is_a_typed_error_naming_the_path",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(FULL_DISK_CHILD, &path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(
        stdout.contains("CHILD-OK"),
        "child did not run:\n{stdout}\n{stderr}"
    );
    println!(
        "{}",
        stdout.lines().find(|l| l.contains("CHILD-OK")).unwrap()
    );
    // The file stopped at the limit (256 blocks of 512 or 1024 bytes).
    let len = std::fs::metadata(&path).unwrap().len();
    assert!((64 * 1024..=256 * 1024).contains(&len), "{len} bytes");
    std::fs::remove_dir_all(dir).unwrap();
}
