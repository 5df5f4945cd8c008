"""The per-checkpoint context of metrics: shared work done once, no module state, the old contract kept."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import synbench.analysis.checkpoint_context as checkpoint_context
from synbench import CheckpointContext, PluginError, hookimpl
from synbench.analysis.checkpoint_context import measure
from synbench.builtin import COLUMN_ORDER, METRIC_ORDER, in_column_order
from synbench.plugins import create_plugin_manager


def test_shared_computes_once_per_key_and_checkpoint():
    context = CheckpointContext(batch=None, agent=None, settings=None, step=5)
    calls = []
    assert context.shared("mine.x", lambda c: calls.append(c.step) or 7) == 7
    assert context.shared("mine.x", lambda c: calls.append(c.step) or 8) == 7
    assert context.shared("mine.y", lambda c: 9) == 9
    assert calls == [5]
    other = CheckpointContext(batch=None, agent=None, settings=None, step=6)
    assert other.shared("mine.x", lambda c: c.step) == 6


def test_a_failed_shared_computation_is_not_stored():
    context = CheckpointContext(None, None, None)
    with pytest.raises(ZeroDivisionError):
        context.shared("mine.bad", lambda c: 1 / 0)
    assert context.shared("mine.bad", lambda c: 3) == 3


def test_the_synergy_analysis_runs_once_per_context_and_is_never_kept_between_them(monkeypatch):
    calls = []
    monkeypatch.setattr(checkpoint_context, "analyse_synergy", lambda b, a, s: calls.append(b) or "analysis")
    batch = object()
    first = CheckpointContext(batch, None, None)
    assert first.analysis == "analysis" and first.analysis == "analysis"
    assert len(calls) == 1
    assert CheckpointContext(batch, None, None).analysis == "analysis"  # the same batch, another context
    assert len(calls) == 2


class _OldJerk:
    name, direction, unit, description = "old_jerk", "lower", "", "the old contract"

    def compute(self, batch, agent, settings):
        return float(np.sum(batch))


class _NewJerk:
    name, direction, unit, description = "new_jerk", "lower", "", "the new contract"

    def measure(self, context):
        return float(np.sum(context.batch)) + (context.step or 0)


def test_measure_calls_either_contract():
    context = CheckpointContext(np.ones(3), None, None, step=10)
    assert measure(_OldJerk(), context) == 3.0
    assert measure(_NewJerk(), context) == 13.0


class _Plugin:
    def __init__(self, metric):
        self.metric = metric

    @hookimpl
    def register_metrics(self, register):
        register(self.metric)


def test_a_metric_of_the_old_contract_registers_with_a_deprecation_warning():
    with pytest.warns(
        DeprecationWarning, match=r"metric 'old_jerk' defines compute.*define measure\(context\)"
    ):
        plugins = create_plugin_manager(load_entrypoints=False, extra=[_Plugin(_OldJerk())])
    assert "old_jerk" in plugins.metrics
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new contract registers silently
        plugins = create_plugin_manager(load_entrypoints=False, extra=[_Plugin(_NewJerk())])
    assert "new_jerk" in plugins.metrics


def test_a_metric_with_neither_method_is_refused_naming_measure():
    class Neither:
        name, direction, unit, description = "neither", "lower", "", "no method"

    with pytest.raises(
        PluginError, match=r"metric 'neither' that does not follow synbench\.api\.Metric: missing measure"
    ):
        create_plugin_manager(load_entrypoints=False, extra=[_Plugin(Neither())])


def test_every_core_metric_follows_the_new_contract_and_the_order_lists_each_once():
    assert [m.name for m in METRIC_ORDER] == list(COLUMN_ORDER)
    assert all(callable(getattr(m, "measure", None)) for m in METRIC_ORDER)
    assert not any(hasattr(m, "compute") for m in METRIC_ORDER)


def test_the_column_order_refuses_a_metric_it_leaves_out_instead_of_dropping_it():
    metrics = [_OldJerk(), _NewJerk()]
    assert in_column_order(metrics, ["new_jerk", "old_jerk"]) == (metrics[1], metrics[0])
    with pytest.raises(PluginError, match="metrics missing from the order: old_jerk"):
        in_column_order(metrics, ["new_jerk"])
    with pytest.raises(PluginError, match="names without a metric: typo"):
        in_column_order(metrics, ["new_jerk", "old_jerk", "typo"])
