#!/usr/bin/python3
"""walkerd as walkerd.service runs it, without systemd (issue 20): as a user that is not root, and
under a system-call filter. One check per invocation, each a ctest test:

  refused BIN CFG DIR    walkerd under a seccomp filter (tests/cli/refuse_syscalls.cpp) that
                         refuses one call with EPERM, as the unit's SystemCallFilter= does: listen
                         (the control socket, after the loop's thread has started) and clone3 (the
                         first thread) each end the start with exit 1 and a message naming the
                         call — never std::terminate
  nonroot BIN CFG DIR    walkersim (root) gives its ptys to group dialout, mode 0660; walkerd as
                         user nobody with the supplementary group dialout (the unit's
                         SupplementaryGroups=) opens them; killed with SIGKILL (its exclusive
                         flags left on the ptys) it is started again and reconnects, and after a
                         clean stop too; walkersim as a user outside the group exits 1 naming
                         walkersim.tty_group. Skipped (77) without root. The programs and the
                         configuration are run from copies in a world-searchable temporary
                         folder, so that nobody reaches them wherever the checkout is.

BIN is the folder of walkerd, walkerctl, walkersim and refuse_syscalls.
"""
import fcntl
import grp
import json
import os
import pwd
import shutil
import signal
import stat
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from walker_rig import device_args, free_udp_port, start_walkersim  # noqa: E402
from walkerd_checks import Daemon, ctl, fail, status, wait_for  # noqa: E402

FILTER_NOTE = "Operation not permitted (refused by the service's system-call filter?"


def skip(reason):
    print(f"SKIPPED: {reason}")
    sys.exit(77)


def check_refused(bin_dir, cfg, work):
    port = free_udp_port()
    sim, _ = start_walkersim(bin_dir, cfg, work, port, 120)
    sock = os.path.join(work, "refused.sock")
    try:
        for call, expect in (("listen", f"control socket: {sock}: listen: {FILTER_NOTE}"),
                             ("clone3", f"cannot start the log's thread: pthread_create: "
                                        f"{FILTER_NOTE}")):
            r = subprocess.run([os.path.join(bin_dir, "refuse_syscalls"), call, "--",
                                os.path.join(bin_dir, "walkerd"), "--config", cfg,
                                "--control-socket", sock, *device_args(work, port)],
                               capture_output=True, text=True, timeout=120)
            print(f"{call} refused: exit {r.returncode}: {r.stderr.strip().splitlines()[-1]}")
            if "terminate called" in r.stderr or r.returncode != 1:
                fail(f"{call} refused: exit {r.returncode}: {r.stderr}")
            if expect not in r.stderr:
                fail(f"{call} refused: no '{expect}' in: {r.stderr}")
    finally:
        sim.send_signal(signal.SIGTERM)
        sim.wait(30)


def as_user(user, groups):
    """setpriv's prefix: run as `user` (its primary group) with exactly `groups` besides."""
    return ["setpriv", f"--reuid={user}", f"--regid={pwd.getpwnam(user).pw_gid}",
            f"--groups={','.join(groups)}" if groups else "--clear-groups"]


def reachable_by(path, uid, gid):
    """Whether every folder above `path` lets uid:gid through (o+x, or its group's g+x)."""
    d = os.path.dirname(os.path.abspath(path))
    while True:
        st = os.stat(d)
        mode = st.st_mode
        if not (mode & stat.S_IXOTH or (st.st_gid == gid and mode & stat.S_IXGRP)
                or st.st_uid == uid):
            return False
        if d == "/":
            return True
        d = os.path.dirname(d)


TIOCGEXCL = 0x80045440  # _IOR('T', 0x40, int)


def exclusive(path):
    """Whether the terminal at `path` has its exclusive flag set (root may open it anyway)."""
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        return struct.unpack("i", fcntl.ioctl(fd, TIOCGEXCL, b"\0" * 4))[0] != 0
    finally:
        os.close(fd)


def check_nonroot(bin_dir, cfg, work):
    if os.geteuid() != 0:
        skip("needs root: walkersim gives its ptys to group dialout, walkerd then runs as nobody")
    if shutil.which("setpriv") is None:
        skip("setpriv not installed (Debian package util-linux)")
    try:
        dialout = grp.getgrnam("dialout").gr_gid
        nobody = pwd.getpwnam("nobody")
    except KeyError as e:
        skip(f"no {e} on this system")
    stage = staged(bin_dir, cfg, nobody)
    try:
        run_nonroot(os.path.join(stage, "bin"), os.path.join(stage, "config", os.path.basename(cfg)),
                    os.path.join(stage, "work"), dialout, nobody)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def staged(bin_dir, cfg, user):
    """A world-searchable temporary folder with copies of the programs and of the configuration's
    folder (the model file is found beside it), and a work folder: what `user` must exec and read,
    reachable from any checkout location — a build tree under /root or a 0700 home is closed to
    every other user (issue 24). Skipped when the temporary folder itself is closed to `user`."""
    stage = tempfile.mkdtemp(prefix="walkerd-nonroot-")
    os.chmod(stage, 0o755)
    os.makedirs(os.path.join(stage, "bin"))
    for program in ("walkerd", "walkerctl", "walkersim"):
        shutil.copy2(os.path.join(bin_dir, program), os.path.join(stage, "bin", program))
    shutil.copytree(os.path.dirname(os.path.abspath(cfg)), os.path.join(stage, "config"))
    os.makedirs(os.path.join(stage, "work"))
    if not reachable_by(os.path.join(stage, "work", "x"), user.pw_uid, user.pw_gid):
        shutil.rmtree(stage, ignore_errors=True)
        skip(f"user {user.pw_name} cannot reach the temporary folder {stage} (TMPDIR is closed)")
    return stage


def run_nonroot(bin_dir, cfg, work, dialout, nobody):
    # nobody's own folder: its lock files, control socket and a copy of the key it may read.
    home = os.path.join(work, "nobody")
    os.makedirs(home, exist_ok=True)
    port = free_udp_port()
    sim, sim_out = start_walkersim(bin_dir, cfg, work, port, 0)
    try:
        for link in ("imu", "can"):
            st = os.stat(os.path.join(work, link))
            owner = f"{pwd.getpwuid(st.st_uid).pw_name}:{grp.getgrgid(st.st_gid).gr_name} " \
                    f"{stat.S_IMODE(st.st_mode):04o}"
            print(f"walkersim's {link} pty: {owner}")
            if st.st_gid != dialout or stat.S_IMODE(st.st_mode) != 0o660:
                fail(f"the {link} pty is {owner}, not group dialout 0660")
        shutil.copy(os.path.join(work, "udp.key"), os.path.join(home, "udp.key"))
        for p in (home, os.path.join(home, "udp.key")):
            os.chown(p, nobody.pw_uid, nobody.pw_gid)
        sock = os.path.join(home, "control.sock")
        args = ["--config", cfg, "--control-socket", sock, *device_args(work, port),
                "--set", f'hal.udp.hmac_key_file="{home}/udp.key"',
                "--set", f'daemon.lock_dir="{home}"']

        def start(name):
            d = Daemon(bin_dir, args, work, name, prefix=as_user("nobody", ["dialout"]))
            def answers():  # the socket file of a killed walkerd stays until the next one starts
                if d.proc.poll() is not None:
                    fail(f"{name} as nobody exited {d.proc.returncode}: {d.log()}")
                return ctl(bin_dir, sock, "ping", check=False).returncode == 0

            wait_for(answers, f"{name}'s control socket")
            wait_for(lambda: status(bin_dir, sock).get("health") == "none",
                     f"{name}: every input fresh (IMU and drives over walkersim's ptys)")
            s = status(bin_dir, sock)
            print(f"{name} as nobody (+dialout): {s['mode']}, imu samples "
                  f"{s['inputs']['imu']['samples']}, drives {s['inputs']['drives']['bus']}")
            return d

        first = start("walkerd")
        if not all(exclusive(os.path.join(work, link)) for link in ("imu", "can")):
            fail("walkerd does not hold its ptys exclusively (TIOCEXCL)")
        first.stop(signal.SIGKILL)  # its TIOCEXCL stays on both ptys: only walkersim can clear it
        # What a restart finds after systemd's RestartSec=1s: walkersim has cleared the flags.
        wait_for(lambda: not any(exclusive(os.path.join(work, link)) for link in ("imu", "can")),
                 "walkersim to clear the exclusive flags the killed walkerd left", timeout=10)
        second = start("walkerd-after-sigkill")
        if (rc := second.stop()) != 0:
            fail(f"walkerd as nobody: SIGTERM: exit {rc}: {second.log()}")
        third = start("walkerd-after-sigterm")  # its own TIOCNXCL before closing
        third.stop()
        # A walkersim whose user is not in the group cannot give it its ptys: exit 1, naming the key.
        r = subprocess.run([*as_user("nobody", []), os.path.join(bin_dir, "walkersim"),
                            "--config", cfg, "--seconds", "1",
                            "--set", 'hal.udp.authentication="none"'],
                           capture_output=True, text=True, timeout=60)
        print(f"walkersim as nobody: exit {r.returncode}: {r.stderr.strip()}")
        if r.returncode != 1 or "walkersim.tty_group: fchown(" not in r.stderr:
            fail("walkersim outside group dialout did not exit 1 naming walkersim.tty_group")
    finally:
        sim.send_signal(signal.SIGTERM)
        sim.wait(30)
    sim_out.seek(0)
    text = sim_out.read()
    stats = json.loads(text[text.index("{"):])
    released = {d: stats[d]["exclusive_releases"] for d in ("imu", "can")}
    print(f"walkersim cleared the exclusive flags a killed walkerd left: {released}")
    if released["imu"] < 1 or released["can"] < 1:
        fail(f"walkersim cleared no flag left by the killed walkerd: {released}")


def main():
    check, bin_dir, cfg, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    if check == "refused":
        check_refused(bin_dir, cfg, work)
    elif check == "nonroot":
        check_nonroot(bin_dir, cfg, work)
    else:
        fail(f"unknown check {check}")
    print("ok")


if __name__ == "__main__":
    main()
