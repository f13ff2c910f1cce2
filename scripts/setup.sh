#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (as root) and builds trowel, then runs one job:
#   bash scripts/setup.sh demo   # the main job on a bundled default, output in out/
#   bash scripts/setup.sh test   # the whole test suite through CTest, then again under
#                                 # AddressSanitizer + UndefinedBehaviorSanitizer, then each
#                                 # fuzz target for 60 s
# Installs only the Debian packages that are missing; builds in build/ (Release) and, for the
# test job, build-sanitize/ (clang++, sanitizers, libFuzzer targets).
set -euo pipefail
cd "$(dirname "$0")/.."

job="${1:-demo}"
case "$job" in demo|test) ;; *) echo "usage: bash scripts/setup.sh demo|test" >&2; exit 2 ;; esac

packages=(
  g++ make cmake ccache pkg-config
  libeigen3-dev libcgal-dev libompl-dev libboost-filesystem-dev libceres-dev
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc zlib1g-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev libgdal-dev
  python3 python3-grpcio python3-grpc-tools python3-protobuf
  clang libclang-rt-14-dev clang-format
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "== installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [[ $job == test ]]; then
  echo "== checking that comments and docs cite only files that exist"
  python3 scripts/check_citations.py
fi

jobs=$(nproc)
echo "== building (Release, $jobs jobs)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"

if [[ $job == test ]]; then
  echo "== running the test suite"
  (cd build && ctest --output-on-failure -j"$jobs")

  # The same suite built by clang++ with AddressSanitizer and UndefinedBehaviorSanitizer, any
  # undefined behaviour fatal. -O1 with line tables keeps the build and the run in CI's time and
  # the reports readable; CGAL_NDEBUG drops CGAL's own costly checks while our asserts stay on.
  # fuzzer-no-link instruments the same objects for libFuzzer, so this tree also links the fuzz
  # targets of tests/fuzz.
  echo "== building with sanitizers (clang++, address + undefined, $jobs jobs)"
  san_start=$SECONDS
  cmake -S . -B build-sanitize -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DCGAL_NDEBUG" \
    -DTROWEL_SANITIZE=address,undefined -DTROWEL_FUZZ=ON -DTROWEL_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-sanitize -j"$jobs"
  # Leaks are reported too (no suppressions needed); the one UBSan exemption, for CGAL's headers,
  # is compiled in (tests/sanitizers/ubsan_ignorelist.txt).
  export ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  echo "== running the test suite under the sanitizers"
  # A test labelled `timing` would assert a wall-clock latency that the sanitizers' slowdown, not
  # the code, would break, and run in the normal build above only (none is labelled so now:
  # cancellation is bounded by polls, and latencies are measured in tests/benchmarks). The
  # corpus of sites (tests/data/real, tests/data/random) runs there in full and here only its
  # `corpus_quick` few: the rest, `corpus_full`, is minutes of planning in the normal build and
  # many times that here.
  (cd build-sanitize && ctest --output-on-failure -j"$jobs" -LE 'timing|corpus_full')
  echo "== fuzzing each target for 60 s over its corpus"
  bash tests/fuzz/run.sh build-sanitize 60 "$jobs"
  echo "== sanitizer build, tests and fuzzing took $((SECONDS - san_start)) s"
  exit 0
fi

# The main job: plan the bundled warehouse bay (72 x 48 m, 15 columns), check the plan without
# trusting it, and also play the seed paper's own runs (Zhang et al. 2023, section 4: 10 s at a
# 0.01 s step with discs at +/-pi rad/s, a straight line and an arc).
mkdir -p out
./build/trowel plan maps/warehouse_bay.geojson -o out/warehouse_bay.plan.json \
  --svg out/warehouse_bay.plan.svg --geojson out/warehouse_bay.path.geojson
./build/trowel check maps/warehouse_bay.geojson out/warehouse_bay.plan.json
./build/trowel simulate --theta1-deg 3 --theta2-deg -3 -o out/paper_line.csv --svg out/paper_line.svg
./build/trowel simulate --theta1-deg -1.5 --theta2-deg -3 -o out/paper_arc.csv --svg out/paper_arc.svg
echo "== wrote out/warehouse_bay.plan.{json,svg}, out/warehouse_bay.path.geojson, out/paper_{line,arc}.{csv,svg}"
