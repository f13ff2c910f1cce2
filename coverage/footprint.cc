#include "coverage/footprint.h"

#include <cmath>

namespace trowel::coverage {

bool Footprint::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!std::isfinite(disc_radius_m) || disc_radius_m <= 0.0)
    return fail("footprint: disc_radius_m must be a positive finite length, got " +
                std::to_string(disc_radius_m));
  if (!std::isfinite(half_spacing_m) || half_spacing_m <= 0.0)
    return fail("footprint: half_spacing_m must be a positive finite length, got " +
                std::to_string(half_spacing_m));
  return true;
}

}  // namespace trowel::coverage
