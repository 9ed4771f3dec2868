#pragma once
// The deterministic frame sequence of the interoperability tests; tests/interop/
// frame_sequence.py generates the same one in Python for the peers nobody here wrote.
#include <cstdint>

#include "walker/protocol/can_frame.hpp"

namespace walker::test {

inline protocol::CanFrame interopFrame(std::uint64_t i, std::uint64_t seed) {
  protocol::CanFrame f;
  f.extended = i % 3 == 0;
  f.remote = i % 17 == 5;
  f.id = static_cast<std::uint32_t>((i * 2654435761ULL + seed) &
                                    (f.extended ? 0x1FFFFFFFULL : 0x7FFULL));
  f.dlc = static_cast<std::uint8_t>(i % 9);
  for (std::uint8_t j = 0; j < f.dlc && !f.remote; ++j)
    f.data[j] = static_cast<std::uint8_t>((i * 31 + j * 7 + seed) & 0xFF);
  return f;
}

}  // namespace walker::test
