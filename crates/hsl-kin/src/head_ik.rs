//! Closed-form 2-DOF head look-at: aim the camera optical axis (camera +x) at a point → up to 2 branches.
//!
//! Exact with the pan-tilt axis offset and the camera height. The optical ray lies in the vertical plane
//! through the pan axis, so pan = atan2(y, x) of the target about the pan axis (front branch) or that + π (back
//! branch). In that plane, with the tilt axis at X = a (the D-H a2, −21.3 mm) and the camera h above it, the ray
//! condition is `sin(ψ + θ2) = h / r` where (r, ψ) is the target around the tilt axis; the solution with
//! `cos(ψ + θ2) > 0` keeps the target in front of the camera (the other one is rejected).

use nalgebra::Point3;

use crate::build::Build;
use crate::dh_chain::DhChain;
use crate::error::KinError;
use crate::fast_math::atan2;
use crate::ik_solutions::{
    HeadSolutions, IkStatus, JointMap, RawFail, batch_row, branch_from_theta, flat_batch,
    pick_nearest,
};
use crate::leg_ik::{OVERFLOW, SINGULAR_TOLERANCE, check_batch};
use crate::pose::RawPose;
use crate::structure::{STRUCTURE_TOLERANCE, check_half_pi, check_zero, inverse_raw};

/// Closed-form look-at IK of the head chain (pan, tilt).
#[derive(Debug, Clone)]
pub struct HeadIk {
    chain: DhChain,
    base_from_chest: RawPose,
    /// Pan axis to tilt axis, D-H a2 [m].
    a2: f64,
    /// Camera distance from the tilt axis, perpendicular to the optical axis [m].
    h: f64,
    s2: f64,
    maps: [JointMap; 2],
    /// Which build runs (AVX2: the same code compiled for AVX2 and FMA).
    build: Build,
}

impl HeadIk {
    /// A solver for `chain`; fails with [`KinError::UnsupportedChain`] unless the chain has 2 joints (α1 = 0,
    /// a1 = 0, α2 = ±π/2, d = 0) and the tool's x axis (the optical axis) is the last D-H x axis, with the camera
    /// offset along the last D-H y axis only.
    pub fn new(chain: &DhChain) -> Result<HeadIk, KinError> {
        let j = chain.joints();
        let name = chain.name();
        if j.len() != 2 {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: format!("{} joints, need 2", j.len()),
            });
        }
        check_zero(name, &j[0].name, "alpha", j[0].alpha)?;
        check_zero(name, &j[0].name, "a", j[0].a)?;
        check_zero(name, &j[0].name, "d", j[0].d)?;
        check_zero(name, &j[1].name, "d", j[1].d)?;
        let s2 = check_half_pi(name, &j[1].name, j[1].alpha)?;
        let tool = chain.tool();
        let ox = tool.rotation.matrix().column(0);
        let t = tool.translation.vector;
        if (ox[0] - 1.0).abs() > STRUCTURE_TOLERANCE
            || t.x.abs() > STRUCTURE_TOLERANCE
            || t.z.abs() > STRUCTURE_TOLERANCE
        {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: "camera optical axis must be the tilt frame's x axis, camera offset along its y axis".into(),
            });
        }
        Ok(HeadIk {
            chain: chain.clone(),
            base_from_chest: inverse_raw(chain.base()),
            a2: j[1].a,
            h: -t.y,
            s2,
            maps: [JointMap::of(&j[0]), JointMap::of(&j[1])],
            build: Build::detect(),
        })
    }

    /// The chain this solver inverts.
    pub fn chain(&self) -> &DhChain {
        &self.chain
    }

    /// Every branch that aims the optical axis at `chest_p_target` [m].
    pub fn look_at(&self, chest_p_target: &Point3<f64>) -> Result<HeadSolutions, KinError> {
        self.solve_raw(&[chest_p_target.x, chest_p_target.y, chest_p_target.z])
            .map_err(|e| e.into_error(self.chain.name()))
    }

    /// The within-limits branch nearest `q_ref` [rad], or `OutsideLimits`.
    pub fn look_at_nearest(
        &self,
        chest_p_target: &Point3<f64>,
        q_ref: &[f64; 2],
    ) -> Result<[f64; 2], KinError> {
        pick_nearest(&self.look_at(chest_p_target)?, q_ref, &self.chain)
    }

    /// Batched look-at: target points [m] → nearest within-limits branch per row and a status; allocation-free.
    pub fn look_at_batch(
        &self,
        targets: &[[f64; 3]],
        q_ref: &[f64; 2],
        out: &mut [[f64; 2]],
        status: &mut [IkStatus],
    ) -> Result<(), KinError> {
        check_batch(targets.len(), out.len(), status.len())?;
        for ((t, o), s) in targets.iter().zip(out.iter_mut()).zip(status.iter_mut()) {
            *s = batch_row(self.solve_raw(t), q_ref, o);
        }
        Ok(())
    }

    /// Batched over flat buffers (numpy layout): `targets` (N, 3), `out` (N, 2), `status` (N,) as `u8`.
    pub fn look_at_batch_flat(
        &self,
        targets: &[f64],
        q_ref: &[f64; 2],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.look_at_batch_flat_refs(targets, q_ref, out, status)
    }

    /// [`HeadIk::look_at_batch_flat`] with one reference per row: `q_refs` is (N, 2), or (2,) for all rows.
    pub fn look_at_batch_flat_refs(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        flat_batch::<3, 2, 2>(
            targets,
            q_refs,
            out,
            status,
            ["targets (N*3)", "out (N*2)", "q_refs (2 or N*2)"],
            |t| self.solve_raw(t),
        )
    }

    /// The solver proper; dispatches to an AVX2+FMA build of the same code when the CPU has it.
    #[inline]
    pub(crate) fn solve_raw(&self, chest_p_target: &[f64; 3]) -> Result<HeadSolutions, RawFail> {
        #[cfg(target_arch = "x86_64")]
        if self.build.avx2() {
            // SAFETY: the build uses AVX2 only if the running CPU supports AVX2 and FMA (checked in `new`).
            return unsafe { self.solve_raw_avx2(chest_p_target) };
        }
        self.solve_raw_impl(chest_p_target)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn solve_raw_avx2(&self, chest_p_target: &[f64; 3]) -> Result<HeadSolutions, RawFail> {
        self.solve_raw_impl(chest_p_target)
    }

    #[inline(always)]
    fn solve_raw_impl(&self, chest_p_target: &[f64; 3]) -> Result<HeadSolutions, RawFail> {
        if !chest_p_target.iter().all(|v| v.is_finite()) {
            return Err(RawFail::NonFinite("look-at target"));
        }
        let b = &self.base_from_chest;
        let q = chest_p_target;
        let mut t = [0.0; 3];
        for i in 0..3 {
            t[i] = b.r[i][0] * q[0] + b.r[i][1] * q[1] + b.r[i][2] * q[2] + b.p[i];
        }
        if !(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).is_finite() {
            return Err(OVERFLOW);
        }
        let rho = (t[0] * t[0] + t[1] * t[1]).sqrt();
        if rho < SINGULAR_TOLERANCE {
            return Err(RawFail::Singular(
                "target on the pan axis: pan undetermined",
            ));
        }
        let th1a = atan2(t[1], t[0]);
        let zp = -self.s2 * t[2];
        let h = self.h;
        let mut out = HeadSolutions::default();
        let mut miss: f64 = 0.0;
        for (th1, x) in [(th1a, rho), (th1a + std::f64::consts::PI, -rho)] {
            let xp = x - self.a2;
            let r2 = xp * xp + zp * zp;
            let m2 = r2 - h * h;
            if m2.is_nan() || m2 <= 0.0 {
                miss = miss.max(h.abs() - r2.sqrt());
                continue;
            }
            let m = m2.sqrt();
            let th2 = atan2(h * xp - m * zp, m * xp + h * zp);
            out.push(branch_from_theta([th1, th2], &self.maps));
        }
        if out.is_empty() {
            return Err(RawFail::Unreachable {
                which: "target within the camera height of the tilt axis",
                by: miss,
            });
        }
        Ok(out)
    }
}
