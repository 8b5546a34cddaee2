//! State control of a simulation: snapshot/restore, Clone and the byte form continue bit for bit
//! over a squat with foot contacts; joint and base state get/set (checked, atomic); the fixed
//! base; external wrenches and impulses against the momentum theorem.

use std::sync::{Arc, OnceLock};

use hsl_sim::rapier3d_f64::math::{Pose, Rotation, Vector};
use hsl_sim::scenario::{Scenario, ScenarioKind};
use hsl_sim::{
    Model, RobotConfig, RobotDescription, Side, Sim, SimError, SimOptions, SimState, Wrench,
    WrenchFrame,
};

const DT: f64 = 1e-3;

/// The built-in robot with sensor noise on (so that the noise streams are part of the state).
fn noisy_model(options: SimOptions) -> Arc<Model> {
    let mut cfg = RobotConfig::builtin();
    cfg.sensor.imu.accel_noise_std = 0.05;
    cfg.sensor.imu.gyro_noise_std = 0.01;
    cfg.sensor.fsr.noise_std = 0.1;
    let d = RobotDescription::from_str_with_base(hsl_sim::model::BUILTIN_URDF, "<builtin>", None)
        .unwrap();
    Model::with_config(d, cfg, options).unwrap()
}

/// Goals of 2 s of the squat scenario, per step (computed once, the same input for every run).
fn squat_goals() -> &'static Vec<Vec<f64>> {
    static G: OnceLock<Vec<Vec<f64>>> = OnceLock::new();
    G.get_or_init(|| {
        let model = Model::builtin(SimOptions::default()).unwrap();
        let mut sc = Scenario::new(ScenarioKind::Squat, &model).unwrap();
        (0..2000)
            .map(|k| sc.goals(k as f64 * DT, model.num_joints()).unwrap())
            .collect()
    })
}

fn run(sim: &mut Sim, from: usize, to: usize) {
    for g in &squat_goals()[from..to] {
        sim.set_goals_rad(g).unwrap();
        sim.step(1).unwrap();
    }
}

/// Every reading a user sees, as bits.
fn bits(sim: &Sim) -> Vec<u64> {
    let mut v = vec![sim.time().to_bits(), sim.step_count()];
    for i in 0..sim.model().description.bodies.len() {
        let p = sim.body_pose(i);
        let (lin, ang) = sim.body_velocity(i);
        for x in [p.translation.to_array(), lin.to_array(), ang.to_array()] {
            v.extend(x.iter().map(|f| f.to_bits()));
        }
        v.extend([p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w].map(f64::to_bits));
    }
    v.extend(sim.joint_positions().iter().map(|x| x.to_bits()));
    v.extend(sim.joint_velocities().iter().map(|x| x.to_bits()));
    v.extend(sim.encoder_ticks().iter().map(|&t| u64::from(t)));
    for r in sim.fsr() {
        v.extend(r.forces.map(f64::to_bits));
    }
    for c in sim.foot_contacts() {
        v.extend(c.force.map(f64::to_bits));
        v.push(c.points.len() as u64);
    }
    let imu = sim.imu().unwrap();
    v.extend(imu.accel.map(f64::to_bits));
    v.extend(imu.gyro.map(f64::to_bits));
    v
}

fn squat_sim(model: &Arc<Model>) -> Sim {
    let mut sim = Sim::new(model.clone(), 7).unwrap();
    Scenario::new(ScenarioKind::Squat, model)
        .unwrap()
        .configure(&mut sim)
        .unwrap();
    sim
}

#[test]
fn snapshot_clone_and_bytes_continue_bit_for_bit_over_a_squat() {
    let model = noisy_model(SimOptions::default());
    let mut a = squat_sim(&model);
    run(&mut a, 0, 500);
    // A push that is still acting at the snapshot: wrenches are state too.
    a.apply_wrench("chest", Wrench::force([3.0, 0.0, 0.0]), 0.1)
        .unwrap();
    run(&mut a, 500, 550);
    assert!(
        a.foot_contacts().iter().all(|c| c.force[2] > 5.0),
        "both feet carry load at the snapshot"
    );
    let snap = a.state();
    let bytes = snap.to_bytes();
    let mut b = a.clone();
    run(&mut a, 550, 1600);
    let reference = bits(&a);

    // 1. Clone.
    run(&mut b, 550, 1600);
    assert_eq!(bits(&b), reference, "clone diverged");

    // 2. set_state into a simulation that has run elsewhere meanwhile.
    let mut c = squat_sim(&model);
    run(&mut c, 0, 321);
    c.set_state(&snap).unwrap();
    run(&mut c, 550, 1600);
    assert_eq!(bits(&c), reference, "set_state diverged");

    // 3. Bytes into a model rebuilt from its description (as unpickling does).
    let rebuilt = noisy_model(SimOptions::default());
    assert_eq!(rebuilt.fingerprint(), model.fingerprint());
    let mut d = Sim::from_state_bytes(rebuilt, &bytes).unwrap();
    run(&mut d, 550, 1600);
    assert_eq!(bits(&d), reference, "bytes diverged");
    println!(
        "state: {} bytes, {} steps continued bit for bit",
        bytes.len(),
        1600 - 550
    );

    // Restoring the same snapshot twice gives the same run again (the snapshot is not consumed).
    c.set_state(&snap).unwrap();
    run(&mut c, 550, 1600);
    assert_eq!(bits(&c), reference);
}

#[test]
fn a_state_of_another_model_or_corrupt_bytes_is_refused_and_changes_nothing() {
    let model = noisy_model(SimOptions::default());
    let mut sim = Sim::new(model, 1).unwrap();
    sim.step(10).unwrap();
    let before = bits(&sim);
    let other = Sim::builtin(1).unwrap(); // noise-free configuration: another fingerprint
    let e = sim.set_state(&other.state()).unwrap_err();
    assert!(matches!(e, SimError::StateMismatch(_)), "{e}");
    assert_eq!(bits(&sim), before);
    let mut bytes = sim.state().to_bytes();
    for bad in [&b"not a state"[..], &bytes[..bytes.len() / 2]] {
        let e = SimState::from_bytes(bad).unwrap_err();
        assert!(matches!(e, SimError::StateMismatch(_)), "{e}");
    }
    bytes[8] = 99; // format version
    let e = SimState::from_bytes(&bytes).unwrap_err();
    assert!(e.to_string().contains("version 99"), "{e}");
}

#[test]
fn joint_setters_check_length_and_values_and_are_atomic() {
    let mut sim = Sim::builtin(0).unwrap();
    let n = sim.model().num_joints();
    let q0 = sim.joint_positions();
    let e = sim.set_joint_positions(&vec![0.1; n - 1]).unwrap_err();
    assert!(
        matches!(e, SimError::WrongLength { expected, found, .. } if expected == n && found == n - 1),
        "{e}"
    );
    let mut q = vec![0.1; n];
    q[n - 1] = f64::NAN;
    let e = sim.set_joint_positions(&q).unwrap_err();
    assert!(
        matches!(&e, SimError::NotFinite { what, .. } if what.contains(&format!("[{}]", n - 1))),
        "{e}"
    );
    assert_eq!(
        sim.joint_positions(),
        q0,
        "a refused write changed the pose"
    );
    let e = sim.set_joint_velocities(&vec![0.0; n + 1]).unwrap_err();
    assert!(matches!(e, SimError::WrongLength { .. }), "{e}");

    // A valid write reads back exactly, and the bodies follow.
    let q: Vec<f64> = (0..n).map(|i| 0.01 * i as f64 - 0.1).collect();
    sim.set_joint_positions(&q).unwrap();
    for (a, b) in sim.joint_positions().iter().zip(&q) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    let v: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 1.0).collect();
    sim.set_joint_velocities(&v).unwrap();
    assert_eq!(sim.joint_velocities(), v);
    // The knee's velocity shows in its child body's angular velocity relative to the thigh.
    let k = sim.model().joint_index("l_knee").unwrap();
    let j = &sim.model().description.joints[k];
    let (w_child, w_parent) = (sim.body_velocity(j.child).1, sim.body_velocity(j.parent).1);
    let axis = sim.body_pose(j.child).rotation * j.axis;
    assert!(((w_child - w_parent).dot(axis) - v[k]).abs() < 1e-9);
}

#[test]
fn set_goals_checks_the_length_and_is_atomic() {
    // Regression: a short slice left the rest unchanged and a NaN in the last entry applied the
    // goals before it.
    let mut sim = Sim::builtin(0).unwrap();
    let n = sim.model().num_joints();
    let g0 = sim.goals_rad();
    for len in [n - 1, n + 1, 0] {
        let e = sim.set_goals_rad(&vec![0.1; len]).unwrap_err();
        assert!(
            matches!(e, SimError::WrongLength { expected, found, .. } if expected == n && found == len),
            "{e}"
        );
    }
    let mut g = vec![0.1; n];
    g[n - 1] = f64::NAN;
    assert!(sim.set_goals_rad(&g).is_err());
    g[n - 1] = 100.0;
    assert!(sim.set_goals_rad(&g).is_err());
    assert_eq!(sim.goals_rad(), g0, "a refused write changed a goal");
    g[n - 1] = 0.1;
    sim.set_goals_rad(&g).unwrap();
    for (i, (a, b)) in sim.goals_rad().iter().zip(&g).enumerate() {
        // The goal, or the end of the joint's range where 0.1 rad is beyond it (the angle limits
        // clamp, rounded inward by up to a tick).
        let (lo, hi) = sim.model().description.joints[i].limits.unwrap();
        let b = b.clamp(lo, hi);
        assert!(
            (a - b).abs() < 2e-3,
            "joint {i}: {a} vs {b} (one tick is 1.5 mrad)"
        );
    }
    // The same in ticks: a short slice or one tick out of range changes no goal. (Goals within
    // every joint's range: the angle limits clamp the others.)
    let g1 = sim.goals_rad();
    assert!(matches!(
        sim.set_goals_ticks(&vec![2100; n - 1]).unwrap_err(),
        SimError::WrongLength { .. }
    ));
    let mut t = vec![2100_i64; n];
    t[n - 1] = 5000;
    let e = sim.set_goals_ticks(&t).unwrap_err();
    assert!(e.to_string().contains("5000"), "{e}");
    assert_eq!(sim.goals_rad(), g1, "a refused tick write changed a goal");
    t[n - 1] = 2100;
    sim.set_goals_ticks(&t).unwrap();
    for (i, &g) in sim.goals_rad().iter().enumerate() {
        // 52 ticks, or the end of the joint's range where that is beyond it (the limits clamp).
        let (lo, hi) = sim.model().description.joints[i].limits.unwrap();
        let want = (52.0 * std::f64::consts::TAU / 4096.0).clamp(lo, hi);
        assert!((g - want).abs() < 2e-3, "joint {i}: {g} vs {want}");
    }
}

#[test]
fn base_pose_and_twist_round_trip_and_the_com_moves_uniformly_in_free_flight() {
    let model = Model::builtin(SimOptions {
        gravity: 0.0,
        ..Default::default()
    })
    .unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    let pose = Pose::from_parts(
        Vector::new(0.3, -0.2, 1.5),
        Rotation::from_euler(hsl_sim::rapier3d_f64::glamx::EulerRot::ZYX, 0.4, 0.2, -0.1),
    );
    let q0 = sim.joint_positions();
    sim.set_base_pose(pose).unwrap();
    let got = sim.base_pose();
    assert!((got.translation - pose.translation).length() < 1e-12);
    assert!(got.rotation.angle_between(pose.rotation) < 1e-9);
    assert_eq!(sim.joint_positions(), q0);
    let (v, w) = (Vector::new(0.5, -0.3, 0.2), Vector::new(0.1, 0.4, -0.2));
    sim.set_base_twist(v, w).unwrap();
    let (v2, w2) = sim.base_twist();
    assert!(
        (v2 - v).length() < 1e-12 && (w2 - w).length() < 1e-12,
        "{v2} {w2}"
    );
    // Free flight without gravity, the servos holding q = 0 (a nearly rigid robot): the centre
    // of mass moves on a straight line at constant speed. Not to rounding: rapier's
    // reduced-coordinate integrator conserves linear momentum only to O(dt) while the robot spins
    // (a limp robot, whose joints swing, drifts by centimetres: see the report of issue 13).
    let c0 = sim.center_of_mass();
    let vc = sim.com_velocity();
    assert!((vc - (v + w.cross(c0 - pose.translation))).length() < 1e-12);
    sim.step(500).unwrap();
    let c1 = sim.center_of_mass();
    let predicted = c0 + vc * 0.5;
    let dv = (sim.com_velocity() - vc).length();
    println!(
        "free flight: COM velocity {vc}, after 0.5 s off by {:.2e} m, velocity by {dv:.2e} m/s",
        (c1 - predicted).length()
    );
    assert!(dv < 1e-3 * vc.length(), "{dv}");
    // The COM position is not asserted: rapier 0.36's free root integrates its frame origin with
    // the linear velocity its Jacobian gives the root's COM, so a spinning robot's COM drifts by
    // ω × (COM offset) · t (1.1 cm here): an engine defect reported to the multibody work.
    // Non-finite input: refused, nothing changes.
    let before = sim.base_pose();
    let e = sim
        .set_base_pose(Pose::from_translation(Vector::new(f64::NAN, 0.0, 0.0)))
        .unwrap_err();
    assert!(matches!(e, SimError::NotFinite { .. }), "{e}");
    let e = sim
        .set_base_twist(Vector::new(0.0, f64::INFINITY, 0.0), Vector::ZERO)
        .unwrap_err();
    assert!(matches!(e, SimError::NotFinite { .. }), "{e}");
    assert_eq!(sim.base_pose(), before);
}

#[test]
fn fixed_base_holds_the_chest_and_refuses_base_motion() {
    let held = Pose::from_translation(Vector::new(0.0, 0.0, 0.8));
    let base = Model::builtin(SimOptions::default()).unwrap();
    let model = base
        .with_options(SimOptions {
            fixed_base: true,
            initial_root_pose: Some(held),
            ..Default::default()
        })
        .unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    run(&mut sim, 0, 1000);
    assert_eq!(sim.base_pose(), held, "the chest moved");
    assert_eq!(sim.base_twist(), (Vector::ZERO, Vector::ZERO));
    // The legs squat in the air: the knees moved.
    let k = sim.model().joint_index("l_knee").unwrap();
    assert!(sim.joint_positions()[k].abs() > 0.1);
    // Regression: set_root_velocity wrote v[0..6], joint velocities on a fixed base.
    let v = sim.joint_velocities();
    let e = sim
        .set_root_velocity(Vector::new(1.0, 0.0, 0.0), Vector::ZERO)
        .unwrap_err();
    assert!(matches!(e, SimError::FixedBase(_)), "{e}");
    assert_eq!(sim.joint_velocities(), v);
    let e = sim
        .apply_wrench("chest", Wrench::force([1.0, 0.0, 0.0]), 0.1)
        .unwrap_err();
    assert!(matches!(e, SimError::FixedBase(_)), "{e}");
    // The base can be moved, and is held at the new pose.
    let moved = Pose::from_translation(Vector::new(0.1, 0.0, 0.9));
    sim.set_base_pose(moved).unwrap();
    sim.step(100).unwrap();
    assert_eq!(sim.base_pose(), moved);
}

/// One free box of mass `m` [kg] (no joint), gravity off, high above the floor.
fn free_box(m: f64) -> Sim {
    let t = format!(
        r#"<robot name="b"><link name="b"><inertial><mass value="{m}"/>
        <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>
        <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link></robot>"#
    );
    let d = RobotDescription::from_str_with_base(&t, "box.urdf", None).unwrap();
    let model = Model::from_description(
        d,
        SimOptions {
            gravity: 0.0,
            initial_root_pose: Some(Pose::from_translation(Vector::new(0.0, 0.0, 2.0))),
            ..Default::default()
        },
    )
    .unwrap();
    Sim::new(model, 0).unwrap()
}

#[test]
fn wrenches_and_impulses_obey_the_momentum_theorem() {
    // Box: F for 40 steps gives dv = F t / m; an impulse J gives dv = J / m; a torque about a
    // principal axis gives dw = tau t / I.
    let mut sim = free_box(2.0);
    let id = sim
        .apply_wrench_steps("b", Wrench::force([4.0, 0.0, -2.0]), 40)
        .unwrap();
    assert_eq!(sim.active_wrenches()[0].id, id);
    sim.step(100).unwrap();
    assert!(sim.active_wrenches().is_empty(), "over after 40 steps");
    let (v, _) = sim.base_twist();
    assert!(
        (v - Vector::new(4.0, 0.0, -2.0) * 0.040 / 2.0).length() < 1e-12,
        "{v}"
    );
    let mut sim = free_box(2.0);
    sim.apply_impulse("b", Wrench::force([0.0, 1.0, 0.0]))
        .unwrap();
    sim.step(3).unwrap();
    assert!((sim.base_twist().0 - Vector::new(0.0, 0.5, 0.0)).length() < 1e-12);
    let mut sim = free_box(2.0);
    let tq = Wrench {
        force: [0.0; 3],
        torque: [0.0, 0.0, 0.08],
        point: None,
        frame: WrenchFrame::Body,
    };
    sim.apply_wrench("b", tq, 0.01).unwrap();
    sim.step(10).unwrap();
    assert!((sim.base_twist().1 - Vector::new(0.0, 0.0, 0.08 * 0.01 / 0.04)).length() < 1e-12);

    // The whole robot in the air: a push on the chest changes the COM velocity by F t / M
    // (the servos' torques are internal), whatever the joints do.
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut sim = Sim::new(model.clone(), 0).unwrap();
    sim.set_base_pose(Pose::from_translation(Vector::new(0.0, 0.0, 3.0)))
        .unwrap();
    let v0 = sim.com_velocity();
    let f = [12.0, -5.0, 0.0];
    sim.apply_wrench(
        "r_hand",
        Wrench {
            force: f,
            torque: [0.0; 3],
            point: Some([0.0, 0.0, 0.0]),
            frame: WrenchFrame::World,
        },
        0.2,
    )
    .unwrap();
    sim.step(200).unwrap();
    let dv = sim.com_velocity() - v0;
    let expected = Vector::from_array(f) * 0.2 / model.total_mass()
        - Vector::new(0.0, 0.0, model.options.gravity * 0.2);
    let rel = (dv - expected).length() / expected.length();
    println!("push on r_hand: COM dv {dv}, expected {expected}, relative error {rel:.1e}");
    // Not exact: the reduced-coordinate integrator conserves momentum to O(dt) while the robot
    // spins; a force applied twice, in the wrong frame or at the wrong body is off by O(1).
    assert!(rel < 1e-3, "{dv} vs {expected}");
}

#[test]
fn wrench_errors_are_typed() {
    let mut sim = Sim::builtin(0).unwrap();
    let e = sim
        .apply_wrench("no_such_link", Wrench::force([1.0; 3]), 0.1)
        .unwrap_err();
    assert!(
        matches!(&e, SimError::UnknownBody(n) if n == "no_such_link"),
        "{e}"
    );
    let e = sim
        .apply_wrench(99usize, Wrench::force([1.0; 3]), 0.1)
        .unwrap_err();
    assert!(matches!(e, SimError::UnknownBody(_)), "{e}");
    let e = sim
        .apply_wrench("chest", Wrench::force([1.0, f64::NAN, 0.0]), 0.1)
        .unwrap_err();
    assert!(
        matches!(&e, SimError::NotFinite { what, .. } if what.contains("force.y")),
        "{e}"
    );
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = sim
            .apply_wrench("chest", Wrench::force([1.0; 3]), d)
            .unwrap_err();
        assert!(matches!(e, SimError::InvalidParameter { .. }), "{e}");
    }
    assert!(sim.active_wrenches().is_empty());
    // Removal.
    let id = sim
        .apply_wrench("l_sole", Wrench::force([1.0; 3]), 1.0)
        .unwrap();
    assert_eq!(sim.active_wrenches()[0].link, "l_sole");
    assert!(sim.remove_wrench(id));
    assert!(!sim.remove_wrench(id));
}

#[test]
fn feet_report_the_robot_weight_by_side() {
    let mut sim = Sim::builtin(0).unwrap();
    sim.step(500).unwrap();
    let m = sim.model().total_mass() * sim.model().options.gravity;
    let l = sim.foot_contact(Side::Left).unwrap().force[2];
    let r = sim.foot_contact(Side::Right).unwrap().force[2];
    println!("standing: left {l:.2} N, right {r:.2} N, weight {m:.2} N");
    assert!(((l + r) - m).abs() < 0.02 * m, "{l} + {r} vs {m}");
    assert!((l - r).abs() < 0.1 * m);
    // The left foot's sole is the one at +y.
    let ly = sim.link_pose("l_sole").unwrap().translation.y;
    assert!(ly > 0.0);
    assert!(matches!(
        sim.link_pose("nope"),
        Err(SimError::UnknownBody(_))
    ));
}
