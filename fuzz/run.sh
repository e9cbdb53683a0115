#!/usr/bin/env bash
# The fuzz targets (fuzz/fuzz_targets/, cargo +nightly fuzz):
#   fuzz/run.sh build                       build every target (libFuzzer, AddressSanitizer)
#   fuzz/run.sh replay [TARGET...]          run every input of the committed corpus and the
#                                           seeds once, two processes a target side by side
#   fuzz/run.sh fuzz SECONDS [TARGET...]    fuzz each target for SECONDS of wall time; new
#                                           inputs go to fuzz/corpus/TARGET, crashes to
#                                           fuzz/artifacts/TARGET/ (the run fails on one)
#   fuzz/run.sh smoke SECONDS [TARGET...]   fuzz each target from its seeds alone for SECONDS
#                                           (CI: the corpus is replayed already; nothing kept)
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
        inputs=$(find "corpus/$t" "seeds/$t" -type f | sort)
        n=$(echo "$inputs" | grep -c . || true)
        echo "== $t: $(ls "corpus/$t" | wc -l) corpus inputs, $(ls "seeds/$t" | wc -l) seeds"
        # Two halves at once (the machines have two cores); each input runs once.
        pids=()
        for half in 0 1; do
            echo "$inputs" | awk -v h=$half 'NR % 2 == h' | xargs -r "$BIN/$t" "${LIMITS[@]}" \
                >"/tmp/coaxsim-replay-$t-$half.log" 2>&1 &
            pids+=($!)
        done
        status=0
        for p in "${pids[@]}"; do wait "$p" || status=1; done
        ran=$(cat /tmp/coaxsim-replay-"$t"-*.log | grep -c "^Executed " || true)
        grep -hE "ERROR|panicked|SUMMARY" /tmp/coaxsim-replay-"$t"-*.log || true
        echo "   ran $ran of $n inputs"
        test "$status" -eq 0 && test "$ran" -eq "$n"
    done
    ;;
smoke)
    secs=$2
    shift 2
    for t in $(targets "$@"); do
        scratch=$(mktemp -d)
        mkdir -p "artifacts/$t"
        echo "== $t: fuzzing from the seeds for $secs s"
        "$BIN/$t" "${LIMITS[@]}" -max_total_time="$secs" -artifact_prefix="artifacts/$t/" \
            "$scratch" "seeds/$t" 2>&1 | grep -E "INITED|DONE|ERROR|panicked|SUMMARY|stat::number|Test unit written" || true
        status=${PIPESTATUS[0]}
        rm -rf "$scratch"
        test "$status" -eq 0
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
