//! The simulator behind the virtual Dynamixel bus, driven by packets only: the servos power on limp, a written
//! goal moves the joint, reads report the encoders, the CM730 measures gravity and the foot boards the robot's
//! weight.

use hsl_dxl::{Direction, Frame, InstructionPacket, Parser, Protocol, StatusPacket, code};
use hsl_sim::bus::{BusOptions, Cycle, SimBus, Slot, TimeMode};
use hsl_sim::{Model, Sim, SimOptions};

const G: f64 = 9.80665;

/// A sim with exact sensors (the noise is tested elsewhere) and its bus.
fn setup(options: BusOptions) -> (Sim, SimBus) {
    let model = Model::builtin(SimOptions {
        sensor_noise: false,
        ..SimOptions::default()
    })
    .unwrap();
    let mut sim = Sim::new(model, 7).unwrap();
    let bus = SimBus::new(&mut sim, options).unwrap();
    (sim, bus)
}

/// Sends one instruction packet and returns the status packets decoded.
fn send(sim: &mut Sim, bus: &mut SimBus, id: u8, inst: u8, params: Vec<u8>) -> Vec<StatusPacket> {
    let protocol = bus.protocol();
    let bytes = InstructionPacket::new(id, inst, params)
        .encode(protocol)
        .unwrap();
    let mut replies = Vec::new();
    bus.receive(sim, &bytes, &mut replies).unwrap();
    let mut parser = Parser::new(protocol, Direction::ToHost);
    for r in &replies {
        parser.push(&r.bytes);
    }
    let mut out = Vec::new();
    while let Some(f) = parser.next_frame() {
        match f {
            Frame::Status(s) => out.push(s),
            other => panic!("not a status packet: {other:?}"),
        }
    }
    out
}

/// READ of `len` bytes at `addr` (Protocol 1.0) from `id`: the data, after checking the status has no error.
fn read1(sim: &mut Sim, bus: &mut SimBus, id: u8, addr: u8, len: u8) -> Vec<u8> {
    let r = send(sim, bus, id, code::READ, vec![addr, len]);
    assert_eq!(r.len(), 1, "ID {id} answers once");
    assert_eq!(r[0].error, 0, "ID {id} status error");
    r[0].params.clone()
}

fn u16le(b: &[u8]) -> u16 {
    u16::from_le_bytes([b[0], b[1]])
}

/// The servos' IDs and joint indices.
fn servos(bus: &SimBus) -> Vec<(u8, usize)> {
    bus.devices()
        .filter_map(|(d, s)| match s {
            Slot::Servo(j) => Some((d.id(), j)),
            _ => None,
        })
        .collect()
}

/// A Protocol 1.0 SYNC_WRITE of every servo's goal position (address 30) at the ticks of q = 0, which also
/// turns their torque on (the MX 1.0 firmware does when a goal is written).
fn hold_zero_pose(sim: &mut Sim, bus: &mut SimBus) {
    let mut params = vec![30, 2];
    for (id, j) in servos(bus) {
        let t = sim.servo(j).unwrap().params().tick_map.ticks_from_rad(0.0) as u16;
        params.push(id);
        params.extend_from_slice(&t.to_le_bytes());
    }
    assert!(send(sim, bus, 254, code::SYNC_WRITE, params).is_empty());
}

#[test]
fn every_device_answers_a_ping_and_the_servos_power_on_limp() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    let ids: Vec<u8> = bus.devices().map(|(d, _)| d.id()).collect();
    assert_eq!(
        ids.len(),
        23,
        "20 servos, the CM730 and two foot boards: {ids:?}"
    );
    for id in [200, 111, 112].into_iter().chain(1..=20) {
        let r = send(&mut sim, &mut bus, id, code::PING, vec![]);
        assert_eq!(r.len(), 1, "ID {id}");
        assert_eq!((r[0].id, r[0].error), (id, 0));
    }
    // Nobody at 21.
    assert!(send(&mut sim, &mut bus, 21, code::PING, vec![]).is_empty());
    for (id, j) in servos(&bus) {
        assert_eq!(
            read1(&mut sim, &mut bus, id, 24, 1),
            [0],
            "ID {id} torque enable"
        );
        assert!(!sim.servo(j).unwrap().registers().torque_enable());
        // The firmware's power-on gains, not the simulator's defaults.
        assert_eq!(sim.servo(j).unwrap().registers().p_gain(), 32);
    }
    // Limp: no servo drives its joint (the motor torque is 0; only the gear friction acts).
    sim.step(50).unwrap();
    for (_, j) in servos(&bus) {
        let d = sim.joint_drive(j);
        assert!(
            d.torque.abs() < 1e-6,
            "joint {j}: motor torque {} N m",
            d.torque
        );
    }
    // And once a goal is written (turning the torque on, as the 1.0 firmware does), they drive.
    hold_zero_pose(&mut sim, &mut bus);
    sim.step(50).unwrap();
    assert!(
        servos(&bus)
            .iter()
            .any(|&(_, j)| sim.joint_drive(j).torque.abs() > 1e-3)
    );
}

#[test]
fn a_written_goal_moves_the_joint_there() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    let j = sim.model().joint_index("r_shoulder_pitch").unwrap();
    let id = sim.model().config.joint("r_shoulder_pitch").unwrap().id;
    let tm = sim.servo(j).unwrap().params().tick_map;
    hold_zero_pose(&mut sim, &mut bus);
    // WRITE torque enable, P gain 32 (power-on), then the goal q = 0.6 rad.
    assert_eq!(
        send(&mut sim, &mut bus, id, code::WRITE, vec![24, 1])[0].error,
        0
    );
    let goal = tm.ticks_from_rad_rounded(0.6) as u16;
    let mut p = vec![30];
    p.extend_from_slice(&goal.to_le_bytes());
    assert_eq!(send(&mut sim, &mut bus, id, code::WRITE, p)[0].error, 0);
    assert_eq!(sim.servo(j).unwrap().registers().goal_position(), goal);
    sim.step(800).unwrap();
    let q = sim.joint_state(j).position;
    assert!(
        (q - 0.6).abs() < 0.05,
        "q = {q} rad after 0.8 s, goal 0.6 rad"
    );
    // The present position read over the bus is where the joint is (to a few ticks: the encoder, the P-only
    // firmware's steady-state error under gravity).
    let ticks = u16le(&read1(&mut sim, &mut bus, id, 36, 2));
    assert!(
        (i32::from(ticks) - i32::from(goal)).abs() < 40,
        "{ticks} vs {goal}"
    );
    // Torque off: the arm falls back.
    send(&mut sim, &mut bus, id, code::WRITE, vec![24, 0]);
    sim.step(800).unwrap();
    assert!(sim.joint_state(j).position < 0.3);
}

#[test]
fn reads_return_the_encoder_speed_and_load_registers() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    hold_zero_pose(&mut sim, &mut bus);
    // Move the left elbow so that speed and load are not 0.
    let id = sim.model().config.joint("l_elbow").unwrap().id;
    send(&mut sim, &mut bus, id, code::WRITE, vec![30, 0x00, 0x0B]);
    sim.step(60).unwrap();
    let ticks = sim.encoder_ticks();
    let mut moving = 0;
    for (id, j) in servos(&bus) {
        let b = read1(&mut sim, &mut bus, id, 36, 6);
        let s = sim.servo(j).unwrap();
        assert_eq!(u16le(&b), ticks[j], "ID {id} present position");
        assert_eq!(u16le(&b[2..]), s.present_speed(), "ID {id} present speed");
        assert_eq!(u16le(&b[4..]), s.present_load(), "ID {id} present load");
        moving += usize::from(s.present_speed() != 0);
        // Voltage 12.0 V, temperature: the bus's constant.
        assert_eq!(read1(&mut sim, &mut bus, id, 42, 2), [120, 35]);
    }
    assert!(moving >= 1, "the elbow moves");
}

#[test]
fn the_cm730_measures_one_g_up_and_the_foot_boards_the_weight() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    hold_zero_pose(&mut sim, &mut bus);
    sim.step(500).unwrap();
    let imu = sim.model().config.sensor.imu.clone();
    let b = read1(&mut sim, &mut bus, 200, 44, 6);
    let a: Vec<f64> = (0..3)
        .map(|k| {
            (f64::from(u16le(&b[2 * k..])) - f64::from(imu.raw_center)) / imu.accel_counts_per_unit
        })
        .collect();
    // Standing still: the specific force is g upwards (the chest is upright), to the 10-bit resolution.
    assert!((a[2] - G).abs() < 0.3, "a_z = {} m/s²", a[2]);
    assert!(a[0].abs() < 0.5 && a[1].abs() < 0.5, "a = {a:?}");
    // Gyro at rest: the centre count.
    let w = read1(&mut sim, &mut bus, 200, 38, 6);
    for k in 0..3 {
        let c = f64::from(u16le(&w[2 * k..]));
        assert!(
            (c - f64::from(imu.raw_center)).abs() <= 2.0,
            "gyro count {c}"
        );
    }
    // Both foot boards together carry the robot's weight.
    let fsr = sim.model().config.sensor.fsr.clone();
    let mut total = 0.0;
    for id in [111, 112] {
        let b = read1(&mut sim, &mut bus, id, 26, 8);
        let n: f64 = (0..4).map(|k| f64::from(u16le(&b[2 * k..]))).sum();
        assert!(n > 0.0, "board {id} is loaded");
        total += n / fsr.counts_per_newton;
        // The centre-of-pressure bytes of a loaded foot.
        let cop = read1(&mut sim, &mut bus, id, 34, 2);
        assert!(cop[0] < 255 && cop[1] < 255, "{cop:?}");
    }
    let weight = sim.model().total_mass() * G;
    assert!(
        (total - weight).abs() < 0.03 * weight,
        "feet carry {total} N, the robot weighs {weight} N"
    );
}

#[test]
fn lockstep_advances_per_sync_write_and_is_deterministic() {
    let run = || {
        let (mut sim, mut bus) = setup(BusOptions {
            time: TimeMode::Lockstep {
                steps: 8,
                cycle: Cycle::SyncWrite,
            },
            ..BusOptions::default()
        });
        for _ in 0..50 {
            hold_zero_pose(&mut sim, &mut bus);
            // Reads do not advance time.
            read1(&mut sim, &mut bus, 200, 44, 6);
        }
        assert_eq!(bus.stats().cycles, 50);
        assert_eq!(sim.step_count(), 400);
        (sim.encoder_ticks(), sim.joint_positions())
    };
    let (a, qa) = run();
    let (b, qb) = run();
    assert_eq!(a, b);
    assert_eq!(qa, qb);
}

#[test]
fn lockstep_per_transactions_counts_every_packet() {
    let (mut sim, mut bus) = setup(BusOptions {
        time: TimeMode::Lockstep {
            steps: 2,
            cycle: Cycle::Transactions(3),
        },
        ..BusOptions::default()
    });
    for _ in 0..9 {
        send(&mut sim, &mut bus, 1, code::PING, vec![]);
    }
    assert_eq!(sim.step_count(), 6);
    assert!(
        SimBus::new(
            &mut sim,
            BusOptions {
                time: TimeMode::Lockstep {
                    steps: 0,
                    cycle: Cycle::SyncWrite
                },
                ..BusOptions::default()
            }
        )
        .is_err()
    );
}

#[test]
fn a_servo_whose_id_is_changed_still_drives_its_joint() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    let j = sim.model().joint_index("r_shoulder_pitch").unwrap();
    // ID 1 → 50 (address 3), then a goal to 50 moves the right shoulder.
    assert_eq!(
        send(&mut sim, &mut bus, 1, code::WRITE, vec![3, 50])[0].id,
        50
    );
    assert!(send(&mut sim, &mut bus, 1, code::PING, vec![]).is_empty());
    send(&mut sim, &mut bus, 50, code::WRITE, vec![30, 0x00, 0x0A]); // 2560 ticks, torque on
    assert_eq!(sim.servo(j).unwrap().registers().goal_position(), 2560);
    assert!(sim.servo(j).unwrap().registers().torque_enable());
    // And its reads are the shoulder's encoder.
    sim.step(50).unwrap();
    let t = u16le(&read1(&mut sim, &mut bus, 50, 36, 2));
    assert_eq!(t, sim.encoder_ticks()[j]);
}

#[test]
fn switching_the_dynamixel_power_off_drops_the_servos() {
    let (mut sim, mut bus) = setup(BusOptions {
        dxl_power: false,
        ..BusOptions::default()
    });
    assert!(send(&mut sim, &mut bus, 1, code::PING, vec![]).is_empty());
    send(&mut sim, &mut bus, 200, code::WRITE, vec![24, 1]);
    assert_eq!(send(&mut sim, &mut bus, 1, code::PING, vec![]).len(), 1);
    hold_zero_pose(&mut sim, &mut bus);
    assert!(sim.servo(0).unwrap().registers().torque_enable());
    send(&mut sim, &mut bus, 200, code::WRITE, vec![24, 0]);
    assert!(
        (0..sim.model().num_joints())
            .all(|j| sim.servo(j).is_none_or(|s| !s.registers().torque_enable()))
    );
}

#[test]
fn protocol_2_servos_drive_and_report_the_simulation() {
    let (mut sim, mut bus) = setup(BusOptions {
        protocol: Protocol::V2,
        ..BusOptions::default()
    });
    let j = sim.model().joint_index("l_shoulder_pitch").unwrap();
    let id = sim.model().config.joint("l_shoulder_pitch").unwrap().id;
    // PING answers the model number (MX-64 2.0: 311).
    let r = send(&mut sim, &mut bus, id, code::PING, vec![]);
    assert_eq!(u16le(&r[0].params), 311);
    // Torque enable (64), then goal position (116, 4 bytes) 2048 + 300.
    assert_eq!(
        send(&mut sim, &mut bus, id, code::WRITE, vec![64, 0, 1])[0].error,
        0
    );
    let mut p = vec![116, 0];
    p.extend_from_slice(&2348u32.to_le_bytes());
    assert_eq!(send(&mut sim, &mut bus, id, code::WRITE, p)[0].error, 0);
    let s = sim.servo(j).unwrap().registers();
    assert!(s.torque_enable());
    assert_eq!(s.goal_position(), 2348);
    // Position P gain 850 (power-on) → 53 in the model's 1.0 units.
    assert_eq!(s.p_gain(), 53);
    sim.step(600).unwrap();
    // READ present position (132, 4 bytes).
    let r = send(&mut sim, &mut bus, id, code::READ, vec![132, 0, 4, 0]);
    let ticks = i32::from_le_bytes(r[0].params[..4].try_into().unwrap());
    assert_eq!(ticks, i32::from(sim.encoder_ticks()[j]));
    assert!((ticks - 2348).abs() < 40, "{ticks}");
}

#[test]
fn angle_limits_written_over_the_bus_clamp_the_servo_models_goal() {
    let (mut sim, mut bus) = setup(BusOptions::default());
    let j = sim.model().joint_index("r_shoulder_pitch").unwrap();
    let id = sim.model().config.joint("r_shoulder_pitch").unwrap().id;
    hold_zero_pose(&mut sim, &mut bus);
    // CCW angle limit (address 8, EEPROM) 2148 ticks, then a goal of 2348 ticks.
    let r = send(&mut sim, &mut bus, id, code::WRITE, vec![8, 0x64, 0x08]);
    assert_eq!(r[0].error, 0);
    let r = send(&mut sim, &mut bus, id, code::WRITE, vec![30, 0x2C, 0x09]);
    assert_eq!(
        r[0].error & 0x02,
        0x02,
        "the firmware's angle-limit error bit"
    );
    let regs = sim.servo(j).unwrap().registers();
    assert_eq!((regs.cw_angle_limit(), regs.ccw_angle_limit()), (0, 2148));
    assert_eq!(regs.goal_position(), 2148);
    sim.step(800).unwrap();
    let ticks = u16le(&read1(&mut sim, &mut bus, id, 36, 2));
    assert!((i32::from(ticks) - 2148).abs() < 40, "{ticks}");
}

/// Regression: on a Protocol 2.0 bus the 1.0-only CM730 and FSR boards are silent (they used to answer in
/// their 1.0 layout); the servos answer, and the Dynamixel power cannot start off there.
#[test]
fn protocol_2_bus_the_1_0_boards_are_silent() {
    let (mut sim, mut bus) = setup(BusOptions {
        protocol: Protocol::V2,
        ..BusOptions::default()
    });
    for id in [200, 111, 112] {
        assert!(
            send(&mut sim, &mut bus, id, code::PING, vec![]).is_empty(),
            "PING {id}"
        );
        assert!(send(&mut sim, &mut bus, id, code::READ, vec![0, 0, 2, 0]).is_empty());
    }
    let r = send(&mut sim, &mut bus, 254, code::PING, vec![]);
    let mut ids: Vec<u8> = r.iter().map(|s| s.id).collect();
    ids.sort_unstable();
    assert_eq!(ids, (1..=20).collect::<Vec<u8>>());
    let mut sim2 = Sim::builtin(0).unwrap();
    let err = SimBus::new(
        &mut sim2,
        BusOptions {
            protocol: Protocol::V2,
            dxl_power: false,
            ..BusOptions::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("dxl_power"), "{err}");
}

/// The servos' EEPROM angle limits read over the bus are the ones the servo model clamps to: the robot's joint
/// ranges in ticks (`ServoBank`), not the factory 0..4095, in both protocols' tables.
#[test]
fn power_on_angle_limits_on_the_bus_are_the_joint_ranges() {
    for protocol in [Protocol::V1, Protocol::V2] {
        let (mut sim, mut bus) = setup(BusOptions {
            protocol,
            ..BusOptions::default()
        });
        let j = sim.model().joint_index("l_knee").unwrap();
        let id = sim.model().config.joint("l_knee").unwrap().id;
        let (lo, hi) = sim.model().description.joints[j].limits.unwrap();
        let regs = sim.servo(j).unwrap().registers();
        let (cw, ccw) = (regs.cw_angle_limit(), regs.ccw_angle_limit());
        let tick = std::f64::consts::TAU / 4096.0;
        let (a, b) = (2048.0 + lo / tick, 2048.0 + hi / tick);
        assert_eq!(
            (f64::from(cw), f64::from(ccw)),
            (a.min(b).ceil().max(0.0), a.max(b).floor().min(4095.0)),
            "l_knee range [{lo}, {hi}] rad"
        );
        assert!(ccw < 4095 || cw > 0, "not the factory whole turn");
        let table = bus.bus().device(id).unwrap().table();
        let names = match protocol {
            Protocol::V1 => ("cw_angle_limit", "ccw_angle_limit"),
            Protocol::V2 => ("min_position_limit", "max_position_limit"),
        };
        assert_eq!(table.get(names.0).unwrap(), i64::from(cw), "{protocol:?}");
        assert_eq!(table.get(names.1).unwrap(), i64::from(ccw), "{protocol:?}");
        if protocol == Protocol::V1 {
            // Over the wire: READ addresses 6..9.
            let r = read1(&mut sim, &mut bus, id, 6, 4);
            assert_eq!((u16le(&r[0..2]), u16le(&r[2..4])), (cw, ccw));
        }
    }
}

/// Real time on a loaded host: a turn of the serving loop catches up on the steps that fell due meanwhile (up to
/// 8 at a time), and stops at `max_sim_time` like the loop itself. It ran past it when the host was loaded
/// (CI, 2026-12-18: `hsl-sim serve --realtime --seconds 1` ended at 1.001 s, 1001 steps). Here every turn of the
/// loop takes 6 ms more than it would (the stop check sleeps), so the steps are caught up six or so at a time
/// (without the check in the catch-up: 0.105 and 0.107 s in two of three runs, 0.1 when a batch happens to end
/// there).
#[test]
fn a_real_time_serve_behind_its_clock_stops_at_its_end_time() {
    use hsl_sim::bus::serve::{Endpoint, ServeOptions, Server};
    use std::io::Write;
    use std::time::Duration;
    let (mut sim, mut bus) = setup(BusOptions::default());
    let mut server = Server::bind(&Endpoint::Tcp("127.0.0.1:0".parse().unwrap())).unwrap();
    let addr = server.local_addr().unwrap();
    let client = std::thread::spawn(move || {
        let mut c = std::net::TcpStream::connect(addr).unwrap();
        // a PING to servo 1 starts the simulation's clock
        c.write_all(&[0xFF, 0xFF, 1, 2, 1, !(1u8 + 2 + 1)]).unwrap();
        std::thread::sleep(Duration::from_millis(600));
    });
    let options = ServeOptions {
        max_sim_time: Some(0.1),
        ..ServeOptions::realtime()
    };
    let slow = || {
        std::thread::sleep(Duration::from_millis(6));
        false
    };
    let report = server
        .run(&mut sim, &mut bus, &options, &slow, &mut |_| {})
        .unwrap();
    client.join().unwrap();
    assert!(report.missed_deadlines > 0, "the loop kept up: {report:?}");
    assert!(
        (sim.time() - 0.1).abs() < 1e-9,
        "served {} s of the 0.1 asked",
        sim.time()
    );
}
