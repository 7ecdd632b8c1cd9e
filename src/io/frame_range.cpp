// --frames A:B, as fuse, convert and bench --fusion take it.
#include <exception>
#include <string>

#include "depthnav/dataset.hpp"
#include "depthnav/error.hpp"

namespace depthnav {

void parse_frame_range(const std::string& text, int64_t& first, int64_t& last) {
  first = 0, last = -1;
  if (text.empty()) return;
  auto number = [&](const std::string& part) -> int64_t {
    size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    require(used > 0 && used == part.size() && v >= 0,
            "--frames: expected A:B with frame numbers >= 0, got '" + text + "'");
    return v;
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    first = last = number(text);
    return;
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  if (!a.empty()) first = number(a);
  if (!b.empty()) last = number(b);
  require(last < 0 || last >= first, "--frames: " + text + ": the last frame is before the first");
}

}  // namespace depthnav
