// A small buffered text writer with shortest round-trip numbers, flushing chunks to a sink
// (a file while writing outputs, a string in tests). Not public API.
#pragma once
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "depthnav/io.hpp"
#include "depthnav/types.hpp"

namespace depthnav::detail {

class TextWriter {
 public:
  explicit TextWriter(const TextSink& sink) : sink_(sink) { buffer_.reserve(kChunk + 4096); }
  ~TextWriter() = default;
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;

  void raw(std::string_view s) {
    buffer_.append(s);
    if (buffer_.size() >= kChunk) flush();
  }
  void raw(char c) {
    buffer_.push_back(c);
    if (buffer_.size() >= kChunk) flush();
  }
  template <typename T>
  void number(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) {
        raw("null");
        return;
      }
    }
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    raw(std::string_view(buf, r.ptr - buf));
  }
  void vec3(const Vec3f& v, std::string_view open = "[", std::string_view sep = ", ",
            std::string_view close = "]") {
    raw(open);
    number(v.x());
    raw(sep);
    number(v.y());
    raw(sep);
    number(v.z());
    raw(close);
  }
  template <typename Seq>
  void int_list(const Seq& seq) {
    raw('[');
    bool first = true;
    for (auto x : seq) {
      if (!first) raw(", ");
      first = false;
      number(x);
    }
    raw(']');
  }
  // Hands the buffered text to the sink; call once more at the end.
  void flush() {
    if (!buffer_.empty()) sink_(buffer_);
    buffer_.clear();
  }

 private:
  static constexpr size_t kChunk = 1 << 18;
  const TextSink& sink_;
  std::string buffer_;
};

// Collects a writer's output in a string.
template <typename F>
std::string to_string(F&& produce) {
  std::string out;
  const TextSink sink = [&out](std::string_view chunk) { out.append(chunk); };
  produce(sink);
  return out;
}

}  // namespace depthnav::detail
