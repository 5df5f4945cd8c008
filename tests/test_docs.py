"""Every TOML snippet in README.md and docs/*.md parses and validates, so the docs cannot drift.

- A whole suite (it has a ``[suite]`` table) must pass ``parse_suite`` without a profile and with each
  profile it defines; its agent, algorithm and metric names must be registered, and ``synbench validate``
  must accept it.
- A suite fragment (e.g. only ``[evaluation]``) must validate when merged over a minimal valid suite.
- A ``pyproject.toml`` snippet (``[project]``, ``[build-system]``, ``[tool]``) must parse as TOML.
- A block preceded by the line ``<!-- invalid-toml-example -->`` is a deliberate mistake: it must be refused.
- A block preceded by ``<!-- agent-example-suite: NAME -->`` needs the worked example agent NAME installed:
  tests/test_agent_example.py runs it.
"""

from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from conftest import REPO, run_cli

from synbench.config.overlay import overlay
from synbench.config.suite import parse_suite
from synbench.errors import SynbenchError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

INVALID_MARKER = "<!-- invalid-toml-example -->"
EXAMPLE_SUITE_MARKER = "<!-- agent-example-suite:"
PYPROJECT_TABLES = {"project", "build-system", "tool"}
MINIMAL_SUITE: dict[str, Any] = {
    "suite": {"name": "doc"},
    "agents": [{"name": "halfcheetah"}],
    "algorithms": {"sac": {}},
    "training": {"steps": 1000},
}


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    text: str
    invalid: bool
    example: bool = False

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


def toml_blocks(path: Path) -> list[Block]:
    """The ```toml fenced blocks of a Markdown file, with the line of each opening fence."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, index = [], 0
    while index < len(lines):
        fence = re.match(r"^(\s*)(`{3,}|~{3,})\s*toml\s*$", lines[index])
        if not fence:
            index += 1
            continue
        start, marker = index, fence.group(2)
        body = []
        index += 1
        while index < len(lines) and not lines[index].strip().startswith(marker):
            body.append(lines[index])
            index += 1
        assert index < len(lines), f"{path.relative_to(REPO)}:{start + 1}: unclosed ```toml block"
        previous = next((lines[i].strip() for i in range(start - 1, -1, -1) if lines[i].strip()), "")
        text, example = "\n".join(body) + "\n", previous.startswith(EXAMPLE_SUITE_MARKER)
        blocks.append(Block(path, start + 1, text, previous == INVALID_MARKER, example))
        index += 1
    return blocks


DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
BLOCKS = [block for path in DOCS for block in toml_blocks(path) if not block.example]


def as_suite(raw: dict[str, Any]) -> dict[str, Any]:
    """A fragment merged over :data:`MINIMAL_SUITE`; a whole suite unchanged."""
    return raw if "suite" in raw else overlay(MINIMAL_SUITE, raw)


def check_names(raw: dict[str, Any], where: str) -> None:
    """Agent, algorithm and metric names of a whole suite must be registered by the installed plugins."""
    from synbench.plugins import create_plugin_manager

    plugins = create_plugin_manager()
    for entry in raw.get("agents", []):
        assert entry["name"] in plugins.agents.names(), f"{where}: unknown agent '{entry['name']}'"
    for name in raw.get("algorithms", {}):
        assert name in plugins.algorithms.names(), f"{where}: unknown algorithm '{name}'"
    for name in raw.get("metrics", []):
        assert name in plugins.metrics.names(), f"{where}: unknown metric '{name}'"


def validate(block: Block, tmp_path: Path) -> None:
    """Raise (TOMLDecodeError, SynbenchError, AssertionError) if the block is not a valid snippet."""
    raw = tomllib.loads(block.text)
    if PYPROJECT_TABLES & set(raw):
        groups = raw.get("project", {}).get("entry-points", {})
        assert not groups or "synbench" in groups, f"{block.where}: entry points outside group 'synbench'"
        return
    suite_raw = as_suite(raw)
    for profile in [None, *suite_raw.get("profiles", {})]:
        parse_suite(suite_raw, block.where, profile)
    if "suite" in raw:
        check_names(raw, block.where)
        # what a user runs: parameters, hyperparameters, schedules, windows, compatibility, every profile
        path = tmp_path / "snippet.toml"
        path.write_text(block.text, encoding="utf-8")
        result = run_cli("validate", str(path))
        assert result.returncode == 0, f"{block.where}: synbench validate refuses it:\n{result.stderr}"


def test_the_docs_have_toml_snippets():
    assert any(block.path.name == "suites.md" and not block.invalid for block in BLOCKS)
    assert any(block.invalid for block in BLOCKS), "no deliberately invalid example is checked"


@pytest.mark.parametrize("block", BLOCKS, ids=[block.where for block in BLOCKS])
def test_toml_snippet(block: Block, tmp_path: Path):
    if block.invalid:
        with pytest.raises((tomllib.TOMLDecodeError, SynbenchError, AssertionError)):
            validate(block, tmp_path)
        return
    try:
        validate(block, tmp_path)
    except (tomllib.TOMLDecodeError, SynbenchError) as exc:
        pytest.fail(f"{block.where}: the ```toml block is not valid: {exc}")


def test_merge_over_the_minimal_suite():
    assert parse_suite(MINIMAL_SUITE, "minimal").algorithms["sac"].hyperparameters == {}
    merged = as_suite({"evaluation": {"rollouts": 4}, "algorithms": {"td3": {}}})
    assert set(merged["algorithms"]) == {"sac", "td3"} and merged["evaluation"] == {"rollouts": 4}
    with pytest.raises(SynbenchError, match=r"evaluation\.rolouts: unknown key"):
        parse_suite(as_suite({"evaluation": {"rolouts": 4}}), "fragment")


def test_blocks_are_found_with_their_line_and_marker(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "REPO", tmp_path)
    page = tmp_path / "page.md"
    page.write_text(
        "text\n\n```toml\na = 1\n```\n\n" + INVALID_MARKER + "\n```toml\nb = [\n```\n```bash\nx\n```\n"
    )
    found = toml_blocks(page)
    assert [(b.line, b.text, b.invalid) for b in found] == [(3, "a = 1\n", False), (8, "b = [\n", True)]


def test_the_metric_tables_of_docs_metrics_md_are_the_registry():
    """docs/metrics.md holds `synbench metrics --markdown` of the first-party metrics, verbatim."""
    text = (REPO / "docs" / "metrics.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- metrics-table:start -->\n(.*?)<!-- metrics-table:end -->", text, re.S)
    assert block, "docs/metrics.md lacks the <!-- metrics-table:start/end --> markers"
    generated = run_cli("metrics", "--markdown", env={"SYNBENCH_LOAD_PLUGINS": ""})
    assert generated.returncode == 0, generated.stderr
    assert block.group(1) == generated.stdout, (
        "docs/metrics.md's metric tables differ from the registry; regenerate them with "
        "`SYNBENCH_LOAD_PLUGINS= synbench metrics --markdown`"
    )


def _plugin_example(name: str) -> dict[str, Any]:
    """Execute the Python block after ``<!-- plugin-example: NAME -->`` in docs/plugins.md; its namespace."""
    text = (REPO / "docs" / "plugins.md").read_text(encoding="utf-8")
    found = re.search(rf"<!-- plugin-example: {re.escape(name)} -->\n```python\n(.*?)```", text, re.S)
    assert found, f"docs/plugins.md lacks the plugin example {name!r}"
    namespace: dict[str, Any] = {"__name__": f"docs_example_{name.replace('-', '_')}"}
    exec(compile(found.group(1), f"docs/plugins.md:{name}", "exec"), namespace)
    return namespace


def test_the_worked_algorithm_example_of_docs_plugins_md_passes_the_conformance_check():
    from synbench import InvalidParameterError
    from synbench.plugins import create_plugin_manager
    from synbench.testing import FakeAgent, check_algorithm

    hill_climb = _plugin_example("hill-climb")["HillClimb"]()
    # 0 (untrained), mid-episode steps (episodes are 100 steps) and the end
    schedule = (0, 50, 130, 250)
    assert check_algorithm(hill_climb, FakeAgent(), checkpoints=schedule) == list(schedule)
    halfcheetah = create_plugin_manager().agents.get("halfcheetah")
    assert check_algorithm(hill_climb, halfcheetah, {}, checkpoints=(120, 240)) == [120, 240]
    with pytest.raises(InvalidParameterError, match="episode_steps"):
        hill_climb.resolve_hyperparameters({"episode_steps": "100"})


def _between(text: str, name: str) -> str:
    found = re.search(rf"<!-- {name}:start -->\n(.*?)<!-- {name}:end -->", text, re.S)
    assert found, f"lacks the <!-- {name}:start/end --> markers"
    return found.group(1)


def test_the_signal_tables_of_the_docs_are_the_signal_table():
    """docs/plugins.md and docs/metrics.md hold `synbench signals --markdown` verbatim."""
    generated = run_cli("signals", "--markdown", env={"SYNBENCH_LOAD_PLUGINS": ""})
    assert generated.returncode == 0, generated.stderr
    for page in ("plugins.md", "metrics.md"):
        table = _between((REPO / "docs" / page).read_text(encoding="utf-8"), "signals-table")
        assert table == generated.stdout, (
            f"docs/{page}'s signal table differs from synbench.signals.SIGNALS; regenerate it with "
            "`synbench signals --markdown`"
        )


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    lines = page.read_text(encoding="utf-8").splitlines()
    return {_slug(line.lstrip("#")) for line in lines if re.match(r"^#{1,6} ", line)}


DOC_PAGES = "|".join(sorted(page.stem for page in (REPO / "docs").glob("*.md")))


def test_every_link_to_a_docs_section_names_one_that_exists():
    """Refusals link docs/plugins.md#section; docs and suites link each other: every anchor is a heading."""
    sources = [
        *REPO.glob("synbench/**/*.py"),
        *REPO.glob("plugins/**/*.py"),
        *DOCS,
        *REPO.glob("suites/*.toml"),
    ]
    links = 0
    for source in sources:
        text = source.read_text(encoding="utf-8")
        for page, anchor in re.findall(rf"(?:docs/)?\b({DOC_PAGES})\.md#([\w-]+)", text):
            links += 1
            assert anchor in _anchors(REPO / "docs" / f"{page}.md"), (
                f"{source.relative_to(REPO)}: {page}.md#{anchor}"
            )
        if source.parent.name == "docs":  # same-page links
            for anchor in re.findall(r"\]\(#([\w-]+)\)", text):
                assert anchor in _anchors(source), f"{source.relative_to(REPO)}: #{anchor}"
    assert links >= 5


def test_every_capability_has_its_section_naming_each_field():
    from dataclasses import fields

    from synbench.capabilities import CAPABILITIES

    text = (REPO / "docs" / "plugins.md").read_text(encoding="utf-8")
    for kind in CAPABILITIES:
        assert kind.doc() == f"docs/plugins.md#{_slug(kind.__name__)}"
        section = re.search(rf"^#### {kind.__name__}\n(.*?)(?=^#{{2,4}} )", text, re.S | re.M)
        assert section, f"docs/plugins.md has no section '#### {kind.__name__}'"
        for field in fields(kind):
            assert re.search(rf"\b{field.name}\b", section.group(1)), (
                f"docs/plugins.md#{kind.__name__.lower()} does not explain '{field.name}'"
            )


def test_the_sbx_speed_claims_are_what_benchmarks_run_py_measured():
    """README.md and docs/plugins.md §8 state benchmarks/sbx_speed.json's ratios (run.py --only sbx)."""
    import json

    measured = json.loads((REPO / "benchmarks" / "sbx_speed.json").read_text(encoding="utf-8"))["results"]
    ratios = [f"{measured[name]['ratio']:.2f}×" for name in ("sbx_sac", "sbx_td3")]
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    (line,) = [line for line in readme.splitlines() if "`sbx-sac`" in line and "env steps/s" in line]
    speed = (REPO / "docs" / "plugins.md").read_text(encoding="utf-8").split("- **Speed**", 1)[1]
    speed = " ".join(speed.split("\n- ", 1)[0].split("\n\n", 1)[0].split())
    for text in (line, speed):
        assert f"{ratios[0]} (SAC) and {ratios[1]} (TD3)" in text
        assert "benchmarks/run.py --only sbx" in text


def test_every_relative_markdown_link_names_a_file_that_exists():
    """README.md and docs/*.md link each other (docs/evaluate.md, ../suites/gymnasium.toml): no dead link."""
    for page in DOCS:
        text = page.read_text(encoding="utf-8")
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[\w-]*)?\)", text):
            if re.match(r"^[a-z]+:", target):  # https:, mailto:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(REPO)}: dead link {target}"


# --------------------------------------------------------------------------------------------------
# docs/evaluate.md: its flags and refusals are the command's
# --------------------------------------------------------------------------------------------------
EVALUATE_GUIDE = REPO / "docs" / "evaluate.md"


def _evaluate_commands() -> list[str]:
    text = EVALUATE_GUIDE.read_text(encoding="utf-8")
    return re.findall(r"^\$ synbench evaluate (.*)$", text, re.M) + re.findall(
        r"`synbench evaluate ([^`]*)`", text
    )


def test_the_evaluate_guide_uses_only_flags_that_synbench_evaluate_has():
    import typer

    from synbench.cli import app

    command = typer.main.get_command(app).commands["evaluate"]
    flags = {opt for param in command.params for opt in param.opts if opt.startswith("-")}
    commands = _evaluate_commands()
    assert len(commands) >= 10
    used = {flag for line in commands for flag in re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", line)}
    assert used - {"--help"} <= flags, f"docs/evaluate.md uses flags synbench evaluate lacks: {used - flags}"
    assert {"--algo", "--env", "--suite", "--set", "--step", "--out"} <= used


def _documented_refusals() -> list[tuple[str, str]]:
    block = _between(EVALUATE_GUIDE.read_text(encoding="utf-8"), "evaluate-refusals")
    lines = [line for line in block.splitlines() if not line.startswith("```")]
    pairs = list(zip(lines[::2], lines[1::2], strict=True))
    for command, message in pairs:  # each refusal is one line under its command
        assert command.startswith("$ synbench evaluate "), command
        assert message.startswith("error: "), (command, message)
    return [(command.removeprefix("$ synbench "), message) for command, message in pairs]


NEED_NO_MODELS = (
    "checkpoints/missing ",
    "checkpoints/empty ",
    "checkpoints/junk ",
    "--step 3000",
    "rollouts=5 ",
)
"""Refusals of docs/evaluate.md that a test can reproduce without trained models."""


def test_the_refusals_of_the_evaluate_guide_are_what_the_command_prints(tmp_path, monkeypatch, capsys):
    import shlex

    from synbench.cli import main

    (tmp_path / "checkpoints" / "empty").mkdir(parents=True)
    (tmp_path / "checkpoints" / "junk").mkdir()
    (tmp_path / "checkpoints" / "junk" / "model_100.zip").write_bytes(b"not a zip")
    (tmp_path / "checkpoints" / "hopper-sac").mkdir()
    monkeypatch.chdir(tmp_path)
    reproduced = 0
    for command, message in _documented_refusals():
        if not any(part in command + " " for part in NEED_NO_MODELS):
            continue
        with pytest.raises(SystemExit) as exited:
            main(shlex.split(command))
        assert exited.value.code == 2, command
        assert capsys.readouterr().err.strip() == message, command
        assert not (tmp_path / "results").exists(), command
        reproduced += 1
    assert reproduced == len(NEED_NO_MODELS)


def _make_architecture():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_architecture", REPO / "docs" / "make_architecture.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    return make


def test_the_layout_of_docs_architecture_md_lists_every_module_as_its_docstring_says():
    make = _make_architecture()
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    block = re.search(re.escape(make.START) + r"\n(.*?)\n" + re.escape(make.END), text, re.S)
    assert block, "docs/architecture.md lacks its layout markers"
    assert block.group(1) == make.layout_markdown(), (
        "docs/architecture.md's layout differs from the modules; regenerate it with "
        "`.venv/bin/python docs/make_architecture.py`"
    )


def test_every_module_and_name_docs_architecture_md_names_exists():
    """The data-flow picture and the 'where does my change go' section name modules that exist."""
    import importlib

    make = _make_architecture()
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    text = re.sub(re.escape(make.START) + r".*?" + re.escape(make.END), "", text, flags=re.S)  # generated
    from synbench.moved_modules import MOVED

    names = set(re.findall(r"\b(synbench(?:_[a-z]+)?(?:\.[A-Za-z_]+)*)", text))
    packages = "|".join(p.name for p in (REPO / "synbench").iterdir() if (p / "__init__.py").exists())
    for package, rest in re.findall(rf"(?<![\w/.])({packages})/((?:[a-z_]+)?(?:\.[A-Za-z_]+)*)", text):
        names.add(".".join(["synbench", package, *filter(None, rest.split("."))]))  # the picture's paths
    assert len(names) > 45
    old = sorted(n for n in names if any(n == o or n.startswith(o + ".") for o in MOVED))
    assert not old, f"docs/architecture.md names module paths from before the packages: {old}"
    for name in sorted(names):
        parts = name.split(".")
        for cut in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                target = importlib.import_module(".".join(parts[:cut]))
            except ModuleNotFoundError:
                continue
            for attribute in parts[cut:]:
                assert hasattr(target, attribute), f"docs/architecture.md names {name}: no {attribute}"
                target = getattr(target, attribute)
            break
        else:
            raise AssertionError(f"docs/architecture.md names {name}, which is no module")


def test_no_source_file_cites_a_file_users_do_not_have():
    """Docstrings cite the docs (docs/architecture.md, docs/metrics.md), never the design notes."""
    cited = []
    for folder in ("synbench", "plugins", "examples", "docs", "benchmarks", "tools"):
        for path in (REPO / folder).rglob("*"):
            if path.suffix in (".py", ".md") and path.is_file():
                text = path.read_text(encoding="utf-8")
                if re.search(r"DESIGN(\.md)?\s*§|DESIGN\.md|\.\./shared|reference/[a-z_]+\.md", text):
                    cited.append(str(path.relative_to(REPO)))
    assert not cited, f"these cite files outside the repository: {cited}"


def _contract_rows(marker: str) -> list[str]:
    """The member names of the table between ``<!-- marker:start/end -->`` in docs/plugins.md."""
    table = _between((REPO / "docs" / "plugins.md").read_text(encoding="utf-8"), marker)
    return [
        re.match(r"\| `([a-z_0-9]+)", line).group(1) for line in table.splitlines() if line.startswith("| `")
    ]


def _protocol_members(protocol: type) -> set[str]:
    """The members a class must have to follow ``protocol``: its methods and annotated attributes."""
    methods = {n for n, v in vars(protocol).items() if callable(v) and not n.startswith("_")}
    return methods | set(getattr(protocol, "__annotations__", {}))


def test_the_algorithm_and_policy_tables_of_docs_plugins_md_are_synbench_api():
    """Every required member (the protocols) and every optional one (the api's lists), once, in order."""
    from synbench import api

    algorithm_rows = _contract_rows("algorithm-contract")
    required = [r for r in algorithm_rows if r not in api.ALGORITHM_OPTIONS]
    assert set(required) == _protocol_members(api.Algorithm)
    assert [r for r in algorithm_rows if r in api.ALGORITHM_OPTIONS] == list(api.ALGORITHM_OPTIONS)
    assert len(algorithm_rows) == len(set(algorithm_rows))
    policy_rows = _contract_rows("policy-contract")
    assert set(policy_rows) - set(api.POLICY_HOOKS) == _protocol_members(api.Policy)
    assert [r for r in policy_rows if r in api.POLICY_HOOKS] == list(api.POLICY_HOOKS)
    source = Path(api.__file__).read_text(encoding="utf-8")
    for name in (*api.ALGORITHM_OPTIONS, *api.POLICY_HOOKS):  # the api module documents each one too
        assert f"``{name}" in source, name


def test_the_synergy_controller_of_docs_plugins_md_passes_the_conformance_check():
    from synbench import InvalidParameterError
    from synbench.plugins import create_plugin_manager
    from synbench.testing import FakeAgent, check_algorithm

    controller = _plugin_example("synergy-controller")["SynergyController"]()
    plugins = create_plugin_manager()
    for name, params in (("arm3d", {"dof": 7, "task": "circle"}), ("arm2d", {"dof": 4})):
        agent = plugins.agents.get(name)
        hyper = {"synergies": 3}
        assert check_algorithm(controller, agent, params, hyperparameters=hyper) == [0]
        env = agent.make_env(params)
        try:
            with pytest.raises(InvalidParameterError, match="9 synergies need as many joints") as refused:
                controller.check_hyperparameters(agent.info(params), env, {"synergies": 9, "amplitude": 0.5})
        finally:
            env.close()
        assert refused.value.key == ("synergies",)
    fake = FakeAgent()  # no MuJoCo clock: refused, with the reason
    env = fake.make_env({"joints": 3})
    assert "env.unwrapped.data.time" in controller.incompatibility(fake.info({"joints": 3}), env)


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_synergy_controller_runs_as_a_third_party_plugin_with_its_sweep_validated(tmp_path):
    """Installed as a distribution of its own, from the docs' code alone: a suite without [training]."""
    from conftest import make_plugin_dist

    text = (REPO / "docs" / "plugins.md").read_text(encoding="utf-8")
    code = re.search(r"<!-- plugin-example: synergy-controller -->\n```python\n(.*?)```", text, re.S).group(1)
    module = code + "\n\nfrom synbench import hookimpl\n\n\n@hookimpl\ndef register_algorithms(register):\n"
    module += "    register(SynergyController())\n"
    site = make_plugin_dist(
        tmp_path / "site", "synergy-controller", {"synergy_ctrl": module}, {"sc": "synergy_ctrl"}
    )
    suite = tmp_path / "synergies.toml"
    suite.write_text(
        'seeds = 1\n[suite]\nname = "synergies"\ndescription = "a known number of synergies"\n'
        '[[agents]]\nname = "arm3d"\nlabel = "Arm"\nparams = { dof = 7, task = "circle" }\n'
        'sweep = { hyperparameter = "synergy-controller.synergies", values = [1, 3, 9] }\n'
        "[algorithms.synergy-controller]\n[evaluation]\nrollouts = 6\nsteps = 720\n"
    )
    refused = run_cli("validate", str(suite), pythonpath=site)
    assert refused.returncode == 2, refused.stderr
    assert (
        "agents[0].sweep.values[2] (synergy-controller.synergies = 9): 9 synergies need as many"
        in refused.stderr
    )
    suite.write_text(suite.read_text().replace("[1, 3, 9]", "[1, 3]"))
    out = tmp_path / "out"
    ran = run_cli("run", str(suite), "--out", str(out), "-q", pythonpath=site)
    assert ran.returncode == 0, ran.stderr
    report = json.loads(run_cli("report", str(out), "--format", "json", pythonpath=site).stdout)
    counts = {c["sweep"][1]: c["run_metrics"]["synergy_count"] for c in report["cells"]}
    assert counts == {1: 1, 3: 3}  # the spatial synergy count finds the controller's K


def test_no_doc_or_source_names_a_module_path_from_before_the_packages():
    """Docs, imports and docstrings name each module where it lives now; the old paths are for old callers.

    A quoted schema name that reads like a path (``"synbench.validity"``, a file format) is not a path.
    """
    from synbench.moved_modules import MOVED

    pattern = re.compile(r"(?<![\w.])(" + "|".join(re.escape(old) for old in MOVED) + r")\b(?![\"'])")
    docs = [*(REPO / "docs").glob("*.md"), REPO / "README.md", *(REPO / "examples").rglob("*.md")]
    sources = [
        path
        for folder in ("synbench", "plugins", "tests", "benchmarks", "reports", "tools", "docs", "examples")
        for path in (REPO / folder).rglob("*.py")
        if path.name not in ("moved_modules.py", "test_deprecations.py")  # they name the old paths
    ]
    assert len(sources) > 200
    found = [
        f"{path.relative_to(REPO)}: {match.group(1)}"
        for path in [*docs, *sources]
        for match in pattern.finditer(path.read_text(encoding="utf-8"))
    ]
    assert not found, f"name the module where it lives now (synbench.moved_modules.MOVED): {found}"


def test_docs_architecture_md_tree_lists_every_package_of_the_core():
    """The two-level tree names each package of ``synbench/`` once, and no package that is gone."""
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    listed = re.findall(r"^[├└]── ([a-z_]+)/ ", text, flags=re.M)
    packages = sorted(p.name for p in (REPO / "synbench").iterdir() if (p / "__init__.py").is_file())
    assert sorted(listed) == packages, f"docs/architecture.md's tree: {sorted(listed)}; the core: {packages}"
