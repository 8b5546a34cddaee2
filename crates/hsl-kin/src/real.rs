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
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    fn splat(v: f64) -> Self;
    /// A mask with every lane `b`.
    fn mask_splat(b: bool) -> Self::Mask;
    fn sqrt(self) -> Self;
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
    #[inline(always)]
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
