#!/bin/sh
# diffschemes.sh - the difference schemes num/oa.c keeps as data
# (num/oa_ds.inc) are what their generator finds: `make diffschemes`
# would write the same bytes. Also: each printed scheme is a difference
# scheme (every pair of columns has each difference equally often), and
# the generator refuses bad arguments. Run from the repository root with
# TSIMOA_BIN set (the generator is built beside it, BUILD/scripts/).
set -u
bin=${TSIMOA_BIN:-build/rel/bin}
gen=$bin/../scripts/find-diffscheme
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-ds.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

if [ ! -x "$gen" ]; then
    no "the generator $gen is built (make tests builds it)"
    exit 1
fi
scripts/diffschemes "$gen" >"$tmp/oa_ds.inc"; rc=$?
check "scripts/diffschemes runs the generator (status 0)" '[ $rc -eq 0 ]'
check "num/oa_ds.inc equals the generator's output byte for byte" 'cmp -s "$tmp/oa_ds.inc" num/oa_ds.inc'
cmp "$tmp/oa_ds.inc" num/oa_ds.inc >/dev/null 2>&1 || diff "$tmp/oa_ds.inc" num/oa_ds.inc | sed 's/^/# /' | head -20

# every pair of columns of every scheme: each difference mod Q r/Q times
balanced() { # NAME Q
    sed -n "/ $1\[/,/};/p" "$tmp/oa_ds.inc" | tr -cd '0-9\n' | sed '1d;/^$/d' |
    awk -v q="$2" '{ row[NR] = $0; c = length($0) } END {
        r = NR; bad = 0
        for (a = 1; a <= c; a++) for (b = a + 1; b <= c; b++) {
            for (d = 0; d < q; d++) cnt[d] = 0
            for (i = 1; i <= r; i++) cnt[(substr(row[i], a, 1) - substr(row[i], b, 1) + q) % q]++
            for (d = 0; d < q; d++) if (cnt[d] != r / q) bad++
        }
        exit bad != 0 || r == 0 }'
}
check "D(6,6;3) is a difference scheme" 'balanced s_d6 3'
check "D(10,10;5) is a difference scheme" 'balanced s_d10 5'
check "D(12,12;3) is a difference scheme" 'balanced s_d12 3'

"$gen" 7 7 3 x >/dev/null 2>"$tmp/err"; rc=$?
check "R not a multiple of Q is refused with status 2" '[ $rc -eq 2 ] && grep -q "multiple of Q" "$tmp/err"'
"$gen" 6 6 >/dev/null 2>"$tmp/err"; rc=$?
check "missing arguments: usage, status 2" '[ $rc -eq 2 ] && grep -q "^usage: find-diffscheme" "$tmp/err"'
"$gen" 6 x 3 s >/dev/null 2>"$tmp/err"; rc=$?
check "a non-number is refused naming the argument" '[ $rc -eq 2 ] && grep -q "C must be an integer" "$tmp/err"'
"$gen" 4 4 4 s >/dev/null 2>"$tmp/err"; rc=$?
check "no scheme found (D(4,4;4) over Z_4 does not exist): status 1 with a message" '[ $rc -eq 1 ] && grep -q "no D(4, 4; 4) found" "$tmp/err"'
