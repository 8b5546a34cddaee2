//! The per-target leg solve's closed form up to its eight atan2, in AVX2 registers (the AVX2 and AVX-512 builds,
//! for legs whose ankle frame is an axis move of the target: [`AnkleAxes`]).
//!
//! It is [`LegIk::front_args_ankle`] with every operation on the same values in the same order, so that its
//! atan2 arguments and flags are bit for bit the portable build's (`leg_ik` test `simd_and_portable_builds_agree`
//! compares them). The scalar parts (reach flags, knee, hip scale factors) are the same functions; the
//! vector parts lay the hip centre, the hip yaw column and the four hip pitch dot products (two per knee sign)
//! across lanes, so that the knee's square root, the ankle roll's square root and division, and the hip roll's
//! square root run side by side instead of one after the other as the compiler schedules the scalar form.
//!
//! Every function here needs AVX2 and FMA (it is only inlined into functions compiled with them).

use super::{AnkleAxes, LegArgs, LegFlags, LegIk};
use std::arch::x86_64::*;

/// A leg solve's eight atan2 arguments `LegArgs::ys`, `xs` (lanes 0..4 and 4..8), in registers.
#[derive(Clone, Copy)]
pub(super) struct VecArgs {
    pub ys: [__m256d; 2],
    pub xs: [__m256d; 2],
}

impl VecArgs {
    /// The arguments of `a`.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn of(a: &LegArgs<f64>) -> VecArgs {
        // SAFETY: loads of 4 of the 8 values each.
        unsafe {
            VecArgs {
                ys: [
                    _mm256_loadu_pd(a.ys.as_ptr()),
                    _mm256_loadu_pd(a.ys[4..].as_ptr()),
                ],
                xs: [
                    _mm256_loadu_pd(a.xs.as_ptr()),
                    _mm256_loadu_pd(a.xs[4..].as_ptr()),
                ],
            }
        }
    }
}

/// `-v` per lane.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn neg(v: __m256d) -> __m256d {
    // SAFETY: AVX (the caller's contract).
    unsafe { _mm256_xor_pd(v, _mm256_set1_pd(-0.0)) }
}

/// `(lo[0], lo[1], v[0], v[1])`.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn with_hi(lo: __m128d, v: __m256d) -> __m256d {
    // SAFETY: AVX (the caller's contract).
    unsafe { _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), _mm256_castpd256_pd128(v)) }
}

/// Lane 0 of `v`.
#[inline(always)]
fn lane0(v: __m256d) -> f64 {
    // SAFETY: a register move (AVX, which the callers have).
    unsafe { _mm256_cvtsd_f64(v) }
}

/// Lane 1 of `v`.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn lane1(v: __m256d) -> f64 {
    // SAFETY: AVX (the caller's contract).
    unsafe { _mm256_cvtsd_f64(_mm256_permute_pd::<0b0101>(v)) }
}

/// Lane 2 of `v`.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn lane2(v: __m256d) -> f64 {
    // SAFETY: AVX (the caller's contract).
    unsafe { _mm_cvtsd_f64(_mm256_extractf128_pd::<1>(v)) }
}

/// [`LegIk::front_args_ankle`] of `m = base_from_chest * chest_from_sole * tool_inv`, given as its rotation rows
/// `rows` (lanes 0..3; lane 3 any finite value) and its translation's entries each in every lane of `p`.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[inline(always)]
pub(super) unsafe fn front(ik: &LegIk, rows: [__m256d; 3], p: [__m256d; 3]) -> (VecArgs, LegFlags) {
    // SAFETY: register arithmetic and shuffles, AVX2 (the caller's contract).
    unsafe {
        use _mm256_add_pd as add;
        use _mm256_mul_pd as mul;
        use _mm256_set1_pd as bc;
        // h = -((r0 p0 + r1 p1) + r2 p2): the hip centre (hx, hy, hz, -) in the ankle roll frame
        let h = neg(add(
            add(mul(rows[0], p[0]), mul(rows[1], p[1])),
            mul(rows[2], p[2]),
        ));
        let hh = mul(h, h);
        let (hx, hy, hz) = (lane0(h), lane1(h), lane2(h));
        let rho2 = lane0(hh) + lane1(hh);
        let d2 = rho2 + lane2(hh);
        let [overflow, far, near, singular] = ik.reach_flags(d2, rho2);
        let (s4p, c4) = ik.knee_sin_cos(d2);
        let k = ik.hip_scales(hx, hy, hz, rho2, c4);
        let (s2, s3, s6) = (ik.s2, ik.s3, ik.s6);

        // r2's entries in every lane; columns 0 and 1 of m (lane 3 any)
        let r20 = _mm256_permute4x64_pd::<0b00_00_00_00>(rows[2]);
        let r21 = _mm256_permute4x64_pd::<0b01_01_01_01>(rows[2]);
        let r22 = _mm256_permute4x64_pd::<0b10_10_10_10>(rows[2]);
        let col0 = _mm256_blend_pd::<0b0100>(_mm256_unpacklo_pd(rows[0], rows[1]), r20);
        let col1 = _mm256_blend_pd::<0b0100>(_mm256_unpackhi_pd(rows[0], rows[1]), r21);
        // hip yaw and roll: (n02, n12, n22) = col0 q2[0] + col1 q2[1]
        let n2 = add(mul(col0, bc(-(s6 * hy))), mul(col1, bc(s6 * hx)));
        let nn = mul(n2, n2);
        let sn2 = lane0(nn) + lane1(nn);
        let sn = sn2.sqrt();
        let hip_ok = ik.hip_regular(sn2, rho2);
        // (s3 n02, s3 n12, -(s2 s3) n22, 0)
        let n2s = mul(n2, _mm256_setr_pd(s3, s3, -(s2 * s3), 0.0));

        // the knee signs' ankle and hip pitch, lanes (+, -, +, -)
        let s4 = _mm256_xor_pd(bc(s4p), _mm256_setr_pd(0.0, -0.0, 0.0, -0.0));
        let wy = mul(bc(ik.a4), s4);
        let cr = _mm256_sub_pd(mul(bc(k.rho), wy), bc(k.h5y_wx));
        let dt = add(bc(k.rho_wx), mul(bc(k.h5y), wy));
        let ok = _mm256_cmp_pd::<_CMP_GE_OQ>(add(mul(cr, cr), mul(dt, dt)), bc(1e-36));
        let ok = _mm256_movemask_pd(ok);
        // (s45+, s45-, c45+, c45-): s4 dt + c4 cr and c4 dt + (-s4) cr (= c4 dt - s4 cr)
        let c4v = bc(c4);
        let a = _mm256_blend_pd::<0b1100>(s4, c4v);
        let b = _mm256_blend_pd::<0b1100>(c4v, neg(s4));
        let kv = add(mul(a, dt), mul(b, cr));
        // the columns q1 (lanes 0, 1) and q0 (lanes 2, 3) of R03, then r2 . q: (n21+, n21-, n20+, n20-)
        let qa = mul(kv, bc(k.hxk));
        let qb = mul(kv, bc(k.hyk));
        let kswap = _mm256_permute2f128_pd::<0x01>(kv, kv);
        let qc = mul(
            kswap,
            _mm256_xor_pd(bc(k.s6rk), _mm256_setr_pd(-0.0, -0.0, 0.0, 0.0)),
        );
        let n2x = add(add(mul(r20, qa), mul(r21, qb)), mul(r22, qc));
        // (py+, py-, px+, px-)
        let pxy = mul(n2x, _mm256_setr_pd(-s2, -s2, s2, s2));

        // ys = (s4p, -hy, cr+, cr-, s3 n12, sn, py+, py-), xs = (c4, hx, dt+, dt-, s3 n02, -(s2 s3) n22, px+, px-)
        let ys = [
            with_hi(_mm_setr_pd(s4p, -hy), cr),
            with_hi(_mm_setr_pd(lane1(n2s), sn), pxy),
        ];
        let xs = [
            with_hi(_mm_setr_pd(c4, hx), dt),
            _mm256_blend_pd::<0b1100>(_mm256_permute4x64_pd::<0b11_11_10_00>(n2s), pxy),
        ];
        let flags = LegFlags {
            valid: [hip_ok & (ok & 1 != 0), hip_ok & (ok & 2 != 0)],
            overflow,
            far,
            near,
            singular,
            d2,
        };
        (VecArgs { ys, xs }, flags)
    }
}

impl AnkleAxes {
    /// The translation of m, each entry in every lane (as [`AnkleAxes::apply`]): `xa[i] * along + (v[i] + base[i])`
    /// for the target's rotation entries `xa[i] = x[i][axis]` and translation `v`.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub(super) unsafe fn translation_lanes(&self, xa: [&f64; 3], v: [&f64; 3]) -> [__m256d; 3] {
        // SAFETY: broadcasts from the given references, register arithmetic (AVX, the caller's contract).
        unsafe {
            std::array::from_fn(|i| {
                _mm256_add_pd(
                    _mm256_mul_pd(_mm256_broadcast_sd(xa[i]), _mm256_set1_pd(self.along)),
                    _mm256_add_pd(_mm256_broadcast_sd(v[i]), _mm256_set1_pd(self.base[i])),
                )
            })
        }
    }
}
