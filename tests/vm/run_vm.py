#!/usr/bin/python3
"""The VM suite: builds the initramfs (build_image.py), boots Debian's
kernel in qemu-system-x86_64 (KVM if /dev/kvm is usable, else TCG), reads
the console, and judges the seven scenarios (check.py), scenario 7's replay
running here on the host.

Usage: run_vm.py BUILD [WORK_DIR]
Prints one line per scenario, `VMTEST scenario-N PASS|FAIL|SKIP details`,
then `vm: P passed, F failed, S skipped` and the timings; exit 0 only if
none failed.  Missing qemu, kernel, busybox-static or can-utils fail the
whole stage with the package to install (scripts/deps.sh vm installs them).
The console is kept in WORK_DIR/console.log."""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import build_image  # noqa: E402
import check  # noqa: E402

QEMU_TIMEOUT_S = 150      # the VM's whole run; the suite must stay under 180 s
SCENARIOS = 7


def qemu_command(kernel, initrd):
    qemu = shutil.which("qemu-system-x86_64")
    if not qemu:
        raise build_image.Missing("qemu-system-x86_64 not found (Debian package qemu-system-x86)")
    kvm = os.access("/dev/kvm", os.R_OK | os.W_OK)
    return [qemu, "-nographic", "-no-reboot", "-m", "512", "-smp", "2",
            "-accel", "kvm" if kvm else "tcg", "-cpu", "max" if kvm else "qemu64",
            "-net", "none", "-kernel", kernel, "-initrd", initrd,
            "-append", "console=ttyS0 panic=-1 quiet loglevel=3"], kvm


def run_qemu(cmd, console_path):
    """Runs the VM; returns (lines, seconds, how it ended, seconds from the
    start of qemu to /init's first line).  VMTEST lines are echoed with the
    time they came (progress)."""
    began = time.monotonic()
    lines = []
    first = None
    with open(console_path, "w", errors="replace") as log:
        p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT)
        ended = "exited"
        try:
            os.set_blocking(p.stdout.fileno(), False)
            buf = b""
            while True:
                if time.monotonic() - began > QEMU_TIMEOUT_S:
                    ended = f"killed after {QEMU_TIMEOUT_S} s"
                    p.kill()
                    break
                try:
                    chunk = p.stdout.read()
                except BlockingIOError:
                    chunk = None
                if chunk:
                    buf += chunk
                    *done, buf = buf.split(b"\n")
                    for raw in done:
                        line = raw.decode(errors="replace").rstrip("\r")
                        lines.append(line)
                        log.write(line + "\n")
                        m = re.search(r"VMTEST .*", line)   # after terminal escapes
                        if m:
                            if first is None:
                                first = time.monotonic() - began
                            print(f"  [{time.monotonic() - began:6.1f} s] {m.group(0)}",
                                  flush=True)
                elif p.poll() is not None:
                    break
                else:
                    time.sleep(0.02)
            if buf:
                lines.append(buf.decode(errors="replace"))
                log.write(lines[-1] + "\n")
        finally:
            if p.poll() is None:
                p.kill()
            p.wait()
        if ended == "exited" and p.returncode:
            ended = f"qemu exit status {p.returncode}"
    return lines, time.monotonic() - began, ended, first


def main():
    if len(sys.argv) not in (2, 3):
        print("usage: run_vm.py BUILD [WORK_DIR]", file=sys.stderr)
        return 2
    build = os.path.abspath(sys.argv[1])
    work = sys.argv[2] if len(sys.argv) == 3 else os.path.join(build, "vm")
    os.makedirs(work, exist_ok=True)
    began = time.monotonic()
    try:
        kernel, img = build_image.build(build, work)
        cmd, kvm = qemu_command(kernel, img)
    except build_image.Missing as e:
        print(f"VMTEST setup FAIL {e}")
        print(f"vm: 0 passed, {SCENARIOS} failed, 0 skipped (not run: {e})")
        return 1
    built = time.monotonic() - began
    print(f"vm: image {img} ({os.path.getsize(img) // 1024} KiB) in {built:.1f} s; "
          f"booting {kernel} ({'kvm' if kvm else 'tcg, no KVM'})", flush=True)
    lines, vm_s, ended, boot_s = run_qemu(cmd, os.path.join(work, "console.log"))
    with tempfile.TemporaryDirectory(prefix="vibd-vm-") as tmp:
        results, notes = check.judge(lines, ended, build, tmp)
    total = time.monotonic() - began
    for r in results:
        print(f"VMTEST scenario-{r[0]} {r[1]} {r[2]}")
    for n in notes:
        print(f"vm: {n}")
    p = sum(r[1] == "PASS" for r in results)
    f = sum(r[1] == "FAIL" for r in results)
    s = sum(r[1] == "SKIP" for r in results)
    boot = f"{boot_s:.1f} s" if boot_s is not None else "never"
    print(f"vm: boot (qemu start to /init) {boot}, VM {vm_s:.1f} s ({ended}), image "
          f"{built:.1f} s, total {total:.1f} s; "
          f"console in {os.path.join(work, 'console.log')}")
    print(f"vm: {p} passed, {f} failed, {s} skipped")
    return 0 if f == 0 and p + s == SCENARIOS else 1


if __name__ == "__main__":
    sys.exit(main())
