"""The rooms of the code import one way (docs/architecture.md "Layers"): read from every
module's source, lazy imports inside functions included, without importing anything."""

from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# room -> the rooms it may import: the "imports" column of docs/architecture.md
ALLOWED = {
    "common": set(),
    "wire": set(),
    "ros": {"wire", "common"},
    "body": {"common"},
    "hopper_asm": {"ros", "wire", "common"},
    "recording": {"ros", "wire", "common"},
    "analysis": {"recording", "body", "common"},
    "viewing": {"analysis", "recording", "body", "common"},
    "nodes": {"viewing", "analysis", "recording", "body", "ros", "wire", "common"},
    "launch": {
        "nodes",
        "viewing",
        "analysis",
        "recording",
        "body",
        "hopper_asm",
        "ros",
        "wire",
        "common",
    },  # fmt: skip
    "science": {"launch", "nodes", "analysis", "body", "hopper_asm", "common"},
    "bench": {"science", "launch", "nodes", "recording", "body", "wire", "common"},
    "run_demo": {"launch"},
}
NO_RCLPY = ("common", "wire", "body", "analysis", "viewing")  # whole rooms without rclpy

# science's own rooms -> those they may import (docs/architecture.md "The science")
SCIENCE = {
    "box": set(),
    "reading": set(),
    "constant_omega": set(),
    "characterize": {"constant_omega"},  # hopper-characterize
    "calibration": {"constant_omega", "box"},
    "heading_rates": {"calibration", "constant_omega"},
    "steering": {"heading_rates"},  # python -m hopper_sim.science.steering
    "goal": {"calibration", "box"},
    "noise": {"goal", "calibration", "constant_omega", "box", "reading"},
    "bearing": {"noise", "goal", "calibration", "constant_omega", "box", "reading"},
    "guidance": {"goal", "calibration", "box", "reading"},
}
# run_demo.py is hopper-demo's command line itself: it runs launch.demo's main()
ENTRY_POINT = ("run_demo", "hopper_sim.launch.demo")


def room(module: str) -> str | None:
    """The room a dotted module name lives in (None: not the project's)."""
    parts = module.split(".")
    if parts[0] == "hopper_sim" and len(parts) > 1 and parts[1] != "__init__":
        return parts[1]
    return parts[0] if parts[0] in ("hopper_asm", "run_demo") else None


def sources() -> list[tuple[str, Path]]:
    files = [("run_demo", REPO / "run_demo.py")]
    for pkg in ("hopper_sim", "hopper_asm"):
        files += [(".".join(p.relative_to(REPO).with_suffix("").parts), p)
                  for p in sorted((REPO / pkg).rglob("*.py"))]  # fmt: skip
    return files


def imported(path: Path) -> set[str]:
    """Every module name ``path`` imports, at the top or inside a function."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


def test_every_module_is_in_a_known_room():
    """A new subpackage gets its row in ALLOWED (and in the docs) before anything else."""
    rooms = {room(m) for m, _ in sources()} - {None, "config"}
    assert rooms <= set(ALLOWED), rooms - set(ALLOWED)


def test_rooms_import_only_the_rooms_below_them():
    wrong = []
    for module, path in sources():
        src = room(module)
        for name in imported(path):
            dst = room(name)
            if dst and dst != src and dst not in ALLOWED[src]:
                wrong.append(f"{module} imports {name}")
    assert not wrong, "\n".join(wrong)


def test_the_rclpy_free_rooms_import_no_rclpy():
    wrong = [f"{m} imports {n}" for m, p in sources() if room(m) in NO_RCLPY
             for n in imported(p) if n.split(".")[0] == "rclpy"]  # fmt: skip
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("pkg", ["hopper_sim", "hopper_asm"])
def test_every_module_imports(pkg):
    """Nothing names a module that moved: every module of the package imports."""
    root = importlib.import_module(pkg)
    names = [m.name for m in pkgutil.walk_packages(root.__path__, pkg + ".")]
    assert names, pkg
    for name in names:
        importlib.import_module(name)


def science_room(module: str) -> str | None:
    """The room of science a dotted module name lives in (None: not in science)."""
    parts = module.split(".")
    return parts[2] if parts[:2] == ["hopper_sim", "science"] and len(parts) > 2 else None


def test_the_science_rooms_import_one_way_and_no_one_imports_a_command_line():
    """Each task is a module that its command line calls: a ``cli`` module is imported
    by no product module, and the science's rooms import only the rooms below them."""
    wrong = []
    for module, path in sources():
        src = science_room(module)
        for name in imported(path):
            if name.split(".")[-1] == "cli" and name.startswith("hopper_sim.science"):
                wrong.append(f"{module} imports the command line {name}")
            dst = science_room(name)
            if src and dst and dst != src and dst not in SCIENCE.get(src, ()):
                wrong.append(f"{module} imports {name}")
    rooms = {science_room(m) for m, _ in sources()} - {None, "__init__"}
    assert rooms <= set(SCIENCE), rooms - set(SCIENCE)
    assert not wrong, "\n".join(wrong)


def defines_main(path: Path) -> bool:
    return any(isinstance(n, ast.FunctionDef) and n.name == "main"
               for n in ast.parse(path.read_text()).body)  # fmt: skip


def test_no_module_imports_a_command_line():
    """A module with a ``main()`` is a command line: its task lives in a module of its
    own, which the command line and everyone else import (but the entry point
    ``run_demo.py``, which runs ``launch.demo``'s)."""
    commands = {m for m, p in sources() if defines_main(p)}
    assert ENTRY_POINT[1] in commands
    wrong = [f"{m} imports the command line {n}" for m, p in sources() for n in imported(p)
             if n in commands and n != m and (m, n) != ENTRY_POINT]  # fmt: skip
    assert not wrong, "\n".join(wrong)


MAX_MODULE_LINES = 400  # past ~350 a module holds more than one concern: split it by concern


def test_no_module_is_over_400_lines():
    """A module over ``MAX_MODULE_LINES`` lines is split by concern, so each stays one."""
    long = {m: n for m, p in sources() if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, long
