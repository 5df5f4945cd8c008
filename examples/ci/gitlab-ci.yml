# A synbench regression gate for GitLab CI: add this job to .gitlab-ci.yml (docs/ci.md).
#
# The check's JUnit XML shows each group × metric as a test in the merge request; the HTML report is
# kept as an artifact whether the check passed or not.
synbench-gate:
  stage: test
  image: python:3.11-slim
  timeout: 30 minutes
  variables:
    SUITE: suites/arm_pd.toml
    RESULTS: results/arm-pd
    BASELINE: reports/baselines/arm-pd-smoke.json
    PIP_CACHE_DIR: "$CI_PROJECT_DIR/.cache/pip"
  cache:
    # pip downloads: keyed on the dependencies
    - key:
        files: [pyproject.toml]
      paths: [.cache/pip]
    # the results store: only a retry of the same commit reuses it (a cell id hashes the configuration,
    # not the code, so a store made by other code would hide a regression)
    - key: synbench-results-$CI_COMMIT_SHA
      paths: [results/arm-pd]
  script:
    - python -m venv .venv
    - .venv/bin/pip install "torch>=2.8,<2.14" --index-url https://download.pytorch.org/whl/cpu
    - .venv/bin/pip install -e .
    - .venv/bin/synbench run "$SUITE" --profile smoke --workers 2 --out "$RESULTS" --quiet
    - .venv/bin/synbench check "$RESULTS" --baseline "$BASELINE" --junit check-junit.xml
  after_script:
    - .venv/bin/synbench report "$RESULTS" --format html --output report.html || true
  artifacts:
    when: always
    paths: [report.html, check-junit.xml]
    reports:
      junit: check-junit.xml
