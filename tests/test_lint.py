"""The tree stays lint-clean and formatted: ``ruff check`` and ``ruff format --check`` with the settings of
pyproject.toml ([tool.ruff]) pass on the whole repository. The probes show that those settings are the ones in
force (a line of 121 characters and unsorted imports are refused, 120 characters pass) and that every source
folder is among the files ruff looks at, so a clean run means a checked tree, not an empty one."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ruff") is None, reason="ruff is not installed (pip install -e '.[test]')"
)


def ruff(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m ruff`` in the repository root without writing its cache there."""
    return subprocess.run(
        [sys.executable, "-m", "ruff", *args, "--no-cache"],
        cwd=ROOT,
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
    )


def shown(result: subprocess.CompletedProcess) -> str:
    return f"exit {result.returncode}\n{result.stdout}\n{result.stderr}"


def test_ruff_check_passes_on_the_repository():
    result = ruff("check", ".")
    assert result.returncode == 0, shown(result)


def test_ruff_format_check_passes_on_the_repository():
    result = ruff("format", "--check", ".")
    assert result.returncode == 0, shown(result)


@pytest.mark.parametrize("folder", ["warpsph", "render", "tests", "benchmarks"])
def test_every_source_folder_is_checked(folder):
    result = ruff("check", "--show-files", ".")
    assert result.returncode == 0, shown(result)
    files = {Path(line.strip()).resolve() for line in result.stdout.splitlines() if line.strip()}
    ours = sorted(p.resolve() for p in (ROOT / folder).rglob("*.py") if "__pycache__" not in p.parts)
    assert ours, folder
    missing = [str(p.relative_to(ROOT)) for p in ours if p not in files]
    assert not missing, f"ruff does not look at {missing}"


@pytest.mark.parametrize(
    "source, refused",
    [
        ('x = "' + "a" * 114 + '"\n', None),  # 120 characters: the limit itself
        ('x = "' + "a" * 115 + '"\n', "E501"),
        ("import sys\nimport os\n\nprint(os, sys)\n", "I001"),
        ("import os\n", "F401"),
        ("x = 1 \n", "W291"),
    ],
)
def test_the_configured_rules_are_in_force(source, refused):
    result = ruff("check", "--output-format", "concise", "--stdin-filename", "warpsph/_probe.py", "-", stdin=source)
    if refused is None:
        assert result.returncode == 0, shown(result)
    else:
        assert result.returncode == 1 and refused in result.stdout, shown(result)


def test_unformatted_code_is_refused():
    result = ruff("format", "--check", "--stdin-filename", "warpsph/_probe.py", "-", stdin="x = [1,2]\n")
    assert result.returncode == 1, shown(result)
