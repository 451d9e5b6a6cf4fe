// The WAV reader (POST /speech/recognize) on any bytes, and the resampling that follows it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "lfd/error.hpp"
#include "lfd/server/speech.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const lfd::server::Audio a = lfd::server::parse_wav(std::string(reinterpret_cast<const char*>(data), size));
    if (a.seconds() <= 2) (void)lfd::server::resample(a, lfd::server::kSpeechRate);
  } catch (const lfd::Error&) {
  }
  return 0;
}
