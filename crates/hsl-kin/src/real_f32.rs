//! 16 lanes of f32 in one AVX-512 register: the lane type of the reduced-precision batch kernel
//! ([`crate::LegIk::solve_batch_flat_f32`]), which loads and checks its rows in f64 and computes the closed form
//! in f32, twice the rows per instruction of the f64 kernel.
//!
//! Unlike the f64 lane types, an F16 does not reproduce the scalar solve bit for bit: it is the same formula in
//! single precision. Its one transcendental, atan2, is the f32 Cephes `atanf` rational behind a one-division
//! argument reduction ([`atan2_f32`]), within 4e-7 rad of the exact angle.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::real::avx512::{F8, F8x2, M8x2};
use crate::real::{Compute, Lanewise, Real};

/// 16 lanes of f32. Exists only where the CPU has AVX-512F (the kernel that uses it is dispatched on it).
#[derive(Clone, Copy)]
pub(crate) struct F16(pub __m512);
/// 16 lane flags, one bit each.
#[derive(Clone, Copy)]
pub(crate) struct M16(pub __mmask16);

// SAFETY (every `unsafe` block below): the intrinsics need AVX-512F, which the CPU has whenever an F16 exists
// (see the type's documentation); they touch no memory except through the given references.
macro_rules! op {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F16 {
            type Output = F16;
            #[inline(always)]
            fn $f(self, o: F16) -> F16 {
                unsafe { F16($intr(self.0, o.0)) }
            }
        }
    };
}
op!(Add, add, _mm512_add_ps);
op!(Sub, sub, _mm512_sub_ps);
op!(Mul, mul, _mm512_mul_ps);
op!(Div, div, _mm512_div_ps);

impl BitAnd for M16 {
    type Output = M16;
    #[inline(always)]
    fn bitand(self, o: M16) -> M16 {
        M16(self.0 & o.0)
    }
}
impl BitOr for M16 {
    type Output = M16;
    #[inline(always)]
    fn bitor(self, o: M16) -> M16 {
        M16(self.0 | o.0)
    }
}
impl Not for M16 {
    type Output = M16;
    #[inline(always)]
    fn not(self) -> M16 {
        M16(!self.0)
    }
}

#[inline(always)]
fn bits(x: __m512) -> __m512i {
    unsafe { _mm512_castps_si512(x) }
}
#[inline(always)]
fn float(x: __m512i) -> __m512 {
    unsafe { _mm512_castsi512_ps(x) }
}
const SIGN: i32 = i32::MIN;

impl Neg for F16 {
    type Output = F16;
    #[inline(always)]
    fn neg(self) -> F16 {
        unsafe {
            F16(float(_mm512_xor_si512(
                bits(self.0),
                _mm512_set1_epi32(SIGN),
            )))
        }
    }
}

impl Real for F16 {
    type Mask = M16;
    const REDUCED: bool = true;
    /// `v` rounded to the nearest f32 (an f64 beyond the f32 range becomes infinite).
    #[inline(always)]
    fn splat(v: f64) -> F16 {
        unsafe { F16(_mm512_set1_ps(v as f32)) }
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> M16 {
        M16(if b { 0xffff } else { 0 })
    }
    #[inline(always)]
    fn sqrt(self) -> F16 {
        unsafe { F16(_mm512_sqrt_ps(self.0)) }
    }
    #[inline(always)]
    fn mul_add(self, a: F16, b: F16) -> F16 {
        unsafe { F16(_mm512_fmadd_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn abs(self) -> F16 {
        unsafe {
            F16(float(_mm512_andnot_si512(
                _mm512_set1_epi32(SIGN),
                bits(self.0),
            )))
        }
    }
    #[inline(always)]
    fn copysign(self, sign: F16) -> F16 {
        unsafe {
            let s = _mm512_set1_epi32(SIGN);
            F16(float(_mm512_or_si512(
                _mm512_andnot_si512(s, bits(self.0)),
                _mm512_and_si512(s, bits(sign.0)),
            )))
        }
    }
    #[inline(always)]
    fn gt(self, o: F16) -> M16 {
        unsafe { M16(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn ge(self, o: F16) -> M16 {
        unsafe { M16(_mm512_cmp_ps_mask::<_CMP_GE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: F16) -> M16 {
        unsafe { M16(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn le(self, o: F16) -> M16 {
        unsafe { M16(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn is_nan(self) -> M16 {
        unsafe { M16(_mm512_cmp_ps_mask::<_CMP_UNORD_Q>(self.0, self.0)) }
    }
    #[inline(always)]
    fn select(m: M16, a: F16, b: F16) -> F16 {
        // lanes of the second operand where the mask bit is set
        unsafe { F16(_mm512_mask_blend_ps(m.0, b.0, a.0)) }
    }
    /// The single-precision atan2 ([`atan2_f32`]), not the f64 form.
    #[inline(always)]
    fn atan2_8(y: &[F16; 8], x: &[F16; 8]) -> [F16; 8] {
        let mut r = *y;
        for i in 0..8 {
            r[i] = atan2_f32(y[i], x[i]);
        }
        r
    }
}

impl Lanewise for F16 {
    #[inline(always)]
    fn codes(self) -> [u8; 16] {
        let mut c = [0u8; 16];
        // SAFETY: truncates the 16 lanes to integers, narrows them to bytes and stores the 16 bytes into `c`.
        unsafe {
            let b = _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(self.0));
            _mm_storeu_si128(c.as_mut_ptr().cast(), b);
        }
        c
    }
    #[inline(always)]
    fn any(m: M16) -> bool {
        m.0 != 0
    }
}

/// Rows 0..8 of the f64 block in lanes 0..8, rows 8..16 in lanes 8..16.
impl Compute<F8x2> for F16 {
    /// Each lane rounded to the nearest f32 (beyond the f32 range: infinite).
    #[inline(always)]
    fn from_io(v: F8x2) -> F16 {
        unsafe {
            let lo = _mm256_castps_pd(_mm512_cvtpd_ps(v.0.0));
            let hi = _mm256_castps_pd(_mm512_cvtpd_ps(v.1.0));
            F16(_mm512_castpd_ps(_mm512_insertf64x4::<1>(
                _mm512_castpd256_pd512(lo),
                hi,
            )))
        }
    }
    /// Each lane exactly.
    #[inline(always)]
    fn to_io(self) -> F8x2 {
        unsafe {
            let lo = _mm512_castps512_ps256(self.0);
            let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(self.0)));
            F8x2(F8(_mm512_cvtps_pd(lo)), F8(_mm512_cvtps_pd(hi)))
        }
    }
    #[inline(always)]
    fn mask_from_io(m: M8x2) -> M16 {
        M16(u16::from(m.0.0) | (u16::from(m.1.0) << 8))
    }
}

/// atan2(y, x) [rad] in [-pi, pi] in f32 arithmetic, for any finite arguments (0 for (0, 0)): the Cephes
/// `atanf` polynomial on |t| <= tan(pi/8), reached by t = min/max(|y|, |x|) and, above tan(pi/8),
/// (min - max) / (min + max) + pi/4, formed before the one division. Within 4e-7 rad (1.7 ulp of pi) of the
/// exact angle (tested against f64 atan2).
#[inline(always)]
pub(crate) fn atan2_f32<T: Real>(y: T, x: T) -> T {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let c = T::splat;
    let (swap, big, num, den) =
        crate::fast_math::atan2_reduce(y, x, std::f64::consts::SQRT_2 - 1.0);
    let t = num / den;
    let z = t * t;
    let p = c(8.053_744_495_38e-2).mul_add(z, c(-1.387_768_560_32e-1));
    let p = p.mul_add(z, c(1.997_771_064_78e-1));
    let p = p.mul_add(z, c(-3.333_294_915_39e-1));
    let mut r = (p * z).mul_add(t, t);
    r = r + T::select(big, c(FRAC_PI_4), c(0.0));
    r = T::select(swap, c(FRAC_PI_2) - r, r);
    r = T::select(x.lt(c(0.0)), c(PI) - r, r);
    r.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[target_feature(enable = "avx512f")]
    fn atan2_lanes(y: &[f32; 16], x: &[f32; 16]) -> [f32; 16] {
        let mut out = [0.0f32; 16];
        // SAFETY: 16 values loaded from and stored into arrays of 16.
        unsafe {
            let r = atan2_f32(
                F16(_mm512_loadu_ps(y.as_ptr())),
                F16(_mm512_loadu_ps(x.as_ptr())),
            );
            _mm512_storeu_ps(out.as_mut_ptr(), r.0);
        }
        out
    }

    #[test]
    fn f32_atan2_is_within_its_bound_over_every_quadrant_and_scale() {
        if !crate::build::Build::detect().avx512() {
            eprintln!("SKIPPED: the f32 lanes need AVX-512F, which this CPU lacks");
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst = 0.0f64;
        let specials = [
            (0.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (1.0, -1.0),
            (-3.0, -3.0),
            (1e-30, 1.0),
            (1.0, 1e-30),
            (3e38, 3e38),
            (1e-38, -1e-38),
        ];
        for k in 0..40_000 {
            let mut y = [0.0f32; 16];
            let mut x = [0.0f32; 16];
            for l in 0..16 {
                if k == 0 && l < specials.len() {
                    (y[l], x[l]) = specials[l];
                    continue;
                }
                let s = 10f32.powf(rng.random_range(-30.0f32..30.0));
                y[l] = rng.random_range(-1.0f32..1.0) * s;
                x[l] = rng.random_range(-1.0f32..1.0) * s;
            }
            // SAFETY: the CPU has AVX-512F (checked above).
            let r = unsafe { atan2_lanes(&y, &x) };
            for l in 0..16 {
                let exact = f64::from(y[l]).atan2(f64::from(x[l]));
                let e = (f64::from(r[l]) - exact).abs();
                assert!(
                    e < 4e-7,
                    "atan2({}, {}) = {} against {exact}",
                    y[l],
                    x[l],
                    r[l]
                );
                worst = worst.max(e);
            }
        }
        eprintln!("f32 atan2: worst error {worst:e} rad");
    }
}
