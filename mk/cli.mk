# ri-cli (cli/) and ri-io (drivers/io/).
#
#   make test-cli   ri-io builds for wasm32 (the wasm page reuses its readers and
#                   writers) and the release binary answers --help on every command.
#                   The readers', writers' and CLI's tests run in `cargo test --workspace`.

TEST_TARGETS += test-cli

.PHONY: test-cli

test-cli:
	$(CARGO) build -p ri-io --target $(WASM_TARGET) --locked
	$(CARGO) build -p ri-cli --locked
	@for c in "" demo map cellsize paper; do \
	  $(or $(CARGO_TARGET_DIR),target)/debug/ri $$c --help >/dev/null || { echo "ri $$c --help failed"; exit 1; }; \
	done
	@echo "test-cli: ok"
