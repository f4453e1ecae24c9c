"""imubench's build backend: setuptools', and for an editable install (``pip install -e .``, the README's set-up) the
numba kernel a first WB-3 estimate needs compiled into numba's cache beside its source, so that the first run after
installing does not wait for the compiler (issue 26). numba keys that cache on the source file's time and size and on
numba's version: the build's numba is the one the project requires, and a cache that does not match is compiled
again on first use, as without this step. A wheel install moves the sources, so it skips the step.
"""

from __future__ import annotations

import importlib.util
import re
import sys
import time
from pathlib import Path

from setuptools import build_meta as _setuptools

# every other hook is setuptools' own
build_sdist = _setuptools.build_sdist
build_wheel = _setuptools.build_wheel
get_requires_for_build_sdist = _setuptools.get_requires_for_build_sdist
get_requires_for_build_wheel = _setuptools.get_requires_for_build_wheel
prepare_metadata_for_build_wheel = _setuptools.prepare_metadata_for_build_wheel
prepare_metadata_for_build_editable = _setuptools.prepare_metadata_for_build_editable

KERNEL = Path(__file__).resolve().parents[1] / "src" / "imubench" / "estimators" / "wb3_kernel.py"


def get_requires_for_build_editable(config_settings=None):
    """setuptools' own, and what the kernel is compiled with (the project's numpy and numba)."""
    from tomllib import loads

    wanted = loads((KERNEL.parents[3] / "pyproject.toml").read_text())["project"]["dependencies"]
    return [*_setuptools.get_requires_for_build_editable(config_settings),
            *(d for d in wanted if re.match(r"[A-Za-z0-9_.-]+", d).group() in ("numpy", "numba"))]


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    """setuptools' editable wheel, then the WB-3 kernel compiled into its cache (a failure only says so: the kernel then
    compiles on first use)."""
    wheel = _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
    start = time.perf_counter()
    try:
        spec = importlib.util.spec_from_file_location("imubench.estimators.wb3_kernel", KERNEL)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        module.compile_ahead()
        print(f"imubench: compiled the WB-3 kernel into numba's cache in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    except Exception as err:  # noqa: BLE001 - the install goes on: the kernel compiles on first use instead
        print(f"imubench: the WB-3 kernel was not compiled at install ({type(err).__name__}: {err}); it compiles on first use",
              file=sys.stderr)
    return wheel
