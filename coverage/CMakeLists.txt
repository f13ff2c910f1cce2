# Site geometry, cells, lanes and coverage verification: depends on nothing of ours.
#
# CGAL is confined to three translation units (inset, booleans, trapezoidal decomposition),
# each ~30-50 s and ~1.5 GB to compile, so they build in parallel and rarely rebuild; CGAL and
# its -frounding-math stay PRIVATE. Everything else works on the plain types of geometry.h.
find_package(CGAL 5.5 REQUIRED)

add_library(trowel_coverage STATIC
  geometry.cc
  footprint.cc
  site.cc
  region.cc
  decomposition.cc
  lanes.cc
  verification.cc
  plan.cc
  sweep_direction.cc
  cgal_inset.cc
  cgal_booleans.cc
  cgal_vertical_decomposition.cc
)
target_include_directories(trowel_coverage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_coverage PRIVATE CGAL::CGAL nlohmann_json::nlohmann_json)
trowel_target_warnings(trowel_coverage)
if(TROWEL_SANITIZE MATCHES "undefined")
  # CGAL's own headers break one UBSan check by design; see the file for which and why.
  target_compile_options(trowel_coverage PRIVATE
    -fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/tests/sanitizers/ubsan_ignorelist.txt)
endif()
