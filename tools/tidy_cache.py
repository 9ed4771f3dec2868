#!/usr/bin/python3
"""Which product sources clang-tidy must look at again (tools/lint.sh).

clang-tidy is the slowest step of `make test` (about 10 s per Eigen-heavy file on the project's
2-core machine). Its verdict on a file depends only on what the compiler sees: the file, every
header of the project it includes, the compile command, the .clang-tidy files that apply, and
clang-tidy's own version. This script hashes exactly those into one key per file;
tools/clang-tidy.cache holds the keys of files that passed clang-tidy clean. A file whose key is in
the cache would get the same (clean) verdict again, so lint skips it; any change to it, to a
header it includes, to its flags or to the checks changes its key, and it is checked again.

  tidy_cache.py BUILD --stale FILE...    print the files whose key is not in the cache
  tidy_cache.py BUILD --record FILE...   store the keys of FILE... (all just passed clang-tidy)

The include lists come from the build's own dependency records (`ninja -t deps`), so BUILD must
have been built. A file the build does not know is always stale.

A key must be the same in every clone of the same commit, wherever it lives, on whatever machine
(CI's fresh clone must find the committed verdicts): nothing of the checkout's or the build's
place goes into it — their paths in the flags and in the names of the headers are replaced by
<root> and <build> (both as given and with symbolic links resolved), the build folder's name with
them — nor anything of the machine's: `clang-tidy --version` names the host's CPU ("Host CPU:
znver2", or "(unknown)" in a container), which changes nothing clang-tidy says, so that line is
left out. File times never enter it: contents do.
"""
import hashlib
import json
import os
import subprocess
import sys

ROOT_GIVEN = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROOT = os.path.realpath(ROOT_GIVEN)
CACHE = os.path.join(ROOT, "tools", "clang-tidy.cache")


def ninja_deps(build):
    """{object file (relative to BUILD): [dependency paths]}."""
    out = subprocess.run(["ninja", "-C", build, "-t", "deps"], capture_output=True, text=True,
                         check=True).stdout
    deps, current = {}, None
    for line in out.splitlines():
        if line and not line.startswith(" "):
            current = line.split(":")[0]
            deps[current] = []
        elif line.strip() and current is not None:
            deps[current].append(line.strip())
    return deps


def tidy_configs(source):
    """The .clang-tidy files from the source's folder up to the repository root."""
    found, folder = [], os.path.dirname(source)
    while folder.startswith(ROOT):
        path = os.path.join(folder, ".clang-tidy")
        if os.path.exists(path):
            found.append(path)
        if folder == ROOT:
            break
        folder = os.path.dirname(folder)
    return found


def read(path):
    with open(path, "rb") as f:
        return f.read()


def tidy_version():
    """clang-tidy's version, without the line naming this machine's CPU (see above)."""
    out = subprocess.run(["clang-tidy", "--version"], capture_output=True, text=True).stdout
    return "\n".join(line for line in out.splitlines() if not line.strip().startswith("Host CPU:"))


class Places:
    """The checkout's and the build's paths, as replaced in a key by <root> and <build>."""

    def __init__(self, build):
        pairs = {os.path.realpath(build): "<build>", os.path.abspath(build): "<build>",
                 ROOT: "<root>", ROOT_GIVEN: "<root>"}
        # Longest first: the build folder usually lies inside the checkout.
        self.pairs = sorted(pairs.items(), key=lambda p: -len(p[0]))
        self.build = os.path.realpath(build)

    def normal(self, text):
        for path, name in self.pairs:
            text = text.replace(path, name)
        return text

    def name(self, path):
        """<build>/… or the path from the checkout's root; None for a file of neither (the
        system's headers)."""
        for folder, prefix in ((self.build, "<build>/"), (ROOT, "")):
            if path.startswith(folder + os.sep):
                return prefix + os.path.relpath(path, folder)
        return None


def keys(build, files):
    commands = {}
    with open(os.path.join(build, "compile_commands.json")) as f:
        for e in json.load(f):
            commands[os.path.realpath(os.path.join(e["directory"], e["file"]))] = e
    deps = ninja_deps(build)
    version = tidy_version()
    places = Places(build)
    result = {}
    for rel in files:
        source = os.path.realpath(os.path.join(ROOT, rel))
        entry = commands.get(source)
        if entry is None:
            continue
        command = entry.get("command") or " ".join(entry["arguments"])
        words = command.split()
        # The output paths say nothing about the verdict; everything else of the command does.
        flags = [w for i, w in enumerate(words) if w not in ("-o", "-MF", "-MT") and
                 (i == 0 or words[i - 1] not in ("-o", "-MF", "-MT"))]
        # The object's name as ninja knows it: relative to the build folder, both resolved (the
        # build may be named through a symbolic link, the compile commands through its target).
        build_dir = os.path.realpath(build)
        out = entry.get("output")
        if out is None:
            out = next((words[i + 1] for i, w in enumerate(words[:-1]) if w == "-o"), None)
        obj = None if out is None else os.path.relpath(
            os.path.realpath(os.path.join(entry["directory"], out)), build_dir)
        if obj not in deps:
            continue
        # Where the checkout and the build live says nothing about the verdict either.
        h = hashlib.sha256()
        h.update(version.encode())
        h.update(places.normal(" ".join(flags)).encode())
        for cfg in tidy_configs(source):
            h.update(read(cfg))
        h.update(read(source))
        # The project's headers (the checkout's, and any the build generates) by their place in
        # it; a generated one's content with the paths written into it replaced too.
        project = {}
        for d in deps[obj]:
            path = os.path.realpath(os.path.join(build, d))
            name = places.name(path)
            if name is not None and path != source and os.path.exists(path):
                project[name] = path
        for name in sorted(project):
            content = read(project[name])
            if name.startswith("<build>/"):
                content = places.normal(content.decode(errors="surrogateescape")).encode(
                    errors="surrogateescape")
            h.update(name.encode())
            h.update(content)
        result[rel] = h.hexdigest()
    return result


def load_cache():
    if not os.path.exists(CACHE):
        return {}
    entries = {}
    with open(CACHE) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            key, path = line.split(maxsplit=1)
            entries[path.strip()] = key
    return entries


def main():
    build, mode, files = sys.argv[1], sys.argv[2], sys.argv[3:]
    current = keys(build, files)
    cache = load_cache()
    if mode == "--stale":
        for f in files:
            if f not in current or cache.get(f) != current[f]:
                print(f)
    elif mode == "--record":
        cache.update(current)
        with open(CACHE, "w") as out:
            out.write("# clang-tidy passed clean on these contents (tools/tidy_cache.py); "
                      "`make lint` rewrites it\n")
            for path in sorted(p for p in cache if os.path.exists(os.path.join(ROOT, p))):
                out.write(f"{cache[path]} {path}\n")
    else:
        sys.exit(f"unknown mode {mode}")


if __name__ == "__main__":
    main()
