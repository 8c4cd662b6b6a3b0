//! The NEES of several errors at once against the one-at-a-time function.

use nalgebra::{SMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use sins_ukf::consistency::{nees_nested, nees_nested_lanes};

const N: usize = 6;
const L: usize = 8;

/// A random SPD matrix `A Aᵀ + 0.1 I` (scaled by `10^s`) and a random error.
fn draw(rng: &mut ChaCha12Rng, s: i32) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| n());
    let e = SVector::<f64, N>::from_fn(|_, _| n()) * 10f64.powi(s);
    let p = (a * a.transpose() + SMatrix::identity() * 0.1) * 10f64.powi(2 * s);
    (e, p)
}

fn same(a: Option<f64>, b: Option<f64>) -> bool {
    a.map(f64::to_bits) == b.map(f64::to_bits)
}

#[test]
fn every_lane_is_the_one_at_a_time_nees_bit_for_bit() {
    let mut rng = ChaCha12Rng::seed_from_u64(7);
    for trial in 0..200 {
        let mut e = [SVector::zeros(); L];
        let mut p = [SMatrix::zeros(); L];
        for j in 0..L {
            (e[j], p[j]) = draw(&mut rng, (trial % 7) - 3);
        }
        // Lanes that fail: a pivot that is not positive (before and after the
        // leading block), a NaN, an infinity.
        if trial % 3 == 0 {
            p[1][(1, 1)] = -1.0;
            p[4][(4, 4)] = -p[4][(4, 4)];
            p[6][(5, 2)] = f64::NAN;
            p[6][(2, 5)] = f64::NAN;
            p[7][(0, 0)] = f64::INFINITY;
        }
        for k in [0, 1, 3, 6, 7] {
            let all = nees_nested_lanes(&e, &p, k);
            for j in 0..L {
                let one = nees_nested(&e[j], &p[j], k);
                assert!(
                    same(all[j].0, one.0) && same(all[j].1, one.1),
                    "trial {trial}, k = {k}, lane {j}: {:?} against {one:?}",
                    all[j]
                );
            }
        }
        if trial % 3 == 0 {
            let all = nees_nested_lanes(&e, &p, 3);
            assert_eq!(all[1], (None, None));
            assert!(all[4].0.is_some() && all[4].1.is_none());
            assert!(all[0].0.is_some() && all[0].1.is_some());
        }
    }
}
