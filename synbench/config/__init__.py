"""The suite file, from TOML text to a validated :class:`~synbench.config.suite.Suite`: the first stage.

- :mod:`synbench.config.toml_depth` and :mod:`synbench.config.toml_values`: the TOML text's nesting and
  values, checked before and after parsing;
- :mod:`synbench.config.suite_model` (the pydantic model of every key), :mod:`synbench.config.suite_errors`
  (its errors as one line at a key path), :mod:`synbench.config.suite_profiles` and
  :mod:`synbench.config.overlay` (profiles and layered settings, one merge rule);
- :mod:`synbench.config.agent_configurations` and :mod:`synbench.config.algorithm_sweeps`: agent entries and
  hyperparameter sweeps resolved into configurations;
- :mod:`synbench.config.suite`: :func:`~synbench.config.suite.load_suite`, the one entry point.

docs/suites.md is the file format.
"""
