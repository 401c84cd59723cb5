#!/bin/sh
# client_plot.sh - `tsimoa plot` on a finished L27 study: footprint,
# histogram and main effects give non-empty PNG and SVG files (main effects
# in the study's factor order with level codes and values, and a robust
# study's mean, sigma and SN ratios, one panel each); bad
# requests get a message and exit 2 (unknown response, a study without rows,
# no gnuplot, an unwritable FILE) or 1 (unknown id).
. "$(dirname "$0")/worker_lib.inc"

t_start_broker pl
t_check "the broker is up" [ -n "$T_CLIENTS" ]
# before any worker: a queued study, then the same cancelled, have no rows
t_spec_l27 "$T_DIR/q.json" it-plot-queued
qid=$(t_submit "$T_DIR/q.json")
t_need "$qid" "the study to leave queued is accepted"
t_client plot "$qid" --histogram latitude -o "$T_DIR/q.png" 2>"$T_DIR/err"
rc=$?
t_check "a queued study's plot exits 2 and says it is queued (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q 'is queued and has no stored rows to draw yet' '$T_DIR/err'"
t_client cancel "$qid" >/dev/null
t_client plot "$qid" --main-effects latitude -o "$T_DIR/q.png" 2>"$T_DIR/err"
rc=$?
t_check "a study cancelled before its first row: exit 2, named (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q 'is cancelled and has no stored rows to draw' '$T_DIR/err'"
t_start_workers pl 2
t_spec_l27 "$T_DIR/l27.json" it-plot-l27
id=$(t_submit "$T_DIR/l27.json")
t_need "$id" "the L27 study is accepted (see the broker log)"
t_wait "$id"
t_check "the L27 study is done" [ "$(t_state "$id")" = done ]

# the plots' scratch files go to a TMPDIR of this test's own (in a shared
# /tmp another run's plot could be seen)
mkdir -p "$T_DIR/tmp"
TMPDIR=$T_DIR/tmp
export TMPDIR

png_ok() { [ -s "$1" ] && [ "$(head -c 4 "$1" | od -An -c | tr -d ' ')" = '211PNG' ]; }
svg_ok() { [ -s "$1" ] && grep -q '<svg' "$1"; }

t_client plot "$id" --footprint -o "$T_DIR/fp.png" >/dev/null
t_check "footprint PNG (exit $?)" png_ok "$T_DIR/fp.png"
t_client plot "$id" --footprint -o "$T_DIR/fp.svg" >/dev/null
t_check "footprint SVG" svg_ok "$T_DIR/fp.svg"
t_check "the footprint shows the impact area" grep -q "impact area" "$T_DIR/fp.svg"
t_check "the footprint is shaded by density and has the 3-sigma ellipse" \
    sh -c "grep -q 'shaded by density' '$T_DIR/fp.svg' && grep -q '3-sigma ellipse' '$T_DIR/fp.svg'"
t_client plot "$id" --histogram latitude -o "$T_DIR/h.png" >/dev/null
t_check "histogram PNG" png_ok "$T_DIR/h.png"
t_client plot "$id" --histogram peak_accel --bins 5 -o "$T_DIR/h.svg" >/dev/null
t_check "histogram SVG with --bins" svg_ok "$T_DIR/h.svg"
t_check "the histogram's axis has the output's unit" grep -q "peak_accel (m/s^2)" "$T_DIR/h.svg"
t_client plot "$id" --main-effects latitude -o "$T_DIR/me.png" >/dev/null
t_check "main-effects PNG" png_ok "$T_DIR/me.png"
t_client plot "$id" --main-effects latitude -o "$T_DIR/me.svg" >/dev/null
t_check "main-effects SVG" svg_ok "$T_DIR/me.svg"
# the factors in the study's order, each level as "code: value" (mass is
# uniform +-5 % of 1560: 1482, 1560, 1638)
order=$(grep -o '[a-z_]* 1: ' "$T_DIR/me.svg" | sed 's/ 1: //' | awk '!seen[$0]++' | tr '\n' ' ')
t_check "the main effects show the nine factors in the study's order (got: $order)" \
    [ "$order" = "density mass drag velocity flight_path altitude latitude azimuth longitude " ]
t_check "the main effects give each level's code and value" \
    sh -c "grep -q 'mass 1: 1482<' '$T_DIR/me.svg' && grep -q 'mass 3: 1638<' '$T_DIR/me.svg'"
# a real PNG of the expected size: the IHDR width and height (bytes 16..23)
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{ printf "%dx%d", $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8 }'; }
pdf_ok() { [ -s "$1" ] && [ "$(head -c 4 "$1")" = '%PDF' ]; }
# (the footprint is 800 x 700; main effects 160 + 110 pixels a factor wide, 500 high)
for k in footprint scatter histogram main-effects pareto residuals interaction; do
    size=800x600
    case $k in
    footprint) a="" size=800x700 ;; interaction) a="latitude --x mass --y density" ;;
    scatter) a="peak_accel latitude" size=800x700 ;;
    main-effects) a=latitude size=1150x500 ;; *) a=latitude ;;
    esac
    t_client plot "$id" --$k $a -o "$T_DIR/k-$k.png" >/dev/null
    t_check "$k: a PNG of $size (got $(png_size "$T_DIR/k-$k.png" 2>/dev/null))" \
        [ "$(png_size "$T_DIR/k-$k.png" 2>/dev/null)" = $size ]
done
t_client plot "$id" --pareto latitude -o "$T_DIR/pa.svg" >/dev/null
t_check "the Pareto chart has the bars and the cumulative line" grep -q "cumulative" "$T_DIR/pa.svg"
t_client plot "$id" --residuals latitude -o "$T_DIR/re.svg" >/dev/null
t_check "the residuals' plot names its reference line" grep -q "through the quartiles" "$T_DIR/re.svg"
t_client plot "$id" --interaction latitude --x mass --y density -o "$T_DIR/ia.pdf" >/dev/null
t_check "interaction plot as PDF (pdfcairo)" pdf_ok "$T_DIR/ia.pdf"
t_client plot "$id" --interaction latitude --x mass --y density -o "$T_DIR/ia.svg" >/dev/null
t_check "the interaction plot's tics and lines give the levels' codes and values" \
    sh -c "grep -q '>1: 1482<' '$T_DIR/ia.svg' && grep -q '>3: 1638<' '$T_DIR/ia.svg' && grep -q 'density 1: 1.05303' '$T_DIR/ia.svg'"
t_client plot "$id" --interaction latitude -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "an interaction without --x/--y exits 2 (got $rc)" [ $rc -eq 2 ]
# a robust study: main effects of the mean, sigma and each of its three SN
# ratios over the inner array, one panel each (700 x (500 + 4 x 320))
rid=$(t_submit conf/studies/sec44_robust.json)
t_need "$rid" "the robust study is accepted"
t_wait "$rid"
t_check "the robust study is done" [ "$(t_state "$rid")" = done ]
t_client plot "$rid" --main-effects latitude -o "$T_DIR/rme.png" >/dev/null
t_check "robust main effects: a PNG of 700x1780 (got $(png_size "$T_DIR/rme.png" 2>/dev/null))" \
    [ "$(png_size "$T_DIR/rme.png" 2>/dev/null)" = 700x1780 ]
t_client plot "$rid" --main-effects latitude -o "$T_DIR/rme.svg" >/dev/null
t_check "robust main effects have the SN ratios' panels" \
    sh -c "grep -q 'SN(ntb 33.7) of latitude (dB)' '$T_DIR/rme.svg' && grep -q 'SN(ntb 33.3) of latitude (dB)' '$T_DIR/rme.svg' && grep -q 'sigma of latitude' '$T_DIR/rme.svg'"
t_check "robust main effects give the control factors' codes and values (flight_path 1 is -5.78)" \
    grep -q 'flight_path 1: -5.78<' "$T_DIR/rme.svg"
t_client plot "$rid" --main-effects latitude -o "$T_DIR/rme.pdf" >/dev/null
t_check "robust main effects as PDF" pdf_ok "$T_DIR/rme.pdf"
ls "$TMPDIR"/tsimoa-plot.* >/dev/null 2>&1
t_check "no gnuplot script is left in TMPDIR" [ $? -ne 0 ]

t_client plot "$id" --histogram nonesuch -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "an unknown response exits 2 (got $rc)" [ $rc -eq 2 ]
t_check "the message lists the outputs" grep -q "peak_accel" "$T_DIR/err"
t_client plot 987654 --footprint -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "an unknown study exits 1 (got $rc)" [ $rc -eq 1 ]
t_client plot "$id" --footprint -o "$T_DIR/x.jpg" 2>"$T_DIR/err"
rc=$?
t_check "an unknown format exits 2 (got $rc)" [ $rc -eq 2 ]
# an L27 whose every flight times out: no latitude anywhere, the ANOVA a note
t_spec_l27 "$T_DIR/tf.json" it-plot-timeouts
sed -i 's/"integrator": "paper"/"integrator": "paper", "max_time": 10/' "$T_DIR/tf.json"
fid=$(t_submit "$T_DIR/tf.json")
t_need "$fid" "the study of timeouts is accepted"
t_wait "$fid"
t_client plot "$fid" --interaction latitude --x mass --y density -o "$T_DIR/x.png" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "an interaction plot with no value of the response exits 2 with its own message (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q 'no row of the study has a value of latitude' '$T_DIR/err' && ! grep -q gnuplot '$T_DIR/err'"
t_client plot "$fid" --pareto latitude -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "a Pareto chart of an ANOVA the report could not make gives its reason (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q 'unavailable: row 0 has no value (timeout)' '$T_DIR/err'"
# an optimisation whose starting point's flights all time out fails without tables
sed 's/"latitude": 44.2/"latitude": 44.2, "max_time": 10/' conf/studies/cdsp-scenario1-start1.json >"$T_DIR/of.json"
oid=$(t_submit "$T_DIR/of.json")
t_need "$oid" "the failing optimisation is accepted"
t_wait "$oid"
t_check "the optimisation whose flights time out fails" [ "$(t_state "$oid")" = failed ]
t_client plot "$oid" --convergence -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "its convergence plot exits 2 naming the state and the broker's reason (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q 'is failed and has no tables to draw (the starting point.s response .sn_latitude. has no value: rows of its L27 child study failed' '$T_DIR/err'"
t_client plot "$id" --footprint -o 2>"$T_DIR/err"
rc=$?
t_check "-o without its file exits 2 and says so (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q -- '-o needs a value' '$T_DIR/err'"
t_client plot "$id" --footprint --bins 5 -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "--bins with another kind than --histogram is refused, not ignored (rc $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q -- '--bins goes with --histogram' '$T_DIR/err'"
mkdir -p "$T_DIR/dir.png"
t_client plot "$id" --footprint -o "$T_DIR/dir.png" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "-o naming a directory exits 2, as bad input (got $rc)" [ $rc -eq 2 ]
TSIMOA_GNUPLOT=$T_DIR/no-gnuplot t_client plot "$id" --footprint -o "$T_DIR/x.png" 2>"$T_DIR/err"
rc=$?
t_check "no gnuplot exits 2 and names the fix (rc $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q 'apt-get install gnuplot-nox' '$T_DIR/err'"
# the footprint's view holds the impact area: with only the mass dispersed
# every landing has the nominal longitude (to rounding), and the view was
# gnuplot's autoscale of the points alone, 1e-14 deg wide, the area outside it
cat >"$T_DIR/narrow.json" <<'JSONEOF'
{ "name": "it-plot-narrow", "kind": "mc", "model": "lifesat",
  "factors": [ { "name": "mass", "dist": "uniform", "tolerance_pct": 5 } ], "design": { "samples": 20 } }
JSONEOF
nid=$(t_submit "$T_DIR/narrow.json")
t_wait "$nid"
printf '#!/bin/sh\ncp "$1" "%s/narrow.gp"\nexec gnuplot "$1"\n' "$T_DIR" >"$T_DIR/gp-copy"
chmod +x "$T_DIR/gp-copy"
TSIMOA_GNUPLOT=$T_DIR/gp-copy t_client plot "$nid" --footprint -o "$T_DIR/narrow.png" >/dev/null 2>&1
t_check "a footprint of one longitude is drawn over the impact area and 5 % round it ($(grep range "$T_DIR/narrow.gp" | tr '\n' ' '))" \
    grep -q '^set xrange \[-106.707[0-9]*:-106.542[0-9]*\]' "$T_DIR/narrow.gp"
t_check "... as a PNG" png_ok "$T_DIR/narrow.png"
# a footprint of a model that does not land names the plot that fits
cat >"$T_DIR/s6.json" <<'JSONEOF'
{ "name": "it-plot-sumsq6", "kind": "mc", "model": "sumsq6",
  "factors": [ { "name": "x1", "dist": "uniform", "lo": -1, "hi": 1 } ], "design": { "samples": 20 } }
JSONEOF
s6=$(t_submit "$T_DIR/s6.json")
t_wait "$s6"
t_client plot "$s6" --footprint -o "$T_DIR/s6.png" 2>"$T_DIR/err"
rc=$?
t_check "--footprint of a model without latitude and longitude exits 2 and names --scatter (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 2 ] && grep -q \"no output 'latitude' (it has: f): --footprint draws the outputs latitude and longitude of a landing model .*use --scatter X Y\" '$T_DIR/err'"
# a title and a file name that start with a quote or hold a backslash or a
# double quote reach gnuplot as given (a leading '' ended gnuplot's string)
t_client plot "$id" --histogram latitude --title "'dry' run \\ \"L27\"" -o "$T_DIR/'q.svg" >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "a title and a FILE starting with a quote are drawn (rc $rc: $(cat "$T_DIR/err"))" \
    sh -c "[ $rc -eq 0 ] && grep -q '<svg' \"$T_DIR/'q.svg\""
t_check "... with the title's text as given" \
    grep -qF "<text>'dry' run \\ \"L27\"" "$T_DIR/'q.svg"
t_done
