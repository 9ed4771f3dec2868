"""A small MCAP reader (https://mcap.dev/spec, major version 0) for the trainer's recordings
(tools/fall/recordings.py; docs/telemetry.md, "MCAP recordings (issue 23)").

Pure Python, zstd through Debian's python3-zstandard (only when a chunk is zstd-compressed).
Read front to back, as a streaming viewer reads — the magic, then record after record, each
chunk's CRC-32 of its uncompressed records checked, its messages taken in order — so the summary
at the end is never needed:

* a file that ends inside a record (the writer was killed, or is still writing) is read up to
  its last complete record — in practice its last complete chunk — and says so:
  `McapFile.truncated` = (offset of the first byte not used, what was cut);
* anything that cannot be right (a CRC mismatch, an opcode the spec does not define, a length
  that does not fit its record, a compression it does not know, a message on an unknown
  channel, no magic after the footer) raises `McapCorrupt` with the byte offset; the messages
  read before it are in the exception's `partial`;
* not an MCAP file at all (no magic at its start): `McapError`.

    f = read("run.mcap", topics={"/walker/imu", "/walker/marks"})
    f.channels[1].topic, f.messages[0].topic, f.messages[0].log_time, f.messages[0].data,
    f.metadata["walkerd"]["patient_id"]

`python3 tools/fall/mcap.py FILE.mcap` prints a summary (channels, message counts, metadata).
"""
from __future__ import annotations

import dataclasses
import json
import struct
import sys
import zlib

MAGIC = b"\x89MCAP0\r\n"

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 0x07, 0x08, 0x09, 0x0A
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = (0x0B, 0x0C, 0x0D,
                                                                                 0x0E, 0x0F)
OP_NAMES = {OP_HEADER: "header", OP_FOOTER: "footer", OP_SCHEMA: "schema", OP_CHANNEL: "channel",
            OP_MESSAGE: "message", OP_CHUNK: "chunk", OP_MESSAGE_INDEX: "message index",
            OP_CHUNK_INDEX: "chunk index", OP_ATTACHMENT: "attachment",
            OP_ATTACHMENT_INDEX: "attachment index", OP_STATISTICS: "statistics",
            OP_METADATA: "metadata", OP_METADATA_INDEX: "metadata index",
            OP_SUMMARY_OFFSET: "summary offset", OP_DATA_END: "data end"}
RECORD_HEADER = 9  # opcode u8, content length u64
IN_CHUNK = (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE)  # the only records a chunk may hold (the spec)
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")


class McapError(Exception):
    """Not an MCAP file (or not readable at all)."""


class McapCorrupt(McapError):
    """A record that cannot be right, at `offset` (bytes from the file's start)."""

    def __init__(self, offset: int, what: str, partial: "McapFile | None" = None):
        super().__init__(f"byte {offset}: {what}")
        self.offset = offset
        self.what = what
        self.partial = partial


@dataclasses.dataclass
class Schema:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclasses.dataclass
class Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict
    schema_name: str = ""
    schema_encoding: str = ""


@dataclasses.dataclass
class Message:
    topic: str
    channel_id: int
    sequence: int
    log_time: int  # ns
    publish_time: int  # ns
    data: object  # json-decoded for message_encoding "json", else the bytes


@dataclasses.dataclass
class McapFile:
    path: str
    size: int = 0
    profile: str = ""
    library: str = ""
    schemas: dict = dataclasses.field(default_factory=dict)  # id → Schema
    channels: dict = dataclasses.field(default_factory=dict)  # id → Channel
    messages: list = dataclasses.field(default_factory=list)  # Message, in file order
    metadata: dict = dataclasses.field(default_factory=dict)  # record name → {key: value}
    chunks: int = 0  # complete, intact chunks read
    uncompressed_bytes: int = 0  # of those chunks' records
    complete: bool = False  # data end, summary, footer and the closing magic: the writer closed it
    truncated: tuple | None = None  # (offset of the first byte not used, what was cut off)
    skipped: dict = dataclasses.field(default_factory=dict)  # messages not decoded, by topic

    def topic(self, name: str) -> list:
        return [m for m in self.messages if m.topic == name]

    def channel_by_topic(self, name: str) -> Channel | None:
        return next((c for c in self.channels.values() if c.topic == name), None)


class _Cursor:
    """Fields of one record's content; a field that runs past the record raises McapCorrupt
    at the record's offset."""

    def __init__(self, buf, start: int, end: int, where: int, what: str):
        self.buf, self.start, self.pos, self.end = buf, start, start, end
        self.where, self.what = where, what

    def take(self, n: int):
        if self.pos + n > self.end:
            raise McapCorrupt(self.where, f"{self.what}: a field of {n} bytes at content byte "
                                          f"{self.pos - self.start} runs past the record's end "
                                          f"({self.end - self.start} bytes)")
        b = self.buf[self.pos:self.pos + n]
        self.pos += n
        return b

    def u16(self):
        return struct.unpack("<H", self.take(2))[0]

    def u32(self):
        return struct.unpack("<I", self.take(4))[0]

    def u64(self):
        return struct.unpack("<Q", self.take(8))[0]

    def string(self):
        raw = bytes(self.take(self.u32()))
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise McapCorrupt(self.where, f"{self.what}: a string is not UTF-8 ({e})") from None

    def bytes_(self):
        return bytes(self.take(self.u32()))

    def string_map(self):
        n = self.u32()
        inner = _Cursor(self.buf, self.pos, self.pos + n, self.where, self.what)
        self.take(n)
        out = {}
        while inner.pos < inner.end:
            k = inner.string()
            out[k] = inner.string()
        return out


class _Reader:
    def __init__(self, path: str, topics, decode: bool):
        self.f = McapFile(path=path)
        self.topics = set(topics) if topics is not None else None
        self.decode = decode

    def fail(self, offset: int, what: str):
        raise McapCorrupt(offset, what, self.f)

    def schema(self, c: _Cursor):
        s = Schema(c.u16(), c.string(), c.string(), c.bytes_())
        if s.id == 0:
            self.fail(c.where, "schema id 0 (reserved: no schema)")
        old = self.f.schemas.get(s.id)
        if old is not None and (old.name, old.encoding, old.data) != (s.name, s.encoding, s.data):
            self.fail(c.where, f"schema {s.id} redefined with other content")
        self.f.schemas[s.id] = s

    def channel(self, c: _Cursor):
        ch = Channel(c.u16(), c.u16(), c.string(), c.string(), c.string_map())
        if ch.schema_id != 0:
            s = self.f.schemas.get(ch.schema_id)
            if s is None:
                self.fail(c.where, f"channel {ch.id} ({ch.topic}) names schema {ch.schema_id}, "
                                   "not defined before it")
            ch.schema_name, ch.schema_encoding = s.name, s.encoding
        old = self.f.channels.get(ch.id)
        if old is not None and (old.topic, old.schema_id, old.message_encoding) != \
                (ch.topic, ch.schema_id, ch.message_encoding):
            self.fail(c.where, f"channel {ch.id} redefined ({old.topic} → {ch.topic})")
        self.f.channels[ch.id] = ch

    def message(self, buf, start: int, end: int, where: int):
        if end - start < _MSG.size:
            self.fail(where, f"message: {end - start} bytes, shorter than its "
                             f"{_MSG.size}-byte fields")
        cid, seq, log_time, pub_time = _MSG.unpack_from(buf, start)
        ch = self.f.channels.get(cid)
        if ch is None:
            self.fail(where, f"message on channel {cid}, not defined before it")
        if self.topics is not None and ch.topic not in self.topics:
            self.f.skipped[ch.topic] = self.f.skipped.get(ch.topic, 0) + 1
            return
        data = bytes(buf[start + _MSG.size:end])
        if self.decode and ch.message_encoding == "json":
            try:
                data = json.loads(data)
            except ValueError as e:
                self.fail(where, f"channel {ch.topic}: message {seq} (log time "
                                 f"{log_time * 1e-9:.6f} s) is not JSON ({e})")
        self.f.messages.append(Message(ch.topic, cid, seq, log_time, pub_time, data))

    def chunk(self, c: _Cursor, where: int):
        c.u64(), c.u64()  # message start / end time
        size = c.u64()
        crc = c.u32()
        compression = c.string()
        n = c.u64()
        records = c.take(n)
        if c.pos != c.end:
            self.fail(where, f"chunk: {c.end - c.pos} bytes after its records")
        if compression == "":
            raw = bytes(records)
        elif compression == "zstd":
            try:
                import zstandard  # Debian's python3-zstandard (tools/install-deps.sh)
            except ImportError:
                raise McapError(f"{self.f.path}: a zstd chunk, and python3-zstandard is not "
                                "installed (tools/install-deps.sh --with-training)") from None
            try:
                raw = zstandard.ZstdDecompressor().decompress(bytes(records),
                                                              max_output_size=size)
            except zstandard.ZstdError as e:
                self.fail(where, f"chunk: zstd cannot decompress it ({e})")
        else:
            self.fail(where, f"chunk: compression \"{compression}\" (this reader knows zstd and "
                             "none)")
        if len(raw) != size:
            self.fail(where, f"chunk: {len(raw)} bytes uncompressed, its header says {size}")
        if crc != 0 and zlib.crc32(raw) != crc:
            self.fail(where, f"chunk: CRC mismatch (uncompressed 0x{zlib.crc32(raw):08x}, "
                             f"header 0x{crc:08x})")
        # Records inside: offsets reported as the chunk's own (its content is compressed).
        pos = 0
        while pos < len(raw):
            if pos + RECORD_HEADER > len(raw):
                self.fail(where, f"chunk: a record header cut at uncompressed byte {pos}")
            op, length = _REC.unpack_from(raw, pos)
            body = pos + RECORD_HEADER
            if body + length > len(raw):
                self.fail(where, f"chunk: record at uncompressed byte {pos} ({length} bytes) "
                                 "runs past the chunk's end")
            what = f"chunk, {OP_NAMES.get(op, f'opcode 0x{op:02x}')} at uncompressed byte {pos}"
            if op == OP_MESSAGE:
                self.message(raw, body, body + length, where)
            elif op == OP_SCHEMA:
                self.schema(_Cursor(raw, body, body + length, where, what))
            elif op == OP_CHANNEL:
                self.channel(_Cursor(raw, body, body + length, where, what))
            else:
                self.fail(where, f"{what}: not allowed in a chunk (schema, channel and message "
                                 "records only)")
            pos = body + length
        self.f.chunks += 1
        self.f.uncompressed_bytes += size

    def run(self, buf) -> McapFile:
        f = self.f
        f.size = len(buf)
        if len(buf) < len(MAGIC) or bytes(buf[:len(MAGIC)]) != MAGIC:
            raise McapError(f"{f.path}: not an MCAP file (no magic at its start)")
        pos = len(MAGIC)
        seen_header = in_summary = False
        data_crc = None  # the data section's CRC-32, up to the data end record
        while True:
            if pos == len(buf):
                f.truncated = (pos, "the file ends after a complete record, before its footer")
                return f
            if pos + RECORD_HEADER > len(buf):
                f.truncated = (pos, f"a record header cut off ({len(buf) - pos} of "
                                    f"{RECORD_HEADER} bytes)")
                return f
            op, length = _REC.unpack_from(buf, pos)
            body = pos + RECORD_HEADER
            name = OP_NAMES.get(op)
            if name is None:
                if 0x80 <= op <= 0xFF:  # private records: skipped, as the spec says
                    if body + length > len(buf):
                        f.truncated = (pos, f"private record 0x{op:02x} cut off")
                        return f
                    pos = body + length
                    continue
                self.fail(pos, f"opcode 0x{op:02x} is not an MCAP record")
            if body + length > len(buf):
                f.truncated = (pos, f"{name} record cut off ({len(buf) - body} of {length} "
                                    "bytes)")
                return f
            if not seen_header and op != OP_HEADER:
                self.fail(pos, f"{name} record before the header")
            c = _Cursor(buf, body, body + length, pos, name)
            if op == OP_HEADER:
                if seen_header:
                    self.fail(pos, "a second header")
                seen_header = True
                f.profile, f.library = c.string(), c.string()
            elif op == OP_CHUNK:
                if in_summary:
                    self.fail(pos, "a chunk in the summary section")
                self.chunk(c, pos)
            elif op == OP_MESSAGE:
                self.message(buf, body, body + length, pos)
            elif op == OP_SCHEMA:
                self.schema(c)
            elif op == OP_CHANNEL:
                self.channel(c)
            elif op == OP_METADATA:
                md_name = c.string()
                f.metadata[md_name] = c.string_map()
            elif op == OP_DATA_END:
                crc = c.u32()
                data_crc = zlib.crc32(buf[:pos])
                if crc != 0 and crc != data_crc:
                    self.fail(pos, f"data end: data section CRC 0x{crc:08x}, the bytes before "
                                   f"it give 0x{data_crc:08x}")
                in_summary = True
            elif op == OP_FOOTER:
                s_start = c.u64()
                c.u64()  # summary offset start
                s_crc = c.u32()
                if s_start != 0 and s_crc != 0:
                    if s_start > pos:
                        self.fail(pos, f"footer: summary start {s_start} after the footer")
                    got = zlib.crc32(buf[s_start:body + 16])
                    if got != s_crc:
                        self.fail(pos, f"footer: summary CRC 0x{s_crc:08x}, the summary gives "
                                       f"0x{got:08x}")
                end = body + length
                if bytes(buf[end:end + len(MAGIC)]) != MAGIC:
                    if len(buf) - end < len(MAGIC) and MAGIC.startswith(bytes(buf[end:])):
                        f.truncated = (end, "the closing magic cut off")
                        return f
                    self.fail(end, "no magic after the footer")
                if end + len(MAGIC) != len(buf):
                    self.fail(end + len(MAGIC), f"{len(buf) - end - len(MAGIC)} bytes after "
                                                "the closing magic")
                f.complete = data_crc is not None
                return f
            # Message index, chunk index, attachment (index), statistics, metadata index,
            # summary offset: their content is not needed front to back.
            pos = body + length


def read(path: str, topics=None, decode: bool = True) -> McapFile:
    """The whole file at `path`: schemas, channels, messages (only `topics`' when given; the
    others counted in `skipped`), metadata. JSON messages are decoded unless decode=False."""
    try:
        with open(path, "rb") as fh:
            buf = memoryview(fh.read())
    except OSError as e:
        raise McapError(f"{path}: cannot read ({e.strerror})") from None
    return _Reader(path, topics, decode).run(buf)


def main(argv) -> int:
    if len(argv) != 2:
        print("usage: mcap.py FILE.mcap", file=sys.stderr)
        return 2
    try:
        f = read(argv[1], decode=False)
    except McapCorrupt as e:
        print(f"{argv[1]}: corrupt at {e}", file=sys.stderr)
        f = e.partial
        if f is None:
            return 1
    except McapError as e:
        print(e, file=sys.stderr)
        return 1
    counts: dict = {}
    for m in f.messages:
        counts[m.topic] = counts.get(m.topic, 0) + 1
    print(f"{f.path}: {f.size} bytes, {f.chunks} chunks ({f.uncompressed_bytes} bytes "
          f"uncompressed), profile \"{f.profile}\", library \"{f.library}\", "
          f"{'complete' if f.complete else 'not closed'}")
    if f.truncated:
        print(f"  truncated at byte {f.truncated[0]}: {f.truncated[1]}")
    for c in sorted(f.channels.values(), key=lambda c: c.id):
        print(f"  channel {c.id} {c.topic} ({c.schema_name}, {c.message_encoding}): "
              f"{counts.get(c.topic, 0)} messages")
    for name, md in f.metadata.items():
        print(f"  metadata {name}: {json.dumps(md)[:200]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
