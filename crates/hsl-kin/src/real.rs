//! One numeric interface over a scalar `f64` and a block of `W` independent `f64` lanes, so that a closed form is
//! written once and compiled both ways: per target (scalar, as the per-solve API uses it) and across `W` targets at
//! once (the batched kernels, where every operation is one SIMD instruction on `W` rows).
//!
//! Every lane operation is the scalar operation on each lane (IEEE-754, no fused multiply-add), so a lane of a
//! block gives bit for bit what the scalar build gives for the same inputs.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A real number, or a block of them processed in lock step.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison: `bool`, or one per lane.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Whether this is a reduced-precision (f32) lane type, whose kernel uses wider tolerances.
    const REDUCED: bool = false;
    fn splat(v: f64) -> Self;
    /// A mask with every lane `b`.
    fn mask_splat(b: bool) -> Self::Mask;
    fn sqrt(self) -> Self;
    /// `self * a + b` with one rounding (the FMA instruction where the build has it, else the exact libm
    /// routine: the same result either way).
    fn mul_add(self, a: Self, b: Self) -> Self;
    fn abs(self) -> Self;
    fn copysign(self, sign: Self) -> Self;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    /// Whether a value is NaN.
    fn is_nan(self) -> Self::Mask;
    /// `if m { a } else { b }`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// `if self > o { self } else { o }` (the larger value, `o` on NaN).
    #[inline(always)]
    fn max_sel(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    /// `if self < o { self } else { o }` (the smaller value, `o` on NaN).
    #[inline(always)]
    fn min_sel(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
    /// `atan2(y[i], x[i])` of the leg closed form's eight argument pairs [rad]. By default the one-division
    /// f64 form ([`crate::fast_math::atan2_1div`]) per element; a type may evaluate them another way as long as
    /// every element gets the same bits.
    #[inline(always)]
    fn atan2_8(y: &[Self; 8], x: &[Self; 8]) -> [Self; 8] {
        crate::fast_math::atan2_1div_array(y, x)
    }
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
}

/// `[f(0), f(1), ..]`: `std::array::from_fn` as a plain loop that always inlines (the standard one goes
/// through closures the optimiser may leave as calls, which in a `target_feature` kernel stops vectorisation).
#[inline(always)]
pub(crate) fn build<T: Copy, const N: usize>(f: impl Fn(usize) -> T) -> [T; N] {
    let mut a = [f(0); N];
    for i in 1..N {
        a[i] = f(i);
    }
    a
}

/// `W` lanes of `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Lanes<const W: usize>(pub [f64; W]);

/// `W` lane flags, each all ones (set) or all zeros, the form SIMD compares produce.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LaneMask<const W: usize>(pub [i64; W]);

impl<const W: usize> LaneMask<W> {
    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        let mut a = 0;
        for l in 0..W {
            a |= self.0[l];
        }
        a != 0
    }
    /// Whether lane `l` is set.
    #[cfg(test)]
    pub fn get(self, l: usize) -> bool {
        self.0[l] != 0
    }
}

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = [0.0; W];
                for l in 0..W {
                    r[l] = self.0[l] $op o.0[l];
                }
                Lanes(r)
            }
        }
    };
}
lane_binop!(Add, add, +);
lane_binop!(Sub, sub, -);
lane_binop!(Mul, mul, *);
lane_binop!(Div, div, /);

impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

macro_rules! mask_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for LaneMask<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = [0; W];
                for l in 0..W {
                    r[l] = self.0[l] $op o.0[l];
                }
                LaneMask(r)
            }
        }
    };
}
mask_binop!(BitAnd, bitand, &);
mask_binop!(BitOr, bitor, |);

impl<const W: usize> Not for LaneMask<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let mut r = [0; W];
        for l in 0..W {
            r[l] = !self.0[l];
        }
        LaneMask(r)
    }
}

impl<const W: usize> Lanes<W> {
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = [0.0; W];
        for l in 0..W {
            r[l] = f(self.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask<W> {
        let mut r = [0; W];
        for l in 0..W {
            r[l] = -(f(self.0[l], o.0[l]) as i64);
        }
        LaneMask(r)
    }
}

impl<const W: usize> Real for Lanes<W> {
    type Mask = LaneMask<W>;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; W])
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> LaneMask<W> {
        LaneMask([-(b as i64); W])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut r = [0.0; W];
        for l in 0..W {
            r[l] = self.0[l].mul_add(a.0[l], b.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        let mut r = [0.0; W];
        for l in 0..W {
            r[l] = self.0[l].copysign(sign.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<W> {
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask<W> {
        self.cmp(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<W> {
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<W> {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn is_nan(self) -> LaneMask<W> {
        self.cmp(self, |a, b| a != b)
    }
    #[inline(always)]
    fn select(m: LaneMask<W>, a: Self, b: Self) -> Self {
        let mut r = [0.0; W];
        for l in 0..W {
            r[l] = if m.0[l] < 0 { a.0[l] } else { b.0[l] };
        }
        Lanes(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_match_scalar_ops() {
        let a = Lanes([1.5, -2.0, 0.0, f64::NAN]);
        let b = Lanes([0.5, 3.0, -0.0, 1.0]);
        let s = |x: Lanes<4>, k: usize| x.0[k];
        // NaNs compare by class (their sign bit is not specified)
        let bits = |v: f64| if v.is_nan() { 1 } else { v.to_bits() };
        for k in 0..4 {
            let (x, y) = (a.0[k], b.0[k]);
            assert_eq!(bits(s(a + b, k)), bits(x + y));
            assert_eq!(bits(s(a / b, k)), bits(x / y));
            assert_eq!(bits(s(a.max_sel(b), k)), bits(x.max_sel(y)));
            assert_eq!(bits(s(a.copysign(b), k)), bits(x.copysign(y)));
            assert_eq!(a.is_nan().get(k), x.is_nan());
            assert_eq!((a.gt(b) | a.is_nan()).get(k), x > y || x.is_nan());
        }
        assert!(a.is_nan().any() && !b.is_nan().any());
    }
}

/// A block of lanes the batch kernels load rows into and store rows from (the SIMD transposes).
pub(crate) trait Block: Lanewise {
    /// Lanes per block (at most 16).
    const LANES: usize;
    /// `LANES` consecutive row-major rows of 16 values as 16 columns (column i lane l = `rows[16 l + i]`).
    fn load_rows16(rows: &[f64]) -> [Self; 16];
    /// `LANES` consecutive rows of 6 values as 6 columns.
    fn load_rows6(rows: &[f64]) -> [Self; 6];
    /// 6 columns as `LANES` consecutive rows of 6 values.
    fn store_rows6(cols: &[Self; 6], out: &mut [f64]);
}

/// Lanes whose masks can be tested as a whole and whose values can be read out as status bytes (every block
/// type, and the f32 lanes the reduced-precision kernel computes in).
pub(crate) trait Lanewise: Real {
    /// Lane values (small non-negative integers) as bytes; the first (at most 16) lanes are valid.
    fn codes(self) -> [u8; 16];
    /// Whether any lane of a mask is set.
    fn any(m: Self::Mask) -> bool;
}

/// The lanes a batch kernel computes in, for rows loaded and stored as the block `V`: `V` itself (the f64
/// kernels), or the f32 lanes of the reduced-precision kernel, converted on the way in and out.
pub(crate) trait Compute<V: Block>: Lanewise {
    fn from_io(v: V) -> Self;
    fn to_io(self) -> V;
    fn mask_from_io(m: V::Mask) -> Self::Mask;
}

impl<V: Block> Compute<V> for V {
    #[inline(always)]
    fn from_io(v: V) -> V {
        v
    }
    #[inline(always)]
    fn to_io(self) -> V {
        self
    }
    #[inline(always)]
    fn mask_from_io(m: V::Mask) -> V::Mask {
        m
    }
}

impl Block for Lanes<4> {
    const LANES: usize = 4;
    #[inline(always)]
    fn load_rows16(rows: &[f64]) -> [Self; 16] {
        let rows: &[f64; 64] = rows.try_into().expect("4 rows of 16");
        let mut m = [Lanes([0.0; 4]); 16];
        for i in 0..16 {
            m[i] = Lanes([rows[i], rows[16 + i], rows[32 + i], rows[48 + i]]);
        }
        m
    }
    #[inline(always)]
    fn load_rows6(rows: &[f64]) -> [Self; 6] {
        let rows: &[f64; 24] = rows.try_into().expect("4 rows of 6");
        let mut m = [Lanes([0.0; 4]); 6];
        for j in 0..6 {
            m[j] = Lanes([rows[j], rows[6 + j], rows[12 + j], rows[18 + j]]);
        }
        m
    }
    #[inline(always)]
    fn store_rows6(cols: &[Self; 6], out: &mut [f64]) {
        let out: &mut [f64; 24] = out.try_into().expect("4 rows of 6");
        for l in 0..4 {
            for j in 0..6 {
                out[6 * l + j] = cols[j].0[l];
            }
        }
    }
}

impl Lanewise for Lanes<4> {
    #[inline(always)]
    fn codes(self) -> [u8; 16] {
        let mut c = [0u8; 16];
        for l in 0..4 {
            c[l] = self.0[l] as u8;
        }
        c
    }
    #[inline(always)]
    fn any(m: LaneMask<4>) -> bool {
        m.any()
    }
}

/// 4 f64 lanes in one AVX register, every operation one AVX2/FMA instruction.
///
/// Only the AVX2+FMA builds of the kernels (functions compiled with `#[target_feature(enable = "avx2,fma")]`,
/// entered only after run-time detection) may use this type: its methods are inlined into those functions and
/// execute AVX instructions.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use super::{Block, Lanewise, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// 4 lanes of f64.
    #[derive(Clone, Copy)]
    pub(crate) struct F4(pub __m256d);
    /// 4 lane flags (all ones or all zeros per lane).
    #[derive(Clone, Copy)]
    pub(crate) struct M4(pub __m256d);

    // SAFETY (every `unsafe` block below): the intrinsics need AVX, AVX2 or FMA, which the CPU has whenever an
    // F4 exists (see the type's documentation); they touch no memory except through the given references.
    macro_rules! op {
        ($tr:ident, $f:ident, $ty:ident, $intr:ident) => {
            impl $tr for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $f(self, o: $ty) -> $ty {
                    unsafe { $ty($intr(self.0, o.0)) }
                }
            }
        };
    }
    op!(Add, add, F4, _mm256_add_pd);
    op!(Sub, sub, F4, _mm256_sub_pd);
    op!(Mul, mul, F4, _mm256_mul_pd);
    op!(Div, div, F4, _mm256_div_pd);
    op!(BitAnd, bitand, M4, _mm256_and_pd);
    op!(BitOr, bitor, M4, _mm256_or_pd);

    impl Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            unsafe { F4(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
        }
    }
    impl Not for M4 {
        type Output = M4;
        #[inline(always)]
        fn not(self) -> M4 {
            unsafe {
                M4(_mm256_xor_pd(
                    self.0,
                    _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
                ))
            }
        }
    }

    impl Real for F4 {
        type Mask = M4;
        #[inline(always)]
        fn splat(v: f64) -> F4 {
            unsafe { F4(_mm256_set1_pd(v)) }
        }
        #[inline(always)]
        fn mask_splat(b: bool) -> M4 {
            unsafe { M4(_mm256_castsi256_pd(_mm256_set1_epi64x(-(b as i64)))) }
        }
        #[inline(always)]
        fn sqrt(self) -> F4 {
            unsafe { F4(_mm256_sqrt_pd(self.0)) }
        }
        #[inline(always)]
        fn mul_add(self, a: F4, b: F4) -> F4 {
            unsafe { F4(_mm256_fmadd_pd(self.0, a.0, b.0)) }
        }
        #[inline(always)]
        fn abs(self) -> F4 {
            unsafe { F4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
        }
        #[inline(always)]
        fn copysign(self, sign: F4) -> F4 {
            unsafe {
                let s = _mm256_set1_pd(-0.0);
                F4(_mm256_or_pd(
                    _mm256_andnot_pd(s, self.0),
                    _mm256_and_pd(s, sign.0),
                ))
            }
        }
        #[inline(always)]
        fn gt(self, o: F4) -> M4 {
            unsafe { M4(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn ge(self, o: F4) -> M4 {
            unsafe { M4(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn lt(self, o: F4) -> M4 {
            unsafe { M4(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn le(self, o: F4) -> M4 {
            unsafe { M4(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn is_nan(self) -> M4 {
            unsafe { M4(_mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0)) }
        }
        #[inline(always)]
        fn select(m: M4, a: F4, b: F4) -> F4 {
            unsafe { F4(_mm256_blendv_pd(b.0, a.0, m.0)) }
        }
        /// `vmaxpd`: `self > o ? self : o` per lane, the default's value (and `o` on NaN or equal zeros).
        #[inline(always)]
        fn max_sel(self, o: F4) -> F4 {
            unsafe { F4(_mm256_max_pd(self.0, o.0)) }
        }
        /// `vminpd`: `self < o ? self : o` per lane, the default's value.
        #[inline(always)]
        fn min_sel(self, o: F4) -> F4 {
            unsafe { F4(_mm256_min_pd(self.0, o.0)) }
        }
    }

    /// The 4x4 transpose of rows `a, b, c, d`.
    #[inline(always)]
    pub(crate) fn transpose(a: __m256d, b: __m256d, c: __m256d, d: __m256d) -> [F4; 4] {
        unsafe {
            let t0 = _mm256_unpacklo_pd(a, b); // a0 b0 a2 b2
            let t1 = _mm256_unpackhi_pd(a, b); // a1 b1 a3 b3
            let t2 = _mm256_unpacklo_pd(c, d); // c0 d0 c2 d2
            let t3 = _mm256_unpackhi_pd(c, d); // c1 d1 c3 d3
            [
                F4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                F4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                F4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                F4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
            ]
        }
    }

    impl F4 {
        /// The 4 lanes.
        #[inline(always)]
        pub(crate) fn to_array(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            // SAFETY: stores 4 values into `a`.
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
    }

    /// 4 rows of 16 values (at `p`, `p + 16`, ..) as 16 columns.
    ///
    /// # Safety
    /// `p` must point to 64 readable values.
    #[inline(always)]
    pub(crate) unsafe fn load4x16(p: *const f64) -> [__m256d; 16] {
        let mut m = [unsafe { _mm256_setzero_pd() }; 16];
        for g in 0..4 {
            // SAFETY: offsets 16 l + 4 g + 0..4 are within the 64 values.
            let t = unsafe {
                transpose(
                    _mm256_loadu_pd(p.add(4 * g)),
                    _mm256_loadu_pd(p.add(16 + 4 * g)),
                    _mm256_loadu_pd(p.add(32 + 4 * g)),
                    _mm256_loadu_pd(p.add(48 + 4 * g)),
                )
            };
            for k in 0..4 {
                m[4 * g + k] = t[k].0;
            }
        }
        m
    }

    impl Block for F4 {
        const LANES: usize = 4;
        #[inline(always)]
        fn load_rows16(rows: &[f64]) -> [F4; 16] {
            let rows: &[f64; 64] = rows.try_into().expect("4 rows of 16");
            let p = rows.as_ptr();
            let mut m = [F4::splat(0.0); 16];
            for g in 0..4 {
                // SAFETY: offsets 16 l + 4 g + 0..4 are within the 64 values.
                let [c0, c1, c2, c3] = unsafe {
                    transpose(
                        _mm256_loadu_pd(p.add(4 * g)),
                        _mm256_loadu_pd(p.add(16 + 4 * g)),
                        _mm256_loadu_pd(p.add(32 + 4 * g)),
                        _mm256_loadu_pd(p.add(48 + 4 * g)),
                    )
                };
                m[4 * g] = c0;
                m[4 * g + 1] = c1;
                m[4 * g + 2] = c2;
                m[4 * g + 3] = c3;
            }
            m
        }
        #[inline(always)]
        fn load_rows6(rows: &[f64]) -> [F4; 6] {
            let rows: &[f64; 24] = rows.try_into().expect("4 rows of 6");
            let mut m = [F4::splat(0.0); 6];
            for j in 0..6 {
                // SAFETY: plain construction from values.
                m[j] = unsafe {
                    F4(_mm256_setr_pd(
                        rows[j],
                        rows[6 + j],
                        rows[12 + j],
                        rows[18 + j],
                    ))
                };
            }
            m
        }
        #[inline(always)]
        fn store_rows6(cols: &[F4; 6], out: &mut [f64]) {
            let out: &mut [f64; 24] = out.try_into().expect("4 rows of 6");
            // columns 0..4 as a 4x4 transpose; columns 4, 5 lane by lane
            let [r0, r1, r2, r3] = transpose(cols[0].0, cols[1].0, cols[2].0, cols[3].0);
            let (c4, c5) = (cols[4].to_array(), cols[5].to_array());
            let p = out.as_mut_ptr();
            for (l, r) in [r0, r1, r2, r3].into_iter().enumerate() {
                // SAFETY: offsets 6 l + 0..6 are within the 24 values.
                unsafe {
                    _mm256_storeu_pd(p.add(6 * l), r.0);
                    p.add(6 * l + 4).write(c4[l]);
                    p.add(6 * l + 5).write(c5[l]);
                }
            }
        }
    }

    impl Lanewise for F4 {
        #[inline(always)]
        fn codes(self) -> [u8; 16] {
            let a = self.to_array();
            let mut c = [0u8; 16];
            for l in 0..4 {
                c[l] = a[l] as u8;
            }
            c
        }
        #[inline(always)]
        fn any(m: M4) -> bool {
            unsafe { _mm256_movemask_pd(m.0) != 0 }
        }
    }
}

/// 8 f64 lanes in one AVX-512 register, every operation one AVX-512F instruction, comparisons into mask
/// registers.
///
/// Only the AVX-512 build of the batch kernel (compiled with `#[target_feature(enable = "avx512f,avx2,fma")]`,
/// entered only after run-time detection) may use this type.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512 {
    use super::avx2::{load4x16, transpose};
    use super::{Block, Lanewise, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// 8 lanes of f64.
    #[derive(Clone, Copy)]
    pub(crate) struct F8(pub __m512d);
    /// 8 lane flags, one bit each.
    #[derive(Clone, Copy)]
    pub(crate) struct M8(pub __mmask8);

    // SAFETY (every `unsafe` block below): the intrinsics need AVX-512F (and AVX for the 256-bit halves), which
    // the CPU has whenever an F8 exists (see the type's documentation); they touch no memory except through the
    // given references.
    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F8 {
                type Output = F8;
                #[inline(always)]
                fn $f(self, o: F8) -> F8 {
                    unsafe { F8($intr(self.0, o.0)) }
                }
            }
        };
    }
    op!(Add, add, _mm512_add_pd);
    op!(Sub, sub, _mm512_sub_pd);
    op!(Mul, mul, _mm512_mul_pd);
    op!(Div, div, _mm512_div_pd);

    impl BitAnd for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitand(self, o: M8) -> M8 {
            M8(self.0 & o.0)
        }
    }
    impl BitOr for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitor(self, o: M8) -> M8 {
            M8(self.0 | o.0)
        }
    }
    impl Not for M8 {
        type Output = M8;
        #[inline(always)]
        fn not(self) -> M8 {
            M8(!self.0)
        }
    }

    #[inline(always)]
    fn bits(x: __m512d) -> __m512i {
        unsafe { _mm512_castpd_si512(x) }
    }
    #[inline(always)]
    fn float(x: __m512i) -> __m512d {
        unsafe { _mm512_castsi512_pd(x) }
    }
    const SIGN: i64 = i64::MIN;

    impl Neg for F8 {
        type Output = F8;
        #[inline(always)]
        fn neg(self) -> F8 {
            unsafe {
                F8(float(_mm512_xor_si512(
                    bits(self.0),
                    _mm512_set1_epi64(SIGN),
                )))
            }
        }
    }

    impl Real for F8 {
        type Mask = M8;
        #[inline(always)]
        fn splat(v: f64) -> F8 {
            unsafe { F8(_mm512_set1_pd(v)) }
        }
        #[inline(always)]
        fn mask_splat(b: bool) -> M8 {
            M8(if b { 0xff } else { 0 })
        }
        #[inline(always)]
        fn sqrt(self) -> F8 {
            unsafe { F8(_mm512_sqrt_pd(self.0)) }
        }
        #[inline(always)]
        fn mul_add(self, a: F8, b: F8) -> F8 {
            unsafe { F8(_mm512_fmadd_pd(self.0, a.0, b.0)) }
        }
        #[inline(always)]
        fn abs(self) -> F8 {
            unsafe {
                F8(float(_mm512_andnot_si512(
                    _mm512_set1_epi64(SIGN),
                    bits(self.0),
                )))
            }
        }
        #[inline(always)]
        fn copysign(self, sign: F8) -> F8 {
            unsafe {
                let s = _mm512_set1_epi64(SIGN);
                F8(float(_mm512_or_si512(
                    _mm512_andnot_si512(s, bits(self.0)),
                    _mm512_and_si512(s, bits(sign.0)),
                )))
            }
        }
        #[inline(always)]
        fn gt(self, o: F8) -> M8 {
            unsafe { M8(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn ge(self, o: F8) -> M8 {
            unsafe { M8(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn lt(self, o: F8) -> M8 {
            unsafe { M8(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn le(self, o: F8) -> M8 {
            unsafe { M8(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn is_nan(self) -> M8 {
            unsafe { M8(_mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0)) }
        }
        #[inline(always)]
        fn select(m: M8, a: F8, b: F8) -> F8 {
            // lanes of the second operand where the mask bit is set
            unsafe { F8(_mm512_mask_blend_pd(m.0, b.0, a.0)) }
        }
        /// `vmaxpd`: `self > o ? self : o` per lane, the default's value (and `o` on NaN or equal zeros).
        #[inline(always)]
        fn max_sel(self, o: F8) -> F8 {
            unsafe { F8(_mm512_max_pd(self.0, o.0)) }
        }
        /// `vminpd`: `self < o ? self : o` per lane, the default's value.
        #[inline(always)]
        fn min_sel(self, o: F8) -> F8 {
            unsafe { F8(_mm512_min_pd(self.0, o.0)) }
        }
    }

    impl F8 {
        #[inline(always)]
        fn to_array(self) -> [f64; 8] {
            let mut a = [0.0; 8];
            // SAFETY: stores 8 values into `a`.
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
    }

    impl Block for F8 {
        const LANES: usize = 8;
        #[inline(always)]
        fn load_rows16(rows: &[f64]) -> [F8; 16] {
            let rows: &[f64; 128] = rows.try_into().expect("8 rows of 16");
            // SAFETY: rows 0..4 and 4..8 are 64 values each.
            let (lo, hi) = unsafe { (load4x16(rows.as_ptr()), load4x16(rows.as_ptr().add(64))) };
            let mut m = [F8::splat(0.0); 16];
            for i in 0..16 {
                m[i] = unsafe {
                    F8(_mm512_insertf64x4::<1>(
                        _mm512_castpd256_pd512(lo[i]),
                        hi[i],
                    ))
                };
            }
            m
        }
        #[inline(always)]
        fn load_rows6(rows: &[f64]) -> [F8; 6] {
            let r: &[f64; 48] = rows.try_into().expect("8 rows of 6");
            let mut m = [F8::splat(0.0); 6];
            for j in 0..6 {
                m[j] = unsafe {
                    F8(_mm512_setr_pd(
                        r[j],
                        r[6 + j],
                        r[12 + j],
                        r[18 + j],
                        r[24 + j],
                        r[30 + j],
                        r[36 + j],
                        r[42 + j],
                    ))
                };
            }
            m
        }
        #[inline(always)]
        fn store_rows6(cols: &[F8; 6], out: &mut [f64]) {
            let out: &mut [f64; 48] = out.try_into().expect("8 rows of 6");
            let p = out.as_mut_ptr();
            // columns 0..4 as two 4x4 transposes (rows 0..4 and 4..8); columns 4, 5 lane by lane
            let half = |c: __m512d, h: bool| unsafe {
                if h {
                    _mm512_extractf64x4_pd::<1>(c)
                } else {
                    _mm512_castpd512_pd256(c)
                }
            };
            let (c4, c5) = (cols[4].to_array(), cols[5].to_array());
            for h in [false, true] {
                let rows = transpose(
                    half(cols[0].0, h),
                    half(cols[1].0, h),
                    half(cols[2].0, h),
                    half(cols[3].0, h),
                );
                for (k, r) in rows.into_iter().enumerate() {
                    let l = k + if h { 4 } else { 0 };
                    // SAFETY: offsets 6 l + 0..6 are within the 48 values.
                    unsafe {
                        _mm256_storeu_pd(p.add(6 * l), r.0);
                        p.add(6 * l + 4).write(c4[l]);
                        p.add(6 * l + 5).write(c5[l]);
                    }
                }
            }
        }
    }

    impl Lanewise for F8 {
        #[inline(always)]
        fn codes(self) -> [u8; 16] {
            let a = self.to_array();
            let mut c = [0u8; 16];
            for l in 0..8 {
                c[l] = a[l] as u8;
            }
            c
        }
        #[inline(always)]
        fn any(m: M8) -> bool {
            m.0 != 0
        }
    }

    /// Two independent 8-lane blocks processed in lock step (16 rows per block): twice the instruction-level
    /// parallelism for the long dependency chains of the closed form.
    #[derive(Clone, Copy)]
    pub(crate) struct F8x2(pub F8, pub F8);
    /// The masks of an [`F8x2`].
    #[derive(Clone, Copy)]
    pub(crate) struct M8x2(pub M8, pub M8);

    macro_rules! op2 {
        ($tr:ident, $f:ident, $ty:ident) => {
            impl $tr for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $f(self, o: $ty) -> $ty {
                    $ty(self.0.$f(o.0), self.1.$f(o.1))
                }
            }
        };
    }
    op2!(Add, add, F8x2);
    op2!(Sub, sub, F8x2);
    op2!(Mul, mul, F8x2);
    op2!(Div, div, F8x2);
    op2!(BitAnd, bitand, M8x2);
    op2!(BitOr, bitor, M8x2);
    impl Neg for F8x2 {
        type Output = F8x2;
        #[inline(always)]
        fn neg(self) -> F8x2 {
            F8x2(-self.0, -self.1)
        }
    }
    impl Not for M8x2 {
        type Output = M8x2;
        #[inline(always)]
        fn not(self) -> M8x2 {
            M8x2(!self.0, !self.1)
        }
    }

    impl Real for F8x2 {
        type Mask = M8x2;
        #[inline(always)]
        fn splat(v: f64) -> F8x2 {
            F8x2(F8::splat(v), F8::splat(v))
        }
        #[inline(always)]
        fn mask_splat(b: bool) -> M8x2 {
            M8x2(F8::mask_splat(b), F8::mask_splat(b))
        }
        #[inline(always)]
        fn sqrt(self) -> F8x2 {
            F8x2(self.0.sqrt(), self.1.sqrt())
        }
        #[inline(always)]
        fn mul_add(self, a: F8x2, b: F8x2) -> F8x2 {
            F8x2(self.0.mul_add(a.0, b.0), self.1.mul_add(a.1, b.1))
        }
        #[inline(always)]
        fn abs(self) -> F8x2 {
            F8x2(self.0.abs(), self.1.abs())
        }
        #[inline(always)]
        fn copysign(self, s: F8x2) -> F8x2 {
            F8x2(self.0.copysign(s.0), self.1.copysign(s.1))
        }
        #[inline(always)]
        fn gt(self, o: F8x2) -> M8x2 {
            M8x2(self.0.gt(o.0), self.1.gt(o.1))
        }
        #[inline(always)]
        fn ge(self, o: F8x2) -> M8x2 {
            M8x2(self.0.ge(o.0), self.1.ge(o.1))
        }
        #[inline(always)]
        fn lt(self, o: F8x2) -> M8x2 {
            M8x2(self.0.lt(o.0), self.1.lt(o.1))
        }
        #[inline(always)]
        fn le(self, o: F8x2) -> M8x2 {
            M8x2(self.0.le(o.0), self.1.le(o.1))
        }
        #[inline(always)]
        fn is_nan(self) -> M8x2 {
            M8x2(self.0.is_nan(), self.1.is_nan())
        }
        #[inline(always)]
        fn select(m: M8x2, a: F8x2, b: F8x2) -> F8x2 {
            F8x2(F8::select(m.0, a.0, b.0), F8::select(m.1, a.1, b.1))
        }
        #[inline(always)]
        fn max_sel(self, o: F8x2) -> F8x2 {
            F8x2(self.0.max_sel(o.0), self.1.max_sel(o.1))
        }
        #[inline(always)]
        fn min_sel(self, o: F8x2) -> F8x2 {
            F8x2(self.0.min_sel(o.0), self.1.min_sel(o.1))
        }
    }

    impl Block for F8x2 {
        const LANES: usize = 16;
        #[inline(always)]
        fn load_rows16(rows: &[f64]) -> [F8x2; 16] {
            let (a, b) = rows.split_at(128);
            let (a, b) = (F8::load_rows16(a), F8::load_rows16(b));
            let mut m = [F8x2::splat(0.0); 16];
            for i in 0..16 {
                m[i] = F8x2(a[i], b[i]);
            }
            m
        }
        #[inline(always)]
        fn load_rows6(rows: &[f64]) -> [F8x2; 6] {
            let (a, b) = rows.split_at(48);
            let (a, b) = (F8::load_rows6(a), F8::load_rows6(b));
            let mut m = [F8x2::splat(0.0); 6];
            for j in 0..6 {
                m[j] = F8x2(a[j], b[j]);
            }
            m
        }
        #[inline(always)]
        fn store_rows6(cols: &[F8x2; 6], out: &mut [f64]) {
            let (a, b) = out.split_at_mut(48);
            let mut ca = [F8::splat(0.0); 6];
            let mut cb = ca;
            for j in 0..6 {
                (ca[j], cb[j]) = (cols[j].0, cols[j].1);
            }
            F8::store_rows6(&ca, a);
            F8::store_rows6(&cb, b);
        }
    }

    impl Lanewise for F8x2 {
        #[inline(always)]
        fn codes(self) -> [u8; 16] {
            let (a, b) = (self.0.codes(), self.1.codes());
            let mut c = [0u8; 16];
            c[..8].copy_from_slice(&a[..8]);
            c[8..].copy_from_slice(&b[..8]);
            c
        }
        #[inline(always)]
        fn any(m: M8x2) -> bool {
            F8::any(m.0) || F8::any(m.1)
        }
    }
}
