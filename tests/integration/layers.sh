#!/bin/sh
# layers.sh - the include check (scripts/check-layers, `make layers`): the
# tree passes it, and a made-up tree with one violation of each kind fails
# it with a message naming the file, the line and the rule. Run from the
# repository root.
set -u
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-layers.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
here=$(pwd)

scripts/check-layers . >"$tmp/out" 2>&1; rc=$?
check "the tree passes the include check" '[ $rc -eq 0 ] && grep -q " 0 violations$" "$tmp/out"'
[ $rc -eq 0 ] || sed 's/^/# /' "$tmp/out"

t=$tmp/tree
mkdir -p "$t/base" "$t/model" "$t/num" "$t/core" "$t/proto" "$t/worker" "$t/server" "$t/client"
: >"$t/base/err.h"
printf '#include "base/err.h"\n#include "model/model.h"\n' >"$t/model/model.h"
printf '#include "model/model.h"\n#include "server/store.h"\n' >"$t/core/up.h"
printf '#include "base/err.h"\n#include "core/up.h"\n' >"$t/num/stats.h"
printf '#include "core/b.h"\n#include "core/a.h"\n' >"$t/core/a.h"
printf '#include "core/a.h"\n' >"$t/core/b.h"
printf '#include "util.h"\n#include "tests/unit/near.h"\n#include "core/none.h"\n' >"$t/core/c.c"
printf '#include <zmq.h>\n' >"$t/model/sock.c"
printf '#include <sqlite3.h>\n#include "proto/p.h"\n' >"$t/proto/p.c"
: >"$t/proto/p.h"
printf '#include "client/cli.h"\n#include "proto/p.h"\n' >"$t/worker/w.c"
: >"$t/client/cli.h"
printf '#include <sqlite3.h>\n#include <zmq.h>\n#include "model/model.h"\n' >"$t/server/store.h"
(cd "$here" && scripts/check-layers "$t") >"$tmp/out" 2>&1; rc=$?
sed 's/^/# /' "$tmp/out"
check "a tree with violations fails (status 1)" '[ $rc -eq 1 ]'
check "an upward include is named with the rule" 'grep -q "^core/up.h:2: includes \"server/store.h\": core/ may include only its own folder and include/ base/ model/ num/ (an upward include)" "$tmp/out"'
check "the numerics may not include the study layer above them" 'grep -q "^num/stats.h:2: includes \"core/up.h\": num/ may include only its own folder and include/ base/ model/ (an upward include)" "$tmp/out"'
check "programs including each other are refused" 'grep -q "^worker/w.c:1: includes \"client/cli.h\": worker/ and client/ are programs side by side" "$tmp/out"'
check "an include without its folder is refused" 'grep -q "^core/c.c:1: includes \"util.h\" without its folder" "$tmp/out"'
check "an include of a folder that is no layer is refused" 'grep -q "^core/c.c:2: includes \"tests/unit/near.h\": tests/ is not a layer (include base" "$tmp/out"'
check "an include of a missing file is refused" 'grep -q "^core/c.c:3: includes \"core/none.h\", which does not exist" "$tmp/out"'
check "<zmq.h> below proto/ is refused" 'grep -q "^model/sock.c:1: includes <zmq.h>" "$tmp/out"'
check "<sqlite3.h> below the programs is refused, in server/ it is not" 'grep -q "^proto/p.c:1: includes <sqlite3.h>" "$tmp/out" && ! grep -q "^server/store.h:2" "$tmp/out"'
check "a cycle of includes between files is named" 'grep -q "^include cycle between files:" "$tmp/out" && grep -qE "^include cycle between files: core/[ab].h core/[ab].h$" "$tmp/out"'
check "the summary counts the violations" 'grep -q "^layers: 13 files, 20 includes, 9 violations$" "$tmp/out"'
