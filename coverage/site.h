// A site: the slab to finish and what is on it, read from the GeoJSON of docs/formats.md.
//
// The site file is what a user draws, so every fault in it is reported, not repaired: a reader
// result says which feature (index in `features` and its `properties.name`) is wrong and how,
// e.g. `feature 3 ("column C4"): ring 0 is not closed`. Coordinates are metres in the site frame
// (x east, y north), never longitude/latitude. ValidateSite applies the same checks to a Site
// built in code (the RPC builds one from a request).
#pragma once

#include <optional>
#include <string>

#include "coverage/geometry.h"

namespace trowel::coverage {

// Circles (Point obstacles) are approximated by this many sides wherever a polygon is needed,
// circumscribed so the polygon contains the circle (erring on the side of keeping away).
inline constexpr int kCircleSides = 32;

// Limits on what a site may hold, checked before any geometry. Real slabs are at most a few
// hundred metres across and their outlines a few thousand vertices; the limits sit well beyond
// that and only stop absurd input (a 10^12 m slab, a 10^6-vertex outline) from taking minutes
// or gigabytes: the ring checks are quadratic in a ring's vertices and planning grows with the
// area. docs/formats.md, "Limits", lists them.
//
// Width and height of the box around everything on the site (pour, obstacles with their
// clearance, entry, exit), and the largest clearance_m.
inline constexpr double kMaxSiteExtent_m = 1000.0;
// Vertices of one ring of a polygon.
inline constexpr size_t kMaxRingVertices = 10000;
// Vertices of all rings of the site; a round obstacle counts its kCircleSides-gon.
inline constexpr size_t kMaxSiteVertices = 20000;

struct Obstacle {
  std::string name;        // properties.name, may be empty
  int feature_index = -1;  // index in the file's `features`; -1 if built in code
  // A Polygon obstacle, or a circle (a Point with radius_m) when radius_m > 0.
  PolygonWithHoles polygon;
  Point2 centre;
  double radius_m = 0.0;
  // Extra distance no disc may come within (properties.clearance_m, default 0).
  double clearance_m = 0.0;

  bool is_circle() const { return radius_m > 0.0; }
};

// How messages name a feature: `feature 3 ("column C4")`, or `fallback` for one built in code
// (feature_index < 0); control characters of the name are escaped, so a message stays one line.
std::string DescribeFeature(int feature_index, const std::string& name,
                            const std::string& fallback);

// The obstacle as a polygon: itself, or its circle's circumscribed kCircleSides-gon.
PolygonWithHoles ObstacleShape(const Obstacle& obstacle);

struct Site {
  std::string name;  // the collection's top-level "name", may be empty
  std::string pour_name;
  int pour_feature_index = -1;
  // The slab: outer ring CCW, blockouts as holes (CW).
  PolygonWithHoles pour;
  std::vector<Obstacle> obstacles;
  // Where the machine is set down (properties.heading_rad required).
  std::optional<Pose2> entry;
  int entry_feature_index = -1;
  std::string entry_name;
  // Where it should end; heading optional.
  std::optional<Point2> exit;
  std::optional<double> exit_heading_rad;
  int exit_feature_index = -1;
};

// Parses and validates GeoJSON text. On failure returns nullopt and sets *error to one line
// naming the feature and the fault. Rings may come in either orientation and are stored
// outer-CCW/holes-CW; consecutive repeated points are dropped (they change no geometry).
std::optional<Site> ReadSite(const std::string& geojson_text, std::string* error);

// Reads a file and parses it; errors are prefixed with the path.
std::optional<Site> ReadSiteFile(const std::string& path, std::string* error);

// The geometric checks of docs/formats.md on a Site (rings closed by construction here): the
// limits above, at least 3 distinct points, simple rings, holes inside their outer ring and
// apart, finite coordinates, obstacles overlapping the pour, entry on the slab.
bool ValidateSite(const Site& site, std::string* error);

}  // namespace trowel::coverage
