#include "lfd/sim/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <array>
#include <filesystem>
#include <map>
#include <optional>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lfd/error.hpp"

namespace lfd::sim {

namespace {

const cv::Scalar kWhite(255, 255, 255), kBlack(0, 0, 0), kGrid(200, 200, 200), kRed(40, 40, 220), kGreen(40, 170, 40),
    kBlue(220, 90, 30), kBlockBlue(235, 180, 120), kBlockGreen(150, 220, 150);

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45, cv::Scalar c = kBlack) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}

// A paper panel: grid, the blocks' cells, the target cross and strokes in colours.
void paper_panel(cv::Mat& img, cv::Rect area, const Paper& paper, const Cell& blue, const std::vector<std::pair<const TrialResult*, cv::Scalar>>& lines,
                 const std::string& title) {
  const double px = std::min(area.width / (paper.cols * paper.cell), (area.height - 20) / (paper.rows * paper.cell));
  const cv::Point o(area.x + 5, area.y + 20);
  // Paper coordinates: x down the rows, y along the columns -> image (u = y, v = x).
  auto P = [&](const Eigen::Vector2d& p) { return cv::Point(o.x + static_cast<int>(p.y() * px), o.y + static_cast<int>(p.x() * px)); };
  auto cell_rect = [&](int col, int row) {
    return cv::Rect(P({(row - 1) * paper.cell, (col - 1) * paper.cell}), P({row * paper.cell, col * paper.cell}));
  };
  cv::rectangle(img, cell_rect(blue[0], blue[1]), kBlockBlue, cv::FILLED);
  cv::rectangle(img, cell_rect(1, 6), kBlockGreen, cv::FILLED);
  for (int r = 0; r <= paper.rows; ++r) cv::line(img, P({r * paper.cell, 0}), P({r * paper.cell, paper.cols * paper.cell}), kGrid);
  for (int c = 0; c <= paper.cols; ++c) cv::line(img, P({0, c * paper.cell}), P({paper.rows * paper.cell, c * paper.cell}), kGrid);
  if (const auto target = target_cell(paper, blue)) cv::drawMarker(img, P(paper.cell_center_paper((*target)[0], (*target)[1])), kBlack, cv::MARKER_CROSS, 10, 1);
  for (const auto& [tr, colour] : lines)
    for (const auto& s : tr->strokes) {
      for (size_t i = 1; i < s.points.size(); ++i) cv::line(img, P(s.points[i - 1]), P(s.points[i]), colour, 2, cv::LINE_AA);
      if (s.points.size() == 1) cv::circle(img, P(s.points[0]), 2, colour, cv::FILLED, cv::LINE_AA);
    }
  text(img, title, {area.x + 5, area.y + 14});
}

struct Axes {
  cv::Rect r;
  double x0, x1, y0, y1;
  cv::Point operator()(double x, double y) const {
    return {r.x + static_cast<int>((x - x0) / (x1 - x0) * r.width), r.y + r.height - static_cast<int>((y - y0) / (y1 - y0) * r.height)};
  }
};

void axes(cv::Mat& img, const Axes& a, const std::string& xlabel, const std::string& ylabel, int xticks, int yticks) {
  cv::rectangle(img, a.r, kBlack);
  char buf[32];
  for (int i = 0; i <= xticks; ++i) {
    const double x = a.x0 + (a.x1 - a.x0) * i / xticks;
    const cv::Point p = a(x, a.y0);
    cv::line(img, p, p + cv::Point(0, 4), kBlack);
    std::snprintf(buf, sizeof buf, "%.3g", x);
    text(img, buf, p + cv::Point(-8, 18), 0.4);
  }
  for (int i = 0; i <= yticks; ++i) {
    const double y = a.y0 + (a.y1 - a.y0) * i / yticks;
    const cv::Point p = a(a.x0, y);
    cv::line(img, p, p - cv::Point(4, 0), kBlack);
    cv::line(img, p, a(a.x1, y), cv::Scalar(235, 235, 235));
    std::snprintf(buf, sizeof buf, "%.3g", y);
    text(img, buf, p + cv::Point(-42, 4), 0.4);
  }
  text(img, xlabel, {a.r.x + a.r.width / 2 - 40, a.r.y + a.r.height + 36});
  text(img, ylabel, {a.r.x - 50, a.r.y - 10});
}

}  // namespace

std::vector<std::string> write_plots(const ExperimentResult& r, const ExperimentOptions& opt, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create the plot directory '" + dir + "': " + ec.message());
  std::vector<std::string> files;
  const Paper paper = [] {
    Paper p;
    p.pose.linear() = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    return p;
  }();
  auto save = [&](const std::string& name, const cv::Mat& img) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    if (!cv::imwrite(path, img)) throw Error("cannot write '" + path + "'");
    files.push_back(path);
  };
  // Drawn lines per test cell: N = 1, 2, 3 (red, green, blue) as Fig. 6.4; corrections as Fig. 6.5.
  for (Condition c : opt.conditions) {
    const int panels = static_cast<int>(opt.test_cells.size()), per_row = std::min(3, panels);
    const int rows = (panels + per_row - 1) / per_row, pw = 200, ph = 260;
    cv::Mat img(rows * ph + 40, per_row * pw + 10, CV_8UC3, kWhite);
    const bool corr = is_correction(c);
    const std::vector<std::pair<int, cv::Scalar>> series =
        corr ? std::vector<std::pair<int, cv::Scalar>>{{1, kBlue}, {2, kGreen}}
             : std::vector<std::pair<int, cv::Scalar>>{{1, kRed}, {2, kGreen}, {3, kBlue}};
    for (int k = 0; k < panels; ++k) {
      const Cell cell = opt.test_cells[k];
      std::vector<std::pair<const TrialResult*, cv::Scalar>> lines;
      for (const auto& [v, colour] : series)
        for (const auto& t : r.trials)
          if (t.condition == c && t.cell == cell && (corr ? t.corrections == v : t.n == v)) lines.push_back({&t, colour});
      char title[48];
      std::snprintf(title, sizeof title, "blue block (%d,%d)", cell[0], cell[1]);
      paper_panel(img, cv::Rect((k % per_row) * pw + 5, (k / per_row) * ph + 5, pw - 10, ph - 10), paper, cell, lines, title);
    }
    text(img, corr ? std::string("correction: blue 1, green 2 corrections (N = ") + std::to_string(opt.max_demos) + ")"
                   : std::string(condition_name(c)) + ": red N=1, green N=2, blue N=3",
         {8, rows * ph + 25});
    save(std::string("drawings_") + condition_name(c) + ".png", img);
  }
  // Precision of the position-related task spaces over time (Fig. 6.6).
  if (!r.precision.empty()) {
    // The green block never moves, so the hand's position and its position relative to the green block
    // have the same spread and the same precision: the red line is drawn last, thin, over the green one.
    const std::vector<std::pair<std::string, cv::Scalar>> spaces = {{"right_hand.relative_position.green_block", kGreen},
                                                                     {"right_hand.relative_position.blue_block", kBlue},
                                                                     {"right_hand.position", kRed}};
    const int n = static_cast<int>(r.precision.size()), w = 460, h = 380;
    cv::Mat img(h * n + 20, w + 80, CV_8UC3, kWhite);
    double pmax = 0;
    for (const auto& p : r.precision) pmax = std::max(pmax, p.maxCoeff());
    for (int k = 0; k < n; ++k) {
      const Eigen::MatrixXd& P = r.precision[k];
      const Axes a{cv::Rect(70, k * h + 40, w - 20, h - 100), 0.0, r.skill_duration, 0.0, std::max(1.0, pmax)};
      axes(img, a, "t [s]", "precision", 6, 4);
      std::string label = "(";  // built by appending: GCC 12 warns (-Wrestrict, a false positive) on "(" + std::string
      label += static_cast<char>('a' + k);
      label += ") " + r.precision_labels[k];
      text(img, label, {a.r.x + 120, a.r.y - 10});
      int legend = 0;
      for (const auto& [name, colour] : spaces) {
        const auto it = std::find(r.task_spaces.begin(), r.task_spaces.end(), name);
        if (it == r.task_spaces.end()) continue;
        const int i = static_cast<int>(it - r.task_spaces.begin());
        for (Eigen::Index t = 1; t < P.rows(); ++t)
          cv::line(img, a(r.skill_duration * (t - 1) / (P.rows() - 1), P(t - 1, i)), a(r.skill_duration * t / (P.rows() - 1), P(t, i)),
                   colour, name == "right_hand.position" ? 1 : 3, cv::LINE_AA);
        text(img, name, {a.r.x + 5, a.r.y + a.r.height + 52 + 14 * legend}, 0.4, colour);
        ++legend;
      }
    }
    save("precision.png", img);
  }
  // Mean d_min against N with its standard deviation, auto and spoken (Fig. 6.3).
  {
    std::vector<std::pair<Condition, cv::Scalar>> series;
    for (Condition c : opt.conditions)
      if (!is_correction(c))
        series.push_back({c, c == Condition::automatic ? kBlue : c == Condition::spoken ? kGreen : kRed});
    if (!series.empty()) {
      const nlohmann::json j = experiment_json(r, opt);
      double ymax = 1.0;
      for (const auto& [c, colour] : series)
        for (const auto& e : j["summary"][condition_name(c)])
          for (const char* k : {"d_min_mean_cm", "d_min_thesis_mean_cm"})
            if (e.contains(k))
              ymax = std::max(ymax, e[k].get<double>() + e.value(std::string(k) == "d_min_mean_cm" ? "d_min_sigma_cm" : "d_min_thesis_sigma_cm", 0.0));
      cv::Mat img(380, 560, CV_8UC3, kWhite);
      const Axes a{cv::Rect(70, 40, 460, 270), 0.0, opt.max_demos + 1.0, 0.0, std::ceil(ymax)};
      axes(img, a, "N (demonstrations)", "mean d_min [cm]", opt.max_demos + 1, 5);
      int legend = 0;
      for (const auto& [c, colour] : series) {
        cv::Point prev(-1, -1);
        for (const auto& e : j["summary"][condition_name(c)]) {
          if (!e.contains("d_min_mean_cm")) continue;
          const double n = e["n"].get<double>(), m = e["d_min_mean_cm"].get<double>(), s = e["d_min_sigma_cm"].get<double>();
          const cv::Point p = a(n, m);
          cv::line(img, a(n, std::max(0.0, m - s)), a(n, m + s), colour, 1, cv::LINE_AA);
          cv::circle(img, p, 3, colour, cv::FILLED, cv::LINE_AA);
          if (prev.x >= 0) cv::line(img, prev, p, colour, 2, cv::LINE_AA);
          prev = p;
        }
        // The thesis's curve (Tables 6.1, 6.2, with the test cells of §6.1): thin, hollow squares.
        const cv::Scalar pale = 0.45 * colour + 0.55 * kWhite;
        bool thesis = false;
        prev = {-1, -1};
        for (const auto& e : j["summary"][condition_name(c)]) {
          if (!e.contains("d_min_thesis_mean_cm")) continue;
          const cv::Point p = a(e["n"].get<double>() + 0.1, e["d_min_thesis_mean_cm"].get<double>());
          cv::rectangle(img, p - cv::Point(3, 3), p + cv::Point(3, 3), pale, 1, cv::LINE_AA);
          if (prev.x >= 0) cv::line(img, prev, p, pale, 1, cv::LINE_AA);
          prev = p;
          thesis = true;
        }
        text(img, condition_name(c), {a.r.x + 10 + 160 * legend, a.r.y + 18}, 0.5, colour);
        if (thesis) text(img, std::string("thesis ") + condition_name(c), {a.r.x + 10 + 160 * legend, a.r.y + 34}, 0.45, pale);
        ++legend;
      }
      save("dmin_vs_n.png", img);
    }
  }
  return files;
}

std::vector<std::string> write_study_plot(const nlohmann::json& merged, const std::string& dir) {
  using nlohmann::json;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create the plot directory '" + dir + "': " + ec.message());
  const std::string metric = merged["metric"], x = merged["x"], unit = metric == "peak_speed" ? "_pct" : "_cm";
  // Against x: the rows of each condition's largest N (and most corrections); else against N.
  std::map<std::string, std::pair<int, int>> last;  // condition -> (n, corrections)
  for (const auto& row : merged["tables"]) {
    auto& l = last[row["condition"]];
    l = std::max(l, std::make_pair(row["n"].get<int>(), row["corrections"].get<int>()));
  }
  struct Series {
    std::string label;
    std::vector<std::array<double, 3>> points;  // x, mean, sigma
    std::optional<double> thesis;               // against x: the thesis's value at that N
    std::vector<std::array<double, 2>> thesis_points;  // against N
  };
  std::map<std::string, Series> series;
  double x0 = 1e300, x1 = -1e300, y1 = 0;
  for (const auto& row : merged["tables"]) {
    const std::string cond = row["condition"];
    if (!x.empty() && std::make_pair(row["n"].get<int>(), row["corrections"].get<int>()) != last[cond]) continue;
    if (x.empty() && row["corrections"].get<int>() > 1) continue;
    std::string label = cond;
    for (auto it = row["axes"].begin(); it != row["axes"].end(); ++it)
      if (it.key() != x) label += " " + it.key() + "=" + (it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
    Series& s = series[label];
    s.label = label;
    const double xv = x.empty() ? row["n"].get<double>() : row["axes"][x].get<double>();
    x0 = std::min(x0, xv);
    x1 = std::max(x1, xv);
    if (row.contains("mean" + unit)) {
      const double m = row["mean" + unit], sd = row["sigma" + unit];
      s.points.push_back({xv, m, sd});
      y1 = std::max(y1, m + sd);
    }
    if (row.contains("thesis_mean_cm")) {
      s.thesis = row["thesis_mean_cm"].get<double>();
      s.thesis_points.push_back({xv, *s.thesis});
      y1 = std::max(y1, *s.thesis);
    }
  }
  if (!(x1 > x0)) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  const int w = 640, h = 444 + 18 * static_cast<int>(series.size());
  cv::Mat img(h, w, CV_8UC3, kWhite);
  const Axes a{cv::Rect(70, 64, w - 100, 300), x0, x1, 0.0, y1 > 0 ? 1.1 * y1 : 1.0};
  axes(img, a, x.empty() ? "N (demonstrations)" : x, metric + (unit == "_cm" ? " [cm]" : " [%]"), 5, 5);
  const std::vector<cv::Scalar> palette = {kBlue, kRed, kGreen, cv::Scalar(160, 60, 160), cv::Scalar(30, 140, 200), cv::Scalar(90, 90, 90)};
  int k = 0;
  for (auto& [label, s] : series) {
    const cv::Scalar colour = palette[k % palette.size()], pale = 0.45 * colour + 0.55 * kWhite;
    std::sort(s.points.begin(), s.points.end());
    cv::Point prev(-1, -1);
    for (const auto& [px, m, sd] : s.points) {
      const cv::Point p = a(px, m);
      cv::line(img, a(px, std::max(0.0, m - sd)), a(px, m + sd), colour, 1, cv::LINE_AA);
      cv::circle(img, p, 3, colour, cv::FILLED, cv::LINE_AA);
      if (prev.x >= 0) cv::line(img, prev, p, colour, 2, cv::LINE_AA);
      prev = p;
    }
    if (!x.empty() && s.thesis) {  // the thesis's value: dashed across
      for (double u = x0; u < x1; u += (x1 - x0) / 40) cv::line(img, a(u, *s.thesis), a(std::min(x1, u + (x1 - x0) / 80), *s.thesis), pale, 1, cv::LINE_AA);
    } else {
      for (const auto& [px, v] : s.thesis_points) {
        const cv::Point p = a(px, v);
        cv::rectangle(img, p - cv::Point(3, 3), p + cv::Point(3, 3), pale, 1, cv::LINE_AA);
      }
    }
    text(img, label + (s.thesis ? "  (thesis: pale, dashed)" : ""), {a.r.x, a.r.y + a.r.height + 60 + 18 * k}, 0.45, colour);
    ++k;
  }
  text(img, metric + ": mean +- sigma over " + (merged["replicate"].get<std::string>().empty() ? std::string("runs") : merged["replicate"].get<std::string>()) +
                (x.empty() ? "" : ", at the largest N"), {a.r.x, 22}, 0.5);
  const std::string name = metric + ".png", path = (std::filesystem::path(dir) / name).string();
  if (!cv::imwrite(path, img)) throw Error("cannot write '" + path + "'");
  return {(std::filesystem::path(dir).filename() / name).string()};
}

}  // namespace lfd::sim
