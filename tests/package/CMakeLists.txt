# A project outside rover-bench that uses the installed core through find_package: the check
# that core/ can be lifted into another stack.
cmake_minimum_required(VERSION 3.22)
project(rover_core_consumer LANGUAGES CXX)
find_package(RoverCore 0.1 REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE rover::core)
