use super::*;
use crate::fma::{Fused, Separate};
use crate::sparse::SparseLu;
use proptest::prelude::*;

proptest! {
    #[test]
    fn agrees_with_sparse_lu(seed in proptest::collection::vec(-1.0f64..1.0, 200), n in 1usize..30, m in 1usize..9) {
        let kd = 3;
        let mut e = Vec::new();
        let mut s = seed.iter().cycle();
        for i in 0..n {
            e.push((i, i, 8.0 + s.next().unwrap()));
            for j in i + 1..(i + kd + 1).min(n) {
                // Not symmetric: the Gauss-Legendre stage blocks are not either.
                let v = 0.5 * s.next().unwrap();
                e.push((i, j, v));
                e.push((j, i, v + 0.3 * s.next().unwrap()));
            }
            for k in 0..m {
                e.push((i, n + k, *s.next().unwrap()));
                e.push((n + k, i, *s.next().unwrap()));
            }
        }
        for k in 0..m {
            e.push((n + k, n + k, 5.0 + s.next().unwrap()));
        }
        let rhs: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.7).cos()).collect();
        let mut a = rhs.clone();
        let mut b = rhs.clone();
        SparseLu::from_triplets(n + m, &e).unwrap().solve_in_place(&mut a);
        BorderedBand::from_triplets(n, m, kd, &e).unwrap().solve_in_place(&mut b);
        for i in 0..n + m {
            prop_assert!((a[i] - b[i]).abs() < 1e-10 * (1.0 + a[i].abs()), "{i}: {} vs {}", a[i], b[i]);
        }
    }
}

proptest! {
    // Bands of 2 x 2 blocks, as the Newmark steps' (unsymmetric here), with a border:
    // the twisted factorization against faer's LU. `hub`: only the first border unknown
    // couples to the band, as the Newmark steps' hub does, and the border is folded into
    // the sweeps.
    #[test]
    fn twisted_agrees_with_sparse_lu(seed in proptest::collection::vec(-1.0f64..1.0, 200), g in 3usize..30, m in 0usize..4,
                                     hub in any::<bool>()) {
        let n = 2 * g;
        let mut e = Vec::new();
        let mut s = seed.iter().cycle();
        for i in 0..n {
            e.push((i, i, 8.0 + s.next().unwrap()));
            for j in i + 1..n.min(2 * (i / 2) + 4) {
                e.push((i, j, 0.5 * s.next().unwrap()));
                e.push((j, i, 0.5 * s.next().unwrap()));
            }
            for k in 0..if hub { m.min(1) } else { m } {
                e.push((i, n + k, *s.next().unwrap()));
                e.push((n + k, i, *s.next().unwrap()));
            }
        }
        for k in 0..m {
            for l in 0..m {
                e.push((n + k, n + l, if k == l { 5.0 } else { 0.0 } + s.next().unwrap()));
            }
        }
        let rhs: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.7).cos()).collect();
        let (mut a, mut b) = (rhs.clone(), rhs);
        SparseLu::from_triplets(n + m, &e).unwrap().solve_in_place(&mut a);
        let mut band = BorderedBand::from_triplets(n, m, 3, &e).unwrap();
        prop_assert!(band.is_twisted());
        prop_assert_eq!(band.folded.is_some(), m == 1 || (hub && m > 0));
        band.solve_in_place(&mut b);
        for i in 0..n + m {
            prop_assert!((a[i] - b[i]).abs() < 1e-12 * (1.0 + a[i].abs()), "{i}: {} vs {}", a[i], b[i]);
        }
    }
}

// Two border rows on the even and on the odd columns (the collocation stages' hub rows)
// are merged into one pass, in either order, and the solve agrees with faer's LU.
#[test]
fn border_rows_of_opposite_parity_are_merged() {
    let (n, m, kd) = (24, 3, 7);
    for swap in [false, true] {
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i, 9.0 + (i % 3) as f64));
            for j in i + 1..(i + kd + 1).min(n) {
                e.push((i, j, 0.3 / (j - i) as f64));
                e.push((j, i, -0.2 / (j - i) as f64));
            }
            e.push((i, n, 0.1 * (i as f64).sin()));
            let (even, odd) = if swap { (n + 1, n) } else { (n, n + 1) };
            e.push((
                if i % 2 == 0 { even } else { odd },
                i,
                0.2 * (i as f64).cos(),
            ));
        }
        for k in 0..m {
            e.push((n + k, n + k, 4.0 + k as f64));
        }
        let lu = BorderedBand::from_triplets(n, m, kd, &e).unwrap();
        assert!(lu.f_parity, "swap {swap}");
        let rhs: Vec<f64> = (0..n + m).map(|i| (0.7 * i as f64).cos()).collect();
        let (mut a, mut b) = (rhs.clone(), rhs);
        SparseLu::from_triplets(n + m, &e)
            .unwrap()
            .solve_in_place(&mut a);
        lu.clone().solve_in_place(&mut b);
        for i in 0..n + m {
            assert!(
                (a[i] - b[i]).abs() < 1e-12 * (1.0 + a[i].abs()),
                "{i}: {} vs {}",
                a[i],
                b[i]
            );
        }
    }
}

#[test]
fn fixed_width_kernels_equal_the_generic_one() {
    for kd in [3usize, 7] {
        for n in [1usize, 5, 2 * kd + 1, 2 * kd + 2, 40] {
            let w1 = 2 * kd + 1;
            let lu: Vec<f64> = (0..n * w1)
                .map(|i| {
                    if i % w1 == kd {
                        3.0 + (i % 5) as f64
                    } else {
                        ((i * 37) % 11) as f64 / 11.0 - 0.5
                    }
                })
                .collect();
            let lu = split_factors(n, kd, &lu);
            let b0: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let mut b = b0.clone();
            band_solve_generic(n, kd, &lu, &mut b);
            // The dispatched kernel and, where the window fits, both arithmetic
            // variants (fused multiply-add is emulated in software without FMA).
            type Kernel = fn(usize, &[f64], &mut [f64]);
            let mut variants: Vec<(&str, Kernel)> = vec![("dispatched", |n, lu, x| {
                band_solve(n, (lu.len() / n - 1) / 2, lu, x)
            })];
            if n >= 2 * kd + 2 {
                if kd == 3 {
                    variants.push(("separate", band_solve_kernel::<3, Separate>));
                    variants.push(("fused", band_solve_kernel::<3, Fused>));
                } else {
                    variants.push(("separate", band_solve_kernel::<7, Separate>));
                    variants.push(("fused", band_solve_kernel::<7, Fused>));
                }
            }
            for (name, solve) in variants {
                let mut a = b0.clone();
                solve(n, &lu, &mut a);
                for i in 0..n {
                    assert!(
                        (a[i] - b[i]).abs() <= 1e-12 * (1.0 + b[i].abs()),
                        "{name}: kd {kd} n {n} i {i}: {} vs {}",
                        a[i],
                        b[i]
                    );
                }
            }
        }
    }
}

#[test]
fn zero_pivot_is_refused() {
    let e = vec![
        (0, 0, 0.0),
        (0, 1, 1.0),
        (1, 0, 1.0),
        (1, 1, 1.0),
        (2, 2, 1.0),
    ];
    let err = BorderedBand::from_triplets(2, 1, 3, &e).unwrap_err();
    assert!(err.to_string().contains("pivot"), "{err}");
}
