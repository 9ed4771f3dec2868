#pragma once
// Columns of UTF-8 text on a terminal, for screens laid out to a width (walkerctl monitor): every
// character such a screen uses (ASCII, box and block elements, ±, θ, →, …) is one column wide,
// so a character's columns are its first byte's — continuation bytes (10xxxxxx) take none.
#include <cstddef>
#include <string>

namespace walker::util {

inline bool isUtf8Continuation(char c) noexcept {
  return (static_cast<unsigned char>(c) & 0xC0U) == 0x80U;
}

/// The columns `text` takes.
inline std::size_t displayColumns(const std::string& text) noexcept {
  std::size_t n = 0;
  for (const char c : text)
    if (!isUtf8Continuation(c)) ++n;
  return n;
}

/// The first `columns` columns of `text`, never a partial character.
inline std::string clipColumns(const std::string& text, std::size_t columns) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (isUtf8Continuation(text[i])) continue;
    if (n == columns) return text.substr(0, i);
    ++n;
  }
  return text;
}

}  // namespace walker::util
