//! Contact and joint-limit fidelity of the MRL-HSL robot (issue 12): the foot force of a landing
//! does not depend on dt and accounts for the momentum it removes, stance feet do not creep
//! (standing pushed sideways, walking in place on the leg IK), reported velocities in contact are
//! the ones that moved the bodies, and a joint held against its limit rests on it.

use hsl_kin::{ChainId, JOINT_NAMES, NUM_JOINTS, RobotModel, Side};
use hsl_sim::rapier3d_f64::math::{Pose, Vector};
use hsl_sim::scenario::{Scenario, ScenarioKind};
use hsl_sim::{Model, Sim, SimOptions};
use nalgebra::{IsometryMatrix3, Translation3};

const G: f64 = 9.80665;

fn options(dt: f64) -> SimOptions {
    SimOptions {
        dt,
        servo_rate: 1000.0f64.max(1.0 / dt),
        ..SimOptions::default()
    }
}

fn total_fz(sim: &Sim) -> f64 {
    sim.foot_contacts().iter().map(|c| c.force[2]).sum()
}

/// A landing of the robot (servos holding q = 0) dropped with its soles `height` above the floor.
struct Drop {
    /// Peak total normal force of both feet [N].
    peak: f64,
    /// Peak total of the eight FSR forces [N].
    fsr_peak: f64,
    /// Whether every FSR's raw count saturated (65535) at the peak.
    raw_saturated: bool,
    /// Time the total force stays above half its peak [s].
    width: f64,
    /// Robot's vertical speed at first contact [m/s] (negative: falling).
    v_touch: f64,
    /// ∫ Fz dt from first contact to `window` later [N s], and the momentum balance
    /// M (v_com_z(end) − v_touch) + M g window it must equal.
    impulse: f64,
    momentum: f64,
}

fn drop(dt: f64, height: f64) -> Drop {
    let m0 = Model::builtin(options(dt)).unwrap();
    let o = SimOptions {
        initial_root_pose: Some(Pose::from_translation(
            m0.initial_root_pose.translation + Vector::new(0.0, 0.0, height),
        )),
        ..options(dt)
    };
    let model = Model::builtin(o).unwrap();
    let mass = model.total_mass();
    let mut sim = Sim::new(model, 0).unwrap();
    let window = 0.05;
    let mut d = Drop {
        peak: 0.0,
        fsr_peak: 0.0,
        raw_saturated: false,
        width: 0.0,
        v_touch: 0.0,
        impulse: 0.0,
        momentum: 0.0,
    };
    let mut series = Vec::new();
    let mut com_prev = sim.center_of_mass();
    let mut v_prev = 0.0;
    let mut t_touch = None;
    while sim.time() < 0.5 {
        sim.step(1).unwrap();
        let com = sim.center_of_mass();
        let vz = (com.z - com_prev.z) / dt;
        com_prev = com;
        let f = total_fz(&sim);
        if f > 0.0 && t_touch.is_none() {
            t_touch = Some(sim.time() - dt);
            // The COM velocity over the last contact-free step.
            d.v_touch = v_prev;
        }
        v_prev = vz;
        let Some(t0) = t_touch else { continue };
        if sim.time() <= t0 + window + 1e-9 {
            d.impulse += f * dt;
            d.momentum = mass * (vz - d.v_touch) + mass * G * (sim.time() - t0);
        }
        series.push(f);
        if f > d.peak {
            d.peak = f;
            d.raw_saturated = sim.fsr().iter().all(|r| r.raw.iter().all(|&c| c == 65535));
        }
        d.fsr_peak = d
            .fsr_peak
            .max(sim.fsr().iter().map(|r| r.total).sum::<f64>());
    }
    d.width = series.iter().filter(|&&f| f > 0.5 * d.peak).count() as f64 * dt;
    d
}

#[test]
fn drop_from_0_3_m_foot_force_peak_is_dt_independent_and_plausible() {
    let h = 0.3;
    let coarse = drop(1e-3, h);
    let fine = drop(2e-4, h);
    let mass = Model::builtin(options(1e-3)).unwrap().total_mass();
    for (dt, d) in [(1e-3, &coarse), (2e-4, &fine)] {
        println!(
            "drop {h} m, dt {dt:.0e}: peak {:.0} N ({:.1} body weights), FSR sum peak {:.0} N, raw \
             saturated {}, > half peak for {:.1} ms, v at touch {:.3} m/s, impulse over 50 ms {:.2} \
             N s vs momentum balance {:.2} N s",
            d.peak,
            d.peak / (mass * G),
            d.fsr_peak,
            d.raw_saturated,
            d.width * 1e3,
            d.v_touch,
            d.impulse,
            d.momentum
        );
    }
    let ratio = coarse.peak / fine.peak;
    assert!(
        (ratio - 1.0).abs() < 0.10,
        "peak ratio dt 1 ms / 0.2 ms {ratio}"
    );
    for d in [&coarse, &fine] {
        // Free fall to the floor: v = √(2 g h).
        let v = (2.0 * G * h).sqrt();
        assert!((-d.v_touch / v - 1.0).abs() < 0.03, "{} vs {v}", d.v_touch);
        // The foot force is the force that stops the robot: its impulse is the momentum change
        // plus the weight's impulse (a physical truth the reading could fail).
        assert!(
            (d.impulse / d.momentum - 1.0).abs() < 0.02,
            "{} vs {}",
            d.impulse,
            d.momentum
        );
        // Plausible size: stopping M v = 16 N s in a 4–12 ms half-sine pulse (a stiff-legged
        // robot on a rubber sole over carpet or turf) peaks at π/2 · M v / T = 2.1–6.3 kN; a
        // rigid contact put it into one step (15.9 kN at 1 ms, 46.9 kN at 0.2 ms), and the 25 Hz
        // contact with the identified servos' armature at 7.2 kN in 2 ms.
        let mv = mass * v;
        let (lo, hi) = (
            std::f64::consts::FRAC_PI_2 * mv / 12e-3,
            std::f64::consts::FRAC_PI_2 * mv / 4e-3,
        );
        assert!(
            d.peak > lo && d.peak < hi,
            "peak {} outside {lo}..{hi}",
            d.peak
        );
        assert!(d.width > 2e-3 && d.width < 12e-3, "width {}", d.width);
        // The FSR forces carry the peak (noise aside); their raw counts saturate (65.535 N).
        assert!((d.fsr_peak / d.peak - 1.0).abs() < 0.05, "{}", d.fsr_peak);
        assert!(d.raw_saturated);
    }
}

/// Horizontal displacement [m] of each sole origin over `seconds` of standing, pushed sideways by
/// `ratio` times the robot's weight at its centre of mass (gravity tilted by atan(ratio) about x,
/// through rapier's gravity), at floor friction `mu`. Returns the displacements, the tangential /
/// normal force ratio of each foot at the end and whether the robot stayed upright.
fn pushed_stand(mu: f64, ratio: f64, seconds: f64) -> ([f64; 2], [f64; 2], bool) {
    let dt = 1e-3;
    let model = Model::builtin(SimOptions {
        floor_friction: Some(mu),
        ..options(dt)
    })
    .unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.step(1000).unwrap();
    let th = ratio.atan();
    sim.world_mut().physics.gravity = Vector::new(0.0, G * th.sin(), -G * th.cos());
    // Let the feet take up the load.
    sim.step(300).unwrap();
    let soles = ["r_sole", "l_sole"];
    let p0: Vec<Vector> = soles
        .iter()
        .map(|s| sim.frame_pose(s).unwrap().translation)
        .collect();
    sim.step((seconds / dt) as usize).unwrap();
    let creep = [0, 1].map(|k| {
        (sim.frame_pose(soles[k]).unwrap().translation - p0[k])
            .truncate()
            .length()
    });
    let c = sim.foot_contacts();
    let tangential = [0, 1].map(|k| c[k].force[0].hypot(c[k].force[1]) / c[k].force[2]);
    let upright = (sim.body_pose(0).rotation * Vector::Z).z > 0.99;
    (creep, tangential, upright)
}

#[test]
fn standing_robot_pushed_sideways_does_not_creep() {
    // 0.1 W at the COM, 0.25 m up: near the tipping limit of the 0.12 m wide stance (0.15 W
    // topples it); the feet carry 7–18 % tangential load at friction 0.6.
    let (mu, ratio, seconds) = (0.6, 0.1, 2.0);
    let (creep, tangential, upright) = pushed_stand(mu, ratio, seconds);
    println!(
        "push {ratio} W, mu {mu}: creep over {seconds} s right {:.3} mm left {:.3} mm; Ft/Fz {:.3} \
         / {:.3}",
        creep[0] * 1e3,
        creep[1] * 1e3,
        tangential[0],
        tangential[1]
    );
    assert!(upright);
    assert!(
        tangential.iter().all(|&t| t > 0.03 && t < mu),
        "{tangential:?}"
    );
    assert!(creep.iter().all(|&c| c < 1e-3), "creep {creep:?} m");
}

/// Open-loop walking in place on hsl-kin's leg IK: after a 1 s crouch of `crouch`, the chest sways
/// sideways by `sway` with period `period` and each foot lifts by `lift` while the chest is over
/// the other foot.
struct Gait {
    kin: RobotModel,
    to_model: [usize; NUM_JOINTS],
    zero: [IsometryMatrix3<f64>; 2],
    q: [f64; NUM_JOINTS],
    period: f64,
    sway: f64,
    lift: f64,
    crouch: f64,
}

impl Gait {
    fn new(model: &Model) -> Self {
        let kin = RobotModel::builtin().unwrap();
        let to_model = std::array::from_fn(|k| model.joint_index(JOINT_NAMES[k]).unwrap());
        let frames = kin.forward_all_vec(&[0.0; NUM_JOINTS]).unwrap();
        let zero = ["r_sole", "l_sole"].map(|s| frames[kin.frame_index(s).unwrap()]);
        Gait {
            kin,
            to_model,
            zero,
            q: [0.0; NUM_JOINTS],
            period: 0.8,
            sway: 0.035,
            lift: 0.025,
            crouch: 0.03,
        }
    }

    fn goals(&mut self, t: f64, n: usize) -> Vec<f64> {
        let start = 1.0;
        let ramp = (t / start).clamp(0.0, 1.0);
        let ramp = ramp * ramp * (3.0 - 2.0 * ramp);
        let ph = std::f64::consts::TAU * (t - start).max(0.0) / self.period;
        let amp = ((t - start) / self.period).clamp(0.0, 1.0);
        // The chest sways toward +y (left) when sin > 0: the soles move −y in the chest frame.
        let y = -self.sway * amp * (1.5 * ph.sin()).clamp(-1.0, 1.0);
        for (k, (side, chain)) in [(Side::Right, ChainId::RLeg), (Side::Left, ChainId::LLeg)]
            .into_iter()
            .enumerate()
        {
            // The right foot swings while the chest is over the left one (sin > 0).
            let s = if k == 0 { ph.sin() } else { -ph.sin() };
            let lift = ((s - 0.8) / 0.2).max(0.0);
            let dz = self.crouch * ramp + self.lift * amp * lift * lift;
            let target = Translation3::new(0.0, y, dz) * self.zero[k];
            let idx = self.kin.chain_joint_indices(chain).to_vec();
            let q_ref: [f64; 6] = std::array::from_fn(|j| self.q[idx[j]]);
            let q = self.kin.leg(side).solve_nearest(&target, &q_ref).unwrap();
            for (j, &i) in idx.iter().enumerate() {
                self.q[i] = q[j];
            }
        }
        let mut out = vec![0.0; n];
        for (k, &m) in self.to_model.iter().enumerate() {
            out[m] = self.q[k];
        }
        out
    }
}

#[test]
fn walking_in_place_stance_feet_creep_under_1_mm() {
    let dt = 1e-3;
    let model = Model::builtin(options(dt)).unwrap();
    let mut sim = Sim::new(model.clone(), 0).unwrap();
    // The servos at their power-on P gain (32; the identified firmware law's duty is P/4 per tick of
    // error, twice the e-Manual's P/8, stiff enough for the stance leg to carry the sway). At P 128
    // the stance feet slip up to 2.3 mm per stance (mean 0.85 mm, measured 2026-12-17, not
    // investigated further); at P 64 up to 0.94 mm.
    let mut gait = Gait::new(&model);
    let n = model.num_joints();
    let feet = ["r_foot", "l_foot"].map(|f| {
        model
            .description
            .bodies
            .iter()
            .position(|b| b.name == f)
            .unwrap()
    });
    let soles = ["r_sole", "l_sole"];
    // Per foot: the stance's accumulated slip of the material point under the COP and its start.
    let mut stance: [Option<(Vector, f64)>; 2] = [None, None];
    let mut prev: [Option<(Pose, Vector)>; 2] = [None, None];
    let mut slips = Vec::new();
    while sim.time() < 7.0 {
        let g = gait.goals(sim.time(), n);
        sim.set_goals_rad(&g).unwrap();
        sim.step(1).unwrap();
        for k in 0..2 {
            let c = &sim.foot_contacts()[k];
            let foot = sim.body_pose(feet[k]);
            // How far this step moved the foot's material point that was under the COP.
            let disp =
                prev[k].map(|(p0, local)| foot.transform_point(local) - p0.transform_point(local));
            let sole = sim.frame_pose(soles[k]).unwrap();
            prev[k] = c.cop.map(|[x, y]| {
                (
                    foot,
                    foot.inverse_transform_point(sole.transform_point(Vector::new(x, y, 0.0))),
                )
            });
            // A loaded stance: more than 30 N on the foot.
            match (&mut stance[k], c.force[2] > 30.0) {
                (None, true) => stance[k] = Some((Vector::ZERO, sim.time())),
                (Some((s, t0)), false) => {
                    if sim.time() > 3.0 && sim.time() - *t0 > 0.1 {
                        slips.push(s.truncate().length());
                    }
                    stance[k] = None;
                }
                (Some((s, _)), true) => *s += disp.unwrap_or(Vector::ZERO),
                _ => {}
            }
        }
    }
    let upright = (sim.body_pose(0).rotation * Vector::Z).z;
    let worst = slips.iter().cloned().fold(0.0, f64::max);
    let mean = slips.iter().sum::<f64>() / slips.len().max(1) as f64;
    println!(
        "walk in place: {} loaded stances > 0.1 s after 3 s, slip per stance mean {:.3} mm, worst \
         {:.3} mm; chest up.z {upright:.4}",
        slips.len(),
        mean * 1e3,
        worst * 1e3
    );
    assert!(upright > 0.95, "fell: up.z {upright}");
    assert!(slips.len() >= 6, "only {} stances", slips.len());
    assert!(worst < 1e-3, "worst slip {worst} m");
}

#[test]
fn velocities_in_contact_integrate_to_the_motion() {
    // The squat (chest height sine on the leg IK), both feet on the floor: Σ q̇·dt against Σ Δq
    // per moving joint, and the gyro against the IMU's rotation, step by step.
    let dt = 1e-3;
    let model = Model::builtin(options(dt)).unwrap();
    let mut sim = Sim::new(model.clone(), 0).unwrap();
    let mut sc = Scenario::new(ScenarioKind::Squat, &model).unwrap();
    sc.configure(&mut sim).unwrap();
    let n = model.num_joints();
    let mut q0 = sim.joint_positions();
    let mut r0 = sim.imu_truth().orientation;
    let (mut res, mut moved) = (vec![0.0; n], vec![0.0; n]);
    let (mut gyro_res, mut turned) = (0.0, 0.0);
    let (mut signed_v, mut signed_q) = (0.0, 0.0);
    let knee = model.joint_index("r_knee").unwrap();
    while sim.time() < 4.0 {
        let g = sc.goals(sim.time(), n).unwrap();
        sim.set_goals_rad(&g).unwrap();
        sim.step(1).unwrap();
        let (q, v) = (sim.joint_positions(), sim.joint_velocities());
        let imu = sim.imu_truth();
        if sim.time() > 1.0 {
            for i in 0..n {
                res[i] += (v[i] * dt - (q[i] - q0[i])).abs();
                moved[i] += (q[i] - q0[i]).abs();
            }
            signed_v += v[knee] * dt;
            signed_q += q[knee] - q0[knee];
            // Rotation over the step in the imu frame, against gyro · dt.
            let turn = (r0.inverse() * imu.orientation).to_scaled_axis();
            gyro_res += (Vector::from_array(imu.gyro) * dt - turn).length();
            turned += turn.length();
        }
        q0 = q;
        r0 = imu.orientation;
    }
    let (r, m): (f64, f64) = (0..n)
        .filter(|&i| moved[i] > 0.05)
        .fold((0.0, 0.0), |(r, m), i| (r + res[i], m + moved[i]));
    println!(
        "velocity bias: joints Σ|q̇ dt − Δq| / Σ|Δq| = {:.2e} ({m:.2} rad moved), r_knee Σ q̇ dt / Σ Δq \
         = {:.6}, gyro Σ|ω dt − Δθ| / Σ|Δθ| = {:.2e} ({turned:.3} rad turned)",
        r / m,
        signed_v / signed_q,
        gyro_res / turned
    );
    assert!(m > 1.0 && turned > 0.01, "the squat barely moved");
    assert!(r / m < 1e-3, "joint velocity residual {}", r / m);
    assert!(
        (signed_v / signed_q - 1.0).abs() < 1e-3,
        "{}",
        signed_v / signed_q
    );
    assert!(
        gyro_res / turned < 1e-3,
        "gyro residual {}",
        gyro_res / turned
    );
}

#[test]
fn joint_held_against_its_limit_rests_on_it() {
    // The chest welded in the air; each servo drives its joint 0.3 rad past a limit and holds it.
    let dt = 1e-3;
    let model = Model::builtin(SimOptions {
        fixed_base: true,
        initial_root_pose: Some(Pose::from_translation(Vector::new(0.0, 0.0, 1.0))),
        ..options(dt)
    })
    .unwrap();
    for (name, upper) in [("r_elbow", true), ("l_knee", false), ("head_pan", true)] {
        let mut sim = Sim::new(model.clone(), 0).unwrap();
        let k = model.joint_index(name).unwrap();
        let (lo, hi) = model.description.joints[k].limits.unwrap();
        let goal = if upper { hi + 0.3 } else { lo - 0.3 };
        // The servo's angle limits are the joint's range at power-on (a goal beyond is clamped to
        // it); opened to the factory whole turn, the servo pushes the joint into its stop.
        sim.servo_mut(k)
            .unwrap()
            .registers_mut()
            .set_angle_limits(0, 4095)
            .unwrap();
        sim.set_goal_rad(name, goal).unwrap();
        let (mut over, mut over_rest) = (0.0f64, 0.0f64);
        let (mut v_sum, mut v_peak, mut count) = (0.0, 0.0f64, 0);
        for s in 0..3000 {
            sim.step(1).unwrap();
            let st = sim.joint_state(k);
            let o = (st.position - hi).max(lo - st.position);
            over = over.max(o);
            if s >= 1000 {
                over_rest = over_rest.max(o);
                v_sum += st.velocity.abs();
                v_peak = v_peak.max(st.velocity.abs());
                count += 1;
            }
        }
        let q = sim.joint_state(k).position;
        let v_mean = v_sum / count as f64;
        println!(
            "limit {name} [{lo:.3}, {hi:.3}], goal {goal:.3}: overshoot {:.2e} mrad (at rest {:.2e}), \
             |q̇| at rest mean {v_mean:.1e} peak {v_peak:.1e} rad/s, q {q:.6}",
            over * 1e3,
            over_rest * 1e3
        );
        // It reached the limit (not stopped short of it) ...
        assert!(
            (q - if upper { hi } else { lo }).abs() < 1e-4,
            "{name} at {q}"
        );
        // ... and rests there without chatter.
        assert!(over < 1e-4, "{name} overshoot {over} rad");
        assert!(
            v_mean < 0.01 && v_peak < 0.01,
            "{name} |q̇| {v_mean} / {v_peak}"
        );
    }
}
