# The smoke workflow on every push and pull request: the locked install, `make test` (unit tests and
# the whole workflow on config/smoke.yaml), and the SLURM test on a one-node cluster of the runner.
name: ci

on:
  push:
  pull_request:

jobs:
  test:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: SLURM and munge for the cluster test
        run: |
          sudo apt-get update
          sudo apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge
      - name: "make test (as root, as the test cluster's slurmd must be)"
        run: sudo -E env "PATH=$PATH" make test PYTHON="$(which python3.11)"
