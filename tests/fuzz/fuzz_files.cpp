// The loaders of the data directory's files: a skill (skill.json) and a demonstration, from any text.
// The first byte picks the loader.
#include <cstddef>
#include <cstdint>
#include <string>

#include "lfd/demonstration.hpp"
#include "lfd/error.hpp"
#include "lfd/skill.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (data[0] & 1) {
      (void)lfd::skill_from_text(text);
    } else {
      const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (!j.is_discarded()) (void)lfd::demonstration_from_json(j);
    }
  } catch (const lfd::Error&) {
  }
  return 0;
}
