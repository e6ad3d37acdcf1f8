# sim/: the world the maps are tested in. rover_terrain (the terrain generator and its exact
# geometry) does not need MuJoCo; the simulator proper builds on it.
add_library(rover_terrain terrain.cc)
target_include_directories(rover_terrain PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(rover_terrain PUBLIC rover::core)
rover_warnings(rover_terrain)
