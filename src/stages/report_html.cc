// HTML pieces of the `report` stage (report_html.h).
#include "stages/report_html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "skelpipe/util/text.h"

namespace skelpipe::report_html {

std::string escape(std::string_view text) { return xml_escape(text); }

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

std::string svg_chart(std::string_view title, std::string_view unit, std::span<const Curve> curves) {
  constexpr double W = 960, H = 240, left = 70, right = 230, top = 28, bottom = 34;
  double t1 = 0, y0 = 0, y1 = 0;
  for (const Curve& c : curves)
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      t1 = std::max(t1, c.t[i]);
      if (!std::isfinite(c.y[i])) continue;
      y0 = std::min(y0, c.y[i]);
      y1 = std::max(y1, c.y[i]);
    }
  if (!(t1 > 0)) t1 = 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  const double pw = W - left - right, ph = H - top - bottom;
  auto px = [&](double t) { return left + pw * t / t1; };
  auto py = [&](double y) { return top + ph * (1 - (y - y0) / (y1 - y0)); };
  char buf[160];
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\" viewBox=\"0 0 960 240\" role=\"img\">";
  svg += "<title>" + escape(title) + "</title>";
  svg += "<text x=\"" + number(left) + "\" y=\"18\" class=\"ct\">" + escape(title) +
         (unit.empty() ? "" : " (" + escape(unit) + ")") + "</text>";
  for (int k = 0; k <= 4; ++k) {  // grid and ticks
    const double y = y0 + (y1 - y0) * k / 4, t = t1 * k / 4;
    std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" class=\"grid\"/>", left, py(y),
                  left + pw, py(y));
    svg += buf;
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" class=\"ty\">", left - 6, py(y) + 4);
    svg += buf + number(y) + "</text>";
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" class=\"tx\">", px(t), top + ph + 16);
    svg += buf + number(t) + " s</text>";
  }
  std::snprintf(buf, sizeof buf, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" class=\"frame\"/>", left, top,
                pw, ph);
  svg += buf;
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const Curve& curve = curves[c];
    std::string points;
    auto flush = [&] {
      if (points.empty()) return;
      svg += "<polyline fill=\"none\" stroke=\"" + escape(curve.colour) + "\" stroke-width=\"1.5\"" +
             (curve.dashed ? " stroke-dasharray=\"5 3\"" : "") + " points=\"" + points + "\"/>";
      points.clear();
    };
    for (std::size_t i = 0; i < curve.t.size(); ++i) {
      if (!std::isfinite(curve.y[i])) {
        flush();
        continue;
      }
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", px(curve.t[i]), py(curve.y[i]));
      points += buf;
    }
    flush();
    const double ly = top + 14 + 18 * static_cast<double>(c);
    std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"", W - right + 12, ly,
                  W - right + 36, ly);
    svg += buf + escape(curve.colour) + "\" stroke-width=\"2\"" + (curve.dashed ? " stroke-dasharray=\"5 3\"" : "") + "/>";
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" class=\"lg\">", W - right + 42, ly + 4);
    svg += buf + escape(curve.label) + "</text>";
  }
  return svg + "</svg>";
}

std::string page_begin(std::string_view title) {
  return "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
         "<title>" + escape(title) + "</title><style>"
         "body{font:14px/1.45 system-ui,sans-serif;color:#222;margin:0 auto;max-width:1000px;padding:16px}"
         "h1{font-size:20px;margin:0 0 4px}h2{font-size:17px;margin:28px 0 8px;border-bottom:1px solid #ddd}"
         "h3{font-size:15px;margin:18px 0 6px}table{border-collapse:collapse;margin:6px 0 12px}"
         "td,th{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}"
         "th{background:#f4f4f4}td.n{text-align:right;font-variant-numeric:tabular-nums}"
         ".bad{color:#b00020;font-weight:600}.warn{color:#9a6700}.ok{color:#1a7f37}.muted{color:#777}"
         "svg.chart{width:100%;height:auto;display:block;margin:4px 0 10px}"
         "svg .grid{stroke:#eee}svg .frame{fill:none;stroke:#999}svg text{font:11px system-ui,sans-serif;fill:#444}"
         "svg .ty{text-anchor:end}svg .tx{text-anchor:middle}svg .ct{font-weight:600;font-size:13px}"
         "img.sheet{max-width:100%;image-rendering:auto;border:1px solid #ddd}"
         "details{margin:4px 0}summary{cursor:pointer}"
         "</style></head><body>\n";
}

std::string page_end() { return "</body></html>\n"; }

}  // namespace skelpipe::report_html
