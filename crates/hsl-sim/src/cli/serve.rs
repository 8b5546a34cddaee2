//! `hsl-sim serve`: the simulated robot behind a virtual Dynamixel bus on a pseudo-terminal or a TCP port.

use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};

use anyhow::Context;

use super::{
    finish_recording, parse_chunk_seconds, parse_record_rate, parse_seconds, parse_servo_model,
    parse_velocity_products, parse_voltage,
};
use crate::VelocityProducts;
use crate::bus::serve::{Endpoint, ServeOptions, ServeReport, Server};
use crate::bus::{At, BusError, BusOptions, Cycle, FaultOptions, SimBus, TimeMode};
use crate::record::{RecordError, RecorderOptions};
use crate::servo::ServoModelKind;
use crate::{Model, Recorder, Sim, SimOptions};

/// `hsl-sim serve [--pty [--link PATH] | --tcp PORT] [--protocol 1|2] [--realtime] [--record FILE]`.
#[derive(clap::Args, Debug, Clone)]
pub struct ServeArgs {
    /// Serve on a pseudo-terminal (the default): its slave path is printed; open it as the serial port.
    #[arg(long, conflicts_with = "tcp")]
    pub pty: bool,
    /// A stable symbolic link to the pseudo-terminal, e.g. /tmp/hsl-ttyUSB0 (removed at the end; an existing
    /// path is refused unless it is a stale link to a pseudo-terminal that is gone).
    #[arg(long, value_name = "PATH", conflicts_with = "tcp")]
    pub link: Option<PathBuf>,
    /// Serve on this TCP port instead (one client at a time), 0 = any free port (printed).
    #[arg(long, value_name = "PORT")]
    pub tcp: Option<u16>,
    /// The address the TCP port listens on.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST), requires = "tcp")]
    pub bind: IpAddr,
    /// The servos' firmware: Dynamixel Protocol 1 or 2.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub protocol: u8,
    /// Real time: the simulation runs on the wall clock from the first byte a client sends (missed deadlines
    /// are counted). Default: lockstep, the simulation advances --cycle-steps steps per bus cycle.
    #[arg(long)]
    pub realtime: bool,
    /// Lockstep: simulation steps per bus cycle, 1..=10000 (8 × 1 ms: the Darwin-OP framework's cycle).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=10000),
          conflicts_with = "realtime")]
    pub cycle_steps: u32,
    /// Lockstep: a cycle ends every N instruction packets (1..=1000000) instead of at every SYNC_WRITE.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1_000_000),
          conflicts_with = "realtime")]
    pub cycle_transactions: Option<u32>,
    /// Real time: a step that starts more than this late is a missed deadline [s], 1e-6..=1.
    #[arg(long, default_value_t = 0.001, value_parser = parse_tolerance, requires = "realtime")]
    pub deadline_tolerance: f64,
    /// Stop after this much simulated time [s] (default: until SIGINT/SIGTERM).
    #[arg(long, value_parser = parse_seconds)]
    pub seconds: Option<f64>,
    /// Start with the CM730's Dynamixel power off (the servos answer once the host writes dxl_power = 1).
    #[arg(long)]
    pub dxl_power_off: bool,
    /// Seed of the sensor noise (0..=2^64-1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Record an MCAP file (ROS 2 profile) of the served simulation, with the bus's raw packets on
    /// /bus/packets. An existing file is refused unless --overwrite; SIGINT/SIGTERM finish it.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Replace an existing --record file.
    #[arg(long, requires = "record")]
    pub overwrite: bool,
    /// Recording rate [Hz], > 0 and at most the step rate.
    #[arg(long, default_value_t = 100.0, value_parser = parse_record_rate)]
    pub record_rate: f64,
    /// Longest chunk of the recording [s of simulated time], 0.001..=3600.
    #[arg(long, default_value_t = 1.0, value_parser = parse_chunk_seconds)]
    pub chunk_seconds: f64,
    /// Servo parameters: `identified` or `datasheet`.
    #[arg(long, default_value = "identified", value_parser = parse_servo_model)]
    pub servo_model: ServoModelKind,
    /// The free motion's velocity-product forces: `semi-implicit` (rapier's) or `explicit` (as MuJoCo's
    /// implicitfast; about 14 % less CPU per step).
    #[arg(long, default_value = "semi-implicit", value_parser = parse_velocity_products)]
    pub velocity_products: VelocityProducts,
    /// Servo supply voltage [V], 6..=20.
    #[arg(long, value_name = "VOLTS", value_parser = parse_voltage)]
    pub supply_voltage: Option<f64>,
    /// Exact sensor readings: no noise, no bias.
    #[arg(long)]
    pub exact_sensors: bool,
    /// Fault injection: each status packet is lost with probability P, 0..=1.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    pub drop_status: f64,
    /// Fault injection: each status packet (not lost) has its checksum/CRC corrupted with probability P, 0..=1.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    pub corrupt_status: f64,
    /// Fault injection: servo ID stops answering (off the line) from the start, from T seconds of simulated
    /// time (`ID@T`), or from lockstep cycle N (`ID@cN`). Repeatable.
    #[arg(long, value_name = "ID[@T]", value_parser = parse_mute)]
    pub mute_id: Vec<(u8, At)>,
    /// Fault injection: servo ID shuts down with an overload alarm at T seconds (`ID@T`) or lockstep cycle N
    /// (`ID@cN`): overload bit in its status, torque off, alarm LED. Repeatable.
    #[arg(long, value_name = "ID@T", value_parser = parse_overload)]
    pub overload_id: Vec<(u8, At)>,
    /// Fault injection: the overload condition of servo ID (one of `--overload-id`) goes away at T seconds
    /// (`ID@T`) or lockstep cycle N (`ID@cN`). The robot code then recovers as on the robot: Protocol 1.0 by
    /// writing the torque limit and torque enable again, 2.0 by a REBOOT. Repeatable.
    #[arg(long, value_name = "ID@T", value_parser = parse_overload)]
    pub overload_clear: Vec<(u8, At)>,
    /// Seed of the fault injection's random draws (0..=2^64-1).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub fault_seed: u64,
}

fn parse_probability(s: &str) -> Result<f64, String> {
    super::parse_in(s, 0.0, 1.0, "")
}

/// `ID`, `ID@T` (seconds of simulated time, optionally suffixed `s`) or `ID@cN` (lockstep cycle N).
fn parse_fault_at(s: &str, when_required: bool) -> Result<(u8, At), String> {
    let (id, when) = match s.split_once('@') {
        Some((id, w)) => (id, Some(w)),
        None => (s, None),
    };
    let id: u8 = id
        .trim()
        .parse()
        .map_err(|_| format!("`{id}` is not a Dynamixel ID (0..=253)"))?;
    if id > 253 {
        return Err(format!("ID {id} is outside 0..=253"));
    }
    let at = match when.map(str::trim) {
        None if when_required => {
            return Err(format!(
                "`{s}`: give the time as ID@T (seconds) or ID@cN (lockstep cycle)"
            ));
        }
        None => At::START,
        Some(w) => match w.strip_prefix('c') {
            Some(n) => At::Cycle(
                n.parse()
                    .map_err(|_| format!("`{w}`: cN needs a cycle number N ≥ 0"))?,
            ),
            None => At::Time(super::parse_in(
                w.strip_suffix('s').unwrap_or(w),
                0.0,
                1e9,
                "s",
            )?),
        },
    };
    Ok((id, at))
}

fn parse_mute(s: &str) -> Result<(u8, At), String> {
    parse_fault_at(s, false)
}

fn parse_overload(s: &str) -> Result<(u8, At), String> {
    parse_fault_at(s, true)
}

fn parse_tolerance(s: &str) -> Result<f64, String> {
    super::parse_in(s, 1e-6, 1.0, "s")
}

impl ServeArgs {
    /// The bus options of these flags.
    pub fn bus_options(&self) -> BusOptions {
        let protocol = if self.protocol == 2 {
            hsl_dxl::Protocol::V2
        } else {
            hsl_dxl::Protocol::V1
        };
        let time = if self.realtime {
            TimeMode::External
        } else {
            TimeMode::Lockstep {
                steps: self.cycle_steps,
                cycle: self
                    .cycle_transactions
                    .map_or(Cycle::SyncWrite, Cycle::Transactions),
            }
        };
        BusOptions {
            protocol,
            time,
            dxl_power: !self.dxl_power_off,
            faults: FaultOptions {
                seed: self.fault_seed,
                drop_status: self.drop_status,
                corrupt_status: self.corrupt_status,
                mute: self.mute_id.clone(),
                overload: self.overload_id.clone(),
                overload_clear: self.overload_clear.clone(),
            },
            ..BusOptions::default()
        }
    }

    fn endpoint(&self) -> Endpoint {
        match self.tcp {
            Some(port) => Endpoint::Tcp(SocketAddr::new(self.bind, port)),
            None => Endpoint::Pty {
                link: self.link.clone(),
            },
        }
    }
}

/// Runs `hsl-sim serve`: prints `listening on …` (the pseudo-terminal path or the TCP address) on standard
/// output, serves until `stop` holds a signal (or `--seconds`), finishes the recording in every case and
/// returns the report.
pub fn serve(
    args: &ServeArgs,
    stop: &AtomicI32,
) -> anyhow::Result<(ServeReport, Option<(PathBuf, u64)>)> {
    let dt = SimOptions::default().dt;
    if args.dxl_power_off && args.protocol == 2 {
        anyhow::bail!(
            "--dxl-power-off with --protocol 2: the CM730 speaks Protocol 1.0 only, so no 2.0 client could switch \
             the servos on"
        );
    }
    if args.record_rate > (1.0 / dt) * (1.0 + 1e-9) {
        anyhow::bail!(
            "--record-rate {} Hz is faster than the step rate {} Hz",
            args.record_rate,
            1.0 / dt
        );
    }
    if let Some(p) = &args.record
        && !args.overwrite
        && std::fs::symlink_metadata(p).is_ok()
    {
        return Err(RecordError::Exists { path: p.clone() }.into());
    }
    let options = SimOptions {
        servo_model: args.servo_model,
        velocity_products: args.velocity_products,
        supply_voltage: args.supply_voltage,
        sensor_noise: !args.exact_sensors,
        ..SimOptions::default()
    };
    let model = Model::builtin(options).context("cannot load the robot")?;
    let mut sim = Sim::new(model, args.seed)?;
    let mut bus = SimBus::new(&mut sim, args.bus_options()).map_err(|e| match &e {
        // Name the flag of a bad fault option (an ID that is not a servo on the bus, one listed twice).
        BusError::BadOption { option, .. } => {
            let flag = match *option {
                "mute" => "--mute-id",
                "overload" => "--overload-id",
                "overload_clear" => "--overload-clear",
                "drop_status" => "--drop-status",
                "corrupt_status" => "--corrupt-status",
                _ => return anyhow::Error::new(e),
            };
            anyhow::anyhow!("{flag}: {e}")
        }
        _ => anyhow::Error::new(e),
    })?;
    let mut server = Server::bind(&args.endpoint())?;
    if let Some(p) = &args.record {
        let opts = RecorderOptions {
            overwrite: args.overwrite,
            chunk_duration: args.chunk_seconds,
            ..RecorderOptions::default()
        };
        let every = (1.0 / (args.record_rate * dt)).round().max(1.0) as u64;
        sim.attach_recorder(Recorder::create_with(p, &opts)?, every)?;
        // The bus's raw packets go next to the robot's state, on /bus/packets.
        bus.set_recording(true);
    }
    let ids: Vec<String> = bus.devices().map(|(d, _)| d.id().to_string()).collect();
    let time = if args.realtime {
        "real time".to_string()
    } else {
        match args.cycle_transactions {
            Some(n) => format!("lockstep, {} steps every {n} packets", args.cycle_steps),
            None => format!("lockstep, {} steps per SYNC_WRITE", args.cycle_steps),
        }
    };
    {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(
            out,
            "{} bus, IDs {} ({time})",
            bus.protocol(),
            ids.join(" ")
        );
        let f = &args.bus_options().faults;
        if f.any() {
            let list = |l: &[(u8, At)]| {
                l.iter()
                    .map(|(id, at)| format!("{id} at {at}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let _ = writeln!(
                out,
                "faults (seed {}): status lost {}, corrupted {}, muted [{}], overload [{}], overload cleared [{}]",
                f.seed,
                f.drop_status,
                f.corrupt_status,
                list(&f.mute),
                list(&f.overload),
                list(&f.overload_clear)
            );
        }
        let _ = writeln!(out, "listening on {}", server.describe());
        let _ = out.flush();
    }
    let serve_options = ServeOptions {
        realtime: args.realtime,
        deadline_tolerance: std::time::Duration::from_secs_f64(args.deadline_tolerance),
        max_sim_time: args.seconds,
        ..ServeOptions::lockstep()
    };
    let result = server.run(
        &mut sim,
        &mut bus,
        &serve_options,
        &|| stop.load(Ordering::Relaxed) != 0,
        &mut |e| super::print_err(&e.to_string()),
    );
    drop(server);
    // Finish the recording whatever happened, then report.
    let recording = finish_recording(&mut sim)?;
    let report = result.context("serving the bus failed")?;
    Ok((report, recording))
}
