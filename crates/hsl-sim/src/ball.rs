//! The ball ([`crate::field::BallOptions`]): its rapier body, its state ([`BallState`], [`crate::Sim::ball_state`])
//! and its rolling resistance on the ground.
//!
//! # Rolling resistance
//! A ball rolling on turf loses speed at a nearly constant rate (the pile and the infill deform in front of it).
//! Each physics substep of length `h` in which the ball touches the ground, a force at its centre against its
//! horizontal velocity `v` and a torque against its horizontal angular velocity `ω` act together:
//! `F = −m·Δv/h·v̂`, `τ = −I·Δω/h·ω̂` with `Δv = min(a·h, |v|)` and `Δω = min(a·h/r, |ω|)`, `a` the rolling
//! deceleration [`crate::field::BallOptions::rolling_deceleration`]. For a ball rolling without slipping
//! (`ω = ẑ × v / r`) the pair takes speed and spin off in step, so the contact's friction has nothing to do and the
//! ball decelerates at exactly `a`; the `min` stops it within one substep instead of reversing it (no creep, no
//! rocking at rest). Spin about the vertical axis is left to the contact's friction.

use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::field::BallOptions;

/// The ball's state: position of its centre [m], velocity [m/s] and angular velocity [rad/s], world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BallState {
    /// Centre position [m].
    pub position: Vector,
    /// Velocity of the centre [m/s].
    pub velocity: Vector,
    /// Angular velocity [rad/s].
    pub angular_velocity: Vector,
}

/// The ball's rapier handles.
#[derive(Clone, Copy, Debug)]
pub struct BallHandles {
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
}

/// Inserts the ball resting on the ground (centre at z = r) into `physics`. It is in the floor's collision group
/// (bit 32, which every robot body and the ground meet), so it meets the robot, the ground and the goals.
pub(crate) fn insert(physics: &mut PhysicsWorld, b: &BallOptions) -> BallHandles {
    let rb = RigidBodyBuilder::dynamic()
        .translation(Vector::new(b.position[0], b.position[1], b.radius))
        .additional_mass_properties(MassProperties::new(
            Vector::ZERO,
            b.mass,
            Vector::splat(b.inertia()),
        ))
        .can_sleep(false)
        .build();
    let body = physics.bodies.insert(rb);
    let col = ColliderBuilder::ball(b.radius)
        .density(0.0)
        .friction(b.friction)
        .restitution(0.0)
        .collision_groups(crate::world::environment_groups())
        .build();
    let collider = physics
        .colliders
        .insert_with_parent(col, body, &mut physics.bodies);
    physics.bodies[body].recompute_mass_properties_from_colliders(&physics.colliders);
    BallHandles { body, collider }
}

/// Whether the ball touched the ground in the last physics step.
pub(crate) fn on_ground(
    physics: &PhysicsWorld,
    ball: &BallHandles,
    ground: ColliderHandle,
) -> bool {
    physics
        .narrow_phase
        .contact_pair(ball.collider, ground)
        .is_some_and(|p| p.has_any_active_contact())
}

/// Sets the ball's rolling resistance for the next substep of length `h` [s] (see the module docs); clears the
/// ball's user forces first.
pub(crate) fn apply_rolling_resistance(
    physics: &mut PhysicsWorld,
    ball: &BallHandles,
    ground: ColliderHandle,
    opts: &BallOptions,
    h: f64,
) {
    let touching = on_ground(physics, ball, ground);
    let rb = &mut physics.bodies[ball.body];
    rb.reset_forces(false);
    rb.reset_torques(false);
    if !touching || opts.rolling_deceleration == 0.0 {
        return;
    }
    let a = opts.rolling_deceleration;
    let v = rb.linvel();
    let vh = Vector::new(v.x, v.y, 0.0);
    let speed = vh.length();
    if speed > 0.0 {
        let dv = (a * h).min(speed);
        rb.add_force(-vh / speed * (opts.mass * dv / h), false);
    }
    let w = rb.angvel();
    let wh = Vector::new(w.x, w.y, 0.0);
    let spin = wh.length();
    if spin > 0.0 {
        let dw = (a * h / opts.radius).min(spin);
        rb.add_torque(-wh / spin * (opts.inertia() * dw / h), false);
    }
}
