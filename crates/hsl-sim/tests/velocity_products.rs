//! `SimOptions::velocity_products = Explicit` (the Coriolis, centrifugal and gyroscopic forces of the free
//! motion taken from the step's start, as MuJoCo's `implicitfast` does) against the default semi-implicit
//! integration, on the MRL-HSL standing and squatting for 10 s (the `hsl-sim stand` and `squat` scenes,
//! identified servos, sensor noise on, seed 0). The bound is the integrator's own error: the same
//! semi-implicit run with two physics substeps per millisecond (`solver_iterations = 2`: each rebuilds the
//! mass matrix, so the multibody integrates at 0.5 ms) differs from the 1 ms run by its first-order
//! discretization error; the explicit run may differ from the semi-implicit one by no more than that.
//! (Energy on a fast chaotic swing, where the two differ: `physics.rs`.)

use hsl_sim::scenario::{Scenario, ScenarioKind};
use hsl_sim::{Model, Sim, SimOptions, VelocityProducts};

/// Joint angles [rad] and chest position [m] at every step of a 10 s scene.
fn run(kind: ScenarioKind, options: SimOptions) -> Vec<(Vec<f64>, [f64; 3])> {
    let model = Model::builtin(options).unwrap();
    let n = model.num_joints();
    let mut scenario = match kind {
        ScenarioKind::Stand => None,
        k => Some(Scenario::new(k, &model).unwrap()),
    };
    let mut sim = Sim::new(model, 0).unwrap();
    if let Some(s) = &scenario {
        s.configure(&mut sim).unwrap();
    }
    let mut out = Vec::with_capacity(10_000);
    for _ in 0..10_000 {
        let goals = match scenario.as_mut() {
            Some(s) => s.goals(sim.time(), n).unwrap(),
            None => vec![0.0; n],
        };
        sim.set_goals_rad(&goals).unwrap();
        sim.step(1).unwrap();
        let q: Vec<f64> = (0..n).map(|i| sim.joint_state(i).position).collect();
        let p = sim.base_pose().translation;
        out.push((q, [p.x, p.y, p.z]));
    }
    out
}

/// The largest joint-angle [rad] and chest-position [m] differences between two runs.
fn largest_differences(a: &[(Vec<f64>, [f64; 3])], b: &[(Vec<f64>, [f64; 3])]) -> (f64, f64) {
    let (mut dq, mut dp) = (0.0f64, 0.0f64);
    for ((qa, pa), (qb, pb)) in a.iter().zip(b) {
        for (x, y) in qa.iter().zip(qb) {
            dq = dq.max((x - y).abs());
        }
        let d = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
        dp = dp.max(d);
    }
    (dq, dp)
}

fn check(kind: ScenarioKind) {
    let semi = run(kind, SimOptions::default());
    let explicit = run(
        kind,
        SimOptions {
            velocity_products: VelocityProducts::Explicit,
            ..SimOptions::default()
        },
    );
    let half_step = run(
        kind,
        SimOptions {
            solver_iterations: 2,
            ..SimOptions::default()
        },
    );
    let (eq, ep) = largest_differences(&explicit, &semi);
    let (hq, hp) = largest_differences(&half_step, &semi);
    println!(
        "{kind:?} 10 s: explicit against semi-implicit: joints {eq:.3e} rad, chest {ep:.3e} m; \
         the semi-implicit run at half the physics step against it: joints {hq:.3e} rad, chest {hp:.3e} m"
    );
    // The switch acts: the runs are not the same.
    assert!(eq > 0.0 && ep > 0.0, "explicit gave the semi-implicit run");
    assert!(
        eq <= hq && ep <= hp,
        "explicit differs by more than the integrator's own error"
    );
}

#[test]
fn explicit_velocity_products_stand_within_the_integrators_own_error() {
    check(ScenarioKind::Stand);
}

#[test]
fn explicit_velocity_products_squat_within_the_integrators_own_error() {
    check(ScenarioKind::Squat);
}

#[test]
fn a_state_restores_only_into_a_simulation_of_the_same_velocity_products() {
    // The option is part of the model's fingerprint: an explicit run's state does not continue in a
    // semi-implicit simulation (it would integrate otherwise than the state's own model said).
    let explicit = Model::builtin(SimOptions {
        velocity_products: VelocityProducts::Explicit,
        ..SimOptions::default()
    })
    .unwrap();
    let mut a = Sim::new(explicit.clone(), 0).unwrap();
    a.step(10).unwrap();
    let state = a.state();
    let mut semi = Sim::new(Model::builtin(SimOptions::default()).unwrap(), 0).unwrap();
    assert!(matches!(
        semi.set_state(&state),
        Err(hsl_sim::SimError::StateMismatch(_))
    ));
    let mut b = Sim::new(explicit, 0).unwrap();
    b.set_state(&state).unwrap();
    a.step(100).unwrap();
    b.step(100).unwrap();
    assert_eq!(a.state().to_bytes(), b.state().to_bytes());
}
