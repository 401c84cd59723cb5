#!/bin/sh
# fuzz_short.sh - the short libFuzzer run of `make check`: every harness
# built in build/fuzz (make fuzz-build; `make tests` builds them when clang
# and libFuzzer are installed) for a few seconds under ASan+UBSan over the
# corpus kept in fuzz/corpus (long mode: 60 s each; the full campaign is
# `make fuzz`). One TAP line per harness.
dir=${TSIMOA_FUZZ_DIR:-build/fuzz}
secs=3
[ "${TSIMOA_MODE:-short}" = long ] && secs=60
if ! ls "$dir"/fuzz_* >/dev/null 2>&1; then
    echo "ok 1 # SKIP no fuzz harness built in $dir (clang or libclang-rt-14-dev missing?)"
    exit 0
fi
exec scripts/fuzz "$dir" short "$secs"
