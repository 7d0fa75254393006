// Error types that map onto the exit codes of INTERFACE.md.
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>

namespace slosh {

/// Text for a one-line message: control characters (C0 and DEL) written as \n, \r, \t or
/// \xHH, so that text echoed from the input (a key, a value, a file name) can neither break the
/// line nor send a terminal escape; at most max_bytes of it kept (never cutting an escape or a
/// UTF-8 sequence), with the count of the bytes left out.
inline std::string escaped(const std::string& text, std::size_t max_bytes = 2000) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::string piece;
    std::size_t used = 1;
    if (b == '\n') {
      piece = "\\n";
    } else if (b == '\r') {
      piece = "\\r";
    } else if (b == '\t') {
      piece = "\\t";
    } else if (b < 0x20 || b == 0x7f) {
      static const char* hex = "0123456789abcdef";
      piece = {'\\', 'x', hex[b >> 4], hex[b & 0xf]};
    } else {
      // a UTF-8 sequence whole (its lead byte and the continuation bytes that follow)
      const std::size_t len = b < 0xc0 ? 1 : b < 0xe0 ? 2 : b < 0xf0 ? 3 : 4;
      while (used < len && i + used < text.size() &&
             (static_cast<unsigned char>(text[i + used]) & 0xc0) == 0x80) {
        ++used;
      }
      piece = text.substr(i, used);
    }
    if (out.size() + piece.size() > max_bytes) break;
    out += piece;
    i += used;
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
