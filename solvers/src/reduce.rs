//! Sums whose additions do not form one serial chain.
//!
//! A sum accumulated in one variable waits a floating-point add latency (about 4 cycles)
//! per term, whatever the width of the machine: at N = 4096 each such dot product over the
//! beam's DOFs would take about 11 us (8,194 terms at 4 cycles), as long as the triangular
//! sweeps of a whole step. Several
//! accumulators, combined at the end, let the terms overlap. The order of the additions
//! is fixed by the length alone, so results stay reproducible run to run; they differ from
//! a left-to-right sum in the last bits only.

/// Accumulators of [`dot`]: 8 lanes keep four 2-wide vector adds in flight on baseline
/// x86-64 (the latency of one add covers the issue of the others).
const DOT_LANES: usize = 8;

/// Accumulators of [`sum_terms`], whose terms are whole row computations.
const TERM_LANES: usize = 4;

/// `sum_i a_i b_i` over the common length.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; DOT_LANES];
    let (ca, cb) = (a.chunks_exact(DOT_LANES), b.chunks_exact(DOT_LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..DOT_LANES {
            acc[k] += x[k] * y[k];
        }
    }
    combine(&acc) + tail
}

/// `[sum_{i even} a_i b_i, sum_{i odd} a_i b_i]`, with the accumulators of [`dot`]: two dot
/// products whose terms interleave cost the passes of one.
#[inline]
pub fn dot_even_odd(a: &[f64], b: &[f64]) -> [f64; 2] {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; DOT_LANES];
    let (ca, cb) = (a.chunks_exact(DOT_LANES), b.chunks_exact(DOT_LANES));
    let mut tail = [0.0; 2];
    let start = n - ca.remainder().len();
    for (i, (x, y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
        tail[(start + i) % 2] += x * y;
    }
    for (x, y) in ca.zip(cb) {
        for k in 0..DOT_LANES {
            acc[k] += x[k] * y[k];
        }
    }
    // DOT_LANES is even, so lane k holds the terms of parity k % 2.
    let even: [f64; DOT_LANES / 2] = std::array::from_fn(|k| acc[2 * k]);
    let odd: [f64; DOT_LANES / 2] = std::array::from_fn(|k| acc[2 * k + 1]);
    [combine(&even) + tail[0], combine(&odd) + tail[1]]
}

/// `sum_{i < n} term(i)`, each component of the `K`-vector separately, with the terms
/// spread over 4 accumulators. For short per-row terms (a band's rows) that would
/// otherwise wait on one accumulator. Terms with long arithmetic of their own (a beam
/// element's energy) do not need it: there the add is off the critical path, and a
/// plain loop is cheaper.
#[inline(always)]
pub fn sum_terms<const K: usize>(n: usize, mut term: impl FnMut(usize) -> [f64; K]) -> [f64; K] {
    let mut acc = [[0.0; K]; TERM_LANES];
    let full = n - n % TERM_LANES;
    for base in (0..full).step_by(TERM_LANES) {
        for (lane, a) in acc.iter_mut().enumerate() {
            let t = term(base + lane);
            for k in 0..K {
                a[k] += t[k];
            }
        }
    }
    let mut out = [0.0; K];
    for k in 0..K {
        let lanes: [f64; TERM_LANES] = std::array::from_fn(|l| acc[l][k]);
        out[k] = combine(&lanes);
    }
    for i in full..n {
        let t = term(i);
        for k in 0..K {
            out[k] += t[k];
        }
    }
    out
}

// Pairwise, so that the lanes' round-off stays balanced.
#[inline(always)]
fn combine<const L: usize>(lanes: &[f64; L]) -> f64 {
    let mut v = *lanes;
    let mut w = L;
    while w > 1 {
        let half = w / 2;
        for k in 0..half {
            v[k] += v[k + half];
        }
        if w % 2 == 1 {
            v[0] += v[w - 1];
        }
        w = half;
    }
    v[0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        // Any summation order is within n eps sum |a_i b_i| of the exact value, so two
        // orders are within twice that of each other.
        #[test]
        fn dot_is_a_dot_product(v in proptest::collection::vec(-1.0f64..1.0, 0..100), shift in 0usize..7) {
            let n = v.len();
            let b: Vec<f64> = (0..n).map(|i| v[(i + shift) % n.max(1)] * 3.0 - 0.2).collect();
            let serial: f64 = v.iter().zip(&b).map(|(x, y)| x * y).sum();
            let bound: f64 = v.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum::<f64>()
                * 2.0 * (n as f64 + 1.0) * f64::EPSILON;
            prop_assert!((dot(&v, &b) - serial).abs() <= bound, "{} vs {serial}", dot(&v, &b));
        }

        #[test]
        fn dot_even_odd_is_two_dot_products(v in proptest::collection::vec(-1.0f64..1.0, 0..100)) {
            let b: Vec<f64> = v.iter().map(|x| 0.5 - x * x).collect();
            let part = |r: usize| -> (f64, f64) {
                let t = v.iter().zip(&b).enumerate().filter(|(i, _)| i % 2 == r);
                let s = t.clone().map(|(_, (x, y))| x * y).sum();
                (s, t.map(|(_, (x, y))| (x * y).abs()).sum::<f64>())
            };
            let got = dot_even_odd(&v, &b);
            for r in 0..2 {
                let (want, size) = part(r);
                let bound = size * 2.0 * (v.len() as f64 + 1.0) * f64::EPSILON;
                prop_assert!((got[r] - want).abs() <= bound, "parity {r}: {} vs {want}", got[r]);
            }
        }

        #[test]
        fn sum_terms_sums_each_component(n in 0usize..50) {
            let s = sum_terms(n, |i| [i as f64, 1.0, (i * i) as f64]);
            let nf = n as f64;
            // Integers below 2^53 add exactly in any order.
            prop_assert_eq!(s, [nf * (nf - 1.0) / 2.0, nf, (nf - 1.0) * nf * (2.0 * nf - 1.0) / 6.0]);
        }
    }

    #[test]
    fn combine_adds_every_lane() {
        assert_eq!(
            combine(&[1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0]),
            255.0
        );
        assert_eq!(combine(&[1.0, 2.0, 4.0]), 7.0);
        assert_eq!(combine(&[5.0]), 5.0);
    }
}
