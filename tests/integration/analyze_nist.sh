#!/bin/sh
# tsimoa analyze against certified and hand-computed values, through the
# command line and its --json output: NIST StRD NumAcc1 and NumAcc4 (mean
# and sd), SmLs03 and SmLs09 (one-way ANOVA), the percentile definition on
# small sets with ties, the SN ratios and Welch's test on small samples.
# The data are made by NIST's documented construction rules. The JSON
# carries every value to round-trip precision (the text tables 4 decimals).
set -u
B="$TSIMOA_BIN/tsimoa"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tsimoa-nist.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
no() { n=$((n + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else no "$1"; fi; }
# the value of the first "KEY": in FILE after the line matching AFTER
jv() { awk -v k="\"$2\":" -v after="${3:-}" '
    after != "" && !seen { if (index($0, after)) seen = 1; next }
    index($0, k) { sub(/^[^:]*:[[:space:]]*/, ""); sub(/,$/, ""); print; exit }' "$1"; }
# near GOT WANT RELTOL: |got - want| <= reltol |want| (awk: doubles)
near() { awk -v g="$1" -v w="$2" -v t="$3" 'BEGIN {
    d = g - w; if (d < 0) d = -d; a = w < 0 ? -w : w; exit !(g != "" && d <= t * a) }'; }

# NumAcc1: 10000001, 10000003, 10000002: certified mean 10000002, sd 1
printf 'y\n10000001\n10000003\n10000002\n' >"$tmp/numacc1.csv"
"$B" analyze "$tmp/numacc1.csv" --response y --json >"$tmp/a1" 2>&1
check "NumAcc1: mean 10000002, sd 1 exactly" '[ "$(jv "$tmp/a1" mean)" = 10000002 ] && [ "$(jv "$tmp/a1" sd)" = 1 ]'

# NumAcc4: 10000000.2, then 500 pairs 10000000.1, 10000000.3: certified mean
# 10000000.2, sd 0.1. Read into doubles, the data's own exact sd is
# 0.100000000558793545 (8.25 digits of the certified 0.1 are all a double
# can keep); tsimoa prints that to 16 digits.
awk 'BEGIN { print "y"; print "10000000.2"; for (i = 0; i < 500; i++) { print "10000000.1"; print "10000000.3" } }' >"$tmp/numacc4.csv"
"$B" analyze "$tmp/numacc4.csv" --response y --json >"$tmp/a4" 2>&1
check "NumAcc4: 1001 values" '[ "$(jv "$tmp/a4" n)" = 1001 ]'
check "NumAcc4: mean 10000000.2 (the double nearest)" '[ "$(jv "$tmp/a4" mean)" = 10000000.2 ]'
check "NumAcc4: sd the data's exact 0.10000000055879354 (certified 0.1 to 8.25 digits)" \
    'near "$(jv "$tmp/a4" sd)" 0.100000000558793545 1e-15 && near "$(jv "$tmp/a4" sd)" 0.1 6e-9'
"$B" analyze "$tmp/numacc4.csv" --response y >"$tmp/a4t" 2>&1
check "NumAcc4: the text shows mean 10000000.2000 and sd 0.1000" \
    'grep -Eq "^Mean: +10000000\.2000$" "$tmp/a4t" && grep -Eq "^Standard deviation: +0\.1000$" "$tmp/a4t"'

# SmLs03 and SmLs09: nine treatments of 2001 values: treatment 1 at .4, the
# even ones .3, the others .5; each its mean, then 1000 pairs mean -+ .1;
# SmLs09 adds 1e12. Certified: between SS 160.08 (8 dof), within 180 (18000
# dof), F 2001, residual sd 0.1; SmLs09's decimal data keep ~4 digits of
# them in doubles (its parsed values' exact between SS is 160.099494435725)
smls() {
    awk -v big="$1" 'BEGIN { print "g,y"; split("4 3 5 3 5 3 5 3 5", m, " ")
        for (g = 1; g <= 9; g++) { print g "," big m[g]
            for (i = 0; i < 1000; i++) { print g "," big (m[g] - 1); print g "," big (m[g] + 1) } } }'
}
smls "1." >"$tmp/smls03.csv"
smls "1000000000001." >"$tmp/smls09.csv"
"$B" analyze "$tmp/smls03.csv" --factor g=g --response y --json >"$tmp/s3" 2>&1
check "SmLs03: between SS 160.08, MS 20.01 on 8 dof" \
    'near "$(jv "$tmp/s3" ss "\"factors\"")" 160.08 1e-15 && near "$(jv "$tmp/s3" v "\"factors\"")" 20.01 1e-15 && [ "$(jv "$tmp/s3" dof "\"factors\"")" = 8 ]'
check "SmLs03: within SS 180, MS 0.01 on 18000 dof" \
    'near "$(jv "$tmp/s3" ss "\"error\"")" 180 1e-15 && near "$(jv "$tmp/s3" v "\"error\"")" 0.01 1e-15 && [ "$(jv "$tmp/s3" dof "\"error\"")" = 18000 ]'
check "SmLs03: F 2001" 'near "$(jv "$tmp/s3" f "\"factors\"")" 2001 1e-15'
"$B" analyze "$tmp/smls09.csv" --factor g=g --response y --json >"$tmp/s9" 2>&1
check "SmLs09: between SS the parsed data's exact 160.099494435725 (certified 160.08 to 3.9 digits)" \
    'near "$(jv "$tmp/s9" ss "\"factors\"")" 160.09949443572512 1e-15 && near "$(jv "$tmp/s9" ss "\"factors\"")" 160.08 2e-4'
check "SmLs09: within SS 180.009782329 (certified 180 to 4.3 digits), F 2001.13" \
    'near "$(jv "$tmp/s9" ss "\"error\"")" 180.00978232919425 1e-15 && near "$(jv "$tmp/s9" f "\"factors\"")" 2001.1349262209505 1e-12'

# percentiles: linear interpolation at (n - 1) p (Hyndman and Fan's type 7)
printf 'y\n1\n2\n' >"$tmp/p2.csv"
"$B" analyze "$tmp/p2.csv" --response y --json >"$tmp/p2" 2>&1
check "percentiles of 1, 2: 1.00135 1.025 1.5 1.975 1.99865" \
    '[ "$(grep -A1 "\"p\":" "$tmp/p2" | grep "\"value\":" | sed "s/.*:[[:space:]]*//; s/,//" | tr "\n" " ")" = "1.00135 1.025 1.5 1.975 1.99865 " ]'
printf 'y\n4\n10\n2\n2\n3\n1\n10\n9\n2\n4\n' >"$tmp/p10.csv"
"$B" analyze "$tmp/p10.csv" --response y --json >"$tmp/p10" 2>&1
# sorted 1 2 2 2 3 4 4 9 10 10: 0.135 % at 0.01215 -> 1.01215; 2.5 % at 0.225
# -> 1.225; median 3.5; 97.5 % at 8.775 and 99.865 % at 8.98785 -> 10
check "percentiles of ten values with ties: 1.01215 1.225 3.5 10 10" \
    '[ "$(grep -A1 "\"p\":" "$tmp/p10" | grep "\"value\":" | sed "s/.*:[[:space:]]*//; s/,//" | tr "\n" " ")" = "1.01215 1.225 3.5 10 10 " ]'

# SN ratios of 1 2 3 4 by hand: stb -10 log10(30/4), ltb -10 log10(205/576/4),
# ntb1 -10 log10(5/3), ntb2 10 log10(2.5^2 / (5/3)), ntb:2 -10 log10(6/4)
printf 'y\n1\n2\n3\n4\n' >"$tmp/sn.csv"
"$B" analyze "$tmp/sn.csv" --response y --sn stb --sn ltb --sn ntb1 --sn ntb2 --sn ntb:2 --json >"$tmp/sn" 2>&1
snv() { jv "$tmp/sn" value "\"SN($1)\""; }
check "SN stb -8.750612633917, ltb 4.486686223674577" \
    'near "$(snv stb)" -8.750612633917001 1e-14 && near "$(snv ltb)" 4.486686223674577 1e-14'
check "SN ntb1 -2.218487496163564, ntb2 5.740312677277188, ntb 2 -1.760912590556812" \
    'near "$(snv ntb1)" -2.2184874961635637 1e-14 && near "$(snv ntb2)" 5.740312677277188 1e-14 && near "$(snv "ntb 2")" -1.7609125905568124 1e-14'

# Welch: 1 2 3 4 against 2 4 ... 12: se sqrt(5/12 + 14/6), t -4.5/se,
# dof 2.75^2 / ((5/12)^2/3 + (7/3)^2/5), p = I_{dof/(dof+t^2)}(dof/2, 1/2)
printf 'v\n1\n2\n3\n4\n' >"$tmp/wa.csv"
printf 'v\n2\n4\n6\n8\n10\n12\n' >"$tmp/wb.csv"
"$B" analyze --compare "$tmp/wa.csv" "$tmp/wb.csv" --response v --json >"$tmp/w" 2>&1
check "Welch t -2.7136021011998728 on 6.59467097295115 dof, p 0.0318244437808" \
    'near "$(jv "$tmp/w" t)" -2.7136021011998728 1e-14 && near "$(jv "$tmp/w" dof)" 6.59467097295115 1e-14 && near "$(jv "$tmp/w" p)" 0.03182444378084 1e-11'
echo "1..$n"
