#!/usr/bin/env bash
# Runs the proptest fuzz targets for a wall-clock budget each and prints a summary.
#
#   bash fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]
#
# SECONDS_PER_TARGET defaults to 600; TARGETs are fuzz_scene and fuzz_expr (default both).
# Each target's test binary is built once (cargo test --release --no-run) and then run
# repeatedly with a fresh PROPTEST_RNG_SEED per iteration and a PROPTEST_CASES sized so
# that an iteration takes about FUZZ_ITERATION_S seconds (default 60), until the budget
# is spent. Cases executed = PROPTEST_CASES x properties run, summed over iterations
# (a failing property stops early, so its count is an upper bound).
#
# Environment: FUZZ_SEED (first seed; default: the current Unix time), FUZZ_JOBS (cargo
# -j, default 1), FUZZ_ITERATION_S, FUZZ_LOG_DIR (where failing iterations' output is
# kept; default a fresh directory under /tmp). Exit status 1 if anything failed.
set -u

budget=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(fuzz_scene fuzz_expr)
iteration_s=${FUZZ_ITERATION_S:-60}
seed=${FUZZ_SEED:-$(date +%s)}
jobs=${FUZZ_JOBS:-1}
logdir=${FUZZ_LOG_DIR:-$(mktemp -d /tmp/gargantua-fuzz.XXXXXX)}
mkdir -p "$logdir"

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 2

package_of() {
    case "$1" in
        fuzz_scene) echo scene ;;
        fuzz_expr) echo spacetime ;;
        *) echo "unknown target $1 (fuzz_scene | fuzz_expr)" >&2; return 1 ;;
    esac
}

now() { date +%s.%N; }
elapsed_since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

summary=()
status=0
for target in "${targets[@]}"; do
    pkg=$(package_of "$target") || exit 2
    echo "== $target: building (cargo test --release -p $pkg --test $target)" >&2
    exe=$(cargo test --release -j"$jobs" -p "$pkg" --test "$target" --no-run \
            --message-format=json 2>/dev/null \
          | grep -o '"executable":"[^"]*"' | cut -d'"' -f4 | grep "/$target-" | tail -1)
    if [ -z "$exe" ] || [ ! -x "$exe" ]; then
        echo "$target: build failed" >&2
        summary+=("$target: build failed")
        status=1
        continue
    fi
    # Integration tests run from their package's directory under cargo; do the same.
    pkg_dir="$root/crates/$pkg"

    start=$(now)
    cases_per=200
    total_cases=0
    failures=0
    hangs=0
    iterations=0
    while :; do
        left=$(awk -v b="$budget" -v e="$(elapsed_since "$start")" 'BEGIN { printf "%d", b - e }')
        [ "$left" -lt 2 ] && break
        iterations=$((iterations + 1))
        s=$((seed + iterations))
        log="$logdir/$target-$s.log"
        t0=$(now)
        (cd "$pkg_dir" && PROPTEST_CASES=$cases_per PROPTEST_RNG_SEED=$s \
            timeout $((left + 120)) "$exe" --skip sanity_ >"$log" 2>&1)
        rc=$?
        dt=$(elapsed_since "$t0")
        line=$(grep -E '^test result:' "$log" | tail -1)
        passed=$(echo "$line" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
        failed=$(echo "$line" | grep -oE '[0-9]+ failed' | grep -oE '[0-9]+' || echo 0)
        passed=${passed:-0}; failed=${failed:-0}
        total_cases=$((total_cases + (passed + failed) * cases_per))
        if [ "$rc" -eq 124 ]; then
            hangs=$((hangs + 1)); failures=$((failures + 1))
            echo "$target: iteration $iterations (seed $s) timed out; log kept: $log" >&2
        elif [ "$rc" -ne 0 ]; then
            failures=$((failures + ${failed:-1}))
            [ "$failed" -eq 0 ] && failures=$((failures + 1))
            echo "$target: iteration $iterations (seed $s, PROPTEST_CASES=$cases_per) FAILED; log kept: $log" >&2
            grep -E "^test .* FAILED|minimal failing input" "$log" >&2
        else
            rm -f "$log"
        fi
        echo "   $target iteration $iterations: seed $s, $cases_per cases x $((passed + failed)) properties in ${dt}s" >&2
        # Size the next iteration to take about iteration_s, within the time left.
        left=$(awk -v b="$budget" -v e="$(elapsed_since "$start")" 'BEGIN { printf "%d", b - e }')
        cases_per=$(awk -v c="$cases_per" -v dt="$dt" -v it="$iteration_s" -v left="$left" 'BEGIN {
            t = (it < left ? it : left) * 0.9; if (dt < 0.05) dt = 0.05;
            n = int(c * t / dt); if (n > 4 * c) n = 4 * c; if (n < 20) n = 20; print n }')
    done
    secs=$(elapsed_since "$start")
    line="$target: cases=$total_cases seconds=$secs iterations=$iterations failures=$failures (hangs=$hangs) first_seed=$((seed + 1))"
    echo "$line"
    summary+=("$line")
    [ "$failures" -gt 0 ] && status=1
done

echo "== summary (logs of failing iterations in $logdir)"
for l in "${summary[@]}"; do echo "$l"; done
exit $status
