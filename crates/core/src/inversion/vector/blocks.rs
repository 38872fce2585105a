//! The Newton system of the collocation (`collocation.rs`), kept piece by piece, and its
//! solution by condensing each piece onto its end values.
//!
//! Piece `k`'s equations (`R = N dim` of them: the reference dynamics at its points but the
//! first) involve its own `N + 1` nodes only: `A_k d_left + B_k d_rest = r_k`, with `d_left`
//! the correction at its first node (shared with piece `k - 1`) and `d_rest` those at the
//! others (`R` unknowns, the last node shared with piece `k + 1`). `B_k` is the collocation
//! matrix of the initial value problem on the piece, nonsingular for a piece short against the
//! dynamics (the mesh's `3 / |lambda|` bound), so `d_rest = x_k - X_k d_left` with
//! `[X_k x_k] = B_k^{-1} [A_k r_k]` (Gaussian elimination with partial pivoting, per piece).
//! The end values then satisfy the block-bidiagonal system of multiple shooting,
//! `d_{k+1} + X_k^end d_k = x_k^end` with the boundary rows (`(P + 1) dim` unknowns), solved by
//! a banded LU with partial pivoting; the interior corrections follow piece by piece. The cost
//! is about `P (N dim)^3 / 3` multiplications against the band LU's `2 P (N dim)^3` for the
//! whole system. Where a piece's `B_k` is singular, the band LU of the whole system solves it.

/// The Newton system `J d = r` of the collocation on `pieces` pieces of degree `n` for an
/// internal state of dimension `dim`: per piece the rows `[B_k | A_k | r_k]`, and the boundary
/// rows (`ns` at the start, `dim - ns` at the end).
pub(super) struct Blocks {
    dim: usize,
    n: usize,
    pieces: usize,
    ns: usize,
    /// Piece by piece, `R` rows of width `R + dim + 1`, row-major.
    data: Vec<f64>,
    /// A copy of `data` eliminated in place.
    work: Vec<f64>,
    /// The start rows (`ns x dim`, on the first node) and their right-hand sides.
    start: Vec<f64>,
    start_rhs: Vec<f64>,
    /// The end rows (`(dim - ns) x dim`, on the last node) and their right-hand sides.
    end: Vec<f64>,
    end_rhs: Vec<f64>,
}

impl Blocks {
    /// A zero system.
    pub(super) fn new(dim: usize, n: usize, pieces: usize, ns: usize) -> Self {
        let r = n * dim;
        let width = r + dim + 1;
        Self {
            dim,
            n,
            pieces,
            ns,
            data: vec![0.0; pieces * r * width],
            work: Vec::new(),
            start: vec![0.0; ns * dim],
            start_rhs: vec![0.0; ns],
            end: vec![0.0; (dim - ns) * dim],
            end_rhs: vec![0.0; dim - ns],
        }
    }

    /// Every entry to zero.
    pub(super) fn clear(&mut self) {
        self.data.fill(0.0);
        self.start_rhs.fill(0.0);
        self.end_rhs.fill(0.0);
    }

    fn rows(&self) -> usize {
        self.n * self.dim
    }

    fn width(&self) -> usize {
        self.rows() + self.dim + 1
    }

    /// The storage column of node `l` (`0..=n`) of a piece, component `c`.
    #[inline]
    fn column(&self, l: usize, c: usize) -> usize {
        if l == 0 {
            self.rows() + c
        } else {
            (l - 1) * self.dim + c
        }
    }

    /// The storage index of piece `k`'s equation `(j, c)` (`j` in `1..=n`) at column `col`.
    #[inline]
    fn index(&self, k: usize, j: usize, c: usize, col: usize) -> usize {
        let r = self.rows();
        (k * r + (j - 1) * self.dim + c) * self.width() + col
    }

    /// Add `v` to the derivative of piece `k`'s equation `(j, c)` in node `l`'s component `cc`.
    #[inline]
    pub(super) fn add(
        &mut self,
        k: usize,
        (j, c): (usize, usize),
        (l, cc): (usize, usize),
        v: f64,
    ) {
        let i = self.index(k, j, c, self.column(l, cc));
        self.data[i] += v;
    }

    /// The right-hand side of piece `k`'s equation `(j, c)`.
    #[inline]
    pub(super) fn set_rhs(&mut self, k: usize, (j, c): (usize, usize), v: f64) {
        let i = self.index(k, j, c, self.width() - 1);
        self.data[i] = v;
    }

    /// Start row `i`: coefficients on the first node and right-hand side.
    pub(super) fn set_start(&mut self, i: usize, row: impl Iterator<Item = f64>, rhs: f64) {
        let dim = self.dim;
        for (slot, v) in self.start[i * dim..(i + 1) * dim].iter_mut().zip(row) {
            *slot = v;
        }
        self.start_rhs[i] = rhs;
    }

    /// End row `i`: coefficients on the last node and right-hand side.
    pub(super) fn set_end(&mut self, i: usize, row: impl Iterator<Item = f64>, rhs: f64) {
        let dim = self.dim;
        for (slot, v) in self.end[i * dim..(i + 1) * dim].iter_mut().zip(row) {
            *slot = v;
        }
        self.end_rhs[i] = rhs;
    }

    /// The largest `|r|` of the right-hand side.
    pub(super) fn residual(&self) -> f64 {
        let w = self.width();
        let pieces = self
            .data
            .chunks(w)
            .map(|row| row[w - 1].abs())
            .fold(0.0f64, f64::max);
        self.start_rhs
            .iter()
            .chain(&self.end_rhs)
            .fold(pieces, |m, v| m.max(v.abs()))
    }

    /// The solution `d` of `J d = r`, node by node (`(pieces n + 1) dim` values); `None` for a
    /// singular system.
    pub(super) fn solve(&mut self) -> Option<Vec<f64>> {
        self.work.clear();
        self.work.extend_from_slice(&self.data);
        let (r, w, dim) = (self.rows(), self.width(), self.dim);
        let mut acc = vec![0.0; w - r];
        let condensed = self
            .work
            .chunks_mut(r * w)
            .all(|block| eliminate(block, r, w, &mut acc));
        // A piece too close to singular for its own elimination (a zero pivot, or one so
        // small that its solve overflows) is left to the band LU of the whole system.
        condensed
            .then(|| self.end_values())
            .flatten()
            .or_else(|| self.band_solve())
            .filter(|d| {
                d.len() == (self.pieces * self.n + 1) * dim && d.iter().all(|v| v.is_finite())
            })
    }

    /// The boundary rows into a system whose unknowns are node values: the start rows first
    /// (on the first node), the end rows last (on the node whose first unknown is `last`).
    fn boundary(&self, band: &mut Banded, rhs: &mut [f64], last: usize) {
        let dim = self.dim;
        for (i, (row, r)) in self.start.chunks(dim).zip(&self.start_rhs).enumerate() {
            for (c, v) in row.iter().enumerate() {
                band.set(i, c, *v);
            }
            rhs[i] = *r;
        }
        let first = rhs.len() - self.end_rhs.len();
        for (i, (row, r)) in self.end.chunks(dim).zip(&self.end_rhs).enumerate() {
            for (c, v) in row.iter().enumerate() {
                band.set(first + i, last + c, *v);
            }
            rhs[first + i] = *r;
        }
    }

    /// From the condensed pieces (`[I | X_k | x_k]` in `work`): the end values' banded system,
    /// then every node; `None` when that system is singular.
    fn end_values(&self) -> Option<Vec<f64>> {
        let (dim, n, pieces, ns) = (self.dim, self.n, self.pieces, self.ns);
        let (r, w) = (self.rows(), self.width());
        let unknowns = (pieces + 1) * dim;
        let mut band = Banded::new(unknowns, 2 * dim, 2 * dim);
        let mut rhs = vec![0.0; unknowns];
        for k in 0..pieces {
            let block = &self.work[k * r * w..(k + 1) * r * w];
            for c in 0..dim {
                let row = ns + k * dim + c;
                let local = &block[((n - 1) * dim + c) * w..((n - 1) * dim + c + 1) * w];
                band.set(row, (k + 1) * dim + c, 1.0);
                for cc in 0..dim {
                    band.set(row, k * dim + cc, local[r + cc]);
                }
                rhs[row] = local[r + dim];
            }
        }
        self.boundary(&mut band, &mut rhs, pieces * dim);
        if !band.solve(&mut rhs) || rhs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut out = Vec::with_capacity((pieces * n + 1) * dim);
        out.extend_from_slice(&rhs[..dim]);
        for k in 0..pieces {
            let block = &self.work[k * r * w..(k + 1) * r * w];
            let left = &rhs[k * dim..(k + 1) * dim];
            for l in 1..n {
                for c in 0..dim {
                    let local = &block[((l - 1) * dim + c) * w..((l - 1) * dim + c + 1) * w];
                    let v =
                        local[r + dim] - (0..dim).map(|cc| local[r + cc] * left[cc]).sum::<f64>();
                    out.push(v);
                }
            }
            out.extend_from_slice(&rhs[(k + 1) * dim..(k + 2) * dim]);
        }
        Some(out)
    }

    /// The whole system by one band LU (the fallback for a singular piece).
    fn band_solve(&self) -> Option<Vec<f64>> {
        let (dim, n, pieces, ns) = (self.dim, self.n, self.pieces, self.ns);
        let (r, w) = (self.rows(), self.width());
        let unknowns = (pieces * n + 1) * dim;
        let half = (n + 1) * dim + dim;
        let mut band = Banded::new(unknowns, half, half);
        let mut rhs = vec![0.0; unknowns];
        for k in 0..pieces {
            for j in 1..=n {
                for c in 0..dim {
                    let row = ns + (k * n + j - 1) * dim + c;
                    let local = &self.data[(k * r + (j - 1) * dim + c) * w..][..w];
                    for l in 0..=n {
                        for cc in 0..dim {
                            band.set(row, (k * n + l) * dim + cc, local[self.column(l, cc)]);
                        }
                    }
                    rhs[row] = local[w - 1];
                }
            }
        }
        self.boundary(&mut band, &mut rhs, pieces * n * dim);
        band.solve(&mut rhs).then_some(rhs)
    }
}

/// Gaussian elimination with partial pivoting of the `r x r` block `B` of the row-major rows
/// `[B | rest]` (width `w`), then back substitution: `rest <- B^{-1} rest`. `false` for a zero
/// pivot.
fn eliminate(block: &mut [f64], r: usize, w: usize, acc: &mut [f64]) -> bool {
    for col in 0..r {
        let mut piv = col;
        let mut best = block[col * w + col].abs();
        for row in col + 1..r {
            let v = block[row * w + col].abs();
            if v > best {
                best = v;
                piv = row;
            }
        }
        if !(best.is_finite() && best > 0.0) {
            return false;
        }
        if piv != col {
            for j in col..w {
                block.swap(col * w + j, piv * w + j);
            }
        }
        let (head, tail) = block.split_at_mut((col + 1) * w);
        let pivot_row = &head[col * w + col..col * w + w];
        let p = pivot_row[0];
        for row in tail.chunks_mut(w).take(r - col - 1) {
            let f = row[col] / p;
            if f == 0.0 {
                continue;
            }
            for (x, y) in row[col..].iter_mut().zip(pivot_row) {
                *x -= f * y;
            }
        }
    }
    // Back substitution on the `w - r` right-hand sides (`acc` of that length).
    for i in (0..r).rev() {
        acc.copy_from_slice(&block[i * w + r..i * w + w]);
        for j in i + 1..r {
            let f = block[i * w + j];
            if f != 0.0 {
                for (a, x) in acc.iter_mut().zip(&block[j * w + r..j * w + w]) {
                    *a -= f * x;
                }
            }
        }
        let d = block[i * w + i];
        for (slot, a) in block[i * w + r..i * w + w].iter_mut().zip(acc.iter()) {
            *slot = a / d;
        }
    }
    true
}

/// A banded matrix with partial pivoting (LAPACK's `gbtrf` layout idea, dense rows of width
/// `lower + upper + 1` plus room for the fill-in of the row exchanges).
pub(super) struct Banded {
    n: usize,
    lower: usize,
    /// Columns `i - lower ..= i + upper + lower` of row `i` (the extra `lower` for fill-in).
    width: usize,
    data: Vec<f64>,
}

impl Banded {
    pub(super) fn new(n: usize, lower: usize, upper: usize) -> Self {
        let width = 2 * lower + upper + 1;
        Self {
            n,
            lower,
            width,
            data: vec![0.0; n * width],
        }
    }

    /// The storage index of `(i, j)`; `None` outside the band.
    #[inline]
    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let off = j as isize - i as isize + self.lower as isize;
        (off >= 0 && (off as usize) < self.width).then(|| i * self.width + off as usize)
    }

    pub(super) fn set(&mut self, i: usize, j: usize, v: f64) {
        if let Some(k) = self.index(i, j) {
            self.data[k] = v;
        }
    }

    /// Solve in place by Gaussian elimination with partial pivoting within the band; `false`
    /// for a zero pivot. Row `i` stores columns `i - lower ..` contiguously, so the rows an
    /// elimination step touches are contiguous slices (`axpy`s the compiler vectorises).
    pub(super) fn solve(&mut self, b: &mut [f64]) -> bool {
        let (n, lower, width) = (self.n, self.lower, self.width);
        for col in 0..n {
            let last = (col + lower).min(n - 1);
            // (r, j) is at r * width + j + lower - r; every index below stays in row r's band
            // (r - lower <= col <= j <= right <= r + width - lower - 1).
            let mut piv = col;
            let mut best = self.data[col * width + lower].abs();
            for r in col + 1..=last {
                let v = self.data[r * width + col + lower - r].abs();
                if v > best {
                    best = v;
                    piv = r;
                }
            }
            if !(best.is_finite() && best > 0.0) {
                return false;
            }
            let right = (col + width - lower - 1).min(n - 1);
            let len = right - col + 1;
            if piv != col {
                for j in col..=right {
                    self.data
                        .swap(col * width + j + lower - col, piv * width + j + lower - piv);
                }
                b.swap(col, piv);
            }
            let (head, tail) = self.data.split_at_mut((col + 1) * width);
            let pivot_row = &head[col * width + lower..col * width + lower + len];
            let p = pivot_row[0];
            for r in col + 1..=last {
                let start = (r - col - 1) * width + col + lower - r;
                let row = &mut tail[start..start + len];
                let f = row[0] / p;
                if f == 0.0 {
                    continue;
                }
                for (x, y) in row.iter_mut().zip(pivot_row) {
                    *x -= f * y;
                }
                b[r] -= f * b[col];
            }
        }
        for col in (0..n).rev() {
            let right = (col + width - lower - 1).min(n - 1);
            let row = &self.data[col * width + lower..col * width + lower + right - col + 1];
            let v = row[1..]
                .iter()
                .zip(&b[col + 1..=right])
                .fold(b[col], |v, (a, x)| v - a * x);
            b[col] = v / row[0];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn banded_solve_matches_dense() {
        // A random banded system with row exchanges.
        let n = 40;
        let (lower, upper) = (3, 4);
        let mut band = Banded::new(n, lower, upper);
        let mut dense = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(lower)..=(i + upper).min(n - 1) {
                let v = ((i * 31 + j * 17) as f64).sin() + if i == j { 0.1 } else { 0.0 };
                band.set(i, j, v);
                dense[(i, j)] = v;
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let mut x = b.clone();
        assert!(band.solve(&mut x));
        let r = &dense * DVector::from_vec(x) - DVector::from_vec(b);
        assert!(r.amax() < 1e-10, "{}", r.amax());
    }

    /// A block system filled with arbitrary numbers, the same system dense (rows in the order
    /// start, pieces, end; columns node by node), solved by both: the condensation, the band
    /// fallback and nalgebra's dense LU agree, with the boundary rows split every way.
    #[test]
    fn condensed_solve_matches_dense() {
        let (dim, n, pieces) = (2, 5, 4);
        for ns in 0..=dim {
            let unknowns = (pieces * n + 1) * dim;
            let mut blocks = Blocks::new(dim, n, pieces, ns);
            let mut dense = DMatrix::zeros(unknowns, unknowns);
            let mut rhs = DVector::zeros(unknowns);
            let val = |a: usize, b: usize| ((a * 37 + b * 11) as f64 * 0.7).sin();
            for i in 0..ns {
                let row = [0.3 + i as f64, -1.2];
                blocks.set_start(i, row.into_iter(), 0.5);
                dense[(i, 0)] = row[0];
                dense[(i, 1)] = row[1];
                rhs[i] = 0.5;
            }
            for k in 0..pieces {
                for j in 1..=n {
                    for c in 0..dim {
                        let row = ns + (k * n + j - 1) * dim + c;
                        for l in 0..=n {
                            for cc in 0..dim {
                                // Heavy on the node's own component, as collocation is.
                                let v = val(row, l * dim + cc)
                                    + if l == j && cc == c { 4.0 } else { 0.0 };
                                blocks.add(k, (j, c), (l, cc), v);
                                dense[(row, (k * n + l) * dim + cc)] += v;
                            }
                        }
                        let b = (row as f64).cos();
                        blocks.set_rhs(k, (j, c), b);
                        rhs[row] = b;
                    }
                }
            }
            for i in 0..dim - ns {
                let (row, r) = ([0.9, 0.4 - i as f64], -0.25);
                blocks.set_end(i, row.into_iter(), r);
                let at = unknowns - (dim - ns) + i;
                dense[(at, unknowns - 2)] = row[0];
                dense[(at, unknowns - 1)] = row[1];
                rhs[at] = r;
            }
            let want = dense.clone().lu().solve(&rhs).expect("nonsingular");
            let got = blocks.solve().expect("nonsingular");
            let band = blocks.band_solve().expect("nonsingular");
            for i in 0..unknowns {
                assert!(
                    (got[i] - want[i]).abs() < 1e-10,
                    "{ns} {i}: {} vs {}",
                    got[i],
                    want[i]
                );
                assert!(
                    (band[i] - want[i]).abs() < 1e-10,
                    "{ns} {i}: {} vs {}",
                    band[i],
                    want[i]
                );
            }
            assert_eq!(blocks.residual(), rhs.amax());
        }
    }

    /// A piece whose own block is all but singular (a pivot of 1e-320, whose solve overflows)
    /// in a well-conditioned system: the band LU of the whole system solves it. `n = 1`,
    /// `dim = 2`: the start row fixes `d_0[0]`, the end row `d_1[1]`, the piece's equations
    /// `d_0[1] + d_1[0] = 2` and `1e-320 d_1[1] + d_0[1] = 3`.
    #[test]
    fn a_nearly_singular_piece_falls_back_to_the_band() {
        let mut blocks = Blocks::new(2, 1, 1, 1);
        blocks.set_start(0, [1.0, 0.0].into_iter(), 1.0);
        blocks.set_end(0, [0.0, 1.0].into_iter(), 4.0);
        blocks.add(0, (1, 0), (0, 1), 1.0);
        blocks.add(0, (1, 0), (1, 0), 1.0);
        blocks.set_rhs(0, (1, 0), 2.0);
        blocks.add(0, (1, 1), (1, 1), 1e-320);
        blocks.add(0, (1, 1), (0, 1), 1.0);
        blocks.set_rhs(0, (1, 1), 3.0);
        let d = blocks.solve().expect("the whole system is nonsingular");
        // d_0 = (1, 3), d_1 = (-1, 4).
        for (got, want) in d.iter().zip([1.0, 3.0, -1.0, 4.0]) {
            assert!((got - want).abs() < 1e-12, "{d:?}");
        }
    }
}
