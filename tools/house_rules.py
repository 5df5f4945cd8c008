"""Measure the core's house rules: module and function sizes, the longest import chain, suite hand-offs.

    python tools/house_rules.py            # the figures, one per line
    python tools/house_rules.py --json     # the same as JSON

- **lines**: physical lines of each module of the core (``synbench/``, ``synbench/cli`` included);
- **functions**: functions and methods longer than ``--function-limit`` lines, counted from the first
  statement of the body after the docstring, so that a CLI command's option declarations (its signature)
  do not count;
- **import chain**: the longest chain of module-level imports between core modules (imports inside
  functions and under ``TYPE_CHECKING`` are not executed at import and are left out; a package's
  ``__init__`` runs from the module that first imports into it): how deep importing one module pulls in
  the others;
- **suite hand-offs**: for ``synbench run``'s planning of a standard suite, the sequence of core modules
  that hold the suite (the validated ``Suite``, or its raw TOML tables) as control passes between
  functions, calls and returns alike (the suite file's modules, ``synbench.config.suite*``, counted as
  one), and how often that sequence returns to a module it has already left ("back and forth").

Run from the repository root with the project's environment; nothing is written.
"""

from __future__ import annotations

import argparse
import ast
import itertools
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "synbench"


def module_name(path: Path) -> str:
    """``synbench/store/writing.py`` → ``synbench.store.writing``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def core_modules() -> dict[str, Path]:
    """Every module of the core by name."""
    return {module_name(p): p for p in sorted(CORE.rglob("*.py"))}


def line_counts() -> dict[str, int]:
    """Physical lines per core module."""
    return {name: len(path.read_text(encoding="utf-8").splitlines()) for name, path in core_modules().items()}


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    body = list(node.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        body = body[1:]  # the docstring
    if not body:
        return 0
    return int(node.end_lineno or body[-1].end_lineno or 0) - body[0].lineno + 1


def long_functions(limit: int) -> list[tuple[str, int]]:
    """``(module:function, body lines)`` of every function whose body is longer than ``limit``."""
    found = []
    for name, path in core_modules().items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = _body_lines(node)
                if lines > limit:
                    found.append((f"{name}:{node.name}", lines))
    return sorted(found, key=lambda item: -item[1])


def _module_level_imports(name: str, path: Path, known: set[str]) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(statements: list[ast.stmt]) -> None:
        for node in statements:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                visit(node.orelse)
                continue
            if isinstance(node, (ast.If, ast.Try)):
                visit(node.body)
                visit(getattr(node, "orelse", []))
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)
                visit(getattr(node, "finalbody", []))
                continue
            if isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                found.add(base)
                found.update(f"{base}.{alias.name}" for alias in node.names)

    visit(tree.body)
    resolved = set()
    own_packages = _ancestors(name)
    for target in found:
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != name and target not in own_packages:
            resolved.add(target)
            # importing a.b runs a's __init__ first, from the importer (not from a.b), unless the
            # importer is inside a (its package is initialised before it)
            resolved.update(p for p in _ancestors(target) if p in known and p not in own_packages)
    return resolved


def _ancestors(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def import_graph() -> dict[str, set[str]]:
    """Module → the core modules its module-level imports execute."""
    modules = core_modules()
    known = set(modules)
    return {name: _module_level_imports(name, path, known) for name, path in modules.items()}


def longest_chain(graph: dict[str, set[str]]) -> list[str]:
    """The longest chain of imports (a cycle, which Python meets half-initialised, is not followed)."""
    best: dict[str, list[str]] = {}
    on_path: set[str] = set()

    def chain(node: str) -> list[str]:
        if node in best:
            return best[node]
        on_path.add(node)
        longest: list[str] = []
        for target in sorted(graph.get(node, ())):
            if target in on_path:  # a cycle (resolved lazily at run time): not followed
                continue
            candidate = chain(target)
            if len(candidate) > len(longest):
                longest = candidate
        on_path.discard(node)
        best[node] = [node, *longest]
        return best[node]

    return max((chain(node) for node in sorted(graph)), key=len)


def suite_handoffs(suite_file: str = "suites/locomotion.toml", profile: str = "smoke") -> list[str]:
    """The core modules whose functions receive the suite, in call order, while ``plan_run`` plans it."""
    sys.path.insert(0, str(ROOT))
    from synbench.config.suite import Suite
    from synbench.plugins import create_plugin_manager

    plugins = create_plugin_manager()
    planner = _planner()
    sequence: list[str] = []

    def carries_suite(frame) -> bool:
        for value in frame.f_locals.values():
            if isinstance(value, Suite):
                return True
            if isinstance(value, dict) and "suite" in value and "agents" in value:
                return True
        return False

    def in_core(frame) -> bool:
        return frame is not None and frame.f_globals.get("__name__", "").startswith("synbench")

    def note(frame) -> None:
        module = frame.f_globals["__name__"]
        if frame.f_code.co_name.startswith("<") or not carries_suite(frame):
            return
        if not sequence or sequence[-1] != module:
            sequence.append(module)

    def profile_calls(frame, event, arg):
        if event == "call" and in_core(frame):
            note(frame)  # the suite passed into a function
        elif event == "return" and in_core(frame) and in_core(frame.f_back):
            note(frame.f_back)  # and control (with the suite) back to its caller

    sys.setprofile(profile_calls)
    try:
        planner(ROOT / suite_file, profile=profile, plugins=plugins)
    finally:
        sys.setprofile(None)
    return sequence


def _planner():
    if (CORE / "planning").is_dir():
        from synbench.planning import plan_run
    else:  # before synbench.planning
        from synbench.runner import plan_run
    return plan_run


COMPONENTS = {
    "synbench.config.suite_model": "synbench.config.suite",
    "synbench.config.suite_profiles": "synbench.config.suite",
    "synbench.config.suite_errors": "synbench.config.suite",
    "synbench.config.agent_configurations": "synbench.config.suite",
    "synbench.execution.cell_schedules": "synbench.execution.cells",
}
"""Modules counted as one component in the hand-offs (one concern split into files for size)."""


def components(sequence: list[str]) -> list[str]:
    """The hand-off sequence with each module replaced by its component, repeats merged."""
    merged: list[str] = []
    for module in sequence:
        component = COMPONENTS.get(module, module)
        if not merged or merged[-1] != component:
            merged.append(component)
    return merged


def back_and_forth(sequence: list[str]) -> int:
    """How often ``sequence`` returns to a module it has already left."""
    left: set[str] = set()
    returns = 0
    for previous, current in itertools.pairwise(sequence):
        left.add(previous)
        if current in left:
            returns += 1
    return returns


def main() -> None:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--module-limit", type=int, default=600)
    parser.add_argument("--function-limit", type=int, default=80)
    args = parser.parse_args()
    lines = line_counts()
    graph = import_graph()
    chain = longest_chain(graph)
    handoffs = components(suite_handoffs())
    figures = {
        "core_lines": sum(lines.values()),
        "core_modules": len(lines),
        "modules_over_limit": {
            k: v for k, v in sorted(lines.items(), key=lambda i: -i[1]) if v > args.module_limit
        },
        "functions_over_limit": dict(long_functions(args.function_limit)),
        "longest_import_chain": chain,
        "suite_handoffs": handoffs,
        "suite_back_and_forth": back_and_forth(handoffs),
    }
    if args.json:
        print(json.dumps(figures, indent=1))
        return
    print(f"core: {figures['core_lines']} lines in {figures['core_modules']} modules")
    print(f"modules over {args.module_limit} lines: {figures['modules_over_limit'] or 'none'}")
    print(f"functions over {args.function_limit} lines: {figures['functions_over_limit'] or 'none'}")
    print(f"longest import chain ({len(chain)} modules): {' -> '.join(chain)}")
    print(f"suite hand-offs ({len(handoffs)}): {' -> '.join(handoffs)}")
    print(f"back and forth: {figures['suite_back_and_forth']}")


if __name__ == "__main__":
    main()
