//! The model-based walk: a footstep planner for the omnidirectional command, a ZMP reference through the
//! footsteps, ZMP preview control of the centre of mass on the cart-table model ([`crate::preview`]), and the
//! whole-body centre of mass (from the URDF masses) kept on the cart's by placing the chest, through the leg IK.
//!
//! Footsteps: each step places the swing foot beside a "body" pose advanced from the stance foot's by the
//! command times the step period (`vx T`), a combination beyond the ellipsoid of the largest steps forward (or
//! back), sideways and turning scaled down as a whole; sideways and turning motion is taken by the leading foot only
//! (the left one for a leftward or counter-clockwise command: it opens by `2 vy T` or turns by `2 yaw_rate T`,
//! and the other foot closes to the nominal separation), so the feet never cross. Per-step limits clamp it.
//! The step under way is fixed when its swing starts; the later ones are planned again every tick from the
//! command in effect, so the preview sees the walk the command asks for.
//!
//! ZMP reference: on the stance foot (at `zmp_x`, `zmp_y` inward in the sole frame) during single support,
//! moving linearly to the next foot over double support (arriving `zmp_lead` before it ends). A walk starts with a weight shift from between the
//! feet onto the first stance foot (`shift_time`, on a smoothstep, after `start_delay`: the ZMP of a cart can
//! only move the cart by first moving the other way, and the delay lets the preview do that within the
//! feet), and a stop ends with the feet side by side and the ZMP shifted back between them. The first step is
//! planned, until its swing starts, from the command in effect (the filter's ramp), with none of its sideways
//! opening and half its turn ([`FIRST_STEP_SIDE`], [`FIRST_STEP_TURN`]).
//!
//! Lead of the body: with `com_lead` the chest places the centre of mass, across its heading, where the cart
//! will be that long from now (the preview controller's own prediction along the reference; fore and aft it
//! stays on the cart), the feet on their own timing: the simulated body's sideways sway lags the plan's by
//! about 50 ms through the servos, and the weight then reaches the stance foot after the other foot was to
//! lift. (Led in both directions it walked the same but turned 3 % more in place and on random commands.)
//!
//! Compliance compensation: each leg goal gets `gain · τ / K` added, `τ` the torque its servo must apply to
//! carry the planned quasi-static load ([`BodyModel::leg_load_torques`]: the planned ground force `M (g + a)`
//! at the planned ZMP, shared between the feet in double support, and the legs' weight), `K` the servo's
//! stiffness at its gains (`[compliance]` of `zmp.toml`), so that the joints sag to where the plan has them.
//! With `compliance.yaw` the stance hip yaw also gets the body's yaw inertia times the chest's planned yaw
//! acceleration ([`BodyModel::hip_yaw_inertia`]): without it that servo yields as a turning step slows, and the
//! walk turned 9 % more than planned.
//!
//! Swing foot: it lifts and lands vertically (by default `foot_height sin²(π τ)`; `swing_peak` moves the
//! peak, `swing_lift_off` makes it leave the floor at speed), and moves over the ground on a minimum-jerk
//! profile in the middle `1 − 2 swing_flat` of the single support, so it lands without sliding; with
//! `swing_toe_up` its sole pitches toe up in proportion to the lift, against the lag of the ankle pitch servo;
//! with `swing_land_lead` a step without fore-aft travel, which lands flat rather than heel first, ends its
//! descent that share of the single support early (the simulated sole trails the planned descent).
//!
//! Balance: the Darwin-style gyro terms on the knees, ankles and hip rolls (`[balance]`, the swing leg keeping
//! `swing_pitch` of the pitch terms), and against the chest's pitch swings (the pitch rate integrated with the
//! leak of `pitch_time`) the stance hip pitch, `hip_pitch` times the step's forward share.

use std::f64::consts::PI;
use std::sync::Arc;

use hsl_kin::{NUM_JOINTS, Side};
use nalgebra::{IsometryMatrix3, Point3, Rotation3, Translation3, Vector3};

use crate::balance::{
    BalanceGains, GyroCalibration, JointSigns, add_balance_with_pitch_share, sensed_rates,
};
use crate::body_model::BodyModel;
use crate::command::{CommandFilter, WalkCommand};
use crate::common::{InitBlend, Planar, check_input, finish_goals, set_posture, solve_legs, wrap};
use crate::error::MotionError;
use crate::output::{MotionOutput, Support};
use crate::preview::{CartState, PreviewGains};
use crate::settings::WalkSettings;
use crate::walker::TickInput;
use crate::zmp_params::ZmpParams;

/// Most footsteps the preview horizon may span.
const MAX_FUTURE: usize = 32;
/// Share of the command's sideways opening and of its turn that the first step of a walk takes (its forward
/// step is the command's): opening sideways at once, the first step landed 19–24 ms early and the second 18–25
/// ms late; with the whole turn the second step landed 20–21 ms late on some seeds.
const FIRST_STEP_SIDE: f64 = 0.0;
const FIRST_STEP_TURN: f64 = 0.5;

/// The command the first step of a walk is planned from ([`FIRST_STEP_SIDE`], [`FIRST_STEP_TURN`]).
fn first_step(cmd: &WalkCommand) -> WalkCommand {
    let mut c = *cmd;
    c.vy *= FIRST_STEP_SIDE;
    c.yaw_rate *= FIRST_STEP_TURN;
    c
}

/// Time over which the compliance compensation ramps in after the init blend [s].
const COMPLIANCE_RAMP: f64 = 0.5;
/// Fewest and most whole-body centre-of-mass corrections of the chest position per tick: more while the
/// centre of mass in the chest frame still moves by more than [`COM_TOLERANCE`] (a swing foot leaving the
/// floor at speed moves it fast).
const COM_ITERATIONS: (usize, usize) = (2, 6);
/// Change of the centre of mass in the chest frame below which the chest position has converged [m].
const COM_TOLERANCE: f64 = 2e-5;

/// A footprint: which foot, its sole frame on the ground, and the body pose it was placed from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Footprint {
    side: Side,
    pose: Planar,
    body: Planar,
}

/// Where the walk is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Standing still, ZMP between the feet.
    Standing,
    /// Weight shift onto the first stance foot; ticks elapsed.
    Starting(u32),
    /// Within a step (single support, then double support); ticks elapsed.
    Stepping(u32),
    /// Weight shift back between the feet after the last step; ticks elapsed.
    Ending(u32),
}

/// The copyable part of a [`ZmpState`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Core {
    blend: Option<InitBlend>,
    mode: Mode,
    /// The stance foot.
    support: Footprint,
    /// The other foot where it stands, or where its swing started.
    swing_from: Footprint,
    /// Where the swing foot lands (Starting, Stepping).
    next: Footprint,
    /// `next` is the last step: its double support moves the ZMP between the feet and the walk stands.
    final_step: bool,
    cart: [CartState; 2],
    filter: CommandFilter,
    q_ik: [f64; NUM_JOINTS],
    /// Whole-body centre of mass in the chest frame at the last solution [m].
    com_in_chest: Vector3<f64>,
    /// The start-up gyro calibration, fed while standing.
    gyro: GyroCalibration,
    /// How much of the compliance compensation is applied [0, 1]: it ramps in over [`COMPLIANCE_RAMP`] after
    /// the init blend (which has none), so the goals do not jump when the blend ends.
    compliance_in: f64,
    /// The chest's pitch sensed by the gyro, forward positive: its pitch rate integrated with a leak over
    /// `balance.pitch_time` [rad].
    chest_pitch: f64,
    clock: f64,
    steps: u64,
}

/// The state of one robot walking with a [`ZmpWalk`]. Create it with [`ZmpWalk::new_state`].
#[derive(Debug, Clone)]
pub struct ZmpState {
    core: Core,
    frames: Vec<IsometryMatrix3<f64>>,
    reference: [Vec<f64>; 2],
}

impl ZmpState {
    /// Whether the walk is stepping (or shifting its weight to start or to stop).
    pub fn is_walking(&self) -> bool {
        self.core.mode != Mode::Standing
    }
    /// Whether the start-up blend into the walk-ready pose is still running.
    pub fn is_blending(&self) -> bool {
        self.core.blend.is_some()
    }
    /// The gyro's zero-rate counts measured standing ([`GyroCalibration`]), once measured [counts].
    pub fn gyro_center(&self) -> Option<[f64; 3]> {
        self.core.gyro.center()
    }
}

/// The ZMP preview-control walk on a [`BodyModel`] (immutable; states are [`ZmpState`]).
#[derive(Debug, Clone)]
pub struct ZmpWalk {
    body: Arc<BodyModel>,
    params: ZmpParams,
    settings: WalkSettings,
    signs: JointSigns,
    gains: BalanceGains,
    preview: PreviewGains,
    /// Single support, double support, weight shift, delay of the first weight shift [ticks].
    ss: u32,
    ds: u32,
    shift: u32,
    delay: u32,
    /// The last ticks of the double support with the ZMP reference already on the next stance foot.
    lead: u32,
    /// Ticks ahead of the cart at which the chest places the centre of mass (`com_lead`).
    com_lead: u32,
    ready: [f64; NUM_JOINTS],
    ready_core: Core,
}

fn other(s: Side) -> Side {
    match s {
        Side::Right => Side::Left,
        Side::Left => Side::Right,
    }
}

fn lerp(a: f64, b: f64, s: f64) -> f64 {
    a + (b - a) * s
}

/// One segment of the ZMP reference: `len` ticks moving from `a` to `b` (equal for single support), of which
/// `done` are past; linearly, or on a smoothstep for the weight shifts of a start and a stop.
/// `len == u32::MAX` holds `b` for ever.
#[derive(Debug, Clone, Copy)]
struct Segment {
    len: u32,
    done: u32,
    a: (f64, f64),
    b: (f64, f64),
    smooth: bool,
}

impl Segment {
    fn hold(p: (f64, f64)) -> Segment {
        Segment {
            len: u32::MAX,
            done: 0,
            a: p,
            b: p,
            smooth: false,
        }
    }
    fn line(len: u32, done: u32, a: (f64, f64), b: (f64, f64)) -> Segment {
        Segment {
            len,
            done,
            a,
            b,
            smooth: false,
        }
    }
    fn shift(len: u32, done: u32, a: (f64, f64), b: (f64, f64)) -> Segment {
        Segment {
            len,
            done,
            a,
            b,
            smooth: true,
        }
    }
}

/// Segments written into a fixed buffer (the excess is dropped: the last one is held).
struct SegWriter<'a> {
    out: &'a mut [Segment],
    n: usize,
}

impl SegWriter<'_> {
    fn push(&mut self, s: Segment) {
        if s.done < s.len && self.n < self.out.len() {
            self.out[self.n] = s;
            self.n += 1;
        }
    }
}

impl ZmpWalk {
    /// A walk with `params` and `settings` on `body`; computes the preview gains for the control period.
    pub fn new(
        body: Arc<BodyModel>,
        params: ZmpParams,
        settings: WalkSettings,
    ) -> Result<ZmpWalk, MotionError> {
        params.validate()?;
        settings.validate("settings", None)?;
        let dt = settings.control_period;
        let ticks = |t: f64| (t / dt).round().max(1.0) as u32;
        let ss = ticks(params.step_period * (1.0 - params.dsp_ratio)).max(2);
        let ds = if params.dsp_ratio > 0.0 {
            ticks(params.step_period * params.dsp_ratio)
        } else {
            0
        };
        let shift = ticks(params.shift_time);
        let delay = (params.start_delay / dt).round() as u32;
        let lead = ((params.zmp_lead / dt).round() as u32).min(ds.saturating_sub(1));
        let com_lead = (params.com_lead / dt).round() as u32;
        let n = ticks(params.preview.horizon) as usize;
        if n / (ss + ds) as usize + 4 > MAX_FUTURE {
            return Err(MotionError::InvalidParam {
                source_name: "parameters".into(),
                line: None,
                key: "preview.horizon".into(),
                value: params.preview.horizon,
                unit: "s",
                what: format!("spans more than {MAX_FUTURE} steps"),
            });
        }
        let preview = PreviewGains::new(
            dt,
            params.com_height,
            n,
            params.preview.q_error,
            params.preview.r_jerk,
        )?;
        let gains = BalanceGains {
            knee: params.balance.knee,
            ankle_pitch: params.balance.ankle_pitch,
            hip_roll: params.balance.hip_roll,
            ankle_roll: params.balance.ankle_roll,
        };
        let signs = JointSigns::of(&body);
        let mut w = ZmpWalk {
            body,
            params,
            settings,
            signs,
            gains,
            preview,
            ss,
            ds,
            shift,
            delay,
            lead,
            com_lead,
            ready: [0.0; NUM_JOINTS],
            ready_core: Core {
                blend: None,
                mode: Mode::Standing,
                support: Footprint {
                    side: Side::Right,
                    pose: Planar::default(),
                    body: Planar::default(),
                },
                swing_from: Footprint {
                    side: Side::Left,
                    pose: Planar::default(),
                    body: Planar::default(),
                },
                next: Footprint {
                    side: Side::Left,
                    pose: Planar::default(),
                    body: Planar::default(),
                },
                final_step: false,
                cart: [CartState::default(); 2],
                filter: CommandFilter::default(),
                q_ik: [0.0; NUM_JOINTS],
                com_in_chest: Vector3::zeros(),
                gyro: GyroCalibration::default(),
                compliance_in: 1.0,
                chest_pitch: 0.0,
                clock: 0.0,
                steps: 0,
            },
        };
        w.stand_up()?;
        Ok(w)
    }

    /// Solves the standing pose: feet beside the origin, the whole-body COM above the middle of the ZMP
    /// targets at the cart's height.
    fn stand_up(&mut self) -> Result<(), MotionError> {
        let right = self.footprint(Side::Right, Planar::default());
        let left = self.footprint(Side::Left, Planar::default());
        let mid = self.mid(&right, &left);
        let mut c = self.ready_core;
        c.support = right;
        c.swing_from = left;
        c.next = left;
        for (axis, v) in [mid.0, mid.1].into_iter().enumerate() {
            c.cart[axis].x = Vector3::new(v, 0.0, 0.0);
        }
        let mut frames = vec![IsometryMatrix3::identity(); self.body.frame_count()];
        let mut q = [0.0; NUM_JOINTS];
        // the knees bent so that the IK starts on the forward-knee branch
        for side in [Side::Right, Side::Left] {
            let j = self.body.leg_joints(side);
            q[j[2]] = -0.4 * self.signs.leg[side as usize][2];
            q[j[3]] = 0.8 * self.signs.leg[side as usize][3];
            q[j[4]] = -0.4 * self.signs.leg[side as usize][4];
        }
        c.q_ik = q;
        c.com_in_chest = self.body.com_in_chest(&q, &mut frames)?;
        let feet = [right.pose.to_iso(), left.pose.to_iso()];
        for _ in 0..30 {
            let odom_from_chest = self.chest_pose(&c, mid, &feet);
            let mut soles = [
                odom_from_chest.inverse() * feet[0],
                odom_from_chest.inverse() * feet[1],
            ];
            let st = solve_legs(&self.body, crate::IkPolicy::Clamp, &mut soles, &mut c.q_ik)?;
            if st.iter().any(|s| !s.is_exact()) {
                return Err(MotionError::InvalidParam {
                    source_name: "parameters".into(),
                    line: None,
                    key: "com_height".into(),
                    value: self.params.com_height,
                    unit: "m",
                    what: format!(
                        "the standing pose is not reachable by the legs ({}, {})",
                        st[0], st[1]
                    ),
                });
            }
            set_posture(
                &self.body,
                &self.settings,
                &self.signs.arm,
                0.0,
                &mut c.q_ik,
            );
            c.com_in_chest = self.body.com_in_chest(&c.q_ik, &mut frames)?;
        }
        self.ready = c.q_ik;
        self.ready_core = c;
        Ok(())
    }

    /// The parameters.
    pub fn params(&self) -> &ZmpParams {
        &self.params
    }
    /// The settings.
    pub fn settings(&self) -> &WalkSettings {
        &self.settings
    }
    /// The body model.
    pub fn body(&self) -> &Arc<BodyModel> {
        &self.body
    }
    /// The preview controller's gains.
    pub fn preview(&self) -> &PreviewGains {
        &self.preview
    }
    /// The walk-ready pose, ID order [rad].
    pub fn ready_pose(&self) -> &[f64; NUM_JOINTS] {
        &self.ready
    }
    /// Single support, double support and weight shift durations as used (whole control periods) [s].
    pub fn timing(&self) -> (f64, f64, f64) {
        let dt = self.settings.control_period;
        (
            f64::from(self.ss) * dt,
            f64::from(self.ds) * dt,
            f64::from(self.shift) * dt,
        )
    }

    /// A state standing in the walk-ready pose.
    pub fn new_state(&self) -> ZmpState {
        // the reference reaches `com_lead` ticks beyond the horizon, for the prediction of the cart
        let n = self.preview.horizon() + 1 + self.com_lead as usize;
        ZmpState {
            core: self.ready_core,
            frames: vec![IsometryMatrix3::identity(); self.body.frame_count()],
            reference: [vec![0.0; n], vec![0.0; n]],
        }
    }

    /// A state that first blends from the joint angles `q` [rad] (ID order) into the walk-ready pose, then
    /// stands.
    pub fn new_state_from(&self, q: &[f64; NUM_JOINTS]) -> ZmpState {
        let mut s = self.new_state();
        s.core.blend = Some(InitBlend::new(q, &self.ready));
        s.core.compliance_in = 0.0;
        s
    }

    /// The footprint of `side` placed beside `body`.
    fn footprint(&self, side: Side, body: Planar) -> Footprint {
        let half = self.params.foot_separation / 2.0;
        let y = if side == Side::Left { half } else { -half };
        Footprint {
            side,
            pose: body.compose(&Planar::new(0.0, y, 0.0)),
            body,
        }
    }

    /// The ZMP target of a footprint [m].
    fn zmp_of(&self, f: &Footprint) -> (f64, f64) {
        let inward = if f.side == Side::Left { -1.0 } else { 1.0 };
        let p = f.pose.compose(&Planar::new(
            self.params.zmp_x,
            inward * self.params.zmp_y,
            0.0,
        ));
        (p.x, p.y)
    }

    fn mid(&self, a: &Footprint, b: &Footprint) -> (f64, f64) {
        let (za, zb) = (self.zmp_of(a), self.zmp_of(b));
        ((za.0 + zb.0) / 2.0, (za.1 + zb.1) / 2.0)
    }

    /// Step duration [s].
    fn step_time(&self) -> f64 {
        f64::from(self.ss + self.ds) * self.settings.control_period
    }

    /// The next footprint after stance foot `f` for the command (vx, vy, yaw rate).
    fn next_footprint(&self, f: &Footprint, cmd: &WalkCommand) -> Footprint {
        let side = other(f.side);
        let t = self.step_time();
        let p = &self.params;
        // The step the command asks for, as fractions of the largest steps; a combination beyond the
        // ellipsoid of the three (a full step forward while turning fully and stepping fully sideways) is
        // scaled down as a whole, keeping its direction.
        let (mut sx, mut sy, mut st) = (cmd.vx * t, 2.0 * cmd.vy * t, 2.0 * cmd.yaw_rate * t);
        let frac = |v: f64, max: f64| if max > 0.0 { v / max } else { 0.0 };
        let max_x = if sx >= 0.0 {
            p.max_step_forward
        } else {
            p.max_step_backward
        };
        let n = (frac(sx, max_x).powi(2)
            + frac(sy, p.max_step_side).powi(2)
            + frac(st, p.max_step_turn).powi(2))
        .sqrt();
        if n > 1.0 {
            sx /= n;
            sy /= n;
            st /= n;
        }
        let dx = sx.clamp(-p.max_step_backward, p.max_step_forward);
        let leads = |v: f64| (v > 0.0 && side == Side::Left) || (v < 0.0 && side == Side::Right);
        let dy = if leads(cmd.vy) {
            sy.clamp(-p.max_step_side, p.max_step_side)
        } else {
            0.0
        };
        let dyaw = if leads(cmd.yaw_rate) {
            st.clamp(-p.max_step_turn, p.max_step_turn)
        } else {
            0.0
        };
        self.footprint(side, f.body.compose(&Planar::new(dx, dy, dyaw)))
    }

    /// Whether two footprints are the same (within 0.1 mm and 0.1 mrad).
    fn same(a: &Footprint, b: &Footprint) -> bool {
        (a.pose.x - b.pose.x).abs() < 1e-4
            && (a.pose.y - b.pose.y).abs() < 1e-4
            && wrap(a.pose.yaw - b.pose.yaw).abs() < 1e-4
    }

    /// Commits the landing of the step that starts now from stance foot `c.support`: the next footprint, or the
    /// closing one when a stop is pending (or no step when the feet are already side by side: then the walk
    /// ends). Returns false when no step is needed.
    fn commit_next(&self, c: &mut Core, cmd: &WalkCommand, stopping: bool) -> bool {
        if stopping {
            let closing = self.footprint(c.swing_from.side, c.support.body);
            if ZmpWalk::same(&closing, &c.swing_from) {
                return false;
            }
            c.next = closing;
            c.final_step = true;
        } else {
            c.next = self.next_footprint(&c.support, cmd);
            c.final_step = false;
        }
        true
    }

    /// The steps from stance foot `s` landing `next` (the last one when `fin`), then the ones planned after it
    /// (as [`ZmpWalk::commit_next`] will commit them), `skip` ticks into the first, as reference segments.
    #[allow(clippy::too_many_arguments)]
    fn push_steps(
        &self,
        w: &mut SegWriter<'_>,
        mut s: Footprint,
        mut next: Footprint,
        mut fin: bool,
        mut skip: u32,
        cmd: &WalkCommand,
        stopping: bool,
    ) {
        for _ in 0..MAX_FUTURE {
            let zs = self.zmp_of(&s);
            w.push(Segment::line(self.ss, skip.min(self.ss), zs, zs));
            let to = if fin {
                self.mid(&s, &next)
            } else {
                self.zmp_of(&next)
            };
            let moving = self.ds - self.lead;
            w.push(Segment::line(moving, skip.saturating_sub(self.ss), zs, to));
            w.push(Segment::line(
                self.lead,
                skip.saturating_sub(self.ss + moving),
                to,
                to,
            ));
            skip = 0;
            if fin {
                w.push(Segment::hold(to));
                return;
            }
            let prev = s;
            s = next;
            if stopping {
                let closing = self.footprint(prev.side, s.body);
                if ZmpWalk::same(&closing, &prev) {
                    let m = self.mid(&s, &prev);
                    w.push(Segment::shift(self.shift, 0, self.zmp_of(&s), m));
                    w.push(Segment::hold(m));
                    return;
                }
                next = closing;
                fin = true;
            } else {
                next = self.next_footprint(&s, cmd);
            }
        }
    }

    /// The ZMP reference segments from now on.
    fn segments(&self, c: &Core, cmd: &WalkCommand, stopping: bool, w: &mut SegWriter<'_>) {
        match c.mode {
            Mode::Standing => w.push(Segment::hold(self.mid(&c.support, &c.swing_from))),
            Mode::Starting(t) => {
                let m = self.mid(&c.support, &c.swing_from);
                w.push(Segment::line(self.delay, t.min(self.delay), m, m));
                let z = self.zmp_of(&c.support);
                w.push(Segment::shift(
                    self.shift,
                    t.saturating_sub(self.delay),
                    m,
                    z,
                ));
                self.push_steps(w, c.support, c.next, c.final_step, 0, cmd, stopping);
            }
            Mode::Stepping(t) => {
                self.push_steps(w, c.support, c.next, c.final_step, t, cmd, stopping)
            }
            Mode::Ending(t) => {
                let m = self.mid(&c.support, &c.swing_from);
                w.push(Segment::shift(self.shift, t, self.zmp_of(&c.support), m));
                w.push(Segment::hold(m));
            }
        }
    }

    /// Samples the reference segments into `rx`, `ry` (index 0 = now).
    fn fill_reference(segs: &[Segment], rx: &mut [f64], ry: &mut [f64]) {
        let mut k = 0;
        let len = rx.len();
        for s in segs {
            let mut i = s.done;
            while k < len && i < s.len {
                let f = if s.len == u32::MAX {
                    1.0
                } else {
                    let x = f64::from(i + 1) / f64::from(s.len);
                    if s.smooth { x * x * (3.0 - 2.0 * x) } else { x }
                };
                rx[k] = lerp(s.a.0, s.b.0, f);
                ry[k] = lerp(s.a.1, s.b.1, f);
                k += 1;
                i += 1;
            }
            if k >= len {
                return;
            }
        }
        let (lx, ly) = if k > 0 {
            (rx[k - 1], ry[k - 1])
        } else {
            (0.0, 0.0)
        };
        for j in k..len {
            rx[j] = lx;
            ry[j] = ly;
        }
    }

    /// The swing foot's pose and lift at single-support tick `t` [m, rad].
    fn swing(&self, from: &Planar, to: &Planar, t: u32) -> (Planar, f64) {
        let tau = f64::from(t) / f64::from(self.ss);
        let h = self.ground_progress(t).clamp(0.0, 1.0);
        let s = h * h * h * (10.0 - 15.0 * h + 6.0 * h * h);
        let p = Planar::new(
            lerp(from.x, to.x, s),
            lerp(from.y, to.y, s),
            wrap(from.yaw + s * wrap(to.yaw - from.yaw)),
        );
        (
            p,
            self.params.foot_height * self.lift_profile(tau, self.land(from, to)),
        )
    }

    /// The step under way's share of the largest step forward, by its body poses (0 stepping back or in place,
    /// or without `max_step_forward`; at most 1): what the swing sole's toe-up and the stance hip pitch term scale
    /// with.
    fn forward_share(&self, c: &Core) -> f64 {
        if self.params.max_step_forward <= 0.0 {
            return 0.0;
        }
        let step = c.support.body.relative(&c.next.body).x;
        (step / self.params.max_step_forward).clamp(0.0, 1.0)
    }

    /// Where the swing foot's descent from `from` to `to` ends, as a fraction of the single support: earlier by
    /// `swing_land_lead` on a step without fore-aft travel (along `from`'s heading), by less in proportion to
    /// that travel, at the end from `max_step_forward` of it on.
    fn land(&self, from: &Planar, to: &Planar) -> f64 {
        let lead = self.params.swing_land_lead;
        if lead <= 0.0 || self.params.max_step_forward <= 0.0 {
            return 1.0;
        }
        let (sin, cos) = from.yaw.sin_cos();
        let travel = ((to.x - from.x) * cos + (to.y - from.y) * sin).abs();
        1.0 - lead * (1.0 - (travel / self.params.max_step_forward).min(1.0))
    }

    /// The chest's planned yaw acceleration at single-support tick `t` of a swing from `from` to `to` [rad/s²]:
    /// the chest's yaw is the mean of the feet's, the stance foot's fixed, so it is half the swing foot's,
    /// whose yaw follows [`ZmpWalk::swing`]'s minimum-jerk profile.
    fn chest_yaw_acceleration(&self, from: &Planar, to: &Planar, t: u32) -> f64 {
        let t_ss = f64::from(self.ss) * self.settings.control_period;
        let h = self.ground_progress(t);
        if !(0.0..=1.0).contains(&h) || t_ss <= 0.0 {
            return 0.0;
        }
        let s2 = 60.0 * h - 180.0 * h * h + 120.0 * h * h * h;
        let rate = 1.0 / ((1.0 - 2.0 * self.params.swing_flat) * t_ss);
        0.5 * wrap(to.yaw - from.yaw) * s2 * rate * rate
    }

    /// The progress of the swing foot's motion over the ground at single-support tick `t`: 0 to 1 over the
    /// middle `1 − 2 swing_flat` of the single support, outside it below 0 or above 1 (unclamped).
    fn ground_progress(&self, t: u32) -> f64 {
        let tau = f64::from(t) / f64::from(self.ss);
        let a = self.params.swing_flat;
        (tau - a) / (1.0 - 2.0 * a)
    }

    /// The swing foot's lift as a fraction of `foot_height` at the fraction `tau` of the single support: a rise
    /// to 1 at `swing_peak` (from at rest, `sin²`, or leaving at speed, [`ZmpParams::swing_lift_off`]), then a
    /// `sin²` descent landing at rest at `land` (≤ 1, [`ZmpWalk::land`]), 0 after it. The defaults (0.5, 0, 1) are
    /// `sin²(π τ)`.
    fn lift_profile(&self, tau: f64, land: f64) -> f64 {
        let peak = self.params.swing_peak;
        let quarter = |u: f64| (0.5 * PI * u.clamp(0.0, 1.0)).sin();
        if tau < peak {
            let r = quarter(tau / peak);
            let a = self.params.swing_lift_off;
            (1.0 - a) * r * r + a * r
        } else {
            let r = quarter((land - tau) / (land - peak));
            r * r
        }
    }

    /// The chest pose placing the whole-body COM (at `c.com_in_chest`) at `com_xy` and the cart's height, its
    /// heading the mean of the feet's, leaned by the torso pitch.
    fn chest_pose(
        &self,
        c: &Core,
        com_xy: (f64, f64),
        feet: &[IsometryMatrix3<f64>; 2],
    ) -> IsometryMatrix3<f64> {
        let yr = Planar::project(&feet[0]).yaw;
        let yl = Planar::project(&feet[1]).yaw;
        let yaw = wrap(yr + 0.5 * wrap(yl - yr));
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.params.torso_pitch);
        let off = rot * c.com_in_chest;
        IsometryMatrix3::from_parts(
            Translation3::new(
                com_xy.0 - off.x,
                com_xy.1 - off.y,
                self.params.com_height - off.z,
            ),
            rot,
        )
    }

    /// One control tick (`input.dt` must be the control period the preview gains were computed for).
    pub fn tick(
        &self,
        state: &mut ZmpState,
        input: &TickInput,
        out: &mut MotionOutput,
    ) -> Result<(), MotionError> {
        check_input(input.dt, &input.command)?;
        let dt = self.settings.control_period;
        if (input.dt - dt).abs() > 1e-6 * dt {
            return Err(MotionError::BadTimeStep {
                dt: input.dt,
                what: "the ZMP walk's preview gains are computed for the control period of its settings; tick at that period",
            });
        }
        let mut c = state.core;
        let still = c.blend.is_none() && c.mode == Mode::Standing;
        let rates = sensed_rates(
            &self.body,
            &self.settings,
            &mut c.gyro,
            still,
            c.mode == Mode::Standing,
            &input.sensors,
        )?;
        c.clock += dt;
        if let Some(mut b) = c.blend {
            b.elapsed += dt;
            let mut q = [0.0; NUM_JOINTS];
            b.goals(&self.ready, &mut q);
            c.blend = (!b.done()).then_some(b);
            finish_goals(&self.body, &q, &[0.0; NUM_JOINTS], out);
            self.blend_plan(&c, &mut state.frames, out)?;
            state.core = c;
            return Ok(());
        }
        let cmd = c.filter.update(&self.settings.command, &input.command, dt);
        let stopping = !cmd.walk && cmd.is_zero();
        // mode transitions at the start of the tick
        match c.mode {
            Mode::Standing if cmd.walk => {
                // the leading foot of the command swings first; the other one carries the robot
                let first_swing = if cmd.vy < 0.0 || (cmd.vy == 0.0 && cmd.yaw_rate < 0.0) {
                    Side::Right
                } else {
                    Side::Left
                };
                let (a, b) = (c.support, c.swing_from);
                let (sup, sw) = if a.side == first_swing {
                    (b, a)
                } else {
                    (a, b)
                };
                c.support = sup;
                c.swing_from = sw;
                self.commit_next(&mut c, &first_step(&cmd), false);
                c.mode = Mode::Starting(0);
            }
            Mode::Starting(t) => {
                // the first swing has not started: its landing follows the command in effect, as the later
                // steps' do (committed at the start command it was the filter's first tick: an in-place step,
                // and the second step then made up the whole first stride and landed late)
                if !c.final_step {
                    c.next = self.next_footprint(&c.support, &first_step(&cmd));
                }
                if t >= self.delay + self.shift {
                    c.mode = Mode::Stepping(0);
                }
            }
            Mode::Stepping(t) if t >= self.ss + self.ds => {
                // the swing foot has landed and taken the weight: it is the new stance foot
                c.swing_from = c.support;
                c.support = c.next;
                c.steps += 1;
                if c.final_step {
                    c.mode = Mode::Standing;
                    c.final_step = false;
                } else if self.commit_next(&mut c, &cmd, stopping) {
                    c.mode = Mode::Stepping(0);
                } else {
                    c.mode = Mode::Ending(0);
                }
            }
            Mode::Ending(t) if t >= self.shift => c.mode = Mode::Standing,
            _ => {}
        }
        // the ZMP reference over the horizon, and the cart's state now
        let mut segs = [Segment::hold((0.0, 0.0)); 2 * MAX_FUTURE + 4];
        let mut w = SegWriter {
            out: &mut segs,
            n: 0,
        };
        self.segments(&c, &cmd, stopping, &mut w);
        let ns = w.n;
        let [rx, ry] = &mut state.reference;
        ZmpWalk::fill_reference(&segs[..ns], rx, ry);
        // where the cart will be `com_lead` ticks from now along the reference, relative to now
        let mut com_xy = (c.cart[0].x[0], c.cart[1].x[0]);
        let mut led = (0.0, 0.0);
        if self.com_lead > 0 {
            let mut ahead = c.cart;
            for i in 0..self.com_lead as usize {
                for (axis, r) in [&*rx, &*ry].into_iter().enumerate() {
                    self.preview.step(&mut ahead[axis], &r[i..]);
                }
            }
            led = (ahead[0].x[0] - com_xy.0, ahead[1].x[0] - com_xy.1);
        }
        let zmp = Vector3::new(
            self.preview.zmp(&c.cart[0]),
            self.preview.zmp(&c.cart[1]),
            0.0,
        );
        let zmp_ref = Vector3::new(rx[0], ry[0], 0.0);
        // the feet now
        let mut feet_planar = [c.support.pose, c.swing_from.pose];
        let mut lift = 0.0;
        let mut phase = 0.0;
        if let Mode::Stepping(t) = c.mode {
            let step = self.ss + self.ds;
            phase = 0.5 * f64::from(t) / f64::from(step)
                + if c.next.side == Side::Right { 0.5 } else { 0.0 };
            if t < self.ss {
                let (p, z) = self.swing(&c.swing_from.pose, &c.next.pose, t);
                feet_planar[1] = p;
                lift = z;
            } else {
                feet_planar[1] = c.next.pose;
            }
        }
        let support = match c.mode {
            Mode::Stepping(t) if t < self.ss => match c.support.side {
                Side::Left => Support::Left,
                Side::Right => Support::Right,
            },
            _ => Support::Double,
        };
        // index by side: [right, left]
        let (si, wi) = (c.support.side as usize, other(c.support.side) as usize);
        let mut odom_from_sole = [IsometryMatrix3::identity(); 2];
        odom_from_sole[si] = feet_planar[0].to_iso();
        // the swing sole pitched toe up (about its own -y) in proportion to the lift and to how far forward
        // the step goes (its share of the largest step forward; none stepping back or in place)
        let forward = self.forward_share(&c);
        let toe_up = if self.params.foot_height > 0.0 {
            self.params.swing_toe_up * forward * lift / self.params.foot_height
        } else {
            0.0
        };
        odom_from_sole[wi] = Translation3::new(0.0, 0.0, lift)
            * feet_planar[1].to_iso()
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -toe_up);
        // the COM led sideways: across the chest's heading, the mean of the feet's (which turns smoothly)
        if self.com_lead > 0 {
            let (ya, yb) = (feet_planar[0].yaw, feet_planar[1].yaw);
            let (sin, cos) = wrap(ya + 0.5 * wrap(yb - ya)).sin_cos();
            let across = -sin * led.0 + cos * led.1;
            com_xy = (com_xy.0 - sin * across, com_xy.1 + cos * across);
        }
        // chest placed for the whole-body COM, refined with the new joint angles
        let mut q = c.q_ik;
        let mut soles = odom_from_sole;
        let mut odom_from_chest = IsometryMatrix3::identity();
        let mut legs = [crate::LegStatus::Ok; 2];
        for k in 0..COM_ITERATIONS.1 {
            odom_from_chest = self.chest_pose(&c, com_xy, &odom_from_sole);
            let inv = odom_from_chest.inverse();
            soles = [inv * odom_from_sole[0], inv * odom_from_sole[1]];
            legs = solve_legs(&self.body, self.settings.ik_policy, &mut soles, &mut q)?;
            // the right arm swings forward as the left foot leads, like the Darwin module's arms
            let left_ahead = soles[1].translation.x - soles[0].translation.x;
            let phi = self.params.arm_swing_gain * left_ahead / 2.0;
            set_posture(&self.body, &self.settings, &self.signs.arm, phi, &mut q);
            let com = self.body.com_in_chest(&q, &mut state.frames)?;
            let moved = (com - c.com_in_chest).norm();
            c.com_in_chest = com;
            if k + 1 >= COM_ITERATIONS.0 && moved < COM_TOLERANCE {
                break;
            }
        }
        let mut offsets = [0.0; NUM_JOINTS];
        c.compliance_in = (c.compliance_in + dt / COMPLIANCE_RAMP).min(1.0);
        if self.params.compliance.gain > 0.0 {
            let ss_side = match support {
                Support::Right => Some(Side::Right),
                Support::Left => Some(Side::Left),
                Support::Double => None,
            };
            let acc = (c.cart[0].x[2], c.cart[1].x[2]);
            self.add_compliance(
                &q,
                &state.frames,
                &odom_from_chest,
                &odom_from_sole,
                ss_side,
                (zmp.x, zmp.y),
                acc,
                c.compliance_in,
                &mut offsets,
            )?;
        }
        if self.params.compliance.yaw > 0.0
            && let (Mode::Stepping(t), Support::Left | Support::Right) = (c.mode, support)
        {
            // the stance hip yaw carries the body's yaw inertia as the swing turns the chest
            let side = c.support.side;
            let alpha = self.chest_yaw_acceleration(&c.swing_from.pose, &c.next.pose, t);
            let inertia = self.body.hip_yaw_inertia(side);
            let j = self.body.leg_joints(side)[0];
            // the servo's torque on its child (the leg) about +q; the body above gets the opposite
            let axis_up = self.body.joint_axis(j).z;
            let tau = -axis_up * inertia * alpha;
            offsets[j] +=
                c.compliance_in * self.params.compliance.yaw * tau / self.params.compliance.hip_yaw;
        }
        if let Some((fb, rl)) = rates {
            // the swing leg keeps only `swing_pitch` of the knee and ankle pitch terms
            let mut share = [1.0; 2];
            if support != Support::Double {
                share[other(c.support.side) as usize] = self.params.balance.swing_pitch;
            }
            add_balance_with_pitch_share(
                &self.body,
                &self.signs,
                &self.gains,
                fb,
                rl,
                share,
                &mut offsets,
            );
            // the chest's pitch (fb is the backward pitch rate), and the stance hip pitch against it
            let b = &self.params.balance;
            c.chest_pitch += -fb * dt - c.chest_pitch * dt / b.pitch_time;
            if b.hip_pitch > 0.0 {
                let offset = b.hip_pitch * forward * c.chest_pitch;
                for side in [Side::Right, Side::Left] {
                    if support == Support::Double || side == c.support.side {
                        let j = self.body.leg_joints(side)[2];
                        offsets[j] += self.signs.leg[side as usize][2] * offset;
                    }
                }
            }
        }
        finish_goals(&self.body, &q, &offsets, out);
        out.chest_from_sole = soles;
        out.odom_from_chest = odom_from_chest;
        out.odom_from_sole = [odom_from_chest * soles[0], odom_from_chest * soles[1]];
        out.com = (odom_from_chest * Point3::from(c.com_in_chest)).coords;
        out.zmp = zmp;
        out.zmp_ref = zmp_ref;
        out.legs = legs;
        out.time = c.clock;
        out.phase = phase;
        out.support = support;
        out.command = cmd;
        out.steps = c.steps;
        out.walking = c.mode != Mode::Standing;
        // advance: the cart one period, the mode's clock one tick
        for (axis, r) in [&*rx, &*ry].into_iter().enumerate() {
            self.preview.step(&mut c.cart[axis], r);
        }
        c.mode = match c.mode {
            Mode::Standing => Mode::Standing,
            Mode::Starting(t) => Mode::Starting(t + 1),
            Mode::Stepping(t) => Mode::Stepping(t + 1),
            Mode::Ending(t) => Mode::Ending(t + 1),
        };
        c.q_ik = q;
        state.core = c;
        Ok(())
    }

    /// Adds the compliance compensation to the leg offsets: the planned ground force (the weight and the
    /// cart's acceleration, `M (g + a)`) on the stance sole at the planned ZMP in single support, split between
    /// the soles by where the ZMP lies between their targets otherwise; the legs' own weight.
    #[allow(clippy::too_many_arguments)]
    fn add_compliance(
        &self,
        q: &[f64; NUM_JOINTS],
        frames: &[IsometryMatrix3<f64>],
        odom_from_chest: &IsometryMatrix3<f64>,
        odom_from_sole: &[IsometryMatrix3<f64>; 2],
        single: Option<Side>,
        zmp: (f64, f64),
        acc: (f64, f64),
        compliance_in: f64,
        offsets: &mut [f64; NUM_JOINTS],
    ) -> Result<(), MotionError> {
        const G: f64 = 9.80665;
        let chest_from_odom = odom_from_chest.inverse();
        let force = Vector3::new(acc.0, acc.1, G) * self.body.total_mass();
        let target = |s: usize| -> Vector3<f64> {
            let inward = if s == Side::Left as usize { -1.0 } else { 1.0 };
            (odom_from_sole[s] * Point3::new(self.params.zmp_x, inward * self.params.zmp_y, 0.0))
                .coords
        };
        let share_left = match single {
            Some(side) => {
                if side == Side::Left {
                    1.0
                } else {
                    0.0
                }
            }
            None => {
                let (r, l) = (target(0), target(1));
                let d = Vector3::new(l.x - r.x, l.y - r.y, 0.0);
                let n2 = d.norm_squared();
                if n2 > 1e-12 {
                    (Vector3::new(zmp.0 - r.x, zmp.1 - r.y, 0.0).dot(&d) / n2).clamp(0.0, 1.0)
                } else {
                    0.5
                }
            }
        };
        let mut grf = [(Vector3::zeros(), Vector3::zeros()); 2];
        for (s, share) in [(0, 1.0 - share_left), (1, share_left)] {
            let at = if single.is_some() {
                Vector3::new(zmp.0, zmp.1, 0.0)
            } else {
                target(s)
            };
            grf[s] = (
                chest_from_odom.rotation * (force * share),
                (chest_from_odom * Point3::from(at)).coords,
            );
        }
        let down = chest_from_odom.rotation * Vector3::new(0.0, 0.0, -1.0);
        let tau = self.body.leg_load_torques(q, frames, &down, &grf)?;
        self.params
            .compliance
            .add_offsets(&self.body, &tau, compliance_in, offsets);
        Ok(())
    }

    /// During the init blend: the plan is the forward kinematics of the goals, the feet where they stand.
    fn blend_plan(
        &self,
        c: &Core,
        frames: &mut [IsometryMatrix3<f64>],
        out: &mut MotionOutput,
    ) -> Result<(), MotionError> {
        let q = out.goals;
        out.chest_from_sole = self.body.chest_from_soles(&q)?;
        let right = if c.support.side == Side::Right {
            c.support
        } else {
            c.swing_from
        };
        let odom_from_chest = right.pose.to_iso() * out.chest_from_sole[0].inverse();
        let com = self.body.com_in_chest(&q, frames)?;
        out.odom_from_chest = odom_from_chest;
        out.odom_from_sole = [
            odom_from_chest * out.chest_from_sole[0],
            odom_from_chest * out.chest_from_sole[1],
        ];
        out.com = (odom_from_chest * Point3::from(com)).coords;
        out.zmp = Vector3::new(out.com.x, out.com.y, 0.0);
        out.zmp_ref = out.zmp;
        out.joint_offsets = [0.0; NUM_JOINTS];
        out.legs = [crate::LegStatus::Ok; 2];
        out.time = c.clock;
        out.phase = 0.0;
        out.support = Support::Double;
        out.walking = false;
        out.command = WalkCommand::default();
        out.steps = c.steps;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::{GYRO_CALIBRATION_WINDOW, SensorReading};

    /// A tick's input at the built-in control period.
    fn input(command: WalkCommand, sensors: SensorReading) -> TickInput {
        TickInput {
            dt: 0.008,
            command,
            sensors,
        }
    }

    fn walk_with(p: ZmpParams) -> ZmpWalk {
        ZmpWalk::new(
            Arc::new(BodyModel::builtin().unwrap()),
            p,
            WalkSettings::builtin(),
        )
        .unwrap()
    }

    /// The defaults are the symmetric `sin²(π τ)`; the built-in lift leaves the floor at `swing_lift_off`
    /// times the rise's mean speed, rises monotonically to exactly 1 at `swing_peak`, never beyond, and lands
    /// at rest.
    #[test]
    fn the_lift_profile_peaks_where_asked_leaves_at_speed_and_lands_at_rest() {
        let mut p = ZmpParams::builtin();
        p.swing_peak = 0.5;
        p.swing_lift_off = 0.0;
        let w = walk_with(p);
        for i in 0..=100 {
            let tau = f64::from(i) / 100.0;
            let s = (PI * tau).sin();
            assert!((w.lift_profile(tau, 1.0) - s * s).abs() < 1e-12, "{tau}");
        }
        for (peak, a) in [(0.5, 2.0), (0.6, 1.0), (0.4, 0.5)] {
            let mut p = ZmpParams::builtin();
            p.swing_peak = peak;
            p.swing_lift_off = a;
            let w = walk_with(p);
            let h = 1e-6;
            assert!(w.lift_profile(0.0, 1.0).abs() < 1e-15);
            assert!((w.lift_profile(peak, 1.0) - 1.0).abs() < 1e-12);
            // the rise's mean speed is 1 / peak (per unit of tau)
            let slope0 = w.lift_profile(h, 1.0) / h;
            let expect = a * 0.5 * PI / peak;
            assert!(
                (slope0 - expect).abs() < 1e-3 * expect.max(1.0),
                "{peak} {a}: {slope0}"
            );
            let slope1 = (w.lift_profile(1.0, 1.0) - w.lift_profile(1.0 - h, 1.0)) / h;
            assert!(slope1.abs() < 1e-4, "lands at {slope1}");
            let mut prev = 0.0;
            for i in 1..=1000 {
                let tau = f64::from(i) / 1000.0;
                let f = w.lift_profile(tau, 1.0);
                assert!(f <= 1.0 + 1e-12, "{peak} {a}: {f} at {tau}");
                if tau <= peak {
                    assert!(f >= prev - 1e-12, "{peak} {a}: falls at {tau}");
                } else {
                    assert!(f <= prev + 1e-12, "{peak} {a}: rises at {tau}");
                }
                prev = f;
            }
        }
    }

    /// `swing_land_lead`: a step without fore-aft travel ends its descent that share of the single support
    /// early, lands at rest there and stays on the floor; the lead shrinks with the fore-aft travel, to none
    /// at `max_step_forward`; the rise is untouched.
    #[test]
    fn the_swing_lands_early_on_steps_without_fore_aft_travel_only() {
        let p = ZmpParams::builtin();
        let lead = p.swing_land_lead;
        assert!(lead > 0.0);
        let w = walk_with(p.clone());
        let from = Planar::new(0.0, -0.065, 0.3);
        let (s, c) = from.yaw.sin_cos();
        let along =
            |d: f64, side: f64| Planar::new(d * c - side * s, -0.065 + d * s + side * c, 0.3);
        // sideways and turning: the whole lead
        for to in [along(0.0, -0.08), Planar::new(0.0, -0.065, 0.7)] {
            assert!((w.land(&from, &to) - (1.0 - lead)).abs() < 1e-12);
        }
        // half of the largest step's travel: half the lead; the largest and beyond: none
        let half = w.land(&from, &along(0.5 * p.max_step_forward, -0.03));
        assert!((half - (1.0 - 0.5 * lead)).abs() < 1e-12, "{half}");
        for d in [p.max_step_forward, -2.0 * p.max_step_forward] {
            assert_eq!(w.land(&from, &along(d, 0.0)), 1.0);
        }
        let land = 1.0 - lead;
        let h = 1e-6;
        assert!(w.lift_profile(land, land).abs() < 1e-15);
        let slope = (w.lift_profile(land, land) - w.lift_profile(land - h, land)) / h;
        assert!(slope.abs() < 1e-4, "lands at {slope}");
        for i in 0..=100 {
            let tau = land + (1.0 - land) * f64::from(i) / 100.0;
            assert_eq!(w.lift_profile(tau, land), 0.0, "{tau}");
        }
        for i in 0..=50 {
            let tau = p.swing_peak * f64::from(i) / 50.0;
            assert_eq!(w.lift_profile(tau, land), w.lift_profile(tau, 1.0));
        }
        // through the walk's own swing, a control period before the end: an in-place turning step's goal lower
        // than a full step's, which is the profile without the lead
        let t = w.ss - 1;
        let (_, turning) = w.swing(&from, &Planar::new(0.0, -0.065, 0.7), t);
        let (_, full) = w.swing(&from, &along(p.max_step_forward, 0.0), t);
        let tau = f64::from(t) / f64::from(w.ss);
        assert_eq!(full, p.foot_height * w.lift_profile(tau, 1.0));
        assert!(turning < 0.5 * full, "{turning} {full}");
        // validated: below 1 - swing_peak
        let mut q = p.clone();
        assert!(
            q.set_by_name("swing_land_lead", 1.0 - q.swing_peak)
                .is_err()
                && q == p
        );
        assert!(q.set_by_name("swing_land_lead", -0.01).is_err() && q == p);
    }

    /// The swing sole pitches toe up by `swing_toe_up` times its share of the lift and the step's share of the
    /// largest step forward, and stays level stepping back.
    #[test]
    fn the_swing_sole_pitches_toe_up_with_the_lift_on_forward_steps_only() {
        let w = walk_with(ZmpParams::builtin());
        let p = w.params().clone();
        assert!(p.swing_toe_up > 0.0);
        for (vx, share) in [(0.3, 0.3 * w.step_time() / p.max_step_forward), (-0.1, 0.0)] {
            let input = input(WalkCommand::walk(vx, 0.0, 0.0), SensorReading::default());
            let mut s = w.new_state();
            let mut out = MotionOutput::default();
            let mut top = 0.0f64;
            for k in 0..800 {
                w.tick(&mut s, &input, &mut out).unwrap();
                // past the command's acceleration limit: the steps are the steady ones
                if k < 300 {
                    continue;
                }
                let i = match out.support {
                    Support::Right => 1,
                    Support::Left => 0,
                    Support::Double => continue,
                };
                let sole = &out.odom_from_sole[i];
                let x = sole.rotation * Vector3::x();
                let pitch = x.z.atan2(x.xy().norm());
                let lift = sole.translation.z / p.foot_height;
                let expect = p.swing_toe_up * share.min(1.0) * lift;
                assert!(
                    (pitch - expect).abs() < 1e-6,
                    "{vx}: pitch {pitch} at lift {lift}"
                );
                top = top.max(pitch);
            }
            assert!(
                share == 0.0 || top > 0.9 * p.swing_toe_up * share.min(1.0),
                "{vx}: {top}"
            );
        }
    }

    /// Standing before the gyro is calibrated the walk applies no balance feedback (a reading off the nominal
    /// centre is not a rate yet); once the calibration has measured the zero-rate counts, a rate against them
    /// moves the goals; walking uncalibrated uses the nominal centre.
    #[test]
    fn no_balance_feedback_standing_before_the_gyro_is_calibrated() {
        let w = walk_with(ZmpParams::builtin());
        let stand =
            |raw: Option<[u16; 3]>| input(WalkCommand::default(), SensorReading { gyro_raw: raw });
        let (mut s, mut none) = (w.new_state(), w.new_state());
        let (mut a, mut b) = (MotionOutput::default(), MotionOutput::default());
        // a zero-rate offset of 18 and -12 counts, as a gyro with a bias reads standing still
        let biased = Some([530, 500, 512]);
        for k in 0..GYRO_CALIBRATION_WINDOW {
            w.tick(&mut s, &stand(biased), &mut a).unwrap();
            w.tick(&mut none, &stand(None), &mut b).unwrap();
            assert_eq!(a.goals, b.goals, "tick {k}");
        }
        assert_eq!(s.gyro_center(), Some([530.0, 500.0, 512.0]));
        // the same counts are no rate now; 10 counts more of pitch rate move the knees and ankles
        w.tick(&mut s, &stand(biased), &mut a).unwrap();
        w.tick(&mut none, &stand(None), &mut b).unwrap();
        assert_eq!(a.goals, b.goals);
        w.tick(&mut s, &stand(Some([540, 500, 512])), &mut a)
            .unwrap();
        w.tick(&mut none, &stand(None), &mut b).unwrap();
        let knee = w.body().leg_joints(Side::Right)[3];
        assert!((a.goals[knee] - b.goals[knee]).abs() > 1e-3);
        // walking without a calibration: the nominal centre, 18 counts of pitch rate
        let mut u = w.new_state();
        let walk = TickInput {
            command: WalkCommand::walk(0.2, 0.0, 0.0),
            ..stand(biased)
        };
        w.tick(&mut u, &walk, &mut a).unwrap();
        assert!(u.is_walking() && u.gyro_center().is_none());
        assert!(
            a.joint_offsets[knee].abs() > 1e-3,
            "{}",
            a.joint_offsets[knee]
        );
    }

    /// The foot a support stands on alone, if one.
    fn stance_side(support: Support) -> Option<Side> {
        match support {
            Support::Right => Some(Side::Right),
            Support::Left => Some(Side::Left),
            Support::Double => None,
        }
    }

    /// The built-in walk with `edit` applied to its parameters, its gyro centre given (512 counts): balance
    /// feedback from the first tick.
    fn calibrated_walk(edit: impl FnOnce(&mut ZmpParams)) -> ZmpWalk {
        let mut settings = WalkSettings::builtin();
        settings.gyro_center = Some([512.0; 3]);
        let mut p = ZmpParams::builtin();
        edit(&mut p);
        ZmpWalk::new(Arc::new(BodyModel::builtin().unwrap()), p, settings).unwrap()
    }

    /// With `balance.swing_pitch = 0` the swing leg loses exactly its knee and ankle pitch feedback in single
    /// support; the stance leg, the roll terms and double support keep theirs.
    #[test]
    fn swing_pitch_takes_the_pitch_feedback_off_the_swing_leg_only() {
        let walk = |w: f64| calibrated_walk(|p| p.balance.swing_pitch = w);
        let (all, stance) = (walk(1.0), walk(0.0));
        // a constant pitch and roll rate
        let gyro = SensorReading {
            gyro_raw: Some([530, 500, 512]),
        };
        let input = input(WalkCommand::walk(0.2, 0.0, 0.0), gyro);
        let (mut sa, mut sb) = (all.new_state(), stance.new_state());
        let (mut a, mut b) = (MotionOutput::default(), MotionOutput::default());
        let (mut single, mut double) = (0, 0);
        for _ in 0..400 {
            all.tick(&mut sa, &input, &mut a).unwrap();
            stance.tick(&mut sb, &input, &mut b).unwrap();
            assert_eq!(a.support, b.support);
            let swing = stance_side(a.support).map(other);
            for side in [Side::Right, Side::Left] {
                for (k, &j) in all.body().leg_joints(side).iter().enumerate() {
                    let d = b.joint_offsets[j] - a.joint_offsets[j];
                    if swing == Some(side) && (k == 3 || k == 4) {
                        assert!(d.abs() > 1e-4, "{side:?} joint {k}: {d}");
                        single += 1;
                    } else {
                        assert!(d.abs() < 1e-12, "{side:?} joint {k}: {d}");
                        double += (swing.is_none()) as usize;
                    }
                }
            }
        }
        assert!(single > 100 && double > 100, "{single} {double}");
    }

    /// `balance.hip_pitch`: the gyro's pitch rate, integrated with the leak of `balance.pitch_time`, offsets
    /// the stance hip pitch (both hips in double support) by the step's forward share of it, and nothing else;
    /// stepping sideways it offsets nothing.
    #[test]
    fn the_stance_hip_pitch_counters_the_sensed_chest_pitch_on_forward_steps_only() {
        let walk = |g: f64| {
            calibrated_walk(|p| {
                p.balance.hip_pitch = g;
                p.balance.pitch_time = 0.5;
            })
        };
        let (on, off) = (walk(1.0), walk(0.0));
        let raw = [530, 500, 512];
        // the chest's forward pitch rate these counts read
        let rate = on.body().gyro().chest_rate(&raw, &[512.0; 3]).y;
        assert!(rate.abs() > 0.1, "{rate}");
        for (command, forward) in [
            (WalkCommand::walk(0.3, 0.0, 0.0), true),
            (WalkCommand::walk(0.0, 0.1, 0.0), false),
        ] {
            let input = input(
                command,
                SensorReading {
                    gyro_raw: Some(raw),
                },
            );
            let (mut sa, mut sb) = (on.new_state(), off.new_state());
            let (mut a, mut b) = (MotionOutput::default(), MotionOutput::default());
            let (mut pitch, mut full) = (0.0, 0);
            for tick in 0..400 {
                on.tick(&mut sa, &input, &mut a).unwrap();
                off.tick(&mut sb, &input, &mut b).unwrap();
                pitch += rate * 0.008 - pitch * 0.008 / 0.5;
                assert_eq!(a.support, b.support);
                let stance = stance_side(a.support);
                for side in [Side::Right, Side::Left] {
                    let sign = on.signs.leg[side as usize][2];
                    for (k, &j) in on.body().leg_joints(side).iter().enumerate() {
                        let d = a.joint_offsets[j] - b.joint_offsets[j];
                        if k != 2 || !forward || stance.is_some_and(|s| s != side) {
                            assert!(d.abs() < 1e-12, "tick {tick} {side:?} joint {k}: {d}");
                            continue;
                        }
                        // a share in [0, 1] of the integral, of its sign
                        let share = sign * d / pitch;
                        assert!(
                            (-1e-9..=1.0 + 1e-9).contains(&share),
                            "tick {tick}: {share}"
                        );
                        full += (share > 1.0 - 1e-9) as usize;
                    }
                }
            }
            // the leak bounds the integral of a constant rate (a residual zero-rate offset) at rate x time
            assert!((pitch - rate * 0.5).abs() < 1e-3 * rate.abs(), "{pitch}");
            assert_eq!(full > 100, forward, "{full}");
        }
    }

    /// `compliance.yaw`: in single support the stance hip yaw goal gets `yaw · I α / K` against the chest's planned
    /// yaw acceleration `α`, which the planned chest yaw itself shows (its second difference over the ticks),
    /// and nothing else changes; walking straight nothing at all.
    #[test]
    fn the_stance_hip_yaw_carries_the_chest_yaw_acceleration_of_turning_steps() {
        let walk = |y: f64| {
            let mut p = ZmpParams::builtin();
            p.compliance.yaw = y;
            walk_with(p)
        };
        let (on, off) = (walk(1.0), walk(0.0));
        let inertia = on.body().hip_yaw_inertia(Side::Right);
        assert!((inertia - on.body().hip_yaw_inertia(Side::Left)).abs() < 0.01 * inertia);
        // a 6.6 kg robot: its chest, head and arms, and the other leg 0.13 m from the axis
        assert!((0.03..0.15).contains(&inertia), "{inertia}");
        let k = on.params().compliance.hip_yaw;
        for (command, turning) in [
            (WalkCommand::walk(0.0, 0.0, 0.5), true),
            (WalkCommand::walk(0.3, 0.0, 0.0), false),
        ] {
            let input = input(command, SensorReading::default());
            let (mut sa, mut sb) = (on.new_state(), off.new_state());
            let (mut a, mut b) = (MotionOutput::default(), MotionOutput::default());
            let yaw_of = |o: &MotionOutput| {
                let r = o.odom_from_chest.rotation.matrix();
                r[(1, 0)].atan2(r[(0, 0)])
            };
            let mut yaws = Vec::new();
            let mut expected = Vec::new();
            let mut largest: f64 = 0.0;
            for tick in 0..400 {
                on.tick(&mut sa, &input, &mut a).unwrap();
                off.tick(&mut sb, &input, &mut b).unwrap();
                assert_eq!(yaw_of(&a), yaw_of(&b), "the plan is the same");
                yaws.push(yaw_of(&a));
                let stance = stance_side(a.support);
                let mut hip_yaw = None;
                for side in [Side::Right, Side::Left] {
                    for (n, &j) in on.body().leg_joints(side).iter().enumerate() {
                        let d = a.joint_offsets[j] - b.joint_offsets[j];
                        if n == 0 && stance == Some(side) {
                            hip_yaw = Some((d, on.body().joint_axis(j).z));
                        } else {
                            assert!(d.abs() < 1e-15, "tick {tick} {side:?} joint {n}: {d}");
                        }
                    }
                }
                // the offset read back as the chest's yaw acceleration it answers
                expected.push(hip_yaw.map(|(d, up)| -d * k / (inertia * up)));
                if let Some((d, _)) = hip_yaw {
                    largest = largest.max(d.abs());
                    if !turning {
                        assert!(d.abs() < 1e-15, "tick {tick}: {d}");
                    }
                }
            }
            if !turning {
                continue;
            }
            // 0.5 rad/s in place: the chest turns 0.2 rad over the middle 0.26 s of each single support, at up to
            // 0.2 x 5.77 / 0.256^2 = 18 rad/s^2; the offset peaks near I x 18 / K = 0.026 rad
            assert!(largest > 0.01, "{largest}");
            // against the second difference of the planned chest yaw (centred: the offset's tick is the middle one)
            let mut compared = 0;
            for t in 1..yaws.len() - 1 {
                // inside a swing's yaw motion (the minimum-jerk profile's ends fall between ticks)
                let inside = |x: Option<f64>| x.is_some_and(|v| v != 0.0);
                if let (Some(e), true, true) = (
                    expected[t],
                    inside(expected[t - 1]),
                    inside(expected[t + 1]),
                ) {
                    let fd = (wrap(yaws[t + 1] - yaws[t]) - wrap(yaws[t] - yaws[t - 1]))
                        / (0.008 * 0.008);
                    assert!(
                        (fd - e).abs() < 0.05 * e.abs().max(2.0),
                        "tick {t}: {fd} against {e}"
                    );
                    compared += 1;
                }
            }
            assert!(compared > 100, "{compared}");
        }
    }

    /// With `com_lead` the centre of mass is placed sideways where it is `com_lead` later without it (under a
    /// steady command the cart's prediction is exact), fore and aft where it is now, and the feet keep their
    /// timing.
    #[test]
    fn com_lead_places_the_com_where_the_cart_will_be_and_keeps_the_steps() {
        let mut p = ZmpParams::builtin();
        p.com_lead = 0.0;
        let now = walk_with(p.clone());
        p.com_lead = 0.024;
        let ahead = walk_with(p);
        let d = 3;
        // no turn: the body heads along +x, sideways is y
        let input = input(WalkCommand::walk(0.3, 0.05, 0.0), SensorReading::default());
        let run = |w: &ZmpWalk| {
            let mut s = w.new_state();
            let mut out = MotionOutput::default();
            (0..600)
                .map(|_| {
                    w.tick(&mut s, &input, &mut out).unwrap();
                    (out.com, out.support, out.odom_from_sole)
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (run(&now), run(&ahead));
        let (mut worst, mut moved) = (0.0f64, 0.0f64);
        for k in 0..a.len() - d {
            assert_eq!(a[k].1, b[k].1, "tick {k}: the support changed");
            for side in 0..2 {
                let e = (a[k].2[side].translation.vector - b[k].2[side].translation.vector).norm();
                assert!(e < 1e-9, "tick {k}: sole {side} moved by {e} m");
            }
            worst = worst
                .max((b[k].0.y - a[k + d].0.y).abs())
                .max((b[k].0.x - a[k].0.x).abs());
            moved = moved.max((b[k].0.y - a[k].0.y).abs());
        }
        assert!(
            worst < 2e-4,
            "the led COM is {worst} m from the later one (sideways) or this one"
        );
        assert!(moved > 5e-3, "the lead moved the COM by only {moved} m");
    }

    /// The first step is planned from the command in effect when its swing starts (the filter has ramped up
    /// over the start's delay and weight shift), with none of the command's sideways opening and half its turn;
    /// the second step is the command's whole step. Committed at the start command, the first step was the
    /// filter's first tick (in place) and the second made up the whole first stride.
    #[test]
    fn the_first_step_follows_the_command_in_effect_when_its_swing_starts() {
        let w = walk_with(ZmpParams::builtin());
        let command = WalkCommand::walk(0.2, 0.05, 0.3);
        let input = input(command, SensorReading::default());
        let mut s = w.new_state();
        let mut out = MotionOutput::default();
        let mut steps = Vec::new();
        let mut last = None;
        for _ in 0..1000 {
            w.tick(&mut s, &input, &mut out).unwrap();
            let c = &s.core;
            // a step starts where the stepping clock begins again
            if let Mode::Stepping(t) = c.mode {
                if last.is_none_or(|l| t < l) {
                    steps.push((c.support, c.next, c.filter.current));
                }
                last = Some(t);
            }
            if steps.len() == 2 {
                break;
            }
        }
        assert_eq!(steps.len(), 2, "two steps started");
        let (support, first, cmd) = steps[0];
        // by the first swing the filter has reached the command
        assert!(
            (cmd.vx - 0.2).abs() < 1e-9 && (cmd.yaw_rate - 0.3).abs() < 1e-9,
            "{cmd:?}"
        );
        let mut want = cmd;
        want.vy = 0.0;
        want.yaw_rate *= 0.5;
        assert_eq!(first, w.next_footprint(&support, &want));
        // the left foot leads the leftward, counter-clockwise command: it swings first, forward, turned by
        // half the command's step turn, at the nominal separation
        assert_eq!(first.side, Side::Left);
        let rel = support.pose.relative(&first.pose);
        let ideal = w.next_footprint(&support, &cmd);
        let full_turn = wrap(ideal.pose.yaw - support.pose.yaw);
        assert!(rel.x > 0.05, "{rel:?}");
        assert!(
            (rel.yaw - 0.5 * full_turn).abs() < 1e-9,
            "{rel:?} against {full_turn}"
        );
        assert!((rel.y - w.params().foot_separation).abs() < 0.02, "{rel:?}");
        // the second step: the command's own
        let (support2, second, cmd2) = steps[1];
        assert_eq!(second, w.next_footprint(&support2, &cmd2));
    }

    /// Every step the planner makes from a command lies in the ellipsoid of the largest steps, and a command
    /// inside it is taken as it is.
    #[test]
    fn combined_steps_stay_inside_the_ellipsoid_of_the_largest_steps() {
        let w = ZmpWalk::new(
            Arc::new(BodyModel::builtin().unwrap()),
            ZmpParams::builtin(),
            WalkSettings::builtin(),
        )
        .unwrap();
        let p = w.params().clone();
        let t = w.step_time();
        let body = Planar::new(0.3, -0.2, 0.4);
        let mut beyond = 0;
        for (vx, vy, wz) in [
            (0.4, 0.15, 0.6),
            (-0.2, -0.15, -0.6),
            (0.3, 0.0, 0.5),
            (0.0, 0.2, 0.0),
            (0.05, 0.02, 0.1),
        ] {
            let cmd = WalkCommand::walk(vx, vy, wz);
            for side in [Side::Right, Side::Left] {
                let f = w.footprint(side, body);
                let n = w.next_footprint(&f, &cmd);
                // the step in the frame of the body pose it was placed from
                let d = f.body.relative(&n.body);
                let max_x = if d.x >= 0.0 {
                    p.max_step_forward
                } else {
                    p.max_step_backward
                };
                let e = (d.x / max_x).powi(2)
                    + (d.y / p.max_step_side).powi(2)
                    + (d.yaw / p.max_step_turn).powi(2);
                assert!(e <= 1.0 + 1e-9, "{cmd:?} from {side:?}: step {d:?}, {e}");
                let asked = (vx * t / max_x).powi(2)
                    + (2.0 * vy * t / p.max_step_side).powi(2)
                    + (2.0 * wz * t / p.max_step_turn).powi(2);
                if asked > 1.0 {
                    beyond += 1;
                } else {
                    assert!((d.x - vx * t).abs() < 1e-12, "{cmd:?}: {d:?}");
                }
            }
        }
        assert!(beyond >= 4, "no command beyond the ellipsoid: a weak test");
    }
}
