#!/bin/sh
# client_concurrent.sh - three clients submitting and polling at once:
# each gets its own study id, sees its own study through to done, and the
# list holds all three.
. "$(dirname "$0")/worker_lib.inc"

t_start_broker cc
t_check "the broker is up" [ -n "$T_CLIENTS" ]
t_start_workers cc 2
for k in 1 2 3; do
    t_spec_mc "$T_DIR/mc$k.json" "it-concurrent-$k" 3000 "$k" 0.2
done
for k in 1 2 3; do
    (
        id=$(t_submit "$T_DIR/mc$k.json")
        echo "$id" >"$T_DIR/id$k"
        polls=0
        while :; do
            st=$(t_state "$id")
            polls=$((polls + 1))
            case "$st" in done | failed | cancelled | '') break ;; esac
            t_client list >/dev/null || break
            sleep 0.05
        done
        echo "$st $polls" >"$T_DIR/end$k"
        t_client results "$id" --csv | tail -n +2 | wc -l >"$T_DIR/n$k"
    ) &
    eval "pid$k=\$!"
done
for k in 1 2 3; do
    eval "wait \$pid$k"
done
for k in 1 2 3; do
    t_need "$(cat "$T_DIR/id$k")" "client $k got a study id (see the broker log)"
    read -r st polls <"$T_DIR/end$k"
    t_check "client $k: its study $(cat "$T_DIR/id$k") ends done after $polls polls (got '$st')" [ "$st" = done ]
    t_check "client $k: 3000 rows" [ "$(cat "$T_DIR/n$k")" -eq 3000 ]
done
ids=$(cat "$T_DIR/id1" "$T_DIR/id2" "$T_DIR/id3" | sort -u | wc -l)
t_check "three different study ids" [ "$ids" -eq 3 ]
t_check "list shows three done studies" [ "$(t_client list | awk '$2 == "done"' | wc -l)" -eq 3 ]
t_done
