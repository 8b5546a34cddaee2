//! The persistent worker threads of [`crate::SimBatch::step`]: started once (when a batch first
//! steps on more than one thread, again only when its thread count changes), parked on a channel
//! between calls, stopped and joined when the batch is dropped.
//!
//! A call hands each worker one contiguous chunk of envs by pointer and blocks until every worker
//! has reported back, so the chunks are borrowed exactly as long as the call's `&mut` borrow of
//! the sims: the scoped-thread guarantee, kept by waiting for every outcome (even when the
//! caller's own chunk panics) before returning or unwinding.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use crate::{Sim, SimError};

/// What one chunk's envs are stepped by: `(first env index, its sims)` to the first error of the
/// chunk, as the error of its env.
pub(crate) type StepFn<'a> = &'a (dyn Fn(usize, &mut [Sim]) -> Option<SimError> + Sync);

/// A chunk of envs `first..first + len` for a worker.
struct Job {
    first: usize,
    sims: *mut Sim,
    len: usize,
    /// `StepFn` with its lifetime erased: valid until the caller has received this job's outcome.
    step: *const (dyn Fn(usize, &mut [Sim]) -> Option<SimError> + Sync),
}

// SAFETY: a job is the exclusive borrow of a chunk of sims (`Sim: Send`) and a shared borrow of a
// `Sync` closure, both held by the caller of `StepPool::run` until the worker has answered.
unsafe impl Send for Job {}

/// A panic payload, or the chunk's first error.
type Outcome = Result<Option<SimError>, Box<dyn Any + Send>>;

struct Worker {
    jobs: Option<Sender<Job>>,
    /// In a mutex only to make the pool `Sync` (a `SimBatch` is shared by reference, e.g. by
    /// Python): `run` takes `&mut` sims, so one call at a time receives.
    outcomes: Mutex<Receiver<Outcome>>,
    handle: Option<JoinHandle<()>>,
}

/// `workers` threads that step chunks of envs; the calling thread steps the first chunk.
pub(crate) struct StepPool {
    workers: Vec<Worker>,
}

impl StepPool {
    /// Starts `workers` threads (named `hsl-sim-batch-<i>`). A thread the OS refuses to start is
    /// [`SimError::InvalidParameter`] naming the worker (the others are stopped again).
    pub(crate) fn new(workers: usize) -> Result<Self, SimError> {
        let mut pool = StepPool {
            workers: Vec::with_capacity(workers),
        };
        for i in 0..workers {
            let (jobs, job_rx) = channel::<Job>();
            let (outcome_tx, outcomes) = channel::<Outcome>();
            let handle = std::thread::Builder::new()
                .name(format!("hsl-sim-batch-{}", i + 1))
                .spawn(move || {
                    // Until the pool drops its sender.
                    while let Ok(job) = job_rx.recv() {
                        let out = catch_unwind(AssertUnwindSafe(|| {
                            // SAFETY: see `Job`: the caller blocks on this outcome.
                            let sims = unsafe { std::slice::from_raw_parts_mut(job.sims, job.len) };
                            let step = unsafe { &*job.step };
                            step(job.first, sims)
                        }));
                        if outcome_tx.send(out).is_err() {
                            break;
                        }
                    }
                })
                .map_err(|_| SimError::InvalidParameter {
                    name: "threads",
                    value: (i + 2) as f64,
                    reason: "the OS refused to start a worker thread of the batch",
                })?;
            pool.workers.push(Worker {
                jobs: Some(jobs),
                outcomes: Mutex::new(outcomes),
                handle: Some(handle),
            });
        }
        Ok(pool)
    }

    /// The number of worker threads (the calling thread not counted).
    pub(crate) fn workers(&self) -> usize {
        self.workers.len()
    }

    /// Splits `sims` into contiguous chunks of `chunk` envs: chunk `c ≥ 1` goes to worker `c − 1`,
    /// chunk 0 is stepped on the calling thread, all by `step`. Returns each chunk's outcome in
    /// chunk order once every chunk is done. At most `workers() + 1` chunks.
    pub(crate) fn run(&self, sims: &mut [Sim], chunk: usize, step: StepFn<'_>) -> Vec<Outcome> {
        let chunk = chunk.max(1);
        let mut chunks = sims.chunks_mut(chunk);
        let head = chunks.next().unwrap_or_default();
        // SAFETY (lifetime erasure): `step` outlives every job, since this function receives
        // every dispatched job's outcome before it returns or unwinds.
        let step_ptr: *const (dyn Fn(usize, &mut [Sim]) -> Option<SimError> + Sync + '_) = step;
        let step_ptr: *const (dyn Fn(usize, &mut [Sim]) -> Option<SimError> + Sync) =
            unsafe { std::mem::transmute(step_ptr) };
        let mut sent = Vec::with_capacity(self.workers.len());
        for (c, sims) in chunks.enumerate() {
            let w = &self.workers[c];
            let job = Job {
                first: (c + 1) * chunk,
                sims: sims.as_mut_ptr(),
                len: sims.len(),
                step: step_ptr,
            };
            let ok = w.jobs.as_ref().is_some_and(|tx| tx.send(job).is_ok());
            sent.push(ok);
        }
        let head_out = catch_unwind(AssertUnwindSafe(|| step(0, head)));
        let mut out = Vec::with_capacity(sent.len() + 1);
        out.push(head_out);
        for (w, ok) in self.workers.iter().zip(sent) {
            out.push(if ok {
                // A worker that died can no longer touch its chunk: its sender is gone.
                let rx = w.outcomes.lock().unwrap_or_else(|p| p.into_inner());
                rx.recv().unwrap_or_else(|_| {
                    Err(Box::new("a worker thread of the batch exited") as Box<dyn Any + Send>)
                })
            } else {
                Err(Box::new("a worker thread of the batch is not running") as Box<dyn Any + Send>)
            });
        }
        out
    }
}

impl Drop for StepPool {
    /// Closes every worker's job channel (its loop ends) and joins the threads.
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.jobs = None;
        }
        for w in &mut self.workers {
            if let Some(h) = w.handle.take() {
                // A worker never panics outside `catch_unwind`; nothing to report from drop.
                let _ = h.join();
            }
        }
    }
}

/// The message of a panic payload (`&str` or `String`), else a placeholder (for [`crate::Sim::step`]'s
/// engine failures and a batch's env panics).
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Continues unwinding with a `String` payload that names the env (`index`) whose step panicked.
pub(crate) fn resume_env_panic(index: usize, payload: Box<dyn Any + Send>) -> ! {
    let msg = panic_message(payload.as_ref());
    resume_unwind(Box::new(format!(
        "env {index} of the batch panicked: {msg}"
    )))
}
