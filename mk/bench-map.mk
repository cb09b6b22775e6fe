# `ri map` against laspy + numpy, side by side (bench/map/). Not part of `make test`:
# it takes minutes and ~1 GB of disk for the 20 M-point survey (+5.6 GB with BIG=1).
#
#   make bench-map          20 M points over 1 km2 as LAS and LAZ: ri map and the numpy
#                           reference, wall time and peak RSS (best of 3), and a cell by
#                           cell cross-check that fails the run if the maps differ
#   make bench-map BIG=1    also ri map alone on a 200 M-point LAS
#
# The survey files are made once and kept in target/bench-map/ (delete them to remake).

BENCH_MAP_TARGET := $(or $(CARGO_TARGET_DIR),target)
BENCH_MAP_DATA ?= $(BENCH_MAP_TARGET)/bench-map
BENCH_VENV := $(BENCH_MAP_TARGET)/bench-venv
BENCH_MAP_PY := $(BENCH_VENV)/bin/python
# The versions the published numbers were measured with.
BENCH_MAP_PIP := laspy==2.7.0 lazrs==0.8.2 numpy==2.4.6
BENCH_MAP_POINTS ?= 20000000
BENCH_MAP_BIG_POINTS ?= 200000000

.PHONY: bench-map setup-bench-map

# Idempotent: GNU time (peak RSS), a venv and its packages, each only if missing.
# Debian's python3 needs python3-venv for `python3 -m venv`.
setup-bench-map:
	@missing=""; \
	command -v python3 >/dev/null || missing="$$missing python3"; \
	[ -x /usr/bin/time ] || missing="$$missing time"; \
	if [ -n "$$missing" ]; then \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y $$missing; \
	fi
	@[ -x $(BENCH_MAP_PY) ] || python3 -m venv $(BENCH_VENV) || { rm -rf $(BENCH_VENV); \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y python3-venv && python3 -m venv $(BENCH_VENV); }
	@$(BENCH_MAP_PY) -c 'import laspy, lazrs, numpy' 2>/dev/null || $(BENCH_MAP_PY) -m pip install -q $(BENCH_MAP_PIP)

bench-map: setup-bench-map
	$(CARGO) build --release --locked -p ri-cli
	$(BENCH_MAP_PY) bench/map/run.py --ri $(BENCH_MAP_TARGET)/release/ri --dir $(BENCH_MAP_DATA) \
	  --points $(BENCH_MAP_POINTS) $(if $(BIG),--big $(BENCH_MAP_BIG_POINTS))
