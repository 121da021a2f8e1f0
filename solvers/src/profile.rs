//! The block-tridiagonal profile of a banded LU, for the bordered solver's sweeps.
//!
//! The step matrices are block tridiagonal: a beam node's unknowns (2 under Newmark, 4 with
//! both collocation stages interleaved) couple only to their own node and the two beside
//! it. With blocks of `p` rows the half-bandwidth is `kd = 2 p - 1`, but row `i` of the
//! matrix reaches back only `p + i % p` columns and forward `kd - i % p`. An LU without
//! pivoting keeps that profile, so the rest of the band holds exact zeros: 6 of the 28
//! entries of `L` per block of 4 rows, and 1 of 6 per block of 2.
//!
//! `compact` packs the factors of [`crate::bordered`]'s band layout into the profile in
//! place, and `solve` runs both sweeps over it, so that they stream and multiply that share
//! less. Dropping a product with an exact zero changes no rounding, so the solution is
//! bitwise that of the band kernels.
//!
//! Layout, for `n` rows (a multiple of `p`):
//! - `L`: row `i = g p + r` holds its `p + r` entries, farthest first, at
//!   `g SL + r p + r (r - 1) / 2`, with `SL = p^2 + p (p - 1) / 2`;
//! - then `[1/D | U1]`: row `i` holds `1/D` and its `kd - r` entries, nearest first, at
//!   `n / p SL + g SU + r (kd + 1) - r (r - 1) / 2`, with `SU = 2 p^2 - p (p - 1) / 2`.
//!
//! Entries that would fall outside the matrix, in the first and last rows, are stored as
//! the zeros the band layout holds there.

use crate::fma::{sweep_with_fma, NegMulAdd};

/// The block size `p` if the band factors `lu` (in the layout of [`crate::bordered`], half-
/// bandwidth `kd`) have the block-tridiagonal profile: `kd = 2 p - 1`, `n` a multiple of `p`
/// and exact zeros outside the profile. `None` otherwise, and for matrices too small for
/// the unrolled kernels.
pub(crate) fn block_size(n: usize, kd: usize, lu: &[f64]) -> Option<usize> {
    if !matches!(kd, 3 | 7) {
        return None;
    }
    let p = kd.div_ceil(2);
    if !n.is_multiple_of(p) || n < 4 * p {
        return None;
    }
    let (l, u) = lu.split_at(n * kd);
    for i in 0..n {
        let r = i % p;
        // L's row holds columns i - kd .. i - 1; the first p - 1 - r are outside the profile.
        if l[i * kd..i * kd + (p - 1 - r)].iter().any(|&v| v != 0.0) {
            return None;
        }
        // [1/D | U1]'s row holds columns i .. i + kd; the last r are outside it.
        let row = &u[i * (kd + 1)..(i + 1) * (kd + 1)];
        if row[kd + 1 - r..].iter().any(|&v| v != 0.0) {
            return None;
        }
    }
    Some(p)
}

/// Packs band factors into the profile of blocks of `p` rows, in place, and truncates `lu`.
/// Every entry moves towards the front, so copying in increasing order is safe.
pub(crate) fn compact(n: usize, kd: usize, p: usize, lu: &mut Vec<f64>) {
    let mut w = 0;
    for i in 0..n {
        let len = p + i % p;
        let src = i * kd + (kd - len);
        lu.copy_within(src..src + len, w);
        w += len;
    }
    for i in 0..n {
        let len = 1 + kd - i % p;
        let src = n * kd + i * (kd + 1);
        lu.copy_within(src..src + len, w);
        w += len;
    }
    lu.truncate(w);
}

/// Solves `L D U1 x = b` in place with compacted factors of blocks of `p` rows.
pub(crate) fn solve(n: usize, p: usize, lu: &[f64], b: &mut [f64]) {
    match p {
        2 => solve_fixed::<4>(n, lu, b),
        4 => solve_fixed::<8>(n, lu, b),
        _ => unreachable!("block_size admits blocks of 2 and 4"),
    }
}

fn solve_fixed<const R: usize>(n: usize, lu: &[f64], b: &mut [f64]) {
    sweep_with_fma!(kernel::<R>(n, lu, b))
}

/// Sizes of a group of `p` rows in `L` and in `[1/D | U1]`, and the offset of row `r` in each.
const fn group(p: usize) -> (usize, usize) {
    (p * p + p * (p - 1) / 2, 2 * p * p - p * (p - 1) / 2)
}

const fn l_offset(p: usize, r: usize) -> usize {
    r * p + r * r.saturating_sub(1) / 2
}

const fn u_offset(p: usize, r: usize) -> usize {
    r * 2 * p - r * r.saturating_sub(1) / 2
}

// The band kernel's scheme (see `bordered::band_solve_kernel`) on the profile: the newest
// unknown last, so that one multiply-add per row sits on the serial chain, and the recent
// unknowns in a ring of R = 2 p slots. R is a multiple of p, so in a block of R rows every
// row's profile, offsets and ring slots are fixed: each row is its own instance of
// `forward_row` or `backward_row`, whose indices are all constants, and the ring stays in
// registers. (As one loop over the rows, LLVM did not unroll the 8-row blocks, and the step
// took twice the instructions.) Rows outside the matrix read the ring's initial zeros
// against the factors' stored zeros.
#[inline(always)]
fn kernel<const R: usize, A: NegMulAdd>(n: usize, lu: &[f64], b: &mut [f64]) {
    let p = R / 2;
    let kd = R - 1;
    let (sl, su) = group(p);
    let (l, u) = lu.split_at(n / p * sl);
    let full = n / R * R;
    // Every row of a block, as a constant.
    macro_rules! block_rows {
        ($row:ident($f:expr, $x:expr, $w:expr), $($t:literal)*) => {
            $( $row::<$t, R, A>($f, $x, $w); )*
        };
    }
    // Forward: x[j] in slot j % R.
    let mut win = [0.0; R];
    for (lb, bb) in l.chunks_exact(2 * sl).zip(b[..full].chunks_exact_mut(R)) {
        if R == 4 {
            block_rows!(forward_row(lb, bb, &mut win), 0 1 2 3);
        } else {
            block_rows!(forward_row(lb, bb, &mut win), 0 1 2 3 4 5 6 7);
        }
    }
    for i in full..n {
        let r = i % p;
        let len = p + r;
        let lr = &l[i / p * sl + l_offset(p, r)..][..len];
        let mut s = b[i];
        for (k, &lk) in lr.iter().enumerate() {
            s = A::nma(lk, b[i - len + k], s);
        }
        b[i] = s;
    }
    // Backward, from the bottom in blocks of R rows: x[j] in slot (n - 1 - j) % R.
    let top = n - full;
    let mut win = [0.0; R];
    for (lb, bb) in u[top / p * su..]
        .rchunks_exact(2 * su)
        .zip(b[top..].rchunks_exact_mut(R))
    {
        if R == 4 {
            block_rows!(backward_row(lb, bb, &mut win), 0 1 2 3);
        } else {
            block_rows!(backward_row(lb, bb, &mut win), 0 1 2 3 4 5 6 7);
        }
    }
    for i in (0..top).rev() {
        let r = i % p;
        let len = kd - r;
        let row = &u[i / p * su + u_offset(p, r)..][..=len];
        let mut s = b[i] * row[0];
        for k in (1..=len).rev() {
            s = A::nma(row[k], b[i + k], s);
        }
        b[i] = s;
    }
}

// Row T of a forward block: `p + T % p` entries of `L`, the farthest first.
#[inline(always)]
fn forward_row<const T: usize, const R: usize, A: NegMulAdd>(
    lb: &[f64],
    bb: &mut [f64],
    win: &mut [f64; R],
) {
    let p = R / 2;
    let (g, r) = (T / p, T % p);
    let len = p + r;
    let lr = &lb[g * group(p).0 + l_offset(p, r)..][..len];
    let mut s = bb[T];
    for (k, &lk) in lr.iter().enumerate() {
        s = A::nma(lk, win[(T + R - len + k) % R], s);
    }
    bb[T] = s;
    win[T] = s;
}

// Step T of a backward block, from its bottom row up: `1/D` and `kd - r` entries of `U1`,
// the farthest first.
#[inline(always)]
fn backward_row<const T: usize, const R: usize, A: NegMulAdd>(
    ub: &[f64],
    bb: &mut [f64],
    win: &mut [f64; R],
) {
    let p = R / 2;
    let row_in_block = R - 1 - T;
    let (g, r) = (row_in_block / p, row_in_block % p);
    let len = R - 1 - r;
    let row = &ub[g * group(p).1 + u_offset(p, r)..][..=len];
    let mut s = bb[row_in_block] * row[0];
    // An exclusive range: LLVM unrolls it, where it left `(1..=len).rev()` a loop.
    for j in 0..len {
        let k = len - j;
        s = A::nma(row[k], win[(T + R - k) % R], s);
    }
    bb[row_in_block] = s;
    win[T] = s;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bordered::BorderedBand;

    // A diagonally dominant block-tridiagonal matrix with blocks of p rows, as triplets.
    fn block_tridiagonal(n: usize, p: usize) -> Vec<(usize, usize, f64)> {
        let mut t = Vec::new();
        for i in 0..n {
            let (lo, hi) = (i / p * p, i / p * p + p);
            for j in lo.saturating_sub(p)..(hi + p).min(n) {
                let v = if i == j {
                    20.0 + (i % 5) as f64
                } else {
                    ((3 * i + 7 * j) % 11) as f64 / 11.0 - 0.45
                };
                t.push((i, j, v));
            }
        }
        t
    }

    #[test]
    fn offsets_tile_the_groups() {
        for p in [2, 4] {
            let kd = 2 * p - 1;
            let (sl, su) = group(p);
            assert_eq!(l_offset(p, p - 1) + (2 * p - 1), sl);
            assert_eq!(u_offset(p, p - 1) + (1 + kd - (p - 1)), su);
        }
    }

    // The profile kernels against the band kernels and against a dense solve, for blocks
    // of 2 and 4, with n both a multiple of 2 p and not.
    #[test]
    fn profile_solve_is_the_band_solve_to_the_bit() {
        for (p, n) in [
            (2, 8),
            (2, 10),
            (2, 30),
            (4, 16),
            (4, 20),
            (4, 44),
            (4, 260),
        ] {
            let kd = 2 * p - 1;
            let t = block_tridiagonal(n, p);
            let band = BorderedBand::from_triplets_in_profile(n, 0, kd, &t).unwrap();
            assert_eq!(band.block_size(), Some(p), "p {p}, n {n}");
            let mut plain = BorderedBand::from_triplets_in_band_layout(n, 0, kd, &t).unwrap();
            assert_eq!(plain.block_size(), None);
            let rhs: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
            let (mut x, mut y) = (rhs.clone(), rhs.clone());
            band.clone().solve_in_place(&mut x);
            plain.solve_in_place(&mut y);
            assert_eq!(x, y, "p {p}, n {n}");
            // And it solves the system.
            for i in 0..n {
                let ax: f64 = t.iter().filter(|e| e.0 == i).map(|e| e.2 * x[e.1]).sum();
                assert!((ax - rhs[i]).abs() < 1e-13, "p {p}, n {n}, row {i}");
            }
        }
    }

    // With a border too: its columns of W go through the same sweeps.
    #[test]
    fn bordered_profile_solve_is_the_band_solve_to_the_bit() {
        let (p, n, m) = (4, 40, 2);
        let mut t = block_tridiagonal(n, p);
        for i in 0..n {
            t.push((i, n, 0.1 * (i as f64).cos()));
            t.push((n + 1, i, 0.2 * (i as f64).sin()));
        }
        t.extend([(n, n, 5.0), (n + 1, n + 1, 4.0), (n, n + 1, 0.3)]);
        let mut a = BorderedBand::from_triplets(n, m, 2 * p - 1, &t).unwrap();
        let mut b = BorderedBand::from_triplets_in_band_layout(n, m, 2 * p - 1, &t).unwrap();
        assert_eq!((a.block_size(), b.block_size()), (Some(p), None));
        let rhs: Vec<f64> = (0..n + m).map(|i| 1.0 + (0.7 * i as f64).cos()).collect();
        let (mut x, mut y) = (rhs.clone(), rhs);
        a.solve_in_place(&mut x);
        b.solve_in_place(&mut y);
        assert_eq!(x, y);
    }

    // A full band keeps the band layout.
    #[test]
    fn a_full_band_is_not_a_profile() {
        let n = 16;
        let t: Vec<_> = (0..n)
            .flat_map(|i: usize| {
                (i.saturating_sub(3)..(i + 4).min(n))
                    .map(move |j| (i, j, if i == j { 10.0 } else { 0.5 }))
            })
            .collect();
        let band = BorderedBand::from_triplets(n, 0, 3, &t).unwrap();
        assert_eq!(band.block_size(), None);
    }
}
