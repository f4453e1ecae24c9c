import tomllib

from conftest import REPO


def test_every_package_is_listed_in_pyproject():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(REPO / "src").parts) for p in (REPO / "src").rglob("__init__.py")}
    assert found | {"imubench.sim_models"} == listed


def test_models_ship_as_package_data():
    from importlib.resources import files

    assert (files("imubench.sim_models") / "lframe_tripod.xml").is_file()
