"""Speed of the virtual lab (pytest-benchmark).

Run: python -m pytest bench/test_speed_sim.py --benchmark-enable
"""

import numpy as np

from imubench.sim.playback import load_model, playback


def test_playback_100s_at_1khz(benchmark):
    t = np.arange(0, 100, 0.001)  # trial A's length at the truth rate
    w = 2 * np.pi * 0.45
    zero = np.zeros_like(t)
    qpos = np.column_stack([zero, zero, 1.5 * np.sin(w * t)])
    qvel = np.column_stack([zero, zero, 1.5 * w * np.cos(w * t)])
    qacc = np.column_stack([zero, zero, -1.5 * w**2 * np.sin(w * t)])
    model = load_model()
    benchmark.pedantic(playback, args=(t, qpos, qvel, qacc), kwargs={"model": model}, rounds=3, iterations=1)


def test_simulate_and_write_trial_a(benchmark, tmp_path):
    """The issue's budget: simulating and writing trial A (100 s) in at most 2 s."""
    from imubench.sim import load_trial, simulate, write_folder

    trial = load_trial("A")
    runs = iter(range(100))

    def simulate_and_write():
        write_folder(simulate(trial, 0), tmp_path / f"run{next(runs)}")

    benchmark.pedantic(simulate_and_write, rounds=3, iterations=1, warmup_rounds=1)
