#!/bin/sh
# check_tests.sh - the check-line lint (scripts/check-tests, `make
# check-tests`): the shell tests pass it, and made-up tests with a check
# whose && or || runs outside the check, or that compares with a bare
# cmp -s, fail it, naming the file and the line, while the forms that hand
# the whole list to the check pass. Run from the repository root.
set -u
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-checktests.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

scripts/check-tests >"$tmp/out" 2>&1; rc=$?
check "the shell tests pass the check-line lint" '[ $rc -eq 0 ] && grep -q " 0 findings$" "$tmp/out"'
[ $rc -eq 0 ] || sed 's/^/# /' "$tmp/out"

cat >"$tmp/bad.sh" <<'T'
t_check "two conditions" [ "$a" = 1 ] && [ "$b" = 2 ]
r_check "a fallback" \
    grep -q x "$f" || true
t_need "$id" "the study" && echo fine
r_check "rows the same" cmp -s "$a" "$b"
check "a standalone test's check" grep -q x "$f" && grep -q y "$f"
T
cat >"$tmp/good.sh" <<'T'
# a comment's apostrophe: the broker's log && nothing
t_check "one list, in sh -c" sh -c "[ $rc -eq 2 ] && grep -q 'no port' '$f'"
t_check "a quoted list" ev '[ -n "$x" ] &&
    [ "$x" -gt 0 ]'
t_check "|| and && inside a command substitution" [ "$(a || b && c)" = ok ]
t_check "an SQL || in a string" [ "$(sqlite3 db "SELECT a || ':' || b FROM t")" = "1:2" ]
t_check "the same rows" t_same "$a" "$b"
cat <<X
t_check "in a here-document" [ 1 ] && [ 2 ]
X
echo "not a check" && [ 1 ]
T
scripts/check-tests "$tmp/bad.sh" "$tmp/good.sh" >"$tmp/out2" 2>&1; rc=$?
sed 's/^/# /' "$tmp/out2"
check "a file with such checks fails (status 1)" '[ $rc -eq 1 ]'
check "&& after the check is named with its file and line" 'grep -q "^$tmp/bad.sh:1: the check ends before && or ||" "$tmp/out2"'
check "|| on a continuation line counts, named at the line the check starts" 'grep -q "^$tmp/bad.sh:2: " "$tmp/out2"'
check "t_need too, and the standalone tests' check" 'grep -q "^$tmp/bad.sh:4: " "$tmp/out2" && grep -q "^$tmp/bad.sh:6: " "$tmp/out2"'
check "a bare cmp -s is named with the helper to use" 'grep -q "^$tmp/bad.sh:5: a bare cmp -s calls two empty files equal (t_same / r_same)" "$tmp/out2"'
check "quoted lists, sh -c, comments, command substitutions pass" '! grep -q "good.sh" "$tmp/out2"'
check "the summary counts the checks and the findings" \
    'grep -q "^check-tests: 2 files, 10 checks, 5 findings$" "$tmp/out2"'
echo "1..$n"
