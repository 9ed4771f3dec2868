"""walkersim in the background for tools and tests that run walkerd against it (over its IMU
and SLCAN pseudo-terminals and UDP loopback): tools/latency_compare.py, tests/cli/walkerd_checks.py.
"""
import os
import socket
import subprocess
import time


def free_udp_port():
    """A loopback UDP port nobody uses now."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def poll(predicate, timeout):
    """predicate()'s first true value within `timeout` seconds (checked every 20 ms), else None.
    A bound on a hang, never a judgement of how fast the machine is."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    return None


def key_file(bin_dir, work):
    """WORK/udp.key, the datagrams' HMAC key of this rig (made by `walkerctl udp-key` once)."""
    path = os.path.join(work, "udp.key")
    if not os.path.exists(path):
        subprocess.run([os.path.join(bin_dir, "walkerctl"), "udp-key", path], check=True,
                       stdout=subprocess.DEVNULL)
    return path


def start_walkersim(bin_dir, cfg, work, port, seconds, timeout=30.0, extra=(), stdin=None):
    """walkersim for `seconds` (0: until SIGTERM), its IMU and CAN ptys linked as WORK/imu and
    WORK/can, datagrams to 127.0.0.1:PORT signed with WORK/udp.key, with `extra` arguments
    (tools/fault_matrix.py: its fault lines on `stdin`). Returns (process, stdout file) once it
    says it is running."""
    out = open(os.path.join(work, "sim.out"), "w+")
    err = open(os.path.join(work, "sim.err"), "w+")
    proc = subprocess.Popen(
        [os.path.join(bin_dir, "walkersim"), "--config", cfg, "--seconds", str(seconds), "--json",
         "--set", f'hal.udp.bind="127.0.0.1:{port}"', "--set", f'walkersim.imu_link="{work}/imu"',
         "--set", f'walkersim.can_link="{work}/can"',
         "--set", f'hal.udp.hmac_key_file="{key_file(bin_dir, work)}"', *extra],
        stdout=out, stderr=err, stdin=stdin, text=stdin is not None)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        out.seek(0)
        if "walkersim: running" in out.read():
            return proc, out
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    err.seek(0)
    raise RuntimeError(f"walkersim did not start: {err.read()}")


def flood_control_socket(sock, pipelined, hold_s):
    """walkerd's control socket abused three ways, each connection held open `hold_s`: garbage,
    an over-long request, and `pipelined` requests from a client that never reads its answers."""
    for payload in (b"\x00\xff garbage\n", b"x" * 300, b"status\n" * pipelined):
        c = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        c.connect(sock)
        c.setblocking(False)
        try:
            c.sendall(payload)
        except (BlockingIOError, BrokenPipeError, ConnectionResetError):
            pass
        time.sleep(hold_s)
        c.close()


def device_args(work, port):
    """walkerd's --set options for the devices start_walkersim made (and its key)."""
    return ["--set", f'hal.udp.bind="127.0.0.1:{port}"', "--set", f'hal.imu.device="{work}/imu"',
            "--set", f'hal.udp.hmac_key_file="{os.path.join(work, "udp.key")}"',
            "--set", 'hal.can.transport="slcan"', "--set", f'hal.can.device="{work}/can"',
            "--set", f'daemon.lock_dir="{work}"']
