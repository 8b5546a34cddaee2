//! The `hsl-sim` command line (feature `cli`): argument parsing and validation, the run loop with its
//! progress bar, signal handling, the end summary, and `hsl-sim recover`.
//!
//! Exit codes: 0 success, 1 a runtime error (the robot does not load, the recording cannot be written, ...),
//! 2 a usage error (an unknown flag, a value out of range), 128 + n after signal n (130 SIGINT, 143 SIGTERM,
//! 129 SIGHUP; the recording is finished first). A closed standard output (`hsl-sim | head`) ends the output
//! quietly.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::Instant;

use anyhow::Context;
use clap::{CommandFactory, Parser, Subcommand};

use crate::VelocityProducts;
pub use crate::fall::FallDetector;
use crate::record::{RecordError, RecorderOptions, StartStamp};
use crate::scenario::{Scenario, ScenarioKind};
use crate::servo::ServoModelKind;
use crate::{Model, Recorder, Sim, SimOptions};

#[cfg(unix)]
mod serve;
mod walk;
#[cfg(unix)]
pub use serve::{ServeArgs, serve};
pub use walk::{WalkArgs, WalkReport, walk};

/// Headless simulation of the MRL-HSL humanoid (rapier3d multibody, Dynamixel servo models).
#[derive(Parser, Debug, Clone)]
#[command(
    name = "hsl-sim",
    version,
    about,
    args_conflicts_with_subcommands = true,
    allow_negative_numbers = true
)]
pub struct Cli {
    /// A tool instead of a simulation run.
    #[command(subcommand)]
    pub command: Option<Tool>,
    /// The simulation run.
    #[command(flatten)]
    pub run: Args,
}

/// The tools of the binary.
#[derive(Subcommand, Debug, Clone)]
pub enum Tool {
    /// Rewrite a truncated MCAP recording (a run killed outright) into a complete file: every whole chunk is
    /// kept, with a new summary and indexes.
    Recover(RecoverArgs),
    /// Serve the simulated robot on a virtual Dynamixel bus (a pseudo-terminal or TCP): the robot's own code
    /// (the ROBOTIS dynamixel-sdk, the Darwin-OP framework) drives it as it drives the real one.
    #[cfg(unix)]
    Serve(ServeArgs),
    /// Walk: a walking engine of hsl-motion (Darwin-OP style or ZMP preview control) drives the simulated
    /// robot through its servo registers; the summary measures the walk against the engine's plan.
    #[command(allow_negative_numbers = true)]
    Walk(WalkArgs),
}

/// `hsl-sim recover FILE [-o OUT]`.
#[derive(clap::Args, Debug, Clone)]
pub struct RecoverArgs {
    /// The truncated recording.
    #[arg(value_name = "FILE")]
    pub input: PathBuf,
    /// The complete file to write [default: FILE with `.recovered.mcap` in place of `.mcap`].
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Replace OUT if it exists.
    #[arg(long, visible_alias = "force")]
    pub overwrite: bool,
}

/// The flags of a simulation run. Every numeric value is range-checked as it is parsed.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scenario: stand (hold the zero pose), squat (chest height sine via leg IK), wave (hand
    /// circle via arm IK), look (head tracks a moving point via look-at IK).
    #[arg(default_value = "stand", value_parser = parse_scenario)]
    pub scenario: ScenarioKind,
    /// Simulated duration [s], 0..=1e9.
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds)]
    pub seconds: f64,
    /// Physics timestep [s], 1e-6..=0.05.
    #[arg(long, default_value_t = 0.001, value_parser = parse_dt)]
    pub dt: f64,
    /// Servo firmware rate [Hz], 10..=100000.
    #[arg(long, default_value_t = 1000.0, value_parser = parse_servo_rate)]
    pub servo_rate: f64,
    /// Seed of the sensor noise (0..=2^64-1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Record an MCAP file (ROS 2 profile). An existing file is refused unless --overwrite; the file is
    /// created once the robot has loaded.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Replace an existing --record file.
    #[arg(long, visible_alias = "force", requires = "record")]
    pub overwrite: bool,
    /// Recording rate [Hz], > 0 and at most the step rate 1/dt (rounded to a whole number of steps).
    #[arg(long, default_value_t = 100.0, value_parser = parse_record_rate)]
    pub record_rate: f64,
    /// Stamp of simulation time 0 in the recording: `sim` (stamps = simulation time, play back with
    /// /clock and use_sim_time), `now` (the wall clock at start) or a UNIX time [s].
    #[arg(long, default_value = "sim", value_name = "sim|now|SECONDS", value_parser = parse_start_stamp)]
    pub start_stamp: StartStamp,
    /// Longest chunk of the recording [s of simulated time], 0.001..=3600: a run killed outright loses at
    /// most this much (`hsl-sim recover` rewrites the rest into a complete file).
    #[arg(long, default_value_t = 1.0, value_parser = parse_chunk_seconds)]
    pub chunk_seconds: f64,
    /// A robot URDF instead of the built-in MRL-HSL.
    #[arg(long, value_name = "PATH")]
    pub urdf: Option<PathBuf>,
    /// The robot configuration (robot.toml) of --urdf; without it every joint gets an MX-106.
    #[arg(long, value_name = "PATH", requires = "urdf")]
    pub config: Option<PathBuf>,
    /// rapier solver iterations per step, 1..=50 (each one rebuilds the multibody mass matrix).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=50))]
    pub solver_iterations: u64,
    /// The velocity-product (Coriolis, centrifugal, gyroscopic) forces of the free motion: `semi-implicit`
    /// (rapier's, energy-stable) or `explicit` (as MuJoCo's implicitfast; about 14 % less CPU per step).
    #[arg(long, default_value = "semi-implicit", value_parser = parse_velocity_products)]
    pub velocity_products: VelocityProducts,
    /// Servo parameters: `identified` (measured on real servos) or `datasheet` (the ROBOTIS datasheet read
    /// back, for comparison).
    #[arg(long, default_value = "identified", value_parser = parse_servo_model)]
    pub servo_model: ServoModelKind,
    /// Servo supply voltage [V], 6..=20 (default: the configuration's, 12 V for the MRL-HSL).
    #[arg(long, value_name = "VOLTS", value_parser = parse_voltage)]
    pub supply_voltage: Option<f64>,
    /// Exact sensor readings: no noise, no bias (the noise is on by default).
    #[arg(long)]
    pub exact_sensors: bool,
    /// The scene: floor or field, goals, ball.
    #[command(flatten)]
    pub scene: SceneArgs,
}

fn parse_scenario(s: &str) -> Result<ScenarioKind, String> {
    s.parse()
}

fn parse_servo_model(s: &str) -> Result<ServoModelKind, String> {
    s.parse()
}

fn parse_velocity_products(s: &str) -> Result<VelocityProducts, String> {
    s.parse()
}

/// A finite number in `lo..=hi` [unit].
fn parse_in(s: &str, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} {unit} is outside {lo}..={hi} {unit}"))
    }
}

/// `--field [--goals] [--ball X,Y] [--ball-size N]`: the scene of `stand`/`squat`/... and `walk`
/// ([`crate::SceneOptions`]).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SceneArgs {
    /// Stand on a RoboCup KidSize field of artificial turf (9 m x 6 m, the robot on the centre mark facing +x)
    /// instead of the flat floor.
    #[arg(long)]
    pub field: bool,
    /// Goals (posts, crossbars and nets as colliders) at both ends of the field.
    #[arg(long, requires = "field")]
    pub goals: bool,
    /// A ball resting at X,Y [m] (world = field frame: origin the centre mark, x towards the goal ahead).
    #[arg(long, value_name = "X,Y", value_parser = parse_ball, allow_hyphen_values = true)]
    pub ball: Option<[f64; 2]>,
    /// The ball's FIFA size, 1..=5 (1: r 0.07 m, 0.205 kg; 5: r 0.1125 m, 0.43 kg).
    #[arg(long, default_value_t = 1, requires = "ball",
          value_parser = clap::value_parser!(u8).range(1..=5))]
    pub ball_size: u8,
}

impl SceneArgs {
    /// The scene these flags ask for; a ball off the ground is an error naming the flag.
    pub fn scene(&self) -> Result<crate::SceneOptions, String> {
        let mut s = if self.field {
            crate::SceneOptions::field(self.goals, None)
        } else {
            crate::SceneOptions::default()
        };
        if let Some(p) = self.ball {
            s.ball =
                Some(crate::BallOptions::fifa_size(self.ball_size, p).map_err(|e| e.to_string())?);
        }
        s.validate().map_err(|e| match self.ball {
            Some([x, y]) => format!("--ball {x},{y}: {e}"),
            None => e.to_string(),
        })?;
        Ok(s)
    }
}

/// `X,Y`: two finite numbers [m].
fn parse_ball(s: &str) -> Result<[f64; 2], String> {
    let bad = || format!("`{s}` is not X,Y (two numbers in metres, e.g. 0.3,-0.05)");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    let num = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match (num(x), num(y)) {
        (Some(x), Some(y)) => Ok([x, y]),
        _ => Err(bad()),
    }
}

/// The line the summaries add for a ball: where it ended and where it started [m].
fn ball_line(sim: &Sim) -> Option<String> {
    let b = sim.ball_state().ok()?;
    let start = sim.model().options.scene.ball?.position;
    Some(format!(
        "ball               {:.3} {:.3} m (started at {:.3} {:.3} m)",
        b.position.x, b.position.y, start[0], start[1]
    ))
}

fn parse_voltage(s: &str) -> Result<f64, String> {
    parse_in(s, 6.0, 20.0, "V")
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    parse_in(s, 0.0, 1e9, "s")
}

fn parse_dt(s: &str) -> Result<f64, String> {
    parse_in(s, 1e-6, 0.05, "s")
}

fn parse_servo_rate(s: &str) -> Result<f64, String> {
    parse_in(s, 10.0, 1e5, "Hz")
}

fn parse_chunk_seconds(s: &str) -> Result<f64, String> {
    parse_in(s, 1e-3, 3600.0, "s")
}

/// Detaches and finishes the sim's recorder, if any: the file and its message count.
fn finish_recording(sim: &mut Sim) -> Result<Option<(PathBuf, u64)>, RecordError> {
    sim.detach_recorder()
        .map(|r| r.finish().map(|s| (s.path, s.message_count)))
        .transpose()
}

fn parse_record_rate(s: &str) -> Result<f64, String> {
    let v = parse_in(s, 0.0, 1e6, "Hz")?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("the rate must be above 0 Hz".into())
    }
}

fn parse_start_stamp(s: &str) -> Result<StartStamp, String> {
    match s {
        "sim" => return Ok(StartStamp::SimTime),
        "now" => return Ok(StartStamp::WallClock),
        _ => {}
    }
    let bad = || format!("`{s}` is not `sim`, `now` or a UNIX time in seconds (e.g. 1700000000.5)");
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    let digits = |x: &str| x.bytes().all(|b| b.is_ascii_digit());
    if int.is_empty() && frac.is_empty() || !digits(int) || !digits(frac) {
        return Err(bad());
    }
    if frac.len() > 9 {
        return Err(format!("`{s}`: at most 9 decimals (nanoseconds)"));
    }
    let secs: u64 = if int.is_empty() {
        0
    } else {
        int.parse().map_err(|_| bad())?
    };
    let frac_ns: u64 = format!("{frac:0<9}").parse().map_err(|_| bad())?;
    match secs
        .checked_mul(1_000_000_000)
        .and_then(|ns| ns.checked_add(frac_ns))
    {
        Some(ns) if ns <= StartStamp::LATEST_NS => Ok(StartStamp::Nanoseconds(ns)),
        _ => Err(format!(
            "{s} s is beyond the last start a ROS 2 stamp (int32 seconds) can hold, {} s",
            StartStamp::LATEST_NS / 1_000_000_000
        )),
    }
}

impl Args {
    /// Checks what the per-flag parsers cannot see: combinations of flags.
    pub fn validate(&self) -> Result<(), String> {
        let step_rate = 1.0 / self.dt;
        if self.record_rate > step_rate * (1.0 + 1e-9) {
            return Err(format!(
                "--record-rate {} Hz is faster than the step rate {step_rate} Hz (--dt {} s)",
                self.record_rate, self.dt
            ));
        }
        Ok(())
    }

    /// Steps between two recorded samples: `1 / (record_rate · dt)`, rounded, at least 1.
    pub fn record_every(&self) -> u64 {
        (1.0 / (self.record_rate * self.dt)).round().max(1.0) as u64
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct Summary {
    /// Simulated time [s].
    pub simulated: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock time of the loop [s].
    pub wall: f64,
    /// Whether the robot fell: see [`FallDetector`].
    pub fell: bool,
    /// Worst |q − goal| over the run [rad] and its joint.
    pub worst_tracking: (f64, String),
    /// The signal that stopped the run (2 = SIGINT, 15 = SIGTERM, 1 = SIGHUP), if one did.
    pub interrupted: Option<i32>,
    /// Recording file and message count.
    pub recording: Option<(PathBuf, u64)>,
    /// The ball's line of the summary (`None` without a ball).
    pub ball: Option<String>,
}

/// The name of a signal the binary handles.
pub fn signal_name(sig: i32) -> String {
    match sig {
        1 => "SIGHUP".into(),
        2 => "SIGINT (Ctrl-C)".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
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
        writeln!(
            f,
            "fell               {}",
            if self.fell { "yes" } else { "no" }
        )?;
        writeln!(
            f,
            "worst tracking     {:.4} rad ({})",
            self.worst_tracking.0, self.worst_tracking.1
        )?;
        if let Some(b) = &self.ball {
            writeln!(f, "{b}")?;
        }
        if let Some(sig) = self.interrupted {
            writeln!(f, "interrupted        yes ({})", signal_name(sig))?;
        }
        if let Some((p, n)) = &self.recording {
            writeln!(f, "recording          {} ({} messages)", p.display(), n)?;
            // The viewer is Python (viser): the binary prints how to replay instead of linking Python.
            writeln!(f, "view it with       python -m hsl.view {}", p.display())?;
        }
        Ok(())
    }
}

/// Runs a scenario as the binary does. `stop` is polled every step (the signal handler sets it to the
/// signal's number); the recording is finished in every case, so the file stays valid.
pub fn run(args: &Args, stop: &AtomicI32) -> anyhow::Result<Summary> {
    args.validate().map_err(anyhow::Error::msg)?;
    // Never clobber: an existing recording is refused before anything else happens, and the file is created
    // only once the robot has loaded, so that a failed run leaves the path as it was.
    if let Some(p) = &args.record
        && !args.overwrite
        && std::fs::symlink_metadata(p).is_ok()
    {
        return Err(RecordError::Exists { path: p.clone() }.into());
    }
    let options = SimOptions {
        dt: args.dt,
        servo_rate: args.servo_rate,
        solver_iterations: args.solver_iterations as usize,
        velocity_products: args.velocity_products,
        servo_model: args.servo_model,
        supply_voltage: args.supply_voltage,
        sensor_noise: !args.exact_sensors,
        scene: args.scene.scene().map_err(anyhow::Error::msg)?,
        ..SimOptions::default()
    };
    let model: Arc<Model> = match &args.urdf {
        Some(u) => Model::from_urdf(u, args.config.as_deref(), options),
        None => Model::builtin(options),
    }
    .context("cannot load the robot")?;
    let mut scenario = match args.scenario {
        ScenarioKind::Stand => None,
        k => Some(Scenario::new(k, &model).context("this scenario needs the MRL-HSL joints")?),
    };
    let mut sim = Sim::new(model.clone(), args.seed)?;
    if let Some(s) = &scenario {
        s.configure(&mut sim)?;
    }
    if let Some(p) = &args.record {
        let opts = RecorderOptions {
            overwrite: args.overwrite,
            start_stamp: args.start_stamp,
            chunk_duration: args.chunk_seconds,
            ..RecorderOptions::default()
        };
        // The recorder's errors name the path: no context to add.
        sim.attach_recorder(Recorder::create_with(p, &opts)?, args.record_every())?;
    }
    let steps = (args.seconds / args.dt).round() as u64;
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
    let falls = FallDetector::new(&sim);
    let mut fell = false;
    let mut worst = (0.0f64, String::new());
    let mut interrupted = None;
    let n = model.num_joints();
    let start = Instant::now();
    let mut result = Ok(());
    for k in 0..steps {
        let sig = stop.load(Ordering::Relaxed);
        if sig != 0 {
            interrupted = Some(sig);
            break;
        }
        let goals = match scenario.as_mut() {
            Some(s) => match s.goals(sim.time(), n) {
                Ok(g) => g,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            },
            None => vec![0.0; n],
        };
        if let Err(e) = sim.set_goals_rad(&goals).and_then(|_| sim.step(1)) {
            result = Err(e);
            break;
        }
        for (i, g) in goals.iter().enumerate() {
            if sim.servo(i).is_some() {
                let e = (sim.joint_state(i).position - g).abs();
                if e > worst.0 {
                    worst = (e, model.description.joints[i].name.clone());
                }
            }
        }
        fell |= falls.fell(&sim);
        if k % 100 == 0 {
            bar.set_position(k);
            bar.set_message(format!("{:.2} s", sim.time()));
        }
    }
    if interrupted.is_none() {
        // A signal during the last step.
        interrupted = Some(stop.load(Ordering::Relaxed)).filter(|&s| s != 0);
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    // Finish the recording whatever happened, then report.
    let recording = finish_recording(&mut sim)?;
    result.context("simulation failed")?;
    Ok(Summary {
        simulated: sim.time(),
        steps: sim.step_count(),
        wall,
        fell,
        worst_tracking: worst,
        interrupted,
        recording,
        ball: ball_line(&sim),
    })
}

/// The default output of `hsl-sim recover FILE`: `run.mcap` → `run.recovered.mcap`.
pub fn recovered_path(input: &Path) -> PathBuf {
    let stem = match input.extension() {
        Some(e) if e.eq_ignore_ascii_case("mcap") => input.with_extension(""),
        _ => input.to_path_buf(),
    };
    let mut name = stem.file_name().unwrap_or_default().to_os_string();
    name.push(".recovered.mcap");
    stem.with_file_name(name)
}

/// An error and its causes on one line, each cause once: a cause whose text the message already holds
/// (errors that print their source) is not repeated.
pub fn report(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !out.contains(&c) {
            out.push_str(": ");
            out.push_str(&c);
        }
    }
    out
}

/// Writes `text` to standard output. A closed pipe (`hsl-sim | head`) is not an error: the reader wanted no
/// more, as with any Unix tool.
fn print_out(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

/// Writes a line to standard error, ignoring a closed stream (nothing else could report it).
fn print_err(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

#[cfg(unix)]
mod signals {
    //! SIGINT, SIGTERM and SIGHUP set a flag that the run loop polls; a second one ends the process at once
    //! (the handler is one-shot, `SA_RESETHAND`).
    use std::sync::atomic::{AtomicI32, Ordering};

    use nix::sys::signal::{SaFlags, SigAction, SigHandler, SigSet, Signal, sigaction};

    /// The last signal received (0: none).
    pub static RECEIVED: AtomicI32 = AtomicI32::new(0);

    extern "C" fn on_signal(sig: nix::libc::c_int) {
        RECEIVED.store(sig, Ordering::Relaxed);
    }

    pub fn install() -> Result<(), String> {
        let action = SigAction::new(
            SigHandler::Handler(on_signal),
            SaFlags::SA_RESETHAND | SaFlags::SA_RESTART,
            SigSet::empty(),
        );
        for s in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
            // SAFETY: the handler only stores to an atomic, which is async-signal-safe, and replaces no
            // handler that other code relies on.
            unsafe { sigaction(s, &action) }.map_err(|e| format!("{s}: {e}"))?;
        }
        Ok(())
    }
}

#[cfg(not(unix))]
mod signals {
    //! Ctrl-C (the console's interrupt) sets the flag as SIGINT would.
    use std::sync::atomic::{AtomicI32, Ordering};

    pub static RECEIVED: AtomicI32 = AtomicI32::new(0);

    pub fn install() -> Result<(), String> {
        ctrlc::set_handler(|| RECEIVED.store(2, Ordering::Relaxed)).map_err(|e| e.to_string())
    }
}

/// `hsl-sim recover`.
fn recover(args: &RecoverArgs) -> std::process::ExitCode {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| recovered_path(&args.input));
    match crate::record::recover(&args.input, &output, args.overwrite) {
        Ok(s) => match print_out(&format!("{s}\n")) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(_) => std::process::ExitCode::from(1),
        },
        Err(e) => {
            print_err(&format!("error: {}", report(&e.into())));
            std::process::ExitCode::from(1)
        }
    }
}

/// `hsl-sim serve`: the report on standard output; exit codes as a run's.
#[cfg(unix)]
fn serve_main(args: &ServeArgs) -> std::process::ExitCode {
    if let Err(e) = signals::install() {
        print_err(&format!(
            "warning: cannot install the signal handlers ({e}): a signal ends the server without finishing the recording"
        ));
    }
    match serve(args, &signals::RECEIVED) {
        Ok((report, recording)) => {
            let mut text = report.to_string();
            if let Some((p, n)) = recording {
                text.push_str(&format!(
                    "recording          {} ({n} messages)\n",
                    p.display()
                ));
            }
            let sig = signals::RECEIVED.load(Ordering::Relaxed);
            if sig != 0 {
                text.push_str(&format!("interrupted        yes ({})\n", signal_name(sig)));
            }
            match print_out(&text) {
                Ok(()) if sig != 0 => std::process::ExitCode::from(128 + sig.clamp(1, 127) as u8),
                Ok(()) => std::process::ExitCode::SUCCESS,
                Err(_) => std::process::ExitCode::from(1),
            }
        }
        Err(e) => {
            print_err(&format!("error: {}", report(&e)));
            std::process::ExitCode::from(1)
        }
    }
}

/// `hsl-sim walk`: the summary on standard output; exit codes as a run's.
fn walk_main(args: &WalkArgs) -> std::process::ExitCode {
    if let Err(e) = signals::install() {
        print_err(&format!(
            "warning: cannot install the signal handlers ({e}): a signal ends the walk without finishing the recording"
        ));
    }
    match walk(args, &signals::RECEIVED) {
        Ok(r) => {
            let code = match r.interrupted {
                Some(sig) => 128 + sig.clamp(1, 127) as u8,
                None => 0,
            };
            match print_out(&r.to_string()) {
                Ok(()) => std::process::ExitCode::from(code),
                Err(_) => std::process::ExitCode::from(1),
            }
        }
        Err(e) => {
            print_err(&format!("error: {}", report(&e)));
            std::process::ExitCode::from(1)
        }
    }
}

/// The binary's entry: parses and validates the command line (a usage error exits 2 with the reason),
/// installs the signal handlers, runs and prints the summary; see the module docs for the exit codes.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Some(Tool::Recover(r)) => return recover(r),
        #[cfg(unix)]
        Some(Tool::Serve(a)) => return serve_main(a),
        Some(Tool::Walk(a)) => return walk_main(a),
        None => {}
    }
    let args = cli.run;
    if let Err(msg) = args.validate() {
        Cli::command()
            .error(clap::error::ErrorKind::ValueValidation, msg)
            .exit();
    }
    if let Err(e) = signals::install() {
        print_err(&format!(
            "warning: cannot install the signal handlers ({e}): a signal ends the run without finishing the recording"
        ));
    }
    match run(&args, &signals::RECEIVED) {
        Ok(s) => {
            let code = match s.interrupted {
                Some(sig) => 128 + sig.clamp(1, 127) as u8,
                None => 0,
            };
            match print_out(&s.to_string()) {
                Ok(()) => std::process::ExitCode::from(code),
                Err(_) => std::process::ExitCode::from(1),
            }
        }
        Err(e) => {
            print_err(&format!("error: {}", report(&e)));
            std::process::ExitCode::from(1)
        }
    }
}
