#!/usr/bin/env python3
"""Command-line checks of `walkerctl scenario active` (issue 7), run by ctest:

  check_active.py json WALKERCTL CONFIG        the --json output has exactly the documented form
  check_active.py kill WALKERCTL CONFIG DIR    SIGKILL between repetitions loses no learning:
      an uninterrupted run of 8 repetitions is the reference; a second run is killed right
      after it reported a repetition saved; a third run resumes from the learning file and must
      print, for every k it runs, exactly the reference's figures.
"""
import json
import os
import signal
import subprocess
import sys

KEYS = ["k", "rms_position_error_m", "rms_velocity_error_mps", "max_force_n"]


def fail(msg):
    print(f"check_active: {msg}", file=sys.stderr)
    sys.exit(1)


def run_json(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        fail(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr}")
    return json.loads(p.stdout, object_pairs_hook=lambda pairs: pairs), p.stderr


def as_records(doc):
    if [k for k, _ in doc] != ["iterations"]:
        fail(f"top-level keys {[k for k, _ in doc]}, expected ['iterations']")
    records = []
    for item in dict(doc)["iterations"]:
        if [k for k, _ in item] != KEYS:
            fail(f"iteration keys {[k for k, _ in item]}, expected {KEYS}")
        records.append(dict(item))
    return records


def check_json(ctl, cfg):
    doc, _ = run_json([ctl, "scenario", "active", "--config", cfg, "--iterations", "3", "--json"])
    records = as_records(doc)
    if [r["k"] for r in records] != [1, 2, 3]:
        fail(f"k = {[r['k'] for r in records]}")
    for r in records:
        for key in KEYS[1:]:
            if not isinstance(r[key], float) or r[key] < 0:
                fail(f"{key} = {r[key]!r}")
        if r["max_force_n"] > 60.0:
            fail(f"max_force_n {r['max_force_n']} above the 60 N wheel limit")
    print("json form ok:", records)


def check_kill(ctl, cfg, directory):
    os.makedirs(directory, exist_ok=True)
    ref_file = os.path.join(directory, "reference.ilc")
    file = os.path.join(directory, "killed.ilc")
    for f in (ref_file, file, file + ".refused"):
        if os.path.exists(f):
            os.remove(f)
    base = [ctl, "scenario", "active", "--config", cfg, "--json"]
    doc, _ = run_json(base + ["--iterations", "8", "--learning", ref_file])
    reference = {r["k"]: r for r in as_records(doc)}

    victim = subprocess.Popen(base + ["--iterations", "1000", "--learning", file],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    saved = f"repetition 2 done, learning saved to {file}"
    for line in victim.stderr:
        if saved in line:
            victim.send_signal(signal.SIGKILL)
            break
    victim.wait(timeout=60)
    if victim.returncode != -signal.SIGKILL:
        fail(f"the run was not killed (exit code {victim.returncode})")
    if not os.path.exists(file):
        fail("no learning file after the kill")

    # How far did it get? The file's header says (docs/active_training.md: offset 16, u32).
    with open(file, "rb") as f:
        done = int.from_bytes(f.read(20)[16:20], "little")  # header: repetitions completed
    if not 2 <= done < 8:
        fail(f"the file holds {done} repetitions; expected the kill between 2 and 8")
    doc, err = run_json(base + ["--iterations", str(8 - done), "--learning", file])
    if f"resuming after {done} learned repetitions" not in err:
        fail(f"the restart did not resume from the file: {err}")
    resumed = as_records(doc)
    if [r["k"] for r in resumed] != list(range(done + 1, 9)):
        fail(f"resumed at k = {[r['k'] for r in resumed]}, expected {done + 1}..8")
    for r in resumed:
        if r != reference[r["k"]]:
            fail(f"k = {r['k']}: resumed {r} differs from uninterrupted {reference[r['k']]}")
    print(f"killed after {done} repetitions; resumed k = {done + 1}..8 equal the uninterrupted run")


def main():
    if len(sys.argv) >= 4 and sys.argv[1] == "json":
        check_json(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 5 and sys.argv[1] == "kill":
        check_kill(sys.argv[2], sys.argv[3], sys.argv[4])
    else:
        fail(__doc__)


if __name__ == "__main__":
    main()
