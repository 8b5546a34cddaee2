//! Fault injection on the virtual Dynamixel bus, seen from the client's side of the wire: hsl-dxl's parser
//! decodes the bytes the bus sends back, as a client would.

use hsl_dxl::{Direction, Frame, InstructionPacket, Parser, Protocol, code, error1, error2};
use hsl_sim::bus::{At, BusError, BusOptions, Cycle, FaultOptions, SimBus, Slot, TimeMode};
use hsl_sim::{Model, Sim, SimOptions};

fn setup(protocol: Protocol, faults: FaultOptions) -> (Sim, SimBus) {
    let model = Model::builtin(SimOptions {
        sensor_noise: false,
        ..SimOptions::default()
    })
    .unwrap();
    let mut sim = Sim::new(model, 3).unwrap();
    let bus = SimBus::new(
        &mut sim,
        BusOptions {
            protocol,
            time: TimeMode::Lockstep {
                steps: 8,
                cycle: Cycle::SyncWrite,
            },
            faults,
            ..BusOptions::default()
        },
    )
    .unwrap();
    (sim, bus)
}

/// What the client decodes from the bus's answer to one packet.
#[derive(Debug, Default)]
struct Decoded {
    /// Status packets that passed the checksum/CRC check: (ID, error byte, parameters).
    good: Vec<(u8, u8, Vec<u8>)>,
    /// Frames that failed it.
    corrupt: usize,
    /// The raw bytes.
    bytes: Vec<u8>,
}

fn send(sim: &mut Sim, bus: &mut SimBus, id: u8, inst: u8, params: Vec<u8>) -> Decoded {
    let protocol = bus.protocol();
    let bytes = InstructionPacket::new(id, inst, params)
        .encode(protocol)
        .unwrap();
    let mut replies = Vec::new();
    bus.receive(sim, &bytes, &mut replies).unwrap();
    let mut parser = Parser::new(protocol, Direction::ToHost);
    let mut d = Decoded::default();
    for r in &replies {
        parser.push(&r.bytes);
        d.bytes.extend_from_slice(&r.bytes);
    }
    while let Some(f) = parser.next_frame() {
        match f {
            Frame::Status(s) => d.good.push((s.id, s.error, s.params)),
            Frame::Corrupt { .. } => d.corrupt += 1,
            Frame::Instruction(p) => panic!("an instruction from the bus: {p:?}"),
        }
    }
    d
}

/// A READ of the present position (1.0: address 36, 2 bytes; 2.0: 132, 4 bytes).
fn read_position(sim: &mut Sim, bus: &mut SimBus, id: u8) -> Decoded {
    let params = match bus.protocol() {
        Protocol::V1 => vec![36, 2],
        Protocol::V2 => vec![132, 0, 4, 0],
    };
    send(sim, bus, id, code::READ, params)
}

/// A 1.0 SYNC_WRITE of every servo's goal at its present position (holds the pose, torque on): one cycle.
fn hold(sim: &mut Sim, bus: &mut SimBus) {
    let goals = sim.encoder_ticks();
    sync_write_goals(sim, bus, &goals);
}

/// A 1.0 SYNC_WRITE of every servo's goal, `goals[j]` for the servo of model joint j [ticks]: one cycle.
fn sync_write_goals(sim: &mut Sim, bus: &mut SimBus, goals: &[u16]) {
    let mut params = vec![30, 2];
    let servos: Vec<(u8, usize)> = bus
        .devices()
        .filter_map(|(d, s)| match s {
            Slot::Servo(j) => Some((d.id(), j)),
            _ => None,
        })
        .collect();
    for (id, j) in servos {
        params.push(id);
        params.extend_from_slice(&goals[j].to_le_bytes());
    }
    assert!(
        send(sim, bus, 254, code::SYNC_WRITE, params)
            .bytes
            .is_empty()
    );
}

#[test]
fn the_drop_rate_is_the_probability_within_five_sigma() {
    for (p, seed) in [(0.2, 1), (0.05, 2), (0.5, 3)] {
        let (mut sim, mut bus) = setup(
            Protocol::V1,
            FaultOptions {
                seed,
                drop_status: p,
                ..FaultOptions::default()
            },
        );
        let n = 2000;
        let mut lost: u32 = 0;
        for k in 0..n {
            let d = read_position(&mut sim, &mut bus, 1 + (k % 20) as u8);
            assert_eq!(d.corrupt, 0);
            match d.good.len() {
                0 => lost += 1,
                1 => {}
                m => panic!("{m} answers to one READ"),
            }
        }
        let mean = f64::from(n) * p;
        let sigma = (f64::from(n) * p * (1.0 - p)).sqrt();
        assert!(
            (f64::from(lost) - mean).abs() < 5.0 * sigma,
            "P = {p}: {lost} of {n} lost, expected {mean} ± 5 × {sigma:.1}"
        );
        assert_eq!(bus.stats().faults.dropped, u64::from(lost));
    }
}

#[test]
fn a_corrupted_status_fails_the_clients_checksum_in_both_protocols() {
    for protocol in [Protocol::V1, Protocol::V2] {
        let (mut sim, mut bus) = setup(
            protocol,
            FaultOptions {
                seed: 9,
                corrupt_status: 0.3,
                ..FaultOptions::default()
            },
        );
        let (mut good, mut corrupt) = (0, 0);
        for k in 0..300 {
            let d = read_position(&mut sim, &mut bus, 1 + (k % 20) as u8);
            assert_eq!(
                d.good.len() + d.corrupt,
                1,
                "{protocol:?}: one frame per READ"
            );
            good += d.good.len();
            corrupt += d.corrupt;
        }
        assert_eq!(bus.stats().faults.corrupted, corrupt as u64);
        // 300 × 0.3 = 90 ± 5 × 7.9.
        assert!(
            (50..=130).contains(&corrupt),
            "{protocol:?}: {corrupt} corrupted, {good} good"
        );
        // Every packet corrupted: none passes the check.
        let (mut sim, mut bus) = setup(
            protocol,
            FaultOptions {
                corrupt_status: 1.0,
                ..FaultOptions::default()
            },
        );
        let d = send(&mut sim, &mut bus, 5, code::PING, vec![]);
        assert_eq!((d.good.len(), d.corrupt), (0, 1), "{protocol:?}");
    }
}

#[test]
fn a_muted_servo_times_out_from_its_cycle_while_the_others_answer() {
    let (mut sim, mut bus) = setup(
        Protocol::V1,
        FaultOptions {
            mute: vec![(14, At::Cycle(3)), (3, At::Time(0.1))],
            ..FaultOptions::default()
        },
    );
    for cycle in 0..20u64 {
        let d14 = read_position(&mut sim, &mut bus, 14);
        let d3 = read_position(&mut sim, &mut bus, 3);
        assert_eq!(
            d14.good.len(),
            usize::from(cycle < 3),
            "ID 14 at cycle {cycle}"
        );
        // Cycle k starts at k × 8 ms: 0.1 s is reached at cycle 13 (0.104 s).
        assert_eq!(
            d3.good.len(),
            usize::from(cycle < 13),
            "ID 3 at cycle {cycle}"
        );
        for id in [1, 13, 15, 20] {
            assert_eq!(read_position(&mut sim, &mut bus, id).good.len(), 1);
        }
        hold(&mut sim, &mut bus);
    }
    // A 1.0 BULK_READ stops at the muted servo: the ones listed before it answer.
    let mut p = vec![0];
    for id in [1u8, 2, 14, 15] {
        p.extend_from_slice(&[2, id, 36]);
    }
    let d = send(&mut sim, &mut bus, 254, code::BULK_READ, p);
    assert_eq!(
        d.good.iter().map(|g| g.0).collect::<Vec<_>>(),
        [1, 2],
        "the chain stops at ID 14"
    );
    // A muted servo does not execute writes either: its LED stays off.
    send(&mut sim, &mut bus, 14, code::WRITE, vec![25, 1]);
    let led = bus.bus().device(14).unwrap().table().get("led").unwrap();
    assert_eq!(led, 0);
    assert_eq!(bus.stats().faults.muted, 2);
}

/// The right knee's ID in the built-in robot configuration (checked in the test).
const OVERLOADED: u8 = 13;

#[test]
fn an_overload_shutdown_sets_bit_5_turns_the_torque_off_and_the_joint_goes_limp() {
    let (mut sim, mut bus) = setup(
        Protocol::V1,
        FaultOptions {
            // Between two cycles (8 ms apart): the shutdown comes with the first packet after 0.196 s.
            overload: vec![(OVERLOADED, At::Time(0.196))],
            ..FaultOptions::default()
        },
    );
    let j = sim.model().joint_index("r_knee").unwrap();
    let knee = sim.model().config.joint("r_knee").unwrap().id;
    assert_eq!(knee, OVERLOADED);
    let other = sim.model().config.joint("l_knee").unwrap().id;
    let mut shutdown_at = None;
    for cycle in 0..60 {
        hold(&mut sim, &mut bus);
        let d = read_position(&mut sim, &mut bus, knee);
        let err = d.good[0].1;
        let torque = send(&mut sim, &mut bus, knee, code::READ, vec![24, 1]);
        if sim.time() < 0.196 {
            assert_eq!(err & error1::OVERLOAD, 0, "cycle {cycle}");
            assert_eq!(torque.good[0].2, [1]);
            assert_eq!(bus.alarm_led(knee), Some(false));
        } else {
            shutdown_at.get_or_insert(cycle);
            assert_ne!(
                err & error1::OVERLOAD,
                0,
                "cycle {cycle}: status error {err:#04x}"
            );
            assert_ne!(torque.good[0].1 & error1::OVERLOAD, 0);
            assert_eq!(
                torque.good[0].2,
                [0],
                "torque_enable reads 0 after the shutdown"
            );
            assert!(!sim.servo(j).unwrap().registers().torque_enable());
            // The MX-28's power-on Alarm LED has the overload bit: the LED blinks.
            assert_eq!(bus.alarm_led(knee), Some(true));
        }
        // The other servos are unaffected.
        assert_eq!(read_position(&mut sim, &mut bus, other).good[0].1, 0);
    }
    assert!(shutdown_at.is_some());
    // Turning the torque back on is turned off again: the alarm stays.
    let d = send(&mut sim, &mut bus, knee, code::WRITE, vec![24, 1]);
    assert_ne!(d.good[0].1 & error1::OVERLOAD, 0);
    assert!(!sim.servo(j).unwrap().registers().torque_enable());
    assert_eq!(bus.stats().faults.overloads, 1);
}

#[test]
fn an_overloaded_knee_buckles_under_the_robots_weight() {
    // Both knees: the robot stands on them bent, holding the pose; after the shutdown the knees fold.
    let config = hsl_sim::RobotConfig::builtin();
    let run = |overload: bool| {
        let (mut sim, mut bus) = setup(
            Protocol::V1,
            FaultOptions {
                overload: if overload {
                    ["l_knee", "r_knee"]
                        .map(|n| (config.joint(n).unwrap().id, At::Cycle(60)))
                        .to_vec()
                } else {
                    vec![]
                },
                ..FaultOptions::default()
            },
        );
        for _ in 0..160 {
            hold(&mut sim, &mut bus);
        }
        let knees = [
            sim.model().joint_index("l_knee").unwrap(),
            sim.model().joint_index("r_knee").unwrap(),
        ];
        (
            sim.base_pose().translation.z,
            knees.map(|k| sim.joint_positions()[k]),
        )
    };
    let (z_held, _) = run(false);
    let (z_limp, q) = run(true);
    assert!(
        z_limp < z_held - 0.01,
        "the base drops when the knees go limp: {z_limp:.3} m vs {z_held:.3} m held (knees {q:?})"
    );
}

#[test]
fn the_2_0_overload_latches_hardware_error_status_and_the_alert_bit() {
    let (mut sim, mut bus) = setup(
        Protocol::V2,
        FaultOptions {
            overload: vec![(5, At::START)],
            ..FaultOptions::default()
        },
    );
    let d = send(&mut sim, &mut bus, 5, code::READ, vec![70, 0, 1, 0]);
    assert_ne!(d.good[0].1 & error2::ALERT, 0);
    assert_eq!(
        d.good[0].2[0] & 0x20,
        0x20,
        "Hardware Error Status: overload"
    );
    // Torque enable is turned off again.
    send(&mut sim, &mut bus, 5, code::WRITE, vec![64, 0, 1]);
    let d = send(&mut sim, &mut bus, 5, code::READ, vec![64, 0, 1, 0]);
    assert_eq!(d.good[0].2, [0]);
    assert_eq!(bus.alarm_led(5), Some(true));
    assert_eq!(read_position(&mut sim, &mut bus, 6).good[0].1, 0);
}

/// 1.0 recovery, as the MX firmware does it: once the condition is gone the overload bit leaves the status
/// packets and the LED stops, but the alarm shutdown left torque limit 0, so the joint stays limp (even with
/// torque enable back on, which a goal write does) until the host writes the torque limit again.
#[test]
fn a_cleared_1_0_overload_recovers_when_the_host_writes_the_torque_limit_again() {
    let (mut sim, mut bus) = setup(
        Protocol::V1,
        FaultOptions {
            overload: vec![(OVERLOADED, At::Cycle(5))],
            overload_clear: vec![(OVERLOADED, At::Cycle(20))],
            ..FaultOptions::default()
        },
    );
    let j = sim.model().joint_index("r_knee").unwrap();
    let knee = OVERLOADED;
    let mut seen = (false, false);
    for cycle in 0..30u64 {
        hold(&mut sim, &mut bus);
        // hold() ends cycle `cycle + 1`: the READ below comes after it.
        let err = read_position(&mut sim, &mut bus, knee).good[0].1;
        let limit = send(&mut sim, &mut bus, knee, code::READ, vec![34, 2]).good[0]
            .2
            .clone();
        let limit = u16::from_le_bytes([limit[0], limit[1]]);
        let done = cycle + 1;
        if (5..20).contains(&done) {
            seen.0 = true;
            assert_ne!(err & error1::OVERLOAD, 0, "cycle {done}: overload bit");
            assert_eq!(limit, 0, "cycle {done}: the shutdown sets torque limit 0");
            assert!(!sim.servo(j).unwrap().registers().torque_enable());
            assert_eq!(bus.alarm_led(knee), Some(true));
        } else if done >= 20 {
            seen.1 = true;
            assert_eq!(
                err & error1::OVERLOAD,
                0,
                "cycle {done}: the bit clears with the condition"
            );
            assert_eq!(
                limit, 0,
                "cycle {done}: torque limit stays 0 until the host writes it"
            );
            assert_eq!(sim.servo(j).unwrap().registers().torque_limit(), 0);
            assert_eq!(bus.alarm_led(knee), Some(false));
        }
    }
    assert!(seen.0 && seen.1);
    assert_eq!(bus.stats().faults.overload_clears, 1);
    // The host's recovery: torque limit 1023, torque enable 1.
    let d = send(&mut sim, &mut bus, knee, code::WRITE, vec![34, 0xff, 0x03]);
    assert_eq!(d.good[0].1, 0);
    let d = send(&mut sim, &mut bus, knee, code::WRITE, vec![24, 1]);
    assert_eq!(d.good[0].1, 0);
    let r = sim.servo(j).unwrap().registers();
    assert!(r.torque_enable());
    assert_eq!(r.torque_limit(), 1023);
}

/// 1.0 recovery, physically: both knees shut down under the robot's weight for 20 cycles (160 ms), then the
/// condition clears; with the torque limit written back 20 cycles later the knees lift the robot to its pose
/// again, where without the rewrite the knees stay limp and the robot falls.
#[test]
fn recovered_knees_lift_the_robot_again() {
    let config = hsl_sim::RobotConfig::builtin();
    let knees = ["l_knee", "r_knee"].map(|n| config.joint(n).unwrap().id);
    let run = |rewrite: bool| {
        let (mut sim, mut bus) = setup(
            Protocol::V1,
            FaultOptions {
                overload: knees.map(|id| (id, At::Cycle(60))).to_vec(),
                overload_clear: knees.map(|id| (id, At::Cycle(80))).to_vec(),
                ..FaultOptions::default()
            },
        );
        // The pose held before the shutdown, as the robot code would keep commanding it.
        for _ in 0..60 {
            hold(&mut sim, &mut bus);
        }
        let z_before = sim.base_pose().translation.z;
        let goals: Vec<u16> = sim.encoder_ticks();
        let mut z_low = f64::INFINITY;
        for cycle in 60..250 {
            sync_write_goals(&mut sim, &mut bus, &goals);
            z_low = z_low.min(sim.base_pose().translation.z);
            if rewrite && cycle == 100 {
                for id in knees {
                    send(&mut sim, &mut bus, id, code::WRITE, vec![34, 0xff, 0x03]);
                }
            }
        }
        (z_before, z_low, sim.base_pose().translation.z)
    };
    let (z0, low, z_recovered) = run(true);
    let (_, _, z_limp) = run(false);
    eprintln!(
        "before {z0:.3} m, lowest {low:.3} m, recovered {z_recovered:.3} m, limp {z_limp:.3} m"
    );
    assert!(
        low < z0 - 0.005,
        "the knees buckle: {low:.3} m vs {z0:.3} m"
    );
    // Measured: before 0.511 m, lowest 0.503 m, recovered 0.509 m; left limp the robot falls (0.117 m).
    assert!(
        z_recovered > low + 0.004 && (z_recovered - z0).abs() < 0.004 && z_recovered > z_limp + 0.1,
        "recovered {z_recovered:.3} m, limp {z_limp:.3} m, lowest {low:.3} m, before {z0:.3} m"
    );
}

/// 2.0 recovery: Hardware Error Status stays latched (and torque enable refused) after the condition is gone,
/// until a REBOOT, after which the servo takes torque enable again.
#[test]
fn a_cleared_2_0_overload_needs_a_reboot() {
    let (mut sim, mut bus) = setup(
        Protocol::V2,
        FaultOptions {
            overload: vec![(5, At::START)],
            overload_clear: vec![(5, At::START)],
            ..FaultOptions::default()
        },
    );
    let j = sim.model().joint_index_by_id(5).unwrap();
    let hw = |sim: &mut Sim, bus: &mut SimBus| send(sim, bus, 5, code::READ, vec![70, 0, 1, 0]);
    let d = hw(&mut sim, &mut bus);
    assert_ne!(d.good[0].1 & error2::ALERT, 0);
    assert_eq!(d.good[0].2[0] & 0x20, 0x20, "latched after the clear");
    send(&mut sim, &mut bus, 5, code::WRITE, vec![64, 0, 1]);
    assert!(!sim.servo(j).unwrap().registers().torque_enable());
    assert_eq!(bus.stats().faults.overload_clears, 1);
    // REBOOT (0x08): the status comes before the reboot, then the error is gone.
    send(&mut sim, &mut bus, 5, code::REBOOT, vec![]);
    let d = hw(&mut sim, &mut bus);
    assert_eq!(d.good[0].1 & error2::ALERT, 0);
    assert_eq!(d.good[0].2, [0]);
    let d = send(&mut sim, &mut bus, 5, code::WRITE, vec![64, 0, 1]);
    assert_eq!(d.good[0].1, 0);
    assert!(sim.servo(j).unwrap().registers().torque_enable());
    assert_eq!(bus.alarm_led(5), Some(false));
}

/// The same seed and the same byte stream give the same faults; another seed, other faults.
#[test]
fn faults_are_deterministic_per_seed() {
    let run = |seed: u64| {
        let (mut sim, mut bus) = setup(
            Protocol::V1,
            FaultOptions {
                seed,
                drop_status: 0.1,
                corrupt_status: 0.1,
                mute: vec![(7, At::Cycle(10))],
                overload: vec![(8, At::Time(0.05))],
                overload_clear: vec![(8, At::Time(0.1))],
            },
        );
        let mut wire = Vec::new();
        for k in 0..200 {
            wire.extend(read_position(&mut sim, &mut bus, 1 + (k % 20) as u8).bytes);
            if k % 10 == 9 {
                hold(&mut sim, &mut bus);
            }
        }
        (wire, bus.stats().faults)
    };
    let (a, sa) = run(5);
    let (b, sb) = run(5);
    let (c, _) = run(6);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert!(sa.dropped > 0 && sa.corrupted > 0, "{sa:?}");
    assert_ne!(a, c, "another seed draws other faults");
}

#[test]
fn bad_fault_options_are_clear_errors() {
    let cases = [
        (
            FaultOptions {
                drop_status: 1.5,
                ..FaultOptions::default()
            },
            "drop_status",
        ),
        (
            FaultOptions {
                corrupt_status: f64::NAN,
                ..FaultOptions::default()
            },
            "corrupt_status",
        ),
        (
            FaultOptions {
                mute: vec![(42, At::START)],
                ..FaultOptions::default()
            },
            "ID 42 is not a servo",
        ),
        (
            FaultOptions {
                // The CM730 is not a servo.
                overload: vec![(200, At::START)],
                ..FaultOptions::default()
            },
            "ID 200 is not a servo",
        ),
        (
            FaultOptions {
                overload: vec![(3, At::Time(-1.0))],
                ..FaultOptions::default()
            },
            "not a finite time",
        ),
        (
            FaultOptions {
                mute: vec![(3, At::START), (3, At::Cycle(4))],
                ..FaultOptions::default()
            },
            "listed twice",
        ),
        (
            FaultOptions {
                overload_clear: vec![(3, At::Cycle(4))],
                ..FaultOptions::default()
            },
            "ID 3 has no overload to clear",
        ),
        (
            FaultOptions {
                overload: vec![(3, At::Time(1.0))],
                overload_clear: vec![(3, At::Time(0.5))],
                ..FaultOptions::default()
            },
            "comes before the overload",
        ),
    ];
    for (faults, want) in cases {
        let mut sim = Sim::builtin(0).unwrap();
        let err = SimBus::new(
            &mut sim,
            BusOptions {
                faults,
                ..BusOptions::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, BusError::BadOption { .. }), "{err:?}");
        assert!(err.to_string().contains(want), "{err} (wanted {want})");
    }
}
