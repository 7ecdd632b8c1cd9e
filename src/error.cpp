#include "depthnav/error.hpp"

namespace depthnav {

void require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace depthnav
