"""How often imubench's intervals hold the truth, on processes whose answer is known.

Each function draws seeded recordings of a process with a known answer (errors correlated in time as a
stationary AR(1), the usual shape of an attitude filter's error), runs the interval under test on each, and
counts how often it holds the answer: the RMS's moving-block bootstrap (:func:`imubench.measures.metrics.bootstrap_rms_ci`),
the NEES's interval (:func:`imubench.measures.metrics.consistency`), the paired test's
(:func:`imubench.measures.metrics.paired_rms_difference`, with ``compare``'s block, :func:`imubench.measures.metrics.paired_block`) and the heading drift's
(:func:`imubench.measures.over_time.drift_rate`). The tests run them on a couple of hundred recordings and hold the
coverage near its nominal rate; ``python bench/known_answers.py`` runs them on more and writes the figures that
docs/results.md quotes. Recording ``k`` of a run is the same whatever the number of recordings asked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from imubench.core import rotations as rot


@dataclass(frozen=True)
class Coverage:
    """``hits`` of ``n`` recordings whose interval held the known answer."""

    hits: int
    n: int

    @property
    def fraction(self) -> float:
        return self.hits / self.n if self.n else float("nan")


def ar1(rng: np.random.Generator, n: int, phi: float, *, columns: int | None = None) -> np.ndarray:
    """A stationary AR(1) of unit variance and coefficient ``phi`` (correlation time ``-1 / ln(phi)`` samples):
    ``n`` samples, or ``(n, columns)`` independent columns."""
    shape = (n,) if columns is None else (n, columns)
    white = rng.normal(size=shape) * np.sqrt(1.0 - phi**2)
    start = rng.normal(size=(1, *shape[1:])) * phi  # the filter's state before the first sample: a stationary draw
    return lfilter([1.0], [1.0, -phi], white, axis=0, zi=start)[0]


def random_covariances(rng: np.random.Generator, n: int, scale_rad: float = 0.01) -> np.ndarray:
    """``n`` random attitude covariances (n, 3, 3), rad^2, of about ``scale_rad`` squared, well conditioned."""
    a = rng.normal(0.0, scale_rad, (n, 3, 3))
    return a @ np.swapaxes(a, 1, 2) + np.eye(3) * (0.2 * scale_rad) ** 2


def errors_with_covariance(rng: np.random.Generator, cov: np.ndarray, d: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Random reference attitudes ``q_ref`` (T, 4) and device attitudes ``q_dev = q_ref exp(d)``, whose error ``d``
    (body frame, rad) is drawn ``N(0, cov[t])`` per sample, or given (T, 3)."""
    if d is None:
        d = np.einsum("tij,tj->ti", np.linalg.cholesky(cov), rng.normal(size=(len(cov), 3)))
    q_ref = rot.random(len(d), rng)
    return q_ref, rot.multiply(q_ref, rot.from_rotvec(d))


def rms_interval(recordings: int, *, block: int = 100, n_boot: int = 400) -> Coverage:
    """The RMS's 95 % moving-block bootstrap interval (``block`` samples) on AR(1) errors of RMS 1 (4,000 samples,
    correlation time 10 samples): how often it holds 1."""
    from imubench.measures.metrics import bootstrap_rms_ci

    hits = 0
    for k in range(recordings):
        x = ar1(np.random.default_rng([1, k]), 4000, 0.9)
        lo, hi = bootstrap_rms_ci(x, block=block, n_boot=n_boot, seed=k)
        hits += bool(lo[0] <= 1.0 <= hi[0])
    return Coverage(hits, recordings)


def nees_interval(recordings: int, case: str, *, n_boot: int = 300) -> Coverage:
    """The NEES interval (95 %) on errors drawn with the stated covariance, so that the mean NEES is 3: ``case``
    ``"independent"`` (1,000 samples, a covariance per sample) or ``"correlated"`` (4,000 samples of one covariance,
    an AR(1) over about 50 samples). Also counted: the verdict is "consistent" exactly when the interval holds 3
    (a mismatch raises)."""
    from imubench.measures.metrics import consistency, nees

    if case not in ("independent", "correlated"):
        raise ValueError(f"case must be 'independent' or 'correlated', got {case!r}")
    hits = 0
    for k in range(recordings):
        rng = np.random.default_rng([2, k])
        if case == "independent":
            cov = random_covariances(rng, 1000)
            q_ref, q_dev = errors_with_covariance(rng, cov)
        else:
            cov = np.tile(random_covariances(rng, 1)[0], (4000, 1, 1))
            q_ref, q_dev = errors_with_covariance(rng, cov, ar1(rng, 4000, 0.98, columns=3) @ np.linalg.cholesky(cov[0]).T)
        c = consistency(nees(q_ref, q_dev, cov), n_boot=n_boot)
        inside = bool(c.ci[0] <= 3.0 <= c.ci[1])
        if inside != (c.verdict == "consistent"):
            raise AssertionError(f"recording {k}: interval {c.ci} but verdict {c.verdict!r}")
        hits += inside
    return Coverage(hits, recordings)


def paired_interval(recordings: int, tau_samples: float, *, single_samples: bool = False, n_boot: int = 500) -> Coverage:
    """The paired test's 95 % interval of RMS(B) - RMS(A) on two runs of 3,000 samples at 100 Hz whose errors are
    AR(1) in time (correlation ``tau_samples``), share a part, and differ in RMS by a known amount; with compare's
    block (:func:`imubench.measures.metrics.paired_block`: ten blocks), or single samples if ``single_samples``."""
    from imubench.measures.metrics import paired_block, paired_rms_difference

    n, sigma, shared_sigma = 3000, 0.3, 0.2
    truth = np.sqrt(1.1**2 + sigma**2 + shared_sigma**2) - np.sqrt(1.0 + sigma**2 + shared_sigma**2)
    phi = float(np.exp(-1.0 / tau_samples))
    block = 1 if single_samples else paired_block(np.arange(n) / 100.0)
    hits = 0
    for k in range(recordings):
        rng = np.random.default_rng([3, k])
        x, y, shared = (s * ar1(rng, n, phi) for s in (sigma, sigma, shared_sigma))
        lo, hi = paired_rms_difference(1.0 + x + shared, 1.1 + y + shared, block=block, n_boot=n_boot, seed=k).ci_deg
        hits += bool(lo <= truth <= hi)
    return Coverage(hits, recordings)


def drift_interval(recordings: int, *, block_s: float | None = None, n_boot: int = 400) -> Coverage:
    """The heading drift rate's 95 % interval on a slope of 0.3 deg/min under AR(1) noise of 1 deg with a 5 s
    correlation time (ten minutes at 10 Hz): how often it holds 0.3; ``block_s`` as :func:`drift_rate`'s (None:
    its default)."""
    from imubench.measures.over_time import drift_rate

    t = np.arange(0.0, 600.0, 0.1)
    phi = float(np.exp(-0.1 / 5.0))
    hits = 0
    for k in range(recordings):
        y = 0.3 * t / 60.0 + ar1(np.random.default_rng([4, k]), len(t), phi)
        lo, hi = drift_rate(t, y, block_s=block_s, n_boot=n_boot, seed=k).ci_deg_per_min
        hits += bool(lo <= 0.3 <= hi)
    return Coverage(hits, recordings)
