#!/usr/bin/python3
"""Builds the VM suite's initramfs (cpio newc, written here: no root, no
cpio tool) from the installed packages and the project's build:

  /bin/busybox + a link per applet   busybox-static
  /opt/bin/vibd vibctl vibsend       BUILD/ (the build under test)
  /opt/bin/cansend cangen canplayer candump   can-utils
  /opt/bin/ip                        iproute2 (busybox's ip has no vcan)
  /lib/x86_64-linux-gnu/*, /lib64/ld-linux-x86-64.so.2   what ldd lists for each
  /modules/*.ko, /modules/order      can, can-raw, vcan and their modules.dep
                                     dependencies (can-dev), decompressed if .ko.xz/.zst/.gz
  /init                              tests/vm/init.sh
  /data/*                            test logs, WAV, vibd.conf (tests/vm/signals.py)

Usage: build_image.py BUILD OUT_DIR  -> OUT_DIR/initramfs.cpio, prints the
kernel to boot.  A missing piece exits 3 with the Debian package that
provides it (tests/vm/run_vm.py turns that into a failed stage)."""
import gzip
import lzma
import os
import re
import shutil
import stat
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import signals  # noqa: E402

MODULES = ["can", "can-raw", "vcan"]          # + dependencies from modules.dep
CAN_UTILS = ["cansend", "cangen", "canplayer", "candump"]


class Missing(Exception):
    """Something the suite needs is not installed: names the package."""


def find_kernel():
    """(vmlinuz, modules dir): VM_KERNEL if set, else the newest
    /boot/vmlinuz-*-amd64 whose /lib/modules/VERSION exists."""
    want = os.environ.get("VM_KERNEL")
    cands = [want] if want else sorted(
        (os.path.join("/boot", f) for f in os.listdir("/boot")
         if re.fullmatch(r"vmlinuz-.*-amd64", f)), reverse=True) if os.path.isdir("/boot") else []
    for k in cands:
        ver = os.path.basename(k)[len("vmlinuz-"):]
        mod = os.path.join("/lib/modules", ver)
        if os.path.isfile(k) and os.path.isdir(mod):
            if not os.access(k, os.R_OK):
                raise Missing(f"{k} is not readable by this user (linux-image-amd64 installs it "
                              "0600 on some systems: chmod a+r it)")
            return k, mod
    if want:
        raise Missing(f"VM_KERNEL={want}: no such kernel, or no /lib/modules/VERSION for it "
                      "(Debian package linux-image-amd64)")
    raise Missing("no kernel /boot/vmlinuz-*-amd64 with its /lib/modules/VERSION "
                  "(Debian package linux-image-amd64)")


class Cpio:
    """A newc archive written in order; parents are made on first use."""

    def __init__(self, path):
        self.f = open(path, "wb")
        self.ino = 1
        self.dirs = set()

    def _entry(self, name, mode, data=b"", rdev=(0, 0)):
        name_b = name.encode() + b"\0"
        hdr = "070701" + "".join(f"{v:08X}" for v in (
            self.ino, mode, 0, 0, 2 if stat.S_ISDIR(mode) else 1, 0, len(data), 0, 0,
            rdev[0], rdev[1], len(name_b), 0))
        self.ino += 1
        self.f.write(hdr.encode() + name_b)
        self.f.write(b"\0" * ((-(110 + len(name_b))) % 4))
        self.f.write(data)
        self.f.write(b"\0" * ((-len(data)) % 4))

    def mkdir(self, path):
        path = path.strip("/")
        if not path or path in self.dirs:
            return
        self.mkdir(os.path.dirname(path))
        self.dirs.add(path)
        self._entry(path, stat.S_IFDIR | 0o755)

    def file(self, path, data, mode=0o644):
        path = path.strip("/")
        self.mkdir(os.path.dirname(path))
        self._entry(path, stat.S_IFREG | mode, data)

    def symlink(self, path, target):
        path = path.strip("/")
        self.mkdir(os.path.dirname(path))
        self._entry(path, stat.S_IFLNK | 0o777, target.encode())

    def chardev(self, path, major, minor):
        path = path.strip("/")
        self.mkdir(os.path.dirname(path))
        self._entry(path, stat.S_IFCHR | 0o600, rdev=(major, minor))

    def close(self):
        self._entry("TRAILER!!!", 0)
        self.f.close()


def which(cmd, package):
    for d in ("/usr/bin", "/usr/sbin", "/bin", "/sbin"):
        p = os.path.join(d, cmd)
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    p = shutil.which(cmd)
    if not p:
        raise Missing(f"{cmd} not found (Debian package {package})")
    return p


def ldd(binary):
    """Paths of the shared libraries binary needs (the loader included)."""
    out = subprocess.run(["ldd", binary], capture_output=True, text=True)
    if "not a dynamic executable" in out.stdout + out.stderr:
        return []
    if out.returncode:
        raise Missing(f"ldd {binary}: {out.stderr.strip()}")
    libs = []
    for line in out.stdout.splitlines():
        line = line.strip()
        if "=> not found" in line:
            raise Missing(f"{binary}: {line} (a library is not installed)")
        m = re.match(r"\S+ => (/\S+)", line) or re.match(r"(/\S+) \(0x", line)
        if m:
            libs.append(m.group(1))
    return libs


def read_module(path):
    with open(path, "rb") as f:
        data = f.read()
    if path.endswith(".xz"):
        return lzma.decompress(data)
    if path.endswith(".gz"):
        return gzip.decompress(data)
    if path.endswith(".zst"):
        out = subprocess.run(["zstd", "-dc", path], capture_output=True)
        if out.returncode:
            raise Missing(f"{path}: zstd -d failed (Debian package zstd)")
        return out.stdout
    return data


def module_order(moddir):
    """Module files for MODULES, dependencies first (modules.dep)."""
    dep_path = os.path.join(moddir, "modules.dep")
    if not os.path.isfile(dep_path):
        raise Missing(f"{dep_path} missing (Debian package linux-image-amd64, or run depmod)")
    deps = {}
    with open(dep_path) as f:
        for line in f:
            mod, _, rest = line.partition(":")
            deps[mod.strip()] = rest.split()

    def base(p):
        return re.sub(r"\.ko(\.(xz|gz|zst))?$", "", os.path.basename(p)).replace("_", "-")

    by_name = {base(m): m for m in deps}
    order = []

    def visit(m):
        if m in order:
            return
        for d in deps.get(m, []):
            visit(d)
        order.append(m)

    for name in MODULES:
        if name not in by_name:
            raise Missing(f"kernel module {name} not in {dep_path} (this kernel has no CAN "
                          "modules; Debian package linux-image-amd64 has them)")
        visit(by_name[name])
    return [os.path.join(moddir, m) for m in order]


def build(build_dir, out_dir):
    kernel, moddir = find_kernel()
    busybox = "/bin/busybox"
    if not os.path.isfile(busybox):
        raise Missing("/bin/busybox not found (Debian package busybox-static)")
    if ldd(busybox):
        raise Missing("/bin/busybox is dynamically linked (Debian package busybox-static "
                      "provides the static one)")
    ours = {}
    for prog in ("vibd", "vibctl", "vibsend"):
        p = os.path.join(build_dir, prog)
        if not os.path.isfile(p):
            raise Missing(f"{p} not built (make BUILD={build_dir} all)")
        ours[prog] = p
    for prog in CAN_UTILS:
        ours[prog] = which(prog, "can-utils")
    ours["ip"] = which("ip", "iproute2")
    os.makedirs(out_dir, exist_ok=True)
    img = os.path.join(out_dir, "initramfs.cpio")
    c = Cpio(img + ".tmp")
    for d in ("dev", "proc", "sys", "tmp", "run", "etc", "root", "usr/bin", "usr/sbin", "sbin"):
        c.mkdir(d)
    c.chardev("dev/console", 5, 1)
    c.chardev("dev/null", 1, 3)
    with open(busybox, "rb") as f:
        c.file("bin/busybox", f.read(), 0o755)
    applets = subprocess.run([busybox, "--list"], capture_output=True, text=True).stdout.split()
    for a in applets:
        if a not in ("busybox",) and a not in ours:
            c.symlink(f"bin/{a}", "busybox")
    libs = set()
    for name, p in ours.items():
        with open(p, "rb") as f:
            c.file(f"opt/bin/{name}", f.read(), 0o755)
        libs.update(ldd(p))
    for lib in sorted(libs):
        # Under the path ldd gave (the loader at /lib64/...), contents of the real file.
        with open(os.path.realpath(lib), "rb") as f:
            c.file(lib, f.read(), 0o755)
    names = []
    for m in module_order(moddir):
        name = re.sub(r"\.(xz|gz|zst)$", "", os.path.basename(m))
        c.file(f"modules/{name}", read_module(m))
        names.append(name)
    c.file("modules/order", ("\n".join(names) + "\n").encode())
    with open(os.path.join(HERE, "init.sh"), "rb") as f:
        c.file("init", f.read(), 0o755)
    b1, b2, bfd = signals.phase_b_logs()
    data = {
        "vibd.conf": signals.vm_config(),
        "phase_a.log": signals.phase_a_log(),
        "phase_b1.log": b1, "phase_b2.log": b2, "phase_bfd.log": bfd,
        "floods": "".join(f"{name} {' '.join(args)}\n" for name, args in signals.FLOODS),
        "expect": (f"EXPECT_VCAN0={signals.expected_phase_a()['vcan0']}\n"
                   f"EXPECT_VCAN1={signals.expected_phase_a()['vcan1']}\n"),
    }
    for name, text in data.items():
        c.file(f"data/{name}", text.encode())
    c.file("data/tone.wav", signals.wav_bytes())
    c.close()
    os.replace(img + ".tmp", img)
    return kernel, img


def main():
    if len(sys.argv) != 3:
        print("usage: build_image.py BUILD OUT_DIR", file=sys.stderr)
        return 2
    try:
        kernel, img = build(sys.argv[1], sys.argv[2])
    except Missing as e:
        print(f"vm: {e}", file=sys.stderr)
        return 3
    print(f"kernel {kernel}\ninitramfs {img} ({os.path.getsize(img) // 1024} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
