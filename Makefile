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

.PHONY: test setup setup-rust fmt-check clippy rust-test doc-check baremetal no-panic bench demo $(SETUP_TARGETS) $(TEST_TARGETS)

test: setup fmt-check clippy rust-test doc-check baremetal no-panic $(TEST_TARGETS)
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

# The API docs build without broken links or missing docs (libraries only: the CLI's
# binary is also called `ri`, like the C library, and their doc folders would clash).
doc-check:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --lib --locked

# The proof that ri-core is `no_std` without `alloc`: a bare-metal target has neither.
baremetal:
	$(CARGO) build -p ri-core --target $(BAREMETAL_TARGET) --release --locked

# The proof that ri-core cannot panic: tests/no-panic calls every entry point on
# opaque inputs with a panic handler that references an undefined symbol, so any
# surviving panic path fails the link. The canary build adds one panic path and must
# fail, showing the check can fail.
NO_PANIC := cd tests/no-panic && CARGO_TARGET_DIR=../../target/no-panic $(CARGO) build --release --locked --target $(BAREMETAL_TARGET)
no-panic:
	$(NO_PANIC)
	@if $(NO_PANIC) --features canary 2>$(CURDIR)/target/no-panic-canary.log; then \
	  echo "no-panic: the canary linked, so the check cannot detect panics"; exit 1; \
	elif grep -q "undefined symbol: ri_core_panic_path_reached" $(CURDIR)/target/no-panic-canary.log; then \
	  echo "no-panic: ri-core has no reachable panic path (canary correctly refused)"; \
	else cat $(CURDIR)/target/no-panic-canary.log; exit 1; fi

# ri-core beside numpy, scipy, DuckDB, Polars and wasm, in one run: mk/bench.mk.
bench: bench-core

# The README's main command: a simulated SR4000 drive over four terrains.
demo:
	$(CARGO) run --release --locked -p ri-cli -- demo
