#!/usr/bin/python3
"""Writes the fuzzers' seed corpora, tests/fuzz/corpus/<name>/ (committed; docs/fuzzing.md).

Valid inputs of every kind each fuzzer reads — the frames, datagrams and files of the unit tests
and of config/ — from which libFuzzer's mutations start. Run from anywhere:
    /usr/bin/python3 tests/fuzz/make_corpus.py
The fuzzers add what they find to build-fuzz/corpus/<name>/, not here; the inputs that once
crashed one are kept here as crash-* (each has its regression test in the module's tests).
Also writes the dictionaries tests/fuzz/<name>.dict.
"""
import pathlib
import re
import struct
import sys
import zlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from walker_udp_send import encode as encode_datagram  # noqa: E402  (the sender's own encoder)

CORPUS = ROOT / "tests" / "fuzz" / "corpus"
# The key of tests/fuzz/fuzz_speed_datagram.cpp.
KEY = bytes.fromhex("00112233445566778899aabbccddeeff0f1e2d3c4b5a69788796a5b4c3d2e1f0")


def write(name, seeds):
    # Only the seeds are (re)written: the crash-* inputs the fuzzers found stay beside them.
    d = CORPUS / name
    d.mkdir(parents=True, exist_ok=True)
    for seed_name, data in seeds.items():
        (d / seed_name).write_bytes(data if isinstance(data, bytes) else data.encode())


def wit_packet(kind, values):
    body = bytes([0x55, kind]) + struct.pack("<4h", *values)
    return body + bytes([sum(body) & 0xFF])


def witmotion():
    time = wit_packet(0x50, [0x0118, 0x0C01, 0x2D1E, 0x01F4])
    accel = wit_packet(0x51, [0, 0, 2048, 2500])
    gyro = wit_packet(0x52, [16, -16, 0, 0])
    angle = wit_packet(0x53, [8192, -8192, 16384, 0])
    mag = wit_packet(0x54, [100, -100, 50, 0])
    cycle = accel + gyro + angle
    # The first byte is the fuzzer's mode: bit 0 require_angle, bit 1 the rate, then the read size.
    return {
        "cycles": bytes([0x01]) + cycle * 3,
        "timed_cycles": bytes([0x01 | (10 << 2)]) + (time + cycle + mag) * 3,
        "no_angle": bytes([0x00 | (3 << 2)]) + (accel + gyro) * 3,
        "garbage_between": bytes([0x01 | (7 << 2)]) + cycle + b"\x55\x51\x00" + cycle + cycle,
    }


def slcan():
    lines = {
        "frames": "t1238DEADBEEF00112233\rT1234567820102\rr1230\rR123456780\r",
        "timestamped": "t1002AABB1234\rt10080102030405060708FFFF\r",
        "commands": "S6\rO\rL\rC\rF\rV\rN\rZ1\rZ0\r",
        "replies": "\r\a\rz\rZ\rF0A\rV1013\rNA123\r",
        "unsupported_malformed": "s011C\rM00000000\rt12\rt1239\rS9\r" + "t" * 40 + "\r",
        "crlf": "t1002AABB\r\nt1012AABB\r\n",
    }
    # The first byte is the fuzzer's read size.
    return {k: bytes([len(k)]) + v.encode() for k, v in lines.items()}


def wheel_frames():
    def frame(can_id, dlc, data, flags=0):
        return struct.pack("<I", can_id) + bytes([flags | dlc]) + data

    return {
        "wheel_command": frame(0x100, 8, struct.pack("<4h", 1000, -1000, 0, 500)),
        "heartbeat": frame(0x101, 3, bytes([7, 1, 1])),
        "drive_feedback": frame(0x180, 8, struct.pack("<4h", 300, -300, 1, 0)),
        "drive_status": frame(0x181, 4, bytes([5, 1, 0x03, 0x05])),
        "drive_fault": frame(0x080, 2, bytes([3, 0x10])),
        "extended": frame(0x18FF0000, 8, bytes(8), flags=0xA0),
        "remote": frame(0x101, 3, b"", flags=0x40),
    }


def speed_datagram():
    return {
        "speed": encode_datagram("speed", 1, [0.5, -0.25, 0.1], sender_time_ns=123456789),
        "pose": encode_datagram("pose", 2, [1.0, 2.0, 0.5, 0.3, 0.0, -0.1], sender_time_ns=5),
        "speed_hmac": encode_datagram("speed", 3, [0.0, 0.0, 0.0], KEY, sender_time_ns=7),
        "pose_hmac": encode_datagram("pose", 0xFFFFFFFF, [0, 0, 0, 0, 0, 0], KEY, sender_time_ns=-1),
    }


def fall_model():
    # The shipped model's header and metadata with every weight 0.0 (finite: a valid model that
    # compresses to nothing in git), and the real file cut after its header (a truncated one).
    real = (ROOT / "config" / "fall_model.bin").read_bytes()
    header = struct.unpack_from("<H", real, 10)[0]  # format 3: 256 bytes, counts at 152
    n_weights, n_meta = struct.unpack_from("<II", real, 152)
    meta = real[header + 4 * n_weights:header + 4 * n_weights + n_meta]
    body = real[:header] + bytes(4 * n_weights) + meta
    return {
        "zero_weights": body + struct.pack("<I", zlib.crc32(body)),
        "truncated": real[:512],
    }


def learning(samples, period_ns, path_crc, repetitions, eta):
    body = b"WKILC\r\n\x1a" + struct.pack("<IIIIQ", 1, samples, repetitions, path_crc, period_ns)
    body += struct.pack(f"<{3 * samples}d", *eta) + struct.pack("<27d", *[0.1 * i for i in range(27)])
    return body + struct.pack("<I", zlib.crc32(body))


def learnings():
    # The identity the fuzzer expects unrepaired: 10 samples, 10 ms, path CRC 0x12345678.
    return {
        "ten_samples": learning(10, 10_000_000, 0x12345678, 3, [0.01 * i for i in range(30)]),
        "empty": learning(0, 2_500_000, 0, 0, []),
    }


def config():
    return {
        "walkerd.toml": (ROOT / "config" / "walkerd.toml").read_text(),
        "small": '[robot]\nrobot_mass_kg = 30.0\n[loop]\nrate_hz = 100.0\n'
                 '[path]\nkind = "line"\n[path.line]\nspeed_mps = 0.3\n',
        "polyline": '[path]\nkind = "polyline"\n[path.polyline]\n'
                    'waypoints = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.5]]\n',
        "training": '[path]\nkind = "training"\n[supervisor]\nstart_mode = "active"\n',
        "bad_type": '[robot]\nrobot_mass_kg = "heavy"\nunknown_key = 1\n',
    }


def control_request():
    lines = ["status", "telemetry", "ping", "mode stop", "disarm", "mode track", "mode active",
             "arm", "reset-fault", "MODE  Track\r", "mode", "mode fly", "status now", "\tping ",
             "inject qp-failure 3", "inject overrun 1000", "inject overrun 0", "inject"]
    # File names from the words; blanks and control bytes as "_", the index keeps them apart.
    return {f"{i:02d}_" + re.sub(r"[^A-Za-z0-9-]+", "_", w).strip("_"): w
            for i, w in enumerate(lines)}


def qp_json():
    seeds = {p.name: p.read_text() for p in (ROOT / "tests" / "data" / "qp").glob("*.json")}
    seeds["warm_start"] = ('{"H":[[2,0.1],[0.1,1]],"g":[0.30000000000000004,-0.3333333333333333],'
                           '"A":[[1,1]],"lbA":[null],"ubA":[1],"lb":[null,0],"ub":[1,null],'
                           '"working_set":[[2,-1,0.5]]}')
    seeds["unconstrained"] = '{"H": [[1]], "g": [2]}'
    return seeds


def mcap_record(op, body):
    return bytes([op]) + struct.pack("<Q", len(body)) + body


def mcap_str(text):
    b = text.encode()
    return struct.pack("<I", len(b)) + b


def mcap():
    """Recordings after their magic (fuzz_mcap.cpp puts it in front): walkerd's channels with
    small schemas, a chunk with its CRC and one with CRC 0 (not checked), a closed file and one
    cut off. Uncompressed chunks: the fuzzer can mutate their records directly."""
    cycle_schema = ('{"type":"object","properties":{"t_s":{"type":["number","null"]},'
                    '"mode":{"type":"number"}},"required":["t_s","mode"],'
                    '"additionalProperties":false}')
    imu_schema = ('{"type":"object","properties":{"seq":{"type":"integer"},'
                  '"t_s":{"type":"number"},"az":{"type":"number"}},"required":["seq"]}')
    mark_schema = ('{"type":"object","properties":{"t_s":{"type":"number"},'
                   '"at_s":{"type":"number"},"label":{"enum":["fall","near-fall","no-fall"]}}}')
    head = mcap_record(0x01, mcap_str("") + mcap_str("walkerd"))
    meta = mcap_record(0x0C, mcap_str("walkerd") + struct.pack("<I", 0))
    defs = b""
    for sid, (name, schema, topic) in enumerate(
            [("walker.CycleRecord", cycle_schema, "/walker/cycle"),
             ("walker.ImuSample", imu_schema, "/walker/imu"),
             ("walker.Mark", mark_schema, "/walker/marks")], start=1):
        defs += mcap_record(0x03, struct.pack("<H", sid) + mcap_str(name) +
                            mcap_str("jsonschema") + mcap_str(schema))
        defs += mcap_record(0x04, struct.pack("<HH", sid, sid) + mcap_str(topic) +
                            mcap_str("json") + struct.pack("<I", 0))

    def message(channel, seq, t_ns, data):
        return mcap_record(0x05, struct.pack("<HIQQ", channel, seq, t_ns, t_ns) + data.encode())

    records = (message(1, 0, 0, '{"t_s":0,"mode":1}') +
               message(2, 0, 2500000, '{"seq":0,"t_s":0.0025,"az":9.81}') +
               message(1, 1, 10000000, '{"t_s":0.01,"mode":"TRACK"}') +
               message(3, 0, 10000000, '{"t_s":0.01,"at_s":0,"label":"fall"}'))

    def chunk(crc):
        return mcap_record(0x06, struct.pack("<QQQI", 0, 10000000, len(records), crc) +
                           mcap_str("") + struct.pack("<Q", len(records)) + records)

    data = head + meta + defs + chunk(zlib.crc32(records))
    end = mcap_record(0x0F, struct.pack("<I", 0))
    footer = mcap_record(0x02, struct.pack("<QQI", 0, 0, 0))
    magic = b"\x89MCAP0\r\n"
    return {"closed.bin": data + end + footer + magic,
            "killed.bin": data,
            "crc0.bin": head + defs + chunk(0) + end + footer + magic,
            "torn.bin": data[:-7]}


def write_dict(name, tokens):
    """A libFuzzer dictionary, tests/fuzz/NAME.dict: one quoted token a line."""
    def quote(t):
        return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\x{ord(c):02x}"
                             for c in t) + '"'
    lines = [f"# {name}: written by tests/fuzz/make_corpus.py"] + [quote(t) for t in sorted(set(tokens))]
    (ROOT / "tests" / "fuzz" / f"{name}.dict").write_text("\n".join(lines) + "\n")


def config_tokens():
    # Every section and key of the shipped configuration, and TOML's own syntax.
    tokens = set()
    for line in (ROOT / "config" / "walkerd.toml").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line.startswith("["):
            section = line.strip("[]")
            tokens.add(f"[{section}]")
            tokens.update(section.split("."))
        elif "=" in line:
            tokens.add(line.split("=", 1)[0].strip())
    return tokens | {"=", "[[", "]]", "{", "}", ",", '"', "'", '"""', "true", "false", "inf",
                     "-inf", "nan", "1e999", "0x7FFFFFFF", "-1", "0.0", "1979-05-27T07:32:00Z"}


def main():
    write("witmotion", witmotion())
    write("slcan", slcan())
    write("wheel_frames", wheel_frames())
    write("speed_datagram", speed_datagram())
    write("fall_model", fall_model())
    write("learning", learnings())
    write("config", config())
    write("control_request", control_request())
    write("qp_json", qp_json())
    write("mcap", mcap())
    write_dict("config", config_tokens())
    write_dict("qp_json", {'"H"', '"g"', '"A"', '"lbA"', '"ubA"', '"lb"', '"ub"', '"working_set"',
                           "null", "true", "false", "[", "]", "{", "}", ":", ",", "-1", "1e999",
                           "-0", "4294967296", "2147483648", "18446744073709551616", "0.5e-320"})
    write_dict("control_request", {"status", "telemetry", "ping", "mode", "stop", "track", "active",
                                   "arm", "disarm", "reset-fault", " ", "\t", "\r", "inject",
                                   "qp-failure", "overrun", "1000"})
    total = sum(f.stat().st_size for f in CORPUS.rglob("*") if f.is_file())
    print(f"make_corpus: {CORPUS.relative_to(ROOT)}: {total} bytes")


if __name__ == "__main__":
    main()
