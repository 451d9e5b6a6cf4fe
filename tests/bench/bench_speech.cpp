// lfd-bench-speech: speech figures, JSON on stdout.
//   rtf:     real-time factor of the recogniser (three decoders) on one core, over synthesized commands;
//   latency: a real-time server; a WebSocket client streams synthesized commands in 20 ms chunks at
//            real-time pace; from the end of each utterance's voice to the client's {"type": "reply"};
//   stop:    during a reproduction the client says "stop": from the onset of the word to the state
//            stream showing the robot stopped (mode "correcting", arms held);
//   real_stop: the same with every recording of a person saying "stop" in tests/data/speech-commands-dev
//            (how many halted the robot, and onset -> halt of those that did; those halted before the
//            voice began, when the voice detector opened on the microphone's noise floor, are counted
//            apart);
//   real_noise: the background-noise recordings as a room's noise, 3 s of it before a reproduction and
//            1.5 s during it: how many halt the robot.
//   build/lfd-bench-speech [--quick | --latency]   (--latency: rtf and latency only; LFD_BENCH_TRACE=1: every message read while speaking, on stderr;
//                                         LFD_BENCH_ONLY=TEXT: only the real clips whose file name holds TEXT)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "lfd/command.hpp"
#include "lfd/config.hpp"
#include "lfd/realtime.hpp"
#include "lfd/server/http.hpp"
#include "bench/stats.hpp"
#include "server/client.hpp"
#include "server/running.hpp"
#include "speech/corpus.hpp"

using namespace lfd;
using namespace lfd::server;
using namespace lfd::test;
namespace fs = std::filesystem;
using clk = std::chrono::steady_clock;

namespace {


// Stream an utterance in real time (20 ms chunks) and read the stream until pred holds; one thread does
// both (a Beast WebSocket must not be read and written from two threads). Returns the message and when
// it arrived. The whole utterance is sent even when pred held before its end, as a person goes on
// speaking: a stream cut inside a word leaves its voice detector open into the next utterance.
template <class P>
std::optional<std::pair<json, clk::time_point>> say_until(WsClient& c, const Audio& a, P pred) {
  const auto t0 = clk::now();
  static const bool trace = std::getenv("LFD_BENCH_TRACE") != nullptr;
  std::optional<std::pair<json, clk::time_point>> hit;
  auto check_available = [&] {
    while (c.sock.available() > 0) {
      json m = c.read();
      if (trace) std::fprintf(stderr, "  %s\n", m["type"] == "state" ? ("state " + m["state"]["mode"].dump()).c_str() : m.dump().substr(0, 300).c_str());
      if (!hit && pred(m)) hit = std::make_pair(std::move(m), clk::now());
    }
  };
  for (size_t off = 0; off < a.samples.size(); off += 320) {
    const size_t n = std::min<size_t>(320, a.samples.size() - off);
    // Until this chunk is due, what arrives is read within a millisecond (read only between writes,
    // a message was timed up to a chunk, 20 ms, late).
    const auto due = t0 + std::chrono::microseconds(static_cast<long>((off + n) * 1e6 / kSpeechRate));
    while (clk::now() < due) {
      check_available();
      std::this_thread::sleep_until(std::min(due, clk::now() + std::chrono::milliseconds(1)));
    }
    c.ws.binary(true);
    c.ws.write(net::buffer(a.samples.data() + off, n * 2));
    check_available();
  }
  if (hit) return hit;
  if (auto m = c.until(pred)) return std::make_pair(std::move(*m), clk::now());
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const bool latency_only = argc > 1 && std::string(argv[1]) == "--latency";
  try {
    const CommandGrammar grammar(load_config().objects);
    // Real-time factor on one core.
    std::vector<std::string> sentences = {"pay attention", "start demonstration", "stop demonstration", "the blue block is very important",
                                          "the position of the right hand is unimportant", "show me what you've learned", "imitate",
                                          "move a step forward", "not like that", "forget everything"};
    if (quick) sentences.resize(2);
    SphinxRecognizer rec(grammar);
    double audio = 0, busy = 0;
    for (size_t i = 0; i < sentences.size(); ++i) {
      const Utterance u = make_utterance(sentences[i], us_voices()[i % 3], 160, static_cast<unsigned>(i));
      const auto t0 = clk::now();
      (void)rec.recognize(u.audio);
      busy += std::chrono::duration<double>(clk::now() - t0).count();
      audio += u.audio.seconds();
    }
    const json rtf = {{"audio_s", audio}, {"decode_s", busy}, {"real_time_factor", busy / audio}};
    std::fprintf(stderr, "rtf %.3f\n", busy / audio);

    // A real-time server with a taught skill.
    AppOptions o;
    o.data_dir = (fs::temp_directory_path() / ("lfd-bench-speech-" + std::to_string(::getpid()))).string();
    fs::remove_all(o.data_dir);
    teach_skill_into(o);
    App app(o);
    HttpServer http(app, "127.0.0.1", 0);
    app.start();
    http.start();
    WsClient c(http.port(), app.token());
    // A dictation stream (the recogniser's cepstral mean adapts to the voice and microphone of a stream).
    auto start_dictation = [&] {
      c.ws.text(true);
      c.ws.write(net::buffer(std::string(R"({"type":"audio_start"})")));
      if (!c.until([](const json& m) { return m["type"] == "audio_ready"; })) throw std::runtime_error("no audio_ready");
    };
    auto end_dictation = [&] {
      c.ws.text(true);
      c.ws.write(net::buffer(std::string(R"({"type":"audio_end"})")));
    };
    start_dictation();
    // Latency: commands that are accepted in turn (learning mode and back).
    std::vector<double> latency;
    const std::vector<std::string> turns = {"pay attention", "that's all"};
    const int rounds = quick ? 1 : 20;
    for (int r = 0; r < rounds; ++r)
      for (const auto& t : turns) {
        const Utterance u = make_utterance(t, us_voices()[r % 3], 160, static_cast<unsigned>(100 + r), 0.3, 0.8);
        const auto voice_end = clk::now() + std::chrono::microseconds(static_cast<long>(u.speech_end * 1e6));
        const auto reply = say_until(c, u.audio, [](const json& m) { return m["type"] == "reply" || (m["type"] == "recognized" && m["rejected"] == true); });
        if (reply && reply->first["type"] == "reply") latency.push_back(std::chrono::duration<double, std::milli>(reply->second - voice_end).count());
        else std::fprintf(stderr, "not recognised: %s\n", t.c_str());
      }
    std::fprintf(stderr, "end of utterance -> reply: %zu measured\n", latency.size());
    if (latency_only) {
      const json out = {{"benchmark", "lfd-bench-speech"}, {"recognition", rtf}, {"end_of_utterance_to_reply", percentiles(latency, "ms")}};
      std::printf("%s\n", out.dump(2).c_str());
      http.stop();
      app.stop();
      fs::remove_all(o.data_dir);
      return 0;
    }
    // Stop: imitate, then "stop" 1.5 s into the reproduction; from the voice's onset to the state stream
    // showing the robot halted (mode "correcting"). Returns whether it halted.
    int before_voice = 0;
    auto stop_round = [&](const Audio& a, double onset_s, const std::string& who, std::vector<double>& ms) {
      // Frames queued while nobody read are stale: wait for one made after "imitate".
      const auto since = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
      const json imitated = request(http.port(), http::verb::post, "/api/v1/commands", R"({"text":"imitate"})", app.token()).j();
      if (imitated["mode"] != "reproducing") throw std::runtime_error("imitate failed: " + imitated.dump());
      if (!c.until([&](const json& m) { return m["type"] == "state" && m["stamp_us"].get<int64_t>() >= since && m["state"]["mode"] == "reproducing"; }))
        throw std::runtime_error("no reproduction");
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));
      const auto onset = clk::now() + std::chrono::microseconds(static_cast<long>(onset_s * 1e6));
      const auto halted = say_until(c, a, [](const json& m) { return m["type"] == "state" && m["state"]["mode"] != "reproducing"; });
      const bool ok = halted && halted->first["state"]["mode"] == "correcting";
      const double after = ok ? std::chrono::duration<double, std::milli>(halted->second - onset).count() : 0;
      std::fprintf(stderr, "stop (%s): %s %.0f ms\n", who.c_str(), halted ? halted->first["state"]["mode"].get<std::string>().c_str() : "not halted", after);
      // Halted before the voice began (the detector opened on the noise floor at the stream's start):
      // counted, not timed.
      if (ok && after >= 0) ms.push_back(after);
      if (ok && after < 0) ++before_voice;
      // Back to idle for the next round: continue after every halt (a late result of the same clip may
      // halt the resumed reproduction again), wait for the end.
      if (!ok) (void)request(http.port(), http::verb::post, "/api/v1/commands", R"({"text":"stop"})", app.token());
      for (int i = 0; i < 600; ++i) {
        const json mode = request(http.port(), http::verb::get, "/api/v1/state", "", app.token()).j()["mode"];
        if (mode == "correcting") (void)request(http.port(), http::verb::post, "/api/v1/commands", R"({"text":"continue"})", app.token());
        else if (mode != "reproducing") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      return ok;
    };
    // `seconds` of audio (looped) in real time, as a microphone sends it, what comes back read and dropped.
    auto stream_live = [&](const Audio& a, double seconds) {
      const auto t0 = clk::now();
      c.ws.binary(true);
      for (size_t off = 0; off + 320 <= static_cast<size_t>(seconds * kSpeechRate); off += 320) {
        std::this_thread::sleep_until(t0 + std::chrono::microseconds(static_cast<long>((off + 320) * 1e6 / kSpeechRate)));
        const size_t at = off % (a.samples.size() - a.samples.size() % 320);
        c.ws.write(net::buffer(a.samples.data() + at, 320 * 2));
        while (c.sock.available() > 0) (void)c.read();
      }
    };
    std::vector<double> stop_ms, real_stop_ms;
    for (int r = 0; r < (quick ? 1 : 3); ++r) {
      const Utterance u = make_utterance("stop", us_voices()[r % 3], 160, static_cast<unsigned>(200 + r), 0.3, 0.8);
      (void)stop_round(u.audio, u.speech_start, us_voices()[r % 3], stop_ms);
    }
    // The real recordings of "stop" (tests/data/speech-commands-dev/stop), each with 0.3 s of its own
    // noise floor before it and 0.8 s after; the onset is where its energy rises (voice_onset).
    std::vector<Clip> stops;
    for (auto& clip : real_clips())
      if (clip.word == "stop") stops.push_back(std::move(clip));
    if (quick) stops.resize(std::min<size_t>(stops.size(), 1));
    if (const char* only = std::getenv("LFD_BENCH_ONLY"))  // the clips whose file name holds this (a diagnosis)
      stops.erase(std::remove_if(stops.begin(), stops.end(), [&](const Clip& c) { return c.file.find(only) == std::string::npos; }), stops.end());
    // Each person dictates on a stream of their own, as at the dashboard: a new stream whenever the speaker
    // changes (one stream for all speakers carried one microphone's mean into the next person's "stop":
    // 26 of 35 halted, against 30 of 35 spotted with each clip from the warmed-up mean).
    int real_halted = 0;
    before_voice = 0;
    for (size_t i = 0; i < stops.size(); ++i) {
      if (i == 0 || stops[i].speaker != stops[i - 1].speaker) {
        end_dictation();
        start_dictation();
        // A dashboard streams its microphone from audio_start on: 3 s of this one's quiet (the clip's
        // floor) before anything is said, with the robot idle. Without it a new stream's first audio
        // was the clip's 0.3 s lead, and the voice detector, whose noise floor is the warm-up's, opened
        // on most real microphones' floor at once (17 of the 35 halted before the voice began).
        stream_live(pad_clip(resample(stops[i].audio, kSpeechRate), 3.0, 0, static_cast<unsigned>(900 + i)), 3.0);
      }
      const Audio a = pad_clip(resample(stops[i].audio, kSpeechRate), 0.3, 0.8, static_cast<unsigned>(300 + i));
      if (stop_round(a, 0.3 + voice_onset(stops[i].audio), stops[i].file.substr(stops[i].file.find_last_of('/') + 1), real_stop_ms)) ++real_halted;
    }
    end_dictation();
    // Background noise (tests/data/speech-commands-dev/_silence_: a running tap, an exercise bike,
    // dishes, white and pink noise ...) as a room's noise, each on a stream of its own: 3 s of it with the
    // robot idle, then during a reproduction 1.5 s of it: how many halt the robot (a voice does; a noise
    // that was there before it moved should not).
    const int before_voice_of_stops = before_voice;
    int noise_clips = 0, noise_halted = 0;
    for (const auto& clip : real_clips()) {
      if (clip.word != "_silence_" || (quick && noise_clips > 0)) continue;
      ++noise_clips;
      start_dictation();
      // 4.5 s of the recording looped, each join cross-faded over 50 ms (a step there would be a sound).
      const Audio one = resample(clip.audio, kSpeechRate);
      const size_t fade = 800, period = one.samples.size() - fade;
      std::vector<double> looped(static_cast<size_t>(4.5 * kSpeechRate) + one.samples.size(), 0.0);
      for (size_t at = 0; at < looped.size() - one.samples.size(); at += period)
        for (size_t k = 0; k < one.samples.size(); ++k) {
          const double w = k < fade && at > 0 ? static_cast<double>(k) / fade : k >= period ? static_cast<double>(one.samples.size() - k) / fade : 1.0;
          looped[at + k] += w * one.samples[k];
        }
      Audio room{kSpeechRate, {}}, more{kSpeechRate, {}};
      for (size_t k = 0; k < static_cast<size_t>(4.5 * kSpeechRate); ++k)
        (k < static_cast<size_t>(3 * kSpeechRate) ? room : more).samples.push_back(static_cast<int16_t>(std::clamp(looped[k], -32768.0, 32767.0)));
      stream_live(room, 3.0);
      std::vector<double> unused;
      if (stop_round(more, 0, clip.file.substr(clip.file.find_last_of('/') + 1), unused)) ++noise_halted;
      end_dictation();
    }
    const json out = {{"benchmark", "lfd-bench-speech"},
                      {"recognition", rtf},
                      {"end_of_utterance_to_reply", percentiles(latency, "ms")},
                      {"stop_onset_to_halt", percentiles(stop_ms, "ms")},
                      {"real_stop", {{"clips", stops.size()}, {"halted", real_halted}, {"halted_before_the_voice", before_voice_of_stops},
                                     {"onset_to_halt", percentiles(real_stop_ms, "ms")}}},
                      {"real_noise", {{"clips", noise_clips}, {"halted", noise_halted}}}};
    std::printf("%s\n", out.dump(2).c_str());
    http.stop();
    app.stop();
    fs::remove_all(o.data_dir);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfd-bench-speech: %s\n", e.what());
    return 1;
  }
}
