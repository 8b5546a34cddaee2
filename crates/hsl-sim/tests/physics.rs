//! Physical truths on simple systems: free fall, pendulum period, passive energy, gyro, servo
//! settling on a known inertia.

use std::sync::Arc;

use hsl_sim::rapier3d_f64::math::{Pose, Vector};
use hsl_sim::{Model, RobotConfig, RobotDescription, Sim, SimError, SimOptions, VelocityProducts};

const G: f64 = 9.80665;

fn desc(text: &str) -> RobotDescription {
    RobotDescription::from_str_with_base(text, "test.urdf", None).unwrap()
}

/// One 0.5 kg box (0.1 m cube) with an IMU frame rotated 90° about z.
const BOX: &str = r#"<robot name="box">
  <link name="body"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="imu"/>
  <joint name="imu_fixed" type="fixed"><parent link="body"/><child link="imu"/>
    <origin xyz="0.02 0 0.01" rpy="0 0 1.5707963267948966"/></joint>
</robot>"#;

#[test]
fn free_fall_matches_half_g_t_squared() {
    let options = SimOptions {
        dt: 1e-4,
        servo_rate: 1e4,
        initial_root_pose: Some(Pose::from_translation(Vector::new(0.0, 0.0, 10.0))),
        ..SimOptions::default()
    };
    let model = Model::from_description(desc(BOX), options).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    let mut worst = 0.0f64;
    for k in 1..=10_000u32 {
        sim.step(1).unwrap();
        let t = sim.time();
        // Semi-implicit Euler falls g·dt²·n(n+1)/2 after n steps: a relative error of 1/n,
        // so the comparison starts at n = 2000 (t = 0.2 s).
        if k >= 2000 {
            let fallen = 10.0 - sim.body_pose(0).translation.z;
            let exact = 0.5 * G * t * t;
            worst = worst.max((fallen / exact - 1.0).abs());
        }
    }
    println!("free fall: worst relative error over 0.2..1 s = {worst:.2e}");
    assert!(worst < 1e-3, "relative error {worst}");
    // In free fall the accelerometer reads zero specific force.
    let f = sim.imu_truth().accel;
    assert!(f.iter().all(|x| x.abs() < 1e-6), "{f:?}");
}

#[test]
fn box_at_rest_reads_gravity_up_and_spun_box_reads_its_rate() {
    // Exact sensors (the noise is on by default) for the raw-count check below.
    let exact = SimOptions {
        sensor_noise: false,
        ..SimOptions::default()
    };
    let model = Model::from_description(desc(BOX), exact).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.step(1000).unwrap();
    let f = sim.imu_truth().accel;
    println!("box at rest: specific force {f:?} m/s^2");
    assert!(
        (f[2] - G).abs() < 1e-3 * G && f[0].abs() < 1e-3 && f[1].abs() < 1e-3,
        "{f:?}"
    );
    // The raw CM730 counts: 512 + 128 counts/g on z.
    let raw = sim.imu().unwrap().accel_raw;
    assert_eq!(raw[2], 512 + 128, "{raw:?}");

    // Spin about the body z axis (principal axis) in free fall, with the IMU frame rotated
    // 90° about z: the gyro reads the rate on its z axis.
    let options = SimOptions {
        initial_root_pose: Some(Pose::from_translation(Vector::new(0.0, 0.0, 20.0))),
        ..SimOptions::default()
    };
    let model = Model::from_description(desc(BOX), options).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_root_velocity(Vector::ZERO, Vector::new(0.0, 0.0, 3.0))
        .unwrap();
    sim.step(200).unwrap();
    let w = sim.imu_truth().gyro;
    println!("spun box: gyro {w:?} rad/s");
    assert!(
        (w[2] - 3.0).abs() < 1e-9 && w[0].abs() < 1e-9 && w[1].abs() < 1e-9,
        "{w:?}"
    );
    // Spin about body x: in the imu frame (rotated +90° about z) body x is imu −y.
    let mut sim = Sim::new(sim.model().clone(), 0).unwrap();
    sim.set_root_velocity(Vector::ZERO, Vector::new(2.0, 0.0, 0.0))
        .unwrap();
    sim.step(1).unwrap();
    let w = sim.imu_truth().gyro;
    assert!((w[1] + 2.0).abs() < 1e-3 && w[0].abs() < 1e-3, "{w:?}");
}

/// A link hanging from a fixed base on a y-axis hinge; COM `l` below the pivot.
fn pendulum(m: f64, l: f64, ic: f64, damping: f64) -> String {
    format!(
        r#"<robot name="pendulum">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0 0 {z}" rpy="0 0 0"/><mass value="{m}"/>
    <inertia ixx="{ic}" ixy="0" ixz="0" iyy="{ic}" iyz="0" izz="{ic}"/></inertial></link>
  <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><dynamics damping="{damping}" friction="0"/></joint>
</robot>"#,
        z = -l
    )
}

fn fixed_base(height: f64) -> SimOptions {
    SimOptions {
        fixed_base: true,
        initial_root_pose: Some(Pose::from_translation(Vector::new(0.0, 0.0, height))),
        ..SimOptions::default()
    }
}

#[test]
fn pendulum_small_angle_period() {
    let (m, l, ic) = (0.8, 0.25, 2e-3);
    let model = Model::from_description(desc(&pendulum(m, l, ic, 0.0)), fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_joint_positions(&[0.05]).unwrap();
    // Upward zero crossings of q.
    let mut crossings = Vec::new();
    let mut prev = sim.joint_state(0).position;
    for _ in 0..10_000 {
        sim.step(1).unwrap();
        let q = sim.joint_state(0).position;
        if prev < 0.0 && q >= 0.0 {
            let frac = prev / (prev - q);
            crossings.push(sim.time() - sim.model().options.dt * (1.0 - frac));
        }
        prev = q;
    }
    let periods = crossings.len() - 1;
    let measured = (crossings[periods] - crossings[0]) / periods as f64;
    let expected = std::f64::consts::TAU * ((ic + m * l * l) / (m * G * l)).sqrt();
    println!("pendulum: period {measured:.6} s, analytic {expected:.6} s over {periods} periods");
    assert!(periods >= 5);
    assert!(
        (measured / expected - 1.0).abs() < 0.01,
        "{measured} vs {expected}"
    );
}

/// Two links in a chain on a fixed base, both hinges free and undamped.
fn double_pendulum() -> String {
    r#"<robot name="double">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="a"><inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0 -0.12" rpy="0 0 0"/><mass value="0.3"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="1 0 1"/></joint>
</robot>"#
        .to_string()
}

/// The chaotic double pendulum, no damping, no servo, at the default 1 ms step, released from
/// (1.2, -0.8) rad and swung 10 s: (largest gain over the initial energy, mean energy over the
/// first second, over the last second) [J], and the scale `m g h` of the energy it exchanges [J].
fn passive_swing(velocity_products: VelocityProducts) -> (f64, f64, f64, f64) {
    let options = SimOptions {
        velocity_products,
        ..fixed_base(2.0)
    };
    let model = Model::from_description(desc(&double_pendulum()), options).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_joint_positions(&[1.2, -0.8]).unwrap();
    let e0 = sim.kinetic_energy() + sim.potential_energy();
    let mut energies = Vec::with_capacity(10_000);
    for _ in 0..10_000 {
        sim.step(1).unwrap();
        energies.push(sim.kinetic_energy() + sim.potential_energy());
    }
    let max_gain = energies
        .iter()
        .fold(f64::NEG_INFINITY, |a, &e| a.max(e - e0));
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let (first, last) = (mean(&energies[..1000]), mean(&energies[9000..]));
    // Scale: the potential energy the swing exchanges, m g h with h the 0.3 m arm.
    let scale = 0.8 * G * 0.3;
    println!(
        "passive swing ({velocity_products}): E0 {e0:.6} J, max E - E0 {max_gain:.3e} J ({:.3} % of m g h = \
         {scale:.3} J), mean E first second {first:.6} J, last second {last:.6} J",
        100.0 * max_gain / scale
    );
    (max_gain, first, last, scale)
}

#[test]
fn passive_swing_never_gains_energy() {
    let (max_gain, first, last, scale) = passive_swing(VelocityProducts::SemiImplicit);
    // Semi-implicit Euler's energy oscillates by O(omega dt) around a conserved value: bounded,
    // never pumped. No sample may exceed E0 by more than 0.5 % of the exchanged energy, and the
    // energy may not drift up (last second's mean <= first second's mean).
    assert!(max_gain <= 5e-3 * scale, "energy overshoot {max_gain} J");
    assert!(last <= first, "energy drifted up: {first} -> {last} J");
}

#[test]
fn explicit_velocity_products_let_the_passive_swing_gain_energy_slowly() {
    // The trade of `VelocityProducts::Explicit` (MuJoCo's implicitfast treatment): the Coriolis and
    // centrifugal forces from the step's start do work the semi-implicit step does not, so the chaotic
    // swing gains energy, slowly: measured 1.19 % of m g h at most, the last second 0.15 % of E0 above the
    // first. Bounded here at 3 % (a first-order error of dt = 1 ms, not a blow-up), and it must gain more
    // than the semi-implicit swing is allowed to (0.5 %), or the option did not change the integration.
    let (max_gain, first, last, scale) = passive_swing(VelocityProducts::Explicit);
    assert!(max_gain <= 3e-2 * scale, "energy overshoot {max_gain} J");
    assert!(
        max_gain > 5e-3 * scale,
        "no more gain than semi-implicit: {max_gain} J"
    );
    assert!(
        last > first && (last - first) / first < 5e-3,
        "drift {first} -> {last} J"
    );
}

/// One MX-106 on a vertical axis turning a disc of known inertia (no gravity load).
fn servo_on_disc() -> String {
    r#"<robot name="bench">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="disc"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.0010" ixy="0" ixz="0" iyy="0.0010" iyz="0" izz="0.0020"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="disc"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="8.4" velocity="4.7"/></joint>
</robot>"#
        .to_string()
}

#[test]
fn goals_on_passive_or_unknown_joints_are_typed_errors() {
    // from_description: every joint passive.
    let model = Model::from_description(desc(&servo_on_disc()), fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    for e in [
        sim.set_goal_rad("j", 0.1).unwrap_err(),
        sim.set_goal_ticks("j", 2048).unwrap_err(),
        sim.set_goal_rad(1u8, 0.1).unwrap_err(),
    ] {
        assert!(
            matches!(&e, SimError::ConfigMismatch(m) if m == "joint `j` has no servo"),
            "{e:?}"
        );
    }
    let e = sim.set_goal_ticks("nope", 2048).unwrap_err();
    assert!(
        matches!(&e, SimError::UnknownJoint(n) if n == "nope"),
        "{e:?}"
    );
    let e = sim.set_goal_rad(9u8, 0.1).unwrap_err();
    assert!(matches!(e, SimError::UnknownJointId(9)), "{e:?}");
    // Servo-driven: both reach the goal register; an out-of-range goal is the servo's error.
    let cfg = RobotConfig::default_for_joints(&["j"]);
    let model = Model::with_config(desc(&servo_on_disc()), cfg, fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_goal_ticks("j", 3000).unwrap();
    assert_eq!(sim.servo(0).unwrap().registers().goal_position(), 3000);
    sim.set_goal_rad(1u8, 0.0).unwrap();
    assert_eq!(sim.servo(0).unwrap().registers().goal_position(), 2048);
    let e = sim.set_goal_ticks("j", 4096).unwrap_err();
    assert!(matches!(e, SimError::Servo(_)), "{e:?}");
}

#[test]
fn servo_settles_within_its_dead_band_at_default_gain() {
    let d = desc(&servo_on_disc());
    let cfg = RobotConfig::default_for_joints(&["j"]);
    let model: Arc<Model> = Model::with_config(d, cfg, fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    let goal = 0.5;
    sim.set_goal_rad("j", goal).unwrap();
    let tick = std::f64::consts::TAU / 4096.0;
    // The servo's dry friction leaves a dead band: the P term stops pushing once its torque is below the
    // Coulomb bound (about 1.5 ticks for the identified MX-106 at P = 32; none for the datasheet model).
    let p = sim.servo(0).unwrap().params();
    let torque_per_tick =
        32.0 * p.p_gain_scale / f64::from(p.pwm_max) * p.supply_voltage * p.torque_per_volt();
    let band = tick * (1.0 + p.coulomb_friction / torque_per_tick);
    let mut settle = None;
    let mut last_big = 0.0;
    for _ in 0..3000 {
        sim.step(1).unwrap();
        let e = (sim.joint_state(0).position - goal).abs();
        if e > band {
            last_big = sim.time();
        }
        if e <= tick && settle.is_none() {
            settle = Some(sim.time());
        }
    }
    let s = sim.joint_state(0);
    println!(
        "servo: first within a tick at {settle:?} s, last outside at {last_big:.3} s, final error {:.2e} rad ({:.2} ticks; dead band {:.2} ticks), velocity {:.2e} rad/s",
        s.position - goal,
        (s.position - goal) / tick,
        band / tick - 1.0,
        s.velocity
    );
    assert!(
        (s.position - goal).abs() <= band,
        "final error {} rad",
        s.position - goal
    );
    // Settled, without sustained oscillation: the last second stays within the band.
    assert!(last_big < 2.0, "still outside one tick at {last_big} s");
    assert!(
        s.velocity.abs() < 1e-3,
        "still moving at {} rad/s",
        s.velocity
    );
}

#[test]
fn joint_limit_stops_a_swinging_link() {
    // The pendulum with a revolute joint limited to [-0.3, 0.3] rad, thrown at 4 rad/s.
    let text = pendulum(0.8, 0.25, 2e-3, 0.0)
        .replace(r#"type="continuous""#, r#"type="revolute""#)
        .replace(
            "<dynamics",
            r#"<limit lower="-0.3" upper="0.3" effort="1" velocity="10"/><dynamics"#,
        );
    let model = Model::from_description(desc(&text), fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_joint_velocities(&[4.0]).unwrap();
    let mut q_max = f64::NEG_INFINITY;
    for _ in 0..1000 {
        sim.step(1).unwrap();
        q_max = q_max.max(sim.joint_state(0).position);
    }
    println!("limit: max q {q_max:.4} rad against the 0.3 rad limit");
    // The limit is a velocity constraint with position correction: one step of overshoot at most.
    assert!(
        q_max > 0.29 && q_max < 0.3 + 4.0 * 1e-3 + 1e-3,
        "q max {q_max}"
    );
}

#[test]
fn divergence_is_a_typed_error_naming_the_joint_or_body() {
    let model =
        Model::from_description(desc(&pendulum(0.8, 0.25, 2e-3, 0.0)), fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    // An absurd explicit torque: the joint speed passes the 200 rad/s divergence limit at once.
    sim.set_joint_drive(
        0,
        hsl_sim::JointDrive {
            torque: 1e7,
            damping: 0.0,
            coulomb: 0.0,
        },
    );
    let e = sim.step(100).unwrap_err();
    println!("divergence: {e}");
    match e {
        hsl_sim::SimError::Diverged {
            what, name, time, ..
        } => {
            assert!(
                (what == "joint" && name == "hinge") || (what == "body" && name == "arm"),
                "{what} {name}"
            );
            assert!(time <= 2e-3, "detected late, at {time} s");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn link_velocities_are_current_after_a_step() {
    let (m, l, ic) = (0.8, 0.25, 2e-3);
    let model = Model::from_description(desc(&pendulum(m, l, ic, 0.0)), fixed_base(1.0)).unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.set_joint_positions(&[0.7]).unwrap();
    sim.step(37).unwrap();
    let qd = sim.joint_state(0).velocity;
    let (_, w) = sim.body_velocity(1);
    // Hinge about y: the link turns at qd about y; its COM moves at qd * l.
    assert!(
        (w.y - qd).abs() < 1e-12 && w.x.abs() < 1e-12 && w.z.abs() < 1e-12,
        "{w:?} vs {qd}"
    );
    let ke = sim.kinetic_energy();
    let expected = 0.5 * (ic + m * l * l) * qd * qd;
    assert!(
        (ke - expected).abs() < 1e-9 * expected.max(1e-9),
        "{ke} vs {expected}"
    );
}

#[test]
fn coulomb_friction_holds_below_and_slips_above_its_bound() {
    // URDF <dynamics friction="0.5"> on a passive hinge: gravity torque m g l sin(q).
    let (m, l) = (0.8, 0.25);
    let run = |q0: f64| {
        let text = pendulum(m, l, 2e-3, 0.0).replace(r#"friction="0""#, r#"friction="0.5""#);
        let model = Model::from_description(desc(&text), fixed_base(1.0)).unwrap();
        let mut sim = Sim::new(model, 0).unwrap();
        sim.set_joint_positions(&[q0]).unwrap();
        sim.step(500).unwrap();
        sim.joint_state(0).position
    };
    // 0.8 * 9.81 * 0.25 * sin(0.2) = 0.39 N m < 0.5: holds. sin(1.0): 1.65 N m > 0.5: falls.
    let (held, slipped) = (run(0.2), run(1.0));
    println!("coulomb: from 0.2 rad -> {held:.4} rad; from 1.0 rad -> {slipped:.4} rad");
    assert!((held - 0.2).abs() < 2e-3, "{held}");
    assert!(slipped < 0.5, "{slipped}");
}
