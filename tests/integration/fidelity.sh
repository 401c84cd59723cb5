#!/bin/sh
# fidelity.sh - docs/FIDELITY.md is what `make fidelity` writes from the
# code as it is: scripts/fidelity --check runs the report's studies through
# a broker and two workers it starts itself and compares each regenerated
# section with the committed one, byte for byte (the header's timing
# masked). Short mode checks the sections of Chapters 2-4 without Sec. 4.2
# (the L81, the 10 000-row MC and its twenty runs: about 45 000 rows) and
# Chapter 5 (twelve optimisations); long mode checks every section, the
# header's row and study counts included. Also: a changed number is caught
# and named, and bad arguments are refused. Run from the repository root
# with TSIMOA_BIN set.
set -u
bin=${TSIMOA_BIN:-build/rel/bin}
mode=${TSIMOA_MODE:-short}
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-fidelity.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

short=ch2,ch3,t43,t44,t48,t49,t412
all=$(scripts/fidelity --sections list "$bin" docs/FIDELITY.md)
check "the generator lists its sections" '[ -n "$all" ]'
for s in $all; do
    check "docs/FIDELITY.md has section $s" 'grep -q "^<!-- fidelity: $s -->$" docs/FIDELITY.md'
done
check "the short set names known sections only" \
    'for s in $(echo $short | tr , " "); do echo " $all " | grep -q " $s " || exit 1; done'

if [ "$mode" = long ]; then
    scripts/fidelity --check "$bin" docs/FIDELITY.md >"$tmp/out" 2>&1; rc=$?
    what="every section and the header"
else
    scripts/fidelity --check --sections "$short" "$bin" docs/FIDELITY.md >"$tmp/out" 2>&1; rc=$?
    what="sections $short"
fi
sed -n 's/^\(checked .*\)/# \1/p' "$tmp/out"
check "regenerated $what equal the committed docs/FIDELITY.md (status $rc)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || grep -v '^ok ' "$tmp/out" | sed 's/^/# /' | head -60
nsec=$(grep -c '^ok - section ' "$tmp/out")
want=$(echo "$short" | tr , '\n' | wc -l)
[ "$mode" = long ] && want=$(($(echo $all | wc -w) + 1))
check "every checked section was compared ($nsec of $want)" '[ "$nsec" -eq "$want" ]'

# a number changed in the committed text is caught, with the section named
# and the line shown (ch3 is one flight)
sed 's/^| flight time (s) | 302.0 | 302.0 |/| flight time (s) | 302.0 | 301.0 |/' docs/FIDELITY.md >"$tmp/bad.md"
check "the tampered copy differs" '! cmp -s docs/FIDELITY.md "$tmp/bad.md"'
scripts/fidelity --check --sections ch3 "$bin" "$tmp/bad.md" >"$tmp/out" 2>&1; rc=$?
check "a changed number fails the check (status $rc)" '[ $rc -eq 1 ]'
check "... naming the section" 'grep -q "^not ok - section ch3 differs" "$tmp/out"'
check "... and showing the line" 'grep -q "^#   -| flight time (s) | 302.0 | 301.0 |" "$tmp/out"'
# a section missing from the document is a difference too
grep -v '^<!-- fidelity: ch3 -->$' docs/FIDELITY.md >"$tmp/nomark.md"
scripts/fidelity --check --sections ch3 "$bin" "$tmp/nomark.md" >"$tmp/out" 2>&1; rc=$?
check "a section missing from the document fails the check (status $rc)" \
    '[ $rc -eq 1 ] && grep -q "^not ok - section ch3" "$tmp/out"'

scripts/fidelity --check --sections nosuch "$bin" docs/FIDELITY.md >"$tmp/out" 2>&1; rc=$?
check "an unknown section is refused, naming the known ones" \
    '[ $rc -ne 0 ] && grep -q "unknown section .nosuch. (known: ch2" "$tmp/out"'
cp docs/FIDELITY.md "$tmp/keep.md"
scripts/fidelity --sections ch3 "$bin" "$tmp/keep.md" >"$tmp/out" 2>&1; rc=$?
check "--sections without --check writes nothing (status $rc)" \
    '[ $rc -ne 0 ] && cmp -s docs/FIDELITY.md "$tmp/keep.md" && grep -q "writes only with --check" "$tmp/out"'
