"""The Debian 12 root the system test boots (tests/pkg/system_test.py): debootstrap'ed from the
machine's own Debian archive, cached outside the build tree and reused while its package list is
the same; a new list (another Depends of the package, another base list here) builds a new one.

A root is built in a scratch folder beside the cache and renamed into place only when complete, so
a run that was interrupted never leaves a half-made root that a later run would boot; a lock file
keeps two runs from building at once. The cached root is never booted writable: the test boots it
with systemd-nspawn --volatile=overlay (a tmpfs over it), so every run starts from the same tree.
"""
import fcntl
import hashlib
import json
import os
import re
import shutil
import subprocess
import time
import urllib.request

# Bump when the recipe below changes in a way the package list does not show.
RECIPE = 1

# What the root has besides Debian's minbase and the walkerd package's Depends (added at build
# time from the .deb): the init, D-Bus for systemctl and logind, the operator's tools the test
# uses (setpriv is util-linux: essential), and Prometheus with node_exporter for the clinic's
# metrics check (started by that check only; disabled at boot) and curl for its HTTP API.
BASE_PACKAGES = ["systemd", "systemd-sysv", "dbus", "procps", "prometheus",
                 "prometheus-node-exporter", "curl"]

# Units that would only load a booted test container (timers that fetch or scan, the getty on
# its console) and the metrics services the prometheus check starts itself.
MASKED = ["apt-daily.timer", "apt-daily-upgrade.timer", "dpkg-db-backup.timer",
          "e2scrub_all.timer", "fstrim.timer", "man-db.timer", "systemd-tmpfiles-clean.timer",
          "console-getty.service"]
DISABLED = ["prometheus.service", "prometheus-node-exporter.service"]


class Unavailable(Exception):
    """The root cannot be built here (no debootstrap, no archive): the test skips, saying why."""


def debian_archive():
    """(mirror, suite) of the machine's own apt sources: the deb822 debian.sources or the one-line
    sources.list; WALKER_DEBIAN_MIRROR / WALKER_DEBIAN_SUITE override."""
    mirror, suite = os.environ.get("WALKER_DEBIAN_MIRROR"), os.environ.get("WALKER_DEBIAN_SUITE")
    if mirror and suite:
        return mirror, suite
    found = None
    try:
        text = open("/etc/apt/sources.list.d/debian.sources").read()
        for stanza in text.split("\n\n"):
            fields = dict(re.findall(r"^(\w[\w-]*):\s*(.*)$", stanza, re.M))
            uris, suites = fields.get("URIs", "").split(), fields.get("Suites", "").split()
            if uris and suites and "security" not in uris[0]:
                found = (uris[0], suites[0])
                break
    except OSError:
        pass
    if found is None:
        try:
            for line in open("/etc/apt/sources.list"):
                m = re.match(r"^deb\s+(?:\[[^]]*\]\s+)?(\S+)\s+(\S+)", line)
                if m and "security" not in m.group(1):
                    found = (m.group(1), m.group(2))
                    break
        except OSError:
            pass
    mirror_found, suite_found = found or ("http://deb.debian.org/debian", "bookworm")
    return mirror or mirror_found, suite or suite_found


def cache_dir():
    return os.environ.get("WALKER_SYSTEM_ROOT_CACHE", "/var/cache/walkerd-system-test")


def spec(depends):
    """What the root is made of; its hash names the cached root."""
    mirror, suite = debian_archive()
    return {"recipe": RECIPE, "mirror": mirror, "suite": suite, "base": sorted(BASE_PACKAGES),
            "depends": depends, "masked": MASKED, "disabled": DISABLED}


def key_of(s):
    return hashlib.sha256(json.dumps(s, sort_keys=True).encode()).hexdigest()[:16]


def nspawn_run(root, *command, log):
    """`command` in `root` as a plain container (not booted), its output appended to `log`."""
    with open(log, "a") as out:
        subprocess.run(["systemd-nspawn", "--quiet", "--register=no", "--keep-unit", "-D", root,
                        "--setenv=DEBIAN_FRONTEND=noninteractive", *command],
                       stdout=out, stderr=subprocess.STDOUT, check=True, stdin=subprocess.DEVNULL)


def build(root, s, log):
    """debootstrap, the Depends, the unit set-up: everything in `root`."""
    include = ",".join(s["base"])
    with open(log, "a") as out:
        subprocess.run(["debootstrap", "--variant=minbase", f"--include={include}", s["suite"],
                        root, s["mirror"]], stdout=out, stderr=subprocess.STDOUT, check=True,
                       stdin=subprocess.DEVNULL)
    # apt-get satisfy resolves the Depends field as it is (versions, virtual packages): what
    # `apt-get install ./walkerd_*.deb` will then find installed, offline.
    nspawn_run(root, "apt-get", "satisfy", "-y", "-q", "--no-install-recommends", s["depends"],
               log=log)
    nspawn_run(root, "systemctl", "mask", *s["masked"], log=log)
    nspawn_run(root, "systemctl", "disable", *s["disabled"], log=log)
    nspawn_run(root, "apt-get", "clean", log=log)
    with open(os.path.join(root, "etc", "hostname"), "w") as f:
        f.write("walker\n")
    with open(os.path.join(root, ".walkerd-system-root.json"), "w") as f:
        json.dump(s, f, indent=1, sort_keys=True)


def archive_reachable(mirror, suite):
    try:
        with urllib.request.urlopen(f"{mirror}/dists/{suite}/Release", timeout=20) as r:
            return r.status == 200
    except OSError:
        return False


def ensure(depends, log, say=print):
    """The cached root for a package whose Depends is `depends`: its path, and whether it was
    built now (with the seconds it took). Raises Unavailable when it must be built and cannot."""
    s = spec(depends)
    key = key_of(s)
    cache = cache_dir()
    root = os.path.join(cache, f"root-{key}")
    if os.path.isfile(os.path.join(root, ".walkerd-system-root.json")):
        return root, None
    if shutil.which("debootstrap") is None:
        raise Unavailable("debootstrap not installed (Debian package debootstrap; "
                          "tools/install-deps.sh) and no cached root to boot")
    if not archive_reachable(s["mirror"], s["suite"]):
        raise Unavailable(f"the Debian archive {s['mirror']} ({s['suite']}) is not reachable to "
                          f"build the root, and no cached one matches this package")
    os.makedirs(cache, exist_ok=True)
    with open(os.path.join(cache, "lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another run building the same root: wait for it
        if os.path.isfile(os.path.join(root, ".walkerd-system-root.json")):
            return root, None
        # What an interrupted build left (scratch folders) and roots of other package lists.
        for name in os.listdir(cache):
            if name.startswith("building-") or (name.startswith("root-") and name != f"root-{key}"):
                shutil.rmtree(os.path.join(cache, name), ignore_errors=True)
        scratch = os.path.join(cache, f"building-{key}-{os.getpid()}")
        say(f"building the Debian root {root} from {s['mirror']} {s['suite']} "
            f"(debootstrap: a few minutes, once; log {log})")
        t0 = time.monotonic()
        try:
            build(scratch, s, log)
        except (subprocess.CalledProcessError, OSError) as e:
            shutil.rmtree(scratch, ignore_errors=True)
            raise RuntimeError(f"building the root failed ({e}); see {log}") from e
        os.rename(scratch, root)  # atomic: a root is there complete or not at all
        return root, time.monotonic() - t0
