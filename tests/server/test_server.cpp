// Headless server tests over real sockets on loopback.
#include <filesystem>
#include <fstream>
#include <atomic>
#include <future>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lfd/error.hpp"
#include "lfd/server/experiments.hpp"
#include "lfd/server/http.hpp"
#include "lfd/server/loop.hpp"
#include "lfd/server/routes.hpp"
#include "lfd/server/storage.hpp"
#include "lfd/server/views.hpp"
#include "fake_backend.hpp"
#include "sanitized.hpp"
#include "scratch.hpp"
#include "server/client.hpp"
#include "server/running.hpp"

using namespace lfd;
using namespace lfd::server;
using nlohmann::json;
using namespace lfd::test;
namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
namespace fs = std::filesystem;

namespace {

using Server = RunningServer;


// A dashboard: reads the stream in its own thread and keeps every message but the state frames.
struct Watcher {
  WsClient client;
  std::atomic<bool> watching{true};
  std::vector<json> seen;
  int drawn_points_before_result = 0;
  bool result_seen = false;
  std::thread reader;
  Watcher(unsigned short port, const std::string& token) : client(port, token) {
    reader = std::thread([this] {
      try {
        while (watching) {
          json m = client.read();
          if (m["type"] == "state") continue;
          if (m["type"] == "drawing" && !result_seen)
            for (const auto& st : m["strokes"]) drawn_points_before_result += static_cast<int>(st["points"].size());
          if (m["type"] == "event" && m["event"]["type"] == "reproduction") result_seen = true;
          seen.push_back(std::move(m));
        }
      } catch (const std::exception&) {
      }
    });
  }
  void stop() {
    watching = false;
    if (reader.joinable()) reader.join();  // a state frame arrives within 20 ms
  }
  ~Watcher() { stop(); }
};

// A request from an authorised client on loopback, and one answered by the App without sockets.
HttpRequest authorized(const App& app) { return {"GET", "", "", "Bearer " + app.token(), "", "127.0.0.1", ""}; }
HttpResponse call_app(App& app, const std::string& method, const std::string& path, const std::string& body = "") {
  HttpRequest r = authorized(app);
  r.method = method;
  r.path = "/api/v1" + path;
  r.body = body;
  return app.handle(r);
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

AppOptions options(const std::string& name) {
  AppOptions o;
  o.data_dir = lfd::test::scratch_path("server-" + name).string();
  o.sim_speed = 0;  // as fast as the machine allows
  return o;
}

}  // namespace

TEST(Server, RoutesAndBadInputAndItKeepsServing) {
  AppOptions opt = options("routes");
  const fs::path web = fs::path(opt.data_dir + "-web");
  fs::create_directories(web);
  std::ofstream(web / "index.html") << "<html>dashboard</html>";
  std::ofstream(fs::path(opt.data_dir + "-secret.txt")) << "secret";
  opt.web_root = web.string();
  Server s(opt);
  EXPECT_EQ(request(s.port, http::verb::get, "/api/v1/health").j()["ok"], true);  // the only public route
  EXPECT_EQ(s.get("/api/v1/health").j()["backend"], "sim");
  EXPECT_EQ(s.get("/api/v1/health").j()["robot"]["healthy"], true);  // the embedded world always answers
  EXPECT_EQ(s.get("/api/v1/state").j()["mode"], "idle");
  EXPECT_EQ(s.get("/api/v1/state").j()["storage"], "ok");
  // The token: the file in the data dir, mode 0600; every route but /health needs it.
  for (const char* r : {"/api/v1/state", "/api/v1/skill", "/api/v1/skill/precision", "/api/v1/demonstrations", "/api/v1/events",
                        "/api/v1/grammar", "/api/v1/experiments", "/api/v1/reproductions/last", "/api/v1/sim/scene",
                        "/api/v1/calibration"})
    EXPECT_EQ(request(s.port, http::verb::get, r).status, 401) << r;
  EXPECT_EQ((fs::status(fs::path(opt.data_dir) / "token").permissions() & fs::perms::all), fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands", R"({"text":"pay attention"})").status, 401);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands", R"({"text":"pay attention"})", "wrong").status, 401);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/commands?token=" + s.app->token(), R"({"text":"pay attention"})").status, 200);
  // Unknown text: 422 with suggestions.
  const Result u = s.say("start the demonstration");
  EXPECT_EQ(u.status, 422);
  EXPECT_EQ(u.j()["suggestions"][0], "start demonstration");
  // Malformed JSON, wrong types, oversized bodies, unknown routes.
  EXPECT_EQ(s.post("/api/v1/commands", "{\"text\": ").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", R"({"text": 42})").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", R"([1,2])").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [9, 9]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"red_block": [1, 1]})").status, 400);
  EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": "2,5"})").status, 400);
  EXPECT_EQ(s.post("/api/v1/commands", std::string(2 << 20, 'x')).status, 413);
  EXPECT_EQ(s.get("/api/v1/nothing").status, 404);
  EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=right_foot.position").status, 404);
  EXPECT_EQ(s.get("/api/v1/reproductions/last").status, 404);
  // Static files, and no way out of the web root.
  EXPECT_EQ(s.get("/").body, "<html>dashboard</html>");
  EXPECT_EQ(s.get("/../" + fs::path(opt.data_dir + "-secret.txt").filename().string()).status, 404);
  EXPECT_EQ(s.get("/%2e%2e/secret").status, 404);
  EXPECT_EQ(s.get("/missing.js").status, 404);
  // Still serving.
  EXPECT_EQ(s.get("/api/v1/health").status, 200);
  EXPECT_EQ(s.say("that's all").j()["mode"], "idle");
}

// Objects named at run time (the "beyond the thesis" issue, item 4): the embedded sim's third block
// carries marker 3, which no configured object names; named "the red cup", it is in the scene, the
// grammar and the next skill's task spaces, and a skill taught relative to it draws under it on a cell
// no demonstration used. The name survives a restart; a damaged objects.json is kept aside.
TEST(Server, AnObjectNamedAtRunTimeIsTaughtAndDrawnUnder) {
  AppOptions opt = options("named");
  // With the improvements beyond the thesis (core/config/lfd-plus.json: shrinkage, derivative DTW, phase
  // timing; --gtest_repeat=10: the simulated teacher's first ten sets of ten demonstrations, ≤ 0.82 cm):
  // with the thesis's rules (lfd.json) 2 to 4 of those sets miss, drawing nothing or 1.3-1.4 cm off (the
  // README's "objects named at run time").
  opt.config_path = (fs::path(LFD_DEFAULT_CONFIG).parent_path() / "lfd-plus.json").string();
  json d_min;
  {
    Server s(opt);
    ASSERT_EQ(s.get("/api/v1/sim/scene").j()["marker_3"], json::array({5, 1}));
    EXPECT_TRUE(s.get("/api/v1/state").j()["objects"].contains("marker_3"));  // seen, not yet named
    EXPECT_EQ(s.say("the red cup is very important").status, 422);            // not a subject yet
    const Result named = s.say("the new object is the red cup");
    ASSERT_EQ(named.status, 200) << named.body;
    EXPECT_EQ(named.j()["accepted"], true) << named.body;
    EXPECT_EQ(named.j()["reply"], "The new object is the red cup.");
    const json scene = s.get("/api/v1/sim/scene").j();
    EXPECT_EQ(scene["red_cup"], json::array({5, 1}));
    EXPECT_FALSE(scene.contains("marker_3"));
    EXPECT_TRUE(s.get("/api/v1/state").j()["objects"].contains("red_cup"));
    const json g = s.get("/api/v1/grammar").j();
    EXPECT_NE(std::find(g["sentences"].begin(), g["sentences"].end(), "the red cup is very important"), g["sentences"].end());
    EXPECT_NE(g["jsgf"].get<std::string>().find("the red cup's"), std::string::npos);
    bool offered = false;  // the dashboard's instruction list has it before any demonstration
    const json unlearned = s.get("/api/v1/skill/precision").j();
    for (const auto& grp : unlearned["instruction_groups"])
      if (grp["subject"] == "the red cup") offered = grp["task_spaces"].size() == 4;
    EXPECT_TRUE(offered);
    // Nothing else to name: the reply says why.
    EXPECT_EQ(s.say("the new object is the white box").j()["accepted"], false);
    // The drawing task below the red cup, taught on ten cells (the faithful experiment's spoken d_min for
    // the blue block at N = 10 is 0.34 cm; here 0.27 to 0.43 cm (80 runs), and 0.23 to 0.82 cm for the
    // teacher's first ten sets of ten (--gtest_repeat=10); with 3 demonstrations on the paper's right and
    // near rows it was 1.0 to 2.3 cm, for the blue block moved over the same cells too).
    ASSERT_EQ(s.put("/api/v1/sim/scene", R"({"target_of": "red_cup"})").status, 200);
    EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"target_of": "red_block"})").status, 400);
    EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"red_cup": [4, 2], "target_of": "red_block"})").status, 400);  // all or nothing:
    EXPECT_EQ(s.get("/api/v1/sim/scene").j()["red_cup"], json::array({5, 1}));                              // the cup did not move
    EXPECT_EQ(s.put("/api/v1/sim/scene", R"({"target_of": 3})").status, 400);
    ASSERT_EQ(s.say("pay attention").j()["accepted"], true);
    // The blue block at the near right corner, where its higher board hides none of these cells.
    ASSERT_EQ(s.put("/api/v1/sim/scene", R"({"blue_block": [5, 6]})").status, 200);
    const std::vector<std::array<int, 2>> cells = {{4, 1}, {2, 3}, {5, 3}, {1, 2}, {3, 3}, {2, 4}, {3, 1}, {5, 2}, {1, 3}, {4, 2}};
    for (const auto& c : cells) {
      const Result moved = s.put("/api/v1/sim/scene", json{{"red_cup", {c[0], c[1]}}}.dump());
      ASSERT_EQ(moved.status, 200) << moved.body;
      EXPECT_EQ(moved.j()["red_cup"], json::array({c[0], c[1]}));
      const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
      ASSERT_EQ(d.status, 200) << d.body;
      ASSERT_EQ(d.j()["accepted"], true) << d.body;
    }
    const json table = s.get("/api/v1/skill/precision").j();
    ASSERT_TRUE(table["task_spaces"].contains("right_hand.relative_position.red_cup")) << table.dump().substr(0, 500);
    EXPECT_EQ(table["task_spaces"]["right_hand.relative_position.red_cup"]["instructions"]["very_important"]["sentence"],
              "the red cup's relative position is very important");
    for (const char* t : {"the position of the right hand is unimportant", "the green block is unimportant", "the blue block is unimportant",
                          "the red cup is very important"})
      ASSERT_EQ(s.say(t).j()["accepted"], true) << t;
    ASSERT_EQ(s.put("/api/v1/sim/scene", R"({"red_cup": [3, 4]})").status, 200);  // not a training cell
    ASSERT_EQ(s.say("imitate").j()["mode"], "reproducing");
    for (int i = 0; i < 600 && s.get("/api/v1/state").j()["mode"] == "reproducing"; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const Result last = s.get("/api/v1/reproductions/last");
    ASSERT_EQ(last.status, 200) << last.body;
    ASSERT_EQ(last.j()["drawn"], true) << last.body;
    EXPECT_EQ(last.j()["target_cm"], json::array({22.5, 12.5}));  // the centre of (3,5), below the red cup
    EXPECT_LE(last.j()["d_min_cm"].get<double>(), 1.0) << last.body;
    d_min = last.j()["d_min_cm"];
    std::printf("d_min under the red cup: %.2f cm\n", d_min.get<double>());  // the README's figure (--gtest_repeat=4: the teacher's next sets)
  }
  {  // Restarted: the name, the skill with its task spaces, and the scene under the name.
    Server s(opt);
    EXPECT_EQ(s.get("/api/v1/sim/scene").j()["red_cup"], json::array({5, 1}));  // a new world: the cup at its first cell
    EXPECT_EQ(s.get("/api/v1/reproductions/last").j()["d_min_cm"], d_min);
    EXPECT_EQ(s.say("the red cup is important").j()["accepted"], true);
    EXPECT_EQ(s.say("the new object is the red cup").j()["accepted"], false);  // no new marker in view
    EXPECT_TRUE(s.get("/api/v1/skill/precision").j()["task_spaces"].contains("left_hand.alignment.red_cup"));
  }
  {  // A damaged objects.json: kept aside and said; the marker is a new object again.
    std::ofstream(fs::path(opt.data_dir) / "objects.json", std::ios::trunc) << "{\"objects\": [{\"name\": 7}]}";
    Server s(opt);
    EXPECT_TRUE(fs::exists(fs::path(opt.data_dir) / "objects.json.rejected"));
    EXPECT_TRUE(s.get("/api/v1/sim/scene").j().contains("marker_3"));
    bool said = false;
    const json events = s.get("/api/v1/events").j();
    for (const auto& e : events)
      if (e["type"] == "said" && e["text"].get<std::string>().find("objects.json") != std::string::npos) said = true;
    EXPECT_TRUE(said);
    EXPECT_EQ(s.say("the new object is the red cup").j()["accepted"], true);
  }
}

TEST(Server, AWholeTeachingSessionOverRestAndARestart) {
  const AppOptions opt = options("session");
  json last_d_min, last_strokes;  // the last reproduction, as a restart must give it back
  {
    Server s(opt);
    // A dashboard watching the stream all along.
    Watcher watcher(s.port, s.app->token());
    ASSERT_EQ(s.say("pay attention").j()["reply"], "You have my attention.");
    const std::vector<std::array<int, 2>> cells = {{4, 1}, {2, 3}, {5, 3}};
    for (const auto& c : cells) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      const Result d = s.post("/api/v1/sim/teacher/demonstrate", "{}");
      ASSERT_EQ(d.status, 200) << d.body;
      EXPECT_EQ(d.j()["accepted"], true) << d.body;
    }
    EXPECT_EQ(s.get("/api/v1/demonstrations").j().size(), 3u);
    // One demonstration's recorded joints (the 3D view's replay): thinned to the rate asked, first and
    // last sample kept, in the model's joint order.
    const json listed = s.get("/api/v1/demonstrations").j();
    const Result one = s.get("/api/v1/demonstrations/demo-2?rate=10");
    ASSERT_EQ(one.status, 200) << one.body;
    const json rec = one.j();
    EXPECT_EQ(rec["joint_names"].size(), 16u);
    const json& smp = rec["samples"];
    const double duration = rec["duration"].get<double>();
    EXPECT_DOUBLE_EQ(duration, listed[1]["duration"].get<double>());
    EXPECT_NEAR(smp.size(), duration * 10 + 1, 2.0);
    EXPECT_NEAR(smp.back()["t"].get<double>() - smp.front()["t"].get<double>(), duration, 1e-9);
    for (size_t k = 1; k + 1 < smp.size(); ++k) EXPECT_NEAR(smp[k]["t"].get<double>() - smp[k - 1]["t"].get<double>(), 0.1, 0.011);
    EXPECT_EQ(smp[0]["q"].size(), 16u);
    EXPECT_EQ(s.get("/api/v1/demonstrations/demo-9").status, 404);
    EXPECT_EQ(s.get("/api/v1/demonstrations/demo-2?rate=0").status, 400);
    EXPECT_EQ(s.get("/api/v1/demonstrations/demo-2?rate=fast").status, 400);
    // The task-space table's control for the right hand's position says the sentence a teacher says.
    const json table = s.get("/api/v1/skill/precision").j();
    const json control = table["task_spaces"]["right_hand.position"]["instructions"]["unimportant"];
    EXPECT_EQ(control["sentence"], "the right hand's position is unimportant");
    EXPECT_EQ(control["task_spaces"], json::array({"right_hand.position"}));
    EXPECT_EQ(s.say(control["sentence"]).j()["accepted"], true);
    for (const char* t : {"the position of the right hand is unimportant", "the green block is unimportant",
                          "the blue block is very important"})
      ASSERT_EQ(s.say(t).j()["accepted"], true) << t;
    ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {2, 2}}}.dump()).status, 200);  // not a training cell
    // The state counts the finished reproductions (the dashboard asks for the last only when there is one).
    EXPECT_EQ(s.get("/api/v1/state").j()["reproductions"], 0);
    const Result im = s.say("imitate");
    ASSERT_EQ(im.j()["mode"], "reproducing") << im.body;
    for (int i = 0; i < 600 && s.get("/api/v1/state").j()["mode"] == "reproducing"; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(s.get("/api/v1/state").j()["reproductions"], 1);
    const Result last = s.get("/api/v1/reproductions/last");
    ASSERT_EQ(last.status, 200) << last.body;
    ASSERT_EQ(last.j()["drawn"], true) << last.body;
    EXPECT_LE(last.j()["d_min_cm"].get<double>(), 1.0) << last.body;  // README: spoken selection within 1 cm
    last_d_min = last.j()["d_min_cm"];
    last_strokes = last.j()["strokes_cm"];
    const json prec = s.get("/api/v1/skill/precision").j();
    EXPECT_EQ(prec["task_spaces"]["right_hand.position"]["importance"], "unimportant");
    // Trajectories: mean and band, the three aligned demonstrations and the last reproduction.
    const json tr = s.get("/api/v1/skill/trajectories?task_space=right_hand.relative_position.blue_block").j();
    EXPECT_EQ(tr["mean"].size(), 1000u);
    EXPECT_EQ(tr["mean"][0].size(), 3u);
    ASSERT_EQ(tr["demonstrations"].size(), 3u);
    EXPECT_EQ(tr["demonstrations"][2].size(), 1000u);
    ASSERT_TRUE(tr["reproduction"].is_object()) << tr["reproduction"].dump();
    const json& rt = tr["reproduction"]["times"];
    EXPECT_GT(rt.size(), 100u);
    EXPECT_NEAR(rt.back().get<double>(), tr["times"].back().get<double>(), 0.6);  // the skill's duration + tail
    // When the mean is lowest (the pencil on the paper), the reproduction is where the mean is, relative
    // to the blue block (the task space said to be very important), within 2 cm.
    size_t low = 0;
    for (size_t k = 0; k < tr["mean"].size(); ++k)
      if (tr["mean"][k][2].get<double>() < tr["mean"][low][2].get<double>()) low = k;
    const double t_low = tr["times"][low].get<double>();
    size_t near = 0;
    for (size_t k = 0; k < rt.size(); ++k)
      if (std::abs(rt[k].get<double>() - t_low) < std::abs(rt[near].get<double>() - t_low)) near = k;
    for (int d = 0; d < 3; ++d)
      EXPECT_NEAR(tr["reproduction"]["values"][near][d].get<double>(), tr["mean"][low][d].get<double>(), 0.02) << d << " at t " << t_low;
    const json small = s.get("/api/v1/skill/trajectories?task_space=right_hand.position&points=50").j();
    EXPECT_EQ(small["times"].size(), 50u);
    EXPECT_EQ(small["demonstrations"][0].size(), 50u);
    EXPECT_EQ(s.get("/api/v1/skill/trajectories?task_space=right_hand.position&points=x").status, 400);
    // The watcher got the precision and trajectories on every skill change and drawn points while the
    // pencil drew (before the result event).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    watcher.stop();
    int precisions = 0, trajectories = 0;
    json last_prec, last_traj;
    for (const auto& m : watcher.seen) {
      if (m["type"] == "precision") {
        ++precisions;
        last_prec = m["precision"];
      }
      if (m["type"] == "trajectories") {
        ++trajectories;
        last_traj = m["task_spaces"];
      }
    }
    EXPECT_GE(precisions, 4);  // start, after each demonstration (3), after each selection
    EXPECT_EQ(last_prec["task_spaces"]["right_hand.relative_position.blue_block"]["importance"], "very_important");
    EXPECT_EQ(last_traj["right_hand.position"]["times"].size(), 100u);
    EXPECT_EQ(last_traj["right_hand.position"]["demonstrations"].size(), 3u);
    EXPECT_TRUE(last_traj["right_hand.position"]["reproduction"].is_object());
    EXPECT_GT(watcher.drawn_points_before_result, 0);
    EXPECT_TRUE(watcher.result_seen);
  }
  // Restart on the same data dir: the skill, the demonstrations and the last reproduction are back.
  Server again(opt);
  EXPECT_EQ(again.get("/api/v1/demonstrations").j().size(), 3u);
  const json st = again.get("/api/v1/state").j();
  EXPECT_EQ(st["skill_learned"], true);
  EXPECT_EQ(st["reproductions"], 0);
  EXPECT_EQ(st["has_reproduction"], true);
  const Result kept = again.get("/api/v1/reproductions/last");
  ASSERT_EQ(kept.status, 200) << kept.body;
  EXPECT_EQ(kept.j()["d_min_cm"], last_d_min);
  EXPECT_EQ(kept.j()["strokes_cm"], last_strokes);
  EXPECT_EQ(again.get("/api/v1/skill/precision").j()["task_spaces"]["right_hand.relative_position.blue_block"]["importance"], "very_important");
}

// Managing demonstrations (issue 18): DELETE /demonstrations/{id} forgets one, the skill relearns from
// the others with its labels, the file goes, ids are not reused, a restart agrees; refused while the
// robot reproduces; a removal the disk refuses keeps the demonstration where it was (507).
// A demonstration left out (PUT /demonstrations/ID {"excluded": true}) stays listed and on disk with its
// flag; the skill is learned from the others, also after a restart; taken in again, from all.
TEST(Server, ADemonstrationLeftOutIsKeptOnDiskAndAcrossARestart) {
  const AppOptions opt = options("exclude-demo");
  auto skill_demos = [](Server& s) { return s.get("/api/v1/skill").j()["demonstrations"]; };
  const fs::path demos_dir = fs::path(opt.data_dir) / "demonstrations";
  {
    Server s(opt);
    ASSERT_EQ(s.say("pay attention").j()["accepted"], true);
    for (const auto& c : std::vector<std::array<int, 2>>{{4, 1}, {2, 3}, {5, 3}}) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      ASSERT_EQ(s.post("/api/v1/sim/teacher/demonstrate", "{}").status, 200);
    }
    const Result out = s.put("/api/v1/demonstrations/demo-2", R"({"excluded": true})");
    ASSERT_EQ(out.status, 200) << out.body;
    EXPECT_EQ(out.j()["reply"], "I leave demonstration 2 out.");
    EXPECT_EQ(out.j()["left_out"], 1);
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-3"])"));
    const json listed = s.get("/api/v1/demonstrations").j();
    ASSERT_EQ(listed.size(), 3u);
    EXPECT_EQ(listed[1]["excluded"], true);
    EXPECT_EQ(listed[0]["excluded"], false);
    EXPECT_EQ(s.get("/api/v1/state").j()["left_out"], 1);
    EXPECT_EQ(json::parse(read_file(demos_dir / "demo-2.json"))["excluded"], true);
    EXPECT_EQ(s.put("/api/v1/demonstrations/demo-9", R"({"excluded": true})").status, 404);
    EXPECT_EQ(s.put("/api/v1/demonstrations/demo-1", R"({"excluded": "yes"})").status, 400);
    EXPECT_EQ(s.put("/api/v1/demonstrations/demo-1", R"({})").status, 400);
  }
  {
    Server s(opt);
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-3"])"));  // restored, still left out
    EXPECT_EQ(s.get("/api/v1/demonstrations").j()[1]["excluded"], true);
    ASSERT_EQ(s.put("/api/v1/demonstrations/demo-2", R"({"excluded": false})").status, 200);
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-2","demo-3"])"));
    EXPECT_FALSE(json::parse(read_file(demos_dir / "demo-2.json")).contains("excluded"));
  }
}

// Named skills: saved with their demonstrations, listed, downloaded, forgotten, loaded back (the same
// precision and labels, new demonstration ids) and reproduced; an uploaded skill.json reproduced as it is.
TEST(Server, ANamedSkillIsSavedForgottenLoadedAndReproduced) {
  const AppOptions opt = options("skills");
  auto precision_of = [](Server& s) {
    json t = s.get("/api/v1/skill/precision").j()["task_spaces"];
    for (auto& [k, v] : t.items()) v.erase("instructions");
    return t;
  };
  auto reproduce = [](Server& s) {
    if (s.say("imitate").j()["mode"] != "reproducing") return json();
    for (int i = 0; i < 600 && s.get("/api/v1/state").j()["mode"] == "reproducing"; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return s.get("/api/v1/reproductions/last").j();
  };
  {
    Server s(opt);
    ASSERT_EQ(s.say("pay attention").j()["accepted"], true);
    for (const auto& c : std::vector<std::array<int, 2>>{{4, 1}, {2, 3}, {5, 3}}) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      ASSERT_EQ(s.post("/api/v1/sim/teacher/demonstrate", "{}").status, 200);
    }
    for (const char* t : {"the position of the right hand is unimportant", "the green block is unimportant", "the blue block is very important"})
      ASSERT_EQ(s.say(t).j()["accepted"], true) << t;
    const json taught = precision_of(s);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_saved"], false);
    EXPECT_EQ(s.post("/api/v1/skills/Bad Name/save", "").status, 400);
    const Result saved = s.post("/api/v1/skills/drawing/save", "");
    ASSERT_EQ(saved.status, 200) << saved.body;
    EXPECT_EQ(saved.j()["demonstrations"], 3);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_name"], "drawing");
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_saved"], true);
    const json listed = s.get("/api/v1/skills").j();
    ASSERT_EQ(listed["skills"].size(), 1u);
    EXPECT_EQ(listed["skills"][0]["name"], "drawing");
    EXPECT_EQ(listed["skills"][0]["demonstrations"], 3);
    EXPECT_EQ(listed["current"], "drawing");
    const json doc = s.get("/api/v1/skills/drawing").j();
    EXPECT_EQ(doc["format_version"], 1);
    EXPECT_EQ(doc["demonstrations"].size(), 3u);
    // A change makes it unsaved; loading over it needs the word.
    ASSERT_EQ(s.say("the left hand is unimportant").j()["accepted"], true);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_saved"], false);
    EXPECT_EQ(s.post("/api/v1/skills/drawing/load", "").status, 409);
    const Result back = s.post("/api/v1/skills/drawing/load", R"({"discard": true})");
    ASSERT_EQ(back.status, 200) << back.body;
    EXPECT_EQ(precision_of(s), taught);
    // Forgotten, then loaded: the same skill, its demonstrations under new ids, and it draws.
    ASSERT_EQ(s.say("forget everything").j()["accepted"], true);
    ASSERT_EQ(s.say("yes").j()["accepted"], true);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_name"], nullptr);
    const Result loaded = s.post("/api/v1/skills/drawing/load", "");
    ASSERT_EQ(loaded.status, 200) << loaded.body;
    EXPECT_EQ(loaded.j()["reply"], "I have loaded the skill and its 3 demonstrations.");
    EXPECT_EQ(s.get("/api/v1/skill").j()["demonstrations"], json::parse(R"(["demo-7","demo-8","demo-9"])"));
    EXPECT_EQ(precision_of(s), taught);
    ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {2, 2}}}.dump()).status, 200);
    // The path "imitate" would take (the dashboard draws it in 3D first), against the path taken.
    const Result planned = s.get("/api/v1/reproductions/plan");
    ASSERT_EQ(planned.status, 200) << planned.body;
    const json plan = planned.j();
    EXPECT_EQ(plan["running"], false);
    ASSERT_GE(plan["right_hand"]["points"].size(), 50u);
    const json drawn = reproduce(s);
    ASSERT_EQ(drawn.value("drawn", false), true) << drawn.dump();
    EXPECT_LE(drawn["d_min_cm"].get<double>(), 1.0) << drawn.dump();
    std::printf("the loaded skill drew at d_min %.2f cm\n", drawn["d_min_cm"].get<double>());
    const json taken = s.get("/api/v1/skill/trajectories?task_space=right_hand.position&points=400").j()["reproduction"];
    ASSERT_TRUE(taken.is_object()) << "the reproduction's hand path";
    // Where the plan presses the pencil into the paper, the paper stops the hand: there the plan is
    // compared at the height the hand came to rest on it (the lowest the hand went), its pressing depth
    // (1-2 cm with the thesis's sample covariance: its conditioning on the start, reason (2) in the
    // README) is printed apart.
    double rest = 1e9;
    for (const auto& v : taken["values"]) rest = std::min(rest, v[2].get<double>());
    double worst = 0, sum = 0, pressed = 0;
    size_t k = 0;
    for (size_t i = 0; i < plan["right_hand"]["times"].size(); ++i) {  // at the plan's times, the path taken's nearest sample
      const double t = plan["right_hand"]["times"][i].get<double>();
      while (k + 1 < taken["times"].size() && taken["times"][k + 1].get<double>() <= t) ++k;
      Eigen::Vector3d a, b;
      for (int d = 0; d < 3; ++d) {
        a[d] = plan["right_hand"]["points"][i][d].get<double>();
        b[d] = taken["values"][k][d].get<double>();
      }
      pressed = std::max(pressed, rest - a.z());
      a.z() = std::max(a.z(), rest);
      worst = std::max(worst, (a - b).norm());
      sum += (a - b).norm();
    }
    const double mean = sum / static_cast<double>(plan["right_hand"]["times"].size());
    std::printf("planned against taken right-hand path: mean %.2f cm, worst %.2f cm; the plan presses %.2f cm below where the paper stopped the hand\n",
                100 * mean, 100 * worst, 100 * pressed);
    EXPECT_LE(mean, 0.01) << "the path shown is the path taken";
    EXPECT_LE(worst, 0.02);
    // An uploaded skill.json (no demonstrations): reproduced as it is.
    const std::string skill_json = s.get("/api/v1/skill").body;
    EXPECT_GT(skill_json.size(), 1u << 20);  // larger than any other request body may be
    const Result up = s.put("/api/v1/skills/bare", skill_json);
    ASSERT_EQ(up.status, 200) << up.body;
    const Result bare = s.post("/api/v1/skills/bare/load", "");
    ASSERT_EQ(bare.status, 200) << bare.body;
    EXPECT_EQ(bare.j()["reply"], "I have loaded the skill.");
    EXPECT_EQ(s.get("/api/v1/state").j()["demonstrations"], 0);
    EXPECT_EQ(precision_of(s), taught);
    EXPECT_EQ(reproduce(s).value("drawn", false), true);
    // What is not a skill, and what is not there.
    EXPECT_EQ(s.put("/api/v1/skills/junk", R"({"format_version": 1, "skill": 3})").status, 400);
    EXPECT_EQ(s.put("/api/v1/skills/junk", "[1, 2]").status, 400);
    EXPECT_EQ(s.get("/api/v1/skills/junk").status, 404);
    EXPECT_EQ(s.post("/api/v1/skills/junk/load", "").status, 404);
    EXPECT_EQ(s.post("/api/v1/skills/drawing/fly", "").status, 404);
    EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/skills/bare", "", s.app->token()).status, 200);
    EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/skills/bare", "", s.app->token()).status, 404);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_name"], nullptr) << "the held skill was deleted";
    ASSERT_EQ(s.post("/api/v1/skills/drawing/load", R"({"discard": true})").status, 200);
  }
  {
    Server s(opt);  // the library is kept across a restart, and which of its skills the session holds
    EXPECT_EQ(s.get("/api/v1/skills").j()["skills"].size(), 1u);
    const json st = s.get("/api/v1/state").j();
    EXPECT_EQ(st["skill_name"], "drawing");
    EXPECT_EQ(st["skill_saved"], true) << "what was loaded is what is held";
    EXPECT_EQ(s.get("/api/v1/skills").j()["current"], "drawing");
    ASSERT_EQ(s.say("the left hand is unimportant").j()["accepted"], true);
    EXPECT_EQ(s.get("/api/v1/state").j()["skill_saved"], false);
  }
  {
    Server s(opt);  // changed before the restart: still its name, and changed
    const json st = s.get("/api/v1/state").j();
    EXPECT_EQ(st["skill_name"], "drawing");
    EXPECT_EQ(st["skill_saved"], false);
    EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/skills/drawing", "", s.app->token()).status, 200);
  }
  Server s(opt);  // its skill deleted: no name
  EXPECT_EQ(s.get("/api/v1/state").j()["skill_name"], nullptr);
  EXPECT_FALSE(fs::exists(fs::path(opt.data_dir) / "held_skill.json"));
}

TEST(Server, ADeletedDemonstrationLeavesTheSkillTheDiskAndARestart) {
  const AppOptions opt = options("delete-demo");
  auto del = [](Server& s, const std::string& id) { return request(s.port, http::verb::delete_, "/api/v1/demonstrations/" + id, "", s.app->token()); };
  auto skill_demos = [](Server& s) { return s.get("/api/v1/skill").j()["demonstrations"]; };
  const fs::path demos_dir = fs::path(opt.data_dir) / "demonstrations";
  {
    Server s(opt);
    ASSERT_EQ(s.say("pay attention").j()["accepted"], true);
    for (const auto& c : std::vector<std::array<int, 2>>{{4, 1}, {2, 3}, {5, 3}, {3, 2}}) {
      ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {c[0], c[1]}}}.dump()).status, 200);
      ASSERT_EQ(s.post("/api/v1/sim/teacher/demonstrate", "{}").status, 200);
    }
    ASSERT_EQ(s.say("the blue block is very important").j()["accepted"], true);
    ASSERT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-2","demo-3","demo-4"])"));
    const Result d = del(s, "demo-2");
    ASSERT_EQ(d.status, 200) << d.body;
    EXPECT_EQ(d.j()["demonstrations"], 3);
    EXPECT_EQ(d.j()["reply"], "I have forgotten demonstration 2.");
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-3","demo-4"])"));
    EXPECT_EQ(s.get("/api/v1/skill/precision").j()["task_spaces"]["right_hand.relative_position.blue_block"]["importance"], "very_important");
    EXPECT_FALSE(fs::exists(demos_dir / "demo-2.json"));
    EXPECT_EQ(del(s, "demo-2").status, 404);
    EXPECT_EQ(del(s, "no-such-demo").status, 404);
    // The disk refuses (a directory where the file was): kept, in its place, and said why.
    fs::remove(demos_dir / "demo-3.json");
    fs::create_directories(demos_dir / "demo-3.json" / "x");
    const Result refused = del(s, "demo-3");
    EXPECT_EQ(refused.status, 507) << refused.body;
    EXPECT_EQ(refused.j()["detail"]["demonstrations"], 3) << refused.body;
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-3","demo-4"])"));
    fs::remove_all(demos_dir / "demo-3.json");
    // A new demonstration takes a new id; none is deleted while the robot draws.
    ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {1, 3}}}.dump()).status, 200);
    const Result fifth = s.post("/api/v1/sim/teacher/demonstrate", "{}");
    ASSERT_EQ(fifth.status, 200) << fifth.body;
    EXPECT_EQ(skill_demos(s), json::parse(R"(["demo-1","demo-3","demo-4","demo-5"])"));
    ASSERT_EQ(s.say("imitate").j()["mode"], "reproducing");
    EXPECT_EQ(del(s, "demo-1").status, 409);
    for (int i = 0; i < 600 && s.get("/api/v1/state").j()["mode"] == "reproducing"; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the reproduction ends by itself (poll, as above)
    ASSERT_EQ(s.get("/api/v1/state").j()["mode"], "learning");
    EXPECT_EQ(del(s, "demo-3").status, 200) << "demo-3's file was gone: nothing to remove is no error";
  }
  Server again(opt);
  json ids = json::array();
  for (const auto& d : again.get("/api/v1/demonstrations").j()) ids.push_back(d["id"]);
  EXPECT_EQ(ids, json::parse(R"(["demo-1","demo-4","demo-5"])"));
}

// §6.1's calibration over REST: the simulated teacher's six random motions set sigma_max, which the
// state shows, every later learn uses, and a restart restores from calibration.json; DELETE returns to
// the config's values. Start and stop by hand (as a person does on the PR2) need learning mode.
TEST(Server, CalibrationIsStoredUsedAndRestoredAfterARestart) {
  const AppOptions opt = options("calibration");
  double sm = 0;
  {
    Server s(opt);
    json c = s.get("/api/v1/calibration").j();
    EXPECT_EQ(c["calibrated"], false);
    EXPECT_EQ(c["sigma_max"]["position"], c["configured"]["position"]);
    EXPECT_EQ(s.post("/api/v1/calibration/start", "").status, 409) << "idle: not in learning mode";
    EXPECT_EQ(s.post("/api/v1/sim/teacher/calibrate", R"({"motions": 1})").status, 400);
    EXPECT_EQ(s.post("/api/v1/sim/teacher/calibrate", R"({"motions": "six"})").status, 400);
    const Result r = s.post("/api/v1/sim/teacher/calibrate", "");
    ASSERT_EQ(r.status, 200) << r.body;
    c = r.j()["calibration"];
    EXPECT_EQ(c["motions"], 6);
    EXPECT_EQ(c["calibrated"], true);
    sm = c["sigma_max"]["position"].get<double>();
    EXPECT_GT(sm, 0.02);
    EXPECT_LT(sm, 0.15);
    EXPECT_EQ(s.get("/api/v1/state").j()["calibration"]["motions"], 6);
    EXPECT_TRUE(fs::exists(fs::path(opt.data_dir) / "calibration.json"));
    // By hand, a seventh motion (the arm barely moves: it still counts as a motion).
    EXPECT_EQ(s.post("/api/v1/calibration/stop", "").status, 409) << "nothing is being recorded";
    ASSERT_EQ(s.post("/api/v1/calibration/start", "").status, 200);
    EXPECT_EQ(s.get("/api/v1/state").j()["mode"], "recording");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const Result stop = s.post("/api/v1/calibration/stop", "");
    ASSERT_EQ(stop.status, 200) << stop.body;
    EXPECT_EQ(stop.j()["calibration"]["motions"], 7);
    sm = stop.j()["calibration"]["sigma_max"]["position"].get<double>();
    // A demonstration learned now uses it.
    ASSERT_EQ(s.put("/api/v1/sim/scene", json{{"blue_block", {4, 1}}}.dump()).status, 200);
    ASSERT_EQ(s.post("/api/v1/sim/teacher/demonstrate", "{}").status, 200);
    EXPECT_DOUBLE_EQ(s.get("/api/v1/skill").j()["precision_config"]["kinds"]["position"]["sigma_max"].get<double>(), sm);
  }
  Server again(opt);
  const json c = again.get("/api/v1/calibration").j();
  EXPECT_EQ(c["motions"], 7);
  EXPECT_DOUBLE_EQ(c["sigma_max"]["position"].get<double>(), sm);
  EXPECT_DOUBLE_EQ(again.get("/api/v1/skill").j()["precision_config"]["kinds"]["position"]["sigma_max"].get<double>(), sm);
  const Result del = request(again.port, http::verb::delete_, "/api/v1/calibration", "", again.app->token());
  ASSERT_EQ(del.status, 200) << del.body;
  EXPECT_EQ(del.j()["calibrated"], false);
  EXPECT_EQ(del.j()["sigma_max"]["position"], del.j()["configured"]["position"]);
  EXPECT_FALSE(fs::exists(fs::path(opt.data_dir) / "calibration.json"));
}

TEST(Server, WebSocketStreamsStateAt50HzAndTakesCommands) {
  Server s(options("stream"));
  namespace websocket = beast::websocket;
  WsClient c(s.port, s.app->token());
  auto& ws = c.ws;
  auto& buf = c.buf;
  net::io_context ioc;
  // A new client gets the current views at once: the precision (nothing learned yet) and the drawing.
  std::optional<json> prec, drawing;
  for (int i = 0; i < 20 && !(prec && drawing); ++i) {
    json m = c.read();
    if (m["type"] == "precision") prec = m;
    if (m["type"] == "drawing") drawing = m;
  }
  ASSERT_TRUE(prec && drawing);
  EXPECT_EQ((*prec)["precision"]["learned"], false);
  EXPECT_EQ((*drawing)["reset"], true);
  const json st = *c.until([](const json& m) { return m["type"] == "state"; });
  EXPECT_EQ(st["state"]["mode"], "idle");
  const auto stamp = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(st["stamp_us"].get<double>(), static_cast<double>(stamp), 1e6);
  // The rate by the frames' own stamps: frames made within one second of the server's clock (how they
  // arrive may bunch up on a loaded machine).
  const int64_t first = st["stamp_us"].get<int64_t>();
  int states = 0;
  for (int64_t at = first; at < first + 1000000;) {
    const json m = c.read();
    if (m["type"] != "state") continue;
    at = m["stamp_us"].get<int64_t>();
    if (at < first + 1000000) ++states;
  }
  EXPECT_GE(states, kSanitized ? 5 : 45);  // under ASan: frames flow (its rate depends on the machine's load)
  EXPECT_LE(states, 55);
  ws.write(net::buffer(json{{"type", "command"}, {"text", "pay attention"}}.dump()));
  bool replied = false, event = false;
  for (int i = 0; i < 200 && !(replied && event); ++i) {
    buf.clear();
    ws.read(buf);
    const json m = json::parse(beast::buffers_to_string(buf.data()));
    if (m["type"] == "reply") {
      EXPECT_EQ(m["result"]["reply"], "You have my attention.");
      replied = true;
    }
    // Every client hears about the command as an event, whoever sent it.
    if (m["type"] == "event" && m["event"]["type"] == "command") {
      EXPECT_EQ(m["event"]["text"], "pay attention");
      event = true;
    }
  }
  EXPECT_TRUE(replied);
  EXPECT_TRUE(event);
  const json events = s.get("/api/v1/events?since=0").j();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()["type"], "command");
  EXPECT_EQ(s.get("/api/v1/events?since=x").status, 400);
  ws.close(websocket::close_code::normal);
  // Without the token there is no stream.
  net::ip::tcp::socket sock2(ioc);
  sock2.connect({net::ip::make_address("127.0.0.1"), s.port});
  websocket::stream<net::ip::tcp::socket&> ws2(sock2);
  beast::error_code ec;
  ws2.handshake("127.0.0.1", "/api/v1/stream", ec);
  EXPECT_TRUE(ec);
  EXPECT_EQ(s.get("/api/v1/health").status, 200);
}

TEST(Server, ASlowStreamClientSlowsNobody) {
  AppOptions opt = options("slow");
  opt.sim_speed = 1;  // real time: the loop must keep pace while a client does not read
  Server s(opt);
  // A client with a tiny receive buffer that never reads: its socket fills at once, its thread blocks in
  // write, and its queue overflows.
  WsClient sleeper(s.port, s.app->token(), 2048);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(s.say("pay attention").status, 200);  // events for every client, the sleeper's queue too
  WsClient reader(s.port, s.app->token());
  const double sim0 = reader.until([](const json& m) { return m["type"] == "state"; })->at("state")["time"].get<double>();
  const auto t0 = std::chrono::steady_clock::now();
  int states = 0;
  double sim1 = sim0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    const json m = reader.read();
    if (m["type"] == "state") {
      ++states;
      sim1 = m["state"]["time"].get<double>();
    }
  }
  EXPECT_GE(states, 3 * (kSanitized ? 5 : 45));
  EXPECT_LE(states, 3 * 55);
  if (!kSanitized) {
    EXPECT_NEAR(sim1 - sim0, 3.0, 0.15);  // the control loop kept real time (2-5x slower under ASan)
  }
  EXPECT_EQ(s.get("/api/v1/health").status, 200);
}

TEST(Server, ExperimentRunner) {
  AppOptions opt = options("experiment");
  opt.truth_poses = true;
  // The robot in real time, as a lab runs it: an experiment runs at nice 10, and a world stepped as fast
  // as possible beside it (sim_speed 0) would leave it a tenth of a core.
  opt.sim_speed = 1;
  Server s(opt);
  // Bad requests say what is wrong and what is accepted.
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"demos": 0})").status, 400);
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"demos": "3"})").status, 400);
  const Result unknown = s.post("/api/v1/experiments", R"({"conditions": "fast"})");
  EXPECT_EQ(unknown.status, 400);
  EXPECT_NE(unknown.j()["detail"].get<std::string>().find("spoken"), std::string::npos) << unknown.body;
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"test_cells": [[1, 5]]})").status, 400);  // target under the green block
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"colour": "blue"})").status, 400);
  const Result teacher = s.post("/api/v1/experiments", R"({"teacher": "robotic"})");
  EXPECT_EQ(teacher.status, 400);
  EXPECT_NE(teacher.body.find("precise"), std::string::npos) << teacher.body;
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"teacher_variability": -1})").status, 400);
  EXPECT_EQ(s.post("/api/v1/experiments", R"({"sigma_max": "guessed"})").status, 400);
  for (const char* bad : {R"({"selection": "best"})", R"({"selection": 2})", R"({"covariance_plus": "ledoit"})", R"({"dtw_features_plus": "phases"})"}) {
    const Result r = s.post("/api/v1/experiments", bad);
    EXPECT_EQ(r.status, 400) << bad;
    EXPECT_TRUE(r.body.find("leave_one_out") != std::string::npos || r.body.find("sample") != std::string::npos ||
                r.body.find("derivatives") != std::string::npos) << "what would be accepted: " << r.body;
  }
  EXPECT_EQ(s.post("/api/v1/experiments", R"([])").status, 400);
  EXPECT_EQ(request(s.port, http::verb::post, "/api/v1/experiments", "{}").status, 401);
  EXPECT_EQ(s.get("/api/v1/experiments/exp-99").status, 404);
  // A small experiment: spoken, N = 1..2, one cell, one trial.
  const Result started = s.post("/api/v1/experiments", R"({"conditions": ["spoken"], "demos": 2, "trials": 1, "test_cells": "2,2", "selection": "leave_one_out",
                                                            "covariance_plus": "sample", "dtw_features_plus": "values"})");
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string id = started.j()["id"];
  EXPECT_EQ(s.post("/api/v1/experiments", "{}").status, 409);  // one at a time
  json e;
  // Up to 10 min: a guard against a hang, not a time limit. The experiment runs at nice 10 and yields to
  // whatever else the host runs (under the sanitizers, beside other tests on a loaded host, it had not
  // begun its first trial after 2 min once; alone it takes ~20 s there).
  for (int i = 0; i < 6000; ++i) {
    e = s.get("/api/v1/experiments/" + id).j();
    if (e["status"] != "running") break;
    EXPECT_LE(e["done"].get<int>(), 2);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(e["status"], "done") << e.dump();
  EXPECT_EQ(e["done"], 2);
  EXPECT_EQ(e["total"], 2);
  // The + conditions' options are the experiment's, and its result says them.
  EXPECT_EQ(e["result"]["options"]["selection_plus"], "leave_one_out") << e["result"]["options"].dump();
  EXPECT_EQ(e["result"]["options"]["covariance_plus"], "sample");
  EXPECT_EQ(e["result"]["options"]["dtw_features_plus"], "values");
  const json& per_n = e["result"]["summary"]["spoken"];
  ASSERT_EQ(per_n.size(), 2u);
  for (const auto& row : per_n) EXPECT_LE(row["d_min_mean_cm"].get<double>(), 1.0) << row.dump();
  EXPECT_NE(e["tables"].get<std::string>().find("d_min"), std::string::npos);
  EXPECT_EQ(s.get("/api/v1/experiments").j().size(), 1u);
  // The stream's events told of its progress; a finished one cannot be cancelled.
  bool finished_event = false;
  for (const auto& ev : s.get("/api/v1/events?since=0").j())
    if (ev["type"] == "experiment" && ev["status"] == "done") finished_event = true;
  EXPECT_TRUE(finished_event);
  EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/experiments/" + id, "", s.app->token()).status, 409);
  // A long one, cancelled.
  const Result big = s.post("/api/v1/experiments", R"({"conditions": "auto,spoken", "demos": 10, "trials": 3})");
  ASSERT_EQ(big.status, 202);
  const std::string big_id = big.j()["id"];
  EXPECT_EQ(request(s.port, http::verb::delete_, "/api/v1/experiments/" + big_id, "", s.app->token()).status, 202);
  for (int i = 0; i < 300 && s.get("/api/v1/experiments/" + big_id).j()["status"] == "running"; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(s.get("/api/v1/experiments/" + big_id).j()["status"], "cancelled");
  // Every trial as CSV: a header and a row per reproduction, the JSON's values.
  const Result csv = s.get("/api/v1/experiments/" + id + ".csv");
  ASSERT_EQ(csv.status, 200) << csv.body;
  std::istringstream lines(csv.body);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "condition,n,corrections,column,row,trial,drawn,d_min_cm,d_max_cm,length_cm,peak_speed_pct");
  const json& trials = e["result"]["trials"];
  size_t rows = 0;
  for (; std::getline(lines, line); ++rows) {
    ASSERT_LT(rows, trials.size());
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 8u) << line;
    EXPECT_EQ(f[0], "spoken");
    EXPECT_EQ(std::stoi(f[1]), trials[rows]["n"].get<int>());
    EXPECT_EQ(f[3] + "," + f[4], "2,2");
    EXPECT_NEAR(std::stod(f[7]), trials[rows]["d_min_cm"].get<double>(), 1e-8) << line;
  }
  EXPECT_EQ(rows, trials.size());
  EXPECT_EQ(s.get("/api/v1/experiments/" + big_id + ".csv").status, 409) << "a cancelled run has no results";
  EXPECT_EQ(s.get("/api/v1/experiments/exp-99.csv").status, 404);
  // Kept across a restart: the ended runs are files of the data directory, which a new runner (the next
  // server's) reads back; a file it cannot use is kept aside, and new ids go on above every one seen.
  const fs::path dir = fs::path(opt.data_dir) / "experiments";
  ASSERT_TRUE(fs::exists(dir / (id + ".json")));
  write_file_atomic((dir / "exp-7.json").string(), "{\"id\": \"exp-7\", \"status\": \"done\"");
  const RobotModel model = RobotModel::from_urdf_file(LFD_DEFAULT_URDF);
  ExperimentRunner again(model, [](json) {}, dir);
  const json listed = json::parse(again.list().body);
  ASSERT_EQ(listed.size(), 2u) << listed.dump();
  EXPECT_EQ(listed[0]["id"], id);
  EXPECT_EQ(listed[1]["id"], big_id);
  EXPECT_EQ(listed[1]["status"], "cancelled");
  const json back = json::parse(again.get(id).body);
  EXPECT_EQ(back["result"], e["result"]);
  EXPECT_EQ(back["tables"], e["tables"]);
  EXPECT_EQ(again.get(id + ".csv").body, csv.body);
  ASSERT_EQ(again.kept_aside().size(), 1u);
  EXPECT_NE(again.kept_aside()[0].find("exp-7.json"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "exp-7.json.rejected"));
  sim::ExperimentOptions tiny;
  tiny.max_demos = 1;
  const HttpResponse next = again.start(json::object(), tiny);
  ASSERT_EQ(next.status, 202);
  EXPECT_EQ(json::parse(next.body)["id"], "exp-8");
  again.stop();
}

TEST(Server, IdleConnectionsAreClosed) {
  App app(options("idle"));
  ServerLimits lim;
  lim.read_timeout = std::chrono::milliseconds(800);
  HttpServer http(app, "127.0.0.1", 0, lim);
  app.start();
  http.start();
  net::io_context ioc;
  // A client that sends half a request and then nothing, and one that keeps an idle keep-alive.
  net::ip::tcp::socket half(ioc), idle(ioc);
  half.connect({net::ip::make_address("127.0.0.1"), http.port()});
  net::write(half, net::buffer(std::string("GET /api/v1/health HTTP/1.1\r\nHost: x\r\n")));
  idle.connect({net::ip::make_address("127.0.0.1"), http.port()});
  const auto t0 = std::chrono::steady_clock::now();
  beast::error_code ec;
  char byte;
  half.read_some(net::buffer(&byte, 1), ec);  // blocks until the server closes it
  EXPECT_EQ(ec, net::error::eof);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.7);
  EXPECT_LE(waited, 2.0);
  idle.read_some(net::buffer(&byte, 1), ec);
  EXPECT_EQ(ec, net::error::eof);
  // Active clients are served meanwhile and afterwards.
  EXPECT_EQ(request(http.port(), http::verb::get, "/api/v1/health").status, 200);
  http.stop();
  app.stop();
}

// The route table is data: exact and prefix paths, 404 naming the paths, 405 naming the methods, the
// public routes; no sockets.
TEST(Routes, DispatchIsAPureFunctionOfTheRequestAndTheTable) {
  RouteTable t;
  std::vector<std::string> seen;
  t.add("GET", "/health", "liveness", [&](const HttpRequest&, const std::string&) { return json_response(200, {{"ok", true}}); }, false)
      .add("GET", "/things/", "one thing", [&](const HttpRequest&, const std::string& id) {
        seen.push_back(id);
        return json_response(200, {{"id", id}});
      })
      .add("DELETE", "/things/", "drop one", [&](const HttpRequest&, const std::string& id) { return json_response(202, {{"id", id}}); })
      .add("POST", "/things", "add one", [&](const HttpRequest& r, const std::string&) { return json_response(201, body_json(r)); });
  EXPECT_THROW(t.add("GET", "/health", "again", nullptr), Error);
  auto call = [&](const std::string& method, const std::string& path, const std::string& body = "") {
    return t.dispatch({method, "/api/v1" + path, "", "", body, "127.0.0.1", ""}, path);
  };
  EXPECT_EQ(call("GET", "/health").status, 200);
  const HttpResponse one = call("GET", "/things/42");
  EXPECT_EQ(one.status, 200);
  EXPECT_EQ(json::parse(one.body)["id"], "42");
  EXPECT_EQ(call("DELETE", "/things/7").status, 202);
  EXPECT_EQ(call("POST", "/things", R"({"a":1})").status, 201);
  EXPECT_THROW((void)call("POST", "/things", "{"), Error);  // a 400 where App catches it
  const HttpResponse wrong = call("PUT", "/things/1");
  EXPECT_EQ(wrong.status, 405);
  EXPECT_EQ(json::parse(wrong.body)["detail"]["allow"], json::array({"GET", "DELETE"}));
  const HttpResponse none = call("GET", "/nothing");
  EXPECT_EQ(none.status, 404);
  EXPECT_EQ(json::parse(none.body)["detail"]["paths"], json::array({"/api/v1/health", "/api/v1/things/{id}", "/api/v1/things"}));
  EXPECT_EQ(call("GET", "/things/").status, 404) << "a prefix route needs something after it";
  EXPECT_EQ(seen, std::vector<std::string>{"42"});
  EXPECT_FALSE(t.needs_token("GET", "/health"));
  EXPECT_TRUE(t.needs_token("POST", "/health"));
  EXPECT_TRUE(t.needs_token("GET", "/nothing")) << "unknown paths need the token: nothing is told to a stranger";
  EXPECT_EQ(t.list().size(), 4u);
  // The same table as OpenAPI: a path per route, the token where needed, the prefix's parameter.
  const json api = t.openapi("test", "1");
  EXPECT_EQ(api["openapi"], "3.0.3");
  EXPECT_EQ(api["servers"][0]["url"], "/api/v1");
  EXPECT_EQ(api["paths"].size(), 3u);
  EXPECT_EQ(api["paths"]["/health"]["get"]["summary"], "liveness");
  EXPECT_EQ(api["paths"]["/health"]["get"]["security"], json::array());
  EXPECT_FALSE(api["paths"]["/health"]["get"]["responses"].contains("401"));
  EXPECT_EQ(api["paths"]["/things/{rest}"]["delete"]["security"], json::parse(R"([{"token": []}])"));
  EXPECT_EQ(api["paths"]["/things/{rest}"]["get"]["parameters"][0]["in"], "path");
  EXPECT_TRUE(api["paths"]["/things"]["post"].contains("requestBody"));
  EXPECT_EQ(api["paths"]["/things"]["post"]["responses"]["401"]["content"]["application/json"]["schema"]["$ref"], "#/components/schemas/Error");
  std::set<std::string> ids;
  for (const auto& [path, ops] : api["paths"].items())
    for (const auto& [m, op] : ops.items()) EXPECT_TRUE(ids.insert(op["operationId"].get<std::string>()).second) << path << " " << m;
}

// App's own table, called without sockets and without a running loop: every route answers (no 404,
// 405 or 500 for its own method and path), /routes lists them, and the backend decides the /sim routes.
TEST(Routes, EveryRouteOfTheAppAnswersWithoutSockets) {
  AppOptions o = options("routes");
  App app(o);  // not started: jobs run inline
  const HttpRequest base = authorized(app);
  auto call = [&](const std::string& method, const std::string& path, const std::string& body = "") { return call_app(app, method, path, body); };
  const json listed = json::parse(call("GET", "/routes").body);
  ASSERT_EQ(listed.size(), app.routes().routes().size());
  std::set<std::string> paths;
  for (const auto& r : listed) paths.insert(r["method"].get<std::string>() + " " + r["path"].get<std::string>());
  for (const char* expected : {"GET /api/v1/health", "GET /api/v1/state", "POST /api/v1/commands", "GET /api/v1/skill", "GET /api/v1/skill/precision",
                               "GET /api/v1/skill/trajectories", "GET /api/v1/demonstrations", "GET /api/v1/reproductions/last",
                               "GET /api/v1/sim/scene", "PUT /api/v1/sim/scene", "POST /api/v1/sim/teacher/demonstrate",
                               "GET /api/v1/experiments", "POST /api/v1/experiments", "GET /api/v1/calibration", "DELETE /api/v1/demonstrations/{id}",
                               "GET /api/v1/robot/urdf"})
    EXPECT_TRUE(paths.count(expected)) << expected;
  for (const auto& r : app.routes().routes()) {
    // Routes that wait for the control loop to finish a motion are answered 503 when it does not run.
    const std::string path = r.path + (r.prefix ? "exp-0" : "");
    const HttpResponse out = call(r.method, path, r.method == "GET" || r.method == "DELETE" ? "" : "{}");
    const json j = out.content_type == "application/json" ? json::parse(out.body) : json();
    EXPECT_FALSE(j.is_object() && j.value("error", "").rfind("no route", 0) == 0) << r.method << " " << path << ": " << out.body;
    EXPECT_NE(out.status, 405) << r.method << " " << path;
    EXPECT_LT(out.status, 500 + (out.status == 503 || out.status == 504 ? 100 : 0)) << r.method << " " << path << ": " << out.body;
  }
  EXPECT_EQ(call("GET", "/health").status, 200);
  // The whole table as OpenAPI: every route, under its method.
  const json api = json::parse(call("GET", "/openapi.json").body);
  size_t operations = 0;
  for (const auto& [path, ops] : api["paths"].items()) operations += ops.size();
  EXPECT_EQ(operations, app.routes().routes().size());
  EXPECT_TRUE(api["paths"]["/reproductions/plan"].contains("get"));
  EXPECT_TRUE(api["paths"]["/skills/{rest}"].contains("post"));
  // Every route's bodies described (server/api/schemas.json), no description without a route, and every
  // schema named there is a component (tests/e2e/openapi.mjs checks real answers against them).
  const std::vector<std::string> undescribed = app.routes().undescribed(api_bodies());
  EXPECT_TRUE(undescribed.empty()) << ::testing::PrintToString(undescribed);
  std::vector<std::string> refs;
  std::function<void(const json&)> walk = [&](const json& j) {
    if (j.is_object())
      for (const auto& [k, v] : j.items()) {
        if (k == "$ref") refs.push_back(v.get<std::string>());
        walk(v);
      }
    if (j.is_array())
      for (const auto& v : j) walk(v);
  };
  walk(api);
  EXPECT_GT(refs.size(), 40u);
  for (const auto& ref : refs) {
    ASSERT_EQ(ref.rfind("#/components/schemas/", 0), 0u) << ref;
    EXPECT_TRUE(api["components"]["schemas"].contains(ref.substr(21))) << ref;
  }
  EXPECT_EQ(api["paths"]["/state"]["get"]["responses"]["200"]["content"]["application/json"]["schema"]["$ref"], "#/components/schemas/State");
  EXPECT_EQ(api["paths"]["/experiments"]["post"]["responses"].count("202"), 1u);
  EXPECT_TRUE(api["paths"]["/speech/recognize"]["post"]["requestBody"]["content"].contains("audio/wav"));
  EXPECT_TRUE(api["paths"]["/robot/urdf"]["get"]["responses"]["200"]["content"].contains("application/xml"));
  // The 3D view's robot: the URDF the model was built from, as XML.
  const HttpResponse urdf = call("GET", "/robot/urdf");
  EXPECT_EQ(urdf.status, 200);
  EXPECT_EQ(urdf.content_type, "application/xml");
  EXPECT_EQ(RobotModel::from_urdf_string(urdf.body).joint_names(), RobotModel::from_urdf_file(LFD_DEFAULT_URDF).joint_names());
  EXPECT_EQ(call("PATCH", "/state").status, 405);
  HttpRequest anonymous = base;
  anonymous.authorization.clear();
  anonymous.path = "/api/v1/nothing";
  EXPECT_EQ(app.handle(anonymous).status, 401) << "no route list for a client without the token";
  anonymous.path = "/api/v1/health";
  EXPECT_EQ(app.handle(anonymous).status, 200);
  EXPECT_EQ(json::parse(app.handle(anonymous).body)["backend"], "sim");
}

// Writes leave the caller at once, run in order on one other thread, undo before their result is known,
// and are all done when the writer ends.
TEST(SerialWorker, WritesRunInOrderOffTheCallersThreadAndFailuresUndoFirst) {
  std::vector<int> order;
  std::mutex mu;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  const auto caller = std::this_thread::get_id();
  std::thread::id writer_thread;
  std::vector<std::shared_future<std::string>> results;
  bool undone_before_result = false;
  std::atomic<bool> undone{false};
  {
    SerialWorker w;
    results.push_back(w.submit([&] {
      released.wait();  // a write stalled in the kernel
      std::lock_guard<std::mutex> lock(mu);
      writer_thread = std::this_thread::get_id();
      order.push_back(1);
    }));
    // The caller is not held by the stalled write.
    results.push_back(w.submit([&] { throw Error("disk full"); }, [&](const std::string& why) {
      EXPECT_EQ(why, "disk full");
      undone = true;
    }));
    results.push_back(w.submit([&] {
      std::lock_guard<std::mutex> lock(mu);
      order.push_back(3);
    }));
    EXPECT_EQ(w.pending(), 3u);
    EXPECT_EQ(results[0].wait_for(std::chrono::seconds(0)), std::future_status::timeout);
    release.set_value();
    EXPECT_EQ(results[1].get(), "disk full");
    undone_before_result = undone.load();
    for (int i = 0; i < 10; ++i) results.push_back(w.submit([&, i] {
      std::lock_guard<std::mutex> lock(mu);
      order.push_back(10 + i);
    }));
  }  // the writer ends: every queued write is done
  EXPECT_TRUE(undone_before_result);
  EXPECT_EQ(results[0].get(), "");
  EXPECT_NE(writer_thread, caller);
  std::vector<int> expected = {1, 3};
  for (int i = 0; i < 10; ++i) expected.push_back(10 + i);
  EXPECT_EQ(order, expected);
  for (auto& r : results) EXPECT_EQ(r.wait_for(std::chrono::seconds(0)), std::future_status::ready);
}

TEST(Stream, BoundedQueuesDropStateFramesFirstAndCloseHopelessClients) {
  Hub hub(4);
  auto a = hub.subscribe({make_message("hello")});
  auto b = hub.subscribe();
  EXPECT_EQ(hub.clients(), 2u);
  for (int i = 0; i < 10; ++i) hub.publish(make_message("state " + std::to_string(i)), true);
  // a: "hello" kept, the newest state frames kept, the older ones dropped.
  EXPECT_EQ(a->queued(), 4u);
  EXPECT_EQ(*a->pop(std::chrono::milliseconds(0)), "hello");
  EXPECT_EQ(*a->pop(std::chrono::milliseconds(0)), "state 7");
  EXPECT_EQ(a->dropped(), 7u);
  // An event takes the place of the oldest state frame.
  hub.publish(make_message("event"));
  EXPECT_EQ(*b->pop(std::chrono::milliseconds(0)), "state 7");
  // A queue full of messages that must arrive: the client is closed (it reconnects), others go on.
  while (a->pop(std::chrono::milliseconds(0))) {
  }
  for (int i = 0; i < 4; ++i) hub.publish(make_message("event " + std::to_string(i)));
  EXPECT_TRUE(b->closed());
  EXPECT_EQ(b->pop(std::chrono::milliseconds(0)), nullptr);
  EXPECT_FALSE(a->closed());  // a read its queue and had room for all four
  EXPECT_EQ(a->queued(), 4u);
  EXPECT_EQ(hub.clients(), 2u);  // b closed but still held by its connection
  while (a->pop(std::chrono::milliseconds(0))) {
  }
  b.reset();
  hub.publish(make_message("x"));
  EXPECT_EQ(hub.clients(), 1u);
  // pop waits for a message.
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    hub.publish(make_message("late"));
  });
  Message m;
  while ((m = a->pop(std::chrono::milliseconds(500))) && *m != "late") {
  }
  later.join();
  ASSERT_TRUE(m);
  EXPECT_EQ(*m, "late");
}

// The loop's job queue: nothing is queued while no loop takes jobs (the caller runs it itself); jobs
// come out in order; a queued job or wake() ends the loop's wait; after close() what was queued is
// still taken and new jobs are refused.
TEST(Loop, JobQueueTakesJobsOnlyWhileOpenInOrderAndEndsTheWait) {
  JobQueue q;
  EXPECT_FALSE(q.post([] {}));
  q.open();
  std::vector<int> ran;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(q.post([&ran, i] { ran.push_back(i); }));
  // A job is waiting: the wait ends at once, however far off the tick.
  EXPECT_TRUE(q.wait_until(JobQueue::clock::now() + std::chrono::hours(1)));
  for (auto& j : q.take()) j();
  EXPECT_EQ(ran, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(q.take().empty());
  // Nothing queued: the wait lasts until its time (here: already past) ...
  EXPECT_FALSE(q.wait_until(JobQueue::clock::now() - std::chrono::seconds(1)));
  // ... or until another thread posts or wakes it.
  std::thread poster([&] { q.post([&ran] { ran.push_back(3); }); });
  EXPECT_TRUE(q.wait_until(JobQueue::clock::now() + std::chrono::hours(1)));
  poster.join();
  for (auto& j : q.take()) j();
  std::thread waker([&] { q.wake(); });
  waker.join();
  EXPECT_TRUE(q.wait_until(JobQueue::clock::now() + std::chrono::hours(1)));  // the wake is kept for the next wait
  EXPECT_FALSE(q.wait_until(JobQueue::clock::now() - std::chrono::seconds(1)));  // and used up
  EXPECT_TRUE(q.post([&ran] { ran.push_back(4); }));
  q.close();
  EXPECT_FALSE(q.post([] {}));
  auto left = q.take();
  ASSERT_EQ(left.size(), 1u);
  left.front()();
  EXPECT_EQ(ran, (std::vector<int>{0, 1, 2, 3, 4}));
}

// The control loop: jobs from other threads run on its thread, in order, between ticks; a tick that
// throws is handed to `failed` and the loop ticks on; stopped, jobs run on the caller's thread.
TEST(Loop, AControlLoopRunsJobsInOrderBetweenTicksAndOutlivesAFailingTick) {
  std::atomic<long> ticks{0};
  std::vector<std::string> failures;  // loop thread while it runs
  std::thread::id loop_thread;
  ControlLoop loop({0.0}, [&] {
    loop_thread = std::this_thread::get_id();
    if (++ticks == 3) throw std::runtime_error("tick three");
  }, [&](const std::string& what) { failures.push_back(what); });
  EXPECT_FALSE(loop.paced());
  EXPECT_EQ(loop.run([] { return 7; }), 7) << "not started: inline";
  loop.start();
  std::vector<int> order;
  for (int k = 0; k < 4; ++k) loop.post([&order, k] { order.push_back(k); });
  const long at = loop.run([&] { return ticks.load(); });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3})) << "posted jobs run before a later run() returns, in order";
  EXPECT_TRUE(loop.run([&] { return std::this_thread::get_id() == loop_thread || ticks == 0; }));
  // Ticks go on between jobs: wait (by jobs, never by sleeping) until three more ticks ran.
  for (int i = 0; i < 100000 && loop.run([&] { return ticks.load(); }) < at + 3; ++i) {
  }
  EXPECT_GE(ticks.load(), at + 3);
  EXPECT_THROW(loop.run([]() -> int { throw Error("from a job"); }), Error) << "a job's exception comes back to its caller";
  EXPECT_EQ(loop.run([&] { return failures; }), std::vector<std::string>{"tick three"});
  const json stats = loop.stats(true);
  EXPECT_GT(stats["duration"]["count"].get<long>(), 3);
  EXPECT_EQ(stats["late"]["count"].get<long>(), 0) << "an unpaced loop has no due times";
  loop.stop();
  loop.stop();  // idempotent
  EXPECT_FALSE(loop.running());
  const std::thread::id here = std::this_thread::get_id();
  EXPECT_EQ(loop.run([] { return std::this_thread::get_id(); }), here);
}

// What the stream sends of the drawing: each point once, the last stroke continued where it was
// left, and a reset (everything again) when the paper was cleared or what was sent is gone.
TEST(Views, DrawingChangesCarryEachPointOnceAndResetWhenThePaperIsCleared) {
  DrawingCursor c;
  std::vector<sim::Stroke> strokes;
  json m = drawing_change(strokes, 0, c);
  ASSERT_FALSE(m.is_null()) << "the first message resets";
  EXPECT_TRUE(m["reset"].get<bool>());
  EXPECT_TRUE(m["strokes"].empty());
  EXPECT_TRUE(drawing_change(strokes, 0, c).is_null()) << "nothing new";
  strokes.push_back({});
  strokes[0].points = {{0.01, 0.02}, {0.03, 0.04}};
  m = drawing_change(strokes, 0, c);
  EXPECT_FALSE(m["reset"].get<bool>());
  EXPECT_EQ(m["strokes"], json::parse(R"([{"index":0,"points":[[1.0,2.0],[3.0,4.0]]}])"));
  strokes[0].points.push_back({0.05, 0.06});
  strokes.push_back({});
  strokes[1].points = {{0.10, 0.20}};
  m = drawing_change(strokes, 0, c);
  EXPECT_EQ(m["strokes"], json::parse(R"([{"index":0,"points":[[5.0,6.0]]},{"index":1,"points":[[10.0,20.0]]}])"));
  EXPECT_TRUE(drawing_change(strokes, 0, c).is_null());
  m = drawing_change(strokes, 1, c);  // cleared (the same strokes again, from a new epoch)
  EXPECT_TRUE(m["reset"].get<bool>());
  EXPECT_EQ(m["strokes"].size(), 2u);
  EXPECT_EQ(m["strokes"][0]["points"].size(), 3u);
  strokes.pop_back();  // fewer strokes than were sent: a reset
  m = drawing_change(strokes, 1, c);
  EXPECT_TRUE(m["reset"].get<bool>());
  EXPECT_EQ(m["strokes"].size(), 1u);
}

namespace {

// A robot of the test's own: a FakeBackend whose clock the simulator advances each tick, and a
// simulator that records what the App asks of it and runs the teacher's steps as the real ones do.
class FakeSimulator final : public Simulator {
 public:
  explicit FakeSimulator(FakeBackend& robot) : robot_(robot) {}
  std::optional<double> time() const override { return robot_.snapshot.time; }
  void before_tick() override {
    robot_.snapshot.time += 0.001;
    robot_.snapshot.arm_relaxed[0] = robot_.relaxed[0];
    robot_.snapshot.arm_relaxed[1] = robot_.relaxed[1];
  }
  void clear_drawing() override { ++epoch_; }
  long drawing_epoch() const override { return epoch_; }
  std::vector<sim::Stroke> strokes() override { return {}; }
  json scene() override { return {{"cells", cells}, {"pencil_cm", nullptr}}; }
  std::string place_blocks(ControlLoop& loop, const BlockMoves& moves) override {
    loop.run([&] {
      for (const auto& [name, cell] : moves) cells[name] = {cell[0], cell[1]};
    });
    return "";
  }
  // As the embedded world's teacher: ready and begin in one job with the motion's start (nothing is
  // recorded before it), end from after_tick when the robot's clock says the second is over.
  TeacherOutcome demonstrate(ControlLoop& loop, const TeacherSteps& steps, std::chrono::seconds) override {
    std::promise<void> done;
    const std::string refused = loop.run([&]() -> std::string {
      if (std::string why = steps.ready(); !why.empty()) return why;
      if (std::string why = steps.begin(); !why.empty()) return why;
      relaxed_during = robot_.relaxed[0];
      until_ = robot_.snapshot.time + 1.0;  // the teacher moves the hand for a second of the robot's time
      end_ = [&] {
        steps.end();
        done.set_value();
      };
      return "";
    });
    if (!refused.empty()) return {TeacherOutcome::refused, refused};
    done.get_future().wait();
    ++demonstrations;
    return {TeacherOutcome::done, "taught"};
  }
  void after_tick() override {
    if (end_ && robot_.snapshot.time >= until_ - 1e-9) std::exchange(end_, nullptr)();
  }
  json cells = {{"blue_block", {2, 3}}};  // loop thread
  bool relaxed_during = false;
  int demonstrations = 0;

 private:
  FakeBackend& robot_;
  long epoch_ = 0;
  double until_ = 0;            // loop thread
  std::function<void()> end_;  // loop thread
};

}  // namespace

// The App runs on whatever robot the composition root gives it: a fake backend and simulator here,
// with the same routes (health names the backend, the scene and the teacher go to the simulator).
TEST(App, RunsOnTheRobotItIsGiven) {
  Robot r;
  r.kind = "fake";
  r.model = std::make_unique<const RobotModel>(RobotModel::from_urdf_file(LFD_DEFAULT_URDF));
  auto backend = std::make_unique<FakeBackend>();
  FakeBackend& fake = *backend;
  fake.snapshot.joint_names = r.model->joint_names();
  fake.snapshot.effort = Eigen::VectorXd::Zero(RobotModel::kNq);
  for (const char* b : {"blue_block", "green_block"}) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.6, b[0] == 'b' ? -0.1 : 0.1, 0.75);
    fake.snapshot.objects[b] = T;
  }
  auto sim = std::make_unique<FakeSimulator>(fake);
  FakeSimulator& fake_sim = *sim;
  r.backend = std::move(backend);
  r.simulator = std::move(sim);
  r.loop_speed = 0;  // unpaced
  App app(options("fake-robot"), std::move(r));
  app.start();
  auto call = [&](const std::string& method, const std::string& path, const std::string& body = "") { return call_app(app, method, path, body); };
  const HttpResponse health = call("GET", "/health");
  EXPECT_EQ(json::parse(health.body)["backend"], "fake");
  EXPECT_EQ(json::parse(call("GET", "/state").body)["backend"], "fake");
  EXPECT_EQ(json::parse(call("GET", "/sim/scene").body), json::parse(R"({"blue_block":[2,3]})"));
  const HttpResponse moved = call("PUT", "/sim/scene", R"({"blue_block": [4, 1]})");
  EXPECT_EQ(moved.status, 200) << moved.body;
  EXPECT_EQ(json::parse(moved.body), json::parse(R"({"blue_block":[4,1]})"));
  EXPECT_EQ(call("PUT", "/sim/scene", R"({"blue_block": [4, 100]})").status, 400) << "checked before the simulator sees it";
  EXPECT_EQ(call("POST", "/sim/teacher/calibrate").status, 404) << "this simulator makes no calibration motions: no route";
  const HttpResponse taught = call("POST", "/sim/teacher/demonstrate");
  ASSERT_EQ(taught.status, 200) << taught.body;
  const json t = json::parse(taught.body);
  EXPECT_TRUE(t["accepted"].get<bool>());
  EXPECT_EQ(t["demonstrations"], 1);
  EXPECT_EQ(t["teacher"], "taught");
  EXPECT_EQ(t["mode"], "learning");
  EXPECT_TRUE(fake_sim.relaxed_during) << "the session relaxed the arm between begin and end";
  const json demos = json::parse(call("GET", "/demonstrations").body);
  ASSERT_EQ(demos.size(), 1u);
  EXPECT_NEAR(demos[0]["duration"].get<double>(), 1.0, 0.0015) << "recorded from begin to end, a tick either way";
  app.stop();
  EXPECT_TRUE(fake.relaxed[0]) << "in learning mode the arms stay relaxed for the next demonstration";
  EXPECT_EQ(fake_sim.demonstrations, 1);
}

// The pacer: time t is due (t - t0) / speed after the start; after the loop fell behind by more than
// the re-sync limit, the late time is now, and the times after it follow from there.
TEST(Loop, PacerMapsTheLoopsClockToWallTimeAndResyncsAfterAStall) {
  using std::chrono::duration;
  Pacer p(2.0, std::chrono::hours(1));  // two loop seconds per wall second; never re-synced here
  p.start(10.0);
  const auto a = p.due(10.0), b = p.due(11.0), c = p.due(13.0);
  EXPECT_NEAR(duration<double>(b - a).count(), 0.5, 1e-9);
  EXPECT_NEAR(duration<double>(c - a).count(), 1.5, 1e-9);
  Pacer q(1.0, std::chrono::milliseconds(100));
  q.start(100.0);
  const auto before = Pacer::clock::now();
  const auto late = q.due(40.0);  // due a minute ago: a stall
  EXPECT_GE(late, before);        // now, not a minute ago
  EXPECT_NEAR(duration<double>(q.due(40.5) - late).count(), 0.5, 1e-9);  // the clock goes on from there
}
