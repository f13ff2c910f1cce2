#include "coverage/site.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace trowel::coverage {
namespace {

using nlohmann::json;

// Thrown inside the reader only; ReadSite turns it into its error result.
struct SiteError {
  std::string message;
};

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

std::string PointText(Point2 p) { return "(" + Number(p.x_m) + ", " + Number(p.y_m) + ")"; }

// Text from the file as it may appear in a one-line message: control characters (a newline in
// a name) escaped as JSON writes them, invalid UTF-8 replaced.
std::string Printable(const std::string& text) {
  const std::string quoted = json(text).dump(-1, ' ', false, json::error_handler_t::replace);
  return quoted.substr(1, quoted.size() - 2);
}

std::string Describe(int index, const std::string& name, const std::string& fallback) {
  return DescribeFeature(index, name, fallback);
}

std::string Count(size_t n) { return std::to_string(n); }

// The size of what a site holds so far, against the limits of site.h. The reader adds each ring
// as it reads it, before the ring checks, whose cost grows with the square of the vertices.
class SiteSize {
 public:
  // A fault naming the limit, or empty.
  std::string AddRing(const Ring& ring) {
    if (ring.points.size() > kMaxRingVertices)
      return "has " + Count(ring.points.size()) + " points, beyond the limit of " +
             Count(kMaxRingVertices) + " vertices a ring may have";
    vertices_ += ring.points.size();
    for (const Point2& p : ring.points) Extend(p, 0.0);
    return Fault();
  }
  std::string AddCircle(Point2 centre, double radius_m) {
    vertices_ += kCircleSides;
    Extend(centre, radius_m);
    return Fault();
  }
  std::string AddPoint(Point2 p) {
    Extend(p, 0.0);
    return Fault();
  }

 private:
  void Extend(Point2 p, double radius_m) {
    // A NaN or infinite coordinate is left to the coordinate checks, which name it.
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(radius_m)) return;
    min_x_ = std::min(min_x_, p.x_m - radius_m);
    max_x_ = std::max(max_x_, p.x_m + radius_m);
    min_y_ = std::min(min_y_, p.y_m - radius_m);
    max_y_ = std::max(max_y_, p.y_m + radius_m);
  }
  std::string Fault() const {
    if (vertices_ > kMaxSiteVertices)
      return "brings the site to " + Count(vertices_) + " vertices, beyond the limit of " +
             Count(kMaxSiteVertices) + " (a round obstacle counts " + Count(kCircleSides) + ")";
    // Empty so far: −inf. Finite corners far apart: up to +inf, which fails too.
    const double extent = std::max(max_x_ - min_x_, max_y_ - min_y_);
    if (extent > kMaxSiteExtent_m)
      return "takes the site to " + Number(extent) + " m across, beyond the " +
             Number(kMaxSiteExtent_m) + " m limit on a site's width and height";
    return "";
  }

  size_t vertices_ = 0;
  double min_x_ = std::numeric_limits<double>::infinity(), min_y_ = min_x_;
  double max_x_ = -min_x_, max_y_ = -min_x_;
};

std::string ClearanceFault(double clearance_m) {
  if (!(clearance_m > kMaxSiteExtent_m)) return "";  // NaN: the finiteness check names it
  return "clearance_m " + Number(clearance_m) + " m exceeds the " + Number(kMaxSiteExtent_m) +
         " m limit";
}

// Stops the JSON parse as soon as an array grows longer than any site within the limits holds:
// no array of a site file needs more than kMaxRingVertices + 1 entries (a ring, closed; a longer
// features list would be more than kMaxSiteVertices vertices). A 10^6-vertex outline is then
// refused after its first 10 001 points instead of after building all of it in memory.
class ArrayLengthGuard {
 public:
  bool operator()(int /*depth*/, json::parse_event_t event, json& /*parsed*/) {
    using Event = json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        open_.push_back({event == Event::array_start, 0});
        break;
      case Event::object_end:
      case Event::array_end:
        open_.pop_back();
        CountEntry();
        break;
      case Event::value:
        CountEntry();
        break;
      case Event::key:
        break;
    }
    return true;
  }

 private:
  struct Open {
    bool array;
    size_t entries;
  };

  void CountEntry() {
    if (open_.empty() || !open_.back().array) return;
    if (++open_.back().entries <= kMaxRingVertices + 1) return;
    // Where a Polygon's ring sits: root, features, feature, geometry, coordinates, ring.
    if (open_.size() == 6 && open_[1].array && open_[4].array) {
      const size_t ring = open_[4].entries;
      throw SiteError{"feature " + Count(open_[1].entries) + ": ring " + Count(ring) +
                      (ring == 0 ? " (outer)" : " (hole " + Count(ring) + ")") + " has more than " +
                      Count(kMaxRingVertices) + " points, beyond the limit of " +
                      Count(kMaxRingVertices) + " vertices a ring may have"};
    }
    throw SiteError{"an array of more than " + Count(kMaxRingVertices + 1) +
                    " entries: beyond what a site within the limits holds (" +
                    Count(kMaxRingVertices) + " vertices a ring, " + Count(kMaxSiteVertices) +
                    " a site)"};
  }

  std::vector<Open> open_;
};

// Python's json module writes NaN, Infinity and -Infinity, which are not JSON. Turning them into
// strings lets the reader say which coordinate is not finite instead of failing to parse.
std::string QuoteNonFiniteLiterals(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      continue;
    }
    bool replaced = false;
    if (c == '-' || c == 'I' || c == 'N') {  // the only first letters of the three
      for (const char* token : {"-Infinity", "Infinity", "NaN"}) {
        const size_t length = std::char_traits<char>::length(token);
        if (text.compare(i, length, token) == 0) {
          out.append("\"").append(token).append("\"");
          i += length - 1;
          replaced = true;
          break;
        }
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

// --- Ring checks, on plain doubles. Inputs are drawn by people: exact-enough predicates. ---

double Cross(Point2 a, Point2 b, Point2 c) {
  return (b.x_m - a.x_m) * (c.y_m - a.y_m) - (b.y_m - a.y_m) * (c.x_m - a.x_m);
}

int Sign(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }

bool OnSegment(Point2 a, Point2 b, Point2 p) {
  return std::min(a.x_m, b.x_m) <= p.x_m && p.x_m <= std::max(a.x_m, b.x_m) &&
         std::min(a.y_m, b.y_m) <= p.y_m && p.y_m <= std::max(a.y_m, b.y_m);
}

// Closed segments ab and cd share a point.
bool SegmentsIntersect(Point2 a, Point2 b, Point2 c, Point2 d) {
  const int d1 = Sign(Cross(c, d, a)), d2 = Sign(Cross(c, d, b));
  const int d3 = Sign(Cross(a, b, c)), d4 = Sign(Cross(a, b, d));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && OnSegment(c, d, a)) return true;
  if (d2 == 0 && OnSegment(c, d, b)) return true;
  if (d3 == 0 && OnSegment(a, b, c)) return true;
  if (d4 == 0 && OnSegment(a, b, d)) return true;
  return false;
}

// Segments cross at a point interior to both (not just touching).
bool SegmentsCrossProperly(Point2 a, Point2 b, Point2 c, Point2 d) {
  const int d1 = Sign(Cross(c, d, a)), d2 = Sign(Cross(c, d, b));
  const int d3 = Sign(Cross(a, b, c)), d4 = Sign(Cross(a, b, d));
  return d1 * d2 < 0 && d3 * d4 < 0;
}

bool SamePoint(Point2 a, Point2 b) { return a.x_m == b.x_m && a.y_m == b.y_m; }

// Returns an empty string if the ring is fine, else what is wrong with it.
std::string RingFault(const Ring& ring) {
  const auto& p = ring.points;
  for (size_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p[i].x_m) || !std::isfinite(p[i].y_m))
      return "point " + std::to_string(i) + " has a NaN or infinite coordinate";
  }
  std::vector<Point2> distinct;
  for (const Point2& q : p) {
    bool seen = false;
    for (const Point2& d : distinct) seen = seen || SamePoint(d, q);
    if (!seen) distinct.push_back(q);
    if (distinct.size() >= 3) break;
  }
  if (distinct.size() < 3) return "has fewer than 3 distinct points";
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2 a = p[i], b = p[(i + 1) % n];
    // Adjacent edges may only share their common vertex: a spike doubles back over itself.
    const Point2 c = p[(i + 2) % n];
    if (Sign(Cross(a, b, c)) == 0 &&
        ((c.x_m - b.x_m) * (a.x_m - b.x_m) + (c.y_m - b.y_m) * (a.y_m - b.y_m)) > 0.0)
      return "intersects itself (edges " + std::to_string(i) + " and " +
             std::to_string((i + 1) % n) + " overlap near " + PointText(b) + ")";
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing vertex
      const Point2 d = p[j], e = p[(j + 1) % n];
      if (SegmentsIntersect(a, b, d, e)) {
        const double ca = Cross(d, e, a), cb = Cross(d, e, b);
        const double t = ca != cb ? ca / (ca - cb) : 1.0;
        const Point2 at{a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
        return "intersects itself (edge " + std::to_string(i) + " meets edge " + std::to_string(j) +
               " at " + PointText(at) + ")";
      }
    }
  }
  if (SignedArea(ring) == 0.0) return "has zero area";
  return "";
}

bool RingsTouch(const Ring& r1, const Ring& r2) {
  const auto &p = r1.points, &q = r2.points;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = 0; j < q.size(); ++j)
      if (SegmentsIntersect(p[i], p[(i + 1) % p.size()], q[j], q[(j + 1) % q.size()])) return true;
  return false;
}

// The faults of one polygon with holes, as "<what>: <fault>" or empty.
std::string PolygonFault(const PolygonWithHoles& polygon) {
  std::string fault = RingFault(polygon.outer);
  if (!fault.empty()) return "ring 0 (outer) " + fault;
  for (size_t h = 0; h < polygon.holes.size(); ++h) {
    const std::string ring =
        "ring " + std::to_string(h + 1) + " (hole " + std::to_string(h + 1) + ")";
    fault = RingFault(polygon.holes[h]);
    if (!fault.empty()) return ring + " " + fault;
    if (RingsTouch(polygon.holes[h], polygon.outer))
      return ring + " crosses or touches the outer ring";
    if (!Contains(polygon.outer, polygon.holes[h].points[0]))
      return ring + " is outside its outer ring";
  }
  for (size_t h = 0; h < polygon.holes.size(); ++h) {
    for (size_t k = h + 1; k < polygon.holes.size(); ++k) {
      const Ring &a = polygon.holes[h], &b = polygon.holes[k];
      if (RingsTouch(a, b) || Contains(a, b.points[0]) || Contains(b, a.points[0]))
        return "holes " + std::to_string(h + 1) + " and " + std::to_string(k + 1) + " overlap";
    }
  }
  return "";
}

// Whether the obstacle's area and the pour's area share any interior.
bool Overlaps(const PolygonWithHoles& obstacle, const PolygonWithHoles& pour) {
  for (const Point2& p : obstacle.outer.points)
    if (Contains(pour, p)) return true;
  for (const Point2& p : pour.outer.points)
    if (Contains(obstacle, p)) return true;
  for (const Ring& hole : pour.holes)
    for (const Point2& p : hole.points)
      if (Contains(obstacle, p)) return true;
  auto cross = [](const Ring& a, const Ring& b) {
    for (size_t i = 0; i < a.points.size(); ++i)
      for (size_t j = 0; j < b.points.size(); ++j)
        if (SegmentsCrossProperly(a.points[i], a.points[(i + 1) % a.points.size()], b.points[j],
                                  b.points[(j + 1) % b.points.size()]))
          return true;
    return false;
  };
  if (cross(obstacle.outer, pour.outer)) return true;
  for (const Ring& hole : pour.holes)
    if (cross(obstacle.outer, hole)) return true;
  return false;
}

// --- JSON structure ---

class FeatureReader {
 public:
  FeatureReader(int index, const json& feature, SiteSize* size)
      : index_(index), feature_(feature), size_(size) {}

  std::string where() const { return Describe(index_, name_, "feature"); }
  [[noreturn]] void Fail(const std::string& what) const { throw SiteError{where() + ": " + what}; }

  void ReadHeader() {
    if (!feature_.is_object()) Fail("is not a JSON object");
    const auto properties = feature_.find("properties");
    if (properties != feature_.end() && !properties->is_null()) {
      if (!properties->is_object()) Fail("properties is not an object");
      properties_ = &*properties;
      const auto name = properties->find("name");
      if (name != properties->end() && !name->is_null()) {
        if (!name->is_string()) Fail("properties.name is not a string");
        name_ = name->get<std::string>();
      }
    }
    if (feature_.value("type", json()) != "Feature")
      Fail("is not a GeoJSON Feature (\"type\" must be \"Feature\")");
    if (!properties_) Fail("has no properties (properties.role is required)");
    const auto role = properties_->find("role");
    if (role == properties_->end()) Fail("properties.role is missing");
    if (!role->is_string()) Fail("properties.role is not a string");
    role_ = role->get<std::string>();
    const auto geometry = feature_.find("geometry");
    if (geometry == feature_.end() || geometry->is_null()) Fail("has no geometry");
    if (!geometry->is_object()) Fail("geometry is not an object");
    geometry_ = &*geometry;
    const auto type = geometry->find("type");
    if (type == geometry->end() || !type->is_string()) Fail("geometry has no \"type\"");
    geometry_type_ = type->get<std::string>();
  }

  const std::string& role() const { return role_; }
  const std::string& name() const { return name_; }
  const std::string& geometry_type() const { return geometry_type_; }

  void RequireGeometry(std::initializer_list<const char*> allowed) const {
    std::string list;
    for (const char* a : allowed) {
      if (geometry_type_ == a) return;
      list += (list.empty() ? "" : " or ") + std::string(a);
    }
    Fail("geometry " + Printable(geometry_type_) + " is not allowed for role \"" +
         Printable(role_) + "\" (expected " + list + ")");
  }

  // A number property; nullopt if absent. Fails on a non-number or a non-finite value.
  std::optional<double> NumberProperty(const char* key) const {
    const auto it = properties_->find(key);
    if (it == properties_->end() || it->is_null()) return std::nullopt;
    if (it->is_string()) {
      const std::string s = it->get<std::string>();
      if (s == "NaN" || s == "Infinity" || s == "-Infinity")
        Fail("properties." + std::string(key) + " is " + s + " (must be finite)");
    }
    if (!it->is_number()) Fail("properties." + std::string(key) + " is not a number");
    const double v = it->get<double>();
    if (!std::isfinite(v)) Fail("properties." + std::string(key) + " is not finite");
    return v;
  }

  Point2 Position(const json& position, const std::string& what) const {
    if (!position.is_array() || position.size() < 2) Fail(what + " is not a position [x, y]");
    double xy[2];
    for (int k = 0; k < 2; ++k) {
      const json& c = position[static_cast<size_t>(k)];
      if (c.is_string()) {
        const std::string s = c.get<std::string>();
        if (s == "NaN" || s == "Infinity" || s == "-Infinity")
          Fail(what + " has a NaN or infinite coordinate (" + s + ")");
      }
      if (!c.is_number()) Fail(what + " has a coordinate that is not a number");
      xy[k] = c.get<double>();
      if (!std::isfinite(xy[k])) Fail(what + " has a NaN or infinite coordinate");
    }
    return {xy[0], xy[1]};
  }

  Point2 PointGeometry() const {
    const auto coordinates = geometry_->find("coordinates");
    if (coordinates == geometry_->end()) Fail("Point geometry has no coordinates");
    return Position(*coordinates, "point");
  }

  // Counts a point or a round obstacle against the site's limits.
  void CountPoint(Point2 p) const { FailIf(size_->AddPoint(p)); }
  void CountCircle(Point2 centre, double radius_m) const {
    FailIf(size_->AddCircle(centre, radius_m));
  }
  void FailIf(const std::string& fault) const {
    if (!fault.empty()) Fail(fault);
  }

  PolygonWithHoles PolygonGeometry() const {
    const auto coordinates = geometry_->find("coordinates");
    if (coordinates == geometry_->end() || !coordinates->is_array())
      Fail("Polygon geometry has no coordinates array");
    if (coordinates->empty()) Fail("Polygon has no rings");
    PolygonWithHoles polygon;
    for (size_t r = 0; r < coordinates->size(); ++r) {
      const json& ring_json = (*coordinates)[r];
      const std::string ring_name =
          "ring " + std::to_string(r) + (r == 0 ? " (outer)" : " (hole " + std::to_string(r) + ")");
      if (!ring_json.is_array()) Fail(ring_name + " is not an array of positions");
      Ring ring;
      for (size_t i = 0; i < ring_json.size(); ++i)
        ring.points.push_back(Position(ring_json[i], ring_name + " point " + std::to_string(i)));
      if (ring.points.size() < 2 || !SamePoint(ring.points.front(), ring.points.back())) {
        Fail(ring_name + " is not closed (first point " +
             (ring.points.empty() ? std::string("none") : PointText(ring.points.front())) +
             " differs from last point " +
             (ring.points.empty() ? std::string("none") : PointText(ring.points.back())) + ")");
      }
      ring.points.pop_back();
      Ring cleaned;
      for (const Point2& p : ring.points)
        if (cleaned.points.empty() || !SamePoint(cleaned.points.back(), p))
          cleaned.points.push_back(p);
      while (cleaned.points.size() > 1 && SamePoint(cleaned.points.front(), cleaned.points.back()))
        cleaned.points.pop_back();
      const std::string too_big = size_->AddRing(cleaned);
      if (!too_big.empty()) Fail(ring_name + " " + too_big);
      if (r == 0)
        polygon.outer = cleaned;
      else
        polygon.holes.push_back(cleaned);
    }
    const std::string fault = PolygonFault(polygon);
    if (!fault.empty()) Fail(fault);
    Orient(&polygon);
    return polygon;
  }

  int index() const { return index_; }

 private:
  int index_;
  const json& feature_;
  SiteSize* size_;
  const json* properties_ = nullptr;
  const json* geometry_ = nullptr;
  std::string name_;
  std::string role_;
  std::string geometry_type_;
};

Site ParseSite(const std::string& text) {
  json root;
  try {
    root = json::parse(QuoteNonFiniteLiterals(text), ArrayLengthGuard());
  } catch (const json::exception& e) {
    std::string what = e.what();
    // nlohmann prefixes "[json.exception.parse_error.101] "; the rest says where.
    const auto bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    // A number beyond the range of a double (1e999) is out_of_range, not parse_error: as a
    // coordinate it would be infinite.
    if (e.id == 406)
      throw SiteError{what + ": a number too large for a double (coordinates must be finite)"};
    throw SiteError{"not valid JSON: " + what};
  }
  if (!root.is_object() || root.value("type", json()) != "FeatureCollection")
    throw SiteError{
        "not a GeoJSON FeatureCollection (top-level \"type\" must be \"FeatureCollection\")"};
  Site site;
  const auto name = root.find("name");
  if (name != root.end() && name->is_string()) site.name = name->get<std::string>();
  const auto features = root.find("features");
  if (features == root.end() || !features->is_array())
    throw SiteError{"FeatureCollection has no \"features\" array"};

  bool have_pour = false;
  SiteSize size;
  for (size_t i = 0; i < features->size(); ++i) {
    FeatureReader reader(static_cast<int>(i), (*features)[i], &size);
    reader.ReadHeader();
    const std::string& role = reader.role();
    if (role == "pour") {
      reader.RequireGeometry({"Polygon"});
      if (have_pour)
        reader.Fail("a second pour (the first is " +
                    Describe(site.pour_feature_index, site.pour_name, "") +
                    "); exactly one feature may have role \"pour\"");
      site.pour = reader.PolygonGeometry();
      site.pour_name = reader.name();
      site.pour_feature_index = reader.index();
      have_pour = true;
    } else if (role == "obstacle") {
      reader.RequireGeometry({"Polygon", "Point"});
      Obstacle obstacle;
      obstacle.name = reader.name();
      obstacle.feature_index = reader.index();
      if (reader.geometry_type() == "Point") {
        obstacle.centre = reader.PointGeometry();
        const auto radius = reader.NumberProperty("radius_m");
        if (!radius) reader.Fail("a Point obstacle needs properties.radius_m");
        if (*radius <= 0.0)
          reader.Fail("properties.radius_m must be positive, got " + Number(*radius));
        obstacle.radius_m = *radius;
        reader.CountCircle(obstacle.centre, obstacle.radius_m);
      } else {
        obstacle.polygon = reader.PolygonGeometry();
      }
      const auto clearance = reader.NumberProperty("clearance_m");
      if (clearance && *clearance < 0.0)
        reader.Fail("properties.clearance_m must not be negative, got " + Number(*clearance));
      if (clearance) reader.FailIf(ClearanceFault(*clearance));
      obstacle.clearance_m = clearance.value_or(0.0);
      site.obstacles.push_back(obstacle);
    } else if (role == "entry") {
      reader.RequireGeometry({"Point"});
      if (site.entry)
        reader.Fail("a second entry (the first is feature " +
                    std::to_string(site.entry_feature_index) + "); at most one is allowed");
      const Point2 p = reader.PointGeometry();
      reader.CountPoint(p);
      const auto heading = reader.NumberProperty("heading_rad");
      if (!heading) reader.Fail("an entry needs properties.heading_rad");
      site.entry = Pose2{p.x_m, p.y_m, *heading};
      site.entry_feature_index = reader.index();
      site.entry_name = reader.name();
    } else if (role == "exit") {
      reader.RequireGeometry({"Point"});
      if (site.exit)
        reader.Fail("a second exit (the first is feature " +
                    std::to_string(site.exit_feature_index) + "); at most one is allowed");
      site.exit = reader.PointGeometry();
      reader.CountPoint(*site.exit);
      site.exit_heading_rad = reader.NumberProperty("heading_rad");
      site.exit_feature_index = reader.index();
    } else {
      reader.Fail("unknown role \"" + Printable(role) +
                  "\" (expected pour, obstacle, entry or exit)");
    }
  }
  if (!have_pour) throw SiteError{"no feature has role \"pour\" (exactly one is required)"};
  std::string error;
  if (!ValidateSite(site, &error)) throw SiteError{error};
  return site;
}

}  // namespace

std::string DescribeFeature(int feature_index, const std::string& name,
                            const std::string& fallback) {
  std::string out = feature_index >= 0 ? "feature " + std::to_string(feature_index) : fallback;
  if (!name.empty()) out += " (\"" + Printable(name) + "\")";
  return out;
}

PolygonWithHoles ObstacleShape(const Obstacle& obstacle) {
  if (!obstacle.is_circle()) return obstacle.polygon;
  PolygonWithHoles shape;
  shape.outer = CirclePolygon(obstacle.centre, obstacle.radius_m, kCircleSides, true);
  return shape;
}

bool ValidateSite(const Site& site, std::string* error) {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  const std::string pour = Describe(site.pour_feature_index, site.pour_name, "pour");
  // The limits first: the ring checks below are quadratic in the vertices.
  SiteSize size;
  auto polygon_too_big = [&size](const PolygonWithHoles& polygon) {
    std::string fault = size.AddRing(polygon.outer);
    if (!fault.empty()) return "ring 0 (outer) " + fault;
    for (size_t h = 0; h < polygon.holes.size() && fault.empty(); ++h) {
      fault = size.AddRing(polygon.holes[h]);
      if (!fault.empty())
        return "ring " + std::to_string(h + 1) + " (hole " + std::to_string(h + 1) + ") " + fault;
    }
    return fault;
  };
  std::string fault = polygon_too_big(site.pour);
  if (!fault.empty()) return fail(pour + ": " + fault);
  for (size_t i = 0; i < site.obstacles.size(); ++i) {
    const Obstacle& o = site.obstacles[i];
    fault = o.is_circle() ? size.AddCircle(o.centre, o.radius_m) : polygon_too_big(o.polygon);
    if (fault.empty()) fault = ClearanceFault(o.clearance_m);
    if (!fault.empty())
      return fail(Describe(o.feature_index, o.name, "obstacle " + std::to_string(i)) + ": " +
                  fault);
  }
  if (site.entry) {
    fault = size.AddPoint({site.entry->x_m, site.entry->y_m});
    if (!fault.empty())
      return fail(Describe(site.entry_feature_index, site.entry_name, "entry") + ": " + fault);
  }
  if (site.exit) {
    fault = size.AddPoint(*site.exit);
    if (!fault.empty()) return fail(Describe(site.exit_feature_index, "", "exit") + ": " + fault);
    if (site.exit_heading_rad && !(std::fabs(*site.exit_heading_rad) <= 2.0 * M_PI))
      return fail(Describe(site.exit_feature_index, "", "exit") + ": heading_rad " +
                  Number(*site.exit_heading_rad) +
                  " is not within a full turn (2 pi); headings are in radians, not degrees");
  }
  fault = PolygonFault(site.pour);
  if (!fault.empty()) return fail(pour + ": " + fault);
  for (size_t i = 0; i < site.obstacles.size(); ++i) {
    const Obstacle& o = site.obstacles[i];
    const std::string where = Describe(o.feature_index, o.name, "obstacle " + std::to_string(i));
    if (o.is_circle()) {
      if (!std::isfinite(o.centre.x_m) || !std::isfinite(o.centre.y_m) ||
          !std::isfinite(o.radius_m))
        return fail(where + ": point has a NaN or infinite coordinate");
    } else {
      fault = PolygonFault(o.polygon);
      if (!fault.empty()) return fail(where + ": " + fault);
    }
    if (!std::isfinite(o.clearance_m) || o.clearance_m < 0.0)
      return fail(where + ": clearance_m must be a finite length >= 0");
    if (!Overlaps(ObstacleShape(o), site.pour))
      return fail(where + ": obstacle lies outside the pour (it does not overlap the slab)");
  }
  if (site.entry) {
    const Point2 p{site.entry->x_m, site.entry->y_m};
    const std::string where = Describe(site.entry_feature_index, site.entry_name, "entry");
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(site.entry->heading_rad))
      return fail(where + ": entry has a NaN or infinite value");
    // Beyond a full turn either way a heading is all but surely in degrees: refused, not wrapped.
    if (std::fabs(site.entry->heading_rad) > 2.0 * M_PI)
      return fail(where + ": heading_rad " + Number(site.entry->heading_rad) +
                  " is not within a full turn (2 pi); headings are in radians, not degrees");
    if (!Contains(site.pour, p))
      return fail(where + ": entry " + PointText(p) + " is outside the slab");
  }
  return true;
}

std::optional<Site> ReadSite(const std::string& geojson_text, std::string* error) {
  try {
    return ParseSite(geojson_text);
  } catch (const SiteError& e) {
    if (error) *error = e.message;
    return std::nullopt;
  }
}

std::optional<Site> ReadSiteFile(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = path + ": cannot open file for reading";
    return std::nullopt;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  std::string message;
  auto site = ReadSite(buffer.str(), &message);
  if (!site && error) *error = path + ": " + message;
  return site;
}

}  // namespace trowel::coverage
