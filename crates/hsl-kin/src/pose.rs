//! Small rigid-transform helpers shared by the forward and inverse kinematics.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

/// Tolerance of the rigid-transform check on IK targets: max |R^T R - I| and the bottom-row error [1].
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// An isometry from a translation [m] and a row-major rotation matrix.
pub(crate) fn iso_from_parts(xyz: [f64; 3], rot: [[f64; 3]; 3]) -> IsometryMatrix3<f64> {
    let m = Matrix3::new(
        rot[0][0], rot[0][1], rot[0][2], rot[1][0], rot[1][1], rot[1][2], rot[2][0], rot[2][1],
        rot[2][2],
    );
    IsometryMatrix3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        Rotation3::from_matrix_unchecked(m),
    )
}

/// Whether an isometry is exactly the identity (then composing with it can be skipped).
pub(crate) fn is_identity(t: &IsometryMatrix3<f64>) -> bool {
    t.translation.vector == Vector3::zeros() && *t.rotation.matrix() == Matrix3::identity()
}

/// A pose as a row-major 3x3 rotation and a translation [m], the layout the IK solvers work in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RawPose {
    pub r: [[f64; 3]; 3],
    pub p: [f64; 3],
}

/// Why a raw target was rejected before solving.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum InputError {
    NonFinite,
    NotRigid { deviation: f64, det: f64 },
}

impl RawPose {
    /// From a row-major homogeneous 4x4 matrix; checks finiteness, orthonormality, det and the bottom row.
    #[inline(always)]
    pub fn from_rowmajor(m: &[f64; 16]) -> Result<RawPose, InputError> {
        // x * 0 is 0 for finite x and NaN for NaN or +-inf: one vectorisable pass instead of 16 branches
        let mut z = 0.0;
        for v in m {
            z += v * 0.0;
        }
        if z.is_nan() {
            return Err(InputError::NonFinite);
        }
        let bottom = m[12]
            .abs()
            .max(m[13].abs())
            .max(m[14].abs())
            .max((m[15] - 1.0).abs());
        let pose = RawPose {
            r: [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]],
            p: [m[3], m[7], m[11]],
        };
        pose.check_rotation(bottom)?;
        Ok(pose)
    }

    /// From a nalgebra isometry (rotation matrix form); checks finiteness and orthonormality.
    #[inline(always)]
    pub fn from_iso(t: &IsometryMatrix3<f64>) -> Result<RawPose, InputError> {
        let pose = raw_of(t);
        if pose.is_rigid_fast() {
            return Ok(pose);
        }
        pose.checked()
    }

    /// [`RawPose::from_rowmajor`] with the common-path check in AVX2 registers (the same verdict; see
    /// [`rigid_avx2::rowmajor_is_rigid`]). Only for functions compiled with AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn from_rowmajor_avx2(m: &[f64; 16]) -> Result<RawPose, InputError> {
        // SAFETY: the caller's contract.
        if unsafe { rigid_avx2::rowmajor_is_rigid(m) } {
            return Ok(RawPose {
                r: [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]],
                p: [m[3], m[7], m[11]],
            });
        }
        RawPose::from_rowmajor_cold(m)
    }

    #[cold]
    #[inline(never)]
    pub fn from_rowmajor_cold(m: &[f64; 16]) -> Result<RawPose, InputError> {
        RawPose::from_rowmajor(m)
    }

    /// [`RawPose::from_iso`] with the common-path check in AVX2 registers (the same verdict; see
    /// [`rigid_avx2::iso_is_rigid`]). Only for functions compiled with AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn from_iso_avx2(t: &IsometryMatrix3<f64>) -> Result<RawPose, InputError> {
        // SAFETY: the caller's contract.
        if unsafe { rigid_avx2::iso_is_rigid(t) } {
            return Ok(raw_of(t));
        }
        raw_of(t).checked()
    }

    /// [`RawPose::from_iso`]'s checks in order, with their verdict (for a pose that `is_rigid_fast` rejects).
    #[cold]
    #[inline(never)]
    pub fn checked(self) -> Result<RawPose, InputError> {
        if !(self.r.iter().flatten().all(|x| x.is_finite()) && self.p.iter().all(|x| x.is_finite()))
        {
            return Err(InputError::NonFinite);
        }
        self.check_rotation(0.0)?;
        Ok(self)
    }

    /// Whether the pose passes [`RawPose::from_iso`]'s checks, decided without branches on the common path: a
    /// finite translation, and the rotation terms of `check_rotation` without a NaN (their sum is NaN exactly
    /// when one is), their largest (by plain comparisons: the `f64::max` chain's value when there is no NaN)
    /// within the tolerance and det > 0. That also implies a finite rotation: an infinite entry makes its
    /// column's squared norm infinite, a NaN one its terms NaN. `false` when any check fails (or a term is
    /// NaN, which `check_rotation` would skip).
    #[inline(always)]
    fn is_rigid_fast(&self) -> bool {
        let (r, p) = (&self.r, &self.p);
        let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
        let (a, b, c) = (col(0), col(1), col(2));
        let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let t = [
            (dot(a, a) - 1.0).abs(),
            (dot(b, b) - 1.0).abs(),
            (dot(c, c) - 1.0).abs(),
            dot(a, b).abs(),
            dot(a, c).abs(),
            dot(b, c).abs(),
        ];
        let cross = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let det = dot(cross, c);
        let larger = |x: f64, y: f64| if x > y { x } else { y };
        let dev = larger(
            larger(larger(t[0], t[1]), larger(t[2], t[3])),
            larger(t[4], t[5]),
        );
        let terms = ((t[0] + t[1]) + (t[2] + t[3])) + (t[4] + t[5]);
        !terms.is_nan() & (dev <= ROTATION_TOLERANCE) & (det > 0.0) & finite3(p)
    }

    #[inline(always)]
    fn check_rotation(&self, extra: f64) -> Result<(), InputError> {
        let r = &self.r;
        let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
        let (a, b, c) = (col(0), col(1), col(2));
        let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let dev = (dot(a, a) - 1.0)
            .abs()
            .max((dot(b, b) - 1.0).abs())
            .max((dot(c, c) - 1.0).abs())
            .max(dot(a, b).abs())
            .max(dot(a, c).abs())
            .max(dot(b, c).abs())
            .max(extra);
        let cross = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let det = dot(cross, c);
        // NaN from overflowed entries is rejected too.
        if dev.is_nan() || dev > ROTATION_TOLERANCE || det.is_nan() || det <= 0.0 {
            return Err(InputError::NotRigid {
                deviation: dev,
                det,
            });
        }
        Ok(())
    }
}

/// [`RawPose::is_rigid_fast`] in AVX2 registers, one rotation row per register: the same column dot products,
/// each summed in the same order as the scalar check, so the same deviation and the same verdict. Only the
/// determinant is formed another way (rows: `r0 . (r1 x r2)`): it only needs the right sign, and within the
/// orthonormality tolerance it is 1 +- 4e-6 either way.
#[cfg(target_arch = "x86_64")]
pub(crate) mod rigid_avx2 {
    use super::ROTATION_TOLERANCE;
    use nalgebra::IsometryMatrix3;
    use std::arch::x86_64::*;

    // SAFETY (every `unsafe` block below): the intrinsics need AVX2, which the callers of these `unsafe fn`
    // guarantee (their contract); the loads read 4 + 4 + 1 of the rotation's 9 contiguous entries, or the
    // 4 rows of a 4x4 matrix.

    /// Whether `t` passes the checks of [`super::RawPose::from_iso`].
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn iso_is_rigid(t: &IsometryMatrix3<f64>) -> bool {
        unsafe {
            let [r0, r1, r2] = iso_rows(t);
            rotation_ok(r0, r1, r2) & translation_finite(t)
        }
    }

    /// Whether the translation of `t` is finite.
    #[inline(always)]
    pub fn translation_finite(t: &IsometryMatrix3<f64>) -> bool {
        let v = &t.translation.vector;
        super::finite3(&[v.x, v.y, v.z])
    }

    /// The rotation rows of `t`, one per register (lane 3 unused).
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn iso_rows(t: &IsometryMatrix3<f64>) -> [__m256d; 3] {
        let m = t.rotation.matrix().as_slice();
        unsafe {
            // column-major: lo = a0 a1 a2 b0, hi = b1 b2 c0 c1 (a, b, c the columns); the rows, lane 3 unused
            let lo = _mm256_loadu_pd(m.as_ptr());
            let hi = _mm256_loadu_pd(m[4..].as_ptr());
            let c2 = _mm256_broadcast_sd(&m[8]);
            let r0 = _mm256_blend_pd::<0b0100>(_mm256_permute4x64_pd::<0b00_00_11_00>(lo), hi);
            let r1 = _mm256_blend_pd::<0b0001>(
                _mm256_permute4x64_pd::<0b00_11_00_00>(hi),
                _mm256_permute4x64_pd::<0b00_00_00_01>(lo),
            );
            let r2 = _mm256_blend_pd::<0b0100>(
                _mm256_blend_pd::<0b0001>(hi, _mm256_permute4x64_pd::<0b00_00_00_10>(lo)),
                c2,
            );
            [r0, r1, r2]
        }
    }

    /// Whether `m` passes the checks of [`super::RawPose::from_rowmajor`]: every entry finite, the rotation as in
    /// [`iso_is_rigid`] and the bottom row within the tolerance of (0, 0, 0, 1).
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn rowmajor_is_rigid(m: &[f64; 16]) -> bool {
        unsafe { rowmajor_rows_ok(rowmajor_rows(m)) }
    }

    /// The 4 rows of `m`, one per register.
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn rowmajor_rows(m: &[f64; 16]) -> [__m256d; 4] {
        unsafe { std::array::from_fn(|k| _mm256_loadu_pd(m[4 * k..].as_ptr())) }
    }

    /// [`rowmajor_is_rigid`] on the rows of [`rowmajor_rows`].
    #[inline(always)]
    ///
    /// # Safety
    /// The CPU must support AVX2.
    pub unsafe fn rowmajor_rows_ok([r0, r1, r2, b]: [__m256d; 4]) -> bool {
        unsafe {
            // x * 0 is 0 for finite x, NaN otherwise
            let z = _mm256_setzero_pd();
            let zero = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(r0, z), _mm256_mul_pd(r1, z)),
                _mm256_add_pd(_mm256_mul_pd(r2, z), _mm256_mul_pd(b, z)),
            );
            let finite = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(zero, z)) == 0b1111;
            let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
            let bottom = _mm256_and_pd(_mm256_sub_pd(b, _mm256_setr_pd(0.0, 0.0, 0.0, 1.0)), abs);
            let bottom_ok = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(
                bottom,
                _mm256_set1_pd(ROTATION_TOLERANCE),
            )) == 0b1111;
            finite & bottom_ok & rotation_ok(r0, r1, r2)
        }
    }

    /// The rotation checks on its rows `r0..r2` (lanes 0..3).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[inline(always)]
    pub unsafe fn rotation_ok(r0: __m256d, r1: __m256d, r2: __m256d) -> bool {
        unsafe {
            // lane j: column j . column j; column j . column j+1 (mod 3); both as (row 0 + row 1) + row 2
            let sq = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(r0, r0), _mm256_mul_pd(r1, r1)),
                _mm256_mul_pd(r2, r2),
            );
            // lanes (1, 2, 0) and (2, 0, 1) of a row
            let yzx = |r| _mm256_permute4x64_pd::<0b11_00_10_01>(r);
            let zxy = |r| _mm256_permute4x64_pd::<0b11_01_00_10>(r);
            let (s0, s1, s2) = (yzx(r0), yzx(r1), yzx(r2));
            let cross = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(r0, s0), _mm256_mul_pd(r1, s1)),
                _mm256_mul_pd(r2, s2),
            );
            let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
            let tol = _mm256_set1_pd(ROTATION_TOLERANCE);
            // (ordered comparisons: false for NaN)
            let ok_sq = _mm256_cmp_pd::<_CMP_LE_OQ>(
                _mm256_and_pd(_mm256_sub_pd(sq, _mm256_set1_pd(1.0)), abs),
                tol,
            );
            let ok_cross = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_and_pd(cross, abs), tol);
            let ok = _mm256_movemask_pd(_mm256_and_pd(ok_sq, ok_cross)) & 0b111 == 0b111;
            // det = r0 . (r1 x r2)
            let rc = _mm256_sub_pd(_mm256_mul_pd(s1, zxy(r2)), _mm256_mul_pd(zxy(r1), s2));
            let d = _mm256_mul_pd(r0, rc);
            let d01 = _mm_add_sd(
                _mm256_castpd256_pd128(d),
                _mm_unpackhi_pd(_mm256_castpd256_pd128(d), _mm256_castpd256_pd128(d)),
            );
            let det = _mm_cvtsd_f64(_mm_add_sd(d01, _mm256_extractf128_pd::<1>(d)));
            ok & (det > 0.0)
        }
    }
}

/// Whether the 3 entries are finite, in one branch-free pass: x * 0 is 0 for finite x, NaN for an infinite or
/// NaN one.
#[inline(always)]
fn finite3(p: &[f64; 3]) -> bool {
    (p[0] * 0.0 + p[1] * 0.0) + p[2] * 0.0 == 0.0
}

/// The raw form of an isometry (no checks).
pub(crate) fn raw_of(t: &IsometryMatrix3<f64>) -> RawPose {
    let m = t.rotation.matrix();
    let v = t.translation.vector;
    RawPose {
        r: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
        p: [v.x, v.y, v.z],
    }
}

/// The row-major homogeneous 4x4 form of an isometry, the layout of the batched API and the Python binding.
pub fn to_rowmajor(t: &IsometryMatrix3<f64>) -> [f64; 16] {
    let m = t.rotation.matrix();
    let v = t.translation.vector;
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        v.x,
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        v.y,
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
        v.z,
        0.0,
        0.0,
        0.0,
        1.0,
    ]
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit, Vector3};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[target_feature(enable = "avx2,fma")]
    fn iso_avx2(t: &IsometryMatrix3<f64>) -> Result<RawPose, InputError> {
        // SAFETY: compiled with AVX2, called only where it was detected.
        unsafe { RawPose::from_iso_avx2(t) }
    }

    #[target_feature(enable = "avx2,fma")]
    fn rowmajor_avx2(m: &[f64; 16]) -> Result<RawPose, InputError> {
        // SAFETY: compiled with AVX2, called only where it was detected.
        unsafe { RawPose::from_rowmajor_avx2(m) }
    }

    /// Poses on both sides of every check: rotations with a column or row scaled or sheared to just inside and
    /// just outside the tolerance, reflections, a non-finite or huge entry in each place, a bottom row off by
    /// about the tolerance.
    fn poses() -> Vec<[f64; 16]> {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let mut out = Vec::new();
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e-300,
            0.0,
            -0.0,
        ];
        for _ in 0..4000 {
            let axis = Unit::new_normalize(Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ));
            let r = Rotation3::from_axis_angle(&axis, rng.random_range(-4.0..4.0));
            let mut m = nalgebra::Matrix4::identity();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(r.matrix());
            for i in 0..3 {
                m[(i, 3)] = rng.random_range(-0.5..0.5);
            }
            let mut a: [f64; 16] = std::array::from_fn(|k| m[(k / 4, k % 4)]);
            match rng.random_range(0..6) {
                0 => {}
                1 => {
                    // scale column j: |a.a - 1| = 2e + e^2 around the tolerance
                    let (j, e) = (
                        rng.random_range(0..3),
                        5e-7 * rng.random_range(0.999..1.001),
                    );
                    for i in 0..3 {
                        a[4 * i + j] *= 1.0 + e;
                    }
                }
                2 => {
                    // shear: column k gains e times column j (their dot product ~ e)
                    let (j, k) = (rng.random_range(0..3), rng.random_range(0..3));
                    let e = 1e-6 * rng.random_range(0.999..1.001);
                    for i in 0..3 {
                        a[4 * i + k] += e * a[4 * i + j];
                    }
                }
                3 => {
                    let j = rng.random_range(0..3);
                    for i in 0..3 {
                        a[4 * i + j] = -a[4 * i + j];
                    }
                }
                4 => a[rng.random_range(0..16)] = specials[rng.random_range(0..specials.len())],
                _ => a[12 + rng.random_range(0..4)] += 1e-6 * rng.random_range(0.5..1.5),
            }
            out.push(a);
        }
        out
    }

    #[test]
    fn register_checks_give_the_scalar_verdicts() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            eprintln!("no AVX2/FMA: nothing to compare");
            return;
        }
        let (mut rejected, mut accepted) = (0, 0);
        for m in poses() {
            let want = RawPose::from_rowmajor(&m);
            // SAFETY: AVX2 and FMA were detected above.
            assert_eq!(
                format!("{:?}", unsafe { rowmajor_avx2(&m) }),
                format!("{want:?}"),
                "{m:?}"
            );
            if want.is_ok() {
                accepted += 1
            } else {
                rejected += 1
            }
            // the isometry form ignores the bottom row
            let iso = iso_from_parts(
                [m[3], m[7], m[11]],
                [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]],
            );
            let want = RawPose::from_iso(&iso);
            // SAFETY: as above.
            let got = unsafe { iso_avx2(&iso) };
            // (NaN entries make the poses unequal to themselves: compare their debug forms)
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{m:?}");
        }
        // both verdicts occur often enough to mean something
        assert!(
            accepted > 1000 && rejected > 1000,
            "{accepted} accepted, {rejected} rejected"
        );
    }
}
