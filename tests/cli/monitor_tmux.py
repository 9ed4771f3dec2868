#!/usr/bin/python3
"""walkerctl monitor in a real terminal emulator (issue 20): walkerd --sim in real time on a
control socket, armed and in TRACK by itself; the monitor in a detached 80x24 tmux session, its
screen read back with capture-pane.

  monitor_tmux.py BIN CFG DIR

It checks the screen's rows (mode, risk, P(fall), velocities, forces, inputs with their rates,
the loop's window, the transitions), that it redraws in place (the loop time changes between
two captures while every row keeps its place: nothing scrolls), that a walkerd that goes away
is said so and the screen comes back when it returns, that a smaller terminal gets a cut screen
saying so, and that q and Ctrl-C end it with exit 0 and the terminal as it was (the shell's
screen back, `stty -g` unchanged, the alternate screen left). Every wait polls for what it
needs (a bound on a hang, never a judgement of the machine's speed).
"""
import os
import re
import shutil
import signal
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from walker_rig import poll  # noqa: E402

UTF8 = dict(os.environ, LC_ALL="C.UTF-8")


def fail(message, screen=None):
    print(f"FAIL: {message}")
    if screen is not None:
        print("screen:\n" + "\n".join(screen))
    sys.exit(1)


class Tmux:
    """A tmux server of our own (its own socket, no user configuration, no status line)."""

    def __init__(self, work):
        self.name = f"walker-monitor-{os.getpid()}"
        self.conf = os.path.join(work, "tmux.conf")
        with open(self.conf, "w") as f:
            f.write("set -g status off\nset -g remain-on-exit off\n")

    def __call__(self, *args, check=True):
        r = subprocess.run(["tmux", "-u", "-L", self.name, "-f", self.conf, *args],
                           capture_output=True, text=True, env=UTF8, timeout=30)
        if check and r.returncode != 0:
            fail(f"tmux {' '.join(args)}: {r.stderr.strip()}")
        return r.stdout

    def screen(self, target):
        return self("capture-pane", "-p", "-t", target).split("\n")[:-1]

    def value(self, target, fmt):
        return self("display-message", "-p", "-t", target, fmt).strip()

    def kill(self):
        self("kill-server", check=False)


def start_walkerd(bin_dir, cfg, sock, work):
    log = open(os.path.join(work, "walkerd.err"), "a")
    proc = subprocess.Popen(
        [os.path.join(bin_dir, "walkerd"), "--config", cfg, "--sim", "--duration", "600",
         "--control-socket", sock, "--set", "supervisor.auto_arm=true",
         "--set", 'supervisor.start_mode="track"'],
        stdout=subprocess.DEVNULL, stderr=log)

    def tracking():
        r = subprocess.run([os.path.join(bin_dir, "walkerctl"), "--socket", sock, "status",
                            "--json"], capture_output=True, text=True, timeout=30)
        return r.returncode == 0 and '"mode":"TRACK"' in r.stdout

    if not poll(tracking, 60):
        proc.kill()
        fail("walkerd --sim did not reach TRACK")
    return proc


def stop(proc):
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(30)
    except subprocess.TimeoutExpired:
        proc.kill()
        fail("walkerd did not stop on SIGTERM")


def row(screen, i):
    return screen[i - 1] if len(screen) >= i else ""


def check_full_screen(s):
    if len(s) != 24:
        fail(f"{len(s)} rows, not 24", s)
    wide = [r for r in s if len(r) > 80]
    if wide:
        fail(f"rows wider than 80 columns: {wide}", s)
    expected = {1: r"^walkerd  TRACK  armed  health ok  drives on +\d\d:\d\d:\d\d$",
                2: r"^t \d+\.\d s  cycle \d+  every 0\.2 s  q: quit  socket ",
                4: r"^risk      (none|CAUTION|FALL_GUARD)",
                5: r"^P\(fall\)   [01]\.\d{3}  .*  max [01]\.\d{3}",
                7: r"^velocity  walker   vx [+-]\d\.\d\d  vy [+-]\d\.\d\d m/s  vθ [+-]\d\.\d\d rad/s"
                   r"  speed +\d\.\d\d m/s$",
                8: r"^          patient  vx [+-]\d\.\d\d",
                10: r"^forces N  f1 +[+-]\d+\.\d [·█│!]{21}   f2 +[+-]\d+\.\d [·█│!]{21}$",
                11: r"^±60       f3 +[+-]\d+\.\d [·█│!]{21}   f4 ",
                13: r"^inputs +age +rate  counters$",
                14: r"^  imu +\d+\.\d ms +\d+\.\d/s  samples \d+, lost \d+",
                15: r"^  speed +\d+\.\d ms +\d+\.\d/s  patient \(IR\); udp accepted \d+, rejected \d+$",
                16: r"^  pose +\d+\.\d ms +\d+\.\d/s  walker \(camera\)$",
                17: r"^  drives +\d+\.\d ms +\d+\.\d/s  bus \w+, error frames \d+",
                19: r"^loop      (lateness p99 \d+ us  compute p99 \d+ us  \(last \d+ cycles\)|"
                    r"p99: no window of cycles completed yet)  overruns \d+$",
                20: r"^transitions  \d+ since walkerd started"}
    for i, pattern in expected.items():
        if not re.search(pattern, row(s, i)):
            fail(f"row {i} is not /{pattern}/: {row(s, i)!r}", s)
    if not any(re.search(r"^ +\d+\.\d s ago  IDLE → TRACK +operator", r) for r in s[20:]):
        fail("the transition to TRACK is not among the last ones", s)


def until_screen(tmux, target, predicate, what, timeout=30):
    """The first screen that satisfies `predicate` and is whole: the same in a second capture
    (a capture can fall between two parts of a frame being drawn)."""
    last = []

    def ready():
        last[:] = tmux.screen(target)
        return predicate(last) and tmux.screen(target) == last

    if not poll(ready, timeout):
        fail(f"timed out waiting for {what}", last)
    return list(last)


def run_monitor(tmux, window, ctl, sock, work):
    """The monitor in `window` under a shell that records the terminal's modes around it."""
    before, after = os.path.join(work, f"{window}.before"), os.path.join(work, f"{window}.after")
    for f in (before, after):
        if os.path.exists(f):
            os.remove(f)
    script = (f"stty -g > {before}; {ctl} --socket {sock} monitor --interval 0.2; "
              f"echo exit=$?; stty -g > {after}; exec sleep 600")
    if window == "main":
        tmux("new-session", "-d", "-s", "mon", "-n", window, "-x", "80", "-y", "24", script)
    else:
        tmux("new-window", "-t", "mon", "-n", window, script)
    return f"mon:{window}", before, after


def check_ended(tmux, target, before, after, how):
    s = until_screen(tmux, target, lambda s: any(r.startswith("exit=") for r in s),
                     f"the monitor to exit on {how}")
    if "exit=0" not in s:
        fail(f"{how}: the monitor's exit status is not 0", s)
    if any("walkerd" in r for r in s):
        fail(f"{how}: the monitor's screen was left on the terminal", s)
    if not poll(lambda: os.path.exists(after) and os.path.getsize(after) > 0, 30):
        fail(f"{how}: the shell did not run on after the monitor")
    modes = [open(f).read().strip() for f in (before, after)]
    if modes[0] != modes[1]:
        fail(f"{how}: the terminal's modes changed: {modes[0]} -> {modes[1]}")
    if tmux.value(target, "#{alternate_on}") != "0":
        fail(f"{how}: the alternate screen is still on")


def main():
    bin_dir, cfg, work = sys.argv[1:4]
    if shutil.which("tmux") is None:
        fail("tmux is not installed (tools/install-deps.sh installs it)")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    sock = os.path.join(work, "walkerd.sock")
    ctl = os.path.join(bin_dir, "walkerctl")
    tmux = Tmux(work)
    daemon = start_walkerd(bin_dir, cfg, sock, work)
    try:
        target, before, after = run_monitor(tmux, "main", ctl, sock, work)
        # The second poll gives the rates; the window of 1000 cycles (10 s) may still be open.
        first = until_screen(tmux, target, lambda s: "/s" in row(s, 14), "a full screen")
        check_full_screen(first)
        if tmux.value(target, "#{alternate_on}") != "1":
            fail("the monitor does not use the alternate screen")
        t_of = lambda s: re.match(r"^t (\d+\.\d) s", row(s, 2)).group(1)  # noqa: E731
        second = until_screen(tmux, target, lambda s: re.match(r"^t \d", row(s, 2)) and
                              t_of(s) != t_of(first), "a redraw with a later loop time")
        check_full_screen(second)  # every row in its place: redrawn over, nothing scrolled
        print("monitor screen (80x24):\n" + "\n".join(second))

        stop(daemon)
        gone = until_screen(tmux, target, lambda s: "NO ANSWER" in row(s, 1), "NO ANSWER")
        if not any("walkerd is not running" in r for r in gone):
            fail("the screen does not say why walkerd does not answer", gone)
        daemon = start_walkerd(bin_dir, cfg, sock, work)
        until_screen(tmux, target, lambda s: row(s, 1).startswith("walkerd  TRACK"),
                     "the screen back after walkerd's restart")

        tmux("resize-window", "-t", target, "-x", "60", "-y", "20")
        small = until_screen(tmux, target, lambda s: "terminal 60x20" in row(s, 3),
                             "the cut screen of a 60x20 terminal")
        if len(small) != 20 or any(len(r) > 60 for r in small) or "walkerd" not in row(small, 1):
            fail("the screen does not fit 60x20", small)

        tmux("send-keys", "-t", target, "q")
        check_ended(tmux, target, before, after, "q")

        target, before, after = run_monitor(tmux, "ctrlc", ctl, sock, work)
        until_screen(tmux, target, lambda s: row(s, 1).startswith("walkerd  TRACK"), "a screen")
        tmux("send-keys", "-t", target, "C-c")
        check_ended(tmux, target, before, after, "Ctrl-C")
    finally:
        tmux.kill()
        if daemon.poll() is None:
            stop(daemon)
    print("monitor: 80x24 screen, redrawn in place, NO ANSWER and back, 60x20 cut, "
          "q and Ctrl-C restore the terminal")


if __name__ == "__main__":
    main()
