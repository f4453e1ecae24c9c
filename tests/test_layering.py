import doctest
import subprocess
import sys

import imubench.metrics

FORBIDDEN = ("h5py", "ezc3d", "mujoco", "can", "cantools", "matplotlib", "rich", "vqf", "imubench.io", "imubench.sim", "imubench.hwdrivers")


def test_pure_core_imports_no_io_or_heavy_libraries():
    code = (
        "import sys, imubench.core, imubench.core.earth, imubench.markers, imubench.metrics, imubench.score, imubench.sync, imubench.evaluate, "
        "imubench.estimators.ic3, imubench.audit, imubench.sync.gross, imubench.sync.physics; "
        f"print([m for m in {FORBIDDEN!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_metrics_doctest():
    result = doctest.testmod(imubench.metrics)
    assert result.attempted > 0 and result.failed == 0


def test_the_command_line_starts_without_its_heavy_libraries():
    """``imubench --help`` and the score path's modules load none of the libraries that take a second to
    import; each subcommand imports what it uses (bench/startup.py times it)."""
    code = (
        "import sys, runpy\n"
        "sys.argv = ['imubench', '--help']\n"
        "try:\n    runpy.run_module('imubench', run_name='__main__')\nexcept SystemExit:\n    pass\n"
        "import imubench.loading, imubench.evaluate, imubench.sync.fast, imubench.io\n"
        "heavy = sorted(m for m in ('scipy.spatial', 'scipy.optimize', 'can', 'cantools', 'matplotlib', 'numba', 'h5py', "
        "'mujoco', 'dask', 'rich', 'rosbags', 'pandas', 'pyarrow') if m in sys.modules)\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "HEAVY []" in out, out[-500:]
