//! `hsl-sim serve` with real clients: the official ROBOTIS `dynamixel-sdk` 4.1.0 from PyPI (unmodified, the
//! test suite's venv) over the pseudo-terminal and over TCP, in Protocol 1.0 and 2.0; and the binary's
//! handling of signals, bad flags, busy paths and clients that leave mid-packet.
#![cfg(unix)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use hsl_dxl::{Access, Device, Model, NoBackend, Protocol, Range};

const CLIENT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/bus_sdk/sdk_client.py");

fn temp_dir(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("hsl-bus-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A running `hsl-sim serve` and where it listens (`pty:/dev/pts/N` or `tcp:127.0.0.1:PORT`).
struct Server {
    child: Child,
    at: String,
    stdout: BufReader<std::process::ChildStdout>,
}

fn serve(args: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsl-sim"))
        .arg("serve")
        .args(["--exact-sensors"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut at = None;
    for _ in 0..5 {
        let mut line = String::new();
        if stdout.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(rest) = line.trim().strip_prefix("listening on ") {
            at = Some(match rest.strip_prefix("TCP ") {
                Some(addr) => format!("tcp:{addr}"),
                None => format!("pty:{}", rest.split(' ').next().unwrap()),
            });
            break;
        }
    }
    let Some(at) = at else {
        let _ = child.kill();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        panic!("the server did not start: {err}");
    };
    Server { child, at, stdout }
}

impl Server {
    /// SIGINT, then the exit code and the rest of standard output and standard error.
    fn interrupt(mut self) -> (Option<i32>, String, String) {
        let pid = self.child.id().to_string();
        assert!(
            Command::new("kill")
                .args(["-INT", &pid])
                .status()
                .unwrap()
                .success()
        );
        let status = self.child.wait().unwrap();
        let mut out = String::new();
        self.stdout.read_to_string(&mut out).unwrap();
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        (status.code(), out, err)
    }
}

/// The SDK client's plan: every servo's ID and model number, and a write of every writable register of one
/// device per model (the MX-64 ID 6, MX-106 ID 18, MX-28 ID 20, the CM730, the left foot board), each with a
/// value the firmware accepts (computed on hsl-dxl's table of that model, in address order, so that the 2.0
/// EEPROM comes before the torque enable that locks it).
fn plan(protocol: Protocol, dir: &Path) -> PathBuf {
    let config = hsl_sim::RobotConfig::builtin();
    let mut servos = Vec::new();
    for j in &config.joints {
        let m = Model::servo(&j.servo, protocol).unwrap();
        servos.push(format!("\"{}\": {}", j.id, m.spec().model_number));
    }
    let mut regs = Vec::new();
    let sweep = [
        (6, Model::servo("MX-64", protocol).unwrap()),
        (18, Model::servo("MX-106", protocol).unwrap()),
        (20, Model::servo("MX-28", protocol).unwrap()),
        (200, Model::Cm730),
        (112, Model::Fsr),
    ];
    // The boards run 1.0 firmware and are silent on a 2.0 bus (as the real boards): there only the servos are
    // swept.
    let sweep = match protocol {
        Protocol::V1 => &sweep[..],
        Protocol::V2 => &sweep[..3],
    };
    let skip = [
        "id",
        "status_return_level",
        "lock",
        "dxl_power",
        "bus_watchdog",
        // The MX-64/106 1.0 `current` is writable in the e-Manual's table but a measurement: the simulation's.
        "current",
    ];
    for &(id, model) in sweep {
        let mut d = Device::with_id(model, id).unwrap();
        let fields: Vec<_> = d.table().spec().fields().to_vec();
        for f in fields {
            // Indirect data bytes write wherever the (swept) indirect addresses point: hsl-dxl's tests cover them.
            if f.access != Access::RW
                || skip.contains(&f.name)
                || f.name.starts_with("indirect_data")
            {
                continue;
            }
            let cur = d.table().value(f);
            let (lo, hi) = d.range_of(f);
            let candidates: Vec<i64> = match f.range {
                Range::OneOf(set) => set.iter().copied().filter(|&v| v != cur).collect(),
                _ => [cur + 1, cur - 1]
                    .into_iter()
                    .filter(|v| (lo..=hi).contains(v))
                    .collect(),
            };
            let Some(v) = candidates
                .into_iter()
                .find(|&v| d.clone().write_named(f.name, v, &mut NoBackend).is_ok())
            else {
                panic!("{}: no value to write to {}", model.spec().name, f.name);
            };
            d.write_named(f.name, v, &mut NoBackend).unwrap();
            let raw = v & ((1i64 << (8 * u32::from(f.size))) - 1);
            regs.push(format!("[{id}, {}, {}, {raw}]", f.address, f.size));
        }
    }
    assert!(regs.len() > 40, "{} registers", regs.len());
    let path = dir.join(format!("plan-{protocol:?}.json"));
    std::fs::write(
        &path,
        format!(
            "{{\"servos\": {{{}}}, \"registers\": [{}]}}",
            servos.join(", "),
            regs.join(", ")
        ),
    )
    .unwrap();
    path
}

/// Runs the SDK client against `at`; panics with its output if a check failed.
fn sdk_client(at: &str, protocol: Protocol, dir: &Path) -> String {
    let plan = plan(protocol, dir);
    let p = match protocol {
        Protocol::V1 => "1",
        Protocol::V2 => "2",
    };
    let out = Command::new("python3")
        .args([CLIENT, at, p, plan.to_str().unwrap()])
        .output()
        .expect("python3 must be on PATH for this test (the venv of scripts/test.sh)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        out.status.code(),
        Some(3),
        "{stdout}: pip install -r requirements-test.txt (dynamixel-sdk==4.1.0)"
    );
    assert!(
        out.status.success(),
        "the dynamixel-sdk client failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("all checks passed"), "{stdout}");
    stdout
}

#[test]
fn sdk_protocol_1_over_the_pty_link() {
    let dir = temp_dir("sdk1-pty");
    let link = dir.join("ttyUSB0");
    let server = serve(&["--pty", "--link", link.to_str().unwrap()]);
    assert!(server.at.starts_with("pty:/dev/pts/"), "{}", server.at);
    assert!(std::fs::read_link(&link).is_ok());
    sdk_client(&format!("pty:{}", link.display()), Protocol::V1, &dir);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    assert!(out.contains("missed deadlines"), "{out}");
    assert!(!link.exists(), "the link is removed at the end");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sdk_protocol_2_over_tcp() {
    let dir = temp_dir("sdk2-tcp");
    let server = serve(&["--tcp", "0", "--protocol", "2"]);
    assert!(server.at.starts_with("tcp:127.0.0.1:"), "{}", server.at);
    sdk_client(&server.at, Protocol::V2, &dir);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sdk_protocol_1_over_tcp_with_a_recording_finished_by_sigint() {
    let dir = temp_dir("sdk1-tcp");
    let rec = dir.join("served.mcap");
    let server = serve(&["--tcp", "0", "--record", rec.to_str().unwrap()]);
    sdk_client(&server.at, Protocol::V1, &dir);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    assert!(out.contains("recording"), "{out}");
    // 60 lockstep cycles of 8 ms: the recording is complete (the MCAP footer magic) and non-trivial.
    let bytes = std::fs::read(&rec).unwrap();
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
    assert_eq!(&bytes[bytes.len() - 8..], b"\x89MCAP0\r\n");
    // /bus/packets: one message per instruction packet received and per status packet sent, as the report
    // counts them (the SDK sends no malformed packet).
    let counts = Command::new("python3")
        .args([
            "-c",
            "import sys\nfrom mcap.reader import make_reader\nfrom mcap_ros2.decoder import DecoderFactory\n\
             r = make_reader(open(sys.argv[1], 'rb'), decoder_factories=[DecoderFactory()])\n\
             n = [0, 0]\nfor _, _, _, m in r.iter_decoded_messages(topics=['/bus/packets']): n[m.direction] += 1\n\
             print(f'{n[0]} instructions, {n[1]} status packets')",
            rec.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let counts = String::from_utf8_lossy(&counts.stdout).trim().to_string();
    assert!(counts.ends_with("status packets"), "{counts}");
    assert!(
        out.contains(&format!("bus                {counts}")),
        "{counts}\n{out}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sdk_protocol_2_over_the_pty() {
    let dir = temp_dir("sdk2-pty");
    let server = serve(&["--protocol", "2"]);
    sdk_client(&server.at, Protocol::V2, &dir);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

fn ping_v1(id: u8) -> Vec<u8> {
    hsl_dxl::InstructionPacket::new(id, hsl_dxl::code::PING, vec![])
        .encode(Protocol::V1)
        .unwrap()
}

#[test]
fn a_client_that_leaves_mid_packet_loses_only_that_packet_and_a_second_client_is_refused() {
    let server = serve(&["--tcp", "0"]);
    let addr = server.at.strip_prefix("tcp:").unwrap().to_string();
    {
        let mut a = TcpStream::connect(&addr).unwrap();
        a.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        // A second client while the first is connected is refused (closed at once).
        let mut b = TcpStream::connect(&addr).unwrap();
        b.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut buf = [0u8; 16];
        a.write_all(&ping_v1(200)).unwrap();
        a.read_exact(&mut buf[..6]).unwrap();
        assert_eq!(buf[..6], [0xFF, 0xFF, 200, 2, 0, !(200u8 + 2)]);
        assert_eq!(
            b.read(&mut buf).unwrap_or(0),
            0,
            "the second client is closed"
        );
        // Half a packet, then gone.
        a.write_all(&ping_v1(1)[..3]).unwrap();
    }
    std::thread::sleep(Duration::from_millis(200));
    let mut c = TcpStream::connect(&addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    c.write_all(&ping_v1(1)).unwrap();
    let mut buf = [0u8; 6];
    c.read_exact(&mut buf).unwrap();
    assert_eq!(buf, [0xFF, 0xFF, 1, 2, 0, !3u8]);
    drop(c);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    assert!(err.contains("refused"), "{err}");
    assert!(
        err.contains("left in the middle of a packet: 3 bytes dropped"),
        "{err}"
    );
    assert!(out.contains("2 instructions"), "{out}");
}

/// `--mute-id` and `--corrupt-status` through the binary: the muted servo times out, the others answer with a
/// checksum that fails the client's check; the report counts them.
#[test]
fn serve_injects_the_faults_of_its_flags() {
    let server = serve(&[
        "--tcp",
        "0",
        "--mute-id",
        "5",
        "--corrupt-status",
        "1",
        "--fault-seed",
        "3",
    ]);
    let addr = server.at.strip_prefix("tcp:").unwrap().to_string();
    let mut c = TcpStream::connect(&addr).unwrap();
    c.set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    let mut buf = [0u8; 6];
    c.write_all(&ping_v1(5)).unwrap();
    assert!(c.read(&mut buf).is_err(), "the muted servo 5 is silent");
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    c.write_all(&ping_v1(6)).unwrap();
    c.read_exact(&mut buf).unwrap();
    let mut parser = hsl_dxl::Parser::new(Protocol::V1, hsl_dxl::Direction::ToHost);
    parser.push(&buf);
    assert!(
        matches!(
            parser.next_frame(),
            Some(hsl_dxl::Frame::Corrupt { id: 6, .. })
        ),
        "{buf:02x?}"
    );
    drop(c);
    let (code, out, err) = server.interrupt();
    assert_eq!(code, Some(130), "{out}\n{err}");
    assert!(
        out.contains("0 status packets lost, 1 corrupted, 1 servos muted"),
        "{out}"
    );
}

fn serve_fails(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hsl-sim"))
        .arg("serve")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_flags_busy_ports_and_paths_are_clear_errors() {
    let (code, err) = serve_fails(&["--pty", "--tcp", "5000"]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = serve_fails(&["--protocol", "3"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--protocol"), "{err}");
    let (code, err) = serve_fails(&["--realtime", "--cycle-steps", "4"]);
    assert_eq!(code, Some(2), "{err}");
    // Fault flags: a probability outside [0, 1], an overload without its time, a bad cycle, an ID that is no
    // servo, the power off where no client can switch it on.
    for (args, flag, code) in [
        (&["--drop-status", "1.5"][..], "--drop-status", 2),
        (&["--corrupt-status=-0.1"], "--corrupt-status", 2),
        (&["--overload-id", "5"], "--overload-id", 2),
        (&["--mute-id", "5@cx"], "--mute-id", 2),
        (&["--mute-id", "42"], "--mute-id", 1),
        (&["--overload-id", "200@1"], "--overload-id", 1),
        (&["--overload-clear", "5@1"], "--overload-clear", 1),
        (
            &["--overload-id", "5@2", "--overload-clear", "5@1"],
            "--overload-clear",
            1,
        ),
        (
            &["--dxl-power-off", "--protocol", "2"],
            "--dxl-power-off",
            1,
        ),
    ] {
        let (got, err) = serve_fails(&[&["--tcp", "0"][..], args].concat());
        assert_eq!(got, Some(code), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
    }
    let (_, err) = serve_fails(&["--tcp", "0", "--mute-id", "42"]);
    assert!(err.contains("ID 42 is not a servo"), "{err}");
    // A link path that is a file of someone else's: refused, and the file is left alone.
    let dir = temp_dir("busy");
    let file = dir.join("ttyUSB0");
    std::fs::write(&file, b"mine").unwrap();
    let (code, err) = serve_fails(&["--link", file.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("path is in use") && err.contains("ttyUSB0"),
        "{err}"
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"mine");
    // A TCP port in use.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port().to_string();
    let (code, err) = serve_fails(&["--tcp", &port]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains(&format!("bind TCP 127.0.0.1:{port}")), "{err}");
    // An existing recording is never clobbered.
    let rec = dir.join("old.mcap");
    std::fs::write(&rec, b"old").unwrap();
    let (code, err) = serve_fails(&["--tcp", "0", "--record", rec.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(std::fs::read(&rec).unwrap(), b"old");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Real time: the simulation waits for the robot code (its clock starts at the client's first byte), then runs
/// on the wall clock: 1 s of simulated time takes 1 s of wall time after the client connected, not from the
/// server's start (where a limp robot would fall before its code came).
#[test]
fn real_time_starts_with_the_clients_first_byte_and_keeps_to_the_wall_clock() {
    let mut server = serve(&["--tcp", "0", "--realtime", "--seconds", "1"]);
    let addr = server.at.strip_prefix("tcp:").unwrap().to_string();
    std::thread::sleep(Duration::from_millis(700));
    let mut c = TcpStream::connect(&addr).unwrap();
    c.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let ping = [0xFF, 0xFF, 1, 2, 1, !(1u8 + 2 + 1)];
    let began = std::time::Instant::now();
    let mut answered = 0;
    // PING every 8 ms until the server ends (1 s of simulated time).
    while began.elapsed() < Duration::from_secs(10) {
        if c.write_all(&ping).is_err() {
            break;
        }
        let mut status = [0u8; 6];
        match c.read_exact(&mut status) {
            Ok(()) => answered += 1,
            Err(_) => break,
        }
        std::thread::sleep(Duration::from_millis(8));
    }
    let client_wall = began.elapsed().as_secs_f64();
    let mut rest = String::new();
    let _ = server.stdout.read_to_string(&mut rest);
    let _ = server.child.wait();
    let field = |name: &str| -> f64 {
        let line = rest
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{rest}"));
        line[name.len()..]
            .trim()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (sim, wall) = (field("simulated time"), field("wall time"));
    println!(
        "{answered} pings answered in {client_wall:.3} s; server: {sim} s simulated, {wall} s wall"
    );
    assert!((sim - 1.0).abs() < 1e-9, "{rest}");
    // The server's wall time includes the 0.7 s before the client; the simulation's second came after it.
    assert!(wall >= 1.0 + 0.6, "{rest}");
    assert!(
        (0.9..=1.6).contains(&client_wall),
        "the client saw {client_wall:.3} s\n{rest}"
    );
    assert!(answered > 30, "{answered}\n{rest}");
}
