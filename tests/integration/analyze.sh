#!/bin/sh
# tsimoa analyze: Table 2.6 from conf/examples/table25.csv, the Table 4.6
# Welch test, JSON output, and every refusal with its message and exit 2.
set -u
B="$TSIMOA_BIN/tsimoa"
T=conf/examples/table25.csv
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-analyze.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }

"$B" analyze $T --factor A=A --factor B=B --factor C=C --response y >"$tmp/out" 2>&1
rc=$?
check "table 2.6 exits 0" '[ $rc -eq 0 ]'
for pat in '^A: .* 1 .* 6\.125 .* 6\.125 .* 1\.485 .* 2\.000 .* 4\.56%' \
           '^B: .* 21\.125 .* 5\.121 .* 17\.000 .* 38\.75%' \
           '^C: .* 0\.125 .* 0\.0303 .* 0\.000 .* 0\.00%' \
           '^Error: +4 +16\.5 +4\.125 +24\.875 +56\.70%$' \
           '^Total: .* 7 .* 43\.875'; do
    check "table 2.6 row /$pat/" 'grep -Eq "$pat" "$tmp/out"'
done

# the same file with old Mac (lone CR) and Windows (CRLF) line ends: the
# same table
for e in cr crlf; do
    if [ $e = cr ]; then tr '\n' '\r' <$T >"$tmp/t_$e.csv"; else sed 's/$/\r/' $T >"$tmp/t_$e.csv"; fi
    "$B" analyze "$tmp/t_$e.csv" --factor A=A --factor B=B --factor C=C --response y >"$tmp/out_$e" 2>&1
    rc=$?
    check "$e line ends: exit 0 and the same table 2.6 (exit $rc: $(head -n 1 "$tmp/out_$e"))" \
        '[ $rc -eq 0 ] && [ "$(sed "s#$tmp/t_$e.csv#F#" "$tmp/out_$e")" = "$(sed "s#$T#F#" "$tmp/out")" ]'
done

"$B" analyze $T --factor A=A --factor B=B --factor C=C --response y --json >"$tmp/json" 2>&1
check "--json prints the report object" 'grep -q "\"kind\":[[:space:]]*\"anova\"" "$tmp/json" && grep -q "\"ss\":[[:space:]]*21.125" "$tmp/json"'
"$B" --json analyze $T --factor A=A --response y >"$tmp/json2" 2>&1
check "global --json works too" 'grep -q "\"kind\":[[:space:]]*\"report\"" "$tmp/json2"'

"$B" analyze --compare conf/examples/table46_mc.csv conf/examples/table46_oa.csv --response sigma >"$tmp/w" 2>&1
check "Table 4.6 sigmas differ significantly" 'grep -q "differ significantly at the 5 % level" "$tmp/w"'

"$B" analyze $T --factor A=A --factor B=B --factor C=C --response y --auto-pool --alpha 0.1 >"$tmp/p" 2>&1
check "auto-pool says what it pooled and why" 'grep -q "^Pooled C: pooling up" "$tmp/p" && grep -q "^Pooled A: pooling up" "$tmp/p"'
"$B" analyze $T --factor A=A --factor B=B --factor C=C --response y --pool C >"$tmp/p2" 2>&1
check "--pool C pools C" 'grep -q "^Pooled C: pooled as asked" "$tmp/p2" && grep -Eq "^Error: .* 5 .* 16\.625" "$tmp/p2"'

# robust: two response columns per row
printf 'A,B,y1,y2\n1,1,1,1.2\n1,2,2,2.4\n2,1,3,3.1\n2,2,4,4.5\n' >"$tmp/rob.csv"
"$B" analyze "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2 --sn ntb:2 >"$tmp/r" 2>&1
"$B" analyze "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2 --predict 2,1 >"$tmp/r2" 2>&1
# row means 1.1 2.2 3.05 4.25: residuals +-0.025, Ve = 0.0025 on 1 dof, n_eff = 4/3:
# +- sqrt(F(0.95; 1, 1) 0.0025 / (4/3)) = sqrt(161.4476 x 0.001875) = 0.5502
check "--predict gives the additive prediction and its interval" 'grep -q "^Additive-model prediction at A2 B1: mean 3.0750 +- 0.5502; sd 0.1061 +- " "$tmp/r2"'
# the response tables give each level's value under its code: numbers, and
# text levels as written (low first: the order of appearance)
printf 'A,B,y1,y2\nlow,1460,1,1.2\nlow,1660,2,2.4\nhigh,1460,3,3.1\nhigh,1660,4,4.5\n' >"$tmp/robt.csv"
"$B" analyze "$tmp/robt.csv" --factor A=A --factor B=B --response y1,y2 >"$tmp/rt" 2>&1
check "robust response tables show the levels' values beside their codes" \
    'grep -Eq "^  value +\(low\) +\(1460\)$" "$tmp/rt" && grep -Eq "^  value +\(high\) +\(1660\)$" "$tmp/rt"'
check "two response columns give the robust tables" 'grep -q "Response table for mean" "$tmp/r" && grep -q "Delta" "$tmp/r" && grep -q "SN(ntb 2)" "$tmp/r"'

refuse() {
    # refuse NAME EXPECTED-MESSAGE ARGS...
    name=$1; msg=$2; shift 2
    "$B" analyze "$@" >"$tmp/o" 2>"$tmp/e"
    rc=$?
    if [ $rc -eq 2 ] && grep -qF -- "$msg" "$tmp/e"; then ok "refuses $name"; else
        no "refuses $name (rc $rc: $(cat "$tmp/e"))"; fi
}
sed 's/^3,1,2,2,8$/3,1,2,2,x8/' $T >"$tmp/nonnum.csv"
refuse "a non-numeric value" "line 5, column 'y': 'x8' is not a number" "$tmp/nonnum.csv" --factor A=A --response y
sed 's/^3,1,2,2,8$/3,1,2,2,inf/' $T >"$tmp/inf.csv"
refuse "a non-finite value" "line 5, column 'y': 'inf' is not a finite number" "$tmp/inf.csv" --factor A=A --response y
refuse "a factor mapped to a missing column" "factor 'C' is mapped to column 'Q', which" $T --factor C=Q --response y
refuse "a missing response column" "has no column 'nope' for --response" $T --response nope
sed 's/^3,1,2,2,8$/3,1,1,2,8/' $T >"$tmp/lev.csv"
refuse "levels inconsistent with an orthogonal column" "factor 'B' is not balanced" "$tmp/lev.csv" --factor A=A --factor B=B --response y
head -n 8 $T >"$tmp/short.csv"
refuse "too few rows for the design" "factor 'A' is not balanced" "$tmp/short.csv" --factor A=A --factor B=B --response y
printf 'A,B,y\n1,1,1\n1,1,2\n2,2,3\n2,2,4\n' >"$tmp/nonorth.csv"
refuse "non-orthogonal factors" "are not orthogonal" "$tmp/nonorth.csv" --factor A=A --factor B=B --response y
refuse "--pool with --auto-pool" "either --pool NAME,... or --auto-pool" $T --factor A=A --response y --pool A --auto-pool
refuse "--pool of an unknown factor" "--pool Z: no factor of that name" $T --factor A=A --response y --pool Z
refuse "a bad --sn" "unknown SN type 'best'" $T --response y --sn best
refuse "a bad --factor" "--factor takes NAME=COLUMN" $T --factor A --response y
refuse "no --response" "--response COLUMN is required" $T
refuse "a missing file" "cannot open" "$tmp/none.csv" --response y
refuse "an unknown option" "unknown option '--frob'" $T --response y --frob
refuse "a --predict level out of range" "--predict: factor 'A' has levels 1..2 (got 3)" "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2 --predict 3,1
refuse "a --predict with too few levels" "gives 1 levels for 2 factors" "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2 --predict 1
refuse "several responses without factors" "needs the control factors" "$tmp/rob.csv" --response y1,y2
refuse "--predict with one response column" "--predict is for a robust-design analysis" $T --factor A=A --factor B=B --factor C=C --response y --predict 1,1,1
refuse "--target with one response column" "--target is for a robust-design analysis" $T --factor A=A --response y --target 5
refuse "--auto-pool without factors" "--auto-pool pools the factors of an ANOVA" $T --response y --auto-pool
refuse "--alpha without factors (ignored before)" "--alpha goes with the factors of an ANOVA: give them with --factor NAME=COLUMN" $T --response y --alpha 0.1
refuse "--design without factors (ignored before)" "--design goes with the factors of an ANOVA" $T --design L8 --response y
refuse "--compare with one file" "--compare takes two files" --compare conf/examples/table46_mc.csv --response sigma
printf 'sigma\n0.5\n' >"$tmp/one.csv"
refuse "--compare with a one-value sample, naming the files" "sample B needs at least 2 values (got 1) (A: conf/examples/table46_mc.csv, B: $tmp/one.csv)" --compare conf/examples/table46_mc.csv "$tmp/one.csv" --response sigma
refuse "a factor given twice with --design" "factor 'A' is given twice (--factor A=1 and --factor A=2)" $T --design L8 --factor A=1 --factor A=2 --response y
refuse "two factors on one CSV column" "factors 'A' and 'Z' are both on column 'A' of $T; give each its own column" $T --factor A=A --factor Z=A --response y
refuse "two factors on one CSV column, by name and number" "factors 'A' and 'Z' are both on column '2' of $T" $T --factor A=A --factor Z=2 --response y
refuse "a response column given twice" "response column 'y1' is given twice (as 'y1' and 'y1')" "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2 --response y1
refuse "a response column given twice, by name and number" "response column 'y2' is given twice (as 'y2' and '4')" "$tmp/rob.csv" --factor A=A --factor B=B --response y1,y2,4
refuse "a trailing comma in --response" "response columns 'y1,' has an empty name" "$tmp/rob.csv" --factor A=A --response y1,
refuse "a trailing comma in --pool" "pooled factors 'A,' has an empty name" $T --factor A=A --response y --pool A,
M=conf/examples/table46_mc.csv
refuse "--compare with --design (ignored before)" "--compare takes only the two files and --response (and --json); drop --design" --compare $M $M --response sigma --design L8
refuse "--compare with --alpha (the test is at 5 %)" "drop --alpha" --compare $M $M --response sigma --alpha 0.1
refuse "--compare with --sn" "drop --sn" --compare $M $M --response sigma --sn ltb
refuse "--compare with --auto-pool" "drop --auto-pool" --compare $M $M --response sigma --auto-pool
refuse "--compare with a third file" "drop '$T'" $T --compare $M $M --response sigma
refuse "a directory for the CSV" "is a directory: give the CSV file" "$tmp" --factor A=A --response y

# --design: COLUMN is the array column and the CSV is checked against the array
"$B" analyze $T --design L8 --factor A=1 --factor B=2 --factor C=3 --response y >"$tmp/d" 2>&1
check "--design L8 reproduces table 2.6" 'grep -Eq "^B: .* 21\.125 .* 5\.121 .* 38\.75%" "$tmp/d"'
(head -n 2 $T; tail -n +3 $T | sort -r) >"$tmp/rev.csv"
"$B" analyze "$tmp/rev.csv" --design L8 --factor A=1 --factor B=2 --factor C=3 --response y >"$tmp/d2" 2>&1
check "--design orders rows by the run column" 'grep -Eq "^B: .* 21\.125 .* 5\.121" "$tmp/d2"'
refuse "levels inconsistent with the array column" "line 7, column 'B': level 1, but column 3 of L8 has level 2 in run 5" $T --design L8 --factor A=1 --factor B=3 --response y
refuse "the wrong row count for the array" "has 8 data rows but L9 has 9 runs" $T --design L9 --factor A=1 --response y
refuse "a factor on a column the array lacks" "factor 'A' is mapped to column '9', but L8 has columns 1..7" $T --design L8 --factor A=9 --response y
refuse "two factors on one column" "are both on column 1 of L8" $T --design L8 --factor A=1 --factor Z=1 --response y
refuse "an unknown array" "unknown array 'L99'" $T --design L99 --factor A=1 --response y
sed 's/^8,/7,/' $T >"$tmp/dup.csv"
refuse "a run given twice" "run 7 appears twice (also on line 9)" "$tmp/dup.csv" --design L8 --factor A=1 --response y
"$B" analyze $T --design L8 --factor A=1 --factor B=2 --factor C=3 --factor D=4 --factor E=5 --factor F=6 --factor G=7 --response y >"$tmp/d3" 2>&1
check "a saturated L8 reports F as unavailable, not inf or nan" 'grep -q "no degrees of freedom are left" "$tmp/d3" && ! grep -Eqi "inf|nan" "$tmp/d3"'
# text levels: B as none/low (first appearance order = level 1, 2) gives table 2.6
awk -F, '/^#/ || /^run/ { print; next } { $3 = ($3 == 1 ? "none" : "low"); print }' OFS=, $T >"$tmp/text.csv"
"$B" analyze "$tmp/text.csv" --factor A=A --factor B=B --factor C=C --response y >"$tmp/tx" 2>&1
check "text levels ('none'/'low') are numbered in order of appearance" 'grep -Eq "^B: .* 21\.125 .* 5\.121 .* 38\.75%" "$tmp/tx"'
"$B" analyze $T --factor A=A --factor B=B --factor C=C --response y --auto-pool >"$tmp/p3" 2>&1
check "the default alpha is 0.05, as in study files" 'grep -q "significant at 5 %" "$tmp/p3" && grep -q ">= 0.05, not significant" "$tmp/p3"'
"$B" analyze --help >"$tmp/h" 2>&1
check "--help exits 0 on stdout" '[ $? -eq 0 ] && grep -q "usage: tsimoa analyze" "$tmp/h"'
echo "1..$n"
