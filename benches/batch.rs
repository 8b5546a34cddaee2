//! Env-steps per second of `SimBatch`: N = 1, 2, 8, 32 standing MRL-HSL robots stepped together on every
//! core (and N = 32 on one thread, for the scaling), 1 ms timestep.
//!
//! `cargo bench --bench batch`; criterion reports the time per 10 batch steps, its throughput in env-steps
//! (N × 10 per iteration).
//!
//! `batch_step1`: one step per call, as a controller that sets goals every tick does, where the cost of
//! waking the threads counts most: `SimBatch::step(1)` (its persistent workers) against the same sims
//! stepped by `std::thread::scope` threads started on every call (what `SimBatch` did before its pool).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use hsl_sim::{Model, Sim, SimBatch, SimOptions};

fn bench(c: &mut Criterion) {
    let model = Model::builtin(SimOptions::default()).unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    for (n, threads) in [(1, cores), (2, cores), (8, cores), (32, cores), (32, 1)] {
        let mut batch = SimBatch::new(model.clone(), n, 0).unwrap();
        batch.set_threads(threads).unwrap();
        batch.step(200).unwrap(); // standing on the floor
        group.throughput(Throughput::Elements(10 * n as u64));
        group.bench_function(BenchmarkId::new(format!("{threads}_threads"), n), |b| {
            b.iter(|| batch.step(10).unwrap())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("batch_step1");
    group.sample_size(20);
    for n in [2, 8] {
        let mut batch = SimBatch::new(model.clone(), n, 0).unwrap();
        batch.set_threads(cores).unwrap();
        batch.step(200).unwrap();
        let mut sims: Vec<Sim> = batch.sims().to_vec();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new("pool", n), |b| {
            b.iter(|| batch.step(1).unwrap())
        });
        let chunk = n.div_ceil(cores);
        group.bench_function(BenchmarkId::new("scoped_threads_per_call", n), |b| {
            b.iter(|| {
                std::thread::scope(|s| {
                    let mut chunks = sims.chunks_mut(chunk);
                    let first = chunks.next().unwrap();
                    for c in chunks {
                        s.spawn(move || c.iter_mut().for_each(|x| x.step(1).unwrap()));
                    }
                    first.iter_mut().for_each(|x| x.step(1).unwrap());
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
