import doctest
import subprocess
import sys

import imubench.metrics

FORBIDDEN = ("h5py", "ezc3d", "mujoco", "can", "cantools", "matplotlib", "rich", "vqf", "imubench.io", "imubench.sim", "imubench.hwdrivers")


def test_pure_core_imports_no_io_or_heavy_libraries():
    code = (
        "import sys, imubench.core, imubench.core.earth, imubench.markers, imubench.metrics, imubench.score, imubench.sync, imubench.evaluate, "
        "imubench.estimators.ic3; "
        f"print([m for m in {FORBIDDEN!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_metrics_doctest():
    result = doctest.testmod(imubench.metrics)
    assert result.attempted > 0 and result.failed == 0
