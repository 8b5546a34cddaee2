//! Recordings read back by the Python `mcap` and `mcap-ros2-support` packages (what Foxglove and rosbag2's
//! tooling use), decoding every message.

use std::path::{Path, PathBuf};
use std::process::Command;

use hsl_sim::record::{Foot, ImuSample, RecordError, Recorder, TransformRecord};

/// A fresh folder under the system temp dir for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hsl-sim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CHECK: &str = r#"
import sys
try:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as e:
    print(f"missing python package ({e}): pip install mcap mcap-ros2-support")
    sys.exit(3)

path, steps = sys.argv[1], int(sys.argv[2])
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
    count = {}
    for schema, channel, message, m in reader.iter_decoded_messages():
        t = channel.topic
        count[t] = count.get(t, 0) + 1
        k = count[t] - 1
        assert message.log_time == message.publish_time
        if t == "/joint_states":
            assert list(m.name) == ["r_knee", "l_knee", "head_pan"], m.name
            assert list(m.position) == [0.1 * k, -0.2, 0.3], m.position
            assert list(m.velocity) == [1.0, 2.0, 3.0]
            assert len(m.effort) == 0
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == message.log_time
            assert message.log_time == round((1.5 + 0.001 * k) * 1e9), message.log_time
        elif t == "/imu":
            o = m.orientation
            assert (o.x, o.y, o.z, o.w) == (0.1, 0.2, 0.3, 0.9), o
            assert m.header.frame_id == "imu"
            assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == (0.01, -0.02, 0.5)
            assert m.linear_acceleration.z == 9.80665
            assert m.orientation_covariance[0] == -1.0 and m.linear_acceleration_covariance[8] == 0.04
        elif t in ("/foot/right/wrench", "/foot/left/wrench"):
            right = t == "/foot/right/wrench"
            assert m.header.frame_id == ("r_sole" if right else "l_sole")
            assert m.wrench.force.z == (32.5 if right else 31.0), m.wrench.force
            assert (m.wrench.torque.x, m.wrench.torque.y) == (0.25, -0.5)
        elif t in ("/foot/right/fsr", "/foot/left/fsr"):
            assert list(m.data) == ([8000, 9000, 7000, 65535] if t == "/foot/right/fsr" else [1, 2, 3, 4]), m.data
            assert m.layout.dim[0].label == "fsr" and m.layout.dim[0].size == 4
        elif t == "/tf":
            assert [(x.header.frame_id, x.child_frame_id) for x in m.transforms] == [("world", "chest"), ("chest", "head")]
            r = m.transforms[0].transform.rotation
            assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, 0.6, 0.8), r
            assert m.transforms[0].transform.translation.z == 0.5126
        elif t == "/tf_static":
            assert [(x.header.frame_id, x.child_frame_id) for x in m.transforms] == [("chest", "imu")]
        elif t == "/robot_description":
            assert m.data == "<robot name=\"mrl_hsl\">ünïcode</robot>", m.data
        else:
            raise AssertionError(f"unexpected topic {t}")
    expected = {"/joint_states": steps, "/imu": steps, "/foot/right/wrench": steps, "/foot/left/wrench": steps,
                "/foot/right/fsr": steps, "/foot/left/fsr": steps, "/tf": steps, "/tf_static": 1,
                "/robot_description": 1}
    assert count == expected, count
print("decoded", sum(count.values()), "messages")
"#;

/// Runs the Python check on `path`; fails with the install hint when the packages are missing.
fn check_with_python(path: &Path, steps: usize) {
    let out = Command::new("python3")
        .arg("-c")
        .arg(CHECK)
        .arg(path)
        .arg(steps.to_string())
        .output()
        .expect("python3 must be on PATH for this test (pip install mcap mcap-ros2-support)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() != Some(3),
        "the Python packages are missing: pip install mcap mcap-ros2-support\n{stdout}{stderr}"
    );
    assert!(
        out.status.success(),
        "python check failed:\n{stdout}\n{stderr}"
    );
    println!("{}", stdout.trim());
}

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
    for k in 0..steps {
        let t = 1.5 + 0.001 * k as f64;
        rec.write_joint_states(
            t,
            &["r_knee", "l_knee", "head_pan"],
            &[0.1 * k as f64, -0.2, 0.3],
            &[1.0, 2.0, 3.0],
            &[],
        )?;
        let mut imu = ImuSample::new(
            "imu",
            [0.1, 0.2, 0.3, 0.9],
            [0.01, -0.02, 0.5],
            [0.0, 0.0, 9.80665],
        );
        imu.orientation_covariance[0] = -1.0;
        imu.linear_acceleration_covariance[8] = 0.04;
        rec.write_imu(t, &imu)?;
        rec.write_foot_wrench(
            t,
            Foot::Right,
            "r_sole",
            [0.0, 0.0, 32.5],
            [0.25, -0.5, 0.0],
        )?;
        rec.write_foot_wrench(t, Foot::Left, "l_sole", [0.0, 0.0, 31.0], [0.25, -0.5, 0.0])?;
        rec.write_foot_fsr(t, Foot::Right, &[8000, 9000, 7000, 65535])?;
        rec.write_foot_fsr(t, Foot::Left, &[1, 2, 3, 4])?;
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
    assert_eq!(summary.message_count, 2 + 25 * 7);
    check_with_python(&path, 25);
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
    check_with_python(&path, 3);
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
    let e = rec.write_robot_description(-1.0, "x").unwrap_err();
    assert!(matches!(e, RecordError::InvalidTime { .. }), "{e}");
    let e = rec.write_tf(f64::NAN, &[]).unwrap_err();
    assert!(e.to_string().contains("/tf"), "{e}");
    rec.finish().unwrap();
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
                assert!(topic.starts_with('/'), "{e}");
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
