import fnmatch
import tomllib

from conftest import REPO

PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_is_listed_in_pyproject():
    listed = set(PYPROJECT["packages"])
    found = {".".join(p.parent.relative_to(REPO / "src").parts) for p in (REPO / "src").rglob("__init__.py")}
    found |= {".".join(("imubench", *p.parent.relative_to(REPO).parts)) for p in (REPO / "hwdrivers").rglob("__init__.py")}
    assert found | {"imubench.sim_models"} == listed


def test_the_wb3_dbc_ships_as_package_data():
    from importlib.resources import files

    assert "*.dbc" in PYPROJECT["package-data"]["imubench.io"]
    assert (files("imubench.io") / "wb3.dbc").is_file()


def test_every_model_and_trial_file_ships_as_package_data():
    from importlib.resources import files

    globs = PYPROJECT["package-data"]["imubench.sim_models"]
    data = [p.relative_to(REPO / "sim_models").as_posix() for p in (REPO / "sim_models").rglob("*") if p.is_file() and p.suffix in (".xml", ".toml")]
    assert len(data) >= 8 and "defaults.toml" in data and "trials/A.toml" in data
    for rel in data:
        assert any(fnmatch.fnmatch(rel, g) and rel.count("/") == g.count("/") for g in globs), rel
        assert (files("imubench.sim_models") / rel).is_file()


def test_the_install_compiles_the_wb3_kernel_with_the_projects_numpy_and_numba():
    """build_backend/imubench_build.py: an editable install asks for setuptools and for the project's own numpy and numba
    pins (numba's cache is kept only by the numba that made it), and the sdist carries the backend."""
    import sys
    import tomllib

    sys.path.insert(0, str(REPO / "build_backend"))
    try:
        import imubench_build
    finally:
        sys.path.pop(0)
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert project["build-system"]["build-backend"] == "imubench_build" and project["build-system"]["backend-path"] == ["build_backend"]
    pins = [d for d in project["project"]["dependencies"] if d.startswith(("numpy", "numba"))]
    needs = imubench_build.get_requires_for_build_editable()
    assert len(pins) == 2 and all(p in needs for p in pins) and imubench_build.KERNEL.is_file()
    assert "include build_backend/imubench_build.py" in (REPO / "MANIFEST.in").read_text().splitlines()
