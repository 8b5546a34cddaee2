//! `hsl-sim walk`: a walking engine of hsl-motion drives the simulated robot ([`crate::walk`]).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::Instant;

use anyhow::Context;
use hsl_motion::{Gait, WalkCommand};

use super::{
    finish_recording, parse_chunk_seconds, parse_in, parse_record_rate, parse_seconds,
    parse_servo_model, parse_velocity_products,
};
use crate::VelocityProducts;
use crate::record::{RecordError, RecorderOptions};
use crate::servo::ServoModelKind;
use crate::walk::{
    CommandSchedule, DEFAULT_LEG_P_GAIN, MAX_SPEED, MAX_YAW_RATE, WalkDriver, WalkOptions,
    WalkSummary,
};
use crate::{Model, Recorder, Sim, SimOptions};

/// `hsl-sim walk [--vx M/S] [--vy M/S] [--yaw-rate RAD/S | --commands FILE] [--seconds S] [--gait darwin|zmp]
/// [--params FILE] [--p-gain N] [--record FILE] [--seed N] [--field [--goals]] [--ball X,Y [--ball-size N]]`.
#[derive(clap::Args, Debug, Clone)]
pub struct WalkArgs {
    /// Forward velocity [m/s], -2..=2 (the engine's limits, walk.toml, bound it further).
    #[arg(long, default_value_t = 0.2, value_parser = parse_speed)]
    pub vx: f64,
    /// Leftward velocity [m/s], -2..=2.
    #[arg(long, default_value_t = 0.0, value_parser = parse_speed)]
    pub vy: f64,
    /// Turn rate, counter-clockwise [rad/s], -10..=10.
    #[arg(long, default_value_t = 0.0, value_parser = parse_yaw_rate)]
    pub yaw_rate: f64,
    /// Timed commands instead of --vx/--vy/--yaw-rate: lines `t vx vy yaw_rate` or `t stop`, t [s] from the
    /// start of the walk, increasing (`#` comments).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["vx", "vy", "yaw_rate"])]
    pub commands: Option<PathBuf>,
    /// Walking time [s], 0..=1e9, after the settle time.
    #[arg(long, default_value_t = 30.0, value_parser = parse_seconds)]
    pub seconds: f64,
    /// Standing before the walk [s], 0.5..=60: the engine blends from the zero pose into its walk-ready pose,
    /// then measures the gyro's zero-rate counts over 0.8 s standing still (a shorter settle walks on the
    /// nominal 512).
    #[arg(long, default_value_t = 3.0, value_parser = parse_settle)]
    pub settle: f64,
    /// The walking engine: `darwin` (the ROBOTIS Darwin-OP / OP3 walking module's gait) or `zmp` (ZMP
    /// preview control).
    #[arg(long, default_value = "darwin", value_parser = parse_gait)]
    pub gait: Gait,
    /// Gait parameters: a Darwin-OP `config.ini` or OP3 `param.yaml` (darwin), a `zmp.toml` (zmp).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// P gain register of the 12 leg servos [units], 1..=254.
    #[arg(long, default_value_t = DEFAULT_LEG_P_GAIN,
          value_parser = clap::value_parser!(u8).range(1..=254))]
    pub p_gain: u8,
    /// Seed of the sensor noise (0..=2^64-1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Record an MCAP file (ROS 2 profile); an existing file is refused unless --overwrite.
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
    /// Exact sensor readings: no noise, no bias.
    #[arg(long)]
    pub exact_sensors: bool,
    /// The scene: floor or field, goals, ball.
    #[command(flatten)]
    pub scene: super::SceneArgs,
}

fn parse_speed(s: &str) -> Result<f64, String> {
    parse_in(s, -MAX_SPEED, MAX_SPEED, "m/s")
}

fn parse_yaw_rate(s: &str) -> Result<f64, String> {
    parse_in(s, -MAX_YAW_RATE, MAX_YAW_RATE, "rad/s")
}

fn parse_settle(s: &str) -> Result<f64, String> {
    parse_in(s, 0.5, 60.0, "s")
}

fn parse_gait(s: &str) -> Result<Gait, String> {
    s.parse()
}

/// What `hsl-sim walk` did: the walk's summary and the run's.
#[derive(Clone, Debug)]
pub struct WalkReport {
    /// The walk.
    pub walk: WalkSummary,
    /// The gyro's zero-rate counts the engine measured standing, `None` if the settle was too short [counts].
    pub gyro_center: Option<[f64; 3]>,
    /// Simulated time, settle included [s].
    pub simulated: f64,
    /// Physics steps.
    pub steps: u64,
    /// Wall-clock time of the loop [s].
    pub wall: f64,
    /// The signal that stopped the run, if one did.
    pub interrupted: Option<i32>,
    /// Recording file and message count.
    pub recording: Option<(PathBuf, u64)>,
    /// The ball's line of the summary (`None` without a ball).
    pub ball: Option<String>,
}

impl std::fmt::Display for WalkReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.walk)?;
        if let Some(b) = &self.ball {
            writeln!(f, "{b}")?;
        }
        match self.gyro_center {
            Some(c) => writeln!(
                f,
                "gyro centre        {:.1} {:.1} {:.1} counts (measured standing)",
                c[0], c[1], c[2]
            )?,
            None => writeln!(
                f,
                "gyro centre        not measured (the settle was too short): nominal counts"
            )?,
        }
        writeln!(
            f,
            "simulated time     {:.3} s ({} steps)",
            self.simulated, self.steps
        )?;
        writeln!(f, "wall time          {:.3} s", self.wall)?;
        writeln!(
            f,
            "real-time factor   {:.2}x",
            self.simulated / self.wall.max(1e-9)
        )?;
        if let Some(sig) = self.interrupted {
            writeln!(f, "interrupted        yes ({})", super::signal_name(sig))?;
        }
        if let Some((p, n)) = &self.recording {
            writeln!(f, "recording          {} ({} messages)", p.display(), n)?;
        }
        Ok(())
    }
}

/// Runs `hsl-sim walk`; `stop` is polled every step, the recording is finished in every case.
pub fn walk(args: &WalkArgs, stop: &AtomicI32) -> anyhow::Result<WalkReport> {
    let dt = SimOptions::default().dt;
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
    // The command file's errors name the file and line: no context to add.
    let schedule = match &args.commands {
        Some(f) => CommandSchedule::load(f)?,
        None => CommandSchedule::constant(WalkCommand::walk(args.vx, args.vy, args.yaw_rate)),
    };
    let options = SimOptions {
        servo_model: args.servo_model,
        velocity_products: args.velocity_products,
        sensor_noise: !args.exact_sensors,
        scene: args.scene.scene().map_err(anyhow::Error::msg)?,
        ..SimOptions::default()
    };
    let model = Model::builtin(options).context("cannot load the robot")?;
    let mut sim = Sim::new(model, args.seed)?;
    let walk_options = WalkOptions {
        gait: args.gait,
        params: args.params.clone(),
        leg_p_gain: args.p_gain,
        settle: args.settle,
    };
    let mut driver = WalkDriver::new(&mut sim, &walk_options, schedule)
        .context("cannot set up the walking engine")?;
    if let Some(p) = &args.record {
        let opts = RecorderOptions {
            overwrite: args.overwrite,
            chunk_duration: args.chunk_seconds,
            ..RecorderOptions::default()
        };
        let every = (1.0 / (args.record_rate * dt)).round().max(1.0) as u64;
        sim.attach_recorder(Recorder::create_with(p, &opts)?, every)?;
    }
    let steps = driver.total_steps(&sim, args.seconds);
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% sim {msg} eta {eta}")
                .expect("valid template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let start = Instant::now();
    let mut interrupted = None;
    let mut result = Ok(());
    for k in 0..steps {
        let sig = stop.load(Ordering::Relaxed);
        if sig != 0 {
            interrupted = Some(sig);
            break;
        }
        if let Err(e) = driver.step(&mut sim) {
            result = Err(e);
            break;
        }
        if k % 100 == 0 {
            bar.set_position(k);
            bar.set_message(format!("{:.2} s", sim.time()));
        }
    }
    if interrupted.is_none() {
        interrupted = Some(stop.load(Ordering::Relaxed)).filter(|&s| s != 0);
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let recording = finish_recording(&mut sim)?;
    result.context("the walk failed")?;
    Ok(WalkReport {
        walk: driver.summary(&sim),
        gyro_center: driver.gyro_center(),
        simulated: sim.time(),
        steps: sim.step_count(),
        wall,
        interrupted,
        recording,
        ball: super::ball_line(&sim),
    })
}
