// The command grammar on any text: parse (an lfd::Error with suggestions, or a command) and complete.
#include <cstddef>
#include <cstdint>
#include <string>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const lfd::Config cfg = lfd::load_config(LFD_DEFAULT_CONFIG);
  static const lfd::CommandGrammar grammar(cfg.objects);
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)grammar.parse(text);
  } catch (const lfd::Error&) {
  }
  (void)grammar.complete(text.substr(0, 64));
  return 0;
}
