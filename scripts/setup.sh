#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (as root) and builds trowel, then runs one job:
#   bash scripts/setup.sh demo   # the main job on a bundled default, output in out/
#   bash scripts/setup.sh test   # the whole test suite through CTest
# Installs only the Debian packages that are missing; builds in build/ (Release).
set -euo pipefail
cd "$(dirname "$0")/.."

job="${1:-demo}"
case "$job" in demo|test) ;; *) echo "usage: bash scripts/setup.sh demo|test" >&2; exit 2 ;; esac

packages=(
  g++ make cmake ccache pkg-config
  libeigen3-dev libcgal-dev libompl-dev libboost-filesystem-dev libceres-dev
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-grpcio python3-grpc-tools python3-protobuf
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

jobs=$(nproc)
echo "== building (Release, $jobs jobs)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"

if [[ $job == test ]]; then
  echo "== running the test suite"
  cd build
  ctest --output-on-failure -j"$jobs"
  exit $?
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
