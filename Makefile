# One command runs every test: `make test`. It installs what it needs (idempotently),
# so a fresh clone on a fresh machine passes it. `.ci/run` calls exactly this.
#
# Each front end adds its own checks in mk/<part>.mk by appending a target to
# TEST_TARGETS (and, if it needs tools, to SETUP_TARGETS).

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
CARGO ?= cargo
BAREMETAL_TARGET := thumbv7em-none-eabihf
WASM_TARGET := wasm32-unknown-unknown
export CARGO_TERM_COLOR ?= never

SETUP_TARGETS := setup-rust
TEST_TARGETS :=

-include mk/*.mk

.PHONY: test setup setup-rust fmt-check clippy rust-test baremetal bench demo $(SETUP_TARGETS) $(TEST_TARGETS)

test: setup fmt-check clippy rust-test baremetal $(TEST_TARGETS)
	@echo "make test: all checks passed"

setup: $(SETUP_TARGETS)

setup-rust:
	@installed=$$(rustup target list --installed); \
	for t in $(BAREMETAL_TARGET) $(WASM_TARGET); do \
	  grep -qx "$$t" <<<"$$installed" || rustup target add "$$t"; \
	done
	@rustup component list --installed | grep -q '^rustfmt' || rustup component add rustfmt
	@rustup component list --installed | grep -q '^clippy' || rustup component add clippy

fmt-check:
	$(CARGO) fmt --all -- --check

clippy:
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings

rust-test:
	$(CARGO) test --workspace --locked

# The proof that ri-core is `no_std` without `alloc`: a bare-metal target has neither.
baremetal:
	$(CARGO) build -p ri-core --target $(BAREMETAL_TARGET) --release --locked

bench:
	$(CARGO) bench -p ri-core --bench ingest

# The README's main command: a simulated SR4000 drive over four terrains.
demo:
	$(CARGO) run --release --locked -p ri-cli -- demo
