//! The R factor of nalgebra's Householder QR, bit for bit, in vector registers.
//!
//! [`super::rms::RmsForms`] factors one tall N × (J+1) matrix per wrench component, and
//! every figure the solver and the certificate derive from it depends on the last bits of
//! R, so R must stay the one `nalgebra::linalg::QR::new(m).r()` gives. nalgebra's code
//! is compiled for the baseline x86-64 (two f64 lanes); this is the same algorithm, the
//! same operations in the same order on each element (its eight-accumulator dot product,
//! its two divisions of each axis, its sign-scaled reflections), compiled a second time
//! for AVX2 (four lanes) and chosen at run time. Rust never fuses a multiply and an add,
//! so the wider lanes compute the very same numbers; the tests compare both bit for bit.

use nalgebra::DMatrix;

/// nalgebra's `dotx` for real columns: eight strided accumulators over the rows, summed
/// pairwise into a zero, then the tail one by one.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    for (x, y) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    let tail = n - n % 8;
    for (x, y) in a[tail..].iter().zip(&b[tail..]) {
        res += x * y;
    }
    res
}

/// nalgebra's `unscale_mut`: each element divided by `s`.
#[inline(always)]
fn unscale(x: &mut [f64], s: f64) {
    for e in x {
        *e /= s;
    }
}

/// The R factor, min(rows, cols) × cols, of the column-major `rows` × `cols` matrix in
/// `data` (overwritten), as `DMatrix::from_vec(rows, cols, data).qr().r()` computes it.
pub fn householder_r(rows: usize, cols: usize, data: &mut [f64]) -> DMatrix<f64> {
    assert_eq!(data.len(), rows * cols, "a {rows} × {cols} matrix");
    let mut diag = vec![0.0; rows.min(cols)];
    reflect_all(rows, data, &mut diag);
    DMatrix::from_fn(rows.min(cols), cols, |i, j| match j.cmp(&i) {
        std::cmp::Ordering::Less => 0.0,
        std::cmp::Ordering::Equal => diag[i].abs(),
        std::cmp::Ordering::Greater => data[j * rows + i],
    })
}

/// nalgebra's `QR::new`: `clear_column_unchecked(matrix, i, 0, None)` for each column i,
/// its return value into `diag[i]`.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn reflect_all(rows: usize, data: &mut [f64], diag: &mut [f64]) {
    for (i, d) in diag.iter_mut().enumerate() {
        let (left, right) = data.split_at_mut((i + 1) * rows);
        let axis = &mut left[i * rows + i..];
        // reflection_axis_mut
        let sq_norm = 0.0 + dot(axis, axis);
        let norm = sq_norm.sqrt();
        let (modulus, sign) = if axis[0] >= 0.0 {
            (axis[0], 1.0)
        } else {
            (-axis[0], -1.0)
        };
        let signed_norm = sign * norm;
        let factor = (sq_norm + modulus * norm) * 2.0;
        axis[0] += signed_norm;
        if factor == 0.0 {
            *d = signed_norm;
            continue;
        }
        unscale(axis, factor.sqrt());
        // normalize_mut: the norm again, and a second division.
        let n = (0.0 + dot(axis, axis)).sqrt();
        unscale(axis, n);
        *d = -signed_norm;
        // Reflection::reflect_with_sign on the rows i.. of the later columns, with the
        // sign of the reflection's norm; each column y ← f·axis·1 + sign·y (axpy).
        let sign = d.signum();
        for column in right.chunks_exact_mut(rows) {
            let y = &mut column[i..];
            let m_two = sign * -2.0;
            let f = (dot(axis, y) - 0.0) * m_two;
            for (y, &a) in y.iter_mut().zip(axis.iter()) {
                *y = f * a * 1.0 + sign * *y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn nalgebra_r(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
        DMatrix::from_vec(rows, cols, data.to_vec()).qr().r()
    }

    fn assert_bits(a: &DMatrix<f64>, b: &DMatrix<f64>) {
        assert_eq!(a.shape(), b.shape());
        for (k, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "entry {k}: {x:e} against {y:e}");
        }
    }

    fn matrix(rows: usize, cols: usize) -> impl Strategy<Value = Vec<f64>> {
        // Entries of every sign and of very different sizes, exact zeros among them.
        let entry = prop_oneof![
            8 => -1e3..1e3f64,
            1 => -1e-6..1e-6f64,
            1 => Just(0.0),
            1 => Just(-0.0),
        ];
        prop::collection::vec(entry, rows * cols)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Tall, square and wide matrices, with row counts on both sides of the dot
        /// product's blocks of eight: nalgebra's R, bit for bit.
        #[test]
        fn r_is_nalgebras_bit_for_bit(
            (rows, cols, data) in (1usize..40, 1usize..7)
                .prop_flat_map(|(r, c)| (Just(r), Just(c), matrix(r, c)))
        ) {
            let mut work = data.clone();
            assert_bits(&householder_r(rows, cols, &mut work), &nalgebra_r(rows, cols, &data));
        }
    }

    /// A wrench-sized matrix whose columns nearly cancel (a balanced engine's), and one
    /// with a zero column and a column that is a multiple of another.
    #[test]
    fn large_and_degenerate_matrices_give_nalgebras_r() {
        let rows = 10_003;
        let t = |k: usize| k as f64 * 1e-4;
        let mut tall = Vec::new();
        tall.extend((0..rows).map(|k| 3.0 * (60.0 * t(k)).sin() + 0.5 * (120.0 * t(k)).cos()));
        for j in 1..5 {
            let w = j as f64;
            tall.extend((0..rows).map(|k| -0.75 * (60.0 * t(k) + 0.1 * w).sin() / w));
        }
        let mut degenerate = vec![0.0; rows];
        degenerate.extend((0..rows).map(|k| (k % 7) as f64 - 3.0));
        degenerate.extend((0..rows).map(|k| -2.5 * ((k % 7) as f64 - 3.0)));
        for (cols, data) in [(5, tall), (3, degenerate)] {
            let mut work = data.clone();
            let r = householder_r(rows, cols, &mut work);
            assert_bits(&r, &nalgebra_r(rows, cols, &data));
            // And R is a factor: |R e_j| is the norm of column j.
            for j in 0..cols {
                let column = &data[j * rows..(j + 1) * rows];
                let norm = column.iter().map(|x| x * x).sum::<f64>().sqrt();
                let r_norm = r.column(j).norm();
                assert!((r_norm - norm).abs() <= 1e-12 * norm.max(1.0), "column {j}");
            }
        }
    }
}
