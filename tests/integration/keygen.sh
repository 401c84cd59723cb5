#!/bin/sh
# keygen.sh - `tsimoa keygen`: the key pair files, their modes whatever the
# umask, no silent overwrite, --force, --json, usage errors.
: "${TSIMOA_BIN:?}"
d=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-keygen.XXXXXX")
trap 'rm -rf "$d"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $*"; }
no() { n=$((n + 1)); echo "not ok $n - $*"; fail=1; }
check() { t=$1; shift; if "$@"; then ok "$t"; else no "$t"; fi; }
fail=0
tg="$TSIMOA_BIN/tsimoa"

(umask 000; "$tg" keygen --dir "$d" broker >"$d/out" 2>&1)
check "keygen exits 0" [ $? -eq 0 ]
check "secret key file mode 0600 even with umask 000" [ "$(stat -c %a "$d/broker.key")" = 600 ]
check "public key file mode 0644" [ "$(stat -c %a "$d/broker.pub")" = 644 ]
pub=$(sed -n 's/^public-key = //p' "$d/broker.pub")
check "the .pub holds a 40-character Z85 key" [ "${#pub}" -eq 40 ]
check "the .key holds the same public key and a secret key" \
    sh -c "grep -qF 'public-key = $pub' '$d/broker.key' && grep -q '^secret-key = ' '$d/broker.key'"
check "the secret key is not printed" sh -c "! grep -q secret-key '$d/out'"
"$tg" keygen --dir "$d" broker >/dev/null 2>"$d/err"
check "an existing pair is not replaced (exit 2)" [ $? -eq 2 ]
check "... and the message names --force" grep -q -- --force "$d/err"
check "the old key is still there" grep -qF -- "$pub" "$d/broker.pub"
"$tg" keygen --dir "$d" --force broker >/dev/null 2>&1
check "--force replaces it" sh -c "! grep -qF -- '$pub' '$d/broker.pub'"
check "--json prints the public key" sh -c "'$tg' --json keygen --dir '$d' w1 | grep -q '\"public_key\"'"
"$tg" keygen --dir "$d" ../evil >/dev/null 2>&1
check "a name with a path is refused (exit 2)" [ $? -eq 2 ]
"$tg" keygen --dir "$d/none" w2 >/dev/null 2>"$d/err"
st=$?
check "a directory that does not exist: exit 2, naming it and mkdir" \
    sh -c "[ $st -eq 2 ] && grep -qF -- '$d/none' '$d/err' && grep -q 'mkdir -m 700' '$d/err'"
(cd "$d" && "$tg" keygen --dir "" w3 >/dev/null 2>"$d/err"); st=$?
check "an empty --dir (an unset variable) is refused, exit 2, nothing written ($(cat "$d/err"))" \
    sh -c "[ $st -eq 2 ] && [ ! -e '$d/w3.key' ] && grep -q -- '--dir needs a directory' '$d/err'"
"$tg" keygen w4 --dir >/dev/null 2>"$d/err"; st=$?
check "--dir without its value says so, exit 2 ($(cat "$d/err"))" \
    sh -c "[ $st -eq 2 ] && grep -q -- '--dir needs a value' '$d/err'"
"$tg" keygen >/dev/null 2>&1
check "no name: exit 2" [ $? -eq 2 ]
check "--help exits 0 on stdout" sh -c "'$tg' keygen --help | grep -q usage"
[ "$fail" -eq 0 ]
