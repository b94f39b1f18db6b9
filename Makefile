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

# The package's own Release build folder (one per Python), kept so rebuilds are incremental; cpp-test
# builds its test binary there too, so the core is compiled once for both.
PY_BUILD := build/py-$(shell $(PYTHON) -c 'import sys; print(sys.implementation.cache_tag)')

# The package with its test extras.
install: deps
	$(PIP) install -q --no-build-isolation -C build-dir=$(PY_BUILD) -e ".[test,dask]"

# The C++ tests in the package's Release build (the next install turns SWARMTRACK_TESTS off again there),
# the test files at -O1 (they call the -O3 core; 20% less compile time than at -O3).
cpp-test: install
	cmake -S . -B $(PY_BUILD) -DSWARMTRACK_TESTS=ON -DSWARMTRACK_TEST_COMPILE_OPTIONS=-O1
	cmake --build $(PY_BUILD) -j $(JOBS) --target swarmtrack_tests
	ctest --test-dir $(PY_BUILD) --output-on-failure

# The sanitizer builds: the core and the test binary only, at -O1 with line tables (-g1): about half the
# compile time of -O2 -g, whose full debug information GCC builds twice for the largest kernels. The
# test files themselves at -Og: under ASan/UBSan they compiled in 32.9 s CPU instead of 53.8 s at -O1 and
# ran in 15.9 s instead of 15.3 s (at -O0: 35.4 s, but 25.3 s to run: the tests' own reference loops).
SANITIZER_BUILD := -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DSWARMTRACK_TESTS=ON -DSWARMTRACK_PYTHON=OFF -DSWARMTRACK_BENCH=OFF -DSWARMTRACK_TEST_COMPILE_OPTIONS=-Og

# A gtest binary run as two processes at once, one on each gtest filter (their run times about even: the
# two longest tests apart), each one's output in a log printed after both; fails when either fails.
# $(call two_processes,ENV AND LAUNCHER,BINARY,FILTER A,FILTER B)
two_processes = $(1) $(2) --gtest_filter='$(strip $(3))' > $(2).a.log 2>&1 & a=$$!; \
  $(1) $(2) --gtest_filter='$(strip $(4))' > $(2).b.log 2>&1 & b=$$!; \
  status=0; wait $$a || status=1; wait $$b || status=1; cat $(2).a.log $(2).b.log; exit $$status

# Every C++ test under AddressSanitizer and UndefinedBehaviorSanitizer (all of them touch buffers or
# integer arithmetic; their inputs are small).
test-sanitize: deps
	cmake -S . -B build-asan $(SANITIZER_BUILD) -DSWARMTRACK_SANITIZE=ON
	cmake --build build-asan -j $(JOBS) --target swarmtrack_tests
	@$(call two_processes,ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1,build-asan/swarmtrack_tests,\
	  FusedSearch*:BodyModel*,-FusedSearch*:BodyModel*)

# The C++ tests that run threads (the pool, its shares and teams, the parallel searches and batches, the
# extractor's pool) under ThreadSanitizer; without address-space randomisation, which TSan's memory
# layout may not accept. Its binary (swarmtrack_thread_tests) holds only the test files these are in,
# and the kernels once (portable): these tests compare thread counts, not kernel levels.
TSAN_TESTS := ThreadPool*:ThreadPoolChunks*:Shares*:Trackers.SameSeed*:BodyModel.BatchResults*:FeaturesExact.Extract*:FrameReader*
test-tsan: deps
	cmake -S . -B build-tsan $(SANITIZER_BUILD) -DCMAKE_CXX_FLAGS=-fsanitize=thread \
	  -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread -DSWARMTRACK_KERNEL_LEVELS=OFF
	cmake --build build-tsan -j $(JOBS) --target swarmtrack_thread_tests
	@$(call two_processes,TSAN_OPTIONS=halt_on_error=1 setarch $$(uname -m) -R,build-tsan/swarmtrack_thread_tests,\
	  FusedSearch*,$(TSAN_TESTS))

# One worker per core (pytest-xdist, in the test extra); a file's tests stay on one worker, so its
# module fixtures (a compared report, a tracked sequence) are built once.
pytest: install
	$(PYTHON) -m pytest -q -n $(JOBS) --dist loadfile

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
	rm -rf build build-asan build-tsan demo-out
