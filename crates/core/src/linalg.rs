//! Small dense linear algebra on fixed-size matrices, without the typenum
//! bounds nalgebra's decompositions need for a generic `N`.

use nalgebra::{SMatrix, SVector};

use crate::real::Real;

/// `m[(r, c)]`, zero outside `m`. For the loops over `0..N` (or a checked
/// `n <= N`) of this crate's fixed-size algorithms, where the index is always
/// inside but its bound is a run-time loop variable the compiler cannot see:
/// a defined value instead of a panic, at the cost of the same bounds check.
#[inline(always)]
pub(crate) fn at<T: Real, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
    r: usize,
    c: usize,
) -> T {
    m.get((r, c)).copied().unwrap_or_else(T::zero)
}

/// Element `i` of a fixed-size vector (or matrix, column-major) read and
/// written without a panic: outside it, [`Elem::at`] is zero and the writes do
/// nothing. For the per-axis loops (`0..N`, or an axis index checked `< N` when
/// the law was made) where the index is always inside but the compiler cannot
/// see its bound; the same bounds check as `v[i]`, a defined value instead of
/// a panic.
pub(crate) trait Elem<T> {
    /// `v[i]`, zero outside `v`.
    fn at(&self, i: usize) -> T;
    /// `v[i] = x`, nothing outside `v`.
    fn put(&mut self, i: usize, x: T);
    /// `m[(r, c)]`, zero outside `m`.
    fn at2(&self, r: usize, c: usize) -> T;
    /// `m[(r, c)] = x`, nothing outside `m`.
    fn put2(&mut self, r: usize, c: usize, x: T);
}

impl<T: Real, const R: usize, const C: usize> Elem<T> for SMatrix<T, R, C> {
    #[inline(always)]
    fn at(&self, i: usize) -> T {
        self.get(i).copied().unwrap_or_else(T::zero)
    }
    #[inline(always)]
    fn put(&mut self, i: usize, x: T) {
        if let Some(e) = self.get_mut(i) {
            *e = x;
        }
    }
    #[inline(always)]
    fn at2(&self, r: usize, c: usize) -> T {
        at(self, r, c)
    }
    #[inline(always)]
    fn put2(&mut self, r: usize, c: usize, x: T) {
        put(self, r, c, x)
    }
}

impl<T: Real, const K: usize> Elem<T> for [T; K] {
    #[inline(always)]
    fn at(&self, i: usize) -> T {
        self.get(i).copied().unwrap_or_else(T::zero)
    }
    #[inline(always)]
    fn put(&mut self, i: usize, x: T) {
        if let Some(e) = self.get_mut(i) {
            *e = x;
        }
    }
    #[inline(always)]
    fn at2(&self, r: usize, _c: usize) -> T {
        self.at(r)
    }
    #[inline(always)]
    fn put2(&mut self, r: usize, _c: usize, x: T) {
        self.put(r, x)
    }
}

/// `m[(r, c)] = f(m[(r, c)])`; nothing outside `m` (see [`at`]).
#[inline(always)]
pub(crate) fn update<T: Real, const R: usize, const C: usize>(
    m: &mut SMatrix<T, R, C>,
    r: usize,
    c: usize,
    f: impl FnOnce(T) -> T,
) {
    if let Some(e) = m.get_mut((r, c)) {
        *e = f(*e);
    }
}

/// `m[(r, c)] = v`; nothing outside `m` (see [`at`]).
#[inline(always)]
pub(crate) fn put<T: Real, const R: usize, const C: usize>(
    m: &mut SMatrix<T, R, C>,
    r: usize,
    c: usize,
    v: T,
) {
    if let Some(e) = m.get_mut((r, c)) {
        *e = v;
    }
}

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
        let mut best = at(&m, k, k).abs();
        for r in (k + 1)..N {
            let v = at(&m, r, k).abs();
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
        let pivot = at(&m, k, k);
        for r in (k + 1)..N {
            let f = at(&m, r, k) / pivot;
            if f != T::zero() {
                for col in k..N {
                    let v = at(&m, k, col);
                    update(&mut m, r, col, |e| e - f * v);
                }
                let v = at(&x, k, 0);
                update(&mut x, r, 0, |e| e - f * v);
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = at(&x, k, 0);
        for col in (k + 1)..N {
            s -= at(&m, k, col) * at(&x, col, 0);
        }
        put(&mut x, k, 0, s / at(&m, k, k));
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
