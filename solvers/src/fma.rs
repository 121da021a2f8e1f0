//! The negated multiply-add `c - a b` of the banded sweeps ([`crate::bordered`],
//! [`crate::profile`], [`crate::twisted`], [`crate::csym`]), rounded twice ([`Separate`]) or
//! fused ([`Fused`]), with packed two-lane forms, and [`sweep_with_fma`], which picks the
//! fused copy of a kernel where the CPU has FMA.

/// `c - a b`, rounded twice or, where the CPU has it, fused into one multiply-add.
pub(crate) trait NegMulAdd {
    fn nma(a: f64, b: f64, c: f64) -> f64;

    /// `c - a b` on both lanes of a pair, with the same rounding as `nma`. On x86-64 as one
    /// packed instruction: LLVM did not pack the complex sweeps of [`crate::csym`] by itself.
    #[inline(always)]
    fn nma2(a: f64, b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        [Self::nma(a, b[0], c[0]), Self::nma(a, b[1], c[1])]
    }

    /// `c - a b` lane by lane, for the two chains of [`crate::twisted`].
    #[inline(always)]
    fn nma_pp(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        [Self::nma(a[0], b[0], c[0]), Self::nma(a[1], b[1], c[1])]
    }

    /// `a b` lane by lane.
    #[inline(always)]
    fn mul_pp(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] * b[0], a[1] * b[1]]
    }
}

#[cfg(target_arch = "x86_64")]
mod packed {
    use std::arch::x86_64::{__m128d, _mm_set1_pd};
    #[inline(always)]
    pub fn to(v: [f64; 2]) -> __m128d {
        // SAFETY: both are two f64 in the same layout.
        unsafe { std::mem::transmute::<[f64; 2], __m128d>(v) }
    }
    #[inline(always)]
    pub fn from(v: __m128d) -> [f64; 2] {
        // SAFETY: as above.
        unsafe { std::mem::transmute::<__m128d, [f64; 2]>(v) }
    }
    #[inline(always)]
    pub fn splat(a: f64) -> __m128d {
        // SAFETY: SSE2 is part of x86-64.
        unsafe { _mm_set1_pd(a) }
    }
}

pub(crate) struct Separate;
impl NegMulAdd for Separate {
    #[inline(always)]
    fn nma(a: f64, b: f64, c: f64) -> f64 {
        c - a * b
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn nma2(a: f64, b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::{_mm_mul_pd, _mm_sub_pd};
        // SAFETY: SSE2 is part of x86-64.
        let r = unsafe { _mm_sub_pd(packed::to(c), _mm_mul_pd(packed::splat(a), packed::to(b))) };
        packed::from(r)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn nma_pp(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::{_mm_mul_pd, _mm_sub_pd};
        // SAFETY: SSE2 is part of x86-64.
        let r = unsafe { _mm_sub_pd(packed::to(c), _mm_mul_pd(packed::to(a), packed::to(b))) };
        packed::from(r)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn mul_pp(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::_mm_mul_pd;
        // SAFETY: SSE2 is part of x86-64.
        packed::from(unsafe { _mm_mul_pd(packed::to(a), packed::to(b)) })
    }
}

pub(crate) struct Fused;
impl NegMulAdd for Fused {
    #[inline(always)]
    fn nma(a: f64, b: f64, c: f64) -> f64 {
        (-a).mul_add(b, c)
    }

    // Only ever inlined into the copies compiled with FMA (`sweep_with_fma`,
    // `csym::CsymBordered::solve_fma`), which check the CPU first.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn nma2(a: f64, b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::_mm_fnmadd_pd;
        // SAFETY: callers run on a CPU with FMA (see above).
        let r = unsafe { _mm_fnmadd_pd(packed::splat(a), packed::to(b), packed::to(c)) };
        packed::from(r)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn nma_pp(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::_mm_fnmadd_pd;
        // SAFETY: as above.
        let r = unsafe { _mm_fnmadd_pd(packed::to(a), packed::to(b), packed::to(c)) };
        packed::from(r)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn mul_pp(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        use std::arch::x86_64::_mm_mul_pd;
        // SAFETY: SSE2 is part of x86-64.
        packed::from(unsafe { _mm_mul_pd(packed::to(a), packed::to(b)) })
    }
}

/// Runs `kernel::<C, A>(n, lu, b)` with the fused multiply-add where the CPU has one. The
/// binary stays baseline x86-64: on x86-64 a copy of the kernel compiled with FMA is picked
/// at run time, and its results differ from the portable copy's in the last bits only.
macro_rules! sweep_with_fma {
    ($kernel:ident::<$c:ident>($n:expr, $lu:expr, $b:expr)) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "fma")]
            unsafe fn with_fma<const C: usize>(n: usize, lu: &[f64], b: &mut [f64]) {
                $kernel::<C, $crate::fma::Fused>(n, lu, b)
            }
            if std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has FMA, as just checked.
                return unsafe { with_fma::<$c>($n, $lu, $b) };
            }
        }
        #[cfg(target_arch = "aarch64")]
        return $kernel::<$c, $crate::fma::Fused>($n, $lu, $b);
        #[allow(unreachable_code)]
        $kernel::<$c, $crate::fma::Separate>($n, $lu, $b)
    }};
}
pub(crate) use sweep_with_fma;
