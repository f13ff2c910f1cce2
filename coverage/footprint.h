// The machine as coverage sees it: two trowel discs and nothing else.
//
// Coverage depends on nothing else of ours, so it takes the footprint as two numbers rather than
// a dynamics::Machine (the CLI and planner convert: R2 = ring_outer_radius_m,
// L = disc_half_spacing_m). Each disc sweeps a full circle of radius R2 (the ring passes over its
// own hub), centred at body (0, +L) and (0, -L) (x forward, y left). Moving straight the machine
// finishes a swath 2L + 2R2 wide; when 2L > 2R2 the strip of width 2L - 2R2 between the discs is
// left unfinished and neighbouring lanes must cover it (docs/dynamics-model.md, "Swept footprint").
// Rotating in place it sweeps the annulus |L - R2| .. L + R2 about its centre.
#pragma once

#include <string>

namespace trowel::coverage {

struct Footprint {
  // R2: outer radius of each disc's ring. Default: the paper-reference machine.
  double disc_radius_m = 0.45;
  // L: distance from the machine centre to each disc centre. Default: paper-reference.
  double half_spacing_m = 0.45;

  // L + R2: radius of the smallest circle about the centre enclosing both discs, whatever the
  // heading. Keeping this circle on the slab is the heading-independent admissibility test.
  double reach_m() const { return half_spacing_m + disc_radius_m; }
  // 2L + 2R2: width finished moving straight (gap included).
  double swath_width_m() const { return 2.0 * (half_spacing_m + disc_radius_m); }
  // 2L - 2R2 when positive: the unfinished strip between the discs moving straight.
  double gap_width_m() const {
    return half_spacing_m > disc_radius_m ? 2.0 * (half_spacing_m - disc_radius_m) : 0.0;
  }

  // Both lengths finite and positive.
  bool IsValid(std::string* error) const;
};

}  // namespace trowel::coverage
