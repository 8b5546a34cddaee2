//! One interface for both walking engines: the [`WalkingEngine`] trait, and the [`Walker`] enum that picks the
//! engine at run time ([`Gait`]).

use std::path::Path;
use std::sync::Arc;

use hsl_kin::NUM_JOINTS;

use crate::balance::SensorReading;
use crate::body_model::BodyModel;
use crate::command::WalkCommand;
use crate::darwin_params::{DarwinParams, UnknownKeys};
use crate::darwin_walk::{DarwinState, DarwinWalk};
use crate::error::MotionError;
use crate::output::MotionOutput;
use crate::settings::WalkSettings;
use crate::zmp_params::ZmpParams;
use crate::zmp_walk::{ZmpState, ZmpWalk};

/// One control tick's input.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickInput {
    /// Time since the last tick: the control period [s].
    pub dt: f64,
    /// The walk command.
    pub command: WalkCommand,
    /// The sensors' raw readings.
    pub sensors: SensorReading,
}

/// A walking engine: immutable itself, its whole mutable state in `State` (so one engine serves many robots).
pub trait WalkingEngine {
    /// The engine's per-robot state.
    type State;
    /// The engine's name (`darwin`, `zmp`).
    fn name(&self) -> &'static str;
    /// A state standing in the walk-ready pose.
    fn new_state(&self) -> Self::State;
    /// A state that first blends from the joint angles `q` [rad] (ID order) into the walk-ready pose.
    fn new_state_from(&self, q: &[f64; NUM_JOINTS]) -> Self::State;
    /// The walk-ready pose, ID order [rad].
    fn ready_pose(&self) -> &[f64; NUM_JOINTS];
    /// One control tick: 20 joint goals and the plan into `out`; no allocation. An error leaves `state`
    /// unchanged.
    fn tick(
        &self,
        state: &mut Self::State,
        input: &TickInput,
        out: &mut MotionOutput,
    ) -> Result<(), MotionError>;
}

impl WalkingEngine for DarwinWalk {
    type State = DarwinState;
    fn name(&self) -> &'static str {
        "darwin"
    }
    fn new_state(&self) -> DarwinState {
        DarwinWalk::new_state(self)
    }
    fn new_state_from(&self, q: &[f64; NUM_JOINTS]) -> DarwinState {
        DarwinWalk::new_state_from(self, q)
    }
    fn ready_pose(&self) -> &[f64; NUM_JOINTS] {
        DarwinWalk::ready_pose(self)
    }
    fn tick(
        &self,
        state: &mut DarwinState,
        input: &TickInput,
        out: &mut MotionOutput,
    ) -> Result<(), MotionError> {
        DarwinWalk::tick(self, state, input, out)
    }
}

impl WalkingEngine for ZmpWalk {
    type State = ZmpState;
    fn name(&self) -> &'static str {
        "zmp"
    }
    fn new_state(&self) -> ZmpState {
        ZmpWalk::new_state(self)
    }
    fn new_state_from(&self, q: &[f64; NUM_JOINTS]) -> ZmpState {
        ZmpWalk::new_state_from(self, q)
    }
    fn ready_pose(&self) -> &[f64; NUM_JOINTS] {
        ZmpWalk::ready_pose(self)
    }
    fn tick(
        &self,
        state: &mut ZmpState,
        input: &TickInput,
        out: &mut MotionOutput,
    ) -> Result<(), MotionError> {
        ZmpWalk::tick(self, state, input, out)
    }
}

/// Which engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gait {
    /// The Darwin-OP / OP3 walking module's open-loop periodic gait ([`DarwinWalk`]).
    Darwin,
    /// ZMP preview control on the cart-table model with a footstep planner ([`ZmpWalk`]).
    Zmp,
}

impl std::str::FromStr for Gait {
    type Err = String;
    fn from_str(s: &str) -> Result<Gait, String> {
        match s {
            "darwin" => Ok(Gait::Darwin),
            "zmp" => Ok(Gait::Zmp),
            _ => Err(format!("unknown gait `{s}` (darwin, zmp)")),
        }
    }
}

/// Either engine, chosen at run time.
#[derive(Debug, Clone)]
pub enum Walker {
    /// The Darwin-style gait.
    Darwin(Box<DarwinWalk>),
    /// The ZMP preview-control gait.
    Zmp(Box<ZmpWalk>),
}

/// The state of a [`Walker`].
#[derive(Debug, Clone)]
pub enum WalkerState {
    /// Of [`Walker::Darwin`].
    Darwin(Box<DarwinState>),
    /// Of [`Walker::Zmp`].
    Zmp(Box<ZmpState>),
}

impl WalkerState {
    /// The gyro's zero-rate counts measured standing ([`crate::GyroCalibration`]), once measured [counts].
    pub fn gyro_center(&self) -> Option<[f64; 3]> {
        match self {
            WalkerState::Darwin(s) => s.gyro_center(),
            WalkerState::Zmp(s) => s.gyro_center(),
        }
    }
}

impl Walker {
    /// The built-in MRL-HSL walk of `gait`: `assets/robots/mrl_hsl/walking/{walk.toml, config.ini, zmp.toml}`.
    pub fn builtin(gait: Gait) -> Result<Walker, MotionError> {
        let body = Arc::new(BodyModel::builtin()?);
        let settings = WalkSettings::builtin();
        Ok(match gait {
            Gait::Darwin => Walker::Darwin(Box::new(DarwinWalk::new(
                body,
                DarwinParams::builtin(),
                settings,
            )?)),
            Gait::Zmp => Walker::Zmp(Box::new(ZmpWalk::new(
                body,
                ZmpParams::builtin(),
                settings,
            )?)),
        })
    }

    /// A walk of `gait` on `body` with `settings`, its gait parameters from `params` (a `config.ini` or
    /// `param.yaml` for [`Gait::Darwin`], on top of the built-in MRL-HSL values; a `zmp.toml` for
    /// [`Gait::Zmp`]), or the built-in ones when `None`.
    pub fn load(
        gait: Gait,
        body: Arc<BodyModel>,
        settings: WalkSettings,
        params: Option<&Path>,
    ) -> Result<Walker, MotionError> {
        Ok(match gait {
            Gait::Darwin => {
                let p = match params {
                    Some(f) => {
                        DarwinParams::load(f, &DarwinParams::builtin(), UnknownKeys::Reject)?
                    }
                    None => DarwinParams::builtin(),
                };
                Walker::Darwin(Box::new(DarwinWalk::new(body, p, settings)?))
            }
            Gait::Zmp => {
                let p = match params {
                    Some(f) => ZmpParams::load(f)?,
                    None => ZmpParams::builtin(),
                };
                Walker::Zmp(Box::new(ZmpWalk::new(body, p, settings)?))
            }
        })
    }

    /// Which engine this is.
    pub fn gait(&self) -> Gait {
        match self {
            Walker::Darwin(_) => Gait::Darwin,
            Walker::Zmp(_) => Gait::Zmp,
        }
    }
}

impl WalkingEngine for Walker {
    type State = WalkerState;
    fn name(&self) -> &'static str {
        match self {
            Walker::Darwin(w) => w.name(),
            Walker::Zmp(w) => w.name(),
        }
    }
    fn new_state(&self) -> WalkerState {
        match self {
            Walker::Darwin(w) => WalkerState::Darwin(Box::new(w.new_state())),
            Walker::Zmp(w) => WalkerState::Zmp(Box::new(w.new_state())),
        }
    }
    fn new_state_from(&self, q: &[f64; NUM_JOINTS]) -> WalkerState {
        match self {
            Walker::Darwin(w) => WalkerState::Darwin(Box::new(w.new_state_from(q))),
            Walker::Zmp(w) => WalkerState::Zmp(Box::new(w.new_state_from(q))),
        }
    }
    fn ready_pose(&self) -> &[f64; NUM_JOINTS] {
        match self {
            Walker::Darwin(w) => w.ready_pose(),
            Walker::Zmp(w) => w.ready_pose(),
        }
    }
    fn tick(
        &self,
        state: &mut WalkerState,
        input: &TickInput,
        out: &mut MotionOutput,
    ) -> Result<(), MotionError> {
        match (self, state) {
            (Walker::Darwin(w), WalkerState::Darwin(s)) => w.tick(s, input, out),
            (Walker::Zmp(w), WalkerState::Zmp(s)) => w.tick(s, input, out),
            (w, s) => Err(MotionError::StateMismatch {
                engine: w.name(),
                state: match s {
                    WalkerState::Darwin(_) => "darwin",
                    WalkerState::Zmp(_) => "zmp",
                },
            }),
        }
    }
}
