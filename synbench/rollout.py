"""Rollout arrays of one checkpoint, with documented shapes, and their compressed save/load.

One :class:`RolloutBatch` holds R rollouts of T env steps. Every signal of :data:`synbench.signals.SIGNALS`
(shape, unit, sign and source there) is one field, the per-step shape prefixed by (R, T): ``ctrl``
(R, T, J), ``work`` (R, T), ``task_jacobian`` (R, T, E, J), ``task_score`` (R, T), … — except ``qpos``,
(R, T + 1, J), whose index 0 is the reset state, so ``qpos[:, t + 1]`` is the state after step t, the
state at which step t's ``tracked_point``, ``target`` and ``task_jacobian`` were recorded. Besides the
signals: ``action`` (R, T, A), the raw policy output (drawn from the policy's distribution under
``policy_sampling``); ``applied_action`` (R, T, A), the action the env was stepped with where the
evaluation adds motor noise (``evaluation.variability`` kinds ``motor_noise`` and ``signal_noise``:
``action`` plus the noise, clipped to the action range),
else ``None`` (the env was stepped with ``action``); and ``reward`` (R, T), the env's reward. Optional
signals are ``None`` where the agent does not report them, and so is every required signal that an agent
declares unavailable (``AgentInfo.unavailable_signals``: ``actuator_force``, ``actuator_velocity``,
``work``, ``qpos``, ``forward_velocity``).
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from synbench.signals import MAY_BE_UNAVAILABLE, OPTIONAL
from synbench.store import atomic_write_bytes

_OPTIONAL = OPTIONAL + MAY_BE_UNAVAILABLE + ("applied_action",)  # absent from a saved batch means None

NOT_SIGNALS = ("action", "applied_action", "reward", "dt")
"""The fields of :class:`RolloutBatch` that are not signals of :data:`synbench.signals.SIGNALS`."""


@dataclass
class RolloutBatch:
    """R rollouts × T steps of one checkpoint (see the module docstring for shapes and units).

    Attributes:
        dt: seconds per env step.
    """

    action: np.ndarray
    ctrl: np.ndarray
    actuator_force: np.ndarray | None
    actuator_velocity: np.ndarray | None
    work: np.ndarray | None
    qpos: np.ndarray | None
    forward_velocity: np.ndarray | None
    reward: np.ndarray
    dt: float
    task_error: np.ndarray | None = None
    contacts: np.ndarray | None = None
    tracked_point: np.ndarray | None = None
    target: np.ndarray | None = None
    task_jacobian: np.ndarray | None = None
    task_score: np.ndarray | None = None
    applied_action: np.ndarray | None = None

    @property
    def stepped_action(self) -> np.ndarray:
        """The actions the env was stepped with, (R, T, A): ``applied_action`` if recorded, else ``action``.

        (The two differ only under motor noise.)
        """
        return self.action if self.applied_action is None else self.applied_action

    @property
    def n_rollouts(self) -> int:
        """R."""
        return int(self.ctrl.shape[0])

    @property
    def n_steps(self) -> int:
        """T."""
        return int(self.ctrl.shape[1])

    def signal(self, name: str) -> np.ndarray:
        """Return the synergy source signal ``name`` (``"ctrl"`` or ``"actuator_force"``), (R, T, J)."""
        if name not in ("ctrl", "actuator_force", "action"):
            raise ValueError(f"signal must be 'ctrl', 'actuator_force' or 'action', got {name!r}")
        value = getattr(self, name)
        if value is None:
            raise ValueError(f"signal '{name}' was not recorded: the agent declared it unavailable")
        return value

    def save(self, path: Path) -> Path:
        """Write the batch to ``path`` (``.npz``, compressed) atomically: temp file, then rename."""
        path = Path(path)
        atomic_write_bytes(path, self.to_bytes())
        return path

    def to_bytes(self) -> bytes:
        """The content of the ``.npz`` file that :meth:`save` writes (for sending it elsewhere).

        The archive ``numpy.savez_compressed`` writes (one ``<field>.npy`` member per array, read back
        bit for bit by ``numpy.load``), deflated at zlib level 1 instead of its level 6: on rollout arrays
        (float64 mantissas compress little at any level) 2.2–2.7× faster for files 1–4 % larger
        (measured on 10 × 1000 steps: Arm2D 8-DOF 0.31 s vs 0.70 s, 4.02 vs 3.95 MB; HalfCheetah 0.13 s
        vs 0.34 s, 1.88 vs 1.83 MB).
        """
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
        arrays["dt"] = np.asarray(self.dt)
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
            for name, value in arrays.items():
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
        return buffer.getvalue()

    @classmethod
    def load(cls, path: Path) -> RolloutBatch:
        """Read a batch written by :meth:`save`."""
        with np.load(Path(path)) as data:
            kwargs = {name: data[name] for name in data.files if name != "dt"}
            dt = float(data["dt"])
        for name in _OPTIONAL:
            kwargs.setdefault(name, None)
        return cls(dt=dt, **kwargs)
