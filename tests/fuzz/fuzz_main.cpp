// One libFuzzer target; FUZZ_TARGET names the entry point (see fuzz_targets.hpp).
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  depthnav::fuzz::FUZZ_TARGET(data, size);
  return 0;
}
