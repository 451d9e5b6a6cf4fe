// Test helper: make-speech-wav OUT.wav [--rate R] ITEM... where ITEM is a sentence to speak (espeak-ng,
// US voice), "pause:S" for S seconds of quiet or "file:WAV" for a recording (a real person's); the whole
// file gets a 25 dB noise floor.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "speech/corpus.hpp"

using namespace lfd::server;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: make-speech-wav OUT.wav [--rate R] (\"sentence\" | pause:S | file:WAV)...\n");
    return 2;
  }
  int rate = kSpeechRate;
  Audio all{kSpeechRate, {}};
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rate" && i + 1 < argc) {
      rate = std::stoi(argv[++i]);
    } else if (a.rfind("pause:", 0) == 0) {
      all.samples.insert(all.samples.end(), static_cast<size_t>(std::stod(a.substr(6)) * kSpeechRate), 0);
    } else if (a.rfind("file:", 0) == 0) {
      std::ifstream in(a.substr(5), std::ios::binary);
      if (!in) {
        std::fprintf(stderr, "make-speech-wav: cannot read %s\n", a.substr(5).c_str());
        return 1;
      }
      std::ostringstream bytes;
      bytes << in.rdbuf();
      const Audio clip = resample(parse_wav(bytes.str()), kSpeechRate);
      all.samples.insert(all.samples.end(), clip.samples.begin(), clip.samples.end());
    } else {
      const lfd::test::Utterance u = lfd::test::make_utterance(a, "en-us", 160, 1, 0.0, 0.0);
      all.samples.insert(all.samples.end(), u.audio.samples.begin(), u.audio.samples.end());
    }
  }
  // The voiced level of the whole file sets the noise floor (quiet stretches get the same noise).
  const Audio out = resample(add_noise(all, 25, 7), rate);
  std::ofstream(argv[1], std::ios::binary) << wav_bytes(out);
  std::printf("%s: %.2f s at %d Hz\n", argv[1], out.seconds(), rate);
  return 0;
}
