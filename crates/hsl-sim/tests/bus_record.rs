//! The bus's traffic in the MCAP recording: a scripted client's packets and the bus's answers on
//! `/bus/packets`, decoded with python's `mcap` and `mcap-ros2-support` packages (a public reader), byte for
//! byte and in order.

use std::path::PathBuf;
use std::process::Command;

use hsl_dxl::{InstructionPacket, Protocol, code};
use hsl_sim::bus::{BusOptions, Cycle, FaultOptions, SimBus, TimeMode};
use hsl_sim::{Recorder, Sim};

const DECODE: &str = r#"
import sys
try:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as e:
    print(f"missing python package ({e}): pip install mcap mcap-ros2-support")
    sys.exit(3)
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    rows = []
    for schema, channel, message, msg in reader.iter_decoded_messages(topics=["/bus/packets"]):
        assert schema.name == "hsl_msgs/msg/BusPacket", schema.name
        stamp = msg.stamp.sec * 10**9 + msg.stamp.nanosec
        assert stamp == message.log_time, (stamp, message.log_time)
        assert msg.wall_time > 1.6e9, msg.wall_time
        rows.append((message.sequence, msg.direction, msg.protocol, bytes(msg.data).hex(), stamp))
rows.sort()
for seq, d, p, data, stamp in rows:
    print(["rx", "tx"][d], p, data, stamp)
"#;

fn decode(path: &PathBuf) -> Vec<(String, u8, Vec<u8>, u64)> {
    let script = path.with_extension("py");
    std::fs::write(&script, DECODE).unwrap();
    let out = Command::new("python3")
        .arg(&script)
        .arg(path)
        .output()
        .expect("python3 must be on PATH for this test (pip install mcap mcap-ros2-support)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(3), "{stdout}");
    assert!(out.status.success(), "decoding failed:\n{stdout}\n{stderr}");
    stdout
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(' ').collect();
            let bytes = (0..f[2].len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&f[2][i..i + 2], 16).unwrap())
                .collect();
            (
                f[0].to_string(),
                f[1].parse().unwrap(),
                bytes,
                f[3].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_recording_holds_every_packet_received_and_sent_in_order() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("hsl-sim-bus-record");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bus.mcap");
    let mut sim = Sim::builtin(0).unwrap();
    let mut bus = SimBus::new(
        &mut sim,
        BusOptions {
            time: TimeMode::Lockstep {
                steps: 8,
                cycle: Cycle::SyncWrite,
            },
            // Some status packets lost: the recording holds what went on the wire.
            faults: FaultOptions {
                seed: 4,
                drop_status: 0.3,
                ..FaultOptions::default()
            },
            ..BusOptions::default()
        },
    )
    .unwrap();
    sim.attach_recorder(Recorder::create(&path).unwrap(), 8)
        .unwrap();
    bus.set_recording(true);
    let enc = |id: u8, inst: u8, params: Vec<u8>| {
        InstructionPacket::new(id, inst, params)
            .encode(Protocol::V1)
            .unwrap()
    };
    // The script: (the bytes of each packet as the client sends them, how they are split into writes).
    let mut expected_rx: Vec<Vec<u8>> = Vec::new();
    let mut writes: Vec<Vec<u8>> = Vec::new();
    let mut sync = vec![30, 2];
    for id in 1..=20u8 {
        sync.extend_from_slice(&[id, 0x00, 0x08]);
    }
    for cycle in 0..30u8 {
        // Garbage, then a PING: one message with the garbage skipped before it.
        let mut p = vec![0x00, 0x13, cycle];
        p.extend(enc(1 + cycle % 20, code::PING, vec![]));
        expected_rx.push(p.clone());
        writes.push(p);
        // A SYNC_WRITE split over two writes.
        let s = enc(254, code::SYNC_WRITE, sync.clone());
        expected_rx.push(s.clone());
        writes.push(s[..7].to_vec());
        writes.push(s[7..].to_vec());
        // Two READs in one write.
        let a = enc(14, code::READ, vec![36, 2]);
        let b = enc(200, code::READ, vec![38, 12]);
        expected_rx.push(a.clone());
        expected_rx.push(b.clone());
        writes.push([a, b].concat());
        // A READ with a bad checksum (answered with the checksum error), then a READ to an absent ID.
        let mut bad = enc(3, code::READ, vec![36, 2]);
        *bad.last_mut().unwrap() ^= 0x5A;
        let absent = enc(42, code::READ, vec![36, 2]);
        expected_rx.push(bad.clone());
        expected_rx.push(absent.clone());
        writes.push([bad, absent].concat());
    }
    let mut wire: Vec<(String, Vec<u8>)> = Vec::new();
    for w in &writes {
        let mut replies = Vec::new();
        bus.receive(&mut sim, w, &mut replies).unwrap();
        for r in replies {
            wire.push(("tx".into(), r.bytes));
        }
    }
    let summary = sim.detach_recorder().unwrap().finish().unwrap();
    assert!(summary.message_count > 0);
    let got = decode(&path);
    let rx: Vec<Vec<u8>> = got
        .iter()
        .filter(|g| g.0 == "rx")
        .map(|g| g.2.clone())
        .collect();
    assert_eq!(
        rx, expected_rx,
        "the received packets, byte for byte, in order"
    );
    let tx: Vec<Vec<u8>> = got
        .iter()
        .filter(|g| g.0 == "tx")
        .map(|g| g.2.clone())
        .collect();
    let sent: Vec<Vec<u8>> = wire.iter().map(|w| w.1.clone()).collect();
    assert_eq!(
        tx, sent,
        "the status packets sent (after the faults), byte for byte"
    );
    let dropped = bus.stats().faults.dropped;
    assert!(dropped > 0, "some packets were lost");
    // 4 answers per cycle (PING, two READs, the checksum error) less the lost ones.
    assert_eq!(tx.len() as u64, 30 * 4 - dropped);
    // In wire order: each status packet right after the packet it answers; stamps never go back.
    assert!(got.iter().all(|g| g.1 == 1));
    assert!(got.windows(2).all(|w| w[0].3 <= w[1].3));
    let order: Vec<&str> = got.iter().map(|g| g.0.as_str()).collect();
    assert_eq!(order[0], "rx");
    std::fs::remove_dir_all(&dir).unwrap();
}
