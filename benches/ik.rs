//! Closed-form IK throughput. One leg "solve" = all 8 branches with their limit flags (no branch skipped);
//! one arm solve = all 4 branches; one head solve = both look-at branches. Inputs are seeded, reachable targets
//! made by FK of random within-limit joint vectors (1024 of them, cycled, so the branch predictor cannot learn
//! one target).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hsl_kin::{ChainId, IkStatus, RobotModel, Side, to_rowmajor};
use nalgebra::{IsometryMatrix3, Point3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 1024;

fn targets(model: &RobotModel, id: ChainId, seed: u64) -> Vec<IsometryMatrix3<f64>> {
    let c = model.chain(id);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..N)
        .map(|_| {
            let q: Vec<f64> = c
                .joints()
                .iter()
                .map(|j| rng.random_range(j.lower..=j.upper))
                .collect();
            c.chest_from_tip(&q).unwrap()
        })
        .collect()
}

fn leg(c: &mut Criterion) {
    let model = RobotModel::builtin().unwrap();
    let ik = model.leg(Side::Right);
    let ts = targets(&model, ChainId::RLeg, 1);
    let rows: Vec<[f64; 16]> = ts.iter().map(to_rowmajor).collect();
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let q_ref = [0.0, 0.0, -0.3, 0.6, -0.3, 0.0];
    let mut g = c.benchmark_group("leg_ik");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("scalar_all_branches", |b| {
        b.iter(|| {
            for t in &ts {
                black_box(ik.solve(black_box(t)).unwrap());
            }
        })
    });
    g.bench_function("scalar_nearest", |b| {
        b.iter(|| {
            for t in &ts {
                black_box(ik.solve_nearest(black_box(t), &q_ref).unwrap());
            }
        })
    });
    let mut out = vec![[0.0; 6]; N];
    let mut status = vec![IkStatus::Ok; N];
    g.bench_function("batch_rowmajor", |b| {
        b.iter(|| {
            ik.solve_batch_rowmajor(black_box(&rows), &q_ref, &mut out, &mut status)
                .unwrap()
        })
    });
    let mut outf = vec![0.0; 6 * N];
    let mut st = vec![0u8; N];
    g.bench_function("batch_flat", |b| {
        b.iter(|| {
            ik.solve_batch_flat(black_box(&flat), &q_ref, &mut outf, &mut st)
                .unwrap()
        })
    });
    // the same batch computed in f32 arithmetic (f64 in and out; accuracy in LegIk::solve_batch_flat_f32)
    g.bench_function("batch_flat_f32", |b| {
        b.iter(|| {
            ik.solve_batch_flat_f32(black_box(&flat), &q_ref, &mut outf, &mut st)
                .unwrap()
        })
    });
    #[cfg(feature = "parallel")]
    {
        // 64k rows split over 2 threads
        let big: Vec<f64> = flat.iter().copied().cycle().take(64 * 16 * N).collect();
        let mut outb = vec![0.0; 64 * 6 * N];
        let mut stb = vec![0u8; 64 * N];
        g.throughput(Throughput::Elements(64 * N as u64));
        g.bench_function("batch_flat_2_threads", |b| {
            b.iter(|| {
                ik.solve_batch_flat_par(black_box(&big), &q_ref, &mut outb, &mut stb, 2)
                    .unwrap()
            })
        });
        g.bench_function("batch_flat_f32_2_threads", |b| {
            b.iter(|| {
                ik.solve_batch_flat_f32_par(black_box(&big), &q_ref, &mut outb, &mut stb, 2)
                    .unwrap()
            })
        });
    }
    g.finish();
}

fn arm(c: &mut Criterion) {
    let model = RobotModel::builtin().unwrap();
    let ik = model.arm(Side::Left);
    let ps: Vec<[f64; 3]> = targets(&model, ChainId::LArm, 2)
        .iter()
        .map(|t| [t.translation.x, t.translation.y, t.translation.z])
        .collect();
    let pts: Vec<Point3<f64>> = ps.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
    let mut g = c.benchmark_group("arm_ik");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("scalar_all_branches", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(ik.solve(black_box(p)).unwrap());
            }
        })
    });
    let mut out = vec![[0.0; 3]; N];
    let mut status = vec![IkStatus::Ok; N];
    g.bench_function("batch", |b| {
        b.iter(|| {
            ik.solve_batch(black_box(&ps), &[0.0; 3], &mut out, &mut status)
                .unwrap()
        })
    });
    g.finish();
}

fn head(c: &mut Criterion) {
    let model = RobotModel::builtin().unwrap();
    let ik = model.head();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let ps: Vec<[f64; 3]> = targets(&model, ChainId::Head, 3)
        .iter()
        .map(|t| {
            let v =
                t.translation.vector + t.rotation.matrix().column(0) * rng.random_range(0.2..5.0);
            [v.x, v.y, v.z]
        })
        .collect();
    let pts: Vec<Point3<f64>> = ps.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
    let mut g = c.benchmark_group("head_look_at");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("scalar_all_branches", |b| {
        b.iter(|| {
            for p in &pts {
                black_box(ik.look_at(black_box(p)).unwrap());
            }
        })
    });
    let mut out = vec![[0.0; 2]; N];
    let mut status = vec![IkStatus::Ok; N];
    g.bench_function("batch", |b| {
        b.iter(|| {
            ik.look_at_batch(black_box(&ps), &[0.0; 2], &mut out, &mut status)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, leg, arm, head);
criterion_main!(benches);
