# sim/: the world the maps are tested in. rover_terrain (the terrain generator and its exact
# geometry) does not need MuJoCo; the simulator proper builds on it.
add_library(rover_terrain terrain.cc ground_truth.cc)
# Headers: include/rover/sim/ (the terrain's and the simulator's, one module).
target_include_directories(rover_terrain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rover_terrain PUBLIC rover::core)
rover_warnings(rover_terrain)

# The simulator proper: MuJoCo 2.2.2 (Debian libmujoco-dev). Debian's mujocoConfig.cmake
# names /usr/include/libqhull_r/ as an include directory without depending on the package that
# has it, so the library is found directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
add_library(mujoco::mujoco UNKNOWN IMPORTED GLOBAL)
set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_LOCATION ${MUJOCO_LIBRARY}
                      INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
find_package(Threads REQUIRED)
add_library(rover_sim
  lidar.cc
  mujoco_model.cc
  ray_caster.cc
  rover.cc
  scene.cc
  wheel_contact.cc
)
target_link_libraries(rover_sim PUBLIC rover_terrain mujoco::mujoco Threads::Threads)
# scene.cc inlines models/rover.xml into every scene it builds: the file's text is compiled in
# (re-read whenever it changes), so rover-bench needs no source tree at run time.
set_property(DIRECTORY APPEND PROPERTY
             CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/rover.xml)
file(READ ${CMAKE_SOURCE_DIR}/models/rover.xml ROVER_XML_TEXT)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/sim/rover_xml.inc
     CONTENT "R\"rover_xml(@ROVER_XML_TEXT@)rover_xml\"\n" @ONLY)
set_source_files_properties(scene.cc PROPERTIES
                            INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The wheels' analytic heightfield collider (rover/sim/wheel_contact.h) for models that do not say:
# OFF = MuJoCo's own.
option(ROVER_WHEEL_CONTACT_DEFAULT "Wheel-heightfield contacts by rover/sim/wheel_contact.h unless a model says otherwise" OFF)
set_source_files_properties(wheel_contact.cc PROPERTIES COMPILE_DEFINITIONS
                            ROVER_WHEEL_CONTACT_DEFAULT=$<BOOL:${ROVER_WHEEL_CONTACT_DEFAULT}>)
rover_warnings(rover_sim)
