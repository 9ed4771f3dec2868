#include "svg_chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>

#include "report_text.hpp"

namespace walker::app::report {

namespace {

// Room for the tick labels left and below, and for the last tick label's overhang right.
constexpr double kLeft = 86.0;
constexpr double kRight = 24.0;
constexpr double kTop = 16.0;
constexpr double kBottom = 56.0;
constexpr double kTicks = 6.0;  // about this many ticks on an axis

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
  double span() const { return hi - lo; }
  /// A range that can be drawn: not empty, not a point, with a margin of `pad` of its span.
  void settle(double pad) {
    if (empty()) {
      lo = 0.0;
      hi = 1.0;
    }
    if (span() <= 1e-12) {
      const double half = std::max(std::abs(lo) * 0.05, 0.5);
      lo -= half;
      hi += half;
    }
    const double m = span() * pad;
    lo -= m;
    hi += m;
  }
  void widenTo(double span_wanted) {
    const double c = (lo + hi) / 2.0;
    lo = c - span_wanted / 2.0;
    hi = c + span_wanted / 2.0;
  }
};

/// 1, 2 or 5 times a power of ten: ticks a person reads at a glance.
double niceStep(double span) {
  const double raw = span / kTicks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (raw <= m * power) return m * power;
  return 10.0 * power;
}

/// As many digits as the step needs ("0.25", "10").
std::string tickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  return number(v, decimals);
}

std::string coord(double v) {
  return number(v, 1);
}

/// Each bucket's lowest and highest point, in the order they came (see the header).
std::vector<std::pair<double, double>> reduce(const ChartSeries& s, std::size_t max_points) {
  std::vector<std::pair<double, double>> out;
  const std::size_t n = std::min(s.x.size(), s.y.size());
  if (n <= max_points) {
    for (std::size_t i = 0; i < n; ++i)
      out.emplace_back(s.x[i], s.y[i]);
    return out;
  }
  const std::size_t buckets = max_points / 2;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * n / buckets;
    const std::size_t end = (b + 1) * n / buckets;
    std::size_t lo = begin;
    std::size_t hi = begin;
    bool gap = false;
    for (std::size_t i = begin; i < end; ++i) {
      if (!std::isfinite(s.y[i]) || !std::isfinite(s.x[i])) {
        gap = true;
        continue;
      }
      if (!std::isfinite(s.y[lo]) || s.y[i] < s.y[lo]) lo = i;
      if (!std::isfinite(s.y[hi]) || s.y[i] > s.y[hi]) hi = i;
    }
    const std::size_t first = std::min(lo, hi);
    const std::size_t last = std::max(lo, hi);
    out.emplace_back(s.x[first], s.y[first]);
    if (last != first) out.emplace_back(s.x[last], s.y[last]);
    if (gap) out.emplace_back(std::nan(""), std::nan(""));  // keep the break visible
  }
  return out;
}

struct Frame {
  Range x, y;
  double left = kLeft, top = kTop, width = 0.0, height = 0.0;
  double px(double v) const { return left + (v - x.lo) / x.span() * width; }
  double py(double v) const { return top + height - (v - y.lo) / y.span() * height; }
};

Frame frameOf(const Chart& c) {
  Frame f;
  f.width = c.width - kLeft - kRight;
  f.height = c.height - kTop - kBottom;
  for (const auto& s : c.series) {
    for (const double v : s.x)
      f.x.add(v);
    for (const double v : s.y)
      f.y.add(v);
  }
  for (const auto& m : c.markers) {
    f.x.add(m.x);
    f.y.add(m.y);
  }
  for (const auto& r : c.rules)
    (r.vertical ? f.x : f.y).add(r.at);
  if (c.y_min < c.y_max) {
    f.y.add(c.y_min);
    f.y.add(c.y_max);
  }
  f.x.settle(c.equal_scale || c.x_counts ? 0.05 : 0.0);
  f.y.settle(0.05);
  if (c.equal_scale) {  // the same metres per pixel on both axes: widen the tighter one
    const double per_px = std::max(f.x.span() / f.width, f.y.span() / f.height);
    f.x.widenTo(per_px * f.width);
    f.y.widenTo(per_px * f.height);
  }
  return f;
}

/// The multiples of `step` in the range (counted, not summed: no drift over many ticks).
std::vector<double> ticks(const Range& r, double step) {
  std::vector<double> at;
  const auto first = static_cast<long long>(std::ceil(r.lo / step - 1e-9));
  for (long long k = first; static_cast<double>(k) * step <= r.hi + 1e-9 * step; ++k)
    at.push_back(static_cast<double>(k) * step);
  return at;
}

void appendAxes(std::string& svg, const Chart& c, const Frame& f) {
  char buf[256];
  const double x_step = c.x_counts ? std::max(1.0, niceStep(f.x.span())) : niceStep(f.x.span());
  for (const double v : ticks(f.x, x_step)) {
    std::snprintf(buf, sizeof buf,
                  "<line class=\"grid\" x1=\"%s\" y1=\"%s\" x2=\"%s\" y2=\"%s\"/>"
                  "<text class=\"tick\" x=\"%s\" y=\"%s\" text-anchor=\"middle\">%s</text>\n",
                  coord(f.px(v)).c_str(), coord(f.top).c_str(), coord(f.px(v)).c_str(),
                  coord(f.top + f.height).c_str(), coord(f.px(v)).c_str(),
                  coord(f.top + f.height + 22).c_str(), tickLabel(v, x_step).c_str());
    svg += buf;
  }
  const double y_step = niceStep(f.y.span());
  for (const double v : ticks(f.y, y_step)) {
    std::snprintf(buf, sizeof buf,
                  "<line class=\"grid\" x1=\"%s\" y1=\"%s\" x2=\"%s\" y2=\"%s\"/>"
                  "<text class=\"tick\" x=\"%s\" y=\"%s\" text-anchor=\"end\">%s</text>\n",
                  coord(f.left).c_str(), coord(f.py(v)).c_str(), coord(f.left + f.width).c_str(),
                  coord(f.py(v)).c_str(), coord(f.left - 8).c_str(), coord(f.py(v) + 5).c_str(),
                  tickLabel(v, y_step).c_str());
    svg += buf;
  }
  svg += "<rect class=\"frame\" x=\"" + coord(f.left) + "\" y=\"" + coord(f.top) + "\" width=\"" +
         coord(f.width) + "\" height=\"" + coord(f.height) + "\"/>\n";
  svg += "<text class=\"axis\" x=\"" + coord(f.left + f.width / 2) + "\" y=\"" +
         coord(c.height - 8.0) + "\" text-anchor=\"middle\">" + escapeHtml(c.x_label) + "</text>\n";
  svg += "<text class=\"axis\" transform=\"translate(18 " + coord(f.top + f.height / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">" + escapeHtml(c.y_label) + "</text>\n";
}

void appendBands(std::string& svg, const Chart& c, const Frame& f) {
  for (const auto& b : c.bands) {
    const double x0 = std::clamp(f.px(b.x0), f.left, f.left + f.width);
    const double x1 = std::clamp(f.px(b.x1), f.left, f.left + f.width);
    if (x1 <= x0) continue;
    svg += "<rect x=\"" + coord(x0) + "\" y=\"" + coord(f.top) + "\" width=\"" +
           number(x1 - x0, 2) + "\" height=\"" + coord(f.height) + "\" fill=\"" +
           escapeHtml(b.color) + "\"><title>" + escapeHtml(b.label) + "</title></rect>\n";
  }
}

void appendSeries(std::string& svg, const Chart& c, const Frame& f) {
  const std::size_t max_points = 2 * static_cast<std::size_t>(c.width);
  for (const auto& s : c.series) {
    std::string d;
    bool pen_down = false;
    std::string dots;
    for (const auto& [x, y] : reduce(s, max_points)) {
      if (!std::isfinite(x) || !std::isfinite(y)) {
        pen_down = false;
        continue;
      }
      d += pen_down ? 'L' : 'M';
      d += coord(f.px(x));
      d += ' ';
      d += coord(f.py(y));
      d += ' ';
      pen_down = true;
      if (s.points) {
        dots += "<circle cx=\"";
        dots += coord(f.px(x));
        dots += "\" cy=\"";
        dots += coord(f.py(y));
        dots += "\" r=\"5\" fill=\"";
        dots += escapeHtml(s.color);
        dots += "\"/>";
      }
    }
    if (d.empty()) continue;
    svg += "<path class=\"series\" d=\"";
    svg += d;
    svg += "\" stroke=\"";
    svg += escapeHtml(s.color);
    svg += s.dashed ? "\" stroke-dasharray=\"8 6\">" : "\">";
    svg += "<title>";
    svg += escapeHtml(s.label);
    svg += "</title></path>\n";
    svg += dots;
  }
}

/// A horizontal rule's label goes on the side of the line that has room in the plot area.
double labelY(const Frame& f, double line_y) {
  return line_y < f.top + f.height / 2 ? line_y + 20 : line_y - 6;
}

void appendRulesAndMarkers(std::string& svg, const Chart& c, const Frame& f) {
  for (const auto& r : c.rules) {
    const double x1 = r.vertical ? f.px(r.at) : f.left;
    const double x2 = r.vertical ? f.px(r.at) : f.left + f.width;
    const double y1 = r.vertical ? f.top : f.py(r.at);
    const double y2 = r.vertical ? f.top + f.height : f.py(r.at);
    svg += "<line class=\"rule\" x1=\"" + coord(x1) + "\" y1=\"" + coord(y1) + "\" x2=\"" +
           coord(x2) + "\" y2=\"" + coord(y2) + "\" stroke=\"" + escapeHtml(r.color) + "\"/>";
    if (!r.label.empty())
      svg += "<text class=\"note\" x=\"" + coord(r.vertical ? x1 + 4 : f.left + 6) + "\" y=\"" +
             coord(r.vertical ? f.top + 18 : labelY(f, y1)) + "\" fill=\"" + escapeHtml(r.color) +
             "\">" + escapeHtml(r.label) + "</text>";
    svg += "\n";
  }
  for (const auto& m : c.markers) {
    if (!std::isfinite(m.x) || !std::isfinite(m.y)) continue;
    svg += "<circle cx=\"" + coord(f.px(m.x)) + "\" cy=\"" + coord(f.py(m.y)) +
           "\" r=\"7\" fill=\"" + escapeHtml(m.color) + "\" stroke=\"#fff\" stroke-width=\"2\">" +
           "<title>" + escapeHtml(m.label) + "</title></circle>\n";
  }
}

}  // namespace

std::string svgChart(const Chart& chart) {
  const Frame f = frameOf(chart);
  std::string svg = "<svg class=\"chart\" viewBox=\"0 0 " + std::to_string(chart.width) + " " +
                    std::to_string(chart.height) +
                    "\" xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" aria-label=\"" +
                    escapeHtml(chart.title) + "\">\n";
  // Everything drawn in the plot area stays in it (a band or line beyond the axes' range).
  const std::string clip = "clip-" + escapeHtml(chart.id);
  svg += "<clipPath id=\"" + clip + "\"><rect x=\"" + coord(f.left) + "\" y=\"" + coord(f.top) +
         "\" width=\"" + coord(f.width) + "\" height=\"" + coord(f.height) + "\"/></clipPath>\n";
  svg += "<g clip-path=\"url(#" + clip + ")\">\n";
  appendBands(svg, chart, f);
  svg += "</g>\n";
  appendAxes(svg, chart, f);
  svg += "<g clip-path=\"url(#" + clip + ")\">\n";
  appendSeries(svg, chart, f);
  appendRulesAndMarkers(svg, chart, f);
  svg += "</g>\n</svg>\n";
  return svg;
}

std::string chartLegend(const Chart& chart) {
  std::string html = "<p class=\"legend\">";
  auto swatch = [&html](const std::string& color, const std::string& label, const char* kind) {
    html += "<span class=\"key\"><span class=\"" + std::string(kind) +
            "\" style=\"background:" + escapeHtml(color) + "\"></span>" + escapeHtml(label) +
            "</span> ";
  };
  for (const auto& s : chart.series)
    swatch(s.color, s.label, s.dashed ? "swatch dashed" : "swatch");
  std::set<std::string> shown;
  for (const auto& b : chart.bands)
    if (!b.label.empty() && shown.insert(b.label).second) swatch(b.color, b.label, "swatch band");
  html += "</p>\n";
  return html;
}

}  // namespace walker::app::report
