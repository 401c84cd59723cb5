# fakebroker_lib.inc - for the tests that face a worker with the scripted
# broker tests/tools/fakebroker (sourced after worker_lib.inc): FB, the
# tool (the test is skipped when it is not built), sha TEXT, and
# job ID SPEC ROWS [with-spec]: a job header for rows ROWS
# ({"n":..,"ranges":..}), with the spec itself or only its digest.
FB=${TSIMOA_TOOLS:-$(cd "$TSIMOA_BIN/.." && pwd)/tests/tools}/fakebroker
if [ ! -x "$FB" ]; then echo "1..0 # SKIP tests/tools/fakebroker not built"; exit 0; fi

sha() { printf '%s' "$1" | sha256sum | cut -d' ' -f1; }
job() {
    if [ "${4:-}" = with-spec ]; then
        jq -cn --arg id "$1" --arg s "$2" --arg d "$(sha "$2")" --argjson r "$3" \
            '{v:4,type:"job",job:$id,study:"1",digest:$d,spec:$s,rows:$r}'
    else
        jq -cn --arg id "$1" --arg d "$(sha "$2")" --argjson r "$3" \
            '{v:4,type:"job",job:$id,study:"1",digest:$d,rows:$r}'
    fi
}
