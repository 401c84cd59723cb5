# The report's figures through a real broker and two workers:
# Sec. 4.1 L27 (Tables 4.3-4.4), Sec. 4.3 ANOVA (Table 4.9) and Sec. 4.4
# robust design (Table 4.12 and the verification runs), checked on the
# tables the broker stores. The report's sigmas are 3-6 % low (its running
# variance is biased, docs/ANALYSIS.md), hence the wider sigma bounds.
. "$(dirname "$0")/worker_lib.inc"

command -v jq >/dev/null 2>&1 || { echo "1..0 # SKIP jq is not installed (scripts/install-deps installs it)"; exit 0; }
t_start_broker rep || { t_fail "the broker starts"; t_done; exit 1; }
t_ok "the broker starts"
t_start_workers rep 2

# within A B TOL: |A - B| <= TOL
within() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a + 0 == a && d <= t) }'; }
stat_of() { # ID RESPONSE FIELD
    t_client --json results "$1" | jq -r --arg r "$2" --arg f "$3" \
        '[.tables | .. | objects | select(.kind? == "stats" and .name? == $r)][0][$f]'
}

id=$(t_submit conf/studies/sec41_oa1.json)
t_wait "$id"
t_check "Sec. 4.1 L27 is done" [ "$(t_state "$id")" = done ]
m=$(stat_of "$id" latitude mean); s=$(stat_of "$id" latitude sd)
t_check "Sec. 4.1 L27 mean latitude $m within 0.01 deg of Table 4.3's 33.582" within "$m" 33.582 0.01
t_check "Sec. 4.1 L27 sigma $s within 6 % of Table 4.3's 0.813" within "$s" 0.813 0.049
m=$(stat_of "$id" longitude mean)
t_check "Sec. 4.1 L27 mean longitude $m within 0.01 deg of -106.650" within "$m" -106.650 0.01
# rows through the broker equal the same rows flown in one process
t_client results "$id" --csv >"$T_DIR/oa1.csv"
t_check "27 rows stored" [ "$(tail -n +2 "$T_DIR/oa1.csv" | wc -l)" -eq 27 ]
hdr=$(head -n 1 "$T_DIR/oa1.csv")
latcol=$(echo "$hdr" | tr , '\n' | grep -nx latitude | cut -d: -f1)
row1=$(sed -n 2p "$T_DIR/oa1.csv")
sets=""
for name in pos_x pos_y pos_z vel_x vel_y vel_z mass density drag; do
    c=$(echo "$hdr" | tr , '\n' | grep -nx "in.$name" | cut -d: -f1)
    sets="$sets --set $name=$(echo "$row1" | cut -d, -f"$c")"
done
# shellcheck disable=SC2086
alone=$("$TSIMOA_BIN/tsimoa" fly --set latitude=43.0 --set velocity=9000 --set flight_path=-5.8 --json 2>/dev/null | jq -r .latitude)
t_check "the nominal Sec. 4.1 flight flies alone ($alone)" within "$alone" 33.6294 0.001
# shellcheck disable=SC2086
one=$("$TSIMOA_BIN/tsimoa" fly $sets --json | jq -r '.latitude')
got=$(echo "$row1" | cut -d, -f"$latcol")
t_check "row 0 through the broker ($got) equals the same inputs flown by tsimoa fly ($one)" \
    within "$got" "$one" 1e-9

id=$(t_submit conf/studies/sec43_anova.json)
t_wait "$id"
m=$(stat_of "$id" latitude mean); s=$(stat_of "$id" latitude sd)
t_check "Sec. 4.3 mean latitude $m within 0.01 of 33.59" within "$m" 33.59 0.01
t_check "Sec. 4.3 sigma $s within 0.005 of 0.227" within "$s" 0.227 0.005
t_client --json results "$id" | jq -r '.tables | .. | objects | select(.kind? == "anova") | .factors[] |
    select(.pooled | not) | "\(.name) \(.pct)"' >"$T_DIR/anova"
t_check "seven unpooled factors" [ "$(wc -l <"$T_DIR/anova")" -eq 7 ]
while read -r name pct; do
    case "$name" in
    density) ref=49.14 ;; mass) ref=9.00 ;; drag) ref=1.31 ;; velocity) ref=24.80 ;;
    flight_path) ref=3.82 ;; altitude) ref=4.10 ;; latitude) ref=4.80 ;; *) ref=999 ;;
    esac
    t_check "Table 4.9 share of $name: $pct within 3 points of $ref" within "$pct" "$ref" 3
done <"$T_DIR/anova"
order=$(sort -k2,2gr "$T_DIR/anova" | awk '{print $1}' | tr '\n' ' ')
t_check "factors in Table 4.9's order ($order)" \
    [ "$order" = "density velocity mass latitude altitude flight_path drag " ]

# the README's interaction example: density x velocity on columns 3 and 4
id=$(t_submit conf/examples/interactions_l27.json)
t_wait "$id"
t_client --json results "$id" | jq -r '.tables | .. | objects | select(.kind? == "anova") | .factors[] |
    select(.name == "density x velocity") | "\(.dof) \(.pct)"' >"$T_DIR/inter"
t_check "the interaction example has a density x velocity row of 4 degrees of freedom ($(cat "$T_DIR/inter"))" \
    [ "$(cut -d' ' -f1 "$T_DIR/inter")" = 4 ]

id=$(t_submit conf/studies/sec44_robust.json)
t_wait "$id"
t_client --json results "$id" | jq -r '[.tables | .. | objects | select(.kind? == "robust" and .response? == "latitude")][0] |
    .rows[0:2][] | "\(.row) \(.mean) \(.sn[0])"' >"$T_DIR/robust"
while read -r row mean sn; do
    case "$row" in 1) rm_=33.572; rs=11.78 ;; 2) rm_=33.692; rs=13.16 ;; *) continue ;; esac
    t_check "Table 4.12 row $row mean $mean within 0.005 of $rm_" within "$mean" "$rm_" 0.005
    t_check "Table 4.12 row $row SN(33.7) $sn within 0.2 dB of $rs" within "$sn" "$rs" 0.2
done <"$T_DIR/robust"
t_check "two Table 4.12 rows read" [ "$(wc -l <"$T_DIR/robust")" -eq 2 ]
t_client --json list | jq -r --arg p "$id" '.[] | select(.parent? == $p) | "\(.id) \(.name)"' >"$T_DIR/kids"
for k in verify1:33.6998 verify2:34.12 verify3:33.70; do
    cid=$(grep -- "-${k%%:*}\$" "$T_DIR/kids" | cut -d' ' -f1)
    m=$(stat_of "$cid" latitude mean)
    t_check "Sec. 4.4 ${k%%:*} mean latitude $m within 0.01 of ${k#*:}" within "$m" "${k#*:}" 0.01
done
t_done
