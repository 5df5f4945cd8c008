"""Candidate spatiotemporal synergy areas, each tried on the controls: none passes every protocol.

The thesis's spatiotemporal area (``sa``, in each R² variant) reads the protocol under trial noise
(docs/controls.md). These are the chance-corrected designs tried in its place, each a metric object
(``measure(context)``, a :class:`~synbench.SynergyMeasure` across trials) so that
:func:`synbench.analysis.validity.assess` judges it exactly as it judges a registered metric. None is
registered: on the controls none passes every protocol of the robustness grid, so none is a leaderboard
column; docs/make_controls.py prints their table.

The surrogate keeps each joint's own trials (and their noise) and breaks the coordination between joints:
joint j of surrogate trial r is joint j of trial π_j(r), π_j a random permutation per joint (the pattern
of the UCM's ``ucm_excess``), drawn before the alignment so that a peak alignment is applied to the
surrogates as to the data.

- :class:`SurrogateExcess`: SA − mean SA of :data:`SURROGATES` surrogates (0 for identical copies);
- :class:`ChanceCorrected`: (SA − SA_s) / (K − 1 − SA_s), the excess as a share of what perfect
  coordination would add over chance (1 for rank-one trials, 0 at chance);
- :class:`FloorCorrected`: the centred R² curve of the eigenvalues above the noise floor (each minus the
  smallest of the R − 1 non-zero ones: isotropic trial noise adds about the same to each in a window of
  L·J ≫ R dimensions), ``None`` unless the first component exceeds the surrogates' 95th percentile
  (no coordination beyond chance: copies of one rollout under noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.metric_table import SynergyMeasure
from synbench.metrics import synergy

SURROGATES = 30
"""Surrogates per checkpoint (each one SVD of the R × L·J matrix)."""

SEED = 4242
"""Seed of the surrogates' permutations (the same for every batch)."""

ACROSS_TRIALS = SynergyMeasure("area", across_trials=True)


def _window(context: CheckpointContext) -> tuple[np.ndarray, int, int] | None:
    analysis = context.analysis
    if analysis.window is None or analysis.metrics.get("sa") is None:
        return None
    start, length = analysis.window
    return context.batch.signal(context.settings.signal), start, length


def _eigenvalues(X: np.ndarray, centred: bool) -> np.ndarray:
    if centred:
        X = X - X.mean(axis=0, keepdims=True)
    return np.linalg.svd(X, compute_uv=False) ** 2


def _area(eigenvalues: np.ndarray, components: int, variant: str, rule: str) -> float:
    vaf = np.clip(np.cumsum(eigenvalues)[:components] / eigenvalues.sum(), 0.0, 1.0)
    r2 = vaf if variant == "vaf" else 1.0 - np.sqrt(1.0 - vaf)
    return synergy.surface_area(r2, rule)  # type: ignore[arg-type]


def surrogates(signal: np.ndarray, count: int = SURROGATES, seed: int = SEED) -> np.ndarray:
    """``count`` surrogates of ``signal`` (R, T, J), each joint's trials permuted on its own: (S, R, T, J)."""
    rollouts, _, joints = signal.shape
    rng = np.random.default_rng(seed)
    order = rng.permuted(np.broadcast_to(np.arange(rollouts), (count, joints, rollouts)), axis=2)  # (S, J, R)
    return np.stack([signal[order[s].T, :, np.arange(joints)].transpose(0, 2, 1) for s in range(count)])


def _surrogate_spectra(context: CheckpointContext, centred: bool) -> tuple[np.ndarray, np.ndarray] | None:
    found = _window(context)
    if found is None:
        return None
    signal, start, length = found
    align = context.settings.align
    observed = _eigenvalues(synergy.spatiotemporal_matrix(signal, start, length, align), centred)
    spectra = np.stack(
        [
            _eigenvalues(synergy.spatiotemporal_matrix(s, start, length, align), centred)
            for s in surrogates(signal)
        ]
    )
    return observed, spectra


@dataclass(frozen=True)
class SurrogateExcess:
    """SA − the mean SA of the shuffled-trials surrogates, in the run's R² variant."""

    name: str = "sa_excess"
    direction: str = "higher"
    unit: str = ""
    description: str = "spatiotemporal SA minus the mean SA of shuffled-trials surrogates"
    synergy: SynergyMeasure = ACROSS_TRIALS

    def measure(self, context: CheckpointContext) -> float | None:
        """The excess, or ``None`` where SA is undefined."""
        spectra = _surrogate_spectra(context, context.settings.variant != "reference")
        if spectra is None:
            return None
        observed, surrogate = spectra
        k, variant, rule = _components(context), context.settings.variant, context.settings.rule
        chance = float(np.mean([_area(s, k, variant, rule) for s in surrogate]))
        return _area(observed, k, variant, rule) - chance


def _components(context: CheckpointContext) -> int:
    return min(context.settings.components, context.batch.n_rollouts)


@dataclass(frozen=True)
class ChanceCorrected:
    """(SA − SA_s) / (K − 1 − SA_s): the share of the way from chance to rank-one trials."""

    name: str = "sa_kappa"
    direction: str = "higher"
    unit: str = ""
    description: str = "spatiotemporal SA corrected for chance: (SA − SA_shuffled) / (K − 1 − SA_shuffled)"
    synergy: SynergyMeasure = ACROSS_TRIALS

    def measure(self, context: CheckpointContext) -> float | None:
        """The corrected area, or ``None`` where SA is undefined or chance is already perfect."""
        spectra = _surrogate_spectra(context, context.settings.variant != "reference")
        if spectra is None:
            return None
        observed, surrogate = spectra
        k, variant, rule = _components(context), context.settings.variant, context.settings.rule
        chance = float(np.mean([_area(s, k, variant, rule) for s in surrogate]))
        top = k - 1.0
        return None if top - chance <= 1e-9 else (_area(observed, k, variant, rule) - chance) / (top - chance)


@dataclass(frozen=True)
class FloorCorrected:
    """The centred R² area of the eigenvalues above the noise floor, where the trials covary beyond chance."""

    name: str = "sa_floor"
    direction: str = "higher"
    unit: str = ""
    description: str = "centred spatiotemporal area of the eigenvalues above the smallest, chance-gated"
    synergy: SynergyMeasure = ACROSS_TRIALS

    def measure(self, context: CheckpointContext) -> float | None:
        """The area, or ``None`` where SA is undefined or the first component is within chance."""
        spectra = _surrogate_spectra(context, True)
        if spectra is None:
            return None
        observed, surrogate = spectra
        rank = context.batch.n_rollouts - 1
        share = observed[0] / observed.sum()
        if share <= np.percentile(surrogate[:, 0] / surrogate.sum(axis=1), 95):
            return None
        above = observed[:rank] - observed[rank - 1]
        if not above.sum() > 0:
            return None
        return _area(above, min(_components(context), rank), "vaf", context.settings.rule)


CANDIDATES = (SurrogateExcess(), ChanceCorrected(), FloorCorrected())
"""The designs docs/controls.md shows, in its order."""
