#include "plot_command.hpp"

#include <algorithm>
#include <cstddef>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "qservo/cli/exit_codes.hpp"
#include "qservo/reports/svg_chart.hpp"

namespace qservo::app {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// Bounds on a trace, so that no file (/dev/zero, an endless pipe) makes plot read or hold
// without end: a line is a few hundred bytes for any real device; a row count far above
// any run (27 h at 1 kHz); and the points a series keeps, whatever the number of rows.
constexpr std::size_t kMaxTraceLine = 64 * 1024;
constexpr long kMaxTraceRows = 100'000'000;
constexpr std::size_t kMaxSeriesPoints = 1u << 17;
constexpr std::size_t kMaxKeyLines = 4096;  ///< keyframe marks drawn (a program's keys, not rows)

enum class LineRead { kLine, kEnd, kTooLong };

LineRead read_line(std::istream& in, std::string& line) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  for (;;) {
    const int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) return line.empty() ? LineRead::kEnd : LineRead::kLine;
    if (c == '\n') return LineRead::kLine;
    if (line.size() == kMaxTraceLine) return LineRead::kTooLong;
    line.push_back(static_cast<char>(c));
  }
}

// Keeps a series within kMaxSeriesPoints however long the trace: points are gathered in
// buckets of consecutive samples, and each full bucket keeps its lowest and highest point (in
// time order), so every peak of the pointing error or a joint survives; when the kept points
// reach the cap, neighbouring buckets merge and the bucket size doubles. Until then (every
// real run's trace) every point is kept as it is.
class SeriesReducer {
 public:
  explicit SeriesReducer(host::ChartSeries& series) : s_(series) {}

  void add(double x, double y) {
    if (bucket_ == 1) {
      push(x, y);
    } else {
      if (n_ == 0 || y < lo_y_) lo_x_ = x, lo_y_ = y, lo_at_ = n_;
      if (n_ == 0 || y > hi_y_) hi_x_ = x, hi_y_ = y, hi_at_ = n_;
      if (++n_ == bucket_) flush();
    }
    if (s_.x.size() >= kMaxSeriesPoints) merge();
  }
  void finish() { flush(); }

 private:
  host::ChartSeries& s_;
  std::size_t bucket_ = 1, n_ = 0, lo_at_ = 0, hi_at_ = 0;
  double lo_x_ = 0, lo_y_ = 0, hi_x_ = 0, hi_y_ = 0;

  void push(double x, double y) {
    s_.x.push_back(x);
    s_.y.push_back(y);
  }
  void flush() {
    if (n_ == 0) return;
    if (lo_at_ <= hi_at_) {
      push(lo_x_, lo_y_);
      if (hi_at_ != lo_at_) push(hi_x_, hi_y_);
    } else {
      push(hi_x_, hi_y_), push(lo_x_, lo_y_);
    }
    n_ = 0;
  }
  // Every group of four kept points (two buckets, or four single points) becomes the lowest
  // and the highest of them, in order.
  void merge() {
    flush();
    std::size_t out = 0;
    for (std::size_t i = 0; i < s_.x.size(); i += 4) {
      const std::size_t end = std::min(i + 4, s_.x.size());
      std::size_t lo = i, hi = i;
      for (std::size_t k = i; k < end; ++k) {
        if (s_.y[k] < s_.y[lo]) lo = k;
        if (s_.y[k] > s_.y[hi]) hi = k;
      }
      const std::size_t first = std::min(lo, hi), second = std::max(lo, hi);
      s_.x[out] = s_.x[first], s_.y[out] = s_.y[first], ++out;
      if (second != first) s_.x[out] = s_.x[second], s_.y[out] = s_.y[second], ++out;
    }
    s_.x.resize(out);
    s_.y.resize(out);
    bucket_ = bucket_ == 1 ? 4 : bucket_ * 2;
  }
};

bool number(const std::string& s, double& v) {
  if (s.empty()) return false;
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used == s.size();
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

void PlotCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("plot", "Draw a run's trace CSV as SVG: commanded vs measured joints, pointing error");
  command->add_option("TRACE", trace, "trace CSV (qservo run --trace, qservod --trace)")->required();
  command->add_option("--out", out, "SVG file to write")->required();
}

int PlotCommand::run() const {
  std::ifstream in(trace);
  if (!in) {
    std::cerr << "qservo plot: " << trace << ": cannot read\n";
    return kExitBadInput;
  }
  std::string header_line;
  const LineRead first = read_line(in, header_line);
  if (first == LineRead::kEnd) {
    std::cerr << "qservo plot: " << trace << ":1: empty file\n";
    return kExitBadInput;
  }
  if (first == LineRead::kTooLong) {
    std::cerr << "qservo plot: " << trace << ":1: line longer than 64 KiB: not a qservo trace\n";
    return kExitBadInput;
  }
  const std::vector<std::string> header = split(header_line);
  auto column = [&](const std::string& name) -> long {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : it - header.begin();
  };
  struct Axis {
    std::string name;
    long cmd = -1, fb = -1;
  };
  std::vector<Axis> axes;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& h = header[i];
    const std::string suffix = "_cmd_deg";
    if (h.size() > suffix.size() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0) {
      Axis a;
      a.name = h.substr(0, h.size() - suffix.size());
      a.cmd = static_cast<long>(i);
      a.fb = column(a.name + "_fb_deg");
      axes.push_back(a);
    }
  }
  const long t_col = column("t"), err_col = column("pointing_error_deg"), key_col = column("keyframe");
  if (t_col != 0 || axes.empty() || err_col < 0) {
    std::cerr << "qservo plot: " << trace << ":1: not a qservo trace (header t,state,<axis>_cmd_deg,... expected)\n";
    return kExitBadInput;
  }
  host::Chart chart;
  chart.title = "qservo trace: " + trace;
  std::vector<host::ChartPanel> panels(axes.size() + 1);
  for (std::size_t a = 0; a < axes.size(); ++a) {
    panels[a].title = axes[a].name + ": commanded and measured";
    panels[a].y_label = "deg";
    panels[a].series = {{axes[a].name + " commanded", host::palette(0), {}, {}, true},
                        {axes[a].name + " measured", host::palette(1), {}, {}, false}};
  }
  host::ChartPanel& err = panels.back();
  err.title = "pointing error (planned orientation vs FK of the measured joints), playing phase";
  err.y_label = "deg";
  err.series = {{"pointing error", host::palette(3), {}, {}, false}};
  std::vector<SeriesReducer> reducers;  // the axes' commanded and measured, then the error
  reducers.reserve(2 * axes.size() + 1);
  for (std::size_t a = 0; a < axes.size(); ++a) {
    reducers.emplace_back(panels[a].series[0]);
    reducers.emplace_back(panels[a].series[1]);
  }
  reducers.emplace_back(err.series[0]);
  std::string line;
  long row = 1;
  double last_key = -1;
  for (;;) {
    const LineRead got = read_line(in, line);
    if (got == LineRead::kEnd) break;
    ++row;
    if (got == LineRead::kTooLong) {
      std::cerr << "qservo plot: " << trace << ":" << row << ": line longer than 64 KiB: not a qservo trace\n";
      return kExitBadInput;
    }
    if (row - 1 > kMaxTraceRows) {
      std::cerr << "qservo plot: " << trace << ": more than " << kMaxTraceRows
                << " rows (27 h at 1 kHz); plot a part of the trace (its header line, then the rows wanted)\n";
      return kExitBadInput;
    }
    const std::vector<std::string> cells = split(line);
    double t = 0;
    if (cells.size() < header.size() || !number(cells[0], t)) {
      std::cerr << "qservo plot: " << trace << ":" << row << ": malformed row\n";
      return kExitBadInput;
    }
    for (std::size_t a = 0; a < axes.size(); ++a) {
      double c = 0, f = 0;
      if (number(cells[static_cast<std::size_t>(axes[a].cmd)], c)) reducers[2 * a].add(t, c);
      if (axes[a].fb >= 0 && number(cells[static_cast<std::size_t>(axes[a].fb)], f)) reducers[2 * a + 1].add(t, f);
    }
    double e = 0;
    if (number(cells[static_cast<std::size_t>(err_col)], e)) reducers.back().add(t, e);
    double k = 0;
    if (key_col >= 0 && number(cells[static_cast<std::size_t>(key_col)], k) && k >= 0 && k != last_key &&
        number(cells[static_cast<std::size_t>(err_col)], e) && chart.vertical.size() < kMaxKeyLines) {
      chart.vertical.push_back({t, "key " + std::to_string(static_cast<long>(k) + 1), "#bbb"});
      last_key = k;
    }
  }
  for (SeriesReducer& r : reducers) r.finish();
  chart.panels = std::move(panels);
  std::ofstream file(out);
  if (!file) {
    std::cerr << "qservo plot: --out: cannot write " << out << "\n";
    return kExitBadInput;
  }
  file << host::render_svg(chart);
  file.close();
  std::cout << "wrote " << out << " (" << row - 1 << " cycles)\n";
  return file ? kExitOk : kExitBadInput;
}

}  // namespace qservo::app
