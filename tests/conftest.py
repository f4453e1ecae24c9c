import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings
from scipy.spatial.transform import Rotation

# Property tests: the same examples on every run (CI included) by default; `python -m pytest -m fuzz`
# (or HYPOTHESIS_PROFILE=fuzz) runs the property tests alone with fresh examples, 50 times as many of
# them (fuzz_examples), for a deliberate search.
settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
settings.register_profile("fuzz", derandomize=False, deadline=None, print_blob=True)
FUZZ = os.environ.get("HYPOTHESIS_PROFILE") == "fuzz"


def pytest_configure(config):
    global FUZZ
    FUZZ = FUZZ or "fuzz" in (config.getoption("markexpr") or "").split()
    settings.load_profile("fuzz" if FUZZ else "ci")


def fuzz_examples(n: int) -> int:
    """A property test's example count: ``n``, or 50 times as many under the fuzz profile."""
    return 50 * n if FUZZ else n

REPO = Path(__file__).resolve().parents[1]
BROAD_02 = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"


def documented(path: str, pattern: str) -> tuple[float, float]:
    """The figure that the document ``path`` (``README.md``, ``docs/tutorial.md``...) prints where ``pattern``
    (one group; whitespace folded to single spaces) matches exactly once, and half its last printed digit: a test
    that computes the figure holds the document to it."""
    import re

    found = re.findall(pattern, " ".join((REPO / path).read_text().split()))
    assert len(found) == 1, f"{path}: {len(found)} matches for {pattern!r}"
    text = found[0]
    mantissa = text.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    return float(text), 0.5 * 10.0 ** (exponent - decimals)


_SIMULATED: dict[tuple[str, int], Path] = {}


def simulated_folder(tmp_path_factory, trial: str, seed: int, *overrides: str) -> Path:
    """A recording folder of ``trial`` and ``seed`` (with ``--set`` ``overrides``) written by ``imubench simulate``, once
    per test session (the same seed gives the same files; tests read these folders, and copy one before changing it)."""
    from imubench.cli.main import main

    if (trial, seed, *overrides) not in _SIMULATED:
        out = tmp_path_factory.mktemp("sim") / trial
        assert main(["-q", "simulate", trial, "--out", str(out), "--seed", str(seed), *(a for o in overrides for a in ("--set", o))]) == 0
        _SIMULATED[trial, seed, *overrides] = out
    return _SIMULATED[trial, seed, *overrides]


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_quats(rng, n):
    """n uniform random rotations as scalar-first quaternions (random sign)."""
    q = Rotation.random(n, random_state=rng).as_quat(scalar_first=True)
    return q * rng.choice([-1.0, 1.0], size=(n, 1))


@pytest.fixture(autouse=True)
def _in_tmp_cwd(tmp_path, monkeypatch):
    # nothing a test runs may write into the checkout
    monkeypatch.chdir(tmp_path)


def pytest_addoption(parser):
    parser.addoption(
        "--hardware", action="store_true",
        help="run the tests marked hardware (a WB-3 on IMUBENCH_CAN_INTERFACE/IMUBENCH_CAN_CHANNEL, an InertiaCube3 "
             "through IMUBENCH_ISENSE_LIBRARY)",
    )


def pytest_collection_modifyitems(config, items):
    if "slow" not in (config.getoption("markexpr") or ""):  # kept out of the default run: select with -m slow
        for item in items:
            if "slow" in item.keywords:
                item.add_marker(pytest.mark.skip(reason="slow: run with -m slow"))
    if config.getoption("--hardware"):
        return
    skip = pytest.mark.skip(reason="needs a real device: run with --hardware")
    for item in items:
        if "hardware" in item.keywords:
            item.add_marker(skip)
