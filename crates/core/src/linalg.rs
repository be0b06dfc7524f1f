//! Small dense linear algebra on fixed-size matrices, without the typenum
//! bounds nalgebra's decompositions need for a generic `N`.

use nalgebra::{SMatrix, SVector};

use crate::real::Real;

/// Solves `A·x = b` by Gaussian elimination with partial pivoting. Returns
/// `None` when a pivot is at or below `tol·max|A|` (singular to working
/// precision). Allocation-free; `O(N³)`.
pub fn solve<T: Real, const N: usize>(
    a: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
    tol: T,
) -> Option<SVector<T, N>> {
    let mut m = *a;
    let mut x = *b;
    let threshold = m.amax() * tol;
    if !(threshold >= T::zero()) {
        return None;
    }
    for k in 0..N {
        // pivot row
        let mut p = k;
        let mut best = m[(k, k)].abs();
        for r in (k + 1)..N {
            let v = m[(r, k)].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > threshold) {
            return None;
        }
        if p != k {
            m.swap_rows(k, p);
            x.swap_rows(k, p);
        }
        let pivot = m[(k, k)];
        for r in (k + 1)..N {
            let f = m[(r, k)] / pivot;
            if f != T::zero() {
                for col in k..N {
                    let v = m[(k, col)];
                    m[(r, col)] -= f * v;
                }
                let v = x[k];
                x[r] -= f * v;
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = x[k];
        for col in (k + 1)..N {
            s -= m[(k, col)] * x[col];
        }
        x[k] = s / m[(k, k)];
    }
    Some(x)
}

/// `J⁻¹·b`; when `J` is singular, the damped least-squares solution
/// `Jᵀ(JJᵀ + λ²I)⁻¹·b`. Returns the solution and whether `J` was singular.
pub fn solve_damped<T: Real, const N: usize>(
    j: &SMatrix<T, N, N>,
    b: &SVector<T, N>,
    lambda: T,
) -> (SVector<T, N>, bool) {
    let tol = T::default_epsilon().sqrt();
    if let Some(x) = solve(j, b, tol) {
        return (x, false);
    }
    let jjt = j * j.transpose() + SMatrix::<T, N, N>::identity() * (lambda * lambda);
    match solve(&jjt, b, T::default_epsilon()) {
        Some(y) => (j.transpose() * y, true),
        None => (SVector::zeros(), true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solves_with_pivoting() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let got = solve(&a, &(a * x), 1e-12).unwrap();
        assert!((got - x).norm() < 1e-12);
    }

    #[test]
    fn detects_singular() {
        let a = Matrix3::<f64>::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert!(solve(&a, &Vector3::new(1.0, 1.0, 1.0), 1e-10).is_none());
        let (x, singular) = solve_damped(&a, &Vector3::new(1.0, 1.0, 1.0), 1e-2);
        assert!(singular && x.iter().all(|v| v.is_finite()));
    }
}
