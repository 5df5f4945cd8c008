"""Where ``synbench evaluate`` finds checkpoints trained elsewhere: the runs behind its input paths.

An input path is one of (docs/evaluate.md):

- a **synbench results directory** (``synbench.db``): every finished cell with kept model files
  (``training.keep_models``), with its agent, parameters, algorithm, hyperparameters, seed and the steps the
  store recorded;
- an **rl-zoo3 log folder** — an experiment ``logs/<algo>/<env id>_<n>/`` (``<env id>.zip``, the final model;
  ``rl_model_<steps>_steps.zip``, periodic checkpoints; ``<env id>/config.yml`` and ``args.yml``), an
  algorithm folder ``logs/<algo>/`` or the ``logs/`` folder itself: one run per experiment;
- a **directory of model files**: one run, a checkpoint per file;
- a **model file**: one run with one checkpoint.

Nothing here loads a model: the checkpoints' steps come from the store, from the file (through the
algorithm's ``load_policy``, :mod:`synbench.evaluation`) or from an SB3-style name ``…_<steps>_steps.zip``.
YAML files are read with PyYAML's safe loader, which builds plain data only (no Python objects).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synbench.errors import SynbenchError

STEPS_IN_NAME = re.compile(r"_(\d+)_steps$")
"""A checkpoint name such as ``rl_model_50000_steps.zip`` (SB3's ``CheckpointCallback``, rl-zoo3)."""

ZOO_CHECKPOINT = re.compile(r"^rl_model_(\d+)_steps\.zip$")
"""rl-zoo3's periodic checkpoints (``--save-freq``)."""

ZOO_SKIPPED = ("best_model.zip",)
"""Files of an rl-zoo3 experiment that are no training-order checkpoint: ``best_model.zip`` is the model
of the best evaluation so far, a selection across checkpoints, so a series with it would not be in training
order."""

INPUT_KINDS = (
    "model files (.zip, .pt), a directory of them, an rl-zoo3 log folder or a synbench results directory"
)


@dataclass
class SourceRun:
    """One training run whose checkpoints are to be evaluated.

    Attributes:
        kind: ``"synbench store"``, ``"rl-zoo3"``, ``"model files"``.
        origin: the directory (or file) that holds the run, as found.
        files: the model files, in training order where known.
        steps: model file → env steps, where the source records them (a synbench store).
        algorithm: the synbench algorithm name, where the source says (a store), else ``None``.
        zoo_algorithm: the rl-zoo3 algorithm name (``logs/<algo>/``), for rl-zoo3 runs.
        env_id: the Gymnasium id the run was trained on (rl-zoo3's ``args.yml``), else ``None``.
        env_kwargs: its keyword arguments (rl-zoo3's ``env_kwargs``).
        agent, agent_params, agent_label: the synbench agent configuration (a store), else ``None``.
        hyperparameters: the resolved hyperparameters (a store), else ``None``.
        seed: the cell seed (a store), else ``None``.
        evaluation: the ``[evaluation]`` table the store's run used (a store), else ``None``.
        variability: the cell's own ``evaluation.variability`` table where it differs from that run's
            (a profile's ``agents_evaluation``, an entry's ``evaluation``; a store), else ``None``.
        metrics: the store's suite ``metrics`` list (a store), else ``None``.
        sweep: ``(parameter, value)`` where the store's cell was one value of a sweep (a store), else
            ``None``: the evaluated cell keeps it, so the reports' sweep views and trends read it too.
        final: the file that is the run's final model (rl-zoo3: ``<env id>.zip``), if any.
        details: provenance for the store (original cell id, training seed, rl-zoo3 config, …).
        notes: what was left out and why.
    """

    kind: str
    origin: Path
    files: list[Path]
    steps: dict[Path, int] = field(default_factory=dict)
    algorithm: str | None = None
    zoo_algorithm: str | None = None
    env_id: str | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    agent: str | None = None
    agent_params: dict[str, Any] | None = None
    agent_label: str | None = None
    hyperparameters: dict[str, Any] | None = None
    seed: int | None = None
    evaluation: dict[str, Any] | None = None
    variability: dict[str, Any] | None = None
    metrics: list[str] | None = None
    sweep: tuple[str, Any] | None = None
    final: Path | None = None
    details: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def step_from_name(path: Path) -> int | None:
    """The env steps in an SB3-style checkpoint name ``…_<steps>_steps.<suffix>``, else ``None``."""
    match = STEPS_IN_NAME.search(path.name.removesuffix("".join(path.suffixes[-1:])))
    return int(match.group(1)) if match else None


def find_runs(
    paths: Iterable[Path], model_suffixes: Callable[[str | None], tuple[str, ...]]
) -> list[SourceRun]:
    """The runs behind the input ``paths``, in the order given.

    Args:
        paths: the inputs of ``synbench evaluate``.
        model_suffixes: the file suffixes that model files have (``.zip``, ``.pt``), for an algorithm name
            or ``None`` (all registered algorithms'); used to pick the model files of a plain directory.

    Raises:
        SynbenchError: a path that does not exist, cannot be read, or holds none of :data:`INPUT_KINDS`.
    """
    runs: list[SourceRun] = []
    for path in paths:
        runs += _runs_at(Path(path), model_suffixes)
    return runs


MAX_DEPTH = 6
"""Deepest directory level below an input where ``synbench evaluate`` looks for runs."""


def _runs_at(
    path: Path, model_suffixes: Callable[[str | None], tuple[str, ...]], depth: int = 0
) -> list[SourceRun]:
    if not path.exists():
        raise SynbenchError(f"{path}: no such file or directory; give {INPUT_KINDS}")
    if path.is_file():
        _check_readable(path)
        return [SourceRun("model files", path, [path])]
    if not path.is_dir():
        raise SynbenchError(f"{path}: not a regular file or directory; give {INPUT_KINDS}")
    if (path / "synbench.db").is_file():
        return store_runs(path)
    if zoo_experiment_name(path) is not None:
        return [zoo_run(path)]
    suffixes = model_suffixes(None)
    files = sorted(p for p in _listing(path) if p.is_file() and p.suffix in suffixes)
    if files:  # a directory of model files: one run
        for file in files:
            _check_readable(file)
        return [SourceRun("model files", path, files)]
    runs = _runs_below(path, model_suffixes, depth)
    if runs:
        return runs
    if depth:
        raise _NothingHere
    raise SynbenchError(
        f"{path}: holds no model files ({', '.join(suffixes)}), no rl-zoo3 experiment and no synbench.db, "
        f"nor do its subdirectories; give {INPUT_KINDS}"
    )


def _runs_below(
    path: Path, model_suffixes: Callable[[str | None], tuple[str, ...]], depth: int
) -> list[SourceRun]:
    """Every run in the subdirectories (``logs/<algo>/``, ``logs/``, a tree of runs), sorted by path."""
    runs: list[SourceRun] = []
    if depth >= MAX_DEPTH:
        return runs
    for child in _subdirectories(path):
        try:
            runs += _runs_at(child, model_suffixes, depth + 1)
        except _NothingHere:
            continue
    return runs


class _NothingHere(Exception):
    """A subdirectory without runs (skipped while looking below an input)."""


def _listing(path: Path) -> list[Path]:
    try:
        return list(path.iterdir())
    except OSError as exc:
        raise SynbenchError(f"{path}: cannot list the directory ({exc.strerror or exc})") from None


def _subdirectories(path: Path) -> list[Path]:
    return sorted(p for p in _listing(path) if p.is_dir())


def _check_readable(path: Path) -> None:
    try:
        with open(path, "rb") as handle:
            handle.read(1)
    except OSError as exc:
        raise SynbenchError(
            f"{path}: cannot read the file ({exc.strerror or exc}); check its permissions"
        ) from None


# --------------------------------------------------------------------------------------------------
# rl-zoo3
# --------------------------------------------------------------------------------------------------
def zoo_experiment_name(path: Path) -> str | None:
    """The env name of an rl-zoo3 experiment folder ``<env name>_<n>``, else ``None``.

    An experiment folder holds ``<env name>/args.yml`` or ``<env name>/config.yml`` (rl-zoo3's
    ``ExperimentManager``: ``logs/<algo>/<env name>_<n>/<env name>/``).
    """
    if not path.is_dir():
        return None
    for child in _subdirectories(path):
        if path.name.startswith(child.name + "_") and any(
            (child / name).is_file() for name in ("args.yml", "config.yml")
        ):
            return child.name
    return None


def _yaml(path: Path) -> dict[str, Any]:
    """A YAML mapping read with the safe loader; rl-zoo3's ``OrderedDict`` tag is read as a plain dict."""
    import yaml

    class Loader(yaml.SafeLoader):
        """SafeLoader that reads ``!!python/object/apply:collections.OrderedDict`` as a dict."""

    def ordered(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        pairs = loader.construct_sequence(node, deep=True)
        items = pairs[0] if len(pairs) == 1 and isinstance(pairs[0], list) else pairs
        return {str(k): v for k, v in items}

    Loader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered)
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=Loader)
    except (OSError, UnicodeDecodeError) as exc:
        raise SynbenchError(f"{path}: cannot read the file ({exc})") from None
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SynbenchError(f"{path}: not a YAML file synbench can read safely ({first})") from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise SynbenchError(f"{path}: holds a YAML {type(data).__name__}, not a mapping of settings")
    return dict(data)


_UNSUPPORTED_ZOO = {
    "normalize": "observation normalisation (VecNormalize): the policy expects normalised observations, and "
    "their statistics are a pickle (vecnormalize.pkl) that synbench does not load",
    "frame_stack": "frame stacking: the policy expects stacked observations",
    "env_wrapper": "an env wrapper: the policy expects the wrapped env's observations",
    "vec_env_wrapper": "a VecEnv wrapper: the policy expects the wrapped env's observations",
}


def _check_zoo_config(params: Path, config: Mapping[str, Any]) -> None:
    """Refuse a run whose policy saw observations the plain env does not give (:data:`_UNSUPPORTED_ZOO`)."""
    for key, why in _UNSUPPORTED_ZOO.items():
        if config.get(key) not in (None, False, "False", "false", ""):
            raise SynbenchError(
                f"{params / 'config.yml'}: {key} = {config[key]!r}; this run used {why}. synbench evaluates "
                "policies on the plain env; evaluate runs trained without it"
            )
    if (params / "vecnormalize.pkl").exists():
        raise SynbenchError(f"{params / 'vecnormalize.pkl'}: this run used {_UNSUPPORTED_ZOO['normalize']}")


def zoo_run(path: Path) -> SourceRun:
    """One rl-zoo3 experiment ``logs/<algo>/<env name>_<n>/``.

    Raises:
        SynbenchError: the experiment trained on wrapped or normalised observations (which the policy's
            checkpoints cannot be evaluated without), names an env id that would import a module, or holds
            no checkpoint.
    """
    name = zoo_experiment_name(path)
    assert name is not None
    params = path / name
    args = _yaml(params / "args.yml") if (params / "args.yml").is_file() else {}
    config = _yaml(params / "config.yml") if (params / "config.yml").is_file() else {}
    _check_zoo_config(params, config)
    env_id = args.get("env", name)
    if not isinstance(env_id, str) or not env_id or ":" in env_id:
        raise SynbenchError(
            f"{params / 'args.yml'}: env {env_id!r} is not a plain Gymnasium id (an id with ':' imports a "
            "module); give the env with --env"
        )
    kwargs = args.get("env_kwargs") or {}
    if not isinstance(kwargs, Mapping):
        raise SynbenchError(
            f"{params / 'args.yml'}: env_kwargs is {kwargs!r}, not a mapping of keyword arguments"
        )
    algo = args.get("algo") if isinstance(args.get("algo"), str) else path.parent.name
    checkpoints = []
    for file in _listing(path):
        match = ZOO_CHECKPOINT.match(file.name)
        if match and file.is_file():
            checkpoints.append((int(match.group(1)), file))
    files = [file for _, file in sorted(checkpoints)]
    final = path / f"{name}.zip"
    notes = []
    if final.is_file():
        files.append(final)
    for skipped in ZOO_SKIPPED:
        if (path / skipped).is_file():
            notes.append(
                f"{path / skipped}: left out (the best evaluation's model, not a training checkpoint)"
            )
    if not files:
        raise SynbenchError(
            f"{path}: an rl-zoo3 experiment without checkpoints (no rl_model_<steps>_steps.zip, no "
            f"{name}.zip)"
        )
    for file in files:
        _check_readable(file)
    seed = args.get("seed")
    details = {
        "rl_zoo3_experiment": str(path),
        "training_seed": seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
        "rl_zoo3_config": _plain(config),
    }
    return SourceRun(
        "rl-zoo3",
        path,
        files,
        zoo_algorithm=str(algo),
        env_id=env_id,
        env_kwargs=dict(kwargs),
        final=final if final.is_file() else None,
        details=details,
        notes=notes,
    )


def _plain(value: Any) -> Any:
    """``value`` as JSON-ready data (YAML floats, ints, strings, lists and dicts; anything else as text)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


# --------------------------------------------------------------------------------------------------
# synbench stores
# --------------------------------------------------------------------------------------------------
def store_runs(root: Path) -> list[SourceRun]:
    """The finished cells of a synbench results directory's latest run, with their kept model files.

    A cell without model files is still returned (``files`` empty): an algorithm that does not train (a
    controller such as ``pd``) is run again; any other such cell is left out by the caller. A cell that
    ``synbench evaluate`` itself wrote is followed to the model files it evaluated (its
    ``spec.evaluated``), so an evaluated store can be re-evaluated in turn.

    Raises:
        SynbenchError: the store cannot be read, a recorded model file is missing, or no cell is finished.
    """
    from synbench.store import Store

    store = Store.open(root)
    try:
        run = store.latest_run()
        cells = [c for c in store.cells(run["cells"]) if c["status"] == "done"]
        specs = _specs(store, [c["id"] for c in cells])
        runs = []
        for cell in cells:
            files, steps = _cell_models(root, store, cell["id"], specs.get(cell["id"], {}))
            runs.append(
                SourceRun(
                    "synbench store",
                    root,
                    files,
                    steps,
                    algorithm=cell["algorithm"],
                    agent=cell["agent"],
                    agent_params=dict(cell["agent_params"]),
                    agent_label=cell["agent_label"],
                    hyperparameters=dict(cell["hyperparameters"]),
                    seed=int(cell["seed"]),
                    evaluation=dict(run["suite"].get("evaluation") or {}),
                    variability=_own_variability(specs.get(cell["id"], {}), run["suite"]),
                    metrics=list(run["suite"].get("metrics") or []),
                    sweep=tuple(cell["sweep"]) if cell.get("sweep") else None,
                    details={"store": str(root), "cell": cell["id"]},
                )
            )
    finally:
        store.close()
    if not runs:
        raise SynbenchError(f"{root}: nothing to evaluate: the store holds no finished cell")
    return runs


def _own_variability(spec: Mapping[str, Any], suite: Mapping[str, Any]) -> dict[str, Any] | None:
    """The cell's ``evaluation.variability`` table (from its spec) if it is not its run's suite-wide one."""
    stored = (spec.get("settings") or {}).get("variability")
    if not isinstance(stored, Mapping):
        return None
    own = {k: v for k, v in stored.items() if v is not None}
    suite_wide = (suite.get("evaluation") or {}).get("variability") or {"kind": "none"}
    return None if own == {k: v for k, v in suite_wide.items() if v is not None} else own


def _specs(store: Any, cell_ids: list[str]) -> dict[str, dict[str, Any]]:
    import json

    found = {}
    for cell_id, text in store.connection.execute("SELECT id, spec_json FROM cells"):
        if cell_id in cell_ids:
            try:
                found[cell_id] = json.loads(text)
            except (TypeError, ValueError):
                found[cell_id] = {}
    return found


def _cell_models(
    root: Path, store: Any, cell_id: str, spec: Mapping[str, Any]
) -> tuple[list[Path], dict[Path, int]]:
    """A cell's model files in training order, and their steps."""
    files, steps = [], {}
    evaluated = spec.get("evaluated")
    if isinstance(evaluated, Mapping):
        for checkpoint in evaluated.get("checkpoints") or []:
            path = Path(str(checkpoint["path"]))
            files.append(path)
            steps[path] = int(checkpoint["step"])
        return files, steps
    inside = root.resolve()
    for checkpoint in store.checkpoints(cell_id):
        relative = checkpoint.get("model_file")
        if not relative:
            continue
        path = (root / relative).resolve()
        if inside not in path.parents:
            raise SynbenchError(
                f"{store.db_path}: cell {cell_id} step {checkpoint['step']}: model_file {relative!r} lies "
                "outside the results directory; the store is damaged"
            )
        if not path.is_file():
            raise SynbenchError(
                f"{path}: the store records this model file for cell {cell_id} step {checkpoint['step']}, "
                "but it is missing; restore the directory, or evaluate the cells that have their files"
            )
        _check_readable(path)
        files.append(path)
        steps[path] = int(checkpoint["step"])
    return files, steps
