//! A per-tick trace of a simulated walk, the plan beside the simulated robot, for plotting: `hsl_sim::walk`
//! (the engine of `hsl-sim walk`, which prints the same summary) with a CSV row per control tick.
//!
//! `cargo run --release --example walk_sim -- [darwin|zmp] [vx] [vy] [yaw_rate] [seconds] [leg P gain] > walk.csv`
//! (`HSL_WALK_PARAMS=file` for other gait parameters, `HSL_WALK_COMMANDS=file` for a timed command file as
//! `hsl-sim walk --commands` reads, `HSL_WALK_EVERY_STEP=1` for a row every physics step instead of every
//! control tick); the summary goes to standard error.

use std::io::Write;

use hsl_motion::{Gait, WalkCommand};
use hsl_sim::rapier3d_f64::math::Vector;
use hsl_sim::walk::{CommandSchedule, DEFAULT_LEG_P_GAIN, WalkDriver, WalkOptions};
use hsl_sim::{Side, Sim};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: f64| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let gait: Gait = a.first().map_or(Ok(Gait::Darwin), |s| s.parse())?;
    let command = WalkCommand::walk(arg(1, 0.3), arg(2, 0.0), arg(3, 0.0));
    let options = WalkOptions {
        gait,
        params: std::env::var_os("HSL_WALK_PARAMS").map(Into::into),
        leg_p_gain: arg(5, DEFAULT_LEG_P_GAIN.into()) as u8,
        ..WalkOptions::default()
    };
    let mut sim = Sim::builtin(0)?;
    // `HSL_WALK_COMMANDS=file`: a timed command file (as `hsl-sim walk --commands`) instead of the constant one
    let schedule = match std::env::var_os("HSL_WALK_COMMANDS") {
        Some(path) => CommandSchedule::load(path)?,
        None => CommandSchedule::constant(command),
    };
    let mut walk = WalkDriver::new(&mut sim, &options, schedule)?;
    // a row per control tick, or per physics step with `HSL_WALK_EVERY_STEP`
    let every = match std::env::var_os("HSL_WALK_EVERY_STEP") {
        Some(_) => 1,
        None => (0.008 / sim.model().options.dt).round() as u64,
    };
    let mut f = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(
        f,
        "t,support,zmp_x,zmp_y,com_x,com_y,com_z,cop_x,cop_y,simcom_x,simcom_y,simcom_z,roll,pitch,yaw,fr,fl,rx,ry,rz,lx,ly,lz,prz,plz,rpitch,lpitch"
    )?;
    for k in 0..walk.total_steps(&sim, arg(4, 12.0)) {
        walk.step(&mut sim)?;
        if k % every != 0 {
            continue;
        }
        let out = walk.output();
        let mut cop = (0.0, 0.0, 0.0);
        let mut feet = [(0.0, 0.0, 0.0, 0.0); 2];
        let mut pitch = [0.0; 2];
        for (i, (side, name)) in [(Side::Right, "r_sole"), (Side::Left, "l_sole")]
            .into_iter()
            .enumerate()
        {
            let p = sim.frame_pose(name).ok_or("no sole frame")?;
            let c = sim.foot_contact(side).ok_or("no foot contact")?;
            let n = c.normal_force();
            feet[i] = (p.translation.x, p.translation.y, p.translation.z, n);
            pitch[i] = -(p.rotation * Vector::X).z.asin();
            if let Some(xy) = c.cop {
                let w = p.rotation * Vector::new(xy[0], xy[1], 0.0) + p.translation;
                cop = (cop.0 + n * w.x, cop.1 + n * w.y, cop.2 + n);
            }
        }
        let com = sim.center_of_mass();
        let r = sim.body_pose(0).rotation;
        let (fwd, left) = (r * Vector::X, r * Vector::Y);
        let [(rx, ry, rz, fr), (lx, ly, lz, fl)] = feet;
        writeln!(
            f,
            "{:.3},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{fr:.2},{fl:.2},{rx:.5},{ry:.5},{rz:.5},{lx:.5},{ly:.5},{lz:.5},{:.5},{:.5},{:.4},{:.4}",
            sim.time(),
            out.support.name(),
            out.zmp.x,
            out.zmp.y,
            out.com.x,
            out.com.y,
            out.com.z,
            cop.0 / cop.2.max(1e-9),
            cop.1 / cop.2.max(1e-9),
            com.x,
            com.y,
            com.z,
            left.z.asin(),
            -fwd.z.asin(),
            fwd.y.atan2(fwd.x),
            out.odom_from_sole[0].translation.z,
            out.odom_from_sole[1].translation.z,
            pitch[0],
            pitch[1],
        )?;
    }
    f.flush()?;
    eprint!("{}", walk.summary(&sim));
    Ok(())
}
