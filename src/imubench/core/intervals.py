"""Intervals from a moving-block bootstrap's draws, and the Student t quantile they take (pure numpy and math)."""

from __future__ import annotations

import math

import numpy as np


def _t_two_sided(t: float, dof: int) -> float:
    """P(|T| <= t) for Student's t with an integer ``dof``, in closed form (Abramowitz and Stegun 26.7.3-4: a finite
    sum in cos(theta), theta = atan(t / sqrt(dof)))."""
    theta = math.atan(t / math.sqrt(dof))
    c2, sin = math.cos(theta) ** 2, math.sin(theta)
    if dof % 2 == 1:  # odd: 2/pi (theta + sin cos (1 + 2/3 cos^2 + 2*4/(3*5) cos^4 + ...)), the sum to cos^(dof-2)
        term, total = 1.0, 1.0 if dof > 1 else 0.0
        for k in range(1, (dof - 1) // 2):
            term *= (2 * k) / (2 * k + 1) * c2
            total += term
        return 2.0 / math.pi * (theta + sin * math.cos(theta) * total)
    term, total = 1.0, 1.0  # even: sin (1 + 1/2 cos^2 + 1*3/(2*4) cos^4 + ...), the sum to cos^(dof-2)
    for k in range(1, dof // 2):
        term *= (2 * k - 1) / (2 * k) * c2
        total += term
    return sin * total


def t_quantile(dof: int, p: float) -> float:
    """The ``p`` quantile (0.5 <= p < 1) of Student's t with an integer ``dof`` >= 1: Newton's method on the closed-form
    distribution (:func:`_t_two_sided`) from the normal quantile, to the last few bits (scipy.special's ``stdtrit`` gives
    the same to 1e-12; this spares a score the 0.3 s of importing scipy.special).

    >>> round(t_quantile(9, 0.975), 6), round(t_quantile(1, 0.975), 6)
    (2.262157, 12.706205)
    """
    if not (isinstance(dof, (int, np.integer)) and dof >= 1):
        raise ValueError(f"dof: expected an integer >= 1, got {dof!r}")
    if not 0.5 <= p < 1.0:
        raise ValueError(f"p: expected 0.5 <= p < 1, got {p!r}")
    if p == 0.5:
        return 0.0
    target = 2.0 * p - 1.0
    log_norm = math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2) - 0.5 * math.log(dof * math.pi)
    lo, hi = 0.0, 1.0
    while _t_two_sided(hi, dof) < target:  # a bracket, for the Newton steps that overshoot
        lo, hi = hi, 2.0 * hi
    # the normal quantile (Abramowitz and Stegun 26.2.23, to 4.5e-4) as the first guess
    q = math.sqrt(-2.0 * math.log(1.0 - p))
    z = q - (2.515517 + 0.802853 * q + 0.010328 * q * q) / (1.0 + 1.432788 * q + 0.189269 * q * q + 0.001308 * q**3)
    t = min(max(z, lo), hi)
    for _ in range(100):
        f = _t_two_sided(t, dof) - target
        if f > 0:
            hi = t
        else:
            lo = t
        density = 2.0 * math.exp(log_norm - (dof + 1) / 2 * math.log1p(t * t / dof))
        step = t - f / density if density > 0 else 0.5 * (lo + hi)
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
        if abs(step - t) <= 1e-15 * max(1.0, abs(t)):
            return step
        t = step
    return t


def t_half_width(draws: np.ndarray, m: int, level: float) -> float:
    """Half the width of a t interval (``m - 1`` degrees of freedom) on the standard error of a block bootstrap's
    ``draws`` over ``m`` blocks, with ``m / (m - 1)`` (the blocks' own variance is a sample's): with a few blocks
    of errors correlated in time the draws' percentiles are too narrow (bench/results/known_answers.md: the NEES,
    the paired test's and the drift's intervals use it)."""
    if m < 2:
        return 0.0
    return float(t_quantile(m - 1, 0.5 + level / 2.0) * np.std(draws, ddof=1) * np.sqrt(m / (m - 1)))


def mean_t_interval(values: np.ndarray, level: float) -> tuple[float, float, float]:
    """The mean of independent ``values`` (one per recording: the recordings are independent draws, where a recording's
    samples are not) and its t interval (``n - 1`` degrees of freedom): ``(mean, low, high)``, the interval NaN with
    fewer than two values.

    >>> [round(v, 3) for v in mean_t_interval(np.array([1.0, 2.0, 3.0]), 0.95)]
    [2.0, -0.484, 4.484]
    """
    v = np.asarray(values, dtype=float)
    mean = float(np.mean(v)) if len(v) else float("nan")
    if len(v) < 2:
        return mean, float("nan"), float("nan")
    half = float(t_quantile(len(v) - 1, 0.5 + level / 2.0) * np.std(v, ddof=1) / np.sqrt(len(v)))
    return mean, mean - half, mean + half


def optimal_block(x: np.ndarray) -> float:
    """The moving-block bootstrap's block length (samples) for the mean of the series ``x``, by Politis and White's
    automatic rule (Econometric Reviews 23(1), 2004) with Patton, Politis and White's correction (2009): the
    autocorrelations' flat-top lag window, cut where ``K`` = max(5, log10 n) of them in a row are within
    2 sqrt(log10 n / n) of 0, estimates the spectrum at 0 (``g``) and its first moment (``G``), and the block is
    (2 G^2 / D)^(1/3) n^(1/3) with D = 4/3 g^2; at most min(3 sqrt(n), n/3). A series with no correlation gives 1.

    For AR(1) with coefficient phi the rule's limit is (3/2 (2 phi / (1 - phi^2))^2)^(1/3) n^(1/3)
    (``tests/test_compare_power.py`` holds it there).
    """
    v = np.asarray(x, dtype=float)
    n = len(v)
    if n < 10:
        return 1.0
    v = v - v.mean()
    k_n = max(5, int(np.ceil(np.log10(n))))
    m_max = int(np.ceil(np.sqrt(n))) + k_n
    b_max = float(np.ceil(min(3.0 * np.sqrt(n), n / 3.0)))
    spectrum = np.fft.rfft(v, 2 * n)  # the autocovariances at every lag at once (zero-padded: not circular)
    acov = np.fft.irfft(spectrum * np.conj(spectrum))[: m_max + 1] / n
    if not acov[0] > 0:
        return 1.0
    rho = np.abs(acov[1:] / acov[0])
    bound = 2.0 * np.sqrt(np.log10(n) / n)
    small = rho < bound
    m_hat = m_max - k_n  # no run of K small ones: the largest lag the rule looks at
    for m in range(len(rho) - k_n + 1):
        if small[m : m + k_n].all():
            m_hat = m
            break
    big_m = min(2 * max(m_hat, 1), m_max)
    lags = np.arange(-big_m, big_m + 1)
    t = np.abs(lags) / big_m
    window = np.where(t <= 0.5, 1.0, 2.0 * (1.0 - t)) * (t <= 1.0)
    r = acov[np.abs(lags)]
    g = float(np.sum(window * r))
    moment = float(np.sum(window * np.abs(lags) * r))
    if not g > 0 or moment == 0:
        return 1.0
    d = 4.0 / 3.0 * g**2
    return float(min(max((2.0 * moment**2 / d) ** (1.0 / 3.0) * n ** (1.0 / 3.0), 1.0), b_max))
