#!/bin/sh
# export.sh - a study's rows out of a real broker, streamed page by page
# (the broker pages at 700 rows here, so 5000 rows take eight pages):
# `results --csv` (every row once, in order; numbers that read back as
# the very doubles SQLite got in binary), --columns, --varying,
# `results --json --rows` (a valid document with the same numbers), and
# `export --sqlite` (a table per study, typed, indexed by row, readable by
# sqlite3 and Python's sqlite3 and, where it is installed, pandas).
. "$(dirname "$0")/worker_lib.inc"

n=5000
t_start_broker ex --set max_rows_per_job=700 --set first_rows_per_job=100 --set min_rows_per_job=50
t_need "$T_CLIENTS" "the broker is up"
t_start_workers ex 2
t_spec_mc "$T_DIR/mc.json" it-export "$n" 17
id=$(t_submit "$T_DIR/mc.json")
t_need "$id" "the study is accepted"
t_wait "$id"
t_check "the study is done" [ "$(t_state "$id")" = done ]

t_client results "$id" --csv >"$T_DIR/all.csv"
t_check "results --csv exits 0" [ $? -eq 0 ]
t_check "a header and $n rows" [ "$(wc -l <"$T_DIR/all.csv")" -eq $((n + 1)) ]
t_check "rows 0..$((n - 1)) once each, in order" \
    [ "$(tail -n +2 "$T_DIR/all.csv" | cut -d, -f1 | awk '$1 != NR - 1 { bad = 1 } END { print bad + 0 }')" = 0 ]
t_check "the header: row, status, reason, in.NAME inputs, outputs" \
    grep -q '^row,status,reason,in\.longitude,.*,in\.velocity,.*,in\.mass,.*,latitude,' "$T_DIR/all.csv"
t_check "no number printed with 17 digits where fewer read back (0.1, not 0.10000000000000001)" \
    [ "$(grep -c '0000000000000[0-9]' "$T_DIR/all.csv")" -eq 0 ]

t_client export "$id" --sqlite "$T_DIR/out.db"
t_check "export --sqlite exits 0" [ $? -eq 0 ]
t_check "sqlite3 reads $n rows from study_$id" \
    [ "$(sqlite3 "$T_DIR/out.db" "SELECT count(*) FROM study_$id")" = "$n" ]
t_check "row is the INTEGER PRIMARY KEY, inputs and outputs REAL" \
    [ "$(sqlite3 "$T_DIR/out.db" "SELECT name || ':' || type || ':' || pk FROM pragma_table_info('study_$id') WHERE name IN ('row', 'in.mass', 'latitude') ORDER BY cid" | tr '\n' ' ')" = "row:INTEGER:1 in.mass:REAL:0 latitude:REAL:0 " ]
t_check "the studies table names the table and holds the analysis" \
    [ "$(sqlite3 "$T_DIR/out.db" "SELECT rows_table, state, rows_done, tables IS NOT NULL FROM studies WHERE id=$id")" = "study_$id|done|$n|1" ]

# the CSV's text and the binary doubles in SQLite agree bit for bit
cat >"$T_DIR/cmp.py" <<'PY'
import csv, json, sqlite3, struct, sys
db, table, csvf, jsonf = sys.argv[1:5]
con = sqlite3.connect(db)
cur = con.execute("SELECT * FROM %s ORDER BY row" % table)
names = [d[0] for d in cur.description]
rows = cur.fetchall()
bits = lambda x: struct.pack("<d", float(x)) if x is not None else None
with open(csvf) as f:
    r = list(csv.reader(f))
head, body = r[0], r[1:]
conv = {h: i for i, h in enumerate(head)}
bad = 0
for dbrow, crow in zip(rows, body):
    for k, name in enumerate(names):
        if name in ("status", "reason"):
            continue
        v = dbrow[k]
        t = crow[conv[name]]
        if name == "row":
            bad += int(t) != v
        elif (float(t) if t != "" else None) is None:
            bad += v is not None
        else:
            bad += bits(t) != bits(v)
doc = json.load(open(jsonf))
jbad = 0
for dbrow, jrow in zip(rows, doc["rows"]):
    d = dict(zip(names, dbrow))
    jbad += jrow["row"] != d["row"]
    for k, v in jrow["outputs"].items():
        jbad += bits(v) != bits(d[k])
    for k, v in jrow["inputs"].items():
        jbad += bits(v) != bits(d["in." + k])
print(len(rows), len(body), bad, len(doc["rows"]), jbad, doc["study"]["state"])
PY
t_client results "$id" --json --rows >"$T_DIR/all.json"
t_check "results --json --rows exits 0" [ $? -eq 0 ]
python3 "$T_DIR/cmp.py" "$T_DIR/out.db" "study_$id" "$T_DIR/all.csv" "$T_DIR/all.json" >"$T_DIR/cmp.out" 2>&1
t_check "CSV, JSON and SQLite hold the same $n rows, every number the same bits" \
    [ "$(cat "$T_DIR/cmp.out")" = "$n $n 0 $n 0 done" ]
t_check "the JSON document parses with its tables" python3 -c \
    "import json,sys; d = json.load(open(sys.argv[1])); sys.exit(not d['tables'])" "$T_DIR/all.json"

py=""
for p in python3 /usr/bin/python3; do
    "$p" -c 'import pandas' 2>/dev/null && { py=$p; break; }
done
if [ -n "$py" ]; then
    t_check "pandas.read_sql reads the table" "$py" -c "import pandas, sqlite3, sys
df = pandas.read_sql('SELECT * FROM study_$id', sqlite3.connect(sys.argv[1]), index_col='row')
sys.exit(not (len(df) == $n and 'latitude' in df.columns))" "$T_DIR/out.db"
else
    t_diag "pandas is not installed: its read_sql is not tried (Python's sqlite3 read the file above)"
fi

t_client export "$id" --sqlite "$T_DIR/out.db"
t_check "exporting again replaces the table (still $n rows, one study line)" \
    [ "$(sqlite3 "$T_DIR/out.db" "SELECT count(*) FROM study_$id") $(sqlite3 "$T_DIR/out.db" 'SELECT count(*) FROM studies')" = "$n 1" ]

t_client results "$id" --csv --columns latitude,mass,row >"$T_DIR/cols.csv"
t_check "--columns picks and orders (an input by its bare name)" \
    [ "$(head -n 1 "$T_DIR/cols.csv")" = "latitude,in.mass,row" ]
t_check "--columns: the same values as the full CSV" [ "$(cut -d, -f3 "$T_DIR/cols.csv" | tail -n 1)" = "$((n - 1))" ]
t_client results "$id" --csv --columns mass,row,in.mass >"$T_DIR/twice.csv" 2>"$T_DIR/err"
rc=$?
t_check "--columns naming a column twice exits 2 (exit $rc), naming it" \
    sh -c "[ $rc -eq 2 ] && grep -q 'names the column in.mass twice' '$T_DIR/err'"
t_client export "$id" --sqlite "$T_DIR/twice.db" --columns latitude,latitude 2>"$T_DIR/err"
rc=$?
t_check "the same for export --sqlite (exit $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q 'names the column latitude twice' '$T_DIR/err'"
t_client results "$id" --csv --columns latitude,nope >/dev/null 2>"$T_DIR/err"
rc=$?
t_check "--columns with an unknown name exits 2 (got $rc)" [ $rc -eq 2 ]
t_check "... naming it and the columns there are" grep -q "no column 'nope' (its columns: row, status" "$T_DIR/err"

t_client results "$id" --csv --varying >"$T_DIR/vary.csv"
t_check "--varying keeps the dispersed inputs" \
    grep -q '^row,status,reason,in\.longitude,in\.latitude,in\.altitude,in\.velocity,in\.flight_path,in\.azimuth,in\.mass,in\.density,in\.drag,latitude,' "$T_DIR/vary.csv"
t_check "--varying drops the nominal ones (pos_x, ref_area, dt, ...)" \
    [ "$(head -n 1 "$T_DIR/vary.csv" | tr ',' '\n' | grep -c '^in\.')" -eq 9 ]
t_check "--varying: the same rows" [ "$(wc -l <"$T_DIR/vary.csv")" -eq $((n + 1)) ]
t_client export "$id" --sqlite "$T_DIR/vary.db" --varying
t_check "export --varying: input columns only for the dispersed inputs" \
    [ "$(sqlite3 "$T_DIR/vary.db" "SELECT count(*) FROM pragma_table_info('study_$id') WHERE name LIKE 'in.%'")" = 9 ]

t_client results "$id" --varying >/dev/null 2>"$T_DIR/err"
t_check "--varying without --csv or --json --rows is refused (exit 2)" [ $? -eq 2 ]
t_client export "$id" >/dev/null 2>&1
t_check "export without --sqlite is refused (exit 2)" [ $? -eq 2 ]
t_client export "$id" --parquet "$T_DIR/x.parquet" 2>"$T_DIR/err"
rc=$?
t_check "export --parquet is refused (exit $rc), naming --sqlite and a conversion" \
    sh -c "[ $rc -eq 2 ] && grep -q 'no Parquet writer' '$T_DIR/err' && grep -q 'tsimoa export $id --sqlite study_$id.db' '$T_DIR/err' &&
           grep -q to_parquet '$T_DIR/err' && [ ! -e '$T_DIR/x.parquet' ]"
t_client export "$id" --sqlite "$T_DIR/no/such/dir/x.db" 2>"$T_DIR/err"
rc=$?
t_check "export to a path that cannot be opened exits 2 with the path (exit $rc)" \
    sh -c "[ $rc -eq 2 ] && grep -q 'no/such/dir/x.db' '$T_DIR/err'"
# '-' is not standard output for SQLite: refused before any file is made;
# ./- is a file named '-'
(cd "$T_DIR" && t_client export "$id" --sqlite - >"$T_DIR/dash.out" 2>"$T_DIR/err")
rc=$?
t_diag "export --sqlite -: exit $rc: $(head -n 1 "$T_DIR/err")"
t_check "export --sqlite - is refused (exit $rc), naming standard output, a file name and ./-" \
    sh -c "[ $rc -eq 2 ] && grep -q 'cannot write a database to standard output' '$T_DIR/err' &&
           grep -q -- '--sqlite study_$id.db' '$T_DIR/err' && grep -q '\./-' '$T_DIR/err'"
t_check "... and writes nothing: no file '-', nothing on stdout" \
    sh -c "[ ! -e '$T_DIR/-' ] && [ ! -s '$T_DIR/dash.out' ]"
(cd "$T_DIR" && t_client export "$id" --sqlite ./-)
t_check "export --sqlite ./- writes the file named '-'" \
    [ "$(sqlite3 "$T_DIR/-" "SELECT count(*) FROM study_$id")" = "$n" ]
t_client export 987654 --sqlite "$T_DIR/unknown.db" 2>"$T_DIR/err"
t_check "export of an unknown study exits 1" [ $? -eq 1 ]
t_check "and leaves no file where there was none" [ ! -e "$T_DIR/unknown.db" ]
t_done
