//! The per-step multibody dynamics of the vendored rapier (forward kinematics and body
//! jacobians, the mass matrices and their tree factorizations, the generalized forces, the
//! free-motion solve with its energy guard, constraint-row solves) allocate nothing once sized;
//! a whole `Sim::step` and rapier's pipeline step stay under a measured bound.
//! Counted by a global allocator per thread, so that other tests running in parallel do not
//! count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hsl_sim::rapier3d_f64::na::DVector;
use hsl_sim::world::World;
use hsl_sim::{Model, SimOptions};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: forwards to the system allocator; the counter is a const-initialized thread-local
// without destructor, which allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn multibody_step_dynamics_allocate_nothing() {
    for fixed_base in [false, true] {
        let model = Model::builtin(SimOptions {
            fixed_base,
            ..SimOptions::default()
        })
        .unwrap();
        let dt = model.options.dt;
        let mut world = World::new(&model);
        // The bodies' mass properties take effect at the first step (rapier): apply them now.
        for &b in &world.bodies {
            let w = &mut world.physics;
            w.bodies[b].recompute_mass_properties_from_colliders(&w.colliders);
        }
        let w = &mut world.physics;
        let (mb, _) = w.multibody_joints.get_mut(world.joints[0]).unwrap();
        let n = mb.ndofs();
        let mut rhs = DVector::zeros(n);
        let mut run = |steps: usize, rhs: &mut DVector<f64>| {
            for s in 0..steps {
                let (mb, _) = w.multibody_joints.get_mut(world.joints[0]).unwrap();
                // Joint speeds of 3 rad/s: the energy guard of the semi-implicit solve runs too.
                for k in 0..n {
                    mb.generalized_velocity_mut()[k] = if k % 2 == 0 { 3.0 } else { -3.0 };
                }
                mb.forward_kinematics(&w.bodies, false);
                mb.update_dynamics(dt, &mut w.bodies);
                rhs.fill(0.0);
                rhs[s % n] = 1.0;
                assert!(mb.inv_augmented_mass().solve_mut(rhs));
                let a = mb.generalized_acceleration()[0];
                mb.apply_displacements(&nudge(n, a * 1e-9));
            }
        };
        run(3, &mut rhs);
        let before = allocations();
        run(100, &mut rhs);
        let during = allocations() - before;
        assert_eq!(during, 0, "fixed base {fixed_base}: {during} allocations");
    }
}

/// A small displacement of the first DoF, without allocating (a fixed-size buffer).
fn nudge(n: usize, d: f64) -> [f64; 64] {
    assert!(n <= 64);
    let mut v = [0.0; 64];
    v[0] = d;
    v
}

/// The allocations of a whole `Sim::step` of the standing robot (rapier's pipeline, the servos,
/// the sensors), per step, averaged over 200 steps after 50 of warm-up.
fn sim_step_allocations(options: SimOptions) -> f64 {
    let model = Model::builtin(options).unwrap();
    let mut sim = hsl_sim::Sim::new(model, 0).unwrap();
    sim.step(50).unwrap();
    let before = allocations();
    for _ in 0..200 {
        sim.step(1).unwrap();
    }
    (allocations() - before) as f64 / 200.0
}

/// The allocations of rapier's `PhysicsPipeline::step` alone on the same robot (no servos: it
/// falls limp, with contacts), per step, averaged like [`sim_step_allocations`].
fn pipeline_step_allocations() -> f64 {
    let model = Model::builtin(SimOptions::default()).unwrap();
    let mut world = World::new(&model);
    let mut step = || world.step_pipeline();
    for _ in 0..50 {
        step();
    }
    let before = allocations();
    for _ in 0..200 {
        step();
    }
    (allocations() - before) as f64 / 200.0
}

/// Not zero yet (measured: 14.0 per `Sim::step`, 6.05 of them in rapier's pipeline, the rest in
/// hsl's step, among them the feet's contact lists and FSR inputs, rebuilt every step): a bound
/// that fails when a change adds an allocation to the step, e.g. the two vectors per step (joint
/// states, body velocities) that `Sim::step` had before (16.0 per step then).
#[test]
fn sim_step_allocations_stay_bounded() {
    let a = sim_step_allocations(SimOptions::default());
    let p = pipeline_step_allocations();
    eprintln!("allocations per Sim::step: {a}, per rapier pipeline step: {p}");
    assert!(a < 15.0, "{a} allocations per Sim::step (14.0 measured)");
    assert!(
        p < 7.0,
        "{p} allocations per rapier pipeline step (6.05 measured)"
    );
}
