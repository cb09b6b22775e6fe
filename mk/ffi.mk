# ri-ffi: the C ABI (ffi/), include/ri.h + include/ri.hpp, and their C/C++ tests.
#
#   make ffi-lib        build target/release/libri.a and libri.so (hosted)
#   make ffi-header     regenerate include/ri.h with the pinned cbindgen
#   make install-ffi PREFIX=/usr/local
#                       install headers, libri.a, libri.so.X.Y.Z (SONAME libri.so.0, with
#                       the libri.so.0 and libri.so links), lib/cmake/ri/riConfig.cmake,
#                       lib/pkgconfig/ri.pc (shared) and ri-static.pc (static)
#   make bench-ffi      ingest throughput from C vs a plain C loop
#   make test-ffi       header drift, Rust unit tests, C99 + C++17 under ASan/UBSan,
#                       valgrind, install layout (SONAME, links, only ri_* exported),
#                       CMake + pkg-config consumers (static ones checked by ldd),
#                       bare-metal no_std build

CBINDGEN_VERSION := 0.29.4
FFI_CARGO_TARGET_DIR ?= $(or $(CARGO_TARGET_DIR),target)
PREFIX ?= /usr/local

SETUP_TARGETS += setup-ffi
TEST_TARGETS += test-ffi

.PHONY: setup-ffi ffi-lib ffi-header install-ffi test-ffi

# Idempotent: installs only what is missing (or a cbindgen of another version).
setup-ffi:
	@if [ "$$(cbindgen --version 2>/dev/null)" != "cbindgen $(CBINDGEN_VERSION)" ]; then \
	  $(CARGO) install --locked cbindgen --version $(CBINDGEN_VERSION); \
	fi
	@missing=""; \
	command -v cmake >/dev/null || missing="$$missing cmake"; \
	command -v pkg-config >/dev/null || missing="$$missing pkg-config"; \
	command -v valgrind >/dev/null || missing="$$missing valgrind"; \
	command -v gcc >/dev/null || missing="$$missing gcc"; \
	command -v g++ >/dev/null || missing="$$missing g++"; \
	command -v python3 >/dev/null || missing="$$missing python3"; \
	test -f /usr/include/eigen3/Eigen/Core || missing="$$missing libeigen3-dev"; \
	if [ -n "$$missing" ]; then \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y $$missing; \
	fi
	@rustup target list --installed | grep -qx $(BAREMETAL_TARGET) || rustup target add $(BAREMETAL_TARGET)

ffi-lib:
	$(CARGO) build -p ri-ffi --release --locked

ffi-header:
	cbindgen --quiet --config ffi/cbindgen.toml --crate ri-ffi --output include/ri.h ffi

install-ffi: ffi-lib
	bash ffi/install.sh "$(PREFIX)" "$(FFI_CARGO_TARGET_DIR)/release"

test-ffi: setup-ffi
	bash tests/c/run.sh

.PHONY: bench-ffi
# ri_grid_ingest from C on SR4000-sized frames, three layouts, against a plain C loop.
bench-ffi: ffi-lib
	@mkdir -p $(FFI_CARGO_TARGET_DIR)/ffi-bench
	gcc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iinclude tests/c/bench_ri.c \
	  $(FFI_CARGO_TARGET_DIR)/release/libri.a -lpthread -ldl -lm -o $(FFI_CARGO_TARGET_DIR)/ffi-bench/bench_ri
	$(FFI_CARGO_TARGET_DIR)/ffi-bench/bench_ri 1000
