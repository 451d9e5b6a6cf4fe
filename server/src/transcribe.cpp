// lfd-transcribe FILE.wav...: recognise each file with the command grammar; one JSON line per file:
// {"file", "text", "command", "ms"} ("text" empty and "rejected" true for speech outside the grammar;
// "heard" is what the grammar decoder made of it, "margin" its score against the phone loop and
// "phone_errors" the phone loop's phone error rate against it: measures of the rejection; "stop_spotted":
// the keyword spotter heard "stop").
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/error.hpp"
#include "lfd/server/speech.hpp"

using namespace lfd;
using namespace lfd::server;

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::fprintf(stderr, "usage: lfd-transcribe FILE.wav...\n");
    return argc < 2 ? 2 : 0;
  }
  try {
    const Config cfg = load_config(LFD_DEFAULT_CONFIG);
    const CommandGrammar grammar(cfg.objects);
    SphinxRecognizer rec(grammar);
    int failed = 0;
    for (int i = 1; i < argc; ++i) {
      nlohmann::json j = {{"file", argv[i]}};
      try {
        std::ifstream in(argv[i], std::ios::binary);
        if (!in) throw Error(std::string("cannot read '") + argv[i] + "'");
        std::stringstream ss;
        ss << in.rdbuf();
        const Audio a = parse_wav(ss.str());
        const auto t0 = std::chrono::steady_clock::now();
        const auto hyps = rec.recognize(a);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        std::string text, heard, command;
        double margin = 0, phone_errors = 0;
        bool spotted = false;
        for (const auto& h : hyps) {
          if (h.keyword) {
            spotted = true;
            continue;
          }
          text += (text.empty() ? "" : " ") + h.text;
          heard += (heard.empty() ? "" : " ") + h.heard;
          margin = h.margin;
          phone_errors = h.phone_errors;
        }
        if (!text.empty()) {
          try {
            command = command_name(grammar.parse(text).type);
          } catch (const Error&) {
          }
        }
        j["text"] = text;
        j["command"] = command.empty() ? nlohmann::json(nullptr) : nlohmann::json(command);
        j["ms"] = ms;
        j["heard"] = heard;
        j["margin"] = margin;
        j["phone_errors"] = phone_errors;
        j["rejected"] = text.empty();
        j["stop_spotted"] = spotted;  // the fast "stop" (it halts a moving robot whatever the grammar heard)
        j["seconds"] = a.seconds();
      } catch (const std::exception& e) {
        j["error"] = e.what();
        ++failed;
      }
      std::printf("%s\n", j.dump().c_str());
      std::fflush(stdout);
    }
    return failed ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-transcribe: %s\n", e.what());
    return 2;
  }
}
