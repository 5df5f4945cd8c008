"""Rendering a stored rollout to a video: the Python API behind ``synbench render``.

A rollout file keeps the actions and the actuated joints' positions, not the whole simulator state, so a
rollout is *replayed*: the cell's agent env is rebuilt from the store (agent name and resolved
parameters), reset with the seed the evaluation used (``evaluation seed + 1000 · cell seed + rollout``,
as :class:`~synbench.execution.cell_runner.CellRunner` seeds its
:class:`~synbench.execution.collector.RolloutCollector`) and driven open-loop by the stored actions (the
applied ones, with any motor noise of ``evaluation.variability``; a ``start_spread`` is set on the render env
too). The physics is deterministic, so the frames are those of the evaluated rollout; the replayed joint
positions are compared with the stored ones to prove it.

Rendering is the agent's business (the core imports no simulator): an agent that can render offers the
:class:`~synbench.capabilities.RenderEnv` capability by defining ``make_render_env(params, *, width,
height)``, returning an env whose ``render()`` gives RGB frames (the first-party MuJoCo agents do, with
MuJoCo's offscreen renderer).
"""

from __future__ import annotations

import importlib.util
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import SIGNALS_KEY
from synbench.capabilities import RenderEnv, StartSpread, require
from synbench.errors import DependencyNotInstalled, SynbenchError
from synbench.plugins import Plugins, create_plugin_manager
from synbench.rollout import RolloutBatch
from synbench.store import Store

FORMATS = (".gif", ".mp4")
"""Output formats, by file suffix (``.mp4`` needs imageio's ffmpeg plugin, ``imageio-ffmpeg``)."""

MUJOCO_GL_VALUES = ("", "egl", "osmesa", "glfw", "glx", "wgl", "cgl", "enable", "enabled", "on", "true", "1")
"""MUJOCO_GL values that name an OpenGL backend (MuJoCo refuses any other value when it is imported)."""

NO_GL = (
    "install an OpenGL backend for offscreen rendering: EGL (Debian/Ubuntu: apt-get install libegl1 "
    "libgl1-mesa-dri; MUJOCO_GL=egl) or OSMesa (apt-get install libosmesa6; MUJOCO_GL=osmesa)"
)


@dataclass(frozen=True)
class RenderResult:
    """What :func:`render_rollout` wrote.

    Attributes:
        output: the video file.
        frames: frames written (the reset state, then one per replayed env step).
        fps: frames per second of the video.
        max_qpos_error: largest difference between the replayed and the stored actuated joint positions
            (0 for a faithful replay; ``nan`` if the env reports no positions).
    """

    output: Path
    frames: int
    fps: float
    max_qpos_error: float


def check_gl_backend() -> None:
    """Refuse a ``MUJOCO_GL`` that names no OpenGL backend, before a simulator is imported.

    Raises:
        DependencyNotInstalled: the value, what is valid and what to install.
    """
    value = os.environ.get("MUJOCO_GL", "")
    if value.lower().strip() not in MUJOCO_GL_VALUES:
        raise DependencyNotInstalled(
            f"MUJOCO_GL={value!r} names no OpenGL backend (valid: egl, osmesa, glfw), so nothing can be "
            f"rendered; {NO_GL}"
        )


def _listing(values: list[str], limit: int = 20) -> str:
    shown = ", ".join(values[:limit])
    return shown + (f" and {len(values) - limit} more" if len(values) > limit else "")


def _cell_and_rollout(store: Store, cell_id: str, step: int) -> tuple[dict[str, Any], dict[str, Any], Path]:
    cells = {c["id"]: c for c in store.cells()}
    if cell_id not in cells:
        valid = _listing(sorted(cells)) or "(none: the store holds no cell)"
        raise SynbenchError(f"{store.root}: no cell '{cell_id}' in this store; its cells: {valid}")
    steps = {c["step"]: c for c in store.checkpoints(cell_id)}
    if step not in steps:
        valid = _listing([str(s) for s in sorted(steps)]) or "(none stored yet)"
        raise SynbenchError(f"cell '{cell_id}' has no checkpoint at step {step}; its checkpoints: {valid}")
    rollout_file = steps[step].get("rollout_file")
    if not rollout_file or not (store.root / rollout_file).is_file():
        raise SynbenchError(f"cell '{cell_id}' @ step {step}: its rollout file {rollout_file} is missing")
    row = store.connection.execute("SELECT spec_json FROM cells WHERE id = ?", (cell_id,)).fetchone()
    return cells[cell_id], json.loads(row[0]), store.root / rollout_file


def _writer_check(output: Path) -> None:
    suffix = output.suffix.lower()
    if suffix not in FORMATS:
        raise SynbenchError(f"{output}: unknown video format '{suffix}'; valid: {', '.join(FORMATS)}")
    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise DependencyNotInstalled(
            f"{output}: writing .mp4 needs imageio's ffmpeg plugin: pip install imageio-ffmpeg "
            "(or write a .gif)"
        )


def _write(output: Path, frames: np.ndarray, fps: float) -> None:
    import imageio.v3 as iio

    output.parent.mkdir(parents=True, exist_ok=True)
    if output.suffix.lower() == ".gif":
        iio.imwrite(output, frames, extension=".gif", duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(output, frames, extension=".mp4", fps=fps, plugin="FFMPEG")


def render_rollout(
    store_root: Path,
    cell_id: str,
    step: int,
    output: Path,
    *,
    rollout: int = 0,
    frames: int | None = None,
    width: int = 480,
    height: int = 360,
    fps: float | None = None,
    plugins: Plugins | None = None,
) -> RenderResult:
    """Replay one stored rollout of a checkpoint in its agent's env and write the frames as a video.

    Args:
        store_root: the results directory.
        cell_id: the cell (``synbench report`` and the store list them).
        step: the checkpoint's env steps.
        output: ``.gif`` or ``.mp4`` file.
        rollout: which of the checkpoint's R rollouts.
        frames: at most this many frames (the reset state and the first ``frames − 1`` steps); default all.
        width: image width in pixels.
        height: image height in pixels.
        fps: frames per second (default: real time, 1 / dt).
        plugins: the loaded plugins (default: every installed one).

    Raises:
        SynbenchError: an unknown cell, step or rollout (the message lists the valid ones), an agent that
            cannot render (``MissingCapability``: it offers no :class:`~synbench.capabilities.RenderEnv`), or
            no working OpenGL backend (``DependencyNotInstalled``).
    """
    output = Path(output)
    _writer_check(output)
    if frames is not None and frames < 1:
        raise SynbenchError(f"--frames must be at least 1 (got {frames})")
    store = Store.open(Path(store_root))
    try:
        cell, spec, rollout_path = _cell_and_rollout(store, cell_id, step)
    finally:
        store.close()
    batch = RolloutBatch.load(rollout_path)
    actions = np.asarray(batch.stepped_action)  # what the env was stepped with (motor noise included)
    if not 0 <= rollout < actions.shape[0]:
        raise SynbenchError(
            f"cell '{cell_id}' @ step {step}: no rollout {rollout}; valid: 0..{actions.shape[0] - 1}"
        )
    actions = actions[rollout]
    stored_qpos = None if batch.qpos is None else np.asarray(batch.qpos)[rollout]  # None: not recorded
    count = len(actions) + 1 if frames is None else min(frames, len(actions) + 1)
    settings = spec.get("settings", {})
    seed = int(settings.get("seed", 1_000_003)) + 1000 * int(cell["seed"]) + rollout
    dt = cell.get("dt") or batch.dt
    rate = float(fps) if fps else 1.0 / float(dt)

    plugins = plugins or create_plugin_manager()
    agent = plugins.agents.get(cell["agent"])
    render_env = require(agent, RenderEnv, by="synbench render")
    env = render_env.make(cell["agent_params"], width=width, height=height)
    images, errors = [], []
    try:
        variability = settings.get("variability") or {}
        if variability.get("kind") == "start_spread":
            require(env, StartSpread, by="synbench render").set_scale(float(variability["scale"]))
        _obs, info = env.reset(seed=seed)
        images.append(np.asarray(env.render()))
        reset_qpos = info.get(SIGNALS_KEY, {}).get("qpos")
        if reset_qpos is not None and stored_qpos is not None:
            errors.append(float(np.max(np.abs(np.asarray(reset_qpos) - stored_qpos[0]))))
        for t in range(count - 1):
            _obs, _reward, _terminated, _truncated, info = env.step(actions[t])
            images.append(np.asarray(env.render()))
            qpos = info.get(SIGNALS_KEY, {}).get("qpos")
            if qpos is not None and stored_qpos is not None:
                errors.append(float(np.max(np.abs(np.asarray(qpos) - stored_qpos[t + 1]))))
    finally:
        env.close()
    _write(output, np.stack(images).astype(np.uint8), rate)
    return RenderResult(output, len(images), rate, max(errors) if errors else float("nan"))
