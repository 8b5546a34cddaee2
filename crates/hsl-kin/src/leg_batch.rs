//! The batched leg IK kernel: `V::LANES` targets per block (4 with AVX2, 16 = two registers of 8 with AVX-512),
//! one per SIMD lane.
//!
//! Every step of the per-target solve (input check, closed form, all 8 branches, joint limits, nearest-branch
//! choice) runs on blocks of rows in lock step, through the same generic code as the per-target solver
//! ([`LegIk::front`], [`LegFront::branch`]), so each row's output is bit for bit what
//! [`crate::ik_solutions::batch_row`] writes for the per-target solve of that row (tested in `leg_ik`).

use std::f64::consts::{PI, TAU};

use crate::ik_solutions::{IkStatus, JointMap, ServoConsts, servo_angle, wrap_lanes_4};
use crate::leg_ik::{LegFront, LegIk};
use crate::pose::ROTATION_TOLERANCE;
use crate::real::{Block, Compute, Lanewise, Real, build};

/// The most rows per block of any build (the block buffers' size).
pub(crate) const W: usize = 16;

/// The arithmetic a batch is computed in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Arith {
    /// f64, every row bit for bit the per-target solve's.
    F64,
    /// f32 where the CPU has AVX-512F (else f64), see [`LegIk::solve_batch_flat_f32`].
    F32,
}

/// The branch-choice reference of a batch: one for every row, or one per row (N x 6, row-major).
#[derive(Clone, Copy)]
pub(crate) enum Refs<'a> {
    One(&'a [f64; 6]),
    PerRow(&'a [f64]),
}

impl LegIk {
    /// Solves `status.len()` rows: targets (N, 16) row-major, out (N, 6), status (N,), loaded and stored as
    /// blocks `V` and computed in lanes `C` (`V` itself, or f32 lanes). Lengths are checked by the caller.
    #[inline(always)]
    pub(crate) fn batch_blocks<V: Block, C: Compute<V>>(
        &self,
        targets: &[f64],
        refs: Refs<'_>,
        out: &mut [f64],
        status: &mut [u8],
    ) {
        let n = status.len();
        let w = V::LANES;
        let fast_maps = self.lanes_short_wrap() && !self.lanes_shift();
        // a shared reference is broadcast once for the whole batch (unused with per-row references)
        let shared = match refs {
            Refs::One(q) => (build(|j| C::splat(q[j])), q.iter().all(|v| v.abs() <= PI)),
            Refs::PerRow(_) => (build(|_| C::splat(0.0)), false),
        };
        let mut row = 0;
        let mut buf = [0.0; 16 * W];
        let mut rbuf = [0.0; 6 * W];
        while row < n {
            let k = (n - row).min(w);
            let m = V::load_rows16(block_rows(targets, 16, row, k, w, &mut buf));
            let (r_ref, short_ref) = match refs {
                Refs::One(_) => shared,
                Refs::PerRow(q) => {
                    let qs = block_rows(q, 6, row, k, w, &mut rbuf);
                    let l = V::load_rows6(qs);
                    let mut r = [C::splat(0.0); 6];
                    for j in 0..6 {
                        r[j] = C::from_io(l[j]);
                    }
                    (r, qs.iter().all(|v| v.abs() <= PI))
                }
            };
            // the common case (one-step wraps, no 2 pi shifts, references within [-pi, pi]) in its own build
            let (q, st) = if short_ref && fast_maps {
                self.block::<V, C, true>(&m, &r_ref, true)
            } else {
                self.block::<V, C, false>(&m, &r_ref, short_ref)
            };
            if k == w {
                V::store_rows6(&q, &mut out[6 * row..6 * (row + w)]);
            } else {
                let mut o = [0.0; 6 * W];
                V::store_rows6(&q, &mut o[..6 * w]);
                out[6 * row..6 * (row + k)].copy_from_slice(&o[..6 * k]);
            }
            status[row..row + k].copy_from_slice(&st[..k]);
            row += k;
        }
    }

    /// One block: the nearest-branch rows and their status codes. The input is checked in `V` (f64, so that
    /// every build accepts and rejects the same rows), the closed form runs in `C`.
    #[inline(always)]
    fn block<V: Block, C: Compute<V>, const FAST: bool>(
        &self,
        m: &[V; 16],
        q_ref: &[C; 6],
        short_ref: bool,
    ) -> ([V; 6], [u8; 16]) {
        let c = V::splat;
        // Input check, as `RawPose::from_rowmajor` does it: finiteness, then rigidity.
        let mut z = c(0.0);
        for v in m {
            z = z + *v * c(0.0);
        }
        let non_finite = z.is_nan();
        let bottom = m[12]
            .abs()
            .max_sel(m[13].abs())
            .max_sel(m[14].abs())
            .max_sel((m[15] - c(1.0)).abs());
        let r = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]];
        let p = [m[3], m[7], m[11]];
        let a = [r[0][0], r[1][0], r[2][0]];
        let b = [r[0][1], r[1][1], r[2][1]];
        let cc = [r[0][2], r[1][2], r[2][2]];
        let dev = (dot3(&a, &a) - c(1.0))
            .abs()
            .max_sel((dot3(&b, &b) - c(1.0)).abs())
            .max_sel((dot3(&cc, &cc) - c(1.0)).abs())
            .max_sel(dot3(&a, &b).abs())
            .max_sel(dot3(&a, &cc).abs())
            .max_sel(dot3(&b, &cc).abs())
            .max_sel(bottom);
        let cross = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let det = dot3(&cross, &cc);
        let not_rigid =
            dev.is_nan() | dev.gt(c(ROTATION_TOLERANCE)) | det.is_nan() | det.le(c(0.0));
        let mut rc = [[C::splat(0.0); 3]; 3];
        let mut pc = [C::splat(0.0); 3];
        for i in 0..3 {
            for j in 0..3 {
                rc[i][j] = C::from_io(r[i][j]);
            }
            pc[i] = C::from_io(p[i]);
        }
        let (q, st) = self.solve_lanes::<C, FAST>(
            &rc,
            &pc,
            q_ref,
            short_ref,
            C::mask_from_io(non_finite),
            C::mask_from_io(not_rigid),
        );
        let mut out = [V::splat(0.0); 6];
        for j in 0..6 {
            out[j] = q[j].to_io();
        }
        (out, st.codes())
    }

    /// The closed form, the branch stage and the nearest-branch choice of a block of checked rows (rotation `r`,
    /// translation `p`, input failures `non_finite`, `not_rigid`): the chosen angles and the status codes as
    /// lane values.
    #[inline(always)]
    fn solve_lanes<V: Lanewise, const FAST: bool>(
        &self,
        r: &[[V; 3]; 3],
        p: &[V; 3],
        q_ref: &[V; 6],
        short_ref: bool,
        non_finite: V::Mask,
        not_rigid: V::Mask,
    ) -> ([V; 6], V) {
        let c = V::splat;
        let f = self.front::<V>(r, p);

        // The distinct D-H angles of each joint over the 8 branches (see `LegFront::branch`, which this spells
        // out term by term): branch b takes value IDX[j][b] of joint j.
        let pi = c(PI);
        let e2 = pi - f.t2;
        let (t30, t31, t50, t51) = (f.t3[0], f.t3[1], f.t5[0], f.t5[1]);
        let th0 = [f.t1, f.t1 + pi];
        let th1 = [f.t2, -f.t2, e2, -e2];
        let th2 = [
            t30,
            t30 + pi,
            -t31,
            -t31 + pi,
            t31,
            t31 + pi,
            -t30,
            -t30 + pi,
        ];
        let th3 = [f.th4p, -f.th4p];
        let th4 = [t50, -t51 - pi, t51, -t50 - pi];
        let th5 = [f.th6a, f.th6a + pi];
        // servo angle, limit excess and squared wrapped distance to the reference of each distinct value
        let short = short_ref && !self.lanes_shift();
        let (sw, sh) = (self.lanes_short_wrap(), self.lanes_shift());
        let k = Conv {
            maps: &self.maps,
            q_ref,
            short: FAST || short,
            short_wrap: FAST || sw,
            shift: !FAST && sh,
        };
        let v0 = [k.conv(th0[0], 0), k.conv(th0[1], 0)];
        let v1 = [
            k.conv(th1[0], 1),
            k.conv(th1[1], 1),
            k.conv(th1[2], 1),
            k.conv(th1[3], 1),
        ];
        let v2 = [
            k.conv(th2[0], 2),
            k.conv(th2[1], 2),
            k.conv(th2[2], 2),
            k.conv(th2[3], 2),
            k.conv(th2[4], 2),
            k.conv(th2[5], 2),
            k.conv(th2[6], 2),
            k.conv(th2[7], 2),
        ];
        let v3 = [k.conv(th3[0], 3), k.conv(th3[1], 3)];
        let v4 = [
            k.conv(th4[0], 4),
            k.conv(th4[1], 4),
            k.conv(th4[2], 4),
            k.conv(th4[3], 4),
        ];
        let v5 = [k.conv(th5[0], 5), k.conv(th5[1], 5)];
        // `violations` (the largest excess over 0) and the distance (summed joint by joint) of each branch
        macro_rules! branch {
            ($br:literal) => {
                combine([
                    &v0[IDX[0][$br]],
                    &v1[IDX[1][$br]],
                    &v2[IDX[2][$br]],
                    &v3[IDX[3][$br]],
                    &v4[IDX[4][$br]],
                    &v5[IDX[5][$br]],
                ])
            };
        }
        let vd = [
            branch!(0),
            branch!(1),
            branch!(2),
            branch!(3),
            branch!(4),
            branch!(5),
            branch!(6),
            branch!(7),
        ];
        let viol: [V; 8] = build(|br| vd[br].0);
        let dist: [V; 8] = build(|br| vd[br].1);
        // The nearest within-limits branch (first on ties), as `IkSolutions::nearest`, tracked as the three
        // bits of its index.
        let keep: [_; 8] = build(|br| f.valid[LegFront::<V>::SRC[br]]);
        let mut found = V::mask_splat(false);
        let mut best_d = c(0.0);
        let mut bits = [V::mask_splat(false); 3];
        for br in 0..8 {
            let cand = keep[br] & viol[br].le(c(0.0)) & (!found | dist[br].lt(best_d));
            best_d = V::select(cand, dist[br], best_d);
            found = found | cand;
            for (k, bit) in bits.iter_mut().enumerate() {
                *bit = if br >> k & 1 == 1 {
                    *bit | cand
                } else {
                    *bit & !cand
                };
            }
        }
        let mut any_keep = keep[0];
        for k in &keep[1..] {
            any_keep = any_keep | *k;
        }
        let failed = non_finite | not_rigid | f.overflow | f.far | f.near | f.singular;
        // The least-violating branch where none is within the limits, as `IkSolutions::least_violating`
        // (only computed when a row of the block needs it).
        let need_least = !found & !failed & any_keep;
        if V::any(need_least) {
            let mut have = V::mask_splat(false);
            let mut least_v = c(0.0);
            let mut lbits = [V::mask_splat(false); 3];
            for br in 0..8 {
                let cand = keep[br] & (!have | viol[br].lt(least_v));
                least_v = V::select(cand, viol[br], least_v);
                have = have | cand;
                for (k, bit) in lbits.iter_mut().enumerate() {
                    *bit = if br >> k & 1 == 1 {
                        *bit | cand
                    } else {
                        *bit & !cand
                    };
                }
            }
            for k in 0..3 {
                bits[k] = (need_least & lbits[k]) | (!need_least & bits[k]);
            }
        }
        // The chosen branch's angles, picked per joint among its distinct values by the index bits.
        let [b0, b1, b2] = bits;
        let mut out = [
            pick2((b0 & !b1) | (!b0 & b1), &v0),
            pick4(b0, b1, &v1),
            V::select(
                b2,
                V::select(
                    b1,
                    V::select(b0, v2[7].0, v2[6].0),
                    V::select(b0, v2[5].0, v2[4].0),
                ),
                V::select(
                    b1,
                    V::select(b0, v2[3].0, v2[2].0),
                    V::select(b0, v2[1].0, v2[0].0),
                ),
            ),
            pick2(b2, &v3),
            pick4(b1, b2, &v4),
            pick2(b1, &v5),
        ];
        // Status codes in the order the per-target solve reports them.
        let mut st = V::select(
            found,
            c(f64::from(IkStatus::Ok as u8)),
            c(f64::from(IkStatus::OutsideLimits as u8)),
        );
        st = V::select(any_keep, st, c(f64::from(IkStatus::Singular as u8)));
        st = V::select(f.singular, c(f64::from(IkStatus::Singular as u8)), st);
        st = V::select(
            f.overflow | f.far | f.near,
            c(f64::from(IkStatus::Unreachable as u8)),
            st,
        );
        st = V::select(not_rigid, c(f64::from(IkStatus::NotRigid as u8)), st);
        st = V::select(non_finite, c(f64::from(IkStatus::NonFinite as u8)), st);
        let zero = failed | !any_keep;
        for o in out.iter_mut() {
            *o = V::select(zero, c(0.0), *o);
        }
        (out, st)
    }
}

/// Rows `row .. row + w` of a row-major buffer with `stride` values per row. A partial last block (`k < w` rows
/// left) is copied into `buf` with its first row repeating in the unused lanes (their results are dropped).
#[inline(always)]
fn block_rows<'a>(
    src: &'a [f64],
    stride: usize,
    row: usize,
    k: usize,
    w: usize,
    buf: &'a mut [f64],
) -> &'a [f64] {
    if k == w {
        return &src[stride * row..stride * (row + w)];
    }
    for l in 0..w {
        let from = stride * (row + if l < k { l } else { 0 });
        buf[stride * l..stride * (l + 1)].copy_from_slice(&src[from..from + stride]);
    }
    &buf[..stride * w]
}

/// `u . v`.
#[inline(always)]
fn dot3<V: Real>(u: &[V; 3], v: &[V; 3]) -> V {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

/// The per-value work of the branch stage: servo angle, limit excess, squared wrapped distance to the reference.
struct Conv<'a, V> {
    maps: &'a [JointMap; 6],
    q_ref: &'a [V; 6],
    /// Whether the distance may use the one-step wrap (every angle and reference within [-pi, pi]).
    short: bool,
    short_wrap: bool,
    shift: bool,
}

impl<V: Real> Conv<'_, V> {
    #[inline(always)]
    fn conv(&self, th: V, j: usize) -> (V, V, V) {
        let c = V::splat;
        let (qj, ex) = convert(th, &self.maps[j], self.short_wrap, self.shift);
        let e = if self.short {
            let x = qj - self.q_ref[j];
            let v = V::select(x.gt(c(PI)), x - c(TAU), x);
            V::select(v.le(c(-PI)), v + c(TAU), v)
        } else {
            wrap_lanes(qj - self.q_ref[j])
        };
        (qj, ex, e * e)
    }
}

/// (largest limit excess over 0, distance) of a branch from its 6 joint values, in the order `violations` and
/// `IkBranch::distance_sq` use.
#[inline(always)]
fn combine<V: Real>(parts: [&(V, V, V); 6]) -> (V, V) {
    let mut v = V::splat(0.0);
    v = V::select(parts[0].1.gt(v), parts[0].1, v);
    let mut d = parts[0].2;
    for p in &parts[1..] {
        v = V::select(p.1.gt(v), p.1, v);
        d = d + p.2;
    }
    (v, d)
}

/// The angle of value `m` of two ([1] where set).
#[inline(always)]
fn pick2<V: Real>(m: V::Mask, v: &[(V, V, V); 2]) -> V {
    V::select(m, v[1].0, v[0].0)
}

/// The angle of value (m1 m0) of four.
#[inline(always)]
fn pick4<V: Real>(m0: V::Mask, m1: V::Mask, v: &[(V, V, V); 4]) -> V {
    V::select(
        m1,
        V::select(m0, v[3].0, v[2].0),
        V::select(m0, v[1].0, v[0].0),
    )
}

/// Which distinct value of each joint branch b takes (see `LegFront::branch`).
const IDX: [[usize; 8]; 6] = [
    [0, 1, 1, 0, 0, 1, 1, 0],
    [0, 1, 2, 3, 0, 1, 2, 3],
    [0, 1, 2, 3, 4, 5, 6, 7],
    [0, 0, 0, 0, 1, 1, 1, 1],
    [0, 0, 1, 1, 2, 2, 3, 3],
    [0, 0, 1, 1, 0, 0, 1, 1],
];

/// A D-H angle to the servo angle of joint `m` and its limit excess (> 0 outside), as `lanes_from_theta` does it
/// for one lane.
#[inline(always)]
fn convert<V: Real>(theta: V, m: &JointMap, short_wrap: bool, shift: bool) -> (V, V) {
    let k = ServoConsts::of(m);
    let v = servo_angle(theta, &k, short_wrap, shift);
    (v, (k.lower - v).max_sel(v - k.upper))
}

/// `wrap_select` of the distance computation (same steps as [`wrap_lanes_4`]).
#[inline(always)]
fn wrap_lanes<V: Real>(x: V) -> V {
    wrap_lanes_4(x)
}
