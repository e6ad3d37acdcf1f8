# scenarios/: the scenario file format (parse, validate with file:line:column errors, --set,
# defaults, expand), the names of the algorithms' parameters in files, and the shipped scenario
# files. MuJoCo-free: it builds the terrain's description (rover/sim/terrain.h), not the scene.
find_package(yaml-cpp 0.6 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_library(rover_scenarios
  memory_limit.cc
  params_table.cc
  scenario.cc
  yaml_limits.cc
)
target_include_directories(rover_scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rover_scenarios
  PUBLIC rover_terrain rover::core nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp)
rover_warnings(rover_scenarios)
