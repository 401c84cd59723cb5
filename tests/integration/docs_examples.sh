#!/bin/sh
# docs_examples.sh - the local commands the manual shows, run as written.
# Every "$ tsimoa ..." line of a code block in README.md and docs/*.md that
# needs no broker (analyze, design, samples, fly, models) is run from the
# repository root (bin/tsimoa as build's tsimoa), and every line the page
# shows after it must be a line of what it prints (a line holding "..." is
# an abbreviation and is not compared), and it must exit 0 unless the page
# shows an error it prints. A file the page gives just before
# its command, in a code block after text ending "a `NAME` of", is written
# as NAME first. A failure names the page, the line and what is missing.
# Run from the repository root with TSIMOA_BIN set.
set -u
bin=${TSIMOA_BIN:-build/rel/bin}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-docs.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

python3 - "$bin" "$tmp" README.md docs/*.md <<'PYEOF'
import os, re, subprocess, sys

tsimoa, tmp, pages = os.path.abspath(sys.argv[1]) + "/tsimoa", sys.argv[2], sys.argv[3:]
LOCAL = ("analyze", "design", "samples", "fly", "models")
n = 0

def report(ok, what):
    global n
    n += 1
    print("%s %d - %s" % ("ok" if ok else "not ok", n, what))

def blocks(lines):
    """(line number, text before, the block's lines) of every indented block"""
    i = 0
    while i < len(lines):
        if lines[i].startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            j, blk = i, []
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                blk.append(lines[j][4:])
                j += 1
            while blk and not blk[-1].strip():
                blk.pop()
            yield i + 1, lines[i - 2] if i >= 2 else "", blk
            i = j
        else:
            i += 1

for page in pages:
    lines = open(page, encoding="utf-8").read().split("\n")
    for at, before, blk in blocks(lines):
        m = re.search(r"a `([A-Za-z0-9_.-]+)` of$", before.rstrip())
        if m and not blk[0].startswith("$ "):
            with open(os.path.join(tmp, m.group(1)), "w") as f:
                f.write("\n".join(blk) + "\n")
            continue
        k = 0
        while k < len(blk):
            if not blk[k].startswith("$ "):
                k += 1
                continue
            cmd, line, want, k = blk[k][2:], at + k, [], k + 1
            while k < len(blk) and not blk[k].startswith("$ "):
                want.append(blk[k])
                k += 1
            w = cmd.split()
            if w[0] not in ("tsimoa", "bin/tsimoa") or "|" in cmd or "&" in cmd:
                continue
            args = w[1:]
            while args and args[0] == "--model-path":
                args = args[2:]
            if not args or args[0] not in LOCAL:
                continue
            run = re.sub(r"^(bin/)?tsimoa", tsimoa, cmd)
            env = dict(os.environ, TMPDIR=tmp)
            # files a page gives (bad.json) are in tmp; conf/ is the tree's
            cwd_files = [a for a in w if os.path.exists(os.path.join(tmp, a))]
            for a in cwd_files:
                run = run.replace(" " + a, " " + os.path.join(tmp, a))
            r = subprocess.run(run, shell=True, capture_output=True, text=True, env=env)
            got = [l.rstrip() for l in (r.stdout + r.stderr).split("\n")]
            for a in cwd_files:
                got = [l.replace(os.path.join(tmp, a), a) for l in got]
            missing = [l for l in want if l.strip() and "..." not in l and l.rstrip() not in got]
            # a command exits 0 unless the page shows the error it prints
            errs = [l.rstrip() for l in r.stderr.split("\n") if l.strip()]
            for a in cwd_files:
                errs = [l.replace(os.path.join(tmp, a), a) for l in errs]
            shown = any(l.rstrip() in errs for l in want if l.strip())
            failed = r.returncode != 0 and not shown
            report(not missing and not failed, "%s:%d: %s%s" % (page, line, cmd,
                   " prints no line %r (it printed %r)" % (missing[0], "\n".join(got[:6]))
                   if missing else " exits %d, and the page shows no error (it printed %r)" %
                   (r.returncode, "\n".join(got[:6])) if failed else ""))
print("1..%d" % n)
PYEOF
