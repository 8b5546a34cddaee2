//! The persistent worker threads of `SimBatch::step`: started at the first step on more than one
//! thread, the same threads for every later call, restarted only when the thread count changes,
//! joined when the batch is dropped; changing the thread count between calls changes no bit.
//!
//! One test in its own binary, so that no other test's batch starts workers meanwhile: the
//! threads are counted by name in `/proc/self/task` (Linux).

#![cfg(target_os = "linux")]

use std::collections::BTreeSet;

use hsl_sim::{Model, SimBatch, SimOptions};

/// The thread ids of this process's batch workers (named `hsl-sim-batch-<i>`).
fn workers() -> BTreeSet<u64> {
    let mut out = BTreeSet::new();
    for e in std::fs::read_dir("/proc/self/task").unwrap() {
        let e = e.unwrap();
        let Ok(comm) = std::fs::read_to_string(e.path().join("comm")) else {
            continue; // a thread that just exited
        };
        if comm.starts_with("hsl-sim-batch-") {
            out.insert(e.file_name().to_str().unwrap().parse().unwrap());
        }
    }
    out
}

/// [`workers`] once it has `n` threads: a joined thread may linger in `/proc` for a moment after
/// `join` returned (the kernel reaps it just after it wakes the joiner); 2 s at most.
fn workers_settled(n: usize) -> BTreeSet<u64> {
    let t0 = std::time::Instant::now();
    loop {
        let w = workers();
        if w.len() == n || t0.elapsed().as_secs_f64() > 2.0 {
            return w;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

/// Every env's state bytes.
fn states(b: &SimBatch) -> Vec<Vec<u8>> {
    b.sims().iter().map(|s| s.state().to_bytes()).collect()
}

#[test]
fn workers_persist_across_calls_restart_on_a_new_count_and_stop_on_drop() {
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut reference = SimBatch::new(model.clone(), 5, 3).unwrap();
    reference.set_threads(1).unwrap();
    let mut b = SimBatch::new(model, 5, 3).unwrap();
    b.set_threads(3).unwrap();
    assert!(workers().is_empty(), "no worker before the first step");

    // 5 envs on 3 threads: chunks of 2, 2, 1, so two workers beside the calling thread.
    b.step(1).unwrap();
    reference.step(1).unwrap();
    let first = workers();
    assert_eq!(first.len(), 2, "{first:?}");
    for _ in 0..20 {
        b.step(1).unwrap();
        reference.step(1).unwrap();
    }
    assert_eq!(workers(), first, "the same threads for every call");

    // A new count stops the workers; a single thread needs none.
    b.set_threads(1).unwrap();
    assert!(
        workers_settled(0).is_empty(),
        "a new count stops the old workers"
    );
    b.step(3).unwrap();
    reference.step(3).unwrap();
    assert!(workers().is_empty());

    // 5 envs on 2 threads: chunks of 3 and 2, one new worker.
    b.set_threads(2).unwrap();
    b.step(4).unwrap();
    reference.step(4).unwrap();
    let second = workers_settled(1);
    assert_eq!(second.len(), 1, "{second:?}");
    assert!(second.is_disjoint(&first), "a new worker, not an old one");

    // More threads than envs: one env per thread (4 workers).
    b.set_threads(8).unwrap();
    b.step(2).unwrap();
    reference.step(2).unwrap();
    assert_eq!(workers_settled(4).len(), 4);

    assert!(
        states(&b) == states(&reference),
        "changing the thread count between calls changed a state"
    );
    drop(b);
    assert!(
        workers_settled(0).is_empty(),
        "dropping the batch joins its workers"
    );
}
