// Sites from CAD and GIS files, read with GDAL/OGR, and the way back to their coordinates.
//
// A drawing or survey (DXF, Shapefile, GeoPackage, KML, GeoJSON in longitude/latitude, anything
// OGR opens) becomes a site file of docs/formats.md: each feature's role comes from its `role`
// attribute or else from its layer's name, coordinates go to metres in a local frame, and the
// frame is recorded in the site file (`frame`) so the plan can be written back over the drawing.
// docs/import.md states the rules; every fault is refused with one line naming the layer and the
// entity, never repaired.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "planner/plan.h"

namespace trowel::cli {

// How site coordinates (metres, x east, y north) relate to the source's.
//   CAD or projected source: source = origin + site / metres_per_unit (axes kept).
//   Geographic source: (lon, lat) = inverse of `projection` at (origin + site), the projection a
//   transverse Mercator of scale 1 centred on the pour, so its grid is the ground within a few
//   parts in 10^11 across a 1 km site.
struct SiteFrame {
  std::string source;       // the file it came from, as given
  std::string crs_wkt;      // the source's CRS as WKT; empty for a drawing with none
  std::string crs_name;     // e.g. "EPSG:32632", or empty
  bool geographic = false;  // the source is in degrees
  std::string projection;   // geographic only: the PROJ string of the local frame
  std::string units;        // of the source coordinates: mm, cm, dm, m, in, ft, us-ft, degree
  // Ground metres per source unit: the unit's length times, for a projected CRS, the ground
  // metres per grid metre at the pour (grid_scale: the inverse of the projection's scale
  // factor there), so that site metres are metres on the slab.
  double metres_per_unit = 1.0;
  double grid_scale = 1.0;
  std::array<double, 2> origin = {0.0, 0.0};  // in source units (projection metres if geographic)
};

struct ImportOptions {
  std::vector<std::string> layer_roles;                // "LAYER=ROLE", overriding the defaults
  std::string units;                                   // empty: the source's own
  std::optional<std::array<double, 2>> origin;         // in the source's units
  std::optional<std::array<double, 2>> origin_lonlat;  // longitude, latitude
};

struct ImportedSite {
  std::string geojson;  // the site file, with its "frame"
  SiteFrame frame;
  std::vector<std::string> summary;  // what was mapped, one line each
  // What each hole of the pour came from (index: hole 1 first), so a fault of a hole names its
  // entity: "layer A-FLOR-OPNG, entity 36", or a hole of the outline itself.
  std::vector<std::string> hole_sources;
};

// Whether `path` is read through GDAL rather than as a site file: anything but GeoJSON, and
// GeoJSON that names a CRS or lies in longitude/latitude (RFC 7946) without a `frame`.
// `text` is the file's contents when it is GeoJSON (unread otherwise).
bool NeedsImport(const std::string& path);
bool GeoJsonNeedsImport(const std::string& text);

// Converts the source at `path`. @throws CommandError naming the file, layer and entity.
ImportedSite ImportSite(const std::string& path, const ImportOptions& options);

// The `frame` of a site file's text, if it has one. @throws CommandError naming `source`.
std::optional<SiteFrame> FrameOf(const std::string& geojson, const std::string& source);

// Site coordinates to the source's (see SiteFrame).
class ToSource {
 public:
  explicit ToSource(const SiteFrame& frame);
  ~ToSource();
  ToSource(const ToSource&) = delete;
  ToSource& operator=(const ToSource&) = delete;
  std::array<double, 2> operator()(double x_m, double y_m) const;

 private:
  SiteFrame frame_;
  void* transform_ = nullptr;  // OGRCoordinateTransformation, geographic frames only
};

// The plan's machine-centre path as GeoJSON in the source's coordinates (lon/lat for a
// geographic source, with no `crs`; a projected one names its CRS as GeoJSON 2008 did).
std::string PlanGeoJsonInSource(const planner::Plan& plan, const SiteFrame& frame);

// The plan for CAD: a DXF in the drawing's units and coordinates, one layer per pass and role
// (TROWEL-PASS1-LANE, ...), lifts on TROWEL-LIFT, edge bands on TROWEL-EDGE-BAND.
std::string PlanDxf(const planner::Plan& plan, const SiteFrame& frame);

}  // namespace trowel::cli
