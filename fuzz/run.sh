#!/usr/bin/env bash
# The fuzz targets (fuzz/fuzz_targets/, cargo +nightly fuzz):
#   fuzz/run.sh build                       build every target (libFuzzer, AddressSanitizer)
#   fuzz/run.sh replay [TARGET...]          run every input of the committed corpus once
#   fuzz/run.sh fuzz SECONDS [TARGET...]    fuzz each target for SECONDS of wall time; new
#                                           inputs go to fuzz/corpus/TARGET, crashes to
#                                           fuzz/artifacts/TARGET/ (the run fails on one)
#   fuzz/run.sh minimise TARGET             merge the target's corpus into its smallest set
# Every run is bounded: 10 s per input, 2 GiB resident, no single allocation over 256 MiB.
set -euo pipefail
cd "$(dirname "$0")"
TARGETS=(mavlink_link sitl_servo params_toml scenario_toml mission_plan mission_wpl fit_csv web_http web_ws)
TRIPLE=$(rustc +nightly -vV | sed -n 's/^host: //p')
BIN="$(cd .. && pwd)/target/$TRIPLE/release"
LIMITS=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1)

targets() { if [ $# -gt 0 ]; then echo "$@"; else echo "${TARGETS[@]}"; fi; }

case "${1:-}" in
build)
    cargo +nightly fuzz build
    ;;
replay)
    shift
    for t in $(targets "$@"); do
        mkdir -p "corpus/$t"
        echo "== $t: $(ls "corpus/$t" | wc -l) corpus inputs, $(ls "seeds/$t" | wc -l) seeds"
        "$BIN/$t" "${LIMITS[@]}" -runs=0 "corpus/$t" "seeds/$t" 2>&1 | grep -E "INITED|DONE|ERROR|panicked|SUMMARY" || true
        test "${PIPESTATUS[0]}" -eq 0
    done
    ;;
fuzz)
    secs=$2
    shift 2
    for t in $(targets "$@"); do
        mkdir -p "corpus/$t" "artifacts/$t"
        echo "== $t: fuzzing for $secs s"
        "$BIN/$t" "${LIMITS[@]}" -max_total_time="$secs" -artifact_prefix="artifacts/$t/" \
            "corpus/$t" "seeds/$t" 2>&1 | grep -E "INITED|DONE|ERROR|panicked|SUMMARY|stat::|Test unit written" || true
        test "${PIPESTATUS[0]}" -eq 0
    done
    ;;
minimise)
    t=$2
    mkdir -p "corpus/$t.min"
    "$BIN/$t" "${LIMITS[@]}" -merge=1 "corpus/$t.min" "corpus/$t" "seeds/$t" 2>&1 | tail -2
    rm -rf "corpus/$t"
    mv "corpus/$t.min" "corpus/$t"
    ;;
*)
    sed -n '2,10p' "$0"
    exit 2
    ;;
esac
