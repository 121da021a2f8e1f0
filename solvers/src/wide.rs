//! Streaming loops compiled for AVX2 where the CPU has it.
//!
//! The binary is built for baseline x86-64, whose vectors hold two `f64`. Loops that stream
//! over the DOF vectors (the Newmark predictor and corrector, the bordered solve's border
//! products) vectorize four wide once AVX2 is enabled. [`wide`] runs a closure through a copy
//! compiled with AVX2 and FMA, chosen at run time; the closure is inlined into that copy, so
//! its loops are vectorized with the wider registers (the closure needs `#[inline(always)]`:
//! left out of line, it is compiled for the baseline). Neither Rust nor LLVM fuses a product
//! and a sum into one multiply-add unless asked, so both copies round alike and give the
//! same results to the bit.

/// Whether the CPU has AVX2 and FMA (checked once, then cached by `std`).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Runs `f`, compiled with AVX2 and FMA if the CPU has them (see the module overview).
#[inline(always)]
pub fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA, as just checked.
            return unsafe { with_avx2(f) };
        }
    }
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_loops_round_as_the_portable_ones() {
        let x: Vec<f64> = (0..1001).map(|i| (0.37 * i as f64).sin()).collect();
        let y: Vec<f64> = (0..1001).map(|i| (1.3 * i as f64).cos()).collect();
        let body = |out: &mut Vec<f64>| {
            for ((o, a), b) in out.iter_mut().zip(&x).zip(&y) {
                *o = a * 0.3 + b * 1.7 - a * b;
            }
        };
        let (mut p, mut w) = (vec![0.0; 1001], vec![0.0; 1001]);
        body(&mut p);
        wide(|| body(&mut w));
        assert_eq!(p, w);
    }
}
