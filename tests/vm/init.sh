#!/bin/sh
# /init of the VM suite (busybox sh, PID 1).  Loads the CAN modules, makes
# vcan0 (classic) and vcan1 (mtu 72: CAN FD), starts vibd on them and runs
# the scenarios of docs/can.md "VM tests".  It judges nothing itself: it
# prints what happened (VMTEST lines, "VMTEST scenario-N ran: DATA..." once a
# scenario's data are out; vibctl JSON, logs and counters as gzip+base64
# between VMDATA-BEGIN/VMDATA-END markers) and powers off;
# tests/vm/check.py on the host decides.  A step that cannot be done prints
# "VMTEST error ..." and the VM powers off at once.
export PATH=/opt/bin:/bin
# This busybox runs its own applets before PATH (its "ip" has no statistics, no
# JSON): iproute2 is called as /opt/bin/ip.
export LD_LIBRARY_PATH=/lib/x86_64-linux-gnu
export HOME=/root
umask 022

mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
mount -t tmpfs tmp /tmp

say() { echo "VMTEST $*"; }
finish() {
    if [ -n "${VIBD:-}" ]; then
        kill "$VIBD" 2>/dev/null
        wait "$VIBD"
        say "vibd exit rc=$?"
    fi
    [ -f /tmp/vibd.log ] && dump vibd_log /tmp/vibd.log
    say "end uptime=$(cut -d' ' -f1 /proc/uptime)"
    sync
    poweroff -f
    sleep 5
}
die() { say "error $*"; finish; }
dump() {  # NAME FILE: the file, gzip+base64, between markers
    echo "VMDATA-BEGIN $1"
    gzip -c "$2" | base64
    echo "VMDATA-END $1"
}
snap() {  # NAME: vibctl status (JSON) as NAME
    vibctl --timeout 3000 --format json status >/tmp/snap.json 2>/tmp/snap.err ||
        cat /tmp/snap.err >>/tmp/snap.json
    dump "$1" /tmp/snap.json
}
hist() {  # NAME CHANNEL
    vibctl --timeout 3000 --format json history "$2" -n 64 >/tmp/hist.json 2>/tmp/hist.err ||
        cat /tmp/hist.err >>/tmp/hist.json
    dump "$1" /tmp/hist.json
}
field() {  # SOURCE KEY: a source's status value (vibctl csv)
    vibctl --timeout 2000 --format csv status 2>/dev/null | awk -F, -v n="$1" -v f="$2" '
        $1 ~ /^sources\[[0-9]+\]\.name$/ && $2 == n { split($1, a, "."); p = a[1] }
        { v[$1] = $2 }
        END { if (p != "") print v[p "." f] }'
}
wait_field() {  # SOURCE KEY VALUE TRIES: poll every 0.2 s; 0 when it got there
    i=0
    while [ "$(field "$1" "$2")" != "$3" ]; do
        i=$((i + 1))
        [ "$i" -ge "$4" ] && return 1
        sleep 0.2
    done
    return 0
}

say "boot uptime=$(cut -d' ' -f1 /proc/uptime) kernel=$(uname -r)"
. /data/expect

for m in $(cat /modules/order); do
    insmod "/modules/$m" || die "insmod $m failed"
done
/opt/bin/ip link set lo up || die "ip link set lo up"
/opt/bin/ip link add dev vcan0 type vcan || die "ip link add vcan0 type vcan"
/opt/bin/ip link add dev vcan1 type vcan || die "ip link add vcan1 type vcan"
/opt/bin/ip link set vcan1 mtu 72 || die "ip link set vcan1 mtu 72 (CAN FD)"
/opt/bin/ip link set vcan0 up && /opt/bin/ip link set vcan1 up || die "ip link set up"
say "modules $(tr '\n' ' ' </modules/order)"

cd /tmp || die "cd /tmp"
vibd -c /data/vibd.conf >/tmp/vibd.log 2>&1 &
VIBD=$!
wait_field can0 state running 50 && wait_field can1 state running 50 ||
    die "vibd did not open vcan0 and vcan1 within 10 s: $(tail -n 5 /tmp/vibd.log)"
say "vibd up uptime=$(cut -d' ' -f1 /proc/uptime)"

# ---- phase A: scenarios 1 2 3 4 5, and the live side of 7 ------------------
mkdir -p /tmp/s7
(cd /tmp/s7 && exec candump -l vcan0,181:C00007FF) >/tmp/candump.out 2>&1 &
CANDUMP=$!
sleep 0.3
kill -0 "$CANDUMP" 2>/dev/null || die "candump -l did not start: $(cat /tmp/candump.out)"
/opt/bin/ip -s -j link show vcan0 >/tmp/link_a0.json
while read -r name args; do
    # shellcheck disable=SC2086
    (cangen vcan0 $args; echo $? >"/tmp/flood_$name.rc") >"/tmp/flood_$name.out" 2>&1 &
done </data/floods
t0=$(cut -d' ' -f1 /proc/uptime)
canplayer -I /data/phase_a.log
rc=$?
t1=$(cut -d' ' -f1 /proc/uptime)
say "phase-a canplayer rc=$rc from=$t0 to=$t1"
i=0
while [ "$(ls /tmp/flood_*.rc 2>/dev/null | wc -l)" -lt "$(wc -l </data/floods)" ]; do
    i=$((i + 1))
    [ "$i" -ge 100 ] && break
    sleep 0.1
done
for f in /tmp/flood_*.rc; do
    n=${f#/tmp/flood_}
    say "flood ${n%.rc} rc=$(cat "$f") $(tr '\n' ' ' <"/tmp/flood_${n%.rc}.out" | cut -c1-200)"
done
wait_field can0 frames "$EXPECT_VCAN0" 50 || say "note can0 frames=$(field can0 frames) expected=$EXPECT_VCAN0 after 10 s"
wait_field can1 frames "$EXPECT_VCAN1" 25 || say "note can1 frames=$(field can1 frames) expected=$EXPECT_VCAN1 after 5 s"
sleep 0.3
kill -INT "$CANDUMP"
wait "$CANDUMP"
/opt/bin/ip -s -j link show vcan0 >/tmp/link_a1.json
snap status_a
for ch in tones fdtones drops sigbe sigle; do
    hist "hist_a_$ch" "$ch"
done
dump link_a0 /tmp/link_a0.json
dump link_a1 /tmp/link_a1.json
log=$(ls /tmp/s7/candump-*.log 2>/dev/null | head -n 1)
if [ -n "$log" ]; then
    say "candump log $(basename "$log") lines=$(wc -l <"$log")"
    dump candump_log "$log"
else
    say "error candump -l wrote no log: $(cat /tmp/candump.out)"
fi
say "scenario-1 ran: status_a hist_a_tones"
say "scenario-2 ran: status_a hist_a_fdtones"
say "scenario-3 ran: status_a hist_a_sigbe hist_a_sigle"
say "scenario-4 ran: status_a hist_a_drops"
say "scenario-5 ran: status_a link_a0 link_a1 flood results"
[ -n "$log" ] && say "scenario-7 ran: candump_log hist_a_tones (the replay runs on the host)"
say "phase-a done uptime=$(cut -d' ' -f1 /proc/uptime)"

# ---- phase B: scenario 6 (vcan0 goes down and comes back) ------------------
canplayer -I /data/phase_bfd.log >/tmp/bfd.out 2>&1 &
BFD=$!
canplayer -I /data/phase_b1.log
say "phase-b1 canplayer rc=$?"
sleep 0.3
snap status_b0
/opt/bin/ip link set vcan0 down || die "ip link set vcan0 down"
say "vcan0 down uptime=$(cut -d' ' -f1 /proc/uptime)"
sleep 0.4
snap status_b1
sleep 0.8
snap status_b2
/opt/bin/ip link set vcan0 up || die "ip link set vcan0 up"
t0=$(cut -d' ' -f1 /proc/uptime)
if wait_field can0 state running 50; then
    say "vcan0 up reopened from=$t0 to=$(cut -d' ' -f1 /proc/uptime)"
else
    say "vcan0 up not-reopened from=$t0 state=$(field can0 state)"
fi
canplayer -I /data/phase_b2.log
say "phase-b2 canplayer rc=$?"
sleep 0.5
snap status_b3
hist hist_b_tones tones
if kill -0 "$BFD" 2>/dev/null; then   # its log outlasts phase B: vcan1 ran throughout
    kill "$BFD"
    say "phase-bfd canplayer ran throughout"
else
    wait "$BFD"
    say "phase-bfd canplayer ended early rc=$? $(tr '\n' ' ' </tmp/bfd.out | cut -c1-200)"
fi
say "scenario-6 ran: status_b0 status_b1 status_b2 status_b3 hist_b_tones"
say "phase-b done uptime=$(cut -d' ' -f1 /proc/uptime)"
kill -0 "$VIBD" 2>/dev/null && say "vibd alive" || say "vibd dead"
finish
