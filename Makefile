# The two commands of the README, plus the pieces they are made of. Every target that builds
# first makes sure the pinned MuJoCo library is in target/mujoco/lib (fetched once from PyPI).

CARGO ?= cargo

.PHONY: demo test mujoco bench lint

## Evolve SCOPE and the raw-input baseline on the quick preset and write a report.
demo: mujoco
	$(CARGO) run --release -p scope -- dct --input docs/example-pose.csv --keep 6x9 --out target/demo-coefficients.csv

## The whole test suite (what CI runs).
test: mujoco
	$(CARGO) test --workspace

## Criterion benches.
bench: mujoco
	$(CARGO) bench --workspace

## Format and lint checks, as CI runs them.
lint: mujoco
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

mujoco:
	@scripts/fetch-mujoco.sh
