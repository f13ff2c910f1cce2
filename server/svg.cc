#include "server/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace trowel::svg {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", v);
  return buffer;
}

std::string StyleAttributes(const Style& s) {
  std::string out = " stroke=\"" + s.stroke + "\" stroke-width=\"" + Num(s.stroke_width_px) +
                    "\" fill=\"" + s.fill + "\"";
  if (s.opacity < 1.0) out += " opacity=\"" + Num(s.opacity) + "\"";
  if (!s.dash.empty()) out += " stroke-dasharray=\"" + s.dash + "\"";
  return out;
}

// A "nice" tick step (1, 2 or 5 times a power of ten) for a span.
double TickStep(double span, int wanted) {
  if (!(span > 0.0)) return 1.0;
  const double raw = span / wanted;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

std::string TickLabel(double v) {
  char buffer[32];
  if (std::fabs(v) < 1e-12) v = 0.0;
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

// Draws one chart into the box (x0, y0, w, h) in pixels.
void DrawChart(std::ostringstream& out, const Chart& chart, double x0, double y0, double w,
               double h) {
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  for (const Series& s : chart.series) {
    for (const Point& p : s.points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
      min_x = std::min(min_x, p.x);
      max_x = std::max(max_x, p.x);
      min_y = std::min(min_y, p.y);
      max_y = std::max(max_y, p.y);
    }
  }
  if (min_x > max_x) min_x = 0.0, max_x = 1.0, min_y = 0.0, max_y = 1.0;
  if (max_x - min_x < 1e-12) max_x = min_x + 1.0;
  if (max_y - min_y < 1e-12) {
    min_y -= 0.5;
    max_y += 0.5;
  }
  const double pad = 0.05 * (max_y - min_y);
  min_y -= pad;
  max_y += pad;
  const double left = x0 + 60, right = x0 + w - 150, top = y0 + 28, bottom = y0 + h - 36;
  auto px = [&](double x) { return left + (x - min_x) / (max_x - min_x) * (right - left); };
  auto py = [&](double y) { return bottom - (y - min_y) / (max_y - min_y) * (bottom - top); };

  out << "<text x=\"" << Num(left) << "\" y=\"" << Num(y0 + 18)
      << "\" font-size=\"14\" font-family=\"sans-serif\">" << Escape(chart.title) << "</text>\n";
  out << "<rect x=\"" << Num(left) << "\" y=\"" << Num(top) << "\" width=\"" << Num(right - left)
      << "\" height=\"" << Num(bottom - top) << "\" fill=\"none\" stroke=\"#888\"/>\n";
  const double xs = TickStep(max_x - min_x, 8), ys = TickStep(max_y - min_y, 5);
  for (double t = std::ceil(min_x / xs) * xs; t <= max_x + 1e-9 * xs; t += xs) {
    out << "<line x1=\"" << Num(px(t)) << "\" y1=\"" << Num(top) << "\" x2=\"" << Num(px(t))
        << "\" y2=\"" << Num(bottom) << "\" stroke=\"#eee\"/>\n";
    out << "<text x=\"" << Num(px(t)) << "\" y=\"" << Num(bottom + 14)
        << "\" font-size=\"10\" text-anchor=\"middle\" font-family=\"sans-serif\">" << TickLabel(t)
        << "</text>\n";
  }
  for (double t = std::ceil(min_y / ys) * ys; t <= max_y + 1e-9 * ys; t += ys) {
    out << "<line x1=\"" << Num(left) << "\" y1=\"" << Num(py(t)) << "\" x2=\"" << Num(right)
        << "\" y2=\"" << Num(py(t)) << "\" stroke=\"#eee\"/>\n";
    out << "<text x=\"" << Num(left - 6) << "\" y=\"" << Num(py(t) + 3)
        << "\" font-size=\"10\" text-anchor=\"end\" font-family=\"sans-serif\">" << TickLabel(t)
        << "</text>\n";
  }
  out << "<text x=\"" << Num((left + right) / 2) << "\" y=\"" << Num(bottom + 30)
      << "\" font-size=\"11\" text-anchor=\"middle\" font-family=\"sans-serif\">"
      << Escape(chart.x_label) << "</text>\n";
  out << "<text transform=\"translate(" << Num(x0 + 14) << "," << Num((top + bottom) / 2)
      << ") rotate(-90)\" font-size=\"11\" text-anchor=\"middle\" font-family=\"sans-serif\">"
      << Escape(chart.y_label) << "</text>\n";
  int row = 0;
  for (const Series& s : chart.series) {
    out << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"1.5\""
        << (s.dashed ? " stroke-dasharray=\"5 3\"" : "") << " points=\"";
    for (const Point& p : s.points) {
      if (std::isfinite(p.x) && std::isfinite(p.y))
        out << Num(px(p.x)) << "," << Num(py(p.y)) << " ";
    }
    out << "\"/>\n";
    const double ly = top + 12 + 16 * row++;
    out << "<line x1=\"" << Num(right + 10) << "\" y1=\"" << Num(ly) << "\" x2=\""
        << Num(right + 30) << "\" y2=\"" << Num(ly) << "\" stroke=\"" << s.colour
        << "\" stroke-width=\"2\"" << (s.dashed ? " stroke-dasharray=\"5 3\"" : "") << "/>\n";
    out << "<text x=\"" << Num(right + 34) << "\" y=\"" << Num(ly + 4)
        << "\" font-size=\"11\" font-family=\"sans-serif\">" << Escape(s.label) << "</text>\n";
  }
}

}  // namespace

Canvas::Canvas(double width_px, double margin_px) : width_px_(width_px), margin_px_(margin_px) {}

void Canvas::Extend(Point2 p) {
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) return;
  min_x_ = std::min(min_x_, p.x_m);
  max_x_ = std::max(max_x_, p.x_m);
  min_y_ = std::min(min_y_, p.y_m);
  max_y_ = std::max(max_y_, p.y_m);
}

void Canvas::Polyline(const std::vector<Point2>& points, const Style& style) {
  for (const Point2& p : points) Extend(p);
  elements_.push_back({"path", {points}, false, {}, 0, 0, 0, "", style});
}

void Canvas::Polygon(const coverage::Ring& ring, const Style& style) {
  for (const Point2& p : ring.points) Extend(p);
  elements_.push_back({"path", {ring.points}, true, {}, 0, 0, 0, "", style});
}

void Canvas::Rings(const coverage::PolygonWithHoles& polygon, const Style& style) {
  std::vector<std::vector<Point2>> rings = {polygon.outer.points};
  for (const coverage::Ring& hole : polygon.holes) rings.push_back(hole.points);
  for (const auto& ring : rings)
    for (const Point2& p : ring) Extend(p);
  elements_.push_back({"path", rings, true, {}, 0, 0, 0, "", style});
}

void Canvas::Circle(Point2 centre, double radius, const Style& style) {
  Extend({centre.x_m - radius, centre.y_m - radius});
  Extend({centre.x_m + radius, centre.y_m + radius});
  elements_.push_back({"circle", {}, false, centre, radius, 0, 0, "", style});
}

void Canvas::Text(Point2 at, const std::string& text, double size_px, const std::string& colour) {
  Style style;
  style.fill = colour;
  elements_.push_back({"text", {}, false, at, 0, 0, size_px, text, style});
}

void Canvas::Heading(Point2 at, double heading_rad, double length_px, const Style& style) {
  Extend(at);
  elements_.push_back({"arrow", {}, false, at, 0, heading_rad, length_px, "", style});
}

void Canvas::Legend(const std::string& label, const std::string& colour) {
  legend_.emplace_back(label, colour);
}

namespace {

// A title in lines that fit `width_px` at 15 px sans-serif (about 8.3 px a character, a wide
// estimate), broken at spaces; a word longer than a line stands on its own.
std::vector<std::string> TitleLines(const std::string& title, double width_px) {
  const size_t fit = static_cast<size_t>(std::max(20.0, width_px / 8.3));
  std::vector<std::string> lines(1);
  std::istringstream words(title);
  for (std::string word; words >> word;) {
    if (!lines.back().empty() && lines.back().size() + 1 + word.size() > fit) lines.emplace_back();
    lines.back() += (lines.back().empty() ? "" : " ") + word;
  }
  return lines;
}

}  // namespace

std::string Canvas::Render(const std::string& title) const {
  double min_x = min_x_, max_x = max_x_, min_y = min_y_, max_y = max_y_;
  if (min_x > max_x) min_x = 0, max_x = 1, min_y = 0, max_y = 1;
  const double span_x = std::max(max_x - min_x, 1e-6), span_y = std::max(max_y - min_y, 1e-6);
  const std::vector<std::string> title_lines = TitleLines(title, width_px_ - 2 * margin_px_);
  const double title_px = 18.0 * (title_lines.size() - 1);  // below the first line
  const double header = 30.0 + title_px + 16.0 * legend_.size();
  const double scale = (width_px_ - 2 * margin_px_) / span_x;
  const double height_px = span_y * scale + 2 * margin_px_ + header;
  auto px = [&](Point2 p) {
    return Point{margin_px_ + (p.x_m - min_x) * scale,
                 header + margin_px_ + (max_y - p.y_m) * scale};
  };
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(width_px_) << "\" height=\""
      << Num(height_px) << "\" viewBox=\"0 0 " << Num(width_px_) << " " << Num(height_px)
      << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (size_t i = 0; i < title_lines.size(); ++i)
    out << "<text x=\"" << Num(margin_px_) << "\" y=\"" << Num(20.0 + 18.0 * i)
        << "\" font-size=\"15\" font-family=\"sans-serif\">" << Escape(title_lines[i])
        << "</text>\n";
  for (size_t i = 0; i < legend_.size(); ++i) {
    const double y = 36 + title_px + 16 * i;
    out << "<rect x=\"" << Num(margin_px_) << "\" y=\"" << Num(y - 9)
        << "\" width=\"14\" height=\"10\" fill=\"" << legend_[i].second << "\"/><text x=\""
        << Num(margin_px_ + 20) << "\" y=\"" << Num(y)
        << "\" font-size=\"11\" font-family=\"sans-serif\">" << Escape(legend_[i].first)
        << "</text>\n";
  }
  for (const Element& e : elements_) {
    if (e.kind == "path") {
      out << "<path" << StyleAttributes(e.style)
          << (e.rings.size() > 1 ? " fill-rule=\"evenodd\"" : "") << " d=\"";
      for (const auto& ring : e.rings) {
        for (size_t i = 0; i < ring.size(); ++i) {
          const Point p = px(ring[i]);
          out << (i == 0 ? "M" : "L") << Num(p.x) << " " << Num(p.y) << " ";
        }
        if (e.closed && !ring.empty()) out << "Z ";
      }
      out << "\"/>\n";
    } else if (e.kind == "circle") {
      const Point c = px(e.at);
      out << "<circle cx=\"" << Num(c.x) << "\" cy=\"" << Num(c.y) << "\" r=\""
          << Num(std::max(e.radius * scale, 0.5)) << "\"" << StyleAttributes(e.style) << "/>\n";
    } else if (e.kind == "text") {
      const Point c = px(e.at);
      out << "<text x=\"" << Num(c.x) << "\" y=\"" << Num(c.y) << "\" font-size=\"" << Num(e.size)
          << "\" fill=\"" << e.style.fill << "\" font-family=\"sans-serif\">" << Escape(e.text)
          << "</text>\n";
    } else if (e.kind == "arrow") {
      const Point a = px(e.at);
      const Point b{a.x + e.size * std::cos(e.angle_rad), a.y - e.size * std::sin(e.angle_rad)};
      const double back = e.angle_rad + M_PI;
      const Point l{b.x + 0.35 * e.size * std::cos(back + 0.4),
                    b.y - 0.35 * e.size * std::sin(back + 0.4)};
      const Point r{b.x + 0.35 * e.size * std::cos(back - 0.4),
                    b.y - 0.35 * e.size * std::sin(back - 0.4)};
      out << "<path" << StyleAttributes(e.style) << " d=\"M" << Num(a.x) << " " << Num(a.y) << " L"
          << Num(b.x) << " " << Num(b.y) << " M" << Num(l.x) << " " << Num(l.y) << " L" << Num(b.x)
          << " " << Num(b.y) << " L" << Num(r.x) << " " << Num(r.y) << "\"/>\n";
    }
  }
  out << "</svg>\n";
  return out.str();
}

std::string RenderCharts(const std::vector<Chart>& charts, double width_px,
                         double chart_height_px) {
  const double height = chart_height_px * charts.size();
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(width_px) << "\" height=\""
      << Num(height) << "\" viewBox=\"0 0 " << Num(width_px) << " " << Num(height)
      << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (size_t i = 0; i < charts.size(); ++i)
    DrawChart(out, charts[i], 0, i * chart_height_px, width_px, chart_height_px);
  out << "</svg>\n";
  return out.str();
}

std::string RenderWithCharts(const Canvas& canvas, const std::string& title,
                             const std::vector<Chart>& charts, double chart_height_px) {
  // Nest both documents as child <svg> elements stacked vertically.
  const std::string top = canvas.Render(title);
  const std::string bottom = RenderCharts(charts, 900.0, chart_height_px);
  auto height_of = [](const std::string& doc) {
    const auto at = doc.find("height=\"") + 8;
    return std::stod(doc.substr(at, doc.find('"', at) - at));
  };
  const double h1 = height_of(top), h2 = height_of(bottom);
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"" << Num(h1 + h2)
      << "\" viewBox=\"0 0 900 " << Num(h1 + h2) << "\">\n";
  auto nest = [&](const std::string& doc, double y) {
    std::string inner = doc;
    inner.replace(0, 4, "<svg y=\"" + Num(y) + "\"");
    out << inner;
  };
  nest(top, 0);
  nest(bottom, h1);
  out << "</svg>\n";
  return out.str();
}

const std::string& PaletteColour(int index) {
  static const std::vector<std::string> palette = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                   "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return palette[static_cast<size_t>(index < 0 ? -index : index) % palette.size()];
}

}  // namespace trowel::svg
