# The two README commands: `make demo` and `make test`. Each installs what is missing first.
PYTHON ?= python3
PIP ?= $(PYTHON) -m pip
DEBIAN_PACKAGES := libeigen3-dev libopencv-dev libgtest-dev
BUILD_TOOLS := 'scikit-build-core>=0.10' 'pybind11>=2.12' 'cmake>=3.18' ninja
JOBS ?= $(shell nproc)

.PHONY: all demo test deps install cpp-test test-sanitize test-tsan pytest lint stubs bench clean

all: install

# Debian packages, only when some are missing (apt-get needs root, as on CI and the dev machines).
deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
	$(PIP) install -q $(BUILD_TOOLS)

# The package with its test extras; the build folder is kept so rebuilds are incremental.
install: deps
	$(PIP) install -q --no-build-isolation -e ".[test,dask]"

cpp-test: deps
	cmake -S . -B build-cpp -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARMTRACK_TESTS=ON -DSWARMTRACK_PYTHON=OFF
	cmake --build build-cpp -j $(JOBS)
	ctest --test-dir build-cpp --output-on-failure

# The C++ tests under AddressSanitizer and UndefinedBehaviorSanitizer.
test-sanitize: deps
	cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWARMTRACK_TESTS=ON -DSWARMTRACK_PYTHON=OFF \
	  -DSWARMTRACK_BENCH=OFF -DSWARMTRACK_SANITIZE=ON
	cmake --build build-asan -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --test-dir build-asan --output-on-failure

# The C++ tests under ThreadSanitizer (the pool and the parallel searches); without address-space
# randomisation, which TSan's memory layout may not accept.
test-tsan: deps
	cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWARMTRACK_TESTS=ON -DSWARMTRACK_PYTHON=OFF \
	  -DSWARMTRACK_BENCH=OFF -DCMAKE_CXX_FLAGS=-fsanitize=thread -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread
	cmake --build build-tsan -j $(JOBS)
	TSAN_OPTIONS=halt_on_error=1 setarch $$(uname -m) -R build-tsan/swarmtrack_tests

pytest: install
	$(PYTHON) -m pytest -q

# ruff with the settings of pyproject.toml (the pre-commit hook runs the same).
lint: install
	$(PYTHON) -m ruff check python tests bench

# The type stubs of swarmtrack._core shipped in the wheel, generated from the built module.
stubs: install
	$(PYTHON) -m pybind11_stubgen swarmtrack._core -o build/stubs
	cp build/stubs/swarmtrack/_core.pyi python/swarmtrack/_core.pyi

test: install lint cpp-test test-sanitize test-tsan pytest

demo: install
	$(PYTHON) -m swarmtrack.cli demo --out demo-out

bench: install
	$(PYTHON) -m swarmtrack.cli bench --json bench.json

clean:
	rm -rf build build-cpp build-asan build-tsan demo-out
