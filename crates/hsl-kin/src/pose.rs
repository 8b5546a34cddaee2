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

    /// [`RawPose::from_iso`]'s checks in order, with their verdict (for a pose that `is_rigid_fast` rejects).
    #[cold]
    #[inline(never)]
    fn checked(self) -> Result<RawPose, InputError> {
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
        // x * 0 is 0 for finite x, NaN for an infinite or NaN one
        let p_finite = (p[0] * 0.0 + p[1] * 0.0) + p[2] * 0.0 == 0.0;
        !terms.is_nan() & (dev <= ROTATION_TOLERANCE) & (det > 0.0) & p_finite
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
