"""Stable inverses of linear plants in extended precision, independent of stinv.

The truth is the bilateral inverse written as partial fractions of ``den / num`` (simple zeros),
evaluated in closed form with mpmath:

* continuous, ``G(s) = num / den``: ``den = q num + rem`` gives ``1/G = q(s) + sum_i c_i/(s - z_i)``,
  so ``u = sum_k q_k y^(k) + sum_i c_i w_i`` with ``w_i' = z_i w_i + y``: causal (from ``-inf``) for
  ``Re z_i < 0``, anti-causal (from ``+inf``) for ``Re z_i > 0``. On a polynomial piece
  ``int e^{z (t - tau)} P(tau) dtau = -e^{z (t - tau)} sum_k P^(k)(tau) / z^(k+1)``, exactly.
* discrete, ``G(z)``: the same with ``q(z)`` the advances ``y[k + j]`` and
  ``w_i[k+1] = z_i w_i[k] + y[k]``, summed in closed form where ``y`` is constant.

The references are piecewise polynomials: ``pieces`` is a list of ``(a, b, coefficients)`` with
``y(t) = sum_j coefficients[j] (t - a)^j`` on ``[a, b)``, ``y = 0`` before the first and
``y = y_end`` after the last. Nothing here calls stinv.
"""

from __future__ import annotations

import mpmath as mp

mp.mp.dps = 50


def septic(t0: float, tf: float, height: float) -> list[tuple]:
    """The septic rest-to-rest move ``height (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)``, ``s = (t - t0)/(tf - t0)``."""
    h = mp.mpf(tf) - mp.mpf(t0)
    coef = [0, 0, 0, 0, 35, -84, 70, -20]
    return [(mp.mpf(t0), mp.mpf(tf), [mp.mpf(height) * c / h**j for j, c in enumerate(coef)])]


def _poly_deriv(c: list, k: int) -> list:
    for _ in range(k):
        c = [j * c[j] for j in range(1, len(c))]
    return c


def _poly_eval(c: list, x) -> mp.mpf:
    return sum((cj * x**j for j, cj in enumerate(c)), mp.mpf(0))


def _y_end(pieces: list) -> mp.mpf:
    a, b, c = pieces[-1]
    return _poly_eval(c, b - a)


def _y_deriv(pieces: list, k: int, t) -> mp.mpf:
    for a, b, c in pieces:
        if a <= t < b:
            return _poly_eval(_poly_deriv(c, k), t - a)
    if t >= pieces[-1][1]:
        return _y_end(pieces) if k == 0 else mp.mpf(0)
    return mp.mpf(0)


def _divide(den: list, num: list):
    """Polynomial division, highest power first: ``den = q num + rem``."""
    rem = list(den)
    q = []
    for _ in range(len(den) - len(num) + 1):
        f = rem[0] / num[0]
        q.append(f)
        for j in range(len(num)):
            rem[j] -= f * num[j]
        rem = rem[1:]
    return q, rem


def _split(num: list, den: list):
    num = [mp.mpf(float(v)) for v in num]
    den = [mp.mpf(float(v)) for v in den]
    while num and num[0] == 0:
        num = num[1:]
    while den and den[0] == 0:
        den = den[1:]
    q, rem = _divide(den, num)
    zeros = mp.polyroots(num, maxsteps=400, extraprec=400) if len(num) > 1 else []
    dnum = [v * (len(num) - 1 - j) for j, v in enumerate(num[:-1])]
    res = [mp.polyval(rem, z) / mp.polyval(dnum, z) for z in zeros] if rem else [0] * len(zeros)
    return q, list(zip(zeros, res))


def _fractions(zeros: list, den: list):
    """``1/G`` for ``G = prod (s - z_i) / den`` with the given distinct (mpmath) zeros: the
    polynomial part and the residues, as ``_split`` gives them."""
    num = [mp.mpf(1)]
    for z in zeros:
        num = [a - z * b for a, b in zip(num + [0], [0] + num)]
    q, rem = _divide([mp.mpf(float(v)) for v in den], num)
    dnum = [v * (len(num) - 1 - j) for j, v in enumerate(num[:-1])]
    return q, [(z, mp.polyval(rem, z) / mp.polyval(dnum, z)) for z in zeros]


def repeated(zeros: list, spread: str = "1e-30"):
    """The zeros with each repeated one spread into a tiny regular cluster: a zero ``z`` listed
    ``k`` times becomes ``z + spread e^{2 pi j i / k}``, ``i = 0 .. k-1`` (complex ones by the
    same rule, with their conjugates listed as well). The inverse depends analytically on the
    zeros, and the cluster's mean and symmetric functions are those of the repeated root, so the
    partial fractions of the spread zeros (distinct) give the repeated root's inverse to
    ``O(spread^2)``; evaluated with enough digits that the ``1/spread^(k-1)`` residues cancel."""
    out = []
    for z in dict.fromkeys(zeros):
        k = zeros.count(z)
        out += [mp.mpc(z) + (mp.mpf(spread) * mp.exp(2j * mp.pi * i / k) if k > 1 else 0) for i in range(k)]
    return out


def continuous_roots(zeros: list, den: list, pieces: list, t: list[float]) -> list[float]:
    """``u_d(t)`` of ``G(s) = prod (s - z_i) / den`` for distinct (mpmath) zeros, e.g. the
    clusters of ``repeated``; computed with 150 digits."""
    with mp.workdps(150):
        q, fractions = _fractions(zeros, den)
        return _continuous(q, fractions, pieces, t)


def discrete_roots(zeros: list, den: list, y, k: list[int]) -> list[float]:
    """``u[k]`` of ``G(z) = prod (z - z_i) / den`` for distinct (mpmath) zeros (see
    ``continuous_roots``)."""
    with mp.workdps(150):
        q, fractions = _fractions(zeros, den)
        return _discrete(q, fractions, y, k)


def continuous(num: list, den: list, pieces: list, t: list[float]) -> list[float]:
    """``u_d(t)`` of ``G(s) = num/den`` for the piecewise-polynomial reference."""
    q, fractions = _split(num, den)
    return _continuous(q, fractions, pieces, t)


def _continuous(q: list, fractions: list, pieces: list, t: list[float]) -> list[float]:
    r = len(q) - 1
    y_end = _y_end(pieces)
    out = []
    for tv in t:
        tm = mp.mpf(tv)
        u = sum((q[r - k] * _y_deriv(pieces, k, tm) for k in range(r + 1)), mp.mpf(0))
        for z, c in fractions:
            u += c * _convolution(z, pieces, y_end, tm)
        out.append(float(mp.re(u)))
    return out


def _antiderivative(z, c: list, a, tau, t):
    """``F(tau)`` with ``dF/dtau = e^{z (t - tau)} P(tau)``, ``P = sum c_j (tau - a)^j``."""
    s = mp.mpf(0)
    k = 0
    d = c
    while d:
        s += _poly_eval(d, tau - a) / z ** (k + 1)
        d = _poly_deriv(d, 1)
        k += 1
    return -mp.exp(z * (t - tau)) * s


def _convolution(z, pieces: list, y_end, t):
    """``w(t)`` with ``w' = z w + y``, bounded: causal for ``Re z < 0``, anti-causal else."""
    segments = [(a, b, c) for a, b, c in pieces] + [(pieces[-1][1], mp.inf, [y_end])]
    total = mp.mpf(0)
    if mp.re(z) < 0:
        for a, b, c in segments:
            lo, hi = a, min(b, t)
            if hi > lo:
                total += _antiderivative(z, c, a, hi, t) - _antiderivative(z, c, a, lo, t)
        return total
    for a, b, c in segments:
        lo, hi = max(a, t), b
        if hi > lo:
            upper = mp.mpf(0) if hi == mp.inf else _antiderivative(z, c, a, hi, t)
            total -= upper - _antiderivative(z, c, a, lo, t)
    return total


def discrete(num: list, den: list, y, k: list[int]) -> list[float]:
    """``u[k]`` of ``G(z) = num/den`` for samples ``y[j]`` (``y[0]`` held before, ``y[-1]`` after)."""
    q, fractions = _split(num, den)
    return _discrete(q, fractions, y, k)


def _discrete(q: list, fractions: list, y, k: list[int]) -> list[float]:
    r = len(q) - 1
    y = [mp.mpf(v) for v in y]
    n = len(y)

    def at(j: int) -> mp.mpf:
        return y[min(max(j, 0), n - 1)]

    out = []
    for kk in k:
        u = sum((q[r - j] * at(kk + j) for j in range(r + 1)), mp.mpf(0))
        for z, c in fractions:
            u += c * _geometric(z, at, y[0], y[-1], n, kk)
        out.append(float(mp.re(u)))
    return out


def _geometric(z, at, first, last, n: int, k: int):
    """``w[k]`` with ``w[j+1] = z w[j] + y[j]``, bounded."""
    if abs(z) < 1:
        # w[k] = sum_{j<k} z^(k-1-j) y[j]; y[j] = first for j < 0.
        # and y[j] = last for j >= n, summed in closed form.
        lo = min(k, 0)
        mid = min(k, n)
        total = sum((z ** (k - 1 - j) * at(j) for j in range(lo, mid)), mp.mpf(0))
        if k > n:
            total += last * (1 - z ** (k - n)) / (1 - z)
        return total + first * z ** (k - lo) / (1 - z)
    # w[k] = -sum_{j>=k} z^(k-1-j) y[j]; y[j] = last for j >= n.
    hi = max(k, n)
    total = -sum((z ** (k - 1 - j) * at(j) for j in range(k, hi)), mp.mpf(0))
    return total - last * z ** (k - 1 - hi) / (1 - 1 / z)
