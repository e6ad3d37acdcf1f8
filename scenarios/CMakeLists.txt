# scenarios/: the scenario file format (parse, validate with file:line:column errors, --set,
# defaults, expand), the names of the algorithms' parameters in files, and the shipped scenario
# files. MuJoCo-free: it builds the terrain's description (rover/sim/terrain.h), not the scene.
# Raster files (DEMs in, float GeoTIFFs out) go through GDAL in raster_file.cc alone, below
# bench/ so that a scenario can stand on a DEM; OpenSSL's SHA-256 identifies the DEM a run used.
find_package(yaml-cpp 0.6 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GDAL 3.6 REQUIRED)
find_package(OpenSSL REQUIRED)

add_library(rover_scenarios
  memory_limit.cc
  params_table.cc
  raster_file.cc
  scenario.cc
  yaml_limits.cc
)
target_include_directories(rover_scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rover_scenarios
  PUBLIC rover_terrain rover::core nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp GDAL::GDAL OpenSSL::Crypto)
rover_warnings(rover_scenarios)
