"""Speed of synchronisation and alignment (pytest-benchmark).

Run: python -m pytest bench/test_speed_sync.py --benchmark-enable -s
The goals: the fast method at most 0.5 s per device on trial B; GA+DTW (500 x 200) at most
60 s on trial A (10,000 Vicon samples) on this 2-core machine.
"""

import numpy as np
import pytest
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.loading import markers_to_attitude
from imubench.sim import load_trial, simulate
from imubench.sync.fast import align_fast
from imubench.sync.ga_dtw import align_ga_dtw


def clean_device(trial):
    sim = simulate(load_trial(trial), 0)
    dev, *_ = device_stream(sim, "ic3", 0.5, np.random.default_rng(7))
    return markers_to_attitude(sim.vicon), dev


@pytest.fixture(scope="module")
def trial_b():
    return clean_device("B")


def test_fast_method_trial_b(benchmark, trial_b):
    ref, dev = trial_b
    benchmark.pedantic(align_fast, args=(ref, dev), rounds=5, iterations=1, warmup_rounds=1)


def test_ga_dtw_trial_a(benchmark):
    ref, dev = clean_device("A")
    align_ga_dtw(ref.subset(ref.t_s < 5), dev)  # compile outside the timing
    result = benchmark.pedantic(align_ga_dtw, args=(ref, dev), rounds=1, iterations=1)
    print(f"\nGA+DTW trial A: {result.alignment.runtime_s:.1f} s, {result.alignment.diagnostics['evaluations']} evaluations, "
          f"{len(ref)} reference samples, band {result.alignment.diagnostics['band_samples']} samples")
