// Error types that map onto the exit codes of INTERFACE.md.
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>

namespace slosh {

/// Text for a one-line message: control characters (C0 and DEL) written as \n, \r, \t or
/// \xHH, so that text echoed from the input (a key, a value, a file name) can neither break the
/// line nor send a terminal escape; at most max_bytes of it kept (cut at a character boundary),
/// with the count of the bytes left out.
inline std::string escaped(const std::string& text, std::size_t max_bytes = 2000) {
  std::string out;
  std::size_t i = 0;
  for (; i < text.size() && out.size() < max_bytes; ++i) {
    const auto b = static_cast<unsigned char>(text[i]);
    if (b == '\n') {
      out += "\\n";
    } else if (b == '\r') {
      out += "\\r";
    } else if (b == '\t') {
      out += "\\t";
    } else if (b < 0x20 || b == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[b >> 4];
      out += hex[b & 0xf];
    } else {
      out += static_cast<char>(b);
    }
  }
  // not within a UTF-8 sequence: back to the start of the character that was cut
  while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xc0) == 0x80 && !out.empty()) {
    out.pop_back();
    --i;
  }
  if (i < text.size()) out += " ... (" + std::to_string(text.size() - i) + " more bytes)";
  return out;
}

/// Bad input: unknown key, value out of range, malformed file (exit code 2).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The per-step energy-balance check failed (exit code 3).
struct BalanceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The simulation diverged: NaN, particle outside the tank, collapsed time step (exit code 4).
struct DivergenceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A run was stopped by SIGINT, SIGTERM or SIGHUP after writing its checkpoint (exit code 128 +
/// the signal number, the shell's convention).
struct InterruptedError : std::runtime_error {
  InterruptedError(const std::string& what, int sig) : std::runtime_error(what), signal(sig) {}
  int signal;
};

}  // namespace slosh
