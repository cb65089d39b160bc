# The two commands of the README, plus the pieces they are made of. Every target that builds
# first runs scripts/setup.sh: the system packages the build needs (if missing) and the pinned
# MuJoCo library in target/mujoco/lib (fetched once from PyPI).

CARGO ?= cargo

.PHONY: demo test pytest mujoco bench lint

## Evolve SCOPE and the raw-input baseline on the quick preset (4 runs each, 500 generations,
## all cores) and write runs/quick/report.md. Re-running resumes unfinished runs.
demo: mujoco
	$(CARGO) run --release -p scope -- compare --preset quick --runs 4 --out runs/quick

## The whole test suite (what CI runs): the Rust tests, then the Python package's (the wheel
## built into target/pyvenv by pip, scripts/python-tests.sh).
test: mujoco
	$(CARGO) test --workspace
	scripts/python-tests.sh

## Only the Python package's tests.
pytest: mujoco
	scripts/python-tests.sh

## Criterion benches.
bench: mujoco
	$(CARGO) bench --workspace

## Format and lint checks, as CI runs them.
lint: mujoco
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

## System packages (if missing) and the pinned MuJoCo library.
mujoco:
	@scripts/setup.sh
