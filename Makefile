# depthnav: the two commands of the README.
#   make demo   install missing Debian packages, build, run the built-in scene end to end
#   make test   install missing Debian packages, build (release + ASan/UBSan), run every test
#   make install   build, then install into $(PREFIX) (default /usr/local): CLI, library,
#                  headers, CMake package, pkg-config file, Python module
# Other targets: deps, build, build-asan, bench, fuzz, format, clean.

PACKAGES := cmake g++ clang libclang-rt-14-dev make pkg-config libeigen3-dev libpng-dev nlohmann-json3-dev libcli11-dev \
            libgtest-dev libbenchmark-dev librecast-dev liblzf-dev libfreenect-dev \
            libfreenect-bin libassimp-dev libcairo2-dev libpolyclipping-dev \
            pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib \
            libopen3d-dev libcpp-httplib-dev libjs-three chromium python3-venv godot3-server
# depthnav view's browser tests drive chromium with puppeteer-core (npm): Debian's nodejs and npm
# unless node and npm are already there (e.g. NodeSource's node, which bundles npm).
NODE_PACKAGES := $(if $(and $(shell command -v node 2>/dev/null),$(shell command -v npm 2>/dev/null)),,nodejs npm)
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
BUILD    ?= build
ASAN     ?= build-asan
DEMO_OUT ?= demo-out
PREFIX   ?= /usr/local

FUZZ       ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := png_depth pcd obj_mesh ply_mesh tum_lists fakenect_dump navmesh_json \
                pgm_depth pose_text intrinsics_txt threedmatch_folder

.PHONY: demo test install deps build build-asan bench fuzz format clean

deps:
	@missing=""; for p in $(PACKAGES) $(NODE_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "depthnav: installing$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	  else \
	    echo "depthnav: missing packages; run: sudo apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(if $(wildcard /usr/bin/python3),-DPython3_EXECUTABLE=/usr/bin/python3)
	cmake --build $(BUILD) -j $(JOBS)

# The sanitizer build with clang (ASan + UBSan, -Werror like every build) at -O1 with line tables
# only: half the compile time of -O2 -g, and stack traces still give file and line. It also links
# the libFuzzer targets and ctest runs each for a few seconds on its corpus (tests fuzz_*).
build-asan: deps
	cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
	  -DCMAKE_CXX_COMPILER=clang++ -DDEPTHNAV_SANITIZE=ON -DDEPTHNAV_BUILD_BENCH=OFF -DDEPTHNAV_BUILD_PYTHON=OFF
	cmake --build $(ASAN) -j $(JOBS)

# libFuzzer (clang): each parser for FUZZ_SECONDS, starting from tests/fuzz/corpus/<target>;
# new inputs go to $(FUZZ)/corpus/<target>, crashes to $(FUZZ)/crashes/<target>-*.
fuzz: deps
	cmake -S . -B $(FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
	  -DDEPTHNAV_FUZZ=ON -DDEPTHNAV_BUILD_TESTS=OFF -DDEPTHNAV_BUILD_BENCH=OFF -DDEPTHNAV_BUILD_PYTHON=OFF
	cmake --build $(FUZZ) -j $(JOBS)
	@mkdir -p $(FUZZ)/crashes; for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ)/corpus/$$t; echo "== fuzz_$$t ($(FUZZ_SECONDS) s)"; \
	  ./$(FUZZ)/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -max_len=65536 -rss_limit_mb=4096 \
	    -artifact_prefix=$(FUZZ)/crashes/$$t- $(FUZZ)/corpus/$$t tests/fuzz/corpus/$$t \
	    2>&1 | grep -E "^#[0-9]+.*DONE|ERROR|SUMMARY|Test unit written" || true; \
	done; ls $(FUZZ)/crashes

demo: build
	./$(BUILD)/depthnav demo -o $(DEMO_OUT)

test: build build-asan
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(ASAN) --output-on-failure -j $(JOBS)

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

bench: build
	./$(BUILD)/bench/bench_pipeline --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
	./$(BUILD)/bench/bench_path
	./$(BUILD)/depthnav bench --runs 10 --scaling --live --thesis -o $(BUILD)/bench.json
	OMP_NUM_THREADS=1 ./$(BUILD)/depthnav bench --fusion -o $(BUILD)/bench-fusion.json
	@if [ -d $(BUILD)/python/module ]; then \
	  PYTHONPATH=$(BUILD)/python/module /usr/bin/python3 bench/bench_python.py --runs 100 --cli $(BUILD)/depthnav; \
	fi

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(ASAN) $(DEMO_OUT)
