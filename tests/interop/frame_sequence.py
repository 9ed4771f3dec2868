"""The deterministic frame sequence both sides of an interoperability test generate
(tests/hal/interop_frames.hpp is the same in C++): standard, extended and remote frames, every
DLC, data bytes that cover the whole byte range."""

import can


def frame(i: int, seed: int) -> can.Message:
    extended = i % 3 == 0
    remote = i % 17 == 5
    ident = (i * 2654435761 + seed) & (0x1FFFFFFF if extended else 0x7FF)
    dlc = i % 9
    data = None if remote else bytes(((i * 31 + j * 7 + seed) & 0xFF) for j in range(dlc))
    return can.Message(arbitration_id=ident, is_extended_id=extended, is_remote_frame=remote,
                       dlc=dlc, data=data)


def same(a: can.Message, b: can.Message) -> bool:
    return (a.arbitration_id == b.arbitration_id and a.is_extended_id == b.is_extended_id
            and a.is_remote_frame == b.is_remote_frame and a.dlc == b.dlc
            and (a.is_remote_frame or bytes(a.data) == bytes(b.data)))
