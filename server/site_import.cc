#include "server/site_import.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_vsi.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "planner/trajectory.h"
#include "server/output.h"

namespace trowel::cli {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return Lower(path.substr(dot + 1));
}

// The file's name without folder and extension: the imported site's name.
std::string Stem(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  const size_t slash = path.find_last_of('/');
  if (slash != std::string::npos) path = path.substr(slash + 1);
  const size_t dot = path.find_last_of('.');
  if (dot != std::string::npos && dot > 0) path = path.substr(0, dot);
  return path;
}

std::string Number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

// GDAL is set up once per process, and its messages are kept off stderr: a refusal is one line
// of ours, with GDAL's own reason quoted in it where it has one.
void InitGdal() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);
  });
}

std::string LastGdalError() {
  const char* message = CPLGetLastErrorMsg();
  return message && *message ? std::string(message) : std::string();
}

// Thread-local GDAL settings held for one read and restored after.
class ScopedConfig {
 public:
  ScopedConfig(const char* key, const std::string& value) : key_(key) {
    const char* old = CPLGetThreadLocalConfigOption(key, nullptr);
    if (old) old_ = old;
    CPLSetThreadLocalConfigOption(key, value.c_str());
  }
  ~ScopedConfig() { CPLSetThreadLocalConfigOption(key_, old_ ? old_->c_str() : nullptr); }
  ScopedConfig(const ScopedConfig&) = delete;
  ScopedConfig& operator=(const ScopedConfig&) = delete;

 private:
  const char* key_;
  std::optional<std::string> old_;
};

// ----- units ---------------------------------------------------------------------------------

struct Unit {
  const char* name;
  double metres;
};
constexpr Unit kUnits[] = {{"mm", 0.001},
                           {"cm", 0.01},
                           {"dm", 0.1},
                           {"m", 1.0},
                           {"in", 0.0254},
                           {"ft", 0.3048},
                           {"us-ft", 1200.0 / 3937.0}};

std::optional<Unit> UnitNamed(const std::string& name) {
  for (const Unit& u : kUnits)
    if (Lower(name) == u.name) return u;
  return std::nullopt;
}

// A DXF's $INSUNITS (AutoCAD's drawing-units code), read from the text of an ASCII DXF: 0 when
// the header says "unitless" or has no such variable.
int DxfInsUnits(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() &&
           (line.back() == '\r' || std::isspace(static_cast<unsigned char>(line.back()))))
      line.pop_back();
    if (line == "ENTITIES") break;  // past the header
    if (line.find("$INSUNITS") == std::string::npos) continue;
    std::string code, value;
    if (!std::getline(in, code) || !std::getline(in, value)) return 0;
    try {
      return std::stoi(value);
    } catch (...) {
      return 0;
    }
  }
  return 0;
}

// Handles of a DXF's annotation entities (DIMENSION, LEADER, MULTILEADER, TOLERANCE), read from
// its group codes: GDAL draws them as the lines, arrowheads and text they are made of, each
// carrying the annotation's handle, and they are no part of the site on whatever layer.
std::set<std::string> DxfAnnotationHandles(const std::string& path) {
  static const std::set<std::string> kAnnotations = {"DIMENSION", "LEADER", "MULTILEADER",
                                                     "MLEADER", "TOLERANCE"};
  std::set<std::string> handles;
  std::ifstream in(path);
  std::string code, value, type;
  auto trim = [](std::string& t) {
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
    const size_t first = t.find_first_not_of(" \t");
    t = first == std::string::npos ? "" : t.substr(first);
  };
  while (std::getline(in, code) && std::getline(in, value)) {
    trim(code);
    trim(value);
    if (code == "0")
      type = value;
    else if (code == "5" && kAnnotations.count(type))
      handles.insert(value);
  }
  return handles;
}

std::optional<Unit> DxfUnit(int code) {
  switch (code) {
    case 1:
      return Unit{"in", 0.0254};
    case 2:
      return Unit{"ft", 0.3048};
    case 4:
      return Unit{"mm", 0.001};
    case 5:
      return Unit{"cm", 0.01};
    case 6:
      return Unit{"m", 1.0};
    case 21:
      return Unit{"us-ft", 1200.0 / 3937.0};
    case 14:
      return Unit{"dm", 0.1};
    default:
      return std::nullopt;
  }
}

// ----- roles ---------------------------------------------------------------------------------

enum class Role { kNone, kPour, kObstacle, kBlockout, kEntry, kExit };

const char* RoleName(Role role) {
  switch (role) {
    case Role::kPour:
      return "pour";
    case Role::kObstacle:
      return "obstacle";
    case Role::kBlockout:
      return "blockout";
    case Role::kEntry:
      return "entry";
    case Role::kExit:
      return "exit";
    case Role::kNone:
      break;
  }
  return "none";
}

std::optional<Role> RoleOfName(const std::string& name) {
  const std::string n = Lower(name);
  for (Role r :
       {Role::kPour, Role::kObstacle, Role::kBlockout, Role::kEntry, Role::kExit, Role::kNone})
    if (n == RoleName(r)) return r;
  return std::nullopt;
}

// Layer names each role takes by default, after common practice and the US National CAD
// Standard's layer names (S- structural, A- architectural, P- plumbing), compared in capitals.
Role DefaultRoleOfLayer(const std::string& layer) {
  static const std::map<std::string, Role> kDefaults = {
      {"SLAB", Role::kPour},          {"S-SLAB", Role::kPour},
      {"POUR", Role::kPour},          {"CONC", Role::kPour},
      {"COLUMN", Role::kObstacle},    {"COLUMNS", Role::kObstacle},
      {"COLS", Role::kObstacle},      {"S-COLS", Role::kObstacle},
      {"PIT", Role::kObstacle},       {"DRAIN", Role::kObstacle},
      {"P-DRAN", Role::kObstacle},    {"EMBED", Role::kObstacle},
      {"OPENING", Role::kBlockout},   {"OPENINGS", Role::kBlockout},
      {"OPNG", Role::kBlockout},      {"A-FLOR-OPNG", Role::kBlockout},
      {"BLOCKOUT", Role::kBlockout},  {"VOID", Role::kBlockout},
      {"ENTRY", Role::kEntry},        {"START", Role::kEntry},
      {"EXIT", Role::kExit},          {"OBSTACLE", Role::kObstacle},
      {"OBSTACLES", Role::kObstacle},
  };
  const auto it = kDefaults.find(Upper(layer));
  return it == kDefaults.end() ? Role::kNone : it->second;
}

// ----- what is read from the source ----------------------------------------------------------

using XY = std::array<double, 2>;
using Path = std::vector<XY>;

struct Item {
  Role role = Role::kNone;
  std::string layer;                        // layer (DXF: the entity's layer)
  std::string id;                           // the entity handle (DXF) or feature id
  std::string name;                         // a `name` attribute, if any
  std::vector<std::vector<Path>> polygons;  // each: outer ring, holes (closed, first != last)
  std::vector<XY> points;
  std::vector<Path> lines;  // open line strings (headings of an entry or exit)
  std::optional<double> radius, clearance, heading_rad;

  std::string Where() const {
    std::string w = "layer " + layer;
    if (!id.empty()) w += ", entity " + id;
    if (!name.empty()) w += " (\"" + name + "\")";
    return w;
  }
};

Path RingOf(const OGRLineString& line) {
  Path path;
  for (int i = 0; i < line.getNumPoints(); ++i) path.push_back({line.getX(i), line.getY(i)});
  return path;
}

bool IsClosed(const Path& path) { return path.size() >= 4 && path.front() == path.back(); }

// Adds a geometry to `item`; `fail` reports an open polyline where a closed one is needed.
void AddGeometry(const OGRGeometry* g, Item* item, const std::string& source) {
  if (g == nullptr) return;
  switch (wkbFlatten(g->getGeometryType())) {
    case wkbPoint: {
      const auto* p = g->toPoint();
      item->points.push_back({p->getX(), p->getY()});
      return;
    }
    case wkbLineString:
    case wkbLinearRing: {
      Path path = RingOf(*g->toLineString());
      if (IsClosed(path)) {
        path.pop_back();
        item->polygons.push_back({path});
      } else {
        item->lines.push_back(path);
      }
      return;
    }
    case wkbPolygon: {
      const auto* poly = g->toPolygon();
      std::vector<Path> rings;
      for (const OGRLinearRing* ring : *poly) {
        Path path = RingOf(*ring);
        if (IsClosed(path)) path.pop_back();
        rings.push_back(path);
      }
      if (!rings.empty()) item->polygons.push_back(rings);
      return;
    }
    case wkbMultiPoint:
    case wkbMultiLineString:
    case wkbMultiPolygon:
    case wkbGeometryCollection:
      for (const OGRGeometry* part : *g->toGeometryCollection()) AddGeometry(part, item, source);
      return;
    default: {
      // Curves (arcs kept as arcs by some drivers) are flattened as DXF arcs are.
      if (g->hasCurveGeometry()) {
        std::unique_ptr<OGRGeometry> linear(g->getLinearGeometry());
        AddGeometry(linear.get(), item, source);
        return;
      }
      throw CommandError(source + ": " + item->Where() + ": a " + g->getGeometryName() +
                         " is no geometry a site holds");
    }
  }
}

// A ring that is a circle drawn as many points (a DXF CIRCLE flattened, a round column exported
// as a polygon): its centre and radius, all vertices equidistant from their mean within 1e-6.
std::optional<std::pair<XY, double>> AsCircle(const Path& ring) {
  if (ring.size() < 16) return std::nullopt;
  XY c = {0.0, 0.0};
  for (const XY& p : ring) c = {c[0] + p[0], c[1] + p[1]};
  c = {c[0] / ring.size(), c[1] / ring.size()};
  double lo = INFINITY, hi = 0.0;
  for (const XY& p : ring) {
    const double r = std::hypot(p[0] - c[0], p[1] - c[1]);
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  // Equidistant to 1e-6 of the radius or 0.1 mm (a lon/lat file keeps 10 decimals: 10 µm), and
  // in order round the centre: the ring's area that of the regular polygon of its vertices
  // within 1 % (a star or two slivers of one circle are equidistant too).
  if (!(lo > 0.0) || hi - lo > std::max(1e-6 * hi, 1e-4)) return std::nullopt;
  double twice_area = 0.0;
  for (size_t k = 0; k < ring.size(); ++k) {
    const XY& a = ring[k];
    const XY& b = ring[(k + 1) % ring.size()];
    twice_area += (a[0] - c[0]) * (b[1] - c[1]) - (b[0] - c[0]) * (a[1] - c[1]);
  }
  // Each vertex a step of under 45° on from the last, all one way round, once round in all.
  double turned = 0.0;
  for (size_t k = 0; k < ring.size(); ++k) {
    const XY& a = ring[k];
    const XY& b = ring[(k + 1) % ring.size()];
    const double step = std::remainder(
        std::atan2(b[1] - c[1], b[0] - c[0]) - std::atan2(a[1] - c[1], a[0] - c[0]), 2 * M_PI);
    if (std::fabs(step) >= M_PI / 4 || (k > 0 && (step > 0) != (turned > 0))) return std::nullopt;
    turned += step;
  }
  if (std::fabs(std::fabs(turned) - 2 * M_PI) > 1e-6) return std::nullopt;
  const double n = static_cast<double>(ring.size());
  const double regular = n / 2 * hi * hi * std::sin(2 * M_PI / n);
  if (std::fabs(std::fabs(twice_area) / 2 - regular) > 0.01 * regular) return std::nullopt;
  return std::make_pair(c, hi);
}

struct Bounds {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  void Add(const XY& p) {
    x0 = std::min(x0, p[0]);
    y0 = std::min(y0, p[1]);
    x1 = std::max(x1, p[0]);
    y1 = std::max(y1, p[1]);
  }
};

// ----- the source's frame --------------------------------------------------------------------

using TransformPtr =
    std::unique_ptr<OGRCoordinateTransformation, void (*)(OGRCoordinateTransformation*)>;

TransformPtr MakeTransform(const OGRSpatialReference& from, const OGRSpatialReference& to,
                           const std::string& source) {
  OGRCoordinateTransformation* t = OGRCreateCoordinateTransformation(&from, &to);
  if (t == nullptr)
    throw CommandError(source + ": cannot transform its coordinates: " + LastGdalError());
  return TransformPtr(
      t, [](OGRCoordinateTransformation* p) { OGRCoordinateTransformation::DestroyCT(p); });
}

std::string LocalProjection(double lon0, double lat0) {
  char text[200];
  std::snprintf(text, sizeof text,
                "+proj=tmerc +lat_0=%.10f +lon_0=%.10f +k=1 +x_0=0 +y_0=0 +datum=WGS84 +units=m "
                "+no_defs",
                lat0, lon0);
  return text;
}

OGRSpatialReference Srs(const std::string& definition) {
  OGRSpatialReference srs;
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (srs.SetFromUserInput(definition.c_str()) != OGRERR_NONE)
    throw CommandError("cannot read the coordinate system \"" + definition + "\"");
  return srs;
}

// Every coordinate of every item through `move`. Attributes (radius_m, clearance_m) are metres
// already and stay as they are.
template <typename Move>
void MoveAll(std::vector<Item>& items, const Move& move) {
  for (Item& item : items) {
    for (auto& polygon : item.polygons)
      for (Path& ring : polygon)
        for (XY& p : ring) move(p);
    for (XY& p : item.points) move(p);
    for (Path& line : item.lines)
      for (XY& p : line) move(p);
  }
}

void TransformAll(std::vector<Item>& items, OGRCoordinateTransformation& t,
                  const std::string& source) {
  MoveAll(items, [&](XY& p) {
    double x = p[0], y = p[1];
    if (!t.Transform(1, &x, &y) || !std::isfinite(x) || !std::isfinite(y))
      throw CommandError(source + ": the point (" + Number(p[0]) + ", " + Number(p[1]) +
                         ") cannot be transformed to a local frame");
    p = {x, y};
  });
}

void ShiftAndScale(std::vector<Item>& items, const XY& origin, double metres_per_unit) {
  // Divided by the units per metre (1000 for mm: exact), not multiplied by 0.001 (inexact).
  const double per_metre = 1.0 / metres_per_unit;
  MoveAll(items, [&](XY& p) {
    p = {(p[0] - origin[0]) / per_metre, (p[1] - origin[1]) / per_metre};
  });
}

// ----- reading -------------------------------------------------------------------------------

// A numeric attribute; text that is no number (CSV and KML carry numbers as text) is refused,
// not read as 0. `where` names the feature.
std::optional<double> NumberField(const OGRFeature& f, const char* name,
                                  const std::string& where = "") {
  const int i = f.GetFieldIndex(name);
  if (i < 0 || !f.IsFieldSetAndNotNull(i)) return std::nullopt;
  const OGRFieldType type = f.GetFieldDefnRef(i)->GetType();
  if (type == OFTReal || type == OFTInteger || type == OFTInteger64) return f.GetFieldAsDouble(i);
  std::string text = f.GetFieldAsString(i);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v))
    throw CommandError(where + ": " + name + " is \"" + text + "\", not a number");
  return v;
}
std::string TextField(const OGRFeature& f, const char* name) {
  const int i = f.GetFieldIndex(name);
  if (i < 0 || !f.IsFieldSetAndNotNull(i)) return "";
  return f.GetFieldAsString(i);
}

std::map<std::string, Role> ParseLayerRoles(const std::vector<std::string>& pairs) {
  std::map<std::string, Role> roles;
  for (const std::string& pair : pairs) {
    const size_t eq = pair.rfind('=');
    const auto role = eq == std::string::npos ? std::nullopt : RoleOfName(pair.substr(eq + 1));
    if (eq == std::string::npos || eq == 0 || !role)
      throw CommandError("--layer-role " + pair +
                         ": expected LAYER=ROLE, ROLE one of pour, obstacle, blockout, entry, "
                         "exit, none");
    roles[Upper(pair.substr(0, eq))] = *role;
  }
  return roles;
}

// The direction a line leaves its first point in (an arrow's shaft, whatever its head).
double HeadingOf(const Path& line) {
  size_t k = 1;
  while (k + 1 < line.size() && line[k] == line[0]) ++k;
  return std::atan2(line[k][1] - line[0][1], line[k][0] - line[0][0]);
}

// A closed ring as GeoJSON, a point equal to the one before it dropped (flattened arcs repeat
// their end points).
ordered_json RingJson(Path ring, bool outer) {
  double twice_area = 0.0;
  for (size_t k = 0; k < ring.size(); ++k) {
    const XY& a = ring[k];
    const XY& b = ring[(k + 1) % ring.size()];
    twice_area += a[0] * b[1] - b[0] * a[1];
  }
  if ((twice_area > 0) != outer) std::reverse(ring.begin(), ring.end());
  ordered_json out = ordered_json::array();
  for (size_t i = 0; i < ring.size(); ++i)
    if (i == 0 || ring[i] != ring[i - 1]) out.push_back({ring[i][0], ring[i][1]});
  if (out.size() > 1 && ring.back() == ring.front()) out.erase(out.end() - 1);
  out.push_back({ring.front()[0], ring.front()[1]});
  return out;
}

ordered_json PointFeature(const char* role, const std::string& name, const XY& p) {
  return {{"type", "Feature"},
          {"properties", {{"role", role}, {"name", name}}},
          {"geometry", {{"type", "Point"}, {"coordinates", {p[0], p[1]}}}}};
}

std::string DescribeName(const Item& item) {
  if (!item.name.empty()) return item.name;
  return item.layer + (item.id.empty() ? "" : " " + item.id);
}

}  // namespace

bool NeedsImport(const std::string& path) {
  const std::string ext = Extension(path);
  return ext != "geojson" && ext != "json";
}

bool GeoJsonNeedsImport(const std::string& text) {
  const json doc = json::parse(text, nullptr, false);
  if (!doc.is_object() || doc.contains("frame")) return false;
  if (doc.contains("crs")) return true;
  // RFC 7946 GeoJSON is longitude/latitude: a site whose every coordinate lies within their
  // ranges and spans less than 0.05 one way is read as such.
  const auto features = doc.find("features");
  if (features == doc.end() || !features->is_array() || features->empty()) return false;
  Bounds box;
  bool any = false, in_range = true;
  // GeoJSON nests coordinates four deep at most (a MultiPolygon's); deeper is no site, and the
  // walk stops there rather than recurse through whatever a request holds.
  std::function<void(const json&, int)> walk = [&](const json& c, int depth) {
    if (depth > 4) {
      in_range = false;
      return;
    }
    if (c.is_array() && c.size() >= 2 && c[0].is_number() && c[1].is_number()) {
      const double x = c[0].get<double>(), y = c[1].get<double>();
      box.Add({x, y});
      any = true;
      // Longitudes a little past ±180 (a slab across the antimeridian) are still longitudes.
      if (!(std::fabs(x) <= 360.0 && std::fabs(y) <= 90.0)) in_range = false;
      return;
    }
    if (c.is_array())
      for (const json& e : c) walk(e, depth + 1);
  };
  for (const json& f : *features) {
    if (!f.is_object()) return false;
    const auto g = f.find("geometry");
    if (g == f.end() || !g->is_object()) continue;
    const auto c = g->find("coordinates");
    if (c != g->end()) walk(*c, 0);
  }
  // Read as metres, a site narrower than 5 cm one way could not hold the machine; read as
  // degrees, it is at most 5 km (near a pole or across the antimeridian the other way spans
  // many degrees).
  return any && in_range && std::min(box.x1 - box.x0, box.y1 - box.y0) < 0.05;
}

ImportedSite ImportSite(const std::string& path, const ImportOptions& options) {
  InitGdal();
  const std::map<std::string, Role> overrides = ParseLayerRoles(options.layer_roles);
  if (options.origin && options.origin_lonlat)
    throw CommandError("give --origin or --origin-lonlat, not both");
  std::optional<Unit> flag_unit;
  if (!options.units.empty()) {
    flag_unit = UnitNamed(options.units);
    if (!flag_unit)
      throw CommandError("--units " + options.units + ": expected mm, cm, dm, m, in, ft or us-ft");
  }
  const bool is_dxf = Extension(path) == "dxf";
  VSIStatBufL st;
  if (VSIStatL(path.c_str(), &st) != 0) throw CommandError(path + ": cannot open file for reading");
  const bool folder = VSI_ISDIR(st.st_mode);
  {
    std::ifstream in(path, std::ios::binary);
    std::string head(64, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    // GDAL 3.6 reads ASCII DXF only.
    if (!folder && head.rfind("AutoCAD Binary DXF", 0) == 0)
      throw CommandError(path +
                         ": is a binary DXF, which GDAL does not read: save it as ASCII DXF");
    // A site file is planned as it is; only GeoJSON in lon/lat or with a crs is converted.
    const size_t first = head.find_first_not_of(" \t\r\n");
    if (!folder && first != std::string::npos && head[first] == '{') {
      std::ifstream whole(path, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(whole)),
                             std::istreambuf_iterator<char>());
      const json doc = json::parse(text, nullptr, false);
      if (doc.is_object() && doc.value("type", json()) == "FeatureCollection" &&
          !GeoJsonNeedsImport(text))
        throw CommandError(path +
                           ": is a site file in metres already (no crs, not in "
                           "longitude/latitude): plan it as it is");
    }
  }

  // Units first: a DXF's stroking of arcs depends on them.
  std::optional<Unit> unit = flag_unit;
  std::string unit_source = flag_unit ? "--units" : "";
  if (is_dxf && !unit) {
    const int code = DxfInsUnits(path);
    unit = DxfUnit(code);
    if (!unit)
      throw CommandError(path + ": the drawing states no units ($INSUNITS " + std::to_string(code) +
                         (code == 0 ? ", unitless" : ", not supported") +
                         "): give --units mm|cm|dm|m|in|ft|us-ft");
    unit_source = "$INSUNITS " + std::to_string(code);
  }
  // Arcs (DXF bulges, ARC, CIRCLE, curves) are flattened in steps of at most 0.5° and at most
  // 5 m apart, so no chord strays more than 5.5 mm from its arc, whatever its radius:
  // r (1 − cos 0.25°) ≤ 5.5 mm for r ≤ 573 m, and (5 m)² / 8r beyond.
  const double unit_m = unit ? unit->metres : 1.0;
  ScopedConfig step("OGR_ARC_STEPSIZE", "0.5");
  ScopedConfig gap("OGR_ARC_MAX_GAP", Number(5.0 / unit_m));
  ScopedConfig inline_blocks("DXF_INLINE_BLOCKS", "TRUE");
  ScopedConfig merge_blocks("DXF_MERGE_BLOCK_GEOMETRIES", "FALSE");

  CPLErrorReset();
  GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY,
                                            nullptr, nullptr, nullptr));
  if (!ds) {
    const std::string why = LastGdalError();
    throw CommandError(path +
                       (folder ? ": is a folder, not a file, and GDAL reads no site from it"
                               : ": GDAL cannot open it as a site") +
                       (why.empty() ? "" : " (" + why + ")"));
  }

  std::vector<Item> items;
  std::map<std::string, int> ignored;       // layer -> features
  std::map<std::string, int> layers_found;  // layer -> features, as the source spells it
  const std::set<std::string> annotations =
      is_dxf ? DxfAnnotationHandles(path) : std::set<std::string>{};
  const OGRSpatialReference* srs = nullptr;
  OGRSpatialReference srs_copy;
  // Reads one dataset's features into `items`. A DXF is read twice: with its blocks exploded
  // for the areas, and with each INSERT kept as a point for the entry and exit, so an arrow
  // block inserted at the entry gives its rotation as the heading.
  enum class Pass { kAll, kAreas, kEnds };
  auto read = [&](GDALDataset& source, Pass pass) {
    for (OGRLayer* layer : source.GetLayers()) {
      if (pass == Pass::kEnds && std::string(layer->GetName()) == "blocks") continue;
      // A GeoPackage layer without a CRS names a placeholder (its srs_id 0 or -1): none.
      const OGRSpatialReference* layer_srs = layer->GetSpatialRef();
      if (layer_srs && layer_srs->GetName() &&
          std::string(layer_srs->GetName()).rfind("Undefined ", 0) == 0)
        layer_srs = nullptr;
      if (srs == nullptr && layer_srs != nullptr) {
        srs_copy = *layer_srs;
        srs = &srs_copy;
      }
      const std::string layer_name = layer->GetName();
      // Every layer and its features, mapped or not, empty or not, for the messages.
      if (!is_dxf && pass != Pass::kEnds) layers_found.emplace(layer_name, 0);
      for (const auto& feature : *layer) {
        Item item;
        // A DXF's entities are one OGR layer; their own layer is the "Layer" field.
        const std::string cad_layer = TextField(*feature, "Layer");
        item.layer = is_dxf && !cad_layer.empty() ? cad_layer : layer_name;
        if (pass != Pass::kEnds) ++layers_found[item.layer];
        const std::string handle = TextField(*feature, "EntityHandle");
        item.id = !handle.empty() ? handle : "feature " + std::to_string(feature->GetFID());
        item.name = TextField(*feature, "name");
        // Text (labels, grid bubbles' numbers) on any layer is annotation, not a site feature.
        // So are dimensions and leaders (GDAL explodes them into lines and text sharing one
        // handle) and whatever is drawn on a paper-space layout (title block, sheet border).
        // A HATCH carries its pattern's name as text: only a point is text.
        if (is_dxf) {
          const OGRGeometry* g = feature->GetGeometryRef();
          const std::string classes = TextField(*feature, "SubClasses");
          const char* skip = nullptr;
          if (NumberField(*feature, "PaperSpace").value_or(0) != 0)
            skip = " paper space";
          else if (annotations.count(handle) ||
                   classes.find("AcDbDimension") != std::string::npos ||
                   classes.find("Leader") != std::string::npos)
            skip = " dimension";
          else if (!TextField(*feature, "Text").empty() && g &&
                   wkbFlatten(g->getGeometryType()) == wkbPoint)
            skip = " text";
          if (skip) {
            if (pass != Pass::kEnds) ++ignored[item.layer + skip];
            continue;
          }
        }
        const std::string role_attr = TextField(*feature, "role");
        Role role = Role::kNone;
        const auto over = overrides.find(Upper(item.layer));
        if (over != overrides.end()) {
          role = over->second;
        } else if (!role_attr.empty()) {
          const auto r = RoleOfName(role_attr);
          if (!r)
            throw CommandError(path + ": " + item.Where() + ": unknown role \"" + role_attr +
                               "\" (pour, obstacle, blockout, entry, exit)");
          role = *r;
        } else {
          role = DefaultRoleOfLayer(item.layer);
        }
        const bool end = role == Role::kEntry || role == Role::kExit;
        if ((pass == Pass::kAreas && end) || (pass == Pass::kEnds && !end)) continue;
        if (role == Role::kNone) {
          ++ignored[item.layer];
          continue;
        }
        item.role = role;
        // A Shapefile's field names stop at 10 characters: clearance_m and heading_rad arrive as
        // clearance_ and heading_ra.
        item.radius = NumberField(*feature, "radius_m", path + ": " + item.Where());
        item.clearance = NumberField(*feature, "clearance_m", path + ": " + item.Where());
        if (!item.clearance)
          item.clearance = NumberField(*feature, "clearance_", path + ": " + item.Where());
        item.heading_rad = NumberField(*feature, "heading_rad", path + ": " + item.Where());
        if (!item.heading_rad)
          item.heading_rad = NumberField(*feature, "heading_ra", path + ": " + item.Where());
        if (!item.heading_rad) {
          auto deg = NumberField(*feature, "heading_deg", path + ": " + item.Where());
          if (!deg) deg = NumberField(*feature, "heading_de", path + ": " + item.Where());
          if (deg) item.heading_rad = *deg * M_PI / 180.0;
        }
        if (pass == Pass::kEnds && !TextField(*feature, "BlockName").empty()) {
          const auto angle = NumberField(*feature, "BlockAngle");
          if (!item.heading_rad && angle) item.heading_rad = *angle * M_PI / 180.0;
        }
        AddGeometry(feature->GetGeometryRef(), &item, path);
        items.push_back(std::move(item));
      }
    }
  };
  CPLErrorReset();
  read(*ds, is_dxf ? Pass::kAreas : Pass::kAll);
  // A driver that fails part-way (a DXF entity it cannot parse) says so; what it read is not
  // the whole drawing.
  if (CPLGetLastErrorType() == CE_Failure)
    throw CommandError(path + ": GDAL failed while reading it: " + LastGdalError());
  if (is_dxf) {
    ScopedConfig keep_inserts("DXF_INLINE_BLOCKS", "FALSE");
    GDALDatasetUniquePtr ends(GDALDataset::Open(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY,
                                                nullptr, nullptr, nullptr));
    if (!ends) throw CommandError(path + ": GDAL cannot open it again: " + LastGdalError());
    read(*ends, Pass::kEnds);
  }

  // A --layer-role for a layer the source does not have is a slip in its name.
  {
    std::set<std::string> layers;
    std::string found;
    for (const auto& [layer, n] : layers_found) {
      layers.insert(Upper(layer));
      found += (found.empty() ? "" : ", ") + layer;
    }
    for (const auto& [layer, role] : overrides)
      if (!layers.count(layer)) {
        throw CommandError("--layer-role " + layer + "=" + RoleName(role) + ": " + path +
                           " has no layer " + layer + " (layers: " + found + ")");
      }
  }

  // Open polylines where an area is needed are refused, named by layer and entity.
  for (const Item& item : items) {
    if ((item.role == Role::kPour || item.role == Role::kBlockout) && !item.points.empty())
      throw CommandError(path + ": " + item.Where() + ": a point cannot be " +
                         (item.role == Role::kPour ? "the pour" : "a blockout") +
                         " (it is an area)");
    if ((item.role == Role::kPour || item.role == Role::kObstacle ||
         item.role == Role::kBlockout) &&
        !item.lines.empty())
      throw CommandError(path + ": " + item.Where() + ": an open polyline cannot be " +
                         (item.role == Role::kPour       ? "the pour"
                          : item.role == Role::kObstacle ? "an obstacle"
                                                         : "a blockout") +
                         " (close it)");
  }

  // One pour.
  std::vector<const Item*> pours;
  for (const Item& item : items)
    if (item.role == Role::kPour)
      for (size_t k = 0; k < item.polygons.size(); ++k) pours.push_back(&item);
  if (pours.empty()) {
    std::string found;
    for (const auto& [layer, n] : layers_found)
      found += (found.empty() ? "" : ", ") + layer + " (" + std::to_string(n) + ")";
    throw CommandError(path +
                       ": no pour: no feature has role pour nor is on a pour layer (SLAB, "
                       "S-SLAB, POUR, CONC); layers found: " +
                       (found.empty() ? std::string("none") : found) +
                       "; map one with --layer-role LAYER=pour");
  }
  if (pours.size() > 1 && pours[0] == pours[1])
    throw CommandError(path + ": " + pours[0]->Where() + ": the pour is " +
                       std::to_string(pours[0]->polygons.size()) +
                       " separate polygons (one slab per site)");
  if (pours.size() > 1)
    throw CommandError(path + ": two pours: " + pours[0]->Where() + " and " + pours[1]->Where() +
                       " (one slab per site)");

  // The frame.
  SiteFrame frame;
  frame.source = path;
  if (srs) {
    char* wkt = nullptr;
    const char* wkt_options[] = {"FORMAT=WKT2_2019", nullptr};
    if (srs->exportToWkt(&wkt, wkt_options) == OGRERR_NONE && wkt) frame.crs_wkt = wkt;
    CPLFree(wkt);
    // A compound CRS (horizontal + height) is named by its horizontal part, which is the one
    // a plan's coordinates are in.
    const char* key = srs->IsCompound() ? (srs->IsProjected() ? "PROJCS" : "GEOGCS") : nullptr;
    const char* auth = srs->GetAuthorityName(key);
    const char* code = srs->GetAuthorityCode(key);
    if (auth && code) frame.crs_name = std::string(auth) + ":" + code;
  }
  Bounds source_box;
  for (const XY& p : pours[0]->polygons.front().front()) source_box.Add(p);

  if (srs && srs->IsGeographic()) {
    if (flag_unit)
      throw CommandError(path + ": is in degrees (a geographic CRS): --units does not apply");
    frame.geographic = true;
    frame.units = "degree";
    OGRSpatialReference source_srs = *srs;
    source_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    OGRSpatialReference wgs84 = Srs("EPSG:4326");
    // Centre of the pour's box, in lon/lat; longitudes taken relative to the outline's first
    // point, so a slab across the antimeridian (179.9999 and -179.9999) is centred on it, not on
    // the far side of the Earth.
    const Path& outline = pours[0]->polygons.front().front();
    double lo = 0.0, hi = 0.0;
    for (const XY& p : outline) {
      const double d = std::remainder(p[0] - outline[0][0], 360.0);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    XY centre = {std::remainder(outline[0][0] + (lo + hi) / 2, 360.0),
                 (source_box.y0 + source_box.y1) / 2};
    {
      TransformPtr to_lonlat = MakeTransform(source_srs, wgs84, path);
      to_lonlat->Transform(1, &centre[0], &centre[1]);
    }
    frame.projection = LocalProjection(centre[0], centre[1]);
    OGRSpatialReference local = Srs(frame.projection);
    TransformPtr to_local = MakeTransform(source_srs, local, path);
    TransformAll(items, *to_local, path);
    frame.metres_per_unit = 1.0;
    if (options.origin) {
      XY o = *options.origin;
      to_local->Transform(1, &o[0], &o[1]);
      frame.origin = o;
    } else if (options.origin_lonlat) {
      XY o = *options.origin_lonlat;
      TransformPtr from_lonlat = MakeTransform(wgs84, local, path);
      from_lonlat->Transform(1, &o[0], &o[1]);
      frame.origin = o;
    } else {
      Bounds box;
      for (const XY& p : pours[0]->polygons.front().front()) box.Add(p);
      frame.origin = {box.x0, box.y0};
    }
    ShiftAndScale(items, frame.origin, 1.0);
  } else {
    if (srs && (srs->IsProjected() || srs->IsLocal())) {
      if (flag_unit) throw CommandError(path + ": its CRS fixes the units: --units does not apply");
      const char* unit_name = nullptr;
      const double m = srs->GetLinearUnits(&unit_name);
      frame.metres_per_unit = m;
      frame.units = unit_name ? unit_name : Number(m) + " m";
      for (const Unit& u : kUnits)
        if (std::fabs(m - u.metres) <= 1e-12 * u.metres) frame.units = u.name;
      unit_source = "the CRS";
      if (srs->IsProjected()) {
        // A projection's grid is not the ground: ground metres per grid metre at the pour's
        // centre (1.0004 on a UTM central meridian, whose scale factor is 0.9996; 0.5 for Web
        // Mercator at 60° N) make site metres ground metres, measured by PROJ against a
        // transverse Mercator of scale 1 centred there. Where the
        // grid is stretched unequally east and north (not conformal), no one scale does.
        OGRSpatialReference source_srs = *srs;
        source_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        XY c = {(source_box.x0 + source_box.x1) / 2, (source_box.y0 + source_box.y1) / 2};
        XY lonlat = c;
        MakeTransform(source_srs, Srs("EPSG:4326"), path)->Transform(1, &lonlat[0], &lonlat[1]);
        const TransformPtr to_ground =
            MakeTransform(source_srs, Srs(LocalProjection(lonlat[0], lonlat[1])), path);
        const double step = 1.0 / m;  // 1 m of grid
        double x[3] = {c[0], c[0] + step, c[0]}, y[3] = {c[1], c[1], c[1] + step};
        if (!to_ground->Transform(3, x, y))
          throw CommandError(path +
                             ": cannot find its grid's scale at the pour: " + LastGdalError());
        const double kx = std::hypot(x[1] - x[0], y[1] - y[0]);
        const double ky = std::hypot(x[2] - x[0], y[2] - y[0]);
        if (!(kx > 0) || std::fabs(kx - ky) > 1e-4 * kx)
          throw CommandError(path + ": its CRS scales the ground by " + Number(kx) + " east and " +
                             Number(ky) +
                             " north at the pour (not conformal): reproject it to a "
                             "conformal one (UTM, a national grid)");
        frame.grid_scale = (kx + ky) / 2;
        frame.metres_per_unit = m * frame.grid_scale;
      }
    } else {
      if (!unit) {
        // No CRS and no units: metres, unless the coordinates are plainly degrees.
        const bool degrees = std::fabs(source_box.x0) <= 180 && std::fabs(source_box.x1) <= 180 &&
                             std::fabs(source_box.y0) <= 90 && std::fabs(source_box.y1) <= 90 &&
                             source_box.x1 - source_box.x0 < 0.05 &&
                             source_box.y1 - source_box.y0 < 0.05;
        if (degrees)
          throw CommandError(path + ": the pour spans " + Number(source_box.x1 - source_box.x0) +
                             " x " + Number(source_box.y1 - source_box.y0) +
                             " units, like longitude and latitude, but the source states no CRS: "
                             "give it one (a .prj), or --units if those are lengths");
        unit = Unit{"m", 1.0};
        unit_source = "no CRS or units stated: metres";
      }
      frame.metres_per_unit = unit->metres;
      frame.units = unit->name;
    }
    if (options.origin_lonlat) {
      if (!srs)
        throw CommandError(path +
                           ": --origin-lonlat needs a source with a CRS; this one has none "
                           "(give --origin X,Y in its units)");
      OGRSpatialReference source_srs = *srs;
      source_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      XY o = *options.origin_lonlat;
      TransformPtr from_lonlat = MakeTransform(Srs("EPSG:4326"), source_srs, path);
      from_lonlat->Transform(1, &o[0], &o[1]);
      frame.origin = o;
    } else if (options.origin) {
      frame.origin = *options.origin;
    } else {
      frame.origin = {source_box.x0, source_box.y0};
    }
    ShiftAndScale(items, frame.origin, frame.metres_per_unit);
  }
  // The site file.
  const Item& pour = *pours[0];
  std::vector<Path> pour_rings = pour.polygons.front();
  std::vector<std::string> hole_sources(pour_rings.size() - 1,
                                        "a hole of the outline, " + pour.Where());
  int blockouts = 0, round = 0, polygonal = 0;
  std::map<std::string, int> per_layer, blockout_layers;
  ordered_json obstacles = ordered_json::array();
  for (const Item& item : items) {
    if (item.role == Role::kBlockout) {
      for (const auto& polygon : item.polygons) {
        if (polygon.size() > 1)
          throw CommandError(path + ": " + item.Where() +
                             ": a blockout with slab inside it (a hole in the blockout) is not "
                             "a site: pour that island as a site of its own");
        pour_rings.push_back(polygon.front());
        hole_sources.push_back(item.Where());
        ++blockouts;
        ++blockout_layers[item.layer];
      }
    }
    if (item.role != Role::kObstacle) continue;
    for (size_t part = 0; part < item.polygons.size(); ++part) {
      const auto& polygon = item.polygons[part];
      ++per_layer[item.layer];
      // The parts of one feature (a MultiPolygon of columns) are told apart in messages.
      const std::string name =
          DescribeName(item) +
          (item.polygons.size() > 1 ? " part " + std::to_string(part + 1) : "");
      ordered_json props = {{"role", "obstacle"}, {"name", name}};
      if (item.clearance) props["clearance_m"] = *item.clearance;
      const auto circle = polygon.size() == 1 ? AsCircle(polygon.front()) : std::nullopt;
      if (circle) {
        ++round;
        props["radius_m"] = circle->second;
        obstacles.push_back(
            {{"type", "Feature"},
             {"properties", props},
             {"geometry",
              {{"type", "Point"}, {"coordinates", {circle->first[0], circle->first[1]}}}}});
        continue;
      }
      ++polygonal;
      ordered_json rings = ordered_json::array();
      for (size_t r = 0; r < polygon.size(); ++r) rings.push_back(RingJson(polygon[r], r == 0));
      obstacles.push_back({{"type", "Feature"},
                           {"properties", props},
                           {"geometry", {{"type", "Polygon"}, {"coordinates", rings}}}});
    }
    for (const XY& p : item.points) {
      ++per_layer[item.layer];
      if (!item.radius)
        throw CommandError(
            path + ": " + item.Where() +
            ": a point obstacle needs a radius_m attribute (or draw it as a circle)");
      ++round;
      ordered_json props = {{"role", "obstacle"}, {"name", DescribeName(item)}};
      props["radius_m"] = *item.radius;
      if (item.clearance) props["clearance_m"] = *item.clearance;
      obstacles.push_back({{"type", "Feature"},
                           {"properties", props},
                           {"geometry", {{"type", "Point"}, {"coordinates", {p[0], p[1]}}}}});
    }
  }

  ordered_json features = ordered_json::array();
  {
    ordered_json rings = ordered_json::array();
    for (size_t r = 0; r < pour_rings.size(); ++r) rings.push_back(RingJson(pour_rings[r], r == 0));
    features.push_back({{"type", "Feature"},
                        {"properties", {{"role", "pour"}, {"name", DescribeName(pour)}}},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", rings}}}});
  }
  for (const auto& o : obstacles) features.push_back(o);

  // Entry and exit: a point, its heading from an attribute or from a short line drawn from it
  // (a line alone: its start is the point).
  std::vector<std::string> summary;
  for (Role role : {Role::kEntry, Role::kExit}) {
    const Item* found = nullptr;
    std::optional<XY> at, line_start;
    std::optional<double> heading, line_heading;
    for (const Item& item : items) {
      if (item.role != role) continue;
      if (!item.polygons.empty())
        throw CommandError(path + ": " + item.Where() + ": an " + RoleName(role) +
                           " is a point, not an area");
      for (const XY& p : item.points) {
        if (at)
          throw CommandError(path + ": two " + RoleName(role) + " points: " + found->Where() +
                             " and " + item.Where());
        at = p;
        found = &item;
        heading = item.heading_rad;
      }
      for (const Path& line : item.lines) {
        if (line.size() < 2) continue;
        if (line_heading)
          throw CommandError(path + ": " + item.Where() + ": a second " + RoleName(role) +
                             " heading line (one short line from the point along the heading)");
        line_heading = HeadingOf(line);
        line_start = line.front();
        if (!found) found = &item;
      }
    }
    // A heading line is drawn from the point: one elsewhere is a slip, not a heading.
    if (at && line_start && !heading &&
        std::hypot((*line_start)[0] - (*at)[0], (*line_start)[1] - (*at)[1]) > 0.05)
      throw CommandError(
          path + ": " + found->Where() + ": the " + RoleName(role) + " heading line starts " +
          Number(std::hypot((*line_start)[0] - (*at)[0], (*line_start)[1] - (*at)[1])) +
          " m from the " + RoleName(role) + " point; draw it from the point");
    if (!at) at = line_start;
    if (!heading) heading = line_heading;
    if (!at) continue;
    ordered_json f = PointFeature(RoleName(role), DescribeName(*found), *at);
    if (role == Role::kEntry && !heading)
      throw CommandError(path + ": " + found->Where() +
                         ": the entry needs a heading: a heading_rad attribute, or a short line "
                         "on its layer drawn from the point along the heading");
    if (heading) f["properties"]["heading_rad"] = *heading;
    features.push_back(f);
    char line[160];
    std::snprintf(line, sizeof line, "%s: (%.3f, %.3f) m%s", RoleName(role), (*at)[0], (*at)[1],
                  heading ? (", heading " + Number(*heading * 180 / M_PI) + " deg").c_str() : "");
    summary.push_back(std::string(line) + " (" + found->Where() + ")");
  }

  ordered_json frame_json = {{"source", frame.source},
                             {"units", frame.units},
                             {"metres_per_unit", frame.metres_per_unit},
                             {"grid_scale", frame.grid_scale},
                             {"origin", {frame.origin[0], frame.origin[1]}},
                             {"rotation_rad", 0.0}};
  if (frame.geographic) frame_json["projection"] = frame.projection;
  if (!frame.crs_name.empty()) frame_json["crs_name"] = frame.crs_name;
  if (!frame.crs_wkt.empty()) frame_json["crs_wkt"] = frame.crs_wkt;
  // The site's name: a GeoJSON source's own "name", else the file's.
  std::string site_name = Stem(path);
  if (!NeedsImport(path)) {
    std::ifstream in(path, std::ios::binary);
    const json source = json::parse(in, nullptr, false);
    if (source.is_object() && source.contains("name") && source["name"].is_string())
      site_name = source["name"].get<std::string>();
  }
  ordered_json doc = {{"type", "FeatureCollection"},
                      {"name", site_name},
                      {"frame", frame_json},
                      {"features", features}};

  ImportedSite out;
  out.geojson = doc.dump(1) + "\n";
  out.frame = frame;
  out.hole_sources = hole_sources;
  auto by_layer = [](const std::map<std::string, int>& counts) {
    std::string text;
    for (const auto& [layer, n] : counts) text += ", " + layer + " " + std::to_string(n);
    return text;
  };
  const std::string layers = by_layer(per_layer);
  summary.insert(
      summary.begin(),
      {"pour: " + pour.Where() + ", with " + std::to_string(pour_rings.size() - 1) + " hole(s), " +
           std::to_string(blockouts) + " of them blockouts" + by_layer(blockout_layers),
       "obstacles: " + std::to_string(round + polygonal) + " (" + std::to_string(round) +
           " round, " + std::to_string(polygonal) + " polygons)" + layers,
       frame.geographic
           ? std::string("units: degrees (a geographic CRS), projected to metres")
           : "units: " + frame.units + " (" + unit_source + "), " +
                 Number(frame.metres_per_unit / frame.grid_scale) + " m each" +
                 (frame.grid_scale != 1.0 ? ", times the grid's scale at the pour, " +
                                                Number(frame.grid_scale) + ", to ground metres"
                                          : "")});
  if (frame.geographic)
    summary.push_back("frame: " + frame.projection + ", origin (" + Number(frame.origin[0]) + ", " +
                      Number(frame.origin[1]) + ") m in it");
  else
    summary.push_back("frame: " +
                      (!frame.crs_name.empty() ? frame.crs_name
                       : frame.crs_wkt.empty() ? std::string("no CRS")
                                               : std::string("a CRS with no code")) +
                      ", axes kept, origin (" + Number(frame.origin[0]) + ", " +
                      Number(frame.origin[1]) + ") " + frame.units);
  std::string ignored_text;
  for (const auto& [layer, n] : ignored)
    ignored_text += (ignored_text.empty() ? "" : ", ") + layer + " (" + std::to_string(n) + ")";
  if (!ignored_text.empty()) summary.push_back("ignored (no role): " + ignored_text);
  out.summary = summary;
  return out;
}

std::optional<SiteFrame> FrameOf(const std::string& geojson, const std::string& source) {
  const json doc = json::parse(geojson, nullptr, false);
  if (!doc.is_object()) return std::nullopt;
  const auto f = doc.find("frame");
  if (f == doc.end()) return std::nullopt;
  SiteFrame frame;
  try {
    frame.source = f->value("source", std::string());
    frame.units = f->at("units").get<std::string>();
    frame.metres_per_unit = f->at("metres_per_unit").get<double>();
    frame.grid_scale = f->value("grid_scale", 1.0);
    frame.origin = {f->at("origin").at(0).get<double>(), f->at("origin").at(1).get<double>()};
    frame.projection = f->value("projection", std::string());
    frame.geographic = !frame.projection.empty();
    frame.crs_name = f->value("crs_name", std::string());
    frame.crs_wkt = f->value("crs_wkt", std::string());
    if (f->value("rotation_rad", 0.0) != 0.0)
      throw CommandError(source + ": frame.rotation_rad: only 0 (axes kept) is supported");
  } catch (const json::exception& e) {
    throw CommandError(source + ": frame: " + e.what());
  }
  if (!(frame.metres_per_unit > 0) || !std::isfinite(frame.metres_per_unit) ||
      !std::isfinite(frame.origin[0]) || !std::isfinite(frame.origin[1]))
    throw CommandError(source + ": frame: metres_per_unit must be positive and the origin finite");
  return frame;
}

ToSource::ToSource(const SiteFrame& frame) : frame_(frame) {
  if (!frame.geographic) return;
  InitGdal();
  OGRSpatialReference local = Srs(frame.projection);
  // Back to the source's own geographic CRS (OSGB36 lon/lat is not WGS 84's, by some 100 m).
  OGRSpatialReference target = frame.crs_wkt.empty() ? Srs("EPSG:4326") : Srs(frame.crs_wkt);
  transform_ = OGRCreateCoordinateTransformation(&local, &target);
  if (transform_ == nullptr)
    throw CommandError("cannot transform back to longitude/latitude: " + LastGdalError());
}

ToSource::~ToSource() {
  if (transform_)
    OGRCoordinateTransformation::DestroyCT(static_cast<OGRCoordinateTransformation*>(transform_));
}

std::array<double, 2> ToSource::operator()(double x_m, double y_m) const {
  if (!frame_.geographic)
    return {frame_.origin[0] + x_m / frame_.metres_per_unit,
            frame_.origin[1] + y_m / frame_.metres_per_unit};
  double x = frame_.origin[0] + x_m, y = frame_.origin[1] + y_m;
  static_cast<OGRCoordinateTransformation*>(transform_)->Transform(1, &x, &y);
  return {x, y};
}

std::string PlanGeoJsonInSource(const planner::Plan& plan, const SiteFrame& frame) {
  const ToSource to(frame);
  ordered_json features = ordered_json::array();
  for (const planner::TrajectoryRun& run : planner::RunsOf(plan.segments, plan.trajectory)) {
    ordered_json coordinates = ordered_json::array();
    for (size_t j = run.first; j <= run.last; ++j) {
      auto p = to(plan.trajectory[j].state.x_m, plan.trajectory[j].state.y_m);
      // Longitudes run on continuously (180.0001, not -179.9999) so that a path across the
      // antimeridian is drawn across it, not round the Earth.
      if (frame.geographic && !coordinates.empty())
        p[0] = coordinates.back()[0].get<double>() +
               std::remainder(p[0] - coordinates.back()[0].get<double>(), 360.0);
      coordinates.push_back({p[0], p[1]});
    }
    features.push_back(
        {{"type", "Feature"},
         {"properties", {{"pass", run.pass}, {"role", planner::SegmentRoleName(run.role)}}},
         {"geometry", {{"type", "LineString"}, {"coordinates", coordinates}}}});
  }
  ordered_json doc = {{"type", "FeatureCollection"}, {"name", plan.site_name + " path"}};
  // GeoJSON of 2008 named a CRS; RFC 7946 is lon/lat only, and GDAL reads both.
  if (!frame.crs_name.empty() && frame.crs_name != "EPSG:4326") {
    const size_t colon = frame.crs_name.find(':');
    doc["crs"] = {{"type", "name"},
                  {"properties",
                   {{"name", "urn:ogc:def:crs:" + frame.crs_name.substr(0, colon) +
                                 "::" + frame.crs_name.substr(colon + 1)}}}};
  }
  doc["features"] = features;
  return doc.dump() + "\n";
}

std::string PlanDxf(const planner::Plan& plan, const SiteFrame& frame) {
  InitGdal();
  const ToSource to(frame);
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("DXF");
  if (driver == nullptr) throw CommandError("this GDAL has no DXF driver");
  static std::atomic<int> counter{0};
  const std::string mem = "/vsimem/trowel_plan_" + std::to_string(counter++) + ".dxf";
  // GDAL writes the HEADER section from a template (its header.dxf); a copy with the drawing's
  // $INSUNITS (and $MEASUREMENT: 1 metric, 0 imperial) makes readers take the units right.
  int insunits = 0;
  if (frame.units == "in")
    insunits = 1;
  else if (frame.units == "ft")
    insunits = 2;
  else if (frame.units == "us-ft")
    insunits = 21;
  else if (frame.units == "mm")
    insunits = 4;
  else if (frame.units == "cm")
    insunits = 5;
  else if (frame.units == "m")
    insunits = 6;
  else if (frame.units == "dm")
    insunits = 14;
  if (frame.geographic) insunits = 0;  // lon/lat
  const char* template_path = CPLFindFile("GDAL", "header.dxf");
  if (template_path == nullptr)
    throw CommandError("cannot write DXF: GDAL's header.dxf is missing");
  std::string header;
  {
    VSILFILE* f = VSIFOpenL(template_path, "rb");
    if (f == nullptr) throw CommandError(std::string("cannot read ") + template_path);
    char buffer[4096];
    size_t n;
    while ((n = VSIFReadL(buffer, 1, sizeof buffer, f)) > 0) header.append(buffer, n);
    VSIFCloseL(f);
  }
  auto set_variable = [&](const std::string& name, int value) {
    const size_t at = header.find(name + "\n");
    if (at == std::string::npos) return;
    const size_t code_end = header.find('\n', at + name.size() + 1);  // the " 70" line
    const size_t value_end = header.find('\n', code_end + 1);
    if (code_end == std::string::npos || value_end == std::string::npos) return;
    header.replace(code_end + 1, value_end - code_end - 1, std::to_string(value));
  };
  set_variable("$INSUNITS", insunits);
  set_variable("$MEASUREMENT", insunits == 1 || insunits == 2 || insunits == 21 ? 0 : 1);
  const std::string header_path = mem + ".header.dxf";
  {
    VSILFILE* f = VSIFOpenL(header_path.c_str(), "wb");
    VSIFWriteL(header.data(), 1, header.size(), f);
    VSIFCloseL(f);
  }
  const std::string header_option = "HEADER=" + header_path;
  const char* create_options[] = {header_option.c_str(), nullptr};
  {
    GDALDatasetUniquePtr ds(driver->Create(mem.c_str(), 0, 0, 0, GDT_Unknown, create_options));
    if (!ds) throw CommandError("cannot write DXF: " + LastGdalError());
    OGRLayer* layer = ds->CreateLayer("entities", nullptr, wkbUnknown, nullptr);
    if (layer == nullptr) throw CommandError("cannot write DXF: " + LastGdalError());
    auto add = [&](const std::string& cad_layer, OGRGeometry* g) {
      OGRFeature feature(layer->GetLayerDefn());
      feature.SetField("Layer", cad_layer.c_str());
      feature.SetGeometryDirectly(g);
      if (layer->CreateFeature(&feature) != OGRERR_NONE)
        throw CommandError("cannot write DXF: " + LastGdalError());
    };
    for (const planner::TrajectoryRun& run : planner::RunsOf(plan.segments, plan.trajectory)) {
      auto* line = new OGRLineString();
      for (size_t j = run.first; j <= run.last; ++j) {
        const auto p = to(plan.trajectory[j].state.x_m, plan.trajectory[j].state.y_m);
        line->addPoint(p[0], p[1]);
      }
      const std::string role = Upper(planner::SegmentRoleName(run.role));
      add(run.role == planner::SegmentRole::kLift
              ? std::string("TROWEL-LIFT")
              : "TROWEL-PASS" + std::to_string(run.pass + 1) + "-" + role,
          line);
    }
    auto ring_of = [&](const coverage::Ring& ring) {
      auto* r = new OGRLinearRing();
      for (const coverage::Point2& q : ring.points) {
        const auto p = to(q.x_m, q.y_m);
        r->addPoint(p[0], p[1]);
      }
      r->closeRings();
      return r;
    };
    for (const auto& band : plan.coverage.region.edge_bands) {
      auto* polygon = new OGRPolygon();
      polygon->addRingDirectly(ring_of(band.polygon.outer));
      for (const coverage::Ring& hole : band.polygon.holes) polygon->addRingDirectly(ring_of(hole));
      add("TROWEL-EDGE-BAND", polygon);
    }
  }
  vsi_l_offset size = 0;
  GByte* bytes = VSIGetMemFileBuffer(mem.c_str(), &size, TRUE);
  if (bytes == nullptr) throw CommandError("cannot write DXF: no output");
  std::string out(reinterpret_cast<const char*>(bytes), static_cast<size_t>(size));
  CPLFree(bytes);
  VSIUnlink(header_path.c_str());
  return out;
}

}  // namespace trowel::cli
