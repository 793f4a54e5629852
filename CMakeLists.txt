cmake_minimum_required(VERSION 3.18)
project(levsim VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LEVSIM_WERROR "Treat warnings as errors" OFF)
set(LEVSIM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wstrict-prototypes -Wmissing-prototypes -Wvla)
if(LEVSIM_WERROR)
  list(APPEND LEVSIM_WARNINGS -Werror)
endif()

# Built-in drive cycles: data/cycles/*.csv compiled into the library.
include(cmake/cycles.cmake)

# The library: every src/*.c (one file per model component or reader).
file(GLOB LEVSIM_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
add_library(levsim ${LEVSIM_LIB_SOURCES} ${LEVSIM_CYCLE_SOURCES})
target_include_directories(levsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(levsim PRIVATE ${LEVSIM_WARNINGS})
target_link_libraries(levsim PUBLIC m)

# The command: every cli/*.c (one file per subcommand, plus shared output).
file(GLOB LEVSIM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.c)
add_executable(levsim-cli ${LEVSIM_CLI_SOURCES})
set_target_properties(levsim-cli PROPERTIES OUTPUT_NAME levsim)
target_compile_options(levsim-cli PRIVATE ${LEVSIM_WARNINGS})
target_link_libraries(levsim-cli PRIVATE levsim)

add_executable(levsim-bench bench/bench.c)
target_compile_options(levsim-bench PRIVATE ${LEVSIM_WARNINGS})
target_link_libraries(levsim-bench PRIVATE levsim)

enable_testing()
add_subdirectory(tests)

# Figures (levsim plot, levsim report): PLplot's C API with its cairo
# drivers, for the command only; the library does not link it.
option(LEVSIM_PLOTS "Build the figures of levsim plot and report (needs PLplot)" ON)
if(LEVSIM_PLOTS)
  find_package(PkgConfig)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(PLPLOT IMPORTED_TARGET plplot)
  endif()
  if(NOT PLPLOT_FOUND)
    message(FATAL_ERROR "levsim plot and levsim report need PLplot: install "
            "libplplot-dev, plplot-driver-cairo and pkg-config (Debian), or "
            "configure with -DLEVSIM_PLOTS=OFF for a levsim without figures")
  endif()
  target_link_libraries(levsim-cli PRIVATE PkgConfig::PLPLOT)
  target_compile_definitions(levsim-cli PRIVATE LEVSIM_HAVE_PLPLOT=1)
endif()

# ---- Validation and calibration (issue 4): levsim validate, sweep and fit
# run trips in parallel threads (the library stays single-threaded); the
# sweep benchmark links the same engine (cli/validate_common.c, without the
# command-line part).
find_package(Threads REQUIRED)
target_link_libraries(levsim-cli PRIVATE Threads::Threads)
add_executable(levsim-bench-sweep bench/bench_sweep.c cli/validate_common.c)
target_compile_options(levsim-bench-sweep PRIVATE ${LEVSIM_WARNINGS})
target_include_directories(levsim-bench-sweep PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_compile_definitions(levsim-bench-sweep PRIVATE VC_ENGINE_ONLY=1
  LEVSIM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(levsim-bench-sweep PRIVATE levsim Threads::Threads)
