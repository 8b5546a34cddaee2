//! Building the rapier world (bodies, colliders, one multibody) from a [`crate::Model`].

use rapier3d_f64::prelude::*;

use crate::description::{JointKind, Shape};
use crate::model::Model;

/// The rapier state of one simulation: every set the physics pipeline mutates.
pub struct World {
    /// rapier's container of every set and the pipeline.
    pub physics: PhysicsWorld,
    /// Rigid body of each model body (same index).
    pub bodies: Vec<RigidBodyHandle>,
    /// Colliders of each body.
    pub colliders: Vec<Vec<ColliderHandle>>,
    /// The ground's collider (the floor, or the field's turf: [`crate::field::Ground`]).
    pub floor: ColliderHandle,
    /// The goals' colliders (posts, crossbars, nets), empty without goals.
    pub goals: Vec<ColliderHandle>,
    /// The ball, if the scene has one.
    pub ball: Option<crate::ball::BallHandles>,
    /// The multibody joint handle of each model joint.
    pub joints: Vec<MultibodyJointHandle>,
    /// Generalised-coordinate index (into the multibody's velocity vector) of each model joint.
    pub dof: Vec<usize>,
    /// Multibody link id of each model joint's child body.
    pub link_ids: Vec<usize>,
    /// Pose of each model body's frame in its rigid body's frame: the identity, except for a
    /// free root with joints, whose rigid body sits at its centre of mass (see
    /// [`World::body_pose`]).
    pub rb_from_body: Vec<Pose>,
}

/// The collision groups of the environment (the floor or turf, the goals, the ball): bit 31, meeting every
/// body.
pub(crate) fn environment_groups() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_32, Group::ALL, InteractionTestMode::And)
}

/// Builds the collision groups: body `i` is in group bit `i`, and filters out the bits of its
/// excluded partners. The floor is bit 31 and meets every body. [`Model`] refuses self-collision
/// with more than [`crate::model::MAX_SELF_COLLISION_BODIES`] bodies, so every body has its bit.
fn groups(model: &Model, i: usize) -> InteractionGroups {
    if !model.options.self_collision {
        // Robot bodies never meet each other; only the floor.
        return InteractionGroups::new(Group::GROUP_1, Group::GROUP_32, InteractionTestMode::And);
    }
    let member = Group::from_bits_truncate(1 << i);
    let mut filter = Group::ALL;
    // Adjacent bodies (joined by a joint) never touch either: filtering them here keeps them
    // out of the narrow phase altogether.
    let adjacent = model.description.joints.iter().map(|j| (j.parent, j.child));
    for (a, b) in model.exclude_body_pairs.iter().copied().chain(adjacent) {
        if a == i {
            filter &= !Group::from_bits_truncate(1 << b);
        }
        if b == i {
            filter &= !Group::from_bits_truncate(1 << a);
        }
    }
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// The rapier shape of a collision shape; `None` for a mesh whose convex hull is degenerate
/// (flat, a line or a point).
pub(crate) fn collision_shape(s: &Shape) -> Option<SharedShape> {
    Some(match s {
        Shape::Cuboid(h) => SharedShape::cuboid(h[0], h[1], h[2]),
        Shape::Sphere(r) => SharedShape::ball(*r),
        Shape::Cylinder(hh, r) => {
            // parry cylinders run along y; URDF cylinders along z.
            SharedShape::cylinder(*hh, *r)
        }
        Shape::Capsule(hh, r) => SharedShape::capsule_z(*hh, *r),
        Shape::Mesh(m) => {
            let pts: Vec<Vector> = m
                .vertices
                .iter()
                .map(|v| Vector::new(v[0], v[1], v[2]))
                .collect();
            let hull = SharedShape::convex_hull(&pts)?;
            // parry returns flat hulls too: a hull without volume cannot collide as a solid.
            let (lo, hi) = m.bounding_box();
            let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
            let volume = hull.mass_properties(1.0).mass();
            if !(volume.is_finite() && volume > 1e-9 * diag.powi(3)) {
                return None;
            }
            return Some(hull);
        }
    })
}

/// `body_from_shape` as rapier needs it (its cylinders run along y).
pub(crate) fn shape_pose(s: &Shape, pose: Pose) -> Pose {
    match s {
        // Rotate parry's y-axis cylinder onto the URDF z axis.
        Shape::Cylinder(..) => {
            pose * Pose::from_rotation(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2))
        }
        _ => pose,
    }
}

/// Inertia-like scale of the joint-limit spring [kg m² or kg]: the spring's `k·h²` (its term in
/// the mass matrix over a substep `h`) is this, which dwarfs the inertia any joint of a
/// humanoid sees, so the limit stops a joint within a small fraction of one substep's motion.
const LIMIT_SPRING_INERTIA: f64 = 10.0;

/// The joint-limit spring for one substep of length `h` [s]: `Some((stiffness [N m/rad or N/m],
/// rest [rad or m]))` when the joint is at or beyond a limit, or would reach it within the
/// substep at its velocity `v` and free acceleration `a` (the multibody's last generalised
/// acceleration); `None` otherwise.
///
/// rapier's multibody limit constraint is enabled only while a joint is already past its limit
/// at the start of a step, so every arrival overshot by up to a step's motion, and a servo
/// pushing a joint into its limit alternated one step past it and one step back (1 mrad,
/// |q̇| 0.2–0.4 rad/s). Here the limit is rapier's implicit per-DoF joint spring (`k·h²` on the
/// mass-matrix diagonal, so stable at any stiffness), switched on one substep ahead: the joint
/// lands on the limit instead of crossing it, rests on it at `τ/k` past it (8 µrad for a
/// stalled MX-106 at h = 1 ms) with zero velocity, and is let go on the first substep its
/// motion no longer heads past the limit (it is held for at most one substep). The spring is
/// two-sided while it is on: a joint predicted to reach the limit is pulled onto it, by at most
/// the distance it would have covered in that substep.
pub fn limit_spring(q: f64, v: f64, a: f64, lo: f64, hi: f64, h: f64) -> Option<(f64, f64)> {
    let reach = q + h * (v + h * a);
    let k = LIMIT_SPRING_INERTIA / (h * h);
    if q >= hi || reach > hi {
        Some((k, hi))
    } else if q <= lo || reach < lo {
        Some((k, lo))
    } else {
        None
    }
}

impl World {
    /// Builds the world at the model's initial pose (q = 0, root at `model.initial_root_pose`).
    pub fn new(model: &Model) -> Self {
        let o = &model.options;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -o.gravity);
        let ip = &mut physics.integration_parameters;
        ip.dt = o.dt / o.substeps() as f64;
        ip.num_solver_iterations = o.solver_iterations;
        ip.length_unit = o.length_unit;
        ip.contact_recycling = o.contact_recycling;
        // One solve pass per substep, the biased (soft) one: rapier's second, "stabilisation"
        // pass re-solves every contact as a rigid velocity constraint after the positions have
        // been integrated with the first pass's velocities. That pass made every landing a
        // one-step impulse whatever the softness (15.9 kN at dt 1 ms, 47 kN at 0.2 ms) and left
        // the reported velocities 0.2 % off the motion they had integrated. Without it the contact
        // is the implicit spring-damper below, velocities are the ones that moved the bodies, and
        // friction is solved in the same pass with its position anchors (no stance creep).
        ip.num_internal_stabilization_iterations = 0;
        // The floor is a fixed body: rapier's "static" softness; link-to-link contacts the other.
        ip.static_contact_softness =
            SpringCoefficients::new(o.contact_frequency, o.contact_damping_ratio);
        ip.contact_softness =
            SpringCoefficients::new(o.self_contact_frequency, o.contact_damping_ratio);

        // Floor: a large fixed box whose top face is z = 0. The field's turf is the same box with the turf's
        // friction, combined by `Max` so that a pair's coefficient is the turf's (crate::field::TURF_FRICTION).
        let floor_rb = physics
            .bodies
            .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.5)));
        let half = crate::field::GROUND_HALF_EXTENT;
        let field = o.scene.field_options().copied();
        let (friction, rule) = match &field {
            Some(f) => (f.friction, CoefficientCombineRule::Max),
            None => (model.friction, CoefficientCombineRule::Average),
        };
        let floor_col = ColliderBuilder::cuboid(half, half, 0.5)
            .friction(friction)
            .friction_combine_rule(rule)
            .restitution(0.0)
            .collision_groups(environment_groups())
            .build();
        let floor = physics
            .colliders
            .insert_with_parent(floor_col, floor_rb, &mut physics.bodies);

        let desc = &model.description;
        // rapier 0.36's multibody treats the free root's linear velocity as the velocity of the
        // root body's centre of mass (the root's body Jacobian and mass matrix carry no COM
        // offset: its `shift23` is never computed) but integrates it as the velocity of the
        // rigid body's origin. With the chest COM 56 mm below the chest origin, a pitch rate ω
        // moved every body by ω × 56 mm per second more than the solver's velocities said: a
        // stance foot held at zero velocity by its contact slid 2–4 mm per stance of a walking
        // gait. The free root's rigid body therefore sits at the root's COM (its model frame is
        // `rb_from_body` away), where the two readings agree.
        let rb_from_body: Vec<Pose> = (0..desc.bodies.len())
            .map(|i| {
                if i == 0 && !o.fixed_base && !desc.joints.is_empty() {
                    Pose::from_translation(-desc.bodies[0].mass_properties.local_com)
                } else {
                    Pose::IDENTITY
                }
            })
            .collect();
        let mut bodies = Vec::with_capacity(desc.bodies.len());
        let mut colliders = Vec::with_capacity(desc.bodies.len());
        for (i, b) in desc.bodies.iter().enumerate() {
            let body_from_rb = rb_from_body[i].inverse();
            let pose = model.initial_root_pose * b.world_from_body_zero * body_from_rb;
            let builder = if i == 0 && o.fixed_base {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let mut mprops = b.mass_properties;
            mprops.local_com = body_from_rb.inverse_transform_point(mprops.local_com);
            let rb = builder
                .pose(pose)
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = physics.bodies.insert(rb);
            let mut cs = Vec::new();
            for (c, sh) in b.collisions.iter().zip(&model.collision_shapes[i]) {
                let col = ColliderBuilder::new(sh.clone())
                    .position(rb_from_body[i] * shape_pose(&c.shape, c.pose))
                    .density(0.0)
                    .friction(model.friction)
                    .restitution(0.0)
                    .collision_groups(groups(model, i))
                    .build();
                cs.push(
                    physics
                        .colliders
                        .insert_with_parent(col, h, &mut physics.bodies),
                );
            }
            // Mass properties now, not at the first step: everything read before it (the COM,
            // velocities at points, the state setters) needs them.
            physics.bodies[h].recompute_mass_properties_from_colliders(&physics.colliders);
            bodies.push(h);
            colliders.push(cs);
        }

        let mut joints = Vec::with_capacity(desc.joints.len());
        for j in &desc.joints {
            let axis_frame = Pose::from_rotation(Rotation::from_rotation_arc(Vector::X, j.axis));
            let mask = match j.kind {
                JointKind::Revolute | JointKind::Continuous => JointAxesMask::LOCKED_REVOLUTE_AXES,
                JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            };
            let builder = GenericJointBuilder::new(mask)
                .local_frame1(rb_from_body[j.parent] * j.parent_from_joint * axis_frame)
                .local_frame2(axis_frame)
                .contacts_enabled(false);
            let h = physics
                .multibody_joints
                .insert(bodies[j.parent], bodies[j.child], builder.build(), true)
                .expect("the description is a tree");
            joints.push(h);
        }

        // Let the multibody learn whether its root is fixed or free (this changes the number of
        // DoFs and so the assembly ids) before reading any per-DoF index.
        if let Some(h) = joints.first() {
            let (mb, _) = physics.multibody_joints.get_mut(*h).expect("joint exists");
            mb.forward_kinematics(&physics.bodies, true);
        }
        // Per-DoF parameters: armature, passive damping, dry friction.
        let mut dof = Vec::with_capacity(joints.len());
        let mut link_ids = Vec::with_capacity(joints.len());
        for (ji, h) in joints.iter().enumerate() {
            let (mb, link_id) = physics.multibody_joints.get_mut(*h).expect("joint exists");
            link_ids.push(link_id);
            let k = mb.link(link_id).expect("link").assembly_id();
            let p = &model.joint_params[ji];
            mb.armature_mut()[k] = p.armature;
            mb.damping_mut()[k] = p.damping;
            mb.frictions_mut()[k] = p.coulomb;
            dof.push(k);
        }
        if let Some(h) = joints.first() {
            let (mb, _) = physics.multibody_joints.get_mut(*h).expect("joint exists");
            mb.set_self_contacts_enabled(model.options.self_collision);
            mb.set_implicit_velocity_products(
                model.options.velocity_products == crate::VelocityProducts::SemiImplicit,
            );
        }
        // The scene's objects after the robot, so that a floor without them builds the world as before.
        let goals = match &field {
            Some(f) if f.goals => crate::field::insert_goals(&mut physics, f, floor_rb),
            _ => Vec::new(),
        };
        let ball = o
            .scene
            .ball
            .as_ref()
            .map(|b| crate::ball::insert(&mut physics, b));
        World {
            physics,
            bodies,
            colliders,
            floor,
            goals,
            ball,
            joints,
            dof,
            link_ids,
            rb_from_body,
        }
    }

    /// `world_from_body` of model body `i` (its URDF link frame).
    pub fn body_pose(&self, i: usize) -> Pose {
        *self.physics.bodies[self.bodies[i]].position() * self.rb_from_body[i]
    }

    /// The robot's multibody (`None` for a robot without a moving joint).
    pub fn multibody(&self) -> Option<&Multibody> {
        let h = self.joints.first()?;
        self.physics.multibody_joints.get(*h).map(|(mb, _)| mb)
    }

    /// One step of rapier's physics pipeline over every set (no hooks, no events): what [`crate::Sim`]
    /// runs each substep after applying the servos' drives.
    pub fn step_pipeline(&mut self) {
        let w = &mut self.physics;
        w.physics_pipeline.step(
            w.gravity,
            &w.integration_parameters,
            &mut w.islands,
            &mut w.broad_phase,
            &mut w.narrow_phase,
            &mut w.bodies,
            &mut w.colliders,
            &mut w.impulse_joints,
            &mut w.multibody_joints,
            &mut w.soft_bodies,
            &mut w.ccd_solver,
            &(),
            &(),
        );
    }

    /// The robot's multibody, mutable. rapier then re-runs its forward kinematics at the next
    /// step's start (a user change: joint coordinates, root pose).
    pub fn multibody_mut(&mut self) -> Option<&mut Multibody> {
        let h = self.joints.first()?;
        self.physics.multibody_joints.get_mut(*h).map(|(mb, _)| mb)
    }

    /// The robot's multibody, mutable, for what leaves its kinematics as they are (per-DoF damping,
    /// friction, joint springs): rapier's next step does not re-run its forward kinematics for it.
    pub(crate) fn multibody_mut_dynamics_only(&mut self) -> Option<&mut Multibody> {
        let h = self.joints.first()?;
        self.physics
            .multibody_joints
            .get_mut_internal(*h)
            .map(|(mb, _)| mb)
    }
}

impl World {
    /// This world's handles with another physics world of the same model.
    pub(crate) fn with_physics(&self, physics: PhysicsWorld) -> World {
        World {
            physics,
            bodies: self.bodies.clone(),
            colliders: self.colliders.clone(),
            floor: self.floor,
            goals: self.goals.clone(),
            ball: self.ball,
            joints: self.joints.clone(),
            dof: self.dof.clone(),
            link_ids: self.link_ids.clone(),
            rb_from_body: self.rb_from_body.clone(),
        }
    }
}

impl Clone for World {
    /// Every rapier set copied, with a fresh pipeline (rapier's pipeline holds only workspace).
    fn clone(&self) -> Self {
        self.with_physics(crate::state::PhysicsSets::of(&self.physics).into_world())
    }
}
