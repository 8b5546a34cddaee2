//! Steps per second of the MRL-HSL simulation: `stand` (hold q = 0) and `squat` (leg IK goals
//! every step), at the default 1 ms timestep and 1 kHz servo rate, with the default semi-implicit
//! velocity products and with the explicit ones (`SimOptions::velocity_products`, as MuJoCo's
//! implicitfast), side by side in one run.
//!
//! `cargo bench --bench step`; criterion reports the time per 100 steps (steps/s = 1e2 / time).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hsl_sim::scenario::{Scenario, ScenarioKind};
use hsl_sim::{Model, Sim, SimOptions, VelocityProducts};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.throughput(Throughput::Elements(100));
    group.sample_size(30);
    for (suffix, velocity_products) in [
        ("", VelocityProducts::SemiImplicit),
        ("_explicit", VelocityProducts::Explicit),
    ] {
        let options = SimOptions {
            velocity_products,
            ..SimOptions::default()
        };
        let model = Model::builtin(options).unwrap();
        let mut sim = Sim::new(model.clone(), 0).unwrap();
        sim.step(500).unwrap();
        group.bench_function(format!("stand_100_steps{suffix}"), |b| {
            b.iter(|| sim.step(100).unwrap())
        });

        let mut sim = Sim::new(model.clone(), 0).unwrap();
        let mut sc = Scenario::new(ScenarioKind::Squat, &model).unwrap();
        sc.configure(&mut sim).unwrap();
        let n = model.num_joints();
        group.bench_function(format!("squat_100_steps{suffix}"), |b| {
            b.iter(|| {
                for _ in 0..100 {
                    let g = sc.goals(sim.time(), n).unwrap();
                    sim.set_goals_rad(&g).unwrap();
                    sim.step(1).unwrap();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
