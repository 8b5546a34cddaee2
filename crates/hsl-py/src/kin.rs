//! `hsl._hsl.Kinematics`: one `#[pyclass]` over `hsl_kin::RobotModel`, vectorised over numpy arrays.
//!
//! Layouts (all C-contiguous float64; `python/hsl/kin.py` reshapes and converts user input):
//! poses `(N, 16)` row-major 4x4 `[r00 r01 r02 x r10 .. z 0 0 0 1]`, points `(N, 3)` [m], joint angles
//! `(N, n)` [rad] in the chain's joint order (chest outwards), references `(1, n)` or `(N, n)`.
//! Every returned array is new (a copy owned by Python). The GIL is released during each batch.

use std::sync::Arc;

use hsl_kin::{ChainId, IkStatus, KinError, NUM_JOINTS, RobotModel, Side};
use nalgebra::{IsometryMatrix3, Matrix3, Point3, Rotation3, Translation3};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors;

/// Status code of a row that failed with an error the batch codes do not name (never expected).
const STATUS_OTHER: u8 = 255;

/// The kinematic model of the robot: five D-H chains, forward and closed-form inverse kinematics.
#[pyclass(module = "hsl", name = "Kinematics", frozen)]
pub struct PyKinematics {
    model: Arc<RobotModel>,
}

fn chain_id(name: &str) -> PyResult<ChainId> {
    ChainId::ALL
        .into_iter()
        .find(|c| c.name() == name)
        .ok_or_else(|| {
            errors::arg_err(format!(
                "unknown chain {name:?}: expected r_leg, l_leg, r_arm, l_arm or head"
            ))
        })
}

fn side(name: &str) -> PyResult<Side> {
    match name {
        "r" | "right" => Ok(Side::Right),
        "l" | "left" => Ok(Side::Left),
        _ => Err(errors::arg_err(format!(
            "unknown side {name:?}: expected 'right' ('r') or 'left' ('l')"
        ))),
    }
}

/// A contiguous `(N, cols)` input as a flat slice, or a `ValueError` naming the argument.
fn flat<'a>(a: &'a PyReadonlyArray2<'_, f64>, cols: usize, what: &str) -> PyResult<&'a [f64]> {
    if a.shape()[1] != cols {
        return Err(errors::arg_err(format!(
            "{what}: expected shape (N, {cols}), got {:?}",
            a.shape()
        )));
    }
    a.as_slice()
        .map_err(|_| errors::arg_err(format!("{what}: array must be C-contiguous")))
}

/// The reference configurations: one row for all targets, or one per target.
fn refs<'a, const K: usize>(
    a: &'a PyReadonlyArray2<'_, f64>,
    n: usize,
    what: &str,
) -> PyResult<&'a [f64]> {
    let s = flat(a, K, what)?;
    let rows = s.len() / K;
    if rows != 1 && rows != n {
        return Err(errors::arg_err(format!(
            "{what}: expected 1 or {n} rows, got {rows}"
        )));
    }
    Ok(s)
}

/// `q_ref` row `i` (row 0 when one row serves all).
fn ref_row<const K: usize>(s: &[f64], i: usize) -> [f64; K] {
    let r = if s.len() == K { 0 } else { i };
    s[K * r..K * r + K].try_into().expect("K values")
}

/// Element types whose all-zero bytes are a valid value (`0.0`, `0`, `false`), for [`zeroed`].
///
/// # Safety
/// Implement only for types whose all-zero bit pattern is a valid value.
unsafe trait Zeroable: Copy {}
// SAFETY: all-zero bytes are 0.0, 0 and false.
unsafe impl Zeroable for f64 {}
unsafe impl Zeroable for u8 {}
unsafe impl Zeroable for bool {}

/// The machine's physical memory [bytes], where the OS says.
fn physical_memory() -> Option<u128> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: sysconf reads a system constant.
        let (pages, size) = unsafe {
            (
                libc::sysconf(libc::_SC_PHYS_PAGES),
                libc::sysconf(libc::_SC_PAGESIZE),
            )
        };
        if pages > 0 && size > 0 {
            return Some(pages as u128 * size as u128);
        }
    }
    None
}

/// A zeroed result buffer of `rows` × `per_row` values, or a `MemoryError` naming `what` and its size when it
/// cannot be had: larger than the machine's physical memory (it could only end in the OOM killer) or refused by
/// the allocator. `vec![0; n]` aborts the interpreter on a failed allocation (a 10^7-row `forward_all` asks
/// for 34 GB); this raises before anything is computed. Like `vec!`, it asks for zeroed pages (calloc), so a
/// large buffer costs nothing until it is written.
fn zeroed<T: Zeroable>(rows: usize, per_row: usize, what: &str) -> PyResult<Vec<T>> {
    let too_big = |bytes: String| {
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "{what}: {rows} rows need {bytes} for the result, more than this machine can give; split the batch"
        ))
    };
    let len = rows
        .checked_mul(per_row)
        .ok_or_else(|| too_big("more than the address space".into()))?;
    let layout = std::alloc::Layout::array::<T>(len)
        .map_err(|_| too_big("more than the address space".into()))?;
    let gib = |b: usize| format!("{:.1} GiB", b as f64 / f64::from(1u32 << 30));
    if physical_memory().is_some_and(|m| layout.size() as u128 > m) {
        return Err(too_big(gib(layout.size())));
    }
    if layout.size() == 0 {
        return Ok(Vec::new());
    }
    // SAFETY: `layout` has a non-zero size; the pointer is checked for null; all-zero bytes are valid `T`s
    // (`Zeroable`), so the `len` elements are initialised; the Vec gets the allocation with its exact layout.
    unsafe {
        let p = std::alloc::alloc_zeroed(layout).cast::<T>();
        if p.is_null() {
            return Err(too_big(gib(layout.size())));
        }
        Ok(Vec::from_raw_parts(p, len, len))
    }
}

/// A zeroed buffer of `rows` × `per_row` f64 for a result ([`zeroed`]). Above 4 MiB it asks Linux for
/// transparent huge pages (`madvise`): writing a fresh buffer then costs one page fault per 2 MiB instead of one
/// per 4 KiB, which for a million IK rows was a third of the call. The advice is only advice: where the kernel
/// declines, nothing changes.
fn result_buffer(rows: usize, per_row: usize, what: &str) -> PyResult<Vec<f64>> {
    let v = zeroed::<f64>(rows, per_row, what)?;
    let n = v.len();
    #[cfg(target_os = "linux")]
    if n * 8 >= 4 << 20 {
        const HUGE: usize = 2 << 20;
        let start = v.as_ptr() as usize;
        let (a, e) = (start.next_multiple_of(HUGE), (start + n * 8) / HUGE * HUGE);
        if e > a {
            // SAFETY: advises on whole pages inside the live allocation `v`; the call reads or writes no memory.
            unsafe { libc::madvise(a as *mut libc::c_void, e - a, libc::MADV_HUGEPAGE) };
        }
    }
    Ok(v)
}

fn array<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
}

fn u8_array(py: Python<'_>, v: Vec<u8>) -> Bound<'_, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

fn bool_array<'py>(py: Python<'py>, v: Vec<bool>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
}

/// The batch status code of an error from a scalar solve.
fn status_code(e: &KinError) -> u8 {
    match e {
        KinError::OutsideLimits { .. } => IkStatus::OutsideLimits as u8,
        KinError::Unreachable { .. } => IkStatus::Unreachable as u8,
        KinError::Singular { .. } => IkStatus::Singular as u8,
        KinError::NonFinite { .. } => IkStatus::NonFinite as u8,
        KinError::NotRigid { .. } => IkStatus::NotRigid as u8,
        _ => STATUS_OTHER,
    }
}

fn iso_of_rowmajor(m: &[f64; 16]) -> IsometryMatrix3<f64> {
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    IsometryMatrix3::from_parts(
        Translation3::new(m[3], m[7], m[11]),
        Rotation3::from_matrix_unchecked(r),
    )
}

/// Index of the first row whose status is not `Ok`.
fn first_bad(status: &[u8]) -> Option<usize> {
    status.iter().position(|&s| s != IkStatus::Ok as u8)
}

/// The nearest-branch batch of a chain aimed at points (arm, head), for `N` joints: targets (M, 3) [m] and
/// q_ref (1, N) or (M, N) [rad] through `batch` (the flat batch entry, run without the GIL) into (q (M, N),
/// status (M,)); with `raise_errors`, the first failed row is solved again by `nearest` for its typed error.
fn point_ik<'py, const N: usize>(
    py: Python<'py>,
    targets: &PyReadonlyArray2<'py, f64>,
    q_ref: &PyReadonlyArray2<'py, f64>,
    raise_errors: bool,
    batch: impl Fn(&[f64], &[f64], &mut [f64], &mut [u8]) -> Result<(), KinError> + Sync,
    nearest: impl Fn(&Point3<f64>, &[f64; N]) -> Result<[f64; N], KinError>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let t = flat(targets, 3, "targets")?;
    let n = t.len() / 3;
    let qr = refs::<N>(q_ref, n, "q_ref")?;
    let mut out = zeroed::<f64>(n, N, "point_ik")?;
    let mut status = zeroed::<u8>(n, 1, "point_ik")?;
    py.detach(|| batch(t, qr, &mut out, &mut status))
        .map_err(|e| errors::kin_err(py, &e, None))?;
    if raise_errors && let Some(i) = first_bad(&status) {
        let p = Point3::new(t[3 * i], t[3 * i + 1], t[3 * i + 2]);
        if let Err(e) = nearest(&p, &ref_row::<N>(qr, i)) {
            return Err(errors::kin_err(py, &e, Some(&format!("row {i}"))));
        }
    }
    Ok((array(py, out, &[n, N])?, u8_array(py, status)))
}

impl PyKinematics {
    /// The typed error of leg target `t` (a row that failed in a batch), with the scalar API.
    fn leg_row_error(&self, s: Side, t: &[f64; 16], q_ref: &[f64; 6]) -> Option<KinError> {
        let leg = self.model.leg(s);
        match leg.solve_rowmajor(t) {
            Err(e) => Some(e),
            Ok(_) => leg.solve_nearest(&iso_of_rowmajor(t), q_ref).err(),
        }
    }
}

#[pymethods]
impl PyKinematics {
    /// The built-in MRL-HSL robot (kinematics embedded in the module).
    #[new]
    fn new(py: Python<'_>) -> PyResult<Self> {
        let model = RobotModel::builtin().map_err(|e| errors::kin_err(py, &e, None))?;
        Ok(PyKinematics {
            model: Arc::new(model),
        })
    }

    /// A robot from its kinematics TOML (D-H chains) and link-frames TOML files.
    #[staticmethod]
    fn from_files(
        py: Python<'_>,
        kinematics: std::path::PathBuf,
        link_frames: std::path::PathBuf,
    ) -> PyResult<Self> {
        let model = RobotModel::from_files(&kinematics, &link_frames)
            .map_err(|e| errors::kin_err(py, &e, None))?;
        Ok(PyKinematics {
            model: Arc::new(model),
        })
    }

    /// The 20 joint names in Darwin-OP ID order (index = ID - 1).
    #[getter]
    fn joint_names(&self) -> Vec<&'static str> {
        hsl_kin::JOINT_NAMES.to_vec()
    }

    /// Names of the frames of `forward_all`, in order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names().to_vec()
    }

    /// Lower and upper limit of each joint in ID order, shape (20, 2) [rad].
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<f64> = self
            .model
            .joint_limits()
            .iter()
            .flat_map(|&(lo, hi)| [lo, hi])
            .collect();
        array(py, v, &[NUM_JOINTS, 2])
    }

    /// Joint names of a chain, chest outwards.
    fn chain_joint_names(&self, chain: &str) -> PyResult<Vec<String>> {
        Ok(self
            .model
            .chain(chain_id(chain)?)
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect())
    }

    /// Darwin-OP IDs of a chain's joints, chest outwards.
    fn chain_joint_ids(&self, chain: &str) -> PyResult<Vec<usize>> {
        Ok(self
            .model
            .chain_joint_indices(chain_id(chain)?)
            .iter()
            .map(|i| i + 1)
            .collect())
    }

    /// `chest_from_tip` of a chain for joint angles `q` (N, n) [rad] -> (N, 4, 4) [m]. Raises `NonFiniteError`
    /// naming the first row with a NaN or infinite angle.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        chain: &str,
        q: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.model.chain(chain_id(chain)?);
        let dof = c.dof();
        let q = flat(&q, dof, "q")?;
        let n = q.len() / dof;
        let mut out = zeroed::<f64>(n, 16, "fk")?;
        let r = py.detach(|| -> Result<(), (usize, KinError)> {
            for (i, (qi, o)) in q
                .chunks_exact(dof)
                .zip(out.chunks_exact_mut(16))
                .enumerate()
            {
                let t = c.chest_from_tip(qi).map_err(|e| (i, e))?;
                o.copy_from_slice(&hsl_kin::to_rowmajor(&t));
            }
            Ok(())
        });
        if let Err((i, e)) = r {
            return Err(errors::kin_err(py, &e, Some(&format!("row {i}"))));
        }
        array(py, out, &[n, 4, 4])
    }

    /// Whole-robot FK: `chest_from_frame` of every frame in `frame_names` for q (N, 20) [rad] in ID order
    /// -> (N, F, 4, 4) [m].
    fn forward_all<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = flat(&q, NUM_JOINTS, "q")?;
        let n = q.len() / NUM_JOINTS;
        let f = self.model.frame_count();
        let mut out = zeroed::<f64>(n, 16 * f, "forward_all")?;
        let model = &self.model;
        let r = py.detach(|| -> Result<(), (usize, KinError)> {
            for (i, (qi, o)) in q
                .chunks_exact(NUM_JOINTS)
                .zip(out.chunks_exact_mut(16 * f))
                .enumerate()
            {
                let qi: &[f64; NUM_JOINTS] = qi.try_into().expect("20 angles");
                model.forward_all_rowmajor(qi, o).map_err(|e| (i, e))?;
            }
            Ok(())
        });
        if let Err((i, e)) = r {
            return Err(errors::kin_err(py, &e, Some(&format!("row {i}"))));
        }
        array(py, out, &[n, f, 4, 4])
    }

    /// Leg IK, nearest within-limits branch: targets (N, 16) row-major `chest_from_sole` [m], q_ref (1, 6) or
    /// (N, 6) [rad] -> (q (N, 6) [rad], status (N,) uint8). With `raise_errors`, raises the typed error of the
    /// first failed row instead. `threads` splits the batch over OS threads (one below 4096 rows). `q_out` (N, 6)
    /// float64 and `status_out` (N,) uint8, C-contiguous, receive the results in place (and are returned)
    /// instead of new arrays. `precision` "f64" (default) or "f32": the arithmetic of the batch kernel (see
    /// `LegIk::solve_batch_flat_f32` for the f32 kernel's measured accuracy).
    #[pyo3(signature = (side, targets, q_ref, raise_errors=false, threads=None, q_out=None, status_out=None, precision="f64"))]
    #[allow(clippy::too_many_arguments)]
    fn leg_ik<'py>(
        &self,
        py: Python<'py>,
        side: &str,
        targets: PyReadonlyArray2<'py, f64>,
        q_ref: PyReadonlyArray2<'py, f64>,
        raise_errors: bool,
        threads: Option<usize>,
        q_out: Option<Bound<'py, PyArray2<f64>>>,
        status_out: Option<Bound<'py, PyArray1<u8>>>,
        precision: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let f32 = match precision {
            "f64" => false,
            "f32" => true,
            other => {
                return Err(errors::arg_err(format!(
                    "precision: expected \"f64\" or \"f32\", got {other:?}"
                )));
            }
        };
        let s = self::side(side)?;
        let t = flat(&targets, 16, "targets")?;
        let n = t.len() / 16;
        let qr = refs::<6>(&q_ref, n, "q_ref")?;
        let leg = self.model.leg(s);
        let threads =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()));
        // below a few thousand rows, a thread costs more than it saves
        let threads = if n >= 4096 { threads } else { 1 };
        // solves into the buffers; returns the first failed row when the call raises on errors
        let solve = |out: &mut [f64], status: &mut [u8]| -> PyResult<Option<usize>> {
            py.detach(|| -> Result<(), KinError> {
                match (qr.len() == 6, f32) {
                    (true, false) => {
                        let r: &[f64; 6] = qr.try_into().expect("6 angles");
                        leg.solve_batch_flat_par(t, r, out, status, threads)
                    }
                    (true, true) => {
                        let r: &[f64; 6] = qr.try_into().expect("6 angles");
                        leg.solve_batch_flat_f32_par(t, r, out, status, threads)
                    }
                    (false, false) => leg.solve_batch_flat_refs_par(t, qr, out, status, threads),
                    (false, true) => leg.solve_batch_flat_refs_f32_par(t, qr, out, status, threads),
                }
            })
            .map_err(|e| errors::kin_err(py, &e, None))?;
            Ok(if raise_errors {
                first_bad(status)
            } else {
                None
            })
        };
        let bad;
        let (q, st): (Bound<'py, PyAny>, Bound<'py, PyAny>) = match (q_out, status_out) {
            (None, None) => {
                let mut out = result_buffer(n, 6, "leg_ik")?;
                let mut status = zeroed::<u8>(n, 1, "leg_ik")?;
                bad = solve(&mut out, &mut status)?;
                (array(py, out, &[n, 6])?, u8_array(py, status))
            }
            (Some(qa), Some(sa)) => {
                if qa.shape() != [n, 6] || sa.shape() != [n] {
                    return Err(errors::arg_err(format!(
                        "out: expected q ({n}, 6) and status ({n},), got {:?} and {:?}",
                        qa.shape(),
                        sa.shape()
                    )));
                }
                {
                    let mut qw = qa
                        .try_readwrite()
                        .map_err(|e| errors::arg_err(format!("out: q is not writable: {e}")))?;
                    let mut sw = sa.try_readwrite().map_err(|e| {
                        errors::arg_err(format!("out: status is not writable: {e}"))
                    })?;
                    let qs = qw
                        .as_slice_mut()
                        .map_err(|_| errors::arg_err("out: q must be C-contiguous"))?;
                    let ss = sw
                        .as_slice_mut()
                        .map_err(|_| errors::arg_err("out: status must be C-contiguous"))?;
                    bad = solve(qs, ss)?;
                }
                (qa.into_any(), sa.into_any())
            }
            _ => {
                return Err(errors::arg_err(
                    "out: give both q_out and status_out, or neither",
                ));
            }
        };
        if let Some(i) = bad {
            let ti: &[f64; 16] = t[16 * i..16 * i + 16].try_into().expect("16 values");
            if let Some(e) = self.leg_row_error(s, ti, &ref_row::<6>(qr, i)) {
                return Err(errors::kin_err(py, &e, Some(&format!("row {i}"))));
            }
        }
        Ok((q, st))
    }

    /// Leg IK, every branch: targets (N, 16) -> (q (N, 8, 6) [rad], within_limits (N, 8) bool, count (N,)
    /// uint8 branches found, status (N,) uint8). Rows beyond `count` are zeros.
    fn leg_ik_all<'py>(
        &self,
        py: Python<'py>,
        side: &str,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let leg = self.model.leg(self::side(side)?);
        let t = flat(&targets, 16, "targets")?;
        self.all_branches::<6, 8, 16>(py, t, |ti| leg.solve_rowmajor(ti.try_into().expect("16")))
    }

    /// Arm IK, nearest within-limits branch: hand positions (N, 3) in the chest frame [m], q_ref (1, 3) or
    /// (N, 3) [rad] -> (q (N, 3) [rad], status (N,) uint8).
    #[pyo3(signature = (side, targets, q_ref, raise_errors=false))]
    fn arm_ik<'py>(
        &self,
        py: Python<'py>,
        side: &str,
        targets: PyReadonlyArray2<'py, f64>,
        q_ref: PyReadonlyArray2<'py, f64>,
        raise_errors: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let arm = self.model.arm(self::side(side)?);
        point_ik::<3>(
            py,
            &targets,
            &q_ref,
            raise_errors,
            |t, qr, out, status| arm.solve_batch_flat_refs(t, qr, out, status),
            |p, qr| arm.solve_nearest(p, qr),
        )
    }

    /// Arm IK, every branch: hand positions (N, 3) [m] -> (q (N, 4, 3), within_limits (N, 4), count (N,),
    /// status (N,)).
    fn arm_ik_all<'py>(
        &self,
        py: Python<'py>,
        side: &str,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let arm = self.model.arm(self::side(side)?);
        let t = flat(&targets, 3, "targets")?;
        self.all_branches::<3, 4, 3>(py, t, |ti| arm.solve(&Point3::new(ti[0], ti[1], ti[2])))
    }

    /// Head look-at IK, nearest within-limits branch: target points (N, 3) in the chest frame [m], q_ref (1, 2)
    /// or (N, 2) [rad] -> (q (N, 2) [rad] (pan, tilt), status (N,) uint8).
    #[pyo3(signature = (targets, q_ref, raise_errors=false))]
    fn head_look_at<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray2<'py, f64>,
        q_ref: PyReadonlyArray2<'py, f64>,
        raise_errors: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let head = self.model.head();
        point_ik::<2>(
            py,
            &targets,
            &q_ref,
            raise_errors,
            |t, qr, out, status| head.look_at_batch_flat_refs(t, qr, out, status),
            |p, qr| head.look_at_nearest(p, qr),
        )
    }

    /// Head look-at IK, every branch: target points (N, 3) [m] -> (q (N, 2, 2), within_limits (N, 2),
    /// count (N,), status (N,)).
    fn head_look_at_all<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let head = self.model.head();
        let t = flat(&targets, 3, "targets")?;
        self.all_branches::<2, 2, 3>(py, t, |ti| head.look_at(&Point3::new(ti[0], ti[1], ti[2])))
    }

    fn __repr__(&self) -> String {
        format!("Kinematics(chains={:?})", ChainId::ALL.map(|c| c.name()))
    }
}

impl PyKinematics {
    /// Runs `solve` on each target row of width `W` and packs every branch (GIL released).
    fn all_branches<'py, const N: usize, const B: usize, const W: usize>(
        &self,
        py: Python<'py>,
        t: &[f64],
        solve: impl Fn(&[f64]) -> Result<hsl_kin::IkSolutions<N, B>, KinError> + Sync,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = t.len() / W;
        let mut q = zeroed::<f64>(n, B * N, "all branches")?;
        let mut within = zeroed::<bool>(n, B, "all branches")?;
        let mut count = zeroed::<u8>(n, 1, "all branches")?;
        let mut status = zeroed::<u8>(n, 1, "all branches")?;
        py.detach(|| {
            for (i, ti) in t.chunks_exact(W).enumerate() {
                match solve(ti) {
                    Ok(sols) => {
                        count[i] = sols.len() as u8;
                        let mut any = false;
                        for (k, b) in sols.branches().iter().enumerate() {
                            q[(i * B + k) * N..(i * B + k + 1) * N].copy_from_slice(&b.q);
                            within[i * B + k] = b.within_limits;
                            any |= b.within_limits;
                        }
                        status[i] = if any {
                            IkStatus::Ok as u8
                        } else {
                            IkStatus::OutsideLimits as u8
                        };
                    }
                    Err(e) => status[i] = status_code(&e),
                }
            }
        });
        pyo3::types::PyTuple::new(
            py,
            [
                array(py, q, &[n, B, N])?,
                bool_array(py, within, &[n, B])?,
                u8_array(py, count),
                u8_array(py, status),
            ],
        )
    }
}
