//! Eight-lane f64 arithmetic (`F8`) for the liquid pair terms on CPUs with AVX-512.
//!
//! Where the build targets AVX-512F, `F8` is one 512-bit register and each operation one
//! instruction; elsewhere it is two `F4` and each operation one per half. Either way each
//! lane's result is bitwise the scalar operation's (as for `F4`: IEEE add, sub, mul, div
//! and sqrt are exactly rounded, min and the compare-and-mask follow the same NaN rules),
//! so eight pairs computed at once give, lane for lane, the numbers of two groups of four.
//! The sums stay four-lane (`F4`): lanes 0-3 of an `F8` are added to them, then lanes 4-7,
//! which is the order in which two groups of four pairs are added (`halves`).

use super::{Lane, F4, V};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Whether the pair loops take eight pairs at a time: where the build has AVX-512F (on
/// other CPUs an `F8` is two AVX registers, and twice the live registers of the pair terms
/// would spill from the sixteen of AVX2).
pub const WIDE: bool = cfg!(all(target_arch = "x86_64", target_feature = "avx512f"));

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
mod imp {
    //! AVX-512F: one `__m512d` per `F8`.
    //!
    //! SAFETY (every `unsafe` block below): these intrinsics need AVX-512F (and the casts
    //! of the `F4` halves AVX, which AVX-512F implies); this module is compiled only when the
    //! build's target has AVX-512F (`cfg(target_feature = "avx512f")`), so the CPU the binary
    //! is built for executes them.
    use super::super::imp::Raw as Raw4;
    use std::arch::x86_64::*;

    #[derive(Clone, Copy, Debug)]
    pub struct Raw(__m512d);

    #[inline(always)]
    pub fn splat(x: f64) -> Raw {
        unsafe { Raw(_mm512_set1_pd(x)) }
    }
    #[inline(always)]
    pub fn join(lo: Raw4, hi: Raw4) -> Raw {
        unsafe { Raw(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo.0), hi.0)) }
    }
    #[inline(always)]
    pub fn halves(a: Raw) -> (Raw4, Raw4) {
        unsafe {
            (
                Raw4(_mm512_castpd512_pd256(a.0)),
                Raw4(_mm512_extractf64x4_pd::<1>(a.0)),
            )
        }
    }
    #[inline(always)]
    pub fn add(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm512_add_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn sub(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm512_sub_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn mul(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm512_mul_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn div(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm512_div_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn sqrt(a: Raw) -> Raw {
        unsafe { Raw(_mm512_sqrt_pd(a.0)) }
    }
    /// |a|: the sign bit cleared (`vpandq` with 2^63 - 1), as f64::abs.
    #[inline(always)]
    pub fn abs(a: Raw) -> Raw {
        unsafe { Raw(_mm512_abs_pd(a.0)) }
    }
    /// min(a, b) for a non-NaN b: `vminpd` returns b where either lane is NaN, as the
    /// 256-bit form (`F4::min_with`).
    #[inline(always)]
    pub fn min_not_nan(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm512_min_pd(a.0, b.0)) }
    }
    /// The lanes of `then` where a < b, +0 elsewhere (and where either is NaN): the
    /// compare into a mask register, then a zeroing move.
    #[inline(always)]
    pub fn where_less(a: Raw, b: Raw, then: Raw) -> Raw {
        unsafe {
            let m = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a.0, b.0);
            Raw(_mm512_maskz_mov_pd(m, then.0))
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
mod imp {
    //! Two `F4` per `F8`, each operation one per half.
    use super::super::F4;

    #[derive(Clone, Copy, Debug)]
    pub struct Raw(F4, F4);

    #[inline(always)]
    pub fn splat(x: f64) -> Raw {
        Raw(F4::splat(x), F4::splat(x))
    }
    #[inline(always)]
    pub fn join(lo: F4, hi: F4) -> Raw {
        Raw(lo, hi)
    }
    #[inline(always)]
    pub fn halves(a: Raw) -> (F4, F4) {
        (a.0, a.1)
    }
    #[inline(always)]
    pub fn add(a: Raw, b: Raw) -> Raw {
        Raw(a.0 + b.0, a.1 + b.1)
    }
    #[inline(always)]
    pub fn sub(a: Raw, b: Raw) -> Raw {
        Raw(a.0 - b.0, a.1 - b.1)
    }
    #[inline(always)]
    pub fn mul(a: Raw, b: Raw) -> Raw {
        Raw(a.0 * b.0, a.1 * b.1)
    }
    #[inline(always)]
    pub fn div(a: Raw, b: Raw) -> Raw {
        Raw(a.0 / b.0, a.1 / b.1)
    }
    #[inline(always)]
    pub fn sqrt(a: Raw) -> Raw {
        Raw(a.0.sqrt(), a.1.sqrt())
    }
    #[inline(always)]
    pub fn abs(a: Raw) -> Raw {
        Raw(a.0.abs(), a.1.abs())
    }
    #[inline(always)]
    pub fn min_not_nan(a: Raw, b: Raw) -> Raw {
        // b is a splat of a non-NaN value (F8::min_with)
        let o = b.0.to_array()[0];
        Raw(a.0.min_with(o), a.1.min_with(o))
    }
    #[inline(always)]
    pub fn where_less(a: Raw, b: Raw, then: Raw) -> Raw {
        // b is a splat (F8::where_less)
        let o = b.0.to_array()[0];
        Raw(a.0.where_less(o, then.0), a.1.where_less(o, then.1))
    }
}

/// One f64 per lane, eight lanes.
#[derive(Clone, Copy, Debug)]
pub struct F8(imp::Raw);

/// A 2-vector of eight lanes.
pub type V8 = V<F8>;

impl Default for F8 {
    #[inline(always)]
    fn default() -> F8 {
        F8::splat(0.0)
    }
}

impl F8 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F8 {
        F8(imp::splat(x))
    }

    /// Lanes 0-3 from `lo`, 4-7 from `hi`.
    #[inline(always)]
    pub fn join(lo: F4, hi: F4) -> F8 {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
        return F8(imp::join(lo.0, hi.0));
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
        F8(imp::join(lo, hi))
    }

    /// Lanes 0-3 and lanes 4-7.
    #[inline(always)]
    pub fn halves(self) -> (F4, F4) {
        let (lo, hi) = imp::halves(self.0);
        #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
        return (F4(lo), F4(hi));
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
        (lo, hi)
    }

    /// The eight lanes as an array.
    pub fn to_array(self) -> [f64; 8] {
        let (lo, hi) = self.halves();
        let (lo, hi) = (lo.to_array(), hi.to_array());
        std::array::from_fn(|l| if l < 4 { lo[l] } else { hi[l - 4] })
    }

    /// The eight lanes from an array.
    pub fn new(a: [f64; 8]) -> F8 {
        F8::join(
            F4::new([a[0], a[1], a[2], a[3]]),
            F4::new([a[4], a[5], a[6], a[7]]),
        )
    }
}

impl V8 {
    /// Lanes 0-3 from `lo`, 4-7 from `hi`.
    #[inline(always)]
    pub fn join(lo: V<F4>, hi: V<F4>) -> V8 {
        V::new(F8::join(lo.x, hi.x), F8::join(lo.y, hi.y))
    }

    /// Lanes 0-3 and lanes 4-7.
    #[inline(always)]
    pub fn halves(self) -> (V<F4>, V<F4>) {
        let ((xl, xh), (yl, yh)) = (self.x.halves(), self.y.halves());
        (V::new(xl, yl), V::new(xh, yh))
    }
}

impl Lane for F8 {
    #[inline(always)]
    fn splat(x: f64) -> F8 {
        F8::splat(x)
    }
    #[inline(always)]
    fn min_with(self, o: f64) -> F8 {
        F8(imp::min_not_nan(self.0, imp::splat(o)))
    }
    #[inline(always)]
    fn abs(self) -> F8 {
        F8(imp::abs(self.0))
    }
    #[inline(always)]
    fn sqrt(self) -> F8 {
        F8(imp::sqrt(self.0))
    }
    #[inline(always)]
    fn where_less(self, bound: f64, then: F8) -> F8 {
        F8(imp::where_less(self.0, imp::splat(bound), then.0))
    }
    #[inline(always)]
    fn map_pairs(self, f: impl Fn(f64) -> (f64, f64)) -> (F8, F8) {
        let (lo, hi) = self.halves();
        let ((a, b), (c, d)) = (lo.map_pairs(&f), hi.map_pairs(&f));
        (F8::join(a, c), F8::join(b, d))
    }
}

lane_ops!(F8);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::unit;

    /// Values with the awkward cases of each operation: zeros of both signs, NaN,
    /// infinities, subnormals, and random ones of every scale.
    fn samples(state: &mut u64) -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1e-310,
            -1e-310,
            1.0,
            2.0,
        ];
        for _ in 0..200 {
            let e = 60.0 * unit(state) - 30.0;
            v.push((2.0 * unit(state) - 1.0) * 10f64.powf(e));
        }
        v
    }

    fn same(a: F8, b: [f64; 8]) -> bool {
        a.to_array()
            .iter()
            .zip(&b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    /// Each lane of every eight-lane operation is bitwise the four-lane one's on that lane
    /// (and so the scalar one's, `lanes_are_the_scalar_operations`), and join and halves
    /// move the lanes as documented.
    #[test]
    fn eight_lanes_are_two_groups_of_four() {
        let v = samples(&mut 17);
        for k in 0..v.len() {
            let a: [f64; 8] = std::array::from_fn(|l| v[(k + 3 * l) % v.len()]);
            let b: [f64; 8] = std::array::from_fn(|l| v[(7 * k + 5 * l + 1) % v.len()]);
            let (a8, b8) = (F8::new(a), F8::new(b));
            let four = |x: [f64; 8], f: &dyn Fn(F4, F4, F4, F4) -> (F4, F4)| {
                let lo = F4::new([x[0], x[1], x[2], x[3]]);
                let hi = F4::new([x[4], x[5], x[6], x[7]]);
                let (lb, hb) = (
                    F4::new([b[0], b[1], b[2], b[3]]),
                    F4::new([b[4], b[5], b[6], b[7]]),
                );
                let (p, q) = f(lo, hi, lb, hb);
                let (p, q) = (p.to_array(), q.to_array());
                std::array::from_fn::<f64, 8, _>(|l| if l < 4 { p[l] } else { q[l - 4] })
            };
            assert!(same(a8, a), "new and to_array");
            assert!(same(a8 + b8, four(a, &|l, h, lb, hb| (l + lb, h + hb))));
            assert!(same(a8 - b8, four(a, &|l, h, lb, hb| (l - lb, h - hb))));
            assert!(same(a8 * b8, four(a, &|l, h, lb, hb| (l * lb, h * hb))));
            assert!(same(a8 / b8, four(a, &|l, h, lb, hb| (l / lb, h / hb))));
            assert!(same(-a8, four(a, &|l, h, _, _| (-l, -h))));
            assert!(same(
                Lane::sqrt(a8),
                four(a, &|l, h, _, _| (l.sqrt(), h.sqrt()))
            ));
            assert!(same(
                Lane::abs(a8),
                four(a, &|l, h, _, _| (l.abs(), h.abs()))
            ));
            let s = b[0];
            if !s.is_nan() {
                let m = Lane::min_with(a8, s);
                assert!(same(
                    m,
                    four(a, &|l, h, _, _| (l.min_with(s), h.min_with(s)))
                ));
                let w = Lane::where_less(a8, s, b8);
                let want = four(a, &|l, h, lb, hb| {
                    (l.where_less(s, lb), h.where_less(s, hb))
                });
                assert!(same(w, want), "where_less {a:?} {s} {b:?}");
            }
            assert!(same(2.5 * a8, four(a, &|l, h, _, _| (2.5 * l, 2.5 * h))));
            assert!(same(1.0 - a8, four(a, &|l, h, _, _| (1.0 - l, 1.0 - h))));
            let (lo, hi) = a8.halves();
            assert!(same(F8::join(lo, hi), a));
        }
    }
}
