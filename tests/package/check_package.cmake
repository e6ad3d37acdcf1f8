# Installs rover-bench's build tree to a scratch prefix, builds tests/package against it with
# find_package(RoverCore) and checks what the consumer prints.
set(prefix ${WORK}/prefix)
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix}
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/build
                        -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${WORK}/build/consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
# The post fills one cell exactly: its 8 neighbours fail s_mu, so s_center = 0 there and 7/8
# around it, and r = 1 - (0.5 * 7/8)^2 = 0.809 (Eq. 16-23); PTA flags it.
if(NOT rc EQUAL 0 OR NOT out MATCHES "^flat 0.000 post 0.809 pta 1")
  message(FATAL_ERROR "consumer printed '${out}' (exit ${rc}), expected flat 0.000 post 0.809 pta 1")
endif()
message(STATUS "consumer: ${out}")
