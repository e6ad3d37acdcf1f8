# core/: the roughness map, the PTA baseline and the navigation core (speed map, planner,
# controller). Depends on Eigen only, so that it can be lifted
# into another stack (a ROS node, a rover) with find_package(RoverCore).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(rover_core
  src/chunked_grid.cc
  src/number_text.cc
  src/param_table.cc
  src/navigation.cc
  src/nav/controller_params.cc
  src/nav/cost_grid.cc
  src/nav/path_follower.cc
  src/nav/path_planner.cc
  src/nav/speed_governor.cc
  src/nav/speed_map.cc
  src/gestalt.cc
  src/roughness.cc
  src/pta.cc
  src/terrain_method.cc
  src/methods/gestalt_method.cc
  src/methods/pta_method.cc
  src/methods/reference_methods.cc
  src/methods/roughness_hazard_method.cc
  src/methods/roughness_method.cc
)
add_library(rover::core ALIAS rover_core)
target_include_directories(rover_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(rover_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rover_core PUBLIC Eigen3::Eigen)
target_compile_features(rover_core PUBLIC cxx_std_20)
set_target_properties(rover_core PROPERTIES EXPORT_NAME core POSITION_INDEPENDENT_CODE ON)

# Package export: `find_package(RoverCore)` then link `rover::core`.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS rover_core EXPORT RoverCoreTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT RoverCoreTargets NAMESPACE rover::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/RoverCore)
configure_package_config_file(cmake/RoverCoreConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/RoverCoreConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/RoverCore)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/RoverCoreConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/RoverCoreConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/RoverCoreConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/RoverCore)

rover_warnings(rover_core)
