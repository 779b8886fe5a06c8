"""The package in layers (docs/library.md "Layers"): the import contract, the lint, and the module
paths of the flat layout that are kept as aliases of the moved modules."""
import ast
import importlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import reflexlib

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> str:
    """The console script ``name`` beside this Python (the venv's), else on PATH; skip without it."""
    here = Path(sys.executable).parent / name
    path = str(here) if here.exists() else shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not installed (pip install -e '.[test]')")
    return path


def test_the_layers_contract_is_kept():
    """``lint-imports`` with the ``[tool.importlinter]`` contract of pyproject.toml: every import of
    the package, at module level or in a function, goes down the layers; none goes up."""
    r = subprocess.run([_tool("lint-imports")], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 kept, 0 broken" in r.stdout


def test_ruff_finds_nothing():
    r = subprocess.run([_tool("ruff"), "check", "reflexlib", "workflow", "tests"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def _imported(source: str):
    """The modules ``source`` imports (``from reflexlib import x`` as ``reflexlib.x``)."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module
            yield from (f"{node.module}.{a.name}" for a in node.names)


def _notebook_code(path: Path) -> str:
    """A notebook's code cells as one Python source (IPython magics left out)."""
    import json
    cells = json.loads(path.read_text())["cells"]
    return "\n".join(line for c in cells if c["cell_type"] == "code"
                     for line in "".join(c["source"]).splitlines() if not line.lstrip().startswith(("%", "!")))


def test_the_repository_uses_the_new_module_paths():
    """The package, the workflow's scripts, the notebooks, the tests and the benchmarks import the
    modules where they are; the old flat paths (:data:`reflexlib.MOVED`) are for users' code."""
    files = [f for d in ("reflexlib", "workflow", "tests", "benchmarks") for f in (ROOT / d).rglob("*.py")
             if f.name != "test_layers.py"]
    old = {f"reflexlib.{m}" for m in reflexlib.MOVED}
    found = sorted({(f.relative_to(ROOT).as_posix(), m) for f in files for m in _imported(f.read_text()) if m in old})
    found += sorted({(f.relative_to(ROOT).as_posix(), m) for f in sorted((ROOT / "notebooks").glob("*.ipynb"))
                     for m in _imported(_notebook_code(f)) if m in old})
    assert not found


@pytest.mark.parametrize("old", sorted(reflexlib.MOVED))
def test_an_old_module_path_is_the_moved_module(old):
    """``import reflexlib.<old>``, ``from reflexlib import <old>`` and ``reflexlib.<old>`` are the
    moved module itself, with its own name and spec."""
    new = importlib.import_module(reflexlib.MOVED[old])
    assert importlib.import_module(f"reflexlib.{old}") is new
    assert getattr(reflexlib, old) is new
    assert new.__name__ == new.__spec__.name == reflexlib.MOVED[old]


def test_the_readme_names_of_before_still_import():
    code = ("from reflexlib import params, trial, gait, pwls\n"
            "from reflexlib.trial import Setup, evaluate\n"
            "from reflexlib.search import run_chain, ChainSettings, read_dataset\n"
            "from reflexlib.study import condition\n"
            "from reflexlib import datasets, plots\n"
            "import reflexlib.physics.trial as T\n"
            "assert trial is T and Setup is T.Setup\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def test_the_source_hash_covers_the_compiled_code_and_the_physics():
    """The numba cache key hashes every module of reflexlib.physics and every other module that
    holds compiled code (reflexlib.environment.source_files, which says why)."""
    from reflexlib.environment import PACKAGE, source_files
    names = {f.relative_to(PACKAGE).as_posix() for f in source_files()}
    assert {"physics/sim.py", "physics/trial.py", "physics/muscles.py", "physics/params.py",
            "modulator/gait.py"} <= names
    assert all(n.startswith("physics/") or b"njit" in (PACKAGE / n).read_bytes() for n in names)
    assert "cli.py" not in names and "report/claims.py" not in names
