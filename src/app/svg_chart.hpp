#pragma once
// The session report's charts (session_report.hpp) as inline SVG, drawn here so that the page
// needs nothing from outside: no script, no font, no image file. A chart is lines over x (time,
// or a path's x), shaded x ranges behind them (the modes), horizontal reference lines (limits,
// thresholds), and labelled points (FALL_GUARD entries). The viewBox is fixed and the element
// scales to the page's width, so one chart reads on a tablet and on a desktop alike.
//
// Long series are reduced before drawing to each bucket's lowest and highest point, in order: a
// 30-minute session is 180 000 cycles, far more than the chart has pixels, and a peak (a force at
// its limit) must survive the reduction. Non-finite values break a line instead of ending it.
// Internal to walker_app.
#include <string>
#include <vector>

namespace walker::app::report {

struct ChartSeries {
  std::string label;
  std::string color;  // CSS colour
  std::vector<double> x;
  std::vector<double> y;  // as long as x
  bool dashed = false;
  bool points = false;  // a dot at every point (a learning curve's repetitions)
};

struct ChartBand {  // shaded from x0 to x1, the whole height
  double x0 = 0.0;
  double x1 = 0.0;
  std::string label;  // the legend shows each label once
  std::string color;
};

struct ChartRule {  // a horizontal line at y, or a vertical one at x
  double at = 0.0;
  std::string label;
  std::string color;
  bool vertical = false;
};

struct ChartMarker {
  double x = 0.0;
  double y = 0.0;
  std::string label;
  std::string color;
};

struct Chart {
  std::string id;     // unique in the page: names the chart's clip path
  std::string title;  // the SVG's accessible name
  std::string x_label;
  std::string y_label;
  std::vector<ChartSeries> series;
  std::vector<ChartBand> bands;
  std::vector<ChartRule> rules;
  std::vector<ChartMarker> markers;
  bool equal_scale = false;  // one metre is as long on x as on y (a path)
  bool x_counts = false;     // x counts things (repetitions): whole-number ticks, and a margin so
                             // that the first and last point are drawn whole
  double y_min = 0.0;        // the y range includes [y_min, y_max] when y_min < y_max
  double y_max = 0.0;
  int width = 800;
  int height = 360;
};

/// The chart as an <svg> element; every text in it escaped.
std::string svgChart(const Chart& chart);

/// The legend of `chart`'s series and bands as HTML (<p class="legend">), for the page around it:
/// HTML text wraps and scales with the reader's font size, an SVG's does not.
std::string chartLegend(const Chart& chart);

}  // namespace walker::app::report
