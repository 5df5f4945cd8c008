"""R² curves of 30 checkpoints: synbench's one-SVD curve against the thesis code's per-k scikit-learn refits.

Data: 30 checkpoints, each 10 rollouts × 50 steps × 12 joints of seeded random signals (a few shared
sinusoidal "synergies" mixed into the joints, plus noise), turned into the 10 × 600 spatiotemporal
matrix by :func:`synbench.metrics.synergy.spatiotemporal_matrix` (window [0, 50), peak alignment,
per-rollout temporal centring), so every approach sees the same 30 matrices.

- synbench: ``r2_curve(X, 9, "reference")`` and ``r2_curve(X, 9, "vaf")``: all k = 1..9 from one SVD.
- thesis code (``AdaptiveW_Extract_SA_P_PI_corr_each_trial_SVD.py``, see reference/original-code.md §2):
  for every k = 1..9 a new fit, then R² from the reconstruction.
  ``reference``: ``TruncatedSVD(n_components=k, algorithm="randomized", n_iter=5)``, X̂ = X·W·Wᵀ,
  R²_k = 1 − ‖X − X̂‖_F / ‖X − s‖_F (norms not squared; s = the scalar sum of the column means, ≈ 0).
  ``vaf``: ``PCA(n_components=k)``, X̂ = inverse_transform(transform(X)),
  R²_k = 1 − ‖X − X̂‖²_F / ‖X − X̄‖²_F.
  The thesis code left ``random_state`` at None; here it is fixed (0) so that the printed differences
  repeat from run to run.

Each timing is the best of a few repeats (``time.perf_counter``); the ratio is baseline / synbench, both
timed in this process. The curves are compared too (maximum absolute difference over all 30 × 9 values):
with only 10 rows, the randomized range finder's k + 10 probe vectors span the whole row space, so even
the randomized solvers agree with the exact SVD to rounding error here.

Run: ``.venv/bin/python benchmarks/bench_r2_curve.py [--repeats-synbench 20] [--repeats-sklearn 3]``
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from sklearn.decomposition import PCA, TruncatedSVD

from synbench.metrics.synergy import r2_curve, spatiotemporal_matrix

CHECKPOINTS = 30
ROLLOUTS = 10
STEPS = 50
JOINTS = 12
K = 9
SEED = 0


def make_matrices(seed: int = SEED) -> list[np.ndarray]:
    """30 seeded spatiotemporal matrices of shape (ROLLOUTS, STEPS · JOINTS)."""
    rng = np.random.default_rng(seed)
    t = np.arange(STEPS) * 0.05
    matrices = []
    for _ in range(CHECKPOINTS):
        n_synergies = int(rng.integers(1, 5))
        freq = rng.uniform(0.5, 3.0, size=n_synergies)
        phase = rng.uniform(0.0, 2.0 * np.pi, size=(ROLLOUTS, n_synergies))
        basis = np.sin(2.0 * np.pi * freq[None, None, :] * t[None, :, None] + phase[:, None, :])  # (R, T, S)
        mixing = rng.normal(size=(n_synergies, JOINTS))
        noise = rng.uniform(0.05, 1.0)
        actions = np.tanh(basis @ mixing + noise * rng.normal(size=(ROLLOUTS, STEPS, JOINTS)))
        matrices.append(spatiotemporal_matrix(actions, 0, STEPS, align="peak"))
    return matrices


def synbench_curves(matrices: list[np.ndarray], variant: str) -> np.ndarray:
    return np.array([r2_curve(X, K, variant) for X in matrices])


def sklearn_reference_curve(X: np.ndarray) -> np.ndarray:
    """Thesis code: TruncatedSVD refit per k, unsquared Frobenius ratio."""
    s = X.mean(axis=0) @ np.ones(X.shape[1])  # the reference's scalar "mean", ≈ 0 for centred rows
    sst = np.linalg.norm(X - s)
    curve = np.empty(K)
    for k in range(1, K + 1):
        svd = TruncatedSVD(n_components=k, algorithm="randomized", n_iter=5, random_state=0).fit(X)
        w = svd.components_.T
        curve[k - 1] = 1.0 - np.linalg.norm(X - X @ w @ w.T) / sst
    return curve


def sklearn_vaf_curve(X: np.ndarray) -> np.ndarray:
    """Centred PCA refit per k, squared ratio (thesis eq. 1.1.5)."""
    sst = np.linalg.norm(X - X.mean(axis=0)) ** 2
    curve = np.empty(K)
    for k in range(1, K + 1):
        pca = PCA(n_components=k, random_state=0).fit(X)
        curve[k - 1] = 1.0 - np.linalg.norm(X - pca.inverse_transform(pca.transform(X))) ** 2 / sst
    return curve


def best_time(function: Callable[[], np.ndarray], repeats: int) -> tuple[float, np.ndarray]:
    """Best wall time of ``repeats`` calls (after one warm-up call), and the last result."""
    result = function()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def compare(repeats_synbench: int = 20, repeats_sklearn: int = 3) -> list[dict[str, Any]]:
    """Both variants: best-of-N seconds of synbench's curves and of the sklearn refits, on the 30 matrices.

    One dict per variant: ``variant``, ``baseline``, ``synbench_s``, ``sklearn_s``, ``max_abs_diff``.
    """
    matrices = make_matrices()
    rows = []
    for variant, baseline_name, baseline in (
        ("reference", "TruncatedSVD(randomized, n_iter=5) per k", sklearn_reference_curve),
        ("vaf", "PCA per k", sklearn_vaf_curve),
    ):
        ours_s, ours = best_time(lambda v=variant: synbench_curves(matrices, v), repeats_synbench)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs_s, theirs = best_time(
                lambda f=baseline: np.array([f(X) for X in matrices]), repeats_sklearn
            )
        rows.append(
            {
                "variant": variant,
                "baseline": baseline_name,
                "synbench_s": ours_s,
                "sklearn_s": theirs_s,
                "max_abs_diff": float(np.abs(ours - theirs).max()),
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats-synbench", type=int, default=20, help="timed runs of synbench")
    parser.add_argument("--repeats-sklearn", type=int, default=3, help="timed runs of the sklearn refits")
    args = parser.parse_args()

    print(
        f"{CHECKPOINTS} checkpoints × spatiotemporal matrix ({ROLLOUTS}, {STEPS * JOINTS}) "
        f"({ROLLOUTS} rollouts × {STEPS} steps × {JOINTS} joints), k = 1..{K}"
    )
    rows = compare(args.repeats_synbench, args.repeats_sklearn)
    for row in rows:
        ours_s, theirs_s = row["synbench_s"], row["sklearn_s"]
        print(
            f"{row['variant']:<9}  synbench r2_curve {ours_s * 1e3:8.2f} ms   {row['baseline']:<40} "
            f"{theirs_s * 1e3:9.1f} ms   ratio {theirs_s / ours_s:7.1f}x   "
            f"max |ΔR²| {row['max_abs_diff']:.2e}"
        )
    ours_total = sum(r["synbench_s"] for r in rows)
    theirs_total = sum(r["sklearn_s"] for r in rows)
    print(
        f"both       synbench {ours_total * 1e3:.2f} ms, sklearn refits {theirs_total * 1e3:.1f} ms, "
        f"ratio {theirs_total / ours_total:.1f}x (best of {args.repeats_synbench} / {args.repeats_sklearn})"
    )


if __name__ == "__main__":
    main()
