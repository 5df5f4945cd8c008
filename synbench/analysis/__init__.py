"""Analysis: what a checkpoint's rollouts say about synergy, and what a store's numbers are worth.

- per checkpoint: :mod:`synbench.analysis.checkpoint_context` (what every metric sees and shares),
  :mod:`synbench.analysis.synergy_analysis` (window, areas, curves) and
  :mod:`synbench.analysis.synergy_extraction` (the synergies themselves, PCA and NMF);
- controls with a known answer: :mod:`synbench.analysis.controls`, :mod:`synbench.analysis.synergy_controls`
  and :mod:`synbench.analysis.area_candidates`; the verdicts they give, :mod:`synbench.analysis.validity`,
  kept per store by :mod:`synbench.analysis.report_validity`;
- across a store: :mod:`synbench.analysis.studies` (the thesis's questions as tables),
  :mod:`synbench.analysis.synergy_report` (synergy sets), :mod:`synbench.analysis.aggregation` (rliable-style
  aggregates) and :mod:`synbench.analysis.robustness` (does a verdict keep its sign across protocols).

The formulas are :mod:`synbench.metrics` (numpy and scipy only); these modules apply them. Nothing here
imports the execution family (an import contract in pyproject.toml), and nothing is imported at package
import.
"""
