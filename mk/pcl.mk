# examples/pcl: a CMake project using PCL and find_package(ri), built and checked.
#
#   make test-pcl   installs Debian's libpcl-dev if it is missing (large: ~1 GB with its
#                   dependencies, once), installs ri into a temporary prefix, builds
#                   examples/pcl against it, runs it on a generated PCD file and checks
#                   the printed roughest cells against an f64 Python reference.
#
# Not part of `make test` (PCL is too big a dependency for every run); run it when
# touching include/, ffi/, the install layout or examples/pcl.

.PHONY: test-pcl setup-pcl

setup-pcl: setup-ffi
	@dpkg -s libpcl-dev >/dev/null 2>&1 || { apt-get update && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libpcl-dev; }

test-pcl: setup-pcl
	bash tests/pcl/run.sh
