"""A Debian root booted with systemd as its PID 1, for the system test (tests/pkg/system_test.py).

systemd-nspawn --boot --volatile=overlay: the cached root is the read-only lower layer, a tmpfs the
writable upper one, so every boot starts from the same tree and nothing a run does survives it.
--private-network: loopback only (walkersim's datagrams go to 127.0.0.1 inside). The container
keeps CAP_IPC_LOCK besides nspawn's default set (which has CAP_SYS_NICE): the two capabilities the
unit gives walkerd for mlockall and SCHED_FIFO, as on a walker. Commands run inside through
nsenter into every namespace of the container's PID 1 (this host has no systemd-machined for
`systemctl -M`); they talk to the container's systemd over its private socket, as root there.
"""
import os
import signal
import subprocess
import time

PATH = "/usr/sbin:/usr/bin:/sbin:/bin"


class Container:
    def __init__(self, root, name, log, binds=()):
        self.name = name
        self.log_path = log
        self.log = open(log, "w")
        self.nspawn = subprocess.Popen(
            ["systemd-nspawn", "--boot", "--volatile=overlay", "-D", root, "-M", name,
             "--register=no", "--keep-unit", "--private-network", "--capability=CAP_IPC_LOCK",
             "--console=read-only", *[f"--bind-ro={a}:{b}" for a, b in binds]],
            stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.leader = None

    def wait_booted(self, timeout=180.0):
        """Waits for systemd's boot to finish; returns `systemctl is-system-running`'s answer."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.leader is None:
            if self.nspawn.poll() is not None:
                raise RuntimeError(f"systemd-nspawn exited {self.nspawn.returncode}: "
                                   f"{open(self.log_path).read()[-2000:]}")
            children = subprocess.run(["pgrep", "-P", str(self.nspawn.pid)],
                                      capture_output=True, text=True).stdout.split()
            for pid in children:
                try:
                    if open(f"/proc/{pid}/comm").read().strip() == "systemd":
                        self.leader = int(pid)
                except OSError:
                    pass
            time.sleep(0.1)
        if self.leader is None:
            raise RuntimeError(f"no systemd in the container after {timeout:.0f} s")
        while time.monotonic() < deadline:
            state = self.run("systemctl", "is-system-running", check=False).stdout.strip()
            if state in ("running", "degraded"):
                return state
            time.sleep(0.2)
        raise RuntimeError(f"the container's boot did not finish: {state}")

    def run(self, *command, user=None, groups=None, check=True, timeout=120, input=None):
        """`command` inside, as root or as `user` (its own groups, or exactly `groups`)."""
        prefix = []
        if user is not None:
            prefix = ["setpriv", f"--reuid={user}", f"--regid={user}",
                      "--init-groups" if groups is None else f"--groups={','.join(groups)}",
                      "--reset-env"]
        r = subprocess.run(["nsenter", "-t", str(self.leader), "-a", "--", "/usr/bin/env", "-i",
                            f"PATH={PATH}", "LC_ALL=C.UTF-8", "SYSTEMD_PAGER=", "SYSTEMD_COLORS=0",
                            *prefix, *command],
                           capture_output=True, text=True, timeout=timeout, input=input)
        if check and r.returncode != 0:
            raise RuntimeError(f"{' '.join(command)}: exit {r.returncode}: "
                               f"{(r.stderr or r.stdout).strip()[-2000:]}")
        return r

    def write(self, path, text):
        self.run("sh", "-c", f"mkdir -p \"$(dirname '{path}')\" && cat > '{path}'", input=text)

    def read(self, path):
        return self.run("cat", path).stdout

    def host_pid(self, pid):
        """The host's pid of the container's process `pid` (its NSpid inside is `pid`)."""
        ns = os.readlink(f"/proc/{self.leader}/ns/pid")
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                if os.readlink(f"/proc/{entry}/ns/pid") != ns:
                    continue
                for line in open(f"/proc/{entry}/status"):
                    if line.startswith("NSpid:") and line.split()[-1] == str(pid):
                        return int(entry)
            except OSError:
                continue
        return None

    def stop(self, timeout=60.0):
        """Halts the container (SIGTERM to nspawn: an orderly poweroff inside), then SIGKILL."""
        if self.nspawn.poll() is None:
            self.nspawn.send_signal(signal.SIGTERM)
            try:
                self.nspawn.wait(timeout)
            except subprocess.TimeoutExpired:
                self.nspawn.kill()
                self.nspawn.wait()
        self.log.close()
