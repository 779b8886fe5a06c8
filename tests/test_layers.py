"""The package in layers (docs/library.md "Layers"): the import contract, the lint, and the module
paths of the flat layout that are kept as aliases of the moved modules."""
import ast
import importlib
import os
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


def test_copies_of_the_package_share_numba_s_cache(tmp_path):
    """A compiled function cached by one copy of the package is loaded, not compiled again, by
    another copy at another path (reflexlib.numba_cache.PackageCacheLocator); each copy's
    numba cache is keyed by its own source (NUMBA_CACHE_DIR is left to the package)."""
    code = ("import reflexlib, sys\n"
            "assert reflexlib.__file__.startswith(sys.argv[1]), reflexlib.__file__\n"
            "from reflexlib.physics.energy import cot\n"
            "print(cot(100.0, 2.0, 80.0))\n")
    said = []
    for copy in ("a", "b"):
        shutil.copytree(ROOT / "reflexlib", tmp_path / copy / "reflexlib",
                        ignore=shutil.ignore_patterns("__pycache__"))
        env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), "NUMBA_DEBUG_CACHE": "1",
               "PYTHONPATH": str(tmp_path / copy)}
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
        r = subprocess.run([sys.executable, "-c", code, str(tmp_path / copy)], cwd=tmp_path / copy, env=env,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        said.append(r.stdout)
    assert "data saved" in said[0] and "physics" in said[0], said[0]
    assert "data loaded" in said[1] and "data saved" not in said[1], said[1]


def _planning_code() -> str:
    """What a process that plans the workflow runs before its first job: the module-level imports
    of the Snakefile and of every rule file it includes, then the config's check and validation as
    the Snakefile makes them (reflexlib.study.validate_config, which imports Snakemake's validate)."""
    files = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
    imports = [line for f in files for line in f.read_text().splitlines() if line.startswith(("import ", "from "))]
    assert any("reflexlib" in line for line in imports) and any("validate" in line for line in imports)
    return "\n".join(imports + [
        "import yaml",
        "config = yaml.safe_load(open('config.yaml'))",
        "validate_config(config, root='.')",
    ])


SLOW_IMPORTS = ("cma", "lark", "matplotlib.pyplot")


@pytest.mark.parametrize("what", ["planning", "papermill"])
def test_planning_imports_nothing_slow(what):
    """Every Snakemake process plans the workflow (a dry run, each cluster job, each papermill
    run): it imports neither pycma (which imports matplotlib.pyplot; reflexlib.search.sampler
    imports it where a strategy is made) nor lark (which jsonschema >= 4.24 imports through
    rfc3987-syntax, compiling its grammars at import: pyproject.toml pins jsonschema below 4.24).
    Nor does papermill, which imports jsonschema through nbformat."""
    code = _planning_code() if what == "planning" else "import papermill"
    code += f"\nimport sys\nprint(sorted(m for m in {SLOW_IMPORTS!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[-2] == "[]", f"{what} imports {r.stdout.strip()}"


def test_a_pickled_strategy_unpickles_without_importing_pycma_first(tmp_path):
    """A checkpoint holds pycma objects; the sampler no longer imports pycma at module level, so
    a resumed chain's process unpickles a strategy before anything imports pycma: the pickle
    imports it, and the strategy samples as the pickled one would have."""
    import pickle
    import numpy as np
    from reflexlib.search.sampler import cma_strategy
    path = tmp_path / "es.pickle"
    es = cma_strategy(np.ones(3), np.ones(3), 0.1, 8, 4, 1)
    path.write_bytes(pickle.dumps(es))
    read = ("import pickle, sys\n"
            "from reflexlib.search import sampler\n"
            "assert 'cma' not in sys.modules, 'the sampler imports pycma'\n"
            f"es = pickle.load(open({str(path)!r}, 'rb'))\n"
            "assert type(es).__module__.startswith('cma.')\n"
            "print(es.ask(1)[0].tolist())")
    r = subprocess.run([sys.executable, "-c", read], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    # the unpickled strategy draws what the pickled one draws next: its generator came along
    assert eval(r.stdout) == es.ask(1)[0].tolist()
