# Site geometry, cells, lanes and coverage verification: depends on nothing of ours.
add_library(trowel_coverage INTERFACE)
