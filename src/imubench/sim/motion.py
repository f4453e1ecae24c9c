"""Smooth joint profiles of the L-frame: angle, rate and acceleration in closed form.

Each of the three hinges (yaw, pitch, roll) follows a profile built from one of two kinds
of segment, drawn from the trial's seed:

* ``swings``: ``count`` rotations out and back, ``theta(t) = A sin^4(pi t / T)`` on each
  segment of length ``T``. Angle, rate, acceleration and jerk are zero at both ends, so the
  angular acceleration is continuous. Its peak rate is ``PEAK_RATE_FACTOR * A / T``; each
  rotation draws an amplitude (uniform) and a peak rate (log-uniform, so slow and fast
  rotations are equally represented) and signs alternate. The rotations are spread over the
  active part of the trial with random pauses between them (Dirichlet shares of the time left).
  Every draw is used (no rejection, so the stated laws are the ones sampled): where the drawn
  rotations would take more than ``MAX_BUSY`` of the active time, every peak rate of that joint
  is multiplied by one common factor, ``rate_scale`` (>= 1), that makes them fit. The rates are
  then log-uniform over the stated range times that factor; a factor over ``MAX_RATE_SCALE`` is
  an error (the stated ranges would not describe the motion). The built-in trials' ranges are
  chosen so that the factor is 1 on 92-97 % of seeds of A, C and D (78 % of pitch90) and at
  most 1.23 over 1,000 seeds (tests/test_sim_trials.py; bench/simulate_seeds.py).
* ``sines``: free motion, a sum of ``components`` sinusoids with random frequencies, phases
  and amplitudes, faded in and out by a quintic smoothstep over ``ramp_s`` (C2 continuous).

All angles here are radians, rates rad/s, accelerations rad/s^2; the trial files use
degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError

FloatArray = NDArray[np.float64]

#: max over a segment of d/dt [A sin^4(pi t/T)] is PEAK_RATE_FACTOR * A / T (at pi t/T = pi/3).
PEAK_RATE_FACTOR = 4.0 * np.pi * 3.0 * np.sqrt(3.0) / 16.0
#: The swings of a joint take at most this share of the active time (the rest is pauses).
MAX_BUSY = 0.9
#: A trial whose drawn swings would need their rates scaled by more than this is an error: its stated
#: ranges do not describe the motion (the built-in trials need at most 1.23 over 1,000 seeds).
MAX_RATE_SCALE = 1.5


@dataclass(frozen=True)
class Swings:
    """``count`` out-and-back rotations; amplitudes in rad, peak rates in rad/s, as (low, high)."""

    count: int
    amplitude_rad: tuple[float, float]
    peak_rate_rad_s: tuple[float, float]


@dataclass(frozen=True)
class Sines:
    """A faded sum of ``components`` sinusoids whose amplitudes add up to at most ``amplitude_rad``."""

    components: int
    amplitude_rad: float
    frequency_hz: tuple[float, float]
    ramp_s: float = 2.0


Profile = Swings | Sines


@dataclass(frozen=True)
class SwingPlan:
    """The drawn swings of one joint: amplitudes (rad, signed), peak rates (rad/s, after the scale),
    durations and start times (s), and the common ``rate_scale`` (>= 1) that made them fit."""

    amplitude_rad: FloatArray
    peak_rate_rad_s: FloatArray
    duration_s: FloatArray
    start_s: FloatArray
    rate_scale: float


def plan_swings(spec: Swings, start_s: float, end_s: float, rng: np.random.Generator) -> SwingPlan:
    """Draw ``spec``'s swings over ``[start_s, end_s]``: amplitudes uniform, peak rates log-uniform, both
    as stated and every draw used; all rates of the joint scaled by one factor where the swings would
    take more than :data:`MAX_BUSY` of the time; random pauses between them."""
    span = end_s - start_s
    if not span > 0:
        raise ImubenchError(f"the active time {span:.3g} s leaves no time for {spec.count} swings")
    amp = rng.uniform(*spec.amplitude_rad, spec.count)
    rate = np.exp(rng.uniform(*np.log(spec.peak_rate_rad_s), spec.count))
    dur = PEAK_RATE_FACTOR * amp / rate
    scale = max(1.0, float(dur.sum()) / (MAX_BUSY * span))
    if scale > MAX_RATE_SCALE:
        raise ImubenchError(
            f"{spec.count} swings with amplitudes {np.degrees(spec.amplitude_rad).round(1).tolist()} deg and peak rates "
            f"{np.degrees(spec.peak_rate_rad_s).round(1).tolist()} deg/s do not fit in {span:.1f} s: they would need rates "
            f"{scale:.2g} times the stated ones; lower the count or the amplitudes, or raise the rates or the duration")
    rate, dur = rate * scale, dur / scale
    pauses = rng.dirichlet(np.full(spec.count + 1, 4.0)) * (span - dur.sum())
    starts = start_s + np.cumsum(pauses[:-1]) + np.concatenate(([0.0], np.cumsum(dur[:-1])))
    signed = amp * np.where(np.arange(spec.count) % 2 == 0, 1.0, -1.0)
    return SwingPlan(signed, rate, dur, starts, scale)


def _swings(plan: SwingPlan, t: FloatArray) -> tuple[FloatArray, ...]:
    starts, dur, amp = plan.start_s, plan.duration_s, plan.amplitude_rad
    th, w, a = (np.zeros_like(t) for _ in range(3))
    for s0, T, A in zip(starts, dur, amp):
        lo, hi = np.searchsorted(t, [s0, s0 + T])
        if lo == hi:
            continue
        k = np.pi / T
        u = k * (t[lo:hi] - s0)
        s, c = np.sin(u), np.cos(u)
        th[lo:hi] = A * s**4
        w[lo:hi] = 4 * A * k * s**3 * c
        a[lo:hi] = 4 * A * k**2 * (3 * s**2 * c**2 - s**4)
    return th, w, a


def _smoothstep(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Quintic 6x^5 - 15x^4 + 10x^3 on [0, 1] and its first two derivatives (in x)."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2), 30 * x**2 * (1 - x) ** 2, 60 * x * (1 - x) * (1 - 2 * x)


@dataclass(frozen=True)
class SinePlan:
    """The drawn sinusoids of one joint: amplitudes (rad), angular frequencies (rad/s), phases (rad)."""

    spec: Sines
    start_s: float
    end_s: float
    amplitude_rad: FloatArray
    omega_rad_s: FloatArray
    phase_rad: FloatArray


def plan_sines(spec: Sines, start_s: float, end_s: float, rng: np.random.Generator) -> SinePlan:
    """Draw ``spec``'s sinusoids: amplitude weights uniform in [0.5, 1], frequencies and phases uniform."""
    if end_s - start_s < 2 * spec.ramp_s:
        raise ImubenchError(f"the active time {end_s - start_s:.1f} s is shorter than two ramps of {spec.ramp_s} s")
    weights = rng.uniform(0.5, 1.0, spec.components)
    amp = spec.amplitude_rad * weights / weights.sum()
    omega = 2 * np.pi * rng.uniform(*spec.frequency_hz, spec.components)
    phase = rng.uniform(0.0, 2 * np.pi, spec.components)
    return SinePlan(spec, start_s, end_s, amp, omega, phase)


def _sines(plan: SinePlan, t: FloatArray) -> tuple[FloatArray, ...]:
    spec, start_s, end_s, amp, omega, phase = plan.spec, plan.start_s, plan.end_s, plan.amplitude_rad, plan.omega_rad_s, plan.phase_rad
    tt = t[:, None] - start_s
    arg = omega * tt + phase
    sin = np.sin(arg)
    f = (amp * (sin - np.sin(phase))).sum(axis=1)  # starts from zero
    df = (amp * omega * np.cos(arg)).sum(axis=1)
    ddf = -(amp * omega**2 * sin).sum(axis=1)
    up, dup, ddup = _smoothstep((t - start_s) / spec.ramp_s)
    down, ddown, dddown = _smoothstep((end_s - t) / spec.ramp_s)
    g = up * down
    dg = dup / spec.ramp_s * down - up * ddown / spec.ramp_s
    ddg = ddup / spec.ramp_s**2 * down - 2 * dup * ddown / spec.ramp_s**2 + up * dddown / spec.ramp_s**2
    return g * f, dg * f + g * df, ddg * f + 2 * dg * df + g * ddf


class JointMotion:
    """The motion of the hinges ``joints``, drawn once: call it with any times (a whole trial or
    one stretch of it at a time) for ``qpos, qvel, qacc`` (T, 3) there.

    Args:
        profiles: joint name -> profile; a joint without one stays at its initial angle.
        initial_rad: the joints' angles at rest, rad.
        active_s: (start, end) seconds of the moving part; the L-frame rests before and after.
        rng: the motion's random generator (each joint draws from it in ``joints`` order).
    """

    def __init__(
        self,
        profiles: dict[str, Profile],
        *,
        initial_rad: tuple[float, float, float],
        active_s: tuple[float, float],
        rng: np.random.Generator,
        joints: tuple[str, ...] = ("yaw", "pitch", "roll"),
    ) -> None:
        unknown = set(profiles) - set(joints)
        if unknown:
            raise ImubenchError(f"unknown joints {sorted(unknown)}: the joints are {list(joints)}")
        self.initial_rad = np.asarray(initial_rad, dtype=float)
        self.plans: dict[int, SwingPlan | SinePlan] = {}
        for j, name in enumerate(joints):
            spec = profiles.get(name)
            if spec is not None:
                plan = plan_swings if isinstance(spec, Swings) else plan_sines
                self.plans[j] = plan(spec, *active_s, rng)

    def __call__(self, t_s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``qpos, qvel, qacc`` (T, 3) at the times ``t_s`` (seconds, increasing); each sample depends
        only on its own time, so stretches of a trial evaluated apart join exactly."""
        qpos = np.tile(self.initial_rad, (len(t_s), 1))
        qvel = np.zeros_like(qpos)
        qacc = np.zeros_like(qpos)
        for j, plan in self.plans.items():
            th, w, a = (_swings if isinstance(plan, SwingPlan) else _sines)(plan, t_s)
            qpos[:, j] += th
            qvel[:, j] = w
            qacc[:, j] = a
        return qpos, qvel, qacc


def joint_motion(
    t_s: FloatArray,
    profiles: dict[str, Profile],
    *,
    initial_rad: tuple[float, float, float],
    active_s: tuple[float, float],
    rng: np.random.Generator,
    joints: tuple[str, ...] = ("yaw", "pitch", "roll"),
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``qpos, qvel, qacc`` (T, 3) of the hinges ``joints`` at times ``t_s``: :class:`JointMotion` drawn
    and evaluated at once (the arguments are its)."""
    return JointMotion(profiles, initial_rad=initial_rad, active_s=active_s, rng=rng, joints=joints)(t_s)
