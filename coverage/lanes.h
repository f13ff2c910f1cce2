// Lanes: the straight runs of the machine centre that finish each cell, boustrophedon style.
//
// In a cell (decomposition.h) lanes run along the sweep direction and are spaced
// swath · (1 - overlap) apart across it, where swath = 2L + 2R2 (footprint.h). The first and last
// lanes sit at the reach (L + R2) inside the cell's two sides, so their swaths finish the cell to
// its sides and meet the swaths of the cell across a wall there; the rest are spread evenly
// between them, never further apart than the spacing. Lanes go only where the cell holds
// admissible centres (region.h), and run as far as the centre stays admissible, so every swath
// stays on the slab and off every obstacle; several lanes share one offset where the cell's
// slice of admissible centres is broken. Two exceptions keep the cell covered: at a wall whose
// far side has no admissible centres a reach beyond it, the lanes come up to the wall; a cell
// narrower than a swath gets one lane, nearest its middle. When 2L > 2R2 each lane leaves the
// strip between its discs unfinished, and lanes are added until every strip across the cell is
// under some disc. Consecutive lanes in a cell alternate direction (there and back).
#pragma once

#include <string>
#include <vector>

#include "coverage/decomposition.h"
#include "coverage/footprint.h"
#include "coverage/geometry.h"

namespace trowel::coverage {

struct Lane {
  Point2 start;  // machine centre where the lane begins, site frame
  Point2 end;    // ... and ends; the machine's heading is start -> end
  int pass = 0;  // which finishing pass the lane belongs to
  int cell = 0;  // Cell::id in that pass's decomposition
  double length_m() const;
  double heading_rad() const;
};

// The move from the end of one lane to the start of the next in the same cell, along the cell's
// end: the machine turns in place, drives the link with its heading along it, and turns again.
// Driven that way the link's swath finishes the cusps the lanes' round ends leave between them
// along the slab's edge. Laid only where the straight move keeps the centre admissible.
struct Link {
  Point2 start;  // end of the lane before
  Point2 end;    // start of the lane after
  int pass = 0;
  int cell = 0;
  int lane_before = 0;  // index in the lanes vector the links were made from
  double length_m() const;
};

// A closed run of the machine centre around one ring of the admissible set (its outer boundary
// or a hole around an obstacle), driven with the heading along each edge and turning in place at
// each vertex: the edging run. Its swath reaches the reachable region's boundary everywhere, so
// it finishes the scallops that lanes meeting an edge at a slant, or ending side by side, leave
// along walls and around columns.
struct PerimeterRun {
  Ring path;  // site frame; outer rings CCW, holes CW, as in the admissible set
  int pass = 0;
  double length_m() const;
};

struct LaneOptions {
  // Fraction of the swath width that neighbouring lanes share, in [0, 1). Default 0.5: each
  // point is trowelled twice per pass, the usual practice for a power-trowel finish.
  double overlap = 0.5;

  bool IsValid(std::string* error) const;
};

// Distance between neighbouring lanes: swath · (1 - overlap).
double LaneSpacing_m(const Footprint& footprint, const LaneOptions& options);

// Lays the lanes of every cell of `decomposition`, given the admissible centres of region.h.
// @throws std::invalid_argument if the footprint or options are not valid.
std::vector<Lane> LayLanes(const Decomposition& decomposition, const Region& admissible_centres,
                           const Footprint& footprint, const LaneOptions& options, int pass = 0);

// Links between consecutive lanes of the same cell and pass (in the order LayLanes gives them)
// whose straight move stays within the admissible centres (to 1 µm, the lanes' own margin).
std::vector<Link> LinkLanes(const std::vector<Lane>& lanes, const Region& admissible_centres);

// One run per ring of the admissible centres.
std::vector<PerimeterRun> PerimeterRuns(const Region& admissible_centres, int pass = 0);

}  // namespace trowel::coverage
