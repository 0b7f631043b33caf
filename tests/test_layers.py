"""The package's layers (pyproject.toml's import-linter contract): the stack
holds, an import that goes up breaks it, and docs/architecture.md draws the
same stack."""

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def lint(cwd, pythonpath=None):
    env = None if pythonpath is None else {"PYTHONPATH": str(pythonpath), "PATH": "/usr/bin:/bin"}
    return subprocess.run([str(LINT), "--no-cache"], cwd=cwd, capture_output=True, text=True, timeout=120, env=env)


def test_the_package_is_an_acyclic_stack():
    res = lint(ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "1 kept, 0 broken" in res.stdout


def test_an_import_that_goes_up_breaks_the_stack(tmp_path):
    """The package copied beside the contract, one equation module made to
    import the scene inside a function: the contract names it."""
    package = tmp_path / "site" / "aerotrace"
    shutil.copytree(ROOT / "app", package, ignore=shutil.ignore_patterns("__pycache__"))
    with open(package / "method" / "geometry.py", "a") as f:
        f.write("\n\ndef _upwards():\n    from aerotrace.scene import build\n    return build\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    res = lint(tmp_path, pythonpath=tmp_path / "site")
    assert res.returncode != 0
    assert "aerotrace.method is not allowed to import aerotrace.scene" in res.stdout, res.stdout + res.stderr
    assert "aerotrace.method.geometry -> aerotrace.scene.build" in res.stdout


def test_the_architecture_doc_draws_the_contracts_stack():
    contract = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"][0]
    drawn = re.search(r"```stack\n(.*?)```", (ROOT / "docs" / "architecture.md").read_text(), re.S).group(1)
    assert drawn.split("\n")[:-1] == contract["layers"]
    assert contract["exhaustive"] is True          # every module of the package has its place
