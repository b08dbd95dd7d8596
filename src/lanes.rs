//! Four-lane f64 arithmetic for the pair loops: `F4` holds one quantity of four pairs and
//! every operation acts lane by lane (`wide::F8`: eight lanes, for the liquid pair terms
//! on CPUs with AVX-512; `Lane`: what code generic over the two widths may use).
//!
//! Where the build targets AVX2 (the repository's `.cargo/config.toml` builds for the native
//! CPU), `F4` is one 256-bit register and each operation one AVX instruction; elsewhere it
//! is four f64 and each operation four scalar ones. Stable Rust has no portable SIMD type,
//! and the compiler did not pack plain four-element arrays into vector registers for the
//! liquid pair body (measured: the array form ran slower than the scalar loop), hence the
//! intrinsics. Each lane's result is bitwise the scalar operation's either way: IEEE add,
//! sub, mul, div and sqrt are exactly rounded, and Rust fuses nothing.

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The number of lanes.
pub const LANES: usize = 4;

#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx",
    target_feature = "avx2"
))]
mod imp {
    //! AVX: one `__m256d` per `F4`.
    //!
    //! SAFETY (every `unsafe` block below): these intrinsics need AVX, and two of them
    //! (`_mm256_permute4x64_pd`, in `distances2` and `point_lengths2`) AVX2; this module is
    //! compiled only when the build's target has both (`cfg(target_feature = "avx",
    //! target_feature = "avx2")`: an AVX-only CPU, as the first AVX generations, takes the
    //! portable lanes), so the CPU the binary is built for executes them; loads and stores go
    //! through Rust arrays of exactly four f64.
    use std::arch::x86_64::*;

    #[derive(Clone, Copy, Debug)]
    pub struct Raw(pub(super) __m256d);

    #[inline(always)]
    pub fn splat(x: f64) -> Raw {
        unsafe { Raw(_mm256_set1_pd(x)) }
    }
    #[inline(always)]
    pub fn load(a: [f64; 4]) -> Raw {
        unsafe { Raw(_mm256_loadu_pd(a.as_ptr())) }
    }
    #[inline(always)]
    pub fn store(r: Raw) -> [f64; 4] {
        let mut a = [0.0; 4];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), r.0) };
        a
    }
    #[inline(always)]
    pub fn add(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_add_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn sub(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_sub_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn mul(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_mul_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn div(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_div_pd(a.0, b.0)) }
    }
    #[inline(always)]
    pub fn sqrt(a: Raw) -> Raw {
        unsafe { Raw(_mm256_sqrt_pd(a.0)) }
    }
    /// |a|: the sign bit cleared, as f64::abs.
    #[inline(always)]
    pub fn abs(a: Raw) -> Raw {
        unsafe { Raw(_mm256_andnot_pd(_mm256_set1_pd(-0.0), a.0)) }
    }
    /// min(a, b) for a non-NaN b: `vminpd` returns b where either lane is NaN, which is
    /// what f64::min gives (the non-NaN operand) when b is not NaN.
    #[inline(always)]
    pub fn min_not_nan(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_min_pd(a.0, b.0)) }
    }
    /// The x and the y of four points: each point one 128-bit load, then two unpacks
    /// (`_mm256_set_m128d` puts points 0, 2 and 1, 3 in the two halves of two registers).
    #[inline(always)]
    pub fn transpose(p: [[f64; 2]; 4]) -> (Raw, Raw) {
        unsafe {
            let q = |k: usize| _mm_loadu_pd(p[k].as_ptr());
            let a = _mm256_set_m128d(q(2), q(0));
            let b = _mm256_set_m128d(q(3), q(1));
            (Raw(_mm256_unpacklo_pd(a, b)), Raw(_mm256_unpackhi_pd(a, b)))
        }
    }
    /// The lanes of `then` where a < b, +0 elsewhere (and where either is NaN).
    #[inline(always)]
    pub fn where_less(a: Raw, b: Raw, then: Raw) -> Raw {
        unsafe { Raw(_mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0), then.0)) }
    }
    /// The lanes of a whose bit is set in `mask` (lane l = bit l), +0 elsewhere.
    #[inline(always)]
    pub fn select(a: Raw, mask: u8) -> Raw {
        unsafe {
            let m = _mm256_loadu_pd(MASKS[usize::from(mask & 15)].as_ptr());
            Raw(_mm256_and_pd(m, a.0))
        }
    }

    /// |x - p_l|^2 = dx dx + dy dy for four consecutive points p (two 256-bit loads; the
    /// unpacks give the lanes in the order 0, 2, 1, 3, and one permute restores it).
    ///
    /// SAFETY (beyond the module's): glam's `DVec2` is `repr(C)` of two f64 (x, y), so
    /// four of them are eight consecutive f64, and the two loads read points 0-1 and 2-3.
    #[inline(always)]
    pub fn distances2(x: [f64; 2], p: &[glam::DVec2; 4]) -> Raw {
        unsafe {
            let f = p.as_ptr().cast::<f64>();
            let a = _mm256_loadu_pd(f);
            let b = _mm256_loadu_pd(f.add(4));
            let dx = _mm256_sub_pd(_mm256_set1_pd(x[0]), _mm256_unpacklo_pd(a, b));
            let dy = _mm256_sub_pd(_mm256_set1_pd(x[1]), _mm256_unpackhi_pd(a, b));
            let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
            Raw(_mm256_permute4x64_pd::<0b11_01_10_00>(d2))
        }
    }
    /// Bit l set where lane l of a < b (clear where either is NaN): `vcmpltpd`, then
    /// `vmovmskpd`.
    #[inline(always)]
    pub fn less_mask(a: Raw, b: Raw) -> u8 {
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0)) as u8 }
    }
    /// Bit l set where lane l of a <= b (clear where either is NaN).
    #[inline(always)]
    pub fn less_equal_mask(a: Raw, b: Raw) -> u8 {
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(a.0, b.0)) as u8 }
    }
    /// `vmaxpd`: a where a > b, else b (b also where either is NaN).
    #[inline(always)]
    pub fn max(a: Raw, b: Raw) -> Raw {
        unsafe { Raw(_mm256_max_pd(a.0, b.0)) }
    }
    /// Two consecutive points as (x0, y0, x1, y1): one 256-bit load.
    ///
    /// SAFETY (beyond the module's): glam's `DVec2` is `repr(C)` of two f64 (x, y), so two
    /// of them are four consecutive f64.
    #[inline(always)]
    pub fn load_points(p: &[glam::DVec2; 2]) -> Raw {
        unsafe { Raw(_mm256_loadu_pd(p.as_ptr().cast::<f64>())) }
    }
    /// The inverse of `load_points`: one 256-bit store (SAFETY as there, the pointer from a
    /// unique borrow).
    #[inline(always)]
    pub fn store_points(r: Raw, p: &mut [glam::DVec2; 2]) {
        unsafe { _mm256_storeu_pd(p.as_mut_ptr().cast::<f64>(), r.0) }
    }
    /// The squared lengths x x + y y of four points held as `load_points` gives them (a:
    /// points 0, 1; b: points 2, 3), in the order 0, 1, 2, 3: `vhaddpd` of the squares gives
    /// 0, 2, 1, 3, one permute restores it.
    #[inline(always)]
    pub fn point_lengths2(a: Raw, b: Raw) -> Raw {
        unsafe {
            let h = _mm256_hadd_pd(_mm256_mul_pd(a.0, a.0), _mm256_mul_pd(b.0, b.0));
            Raw(_mm256_permute4x64_pd::<0b11_01_10_00>(h))
        }
    }
    /// Lane k: the lanes of the k-th of a, b, c, d added in order, ((x0 + x1) + x2) + x3,
    /// for all four at once: a 4 x 4 transpose (four unpacks, four 128-bit permutes), then
    /// three vertical adds.
    #[inline(always)]
    pub fn sums4(a: Raw, b: Raw, c: Raw, d: Raw) -> Raw {
        unsafe {
            // (a0, b0, a2, b2), (a1, b1, a3, b3), and the same of c and d
            let (ab0, ab1) = (_mm256_unpacklo_pd(a.0, b.0), _mm256_unpackhi_pd(a.0, b.0));
            let (cd0, cd1) = (_mm256_unpacklo_pd(c.0, d.0), _mm256_unpackhi_pd(c.0, d.0));
            // lane l of each of a, b, c, d: (a_l, b_l, c_l, d_l)
            let l0 = _mm256_permute2f128_pd::<0x20>(ab0, cd0);
            let l1 = _mm256_permute2f128_pd::<0x20>(ab1, cd1);
            let l2 = _mm256_permute2f128_pd::<0x31>(ab0, cd0);
            let l3 = _mm256_permute2f128_pd::<0x31>(ab1, cd1);
            Raw(_mm256_add_pd(_mm256_add_pd(_mm256_add_pd(l0, l1), l2), l3))
        }
    }
    /// The 4 x 4 transpose: lane k of the l-th result is lane l of the k-th of a, b, c, d
    /// (four unpacks, four 128-bit permutes).
    #[inline(always)]
    pub fn transpose4(a: Raw, b: Raw, c: Raw, d: Raw) -> [Raw; 4] {
        unsafe {
            let (ab0, ab1) = (_mm256_unpacklo_pd(a.0, b.0), _mm256_unpackhi_pd(a.0, b.0));
            let (cd0, cd1) = (_mm256_unpacklo_pd(c.0, d.0), _mm256_unpackhi_pd(c.0, d.0));
            [
                Raw(_mm256_permute2f128_pd::<0x20>(ab0, cd0)),
                Raw(_mm256_permute2f128_pd::<0x20>(ab1, cd1)),
                Raw(_mm256_permute2f128_pd::<0x31>(ab0, cd0)),
                Raw(_mm256_permute2f128_pd::<0x31>(ab1, cd1)),
            ]
        }
    }
    /// Lane l added to out[l] (one load, one add, one store).
    #[inline(always)]
    pub fn add_to(a: Raw, out: &mut [f64; 4]) {
        unsafe {
            let o = _mm256_loadu_pd(out.as_ptr());
            _mm256_storeu_pd(out.as_mut_ptr(), _mm256_add_pd(o, a.0));
        }
    }
    /// Bit l set where `a[l] == v`.
    #[inline(always)]
    pub fn equal_mask_u32(a: [u32; 4], v: u32) -> u8 {
        unsafe {
            let a = _mm_loadu_si128(a.as_ptr().cast());
            let e = _mm_cmpeq_epi32(a, _mm_set1_epi32(v as i32));
            _mm_movemask_ps(_mm_castsi128_ps(e)) as u8
        }
    }
    /// The entries of `a` whose bit is set in `mask`, in order, written to `out[..4]`
    /// (one byte shuffle by the mask's entry of `COMPRESS`, one 16-byte store; the entries
    /// past the selected ones are left unspecified).
    #[inline(always)]
    pub fn compress_u32(a: [u32; 4], mask: u8, out: &mut [u32; 4]) {
        unsafe {
            let v = _mm_loadu_si128(a.as_ptr().cast());
            let c = _mm_loadu_si128(COMPRESS[usize::from(mask & 15)].as_ptr().cast());
            _mm_storeu_si128(out.as_mut_ptr().cast(), _mm_shuffle_epi8(v, c));
        }
    }

    /// Per four-bit mask, the byte shuffle that moves the selected 32-bit entries to the
    /// front, in order, the slots after them filled with entry 0 (whole: so that every
    /// slot holds one of the four entries; `M4::compress_into`).
    const COMPRESS: [[u8; 16]; 16] = {
        let mut t = [[0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]; 16];
        let mut m = 0;
        while m < 16 {
            let (mut slot, mut l) = (0, 0);
            while l < 4 {
                if m & (1 << l) != 0 {
                    let mut b = 0;
                    while b < 4 {
                        t[m][4 * slot + b] = (4 * l + b) as u8;
                        b += 1;
                    }
                    slot += 1;
                }
                l += 1;
            }
            m += 1;
        }
        t
    };

    /// All-ones in the lanes whose bit is set, per four-bit mask.
    static MASKS: [[f64; 4]; 16] = {
        let ones = f64::from_bits(u64::MAX);
        let mut t = [[0.0; 4]; 16];
        let mut k = 0;
        while k < 16 {
            let mut l = 0;
            while l < 4 {
                if k & (1 << l) != 0 {
                    t[k][l] = ones;
                }
                l += 1;
            }
            k += 1;
        }
        t
    };
}

#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx",
    target_feature = "avx2"
)))]
use portable as imp;

/// Portable: four f64, each operation lane by lane (compiled everywhere, so that the tests
/// hold it to the AVX form where the build has AVX).
#[cfg_attr(
    all(
        target_arch = "x86_64",
        target_feature = "avx",
        target_feature = "avx2"
    ),
    allow(dead_code)
)]
mod portable {
    #[derive(Clone, Copy, Debug)]
    pub struct Raw(pub [f64; 4]);

    #[inline(always)]
    fn map2(a: Raw, b: Raw, f: impl Fn(f64, f64) -> f64) -> Raw {
        Raw([
            f(a.0[0], b.0[0]),
            f(a.0[1], b.0[1]),
            f(a.0[2], b.0[2]),
            f(a.0[3], b.0[3]),
        ])
    }
    #[inline(always)]
    pub fn splat(x: f64) -> Raw {
        Raw([x; 4])
    }
    #[inline(always)]
    pub fn load(a: [f64; 4]) -> Raw {
        Raw(a)
    }
    #[inline(always)]
    pub fn store(r: Raw) -> [f64; 4] {
        r.0
    }
    #[inline(always)]
    pub fn add(a: Raw, b: Raw) -> Raw {
        map2(a, b, |x, y| x + y)
    }
    #[inline(always)]
    pub fn sub(a: Raw, b: Raw) -> Raw {
        map2(a, b, |x, y| x - y)
    }
    #[inline(always)]
    pub fn mul(a: Raw, b: Raw) -> Raw {
        map2(a, b, |x, y| x * y)
    }
    #[inline(always)]
    pub fn div(a: Raw, b: Raw) -> Raw {
        map2(a, b, |x, y| x / y)
    }
    #[inline(always)]
    pub fn sqrt(a: Raw) -> Raw {
        Raw(a.0.map(f64::sqrt))
    }
    #[inline(always)]
    pub fn min_not_nan(a: Raw, b: Raw) -> Raw {
        map2(a, b, f64::min)
    }
    #[inline(always)]
    pub fn abs(a: Raw) -> Raw {
        Raw(a.0.map(f64::abs))
    }
    #[inline(always)]
    pub fn transpose(p: [[f64; 2]; 4]) -> (Raw, Raw) {
        (Raw(p.map(|q| q[0])), Raw(p.map(|q| q[1])))
    }
    #[inline(always)]
    pub fn where_less(a: Raw, b: Raw, then: Raw) -> Raw {
        let on = |l: usize| if a.0[l] < b.0[l] { then.0[l] } else { 0.0 };
        Raw([on(0), on(1), on(2), on(3)])
    }
    #[inline(always)]
    pub fn select(a: Raw, mask: u8) -> Raw {
        let on = |l: usize| if mask & (1 << l) != 0 { a.0[l] } else { 0.0 };
        Raw([on(0), on(1), on(2), on(3)])
    }
    #[inline(always)]
    pub fn less_mask(a: Raw, b: Raw) -> u8 {
        (0..4).fold(0, |m, l| m | u8::from(a.0[l] < b.0[l]) << l)
    }
    #[inline(always)]
    pub fn less_equal_mask(a: Raw, b: Raw) -> u8 {
        (0..4).fold(0, |m, l| m | (u8::from(a.0[l] <= b.0[l]) << l))
    }
    #[inline(always)]
    pub fn max(a: Raw, b: Raw) -> Raw {
        map2(a, b, |x, y| if x > y { x } else { y })
    }
    #[inline(always)]
    pub fn load_points(p: &[glam::DVec2; 2]) -> Raw {
        Raw([p[0].x, p[0].y, p[1].x, p[1].y])
    }
    #[inline(always)]
    pub fn store_points(r: Raw, p: &mut [glam::DVec2; 2]) {
        p[0] = glam::DVec2::new(r.0[0], r.0[1]);
        p[1] = glam::DVec2::new(r.0[2], r.0[3]);
    }
    #[inline(always)]
    pub fn point_lengths2(a: Raw, b: Raw) -> Raw {
        let q = |x: f64, y: f64| x * x + y * y;
        Raw([
            q(a.0[0], a.0[1]),
            q(a.0[2], a.0[3]),
            q(b.0[0], b.0[1]),
            q(b.0[2], b.0[3]),
        ])
    }
    #[inline(always)]
    pub fn distances2(x: [f64; 2], p: &[glam::DVec2; 4]) -> Raw {
        Raw(p.map(|q| {
            let (dx, dy) = (x[0] - q.x, x[1] - q.y);
            dx * dx + dy * dy
        }))
    }
    #[inline(always)]
    pub fn sums4(a: Raw, b: Raw, c: Raw, d: Raw) -> Raw {
        let s = |x: Raw| x.0[0] + x.0[1] + x.0[2] + x.0[3];
        Raw([s(a), s(b), s(c), s(d)])
    }
    #[inline(always)]
    pub fn transpose4(a: Raw, b: Raw, c: Raw, d: Raw) -> [Raw; 4] {
        let m = [a.0, b.0, c.0, d.0];
        std::array::from_fn(|l| Raw([m[0][l], m[1][l], m[2][l], m[3][l]]))
    }
    #[inline(always)]
    pub fn add_to(a: Raw, out: &mut [f64; 4]) {
        for (o, x) in out.iter_mut().zip(a.0) {
            *o += x;
        }
    }
    #[inline(always)]
    pub fn equal_mask_u32(a: [u32; 4], v: u32) -> u8 {
        (0..4).fold(0, |m, l| m | u8::from(a[l] == v) << l)
    }
    #[inline(always)]
    pub fn compress_u32(a: [u32; 4], mask: u8, out: &mut [u32; 4]) {
        let mut slot = 0;
        for (l, &x) in a.iter().enumerate() {
            if mask & (1 << l) != 0 {
                out[slot] = x;
                slot += 1;
            }
        }
    }
}

/// One f64 per lane.
#[derive(Clone, Copy, Debug)]
pub struct F4(imp::Raw);

/// One flag per lane (bit l for lane l), a select mask.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct M4(pub u8);

impl Default for F4 {
    #[inline(always)]
    fn default() -> F4 {
        F4::splat(0.0)
    }
}

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F4 {
        F4(imp::splat(x))
    }

    /// The four lanes from an array.
    #[inline(always)]
    pub fn new(a: [f64; LANES]) -> F4 {
        F4(imp::load(a))
    }

    /// The four lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; LANES] {
        imp::store(self.0)
    }

    /// Lane-wise min with a value that is not NaN (as f64::min: a NaN lane of `self`
    /// gives `o`; of two zeros either may come back, as IEEE 754 and f64::min leave open).
    #[inline(always)]
    pub fn min_with(self, o: f64) -> F4 {
        F4(imp::min_not_nan(self.0, imp::splat(o)))
    }

    /// Lane-wise |x|.
    #[inline(always)]
    pub fn abs(self) -> F4 {
        F4(imp::abs(self.0))
    }

    /// Lane-wise square root.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        F4(imp::sqrt(self.0))
    }

    /// `self` in the lanes where `m` holds, +0 elsewhere (a NaN in an unselected lane
    /// does not leak).
    #[inline(always)]
    pub fn select(self, m: M4) -> F4 {
        F4(imp::select(self.0, m.0))
    }

    /// `then` in the lanes where `self` < `bound`, +0 elsewhere (and where `self` is NaN).
    #[inline(always)]
    pub fn where_less(self, bound: f64, then: F4) -> F4 {
        F4(imp::where_less(self.0, imp::splat(bound), then.0))
    }

    /// The squared distances |x - p_l|^2 of x to four consecutive points, lane l for p_l,
    /// each as glam's `(x - p_l).length_squared()` computes it (dx dx + dy dy).
    #[inline(always)]
    pub fn distances2(x: glam::DVec2, p: &[glam::DVec2; LANES]) -> F4 {
        F4(imp::distances2(x.to_array(), p))
    }

    /// The lanes where `self` < `o` (none where either is NaN), as a mask.
    #[inline(always)]
    pub fn less_mask(self, o: F4) -> M4 {
        M4(imp::less_mask(self.0, o.0))
    }

    /// The lanes where `self` <= `o` (none where either is NaN), as a mask.
    #[inline(always)]
    pub fn less_equal_mask(self, o: F4) -> M4 {
        M4(imp::less_equal_mask(self.0, o.0))
    }

    /// Lane-wise f64::max(self, o) for a `self` that is not NaN (a NaN lane of `o` gives
    /// `self`, as f64::max does; of two zeros either may come back): `vmaxpd` with the
    /// operands swapped, so that its NaN rule falls on `o`.
    #[inline(always)]
    pub fn max_with(self, o: F4) -> F4 {
        F4(imp::max(o.0, self.0))
    }

    /// Two consecutive points as lanes (x0, y0, x1, y1): the flat layout in which a
    /// component-wise update of `DVec2`s (v += h a) is lane by lane.
    #[inline(always)]
    pub fn from_points(p: &[glam::DVec2; 2]) -> F4 {
        F4(imp::load_points(p))
    }

    /// The lanes back into two consecutive points (the inverse of `from_points`).
    #[inline(always)]
    pub fn store_points(self, p: &mut [glam::DVec2; 2]) {
        imp::store_points(self.0, p)
    }

    /// The lengths |p_l| of four points held flat in two `from_points` registers (a: points
    /// 0, 1; b: points 2, 3), lane l for point l, each as glam's `length` computes it
    /// (sqrt(x x + y y)).
    #[inline(always)]
    pub fn point_lengths(a: F4, b: F4) -> F4 {
        F4(imp::sqrt(imp::point_lengths2(a.0, b.0)))
    }

    /// Every lane finite (none NaN or infinite).
    #[inline(always)]
    pub fn all_finite(self) -> bool {
        self.abs().less_mask(F4::splat(f64::INFINITY)) == M4::ALL
    }

    /// The lanes added in the order 0, 1, 2, 3 (deterministic).
    #[inline(always)]
    pub fn sum(self) -> f64 {
        let a = self.to_array();
        a[0] + a[1] + a[2] + a[3]
    }

    /// The `sum` of each of four, lane k for `v[k]` (bitwise each one's `sum`): one
    /// transpose and three adds for the four rather than a horizontal sum each.
    #[inline(always)]
    pub fn sums4(v: [F4; LANES]) -> F4 {
        F4(imp::sums4(v[0].0, v[1].0, v[2].0, v[3].0))
    }
    /// The 4 x 4 transpose of four lanes: lane k of result l is lane l of `v[k]` (four
    /// particles' tensors, loaded a tensor at a time, regrouped component by component:
    /// the solid pairs' stresses; the pair-once experiment's terms regrouped pair by pair,
    /// examples/pair_once_width.rs).
    #[inline(always)]
    pub fn transpose4(v: [F4; LANES]) -> [F4; LANES] {
        imp::transpose4(v[0].0, v[1].0, v[2].0, v[3].0).map(F4)
    }

    /// Adds lane l to `out[l]`.
    #[inline(always)]
    pub fn add_to(self, out: &mut [f64; LANES]) {
        imp::add_to(self.0, out)
    }
}

impl M4 {
    /// Every lane.
    pub const ALL: M4 = M4(0b1111);

    /// No lane.
    pub const NONE: M4 = M4(0);

    /// The mask of the low four bits of `b` (lane l = bit l).
    #[inline(always)]
    pub fn from_bits(b: u8) -> M4 {
        M4(b & 15)
    }

    /// The mask of four flags.
    #[inline(always)]
    pub fn from_flags(f: [bool; LANES]) -> M4 {
        M4(u8::from(f[0]) | u8::from(f[1]) << 1 | u8::from(f[2]) << 2 | u8::from(f[3]) << 3)
    }

    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: M4) -> M4 {
        M4(self.0 & o.0)
    }

    /// Lane-wise or.
    #[inline(always)]
    pub fn or(self, o: M4) -> M4 {
        M4(self.0 | o.0)
    }

    /// Lane-wise and-not (self and not o).
    #[inline(always)]
    pub fn and_not(self, o: M4) -> M4 {
        M4(self.0 & !o.0)
    }

    /// The lanes l with `a[l] == v`.
    #[inline(always)]
    pub fn equal_u32(a: [u32; LANES], v: u32) -> M4 {
        M4(imp::equal_mask_u32(a, v))
    }

    /// Whether lane l is set.
    #[inline(always)]
    pub fn has(self, l: usize) -> bool {
        self.0 & (1 << l) != 0
    }

    /// The number of lanes set.
    #[inline(always)]
    pub fn count(self) -> usize {
        (self.0 & 15).count_ones() as usize
    }

    /// Writes the entries of `a` in this mask's lanes, in order, to `out[k..]`, and returns
    /// k plus their number (one shuffle and one store of four entries where the build has
    /// AVX: `out[k..k + 4]` must exist). The entries of `out[k..k + 4]` past the selected
    /// ones become `a[0]` (AVX) or stay as they were (portable): either way each holds a
    /// value that was in `a` or in `out` before.
    #[inline(always)]
    pub fn compress_into(self, a: [u32; LANES], out: &mut [u32], k: usize) -> usize {
        let dst: &mut [u32; LANES] = (&mut out[k..k + LANES]).try_into().expect("four slots");
        imp::compress_u32(a, self.0, dst);
        k + self.count()
    }
}

/// The valid lanes of the consecutive groups of four of a run of `len` items read in whole
/// groups (the neighbour filter's rows, the pair loop's batches): one bit per item, four
/// taken per group, so a group's mask costs a shift rather than a count and a look-up.
#[derive(Clone, Copy, Debug)]
pub struct GroupMasks(u64);

impl GroupMasks {
    /// The masks of a run of `len` <= 64 items (for len 0 no group is read: the shift by 64
    /// wraps to 0 and leaves all bits set).
    #[inline(always)]
    pub fn new(len: usize) -> GroupMasks {
        debug_assert!(len <= 64);
        GroupMasks(u64::MAX.wrapping_shr(64 - len as u32))
    }

    /// The next group's valid lanes (the first `len - 4 g` of group g, all four while
    /// four or more remain).
    #[inline(always)]
    pub fn next_group(&mut self) -> M4 {
        let m = M4::from_bits(self.0 as u8);
        self.0 >>= LANES;
        m
    }
}

/// The lane-wise operators of a lane type `$t` (a tuple struct of its `imp::Raw`): with a
/// lane type, with a scalar on either side (splatted), and in place. For `F4` here and
/// `wide::F8`.
macro_rules! lane_ops {
    ($t:ident) => {
        lane_ops!($t, Add, add, AddAssign, add_assign);
        lane_ops!($t, Sub, sub, SubAssign, sub_assign);
        lane_ops!($t, Mul, mul, MulAssign, mul_assign);
        lane_ops!($t, Div, div, DivAssign, div_assign);
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                // (-1) x is exact and gives -0 for +0, as -x does (0 - x would give +0)
                self * -1.0
            }
        }
    };
    ($t:ident, $tr:ident, $f:ident, $tra:ident, $fa:ident) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(imp::$f(self.0, o.0))
            }
        }
        impl $tr<f64> for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: f64) -> $t {
                $t(imp::$f(self.0, imp::splat(o)))
            }
        }
        impl $tr<$t> for f64 {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(imp::$f(imp::splat(self), o.0))
            }
        }
        impl $tra for $t {
            #[inline(always)]
            fn $fa(&mut self, o: $t) {
                *self = $tr::$f(*self, o);
            }
        }
    };
}

lane_ops!(F4);

pub mod wide;

/// A 2-vector of lanes (x and y of four pairs in a `V4`, of eight in a `wide::V8`).
#[derive(Clone, Copy, Debug, Default)]
pub struct V<L> {
    pub x: L,
    pub y: L,
}

/// A 2-vector of four lanes.
pub type V4 = V<F4>;

impl<L: Lane> V<L> {
    /// (x, y).
    #[inline(always)]
    pub fn new(x: L, y: L) -> V<L> {
        V { x, y }
    }

    /// The same 2-vector in every lane.
    #[inline(always)]
    pub fn splat(v: glam::DVec2) -> V<L> {
        V::new(L::splat(v.x), L::splat(v.y))
    }

    /// x . o, as glam's `dot` (x x' + y y').
    #[inline(always)]
    pub fn dot(self, o: V<L>) -> L {
        self.x * o.x + self.y * o.y
    }

    /// Both components times s (glam's `v * s`).
    #[inline(always)]
    pub fn scale(self, s: L) -> V<L> {
        V::new(self.x * s, self.y * s)
    }

    /// The symmetric matrix (xx, xy, yy) applied to it, as physics::diffusion::sym_apply.
    #[inline(always)]
    pub fn sym_apply(self, l: [L; 3]) -> V<L> {
        V::new(l[0] * self.x + l[1] * self.y, l[1] * self.x + l[2] * self.y)
    }
}

impl V4 {
    /// The 2-vectors of four lanes (lane l = p[l]).
    #[inline(always)]
    pub fn from_points(p: [glam::DVec2; LANES]) -> V4 {
        let (x, y) = imp::transpose(p.map(|q| q.to_array()));
        V4::new(F4(x), F4(y))
    }

    /// Both components where `m` holds, +0 elsewhere.
    #[inline(always)]
    pub fn select(self, m: M4) -> V4 {
        V4::new(self.x.select(m), self.y.select(m))
    }

    /// The lane sums of both components, lanes in order.
    #[inline(always)]
    pub fn sum(self) -> glam::DVec2 {
        glam::DVec2::new(self.x.sum(), self.y.sum())
    }
}

impl<L: Lane> Add for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn add(self, o: V<L>) -> V<L> {
        V::new(self.x + o.x, self.y + o.y)
    }
}

impl<L: Lane> Sub for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn sub(self, o: V<L>) -> V<L> {
        V::new(self.x - o.x, self.y - o.y)
    }
}

impl<L: Lane> AddAssign for V<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: V<L>) {
        *self = *self + o;
    }
}

impl<L: Lane> SubAssign for V<L> {
    #[inline(always)]
    fn sub_assign(&mut self, o: V<L>) {
        *self = *self - o;
    }
}

/// What the pair terms need of a lane type, four lanes (`F4`) or eight (`wide::F8`): the
/// lane-wise IEEE operations, each lane's result bitwise the scalar operation's, so that a
/// term computed in either width is, lane for lane, the same number. Generic code also
/// needs `f64: Scalar<L>` (a scalar on the left of an operation).
pub trait Lane:
    Copy
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
{
    /// The same value in every lane.
    fn splat(x: f64) -> Self;
    /// Lane-wise f64::min with a value that is not NaN (`F4::min_with`).
    fn min_with(self, o: f64) -> Self;
    /// Lane-wise |x|.
    fn abs(self) -> Self;
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// `then` where `self` < `bound`, +0 elsewhere and where `self` is NaN.
    fn where_less(self, bound: f64, then: Self) -> Self;
    /// (f(x).0, f(x).1) lane by lane, in scalar code (the cubic spline's branches).
    fn map_pairs(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self);
}

/// A scalar on the left of a lane operation (`2.0 * x`, `1.0 - x`).
pub trait Scalar<L>: Add<L, Output = L> + Sub<L, Output = L> + Mul<L, Output = L> {}

impl<L> Scalar<L> for f64 where f64: Add<L, Output = L> + Sub<L, Output = L> + Mul<L, Output = L> {}

impl Lane for F4 {
    #[inline(always)]
    fn splat(x: f64) -> F4 {
        F4::splat(x)
    }
    #[inline(always)]
    fn min_with(self, o: f64) -> F4 {
        F4::min_with(self, o)
    }
    #[inline(always)]
    fn abs(self) -> F4 {
        F4::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> F4 {
        F4::sqrt(self)
    }
    #[inline(always)]
    fn where_less(self, bound: f64, then: F4) -> F4 {
        F4::where_less(self, bound, then)
    }
    #[inline(always)]
    fn map_pairs(self, f: impl Fn(f64) -> (f64, f64)) -> (F4, F4) {
        let p = self.to_array().map(f);
        (F4::new(p.map(|p| p.0)), F4::new(p.map(|p| p.1)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane of every operation is the scalar operation, bitwise.
    #[test]
    fn lanes_are_the_scalar_operations() {
        let xs = [1.5, -2.25, 1e-300, 7.0e8];
        let ys = [0.3, 4.0, -3.0, 1.0 / 3.0];
        let (a, b) = (F4::new(xs), F4::new(ys));
        let bits = |f: F4| f.to_array().map(f64::to_bits);
        for l in 0..LANES {
            let (x, y) = (xs[l], ys[l]);
            assert_eq!(bits(a + b)[l], (x + y).to_bits());
            assert_eq!(bits(a - b)[l], (x - y).to_bits());
            assert_eq!(bits(a * b)[l], (x * y).to_bits());
            assert_eq!(bits(a / b)[l], (x / y).to_bits());
            assert_eq!(bits(2.0 * a - b)[l], (2.0 * x - y).to_bits());
            assert_eq!(bits(-a)[l], (-x).to_bits());
            assert_eq!(bits(a.min_with(0.0))[l], x.min(0.0).to_bits());
            assert_eq!(bits((a * a).sqrt())[l], (x * x).sqrt().to_bits());
        }
        assert_eq!(bits(-F4::splat(0.0))[0], (-0.0f64).to_bits());
        assert_eq!(a.sum(), ((1.5 + -2.25) + 1e-300) + 7.0e8);
        let pts = std::array::from_fn(|l| glam::DVec2::new(xs[l], ys[l]));
        let v = V4::from_points(pts);
        assert_eq!((v.x.to_array(), v.y.to_array()), (xs, ys));
        // NaN: min gives the other operand, as f64::min; select drops it
        let nan = F4::new([f64::NAN, 1.0, f64::NAN, f64::NAN]);
        assert_eq!(nan.min_with(0.0).to_array(), [0.0, 0.0, 0.0, 0.0]);
        assert_eq!(a.where_less(1.0, b).to_array(), [0.0, 4.0, -3.0, 0.0]);
        assert_eq!(nan.where_less(2.0, b).to_array(), [0.0, 4.0, 0.0, 0.0]);
        let m = M4::from_flags([true, true, false, false]).and_not(M4::from_flags([true; 4]));
        assert_eq!(nan.select(m).to_array(), [0.0; 4]);
        let m = M4::from_flags([false, true, true, false]);
        assert_eq!(
            std::array::from_fn(|l| m.has(l)),
            [false, true, true, false]
        );
        assert_eq!(nan.select(m).to_array()[1], 1.0);
        assert!(nan.select(m).to_array()[2].is_nan());
    }

    /// The distances, masks and compress of the neighbour filter: `distances2` is glam's
    /// `length_squared` lane by lane, `less_mask` the scalar `<`
    /// lane by lane (NaN never less), `first` the leading lanes, `equal_u32` the integer
    /// test, and `compress_into` writes exactly the selected entries in order, for all 16
    /// masks, in the active form and the portable one.
    #[test]
    fn masks_and_compress_are_the_scalar_selection() {
        let xs = [1.0, f64::NAN, -0.0, 3.0];
        let ys = [2.0, 1.0, 0.0, f64::INFINITY];
        let want = M4::from_flags(std::array::from_fn(|l| xs[l] < ys[l]));
        assert_eq!(F4::new(xs).less_mask(F4::new(ys)), want);
        assert_eq!(
            super::portable::less_mask(super::portable::Raw(xs), super::portable::Raw(ys)),
            want.0
        );
        assert_eq!(want, M4(0b1001));
        assert_eq!(M4::from_bits(0b1_0110), M4(0b0110));
        // group g of a run of len items: its lanes l with 4 g + l < len
        for len in 1..=64 {
            let mut masks = GroupMasks::new(len);
            for g in 0..len.div_ceil(LANES) {
                let want = M4::from_flags(std::array::from_fn(|l| LANES * g + l < len));
                assert_eq!(masks.next_group(), want, "len {len}, group {g}");
            }
        }
        // the squared distances of four consecutive points, lane l for point l, bitwise
        // glam's length_squared (the unpacked order restored), in both forms
        let x = glam::DVec2::new(0.3, -1.7);
        let p: [glam::DVec2; 4] = std::array::from_fn(|l| {
            glam::DVec2::new(1.0 / (l as f64 + 3.0), (l as f64).sqrt() - 0.9)
        });
        let want = p.map(|q| (x - q).length_squared().to_bits());
        assert_eq!(F4::distances2(x, &p).to_array().map(f64::to_bits), want);
        let portable = super::portable::distances2(x.to_array(), &p);
        assert_eq!(portable.0.map(f64::to_bits), want);
        let a = [7u32, 9, 7, u32::MAX];
        assert_eq!(M4::equal_u32(a, 7), M4(0b0101));
        assert_eq!(M4::equal_u32(a, u32::MAX), M4(0b1000));
        assert_eq!(super::portable::equal_mask_u32(a, 7), 0b0101);
        for m in 0..16u8 {
            let chosen: Vec<u32> = (0..LANES)
                .filter(|l| m & (1 << l) != 0)
                .map(|l| a[l])
                .collect();
            for k in [0, 3] {
                let mut out = [0u32; 8];
                let end = M4(m).compress_into(a, &mut out, k);
                assert_eq!(end, k + chosen.len(), "mask {m:#06b}");
                assert_eq!(&out[k..end], &chosen[..], "mask {m:#06b}");
                assert!(out[..k].iter().all(|&v| v == 0), "nothing before k");
                let mut p = [0u32; 4];
                super::portable::compress_u32(a, m, &mut p);
                assert_eq!(&p[..chosen.len()], &chosen[..]);
            }
        }
    }

    /// The portable lanes give the active ones' results bit for bit (the AVX lanes where
    /// the build has AVX), on random operands with NaN, zeros of both signs and infinities.
    #[test]
    fn portable_lanes_equal_the_active_ones() {
        use super::portable as p;
        let mut seed = 9u64;
        let mut next = || {
            let bits = crate::random::next_u64(&mut seed);
            match bits >> 60 {
                0 => f64::NAN,
                1 => 0.0,
                2 => -0.0,
                3 => f64::INFINITY,
                _ => ((bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e3,
            }
        };
        let same = |x: [f64; 4], y: [f64; 4]| {
            x.iter()
                .zip(&y)
                .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()))
        };
        for _ in 0..2000 {
            let (x, y) = (
                [next(), next(), next(), next()],
                [next(), next(), next(), next()],
            );
            let (a, b) = (F4::new(x), F4::new(y));
            let (pa, pb) = (p::Raw(x), p::Raw(y));
            let mask = (x[0].to_bits() & 15) as u8;
            let pairs: [([f64; 4], [f64; 4]); 9] = [
                ((a + b).to_array(), p::add(pa, pb).0),
                ((a - b).to_array(), p::sub(pa, pb).0),
                ((a * b).to_array(), p::mul(pa, pb).0),
                ((a / b).to_array(), p::div(pa, pb).0),
                (a.sqrt().to_array(), p::sqrt(pa).0),
                (a.abs().to_array(), p::abs(pa).0),
                (
                    a.min_with(y[1]).to_array(),
                    p::min_not_nan(pa, p::splat(y[1])).0,
                ),
                (
                    a.where_less(y[2], b).to_array(),
                    p::where_less(pa, p::splat(y[2]), pb).0,
                ),
                (a.select(M4(mask)).to_array(), p::select(pa, mask).0),
            ];
            for (k, (got, want)) in pairs.iter().enumerate() {
                if k == 6 && y[1].is_nan() {
                    continue; // min_with takes a non-NaN bound
                }
                // min of two zeros may be either (IEEE 754 leaves it open, as f64::min)
                let (mut got, mut want) = (*got, *want);
                for l in 0..LANES {
                    if k == 6 && x[l] == 0.0 && y[1] == 0.0 {
                        (got[l], want[l]) = (0.0, 0.0);
                    }
                }
                assert!(
                    same(got, want),
                    "op {k}: {x:?} {y:?}: {got:?} against {want:?}"
                );
            }
        }
    }

    /// `F4::sums4` is each vector's `sum` (lanes added in order), bitwise, in the active
    /// form and the portable one: on values where the order of the adds shows (large and
    /// small magnitudes, cancellations, signed zeros, infinities, NaN).
    #[test]
    fn four_sums_are_each_ones_sum() {
        let mut seed = 21u64;
        let mut next = || {
            let bits = crate::random::next_u64(&mut seed);
            let u = (bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            match bits >> 59 {
                0 => f64::NAN,
                1 => 0.0,
                2 => -0.0,
                3 => f64::INFINITY,
                4 => f64::NEG_INFINITY,
                5..=12 => u * 1e16,
                _ => u,
            }
        };
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let mut order_shows = 0;
        // a sum of -0 (all four lanes -0) and of two opposite infinities (NaN) among them
        let chosen = [
            [-0.0; 4],
            [f64::INFINITY, 1.0, f64::NEG_INFINITY, 2.0],
            [1e16, 1.0, -1e16, 1.0],
            [0.1, 0.2, 0.3, -0.6],
        ];
        for trial in 0..20000 {
            let mut v: [[f64; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
            if trial == 0 {
                v = chosen;
            }
            let got = F4::sums4(v.map(F4::new)).to_array();
            let raw = v.map(super::portable::Raw);
            let portable = super::portable::sums4(raw[0], raw[1], raw[2], raw[3]).0;
            for k in 0..LANES {
                let want = F4::new(v[k]).sum();
                assert!(
                    same(got[k], want),
                    "{:?}: {} against {}",
                    v[k],
                    got[k],
                    want
                );
                assert!(same(portable[k], want), "portable {:?}", v[k]);
                // the test can tell the order: another association gives other bits
                let other = (v[k][0] + v[k][1]) + (v[k][2] + v[k][3]);
                order_shows += usize::from(!same(other, want));
            }
        }
        assert!(
            order_shows > 1000,
            "{order_shows} sums where the order shows"
        );
    }

    /// `F4::transpose4` moves lane l of the k-th vector to lane k of the l-th (a transpose,
    /// bitwise, NaN payloads and signed zeros included), and `add_to` adds lane l to
    /// out[l], in the active form and the portable one.
    #[test]
    fn transpose_and_add_to_regroup_the_lanes() {
        let mut seed = 5u64;
        let mut next = || {
            let bits = crate::random::next_u64(&mut seed);
            match bits >> 60 {
                0 => -0.0,
                1 => f64::from_bits(0x7ff8_0000_0000_0000 | (bits & 0xffff)),
                _ => (bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
            }
        };
        for _ in 0..1000 {
            let v: [[f64; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
            let got = F4::transpose4(v.map(F4::new)).map(F4::to_array);
            let raw = v.map(super::portable::Raw);
            let portable = super::portable::transpose4(raw[0], raw[1], raw[2], raw[3]).map(|r| r.0);
            for (l, k) in (0..LANES).flat_map(|l| (0..LANES).map(move |k| (l, k))) {
                assert_eq!(got[l][k].to_bits(), v[k][l].to_bits(), "lane {k} of {l}");
                assert_eq!(portable[l][k].to_bits(), v[k][l].to_bits(), "portable");
            }
            let mut out = v[0];
            F4::new(v[1]).add_to(&mut out);
            let mut port = v[0];
            super::portable::add_to(super::portable::Raw(v[1]), &mut port);
            for l in 0..LANES {
                let want = v[0][l] + v[1][l];
                let same = |x: f64| x.to_bits() == want.to_bits() || (x.is_nan() && want.is_nan());
                assert!(same(out[l]) && same(port[l]), "add_to lane {l}");
            }
        }
    }

    /// The flat-point operations of the kicks' four-lane path: `from_points` and
    /// `store_points` are the two points' components in order (a round trip), and
    /// `point_lengths` is glam's `length` lane by lane, `max_with` f64::max (a NaN of the
    /// other operand ignored), `less_equal_mask` the scalar `<=` (NaN never), `all_finite`
    /// the conjunction of `is_finite`, in the active form and the portable one.
    #[test]
    fn flat_points_are_glams_components() {
        use super::portable as p;
        let pts = [
            glam::DVec2::new(0.3, -1.7),
            glam::DVec2::new(-2.5e-7, 4.0e3),
            glam::DVec2::new(1.0 / 3.0, 0.0),
            glam::DVec2::new(-0.0, 7.25),
        ];
        let (lo, hi) = (&pts[..2], &pts[2..]);
        let (a, b) = (
            F4::from_points(lo.try_into().unwrap()),
            F4::from_points(hi.try_into().unwrap()),
        );
        assert_eq!(
            a.to_array().map(f64::to_bits),
            [0.3f64, -1.7, -2.5e-7, 4.0e3].map(f64::to_bits)
        );
        let mut back = [glam::DVec2::ZERO; 2];
        b.store_points(&mut back);
        assert_eq!(back, [pts[2], pts[3]]);
        assert_eq!(back[1].x.to_bits(), (-0.0f64).to_bits());
        let want = pts.map(|q| q.length().to_bits());
        assert_eq!(F4::point_lengths(a, b).to_array().map(f64::to_bits), want);
        let (pa, pb) = (
            p::load_points(lo.try_into().unwrap()),
            p::load_points(hi.try_into().unwrap()),
        );
        assert_eq!(p::sqrt(p::point_lengths2(pa, pb)).0.map(f64::to_bits), want);
        let mut pback = [glam::DVec2::ZERO; 2];
        p::store_points(pb, &mut pback);
        assert_eq!(pback, back);
        let xs = [1.0, 5.0, -0.5, 3.0];
        let ys = [2.0, f64::NAN, -0.5, f64::NEG_INFINITY];
        let (x, y) = (F4::new(xs), F4::new(ys));
        let max: [f64; 4] = std::array::from_fn(|l| xs[l].max(ys[l]));
        assert_eq!(x.max_with(y).to_array(), max);
        assert_eq!(p::max(p::Raw(ys), p::Raw(xs)).0, max);
        let le = M4::from_flags(std::array::from_fn(|l| xs[l] <= ys[l]));
        assert_eq!(x.less_equal_mask(y), le);
        assert_eq!(le, M4(0b0101));
        assert_eq!(p::less_equal_mask(p::Raw(xs), p::Raw(ys)), le.0);
        assert!(x.all_finite());
        assert!(!y.all_finite());
        assert!(!F4::new([0.0, 0.0, f64::INFINITY, 0.0]).all_finite());
    }
}
