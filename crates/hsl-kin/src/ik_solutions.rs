//! The result of a closed-form IK solve: every branch, flagged inside/outside the joint limits.

use std::f64::consts::{PI, TAU};

use crate::error::KinError;
use crate::real::Real;

/// One solution branch of a closed-form IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkBranch<const N: usize> {
    /// Servo angles of the chain's joints, chest outwards [rad]. Each is in (-pi, pi], or shifted by 2 pi into
    /// the joint's range when that makes it valid.
    pub q: [f64; N],
    /// Whether every angle is within its joint limits.
    pub within_limits: bool,
    /// Largest limit violation over the joints, 0 when `within_limits` [rad].
    pub violation: f64,
    /// Index of the joint with the largest violation (0 when none) [1].
    pub worst_joint: u8,
}

impl<const N: usize> IkBranch<N> {
    const EMPTY: IkBranch<N> = IkBranch {
        q: [0.0; N],
        within_limits: false,
        violation: 0.0,
        worst_joint: 0,
    };

    /// Sum of squared angle differences to `q_ref`, each wrapped into [-pi, pi] [rad^2].
    pub fn distance_sq(&self, q_ref: &[f64; N]) -> f64 {
        let mut s = 0.0;
        for i in 0..N {
            let d = wrap(self.q[i] - q_ref[i]);
            s += d * d;
        }
        s
    }
}

/// All branches found by a closed-form IK, at most `B`, for a chain of `N` joints.
///
/// A branch appears once per sign choice even when two branches coincide (e.g. the straight knee gives the
/// same angles for knee + and knee -).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolutions<const N: usize, const B: usize> {
    branches: [IkBranch<N>; B],
    len: usize,
}

/// Leg IK result: up to 8 branches of 6 angles (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll).
pub type LegSolutions = IkSolutions<6, 8>;
/// Arm IK result: up to 4 branches of 3 angles (shoulder pitch, shoulder roll, elbow).
pub type ArmSolutions = IkSolutions<3, 4>;
/// Head look-at result: up to 2 branches of 2 angles (pan, tilt).
pub type HeadSolutions = IkSolutions<2, 2>;

impl<const N: usize, const B: usize> Default for IkSolutions<N, B> {
    fn default() -> Self {
        IkSolutions {
            branches: [IkBranch::EMPTY; B],
            len: 0,
        }
    }
}

impl<const N: usize, const B: usize> IkSolutions<N, B> {
    #[inline(always)]
    pub(crate) fn push(&mut self, b: IkBranch<N>) {
        if self.len < B {
            self.branches[self.len] = b;
            self.len += 1;
        }
    }

    /// All `B` slots, the unused ones included (which must be the empty branch).
    #[cfg(test)]
    pub(crate) fn slots(&self) -> &[IkBranch<N>; B] {
        &self.branches
    }
    /// The branches found.
    pub fn branches(&self) -> &[IkBranch<N>] {
        &self.branches[..self.len]
    }
    /// Number of branches found.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether no branch was found (never the case for an `Ok` result of a solver).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Whether any branch is within the joint limits.
    pub fn any_within_limits(&self) -> bool {
        self.branches().iter().any(|b| b.within_limits)
    }
    /// The within-limits branch nearest to `q_ref` (wrapped angle distance), if any.
    pub fn nearest(&self, q_ref: &[f64; N]) -> Option<&IkBranch<N>> {
        let mut best: Option<(&IkBranch<N>, f64)> = None;
        for b in self.branches().iter().filter(|b| b.within_limits) {
            let d = b.distance_sq(q_ref);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((b, d));
            }
        }
        best.map(|(b, _)| b)
    }
    /// The branch nearest to `q_ref` ignoring the limits (None only when empty).
    pub fn nearest_any(&self, q_ref: &[f64; N]) -> Option<&IkBranch<N>> {
        let mut best: Option<(&IkBranch<N>, f64)> = None;
        for b in self.branches() {
            let d = b.distance_sq(q_ref);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((b, d));
            }
        }
        best.map(|(b, _)| b)
    }
    /// The least-violating branch (smallest `violation`).
    pub fn least_violating(&self) -> Option<&IkBranch<N>> {
        let mut best: Option<&IkBranch<N>> = None;
        for b in self.branches() {
            if best.is_none_or(|x| b.violation < x.violation) {
                best = Some(b);
            }
        }
        best
    }
}

/// Wraps an angle into (-pi, pi] [rad]; exact for |x| < 5 pi (the range the solvers produce).
#[inline(always)]
pub(crate) fn wrap(mut x: f64) -> f64 {
    if x > PI {
        x -= TAU;
        if x > PI {
            x -= TAU;
        }
    } else if x <= -PI {
        x += TAU;
        if x <= -PI {
            x += TAU;
        }
    }
    x
}

/// Per-joint data the solvers need to turn a D-H angle into a servo angle and check its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointMap {
    pub offset: f64,
    pub sign: f64,
    pub lower: f64,
    pub upper: f64,
    /// Whether a wrapped angle may need a -2 pi shift into range (only if lower <= -pi).
    pub shift_down: bool,
    /// Whether a wrapped angle may need a +2 pi shift into range (only if upper >= pi).
    pub shift_up: bool,
}

impl JointMap {
    /// -(sign * offset), the constant of the servo angle `theta * sign + neg_sign_offset` when sign is +-1.
    pub(crate) fn neg_sign_offset(&self) -> f64 {
        -(self.sign * self.offset)
    }

    pub(crate) fn of(j: &crate::dh_chain::DhJoint) -> JointMap {
        JointMap {
            offset: j.theta_offset,
            sign: j.sign,
            lower: j.lower,
            upper: j.upper,
            shift_down: j.lower <= -PI,
            shift_up: j.upper >= PI,
        }
    }
}

/// Per-lane joint data for converting a whole block of D-H angles at once, joint-major (lane = joint * B +
/// branch, `B = L / N`), so that the per-branch reductions over the joints are vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LaneMaps<const L: usize> {
    offset: [f64; L],
    sign: [f64; L],
    /// -(sign * offset): with sign +-1 (`short_wrap`), `theta * sign + neg_sign_offset` is the servo angle in
    /// one multiply-add (the product is exact, so fused or not it is the same value).
    neg_sign_offset: [f64; L],
    lower: [f64; L],
    upper: [f64; L],
    /// lower + 2 pi and upper - 2 pi: a wrapped angle above `upper` moves down if it stays >= lower, etc.
    lower_up: [f64; L],
    upper_down: [f64; L],
    /// Whether any joint's range reaches +-pi (else the 2 pi shift into range never applies and is skipped).
    shift: bool,
    /// Whether every |offset| <= pi/2 and sign = +-1: then D-H angles within [-2 pi, 2 pi] wrap in one step.
    short_wrap: bool,
}

impl<const L: usize> LaneMaps<L> {
    /// Whether any joint's range reaches +-pi (then a wrapped angle may be shifted by 2 pi into range).
    pub(crate) fn shift(&self) -> bool {
        self.shift
    }
    /// Whether D-H angles within [-2 pi, 2 pi] wrap in one step (every |offset| <= pi/2, sign +-1).
    pub(crate) fn short_wrap(&self) -> bool {
        self.short_wrap
    }
    pub(crate) fn new<const N: usize>(maps: &[JointMap; N]) -> Self {
        let b = L / N;
        let f = |g: &dyn Fn(&JointMap) -> f64| std::array::from_fn(|l| g(&maps[l / b]));
        LaneMaps {
            offset: f(&|m| m.offset),
            sign: f(&|m| m.sign),
            neg_sign_offset: f(&|m| m.neg_sign_offset()),
            lower: f(&|m| m.lower),
            upper: f(&|m| m.upper),
            lower_up: f(&|m| m.lower + TAU),
            upper_down: f(&|m| m.upper - TAU),
            shift: maps.iter().any(|m| m.shift_down || m.shift_up),
            short_wrap: maps
                .iter()
                .all(|m| m.offset.abs() <= std::f64::consts::FRAC_PI_2 && m.sign.abs() == 1.0),
        }
    }
}

/// The `B` candidate branches of a solve as joint-major lanes (lane = joint * B + branch): servo angles `q`
/// [rad], limit excess `ex` per joint (> 0 outside the limits) [rad], and which branches exist (`keep`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BranchLanes<const L: usize, const B: usize> {
    pub q: [f64; L],
    pub ex: [f64; L],
    pub keep: [bool; B],
    /// Whether every `q` is in (-pi, pi] (no 2 pi shift into a range past +-pi was possible).
    pub wrapped: bool,
}

/// All `B` candidate branches from joint-major D-H angles in one vectorisable pass (selects only). `L` must be
/// `B * N`; every `theta` must be within [-2 pi, 2 pi]. Same angles as [`branch_from_theta`] per branch.
#[inline(always)]
pub(crate) fn lanes_from_theta<const B: usize, const L: usize>(
    theta: &[f64; L],
    lanes: &LaneMaps<L>,
    keep: &[bool; B],
    out: &mut BranchLanes<L, B>,
) {
    let q = &mut out.q;
    for l in 0..L {
        let k = ServoConsts {
            sign: lanes.sign[l],
            offset: lanes.offset[l],
            neg_sign_offset: lanes.neg_sign_offset[l],
            lower: lanes.lower[l],
            upper: lanes.upper[l],
            lower_up: lanes.lower_up[l],
            upper_down: lanes.upper_down[l],
        };
        q[l] = servo_angle(theta[l], &k, lanes.short_wrap, lanes.shift);
    }
    for l in 0..L {
        out.ex[l] = (lanes.lower[l] - q[l]).max(q[l] - lanes.upper[l]);
    }
    out.keep = *keep;
    out.wrapped = !lanes.shift;
}

/// One joint's constants for [`servo_angle`], in lanes of `T`: its D-H sign and offset, -(sign * offset), its
/// limits, and lower + 2 pi, upper - 2 pi.
pub(crate) struct ServoConsts<T> {
    pub sign: T,
    pub offset: T,
    pub neg_sign_offset: T,
    pub lower: T,
    pub upper: T,
    pub lower_up: T,
    pub upper_down: T,
}

impl<T: Real> ServoConsts<T> {
    /// The constants of joint `m` in every lane.
    #[inline(always)]
    pub(crate) fn of(m: &JointMap) -> ServoConsts<T> {
        let c = T::splat;
        ServoConsts {
            sign: c(m.sign),
            offset: c(m.offset),
            neg_sign_offset: c(m.neg_sign_offset()),
            lower: c(m.lower),
            upper: c(m.upper),
            lower_up: c(m.lower + TAU),
            upper_down: c(m.upper - TAU),
        }
    }
}

/// The servo angle of a D-H angle `theta` (every lane within [-2 pi, 2 pi]) of the joint `k`: wrapped into (-pi,
/// pi] and, with `shift` (a range reaching +-pi), moved by 2 pi into the range where that makes it valid. With
/// `short_wrap` (sign +-1, |offset| <= pi/2) the angle is `theta * sign - sign * offset` in one multiply-add (the
/// product is exact) within (-3 pi, 3 pi), where one step wraps it and x - 2 pi > -pi when x > pi, so both tests
/// are made on x; otherwise `sign * (theta - offset)` wrapped in up to two steps each way. The one conversion of
/// the leg's per-target stages (portable and SIMD) and of its batch kernel.
#[inline(always)]
pub(crate) fn servo_angle<T: Real>(
    theta: T,
    k: &ServoConsts<T>,
    short_wrap: bool,
    shift: bool,
) -> T {
    let c = T::splat;
    let mut v = if short_wrap {
        let x = theta.mul_add(k.sign, k.neg_sign_offset);
        let (down, up) = (x.gt(c(PI)), x.le(c(-PI)));
        T::select(down | up, x + T::select(down, c(-TAU), c(TAU)), x)
    } else {
        wrap_lanes_4(k.sign * (theta - k.offset))
    };
    if shift {
        v = T::select(v.gt(k.upper) & v.ge(k.lower_up), v - c(TAU), v);
        v = T::select(v.lt(k.lower) & v.le(k.upper_down), v + c(TAU), v);
    }
    v
}

/// `wrap` into (-pi, pi] with selects, for any angle the solver produces (two steps each way).
#[inline(always)]
pub(crate) fn wrap_lanes_4<T: Real>(x: T) -> T {
    let c = T::splat;
    let mut v = T::select(x.gt(c(PI)), x - c(TAU), x);
    v = T::select(v.gt(c(PI)), v - c(TAU), v);
    v = T::select(v.le(c(-PI)), v + c(TAU), v);
    T::select(v.le(c(-PI)), v + c(TAU), v)
}

impl<const L: usize, const B: usize> BranchLanes<L, B> {
    /// All zero, no branch.
    pub(crate) const EMPTY: Self = BranchLanes {
        q: [0.0; L],
        ex: [0.0; L],
        keep: [false; B],
        wrapped: true,
    };

    /// Largest limit violation of every branch (0 when within) and its joint, first joint on ties [rad]: a
    /// vertical pass over the joint-major lanes.
    #[inline(always)]
    fn violations<const N: usize>(&self) -> ([f64; B], [u64; B]) {
        let mut violation = [0.0; B];
        let mut worst = [0u64; B];
        for i in 0..N {
            for b in 0..B {
                let e = self.ex[i * B + b];
                let gt = e > violation[b];
                violation[b] = if gt { e } else { violation[b] };
                worst[b] = if gt { i as u64 } else { worst[b] };
            }
        }
        (violation, worst)
    }

    /// Writes the kept branches into `out` (which must be empty).
    #[inline(always)]
    pub(crate) fn fill<const N: usize>(&self, out: &mut IkSolutions<N, B>) {
        let (violation, worst) = self.violations::<N>();
        for b in 0..B {
            if !self.keep[b] {
                continue;
            }
            let br = &mut out.branches[out.len];
            for i in 0..N {
                br.q[i] = self.q[i * B + b];
            }
            br.within_limits = violation[b] <= 0.0;
            br.violation = violation[b];
            br.worst_joint = worst[b] as u8;
            out.len += 1;
        }
    }

    /// The kept branches as an [`IkSolutions`].
    #[inline(always)]
    pub(crate) fn solutions<const N: usize>(&self) -> IkSolutions<N, B> {
        let mut out = IkSolutions::<N, B>::default();
        self.fill(&mut out);
        out
    }
}

/// Builds a branch from D-H angles: q = sign * (theta - offset), wrapped, shifted by 2 pi into range if that helps.
#[inline(always)]
pub(crate) fn branch_from_theta<const N: usize>(
    theta: [f64; N],
    maps: &[JointMap; N],
) -> IkBranch<N> {
    let mut q = [0.0; N];
    let mut violation = 0.0;
    let mut worst = 0u8;
    for i in 0..N {
        let m = &maps[i];
        let mut v = wrap(m.sign * (theta[i] - m.offset));
        if m.shift_down && v > m.upper && v - TAU >= m.lower {
            v -= TAU;
        } else if m.shift_up && v < m.lower && v + TAU <= m.upper {
            v += TAU;
        }
        q[i] = v;
        let ex = (m.lower - v).max(v - m.upper);
        if ex > violation {
            violation = ex;
            worst = i as u8;
        }
    }
    IkBranch {
        q,
        within_limits: violation <= 0.0,
        violation,
        worst_joint: worst,
    }
}

/// Picks the nearest within-limits branch, or reports the least-violating one as `OutsideLimits`.
pub(crate) fn pick_nearest<const N: usize, const B: usize>(
    sols: &IkSolutions<N, B>,
    q_ref: &[f64; N],
    chain: &crate::dh_chain::DhChain,
) -> Result<[f64; N], KinError> {
    if let Some(b) = sols.nearest(q_ref) {
        return Ok(b.q);
    }
    match sols.least_violating() {
        Some(b) => {
            let j = &chain.joints()[b.worst_joint as usize];
            let v = b.q[b.worst_joint as usize];
            let limit = if v < j.lower { j.lower } else { j.upper };
            Err(KinError::OutsideLimits {
                chain: chain.name().to_string(),
                joint: j.name.clone(),
                value: v,
                limit,
                by: b.violation,
            })
        }
        None => Err(KinError::Singular {
            chain: chain.name().to_string(),
            which: "no branch",
        }),
    }
}

/// Status of one row of a batched IK call (a `u8` for the Python binding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum IkStatus {
    /// Solved: the output row is the within-limits branch nearest the reference.
    #[default]
    Ok = 0,
    /// Solutions exist but none is within the joint limits; the output row is the least-violating branch.
    OutsideLimits = 1,
    /// Target outside the workspace; the output row is zeros.
    Unreachable = 2,
    /// Singular target; the output row is zeros.
    Singular = 3,
    /// NaN or infinite input; the output row is zeros.
    NonFinite = 4,
    /// The target matrix is not a rigid transform; the output row is zeros.
    NotRigid = 5,
}

impl IkStatus {
    /// The status of a code written by a batch kernel (codes above 5 never occur; they map to `NotRigid`).
    pub(crate) fn from_code(c: u8) -> IkStatus {
        match c {
            0 => IkStatus::Ok,
            1 => IkStatus::OutsideLimits,
            2 => IkStatus::Unreachable,
            3 => IkStatus::Singular,
            4 => IkStatus::NonFinite,
            _ => IkStatus::NotRigid,
        }
    }
}

/// Why a raw solve failed, before names are attached (no allocation; the batched API maps it to [`IkStatus`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RawFail {
    NonFinite(&'static str),
    NotRigid { deviation: f64, det: f64 },
    Unreachable { which: &'static str, by: f64 },
    Singular(&'static str),
}

impl RawFail {
    pub(crate) fn status(&self) -> IkStatus {
        match self {
            RawFail::NonFinite(_) => IkStatus::NonFinite,
            RawFail::NotRigid { .. } => IkStatus::NotRigid,
            RawFail::Unreachable { .. } => IkStatus::Unreachable,
            RawFail::Singular(_) => IkStatus::Singular,
        }
    }
    pub(crate) fn into_error(self, chain: &str) -> KinError {
        let chain = chain.to_string();
        match self {
            RawFail::NonFinite(which) => KinError::NonFinite { chain, which },
            RawFail::NotRigid { deviation, det } => KinError::NotRigid {
                chain,
                deviation,
                det,
            },
            RawFail::Unreachable { which, by } => KinError::Unreachable { chain, which, by },
            RawFail::Singular(which) => KinError::Singular { chain, which },
        }
    }
}

impl From<crate::pose::InputError> for RawFail {
    fn from(e: crate::pose::InputError) -> Self {
        match e {
            crate::pose::InputError::NonFinite => RawFail::NonFinite("target pose"),
            crate::pose::InputError::NotRigid { deviation, det } => {
                RawFail::NotRigid { deviation, det }
            }
        }
    }
}

/// Writes the batch output row for one solve.
#[inline(always)]
pub(crate) fn batch_row<const N: usize, const B: usize>(
    r: Result<IkSolutions<N, B>, RawFail>,
    q_ref: &[f64; N],
    out: &mut [f64; N],
) -> IkStatus {
    match r {
        Ok(s) => {
            if let Some(b) = s.nearest(q_ref) {
                *out = b.q;
                IkStatus::Ok
            } else if let Some(b) = s.least_violating() {
                *out = b.q;
                IkStatus::OutsideLimits
            } else {
                *out = [0.0; N];
                IkStatus::Singular
            }
        }
        Err(e) => {
            *out = [0.0; N];
            e.status()
        }
    }
}

/// A flat batch over rows: `targets` (N, I), `q_refs` one reference (K values) or one per row (N, K), `out`
/// (N, K), `status` (N,) as `u8` codes; each row is `solve`d and reduced by [`batch_row`]. `what` names the
/// targets, out and references buffers in a [`KinError::BadLength`].
pub(crate) fn flat_batch<const I: usize, const K: usize, const B: usize>(
    targets: &[f64],
    q_refs: &[f64],
    out: &mut [f64],
    status: &mut [u8],
    what: [&'static str; 3],
    solve: impl Fn(&[f64; I]) -> Result<IkSolutions<K, B>, RawFail>,
) -> Result<(), KinError> {
    let n = status.len();
    let bad = |what, expected, got| {
        Err(KinError::BadLength {
            what,
            expected,
            got,
        })
    };
    if targets.len() != I * n {
        return bad(what[0], I * n, targets.len());
    }
    if out.len() != K * n {
        return bad(what[1], K * n, out.len());
    }
    if q_refs.len() != K && q_refs.len() != K * n {
        return bad(what[2], K * n, q_refs.len());
    }
    let one = q_refs.len() == K;
    for (k, ((t, o), s)) in targets
        .chunks_exact(I)
        .zip(out.chunks_exact_mut(K))
        .zip(status.iter_mut())
        .enumerate()
    {
        let t: &[f64; I] = t.try_into().expect("chunk of I");
        let o: &mut [f64; K] = o.try_into().expect("chunk of K");
        let r = if one { 0 } else { k };
        let q_ref: &[f64; K] = q_refs[K * r..K * r + K].try_into().expect("K values");
        *s = batch_row(solve(t), q_ref, o) as u8;
    }
    Ok(())
}

/// A SIMD lane type the per-target leg solve runs its branch stage on: `LANES` of the 8 branches per vector.
pub(crate) trait BranchVec: crate::real::Real {
    /// Lanes per vector (4 or 8).
    const LANES: usize;
    /// The vector of `a[0..LANES]`.
    fn load(a: &[f64]) -> Self;
    /// Stores the vector into `a[0..LANES]`.
    fn store(self, a: &mut [f64]);
    /// The vector `[a[i]; LANES]`.
    #[inline(always)]
    fn bcast(a: &[f64; 8], i: usize) -> Self {
        Self::splat(a[i])
    }
    /// A constant lane mask: lane l set iff bit l of `bits`.
    fn mask_bits(bits: u8) -> Self::Mask;
}

/// The servo angles of the 8 leg branches (vectors of `T::LANES` branches, `K` per joint: joint-major as in
/// [`BranchLanes`]), their largest limit excess (0 when within) and its joint (first on ties, as
/// `worst_codes[joint]`; code 0 must be joint 0's): the operations of [`lanes_from_theta`] and
/// `BranchLanes::violations`, lane for lane, on the D-H angles `theta`.
#[inline(always)]
pub(crate) fn convert_branch_lanes<T: BranchVec, const K: usize>(
    theta: &[[T; K]; 6],
    lanes: &LaneMaps<48>,
    worst_codes: &[f64; 6],
) -> ([[T; K]; 6], [T; K], [T; K]) {
    let c = T::splat;
    let mut q = [[c(0.0); K]; 6];
    let mut viol = [c(0.0); K];
    let mut worst = [c(0.0); K];
    for j in 0..6 {
        for g in 0..K {
            let l = 8 * j + g * T::LANES;
            let k = ServoConsts {
                sign: T::load(&lanes.sign[l..]),
                offset: T::load(&lanes.offset[l..]),
                neg_sign_offset: T::load(&lanes.neg_sign_offset[l..]),
                lower: T::load(&lanes.lower[l..]),
                upper: T::load(&lanes.upper[l..]),
                lower_up: T::load(&lanes.lower_up[l..]),
                upper_down: T::load(&lanes.upper_down[l..]),
            };
            let v = servo_angle(theta[j][g], &k, lanes.short_wrap, lanes.shift);
            let (lower, upper) = (k.lower, k.upper);
            q[j][g] = v;
            // `f64::max` of the scalar pass: the limits are finite (checked by `DhChain::new`) and `v` is finite
            // or NaN, so the two differ at most in the sign of a zero, and neither a zero nor a NaN is > the
            // violation below
            let e = (lower - v).max_sel(v - upper);
            worst[g] = T::select(e.gt(viol[g]), c(worst_codes[j]), worst[g]);
            viol[g] = e.max_sel(viol[g]);
        }
    }
    (q, viol, worst)
}

/// Which of the 8 leg branches exist, from the regularity of the two knee-sign solves (branches 0, 1, 6, 7 come
/// from the first, 2..6 from the second; see `LegFront::SRC`).
#[inline(always)]
pub(crate) fn leg_keep_bits(valid: [bool; 2]) -> u8 {
    (if valid[0] { 0b1100_0011 } else { 0 }) | (if valid[1] { 0b0011_1100 } else { 0 })
}

#[cfg(target_arch = "x86_64")]
mod branch_simd {
    use super::{BranchVec, IkBranch, IkSolutions, LegSolutions};
    use crate::real::avx2::{F4, M4, transpose};
    use crate::real::avx512::{F8, M8};
    use std::arch::x86_64::*;

    // SAFETY (every `unsafe` block below without its own comment): the intrinsics need AVX2 or AVX-512F, which
    // the CPU has whenever an F4 or F8 exists (see their documentation); they touch no memory except through the
    // given references.

    impl BranchVec for F4 {
        const LANES: usize = 4;
        #[inline(always)]
        fn load(a: &[f64]) -> F4 {
            let a: &[f64; 4] = a[..4].try_into().expect("4 values");
            unsafe { F4(_mm256_loadu_pd(a.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, a: &mut [f64]) {
            let a: &mut [f64; 4] = (&mut a[..4]).try_into().expect("4 values");
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn mask_bits(bits: u8) -> M4 {
            let m = |l: u8| -(((bits >> l) & 1) as i64);
            unsafe {
                M4(_mm256_castsi256_pd(_mm256_setr_epi64x(
                    m(0),
                    m(1),
                    m(2),
                    m(3),
                )))
            }
        }
    }

    impl BranchVec for F8 {
        const LANES: usize = 8;
        #[inline(always)]
        fn load(a: &[f64]) -> F8 {
            let a: &[f64; 8] = a[..8].try_into().expect("8 values");
            unsafe { F8(_mm512_loadu_pd(a.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, a: &mut [f64]) {
            let a: &mut [f64; 8] = (&mut a[..8]).try_into().expect("8 values");
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn mask_bits(bits: u8) -> M8 {
            M8(bits)
        }
    }

    /// Whether an `IkBranch<6>` is one 64-byte row `[q0 .. q5, violation, (worst_joint, within_limits bytes)]` and
    /// `LegSolutions` its 8 branches followed by the length (the layouts rustc gives them; checked at compile time,
    /// the fills below fall back to writing field by field otherwise).
    const ROW_LAYOUT: bool = size_of::<IkBranch<6>>() == 64
        && std::mem::offset_of!(IkBranch<6>, q) == 0
        && std::mem::offset_of!(IkBranch<6>, violation) == 48
        && std::mem::offset_of!(IkBranch<6>, worst_joint) >= 56
        && std::mem::offset_of!(IkBranch<6>, within_limits) >= 56
        && std::mem::offset_of!(LegSolutions, branches) == 0;
    /// The bit shifts of `worst_joint` and `within_limits` in the last 8 bytes of a row (when `ROW_LAYOUT`).
    const WORST_SHIFT: u32 = if ROW_LAYOUT {
        8 * (std::mem::offset_of!(IkBranch<6>, worst_joint) as u32 - 56)
    } else {
        0
    };
    /// The worst-joint codes of [`super::convert_branch_lanes`] for these fills: the bit patterns of the row's
    /// last 8 bytes holding the joint (so that no conversion is needed).
    pub(crate) const WORST_CODES: [f64; 6] = {
        let mut c = [0.0; 6];
        let mut j = 0;
        while j < 6 {
            c[j] = f64::from_bits((j as u64) << WORST_SHIFT);
            j += 1;
        }
        c
    };
    const WITHIN_BIT: i64 = if ROW_LAYOUT {
        1 << (8 * (std::mem::offset_of!(IkBranch<6>, within_limits) - 56))
    } else {
        0
    };

    /// The kept branches (bits of `keep`, at least one) of the converted lanes, in branch order, every other slot
    /// the empty branch, as `BranchLanes::fill` writes them (AVX-512 lanes). Built as a value, so that it is
    /// stored straight into its destination (no zeroing first, no copy): each branch one 64-byte row.
    #[inline(always)]
    pub(crate) fn fill_f8(q: &[[F8; 1]; 6], viol: F8, worst: F8, keep: u8) -> LegSolutions {
        if !ROW_LAYOUT {
            return fill_f8_fields(q, viol, worst, keep);
        }
        unsafe {
            let len = keep.count_ones() as usize;
            // the last 8 bytes of each row: worst joint and within-limits flag (of the kept branches)
            let within = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(viol.0, _mm512_setzero_pd()) & keep;
            let w = _mm512_castpd_si512(worst.0);
            let w = _mm512_mask_or_epi64(w, within, w, _mm512_set1_epi64(WITHIN_BIT));
            let mut r = [
                q[0][0].0,
                q[1][0].0,
                q[2][0].0,
                q[3][0].0,
                q[4][0].0,
                q[5][0].0,
                viol.0,
                _mm512_castsi512_pd(w),
            ];
            if keep != 0xff {
                // the kept branches to the front, zeros behind (the empty branch)
                for v in &mut r {
                    *v = _mm512_maskz_compress_pd(keep, *v);
                }
            }
            // 8 x 8 transpose: row k = (r0[k], .., r7[k])
            let t0 = _mm512_unpacklo_pd(r[0], r[1]); // rows 0 2 4 6 of r0, r1
            let t1 = _mm512_unpackhi_pd(r[0], r[1]); // rows 1 3 5 7
            let t2 = _mm512_unpacklo_pd(r[2], r[3]);
            let t3 = _mm512_unpackhi_pd(r[2], r[3]);
            let t4 = _mm512_unpacklo_pd(r[4], r[5]);
            let t5 = _mm512_unpackhi_pd(r[4], r[5]);
            let t6 = _mm512_unpacklo_pd(r[6], r[7]);
            let t7 = _mm512_unpackhi_pd(r[6], r[7]);
            // 128-bit blocks (0, 2) and (1, 3) of each pair: r0..r3 of rows (0, 4), (2, 6); r4..r7 likewise
            let u04 = _mm512_shuffle_f64x2::<0b10_00_10_00>(t0, t2);
            let u26 = _mm512_shuffle_f64x2::<0b11_01_11_01>(t0, t2);
            let u15 = _mm512_shuffle_f64x2::<0b10_00_10_00>(t1, t3);
            let u37 = _mm512_shuffle_f64x2::<0b11_01_11_01>(t1, t3);
            let v04 = _mm512_shuffle_f64x2::<0b10_00_10_00>(t4, t6);
            let v26 = _mm512_shuffle_f64x2::<0b11_01_11_01>(t4, t6);
            let v15 = _mm512_shuffle_f64x2::<0b10_00_10_00>(t5, t7);
            let v37 = _mm512_shuffle_f64x2::<0b11_01_11_01>(t5, t7);
            let rows = [
                _mm512_shuffle_f64x2::<0b10_00_10_00>(u04, v04),
                _mm512_shuffle_f64x2::<0b10_00_10_00>(u15, v15),
                _mm512_shuffle_f64x2::<0b10_00_10_00>(u26, v26),
                _mm512_shuffle_f64x2::<0b10_00_10_00>(u37, v37),
                _mm512_shuffle_f64x2::<0b11_01_11_01>(u04, v04),
                _mm512_shuffle_f64x2::<0b11_01_11_01>(u15, v15),
                _mm512_shuffle_f64x2::<0b11_01_11_01>(u26, v26),
                _mm512_shuffle_f64x2::<0b11_01_11_01>(u37, v37),
            ];
            // SAFETY: `ROW_LAYOUT`: 8 rows of 64 bytes are the 8 branches, the flag byte is 0 or 1.
            let branches: [IkBranch<6>; 8] = std::mem::transmute(rows);
            IkSolutions { branches, len }
        }
    }

    /// [`fill_f8`] writing field by field (for another layout of `IkBranch`).
    #[inline(always)]
    fn fill_f8_fields(q: &[[F8; 1]; 6], viol: F8, worst: F8, keep: u8) -> LegSolutions {
        let mut qa = [[0.0; 8]; 6];
        let (mut va, mut wa) = ([0.0; 8], [0.0; 8]);
        for j in 0..6 {
            q[j][0].store(&mut qa[j]);
        }
        viol.store(&mut va);
        worst.store(&mut wa);
        fill_fields(&qa, &va, &wa, keep)
    }

    /// [`fill_f8`] on AVX2 lanes (branches 0..4 and 4..8 per joint).
    #[inline(always)]
    pub(crate) fn fill_f4(
        q: &[[F4; 2]; 6],
        viol: [F4; 2],
        worst: [F4; 2],
        keep: u8,
    ) -> LegSolutions {
        if !ROW_LAYOUT || keep != 0xff {
            // (never taken in practice: the two knee signs are regular together)
            return fill_f4_fields(q, viol, worst, keep);
        }
        unsafe {
            let z = _mm256_setzero_pd();
            let mut rows = [[z; 2]; 8];
            for h in 0..2 {
                // the last 8 bytes of each row: worst joint and within-limits flag
                let within = _mm256_cmp_pd::<_CMP_LE_OQ>(viol[h].0, z);
                let w = _mm256_castpd_si256(worst[h].0);
                let flag =
                    _mm256_and_si256(_mm256_castpd_si256(within), _mm256_set1_epi64x(WITHIN_BIT));
                let w = _mm256_castsi256_pd(_mm256_or_si256(w, flag));
                let a = transpose(q[0][h].0, q[1][h].0, q[2][h].0, q[3][h].0);
                let b = transpose(q[4][h].0, q[5][h].0, viol[h].0, w);
                for k in 0..4 {
                    rows[4 * h + k] = [a[k].0, b[k].0];
                }
            }
            // SAFETY: `ROW_LAYOUT`: 8 rows of 64 bytes are the 8 branches, the flag byte is 0 or 1.
            let branches: [IkBranch<6>; 8] = std::mem::transmute(rows);
            IkSolutions { branches, len: 8 }
        }
    }

    /// [`fill_f4`] writing field by field (for another layout of `IkBranch`).
    #[inline(always)]
    fn fill_f4_fields(q: &[[F4; 2]; 6], viol: [F4; 2], worst: [F4; 2], keep: u8) -> LegSolutions {
        let mut qa = [[0.0; 8]; 6];
        let (mut va, mut wa) = ([0.0; 8], [0.0; 8]);
        for h in 0..2 {
            for j in 0..6 {
                q[j][h].store(&mut qa[j][4 * h..]);
            }
            viol[h].store(&mut va[4 * h..]);
            worst[h].store(&mut wa[4 * h..]);
        }
        fill_fields(&qa, &va, &wa, keep)
    }

    /// The kept branches (bits of `keep`) of the lanes stored as arrays (angles per joint, violation, worst
    /// joint per branch), in branch order, field by field: the fills' fallback.
    #[inline(always)]
    fn fill_fields(qa: &[[f64; 8]; 6], va: &[f64; 8], wa: &[f64; 8], keep: u8) -> LegSolutions {
        let mut out = IkSolutions::<6, 8>::default();
        for k in 0..8 {
            if (keep >> k) & 1 != 0 {
                out.push(IkBranch {
                    q: std::array::from_fn(|j| qa[j][k]),
                    within_limits: va[k] <= 0.0,
                    violation: va[k],
                    worst_joint: (wa[k].to_bits() >> WORST_SHIFT) as u8,
                });
            }
        }
        out
    }
}
#[cfg(target_arch = "x86_64")]
pub(crate) use branch_simd::{WORST_CODES, fill_f4, fill_f8};
