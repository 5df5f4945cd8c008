# A synbench regression gate for GitHub Actions: copy to .github/workflows/synbench.yml (docs/ci.md).
#
# It installs synbench, runs the smoke profile of a suite, checks the run against the baseline committed
# in the repository (exit 1 = a metric regressed, 2 = unusable input), and uploads the HTML report and
# the JUnit XML of the check as artifacts, whether the check passed or not.
name: synbench regression gate

on:
  push:
    branches: [main]
  pull_request:

jobs:
  gate:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    env:
      SUITE: suites/arm_pd.toml
      RESULTS: results/arm-pd
      BASELINE: reports/baselines/arm-pd-smoke.json
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip
          cache-dependency-path: pyproject.toml

      - name: Install synbench (CPU-only torch, no CUDA wheels)
        run: |
          python -m venv .venv
          .venv/bin/pip install "torch>=2.8,<2.14" --index-url https://download.pytorch.org/whl/cpu
          .venv/bin/pip install -e .

      # A cached store is reused only for exactly the same suite and code: `synbench run` skips finished
      # cells by their id, which hashes the configuration but not the code, so the key hashes the code
      # too and there are no restore-keys (a store of other code would hide a regression).
      - name: Cache the results directory
        uses: actions/cache@v4
        with:
          path: ${{ env.RESULTS }}
          key: synbench-${{ runner.os }}-${{ hashFiles('suites/**', 'pyproject.toml', 'synbench/**', 'plugins/**') }}

      - name: Run the smoke suite
        run: .venv/bin/synbench run "$SUITE" --profile smoke --workers 2 --out "$RESULTS" --quiet

      - name: Check against the committed baseline
        run: .venv/bin/synbench check "$RESULTS" --baseline "$BASELINE" --junit check-junit.xml

      - name: Render the HTML report
        if: always()
        run: .venv/bin/synbench report "$RESULTS" --format html --output report.html

      - name: Upload the report and the check
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: synbench-report
          path: |
            report.html
            check-junit.xml
          if-no-files-found: warn
