"""The toolbox's shape: one default parameter set, imports downwards only.

These checks hold for the code as a whole (not for one number): a new module that imports a
higher layer at import time, or a new hard-coded default set name, fails here.
"""

from __future__ import annotations

import argparse
import ast
import inspect
from pathlib import Path

from pneustudy import calibrate, cli, params, simulate
from pneustudy.active import _plants
from pneustudy.studies import simulations, table2


def test_one_default_parameter_set_everywhere():
    assert params.load().name == params.load(params.DEFAULT_SET).name
    assert inspect.signature(params.load).parameters["name_or_path"].default is None
    assert inspect.signature(simulate.sweep).parameters["params"].default is None
    assert inspect.signature(calibrate.fit).parameters["base"].default is None
    assert calibrate.resolve_base(None).name == params.DEFAULT_SET
    assert _plants.DEFAULT_PARAMS == params.DEFAULT_SET
    assert simulations.DEFAULT_SET == params.DEFAULT_SET
    assert inspect.signature(table2.table2_frame).parameters["pset_or_name"].default == params.DEFAULT_SET
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = 0
    for name, p in sub.choices.items():
        if name == "chapter":  # --set overrides the set each chapter names for itself (no default)
            continue
        for action in p._actions:
            if action.dest == "set":
                assert action.default == params.DEFAULT_SET, name
                seen += 1
    assert seen >= 4  # params, transmissibility, sweep, table2, reproduce, active ...


# --------------------------------------------------------------------------------------------
# the import graph
# --------------------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1] / "src" / "pneustudy"


def _modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = list(f.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _import_target(node: ast.ImportFrom, pkg: str) -> str:
    """The absolute module a ``from ... import`` statement of package ``pkg`` names."""
    if not node.level:
        return node.module or ""
    base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(mods: dict[str, Path]):
    """``{module: {imported pneustudy module}}`` over every import statement (also inside
    functions), and the private names imported from other modules."""
    edges: dict[str, set[str]] = {}
    private = []
    for mod, f in mods.items():
        tree = ast.parse(f.read_text(encoding="utf-8"))
        pkg = mod if f.name == "__init__.py" else mod.rpartition(".")[0]
        out = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _import_target(node, pkg)
                if not target.startswith("pneustudy"):
                    continue
                for a in node.names:
                    full = f"{target}.{a.name}"
                    if full in mods:
                        out.add(full)
                        continue
                    out.add(target)
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        private.append(f"{mod} imports {target}.{a.name}")
            elif isinstance(node, ast.Import):
                out |= {a.name for a in node.names if a.name.startswith("pneustudy")}
        out.discard(mod)
        edges[mod] = {m for m in out if m in mods}
    return edges, private


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    found, color = [], {}

    def dfs(u, stack):
        color[u] = 1
        stack.append(u)
        for v in sorted(edges.get(u, ())):
            # a package's __init__ importing its own submodules is not a cycle of concepts
            if color.get(v) == 1 and not (u.startswith(v + ".") or v.startswith(u + ".")):
                found.append(stack[stack.index(v):] + [v])
            elif not color.get(v):
                dfs(v, stack)
        stack.pop()
        color[u] = 2

    for u in sorted(edges):
        if not color.get(u):
            dfs(u, [])
    return found


def test_no_import_cycles_even_through_function_level_imports():
    edges, _ = _imports(_modules())
    assert "pneustudy.active._linear_loop" in edges["pneustudy.active._controllers._hinf"]
    assert not _cycles(edges), _cycles(edges)


def test_no_module_imports_a_private_name_of_another():
    _, private = _imports(_modules())
    assert not private, "\n".join(private)


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]


# --------------------------------------------------------------------------------------------
# the layer order the README states
# --------------------------------------------------------------------------------------------

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_layers(text: str | None = None) -> dict[str, int]:
    """``{top-level module: line number}`` from the README's architecture block.

    Each line names its modules before the first double space (comma separated); a private
    module (``_name``) belongs to the line that names it anywhere.
    """
    import re

    text = README.read_text(encoding="utf-8") if text is None else text
    block = text.split("## Architecture", 1)[1].split("```", 2)[1]
    layers: dict[str, int] = {}
    for i, line in enumerate(l for l in block.splitlines() if l.strip()):
        head = re.split(r"\s{2,}", line.strip(), maxsplit=1)[0]
        for name in (n.strip() for n in head.split(",")):
            layers[name] = i
        for name in re.findall(r"(?<![\w.])(_[a-z]\w*)", line):
            layers.setdefault(name, i)
    return layers


def _top(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def layer_violations(edges: dict[str, set[str]], layers: dict[str, int]) -> list[str]:
    """Imports of a higher line's module (the package root itself is exempt)."""
    bad = []
    for u, vs in sorted(edges.items()):
        for v in sorted(vs):
            a, b = _top(u), _top(v)
            if a == b or "pneustudy" in (a, b):
                continue
            if layers[b] > layers[a]:
                bad.append(f"{u} (line {layers[a]}) imports {v} (line {layers[b]})")
    return bad


def test_every_module_is_on_the_readme_map():
    layers = readme_layers()
    tops = {_top(m) for m in _modules()} - {"pneustudy"}
    missing = sorted(tops - set(layers))
    assert not missing, f"modules the README's architecture block does not name: {missing}"


def test_imports_follow_the_readme_layer_order():
    edges, _ = _imports(_modules())
    bad = layer_violations(edges, readme_layers())
    assert not bad, "\n".join(bad)


def test_layer_check_finds_an_upward_import():
    text = "## Architecture\n\n```\nlow, _helper  the bottom\nhigh  the top\n```\n"
    layers = readme_layers(text)
    assert layers == {"low": 0, "_helper": 0, "high": 1}
    edges = {"pneustudy.low": {"pneustudy.high"}, "pneustudy._helper": set(), "pneustudy.high": {"pneustudy.low"}}
    assert layer_violations(edges, layers) == ["pneustudy.low (line 0) imports pneustudy.high (line 1)"]


def test_every_public_submodule_is_reachable_from_the_package():
    import importlib

    import pneustudy

    names = sorted(p.stem if p.is_file() else p.name for p in ROOT.iterdir()
                   if not p.name.startswith("_") and (p.suffix == ".py" or (p / "__init__.py").is_file()))
    for name in names:
        mod = getattr(pneustudy, name)
        assert mod is importlib.import_module(f"pneustudy.{name}"), name
        assert name in pneustudy.__all__



def private_attribute_uses(mods: dict[str, Path]) -> list[str]:
    """``module._name`` where ``module`` is another pneustudy module bound by an import."""
    found = []
    for mod, f in mods.items():
        tree = ast.parse(f.read_text(encoding="utf-8"))
        pkg = mod if f.name == "__init__.py" else mod.rpartition(".")[0]
        bound: dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _import_target(node, pkg)
                for a in node.names:
                    if f"{target}.{a.name}" in mods:
                        bound[a.asname or a.name] = f"{target}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods and a.asname:
                        bound[a.asname] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                target = bound[node.value.id]
                if target != mod and not target.startswith(mod + "."):
                    found.append(f"{mod}:{node.lineno} uses {target}.{node.attr}")
    return found


def test_no_module_uses_a_private_name_of_another_by_attribute():
    found = private_attribute_uses(_modules())
    assert not found, "\n".join(found)


def test_actuators_sit_between_the_rig_and_active():
    """The actuator objects (pneustudy.actuators) are above the rig they are add-ons of and below active."""
    layers = readme_layers()
    assert layers["rig"] < layers["actuators"] < layers["active"]
