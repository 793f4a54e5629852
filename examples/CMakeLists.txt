# The examples, built against an installed levsim:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.18)
project(levsim_examples C)
find_package(levsim 0.1 REQUIRED)
foreach(ex run_cycle realtime sweep)
  add_executable(${ex} ${ex}.c)
  target_link_libraries(${ex} PRIVATE levsim::levsim)
endforeach()
target_link_libraries(realtime PRIVATE m)
target_link_libraries(sweep PRIVATE m)
