#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer) into
# build-fuzz and runs each for SECONDS (default 300) on a copy of its seed corpus
# (tests/fuzz/corpus/<target>/, left untouched). Prints libFuzzer's final statistics per target
# (executions, coverage) and fails on any crash, leak, timeout, sanitizer report or broken
# invariant; the input that did it is kept in build-fuzz/fuzz-runs/<target>/.
# Usage: tools/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-300}
root=$PWD

# clang and its sanitizer/libFuzzer runtimes, only when missing.
missing=()
for p in clang libclang-rt-14-dev; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $status == "install ok installed" ]] || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
  echo "fuzz: installing ${missing[*]}"
  sudo=""
  [[ $(id -u) -ne 0 ]] && sudo=sudo
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

launcher=()
if command -v ccache >/dev/null; then
  export CCACHE_BASEDIR=$PWD
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRAPDOWN_FUZZ=ON "${launcher[@]}" >/dev/null
cmake --build build-fuzz -j"$(nproc)"

export ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1
export UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1:print_stacktrace=1
targets=(sensors_csv node_config calibration_store candump_log can_receive)
failed=()
printf '%-18s %6s %12s %8s %8s %8s %s\n' target seeds executions cov ft exec/s result
for t in "${targets[@]}"; do
  work=$root/build-fuzz/fuzz-runs/$t
  rm -rf "$work"
  mkdir -p "$work/corpus"
  cp "tests/fuzz/corpus/$t/"* "$work/corpus/"
  seeds=$(ls "$work/corpus" | wc -l)
  rc=0
  (cd "$work" && "$root/build-fuzz/bin/${t}_fuzz" -max_total_time="$seconds" -timeout=5 -print_final_stats=1 \
      -artifact_prefix="$work/" corpus >"$work/fuzz.log" 2>&1) || rc=$?
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$work/fuzz.log" | tail -1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/fuzz.log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$done_line")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$done_line")
  rate=$(sed -n 's/.* exec\/s: \([0-9]*\).*/\1/p' <<<"$done_line")
  artifacts=$(ls "$work" | grep -E '^(crash|leak|timeout|oom|slow-unit)-' || true)
  result=ok
  if ((rc != 0)) || [[ -n $artifacts ]] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant broken' "$work/fuzz.log"; then
    result="FAILED (rc $rc; see $work/fuzz.log${artifacts:+; $(tr '\n' ' ' <<<"$artifacts")})"
    failed+=("$t")
  fi
  printf '%-18s %6s %12s %8s %8s %8s %s\n' "$t" "$seeds" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${rate:-?}" "$result"
  [[ -n $done_line ]] && echo "  $done_line"
done
if ((${#failed[@]} > 0)); then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  for t in "${failed[@]}"; do
    echo "--- $t ---" >&2
    grep -E -A12 'invariant broken|runtime error:|ERROR: ' "$root/build-fuzz/fuzz-runs/$t/fuzz.log" | head -40 >&2 || true
  done
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets ran ${seconds} s each without a finding"
