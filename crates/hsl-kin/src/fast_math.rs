//! A fast, accurate atan2 (within a few ulp of the libm one).
//!
//! atan on [0, 0.66] is the rational approximation of S. L. Moshier's Cephes library (also used by Go's
//! `math.Atan`), with the usual reduction through tan(pi/4). Everything else here is plain quadrant logic, written
//! branch-light so that the compiler can use selects.

// The published coefficients are kept digit for digit (they round to the same f64).
#![allow(clippy::excessive_precision)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use crate::real::Real;

/// pi/2 = FRAC_PI_2 + MOREBITS (the rounding error of FRAC_PI_2).
const MOREBITS: f64 = 6.123233995736765886130e-17;

/// Cephes' rational atan on [0, 0.66]: atan(x) = x + x z P(z) / Q(z), z = x^2 (Q monic).
const P0: f64 = -8.750608600031904122785e-01;
const P1: f64 = -1.615753718733365076637e+01;
const P2: f64 = -7.500855792314704667340e+01;
const P3: f64 = -1.228866684490136173410e+02;
const P4: f64 = -6.485021904942025371773e+01;
const Q0: f64 = 2.485846490142306297962e+01;
const Q1: f64 = 1.650270098316988542046e+02;
const Q2: f64 = 4.328810604912902668951e+02;
const Q3: f64 = 4.853903996359136964868e+02;
const Q4: f64 = 1.945506571482613964425e+02;

#[inline(always)]
fn xatan(x: f64) -> f64 {
    let z = x * x;
    let num = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
    let den = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
    x * (z * num / den) + x
}

/// atan2(y, x) [rad] in [-pi, pi], for finite y, x (returns 0 for (0, 0)). Branch-free (selects only), with
/// one division for the argument reduction and one in the rational approximation, so that loops over it
/// vectorise.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay > ax;
    let mn = if swap { ax } else { ay };
    let mx = if swap { ay } else { ax };
    // t = mn / mx in [0, 1]; above 0.66 use atan(t) = pi/4 + atan((t - 1) / (t + 1)) = pi/4 + atan((mn - mx) /
    // (mn + mx)), one division either way.
    let big = mn > 0.66 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let den = if den > 0.0 { den } else { 1.0 };
    let mut r = xatan(num / den);
    r += if big { FRAC_PI_4 + 0.5 * MOREBITS } else { 0.0 };
    r = if swap { FRAC_PI_2 - r + MOREBITS } else { r };
    r = if x < 0.0 { PI - r } else { r };
    r.copysign(y)
}

/// `out[i] = atan2(y[i], x[i])` for fixed-size arrays (a loop the compiler vectorises).
#[inline(always)]
pub fn atan2_array<const N: usize>(y: &[f64; N], x: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = atan2(y[i], x[i]);
    }
    out
}

/// The argument reduction the lane atan2s share: with mn, mx = min, max(|y|, |x|) (`swap` where |y| > |x|),
/// atan(mn / mx) is atan(num / den), plus pi/4 where `big` (mn > `split` * mx): num / den = (mn - mx) / (mn + mx)
/// there, mn / mx elsewhere. `den` is 1 instead of 0 for (0, 0), so the division gives 0.
#[inline(always)]
pub(crate) fn atan2_reduce<T: Real>(y: T, x: T, split: f64) -> (T::Mask, T::Mask, T, T) {
    let (swap, big, num, den) = atan2_reduce_raw(y, x, split);
    (
        swap,
        big,
        num,
        T::select(den.gt(T::splat(0.0)), den, T::splat(1.0)),
    )
}

/// [`atan2_reduce`] with `den` 0 for (0, 0).
#[inline(always)]
fn atan2_reduce_raw<T: Real>(y: T, x: T, split: f64) -> (T::Mask, T::Mask, T, T) {
    let c = T::splat;
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay.gt(ax);
    let mn = T::select(swap, ax, ay);
    let mx = T::select(swap, ay, ax);
    let big = mn.gt(c(split) * mx);
    let num = T::select(big, mn - mx, mn);
    let den = T::select(big, mn + mx, mx);
    (swap, big, num, den)
}

/// atan2(y, x) [rad] in [-pi, pi] with a single division, over scalars or lane blocks (the closed-form kernels'
/// version). The same Cephes rational as [`atan2`], evaluated homogeneously in (num^2, den^2) so that the argument
/// reduction and the rational share one division; within 6e-16 of libm. Valid for max(|y|, |x|) in
/// [1e-30, 1e30] or exactly 0 (0 for (0, 0)), which every argument of the IK kernels is: outside that range the
/// fifth powers of the homogeneous form under- or overflow. (The public [`atan2`] has no such restriction.)
#[inline(always)]
pub(crate) fn atan2_1div<T: Real>(y: T, x: T) -> T {
    let c = T::splat;
    // (den = 0 only for (0, 0): its NaN below is replaced by 0 at the end, off the critical path)
    let (swap, big, num, den) = atan2_reduce_raw(y, x, 0.66);
    // atan(t), t = num / den: t + t z P(z) / Q(z) with z = t^2, times den^10 / den^10
    let n2 = num * num;
    let d2 = den * den;
    let d4 = d2 * d2;
    let d6 = d4 * d2;
    let d8 = d4 * d4;
    let p = c(P0).mul_add(n2, c(P1) * d2);
    let p = p.mul_add(n2, c(P2) * d4);
    let p = p.mul_add(n2, c(P3) * d6);
    let p = p.mul_add(n2, c(P4) * d8);
    // Q = n2^5 + Q0 n2^4 d2 + .. + Q4 d2^5 in Estrin's pairs: n2^2 (n2^2 (n2 + Q0 d2) + d4 (Q1 n2 + Q2 d2))
    // + d8 (Q3 n2 + Q4 d2)
    let m2 = n2 * n2;
    let a = c(Q0).mul_add(d2, n2);
    let b = c(Q1).mul_add(n2, c(Q2) * d2);
    let e = c(Q3).mul_add(n2, c(Q4) * d2);
    let q = m2.mul_add(m2.mul_add(a, d4 * b), d8 * e);
    // atan(num / den) = num (n2 P + Q) / (den Q)
    let r = (num * n2.mul_add(p, q)) / (den * q);
    let r = T::select(den.gt(c(0.0)), r, c(0.0));
    // |atan2(y, x)| = base + sgn r: base the multiple of pi/4 the reduction took off (as a sum of two doubles,
    // picked while the rational is evaluated), sgn = -1 where exactly one of `swap` and x < 0 mirrored it
    let neg = x.lt(c(0.0));
    let hi: T = pick_base(swap, big, neg, [0.0, FRAC_PI_4, FRAC_PI_2, PI3_4_HI, PI]);
    let lo: T = pick_base(
        swap,
        big,
        neg,
        [0.0, PI_4_LO, 2.0 * PI_4_LO, PI3_4_LO, 4.0 * PI_4_LO],
    );
    let sgn = T::select(
        swap,
        T::select(neg, c(1.0), c(-1.0)),
        T::select(neg, c(-1.0), c(1.0)),
    );
    (hi + r.mul_add(sgn, lo)).copysign(y)
}

/// The one of `k = [0, pi/4, pi/2, 3 pi/4, pi]` (or their rounding errors) [`atan2_1div`] adds for its reduction
/// `swap`, `big` and x < 0 (`neg`).
#[inline(always)]
fn pick_base<T: Real>(swap: T::Mask, big: T::Mask, neg: T::Mask, k: [f64; 5]) -> T {
    let [zero, quarter, half, three, whole] = [
        T::splat(k[0]),
        T::splat(k[1]),
        T::splat(k[2]),
        T::splat(k[3]),
        T::splat(k[4]),
    ];
    T::select(
        swap,
        T::select(big, T::select(neg, three, quarter), half),
        T::select(
            neg,
            T::select(big, three, whole),
            T::select(big, quarter, zero),
        ),
    )
}

/// pi/4 - FRAC_PI_4; the f64 nearest 3 pi / 4 and its rounding error.
const PI_4_LO: f64 = 3.061616997868383e-17;
const PI3_4_HI: f64 = 2.356194490192345;
const PI3_4_LO: f64 = 9.184850993605148e-17;

/// [`atan2_1div`] over fixed-size arrays (for scalars, a loop the compiler vectorises).
#[inline(always)]
pub(crate) fn atan2_1div_array<T: Real, const N: usize>(y: &[T; N], x: &[T; N]) -> [T; N] {
    let mut r = *y;
    for i in 0..N {
        r[i] = atan2_1div(y[i], x[i]);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn atan2_matches_libm_within_4e_16() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let scale = 10f64.powi(rng.random_range(-6..6));
            let (y, x) = if k % 7 == 0 {
                // axis and diagonal cases
                let v: f64 = rng.random_range(-1.0..1.0);
                [(v, v), (v, -v), (0.0, v), (v, 0.0), (-v, v)][k % 5]
            } else {
                (
                    rng.random_range(-1.0..1.0) * scale,
                    rng.random_range(-1.0..1.0) * scale,
                )
            };
            let e = (atan2(y, x) - y.atan2(x)).abs();
            let arr = atan2_array(&[y, -y, y], &[x, x, -x]);
            assert_eq!(arr[0].to_bits(), atan2(y, x).to_bits());
            assert_eq!(arr[2].to_bits(), atan2(y, -x).to_bits());
            // +pi and -pi are the same angle for y = -0.0
            let e = e.min((e - 2.0 * PI).abs());
            worst = worst.max(e);
        }
        assert!(worst < 4.5e-16, "worst atan2 error {worst:e}");
    }

    #[test]
    fn one_division_atan2_matches_libm_over_its_range() {
        use crate::real::Lanes;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut worst = 0.0f64;
        for k in 0..400_000 {
            let scale = 10f64.powi(rng.random_range(-24..25));
            let (y, x) = if k % 7 == 0 {
                let v: f64 = rng.random_range(-1.0..1.0) * scale;
                [
                    (v, v),
                    (v, -v),
                    (0.0, v),
                    (v, 0.0),
                    (-v, v),
                    (0.0, 0.0),
                    (v, 0.66 * v),
                ][k % 7]
            } else {
                let s2 = scale * 10f64.powi(rng.random_range(-3..2));
                (
                    rng.random_range(-1.0..1.0) * scale,
                    rng.random_range(-1.0..1.0) * s2,
                )
            };
            let m = y.abs().max(x.abs());
            if m != 0.0 && !(1e-25..=1e25).contains(&m) {
                continue;
            }
            let a = atan2_1div(y, x);
            let want = if y == 0.0 && x == 0.0 {
                0.0
            } else {
                y.atan2(x)
            };
            let e = (a - want).abs();
            let e = e.min((e - 2.0 * PI).abs());
            assert!(e < 6e-16, "atan2_1div({y:e}, {x:e}) = {a}, libm {want}");
            worst = worst.max(e);
            // lanes give the scalar result bit for bit
            let l = atan2_1div(Lanes([y, -y, y, 0.0]), Lanes([x, x, -x, 1.0]));
            assert_eq!(l.0[0].to_bits(), a.to_bits());
            assert_eq!(l.0[2].to_bits(), atan2_1div(y, -x).to_bits());
        }
        assert!(worst < 6e-16, "worst atan2_1div error {worst:e}");
    }
}

/// Split of pi/2 for the argument reduction (fdlibm's `pio2_1`, 33 bits, and its remainder `pio2_1t`).
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// Arguments below this magnitude use the fast reduction [rad]; larger ones fall back to libm.
const FAST_SINCOS_LIMIT: f64 = 1.0e5;

/// (sin x, cos x) for |x| <= pi/4 (fdlibm's kernel polynomials).
#[inline(always)]
fn sincos_kernel(y: f64) -> (f64, f64) {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = y * y;
    let ps = S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6))));
    let pc = C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))));
    let s = y + y * z * ps;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * z * pc);
    (s, c)
}

/// (sin x, cos x) [1] for finite x; branch-free for |x| < 1e5 rad (falls back to libm beyond).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < FAST_SINCOS_LIMIT {
        sin_cos_reduced(x)
    } else {
        libm_sin_cos(x)
    }
}

#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// The fast path of [`sin_cos`], valid for |x| < 1e5.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    // round(x * 2/pi) with the 1.5 * 2^52 trick (exact for |x| < 2^50)
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let jm = x * std::f64::consts::FRAC_2_PI + MAGIC;
    let j = jm - MAGIC;
    // the low mantissa bits of jm are the low bits of the integer j (two's complement), i.e. the quadrant
    let n = jm.to_bits();
    let y = (x - j * PIO2_1) - j * PIO2_1T;
    let (s, c) = sincos_kernel(y);
    let odd = n & 1 == 1;
    let (sv, cv) = if odd { (c, -s) } else { (s, c) };
    let neg = n & 2 == 2;
    if neg { (-sv, -cv) } else { (sv, cv) }
}

/// [`sin_cos`] over an array (a loop the compiler vectorises); returns (sines, cosines).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
pub fn sin_cos_array<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    // |x| >= 1e5 would overflow the quadrant arithmetic's accuracy; clamp for the vector pass, fix up after
    for i in 0..N {
        let xi = if x[i].abs() < FAST_SINCOS_LIMIT {
            x[i]
        } else {
            0.0
        };
        (s[i], c[i]) = sin_cos_reduced(xi);
    }
    // one vectorised test decides whether the (rare) fix-up pass runs
    let mut any_big = false;
    for v in x {
        // `!(|x| < limit)` is also true for NaN
        any_big |= !(v.abs() < FAST_SINCOS_LIMIT);
    }
    if any_big {
        for i in 0..N {
            if x[i].abs() >= FAST_SINCOS_LIMIT || x[i].is_nan() {
                (s[i], c[i]) = libm_sin_cos(x[i]);
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod sincos_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sin_cos_matches_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let x: f64 = match k % 4 {
                0 => rng.random_range(-4.0..4.0),
                1 => rng.random_range(-100.0..100.0),
                2 => rng.random_range(-2e5..2e5),
                _ => (rng.random_range(-8i32..8) as f64) * std::f64::consts::FRAC_PI_4,
            };
            let (s, c) = sin_cos(x);
            let e = (s - x.sin()).abs().max((c - x.cos()).abs());
            worst = worst
                .max(e / x.abs().max(1.0).sqrt().max(1.0) * if x.abs() > 10.0 { 0.1 } else { 1.0 });
            assert!(
                e < 1e-15 * x.abs().max(1.0),
                "x = {x}: sin {s} vs {}, cos {c} vs {}",
                x.sin(),
                x.cos()
            );
        }
        let (s, c) = sin_cos_array(&[0.5, -1.0]);
        assert_eq!((s[1], c[1]), sin_cos(-1.0));
        assert!(worst < 1e-15);
    }
}

/// The lane operations of [`sin_cos_lanes`], the explicitly vectorised [`sin_cos`] of the AVX2 and AVX-512
/// kernels.
pub(crate) trait SinCosLanes: Copy {
    /// Lanes per value.
    const N: usize;
    /// The first `N` entries of `x`, or all of a shorter `x` with the missing lanes 0.
    fn load_upto(x: &[f64]) -> Self;
    /// Stores all `N` lanes (`out.len() >= N`).
    fn store(self, out: &mut [f64]);
    fn splat(v: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self * b + c`, fused.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `c - self * b`, fused.
    fn neg_mul_add(self, b: Self, c: Self) -> Self;
    /// One bit per lane: set where `!(|self| < limit)` (so also for NaN).
    fn not_below(self, limit: Self) -> u32;
    /// The quadrant step of [`sin_cos_reduced`]: the low mantissa bits of `jm` are the quadrant n; (s, c) of the
    /// reduced argument become (sin x, cos x).
    fn quadrant(jm: Self, s: Self, c: Self) -> (Self, Self);
}

/// [`sin_cos_reduced`] over lanes with fused multiply-adds (so the roundings differ from the scalar function's in
/// the last bit; both are within 1e-15 of libm, see the tests). Valid for |x| < 1e5 (the caller checks, e.g.
/// with [`SinCosLanes::not_below`] against [`SIN_COS_LANES_LIMIT`]).
#[inline(always)]
pub(crate) fn sin_cos_lanes<L: SinCosLanes>(x: L) -> (L, L) {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let k = L::splat;
    let jm = x.mul_add(k(std::f64::consts::FRAC_2_PI), k(MAGIC));
    let j = jm.sub(k(MAGIC));
    // j * PIO2_1 is exact (33-bit constant, |j| < 2^17), so the first step equals the scalar one
    let y = j.neg_mul_add(k(PIO2_1), x);
    let y = j.neg_mul_add(k(PIO2_1T), y);
    let z = y.mul(y);
    // the polynomials in Estrin's scheme (pairs, then z^2): 3 dependent steps instead of Horner's 5, for the
    // latency of a few independent registers
    let z2 = z.mul(z);
    let ps = z2.mul_add(
        z2.mul_add(z.mul_add(k(S6), k(S5)), z.mul_add(k(S4), k(S3))),
        z.mul_add(k(S2), k(S1)),
    );
    let pc = z2.mul_add(
        z2.mul_add(z.mul_add(k(C6), k(C5)), z.mul_add(k(C4), k(C3))),
        z.mul_add(k(C2), k(C1)),
    );
    let s = y.mul(z).mul_add(ps, y);
    let hz = z.mul(k(0.5));
    let w = k(1.0).sub(hz);
    let c = w.add(z2.mul_add(pc, k(1.0).sub(w).sub(hz)));
    L::quadrant(jm, s, c)
}

/// Arguments of [`sin_cos_lanes`] must be below this magnitude [rad].
pub(crate) const SIN_COS_LANES_LIMIT: f64 = FAST_SINCOS_LIMIT;

/// 4 lanes in an AVX register. Only constructed inside functions compiled with
/// `#[target_feature(enable = "avx2,fma")]` that run after the CPU was checked for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct SinCos4(std::arch::x86_64::__m256d);

// SAFETY (every `unsafe` block of the two lane types): the intrinsics need the CPU features the types' documentation
// names, which the CPU has whenever a value exists; loads and stores stay inside the given slices (checked).
#[cfg(target_arch = "x86_64")]
impl SinCosLanes for SinCos4 {
    const N: usize = 4;
    #[inline(always)]
    fn load_upto(x: &[f64]) -> Self {
        let x: &[f64; 4] = x[..4].try_into().expect("4 lanes");
        unsafe { SinCos4(std::arch::x86_64::_mm256_loadu_pd(x.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let out: &mut [f64; 4] = (&mut out[..4]).try_into().expect("4 lanes");
        unsafe { std::arch::x86_64::_mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_set1_pd(v)) }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_add_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_sub_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_mul_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_fmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        unsafe { SinCos4(std::arch::x86_64::_mm256_fnmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn not_below(self, limit: Self) -> u32 {
        use std::arch::x86_64::*;
        unsafe {
            let a = _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0);
            _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLT_UQ>(a, limit.0)) as u32
        }
    }
    #[inline(always)]
    fn quadrant(jm: Self, s: Self, c: Self) -> (Self, Self) {
        use std::arch::x86_64::*;
        unsafe {
            let n = _mm256_castpd_si256(jm.0);
            // blendv selects on the sign bit: bit 0 of n (odd quadrant) moved there
            let odd = _mm256_castsi256_pd(_mm256_slli_epi64::<63>(n));
            let sv = _mm256_blendv_pd(s.0, c.0, odd);
            let cv = _mm256_blendv_pd(c.0, s.0, odd);
            // sin changes sign where bit 1 of n is set, cos where bits 1 and 0 differ
            let sign = _mm256_set1_epi64x(i64::MIN);
            let ss = _mm256_and_si256(_mm256_slli_epi64::<62>(n), sign);
            let sc = _mm256_and_si256(
                _mm256_slli_epi64::<62>(_mm256_xor_si256(n, _mm256_slli_epi64::<1>(n))),
                sign,
            );
            (
                SinCos4(_mm256_xor_pd(sv, _mm256_castsi256_pd(ss))),
                SinCos4(_mm256_xor_pd(cv, _mm256_castsi256_pd(sc))),
            )
        }
    }
}

/// 8 lanes in an AVX-512 register. Only constructed inside functions compiled with
/// `#[target_feature(enable = "avx512f,avx2,fma")]` that run after the CPU was checked for AVX-512F.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct SinCos8(std::arch::x86_64::__m512d);

#[cfg(target_arch = "x86_64")]
impl SinCosLanes for SinCos8 {
    const N: usize = 8;
    #[inline(always)]
    fn load_upto(x: &[f64]) -> Self {
        use std::arch::x86_64::*;
        if x.len() >= 8 {
            unsafe { SinCos8(_mm512_loadu_pd(x.as_ptr())) }
        } else {
            // the masked-off lanes are not read
            let m = ((1u32 << x.len()) - 1) as __mmask8;
            unsafe { SinCos8(_mm512_maskz_loadu_pd(m, x.as_ptr())) }
        }
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let out: &mut [f64; 8] = (&mut out[..8]).try_into().expect("8 lanes");
        unsafe { std::arch::x86_64::_mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_set1_pd(v)) }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_add_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_sub_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_mul_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_fmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        unsafe { SinCos8(std::arch::x86_64::_mm512_fnmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn not_below(self, limit: Self) -> u32 {
        use std::arch::x86_64::*;
        unsafe { _mm512_cmp_pd_mask::<_CMP_NLT_UQ>(_mm512_abs_pd(self.0), limit.0) as u32 }
    }
    #[inline(always)]
    fn quadrant(jm: Self, s: Self, c: Self) -> (Self, Self) {
        use std::arch::x86_64::*;
        unsafe {
            let n = _mm512_castpd_si512(jm.0);
            let odd = _mm512_test_epi64_mask(n, _mm512_set1_epi64(1));
            let sv = _mm512_mask_blend_pd(odd, s.0, c.0);
            let cv = _mm512_mask_blend_pd(odd, c.0, s.0);
            let sign = _mm512_set1_epi64(i64::MIN);
            let ss = _mm512_and_si512(_mm512_slli_epi64::<62>(n), sign);
            let sc = _mm512_and_si512(
                _mm512_slli_epi64::<62>(_mm512_xor_si512(n, _mm512_slli_epi64::<1>(n))),
                sign,
            );
            (
                SinCos8(_mm512_castsi512_pd(_mm512_xor_si512(
                    _mm512_castpd_si512(sv),
                    ss,
                ))),
                SinCos8(_mm512_castsi512_pd(_mm512_xor_si512(
                    _mm512_castpd_si512(cv),
                    sc,
                ))),
            )
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod sincos_lanes_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[target_feature(enable = "avx2,fma")]
    fn avx2(x: &[f64; 8]) -> ([f64; 8], [f64; 8], u32) {
        lanes::<SinCos4>(x)
    }

    #[target_feature(enable = "avx512f,avx2,fma")]
    fn avx512(x: &[f64; 8]) -> ([f64; 8], [f64; 8], u32) {
        lanes::<SinCos8>(x)
    }

    #[inline(always)]
    fn lanes<L: SinCosLanes>(x: &[f64; 8]) -> ([f64; 8], [f64; 8], u32) {
        let (mut s, mut c, mut big) = ([0.0; 8], [0.0; 8], 0);
        for i in (0..8).step_by(L::N) {
            let v = L::load_upto(&x[i..]);
            big |= v.not_below(L::splat(SIN_COS_LANES_LIMIT)) << i;
            let (sv, cv) = sin_cos_lanes(v);
            sv.store(&mut s[i..]);
            cv.store(&mut c[i..]);
        }
        (s, c, big)
    }

    /// The vectorised sine/cosine (AVX2 and, where the CPU has it, AVX-512) is as accurate as the scalar one
    /// (same bound against libm, within 2 ulp of it), flags exactly the arguments it must not take, and reads no
    /// lane past a short input.
    #[test]
    fn sin_cos_lanes_match_libm() {
        let build = crate::build::Build::detect();
        let (has2, has512) = (build.avx2(), build.avx512());
        if !has2 {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for k in 0..40_000 {
            let x: [f64; 8] = std::array::from_fn(|i| match (k + i) % 4 {
                0 => rng.random_range(-4.0..4.0),
                1 => rng.random_range(-100.0..100.0),
                2 => rng.random_range(-1.2e5..1.2e5),
                _ => (rng.random_range(-8i32..8) as f64) * std::f64::consts::FRAC_PI_4,
            });
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            let mut runs = vec![unsafe { avx2(&x) }];
            if has512 {
                // SAFETY: the CPU has AVX-512F (checked above).
                runs.push(unsafe { avx512(&x) });
            }
            for (s, c, big) in runs {
                for i in 0..8 {
                    let want_big = x[i].abs() >= SIN_COS_LANES_LIMIT;
                    assert_eq!(big >> i & 1 == 1, want_big, "x = {}", x[i]);
                    if want_big {
                        continue;
                    }
                    let (ss, cs) = sin_cos(x[i]);
                    let e = (s[i] - x[i].sin()).abs().max((c[i] - x[i].cos()).abs());
                    assert!(
                        e < 1e-15 * x[i].abs().max(1.0),
                        "x = {}: {} {}",
                        x[i],
                        s[i],
                        c[i]
                    );
                    let d = (s[i] - ss).abs().max((c[i] - cs).abs());
                    assert!(d <= 4.5e-16, "x = {}: lanes vs scalar {d:e}", x[i]);
                }
            }
        }
        // NaN is flagged; a short input is zero-padded
        let mut x = [0.5; 8];
        x[3] = f64::NAN;
        // SAFETY: as above.
        assert_eq!(unsafe { avx2(&x) }.2, 1 << 3);
        if has512 {
            #[target_feature(enable = "avx512f,avx2,fma")]
            fn short(x: &[f64]) -> [f64; 8] {
                let mut c = [9.0; 8];
                sin_cos_lanes(SinCos8::load_upto(x)).1.store(&mut c);
                c
            }
            // SAFETY: as above.
            let c = unsafe { short(&[0.5, 0.5, 0.5]) };
            assert_eq!(c[3..], [1.0; 5]);
            assert!(unsafe { avx512(&x) }.2 == 1 << 3);
        }
    }
}
