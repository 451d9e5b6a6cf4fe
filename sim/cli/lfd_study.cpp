// lfd-study: the drawing experiment over a grid of options, on this machine's cores or as a Slurm job
// array, merged into one result (DESIGN §8; the study file: sim/include/lfd/sim/study.hpp).
//
//   lfd-study STUDY.json [--local | --slurm] [--out DIR]   run what is not finished, then merge
//   lfd-study merge DIR                                    merge what DIR holds
//   lfd-study STUDY.json --shard K/N --out DIR             one array task's runs (what --slurm submits)
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "lfd/cli.hpp"
#include "lfd/error.hpp"
#include "lfd/realtime.hpp"
#include "lfd/sim/study.hpp"

using namespace lfd;
using namespace lfd::sim;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Args {
  bool local = false, slurm = false;
  std::string out, shard, sbatch_args;
  int jobs = 0, threads = 1, shards = 0;
  double poll = 2.0;
};

// Runs the given runs (those not finished) on `jobs` worker threads, each run with `threads` threads of
// its own; prints a line per run on stdout as it finishes and a progress bar. Returns the runs that failed.
std::vector<std::string> run_all(const std::string& dir, const std::vector<const StudyRun*>& runs, int jobs, int threads) {
  std::vector<const StudyRun*> todo;
  for (const StudyRun* r : runs)
    if (!finished_run(dir, *r)) todo.push_back(r);
  std::printf("%zu of %zu runs already finished; running %zu\n", runs.size() - todo.size(), runs.size(), todo.size());
  std::fflush(stdout);
  std::mutex mu;
  std::atomic<size_t> next{0};
  int done = 0;
  std::vector<std::string> failed;
  const bool tty = isatty(STDERR_FILENO);
  auto worker = [&] {
    for (size_t i; (i = next++) < todo.size();) {
      const StudyRun& r = *todo[i];
      const auto t0 = std::chrono::steady_clock::now();
      std::string error;
      try {
        store_run(dir, r, run_study_run(dir, r, threads));
      } catch (const std::exception& e) {
        error = e.what();
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(mu);
      if (tty) std::fputs("\r\033[K", stderr);  // the progress bar's line, cleared for this one
      if (error.empty()) std::printf("ran %s (%.1f s)\n", r.id.c_str(), s);
      else {
        std::printf("failed %s: %s\n", r.id.c_str(), error.c_str());
        failed.push_back(r.id);
      }
      std::fflush(stdout);
      ++done;
      if (tty) print_progress(done, static_cast<int>(todo.size()), "runs");
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::max(1, std::min<int>(jobs, static_cast<int>(todo.size()))); ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return failed;
}

// A command's standard output (and its exit status).
std::pair<int, std::string> capture(const std::string& command) {
  FILE* p = popen(command.c_str(), "r");
  if (!p) throw Error("cannot run '" + command + "'");
  std::string out;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string quoted(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

bool on_path(const std::string& program) { return capture("command -v " + program + " >/dev/null 2>&1; echo $?").second == "0\n"; }

std::string self_path() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find this program's own path (/proc/self/exe): " + ec.message());
  return p.string();
}

// Submit the unfinished runs as a Slurm job array (one task per shard), wait for it, return its id.
void run_slurm(const std::string& dir, const Study& study, const Args& a) {
  for (const char* p : {"sbatch", "squeue"})
    if (!on_path(p)) throw Error(std::string("--slurm needs Slurm's ") + p + " on the PATH", "a Slurm cluster's login node, or --local");
  size_t pending = 0;
  for (const auto& r : study.runs) pending += !finished_run(dir, r);
  if (pending == 0) {
    std::printf("%zu of %zu runs already finished\n", study.runs.size(), study.runs.size());
    return;
  }
  const int shards = static_cast<int>(std::min<size_t>(a.shards > 0 ? static_cast<size_t>(a.shards) : pending, study.runs.size()));
  fs::create_directories(fs::path(dir) / "slurm");
  const std::string script = (fs::path(dir) / "slurm" / "array.sbatch").string();
  {
    std::ofstream o(script);
    o << "#!/bin/sh\n"
      << "# Written by lfd-study: " << shards << " array tasks, each the runs of one shard (K/N: the runs whose\n"
      << "# index is K modulo N), finished runs skipped. The results go to " << dir << " (a shared filesystem).\n"
      << "#SBATCH --job-name=lfd-study\n"
      << "#SBATCH --array=0-" << shards - 1 << "\n"
      << "#SBATCH --ntasks=1\n"
      << "#SBATCH --cpus-per-task=" << a.threads << "\n"
      << "#SBATCH --output=" << (fs::path(dir) / "slurm" / "task-%a.out").string() << "\n"
      << "#SBATCH --chdir=" << dir << "\n"
      << "exec " << quoted(self_path()) << " " << quoted((fs::path(dir) / "study.json").string()) << " --shard \"$SLURM_ARRAY_TASK_ID/" << shards
      << "\" --out " << quoted(dir) << " --threads " << a.threads << "\n";
    if (!o) throw Error("cannot write '" + script + "'");
  }
  const auto [status, out] = capture("sbatch --parsable " + a.sbatch_args + " " + quoted(script) + " 2>&1");
  if (status != 0) throw Error("sbatch refused the job array: " + out);
  const std::string job = out.substr(0, out.find_first_of(";\n"));
  std::printf("submitted Slurm job %s: %d array tasks for %zu runs (%s)\n", job.c_str(), shards, pending, script.c_str());
  std::fflush(stdout);
  // Wait: squeue lists the array's tasks until every one has ended.
  int shown = -1;
  for (;;) {
    const auto [st, tasks] = capture("squeue -h -j " + job + " -o %T 2>/dev/null");
    size_t finished = 0;  // run files there (cheap, for the bar; the merge checks each one's options)
    for (const auto& r : study.runs) finished += fs::exists(run_file(dir, r));
    const int now = static_cast<int>(finished);
    if (now != shown) print_progress(now, static_cast<int>(study.runs.size()), "runs");
    shown = now;
    if (st != 0 || tasks.find_first_not_of(" \n") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::duration<double>(a.poll));
  }
  if (shown != static_cast<int>(study.runs.size())) std::fprintf(stderr, "\n");
  if (on_path("sacct")) {  // where accounting is on, what the tasks ended as
    const auto [st, states] = capture("sacct -n -X -j " + job + " -o JobID,State 2>/dev/null");
    if (st == 0 && !states.empty()) std::printf("Slurm job %s:\n%s", job.c_str(), states.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  keep_heap_resident();
  Args a;
  Options cli("lfd-study", "STUDY.json [--local | --slurm] [--out DIR] | merge DIR: the experiment over a grid of options, merged");
  cli.flag("--local", &a.local, "run on this machine's cores (the default)")
      .flag("--slurm", &a.slurm, "submit a Slurm job array (sbatch), wait for it (squeue), merge")
      .text("--out", &a.out, "DIR", "the study's directory (default: STUDY's name without .json, beside it): runs/, merged.json, plots/")
      .integer("--jobs", &a.jobs, 0, 1024, "--local: runs at once (0: one per core)")
      .integer("--threads", &a.threads, 1, 1024, "threads of each run (default 1; --slurm: each array task's CPUs)")
      .integer("--shards", &a.shards, 0, 100000, "--slurm: array tasks (0: one per unfinished run)")
      .text("--sbatch-args", &a.sbatch_args, "\"ARGS\"", "--slurm: more sbatch options, e.g. \"--partition=short --time=10\"")
      .number("--poll", &a.poll, 0.1, 600, "--slurm: seconds between squeue calls (default 2)")
      .text("--shard", &a.shard, "K/N", "run shard K of N (what each array task runs) and do not merge");
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fputs(cli.usage().c_str(), argc < 2 ? stderr : stdout);
    std::fputs("study keys (lfd-experiment options without dashes, config keys as dotted paths):\n", argc < 2 ? stderr : stdout);
    for (const auto& k : study_keys()) std::fprintf(argc < 2 ? stderr : stdout, "  %s\n", k.c_str());
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string first = argv[1];
    if (first == "merge") {
      if (argc != 3) throw Error("merge takes the study's directory", "lfd-study merge DIR");
      const json merged = merge_study(argv[2]);
      std::fputs(format_study_tables(merged).c_str(), stdout);
      std::fprintf(stderr, "lfd-study: wrote %s\n", (fs::path(argv[2]) / "merged.json").c_str());
      return 0;
    }
    if (const auto code = cli.run(argc - 1, argv + 1)) return *code;
    if (a.local && a.slurm) throw Error("--local and --slurm exclude each other");
    const Study study = load_study(first);
    if (a.out.empty()) a.out = (fs::path(first).parent_path() / fs::path(first).stem()).string();
    const std::string dir = fs::absolute(a.out).lexically_normal().string();
    if (!a.shard.empty()) {  // one array task: its runs, one after another
      const auto slash = a.shard.find('/');
      if (slash == std::string::npos) throw Error("--shard takes K/N, not '" + a.shard + "'", "0/4, 1/4, ...");
      const int n = static_cast<int>(parse_integer(a.shard.substr(slash + 1), 1, 1000000, "--shard's N"));
      const int k = static_cast<int>(parse_integer(a.shard.substr(0, slash), 0, n - 1, "--shard's K"));
      const auto failed = run_all(dir, shard(study, k, n), 1, a.threads);
      return failed.empty() ? 0 : 1;
    }
    store_study(dir, study);
    if (a.slurm) {
      run_slurm(dir, study, a);
    } else {
      std::vector<const StudyRun*> all;
      for (const auto& r : study.runs) all.push_back(&r);
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      const auto failed = run_all(dir, all, a.jobs > 0 ? a.jobs : std::max(1, cores / a.threads), a.threads);
      if (!failed.empty()) throw Error(std::to_string(failed.size()) + " run(s) failed (" + failed.front() + (failed.size() > 1 ? ", ..." : "") + ")",
                                       "the errors above; the finished runs are kept: run it again");
    }
    const json merged = merge_study(dir);
    std::fputs(format_study_tables(merged).c_str(), stdout);
    std::fprintf(stderr, "lfd-study: wrote %s and %s\n", (fs::path(dir) / "merged.json").c_str(),
                 (fs::path(dir) / merged["plots"][0].get<std::string>()).c_str());
    return 0;
  } catch (const std::exception& e) {
    const auto* le = dynamic_cast<const Error*>(&e);
    std::fprintf(stderr, "lfd-study: %s%s%s\n", e.what(), le && !le->accepted().empty() ? "; expected: " : "", le ? le->accepted().c_str() : "");
    return 2;
  }
}
