//! Closed-form 6-DOF leg IK: the sole pose in the chest frame → up to 8 branches.
//!
//! Derivation (D-H angles θ1..θ6 of hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll). With the
//! chain's base and tool removed, `M = A1 A2 A3 A4 A5 A6`, the hip axes meeting in the origin and the ankle axes
//! in the origin of frame 6. The hip seen from frame 6 is `h6 = -R_Mᵀ p_M`, and d² = |h6|² fixes the knee by the
//! law of cosines: with `aa = (l1+l2)² − d²` and `bb = d² − (l1−l2)²` (d² clamped into that band, whose width
//! `aa + bb = 4 l1 l2` is a constant), sin φ = 2√(aa·bb) / 4l1l2 and cos φ = (bb − aa) / 4l1l2, so the knee is
//! one square root and one atan2. The hip lies in the x-y plane of frame 5, which fixes the ankle roll up to π
//! (`θ6 = atan2(−h6y, h6x)` or `+π`), then the ankle pitch is the planar angle between the hip in frame 5 and
//! the thigh-tibia triangle. The rest, `R03 = R_M R36ᵀ`, is a Z-X-Z-X-Z Euler set with two solutions
//! (θ1, θ2, θ3) and (θ1 + π, −θ2, θ3 + π); its yaw and roll come from the third column of R03, which does not
//! depend on the knee sign. Flipping the ankle roll by π together with the knee sign reflects the ankle
//! triangle, which gives that branch's ankle pitch and hip angles by arithmetic from the other knee sign's:
//! 8 atan2 and 3 square roots per solve of all 8 branches, no division before the atan2. Only atan2 arguments
//! whose angle does not depend on their scale are left unnormalised; the ankle and hip pitch arguments are
//! each one multiply-add in the knee's sine ([`LegIk::pitch_factors`]), so the knee's square root is the only
//! one that the last atan2 arguments wait for.
//!
//! The closed form is written once, generic over [`Real`] ([`LegIk::front`]): the per-target solver runs it
//! on `f64` up to its 8 atan2 ([`LegIk::front_args`]), which it then evaluates as one SIMD vector (the 8
//! branches x 6 joints of its branch stage being 6 vectors of 8), the batch kernel (`leg_batch`) on blocks of
//! 4 to 16 targets, one per SIMD lane, bit for bit alike.

use nalgebra::IsometryMatrix3;

use crate::build::Build;
use crate::dh_chain::DhChain;
use crate::error::KinError;
use crate::ik_solutions::{
    BranchLanes, BranchVec, IkStatus, JointMap, LaneMaps, LegSolutions, RawFail, batch_row,
    convert_branch_lanes, lanes_from_theta, leg_keep_bits, pick_nearest,
};
#[cfg(target_arch = "x86_64")]
use crate::ik_solutions::{WORST_CODES, fill_f4, fill_f8};
use crate::leg_batch::{Arith, Refs};
use crate::pose::RawPose;
use crate::real::Real;

/// A target pose as the caller gave it (checked inside the solver's SIMD builds), or one already checked.
#[derive(Clone, Copy)]
enum PoseIn<'a> {
    Iso(&'a IsometryMatrix3<f64>),
    RowMajor(&'a [f64; 16]),
    Checked(&'a RawPose),
}

/// The 8 branches x 6 joints of one leg solve as joint-major lanes.
type LegLanes = BranchLanes<48, 8>;
use crate::structure::{check_half_pi, check_zero, inverse_raw};

#[cfg(target_arch = "x86_64")]
mod front_avx2;

/// Targets farther than the leg length by more than this are unreachable; closer ones are clamped [m].
pub const REACH_TOLERANCE: f64 = 1e-10;
/// The reach tolerance of the f32 batch kernel ([`LegIk::solve_batch_flat_f32`]), which resolves the hip-ankle
/// distance to about 1e-7 m [m].
pub const REACH_TOLERANCE_F32: f64 = 1e-6;
/// Below this (in m for distances, 1 for sines) a target counts as singular [m or 1].
pub const SINGULAR_TOLERANCE: f64 = 1e-9;

/// Closed-form IK of one leg chain (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll).
#[derive(Debug, Clone)]
pub struct LegIk {
    chain: DhChain,
    base_from_chest: RawPose,
    /// Whether `base_from_chest` has the identity rotation (then composing with it is a translation).
    base_is_translation: bool,
    tool_inv: RawPose,
    /// `base_from_chest * x * tool_inv` as axis moves, when it is one (see [`AnkleAxes`]).
    axes: Option<AnkleAxes>,
    /// Thigh D-H length a4 [m].
    a4: f64,
    /// Tibia D-H length a5 [m].
    a5: f64,
    /// l1 + l2, |l1 - l2| [m], their squares [m^2], and 1 / (4 l1 l2) [1/m^2] (l = |a4|, |a5|).
    sum: f64,
    diff: f64,
    sum2: f64,
    diff2: f64,
    inv_4l1l2: f64,
    /// Squared distances beyond which the target is unreachable: (sum + tol)^2, (diff - tol)^2 (or -1) [m^2].
    far2: f64,
    near2: f64,
    /// The same for the f32 kernel, with [`REACH_TOLERANCE_F32`] [m^2].
    far2_f32: f64,
    near2_f32: f64,
    s2: f64,
    s3: f64,
    s6: f64,
    /// Per-joint D-H to servo conversion and limits.
    pub(crate) maps: [JointMap; 6],
    /// The joint maps broadcast to the 8 branches x 6 joints of one solve.
    lanes: LaneMaps<48>,
    /// Which build of the solver and the batch kernel runs (AVX-512: the 8 branches of a solve, or 8 rows of a
    /// batch, per instruction; AVX2: 4).
    build: Build,
}

impl LegIk {
    /// A solver for `chain`; fails with [`KinError::UnsupportedChain`] unless the chain has the structure the
    /// closed form assumes: 6 joints, three hip axes meeting in one point (α1 = 0, α2, α3 = ±π/2, no a or d),
    /// knee and ankle pitch parallel (α4 = α5 = 0, a4, a5 ≠ 0, d = 0), ankle roll α6 = ±π/2 with a6 = d6 = 0.
    pub fn new(chain: &DhChain) -> Result<LegIk, KinError> {
        let j = chain.joints();
        let name = chain.name();
        if j.len() != 6 {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: format!("{} joints, need 6", j.len()),
            });
        }
        check_zero(name, &j[0].name, "alpha", j[0].alpha)?;
        for (k, jj) in j.iter().enumerate() {
            check_zero(name, &jj.name, "d", jj.d)?;
            if k != 3 && k != 4 {
                check_zero(name, &jj.name, "a", jj.a)?;
            }
        }
        let s2 = check_half_pi(name, &j[1].name, j[1].alpha)?;
        let s3 = check_half_pi(name, &j[2].name, j[2].alpha)?;
        check_zero(name, &j[3].name, "alpha", j[3].alpha)?;
        check_zero(name, &j[4].name, "alpha", j[4].alpha)?;
        let s6 = check_half_pi(name, &j[5].name, j[5].alpha)?;
        if j[3].a.abs() < 1e-6 || j[4].a.abs() < 1e-6 {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: "thigh or tibia length a = 0".into(),
            });
        }
        let maps = [0, 1, 2, 3, 4, 5].map(|k| JointMap::of(&j[k]));
        let (l1, l2) = (j[3].a.abs(), j[4].a.abs());
        let (sum, diff) = (l1 + l2, (l1 - l2).abs());
        Ok(LegIk {
            sum,
            diff,
            sum2: sum * sum,
            diff2: diff * diff,
            inv_4l1l2: 1.0 / (4.0 * l1 * l2),
            far2: (sum + REACH_TOLERANCE) * (sum + REACH_TOLERANCE),
            near2: if diff > REACH_TOLERANCE {
                (diff - REACH_TOLERANCE) * (diff - REACH_TOLERANCE)
            } else {
                -1.0
            },
            far2_f32: (sum + REACH_TOLERANCE_F32) * (sum + REACH_TOLERANCE_F32),
            near2_f32: if diff > REACH_TOLERANCE_F32 {
                (diff - REACH_TOLERANCE_F32) * (diff - REACH_TOLERANCE_F32)
            } else {
                -1.0
            },
            chain: chain.clone(),
            base_from_chest: inverse_raw(chain.base()),
            base_is_translation: *chain.base().rotation.matrix() == nalgebra::Matrix3::identity(),
            tool_inv: inverse_raw(chain.tool()),
            axes: AnkleAxes::of(&inverse_raw(chain.base()), &inverse_raw(chain.tool())),
            a4: j[3].a,
            a5: j[4].a,
            s2,
            s3,
            s6,
            maps,
            lanes: LaneMaps::new(&maps),
            build: Build::detect(),
        })
    }

    /// The chain this solver inverts.
    pub fn chain(&self) -> &DhChain {
        &self.chain
    }

    /// Every branch for the sole pose `chest_from_sole`.
    pub fn solve(&self, chest_from_sole: &IsometryMatrix3<f64>) -> Result<LegSolutions, KinError> {
        self.solve_checked(PoseIn::Iso(chest_from_sole))
    }

    /// Every branch for a sole pose given as a row-major homogeneous 4x4 matrix.
    pub fn solve_rowmajor(&self, chest_from_sole: &[f64; 16]) -> Result<LegSolutions, KinError> {
        self.solve_checked(PoseIn::RowMajor(chest_from_sole))
    }

    /// [`LegIk::solve`] including the input check, in the best build the CPU runs (see [`LegIk::solve_with`]).
    #[inline]
    fn solve_checked(&self, t: PoseIn<'_>) -> Result<LegSolutions, KinError> {
        self.solve_with(t, |e| e.into_error(self.chain.name()))
    }

    /// The input check (unless already done) and the solve, failures mapped by `err`: in the AVX-512 build (the 8
    /// atan2 and the branch stage 8 lanes wide), the AVX2+FMA build (4 lanes wide) or the portable one, whichever
    /// the CPU runs (detected once in [`LegIk::new`]). The whole result, error included, is built inside the
    /// build, as a value: it is written straight into the caller's memory, with no zeroing first and no copy.
    #[inline]
    fn solve_with<E>(
        &self,
        t: PoseIn<'_>,
        err: impl FnOnce(RawFail) -> E,
    ) -> Result<LegSolutions, E> {
        #[cfg(target_arch = "x86_64")]
        {
            if self.build.avx512() {
                // SAFETY: the AVX-512 build is chosen only if the running CPU supports AVX-512F/VL, AVX2 and
                // FMA (checked in `new`).
                return unsafe { self.solve_avx512(t, err) };
            }
            if self.build.avx2() {
                // SAFETY: the AVX2 build is chosen only if the running CPU supports AVX2 and FMA (`new`).
                return unsafe { self.solve_avx2(t, err) };
            }
        }
        match self.front_checked(t) {
            Ok((a, keep)) => Ok(self.finish_portable(&a, keep)),
            Err(e) => Err(err(e)),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn solve_avx512<E>(
        &self,
        t: PoseIn<'_>,
        err: impl FnOnce(RawFail) -> E,
    ) -> Result<LegSolutions, E> {
        use crate::real::avx512::F8;
        use std::arch::x86_64::*;
        // SAFETY: AVX2 and FMA (this function's features).
        match unsafe { self.front_checked_avx2(t) } {
            Ok((a, keep)) => {
                let join = |v: [__m256d; 2]| {
                    F8(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(v[0]), v[1]))
                };
                let ang = crate::fast_math::atan2_1div(join(a.ys), join(a.xs));
                let mut ang8 = [0.0; 8];
                ang.store(&mut ang8);
                Ok(self.finish_f8(&ang8, keep))
            }
            Err(e) => Err(err(e)),
        }
    }

    /// The AVX-512 build's branch stage: the kept branches (bits of `keep`) from the 8 atan2 results `ang8`.
    /// Only for functions compiled with AVX-512F, AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn finish_f8(&self, ang8: &[f64; 8], keep: u8) -> LegSolutions {
        use crate::real::avx512::F8;
        let theta = branch_theta::<F8, 1>(ang8);
        let (q, viol, worst) = convert_branch_lanes(&theta, &self.lanes, &WORST_CODES);
        fill_f8(&q, viol[0], worst[0], keep)
    }

    /// The AVX2 build's branch stage (see [`LegIk::finish_f8`]). Only for functions compiled with AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn finish_f4(&self, ang8: &[f64; 8], keep: u8) -> LegSolutions {
        use crate::real::avx2::F4;
        let theta = branch_theta::<F4, 2>(ang8);
        let (q, viol, worst) = convert_branch_lanes(&theta, &self.lanes, &WORST_CODES);
        fill_f4(&q, viol, worst, keep)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn solve_avx2<E>(
        &self,
        t: PoseIn<'_>,
        err: impl FnOnce(RawFail) -> E,
    ) -> Result<LegSolutions, E> {
        use crate::real::avx2::F4;
        // SAFETY: AVX2 and FMA (this function's features).
        match unsafe { self.front_checked_avx2(t) } {
            Ok((a, keep)) => {
                let lo = crate::fast_math::atan2_1div(F4(a.ys[0]), F4(a.xs[0]));
                let hi = crate::fast_math::atan2_1div(F4(a.ys[1]), F4(a.xs[1]));
                let mut ang8 = [0.0; 8];
                lo.store(&mut ang8);
                hi.store(&mut ang8[4..]);
                Ok(self.finish_f4(&ang8, keep))
            }
            Err(e) => Err(err(e)),
        }
    }

    /// The portable build's branch stage (the reference the SIMD builds match bit for bit): the 8 atan2 one by
    /// one, then every branch through [`LegFront::branch`], [`lanes_from_theta`] and `BranchLanes::fill`.
    #[inline(always)]
    fn finish_portable(&self, a: &LegArgs<f64>, keep: u8) -> LegSolutions {
        self.finish_portable_ang(&f64::atan2_8(&a.ys, &a.xs), keep)
    }

    /// [`LegIk::finish_portable`] after the atan2 (results `ang`).
    #[inline(always)]
    fn finish_portable_ang(&self, ang: &[f64; 8], keep: u8) -> LegSolutions {
        let f = LegFront::<f64> {
            th4p: ang[0],
            th6a: ang[1],
            t5: [ang[2], ang[3]],
            t1: ang[4],
            t2: ang[5],
            t3: [ang[6], ang[7]],
            valid: [true; 2],
            overflow: false,
            far: false,
            near: false,
            singular: false,
        };
        let mut theta = [0.0; 48];
        let mut kb = [false; 8];
        for b in 0..8 {
            let t = f.branch(b);
            for j in 0..6 {
                theta[8 * j + b] = t[j];
            }
            kb[b] = (keep >> b) & 1 != 0;
        }
        let mut lanes = LegLanes::EMPTY;
        lanes_from_theta(&theta, &self.lanes, &kb, &mut lanes);
        lanes.solutions()
    }

    /// The portable build's input check (unless already done), [`LegIk::front_args`] on `f64` and the failures,
    /// in the order they are reported: the atan2 arguments and the kept branches (bit b: branch b exists).
    #[inline(always)]
    fn front_checked(&self, t: PoseIn<'_>) -> Result<(LegArgs<f64>, u8), RawFail> {
        let checked;
        let (t, per_target) = match t {
            PoseIn::Iso(t) => {
                checked = RawPose::from_iso(t)?;
                (&checked, true)
            }
            PoseIn::RowMajor(m) => {
                checked = RawPose::from_rowmajor(m)?;
                (&checked, true)
            }
            PoseIn::Checked(t) => (t, false),
        };
        let a = match (&self.axes, per_target) {
            // (the per-target solves of an axis-aligned leg: the axis moves, as the SIMD builds make them)
            (Some(ax), true) => {
                let (r, p) = ax.apply(&t.r, &t.p);
                self.front_args_ankle::<f64>(&r, &p)
            }
            _ => self.front_args::<f64>(&t.r, &t.p),
        };
        let keep = self.failures(&a.flags)?;
        Ok((a, keep))
    }

    /// [`LegIk::front_checked`] in the SIMD builds, bit for bit: the per-target solves of an axis-aligned leg
    /// check the target, move its axes and evaluate the closed form in AVX2 registers (`front_avx2`); any other
    /// leg's, and the already-checked per-row solves, check in registers and take the general product.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (the caller is compiled with them).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn front_checked_avx2(
        &self,
        t: PoseIn<'_>,
    ) -> Result<(front_avx2::VecArgs, u8), RawFail> {
        if let Some(ax) = &self.axes {
            // SAFETY (all): AVX2 and FMA (the caller's contract).
            let ankle = match t {
                PoseIn::Iso(t) => Some(unsafe { ax.ankle_from_iso_avx2(t) }?),
                PoseIn::RowMajor(m) => Some(unsafe { ax.ankle_from_rowmajor_avx2(m) }?),
                PoseIn::Checked(_) => None,
            };
            if let Some((rows, p)) = ankle {
                let (a, flags) = unsafe { front_avx2::front(self, rows, p) };
                return Ok((a, self.failures(&flags)?));
            }
        }
        let checked;
        let t = match t {
            // SAFETY (both): AVX2 and FMA (the caller's contract).
            PoseIn::Iso(t) => {
                checked = unsafe { RawPose::from_iso_avx2(t) }?;
                &checked
            }
            PoseIn::RowMajor(m) => {
                checked = unsafe { RawPose::from_rowmajor_avx2(m) }?;
                &checked
            }
            PoseIn::Checked(t) => t,
        };
        let a = self.front_args::<f64>(&t.r, &t.p);
        let keep = self.failures(&a.flags)?;
        // SAFETY: AVX (the caller's contract).
        Ok((unsafe { front_avx2::VecArgs::of(&a) }, keep))
    }

    /// The failures of a solve with flags `f` in the order they are reported, else the kept branches.
    #[inline(always)]
    fn failures(&self, f: &LegFlags<f64>) -> Result<u8, RawFail> {
        if f.overflow {
            return Err(OVERFLOW);
        }
        if f.far {
            return Err(RawFail::Unreachable {
                which: "hip-ankle distance > thigh + tibia",
                by: f.d2.sqrt() - self.sum,
            });
        }
        if f.near {
            return Err(RawFail::Unreachable {
                which: "hip-ankle distance < |thigh - tibia|",
                by: self.diff - f.d2.sqrt(),
            });
        }
        if f.singular {
            return Err(RawFail::Singular(
                "hip centre on the ankle roll axis: ankle roll undetermined",
            ));
        }
        let keep = leg_keep_bits(f.valid);
        if keep == 0 {
            return Err(RawFail::Singular(
                "hip roll at +-90 deg: hip yaw and hip pitch axes aligned",
            ));
        }
        Ok(keep)
    }

    /// The within-limits branch nearest `q_ref` [rad], or `OutsideLimits` naming the worst joint of the
    /// least-violating branch.
    pub fn solve_nearest(
        &self,
        chest_from_sole: &IsometryMatrix3<f64>,
        q_ref: &[f64; 6],
    ) -> Result<[f64; 6], KinError> {
        pick_nearest(&self.solve(chest_from_sole)?, q_ref, &self.chain)
    }

    /// Batched: for each row-major 4x4 target, the within-limits branch nearest `q_ref` into `out` and a status.
    /// Allocation-free; rows that fail get zeros and their status (see [`IkStatus`]).
    pub fn solve_batch_rowmajor(
        &self,
        targets: &[[f64; 16]],
        q_ref: &[f64; 6],
        out: &mut [[f64; 6]],
        status: &mut [IkStatus],
    ) -> Result<(), KinError> {
        check_batch(targets.len(), out.len(), status.len())?;
        // IkStatus is a repr(u8) enum: the kernel writes its codes as bytes
        let mut codes = [0u8; 256];
        for ((t, o), s) in targets
            .chunks(256)
            .zip(out.chunks_mut(256))
            .zip(status.chunks_mut(256))
        {
            let c = &mut codes[..s.len()];
            self.dispatch_blocks(
                t.as_flattened(),
                Refs::One(q_ref),
                o.as_flattened_mut(),
                c,
                Arith::F64,
            );
            for (si, ci) in s.iter_mut().zip(c.iter()) {
                *si = IkStatus::from_code(*ci);
            }
        }
        Ok(())
    }

    /// Batched over isometries, as [`LegIk::solve_batch_rowmajor`].
    pub fn solve_batch(
        &self,
        targets: &[IsometryMatrix3<f64>],
        q_ref: &[f64; 6],
        out: &mut [[f64; 6]],
        status: &mut [IkStatus],
    ) -> Result<(), KinError> {
        check_batch(targets.len(), out.len(), status.len())?;
        for ((t, o), s) in targets.iter().zip(out.iter_mut()).zip(status.iter_mut()) {
            *s = batch_row(
                RawPose::from_iso(t)
                    .map_err(RawFail::from)
                    .and_then(|t| self.solve_raw(&t)),
                q_ref,
                o,
            );
        }
        Ok(())
    }

    /// Batched over flat buffers, the numpy layout: `targets` is (N, 4, 4) row-major (stride 16), `out` is
    /// (N, 6), `status` is (N,) of [`IkStatus`] codes as `u8`.
    pub fn solve_batch_flat(
        &self,
        targets: &[f64],
        q_ref: &[f64; 6],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::One(q_ref), out, status, Arith::F64, 1)
    }

    /// Batched as [`LegIk::solve_batch_flat`], with a reference configuration per row: `q_refs` is (N, 6).
    pub fn solve_batch_flat_refs(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::PerRow(q_refs), out, status, Arith::F64, 1)
    }

    /// Batched as [`LegIk::solve_batch_flat`] (same layouts, f64 in and out), with the closed form computed in
    /// f32 arithmetic: 16 rows per AVX-512 instruction instead of 8, about twice the throughput.
    ///
    /// The input check (finiteness, rigidity) is the f64 one, so every row gets the same `NonFinite` /
    /// `NotRigid` verdict as in [`LegIk::solve_batch_flat`]. The rest is the same formula in single precision:
    /// the pose that each returned row reaches (forward kinematics in f64) is within 1e-5 m and 1e-5 rad of its
    /// target, and the angles are within about 1e-6 rad of the f64 kernel's except near the straight knee, where
    /// they are ill-conditioned (the difference grows as 1e-7 / knee angle; the reached pose does not suffer). The
    /// verdicts that depend on a tolerance (reach, singularity, joint limits, which branch is nearest) are taken
    /// in f32 and can differ from the f64 kernel's for rows within about 1e-6 of the threshold. Measured in the
    /// test `f32_kernel_reaches_its_targets_within_1e_5`.
    ///
    /// On a CPU without AVX-512F this runs the f64 kernel (which meets the same bounds).
    pub fn solve_batch_flat_f32(
        &self,
        targets: &[f64],
        q_ref: &[f64; 6],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::One(q_ref), out, status, Arith::F32, 1)
    }

    /// [`LegIk::solve_batch_flat_f32`] with a reference configuration per row: `q_refs` is (N, 6).
    pub fn solve_batch_flat_refs_f32(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::PerRow(q_refs), out, status, Arith::F32, 1)
    }

    /// Every flat batch entry point: the buffer lengths checked (`KinError::BadLength` naming the buffer), then
    /// the kernel in the arithmetic asked for, on one thread or (feature `parallel`) split over `threads`.
    fn flat(
        &self,
        targets: &[f64],
        refs: Refs<'_>,
        out: &mut [f64],
        status: &mut [u8],
        arith: Arith,
        threads: usize,
    ) -> Result<(), KinError> {
        match refs {
            Refs::One(_) => check_flat(targets.len(), out.len(), status.len())?,
            Refs::PerRow(q) => check_flat_refs(targets.len(), q.len(), out.len(), status.len())?,
        }
        #[cfg(not(feature = "parallel"))]
        let _ = threads;
        #[cfg(feature = "parallel")]
        {
            // `threads` contiguous chunks of whole blocks, one scoped thread each (one chunk: no thread)
            let n = status.len();
            let per = n
                .div_ceil(threads.max(1))
                .next_multiple_of(crate::leg_batch::W)
                .max(crate::leg_batch::W);
            if per < n {
                std::thread::scope(|sc| {
                    for (k, ((t, o), s)) in targets
                        .chunks(16 * per)
                        .zip(out.chunks_mut(6 * per))
                        .zip(status.chunks_mut(per))
                        .enumerate()
                    {
                        let r = match refs {
                            Refs::One(q) => Refs::One(q),
                            Refs::PerRow(q) => {
                                Refs::PerRow(&q[6 * per * k..6 * (per * k + s.len())])
                            }
                        };
                        sc.spawn(move || self.dispatch_blocks(t, r, o, s, arith));
                    }
                });
                return Ok(());
            }
        }
        self.dispatch_blocks(targets, refs, out, status, arith);
        Ok(())
    }

    /// The batch kernel in the best build the CPU runs, in the arithmetic asked for.
    fn dispatch_blocks(
        &self,
        targets: &[f64],
        refs: Refs<'_>,
        out: &mut [f64],
        status: &mut [u8],
        arith: Arith,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if self.build.avx512() && arith == Arith::F32 {
                // SAFETY: the AVX-512 build is chosen only if the running CPU supports AVX-512F/VL, AVX2 and
                // FMA (checked in `new`).
                return unsafe { self.blocks_avx512_f32(targets, refs, out, status) };
            }
            if self.build.avx512() {
                // SAFETY: the AVX-512 build is chosen only if the running CPU supports AVX-512F/VL, AVX2 and
                // FMA (checked in `new`).
                return unsafe { self.blocks_avx512(targets, refs, out, status) };
            }
            if self.build.avx2() {
                // SAFETY: the AVX2 build is chosen only if the running CPU supports AVX2 and FMA (`new`).
                return unsafe { self.blocks_avx2(targets, refs, out, status) };
            }
        }
        self.batch_blocks::<crate::real::Lanes<4>, crate::real::Lanes<4>>(
            targets, refs, out, status,
        )
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn blocks_avx512(&self, targets: &[f64], refs: Refs<'_>, out: &mut [f64], status: &mut [u8]) {
        // two 8-lane blocks interleaved (16 rows): the closed form's dependency chains overlap
        use crate::real::avx512::F8x2;
        self.batch_blocks::<F8x2, F8x2>(targets, refs, out, status)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn blocks_avx512_f32(
        &self,
        targets: &[f64],
        refs: Refs<'_>,
        out: &mut [f64],
        status: &mut [u8],
    ) {
        // rows loaded, checked and stored as two 8-lane f64 blocks, solved in one 16-lane f32 block
        use crate::real::avx512::F8x2;
        self.batch_blocks::<F8x2, crate::real_f32::F16>(targets, refs, out, status)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn blocks_avx2(&self, targets: &[f64], refs: Refs<'_>, out: &mut [f64], status: &mut [u8]) {
        use crate::real::avx2::F4;
        self.batch_blocks::<F4, F4>(targets, refs, out, status)
    }

    /// Whether any joint's range reaches +-pi (see `LaneMaps::shift`).
    pub(crate) fn lanes_shift(&self) -> bool {
        self.lanes.shift()
    }
    /// Whether D-H angles wrap in one step (see `LaneMaps::short_wrap`).
    pub(crate) fn lanes_short_wrap(&self) -> bool {
        self.lanes.short_wrap()
    }

    /// [`LegIk::solve_batch_flat`] split over `threads` OS threads (feature `parallel`).
    #[cfg(feature = "parallel")]
    pub fn solve_batch_flat_par(
        &self,
        targets: &[f64],
        q_ref: &[f64; 6],
        out: &mut [f64],
        status: &mut [u8],
        threads: usize,
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::One(q_ref), out, status, Arith::F64, threads)
    }

    /// [`LegIk::solve_batch_flat_refs`] split over `threads` OS threads (feature `parallel`).
    #[cfg(feature = "parallel")]
    pub fn solve_batch_flat_refs_par(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
        threads: usize,
    ) -> Result<(), KinError> {
        self.flat(
            targets,
            Refs::PerRow(q_refs),
            out,
            status,
            Arith::F64,
            threads,
        )
    }

    /// [`LegIk::solve_batch_flat_f32`] split over `threads` OS threads (feature `parallel`).
    #[cfg(feature = "parallel")]
    pub fn solve_batch_flat_f32_par(
        &self,
        targets: &[f64],
        q_ref: &[f64; 6],
        out: &mut [f64],
        status: &mut [u8],
        threads: usize,
    ) -> Result<(), KinError> {
        self.flat(targets, Refs::One(q_ref), out, status, Arith::F32, threads)
    }

    /// [`LegIk::solve_batch_flat_refs_f32`] split over `threads` OS threads (feature `parallel`).
    #[cfg(feature = "parallel")]
    pub fn solve_batch_flat_refs_f32_par(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
        threads: usize,
    ) -> Result<(), KinError> {
        self.flat(
            targets,
            Refs::PerRow(q_refs),
            out,
            status,
            Arith::F32,
            threads,
        )
    }

    /// The solver proper, on a validated target, in the best build the CPU runs (see [`LegIk::solve_with`]).
    #[inline]
    pub(crate) fn solve_raw(&self, chest_from_sole: &RawPose) -> Result<LegSolutions, RawFail> {
        self.solve_with(PoseIn::Checked(chest_from_sole), |e| e)
    }

    /// The closed form up to the angles, generic over a scalar or a block of lanes (one target per lane): the
    /// target `chest_from_sole` (rotation rows `r`, translation `p`) to the 8 distinct atan2 results and the
    /// failure flags. Nothing branches on the data, so every lane of a block computes what the scalar build
    /// computes for it, bit for bit.
    #[inline(always)]
    pub(crate) fn front<T: Real>(&self, r: &[[T; 3]; 3], p: &[T; 3]) -> LegFront<T> {
        let a = self.front_args(r, p);
        LegFront::of(&a, T::atan2_8(&a.ys, &a.xs))
    }

    /// [`LegIk::front`] up to its eight atan2: their arguments and the failure flags (the per-target solver
    /// evaluates the atan2 in its own lanes).
    #[inline(always)]
    pub(crate) fn front_args<T: Real>(&self, r: &[[T; 3]; 3], p: &[T; 3]) -> LegArgs<T> {
        let c = T::splat;
        // m = base_from_chest * chest_from_sole * tool_inv (the chain base is a pure translation on the
        // MRL-HSL legs: then only its offset is added)
        let b = &self.base_from_chest;
        let mut rb = *r;
        let mut pb = *p;
        if self.base_is_translation {
            for i in 0..3 {
                pb[i] = p[i] + c(b.p[i]);
            }
        } else {
            for i in 0..3 {
                for j in 0..3 {
                    rb[i][j] =
                        c(b.r[i][0]) * r[0][j] + c(b.r[i][1]) * r[1][j] + c(b.r[i][2]) * r[2][j];
                }
                pb[i] = c(b.r[i][0]) * p[0] + c(b.r[i][1]) * p[1] + c(b.r[i][2]) * p[2] + c(b.p[i]);
            }
        }
        let t = &self.tool_inv;
        let mut r = rb;
        let mut p = pb;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] =
                    rb[i][0] * c(t.r[0][j]) + rb[i][1] * c(t.r[1][j]) + rb[i][2] * c(t.r[2][j]);
            }
            p[i] = rb[i][0] * c(t.p[0]) + rb[i][1] * c(t.p[1]) + rb[i][2] * c(t.p[2]) + pb[i];
        }
        self.front_args_ankle(&r, &p)
    }

    /// [`LegIk::front_args`] from `m = base_from_chest * chest_from_sole * tool_inv` (rotation rows `r`,
    /// translation `p`): the chest-frame target expressed as the ankle roll frame in the chain base.
    /// (`front_avx2::front` evaluates the same operations in AVX2 registers, bit for bit.)
    #[inline(always)]
    fn front_args_ankle<T: Real>(&self, r: &[[T; 3]; 3], p: &[T; 3]) -> LegArgs<T> {
        let c = T::splat;
        // The hip centre in the ankle-roll frame 6, and the hip-ankle distance |p| (= |h| for a rotation, which
        // the input check holds to its tolerance).
        let hx = -(r[0][0] * p[0] + r[1][0] * p[1] + r[2][0] * p[2]);
        let hy = -(r[0][1] * p[0] + r[1][1] * p[1] + r[2][1] * p[2]);
        let hz = -(r[0][2] * p[0] + r[1][2] * p[1] + r[2][2] * p[2]);
        let rho2 = hx * hx + hy * hy;
        let d2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        let [overflow, far, near, singular] = self.reach_flags(d2, rho2);
        let (s4p, c4x, c4) = self.knee(d2);
        let rho = rho2.sqrt();
        let (s2, s3, s6) = (c(self.s2), c(self.s3), c(self.s6));
        // The hip yaw and roll axes (third column of R03, times rho) do not depend on the knee sign.
        let q2 = [-(s6 * hy), s6 * hx];
        let n02 = r[0][0] * q2[0] + r[0][1] * q2[1];
        let n12 = r[1][0] * q2[0] + r[1][1] * q2[1];
        let n22 = r[2][0] * q2[0] + r[2][1] * q2[1];
        let sn2 = n02 * n02 + n12 * n12;
        let sn = sn2.sqrt();
        let hip_ok = self.hip_regular(sn2, rho2);
        let f = self.pitch_factors(hz, rho, rho2, c4, r[2][0] * hx + r[2][1] * hy, s6 * r[2][2]);
        // Per knee sign s4 = +-s4p (the sine times 2 l1 l2): the ankle pitch and hip pitch atan2 arguments, each
        // s4 * a + b, and whether the solve is regular.
        macro_rules! knee {
            ($ks:expr) => {{
                let s4 = c($ks) * s4p;
                let cr = s4.mul_add(f.cr_s, f.cr_0);
                let dt = s4.mul_add(f.dt_s, f.dt_0);
                let ok = (cr * cr + dt * dt).ge(c(1e-36));
                (
                    cr,
                    dt,
                    s4.mul_add(f.py_s, f.py_0),
                    s4.mul_add(f.px_s, f.px_0),
                    ok,
                )
            }};
        }
        let (cr0, dt0, py0, px0, ok0) = knee!(1.0);
        let (cr1, dt1, py1, px1, ok1) = knee!(-1.0);
        let valid = [hip_ok & ok0, hip_ok & ok1];
        // atan2 arguments: [0] knee, [1] ankle roll a, [2 + k] ankle pitch, [4] hip yaw, [5] hip roll,
        // [6 + k] hip pitch, for knee sign k = 0 (+), 1 (-).
        let ys = [s4p, -hy, cr0, cr1, s3 * n12, sn, py0, py1];
        let xs = [c4x, hx, dt0, dt1, s3 * n02, -(s2 * s3) * n22, px0, px1];
        LegArgs {
            ys,
            xs,
            flags: LegFlags {
                valid,
                overflow,
                far,
                near,
                singular,
                d2,
            },
        }
    }

    /// The failures a target's squared hip-ankle distance `d2` and squared distance from the ankle roll axis
    /// `rho2` show: overflow (NaN from an overflowed product, or an infinite square), too far, too near, the
    /// ankle roll undetermined.
    #[inline(always)]
    fn reach_flags<T: Real>(&self, d2: T, rho2: T) -> [T::Mask; 4] {
        let c = T::splat;
        // (f32 lanes resolve the distance only to ~1e-7 m: their band is wider, else a straight leg, the
        // standing pose, would come out unreachable about half the time)
        let (far2, near2) = if T::REDUCED {
            (self.far2_f32, self.near2_f32)
        } else {
            (self.far2, self.near2)
        };
        [
            d2.is_nan() | d2.gt(c(f64::MAX)),
            d2.gt(c(far2)),
            d2.lt(c(near2)),
            rho2.lt(c(SINGULAR_TOLERANCE * SINGULAR_TOLERANCE)),
        ]
    }

    /// The knee, by the law of cosines: with aa = (l1 + l2)^2 - d^2 and bb = d^2 - (l1 - l2)^2, whose sum is the
    /// constant 4 l1 l2, the sine and cosine of its D-H angle (knee-plus branch) are 2 sqrt(aa bb) / 4 l1 l2 and
    /// (bb - aa) / 4 l1 l2. Returns (sqrt(aa bb), (bb - aa) / 2, cosine): the first two are the sine and cosine
    /// times 2 l1 l2 (the knee's atan2 arguments; [`LegIk::pitch_factors`] scales by 1 / 2 l1 l2). The cosine
    /// takes `d2` clamped into the reachable band (the reach tolerance), and so does the second; the square root
    /// clamps aa and bb at 0 instead, side by side, which within the band is the same.
    #[inline(always)]
    fn knee<T: Real>(&self, d2: T) -> (T, T, T) {
        let c = T::splat;
        let sq =
            ((c(self.sum2) - d2).max_sel(c(0.0)) * (d2 - c(self.diff2)).max_sel(c(0.0))).sqrt();
        let d2c = d2.max_sel(c(self.diff2)).min_sel(c(self.sum2));
        let diff = (d2c - c(self.diff2)) - (c(self.sum2) - d2c);
        let (half, cphi) = (diff * c(0.5), diff * c(self.inv_4l1l2));
        if self.a4 * self.a5 > 0.0 {
            (sq, half, cphi)
        } else {
            (sq, -half, -cphi)
        }
    }

    /// The ankle and hip pitch atan2 arguments of a knee sine s4 are `s4 * a + b` (see [`PitchFactors`]; s4 the
    /// sine times 2 l1 l2, as [`LegIk::knee`] gives it): the
    /// factors from the hip's `hz`, its distance `rho` from the ankle roll axis (`rho2 = rho^2`), the knee
    /// cosine `c4`, `g = m[2][0] hx + m[2][1] hy` and `e2 = s6 m[2][2]`.
    ///
    /// The ankle pitch is the planar angle between the hip in frame 5, (rho, h5y) with h5y = -s6 hz, and the
    /// thigh-tibia triangle (wx, wy) = (-a4 c4 - a5, a4 s4): cr = rho wy - h5y wx, dt = rho wx + h5y wy. The hip
    /// pitch is atan2(-s2 n21, s2 n20) for the first two columns q0, q1 of R03: with (c45, s45) = (c4 dt - s4
    /// cr, s4 dt + c4 cr) the knee-plus-ankle-pitch rotation (times |(cr, dt)|), and s4^2 + c4^2 = 1, they are
    /// c45 = -rho u - a5 h5y s4 and s45 = h5y u - a5 rho s4 with u = a4 + a5 c4; then rho n20 = -u A2 - a5 s4 A1
    /// and rho n21 = u A1 - a5 s4 A2, A1 = h5y g + e2 rho^2, A2 = rho (g - h5y e2). So no argument needs the
    /// ankle roll's unit vector (no division) and each is one multiply-add after the knee's square root.
    #[inline(always)]
    fn pitch_factors<T: Real>(
        &self,
        hz: T,
        rho: T,
        rho2: T,
        c4: T,
        g: T,
        e2: T,
    ) -> PitchFactors<T> {
        let c = T::splat;
        let h5y = -c(self.s6) * hz;
        let wx = -c(self.a4) * c4 - c(self.a5);
        let u = c4.mul_add(c(self.a5), c(self.a4));
        let a1 = h5y * g + e2 * rho2;
        let a2 = rho * (g - h5y * e2);
        // (the sine's factors times 1 / 2 l1 l2)
        let (ka4, ka5) = (
            2.0 * self.inv_4l1l2 * self.a4,
            2.0 * self.inv_4l1l2 * self.a5,
        );
        PitchFactors {
            cr_s: rho * c(ka4),
            cr_0: -(h5y * wx),
            dt_s: h5y * c(ka4),
            dt_0: rho * wx,
            py_s: c(self.s2 * ka5) * a2,
            py_0: c(-self.s2) * (u * a1),
            px_s: c(-(self.s2 * ka5)) * a1,
            px_0: c(-self.s2) * (u * a2),
        }
    }

    /// Whether hip roll is off +-90 deg (`sn2` the squared sine times rho^2), else hip yaw and pitch align.
    #[inline(always)]
    fn hip_regular<T: Real>(&self, sn2: T, rho2: T) -> T::Mask {
        sn2.ge(T::splat(SINGULAR_TOLERANCE * SINGULAR_TOLERANCE) * rho2)
    }
}

/// The ankle pitch (cr, dt) and hip pitch (py, px) atan2 arguments of a knee sine s4 are `s4 * x_s + x_0`
/// ([`LegIk::pitch_factors`]).
#[derive(Clone, Copy)]
struct PitchFactors<T> {
    cr_s: T,
    cr_0: T,
    dt_s: T,
    dt_0: T,
    py_s: T,
    py_0: T,
    px_s: T,
    px_0: T,
}

/// `m = base_from_chest * x * tool_inv` as moves of x's entries, when the base is a pure translation and the
/// tool's rotation only permutes and flips axes, its translation along one axis (every leg whose chain base
/// and sole frames are axis-aligned, the MRL-HSL legs included): row i of m's rotation is `sign[j] * x[i][col[j]]`
/// in column j, its translation `x[i][axis] * along + (x_p[i] + base[i])`.
///
/// The per-target solves ([`LegIk::solve`], [`LegIk::solve_rowmajor`]) use this form in every build. The
/// products with the tool's zeros and ones are exact, so it equals the general product of the batch kernels
/// (and of the already-checked per-row solves behind them), whose lanes a runtime permutation would force
/// through memory, but for the sign of a zero entry of m: the two paths give equal angles, bit for bit but
/// for the sign of a zero angle (`leg_ik` test `per_target_and_batch_agree_on_axis_aligned_targets`).
#[derive(Debug, Clone, Copy)]
struct AnkleAxes {
    col: [usize; 3],
    sign: [f64; 3],
    axis: usize,
    along: f64,
    base: [f64; 3],
    /// `col` as 32-bit lane pairs, and the sign bits of `sign` (for a register of one row).
    perm32: [i32; 8],
    flip: [f64; 4],
}

impl AnkleAxes {
    fn of(base: &RawPose, tool: &RawPose) -> Option<AnkleAxes> {
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        if base.r != identity {
            return None;
        }
        let mut col = [0; 3];
        let mut sign = [0.0; 3];
        for j in 0..3 {
            let nonzero: Vec<usize> = (0..3).filter(|&k| tool.r[k][j] != 0.0).collect();
            match nonzero[..] {
                [k] if tool.r[k][j].abs() == 1.0 => {
                    col[j] = k;
                    sign[j] = tool.r[k][j];
                }
                _ => return None,
            }
        }
        let nonzero: Vec<usize> = (0..3).filter(|&k| tool.p[k] != 0.0).collect();
        let (axis, along) = match nonzero[..] {
            [] => (0, 0.0),
            [k] => (k, tool.p[k]),
            _ => return None,
        };
        let perm32 = std::array::from_fn(|l| {
            if l < 6 {
                (2 * col[l / 2] + l % 2) as i32
            } else {
                l as i32
            }
        });
        let flip = std::array::from_fn(|j| if j < 3 && sign[j] < 0.0 { -0.0 } else { 0.0 });
        Some(AnkleAxes {
            col,
            sign,
            axis,
            along,
            base: base.p,
            perm32,
            flip,
        })
    }

    /// The input check of `t` ([`RawPose::from_iso`]'s verdict) and m, in AVX2 registers: its rotation rows
    /// (the target's rows permuted and their signs flipped, `x * -1` being `-x` exactly; lane 3 any finite
    /// value) and its translation as in [`AnkleAxes::apply`], each entry in every lane.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (the caller is compiled with them).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn ankle_from_iso_avx2(
        &self,
        t: &IsometryMatrix3<f64>,
    ) -> Result<AnkleLanes, crate::pose::InputError> {
        use crate::pose::rigid_avx2;
        // SAFETY (both): AVX2 (the caller's contract).
        let rows = unsafe { rigid_avx2::iso_rows(t) };
        if !unsafe { rigid_avx2::rotation_ok(rows[0], rows[1], rows[2]) }
            || !rigid_avx2::translation_finite(t)
        {
            crate::pose::raw_of(t).checked()?;
        }
        let x = t.rotation.matrix();
        let v = &t.translation.vector;
        // SAFETY (both): AVX2 (the caller's contract).
        let p = unsafe {
            self.translation_lanes(
                [&x[(0, self.axis)], &x[(1, self.axis)], &x[(2, self.axis)]],
                [&v.x, &v.y, &v.z],
            )
        };
        Ok((unsafe { self.rotate_rows_avx2(rows) }, p))
    }

    /// [`AnkleAxes::ankle_from_iso_avx2`] for a row-major 4x4 target ([`RawPose::from_rowmajor`]'s verdict).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (the caller is compiled with them).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn ankle_from_rowmajor_avx2(
        &self,
        m: &[f64; 16],
    ) -> Result<AnkleLanes, crate::pose::InputError> {
        use crate::pose::rigid_avx2;
        // SAFETY (both): AVX2 (the caller's contract).
        let rows = unsafe { rigid_avx2::rowmajor_rows(m) };
        if !unsafe { rigid_avx2::rowmajor_rows_ok(rows) } {
            RawPose::from_rowmajor_cold(m)?;
        }
        // SAFETY (both): AVX2 (the caller's contract).
        let p = unsafe {
            self.translation_lanes(
                [&m[self.axis], &m[4 + self.axis], &m[8 + self.axis]],
                [&m[3], &m[7], &m[11]],
            )
        };
        Ok((
            unsafe { self.rotate_rows_avx2([rows[0], rows[1], rows[2]]) },
            p,
        ))
    }

    /// The rotation rows of m from the target's rotation rows (lanes 0..3 of each register).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn rotate_rows_avx2(
        &self,
        rows: [std::arch::x86_64::__m256d; 3],
    ) -> [std::arch::x86_64::__m256d; 3] {
        use std::arch::x86_64::*;
        // SAFETY: AVX2; the index and sign vectors hold 8 i32 and 4 f64.
        unsafe {
            let idx = _mm256_loadu_si256(self.perm32.as_ptr().cast());
            let flip = _mm256_loadu_pd(self.flip.as_ptr());
            let mut out = rows;
            for o in &mut out {
                let m = _mm256_permutevar8x32_ps(_mm256_castpd_ps(*o), idx);
                *o = _mm256_xor_pd(_mm256_castps_pd(m), flip);
            }
            out
        }
    }

    /// m from the target's rotation rows `x` and translation `x_p`.
    #[inline(always)]
    fn apply<T: Real>(&self, x: &[[T; 3]; 3], x_p: &[T; 3]) -> ([[T; 3]; 3], [T; 3]) {
        let c = T::splat;
        let r =
            std::array::from_fn(|i| std::array::from_fn(|j| x[i][self.col[j]] * c(self.sign[j])));
        let p =
            std::array::from_fn(|i| x[i][self.axis] * c(self.along) + (x_p[i] + c(self.base[i])));
        (r, p)
    }
}

/// m's rotation rows and its translation entries in every lane (AVX2 registers), from [`AnkleAxes`].
#[cfg(target_arch = "x86_64")]
type AnkleLanes = (
    [std::arch::x86_64::__m256d; 3],
    [std::arch::x86_64::__m256d; 3],
);

/// The closed form of a leg solve up to its eight atan2 (see [`LegIk::front_args`]).
pub(crate) struct LegArgs<T: Real> {
    /// atan2 arguments: [0] knee, [1] ankle roll a, [2 + k] ankle pitch, [4] hip yaw, [5] hip roll,
    /// [6 + k] hip pitch, for knee sign k = 0 (+), 1 (-).
    pub ys: [T; 8],
    pub xs: [T; 8],
    pub flags: LegFlags<T>,
}

/// The failure flags of a leg solve (as in [`LegFront`]) and the squared hip-ankle distance they come from.
pub(crate) struct LegFlags<T: Real> {
    pub valid: [T::Mask; 2],
    pub overflow: T::Mask,
    pub far: T::Mask,
    pub near: T::Mask,
    pub singular: T::Mask,
    pub d2: T,
}

/// The closed form of a leg solve up to its angles (see [`LegIk::front`]).
pub(crate) struct LegFront<T: Real> {
    /// Knee D-H angle of the knee-plus branches [rad].
    pub th4p: T,
    /// Ankle roll of roll branch a [rad].
    pub th6a: T,
    /// Ankle pitch of knee sign +, - (roll a) [rad].
    pub t5: [T; 2],
    /// Hip yaw, hip roll of the first Euler set [rad].
    pub t1: T,
    pub t2: T,
    /// Hip pitch of the first Euler set, knee sign +, - [rad].
    pub t3: [T; 2],
    /// Whether the solve of knee sign +, - is regular.
    pub valid: [T::Mask; 2],
    /// Failures, in the order they are reported: overflow, too far, too near, ankle roll singular.
    pub overflow: T::Mask,
    pub far: T::Mask,
    pub near: T::Mask,
    pub singular: T::Mask,
}

impl<T: Real> LegFront<T> {
    /// The front part's angles from its atan2 arguments `a` and their results `ang`.
    #[inline(always)]
    pub fn of(a: &LegArgs<T>, ang: [T; 8]) -> LegFront<T> {
        LegFront {
            th4p: ang[0],
            th6a: ang[1],
            t5: [ang[2], ang[3]],
            t1: ang[4],
            t2: ang[5],
            t3: [ang[6], ang[7]],
            valid: a.flags.valid,
            overflow: a.flags.overflow,
            far: a.flags.far,
            near: a.flags.near,
            singular: a.flags.singular,
        }
    }

    /// Which solve (knee sign of the roll-a solve) each branch comes from.
    pub const SRC: [usize; 8] = [0, 0, 1, 1, 1, 1, 0, 0];

    /// The D-H angles of branch `b` (0..8): combo `b / 2` = (knee +, roll a), (knee +, roll b),
    /// (knee -, roll a), (knee -, roll b); Euler set `b % 2`. Every angle within [-2 pi, 2 pi].
    #[inline(always)]
    pub fn branch(&self, b: usize) -> [T; 6] {
        let pi = T::splat(std::f64::consts::PI);
        let ci = b / 2;
        let flip = ci % 2 == 1;
        let src = Self::SRC[b];
        let th4 = if ci < 2 { self.th4p } else { -self.th4p };
        let (t5, t1, t2, t3) = (self.t5[src], self.t1, self.t2, self.t3[src]);
        // (the flipped second yaw t1 + 2 pi is written t1)
        let (th1, th2, th3, th5, th6, th1b) = if flip {
            (t1 + pi, pi - t2, -t3, -t5 - pi, self.th6a + pi, t1)
        } else {
            (t1, t2, t3, t5, self.th6a, t1 + pi)
        };
        if b.is_multiple_of(2) {
            [th1, th2, th3, th4, th5, th6]
        } else {
            [th1b, -th2, th3 + pi, th4, th5, th6]
        }
    }
}

/// The D-H angles of the 8 branches from the 8 atan2 results `ang` of [`LegIk::front_args`] (in the order of
/// `LegFront`'s fields), joint by joint in vectors of `T::LANES` branches (`K` of them): the same operations
/// on each lane as [`LegFront::branch`] on its branch.
#[inline(always)]
fn branch_theta<T: BranchVec, const K: usize>(ang: &[f64; 8]) -> [[T; K]; 6] {
    assert_eq!(K * T::LANES, 8);
    // lanes (branches) where: the roll branch is flipped (combos 1, 3); the Euler set is the second; the knee
    // is minus; the angles come from the knee-minus solve (`LegFront::SRC`); hip yaw is t1 + pi
    const FLIP: u8 = 0b1100_1100;
    const ODD: u8 = 0b1010_1010;
    const KNEE_MINUS: u8 = 0b1111_0000;
    const SRC1: u8 = 0b0011_1100;
    const YAW_PI: u8 = 0b0110_0110;
    let pi = T::splat(std::f64::consts::PI);
    let mut th = [[pi; K]; 6];
    for g in 0..K {
        let m = |bits: u8| T::mask_bits(bits >> (g * T::LANES));
        let b = |i: usize| T::bcast(ang, i);
        let t1 = b(4);
        th[0][g] = T::select(m(YAW_PI), t1 + pi, t1);
        let t2 = b(5);
        let t2 = T::select(m(FLIP), pi - t2, t2);
        th[1][g] = T::select(m(ODD), -t2, t2);
        let t3 = T::select(m(SRC1), b(7), b(6));
        let t3 = T::select(m(FLIP), -t3, t3);
        th[2][g] = T::select(m(ODD), t3 + pi, t3);
        let t4 = b(0);
        th[3][g] = T::select(m(KNEE_MINUS), -t4, t4);
        let t5 = T::select(m(SRC1), b(3), b(2));
        th[4][g] = T::select(m(FLIP), -t5 - pi, t5);
        let t6 = b(1);
        th[5][g] = T::select(m(FLIP), t6 + pi, t6);
    }
    th
}

/// A finite target so large that the arithmetic overflows: unreachable by more than any f64.
pub(crate) const OVERFLOW: RawFail = RawFail::Unreachable {
    which: "target position overflows f64 arithmetic",
    by: f64::MAX,
};

fn check_flat(targets: usize, out: usize, n: usize) -> Result<(), KinError> {
    if targets != 16 * n {
        return Err(KinError::BadLength {
            what: "targets (N*16)",
            expected: 16 * n,
            got: targets,
        });
    }
    if out != 6 * n {
        return Err(KinError::BadLength {
            what: "out (N*6)",
            expected: 6 * n,
            got: out,
        });
    }
    Ok(())
}

/// [`check_flat`] and a per-row reference buffer of N*6 angles.
fn check_flat_refs(targets: usize, q_refs: usize, out: usize, n: usize) -> Result<(), KinError> {
    check_flat(targets, out, n)?;
    if q_refs != 6 * n {
        return Err(KinError::BadLength {
            what: "q_refs (N*6)",
            expected: 6 * n,
            got: q_refs,
        });
    }
    Ok(())
}

pub(crate) fn check_batch(n: usize, out: usize, status: usize) -> Result<(), KinError> {
    if out != n {
        return Err(KinError::BadLength {
            what: "out rows",
            expected: n,
            got: out,
        });
    }
    if status != n {
        return Err(KinError::BadLength {
            what: "status rows",
            expected: n,
            got: status,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot_model::{ChainId, RobotModel};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Targets with exact zeros in their rotation and translation (where the per-target form of
    /// `AnkleAxes` and the general product can differ in the sign of a zero): FK of joint vectors made of 0,
    /// +-pi/2 and a few other angles, and axis-aligned poses near the standing one.
    fn axis_aligned_targets(chain: &DhChain) -> Vec<[f64; 16]> {
        let mut out = Vec::new();
        let vals = [
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            0.3,
            -0.6,
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..3000 {
            let q: Vec<f64> = (0..6)
                .map(|_| vals[rng.random_range(0..vals.len())])
                .collect();
            out.push(crate::pose::to_rowmajor(&chain.chest_from_tip(&q).unwrap()));
        }
        let stand = crate::pose::to_rowmajor(&chain.chest_from_tip(&[0.0; 6]).unwrap());
        for k in 0..64 {
            let mut m = stand;
            // signed permutation rotations about z (yaw by multiples of pi/2) and a lowered, shifted hip
            let (c, s) = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k % 4];
            m[0] = c;
            m[1] = -s;
            m[4] = s;
            m[5] = c;
            m[3] = [0.0, -0.0, 0.02, -0.03][(k / 4) % 4];
            m[11] += [0.0, 0.05, 0.1, 0.2][k / 16];
            out.push(m);
        }
        out
    }

    #[test]
    fn per_target_and_batch_agree_on_axis_aligned_targets() {
        let model = RobotModel::builtin().unwrap();
        for id in [ChainId::RLeg, ChainId::LLeg] {
            let fast = model.leg(if id == ChainId::RLeg {
                crate::Side::Right
            } else {
                crate::Side::Left
            });
            assert!(
                fast.axes.is_some(),
                "the MRL-HSL legs take the axis-move form"
            );
            let mut portable = fast.clone();
            portable.build = Build::Portable;
            let (mut solved, mut zeros) = (0, 0);
            for m in axis_aligned_targets(fast.chain()) {
                for ik in [fast, &portable] {
                    let per_target = ik.solve_rowmajor(&m);
                    let general = RawPose::from_rowmajor(&m)
                        .map_err(RawFail::from)
                        .and_then(|t| ik.solve_raw(&t))
                        .map_err(|e| e.into_error(ik.chain.name()));
                    match (&per_target, &general) {
                        (Ok(a), Ok(b)) => {
                            solved += 1;
                            assert_eq!(a.len(), b.len(), "{m:?}");
                            for (x, y) in a.branches().iter().zip(b.branches()) {
                                // equal as numbers; bit for bit but for the sign of a zero
                                assert_eq!(x.q, y.q, "{m:?}");
                                assert_eq!(x.violation, y.violation, "{m:?}");
                                assert_eq!(
                                    (x.within_limits, x.worst_joint),
                                    (y.within_limits, y.worst_joint)
                                );
                                for (u, v) in x.q.iter().zip(&y.q) {
                                    if u.to_bits() != v.to_bits() {
                                        assert_eq!(*u, 0.0, "{m:?}");
                                        zeros += 1;
                                    }
                                }
                            }
                        }
                        (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}")),
                        _ => panic!("{m:?}: {per_target:?} vs {general:?}"),
                    }
                }
            }
            assert!(solved > 1000, "{solved} solved");
            eprintln!("{id:?}: {solved} solved, {zeros} angles differing in the sign of a zero");
        }
    }

    /// The AVX-512 build (where the CPU has it), the AVX2+FMA build and the portable build of the per-target
    /// solve give the same result bit for bit: every slot of the solutions (angles, limit flags, violations,
    /// worst joints, the empty slots behind the branches found) and every error, for 2 x 20 000 targets mixing
    /// reachable, out-of-limit, unreachable, non-rigid and non-finite ones, on the built-in leg and on one with a
    /// joint range past pi (the 2 pi shift into range).
    #[test]
    fn simd_and_portable_builds_agree() {
        let model = RobotModel::builtin().unwrap();
        let wide = crate::robot_model::BUILTIN_KINEMATICS_TOML.replacen(
            "lower = -0.7853981633974483\nupper = 0.7853981633974483",
            "lower = -0.5\nupper = 4.0",
            1,
        );
        let wide = crate::dh_chain::parse_chains(&wide, "wide").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut kept = [0usize; 9];
        for chain in [model.chain(ChainId::RLeg), &wide[0]] {
            let fast = LegIk::new(chain).unwrap();
            let mut avx2 = fast.clone();
            avx2.build = avx2.build.min(Build::Avx2);
            let mut portable = fast.clone();
            portable.build = Build::Portable;
            let ref_builds = [&fast, &avx2];
            for k in 0..20_000 {
                let q: Vec<f64> = chain
                    .joints()
                    .iter()
                    .map(|j| rng.random_range(j.lower - 0.5..=j.upper + 0.5))
                    .collect();
                let mut m = crate::pose::to_rowmajor(&chain.chest_from_tip(&q).unwrap());
                match k % 10 {
                    7 => m[3] += rng.random_range(-1.0..1.0),
                    8 => m[rng.random_range(0..16)] = [f64::NAN, f64::INFINITY, 1e300, 2.0][k % 4],
                    9 => m[rng.random_range(0..11)] += 1e-3,
                    _ => {}
                }
                let want = portable.solve_rowmajor(&m);
                if let Ok(s) = &want {
                    kept[s.len()] += 1;
                }
                // the same pose as an isometry (which has no bottom row to check)
                let iso = crate::pose::iso_from_parts(
                    [m[3], m[7], m[11]],
                    [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]],
                );
                let want_iso = portable.solve(&iso);
                for (ik, iso_form) in ref_builds.iter().flat_map(|ik| [(ik, false), (ik, true)]) {
                    let (got, want) = if iso_form {
                        (ik.solve(&iso), &want_iso)
                    } else {
                        (ik.solve_rowmajor(&m), &want)
                    };
                    match (&got, want) {
                        (Ok(a), Ok(b)) => {
                            assert_eq!(a.len(), b.len());
                            for (x, y) in a.slots().iter().zip(b.slots()) {
                                for (u, v) in x.q.iter().zip(&y.q) {
                                    assert_eq!(u.to_bits(), v.to_bits(), "{:?} vs {:?}", x, y);
                                }
                                assert_eq!(x.violation.to_bits(), y.violation.to_bits());
                                assert_eq!(x.within_limits, y.within_limits);
                                assert_eq!(x.worst_joint, y.worst_joint);
                            }
                        }
                        _ => assert_eq!(format!("{got:?}"), format!("{want:?}")),
                    }
                }
            }
        }
        // (4-branch results do not occur here: see `simd_branch_stages_match_for_every_kept_pattern`)
        assert!(kept[8] > 10_000, "{kept:?}");
    }

    /// The SIMD branch stages write exactly what the portable one writes for every pattern of kept branches (the
    /// 4-branch ones do not occur in practice: the two knee signs are regular together), from random atan2
    /// results, on the built-in leg.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_branch_stages_match_for_every_kept_pattern() {
        #[target_feature(enable = "avx512f,avx2,fma")]
        fn f8(ik: &LegIk, ang: &[f64; 8], keep: u8) -> LegSolutions {
            ik.finish_f8(ang, keep)
        }
        #[target_feature(enable = "avx2,fma")]
        fn f4(ik: &LegIk, ang: &[f64; 8], keep: u8) -> LegSolutions {
            ik.finish_f4(ang, keep)
        }
        let model = RobotModel::builtin().unwrap();
        let ik = LegIk::new(model.chain(ChainId::LLeg)).unwrap();
        if !ik.build.avx2() {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let same = |a: &LegSolutions, b: &LegSolutions| {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.slots().iter().zip(b.slots()) {
                let bits = |v: &IkBranch6| (v.q.map(f64::to_bits), v.violation.to_bits());
                assert_eq!(bits(x), bits(y), "{x:?} vs {y:?}");
                assert_eq!(
                    (x.within_limits, x.worst_joint),
                    (y.within_limits, y.worst_joint)
                );
            }
        };
        for _ in 0..20_000 {
            let ang: [f64; 8] = std::array::from_fn(|_| {
                rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI)
            });
            for keep in [0xff, 0b1100_0011, 0b0011_1100] {
                let want = ik.finish_portable_ang(&ang, keep);
                // SAFETY: the build is AVX2 or AVX-512 only if the CPU supports AVX2 and FMA.
                same(&unsafe { f4(&ik, &ang, keep) }, &want);
                if ik.build.avx512() {
                    // SAFETY: the AVX-512 build only if the CPU supports AVX-512F.
                    same(&unsafe { f8(&ik, &ang, keep) }, &want);
                }
            }
        }
    }

    type IkBranch6 = crate::ik_solutions::IkBranch<6>;

    /// A joint range reaching past pi (hip yaw in [-0.5, 4]) takes the 2 pi shift into range: the solver finds
    /// the shifted angle, within limits, and matches the per-branch reference conversion.
    #[test]
    fn wide_range_joint_is_shifted_into_range() {
        let text = crate::robot_model::BUILTIN_KINEMATICS_TOML.replacen(
            "lower = -0.7853981633974483\nupper = 0.7853981633974483",
            "lower = -0.5\nupper = 4.0",
            1,
        );
        let chains = crate::dh_chain::parse_chains(&text, "wide").unwrap();
        let chain = &chains[0];
        assert_eq!(chain.joints()[0].upper, 4.0);
        let ik = LegIk::new(chain).unwrap();
        let maps = [0, 1, 2, 3, 4, 5].map(|k| JointMap::of(&chain.joints()[k]));
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut shifted = 0;
        let mut flat = Vec::new();
        for _ in 0..5_000 {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| rng.random_range(j.lower..=j.upper))
                .collect();
            let t = chain.chest_from_tip(&q).unwrap();
            let sols = ik.solve(&t).unwrap();
            let found = sols
                .branches()
                .iter()
                .any(|b| b.within_limits && b.q.iter().zip(&q).all(|(u, v)| (u - v).abs() < 1e-9));
            assert!(found, "{q:?}: {:?}", sols.branches());
            for b in sols.branches() {
                // the reference conversion of the same (already servo) angles gives the same branch
                let theta: [f64; 6] =
                    std::array::from_fn(|i| maps[i].offset + maps[i].sign * b.q[i]);
                let r = crate::ik_solutions::branch_from_theta(theta, &maps);
                for i in 0..6 {
                    assert!((r.q[i] - b.q[i]).abs() < 1e-12, "{:?} vs {:?}", r.q, b.q);
                }
                assert_eq!(r.within_limits, b.within_limits);
                assert_eq!(r.worst_joint, b.worst_joint);
            }
            shifted += usize::from(q[0].abs() > std::f64::consts::PI);
            flat.extend_from_slice(&crate::pose::to_rowmajor(&t));
        }
        assert!(shifted > 100);
        // the batch kernel's general build (2 pi shifts) writes what the per-target path writes
        let n = flat.len() / 16;
        let q_ref = [3.5, 0.0, -0.3, 0.6, -0.3, 0.0];
        let (mut out, mut st) = (vec![0.0; 6 * n], vec![0u8; n]);
        ik.solve_batch_flat(&flat, &q_ref, &mut out, &mut st)
            .unwrap();
        for k in 0..n {
            let t: &[f64; 16] = flat[16 * k..16 * k + 16].try_into().unwrap();
            let r = RawPose::from_rowmajor(t)
                .map_err(RawFail::from)
                .and_then(|t| ik.solve_raw(&t));
            let mut want = [0.0; 6];
            assert_eq!(st[k], batch_row(r, &q_ref, &mut want) as u8);
            for i in 0..6 {
                assert_eq!(out[6 * k + i].to_bits(), want[i].to_bits(), "row {k}");
            }
        }
    }

    /// The batch kernel (8 rows per block, one per SIMD lane) writes exactly, bit for bit, what the reference
    /// path writes: `batch_row` over the full `LegSolutions` of each row's per-target solve, for 10^5 targets
    /// mixing reachable, out-of-limit, unreachable, non-rigid and non-finite ones (and a partial last block), in
    /// the AVX-512 (where the CPU has it), AVX2 and portable builds, with one reference and with one per row.
    #[test]
    fn batch_kernel_equals_the_reference_path() {
        let model = RobotModel::builtin().unwrap();
        let chain = model.chain(ChainId::LLeg);
        let fast = LegIk::new(chain).unwrap();
        let mut avx2 = fast.clone();
        avx2.build = avx2.build.min(Build::Avx2);
        let mut portable = fast.clone();
        portable.build = Build::Portable;
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let n = 100_003;
        let mut flat = Vec::with_capacity(16 * n);
        for k in 0..n {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| rng.random_range(j.lower - 0.5..=j.upper + 0.5))
                .collect();
            let mut m = crate::pose::to_rowmajor(&chain.chest_from_tip(&q).unwrap());
            match k % 10 {
                7 => m[3] += rng.random_range(-1.0..1.0), // often unreachable
                8 => m[rng.random_range(0..16)] = [f64::NAN, f64::INFINITY, 1e300, 2.0][k % 4],
                9 => m[rng.random_range(0..11)] += 1e-3, // not rigid
                _ => {}
            }
            flat.extend_from_slice(&m);
        }
        let mut statuses = [0usize; 6];
        // a reference within [-pi, pi] (the short distance wrap) and one outside it (the general wrap)
        let refs = [
            [0.1, 0.0, -0.4, 0.8, -0.4, 0.0],
            [0.1, 4.0, -0.4, 0.8, -7.0, 0.0],
        ];
        // per-row references: random, some outside [-pi, pi]
        let per_row: Vec<f64> = (0..6 * n).map(|_| rng.random_range(-4.0..4.0)).collect();
        let row_ref = |k: usize, which: Option<usize>| -> [f64; 6] {
            match which {
                Some(i) => refs[i],
                None => per_row[6 * k..6 * k + 6].try_into().unwrap(),
            }
        };
        for (ik, which) in [
            (&fast, Some(0)),
            (&avx2, Some(0)),
            (&portable, Some(0)),
            (&fast, Some(1)),
            (&portable, Some(1)),
            (&fast, None),
            (&portable, None),
        ] {
            let mut out = vec![0.0; 6 * n];
            let mut st = vec![0u8; n];
            match which {
                Some(i) => ik.solve_batch_flat(&flat, &refs[i], &mut out, &mut st),
                None => ik.solve_batch_flat_refs(&flat, &per_row, &mut out, &mut st),
            }
            .unwrap();
            for k in 0..n {
                let t: &[f64; 16] = flat[16 * k..16 * k + 16].try_into().unwrap();
                let r = RawPose::from_rowmajor(t)
                    .map_err(RawFail::from)
                    .and_then(|t| ik.solve_raw(&t));
                let mut want = [0.0; 6];
                let ws = batch_row(r, &row_ref(k, which), &mut want) as u8;
                assert_eq!(st[k], ws, "row {k}");
                for i in 0..6 {
                    assert_eq!(out[6 * k + i].to_bits(), want[i].to_bits(), "row {k}");
                }
                statuses[ws as usize] += 1;
            }
        }
        // the sweep exercises every outcome but the singular one
        assert!(
            statuses[0] > 0 && statuses[1] > 0 && statuses[2] > 0,
            "{statuses:?}"
        );
        assert!(statuses[4] > 0 && statuses[5] > 0, "{statuses:?}");
    }

    /// The pose `q` reaches against the target: (position error [m], rotation error [rad]).
    fn pose_error(chain: &DhChain, q: &[f64], target: &[f64; 16]) -> (f64, f64) {
        let t = crate::pose::to_rowmajor(&chain.chest_from_tip(q).unwrap());
        let dp = (0..3)
            .map(|i| (t[4 * i + 3] - target[4 * i + 3]).powi(2))
            .sum::<f64>()
            .sqrt();
        // E = R_target^T R: its skew part is sin(angle) times the axis, exact to first order
        let e = |i: usize, j: usize| {
            (0..3)
                .map(|k| target[4 * k + i] * t[4 * k + j])
                .sum::<f64>()
        };
        let w = [e(2, 1) - e(1, 2), e(0, 2) - e(2, 0), e(1, 0) - e(0, 1)];
        let dr = 0.5 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        (dp, dr)
    }

    #[test]
    fn f32_kernel_reaches_its_targets_within_1e_5() {
        let model = RobotModel::builtin().unwrap();
        let n = 100_003;
        for (id, seed) in [(ChainId::RLeg, 5), (ChainId::LLeg, 6)] {
            let chain = model.chain(id);
            let ik = LegIk::new(chain).unwrap();
            if !ik.build.avx512() {
                eprintln!(
                    "no AVX-512F: the f32 entry points run the f64 kernel, checked against the same bounds"
                );
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut flat = Vec::with_capacity(16 * n);
            let mut bent = vec![false; n];
            for k in 0..n {
                let mut q: Vec<f64> = chain
                    .joints()
                    .iter()
                    .map(|j| rng.random_range(j.lower..=j.upper))
                    .collect();
                if k % 10 == 6 {
                    // near the straight knee, where the angles are ill-conditioned
                    q[3] = chain.joints()[3].lower + rng.random_range(0.0..0.02);
                }
                bent[k] = q[3] > chain.joints()[3].lower + 0.05;
                let mut m = crate::pose::to_rowmajor(&chain.chest_from_tip(&q).unwrap());
                match k % 10 {
                    7 => m[3] += rng.random_range(-1.0..1.0), // often unreachable
                    8 => m[rng.random_range(0..16)] = [f64::NAN, f64::INFINITY, 1e300, 2.0][k % 4],
                    9 => m[rng.random_range(0..11)] += 1e-3, // not rigid
                    _ => {}
                }
                flat.extend_from_slice(&m);
            }
            let q_ref = [0.1, 0.0, -0.4, 0.8, -0.4, 0.0];
            let per_row: Vec<f64> = (0..6 * n).map(|_| rng.random_range(-4.0..4.0)).collect();
            for per in [false, true] {
                let mut out64 = vec![0.0; 6 * n];
                let mut st64 = vec![0u8; n];
                let mut out32 = vec![0.0; 6 * n];
                let mut st32 = vec![0u8; n];
                if per {
                    ik.solve_batch_flat_refs(&flat, &per_row, &mut out64, &mut st64)
                        .unwrap();
                    ik.solve_batch_flat_refs_f32(&flat, &per_row, &mut out32, &mut st32)
                        .unwrap();
                } else {
                    ik.solve_batch_flat(&flat, &q_ref, &mut out64, &mut st64)
                        .unwrap();
                    ik.solve_batch_flat_f32(&flat, &q_ref, &mut out32, &mut st32)
                        .unwrap();
                }
                let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
                let mut worst_dq = 0.0f64;
                let (mut status_diff, mut branch_diff, mut ok, mut huge) = (0, 0, 0, 0);
                let (mut dqs, mut dqs_bent) = (vec![], vec![]);
                for k in 0..n {
                    let (s32, s64) = (st32[k], st64[k]);
                    let input =
                        |s: u8| s == IkStatus::NonFinite as u8 || s == IkStatus::NotRigid as u8;
                    if input(s32) || input(s64) {
                        // the input check is the f64 one in both
                        assert_eq!(s32, s64, "row {k}: {:?}", &flat[16 * k..16 * k + 16]);
                    }
                    if [3, 7, 11].iter().any(|&i| flat[16 * k + i] == 1e300) {
                        // a finite translation beyond the f32 range is still unreachable, not non-finite
                        assert_eq!(s32, IkStatus::Unreachable as u8, "row {k}");
                        huge += 1;
                    }
                    let q = &out32[6 * k..6 * k + 6];
                    if s32 != s64 {
                        status_diff += 1;
                    }
                    if s32 != IkStatus::Ok as u8 {
                        // failed rows are zeros (an OutsideLimits row is the least-violating branch)
                        if s32 != IkStatus::OutsideLimits as u8 {
                            assert!(q.iter().all(|&v| v == 0.0), "row {k}");
                        }
                        continue;
                    }
                    ok += 1;
                    for (j, jt) in chain.joints().iter().enumerate() {
                        assert!(
                            q[j] >= jt.lower - 1e-6 && q[j] <= jt.upper + 1e-6,
                            "row {k} joint {j}: {} outside [{}, {}]",
                            q[j],
                            jt.lower,
                            jt.upper
                        );
                    }
                    let t: &[f64; 16] = flat[16 * k..16 * k + 16].try_into().unwrap();
                    let (dp, dr) = pose_error(chain, q, t);
                    assert!(dp <= 1e-5 && dr <= 1e-5, "row {k}: {dp:e} m, {dr:e} rad");
                    worst_p = worst_p.max(dp);
                    worst_r = worst_r.max(dr);
                    if s64 == IkStatus::Ok as u8 {
                        let q64 = &out64[6 * k..6 * k + 6];
                        let dq = (0..6).map(|j| (q[j] - q64[j]).abs()).fold(0.0, f64::max);
                        if dq > 0.1 {
                            // another branch (they differ by far more)
                            branch_diff += 1;
                            continue;
                        }
                        worst_dq = worst_dq.max(dq);
                        dqs.push(dq);
                        if bent[k] && k % 10 != 7 {
                            dqs_bent.push(dq);
                        }
                    }
                }
                dqs.sort_by(f64::total_cmp);
                dqs_bent.sort_by(f64::total_cmp);
                let pct = |d: &[f64], p: f64| d[((d.len() - 1) as f64 * p) as usize];
                eprintln!(
                    "{} f32 (per-row refs {per}): {ok} rows solved; reached pose within {worst_p:.2e} m, \
                     {worst_r:.2e} rad; angles' distance to the f64 kernel's: median {:.1e}, 99 % {:.1e}, \
                     99.9 % {:.1e}, worst {worst_dq:.1e} rad (knee bent > 0.05 rad: 99 % {:.1e}, 99.9 % \
                     {:.1e}); {status_diff} statuses and {branch_diff} branch choices differ",
                    chain.name(),
                    pct(&dqs, 0.5),
                    pct(&dqs, 0.99),
                    pct(&dqs, 0.999),
                    pct(&dqs_bent, 0.99),
                    pct(&dqs_bent, 0.999),
                );
                assert!(ok > n / 2, "{ok}");
                assert!(huge > 0);
                assert!(pct(&dqs, 0.5) <= 1e-6, "{:e}", pct(&dqs, 0.5));
                assert!(pct(&dqs_bent, 0.99) <= 1e-5, "{:e}", pct(&dqs_bent, 0.99));
                assert!(status_diff <= n / 1000, "{status_diff}");
                assert!(branch_diff <= n / 1000, "{branch_diff}");
            }
        }
    }
}
