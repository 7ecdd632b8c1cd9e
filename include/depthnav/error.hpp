// depthnav: the one error type of the library.
#pragma once
#include <stdexcept>
#include <string>

namespace depthnav {

// Thrown by every library function on bad input or an I/O failure. The message is one line that
// names the file or option and the problem, e.g. "scene.png: not a PNG file". The CLI prints it as
// "depthnav: error: <message>" and exits with code 2.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws Error(message) unless condition holds. The const char* form builds no string unless it
// throws (for checks inside loops).
void require(bool condition, const std::string& message);
inline void require(bool condition, const char* message) {
  if (!condition) throw Error(message);
}

}  // namespace depthnav
