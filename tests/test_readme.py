import re
import subprocess
import sys

from conftest import REPO


def readme_commands():
    return re.findall(r"```sh\n(.+?)\n```", (REPO / "README.md").read_text(), flags=re.S)


def test_readme_starts_with_the_two_setup_commands():
    text = (REPO / "README.md").read_text()
    blocks = readme_commands()
    assert len(blocks[0].splitlines()) == 1 and len(blocks[1].splitlines()) == 1
    assert text.index(blocks[1]) < text.index("imubench measures")  # both before anything else
    assert "imubench paper" in blocks[0] and "pytest" in blocks[1]


def test_ci_runs_the_readme_test_command():
    ci = (REPO / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert ci == readme_commands()[1]


def test_readme_python_example_runs(tmp_path):
    code = re.search(r"```python\n(.+?)\n```", (REPO / "README.md").read_text(), flags=re.S).group(1)
    (tmp_path / "data").symlink_to(REPO / "data")  # the example runs from a clone's top folder
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert abs(float(proc.stdout) - 1.3817) < 1e-3


def test_the_readme_is_a_guide_not_a_changelog():
    """At most 200 lines and none over 300 characters: the measured figures and the status per issue live in
    docs/results.md, which the README links."""
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 200 and max(map(len, lines)) <= 300
    assert "docs/results.md" in "\n".join(lines)
