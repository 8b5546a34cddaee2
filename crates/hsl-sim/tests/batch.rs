//! `SimBatch`: bit-identical for 1, 2 and 3 threads, each env equal to a lone `Sim` of its seed,
//! atomic batched goals, per-env reset, errors naming the env, batched reads.

use std::sync::{Arc, OnceLock};

use hsl_sim::batch::{IMU_WIDTH, POSE_WIDTH, env_seed};
use hsl_sim::{Model, ServoError, Sim, SimBatch, SimError, SimOptions};

const N: usize = 4;
const SEED: u64 = 11;

fn model() -> Arc<Model> {
    static M: OnceLock<Arc<Model>> = OnceLock::new();
    M.get_or_init(|| Model::builtin(SimOptions::default()).unwrap())
        .clone()
}

/// Goals of env `e` at control step `c` [rad], model order: a knee/hip bend that differs per env,
/// so that the envs' trajectories differ.
fn goals(e: usize, c: usize) -> Vec<f64> {
    let m = model();
    let mut g = vec![0.0; m.num_joints()];
    let a = 0.05 * (e as f64 + 1.0) * ((c as f64) * 0.3).sin();
    for (name, k) in [
        ("r_knee", 2.0),
        ("l_knee", -2.0),
        ("r_hip_pitch", -1.0),
        ("l_hip_pitch", 1.0),
    ] {
        if let Ok(j) = m.joint_index(name) {
            g[j] = k * a;
        }
    }
    g
}

/// Everything the batch reads, flattened to bit patterns, plus every env's state bytes.
fn snapshot(b: &SimBatch) -> (Vec<u64>, Vec<u16>, Vec<Vec<u8>>) {
    let n = b.len();
    let nj = b.model().num_joints();
    let nf = b.model().feet.len() * 4;
    let mut f = Vec::new();
    for (w, read) in [
        (
            nj,
            SimBatch::read_joint_positions as fn(&SimBatch, &mut [f64]) -> _,
        ),
        (nj, SimBatch::read_joint_velocities),
        (nj, SimBatch::read_joint_efforts),
        (IMU_WIDTH, SimBatch::read_imu),
        (nf, SimBatch::read_fsr),
        (POSE_WIDTH, SimBatch::read_base_poses),
        (1, SimBatch::read_times),
    ] {
        let mut out = vec![0.0; n * w];
        read(b, &mut out).unwrap();
        f.extend(out.iter().map(|x| x.to_bits()));
    }
    let mut ticks = vec![0u16; n * nj];
    b.read_encoder_ticks(&mut ticks).unwrap();
    let states = b.sims().iter().map(|s| s.state().to_bytes()).collect();
    (f, ticks, states)
}

/// A batch of `N` envs on `threads` threads run through 10 control steps of 20 physics steps.
fn run(threads: usize) -> SimBatch {
    let m = model();
    let nj = m.num_joints();
    let mut b = SimBatch::new(m, N, SEED).unwrap();
    b.set_threads(threads).unwrap();
    let mut g = vec![0.0; N * nj];
    for c in 0..10 {
        for e in 0..N {
            g[e * nj..(e + 1) * nj].copy_from_slice(&goals(e, c));
        }
        b.set_goals_rad(&g).unwrap();
        b.step(20).unwrap();
    }
    b
}

#[test]
fn bit_identical_for_any_thread_count_and_equal_to_lone_sims() {
    let one = run(1);
    let two = run(2);
    let three = run(3); // an uneven partition: chunks of 2, 2
    let s1 = snapshot(&one);
    assert!(s1 == snapshot(&two), "1 and 2 threads differ");
    assert!(s1 == snapshot(&three), "1 and 3 threads differ");

    // The envs differ from each other (different goals and seeds) ...
    assert_ne!(s1.2[0], s1.2[1]);
    // ... and each equals a lone Sim of its seed given the same goals.
    for e in 0..N {
        let mut sim = Sim::new(model(), env_seed(SEED, e)).unwrap();
        for c in 0..10 {
            sim.set_goals_rad(&goals(e, c)).unwrap();
            sim.step(20).unwrap();
        }
        assert_eq!(
            sim.state().to_bytes(),
            s1.2[e],
            "env {e} differs from a lone Sim"
        );
        assert_eq!(sim.seed(), SEED + e as u64);
    }
}

#[test]
fn same_goals_different_seeds_differ_only_in_sensor_noise() {
    let m = model();
    let nj = m.num_joints();
    let mut b = SimBatch::new(m, 2, 0).unwrap();
    b.step(30).unwrap();
    let mut imu = vec![0.0; 2 * IMU_WIDTH];
    b.read_imu(&mut imu).unwrap();
    assert_ne!(
        imu[..IMU_WIDTH],
        imu[IMU_WIDTH..],
        "the seeds do not reach the IMU noise"
    );
    let mut q = vec![0.0; 2 * nj];
    b.read_joint_positions(&mut q).unwrap();
    // The sensors do not act on the physics: the joint angles are the same.
    assert_eq!(q[..nj], q[nj..]);
}

#[test]
fn a_bad_goal_in_one_env_changes_no_env_and_names_it() {
    let m = model();
    let nj = m.num_joints();
    let mut b = SimBatch::new(m.clone(), 5, 0).unwrap();
    let mut g = vec![0.1; 5 * nj];
    b.set_goals_rad(&g).unwrap();
    let before: Vec<_> = b.sims().iter().map(|s| s.goals_rad()).collect();

    let knee = m.joint_index("l_knee").unwrap();
    let mut bad = vec![-0.2; 5 * nj];
    bad[3 * nj + knee] = f64::NAN;
    match b.set_goals_rad(&bad) {
        Err(SimError::InEnv { index: 3, source }) => {
            assert!(
                matches!(*source, SimError::Servo(ServoError::NonFiniteGoal { ref joint, .. }) if joint == "l_knee"),
                "{source:?}"
            );
        }
        other => panic!("expected an error of env 3, got {other:?}"),
    }
    let msg = b.set_goals_rad(&bad).unwrap_err().to_string();
    assert!(msg.starts_with("env 3:") && msg.contains("l_knee"), "{msg}");
    let after: Vec<_> = b.sims().iter().map(|s| s.goals_rad()).collect();
    assert_eq!(before, after, "a refused batch changed goals");

    // Out of the servo's tick range (beyond ±π) and in ticks.
    bad[3 * nj + knee] = 0.0;
    bad[4 * nj] = 4.0;
    assert!(matches!(
        b.set_goals_rad(&bad),
        Err(SimError::InEnv { index: 4, .. })
    ));
    let mut t = vec![2048_i64; 5 * nj];
    t[nj + 2] = 4096;
    match b.set_goals_ticks(&t) {
        Err(SimError::InEnv { index: 1, source }) => assert!(matches!(
            *source,
            SimError::Servo(ServoError::RegisterOutOfRange { value: 4096, .. })
        )),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        before,
        b.sims().iter().map(|s| s.goals_rad()).collect::<Vec<_>>()
    );

    // Wrong lengths, of goals and of read buffers.
    g.pop();
    assert!(matches!(
        b.set_goals_rad(&g),
        Err(SimError::WrongLength { expected, found, .. }) if expected == 5 * nj && found == 5 * nj - 1
    ));
    let mut out = vec![0.0; 4 * nj];
    assert!(matches!(
        b.read_joint_positions(&mut out),
        Err(SimError::WrongLength {
            what: "joint positions",
            ..
        })
    ));
    assert!(matches!(
        b.read_base_poses(&mut [0.0; 7]),
        Err(SimError::WrongLength {
            what: "base poses",
            expected: 35,
            found: 7
        })
    ));

    // Ticks set the same goals as radians.
    let t = vec![2048_i64 + 41; 5 * nj];
    b.set_goals_ticks(&t).unwrap();
    let s = b.sim(2).unwrap().servo(knee).unwrap();
    assert_eq!(s.registers().goal_position(), 2048 + 41);
}

#[test]
fn reset_one_env_and_index_errors() {
    let m = model();
    let mut b = SimBatch::new(m.clone(), 3, 5).unwrap();
    b.set_threads(2).unwrap();
    b.step(50).unwrap();
    let s0 = b.sim(0).unwrap().state().to_bytes();
    b.reset(1, 99).unwrap();
    let fresh = Sim::new(m.clone(), 99).unwrap();
    assert_eq!(
        b.sim(1).unwrap().state().to_bytes(),
        fresh.state().to_bytes()
    );
    assert_eq!(
        b.sim(0).unwrap().state().to_bytes(),
        s0,
        "reset(1) touched env 0"
    );
    let mut t = [0.0; 3];
    b.read_times(&mut t).unwrap();
    assert_eq!(t[1], 0.0);
    assert!((t[0] - 0.05).abs() < 1e-12 && t[0] == t[2]);

    assert!(matches!(
        b.reset(3, 0),
        Err(SimError::EnvIndex {
            what: "reset index",
            index: 3,
            len: 3
        })
    ));
    assert!(matches!(b.sim(7), Err(SimError::EnvIndex { index: 7, .. })));
    assert!(b.sim_mut(3).is_err());
    assert!(matches!(
        b.set_threads(0),
        Err(SimError::InvalidParameter {
            name: "threads",
            ..
        })
    ));
    assert!(matches!(
        SimBatch::new(m.clone(), 0, 0),
        Err(SimError::InvalidParameter {
            name: "batch size",
            ..
        })
    ));
    assert!(SimBatch::from_sims(Vec::new()).is_err());
    // Sims of a model with another time step are refused, naming the env and the difference.
    let other = Model::builtin(SimOptions {
        dt: 0.002,
        ..SimOptions::default()
    })
    .unwrap();
    let sims = vec![Sim::new(m.clone(), 0).unwrap(), Sim::new(other, 0).unwrap()];
    match SimBatch::from_sims(sims) {
        Err(SimError::InEnv { index: 1, source }) => {
            assert!(source.to_string().contains("time step 0.002 s"), "{source}")
        }
        other => panic!("expected env 1 refused, got {:?}", other.map(|b| b.len())),
    }
    let b2 = SimBatch::from_sims(vec![b.sim(0).unwrap().clone()]).unwrap();
    assert_eq!(b2.sim(0).unwrap().state().to_bytes(), s0);
}

#[test]
fn a_diverging_env_is_named_and_the_others_complete_their_steps() {
    let m = model();
    let nj = m.num_joints();
    let mut b = SimBatch::new(m, 4, 0).unwrap();
    b.set_threads(2).unwrap();
    // Env 2's joints spun far beyond the divergence bound.
    b.sim_mut(2)
        .unwrap()
        .set_joint_velocities(&vec![1e6; nj])
        .unwrap();
    match b.step(10) {
        Err(SimError::InEnv { index: 2, source }) => {
            assert!(matches!(*source, SimError::Diverged { .. }), "{source:?}")
        }
        other => panic!("expected env 2 to diverge, got {other:?}"),
    }
    let mut t = [0.0; 4];
    b.read_times(&mut t).unwrap();
    for e in [0, 1, 3] {
        assert!((t[e] - 0.010).abs() < 1e-12, "env {e} at t = {}", t[e]);
    }
    assert!(t[2] < 0.010);
}

#[test]
fn step_each_steps_every_env_its_own_count() {
    let m = model();
    let mut b = SimBatch::new(m.clone(), 3, 2).unwrap();
    b.set_threads(2).unwrap();
    b.step_each(&[5, 0, 12]).unwrap();
    let mut t = [0.0; 3];
    b.read_times(&mut t).unwrap();
    assert_eq!(t.map(|x| (x * 1e3).round() as i64), [5, 0, 12]);
    // env 2 equals a lone Sim stepped 12 times, env 1 is untouched
    let mut lone = Sim::new(m.clone(), env_seed(2, 2)).unwrap();
    lone.step(12).unwrap();
    assert_eq!(
        b.sim(2).unwrap().state().to_bytes(),
        lone.state().to_bytes()
    );
    assert_eq!(
        b.sim(1).unwrap().state().to_bytes(),
        Sim::new(m, 3).unwrap().state().to_bytes()
    );
    assert!(matches!(
        b.step_each(&[1, 1]),
        Err(SimError::WrongLength {
            what: "step counts",
            expected: 3,
            found: 2
        })
    ));
}

/// The built-in robot with every link 20 % heavier (masses and inertias), a model of the same layout.
fn heavy_model() -> Arc<Model> {
    let urdf = hsl_sim::model::BUILTIN_URDF;
    let mut text = String::with_capacity(urdf.len());
    let mut rest = urdf;
    // Scale each `<mass value="m"/>` (the inertia tensors' scaling does not matter for the layout test).
    while let Some(k) = rest.find("<mass value=\"") {
        let start = k + "<mass value=\"".len();
        let end = start + rest[start..].find('"').unwrap();
        let m: f64 = rest[start..end].parse().unwrap();
        text.push_str(&rest[..start]);
        text.push_str(&format!("{}", 1.2 * m));
        rest = &rest[end..];
    }
    text.push_str(rest);
    let d = hsl_sim::RobotDescription::from_str_with_base(&text, "heavy.urdf", None).unwrap();
    Model::with_config(
        d,
        hsl_sim::config::RobotConfig::builtin(),
        SimOptions::default(),
    )
    .unwrap()
}

#[test]
fn envs_of_models_that_differ_in_mass_but_not_in_layout_share_a_batch() {
    let (m, heavy) = (model(), heavy_model());
    let nj = m.num_joints();
    let mass = |m: &Model| m.description.bodies.iter().map(|b| b.mass).sum::<f64>();
    assert!((mass(&heavy) / mass(&m) - 1.2).abs() < 1e-9);
    let sims = vec![
        Sim::new(m.clone(), 3).unwrap(),
        Sim::new(heavy.clone(), 4).unwrap(),
        Sim::new(m.clone(), 5).unwrap(),
    ];
    let mut b = SimBatch::from_sims(sims).unwrap();
    b.set_threads(2).unwrap();
    let mut lone = [
        Sim::new(m.clone(), 3).unwrap(),
        Sim::new(heavy.clone(), 4).unwrap(),
        Sim::new(m.clone(), 5).unwrap(),
    ];
    let mut g = Vec::new();
    for e in 0..3 {
        g.extend(goals(e, 5));
    }
    b.set_goals_rad(&g).unwrap();
    for (e, s) in lone.iter_mut().enumerate() {
        s.set_goals_rad(&g[e * nj..(e + 1) * nj]).unwrap();
    }
    b.step(300).unwrap();
    for s in lone.iter_mut() {
        s.step(300).unwrap();
    }
    for (e, s) in lone.iter().enumerate() {
        assert_eq!(
            b.sim(e).unwrap().state().to_bytes(),
            s.state().to_bytes(),
            "env {e}"
        );
    }
    // The heavier robot presses harder on its feet: the batch steps each env on its own model.
    let mut fsr = vec![0.0; 3 * 8];
    b.read_fsr(&mut fsr).unwrap();
    let weight = |e: usize| fsr[e * 8..(e + 1) * 8].iter().sum::<f64>();
    assert!(
        weight(1) / weight(0) > 1.1,
        "{} vs {}",
        weight(1),
        weight(0)
    );

    // The encoder and raw IMU rows equal each lone Sim's readings.
    let mut q = vec![0.0; 3 * nj];
    b.read_encoder_rad(&mut q).unwrap();
    let mut raw = vec![0; 3 * IMU_WIDTH];
    b.read_imu_raw(&mut raw).unwrap();
    for (e, s) in lone.iter().enumerate() {
        for j in 0..nj {
            let v = s.servo(j).unwrap().present_position_rad();
            assert_eq!(q[e * nj + j].to_bits(), v.to_bits(), "env {e} joint {j}");
        }
        let r = s.imu().unwrap();
        let want: Vec<i32> = r
            .accel_raw
            .iter()
            .chain(&r.gyro_raw)
            .map(|&c| i32::from(c))
            .collect();
        assert_eq!(
            &raw[e * IMU_WIDTH..(e + 1) * IMU_WIDTH],
            &want[..],
            "env {e}"
        );
        assert!(want.iter().all(|&c| (0..1024).contains(&c)), "{want:?}");
    }

    // Replacing an env: the old one comes back, the new one steps on; other layouts are refused
    // and change nothing; an index beyond the batch is an EnvIndex error.
    let old = b.replace(1, Sim::new(m.clone(), 9).unwrap()).unwrap();
    assert!(Arc::ptr_eq(old.model(), &heavy));
    assert_eq!(b.sim(1).unwrap().time(), 0.0);
    let two_ms = Model::builtin(SimOptions {
        dt: 0.002,
        ..SimOptions::default()
    })
    .unwrap();
    assert!(matches!(
        b.replace(2, Sim::new(two_ms, 0).unwrap()),
        Err(SimError::InEnv { index: 2, .. })
    ));
    assert!(b.sim(2).unwrap().time() > 0.29);
    assert!(matches!(
        b.replace(3, Sim::new(m.clone(), 0).unwrap()),
        Err(SimError::EnvIndex {
            index: 3,
            len: 3,
            ..
        })
    ));
    b.step(2).unwrap();
    assert!((b.sim(1).unwrap().time() - 0.002).abs() < 1e-12);
}
