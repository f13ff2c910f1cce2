// A small SVG writer for the pictures the CLI draws (plans, coverage, simulations, fits).
//
// Pictures are drawn in site units (site frame, metres, y north) on a `Canvas`, which flips y
// so north is up and fits the drawing into a fixed pixel width. Charts of a quantity against
// time use `Chart`, which draws axes with tick labels. Both render to a self-contained SVG
// string; the caller decides where it goes (see `WriteFileAtomically` in output.h).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "coverage/geometry.h"

namespace trowel::svg {

// Text as SVG character data: & < > " escaped.
std::string Escape(const std::string& text);

// A point of the site (site frame, metres): what a Canvas draws.
using coverage::Point2;

// A point of a chart (its x against its y, in the chart's units) or of the page (pixels).
struct Point {
  double x = 0.0;
  double y = 0.0;
};

// Presentation attributes, copied verbatim into the SVG element.
struct Style {
  std::string stroke = "black";
  double stroke_width_px = 1.0;
  std::string fill = "none";
  double opacity = 1.0;
  std::string dash;  // e.g. "4 2"; empty for a solid line
};

// A drawing in site coordinates. Call Include() for everything that must be visible (or
// draw first: every shape extends the bounds), then Render().
class Canvas {
 public:
  explicit Canvas(double width_px = 900.0, double margin_px = 20.0);

  void Polyline(const std::vector<Point2>& points, const Style& style);
  void Polygon(const coverage::Ring& ring, const Style& style);
  // An outer ring and its holes, drawn as one path with the even-odd rule.
  void Rings(const coverage::PolygonWithHoles& polygon, const Style& style);
  void Circle(Point2 centre, double radius, const Style& style);
  // Text at a site point; size in pixels.
  void Text(Point2 at, const std::string& text, double size_px = 12.0,
            const std::string& colour = "black");
  // An arrow of fixed pixel length showing a heading (radians, CCW from +x).
  void Heading(Point2 at, double heading_rad, double length_px, const Style& style);
  // A legend entry in the picture's top-left corner (in order of calls).
  void Legend(const std::string& label, const std::string& colour);

  std::string Render(const std::string& title) const;

 private:
  struct Element {
    std::string kind;  // "path", "circle", "text", "arrow"
    std::vector<std::vector<Point2>> rings;
    bool closed = false;
    Point2 at;
    double radius = 0.0;
    double angle_rad = 0.0;
    double size = 0.0;
    std::string text;
    Style style;
  };
  void Extend(Point2 p);

  double width_px_;
  double margin_px_;
  double min_x_ = 1e300, min_y_ = 1e300, max_x_ = -1e300, max_y_ = -1e300;
  std::vector<Element> elements_;
  std::vector<std::pair<std::string, std::string>> legend_;
};

// A line chart of one or more series against a shared x axis.
struct Series {
  std::string label;
  std::string colour;
  std::vector<Point> points;
  bool dashed = false;
};

struct Chart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<Series> series;
};

// Renders charts stacked vertically into one SVG of the given width.
std::string RenderCharts(const std::vector<Chart>& charts, double width_px = 900.0,
                         double chart_height_px = 260.0);

// Renders a Canvas picture on top with charts underneath, as one SVG document.
std::string RenderWithCharts(const Canvas& canvas, const std::string& title,
                             const std::vector<Chart>& charts, double chart_height_px = 240.0);

// Distinct colours for series and passes, cycling.
const std::string& PaletteColour(int index);

}  // namespace trowel::svg
