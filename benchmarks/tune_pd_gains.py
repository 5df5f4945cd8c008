"""How the PD baseline's default gains were chosen: a grid search of RMS tracking error.

For each gain set (k, A, B) this runs the Jacobian-transpose PD controller for 2 rollouts × 1000 steps
on Arm2D (2 DOF, line), Arm3D (3 DOF, planar line) and Arm3D (3 DOF, circle) and prints the RMS fingertip
error of each and their geometric mean, best first.

    .venv/bin/python benchmarks/tune_pd_gains.py
"""

from __future__ import annotations

import itertools

import numpy as np
from synbench_pd.controller import PDPolicy

from synbench.execution.collector import RolloutCollector
from synbench.metrics.energy import rms_error, work_from_steps
from synbench.plugins import load_plugins

TASKS = (
    ("arm2d", {"dof": 2}),
    ("arm3d", {"dof": 3, "task": "line"}),
    ("arm3d", {"dof": 3, "task": "circle"}),
)
GRID = {"k": (300.0, 1000.0, 3000.0, 10000.0), "A": (0.0, 2.0), "B": (1.0, 3.0, 10.0)}


def evaluate(gains: dict[str, float], agents: dict) -> list[tuple[float, float]]:
    """(RMS error m, energy J) per task for one gain set."""
    results = []
    for (_, params), agent in agents.items():
        info = agent.info(dict(params))
        collector = RolloutCollector(agent.make_env(dict(params)), rollouts=2, steps=1000, seed=0, dt=info.dt)
        batch = collector.collect(PDPolicy(gains))
        results.append((float(rms_error(batch.task_error).mean()), float(work_from_steps(batch.work).mean())))
    return results


def main() -> None:
    plugins = load_plugins()
    agents = {(name, tuple(params.items())): plugins.agents.get(name) for name, params in TASKS}
    rows = []
    for k, a, b in itertools.product(GRID["k"], GRID["A"], GRID["B"]):
        results = evaluate({"k": k, "A": a, "B": b}, agents)
        errors = [e for e, _ in results]
        rows.append((float(np.exp(np.mean(np.log(errors)))), k, a, b, results))
    rows.sort()
    print("geo-mean RMS [m]    k      A     B   | " + " | ".join(f"{n} {dict(p)}" for n, p in TASKS))
    for score, k, a, b, results in rows[:12]:
        cells = " | ".join(f"{e:.4f} m, {w:.1f} J" for e, w in results)
        print(f"{score:.4f}          {k:6.0f} {a:5.1f} {b:5.1f} | {cells}")


if __name__ == "__main__":
    main()
