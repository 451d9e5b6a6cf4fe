#include "lfd/server/adapt.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sphinxbase/fe.h>

#include "sphinx_decoder.hpp"

extern char** environ;

namespace lfd::server {
namespace fs = std::filesystem;

namespace {

uint32_t read_u32(std::istream& in) {
  uint32_t v = 0;
  in.read(reinterpret_cast<char*>(&v), 4);
  if (!in) throw Error("the model's sendump ends early", "the pocketsphinx-en-us package's en-us/sendump");
  return v;
}

void write_u32(std::ostream& out, uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); }

// Run a program with its output in `log`; throws with the log's end when it fails.
void run_tool(const std::string& exe, const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Error("cannot run " + exe + ": " + std::strerror(rc), "Debian's sphinxtrain package");
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.size() > 600) text = "..." + text.substr(text.size() - 600);
  throw Error(fs::path(exe).filename().string() + " failed (" + (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "signal") + "): " + text,
              "utterances whose words match what was said");
}

// The dictionary's words of a sentence ("you've" -> you've; punctuation other than ' dropped).
std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (char c : text + " ") {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '\'') {
      w += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  return out;
}

}  // namespace

std::string sphinxtrain_dir() {
  for (const char* d : {"/usr/lib/sphinxtrain", "/usr/local/lib/sphinxtrain"})
    if (fs::exists(fs::path(d) / "bw") && fs::exists(fs::path(d) / "mllr_solve")) return d;
  return "";
}

namespace {
std::string mdef_convert_path() {
  for (const char* p : {"/usr/bin/pocketsphinx_mdef_convert", "/usr/local/bin/pocketsphinx_mdef_convert"})
    if (fs::exists(p)) return p;
  throw Error("pocketsphinx_mdef_convert is not installed", "Debian's pocketsphinx package (setup.sh installs it)");
}
}  // namespace

MixtureShape write_mixture_weights(const std::string& sendump, const std::string& out_path) {
  std::ifstream in(sendump, std::ios::binary);
  if (!in) throw Error("cannot read " + sendump, "the pocketsphinx-en-us package");
  // A header of length-prefixed strings, ended by a zero length (PocketSphinx's s2_semi_mgau.c reads it so).
  int streams = 0, clusters = 0, shift = 10;
  for (bool first = true;; first = false) {
    const uint32_t n = read_u32(in);
    if (n == 0) break;
    if (n > 4096) throw Error("the model's sendump has a header line of " + std::to_string(n) + " bytes", "a PocketSphinx sendump");
    std::string line(n, '\0');
    in.read(line.data(), n);
    line.resize(std::strlen(line.c_str()));
    if (first) continue;  // the title
    std::istringstream ls(line);
    std::string key;
    int value = 0;
    ls >> key >> value;
    if (key == "feature_count") streams = value;
    if (key == "cluster_count") clusters = value;
    if (key == "mixw_shift") shift = value;
  }
  if (clusters != 0) throw Error("the model's sendump is clustered (cluster_count " + std::to_string(clusters) + ")", "an unclustered sendump");
  const uint32_t codewords = read_u32(in), senones = read_u32(in);
  if (streams <= 0 || codewords == 0 || senones == 0 || codewords > 4096 || senones > 1'000'000)
    throw Error("the model's sendump has " + std::to_string(streams) + " streams of " + std::to_string(codewords) + " codewords for " +
                    std::to_string(senones) + " senones",
                "a PocketSphinx sendump");
  // sendump: per stream, per codeword, a byte per senone; mixture_weights: per senone, stream, codeword.
  std::vector<float> w(static_cast<size_t>(senones) * streams * codewords);
  std::vector<unsigned char> row(senones);
  for (int f = 0; f < streams; ++f)
    for (uint32_t c = 0; c < codewords; ++c) {
      in.read(reinterpret_cast<char*>(row.data()), senones);
      if (!in) throw Error("the model's sendump ends early", "the pocketsphinx-en-us package's en-us/sendump");
      for (uint32_t s = 0; s < senones; ++s)
        w[(static_cast<size_t>(s) * streams + f) * codewords + c] = static_cast<float>(std::pow(1.0001, -static_cast<double>(row[s] << shift)));
    }
  // Each senone's weights of one stream sum to 1 again (the quantisation floors the smallest).
  for (size_t k = 0; k < w.size(); k += codewords) {
    double sum = 0;
    for (uint32_t c = 0; c < codewords; ++c) sum += w[k + c];
    for (uint32_t c = 0; c < codewords; ++c) w[k + c] = static_cast<float>(w[k + c] / sum);
  }
  // sphinxtrain's binary parameter file: "s3", attributes, "endhdr" (the byte-order mark 4-aligned),
  // the mark, three dimensions, the count and the floats.
  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  std::string hdr = "s3\nversion 1.0\n";
  const size_t pad = (4 - (hdr.size() + 7) % 4) % 4;
  hdr += std::string(pad, ' ') + "endhdr\n";
  out << hdr;
  write_u32(out, 0x11223344u);
  write_u32(out, senones);
  write_u32(out, static_cast<uint32_t>(streams));
  write_u32(out, codewords);
  write_u32(out, static_cast<uint32_t>(w.size()));
  out.write(reinterpret_cast<const char*>(w.data()), static_cast<std::streamsize>(w.size() * sizeof(float)));
  out.close();
  if (!out) throw Error("cannot write " + out_path, "a writable data directory");
  return {static_cast<int>(senones), streams, static_cast<int>(codewords)};
}

Adaptation adapt_speaker(const SphinxOptions& o, const std::vector<EnrolmentUtterance>& utts, const std::string& dir) {
  if (utts.empty()) throw Error("no utterance to adapt to", "a few recorded sentences with their text");
  const std::string tools = sphinxtrain_dir();
  if (tools.empty()) throw Error("sphinxtrain's bw and mllr_solve are not installed", "Debian's sphinxtrain package (setup.sh installs it)");
  const fs::path out_dir(dir), work = out_dir / "work";
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::create_directories(work);
  const std::string model = o.model_dir + "/en-us";
  SphinxOptions fo = o;
  fo.mllr.clear();  // the features do not depend on it; a transform is estimated from the bare model
  detail::IeeeFloats ieee;
  detail::Decoder d;
  // The recogniser's front end (its options, the model's feat.params), every frame kept: silence is
  // aligned to the model's silence phone.
  d.init(fo, {{"-remove_silence", "no"}});
  fe_t* fe = ps_get_fe(d.ps);
  std::ofstream ctl(work / "enrol.fileids"), lsn(work / "enrol.transcription");
  Adaptation result;
  for (size_t i = 0; i < utts.size(); ++i) {
    const auto words = words_of(utts[i].text);
    if (words.empty()) throw Error("enrolment utterance " + std::to_string(i + 1) + " has no words", "the sentence the speaker read");
    for (const auto& w : words)
      if (d.pronunciation(w).empty()) throw Error("the dictionary has no word '" + w + "'", "words of the model's dictionary");
    const Audio a = utts[i].audio.rate == kSpeechRate ? utts[i].audio : resample(utts[i].audio, kSpeechRate);
    if (a.seconds() < 0.2) throw Error("enrolment utterance " + std::to_string(i + 1) + " is " + std::to_string(a.seconds()) + " s long", "a recording of the sentence");
    mfcc_t** cep = nullptr;
    int32 frames = 0;
    fe_start_utt(fe);
    if (fe_process_utt(fe, a.samples.data(), a.samples.size(), &cep, &frames) < 0 || frames <= 0 || !cep)
      throw Error("the front end made no frames of enrolment utterance " + std::to_string(i + 1), "a 16 kHz recording");
    int32 last = 0;
    std::vector<mfcc_t> tail(static_cast<size_t>(fe_get_output_size(fe)));
    fe_end_utt(fe, tail.data(), &last);
    const int32 dims = fe_get_output_size(fe);
    std::string id = "u";  // not "u" + std::to_string(...), which GCC 12 falsely warns about (-Wrestrict)
    id += std::to_string(i + 1);
    std::ofstream mfc(work / (id + ".mfc"), std::ios::binary);
    const int32 n_floats = (frames + last) * dims;
    mfc.write(reinterpret_cast<const char*>(&n_floats), 4);
    for (int32 f = 0; f < frames; ++f)
      for (int32 k = 0; k < dims; ++k) {
        const float v = static_cast<float>(cep[f][k]);
        mfc.write(reinterpret_cast<const char*>(&v), 4);
      }
    if (last > 0)
      for (const mfcc_t x : tail) {
        const float v = static_cast<float>(x);
        mfc.write(reinterpret_cast<const char*>(&v), 4);
      }
    fe_free_2d(cep);
    if (!mfc) throw Error("cannot write the enrolment's features in " + work.string(), "a writable data directory");
    ctl << id << "\n";
    lsn << "<s>";
    for (const auto& w : words) lsn << " " << w;
    lsn << " </s> (" << id << ")\n";
    result.seconds += a.seconds();
  }
  ctl.close();
  lsn.close();
  const std::string mixw = (work / "mixture_weights").string(), log = (work / "adapt.log").string();
  write_mixture_weights(model + "/sendump", mixw);
  // bw reads the model definition as text; Debian's model has it in PocketSphinx's binary form.
  const std::string mdef = (work / "mdef.txt").string();
  run_tool(mdef_convert_path(), {"-text", model + "/mdef", mdef}, log);
  // The model's own feature settings (feat.params: 1s_c_d_dd, three streams, batch CMN, no AGC).
  run_tool(tools + "/bw", {"-hmmdir", model, "-moddeffn", mdef, "-ts2cbfn", ".ptm.", "-feat", "1s_c_d_dd", "-svspec", "0-12/13-25/26-38",
                           "-cmn", "batch", "-agc", "none", "-varnorm", "no", "-dictfn", o.model_dir + "/cmudict-en-us.dict", "-fdictfn",
                           model + "/noisedict", "-ctlfn", (work / "enrol.fileids").string(), "-lsnfn", (work / "enrol.transcription").string(),
                           "-cepdir", work.string(), "-cepext", "mfc", "-accumdir", work.string(), "-mixwfn", mixw, "-meanfn", model + "/means",
                           "-varfn", model + "/variances", "-tmatfn", model + "/transition_matrices", "-timing", "no"},
           log);
  // bw says per utterance whether it could be aligned; one that could not adds nothing.
  {
    std::ifstream in(log);
    std::string line;
    int failed = 0;
    while (std::getline(in, line))
      // bw's own messages for an utterance it leaves out (sphinxtrain 5prealpha's strings)
      for (const char* m : {"Failed to align audio", "Skipped utterance", "too short", "Unable to produce phonetic transcription"})
        if (line.find(m) != std::string::npos) {
          ++failed;
          break;
        }
    result.utterances = static_cast<int>(utts.size()) - failed;
  }
  if (result.utterances <= 0) throw Error("no enrolment utterance could be aligned to its words", "recordings of the sentences shown");
  const std::string matrix = (work / "mllr_matrix").string();
  run_tool(tools + "/mllr_solve", {"-meanfn", model + "/means", "-varfn", model + "/variances", "-outmllrfn", matrix, "-accumdir", work.string()}, log);
  // The transform must load where the recogniser will load it (a decoder with it), before it replaces
  // a speaker's earlier one: a broken file would leave that speaker without dictation.
  {
    SphinxOptions check = fo;
    check.mllr = matrix;
    detail::Decoder with;
    try {
      with.init(check, {});
    } catch (const Error& e) {
      throw Error(std::string("the adaptation made a transform PocketSphinx cannot load: ") + e.what(), "recordings of the sentences shown");
    }
  }
  fs::create_directories(out_dir);
  const fs::path final_path = out_dir / "mllr_matrix";
  fs::rename(matrix, final_path);
  fs::remove_all(work, ec);
  result.mllr = final_path.string();
  return result;
}

}  // namespace lfd::server
