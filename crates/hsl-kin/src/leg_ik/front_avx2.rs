//! The per-target leg solve's closed form up to its eight atan2, in AVX2 registers (the AVX2 and AVX-512 builds,
//! for legs whose ankle frame is an axis move of the target: [`AnkleAxes`]).
//!
//! It is [`LegIk::front_args_ankle`] with every operation on the same values in the same order, so that its
//! atan2 arguments and flags are bit for bit the portable build's (`leg_ik` test `simd_and_portable_builds_agree`
//! compares them; it fails if one grouping or one fused multiply-add differs). The scalar parts (reach flags,
//! pitch factors) are the same functions; the vector parts are the hip centre, the squared distance and the
//! knee in every lane, the hip yaw column, and the four ankle and hip pitch arguments per knee sign as two
//! multiply-adds of the knee's sine, so that the compiler cannot interleave the knee's chain with the ones
//! beside it (as its scheduling of the scalar form did).
//!
//! Every function here needs AVX2 and FMA (it is only inlined into functions compiled with them).

use super::{AnkleAxes, LegArgs, LegFlags, LegIk};
use crate::real::avx2::F4;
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

/// `(a, a, b, b)`.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn pair(a: f64, b: f64) -> __m256d {
    // SAFETY: AVX (the caller's contract).
    unsafe { _mm256_setr_pd(a, a, b, b) }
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
pub(super) unsafe fn front(
    ik: &LegIk,
    rows: [__m256d; 3],
    p: [__m256d; 3],
) -> (VecArgs, LegFlags<f64>) {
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
        // |p|^2 and the knee, in every lane
        let d2 = add(add(mul(p[0], p[0]), mul(p[1], p[1])), mul(p[2], p[2]));
        let (s4p, c4x, c4) = ik.knee(F4(d2));
        let (s4p, c4x, c4, d2) = (s4p.0, lane0(c4x.0), lane0(c4.0), lane0(d2));
        let [overflow, far, near, singular] = ik.reach_flags(d2, rho2);
        let rho = rho2.sqrt();
        let (s2, s3, s6) = (ik.s2, ik.s3, ik.s6);

        // hip yaw and roll: (n02, n12, n22) = col0 q2[0] + col1 q2[1], columns 0 and 1 of m (lane 3 any)
        let col0 = _mm256_blend_pd::<0b0100>(
            _mm256_unpacklo_pd(rows[0], rows[1]),
            _mm256_permute4x64_pd::<0b00_00_00_00>(rows[2]),
        );
        let col1 = _mm256_blend_pd::<0b0100>(
            _mm256_unpackhi_pd(rows[0], rows[1]),
            _mm256_permute4x64_pd::<0b01_01_01_01>(rows[2]),
        );
        let n2 = add(mul(col0, bc(-(s6 * hy))), mul(col1, bc(s6 * hx)));
        let nn = mul(n2, n2);
        let sn2 = lane0(nn) + lane1(nn);
        let sn = sn2.sqrt();
        let hip_ok = ik.hip_regular(sn2, rho2);
        // (s3 n02, s3 n12, -(s2 s3) n22, 0)
        let n2s = mul(n2, _mm256_setr_pd(s3, s3, -(s2 * s3), 0.0));

        // the knee signs' ankle pitch (cr+, cr-, dt+, dt-) and hip pitch (py+, py-, px+, px-): s4 a + b
        let r2h = mul(rows[2], h);
        let f = ik.pitch_factors(
            hz,
            rho,
            rho2,
            c4,
            lane0(r2h) + lane1(r2h),
            s6 * lane2(rows[2]),
        );
        let s4 = _mm256_xor_pd(s4p, _mm256_setr_pd(0.0, -0.0, 0.0, -0.0));
        let crdt = _mm256_fmadd_pd(s4, pair(f.cr_s, f.dt_s), pair(f.cr_0, f.dt_0));
        let pxy = _mm256_fmadd_pd(s4, pair(f.py_s, f.px_s), pair(f.py_0, f.px_0));
        let sq = mul(crdt, crdt);
        let ok =
            _mm256_cmp_pd::<_CMP_GE_OQ>(add(sq, _mm256_permute2f128_pd::<0x01>(sq, sq)), bc(1e-36));
        let ok = _mm256_movemask_pd(ok);

        // ys = (s4p, -hy, cr+, cr-, s3 n12, sn, py+, py-), xs = (c4x, hx, dt+, dt-, s3 n02, -(s2 s3) n22, px+, px-)
        let s4p = lane0(s4p);
        let ys = [
            _mm256_permute2f128_pd::<0x20>(_mm256_castpd128_pd256(_mm_setr_pd(s4p, -hy)), crdt),
            _mm256_permute2f128_pd::<0x20>(
                _mm256_castpd128_pd256(_mm_setr_pd(lane1(n2s), sn)),
                pxy,
            ),
        ];
        let xs = [
            _mm256_permute2f128_pd::<0x30>(_mm256_castpd128_pd256(_mm_setr_pd(c4x, hx)), crdt),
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
