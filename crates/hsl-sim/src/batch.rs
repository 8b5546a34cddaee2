//! [`SimBatch`]: many independent simulations of one shared [`Model`] in one process, stepped in
//! parallel, with batched goals and batched reads into flat caller-provided buffers.
//!
//! ```
//! use hsl_sim::{Model, SimBatch, SimOptions};
//! let model = Model::builtin(SimOptions::default())?;
//! let mut batch = SimBatch::new(model.clone(), 4, 7)?; // env i seeded 7 + i
//! let nj = model.num_joints();
//! let mut goals = vec![0.0; 4 * nj];                    // (4, nj) row-major, model order [rad]
//! goals[2 * nj + model.joint_index("r_knee")?] = 0.2;  // env 2 bends its right knee
//! batch.set_goals_rad(&goals)?;
//! batch.step(10)?;                                      // every env 10 × dt, across threads
//! let mut q = vec![0.0; 4 * nj];
//! batch.read_joint_positions(&mut q)?;
//! assert!(q.iter().all(|x| x.is_finite()));
//! # Ok::<(), hsl_sim::SimError>(())
//! ```
//!
//! # Determinism
//! The simulations share nothing mutable: each env's trajectory depends only on the model, its seed
//! and its inputs, never on the number of threads or on the other envs (the threads take fixed
//! contiguous chunks of envs; `tests/batch.rs` checks 1 and 2 threads bit for bit, and each env
//! against a lone [`Sim`] of the same seed).
//!
//! # Buffers and allocation
//! Every batched argument and output is one flat row-major slice of `len() × width` entries (width
//! 20 joints for the MRL-HSL, see each method), in the model's joint order. Reads and goal writes
//! allocate nothing.
//!
//! # Threads
//! [`SimBatch::step`] runs on `threads − 1` persistent worker threads and the calling thread
//! (which takes the first chunk). The workers start at the first step on more than one thread,
//! wait on a channel between calls (a call costs a message and a wake-up per worker, not a thread
//! start), restart only when [`SimBatch::set_threads`] changes their number, and are stopped and
//! joined when the batch is dropped. A panic while stepping an env (a bug: the engine's own panics
//! are [`SimError::EngineFailure`]) stops that env's chunk and is re-raised on the calling thread,
//! after every other chunk has finished, with a message naming the env.
//!
//! # Errors
//! Errors of one simulation are [`SimError::InEnv`], naming the env index. Goal writes are atomic: a
//! bad goal in any env changes no env's goals. A failed step (divergence, engine failure) does not
//! stop the other envs: each completes its `k` steps, the failing one stops at its error, and the
//! error of the lowest failing index is returned.

use std::sync::Arc;

use crate::step_pool::{self, StepPool};
use crate::{Model, Sim, SimError};

/// Values per env of [`SimBatch::read_imu`]: specific force (3) [m/s²], angular velocity (3) [rad/s].
pub const IMU_WIDTH: usize = 6;
/// Values per env of [`SimBatch::read_base_poses`]: position (3) [m], quaternion (x, y, z, w).
pub const POSE_WIDTH: usize = 7;
/// FSR values per foot of [`SimBatch::read_fsr`]: fsr1..fsr4 [N].
pub const FSR_PER_FOOT: usize = 4;

/// N independent simulations ([`Sim`]) of one `Arc<Model>`, stepped across threads.
pub struct SimBatch {
    model: Arc<Model>,
    sims: Vec<Sim>,
    threads: usize,
    /// The worker threads, started at the first step on more than one thread.
    pool: Option<StepPool>,
}

/// The seed of env `index` of a batch made with `seed`: `seed + index` (wrapping).
pub fn env_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_add(index as u64)
}

/// `Ok` if a batch can hold sims of models `a` and `b` side by side: the same joints (names, IDs, order),
/// feet, IMU and ball presence, and time step. Else [`SimError::StateMismatch`] naming the first
/// difference. Masses, inertias, friction, servo parameters and the like may differ.
fn same_layout(a: &Model, b: &Model) -> Result<(), SimError> {
    if std::ptr::eq(a, b) {
        return Ok(());
    }
    let differ = |theirs: String, ours: String| {
        Err(SimError::StateMismatch(format!(
            "its model has {theirs} where env 0's has {ours} (a batch's envs share joints, feet, IMU, ball and time step)"
        )))
    };
    let (ja, jb) = (&a.description.joints, &b.description.joints);
    if ja.len() != jb.len() {
        return differ(format!("{} joints", jb.len()), format!("{}", ja.len()));
    }
    for (k, (x, y)) in ja.iter().zip(jb).enumerate() {
        let (ia, ib) = (a.joint_params[k].id, b.joint_params[k].id);
        if x.name != y.name || ia != ib {
            return differ(
                format!("`{}` (ID {ib}) as joint {k}", y.name),
                format!("`{}` (ID {ia})", x.name),
            );
        }
    }
    let feet = |m: &Model| m.feet.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
    if feet(a) != feet(b) {
        return differ(format!("feet {:?}", feet(b)), format!("{:?}", feet(a)));
    }
    let has = |x: bool| if x { "one" } else { "none" }.to_string();
    if a.imu.is_some() != b.imu.is_some() {
        return differ(
            format!("IMU: {}", has(b.imu.is_some())),
            has(a.imu.is_some()),
        );
    }
    let (ba, bb) = (
        a.options.scene.ball.is_some(),
        b.options.scene.ball.is_some(),
    );
    if ba != bb {
        return differ(format!("ball: {}", has(bb)), has(ba));
    }
    if a.options.dt != b.options.dt {
        return differ(
            format!("time step {} s", b.options.dt),
            format!("{} s", a.options.dt),
        );
    }
    Ok(())
}

/// The machine's available parallelism (1 if unknown).
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// How many steps each env takes.
#[derive(Clone, Copy)]
enum Counts<'a> {
    All(usize),
    Each(&'a [usize]),
}

impl Counts<'_> {
    fn of(&self, env: usize) -> usize {
        match self {
            Counts::All(k) => *k,
            Counts::Each(c) => c[env],
        }
    }
}

/// Steps each sim of a chunk (envs `first..`) its count; the first error, as the error of its env.
/// A panic (outside the engine, whose panics [`Sim::step`] returns as errors) stops the chunk and
/// unwinds with a message naming its env.
fn step_chunk(first: usize, sims: &mut [Sim], counts: Counts<'_>) -> Option<SimError> {
    let mut err = None;
    for (j, s) in sims.iter_mut().enumerate() {
        let k = counts.of(first + j);
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| s.step(k))) {
            Ok(Err(e)) if err.is_none() => err = Some(e.in_env(first + j)),
            Ok(_) => {}
            Err(payload) => step_pool::resume_env_panic(first + j, payload),
        }
    }
    err
}

impl SimBatch {
    /// `n ≥ 1` simulations of `model` at its initial state, env `i` seeded [`env_seed`]`(seed, i)`,
    /// stepped on as many threads as the machine has cores ([`SimBatch::set_threads`]). `n = 0` is
    /// [`SimError::InvalidParameter`].
    pub fn new(model: Arc<Model>, n: usize, seed: u64) -> Result<Self, SimError> {
        if n == 0 {
            return Err(SimError::InvalidParameter {
                name: "batch size",
                value: 0.0,
                reason: "a batch has at least one simulation",
            });
        }
        let sims = (0..n)
            .map(|i| Sim::new(model.clone(), env_seed(seed, i)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SimBatch {
            model,
            sims,
            threads: default_threads(),
            pool: None,
        })
    }

    /// A batch of existing simulations (e.g. restored states, or robots with randomised masses), in
    /// order. Their models may differ in anything but what the batch's rows and step counts rely on:
    /// the joints (names, Dynamixel IDs, order), the feet, whether there is an IMU and a ball, and the
    /// time step ([`SimError::InEnv`] of a [`SimError::StateMismatch`] naming the difference, for the
    /// first env that differs from env 0). An empty vector is [`SimError::InvalidParameter`].
    pub fn from_sims(sims: Vec<Sim>) -> Result<Self, SimError> {
        let Some(first) = sims.first() else {
            return Err(SimError::InvalidParameter {
                name: "batch size",
                value: 0.0,
                reason: "a batch has at least one simulation",
            });
        };
        let model = first.model().clone();
        for (i, s) in sims.iter().enumerate() {
            same_layout(&model, s.model()).map_err(|e| e.in_env(i))?;
        }
        Ok(SimBatch {
            model,
            sims,
            threads: default_threads(),
            pool: None,
        })
    }

    /// Puts `sim` in the place of env `i` and returns the env it replaces: e.g. a new episode's robot
    /// with other masses. `sim` must have env 0's layout (as in [`SimBatch::from_sims`]; env 0 itself
    /// may be replaced by any sim of its layout); on an error nothing changes.
    pub fn replace(&mut self, i: usize, sim: Sim) -> Result<Sim, SimError> {
        let len = self.len();
        if i >= len {
            return Err(SimError::EnvIndex {
                what: "replace index",
                index: i,
                len,
            });
        }
        same_layout(&self.model, sim.model()).map_err(|e| e.in_env(i))?;
        let old = std::mem::replace(&mut self.sims[i], sim);
        if i == 0 {
            self.model = self.sims[0].model().clone();
        }
        Ok(old)
    }

    /// Number of simulations (envs).
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// Always false: a batch has at least one simulation.
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// Env 0's model: the one every env shares when the batch was made by [`SimBatch::new`], and the
    /// layout (joints, feet, time step) of every env's model otherwise.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The number of threads [`SimBatch::step`] uses (at most `len()` run).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Sets the number of threads of [`SimBatch::step`] (≥ 1; 0 is [`SimError::InvalidParameter`]).
    /// The results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), SimError> {
        if threads == 0 {
            return Err(SimError::InvalidParameter {
                name: "threads",
                value: 0.0,
                reason: "at least 1 thread",
            });
        }
        if threads != self.threads {
            // Stops the workers (joined); the next step starts as many as it needs.
            self.pool = None;
        }
        self.threads = threads;
        Ok(())
    }

    /// The simulations, in env order.
    pub fn sims(&self) -> &[Sim] {
        &self.sims
    }

    /// Env `i` ([`SimError::EnvIndex`] beyond the batch).
    pub fn sim(&self, i: usize) -> Result<&Sim, SimError> {
        let len = self.len();
        self.sims.get(i).ok_or(SimError::EnvIndex {
            what: "sim",
            index: i,
            len,
        })
    }

    /// Env `i`, mutable: anything the [`Sim`] API offers on one env (wrenches, servo registers, state).
    pub fn sim_mut(&mut self, i: usize) -> Result<&mut Sim, SimError> {
        let len = self.len();
        self.sims.get_mut(i).ok_or(SimError::EnvIndex {
            what: "sim",
            index: i,
            len,
        })
    }

    /// Resets env `i` to the initial state with `seed` ([`Sim::reset`]); the other envs are untouched.
    pub fn reset(&mut self, i: usize, seed: u64) -> Result<(), SimError> {
        let len = self.len();
        let sim = self.sims.get_mut(i).ok_or(SimError::EnvIndex {
            what: "reset index",
            index: i,
            len,
        })?;
        sim.reset(seed).map_err(|e| e.in_env(i))
    }

    /// Advances every env by `k` steps of `dt`, the envs split into [`SimBatch::threads`] contiguous
    /// chunks, one thread each. On errors every other env still completes its `k` steps; the
    /// error of the lowest failing env is returned ([`SimError::InEnv`]).
    pub fn step(&mut self, k: usize) -> Result<(), SimError> {
        self.step_counts(Counts::All(k))
    }

    /// Advances env `i` by `counts[i]` steps (0: untouched), in parallel like [`SimBatch::step`]: e.g.
    /// the envs just reset settle while the others take a control step. A slice of another length
    /// than [`SimBatch::len`] is [`SimError::WrongLength`] (nothing stepped).
    pub fn step_each(&mut self, counts: &[usize]) -> Result<(), SimError> {
        self.check_len("step counts", counts.len(), 1)?;
        self.step_counts(Counts::Each(counts))
    }

    fn step_counts(&mut self, counts: Counts<'_>) -> Result<(), SimError> {
        let n = self.sims.len();
        let threads = self.threads.clamp(1, n.max(1));
        let chunk = n.div_ceil(threads);
        // Chunks after the first, one per worker (e.g. 3 envs on 4 threads: 3 chunks of 1).
        let workers = n.div_ceil(chunk) - 1;
        let err = if workers == 0 {
            step_chunk(0, &mut self.sims, counts)
        } else {
            if self.pool.as_ref().is_none_or(|p| p.workers() < workers) {
                // Stop the old workers before starting more.
                self.pool = None;
                self.pool = Some(StepPool::new(workers)?);
            }
            let pool = self.pool.as_ref().expect("started above");
            let step = move |first: usize, sims: &mut [Sim]| step_chunk(first, sims, counts);
            let mut err = None;
            for out in pool.run(&mut self.sims, chunk, &step) {
                match out {
                    Ok(e) => err = err.or(e),
                    // The lowest chunk's panic (its message names the env), after every chunk ended.
                    Err(payload) => std::panic::resume_unwind(payload),
                }
            }
            err
        };
        err.map_or(Ok(()), Err)
    }

    /// [`SimError::WrongLength`] unless `found == len() × width`.
    fn check_len(&self, what: &'static str, found: usize, width: usize) -> Result<(), SimError> {
        let expected = self.sims.len() * width;
        if found == expected {
            Ok(())
        } else {
            Err(SimError::WrongLength {
                what,
                expected,
                found,
            })
        }
    }

    /// Sets every env's servo goals [rad] from `q`, (len, num_joints) row-major, model order (the
    /// entries of passive joints are ignored, as in [`Sim::set_goals_rad`]). Atomic: a wrong length
    /// ([`SimError::WrongLength`]) or one goal a servo refuses (NaN, beyond its tick range; an
    /// [`SimError::InEnv`] naming the env) changes no goal of any env.
    pub fn set_goals_rad(&mut self, q: &[f64]) -> Result<(), SimError> {
        let nj = self.model.num_joints();
        self.check_len("goal positions [rad]", q.len(), nj)?;
        for (e, (sim, row)) in self.sims.iter().zip(q.chunks_exact(nj)).enumerate() {
            for (j, &qj) in row.iter().enumerate() {
                if let Some(s) = sim.servo(j) {
                    s.goal_ticks_for_rad(qj)
                        .map_err(|x| SimError::from(x).in_env(e))?;
                }
            }
        }
        for (e, (sim, row)) in self.sims.iter_mut().zip(q.chunks_exact(nj)).enumerate() {
            for (j, &qj) in row.iter().enumerate() {
                if let Some(s) = sim.servo_mut(j) {
                    s.set_goal_rad(qj)
                        .map_err(|x| SimError::from(x).in_env(e))?;
                }
            }
        }
        Ok(())
    }

    /// Sets every env's goal-position registers [ticks, 0..=4095] from `ticks`, (len, num_joints)
    /// row-major, model order. Atomic like [`SimBatch::set_goals_rad`].
    pub fn set_goals_ticks(&mut self, ticks: &[i64]) -> Result<(), SimError> {
        let nj = self.model.num_joints();
        self.check_len("goal positions [ticks]", ticks.len(), nj)?;
        for (e, (sim, row)) in self.sims.iter().zip(ticks.chunks_exact(nj)).enumerate() {
            for (j, &t) in row.iter().enumerate() {
                if let Some(s) = sim.servo(j) {
                    s.check_goal_ticks(t)
                        .map_err(|x| SimError::from(x).in_env(e))?;
                }
            }
        }
        for (e, (sim, row)) in self.sims.iter_mut().zip(ticks.chunks_exact(nj)).enumerate() {
            for (j, &t) in row.iter().enumerate() {
                if let Some(s) = sim.servo_mut(j) {
                    s.registers_mut()
                        .set_goal_position(t)
                        .map_err(|x| SimError::from(x).in_env(e))?;
                }
            }
        }
        Ok(())
    }

    /// Fills `out`, `len() × width` entries, one row per env by `row(sim, row)`.
    fn fill<T>(
        &self,
        what: &'static str,
        out: &mut [T],
        width: usize,
        row: impl Fn(&Sim, &mut [T]),
    ) -> Result<(), SimError> {
        self.check_len(what, out.len(), width)?;
        if width > 0 {
            for (sim, r) in self.sims.iter().zip(out.chunks_exact_mut(width)) {
                row(sim, r);
            }
        }
        Ok(())
    }

    /// Joint angles q [rad] into `out`, (len, num_joints) row-major, model order.
    pub fn read_joint_positions(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("joint positions", out, self.model.num_joints(), |s, r| {
            for (j, x) in r.iter_mut().enumerate() {
                *x = s.joint_state(j).position;
            }
        })
    }

    /// Joint velocities [rad/s] into `out`, (len, num_joints).
    pub fn read_joint_velocities(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("joint velocities", out, self.model.num_joints(), |s, r| {
            for (j, x) in r.iter_mut().enumerate() {
                *x = s.joint_state(j).velocity;
            }
        })
    }

    /// The joint torques the servos applied over the last step [N m] ([`crate::JointState::effort`])
    /// into `out`, (len, num_joints).
    pub fn read_joint_efforts(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("joint efforts", out, self.model.num_joints(), |s, r| {
            for (j, x) in r.iter_mut().enumerate() {
                *x = s.joint_state(j).effort;
            }
        })
    }

    /// Encoder readings [ticks] ([`Sim::encoder_tick`]) into `out`, (len, num_joints).
    pub fn read_encoder_ticks(&self, out: &mut [u16]) -> Result<(), SimError> {
        self.fill("encoder ticks", out, self.model.num_joints(), |s, r| {
            for (j, x) in r.iter_mut().enumerate() {
                *x = s.encoder_tick(j);
            }
        })
    }

    /// What each joint's encoder reads [rad] (the present position register as an angle, quantised to
    /// ticks; the true angle for a joint without servo) into `out`, (len, num_joints).
    pub fn read_encoder_rad(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("encoder angles", out, self.model.num_joints(), |s, r| {
            for (j, x) in r.iter_mut().enumerate() {
                *x = s
                    .servo(j)
                    .map_or(s.joint_state(j).position, |v| v.present_position_rad());
            }
        })
    }

    /// The CM730's raw counts of the last step (10 bit, 512 = 0, board channel order; [`Sim::imu`])
    /// into `out`, (len, [`IMU_WIDTH`]): accelerometer then gyro. 0 for a model without an IMU.
    pub fn read_imu_raw(&self, out: &mut [i32]) -> Result<(), SimError> {
        self.fill("imu counts", out, IMU_WIDTH, |s, r| match s.imu() {
            Some(m) => {
                for (x, c) in r.iter_mut().zip(m.accel_raw.iter().chain(&m.gyro_raw)) {
                    *x = i32::from(*c);
                }
            }
            None => r.fill(0),
        })
    }

    /// The CM730 readings of the last step (with the configured noise and bias, [`Sim::imu`]) into
    /// `out`, (len, [`IMU_WIDTH`]): specific force [m/s²] then angular velocity [rad/s], imu frame.
    /// NaN for a model without an IMU.
    pub fn read_imu(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("imu", out, IMU_WIDTH, |s, r| match s.imu() {
            Some(m) => {
                r[..3].copy_from_slice(&m.accel);
                r[3..].copy_from_slice(&m.gyro);
            }
            None => r.fill(f64::NAN),
        })
    }

    /// The FSR forces of the last step [N] ([`Sim::fsr`]) into `out`, (len, feet × [`FSR_PER_FOOT`]):
    /// per foot (`model.feet` order) fsr1..fsr4.
    pub fn read_fsr(&self, out: &mut [f64]) -> Result<(), SimError> {
        let w = self.model.feet.len() * FSR_PER_FOOT;
        self.fill("fsr", out, w, |s, r| {
            for (f, chunk) in s.fsr().iter().zip(r.chunks_exact_mut(FSR_PER_FOOT)) {
                chunk.copy_from_slice(&f.forces);
            }
        })
    }

    /// `world_from_base` of every env into `out`, (len, [`POSE_WIDTH`]): x, y, z [m], quaternion
    /// x, y, z, w.
    pub fn read_base_poses(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("base poses", out, POSE_WIDTH, |s, r| {
            let p = s.base_pose();
            let (t, q) = (p.translation, p.rotation);
            r.copy_from_slice(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
        })
    }

    /// Simulated time of every env since its last reset [s] into `out`, (len,).
    pub fn read_times(&self, out: &mut [f64]) -> Result<(), SimError> {
        self.fill("times", out, 1, |s, r| r[0] = s.time())
    }
}
