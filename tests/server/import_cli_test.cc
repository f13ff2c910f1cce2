// Sites from CAD and GIS files through the real `trowel` binary: a structural drawing in
// millimetres far from the origin, a warehouse in longitude/latitude, a site written as a
// Shapefile and as a GeoPackage, and every refusal pinned. The drawings and their truth come
// from tests/data/cad/make_drawings.py; the Shapefile and GeoPackage are written here with GDAL.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "coverage/site.h"
#include "tests/support/refusal.h"
#include "tests/support/run_trowel.h"
#include "tests/support/temp_dir.h"

namespace trowel::server {
namespace {

using nlohmann::json;
using trowel::testing::FileExists;
using trowel::testing::LineCount;
using trowel::testing::ReadFile;
using trowel::testing::RunTrowel;
using trowel::testing::RunTrowelWithin;
using trowel::testing::SourcePath;
using trowel::testing::TempDir;

json ReadJson(const std::string& path) { return json::parse(ReadFile(path)); }

coverage::Site ReadSite(const std::string& path) {
  std::string error;
  auto site = coverage::ReadSiteFile(path, &error);
  EXPECT_TRUE(site) << error;
  return site.value_or(coverage::Site{});
}

coverage::Point2 Centroid(const coverage::Ring& ring) {
  double cx = 0, cy = 0, a = 0;
  const auto& p = ring.points;
  for (size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    const double c = u.x_m * v.y_m - v.x_m * u.y_m;
    a += c;
    cx += (u.x_m + v.x_m) * c;
    cy += (u.y_m + v.y_m) * c;
  }
  return {cx / (3 * a), cy / (3 * a)};
}

// The plan file without its one varying figure.
std::string WithoutPlanningTime(const std::string& plan) {
  std::string out;
  size_t start = 0;
  while (start < plan.size()) {
    const size_t end = plan.find('\n', start);
    const std::string line = plan.substr(start, end == std::string::npos ? end : end - start + 1);
    if (line.find("planning_time_s") == std::string::npos) out += line;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

TEST(ImportCli, ADrawingInMillimetresKeepsItsAreasColumnsAndEntry) {
  TempDir dir;
  const json truth = ReadJson(SourcePath("tests/data/cad/slab_mm.truth.json"));
  const auto run = RunTrowel(
      {"import", SourcePath("tests/data/cad/slab_mm.dxf"), "-o", dir.File("site.geojson")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // It says what it mapped and what it left.
  EXPECT_NE(run.out.find("units: mm ($INSUNITS 4)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("obstacles: 5 (3 round, 2 polygons), S-COLS 5"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("ignored (no role): A-ANNO-TEXT text (2), S-GRID (6)"), std::string::npos)
      << run.out;

  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  EXPECT_NEAR(coverage::Area(site.pour), truth["pour_less_opening_m2"].get<double>(), 0.05);
  ASSERT_EQ(site.pour.holes.size(), 1u);
  EXPECT_NEAR(std::fabs(coverage::SignedArea(site.pour.holes[0])),
              truth["opening_area_m2"].get<double>(), 0.05);
  ASSERT_EQ(static_cast<int>(site.obstacles.size()), truth["column_count"].get<int>());
  int round = 0, square = 0;
  for (const coverage::Obstacle& o : site.obstacles) {
    if (o.is_circle()) {
      const json& c = truth["round_columns"][round++];
      EXPECT_NEAR(o.centre.x_m, c["x_m"].get<double>(), 0.01);
      EXPECT_NEAR(o.centre.y_m, c["y_m"].get<double>(), 0.01);
      const double r = c["radius_m"].get<double>();
      EXPECT_NEAR(M_PI * o.radius_m * o.radius_m, M_PI * r * r, 0.05);
    } else {
      const json& c = truth["square_columns"][square++];
      EXPECT_NEAR(coverage::Area(o.polygon), c["area_m2"].get<double>(), 0.05);
      const coverage::Point2 centre = Centroid(o.polygon.outer);
      EXPECT_NEAR(centre.x_m, c["x_m"].get<double>(), 0.01);
      EXPECT_NEAR(centre.y_m, c["y_m"].get<double>(), 0.01);
    }
  }
  EXPECT_EQ(round, 3);
  EXPECT_EQ(square, 2);
  ASSERT_TRUE(site.entry);
  EXPECT_NEAR(std::hypot(site.entry->x_m - truth["entry"]["x_m"].get<double>(),
                         site.entry->y_m - truth["entry"]["y_m"].get<double>()),
              0.0, 0.01);
  EXPECT_NEAR(site.entry->heading_rad, truth["entry"]["heading_rad"].get<double>(), 1e-9);
  // The frame takes the site back to the drawing.
  const json frame = ReadJson(dir.File("site.geojson"))["frame"];
  EXPECT_EQ(frame["units"], "mm");
  EXPECT_EQ(frame["origin"], truth["origin_mm"]);
}

TEST(ImportCli, ADrawingsPlanPassesTheCheckAndGoesBackAsADxfInItsCoordinates) {
  TempDir dir;
  const std::string drawing = SourcePath("tests/data/cad/slab_mm.dxf");
  const auto plan = RunTrowel({"plan", drawing, "-o", dir.File("plan.json"), "--dxf",
                               dir.File("plan.dxf"), "--geojson", dir.File("path.geojson")});
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  const auto check = RunTrowel({"check", drawing, dir.File("plan.json")});
  EXPECT_EQ(check.exit_code, 0) << check.out;

  const std::string dxf = ReadFile(dir.File("plan.dxf"));
  const size_t units = dxf.find("$INSUNITS");
  ASSERT_NE(units, std::string::npos);
  EXPECT_EQ(std::stoi(dxf.substr(dxf.find('\n', dxf.find('\n', units) + 1))), 4) << "mm";
  GDALAllRegister();
  GDALDatasetUniquePtr ds(GDALDataset::Open(dir.File("plan.dxf").c_str(), GDAL_OF_VECTOR));
  ASSERT_TRUE(ds);
  std::set<std::string> layers;
  OGREnvelope box;
  for (OGRLayer* layer : ds->GetLayers())
    for (const auto& f : *layer) {
      layers.insert(f->GetFieldAsString("Layer"));
      OGREnvelope e;
      f->GetGeometryRef()->getEnvelope(&e);
      box.Merge(e);
    }
  for (const char* expected :
       {"TROWEL-PASS1-LANE", "TROWEL-PASS2-LANE", "TROWEL-PASS1-TURN", "TROWEL-EDGE-BAND"})
    EXPECT_EQ(layers.count(expected), 1u) << expected;
  // In the drawing's millimetres: inside the slab's box, (1250000, 830000) to 30 x 20 m on.
  EXPECT_GE(box.MinX, 1250000.0);
  EXPECT_GE(box.MinY, 830000.0);
  EXPECT_LE(box.MaxX, 1280000.0);
  EXPECT_LE(box.MaxY, 850000.0);
  EXPECT_GT(box.MaxX - box.MinX, 25000.0);
  // The GeoJSON path is in the drawing's coordinates too.
  const json path = ReadJson(dir.File("path.geojson"));
  const auto& first = path["features"][0]["geometry"]["coordinates"][0];
  EXPECT_NEAR(first[0].get<double>(), 1252000.0, 10.0);
  EXPECT_NEAR(first[1].get<double>(), 832000.0, 10.0);
}

bool InsideLonLat(const std::vector<std::array<double, 2>>& ring, double x, double y) {
  bool inside = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if ((ring[i][1] > y) != (ring[j][1] > y) &&
        x < (ring[j][0] - ring[i][0]) * (y - ring[i][1]) / (ring[j][1] - ring[i][1]) + ring[i][0])
      inside = !inside;
  return inside;
}

TEST(ImportCli, ALonLatWarehouseKeepsItsAreaAndColumnsAndItsPathStaysInside) {
  TempDir dir;
  const std::string source = SourcePath("tests/data/gis/warehouse_lonlat.geojson");
  const json truth = ReadJson(SourcePath("tests/data/gis/warehouse_lonlat.truth.json"));
  ASSERT_EQ(RunTrowel({"import", source, "-o", dir.File("site.geojson")}).exit_code, 0);
  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  EXPECT_NEAR(coverage::Area(site.pour), truth["pour_area_m2"].get<double>(), 1.0);
  // Columns where they are, to 2 cm: their distances from each other and from the entry, which
  // no choice of the local frame's origin changes.
  const json& columns = truth["columns_m"];
  ASSERT_EQ(site.obstacles.size(), columns.size());
  ASSERT_TRUE(site.entry);
  const double ex = truth["entry_m"]["x_m"].get<double>(),
               ey = truth["entry_m"]["y_m"].get<double>();
  for (size_t i = 0; i < columns.size(); ++i) {
    const auto& a = site.obstacles[i].centre;
    EXPECT_NEAR(
        std::hypot(a.x_m - site.entry->x_m, a.y_m - site.entry->y_m),
        std::hypot(columns[i]["x_m"].get<double>() - ex, columns[i]["y_m"].get<double>() - ey),
        0.02);
    for (size_t j = 0; j < i; ++j) {
      const auto& b = site.obstacles[j].centre;
      EXPECT_NEAR(std::hypot(a.x_m - b.x_m, a.y_m - b.y_m),
                  std::hypot(columns[i]["x_m"].get<double>() - columns[j]["x_m"].get<double>(),
                             columns[i]["y_m"].get<double>() - columns[j]["y_m"].get<double>()),
                  0.02);
    }
  }
  // The local frame's axes are east and north: the entry's heading carries over.
  EXPECT_NEAR(site.entry->heading_rad, truth["entry_m"]["heading_rad"].get<double>(), 1e-9);

  // Planned straight from the lon/lat file, the path comes back in lon/lat, inside the outline.
  const auto plan = RunTrowel(
      {"plan", source, "-o", dir.File("plan.json"), "--geojson", dir.File("path.geojson")});
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  std::vector<std::array<double, 2>> outline;
  const json source_json = ReadJson(source);
  for (const json& f : source_json["features"])
    if (f["properties"]["role"] == "pour")
      for (const json& p : f["geometry"]["coordinates"][0])
        outline.push_back({p[0].get<double>(), p[1].get<double>()});
  const json path = ReadJson(dir.File("path.geojson"));
  EXPECT_EQ(path.count("crs"), 0u) << "RFC 7946: lon/lat, no crs";
  size_t points = 0, outside = 0;
  for (const json& f : path["features"])
    for (const json& p : f["geometry"]["coordinates"]) {
      ++points;
      if (!InsideLonLat(outline, p[0].get<double>(), p[1].get<double>())) ++outside;
    }
  EXPECT_GT(points, 1000u);
  EXPECT_EQ(outside, 0u);
}

// A site of the project's dialect, its pour's box from (0, 0), features in the order an import
// writes them (pour, polygon obstacles, round obstacles, entry, exit).
constexpr const char* kDeck = R"({"type": "FeatureCollection", "name": "deck", "features": [
 {"type": "Feature", "properties": {"role": "pour", "name": "slab"}, "geometry": {"type": "Polygon",
  "coordinates": [[[0, 0], [24, 0], [24, 16], [0, 16], [0, 0]],
                  [[15, 10], [15, 12.5], [18, 12.5], [18, 10], [15, 10]]]}},
 {"type": "Feature", "properties": {"role": "obstacle", "name": "pit"}, "geometry": {"type": "Polygon",
  "coordinates": [[[6, 10], [7, 10], [7, 11], [6, 11], [6, 10]]]}},
 {"type": "Feature", "properties": {"role": "obstacle", "name": "C1", "radius_m": 0.25},
  "geometry": {"type": "Point", "coordinates": [8, 5]}},
 {"type": "Feature", "properties": {"role": "obstacle", "name": "C2", "radius_m": 0.25},
  "geometry": {"type": "Point", "coordinates": [16, 5]}},
 {"type": "Feature", "properties": {"role": "entry", "name": "set-down", "heading_rad": 0},
  "geometry": {"type": "Point", "coordinates": [2, 2]}}
]})";

// A number in as many digits as give it back exactly.
std::string Exact(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// A site file's features written with GDAL, with no CRS, into `path` by `driver`: one layer of
// areas and one of points (a Shapefile layer holds one kind of geometry), the properties as
// fields.
void WriteSite(const std::string& driver_name, const std::string& path, const json& site) {
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName(driver_name.c_str());
  ASSERT_NE(driver, nullptr);
  GDALDatasetUniquePtr out(driver->Create(path.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  ASSERT_TRUE(out);
  OGRLayer* areas = out->CreateLayer("areas", nullptr, wkbPolygon, nullptr);
  OGRLayer* points = out->CreateLayer("points", nullptr, wkbPoint, nullptr);
  for (OGRLayer* layer : {areas, points}) {
    OGRFieldDefn role("role", OFTString), name("name", OFTString);
    OGRFieldDefn radius("radius_m", OFTReal), heading("heading_rad", OFTReal);
    OGRFieldDefn clearance("clearance_m", OFTReal);
    layer->CreateField(&role);
    layer->CreateField(&name);
    layer->CreateField(&radius);
    layer->CreateField(&heading);
    layer->CreateField(&clearance);
  }
  for (const json& f : site["features"]) {
    const bool area = f["geometry"]["type"] == "Polygon";
    OGRLayer* layer = area ? areas : points;
    OGRFeature feature(layer->GetLayerDefn());
    // By index: the Shapefile driver cuts heading_rad to heading_ra.
    const json& props = f["properties"];
    feature.SetField(0, props["role"].get<std::string>().c_str());
    if (props.contains("name")) feature.SetField(1, props["name"].get<std::string>().c_str());
    if (props.contains("radius_m")) feature.SetField(2, props["radius_m"].get<double>());
    if (props.contains("heading_rad")) feature.SetField(3, props["heading_rad"].get<double>());
    if (props.contains("clearance_m")) feature.SetField(4, props["clearance_m"].get<double>());
    OGRGeometry* geometry = nullptr;
    OGRGeometryFactory::createFromWkt(
        [&] {
          const json& c = f["geometry"]["coordinates"];
          auto ring = [](const json& r) {
            std::string text = "(";
            for (size_t i = 0; i < r.size(); ++i)
              text += (i ? ", " : "") + Exact(r[i][0].get<double>()) + " " +
                      Exact(r[i][1].get<double>());
            return text + ")";
          };
          if (!area)
            return "POINT (" + Exact(c[0].get<double>()) + " " + Exact(c[1].get<double>()) + ")";
          std::string text = "POLYGON (";
          for (size_t i = 0; i < c.size(); ++i) text += (i ? ", " : "") + ring(c[i]);
          return text + ")";
        }()
            .c_str(),
        nullptr, &geometry);
    ASSERT_NE(geometry, nullptr);
    feature.SetGeometryDirectly(geometry);
    ASSERT_EQ(layer->CreateFeature(&feature), OGRERR_NONE);
  }
}

TEST(ImportCli, AShapefileAndAGeoPackageOfASitePlanAsItsGeoJson) {
  TempDir dir;
  const std::string geojson = dir.Write("deck.geojson", kDeck);
  const json deck = json::parse(kDeck);
  WriteSite("ESRI Shapefile", dir.File("deck"), deck);  // a folder: deck/areas.shp, points.shp
  WriteSite("GPKG", dir.File("deck.gpkg"), deck);
  std::string reference;
  for (const std::string& source : {geojson, dir.File("deck"), dir.File("deck.gpkg")}) {
    const std::string out = dir.File("plan_" + std::to_string(reference.empty()) +
                                     std::to_string(source.size()) + ".json");
    const auto run = RunTrowel({"plan", source, "-o", out});
    ASSERT_EQ(run.exit_code, 0) << source << "\n" << run.out << run.err;
    const std::string plan = WithoutPlanningTime(ReadFile(out));
    if (reference.empty())
      reference = plan;
    else
      EXPECT_TRUE(plan == reference) << source << " plans otherwise than its GeoJSON";
  }
}

bool SameRing(const coverage::Ring& a, const coverage::Ring& b) {
  if (a.points.size() != b.points.size()) return false;
  for (size_t i = 0; i < a.points.size(); ++i)
    if (a.points[i].x_m != b.points[i].x_m || a.points[i].y_m != b.points[i].y_m) return false;
  return true;
}
bool SamePolygon(const coverage::PolygonWithHoles& a, const coverage::PolygonWithHoles& b) {
  if (!SameRing(a.outer, b.outer) || a.holes.size() != b.holes.size()) return false;
  for (size_t i = 0; i < a.holes.size(); ++i)
    if (!SameRing(a.holes[i], b.holes[i])) return false;
  return true;
}

// Every site of the corpus (real outlines and seeded random sites: holes, columns with
// clearances, entries), written to a GeoPackage and imported at the same origin, is the same
// site, coordinate for coordinate.
TEST(ImportCli, EveryCorpusSiteComesBackFromAGeoPackageExactly) {
  TempDir dir;
  int sites = 0;
  for (const char* folder : {"tests/data/real", "tests/data/random"}) {
    for (const char* name : {"eth_cleaning_polygon",
                             "eth_epfl",
                             "eth_example_l",
                             "eth_iros",
                             "eth_non_convex",
                             "eth_piombino_diamond",
                             "f2c_ee_field_130",
                             "f2c_nl_field_188",
                             "osm_abs_cbn_studios",
                             "osm_alta_east_courtyard",
                             "osm_atlanta_motel",
                             "osm_commercial_narrow",
                             "osm_industrial_atlanta",
                             "osm_kaiser_garage_oakland",
                             "osm_marta_station",
                             "osm_old_tech_high",
                             "osm_parking_deck_atlanta",
                             "osm_parking_deck_columns",
                             "osm_university_hall_budapest",
                             "osm_warehouse_atlanta",
                             "random_01_bays",
                             "random_02_nubs",
                             "random_03_slanted",
                             "random_04_columns",
                             "random_05_mixed",
                             "random_06_hole_columns",
                             "random_07_narrow",
                             "random_08_small"}) {
      const std::string path = SourcePath(std::string(folder) + "/" + name + ".geojson");
      if (!FileExists(path)) continue;
      SCOPED_TRACE(path);
      const json site = ReadJson(path);
      const std::string gpkg = dir.File(name + std::string(".gpkg"));
      WriteSite("GPKG", gpkg, site);
      const auto run = RunTrowel(
          {"import", gpkg, "--origin", "0,0", "-o", dir.File(name + std::string(".geojson"))});
      ASSERT_EQ(run.exit_code, 0) << run.err;
      const coverage::Site original = ReadSite(path);
      const coverage::Site imported = ReadSite(dir.File(name + std::string(".geojson")));
      EXPECT_TRUE(SamePolygon(original.pour, imported.pour));
      ASSERT_EQ(original.obstacles.size(), imported.obstacles.size());
      // Polygons first, then circles, each in file order.
      std::vector<const coverage::Obstacle*> expected;
      for (bool circles : {false, true})
        for (const coverage::Obstacle& o : original.obstacles)
          if (o.is_circle() == circles) expected.push_back(&o);
      for (size_t k = 0; k < expected.size(); ++k) {
        const coverage::Obstacle& a = *expected[k];
        const coverage::Obstacle& b = imported.obstacles[k];
        EXPECT_EQ(a.is_circle(), b.is_circle()) << k;
        EXPECT_EQ(a.radius_m, b.radius_m) << k;
        EXPECT_EQ(a.clearance_m, b.clearance_m) << k;
        EXPECT_EQ(a.centre.x_m, b.centre.x_m) << k;
        EXPECT_EQ(a.centre.y_m, b.centre.y_m) << k;
        if (!a.is_circle()) {
          EXPECT_TRUE(SamePolygon(a.polygon, b.polygon)) << k;
        }
      }
      ASSERT_EQ(original.entry.has_value(), imported.entry.has_value());
      if (original.entry) {
        EXPECT_EQ(original.entry->x_m, imported.entry->x_m);
        EXPECT_EQ(original.entry->y_m, imported.entry->y_m);
        EXPECT_EQ(original.entry->heading_rad, imported.entry->heading_rad);
      }
      EXPECT_EQ(original.exit.has_value(), imported.exit.has_value());
      ++sites;
    }
  }
  EXPECT_EQ(sites, 28);
}

// A refusal (tests/support/refusal.h); GDAL opens some sources slowly under the sanitizers.
void ExpectRefused(const TempDir& dir, const std::vector<std::string>& args,
                   const std::string& message) {
  trowel::testing::ExpectRefused(dir, args, message, 20.0);
}

TEST(ImportCli, EveryBadSourceIsRefusedNamingTheItem) {
  TempDir dir, inputs;
  auto cad = [](const char* name) { return SourcePath(std::string("tests/data/cad/") + name); };
  const std::string out = dir.File("site.geojson");
  for (const char* command : {"import", "plan"}) {
    const std::string c = command;
    auto refused = [&](const std::string& source, const std::string& message) {
      ExpectRefused(dir, {c, source, "-o", c == "plan" ? dir.File("plan.json") : out}, message);
    };
    refused(cad("open_pour.dxf"),
            "open_pour.dxf: layer S-SLAB, entity 30: an open polyline cannot be the pour (close "
            "it)");
    refused(cad("open_column.dxf"),
            "open_column.dxf: layer S-COLS, entity 32: an open polyline cannot be an obstacle");
    refused(cad("two_pours.dxf"),
            "two_pours.dxf: two pours: layer S-SLAB, entity 30 and layer S-SLAB, entity 31");
    refused(cad("no_pour.dxf"),
            "no_pour.dxf: no pour: no feature has role pour nor is on a pour layer (SLAB, "
            "S-SLAB, POUR, CONC); layers found: A-ANNO-TEXT (1), A-WALL (1)");
    refused(cad("no_units.dxf"),
            "no_units.dxf: the drawing states no units ($INSUNITS 0, unitless): give --units");
    refused(cad("make_drawings.py"), "make_drawings.py: GDAL cannot open it as a site");
    refused(dir.File("missing.dxf"), "missing.dxf: cannot open file for reading");
  }
  // A survey in degrees with no CRS: a Shapefile without its .prj.
  const std::string lonlat = inputs.Write(
      "lonlat.geojson",
      R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": "pour"},)"
      R"( "geometry": {"type": "Polygon", "coordinates": [[[8.54, 47.37], [8.5408, 47.37],)"
      R"( [8.5408, 47.3705], [8.54, 47.3705], [8.54, 47.37]]]}}]})");
  {
    GDALAllRegister();
    GDALDatasetUniquePtr in(GDALDataset::Open(lonlat.c_str(), GDAL_OF_VECTOR));
    ASSERT_TRUE(in);
    GDALDriver* shp = GetGDALDriverManager()->GetDriverByName("ESRI Shapefile");
    GDALDatasetUniquePtr out_ds(
        shp->Create(inputs.File("survey.shp").c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    ASSERT_TRUE(out_ds);
    OGRLayer* layer = out_ds->CreateLayer("survey", nullptr, wkbPolygon, nullptr);
    OGRFieldDefn role("role", OFTString);
    layer->CreateField(&role);
    for (const auto& f : *in->GetLayer(0)) {
      OGRFeature g(layer->GetLayerDefn());
      g.SetField("role", "pour");
      g.SetGeometry(f->GetGeometryRef());
      ASSERT_EQ(layer->CreateFeature(&g), OGRERR_NONE);
    }
  }
  ExpectRefused(dir, {"import", inputs.File("survey.shp"), "-o", out},
                "survey.shp: the pour spans 0.0008 x 0.0005 units, like longitude and latitude, "
                "but the source states no CRS");
  // Flags that only a CAD or GIS source takes, given for a site file in metres.
  ExpectRefused(
      dir,
      {"plan", SourcePath("maps/rectangle.geojson"), "--units", "mm", "-o", dir.File("plan.json")},
      "rectangle.geojson: is a site file in metres already; --layer-role, --units");
  ExpectRefused(dir, {"import", cad("slab_mm.dxf"), "--units", "furlong", "-o", out},
                "--units furlong: expected mm, cm, dm, m, in, ft or us-ft");
  ExpectRefused(dir, {"import", cad("slab_mm.dxf"), "--layer-role", "S-COLS", "-o", out},
                "--layer-role S-COLS: expected LAYER=ROLE");
  ExpectRefused(dir, {"import", cad("slab_mm.dxf"), "--origin", "1,2,3", "-o", out},
                "--origin 1,2,3: expected two numbers, X,Y");
  ExpectRefused(
      dir, {"import", cad("opening_across_edge.dxf"), "-o", out},
      "feature 0 (\"SLAB 31\"): ring 1 (hole 1) crosses or touches the outer ring; hole 1 "
      "is layer OPENING, entity 32");
  ExpectRefused(dir, {"import", cad("entry_line_far.dxf"), "-o", out},
                "entry_line_far.dxf: layer ENTRY, entity 32: the entry heading line starts "
                "9.433981132 m from the entry point; draw it from the point");
  ExpectRefused(dir, {"import", SourcePath("maps/rectangle.geojson"), "-o", out},
                "rectangle.geojson: is a site file in metres already (no crs, not in "
                "longitude/latitude): plan it as it is");
  ExpectRefused(dir, {"import", cad("slab_mm.dxf"), "--layer-role", "S-COLUMNS=none", "-o", out},
                "--layer-role S-COLUMNS=none: ");
  {
    // A binary DXF: GDAL reads ASCII DXF only.
    const std::string binary = inputs.Write(
        "binary.dxf", std::string("AutoCAD Binary DXF\r\n\x1a", 21) + std::string(10, '\0'));
    ExpectRefused(dir, {"import", binary, "-o", out},
                  "binary.dxf: is a binary DXF, which GDAL does not read: save it as ASCII DXF");
  }
  ExpectRefused(dir,
                {"plan", SourcePath("tests/data/gis/warehouse_lonlat.geojson"), "-o",
                 dir.File("plan.json"), "--dxf", dir.File("plan.dxf")},
                "is in longitude/latitude, which has no drawing units: --dxf is for CAD");
  // A --dxf output needs a drawing to go back to.
  ExpectRefused(dir,
                {"plan", SourcePath("maps/rectangle.geojson"), "-o", dir.File("plan.json"), "--dxf",
                 dir.File("plan.dxf")},
                "has no frame of a drawing to write back to");
}

TEST(ImportCli, AnEntryDrawnAsARotatedBlockIsSetDownAlongTheRotation) {
  TempDir dir;
  const auto run = RunTrowel(
      {"import", SourcePath("tests/data/cad/entry_block.dxf"), "-o", dir.File("site.geojson")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  ASSERT_TRUE(site.entry);
  // The arrow's insert point (250, 200) cm, its rotation 90 degrees; its lines are no heading.
  EXPECT_DOUBLE_EQ(site.entry->x_m, 2.5);
  EXPECT_DOUBLE_EQ(site.entry->y_m, 2.0);
  EXPECT_NEAR(site.entry->heading_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(coverage::Area(site.pour), 108.0, 1e-9);
}

// A slab drawn as a hatch, with a dimension on its layer and a sheet border in paper space on
// it too: the hatch is the pour with its hole, the rest is not the site.
TEST(ImportCli, AHatchIsAPourAndDimensionsAndPaperSpaceAreNot) {
  TempDir dir;
  const auto run = RunTrowel(
      {"import", SourcePath("tests/data/cad/hatch_in.dxf"), "-o", dir.File("site.geojson")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("SLAB dimension (7), SLAB paper space (1)"), std::string::npos) << run.out;
  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  const double inch2 = 0.0254 * 0.0254;
  EXPECT_NEAR(coverage::Area(site.pour), (480.0 * 300.0 - 36.0 * 24.0) * inch2, 1e-9);
  ASSERT_EQ(site.pour.holes.size(), 1u);
  ASSERT_TRUE(site.entry);
  EXPECT_NEAR(site.entry->heading_rad, M_PI / 2, 1e-12);
}

TEST(ImportCli, UsSurveyFeetGoInAndComeBackOut) {
  TempDir dir;
  const std::string drawing = SourcePath("tests/data/cad/us_survey_ft.dxf");
  ASSERT_EQ(RunTrowel({"import", drawing, "-o", dir.File("site.geojson")}).exit_code, 0);
  const double ft = 1200.0 / 3937.0;
  EXPECT_NEAR(coverage::Area(ReadSite(dir.File("site.geojson")).pour), 50.0 * 30.0 * ft * ft, 1e-9);
  const auto plan =
      RunTrowel({"plan", drawing, "-o", dir.File("plan.json"), "--dxf", dir.File("plan.dxf")});
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  const std::string dxf = ReadFile(dir.File("plan.dxf"));
  const size_t units = dxf.find("$INSUNITS");
  ASSERT_NE(units, std::string::npos);
  EXPECT_EQ(std::stoi(dxf.substr(dxf.find('\n', dxf.find('\n', units) + 1))), 21);
}

// Longitude/latitude wherever it is: at 0°, 0°, at 85° N and across the antimeridian, read as
// degrees by `coverage` as by `import`, the slab 20 x 15 m with east along +x.
TEST(ImportCli, LonLatSitesAnywhereOnEarthAreReadAsDegrees) {
  TempDir dir;
  struct Place {
    const char* name;
    double lon, lat;
  };
  for (const Place& place : {Place{"null_island", 0.0, 0.0}, Place{"far_north", 10.0, 85.0},
                             Place{"antimeridian", 179.99995, -17.0}}) {
    SCOPED_TRACE(place.name);
    // 20 x 15 m from (lon, lat) east and north, by the local radii of the WGS 84 ellipsoid.
    const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
    const double phi = place.lat * M_PI / 180, w = 1 - e2 * std::sin(phi) * std::sin(phi);
    const double n = a / std::sqrt(w), m = a * (1 - e2) / (w * std::sqrt(w));
    auto at = [&](double x, double y) {
      double lon = place.lon + x / (n * std::cos(phi)) * 180 / M_PI;
      if (lon > 180) lon -= 360;
      return "[" + Exact(lon) + ", " + Exact(place.lat + y / m * 180 / M_PI) + "]";
    };
    const std::string name = place.name;
    const std::string site = dir.Write(
        name + ".geojson",
        R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": )"
        R"("pour"}, "geometry": {"type": "Polygon", "coordinates": [[)" +
            at(0, 0) + ", " + at(20, 0) + ", " + at(20, 15) + ", " + at(0, 15) + ", " + at(0, 0) +
            R"(]]}}, {"type": "Feature", "properties": {"role": "entry", "heading_rad": 0}, )"
            R"("geometry": {"type": "Point", "coordinates": )" +
            at(2, 2) + "}}]}");
    const auto run = RunTrowel({"coverage", site, "-o", dir.File(name + ".out.json")});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    ASSERT_EQ(RunTrowel({"import", site, "-o", dir.File(name + ".site.json")}).exit_code, 0);
    const coverage::Site s = ReadSite(dir.File(name + ".site.json"));
    EXPECT_NEAR(coverage::Area(s.pour), 300.0, 0.5);
    const coverage::Box2 box = coverage::Bounds(s.pour.outer);
    EXPECT_NEAR(box.max_x_m - box.min_x_m, 20.0, 0.02);
    EXPECT_NEAR(box.max_y_m - box.min_y_m, 15.0, 0.02);
    ASSERT_TRUE(s.entry);
    EXPECT_NEAR(s.entry->x_m, 2.0, 0.02);
    EXPECT_NEAR(s.entry->y_m, 2.0, 0.02);
  }
}

// Inches far from the origin, lower-case layers, an old-style POLYLINE with a convex and a
// concave arc, one column block inserted at three scales: the site exact, and a plan that
// covers both passes (its first pass used to end micrometres outside where the machine's centre
// may go, and the second found no route from there) and passes the check.
TEST(ImportCli, AnInchDrawingWithArcsAndScaledBlocksPlansBothPasses) {
  TempDir dir;
  const std::string drawing = SourcePath("tests/data/cad/inch_full.dxf");
  const json truth = ReadJson(SourcePath("tests/data/cad/inch_full.truth.json"));
  ASSERT_EQ(RunTrowel({"import", drawing, "-o", dir.File("site.geojson")}).exit_code, 0);
  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  EXPECT_NEAR(coverage::Area(site.pour), truth["pour_less_opening_m2"].get<double>(), 0.05);
  ASSERT_EQ(site.obstacles.size(), truth["round_columns"].size());
  for (size_t k = 0; k < site.obstacles.size(); ++k) {
    const json& c = truth["round_columns"][k];
    EXPECT_NEAR(site.obstacles[k].centre.x_m, c["x_m"].get<double>(), 1e-6);
    EXPECT_NEAR(site.obstacles[k].centre.y_m, c["y_m"].get<double>(), 1e-6);
    EXPECT_NEAR(site.obstacles[k].radius_m, c["radius_m"].get<double>(), 1e-6);
  }
  ASSERT_TRUE(site.entry && site.exit);
  EXPECT_NEAR(site.entry->x_m, truth["entry"]["x_m"].get<double>(), 1e-9);
  EXPECT_NEAR(site.entry->heading_rad, truth["entry"]["heading_rad"].get<double>(), 1e-12);
  EXPECT_NEAR(site.exit->x_m, truth["exit"]["x_m"].get<double>(), 1e-9);
  const auto plan = RunTrowel({"plan", drawing, "-o", dir.File("plan.json")});
  EXPECT_EQ(plan.exit_code, 0) << plan.out;
  EXPECT_EQ(RunTrowel({"check", drawing, dir.File("plan.json")}).exit_code, 0);
}

// The lon/lat warehouse reprojected to UTM zone 32 by GDAL: there a grid metre is 1.00038
// ground metres (the projection's scale factor is 0.99962), and the site, in ground metres,
// keeps its 2400 m² (the grid's own figure is 2398.2 m²). Web Mercator, which is not conformal on
// the ellipsoid, is refused.
TEST(ImportCli, AProjectedGridIsScaledToTheGround) {
  TempDir dir;
  GDALAllRegister();
  const std::string source = SourcePath("tests/data/gis/warehouse_lonlat.geojson");
  for (const char* crs : {"EPSG:32632", "EPSG:3857"}) {
    SCOPED_TRACE(crs);
    OGRSpatialReference from, to;
    from.SetWellKnownGeogCS("WGS84");
    from.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    ASSERT_EQ(to.SetFromUserInput(crs), OGRERR_NONE);
    to.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&from, &to));
    ASSERT_TRUE(t);
    json site = ReadJson(source);
    std::function<void(json&)> project = [&](json& c) {
      if (c.is_array() && c.size() == 2 && c[0].is_number()) {
        double x = c[0].get<double>(), y = c[1].get<double>();
        ASSERT_TRUE(t->Transform(1, &x, &y));
        c = {x, y};
        return;
      }
      for (json& e : c) project(e);
    };
    for (json& f : site["features"]) project(f["geometry"]["coordinates"]);
    const std::string gpkg = dir.File(std::string(crs).substr(5) + ".gpkg");
    {
      GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GPKG");
      GDALDatasetUniquePtr out(driver->Create(gpkg.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
      ASSERT_TRUE(out);
      OGRLayer* layer = out->CreateLayer("site", &to, wkbUnknown, nullptr);
      for (const char* field : {"role", "name"}) {
        OGRFieldDefn d(field, OFTString);
        layer->CreateField(&d);
      }
      for (const char* field : {"radius_m", "heading_rad"}) {
        OGRFieldDefn d(field, OFTReal);
        layer->CreateField(&d);
      }
      for (const json& f : site["features"]) {
        OGRFeature feature(layer->GetLayerDefn());
        const json& p = f["properties"];
        feature.SetField("role", p["role"].get<std::string>().c_str());
        feature.SetField("name", p["name"].get<std::string>().c_str());
        if (p.contains("radius_m")) feature.SetField("radius_m", p["radius_m"].get<double>());
        if (p.contains("heading_rad"))
          feature.SetField("heading_rad", p["heading_rad"].get<double>());
        OGRGeometry* g = OGRGeometryFactory::createFromGeoJson(f["geometry"].dump().c_str());
        ASSERT_NE(g, nullptr);
        feature.SetGeometryDirectly(g);
        ASSERT_EQ(layer->CreateFeature(&feature), OGRERR_NONE);
      }
    }
    const auto run = RunTrowel({"import", gpkg, "-o", dir.File("site.geojson")});
    if (std::string(crs) == "EPSG:3857") {
      EXPECT_EQ(run.exit_code, 1);
      EXPECT_NE(run.err.find("(not conformal): reproject it"), std::string::npos) << run.err;
      continue;
    }
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find("times the grid's scale at the pour, 1.00038"), std::string::npos)
        << run.out;
    EXPECT_NEAR(coverage::Area(ReadSite(dir.File("site.geojson")).pour), 2400.0, 0.05);
  }
}

// Numbers carried as text (CSV, KML) are numbers or refused: "north" is no heading.
TEST(ImportCli, AnAttributeThatIsNoNumberIsRefused) {
  TempDir dir, inputs;
  const std::string csv = inputs.Write("site.csv",
                                       "WKT,role,name,heading_rad\n"
                                       "\"POLYGON ((0 0,12 0,12 9,0 9,0 0))\",pour,slab,\n"
                                       "\"POINT (2 2)\",entry,set-down,north\n");
  ExpectRefused(dir, {"import", csv, "-o", dir.File("site.geojson")},
                "site.csv: layer site, entity feature 2 (\"set-down\"): heading_rad is \"north\", "
                "not a number");
}

TEST(ImportCli, LayerRolesOverrideTheDefaults) {
  TempDir dir;
  // The columns mapped to nothing, the opening made an obstacle.
  const auto run =
      RunTrowel({"import", SourcePath("tests/data/cad/slab_mm.dxf"), "--layer-role", "s-cols=none",
                 "--layer-role", "A-FLOR-OPNG=obstacle", "-o", dir.File("site.geojson")});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const coverage::Site site = ReadSite(dir.File("site.geojson"));
  EXPECT_EQ(site.obstacles.size(), 1u);
  EXPECT_TRUE(site.pour.holes.empty());
  EXPECT_NE(run.out.find("S-COLS (5)"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace trowel::server
