#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for a while over a copy of its committed corpus:
#   bash tests/fuzz/run.sh BUILD_DIR SECONDS [AT_ONCE]
# BUILD_DIR is a tree configured with -DTROWEL_FUZZ=ON (scripts/setup.sh test makes
# build-sanitize); AT_ONCE targets run side by side (default 2). The corpus is copied to a
# temporary directory so the checkout is never modified. Exits non-zero if any target found a
# crash, a leak or a timeout; then its log and reproducer stay in the temporary directory, whose
# path is printed, to be turned into a regression test.
set -euo pipefail
cd "$(dirname "$0")/../.."

build=${1:?usage: bash tests/fuzz/run.sh BUILD_DIR SECONDS [AT_ONCE]}
seconds=${2:?usage: bash tests/fuzz/run.sh BUILD_DIR SECONDS [AT_ONCE]}
at_once=${3:-2}
targets=(site_reader machine_reader calibration_log_reader pipeline)
declare -A dict=([site_reader]=json.dict [machine_reader]=json.dict
                 [calibration_log_reader]=csv.dict [pipeline]=json.dict)
# The pipeline plans every small site it reads: short inputs keep each run cheap.
declare -A max_len=([pipeline]=2048)

work=$(mktemp -d /tmp/trowel-fuzz.XXXXXX)
run_one() {
  local t=$1 dir=$work/$1
  mkdir -p "$dir/corpus" "$dir/artifacts"
  cp tests/fuzz/corpus/"$t"/* "$dir/corpus/"
  "$build/tests/fuzz/${t}_fuzz" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 \
    -dict="tests/fuzz/${dict[$t]}" ${max_len[$t]:+-max_len=${max_len[$t]}} \
    -artifact_prefix="$dir/artifacts/" -print_final_stats=1 "$dir/corpus" >"$dir/log" 2>&1
}

failed=()
for ((i = 0; i < ${#targets[@]}; i += at_once)); do
  pids=()
  for t in "${targets[@]:i:at_once}"; do
    run_one "$t" &
    pids+=("$!:$t")
  done
  for entry in "${pids[@]}"; do
    t=${entry#*:}
    if wait "${entry%%:*}"; then
      echo "fuzz $t: $(grep -E '^#[0-9]+[[:space:]]+DONE' "$work/$t/log" | tail -1)"
    else
      failed+=("$t")
      echo "fuzz $t: FAILED; last lines of $work/$t/log:"
      tail -n 40 "$work/$t/log"
    fi
  done
done

if ((${#failed[@]})); then
  echo "fuzz: ${failed[*]} failed; logs and reproducers are in $work" >&2
  exit 1
fi
rm -rf "$work"
