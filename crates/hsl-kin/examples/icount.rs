//! Instruction-count harness for `valgrind --tool=callgrind`: `icount <leg|leglat|legrow|legflat|legflat32|fk|fkrow> <n>` runs n operations
//! on seeded inputs; the per-operation count is the difference of two runs divided by the difference of n.
//! `icount <mode> <n> min` instead times 200 rounds of n operations and prints the fastest round per operation
//! (the minimum filters out the time slices lost to other processes on a loaded machine).

use hsl_kin::{ChainId, NUM_JOINTS, RobotModel, Side, to_rowmajor};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("leg");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let model = RobotModel::builtin().unwrap();
    let chain = model.chain(ChainId::RLeg);
    // a cheap deterministic generator (no rand dependency in examples)
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let qs: Vec<Vec<f64>> = (0..1024)
        .map(|_| {
            chain
                .joints()
                .iter()
                .map(|j| j.lower + (j.upper - j.lower) * next())
                .collect()
        })
        .collect();
    let ts: Vec<_> = qs
        .iter()
        .map(|q| chain.chest_from_tip(q).unwrap())
        .collect();
    let flat: Vec<f64> = ts.iter().flat_map(to_rowmajor).collect();
    let q_ref = [0.0, 0.0, -0.3, 0.6, -0.3, 0.0];
    let timed = args.get(3).is_some_and(|s| s == "min");
    let rounds = if timed { 200 } else { 1 };
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = std::time::Instant::now();
        run(mode, n, &model, &ts, &flat, &q_ref);
        best = best.min(t0.elapsed().as_secs_f64() / n as f64);
    }
    if timed {
        println!(
            "{mode}: fastest of {rounds} rounds: {:.1} ns/op",
            best * 1e9
        );
    }
}

fn run(
    mode: &str,
    n: usize,
    model: &RobotModel,
    ts: &[nalgebra::IsometryMatrix3<f64>],
    flat: &[f64],
    q_ref: &[f64; 6],
) {
    let ik = model.leg(Side::Right);
    match mode {
        "leg" => {
            for k in 0..n {
                black_box(ik.solve(black_box(&ts[k & 1023])).unwrap());
            }
        }
        "leglat" => {
            // each target depends on the previous result: the latency of one solve
            let mut dep = 0.0;
            for k in 0..n {
                let mut t = ts[k & 1023];
                t.translation.vector.x += dep;
                let s = ik.solve(&t).unwrap();
                dep = s.branches()[0].q[0] * 1e-300 * 1e-300;
            }
            black_box(dep);
        }
        "legrow" => {
            let rows: Vec<[f64; 16]> = ts.iter().map(to_rowmajor).collect();
            for k in 0..n {
                black_box(ik.solve_rowmajor(black_box(&rows[k & 1023])).unwrap());
            }
        }
        "legflat" => {
            let mut out = vec![0.0; 6 * 1024];
            let mut st = vec![0u8; 1024];
            for _ in 0..n / 1024 {
                ik.solve_batch_flat(black_box(flat), q_ref, &mut out, &mut st)
                    .unwrap();
                black_box(&out);
            }
        }
        "legflat32" => {
            let mut out = vec![0.0; 6 * 1024];
            let mut st = vec![0u8; 1024];
            for _ in 0..n / 1024 {
                ik.solve_batch_flat_f32(black_box(flat), q_ref, &mut out, &mut st)
                    .unwrap();
                black_box(&out);
            }
        }
        #[cfg(feature = "parallel")]
        "legbig1" | "legbig2" => {
            // n rows at once (out of cache, as a numpy batch is), over 1 or 2 threads: prints its own median of
            // 15 calls, each with freshly allocated outputs (as the Python binding does)
            let big: Vec<f64> = flat.iter().copied().cycle().take(16 * n).collect();
            let threads = if mode == "legbig2" { 2 } else { 1 };
            let mut times: Vec<f64> = (0..15)
                .map(|_| {
                    let t0 = std::time::Instant::now();
                    let mut out = vec![0.0; 6 * n];
                    let mut st = vec![0u8; n];
                    ik.solve_batch_flat_par(black_box(&big), q_ref, &mut out, &mut st, threads)
                        .unwrap();
                    black_box(&out);
                    t0.elapsed().as_secs_f64()
                })
                .collect();
            times.sort_by(f64::total_cmp);
            println!(
                "{mode}: {n} rows, {threads} thread(s): median {:.1} ns/row = {:.1} M/s",
                times[7] / n as f64 * 1e9,
                n as f64 / times[7] / 1e6
            );
        }
        "fkrow" => {
            let lim = model.joint_limits();
            let q: [f64; NUM_JOINTS] = std::array::from_fn(|i| 0.5 * (lim[i].0 + lim[i].1));
            let mut flat = vec![0.0; 16 * model.frame_count()];
            for _ in 0..n {
                model
                    .forward_all_rowmajor(black_box(&q), &mut flat)
                    .unwrap();
                black_box(&flat);
            }
        }
        "fkvar" => {
            // 64 joint vectors cycled, as in benches/fk.rs
            let lim = model.joint_limits();
            let qs: Vec<[f64; NUM_JOINTS]> = (0..64)
                .map(|k| {
                    std::array::from_fn(|i| {
                        let u = ((k * 37 + i * 11) % 64) as f64 / 63.0;
                        lim[i].0 + (lim[i].1 - lim[i].0) * u
                    })
                })
                .collect();
            let mut frames = vec![nalgebra::IsometryMatrix3::identity(); model.frame_count()];
            for k in 0..n {
                model
                    .forward_all(black_box(&qs[k & 63]), &mut frames)
                    .unwrap();
                black_box(&frames);
            }
        }
        _ => {
            let lim = model.joint_limits();
            let q: [f64; NUM_JOINTS] = std::array::from_fn(|i| 0.5 * (lim[i].0 + lim[i].1));
            let mut frames = vec![nalgebra::IsometryMatrix3::identity(); model.frame_count()];
            for _ in 0..n {
                model.forward_all(black_box(&q), &mut frames).unwrap();
                black_box(&frames);
            }
        }
    }
}
