"""The synergies of one checkpoint: extracted once (PCA and NMF), counted, and stored with the checkpoint.

:func:`extract_synergies` decomposes the checkpoint's spatial matrix (its windowed source signal, every
(rollout, step) sample a row; docs/metrics.md §11) with PCA and with NMF (scikit-learn) and counts the
synergies each needs to reach the VAF threshold ``evaluation.synergy_vaf``. It runs once per checkpoint
through the checkpoint's context (:data:`SYNERGIES`), so its two metrics, ``synergy_count`` and
``synergy_count_nmf``, and the cell runner, which stores the synergy set as
``cells/<cell id>/synergies/<step>.npz`` (:meth:`SynergySet.to_bytes`), share one decomposition. Reports
read the stored sets back (:func:`load_synergy_set`) to show and compare them without re-running.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from synbench.analysis.synergy_analysis import is_degenerate
from synbench.api import Direction
from synbench.metric_table import RunLevel, SynergyMeasure
from synbench.metrics import synergies

if TYPE_CHECKING:  # pragma: no cover
    from synbench.analysis.checkpoint_context import CheckpointContext

SYNERGIES = "synbench.synergies"
"""The :meth:`~synbench.analysis.checkpoint_context.CheckpointContext.shared` key of the checkpoint's synergy
set."""

NMF_MAX_ITER = 400
"""Iterations of each NMF fit (scikit-learn's coordinate-descent solver, NNDSVDa start, seed 0)."""

NMF_STRIDE = 4
"""NMF is fitted to every 4th sample of each rollout's window: neighbouring steps' commands are nearly
equal (50 Hz control of movements below 1 Hz), and the stride cuts the fits' time about fourfold with the
controls' counts unchanged (measured: docs/metrics.md §11)."""


@dataclass(frozen=True)
class SynergySet:
    """One checkpoint's spatial synergies.

    Attributes:
        threshold: the VAF threshold of the counts.
        pca: (J, J) principal directions (unit rows, sign-fixed), in order of explained variance.
        pca_vaf: (J,) cumulative VAF of the first k directions.
        pca_count: the fewest directions reaching ``threshold``.
        nmf: (k, 2J) NMF synergies over the split channels (unit rows; channel 2j is joint j's positive
            part, 2j + 1 its negative part), at k = ``nmf_count`` (the largest k tried where none reaches).
        nmf_activations: (N, k) their activations (float32), N = R·L samples, rollout-major.
        nmf_vaf: (k,) VAF of the NMF fits of 1..k synergies (NaN for the k below which even the truncated
            SVD of the split channels cannot reach the threshold: those are not fitted).
        nmf_count: the fewest NMF synergies reaching ``threshold``, or ``None``.
    """

    threshold: float
    pca: np.ndarray
    pca_vaf: np.ndarray
    pca_count: int | None
    nmf: np.ndarray
    nmf_activations: np.ndarray
    nmf_vaf: np.ndarray
    nmf_count: int | None

    def to_bytes(self) -> bytes:
        """The set as a compressed ``.npz`` (counts of ``None`` stored as −1)."""
        buffer = io.BytesIO()
        np.savez_compressed(
            buffer,
            threshold=np.float64(self.threshold),
            pca=self.pca,
            pca_vaf=self.pca_vaf,
            pca_count=np.int64(-1 if self.pca_count is None else self.pca_count),
            nmf=self.nmf,
            nmf_activations=self.nmf_activations.astype(np.float32),
            nmf_vaf=self.nmf_vaf,
            nmf_count=np.int64(-1 if self.nmf_count is None else self.nmf_count),
        )
        return buffer.getvalue()


def load_synergy_set(path: Path) -> SynergySet:
    """A stored set (:meth:`SynergySet.to_bytes`)."""
    with np.load(path) as data:

        def count(key: str) -> int | None:
            value = int(data[key])
            return None if value < 0 else value

        return SynergySet(
            threshold=float(data["threshold"]),
            pca=data["pca"],
            pca_vaf=data["pca_vaf"],
            pca_count=count("pca_count"),
            nmf=data["nmf"],
            nmf_activations=data["nmf_activations"],
            nmf_vaf=data["nmf_vaf"],
            nmf_count=count("nmf_count"),
        )


def decompose(
    samples: np.ndarray, threshold: float = synergies.DEFAULT_VAF, nmf_samples: np.ndarray | None = None
) -> SynergySet:
    """PCA and NMF of the N × J ``samples`` (uncentred windowed signal, every row one (rollout, step)).

    NMF fits k = 1, 2, … synergies (at most 2J, the split channels) until one reaches the threshold, on
    ``nmf_samples`` where given (a subsample of the rows; the activations are its rows'), else on
    ``samples``.

    Raises:
        ValueError: samples without variance (nothing to decompose).
    """
    samples = np.asarray(samples, dtype=float)
    pca, pca_vaf = synergies.pca_synergies(samples)
    channels = synergies.split_signed(samples if nmf_samples is None else nmf_samples)
    if not np.any(channels > 0):
        raise ValueError("the signal is all zero: there is nothing to decompose")
    from sklearn.decomposition import NMF
    from sklearn.exceptions import ConvergenceWarning

    # no rank-k factorisation reconstructs better than the truncated SVD (Eckart–Young), so no NMF of
    # fewer synergies than the SVD needs can reach the threshold: those fits are skipped (VAF NaN)
    first = synergies.count_at(synergies.uncentred_vaf(channels), threshold) or channels.shape[1]
    vafs: list[float] = [float("nan")] * (first - 1)
    fit = (np.zeros((1, channels.shape[1])), np.zeros((channels.shape[0], 1)))
    for k in range(first, channels.shape[1] + 1):
        model = NMF(n_components=k, init="nndsvda", max_iter=NMF_MAX_ITER, random_state=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            activations = model.fit_transform(channels)
        components = model.components_
        vafs.append(synergies.nmf_vaf(channels, activations, components))
        norms = np.linalg.norm(components, axis=1)
        scale = np.where(norms > 0, norms, 1.0)
        fit = (components / scale[:, None], activations * scale[None, :])
        if vafs[-1] >= threshold - 1e-12:
            break
    return SynergySet(
        threshold=float(threshold),
        pca=pca,
        pca_vaf=pca_vaf,
        pca_count=synergies.count_at(pca_vaf, threshold),
        nmf=fit[0],
        nmf_activations=fit[1].astype(np.float32),
        nmf_vaf=np.asarray(vafs),
        nmf_count=synergies.count_at(np.asarray(vafs), threshold),
    )


def extract_synergies(context: CheckpointContext) -> SynergySet | None:
    """The checkpoint's synergy set, or ``None`` where it does not apply.

    Not applicable: no synergy window (rollouts too short), a degenerate checkpoint (identical rollouts:
    their spatial matrix is one rollout's, repeated; flag rule 5), or a signal without variance.
    """
    analysis = context.analysis
    if analysis.window is None or is_degenerate(analysis.flag_reason):
        return None
    start, length = analysis.window
    signal = context.batch.signal(context.settings.signal)
    window = signal[:, start : start + length, :]
    samples = window.reshape(-1, window.shape[2])
    if not np.any(np.std(samples, axis=0) > 0):
        return None
    threshold = getattr(context.settings, "synergy_vaf", synergies.DEFAULT_VAF)
    strided = window[:, ::NMF_STRIDE, :].reshape(-1, window.shape[2])
    try:
        return decompose(samples, threshold, nmf_samples=strided)
    except ValueError:
        return None


COUNT = SynergyMeasure("count")
"""What the count metrics measure (synbench.analysis.validity checks that they rank k on the controls)."""


@dataclass(frozen=True)
class _SynergyCount:
    """The number of spatial synergies (PCA or NMF) reaching the VAF threshold at one checkpoint."""

    name: str
    direction: Direction
    unit: str
    description: str
    label: str
    run_level: tuple[RunLevel, ...]
    method: str
    check_tolerance: str = "abs:1"
    synergy: SynergyMeasure = COUNT

    def measure(self, context: CheckpointContext) -> float | None:
        """The count, or ``None`` where no synergy set applies or no k reaches the threshold."""
        found = context.shared(SYNERGIES, extract_synergies)
        if found is None:
            return None
        count = found.pca_count if self.method == "pca" else found.nmf_count
        return None if count is None else float(count)


SYNERGY_COUNT = _SynergyCount(
    name="synergy_count",
    direction="neither",
    unit="",
    description="spatial synergies (PCA directions) needed to reconstruct evaluation.synergy_vaf (90 %) of "
    "the windowed signal's variance",
    label="synergies",
    run_level=(
        RunLevel(
            "synergy_count",
            "final",
            label="synergies",
            description="spatial synergies (PCA) at the final checkpoint",
            column="extra",
        ),
    ),
    method="pca",
)

SYNERGY_COUNT_NMF = _SynergyCount(
    name="synergy_count_nmf",
    direction="neither",
    unit="",
    description="NMF synergies of the sign-split signal (2 channels per joint) needed to reconstruct "
    "evaluation.synergy_vaf (90 %) of it (uncentred VAF)",
    label="NMF synergies",
    run_level=(
        RunLevel(
            "synergy_count_nmf",
            "final",
            label="NMF synergies",
            description="NMF synergies at the final checkpoint",
            column="extra",
        ),
    ),
    method="nmf",
)

def parallel_count(context: CheckpointContext) -> int | None:
    """Horn's parallel-analysis count of the checkpoint's spatial samples, or ``None`` where none applies.

    The samples are the synergy set's (the windowed signal, every :data:`NMF_STRIDE`-th step of each
    rollout: neighbouring steps are nearly equal, and the surrogates' eigenvalues would otherwise be
    those of an effective sample size the data do not have); not applicable where the synergy set is
    not (no window, degenerate, no variance). :func:`synbench.metrics.synergies.parallel_analysis_count`.
    """
    analysis = context.analysis
    if analysis.window is None or is_degenerate(analysis.flag_reason):
        return None
    start, length = analysis.window
    signal = context.batch.signal(context.settings.signal)
    strided = signal[:, start : start + length : NMF_STRIDE, :].reshape(-1, signal.shape[2])
    if not np.any(np.std(strided, axis=0) > 0):
        return None
    return synergies.parallel_analysis_count(strided)


PARALLEL_COUNT = "synbench.parallel_count"
"""The :meth:`~synbench.analysis.checkpoint_context.CheckpointContext.shared` key of the parallel-analysis
count."""


@dataclass(frozen=True)
class ParallelAnalysisCount:
    """The number of spatial PCA components above chance (Horn's parallel analysis) at one checkpoint."""

    name: str = "synergy_count_pa"
    direction: Direction = "neither"
    unit: str = ""
    description: str = (
        "spatial PCA components whose variance exceeds the 95th percentile of 100 surrogates with each "
        "joint's samples permuted independently (Horn's parallel analysis: no VAF level to choose)"
    )
    label: str = "synergies (PA)"
    run_level: tuple[RunLevel, ...] = (
        RunLevel(
            "synergy_count_pa",
            "final",
            label="synergies (PA)",
            description="components above chance (parallel analysis) at the final checkpoint",
            column="extra",
        ),
    )
    check_tolerance: str = "abs:1"
    synergy: SynergyMeasure = COUNT

    def measure(self, context: CheckpointContext) -> float | None:
        """The count, or ``None`` where it does not apply."""
        count = context.shared(PARALLEL_COUNT, parallel_count)
        return None if count is None else float(count)


SYNERGY_COUNTS = (SYNERGY_COUNT, SYNERGY_COUNT_NMF, ParallelAnalysisCount())
"""The count metrics (synbench.builtin registers them)."""


def synergy_file_bytes(context: CheckpointContext) -> bytes | None:
    """The checkpoint's synergy set as the bytes of its stored file, or ``None`` where none applies."""
    found = context.shared(SYNERGIES, extract_synergies)
    return None if found is None else found.to_bytes()
