//! A robot program in the Darwin-OP framework's pattern against `hsl-sim serve --tcp PORT --realtime`: every 8 ms
//! one SYNC_WRITE of the 20 goal positions (the squat scenario's leg IK) and one BULK_READ of the 20 servos'
//! present positions, the CM730's gyro and accelerometer and both foot boards, over Protocol 1.0. Counts the
//! cycles whose BULK_READ did not complete before the next cycle (missed) and those that overran the period.
//!
//! `cargo run -p hsl-sim --features serve --example darwin_client -- 127.0.0.1:5000 [seconds, 60]`, or over the
//! serial port of `hsl-sim serve --pty --link /tmp/hsl-ttyUSB0 --realtime`: `... -- /tmp/hsl-ttyUSB0 [seconds]`
//! (an argument with a `/` is a device path, opened in raw mode as the Darwin-OP framework opens its port).

use std::fs::File;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::poll::{PollFd, PollFlags, PollTimeout};
use nix::sys::termios;

use hsl_dxl::{Direction, Frame, InstructionPacket, Parser, Protocol, code};
use hsl_sim::scenario::{SQUAT_LEG_P_GAIN, Scenario, ScenarioKind};
use hsl_sim::{Model, SimOptions};

const PERIOD: Duration = Duration::from_millis(8);

/// The robot's bus: TCP, or a serial device (the pseudo-terminal of `hsl-sim serve --pty`).
enum Link {
    Tcp(TcpStream),
    Tty(File),
}

impl Link {
    fn open(addr: &str) -> Link {
        if !addr.contains('/') {
            let s = TcpStream::connect(addr).expect("connect");
            s.set_nodelay(true).unwrap();
            s.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
            return Link::Tcp(s);
        }
        let f = File::options()
            .read(true)
            .write(true)
            .open(addr)
            .unwrap_or_else(|e| panic!("open {addr}: {e}"));
        let mut t = termios::tcgetattr(f.as_fd()).expect("a terminal");
        termios::cfmakeraw(&mut t);
        termios::tcsetattr(f.as_fd(), termios::SetArg::TCSANOW, &t).unwrap();
        Link::Tty(f)
    }
    fn send(&mut self, bytes: &[u8]) {
        match self {
            Link::Tcp(s) => s.write_all(bytes).unwrap(),
            Link::Tty(f) => f.write_all(bytes).unwrap(),
        }
    }
    /// What arrives within about 1 ms (0 bytes: nothing did).
    fn recv(&mut self, buf: &mut [u8]) -> usize {
        match self {
            Link::Tcp(s) => match s.read(buf) {
                Ok(0) => panic!("the server closed the connection"),
                Ok(n) => n,
                Err(_) => 0,
            },
            Link::Tty(f) => {
                let mut fds = [PollFd::new(f.as_fd(), PollFlags::POLLIN)];
                match nix::poll::poll(&mut fds, PollTimeout::from(1u8)) {
                    Ok(0) | Err(nix::errno::Errno::EINTR) => 0,
                    Ok(_) => {
                        if fds[0]
                            .revents()
                            .is_some_and(|r| r.contains(PollFlags::POLLHUP))
                        {
                            panic!("the server closed the serial port");
                        }
                        f.read(buf).unwrap()
                    }
                    Err(e) => panic!("poll the serial port: {e}"),
                }
            }
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let addr = args
        .next()
        .expect("usage: darwin_client HOST:PORT|DEVICE [seconds]");
    let seconds: f64 = args.next().map_or(60.0, |s| s.parse().expect("seconds"));
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut squat = Scenario::new(ScenarioKind::Squat, &model).unwrap();
    // Joint index → (ID, ticks of q) from the robot configuration, as the robot's own code has it.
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
    let mut s = Link::open(&addr);
    let mut parser = Parser::new(Protocol::V1, Direction::ToHost);
    let mut buf = [0u8; 4096];
    let mut transact = |s: &mut Link, bytes: &[u8], expect: usize, deadline: Instant| {
        s.send(bytes);
        let mut got = Vec::new();
        while got.len() < expect && Instant::now() < deadline {
            let n = s.recv(&mut buf);
            parser.push(&buf[..n]);
            while let Some(f) = parser.next_frame() {
                if let Frame::Status(p) = f {
                    got.push(p);
                }
            }
        }
        got
    };
    let encode = |id: u8, inst: u8, p: Vec<u8>| {
        InstructionPacket::new(id, inst, p)
            .encode(Protocol::V1)
            .unwrap()
    };
    // The framework's start: the CM730's Dynamixel power on, the leg gains (the squat's P).
    let far = || Instant::now() + Duration::from_secs(1);
    transact(&mut s, &encode(200, code::WRITE, vec![24, 1]), 1, far());
    for &(i, id, _, _) in &joints {
        let name = &model.description.joints[i].name;
        if name.contains("hip") || name.contains("knee") || name.contains("ankle") {
            let p = u8::try_from(SQUAT_LEG_P_GAIN).unwrap();
            transact(&mut s, &encode(id, code::WRITE, vec![28, p]), 1, far());
        }
    }
    let mut bulk = vec![0u8];
    for &(_, id, _, _) in &joints {
        bulk.extend_from_slice(&[2, id, 36]);
    }
    bulk.extend_from_slice(&[12, 200, 38, 10, 111, 26, 10, 112, 26]);
    let bulk = encode(254, code::BULK_READ, bulk);
    let expect = joints.len() + 3;
    let knee = joints
        .iter()
        .position(|&(i, ..)| model.description.joints[i].name == "r_knee")
        .unwrap();
    let cycles = (seconds / PERIOD.as_secs_f64()).round() as u64;
    let (mut missed, mut overruns, mut worst) = (0u64, 0u64, Duration::ZERO);
    let (mut knee_min, mut knee_max) = (u16::MAX, 0u16);
    let (mut weight_min, mut weight_max) = (f64::MAX, 0.0f64);
    let start = Instant::now();
    for k in 0..cycles {
        let due = start + PERIOD * k as u32;
        let t = k as f64 * PERIOD.as_secs_f64();
        let q = squat.goals(t, model.num_joints()).unwrap();
        let mut p = vec![30, 2];
        for &(i, id, center, dir) in &joints {
            let ticks = (center + q[i] * dir * 4096.0 / std::f64::consts::TAU).round() as u16;
            p.push(id);
            p.extend_from_slice(&ticks.to_le_bytes());
        }
        let began = Instant::now();
        transact(&mut s, &encode(254, code::SYNC_WRITE, p), 0, due);
        let replies = transact(&mut s, &bulk, expect, due + PERIOD);
        let took = began.elapsed();
        worst = worst.max(took);
        // By ID: a late status packet of an earlier cycle must not be taken for this one's.
        let by_id = |id: u8| replies.iter().rev().find(|r| r.id == id && r.error == 0);
        let complete = joints.iter().all(|&(_, id, ..)| by_id(id).is_some())
            && [200, 111, 112].iter().all(|&id| by_id(id).is_some());
        if !complete {
            missed += 1;
        } else {
            let p = &by_id(joints[knee].1).unwrap().params;
            let ticks = u16::from_le_bytes([p[0], p[1]]);
            knee_min = knee_min.min(ticks);
            knee_max = knee_max.max(ticks);
            let fsr: f64 = [111u8, 112]
                .iter()
                .map(|&id| &by_id(id).unwrap().params)
                .flat_map(|p| (0..4).map(|c| u16::from_le_bytes([p[2 * c], p[2 * c + 1]])))
                .map(|c| f64::from(c) / 1000.0)
                .sum();
            if t > 1.0 {
                weight_min = weight_min.min(fsr);
                weight_max = weight_max.max(fsr);
            }
        }
        if Instant::now() > due + PERIOD {
            overruns += 1;
        }
        if let Some(wait) = (due + PERIOD).checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    println!(
        "{cycles} cycles of {} ms: {missed} missed (BULK_READ incomplete), {overruns} overran the period, \
         slowest cycle {:.2} ms\nright knee {knee_min}..{knee_max} ticks (the squat), feet carry \
         {weight_min:.1}..{weight_max:.1} N after the first second",
        PERIOD.as_millis(),
        worst.as_secs_f64() * 1e3
    );
}
