#!/usr/bin/env bash
# Fuzz the suite's parsers for a bounded time: scripts/fuzz.sh [SECONDS_PER_TARGET] (default 60).
#
# Targets (fuzz/fuzz_targets/):
#   msg_parser     .msg/.srv text -> parse, validate, hash, generate: Ok or file:line, no panic
#   cdr_decode     bytes -> from_cdr of every drill_msgs type: Ok/Err, bounded, round trip
#   params_loader  YAML text -> params loader: Ok or an error naming the line, no panic
#
# Builds once with nightly (cargo-fuzz, AddressSanitizer) into fuzz/target, under the shared
# build lock, then runs each target's binary directly so the lock is not held while fuzzing.
# The corpora in fuzz/corpus/<target> (git-ignored) are seeded from the real files and grow
# from run to run; crashing inputs land in fuzz/artifacts/<target>/. Reproduce one with
#   fuzz/target/x86_64-unknown-linux-gnu/release/<target> fuzz/artifacts/<target>/crash-...
# Prints one summary line per target and exits non-zero if any target crashed.
# Not part of CI: it needs nightly and minutes of CPU.
set -euo pipefail

secs="${1:-60}"
[[ "$secs" =~ ^[0-9]+$ ]] || { echo "usage: $0 [SECONDS_PER_TARGET]" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
fuzz="$root/fuzz"
lock=/tmp/drill-build.lock
targets=(msg_parser cdr_decode params_loader)

command -v cargo-fuzz >/dev/null || { echo "cargo-fuzz missing: cargo install cargo-fuzz --locked" >&2; exit 2; }
rustup run nightly rustc --version >/dev/null || { echo "nightly toolchain missing" >&2; exit 2; }

# cdr_decode must list every type drill_msgs generates; a new .msg would otherwise go unfuzzed.
missing=0
for f in "$root"/drill_msgs/msg/*.msg "$root"/drill_msgs/deps/*/msg/*.msg; do
    n="$(basename "$f" .msg)"
    grep -q "msg::$n," "$fuzz/fuzz_targets/cdr_decode.rs" \
        || { echo "cdr_decode.rs does not decode $n ($f)" >&2; missing=1; }
done
for f in "$root"/drill_msgs/srv/*.srv; do
    n="$(basename "$f" .srv)"
    for half in Request Response; do
        grep -q "srv::$n$half," "$fuzz/fuzz_targets/cdr_decode.rs" \
            || { echo "cdr_decode.rs does not decode srv::$n$half" >&2; missing=1; }
    done
done
[ "$missing" = 0 ] || exit 2

# Seeds from the real inputs (copying over existing seeds is harmless).
mkdir -p "$fuzz"/corpus/{msg_parser,cdr_decode,params_loader}
for f in "$root"/drill_msgs/{msg,srv,tests/msg,tests/srv}/*.{msg,srv} "$root"/drill_msgs/deps/*/msg/*.msg; do
    [ -e "$f" ] && cp "$f" "$fuzz/corpus/msg_parser/seed-$(basename "$(dirname "$(dirname "$f")")")-$(basename "$f")"
done
cp "$root"/params/*.yaml "$fuzz/corpus/params_loader/"
# CDR of the sample of every type, as the rosbags oracle encoded it (tests/fixtures).
python3 - "$root/drill_msgs/tests/fixtures/rosbags_jazzy.json" "$fuzz/corpus/cdr_decode" <<'EOF'
import json, sys, pathlib
fixtures = json.load(open(sys.argv[1]))
out = pathlib.Path(sys.argv[2])
for name, entry in fixtures["messages"].items():
    (out / ("seed-" + name.replace("/", "_"))).write_bytes(bytes.fromhex(entry["cdr"]))
EOF

echo "building fuzz targets (nightly, fuzz/target) ..."
(cd "$root" && flock "$lock" cargo +nightly fuzz build --fuzz-dir fuzz) >"$fuzz/build.log" 2>&1 \
    || { tail -40 "$fuzz/build.log" >&2; echo "fuzz build failed (fuzz/build.log)" >&2; exit 2; }
bin="$fuzz/target/x86_64-unknown-linux-gnu/release"

# Per-target options: -malloc_limit_mb makes one huge allocation a crash (a length field
# trusted by the CDR decoder would show up here).
declare -A extra=(
    [msg_parser]="-dict=$fuzz/dicts/msg.dict"
    [cdr_decode]="-malloc_limit_mb=32"
    [params_loader]="-dict=$fuzz/dicts/yaml.dict"
)

status=0
summary=()
for t in "${targets[@]}"; do
    art="$fuzz/artifacts/$t"
    mkdir -p "$art"
    before="$(find "$art" -type f | wc -l)"
    log="$fuzz/artifacts/$t.log"
    echo "fuzzing $t for ${secs}s ..."
    rc=0
    # shellcheck disable=SC2086  # extra options are deliberately split
    "$bin/$t" "$fuzz/corpus/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$art/" ${extra[$t]} >"$log" 2>&1 || rc=$?
    runs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)"
    crashes=$(( $(find "$art" -type f | wc -l) - before ))
    corpus="$(find "$fuzz/corpus/$t" -type f | wc -l)"
    line="$t: runs=${runs:-?} crashes=$crashes corpus=$corpus time=${secs}s exit=$rc"
    if [ "$rc" != 0 ] || [ "$crashes" != 0 ]; then
        status=1
        line="$line  FAILED, see $log and $art/"
        grep -m3 -E "panicked at|ERROR: libFuzzer|ERROR: AddressSanitizer" "$log" | sed 's/^/    /' >&2 || true
    fi
    summary+=("$line")
done
printf '%s\n' "${summary[@]}"
exit "$status"
