#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""The shared libraries of the GPU bundle (scripts/gpu-bundle.sh): every library the given ELF
files load, found by ldd and copied under its soname into DEST, except glibc's (the files of
Debian's libc6 package, which every machine that runs the binaries has) and the libraries named
by --stub, which are replaced by generated stubs.

    gpu_bundle_libs.py --dest DIR [--stub PREFIX]... [--dlopen SONAME]... [--manifest FILE] ELF...

A stub is a shared library with the real one's soname, its symbol versions and exactly the
symbols the kept objects import from it (functions, and data objects of the real size), so that
the dynamic linker loads and relocates everything (the image module is opened with RTLD_NOW)
without the real library and its own dependencies. Calling any function of a stub prints the
library and the symbol and aborts. The bundle uses them for the format libraries Debian's
OpenImageIO links (FFmpeg, OpenCV, OpenVDB, ...) that the image module, which reads and writes
EXR and PNG alone (src/util/oiio/oiio_module.cpp), never calls.

--dlopen names a library a kept object loads at run time with dlopen, which ldd cannot see: it is
found through the dynamic linker's cache (ldconfig -p) and bundled with its dependencies.

Libraries already in DEST (put there beforehand, as the glvnd loaders are) are kept, and their
dependencies collected when they are given as ELF arguments too.

Exit 0 with DEST filled and one line per library on stdout; 1 with a message naming the file and
the cause when a library cannot be found, read or stubbed.
"""
import argparse
import functools
import os
import re
import shutil
import subprocess
import sys
import tempfile

ME = "gpu_bundle_libs.py"


def fail(msg):
    print(f"{ME}: {msg}", file=sys.stderr)
    sys.exit(1)


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        fail(f"{' '.join(cmd)} failed (exit {p.returncode}): {p.stderr.strip()[:500]}")
    return p.stdout


def glibc_sonames():
    """Basenames of the shared objects of Debian's libc6 package (libc.so.6, libm.so.6, ...)."""
    out = run(["dpkg-query", "-L", "libc6"])
    return {os.path.basename(p) for p in out.split() if re.search(r"\.so(\.[0-9]+)*$", p)}


def ldd(path):
    """{soname: resolved path} of everything the dynamic linker loads for `path`."""
    found = {}
    out = subprocess.run(["ldd", path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True).stdout
    for line in out.splitlines():
        m = re.match(r"\s*(\S+) => (.*?)(?: \(0x[0-9a-f]+\))?$", line)
        if not m:
            continue
        name, where = m.group(1), m.group(2).strip()
        if where == "not found":
            fail(f"{path}: ldd finds no {name}")
        found[name] = where
    return found


def needed(path):
    out = run(["readelf", "-d", "-W", path])
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out)


SYM = re.compile(r"^\s*\d+:\s+([0-9a-f]+)\s+(\d+|0x[0-9a-f]+)\s+(\w+)\s+(\w+)\s+(\w+)\s+(\S+)\s+(\S+)")


@functools.lru_cache(maxsize=None)
def dynsyms(path):
    """[(name, version or None, type, bind, ndx, size)] of the dynamic symbol table."""
    syms = []
    for line in run(["readelf", "--dyn-syms", "-W", path]).splitlines():
        m = SYM.match(line)
        if not m:
            continue
        _, size, typ, bind, _, ndx, full = m.groups()
        name, version = full, None
        if "@" in full:
            name, _, version = full.partition("@")
            version = version.lstrip("@")
        syms.append((name, version, typ, bind, ndx, int(size, 0)))
    return syms


@functools.lru_cache(maxsize=None)
def version_needs(path):
    """{version name: file} of the object's .gnu.version_r (which library each version is from)."""
    needs, current = {}, None
    for line in run(["readelf", "-V", "-W", path]).splitlines():
        m = re.search(r"Version: \d+\s+File: (\S+)\s+Cnt:", line)
        if m:
            current = m.group(1)
            continue
        m = re.search(r"Name: (\S+)\s+Flags:", line)
        if m and current:
            needs[m.group(1)] = current
    return needs


def from_cache(soname):
    """The path the dynamic linker's cache gives for `soname` (x86-64)."""
    ldconfig = shutil.which("ldconfig") or "/sbin/ldconfig"
    for line in run([ldconfig, "-p"]).splitlines():
        m = re.match(r"\s*(\S+) \((.*?)\) => (\S+)", line)
        if m and m.group(1) == soname and "x86-64" in m.group(2):
            return m.group(3)
    fail(f"{soname}: not in the dynamic linker's cache (ldconfig -p); is its package installed?")


def copy_closure(roots, dest, stubs, glibc):
    """Copies the closure of `roots` into dest; returns (kept objects, {stub soname: real path})."""
    where = {}
    for r in roots:
        where.update(ldd(r))
    kept, stubbed, copied = list(roots), {}, {}
    queue = list(roots)
    while queue:
        obj = queue.pop()
        for name in needed(obj):
            if name in glibc or name in copied or name in stubbed:
                continue
            path = where.get(name)
            if path is None:
                fail(f"{obj}: needs {name}, which ldd did not resolve for the roots")
            if any(name.startswith(p) for p in stubs):
                stubbed[name] = path
                continue
            target = os.path.join(dest, name)
            if not os.path.exists(target):  # a library put in DEST beforehand stays
                shutil.copy2(os.path.realpath(path), target)
                os.chmod(target, 0o755)
            copied[name] = path
            kept.append(target)
            queue.append(target)
    return kept, stubbed, copied


def defined_names(objs):
    """Names the objects define (a stub must not interpose on them)."""
    return {name for o in objs for name, _, _, bind, ndx, _ in dynsyms(o)
            if ndx != "UND" and bind in ("GLOBAL", "WEAK")}


def constructors_and_destructors(names):
    """The C++ constructors and destructors among the mangled names (X::X(...), X::~X())."""
    names = sorted(names)
    if not names:
        return set()
    out = subprocess.run(["c++filt"], input="\n".join(names) + "\n", stdout=subprocess.PIPE,
                         text=True, check=True).stdout.splitlines()
    found = set()
    for name, plain in zip(names, out):
        m = re.match(r"^(?:.*::)?([^:(<]+)(?:<.*>)?::(~?)([^:(<]+)\(", plain)
        if m and name.startswith("_Z") and m.group(1) == m.group(3):
            found.add(name)
    return found


def write_stub(soname, real, kept, kept_defined, dest, workdir):
    """Compiles the stub of `soname` (real library at `real`) for the imports of `kept`."""
    defined = {}
    for name, version, typ, bind, ndx, size in dynsyms(real):
        if ndx != "UND" and bind in ("GLOBAL", "WEAK") and typ in ("FUNC", "OBJECT", "IFUNC",
                                                                       "TLS", "NOTYPE"):
            defined.setdefault(name, (typ, size))
    wanted, versions = {}, set()
    for obj in kept:
        needs = version_needs(obj)
        versions |= {v for v, f in needs.items() if f == soname}
        for name, version, typ, bind, ndx, size in dynsyms(obj):
            if ndx != "UND" or bind != "GLOBAL":
                continue  # weak references may stay unresolved, and so they stay
            if version is not None and needs.get(version) != soname:
                continue
            if version is None and (name not in defined or name in kept_defined):
                continue  # from another library
            if name not in defined:
                fail(f"{obj}: imports {name}@{version} from {soname}, which {real} does not define")
            wanted[name] = version
    lines = ["#include <stdio.h>", "#include <stdlib.h>",
             "static void stub_called(const char* sym) {",
             f'  fprintf(stderr, "cuberelief GPU bundle: %s of {soname} called, but that library'
             f' was left out of the bundle (scripts/gpu-bundle.sh)\\n", sym);',
             "  abort();", "}"]
    script = {}
    structors = constructors_and_destructors(wanted)
    for i, (name, version) in enumerate(sorted(wanted.items())):
        typ, size = defined[name]
        if typ == "TLS":
            fail(f"{soname}: {name} is a thread-local variable, which a stub cannot provide")
        if typ == "OBJECT":
            lines.append(f'__attribute__((aligned(16))) char s{i}[{max(size, 1)}] __asm__("{name}");')
        elif name in structors:
            # Static objects of the library's classes in a kept library's initialisers (and
            # their destructors at exit): constructed and destroyed as nothing, never used.
            lines.append(f'void s{i}(void) __asm__("{name}");')
            lines.append(f'void s{i}(void) {{}}')
        else:
            lines.append(f'void s{i}(void) __asm__("{name}");')
            lines.append(f'void s{i}(void) {{ stub_called("{name}"); }}')
        script.setdefault(version, []).append(name)
    src = os.path.join(workdir, soname + ".c")
    with open(src, "w") as f:
        f.write("\n".join(lines) + "\n")
    cmd = ["gcc", "-shared", "-fPIC", "-O1", "-o", os.path.join(dest, soname),
           f"-Wl,-soname,{soname}", src]
    if versions or any(v for v in script if v):
        # Every version the kept objects name for this file, each symbol at the version it is
        # imported with (an unversioned import binds to the first node).
        vs = os.path.join(workdir, soname + ".map")
        nodes = sorted(versions | {v for v in script if v})
        plain = script.get(None, [])
        with open(vs, "w") as f:
            for j, v in enumerate(nodes):
                names = script.get(v, []) + (plain if j == 0 else [])
                body = "".join(f' "{n}";' for n in names)
                f.write(f"{v} {{ global:{body}" + (" local: *;" if j == len(nodes) - 1 else "") +
                        " };\n")
        cmd.append(f"-Wl,--version-script={vs}")
    run(cmd)
    return len(wanted)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dest", required=True, help="folder the libraries are copied into")
    ap.add_argument("--stub", action="append", default=[],
                    help="soname prefix of a library to replace by a stub (repeatable)")
    ap.add_argument("--dlopen", action="append", default=[],
                    help="soname of a library loaded at run time with dlopen (repeatable)")
    ap.add_argument("--manifest", help="also write the list of libraries here")
    ap.add_argument("elf", nargs="+", help="binaries and modules whose libraries are wanted")
    args = ap.parse_args()
    for e in args.elf:
        if not os.path.isfile(e):
            fail(f"{e}: no such file")
    os.makedirs(args.dest, exist_ok=True)
    roots, loaded = list(args.elf), {}
    for soname in args.dlopen:
        loaded[soname] = from_cache(soname)
        target = os.path.join(args.dest, soname)
        shutil.copy2(os.path.realpath(loaded[soname]), target)
        os.chmod(target, 0o755)
        roots.append(target)
    kept, stubbed, copied = copy_closure(roots, args.dest, args.stub, glibc_sonames())
    copied.update({k: f"{v} (loaded with dlopen)" for k, v in loaded.items()})
    lines = [f"{name}\t{path}" for name, path in sorted(copied.items())]
    kept_defined = defined_names(kept) if stubbed else set()
    with tempfile.TemporaryDirectory() as work:
        for soname, real in sorted(stubbed.items()):
            n = write_stub(soname, real, kept, kept_defined, args.dest, work)
            lines.append(f"{soname}\tstub of {real}, {n} symbols")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.manifest:
        with open(args.manifest, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
