"""The layering of the house, checked on every import statement (module level or inside functions).

``sensors`` is the interface: it imports nothing of ours above it. ``algorithms`` see only
``sensors`` and numpy (a recorded log must be able to take the simulator's place); ``sim`` never
imports ``algorithms`` or ``scenarios``; the engines (PyBullet, highway-env, Gymnasium) are imported
only under ``sim``. Inside ``scenarios`` an experiment never imports another experiment or the CLI.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGES = ("sensors", "sim", "algorithms", "scenarios")
ENGINES = ("pybullet", "pybullet_data", "highway_env", "gymnasium")

FORBIDDEN = {
    "sensors": ("sim", "algorithms", "scenarios", *ENGINES),
    "algorithms": ("sim", "scenarios", *ENGINES),
    "sim": ("algorithms", "scenarios"),
    "scenarios": ENGINES,
}
"""Top-level package -> the packages its modules may not import."""


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, root: Path) -> list[tuple[int, str]]:
    """``(line, absolute dotted name)`` of every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = module_name(path, root)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            out += [(node.lineno, f"{base}.{a.name}" if a.name != "*" else base) for a in node.names]
    return out


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _experiment_of(name: str) -> str | None:
    parts = name.split(".")
    if len(parts) >= 3 and parts[:2] == ["scenarios", "experiments"] and parts[2] not in ("base",):
        return parts[2]
    return None


def violations(root: Path) -> list[str]:
    """Every forbidden import under ``root`` (a tree holding the four packages), one line each."""
    found = []
    for top in PACKAGES:
        for path in sorted((root / top).rglob("*.py")) if (root / top).is_dir() else []:
            me = module_name(path, root)
            mine = _experiment_of(me)
            for line, name in imports_of(path, root):
                where = f"{path.relative_to(root)}:{line}: {me} imports {name}"
                if any(_under(name, bad) for bad in FORBIDDEN[top]):
                    found.append(where)
                if top == "scenarios" and not _under(me, "scenarios.cli") and _under(name, "scenarios.cli"):
                    found.append(where + " (only the CLI imports the CLI)")
                other = _experiment_of(name)
                if mine and other and other != mine:
                    found.append(where + " (experiments do not import each other)")
    return found


def test_the_house_has_no_forbidden_import():
    assert violations(REPO) == []


@pytest.mark.parametrize("module, text, expected", [
    ("algorithms/detection/bad.py", "def f():\n    from sim.indoor import scene\n", "imports sim.indoor.scene"),
    ("algorithms/bad.py", "import pybullet as p\n", "imports pybullet"),
    ("sensors/bad.py", "from algorithms.filters import particle_filter\n", "imports algorithms.filters"),
    ("sim/bad.py", "from scenarios import DATA_DIR\n", "imports scenarios.DATA_DIR"),
    ("sim/indoor/bad.py", "from ...algorithms import metrics\n", "imports algorithms.metrics"),
    ("scenarios/bad.py", "import highway_env\n", "imports highway_env"),
    ("scenarios/experiments/one/__init__.py", "from scenarios.experiments.two import x\n",
     "experiments do not import each other"),
    ("scenarios/experiments/one/run.py", "from scenarios.cli.ir import y\n", "only the CLI imports the CLI"),
])
def test_a_forbidden_import_is_caught(tmp_path, module, text, expected):
    for top in PACKAGES:
        (tmp_path / top).mkdir()
        (tmp_path / top / "__init__.py").write_text("")
    path = tmp_path / module
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    found = violations(tmp_path)
    assert len(found) == 1 and expected in found[0] and module in found[0]


def test_allowed_imports_pass(tmp_path):
    for top in PACKAGES:
        (tmp_path / top).mkdir()
    (tmp_path / "algorithms" / "ok.py").write_text("import numpy\nfrom sensors.records import Pose\n")
    (tmp_path / "sim" / "ok.py").write_text("from sensors import Rig\nimport pybullet\n")
    (tmp_path / "scenarios" / "experiments").mkdir()
    (tmp_path / "scenarios" / "experiments" / "one.py").write_text(
        "from scenarios.experiments.base import ExperimentConfig\nfrom sim import physics\nimport algorithms\n")
    assert violations(tmp_path) == []
