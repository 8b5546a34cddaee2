//! The RoboCup field and the ball (`hsl_sim::field`, `hsl_sim::ball`): a dropped ball lands on time, a rolled ball
//! decelerates at the modelled rate and stops, goals stop it, the robot's foot moves it, the floor default has no
//! ball, and the ball is deterministic, in the state and in the recording.

use std::sync::Arc;

use hsl_sim::rapier3d_f64::math::{Pose, Vector};
use hsl_sim::record::topics;
use hsl_sim::scene::{SceneGeometry, scene_of};
use hsl_sim::{
    BallOptions, BallState, FieldDimensions, Ground, Model, Recorder, SceneOptions, Sim, SimError,
    SimOptions,
};

const G: f64 = 9.80665;

fn field_model(goals: bool, ball: [f64; 2]) -> Arc<Model> {
    Model::builtin(SimOptions {
        sensor_noise: false,
        scene: SceneOptions::field(goals, Some(ball)),
        ..SimOptions::default()
    })
    .unwrap()
}

/// Total normal impulse between the ball and the ground in the last physics step [N s].
fn ground_impulse(sim: &Sim) -> f64 {
    let w = sim.world();
    let b = w.ball.unwrap();
    w.physics
        .narrow_phase
        .contact_pair(b.collider, w.floor)
        .map_or(0.0, |p| p.total_impulse_magnitude())
}

fn set_ball(sim: &mut Sim, p: [f64; 3], v: [f64; 3], w: [f64; 3]) {
    sim.set_ball_state(&BallState {
        position: Vector::from_array(p),
        velocity: Vector::from_array(v),
        angular_velocity: Vector::from_array(w),
    })
    .unwrap();
}

#[test]
fn a_ball_dropped_from_half_a_metre_lands_at_sqrt_2h_over_g() {
    let model = field_model(false, [1.0, 1.0]);
    let r = model.options.scene.ball.unwrap().radius;
    let mut sim = Sim::new(model, 0).unwrap();
    let h = 0.5;
    set_ball(&mut sim, [1.0, 1.0, r + h], [0.0; 3], [0.0; 3]);
    let t0 = sim.time();
    let mut landed = None;
    while sim.time() < t0 + 0.6 {
        sim.step(1).unwrap();
        if ground_impulse(&sim) > 0.0 {
            landed = Some(sim.time() - t0);
            break;
        }
    }
    let t = landed.expect("the ball never touched the turf");
    let expected = (2.0 * h / G).sqrt();
    println!("landed at {t:.4} s, sqrt(2h/g) = {expected:.4} s");
    assert!((t - expected).abs() <= 0.002, "{t} vs {expected}");
    // It comes to rest on the turf (no bounce: restitution 0), sunk by the soft contact's m g / k.
    sim.step(1000).unwrap();
    let b = sim.ball_state().unwrap();
    assert!(b.velocity.length() < 1e-3, "{b:?}");
    assert!(
        (r - b.position.z) > 0.0 && (r - b.position.z) < 0.003,
        "{b:?}"
    );
}

/// Rolls the ball at 1 m/s along +x on the turf (rolling without slipping) from (-2, 1.5); returns
/// (time [s], x [m], speed [m/s]) every step for `seconds`.
fn roll(options: SceneOptions, seconds: f64) -> Vec<(f64, f64, f64)> {
    let model = Model::builtin(SimOptions {
        sensor_noise: false,
        scene: options,
        ..SimOptions::default()
    })
    .unwrap();
    let r = model.options.scene.ball.unwrap().radius;
    let mut sim = Sim::new(model, 0).unwrap();
    sim.step(100).unwrap(); // the ball settles into the soft contact
    let z = sim.ball_state().unwrap().position.z;
    set_ball(
        &mut sim,
        [-2.0, 1.5, z],
        [1.0, 0.0, 0.0],
        [0.0, 1.0 / r, 0.0],
    );
    let t0 = sim.time();
    let mut out = Vec::new();
    while sim.time() < t0 + seconds {
        sim.step(1).unwrap();
        let b = sim.ball_state().unwrap();
        let v = Vector::new(b.velocity.x, b.velocity.y, 0.0).length();
        out.push((sim.time() - t0, b.position.x, v));
    }
    out
}

#[test]
fn a_ball_rolled_at_1_m_s_decelerates_at_the_rolling_resistance_and_stops() {
    let scene = SceneOptions::field(false, Some([-2.0, 1.5]));
    let a = scene.ball.unwrap().rolling_deceleration;
    let run = roll(scene, 2.5);
    let crossing = |s: f64| run.iter().find(|p| p.2 <= s).map(|p| p.0).unwrap();
    let measured = (0.8 - 0.4) / (crossing(0.4) - crossing(0.8));
    let stop = crossing(1e-9);
    let x0 = -2.0;
    let x_stop = run.last().unwrap().1;
    println!(
        "deceleration {measured:.4} m/s^2 (model {a}), stopped at {stop:.3} s after {:.4} m",
        x_stop - x0
    );
    assert!((measured - a).abs() <= 0.1 * a, "{measured} vs {a}");
    // v0 / a and v0² / 2a.
    assert!((stop - 1.0 / a).abs() <= 0.1 / a, "stopped at {stop} s");
    assert!(((x_stop - x0) - 0.5 / a).abs() <= 0.05 / a, "{x_stop}");
    // No creep: still for the last half second.
    let still: Vec<_> = run.iter().filter(|p| p.0 > 2.0).collect();
    let dx = still.last().unwrap().1 - still[0].1;
    assert!(dx.abs() < 1e-6, "crept {dx} m");
    assert!(still.iter().all(|p| p.2 < 1e-6));

    // Without rolling resistance it keeps rolling (the test can tell the two apart).
    let mut free = SceneOptions::field(false, Some([-2.0, 1.5]));
    free.ball.as_mut().unwrap().rolling_deceleration = 0.0;
    let run = roll(free, 1.0);
    assert!(run.last().unwrap().2 > 0.9, "{:?}", run.last());
}

#[test]
fn the_goals_stop_a_ball_the_open_field_lets_through() {
    let d = FieldDimensions::KID_SIZE;
    let post_y = d.goal_width / 2.0 + d.goal_post / 2.0;
    let x_post = d.length / 2.0 - d.goal_post;
    let mut reach = Vec::new();
    for goals in [true, false] {
        let model = field_model(goals, [3.5, post_y]);
        let r = model.options.scene.ball.unwrap().radius;
        let mut sim = Sim::new(model, 0).unwrap();
        sim.step(50).unwrap();
        let z = sim.ball_state().unwrap().position.z;
        set_ball(
            &mut sim,
            [3.5, post_y, z],
            [3.0, 0.0, 0.0],
            [0.0, 3.0 / r, 0.0],
        );
        let mut x_max = f64::MIN;
        for _ in 0..800 {
            sim.step(1).unwrap();
            x_max = x_max.max(sim.ball_state().unwrap().position.x);
        }
        reach.push(x_max + r);
    }
    println!(
        "front of the ball reached x = {:.3} m with goals, {:.3} m without",
        reach[0], reach[1]
    );
    assert!(reach[0] < x_post + 0.01, "through the post: {}", reach[0]);
    assert!(reach[1] > d.length / 2.0 + 0.3, "{}", reach[1]);
}

/// A fixed-base robot (feet 2 cm above the turf) swings its right leg forward through the ball in front of its
/// right foot; returns the ball's displacement along x [m].
fn kick(swing: bool) -> f64 {
    let exact = |ball| SimOptions {
        sensor_noise: false,
        fixed_base: true,
        scene: SceneOptions::field(false, ball),
        ..SimOptions::default()
    };
    // Which way the hip pitch swings the foot forward, and where the toe is.
    let probe = Model::builtin(exact(None)).unwrap();
    let root = probe.initial_root_pose;
    let lifted = Pose::from_translation(root.translation + Vector::new(0.0, 0.0, 0.02))
        * Pose::from_rotation(root.rotation);
    let model = Model::builtin(SimOptions {
        initial_root_pose: Some(lifted),
        ..exact(None)
    })
    .unwrap();
    let mut sim = Sim::new(model.clone(), 0).unwrap();
    let sole = sim.frame_pose("r_sole").unwrap().translation;
    let hip = model.joint_index("r_hip_pitch").unwrap();
    let mut q = vec![0.0; model.num_joints()];
    q[hip] = 0.3;
    sim.set_joint_positions(&q).unwrap();
    let forward = if sim.frame_pose("r_sole").unwrap().translation.x > sole.x {
        1.0
    } else {
        -1.0
    };
    // The ball 2 cm in front of the foot's front edge (the foot's colliders' bounding box at q = 0).
    let sim0 = Sim::new(model.clone(), 0).unwrap();
    let w = sim0.world();
    let foot = model.body_index("r_foot").unwrap();
    let toe = w.colliders[foot]
        .iter()
        .map(|&c| w.physics.colliders[c].compute_aabb().maxs.x)
        .fold(f64::MIN, f64::max);
    let r = BallOptions::default().radius;
    let ball_x = toe + r + 0.02;
    let model = Model::builtin(SimOptions {
        initial_root_pose: Some(lifted),
        ..exact(Some([ball_x, sole.y]))
    })
    .unwrap();
    let mut sim = Sim::new(model, 0).unwrap();
    sim.step(100).unwrap();
    let x0 = sim.ball_state().unwrap().position.x;
    if swing {
        sim.set_goal_rad("r_hip_pitch", forward * 0.8).unwrap();
    }
    sim.step(600).unwrap();
    sim.ball_state().unwrap().position.x - x0
}

#[test]
fn the_robots_foot_swung_into_the_ball_moves_it() {
    let (kicked, still) = (kick(true), kick(false));
    println!("ball moved {kicked:.4} m when kicked, {still:.2e} m otherwise");
    assert!(kicked > 0.05, "{kicked}");
    assert!(still.abs() < 1e-3, "{still}");
}

#[test]
fn the_floor_default_has_no_ball_and_ball_calls_are_typed_errors() {
    let o = SimOptions::default();
    assert_eq!(o.scene.ground, Ground::Floor);
    assert!(o.scene.ball.is_none());
    let mut sim = Sim::builtin(0).unwrap();
    assert!(!sim.has_ball());
    assert!(sim.world().goals.is_empty());
    assert!(matches!(sim.ball_state(), Err(SimError::NoBall(_))));
    let e = sim.set_ball_state(&BallState::default()).unwrap_err();
    assert!(matches!(e, SimError::NoBall(_)), "{e}");
    assert!(e.to_string().contains("no ball"), "{e}");
    let ids: Vec<String> = scene_of(sim.model()).into_iter().map(|e| e.id).collect();
    assert!(
        ids.contains(&"floor".to_string())
            && !ids.iter().any(|i| i.starts_with("field") || i == "ball")
    );
}

#[test]
fn bad_scene_options_and_ball_states_are_typed_errors() {
    let bad = |scene: SceneOptions| {
        Model::builtin(SimOptions {
            scene,
            ..SimOptions::default()
        })
        .unwrap_err()
    };
    let e = bad(SceneOptions::field(false, Some([6.0, 0.0])));
    assert!(
        matches!(
            e,
            SimError::InvalidParameter {
                name: "ball x [m]",
                ..
            }
        ),
        "{e}"
    );
    let e = bad(SceneOptions::field(false, Some([f64::NAN, 0.0])));
    assert!(matches!(e, SimError::NotFinite { .. }), "{e}");
    let mut s = SceneOptions::field(true, Some([1.0, 0.0]));
    s.ball.as_mut().unwrap().mass = -1.0;
    assert!(matches!(
        bad(s),
        SimError::InvalidParameter {
            name: "ball mass [kg]",
            ..
        }
    ));
    let mut s = SceneOptions::field(true, None);
    if let Ground::Field(f) = &mut s.ground {
        f.dimensions.goal_width = 7.0;
    }
    assert!(matches!(
        bad(s),
        SimError::InvalidParameter {
            name: "goal width [m]",
            ..
        }
    ));
    assert!(BallOptions::fifa_size(6, [0.0, 0.0]).is_err());
    assert!(
        (BallOptions::fifa_size(5, [0.0, 0.0]).unwrap().radius * std::f64::consts::TAU - 0.707)
            .abs()
            < 0.001
    );

    let mut sim = Sim::new(field_model(false, [1.0, 0.0]), 0).unwrap();
    let before = sim.ball_state().unwrap();
    let try_set = |sim: &mut Sim, p: [f64; 3], v: [f64; 3]| {
        sim.set_ball_state(&BallState {
            position: Vector::from_array(p),
            velocity: Vector::from_array(v),
            angular_velocity: Vector::ZERO,
        })
        .unwrap_err()
    };
    assert!(matches!(
        try_set(&mut sim, [1.0, 0.0, f64::NAN], [0.0; 3]),
        SimError::NotFinite { .. }
    ));
    assert!(matches!(
        try_set(&mut sim, [1.0, 0.0, 0.0], [0.0; 3]),
        SimError::InvalidParameter {
            name: "ball centre height z [m]",
            ..
        }
    ));
    assert!(matches!(
        try_set(&mut sim, [1.0, 0.0, 0.5], [1e3, 0.0, 0.0]),
        SimError::InvalidParameter {
            name: "ball speed [m/s]",
            ..
        }
    ));
    assert_eq!(
        sim.ball_state().unwrap(),
        before,
        "a refused state changes nothing"
    );
}

/// The ball rolled at the robot's feet: its trajectory, bit for bit.
fn rolled_at_the_robot(sim: &mut Sim, steps: usize) -> Vec<[u64; 9]> {
    (0..steps)
        .map(|_| {
            sim.step(1).unwrap();
            let b = sim.ball_state().unwrap();
            let mut out = [0u64; 9];
            for (k, x) in b
                .position
                .to_array()
                .into_iter()
                .chain(b.velocity.to_array())
                .chain(b.angular_velocity.to_array())
                .enumerate()
            {
                out[k] = x.to_bits();
            }
            out
        })
        .collect()
}

#[test]
fn same_seed_same_ball_trajectory_and_the_state_round_trips() {
    let model = Model::builtin(SimOptions {
        scene: SceneOptions::field(true, Some([0.6, -0.05])),
        ..SimOptions::default()
    })
    .unwrap();
    let start = |model: &Arc<Model>| {
        let mut sim = Sim::new(model.clone(), 3).unwrap();
        sim.step(50).unwrap();
        let z = sim.ball_state().unwrap().position.z;
        set_ball(
            &mut sim,
            [0.6, -0.05, z],
            [-1.5, 0.0, 0.0],
            [0.0, -1.5 / 0.07, 0.0],
        );
        sim
    };
    let mut a = start(&model);
    let mut b = start(&model);
    let ta = rolled_at_the_robot(&mut a, 300);
    assert_eq!(
        ta,
        rolled_at_the_robot(&mut b, 300),
        "same seed, same trajectory"
    );
    // It reached the robot's feet and came back or stopped there.
    let x_min = ta
        .iter()
        .map(|s| f64::from_bits(s[0]))
        .fold(f64::MAX, f64::min);
    println!("ball came to x = {x_min:.3} m");
    assert!(x_min > 0.0 && x_min < 0.35, "{x_min}");

    // Save, run, restore, run again: the same steps; through bytes as well.
    let snapshot = a.state();
    let bytes = snapshot.to_bytes();
    let after = rolled_at_the_robot(&mut a, 200);
    a.set_state(&snapshot).unwrap();
    assert_eq!(rolled_at_the_robot(&mut a, 200), after);
    let mut c = Sim::from_state_bytes(model.clone(), &bytes).unwrap();
    assert_eq!(rolled_at_the_robot(&mut c, 200), after);
    // A state of the floor does not restore into the field.
    let floor = Sim::builtin(3).unwrap();
    assert!(matches!(
        floor.clone().set_state(&a.state()),
        Err(SimError::StateMismatch(_))
    ));
}

#[test]
fn the_scene_draws_the_field_lines_goals_and_ball_and_the_recording_has_the_ball() {
    let model = field_model(true, [1.5, 0.5]);
    let scene = scene_of(&model);
    let get = |id: &str| {
        scene
            .iter()
            .find(|e| e.id == id)
            .unwrap_or_else(|| panic!("no {id}"))
    };
    let d = FieldDimensions::KID_SIZE;
    // The carpet is the field plus its border strip.
    let SceneGeometry::Box { size } = get("field/turf").primitives[0].geometry else {
        panic!()
    };
    assert_eq!(
        size[..2],
        [
            d.length + 2.0 * d.border_strip,
            d.width + 2.0 * d.border_strip
        ]
    );
    // Lines: 4 boundary lines, the halfway line, 2 × 3 per goal and penalty area, 3 marks of 2 bars, 48 chords.
    let lines = &get("field/lines").primitives;
    assert_eq!(lines.len(), 4 + 1 + 12 + 6 + 48);
    let outer_y = lines
        .iter()
        .map(|p| match p.geometry {
            SceneGeometry::Box { size } => p.pose.translation.y.abs() + size[1] / 2.0,
            _ => 0.0,
        })
        .fold(0.0, f64::max);
    assert!((outer_y - d.width / 2.0).abs() < 1e-9, "{outer_y}");
    assert_eq!(get("field/goals").primitives.len(), 2 * 7);
    assert_eq!(get("ball").frame_id, "ball");
    assert!(!scene.iter().any(|e| e.id == "floor"));

    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("hsl-field");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ball.mcap");
    let mut sim = Sim::new(model, 0).unwrap();
    sim.attach_recorder(Recorder::create(&path).unwrap(), 10)
        .unwrap();
    sim.step(200).unwrap();
    let x = sim.ball_state().unwrap().position.x;
    sim.detach_recorder().unwrap().finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut balls = Vec::new();
    let mut tf_has_ball = false;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == topics::BALL {
            assert_eq!(
                m.channel.schema.as_ref().unwrap().name,
                "nav_msgs/msg/Odometry"
            );
            balls.push(m.data.to_vec());
        } else if m.channel.topic == topics::TF {
            tf_has_ball |= m.data.windows(5).any(|w| w == b"ball\0");
        }
    }
    assert_eq!(balls.len(), 21, "a first sample and one every 10 steps");
    assert!(tf_has_ball);
    assert!(
        balls
            .last()
            .unwrap()
            .windows(8)
            .any(|w| w == x.to_le_bytes()),
        "the last x"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
