//! The desired output and its derivatives at one instant: the jet `(y_d, y_d', .., y_d^(k))`.

/// The highest derivative a [`Jet`] holds: relative degrees up to this are supported by the
/// nonlinear inversion (linear plants of higher relative degree are inverted without jets).
pub const MAX_ORDER: usize = 15;

/// `y_d` and its first `order` derivatives at one instant (`order <= MAX_ORDER`); the entries
/// above `order` are zero.
///
/// For a system of relative degree `r` the inversion passes jets of order `r`: the normal form
/// needs `y_d .. y_d^(r-1)` for the state and `y_d^(r)` for the input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    values: [f64; MAX_ORDER + 1],
    order: usize,
}

impl Jet {
    /// The jet `values[0..=order]`; `order` is clamped to [`MAX_ORDER`] and missing entries are
    /// zero.
    pub fn new(values: &[f64], order: usize) -> Self {
        let order = order.min(MAX_ORDER);
        let mut v = [0.0; MAX_ORDER + 1];
        for (dst, src) in v.iter_mut().zip(values).take(order + 1) {
            *dst = *src;
        }
        Self { values: v, order }
    }

    /// A jet from the values written by `fill` into `out[0..=order]` (for references that
    /// compute their derivatives in place).
    #[inline(always)]
    pub fn from_fn(order: usize, fill: impl FnOnce(&mut [f64])) -> Self {
        let order = order.min(MAX_ORDER);
        let mut v = [0.0; MAX_ORDER + 1];
        fill(&mut v[..=order]);
        Self { values: v, order }
    }

    /// A constant output `y = c` (all derivatives zero).
    #[inline]
    pub fn constant(c: f64, order: usize) -> Self {
        let mut v = [0.0; MAX_ORDER + 1];
        v[0] = c;
        Self {
            values: v,
            order: order.min(MAX_ORDER),
        }
    }

    /// The order `k` of the highest derivative held.
    #[inline(always)]
    pub fn order(&self) -> usize {
        self.order
    }

    /// `y_d`.
    #[inline(always)]
    pub fn y(&self) -> f64 {
        self.values[0]
    }

    /// The `k`-th derivative `y_d^(k)` (zero above the order).
    #[inline(always)]
    pub fn d(&self, k: usize) -> f64 {
        if k <= MAX_ORDER {
            self.values[k]
        } else {
            0.0
        }
    }

    /// `[y_d, y_d', .., y_d^(order)]`.
    #[inline(always)]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..=self.order]
    }

    /// The same jet with another order (derivatives above the old order are zero).
    #[inline]
    pub fn with_order(mut self, order: usize) -> Self {
        let order = order.min(MAX_ORDER);
        for v in self.values.iter_mut().skip(order + 1) {
            *v = 0.0;
        }
        self.order = order;
        self
    }

    /// The first non-finite entry `(k, value)`, if any.
    pub fn first_non_finite(&self) -> Option<(usize, f64)> {
        self.as_slice()
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
            .map(|(k, &v)| (k, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_orders_and_constants() {
        let j = Jet::new(&[1.0, 2.0, 3.0, 4.0], 2);
        assert_eq!(j.as_slice(), &[1.0, 2.0, 3.0]);
        assert_eq!(
            (j.y(), j.d(1), j.d(2), j.d(3), j.d(99)),
            (1.0, 2.0, 3.0, 0.0, 0.0)
        );
        assert_eq!(j.with_order(1).as_slice(), &[1.0, 2.0]);
        assert_eq!(j.with_order(1).with_order(2).d(2), 0.0);
        assert_eq!(Jet::constant(5.0, 3).as_slice(), &[5.0, 0.0, 0.0, 0.0]);
        assert_eq!(Jet::new(&[1.0], 40).order(), MAX_ORDER);
        let f = Jet::from_fn(1, |v| v.copy_from_slice(&[7.0, f64::NAN]));
        assert_eq!(f.first_non_finite().map(|(k, _)| k), Some(1));
    }
}
