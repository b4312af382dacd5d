# vpump::analysis: what the paper concludes from a run's time series: the
# periodic steady state, net flows with their uncertainty, and the signed area
# of flow-pressure loops with its Eq. 21 split into pressure and elastic power
# (docs/model.md §4). Pure functions of sampled series; no solver code.
add_library(vpump_analysis loops.cpp)
add_library(vpump::analysis ALIAS vpump_analysis)
target_include_directories(vpump_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vpump_analysis PRIVATE vpump_warnings)
