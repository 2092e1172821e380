"""Layering: every module's imports (relative, lazy and transitive ones included) follow the
rules of the package's folders; the repo is ruff clean.

Layers, bottom up: ``core`` (pure maths) < ``planning`` < ``config`` < ``sim`` (the only
SUMO code) < ``studies`` < ``cli``; ``viz`` reads outputs and sits beside ``sim``; ``exec``
(processes) knows nothing of ours, and ``sim`` and above may use it.
"""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "oapp_sumo"

#: layer -> the layers of ours it may import (itself included)
ALLOWED: dict[str, set[str]] = {
    "core": {"core"},
    "planning": {"core", "planning"},
    "config": {"core", "planning", "config"},
    "sim": {"core", "planning", "config", "exec", "sim"},
    "exec": {"exec"},
    "viz": {"core", "planning", "config", "viz"},
    "studies": {"core", "planning", "config", "sim", "exec", "viz", "studies"},
    "cli": {"core", "planning", "config", "sim", "exec", "viz", "studies", "cli"},
}
#: third-party modules that only some layers may import (directly or through ours)
RESTRICTED: dict[str, set[str]] = {
    "libsumo": {"sim", "studies", "cli"},
    "traci": {"sim", "studies", "cli"},
    "sumolib": {"sim", "studies", "cli"},
    "matplotlib": {"viz", "studies", "cli"},
}
#: the only modules that may import libsumo or traci themselves
SUMO_MODULES = {"oapp_sumo.sim.sumo_adapter"}


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PKG.rglob("*.py"):
        if "data" in path.relative_to(PKG).parts:
            continue
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Every module ``name`` imports (absolute names; relative and function-level included)."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in MODULES)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "oapp_sumo" and parts[1] in ALLOWED else None


def _closure(name: str) -> set[str]:
    seen: set[str] = set()
    todo = [name]
    while todo:
        for dep in GRAPH.get(todo.pop(), ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen


def test_every_module_belongs_to_a_layer() -> None:
    loose = [m for m in MODULES if m.count(".") >= 1 and _layer(m) is None]
    assert loose in ([], ["oapp_sumo.__main__"]), loose


def _layer_violations(module: str, deps: set[str]) -> list[str]:
    """The modules of ours in ``deps`` that ``module``'s layer may not import."""
    layer = _layer(module)
    assert layer is not None
    return sorted(dep for dep in deps if _layer(dep) and _layer(dep) not in ALLOWED[layer])


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _layer(m)))
def test_module_imports_only_lower_layers(module: str) -> None:
    bad = _layer_violations(module, GRAPH[module])
    assert not bad, f"{module} ({_layer(module)}) imports {bad}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _layer(m)))
def test_restricted_libraries_only_where_allowed(module: str) -> None:
    layer = _layer(module)
    tops = {dep.split(".")[0] for dep in _closure(module)}
    bad = sorted(lib for lib, layers in RESTRICTED.items() if lib in tops and layer not in layers)
    assert not bad, f"{module} ({layer}) reaches {bad}"


def test_only_the_adapter_imports_libsumo() -> None:
    users = {
        m for m, deps in GRAPH.items() if {d.split(".")[0] for d in deps} & {"libsumo", "traci"}
    }
    assert users <= SUMO_MODULES, users


def test_the_graph_sees_relative_and_lazy_imports(tmp_path: Path) -> None:
    """The checker itself: a relative import and one inside a function are both found."""
    src = tmp_path / "m.py"
    src.write_text("from ..sim import sumo_adapter\ndef f():\n    import libsumo\n")
    deps = _imports("oapp_sumo.core.m", src)
    assert "oapp_sumo.sim.sumo_adapter" in deps and "libsumo" in deps


def test_the_checker_flags_a_core_module_importing_the_adapter(tmp_path: Path) -> None:
    """A core module doing ``from ..sim import sumo_adapter`` is a layer violation, and
    through the adapter it reaches libsumo."""
    src = tmp_path / "bad.py"
    src.write_text("from ..sim import sumo_adapter\n")
    name = "oapp_sumo.core.bad"
    deps = _imports(name, src)
    assert _layer_violations(name, deps) == ["oapp_sumo.sim", "oapp_sumo.sim.sumo_adapter"]
    reached = set(deps)
    for dep in deps:
        reached |= _closure(dep)
    assert "libsumo" in {d.split(".")[0] for d in reached}
    # the same import from a sim module is allowed
    assert _layer_violations("oapp_sumo.sim.fine", _imports("oapp_sumo.sim.fine", src)) == []


def test_importing_the_core_loads_no_sumo() -> None:
    code = (
        "import sys; import oapp_sumo.planning.planner, oapp_sumo.core.dynamics, "
        "oapp_sumo.core.control, oapp_sumo.core.occlusion, oapp_sumo.core.perception; "
        "bad = {'libsumo', 'traci', 'matplotlib', 'sumolib'} & set(sys.modules); "
        "print(sorted(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_ruff_clean() -> None:
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (it is in the test extras)")
    out = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_every_xfail_is_strict_and_names_the_exception() -> None:
    """An xfail marker must be strict and say ``raises=AssertionError``: otherwise a test
    broken by, say, a KeyError would count as the expected failure."""
    found = 0
    for path in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            if not (isinstance(func, ast.Attribute) and func.attr == "xfail"):
                continue
            if isinstance(func.value, ast.Name) and func.value.id == "pytest":
                continue  # pytest.xfail("...") inside a test: an imperative skip, not a marker
            found += 1
            kw = {k.arg: k.value for k in node.keywords}
            where = f"{path.name}:{node.lineno}"
            assert isinstance(kw.get("strict"), ast.Constant) and kw["strict"].value is True, where
            raises = kw.get("raises")
            assert isinstance(raises, ast.Name) and raises.id == "AssertionError", where
    assert found >= 1


def test_the_parent_of_a_run_does_not_import_the_simulation() -> None:
    """``oapp-sumo run`` checks its arguments and supervises a child that runs the
    simulation: the modules it needs for that leave the simulation (sim.runner, libsumo,
    sumolib) to the child, which imports them anyway."""
    code = (
        "import sys\n"
        "import oapp_sumo.cli.main, oapp_sumo.sim.supervise, oapp_sumo.sim.jobs\n"
        "import oapp_sumo.config.parameter_sets, oapp_sumo.config.scenario\n"
        "import oapp_sumo.sim.outputs, oapp_sumo.sim.sumo_files\n"
        "bad = sorted({'oapp_sumo.sim.runner', 'libsumo', 'sumolib'} & set(sys.modules))\n"
        "print(' '.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == ""
    from oapp_sumo.sim import jobs, runner

    assert runner.RunJob is jobs.RunJob  # still importable from where it was
