#!/bin/sh
# The main job (make run): vibd on a config in the background, `vibctl watch`
# on its PUB endpoint in the foreground until Ctrl-C or SECONDS; vibd is
# stopped with SIGTERM (and waited for) however watch ends.
# Usage: tools/run_demo.sh BUILD CONFIG [SECONDS]
set -u
build=$1
conf=$2
seconds=${3:-}
# The endpoints as the config states them (first value, comment cut off).
key() { sed -n "s/^[[:space:]]*$1[[:space:]]*=[[:space:]]*\([^[:space:];#]*\).*/\1/p" "$conf" | head -n 1; }
query=$(key query)
publish=$(key publish)

"$build/vibd" -c "$conf" &
pid=$!
stop() {
    kill -TERM "$pid" 2>/dev/null
    wait "$pid"
}
trap 'stop; exit 130' INT TERM HUP

# Wait until it answers queries (or has died: then its error is on stderr).
tries=0
until "$build/vibctl" -e "$query" --timeout 200 status >/dev/null 2>&1; do
    if ! kill -0 "$pid" 2>/dev/null || [ "$tries" -ge 25 ]; then
        echo "run_demo: vibd did not come up on $query" >&2
        stop
        exit 1
    fi
    tries=$((tries + 1))
done

if [ -n "$seconds" ]; then
    "$build/vibctl" watch --publish "$publish" --seconds "$seconds"
else
    "$build/vibctl" watch --publish "$publish"
fi
rc=$?
trap - INT TERM HUP
stop
exit "$rc"
