#pragma once
// A small SVG line-plot writer for `paxsense figures`: linear or log axes with ticks and
// labels, a title, several named series, a legend. Self-contained SVG 1.1, no scripts.

#include <string>
#include <vector>

namespace paxsense::cli {

struct Series {
  std::string name;
  std::vector<double> x, y;
};

struct Plot {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
  // Renders to SVG text (800 × 500). Non-positive values are skipped on log axes; a log y axis
  // spans at most 8 decades below the largest value, and lower values break the line.
  std::string svg() const;
  // Writes svg() to path; throws std::runtime_error on failure.
  void save(const std::string& path) const;
};

}  // namespace paxsense::cli
