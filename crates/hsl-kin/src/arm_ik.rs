//! Closed-form 3-DOF arm IK: the hand position in the chest frame → up to 4 branches.
//!
//! Derivation (D-H angles θ1 shoulder pitch, θ2 shoulder roll, θ3 elbow; the pitch and roll axes meet at the
//! base origin). The hand in frame 2 is `RotX(α3) v` with `v = (a1 + a2 cos θ3, a2 sin θ3, 0)`, so
//! `|p|² = a1² + a2² + 2 a1 a2 cos θ3` gives the elbow (half-angle form, two signs). Then the base-frame
//! `p = RotZ(θ1) RotX(α2) RotZ(θ2) RotX(α3) v` has `p_z = σ2 sin θ2 v_x`, which gives the roll (r and π − r)
//! whenever |p_z| ≤ |v_x|, and θ1 is the planar angle from `(cos θ2 v_x, −σ2σ3 v_y)` to `(p_x, p_y)`.
//! (The paper's and MRL.m's arm formulas are wrong; see the model notes §3.) 6 atan2 per solve of all 4.

use nalgebra::Point3;

use crate::build::Build;
use crate::dh_chain::DhChain;
use crate::error::KinError;
use crate::fast_math::atan2;
use crate::ik_solutions::{
    ArmSolutions, IkStatus, JointMap, RawFail, batch_row, branch_from_theta, flat_batch,
    pick_nearest,
};
use crate::leg_ik::{OVERFLOW, REACH_TOLERANCE, SINGULAR_TOLERANCE, check_batch};
use crate::pose::RawPose;
use crate::structure::{STRUCTURE_TOLERANCE, check_half_pi, check_zero, inverse_raw};

/// Closed-form position IK of one arm chain (shoulder pitch, shoulder roll, elbow).
#[derive(Debug, Clone)]
pub struct ArmIk {
    chain: DhChain,
    base_from_chest: RawPose,
    /// Upper arm: shoulder-roll axis to elbow axis, D-H a3 [m].
    a1: f64,
    /// Forearm: elbow axis to hand point, tool x offset [m].
    a2: f64,
    s2: f64,
    s3: f64,
    maps: [JointMap; 3],
    /// Which build runs (AVX2: the same code compiled for AVX2 and FMA).
    build: Build,
}

impl ArmIk {
    /// A solver for `chain`; fails with [`KinError::UnsupportedChain`] unless the chain has 3 joints, the first
    /// two axes meet (α1 = 0, a1 = a2 = 0, α2 = ±π/2), α3 = ±π/2 with a3 ≠ 0, all d = 0, and the hand point lies
    /// on the x axis of the last D-H frame.
    pub fn new(chain: &DhChain) -> Result<ArmIk, KinError> {
        let j = chain.joints();
        let name = chain.name();
        if j.len() != 3 {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: format!("{} joints, need 3", j.len()),
            });
        }
        check_zero(name, &j[0].name, "alpha", j[0].alpha)?;
        check_zero(name, &j[0].name, "a", j[0].a)?;
        check_zero(name, &j[1].name, "a", j[1].a)?;
        for jj in j {
            check_zero(name, &jj.name, "d", jj.d)?;
        }
        let s2 = check_half_pi(name, &j[1].name, j[1].alpha)?;
        let s3 = check_half_pi(name, &j[2].name, j[2].alpha)?;
        let t = chain.tool().translation.vector;
        if t.y.abs() > STRUCTURE_TOLERANCE || t.z.abs() > STRUCTURE_TOLERANCE {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: "tool translation must lie on the last D-H x axis".into(),
            });
        }
        if j[2].a.abs() < 1e-6 || t.x.abs() < 1e-6 {
            return Err(KinError::UnsupportedChain {
                chain: name.into(),
                what: "upper arm or forearm length 0".into(),
            });
        }
        Ok(ArmIk {
            chain: chain.clone(),
            base_from_chest: inverse_raw(chain.base()),
            a1: j[2].a,
            a2: t.x,
            s2,
            s3,
            maps: [0, 1, 2].map(|k| JointMap::of(&j[k])),
            build: Build::detect(),
        })
    }

    /// The chain this solver inverts.
    pub fn chain(&self) -> &DhChain {
        &self.chain
    }

    /// Every branch for the hand position `chest_p_hand` [m].
    pub fn solve(&self, chest_p_hand: &Point3<f64>) -> Result<ArmSolutions, KinError> {
        self.solve_raw(&[chest_p_hand.x, chest_p_hand.y, chest_p_hand.z])
            .map_err(|e| e.into_error(self.chain.name()))
    }

    /// The within-limits branch nearest `q_ref` [rad], or `OutsideLimits`.
    pub fn solve_nearest(
        &self,
        chest_p_hand: &Point3<f64>,
        q_ref: &[f64; 3],
    ) -> Result<[f64; 3], KinError> {
        pick_nearest(&self.solve(chest_p_hand)?, q_ref, &self.chain)
    }

    /// Batched: hand positions [m] → nearest within-limits branch per row and a status; allocation-free.
    pub fn solve_batch(
        &self,
        targets: &[[f64; 3]],
        q_ref: &[f64; 3],
        out: &mut [[f64; 3]],
        status: &mut [IkStatus],
    ) -> Result<(), KinError> {
        check_batch(targets.len(), out.len(), status.len())?;
        for ((t, o), s) in targets.iter().zip(out.iter_mut()).zip(status.iter_mut()) {
            *s = batch_row(self.solve_raw(t), q_ref, o);
        }
        Ok(())
    }

    /// Batched over flat buffers (numpy layout): `targets` (N, 3), `out` (N, 3), `status` (N,) as `u8`.
    pub fn solve_batch_flat(
        &self,
        targets: &[f64],
        q_ref: &[f64; 3],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        self.solve_batch_flat_refs(targets, q_ref, out, status)
    }

    /// [`ArmIk::solve_batch_flat`] with one reference per row: `q_refs` is (N, 3), or (3,) for all rows.
    pub fn solve_batch_flat_refs(
        &self,
        targets: &[f64],
        q_refs: &[f64],
        out: &mut [f64],
        status: &mut [u8],
    ) -> Result<(), KinError> {
        flat_batch::<3, 3, 4>(
            targets,
            q_refs,
            out,
            status,
            ["targets (N*3)", "out (N*3)", "q_refs (3 or N*3)"],
            |t| self.solve_raw(t),
        )
    }

    /// The solver proper; dispatches to an AVX2+FMA build of the same code when the CPU has it.
    #[inline]
    pub(crate) fn solve_raw(&self, chest_p_hand: &[f64; 3]) -> Result<ArmSolutions, RawFail> {
        #[cfg(target_arch = "x86_64")]
        if self.build.avx2() {
            // SAFETY: the build uses AVX2 only if the running CPU supports AVX2 and FMA (checked in `new`).
            return unsafe { self.solve_raw_avx2(chest_p_hand) };
        }
        self.solve_raw_impl(chest_p_hand)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn solve_raw_avx2(&self, chest_p_hand: &[f64; 3]) -> Result<ArmSolutions, RawFail> {
        self.solve_raw_impl(chest_p_hand)
    }

    #[inline(always)]
    fn solve_raw_impl(&self, chest_p_hand: &[f64; 3]) -> Result<ArmSolutions, RawFail> {
        if !chest_p_hand.iter().all(|v| v.is_finite()) {
            return Err(RawFail::NonFinite("hand position"));
        }
        let b = &self.base_from_chest;
        let q = chest_p_hand;
        let mut p = [0.0; 3];
        for i in 0..3 {
            p[i] = b.r[i][0] * q[0] + b.r[i][1] * q[1] + b.r[i][2] * q[2] + b.p[i];
        }
        let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if !d.is_finite() {
            return Err(OVERFLOW);
        }
        let (l1, l2) = (self.a1.abs(), self.a2.abs());
        let (sum, diff) = (l1 + l2, (l1 - l2).abs());
        if d > sum + REACH_TOLERANCE {
            return Err(RawFail::Unreachable {
                which: "shoulder-hand distance > upper arm + forearm",
                by: d - sum,
            });
        }
        if d < diff - REACH_TOLERANCE {
            return Err(RawFail::Unreachable {
                which: "shoulder-hand distance < |upper arm - forearm|",
                by: diff - d,
            });
        }
        let aa = ((sum - d) * (sum + d)).max(0.0);
        let bb = ((d - diff) * (d + diff)).max(0.0);
        let (a, bq) = (aa.sqrt(), bb.sqrt());
        let den = aa + bb;
        let phi = 2.0 * atan2(a, bq);
        let (sphi, cphi) = (2.0 * a * bq / den, (bb - aa) / den);
        let kpos = self.a1 * self.a2 > 0.0;
        let (th3p, s3p, c3) = if kpos {
            (phi, sphi, cphi)
        } else {
            (std::f64::consts::PI - phi, sphi, -cphi)
        };
        let vx = self.a1 + self.a2 * c3;
        if vx.abs() < SINGULAR_TOLERANCE {
            return Err(RawFail::Singular(
                "elbow bent so that the hand lies on the shoulder roll axis",
            ));
        }
        let c2v2 = vx * vx - p[2] * p[2];
        if c2v2 < -2.0 * REACH_TOLERANCE * vx.abs() {
            return Err(RawFail::Unreachable {
                which: "hand outside the shoulder-roll band |z0| <= a1 + a2 cos(elbow)",
                by: p[2].abs() - vx.abs(),
            });
        }
        let cv = c2v2.max(0.0).sqrt(); // cos θ2 * v_x for roll branch a, up to sign
        let s2v = self.s2 * p[2]; // sin θ2 * v_x
        let th2a = atan2(s2v / vx, cv / vx);
        let th2b = std::f64::consts::PI - th2a;
        let mut out = ArmSolutions::default();
        for es in [1.0, -1.0] {
            let th3 = es * th3p;
            let vy = es * self.a2 * s3p;
            for (th2, c2vx) in [(th2a, cv), (th2b, -cv)] {
                let gx = c2vx;
                let gy = -self.s2 * self.s3 * vy;
                if gx * gx + gy * gy < SINGULAR_TOLERANCE * SINGULAR_TOLERANCE {
                    continue;
                }
                let th1 = atan2(gx * p[1] - gy * p[0], gx * p[0] + gy * p[1]);
                out.push(branch_from_theta([th1, th2, th3], &self.maps));
            }
        }
        if out.is_empty() {
            return Err(RawFail::Singular(
                "hand on the shoulder pitch axis: shoulder pitch undetermined",
            ));
        }
        Ok(out)
    }
}
