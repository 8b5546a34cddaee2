//! A rigid pose as four 4-lane columns (rotation columns padded with 0, translation padded with 1), the working
//! form of the D-H recursion. Generic over the lane type: plain arrays for the portable build, AVX registers for
//! the AVX2+FMA build, so that one column update is one vector instruction there.

use nalgebra::IsometryMatrix3;

use crate::dh_chain::{JointStep, Twist};

/// The few 4-lane operations the frame recursion needs.
pub(crate) trait Lane4: Copy {
    fn load(a: &[f64; 4]) -> Self;
    fn store(self) -> [f64; 4];
    /// Stores lanes 0..3 (lane 3 is not touched).
    fn store3(self, out: &mut [f64; 3]);
    fn splat(x: f64) -> Self;
    /// `splat(*x)` (one broadcast load on AVX).
    fn splat_ref(x: &f64) -> Self;
    fn neg(self) -> Self;
    /// `self * b + c` (fused where the hardware has it).
    fn mul_add(self, b: Self, c: Self) -> Self;
    fn mul(self, b: Self) -> Self;
    /// Rows of the 4x4 matrix whose columns are `cols`.
    fn transpose(cols: [Self; 4]) -> [[f64; 4]; 4];
}

impl Lane4 for [f64; 4] {
    #[inline(always)]
    fn load(a: &[f64; 4]) -> Self {
        *a
    }
    #[inline(always)]
    fn store(self) -> [f64; 4] {
        self
    }
    #[inline(always)]
    fn store3(self, out: &mut [f64; 3]) {
        out.copy_from_slice(&self[..3]);
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        [x; 4]
    }
    #[inline(always)]
    fn splat_ref(x: &f64) -> Self {
        [*x; 4]
    }
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        std::array::from_fn(|i| self[i] * b[i] + c[i])
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        std::array::from_fn(|i| self[i] * b[i])
    }
    #[inline(always)]
    fn transpose(cols: [Self; 4]) -> [[f64; 4]; 4] {
        std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r]))
    }
}

/// AVX lanes. Only ever constructed inside functions compiled with `#[target_feature(enable = "avx2,fma")]`
/// that run after the CPU was checked for AVX2 and FMA; every method is `inline(always)` into them.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx(std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
impl Lane4 for Avx {
    #[inline(always)]
    fn load(a: &[f64; 4]) -> Self {
        // SAFETY (all methods): AVX/FMA are available (see the type docs); loads and stores are unaligned.
        unsafe { Avx(std::arch::x86_64::_mm256_loadu_pd(a.as_ptr())) }
    }
    #[inline(always)]
    fn store(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        unsafe { std::arch::x86_64::_mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }
    #[inline(always)]
    fn store3(self, out: &mut [f64; 3]) {
        use std::arch::x86_64::*;
        // one masked store; the masked-off lane 3 is neither read nor written (so it may lie past `out`)
        unsafe {
            let mask = _mm256_setr_epi64x(-1, -1, -1, 0);
            _mm256_maskstore_pd(out.as_mut_ptr(), mask, self.0)
        }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        unsafe { Avx(std::arch::x86_64::_mm256_set1_pd(x)) }
    }
    #[inline(always)]
    fn splat_ref(x: &f64) -> Self {
        unsafe { Avx(std::arch::x86_64::_mm256_broadcast_sd(x)) }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        unsafe {
            Avx(std::arch::x86_64::_mm256_xor_pd(
                self.0,
                std::arch::x86_64::_mm256_set1_pd(-0.0),
            ))
        }
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        unsafe { Avx(std::arch::x86_64::_mm256_fmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        unsafe { Avx(std::arch::x86_64::_mm256_mul_pd(self.0, b.0)) }
    }
    #[inline(always)]
    fn transpose(cols: [Self; 4]) -> [[f64; 4]; 4] {
        use std::arch::x86_64::*;
        unsafe {
            let [a, b, c, d] = cols.map(|v| v.0);
            // (a0 b0 a2 b2), (a1 b1 a3 b3), (c0 d0 c2 d2), (c1 d1 c3 d3)
            let ab_lo = _mm256_unpacklo_pd(a, b);
            let ab_hi = _mm256_unpackhi_pd(a, b);
            let cd_lo = _mm256_unpacklo_pd(c, d);
            let cd_hi = _mm256_unpackhi_pd(c, d);
            let r0 = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x20);
            let r1 = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x20);
            let r2 = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x31);
            let r3 = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x31);
            [Avx(r0), Avx(r1), Avx(r2), Avx(r3)].map(|v| v.store())
        }
    }
}

/// A pose: rotation columns `c0..c2` (lane 3 = 0) and translation `p` (lane 3 = 1) [m].
#[derive(Clone, Copy)]
pub(crate) struct Frame<V> {
    pub c0: V,
    pub c1: V,
    pub c2: V,
    pub p: V,
}

/// The portable, storable form.
pub(crate) type Frame4 = Frame<[f64; 4]>;

impl PartialEq for Frame4 {
    fn eq(&self, o: &Self) -> bool {
        (self.c0, self.c1, self.c2, self.p) == (o.c0, o.c1, o.c2, o.p)
    }
}

impl std::fmt::Debug for Frame4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Frame({:?}, {:?}, {:?}, {:?})",
            self.c0, self.c1, self.c2, self.p
        )
    }
}

impl Frame4 {
    /// From an isometry.
    pub(crate) fn from_iso(t: &IsometryMatrix3<f64>) -> Frame4 {
        let m = t.rotation.matrix();
        let col = |j: usize| [m[(0, j)], m[(1, j)], m[(2, j)], 0.0];
        let v = t.translation.vector;
        Frame {
            c0: col(0),
            c1: col(1),
            c2: col(2),
            p: [v.x, v.y, v.z, 1.0],
        }
    }
}

impl<V: Lane4> Frame<V> {
    /// Into the lane type `V`.
    #[inline(always)]
    pub(crate) fn load(f: &Frame4) -> Frame<V> {
        Frame {
            c0: V::load(&f.c0),
            c1: V::load(&f.c1),
            c2: V::load(&f.c2),
            p: V::load(&f.p),
        }
    }

    /// `self * t`.
    #[inline(always)]
    pub(crate) fn compose(&self, t: &Frame4) -> Frame<V> {
        let col = |u: &[f64; 4], base: V| {
            self.c0.mul_add(
                V::splat(u[0]),
                self.c1
                    .mul_add(V::splat(u[1]), self.c2.mul_add(V::splat(u[2]), base)),
            )
        };
        let zero = V::splat(0.0);
        Frame {
            c0: col(&t.c0, zero),
            c1: col(&t.c1, zero),
            c2: col(&t.c2, zero),
            p: col(&t.p, self.p),
        }
    }

    /// `self * RotX(alpha) * TransX(a) * RotZ(theta) * TransZ(d)` with the joint's constants `j` and (sin, cos)
    /// of theta. A twist of 0 or +-pi/2 is a signed column swap: 6 vector multiply(-add)s for a typical
    /// MRL-HSL joint.
    #[inline(always)]
    pub(crate) fn step(&mut self, j: &JointStep, (st, ct): (f64, f64)) {
        self.step_splat(j, V::splat(st), V::splat(ct));
    }

    /// [`Frame::step`] with sin and cos of theta already in every lane.
    #[inline(always)]
    pub(crate) fn step_splat(&mut self, j: &JointStep, st: V, ct: V) {
        // a and d are applied unconditionally: a multiply-add by 0 is exact and cheaper than a branch
        self.p = self.c0.mul_add(V::splat(j.a), self.p);
        let (c1, c2) = match j.twist {
            Twist::Zero => (self.c1, self.c2),
            Twist::PlusHalfPi => (self.c2, self.c1.neg()),
            Twist::MinusHalfPi => (self.c2.neg(), self.c1),
            Twist::General(sa, ca) => {
                let (sa, ca) = (V::splat(sa), V::splat(ca));
                (
                    self.c1.mul_add(ca, self.c2.mul(sa)),
                    self.c2.mul_add(ca, self.c1.mul(sa).neg()),
                )
            }
        };
        let n0 = self.c0.mul_add(ct, c1.mul(st));
        let n1 = c1.mul_add(ct, self.c0.mul(st).neg());
        self.p = c2.mul_add(V::splat(j.d), self.p);
        self.c0 = n0;
        self.c1 = n1;
        self.c2 = c2;
    }

    /// Writes the pose into an isometry in place (column-major rotation, then the translation).
    #[inline(always)]
    pub(crate) fn write_iso(&self, out: &mut IsometryMatrix3<f64>) {
        let m = out.rotation.matrix_mut_unchecked().as_mut_slice();
        let (cols, _) = m.as_chunks_mut::<3>();
        self.c0.store3(&mut cols[0]);
        self.c1.store3(&mut cols[1]);
        self.c2.store3(&mut cols[2]);
        let p: &mut [f64; 3] = out
            .translation
            .vector
            .as_mut_slice()
            .try_into()
            .expect("3 entries");
        self.p.store3(p);
    }

    /// The pose as an isometry.
    #[inline(always)]
    pub(crate) fn to_iso(self) -> IsometryMatrix3<f64> {
        let mut t = IsometryMatrix3::identity();
        self.write_iso(&mut t);
        t
    }

    /// Writes the pose as a row-major homogeneous 4x4 matrix (the padding lanes make the bottom row 0 0 0 1).
    #[inline(always)]
    pub(crate) fn write_rowmajor(&self, out: &mut [f64; 16]) {
        let rows = V::transpose([self.c0, self.c1, self.c2, self.p]);
        for (o, r) in out.chunks_exact_mut(4).zip(&rows) {
            o.copy_from_slice(r);
        }
    }
}
