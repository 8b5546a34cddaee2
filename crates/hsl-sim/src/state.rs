//! A full snapshot of a [`crate::Sim`] ([`SimState`]) and its byte form.
//!
//! The snapshot holds everything a step reads: every rapier set (bodies, colliders, the
//! multibody and its joint coordinates, the narrow phase with its contact manifolds and their
//! warm-start impulses, the broad phase, the islands), the servo firmware and motor state, the
//! sensor state with the noise generators' streams, the external wrenches, and the time and
//! step counters. Restoring it ([`crate::Sim::set_state`]) continues bit for bit as the original
//! did. rapier's pipeline holds only workspace buffers and is made anew on a restore (its
//! documented role; the continuation tests check it).
//!
//! Bytes ([`SimState::to_bytes`]): the magic `HSLSTATE`, a format version (u32, little endian),
//! then the state in postcard (serde, varint integers, f64 bit-exact). A state names its model by
//! a fingerprint ([`crate::Model::fingerprint`]): a state restores only into a simulation of the
//! same robot, configuration and options.

use rand_chacha::ChaCha8Rng;
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::sensor_raw::{Cm730, FsrBoard, FsrReading, ImuReading};
use crate::sensors::{FootContact, ImuTruth};
use crate::servo::Servo;
use crate::sim::JointDrive;
use crate::wrench::AppliedWrench;

/// The byte form's magic.
const MAGIC: &[u8; 8] = b"HSLSTATE";
/// The byte form's version: bump it when the layout changes (2: the multibody's `implicit_velocity_products`).
const VERSION: u32 = 2;

/// Every rapier set a step reads or writes (the pipeline's workspace excluded).
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct PhysicsSets {
    pub gravity: Vector,
    pub integration_parameters: IntegrationParameters,
    pub islands: IslandManager,
    pub broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
    pub ccd_solver: CCDSolver,
}

impl PhysicsSets {
    pub(crate) fn of(w: &PhysicsWorld) -> Self {
        PhysicsSets {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        }
    }

    /// A physics world of these sets with a fresh pipeline.
    pub(crate) fn into_world(self) -> PhysicsWorld {
        let mut w = PhysicsWorld::new();
        w.gravity = self.gravity;
        w.integration_parameters = self.integration_parameters;
        w.islands = self.islands;
        w.broad_phase = self.broad_phase;
        w.narrow_phase = self.narrow_phase;
        w.bodies = self.bodies;
        w.colliders = self.colliders;
        w.impulse_joints = self.impulse_joints;
        w.multibody_joints = self.multibody_joints;
        w.soft_bodies = self.soft_bodies;
        w.ccd_solver = self.ccd_solver;
        w
    }
}

/// A full snapshot of a simulation (see the module docs). Take one with [`crate::Sim::state`],
/// restore it with [`crate::Sim::set_state`] or [`crate::Sim::from_state`]. An attached recorder
/// is not part of it.
#[derive(Clone, Serialize, Deserialize)]
pub struct SimState {
    pub(crate) fingerprint: u64,
    pub(crate) physics: PhysicsSets,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    pub(crate) seed: u64,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) drives: Vec<JointDrive>,
    pub(crate) substep: usize,
    pub(crate) imu_prev_vel: Option<Vector>,
    pub(crate) imu_truth: ImuTruth,
    pub(crate) imu: Option<ImuReading>,
    pub(crate) cm730: Option<Cm730>,
    pub(crate) fsr_boards: Vec<FsrBoard>,
    pub(crate) fsr: Vec<FsrReading>,
    pub(crate) feet: Vec<FootContact>,
    pub(crate) servos: Vec<Option<Servo>>,
    pub(crate) wrenches: Vec<AppliedWrench>,
    pub(crate) next_wrench_id: u64,
}

impl std::fmt::Debug for SimState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimState")
            .field(
                "model_fingerprint",
                &format_args!("{:016x}", self.fingerprint),
            )
            .field("time", &self.time)
            .field("steps", &self.steps)
            .field("seed", &self.seed)
            .finish_non_exhaustive()
    }
}

impl SimState {
    /// Simulation time of the snapshot [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken since the last reset when the snapshot was taken.
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// The fingerprint of the model the snapshot belongs to ([`crate::Model::fingerprint`]).
    pub fn model_fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The byte form (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 * 1024);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        // Serialising plain data into a Vec cannot fail.
        postcard::to_io(self, &mut out).expect("postcard into a Vec");
        out
    }

    /// Reads the byte form; wrong magic, version or a corrupt payload is
    /// [`SimError::StateMismatch`].
    pub fn from_bytes(bytes: &[u8]) -> Result<SimState, SimError> {
        let bad = |m: String| SimError::StateMismatch(m);
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(bad("not hsl state bytes (no HSLSTATE header)".into()));
        }
        let v = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if v != VERSION {
            return Err(bad(format!(
                "state bytes of format version {v}, this build reads version {VERSION}"
            )));
        }
        let (s, rest): (SimState, &[u8]) = postcard::take_from_bytes(&bytes[12..])
            .map_err(|e| bad(format!("corrupt state bytes: {e}")))?;
        if !rest.is_empty() {
            return Err(bad(format!(
                "{} trailing bytes after the state",
                rest.len()
            )));
        }
        Ok(s)
    }
}
