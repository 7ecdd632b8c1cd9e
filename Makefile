# depthnav: the two commands of the README.
#   make demo   install missing Debian packages, build, run the built-in scene end to end
#   make test   install missing Debian packages, build (release + ASan/UBSan), run every test
# Other targets: deps, build, build-asan, bench, format, clean.

PACKAGES := cmake g++ make libeigen3-dev libpng-dev nlohmann-json3-dev libcli11-dev \
            libgtest-dev libbenchmark-dev librecast-dev liblzf-dev libfreenect-dev libfreenect-bin pkg-config libassimp-dev libcairo2-dev
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
BUILD    ?= build
ASAN     ?= build-asan
DEMO_OUT ?= demo-out

.PHONY: demo test deps build build-asan bench format clean

deps:
	@missing=""; for p in $(PACKAGES); do \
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
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

build-asan: deps
	cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEPTHNAV_SANITIZE=ON -DDEPTHNAV_BUILD_BENCH=OFF
	cmake --build $(ASAN) -j $(JOBS)

demo: build
	./$(BUILD)/depthnav demo -o $(DEMO_OUT)

test: build build-asan
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(ASAN) --output-on-failure -j $(JOBS)

bench: build
	./$(BUILD)/bench/bench_pipeline --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
	./$(BUILD)/bench/bench_path
	./$(BUILD)/depthnav bench --runs 10 --scaling --thesis -o $(BUILD)/bench.json

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(ASAN) $(DEMO_OUT)
