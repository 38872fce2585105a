//! The bounded solution of linear zero dynamics `z' = L z + G p(t)` in closed form, for a
//! forcing `p(t)` that is a polynomial of degree at most `d` on each piece of a partition of the
//! transition (a septic, a smoothness-`k` polynomial move, a spline through samples) and
//! constant outside it.
//!
//! On a piece the forcing's polynomial particular solution is
//! `z_p(t) = -sum_{k=0..d} L^{-(k+1)} G p^(k)(t)` (differentiate: `z_p' - L z_p = G p`, the sum
//! telescoping because `p^(d+1) = 0`), itself a polynomial of degree `d`. The bounded solution
//! is `z_p` plus the free response that matches it to its neighbours: the stable coordinates
//! `z_s(t) = z_p(t) + e^{L_s (t - a_j)} (z_s(a_j) - z_p(a_j))` forward from their rest value at
//! `t0`, the unstable ones `z_u(t) = z_p(t) + e^{L_u (t - a_{j+1})} (z_u(a_{j+1}) - z_p(a_{j+1}))`
//! backward from theirs at `tf` (each exponential decays in its own direction). Outside the
//! transition the solution is the rest value plus one decaying exponential. Nothing is
//! integrated: the only errors are those of rounding.
//!
//! The particular solution is exact but can be ill-conditioned: for a zero that is slow against
//! its piece (`|lambda| (a_{j+1} - a_j)` small) the terms `L^{-(k+1)} G p^(k)` grow like
//! `(|lambda| len)^-k` and cancel against the free response. [`Polynomial::new`] measures that
//! cancellation (the largest partial sum against the solution's size, per coordinate) and
//! refuses (returns `None`) where it would cost more than [`MAX_CANCELLATION`]; the caller then
//! takes the quadrature of [`Modal::sweeps_through`](super::modal::Modal).

use nalgebra::{DMatrix, DVector};

use super::modal::{exp_apply, BlockMat, Modal};

/// The largest growth of rounding a closed-form solution may have: a partial sum of the
/// particular solution `1e6` times a coordinate's size costs about `1e6 eps = 2e-10` of it
/// (a zero at `+1` under a septic over 1 s: terms `y^(7) / s^8` about `1e5` times the
/// solution).
pub(crate) const MAX_CANCELLATION: f64 = 1e6;

/// [`Polynomial::dot_at`] computes the free responses directly every this many steps (the
/// stepped ones carry up to this many roundings of the exponential).
const ANCHOR_EVERY: usize = 8;

/// The number of distinct steps [`Polynomial::dot_at`] keeps the exponentials of.
const STEP_CACHE: usize = 4;

/// The highest polynomial degree of a piece taken in closed form (the forcing's derivatives up
/// to this order are read from the reference's jets).
pub(crate) const MAX_DEGREE: usize = 11;

/// The closed-form bounded solution of `z' = L z + G p(t)` on the modal coordinates of a
/// [`Modal`] (stable coordinates first), in the coordinates `z - offset`.
#[derive(Debug, Clone)]
pub(crate) struct Polynomial {
    modal: Modal,
    /// The pieces' edges `a_0 = t0 < .. < a_P = tf`.
    edges: Vec<f64>,
    /// Chebyshev points of the first kind on `[-1, 1]` (`degree + 1` of them) and their
    /// barycentric weights: the particular solution is interpolated exactly from its values at
    /// these interior points (no one-sided evaluation at a piece's edge).
    points: Vec<f64>,
    weights: Vec<f64>,
    /// `z_p` at the points, piece by piece: `values[(j (degree + 1) + k) nz + i]`.
    values: Vec<f64>,
    /// The free response's coefficients per piece: `z_s(a_j) - z_p(a_j)` (stable) and
    /// `z_u(a_{j+1}) - z_p(a_{j+1})` (unstable).
    free_s: Vec<DVector<f64>>,
    free_u: Vec<DVector<f64>>,
    /// Rest values before `t0` and after `tf`, and the free ends `z_u(t0)`, `z_s(tf)`.
    rest: [DVector<f64>; 4],
    zu_start: DVector<f64>,
    zs_end: DVector<f64>,
    /// The free responses outside the transition: `z_u(t0) - rest` and `z_s(tf) - rest`.
    free_start: DVector<f64>,
    free_end: DVector<f64>,
    /// Subtracted from every value (the split coordinates of the internal state at rest).
    offset: DVector<f64>,
    /// The largest `|z_i - offset_i|` at the points and edges.
    peak: Vec<f64>,
    /// The scale of `z_i`'s rounding: the larger of its largest partial sum of the particular
    /// solution (which the free response cancels) and its size.
    magnitude: Vec<f64>,
}

impl Polynomial {
    /// The closed-form solution for the forcing `G p(t)` with `G = T input` (`T` the modal
    /// rows), `p` constant (`before`, `after`) outside `[edges[0], edges[last]]` and a
    /// polynomial of degree at most `degree` on each piece between consecutive `edges`;
    /// `derivs(t, out)` writes `p^(k)(t)` into `out[k]` for `k = 0..=degree` (`t` strictly
    /// inside a piece). `None` when the particular solution would lose more than
    /// [`MAX_CANCELLATION`] to rounding (a zero slow against its piece), or for a degree above
    /// [`MAX_DEGREE`], or a piece of no length.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        modal: &Modal,
        input: &DMatrix<f64>,
        edges: Vec<f64>,
        degree: usize,
        derivs: &dyn Fn(f64, &mut [DVector<f64>]),
        before: &DVector<f64>,
        after: &DVector<f64>,
        offset: DVector<f64>,
    ) -> Option<Self> {
        if degree > MAX_DEGREE || edges.len() < 2 || edges.windows(2).any(|w| w[1] <= w[0]) {
            return None;
        }
        let (ns, nu) = (modal.ls.nrows(), modal.lu.nrows());
        let nz = ns + nu;
        let np = input.ncols();
        // G = T input, stable rows first; L^{-1} per side.
        let mut g = DMatrix::zeros(nz, np);
        g.rows_mut(0, ns).copy_from(&(&modal.ts * input));
        g.rows_mut(ns, nu).copy_from(&(&modal.tu * input));
        let (ls_inv, lu_inv) = modal.inverses();
        let (bs, bu) = (modal.stable_blocks(), modal.unstable_blocks());
        // v <- L^{-1} v, block by block (L^{-1} has L's blocks).
        let l_inv = |v: &mut DVector<f64>, tmp: &mut DVector<f64>| {
            tmp.copy_from(v);
            block_apply(ls_inv, bs, 0, tmp, v);
            block_apply(lu_inv, bu, ns, tmp, v);
        };
        let count = degree + 1;
        let points: Vec<f64> = (0..count)
            .map(|k| (std::f64::consts::PI * (2 * k + 1) as f64 / (2 * count) as f64).cos())
            .collect();
        let weights: Vec<f64> = (0..count)
            .map(|k| {
                let s = (std::f64::consts::PI * (2 * k + 1) as f64 / (2 * count) as f64).sin();
                if k % 2 == 0 {
                    s
                } else {
                    -s
                }
            })
            .collect();
        let pieces = edges.len() - 1;
        let mut values = Vec::with_capacity(pieces * count * nz);
        // The largest partial sum per coordinate (rounding's scale).
        let mut partial = vec![0.0f64; nz];
        let mut jet: Vec<DVector<f64>> = (0..count).map(|_| DVector::zeros(np)).collect();
        let mut tmp = DVector::zeros(nz);
        // M_k = L^{-(k+1)} G, k = 0..=degree, once: a term is then one product per point.
        let mut terms: Vec<DMatrix<f64>> = Vec::with_capacity(count);
        let mut column = DVector::zeros(nz);
        let mut m_k = g;
        for _ in 0..count {
            for j in 0..np {
                column.copy_from(&m_k.column(j));
                l_inv(&mut column, &mut tmp);
                m_k.set_column(j, &column);
            }
            terms.push(m_k.clone());
        }
        let mut zp = DVector::zeros(nz);
        let mut v = DVector::zeros(nz);
        for w in edges.windows(2) {
            let (a, b) = (w[0], w[1]);
            for x in &points {
                let t = a + 0.5 * (x + 1.0) * (b - a);
                derivs(t, &mut jet);
                // z_p = -sum_k L^{-(k+1)} G p^(k), term by term: each term's size is the
                // scale of its rounding.
                zp.fill(0.0);
                for (m_k, p) in terms.iter().zip(&jet) {
                    v.gemv(1.0, m_k, p, 0.0);
                    for (m, vi) in partial.iter_mut().zip(v.iter()) {
                        *m = m.max(vi.abs());
                    }
                    zp -= &v;
                }
                values.extend(zp.iter().copied());
            }
        }
        let rest_of = |p: &DVector<f64>| {
            let f = input * p;
            let mut z = DVector::zeros(nz);
            z.rows_mut(0, ns).copy_from(&modal.rest_s(&f));
            z.rows_mut(ns, nu).copy_from(&modal.rest_u(&f));
            z
        };
        let (r0, r1) = (rest_of(before), rest_of(after));
        let mut out = Self {
            modal: modal.clone(),
            edges,
            points,
            weights,
            values,
            free_s: Vec::with_capacity(pieces),
            free_u: vec![DVector::zeros(nu); pieces],
            rest: [
                r0.rows(0, ns).into_owned(),
                r0.rows(ns, nu).into_owned(),
                r1.rows(0, ns).into_owned(),
                r1.rows(ns, nu).into_owned(),
            ],
            zu_start: DVector::zeros(nu),
            zs_end: DVector::zeros(ns),
            free_start: DVector::zeros(nu),
            free_end: DVector::zeros(ns),
            offset,
            peak: vec![0.0; nz],
            magnitude: vec![0.0; nz],
        };
        // Stable: forward from rest at t0.
        let mut zp = DVector::zeros(nz);
        let mut z = out.rest[0].clone();
        for j in 0..pieces {
            let (a, b) = (out.edges[j], out.edges[j + 1]);
            out.particular(j, a, &mut zp);
            let c = &z - zp.rows(0, ns);
            out.particular(j, b, &mut zp);
            let mut next = zp.rows(0, ns).into_owned();
            exp_apply(
                &modal.ls,
                modal.stable_blocks(),
                b - a,
                c.as_slice(),
                next.as_mut_slice(),
                1.0,
            );
            out.free_s.push(c);
            z = next;
        }
        out.free_end = &z - &out.rest[2];
        out.zs_end = z;
        // Unstable: backward from rest at tf.
        let mut z = out.rest[3].clone();
        for j in (0..pieces).rev() {
            let (a, b) = (out.edges[j], out.edges[j + 1]);
            out.particular(j, b, &mut zp);
            let d = &z - zp.rows(ns, nu);
            out.particular(j, a, &mut zp);
            let mut next = zp.rows(ns, nu).into_owned();
            exp_apply(
                &modal.lu,
                modal.unstable_blocks(),
                a - b,
                d.as_slice(),
                next.as_mut_slice(),
                1.0,
            );
            out.free_u[j] = d;
            z = next;
        }
        out.free_start = &z - &out.rest[1];
        out.zu_start = z;
        // The solution's size per coordinate (at the points, the edges and rest), against the
        // rounding of its particular solution.
        let mut size = vec![0.0f64; nz];
        let mut zv = DVector::zeros(nz);
        let mut hint = 0;
        let times: Vec<f64> = out
            .edges
            .windows(2)
            .flat_map(|w| {
                let (a, b) = (w[0], w[1]);
                out.points
                    .iter()
                    .map(move |x| a + 0.5 * (x + 1.0) * (b - a))
                    .chain([a, b])
            })
            .collect();
        let mut peak = vec![0.0f64; nz];
        for &t in &times {
            out.raw_at(t, &mut hint, &mut zv);
            for i in 0..nz {
                size[i] = size[i].max(zv[i].abs());
                peak[i] = peak[i].max((zv[i] - out.offset[i]).abs());
            }
        }
        for i in 0..nz {
            let rest = if i < ns {
                out.rest[0][i].abs().max(out.rest[2][i].abs())
            } else {
                out.rest[1][i - ns].abs().max(out.rest[3][i - ns].abs())
            };
            let scale = size[i].max(rest);
            if partial[i] > MAX_CANCELLATION * scale && partial[i] > 0.0 {
                return None;
            }
            out.magnitude[i] = partial[i].max(scale);
        }
        out.peak = peak;
        Some(out)
    }

    /// The rounding any evaluation of `k . z` carries, `eps sum_i |k_i| magnitude_i`: the
    /// particular solution's partial sums cancel against the free response (a zero at `+1`
    /// under a septic over 1 s: about `1e5` times the solution), so two evaluations of the same
    /// closed form by different operations agree to a small multiple of this, not to `eps`.
    pub(crate) fn rounding(&self, k: &DVector<f64>) -> f64 {
        f64::EPSILON
            * k.iter()
                .zip(&self.magnitude)
                .map(|(a, m)| a.abs() * m)
                .sum::<f64>()
    }

    /// The number of polynomial pieces.
    pub(crate) fn len(&self) -> usize {
        self.edges.len() - 1
    }

    /// The largest `|z_i - offset_i|`, `i` in `range`, at the points and edges.
    pub(crate) fn max_abs(&self, range: std::ops::Range<usize>) -> f64 {
        self.peak[range].iter().fold(0.0, |m, v| m.max(*v))
    }

    /// `z(t) - offset` at any `t` (`hint`: the last piece, for nearly monotone times).
    pub(crate) fn at(&self, t: f64, hint: &mut usize, out: &mut DVector<f64>) {
        self.raw_at(t, hint, out);
        *out -= &self.offset;
    }

    /// `k . (z(t) - offset)` at the sorted times `times`, appended to `out`: the particular
    /// solution's part as one scalar polynomial per piece, the free responses stepped from
    /// time to time by the exponentials of the step, so that a time costs `O(n)`.
    ///
    /// A step's exponentials are kept per exact step ([`STEP_CACHE`] of them: a uniform grid's
    /// steps take a few values that differ by rounding, and a step off by `8 eps |t|` would
    /// drift the time by that much per step). Stepping compounds the exponential's rounding,
    /// which the particular solution's cancellation magnifies (`N eps` of a free response
    /// `1e5` times the solution after `N` steps), so the free responses are computed directly
    /// again every [`ANCHOR_EVERY`] steps: the result then carries a few times the rounding
    /// of a direct evaluation ([`rounding`](Self::rounding)), whatever the number of times.
    pub(crate) fn dot_at(&self, k: &DVector<f64>, times: &[f64], out: &mut Vec<f64>) {
        let ns = self.modal.ls.nrows();
        let nu = self.modal.lu.nrows();
        let nz = ns + nu;
        let count = self.points.len();
        let pieces = self.len();
        let (ks, ku) = (k.rows(0, ns), k.rows(ns, nu));
        let (t0, tf) = (self.edges[0], self.edges[pieces]);
        let (ls, lu) = (&self.modal.ls, &self.modal.lu);
        let (bs, bu) = (self.modal.stable_blocks(), self.modal.unstable_blocks());
        // The particular solution's part, per piece and point.
        let scalar: Vec<f64> = if nz == 0 {
            // No zeros: no internal state, the input is the jet's alone.
            vec![0.0; pieces * count]
        } else {
            self.values
                .chunks(nz)
                .map(|v| v.iter().zip(k.iter()).map(|(a, b)| a * b).sum())
                .collect()
        };
        let shift = k.dot(&self.offset);
        let before = ks.dot(&self.rest[0]) + ku.dot(&self.rest[1]) - shift;
        let after = ks.dot(&self.rest[2]) + ku.dot(&self.rest[3]) - shift;
        let (du0, ds1) = (&self.free_start, &self.free_end);
        let (mut hs, mut hu) = (DVector::zeros(ns), DVector::zeros(nu));
        let mut tmp_s = DVector::zeros(ns);
        let mut tmp_u = DVector::zeros(nu);
        // The segment (0: before t0, 1 + j: piece j, pieces + 1: after tf) and time of hs, hu.
        let mut last: Option<(usize, f64)> = None;
        let mut steps: Vec<(u64, BlockMat, BlockMat)> = Vec::with_capacity(STEP_CACHE);
        let mut next_slot = 0;
        let mut since_anchor = 0;
        let mut hint = 0;
        for &t in times {
            let seg = if t <= t0 {
                0
            } else if t >= tf {
                pieces + 1
            } else {
                1 + self.piece(t, &mut hint)
            };
            let h = last.map(|(s, prev)| (s, t - prev));
            match h {
                Some((s, h)) if s == seg && h >= 0.0 && since_anchor < ANCHOR_EVERY => {
                    let bits = h.to_bits();
                    let i = match steps.iter().position(|(b, _, _)| *b == bits) {
                        Some(i) => i,
                        None => {
                            let entry = (
                                bits,
                                BlockMat::exp(ls, bs, 1.0, h),
                                BlockMat::exp(lu, bu, 1.0, h),
                            );
                            if steps.len() < STEP_CACHE {
                                steps.push(entry);
                                steps.len() - 1
                            } else {
                                let i = next_slot;
                                steps[i] = entry;
                                next_slot = (next_slot + 1) % STEP_CACHE;
                                i
                            }
                        }
                    };
                    let (_, es, eu) = &steps[i];
                    tmp_s.copy_from(&hs);
                    es.apply(bs, &tmp_s, &mut hs, 0.0);
                    tmp_u.copy_from(&hu);
                    eu.apply(bu, &tmp_u, &mut hu, 0.0);
                    since_anchor += 1;
                }
                _ => {
                    since_anchor = 0;
                    // A new segment, times out of order or an anchor: the free responses
                    // directly.
                    if seg == 0 {
                        hs.fill(0.0);
                        exp_apply(lu, bu, t - t0, du0.as_slice(), hu.as_mut_slice(), 0.0);
                    } else if seg == pieces + 1 {
                        exp_apply(ls, bs, t - tf, ds1.as_slice(), hs.as_mut_slice(), 0.0);
                        hu.fill(0.0);
                    } else {
                        let j = seg - 1;
                        exp_apply(
                            ls,
                            bs,
                            t - self.edges[j],
                            self.free_s[j].as_slice(),
                            hs.as_mut_slice(),
                            0.0,
                        );
                        exp_apply(
                            lu,
                            bu,
                            t - self.edges[j + 1],
                            self.free_u[j].as_slice(),
                            hu.as_mut_slice(),
                            0.0,
                        );
                    }
                }
            }
            last = Some((seg, t));
            let free = ks.dot(&hs) + ku.dot(&hu);
            let base = if seg == 0 {
                before
            } else if seg == pieces + 1 {
                after
            } else {
                let j = seg - 1;
                let (a, b) = (self.edges[j], self.edges[j + 1]);
                let x = (2.0 * (t - a) / (b - a) - 1.0).clamp(-1.0, 1.0);
                let vals = &scalar[j * count..(j + 1) * count];
                barycentric(&self.points, &self.weights, vals, x) - shift
            };
            out.push(base + free);
        }
    }

    /// `z(t)` (modal coordinates).
    fn raw_at(&self, t: f64, hint: &mut usize, out: &mut DVector<f64>) {
        let ns = self.modal.ls.nrows();
        let (t0, tf) = (self.edges[0], self.edges[self.edges.len() - 1]);
        let (ls, lu) = (&self.modal.ls, &self.modal.lu);
        let (bs, bu) = (self.modal.stable_blocks(), self.modal.unstable_blocks());
        let (head, tail) = out.as_mut_slice().split_at_mut(ns);
        if t <= t0 {
            head.copy_from_slice(self.rest[0].as_slice());
            tail.copy_from_slice(self.rest[1].as_slice());
            exp_apply(lu, bu, t - t0, self.free_start.as_slice(), tail, 1.0);
            return;
        }
        if t >= tf {
            head.copy_from_slice(self.rest[2].as_slice());
            exp_apply(ls, bs, t - tf, self.free_end.as_slice(), head, 1.0);
            tail.copy_from_slice(self.rest[3].as_slice());
            return;
        }
        let j = self.piece(t, hint);
        self.particular(j, t, out);
        let (a, b) = (self.edges[j], self.edges[j + 1]);
        let (head, tail) = out.as_mut_slice().split_at_mut(ns);
        exp_apply(ls, bs, t - a, self.free_s[j].as_slice(), head, 1.0);
        exp_apply(lu, bu, t - b, self.free_u[j].as_slice(), tail, 1.0);
    }

    /// The piece holding `t` (inside the transition), starting from `hint`.
    fn piece(&self, t: f64, hint: &mut usize) -> usize {
        let last = self.edges.len() - 2;
        let mut j = (*hint).min(last);
        if !(self.edges[j] <= t && t <= self.edges[j + 1]) {
            j = self
                .edges
                .partition_point(|e| *e <= t)
                .saturating_sub(1)
                .min(last);
        }
        *hint = j;
        j
    }

    /// The particular solution of piece `j` at `t` (barycentric interpolation, exact for its
    /// degree), into `out`.
    fn particular(&self, j: usize, t: f64, out: &mut DVector<f64>) {
        let nz = out.len();
        let count = self.points.len();
        let (a, b) = (self.edges[j], self.edges[j + 1]);
        let x = (2.0 * (t - a) / (b - a) - 1.0).clamp(-1.0, 1.0);
        let base = j * count * nz;
        if let Some(k) = self.points.iter().position(|p| *p == x) {
            out.copy_from_slice(&self.values[base + k * nz..base + (k + 1) * nz]);
            return;
        }
        out.fill(0.0);
        let mut total = 0.0;
        for k in 0..count {
            let c = self.weights[k] / (x - self.points[k]);
            total += c;
            let row = &self.values[base + k * nz..base + (k + 1) * nz];
            for (o, v) in out.iter_mut().zip(row) {
                *o += c * v;
            }
        }
        *out /= total;
    }
}

/// `y[off + ..] = M x[off + ..]` for the block-diagonal `M` on `blocks` (the blocks' entries
/// alone: `O(n)` for `1 x 1` and `2 x 2` blocks).
fn block_apply(
    m: &DMatrix<f64>,
    blocks: &super::modal::Blocks,
    off: usize,
    x: &DVector<f64>,
    y: &mut DVector<f64>,
) {
    for (i, size) in blocks.iter() {
        for r in 0..size {
            let mut v = 0.0;
            for c in 0..size {
                v += m[(i + r, i + c)] * x[off + i + c];
            }
            y[off + i + r] = v;
        }
    }
}

/// The barycentric interpolant through `(points[k], values[k])` at `x`.
fn barycentric(points: &[f64], weights: &[f64], values: &[f64], x: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((p, w), v) in points.iter().zip(weights).zip(values) {
        if *p == x {
            return *v;
        }
        let c = w / (x - p);
        num += c * v;
        den += c;
    }
    num / den
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `d`-th derivative of `sum_i c_i s^i` at `s`.
    fn derivative(c: &[f64], d: usize, s: f64) -> f64 {
        c.iter()
            .enumerate()
            .skip(d)
            .map(|(i, ci)| {
                let fall: f64 = (i - d + 1..=i).map(|x| x as f64).product();
                ci * fall * s.powi((i - d) as i32)
            })
            .sum()
    }

    /// Zero dynamics with a stable real zero, an unstable complex pair and a stable pair (a
    /// general real `Q`), forced through two inputs by a piecewise polynomial (a quintic on
    /// `[0, 0.4]` joined `C^1` to a cubic on `[0.4, 1.5]`): the closed form against the
    /// quadrature of the same problem (a different method: exponential integrators with
    /// Gauss-Legendre nodes), everywhere from before to after the transition, and the scalar
    /// grid evaluation against the vector one.
    #[test]
    fn the_closed_form_matches_the_quadrature() {
        let q = DMatrix::from_row_slice(
            5,
            5,
            &[
                -1.5, 0.3, 0.0, 0.1, 0.0, //
                0.2, 0.8, 6.0, 0.0, 0.0, //
                0.0, -6.0, 0.7, 0.0, 0.2, //
                0.0, 0.0, 0.0, -2.0, 9.0, //
                0.1, 0.0, 0.0, -9.0, -2.5,
            ],
        );
        let input =
            DMatrix::from_row_slice(5, 2, &[1.0, 0.5, -0.3, 1.0, 0.7, 0.0, 0.2, -1.1, 0.0, 0.4]);
        let modal = Modal::new(&q, 1e-8).unwrap();
        // y(t): 0 before 0; q1(t) = t^2 (1 - t)^3 + t on [0, 0.4]; the cubic continuing it
        // with value and slope matched; constant after 1.5. p = (y, y').
        let q1 = |t: f64| {
            [
                t * t * (1.0 - t).powi(3) + t,
                2.0 * t * (1.0 - t).powi(3) - 3.0 * t * t * (1.0 - t).powi(2) + 1.0,
            ]
        };
        let q1dd = |t: f64| {
            // Second derivative of t^2 (1-t)^3.
            2.0 * (1.0 - t).powi(3) - 12.0 * t * (1.0 - t).powi(2) + 6.0 * t * t * (1.0 - t)
        };
        let (a, b) = (0.4, 1.5);
        let [ya, va] = q1(a);
        let aa = q1dd(a);
        // Cubic c(s) = ya + va s + aa/2 s^2 + k s^3, s = t - a, with k fixing c'(b - a) = 0.
        let h = b - a;
        let k = -(va + aa * h) / (3.0 * h * h);
        let cubic = |t: f64| {
            let s = t - a;
            [
                ya + va * s + 0.5 * aa * s * s + k * s * s * s,
                va + aa * s + 3.0 * k * s * s,
                aa + 6.0 * k * s,
                6.0 * k,
            ]
        };
        let y_end = cubic(b)[0];
        // Derivatives of p = (y, y') up to order 5 at t (inside a piece), by hand.
        let derivs = |t: f64, out: &mut [DVector<f64>]| {
            let mut y = [0.0; 8];
            if t < a {
                // Quintic t^2 (1-t)^3 + t: expand t^2 - 3t^3 + 3t^4 - t^5 + t.
                let c = [0.0, 1.0, 1.0, -3.0, 3.0, -1.0];
                for (d, slot) in y.iter_mut().enumerate().take(6) {
                    *slot = derivative(&c, d, t);
                }
            } else {
                let c = cubic(t);
                y[..4].copy_from_slice(&c);
            }
            for (kk, o) in out.iter_mut().enumerate() {
                o[0] = y[kk];
                o[1] = y[kk + 1];
            }
        };
        let before = DVector::from_vec(vec![0.0, 0.0]);
        let after = DVector::from_vec(vec![y_end, 0.0]);
        let exact = Polynomial::new(
            &modal,
            &input,
            vec![0.0, a, b],
            5,
            &derivs,
            &before,
            &after,
            DVector::zeros(5),
        )
        .expect("well conditioned");
        // The quadrature on a fine node set.
        let mut nodes: Vec<f64> = (0..=400).map(|i| -1.0 + 4.0 * i as f64 / 400.0).collect();
        nodes.extend([0.0, a, b]);
        nodes.sort_by(f64::total_cmp);
        nodes.dedup();
        let nodes = modal.refine(&nodes, 0.0, b, b);
        let forcing = |t: f64, f: &mut DVector<f64>| {
            let mut out = [DVector::zeros(2)];
            if t <= 0.0 {
                f.copy_from(&before);
            } else if t >= b {
                f.copy_from(&after);
            } else {
                derivs(t, &mut out);
                f.copy_from(&out[0]);
            }
        };
        let (zs, zu) = modal.sweeps_through(&input, &nodes, &forcing, &before, &after, (0.0, b, b));
        let ns = modal.ls.nrows();
        let mut z = DVector::zeros(5);
        let mut hint = 0;
        let mut peak = 0.0f64;
        let mut worst = 0.0f64;
        for (i, &t) in nodes.iter().enumerate() {
            exact.at(t, &mut hint, &mut z);
            for r in 0..5 {
                let want = if r < ns { zs[i][r] } else { zu[i][r - ns] };
                peak = peak.max(want.abs());
                worst = worst.max((z[r] - want).abs());
            }
        }
        assert!(
            worst < 1e-12 * peak,
            "closed form vs quadrature: {worst:e} of {peak:e}"
        );
        // The scalar grid evaluation of k . z against the vector one.
        let kv = DVector::from_vec(vec![0.3, -1.2, 0.5, 2.0, -0.7]);
        let grid: Vec<f64> = (0..=3000).map(|i| -1.0 + i as f64 * 1e-3).collect();
        let mut dots = Vec::new();
        exact.dot_at(&kv, &grid, &mut dots);
        for (&t, d) in grid.iter().zip(&dots) {
            exact.at(t, &mut hint, &mut z);
            assert!((kv.dot(&z) - d).abs() < 1e-12 * peak * 5.0, "t = {t}");
        }
    }

    /// A plant without zeros (`2 / ((s + 1)(s + 2))`, no internal state): `u_max` in closed
    /// form is `max |(y'' + 3 y' + 2 y) / 2|` on the check grid, by hand.
    #[test]
    fn a_plant_without_zeros_has_its_input_from_the_jet() {
        use crate::inversion::{invert, InversionOptions, NoObserver};
        use crate::plants::linear::LinearPlant;
        use crate::reference::{Reference, Trajectory};
        let g = LinearPlant::from_tf(&[2.0], &[1.0, 3.0, 2.0]).unwrap();
        let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
        let inv = invert(&g, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
        let u_max = inv.u_max().unwrap();
        let [a, b] = inv.window();
        let dt = inv.check_dt();
        let mut want = 0.0f64;
        let mut t = a;
        while t <= b + 1e-12 {
            let j = traj.jet(t, 2);
            want = want.max(((j.d(2) + 3.0 * j.d(1) + 2.0 * j.d(0)) / 2.0).abs());
            t += dt;
        }
        assert!((u_max - want).abs() < 1e-9 * want, "{u_max} vs {want}");
    }

    /// A zero slow against its piece (`|lambda| len = 1e-3`): the particular solution would
    /// cancel (terms `(|lambda| len)^-k`), and the closed form refuses it.
    #[test]
    fn a_slow_zero_is_left_to_the_quadrature() {
        let q = DMatrix::from_row_slice(1, 1, &[-1e-3]);
        let modal = Modal::new(&q, 1e-12).unwrap();
        let input = DMatrix::from_row_slice(1, 1, &[1.0]);
        // p = t^3 on [0, 1].
        let derivs = |t: f64, out: &mut [DVector<f64>]| {
            let y = [t * t * t, 3.0 * t * t, 6.0 * t, 6.0];
            for (k, o) in out.iter_mut().enumerate() {
                o[0] = y[k];
            }
        };
        let none = Polynomial::new(
            &modal,
            &input,
            vec![0.0, 1.0],
            3,
            &derivs,
            &DVector::zeros(1),
            &DVector::from_element(1, 1.0),
            DVector::zeros(1),
        );
        assert!(none.is_none());
    }

    /// The grid evaluation does not drift over many steps where the free response cancels
    /// the particular solution: an unstable zero at `+1` forced by the septic
    /// `35 s^4 - 84 s^5 + 70 s^6 - 20 s^7` (`s = t - 1`) on `[1, 2]`, whose particular
    /// solution is about `1e5` times the solution. Stepping `e^h` 100,000 times compounds its
    /// rounding (about `1e5 eps` of the free response, `1e-6` of the solution, as measured with
    /// the old stepping); the grid evaluation stays within a few roundings
    /// ([`Polynomial::rounding`]) of the direct one at every time, on a grid whose steps differ
    /// in their last bits.
    #[test]
    fn the_grid_evaluation_does_not_drift() {
        let q = DMatrix::from_row_slice(1, 1, &[1.0]);
        let modal = Modal::new(&q, 1e-12).unwrap();
        let input = DMatrix::from_row_slice(1, 1, &[1.0]);
        let c = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
        let derivs = |t: f64, out: &mut [DVector<f64>]| {
            for (d, o) in out.iter_mut().enumerate() {
                o[0] = derivative(&c, d, t - 1.0);
            }
        };
        let exact = Polynomial::new(
            &modal,
            &input,
            vec![1.0, 2.0],
            7,
            &derivs,
            &DVector::zeros(1),
            &DVector::from_element(1, 1.0),
            DVector::zeros(1),
        )
        .expect("the cancellation is below MAX_CANCELLATION");
        let k = DVector::from_element(1, 1.0);
        let rounding = exact.rounding(&k);
        assert!(
            rounding > 1e4 * f64::EPSILON,
            "the case cancels: {rounding:e}"
        );
        let grid: Vec<f64> = (0..=150_000).map(|i| 0.5 + i as f64 * 1e-5).collect();
        let mut dots = Vec::new();
        exact.dot_at(&k, &grid, &mut dots);
        let (mut z, mut hint, mut worst) = (DVector::zeros(1), 0, 0.0f64);
        for (&t, d) in grid.iter().zip(&dots) {
            exact.at(t, &mut hint, &mut z);
            worst = worst.max((z[0] - d).abs());
        }
        assert!(
            worst <= 16.0 * rounding,
            "grid against direct: {worst:e}, rounding {rounding:e}"
        );
    }
}
