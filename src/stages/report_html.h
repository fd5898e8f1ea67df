// HTML pieces of the `report` stage (private to stages/): escaping, inline SVG charts, tables.
// Everything is self-contained: no script, no external file, no network.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace skelpipe::report_html {

// Text as HTML text or attribute value (util/text.h xml_escape: valid UTF-8, & < > " ' escaped).
std::string escape(std::string_view text);

// "1.23e-05", "0.5", "1234": 4 significant digits.
std::string number(double value);

// One curve of a chart.
struct Curve {
  std::string label;
  std::string colour;  // CSS colour: "#1f77b4"
  std::vector<double> t, y;
  bool dashed = false;
};

// A line chart of `curves` over time (x: seconds, from 0 to the largest time of any curve; y: from
// 0, or the curves' minimum when it is negative, to their maximum), with axes, 5 ticks each, a
// legend and `title` / `unit`. Curves with NaN values break their line there. An inline <svg>.
std::string svg_chart(std::string_view title, std::string_view unit, std::span<const Curve> curves);

// The page's frame: <!doctype html>, <head> with the title and the one stylesheet, <body>.
std::string page_begin(std::string_view title);
std::string page_end();

}  // namespace skelpipe::report_html
