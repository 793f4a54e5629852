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

include(GNUInstallDirs)

# The version, given once (project(VERSION) above): a generated header for
# the macros, lev_version() for the running library.
configure_file(cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/levsim/version.h
               @ONLY)

# The library: every src/*.c (one file per model component or reader),
# compiled once (position-independent, every symbol hidden but the public
# headers' declarations) into a static library, `levsim`, which the
# command, the tests and the benchmarks link, and a shared one,
# liblevsim.so.0, for programs that link it.
file(GLOB LEVSIM_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
add_library(levsim_objects OBJECT ${LEVSIM_LIB_SOURCES} ${LEVSIM_CYCLE_SOURCES})
set_target_properties(levsim_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
                                                C_VISIBILITY_PRESET hidden)
target_include_directories(levsim_objects PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(levsim_objects PRIVATE ${LEVSIM_WARNINGS})
set(_lev_includes $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The batch runner (src/batch.c) uses POSIX threads, part of libc on
# glibc 2.34 and later.
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)
add_library(levsim STATIC $<TARGET_OBJECTS:levsim_objects>)
target_include_directories(levsim PUBLIC ${_lev_includes})
target_link_libraries(levsim PUBLIC m Threads::Threads)
set_target_properties(levsim PROPERTIES EXPORT_NAME levsim_static)
add_library(levsim_shared SHARED $<TARGET_OBJECTS:levsim_objects>)
target_include_directories(levsim_shared PUBLIC ${_lev_includes})
target_link_libraries(levsim_shared PRIVATE m Threads::Threads)
set_target_properties(levsim_shared PROPERTIES OUTPUT_NAME levsim EXPORT_NAME levsim
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

# The command: every cli/*.c (one file per subcommand, plus shared output).
file(GLOB LEVSIM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.c)
# the files levsim report writes beside index.html (uPlot, the page script)
include(cmake/assets.cmake)
add_executable(levsim-cli ${LEVSIM_CLI_SOURCES} ${LEVSIM_ASSET_SOURCES})
set_target_properties(levsim-cli PROPERTIES OUTPUT_NAME levsim)
target_compile_options(levsim-cli PRIVATE ${LEVSIM_WARNINGS})
target_link_libraries(levsim-cli PRIVATE levsim)
# levsim fleet starts python/levsim/fleet.py: from the build tree, with the
# source tree's package and this build's shared library
target_compile_definitions(levsim-cli PRIVATE
  LEVSIM_PYTHON_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python"
  LEVSIM_BUILD_LIBRARY="$<TARGET_FILE:levsim_shared>")

add_executable(levsim-bench bench/bench.c)
target_compile_options(levsim-bench PRIVATE ${LEVSIM_WARNINGS})
target_link_libraries(levsim-bench PRIVATE levsim)

enable_testing()
add_subdirectory(tests)

# ---- Robustness (issue 7): fuzz targets, their replay, bad-input catalogue --
# Always: each fuzz/fuzz_*.c target linked with fuzz/replay.c runs its corpus
# (fuzz/corpus/<target>/) and crash reproducers (fuzz/crashes/<target>/) once
# under ctest, and tests/test_catalogue.sh runs the catalogue of bad inputs
# (tests/catalogue/*/) and checks docs/bad-input.md against it.
# With -DLEVSIM_FUZZ=ON (clang only): the libFuzzer binaries fuzz_<target>,
# linked with an instrumented copy of the library (fuzz/README.md).
option(LEVSIM_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang)" OFF)
# one target per reader: fuzz/fuzz_<target>.c
file(GLOB _lev_fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.c)
set(LEVSIM_FUZZ_TARGETS)
foreach(src ${_lev_fuzz_sources})
  get_filename_component(_lev_name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" _lev_name ${_lev_name})
  list(APPEND LEVSIM_FUZZ_TARGETS ${_lev_name})
endforeach()
foreach(t ${LEVSIM_FUZZ_TARGETS})
  add_executable(replay_${t} fuzz/fuzz_${t}.c fuzz/replay.c)
  target_compile_options(replay_${t} PRIVATE ${LEVSIM_WARNINGS})
  target_include_directories(replay_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_definitions(replay_${t} PRIVATE
    LEVSIM_FUZZ_MAPS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/maps")
  target_link_libraries(replay_${t} PRIVATE levsim)
  set(_lev_inputs)
  foreach(d corpus crashes)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${d}/${t})
      list(APPEND _lev_inputs ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${d}/${t})
    endif()
  endforeach()
  if(_lev_inputs)
    add_test(NAME fuzz_replay_${t} COMMAND replay_${t} ${_lev_inputs})
  endif()
  # fuzz/open/<target>/: reproducers of known problems outside the readers,
  # expected to fail in strict mode until they are fixed (fuzz/README.md)
  file(GLOB _lev_open CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/open/${t}/*)
  foreach(f ${_lev_open})
    get_filename_component(_lev_name ${f} NAME_WE)
    # passes while the replay fails (abort() included, which WILL_FAIL
    # would not invert)
    add_test(NAME fuzz_open_${t}_${_lev_name}
             COMMAND sh -c "! \"$0\" \"$1\"" $<TARGET_FILE:replay_${t}> ${f})
    set_tests_properties(fuzz_open_${t}_${_lev_name} PROPERTIES
                         ENVIRONMENT LEVSIM_FUZZ_STRICT=1)
  endforeach()
endforeach()
add_test(NAME catalogue
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_catalogue.sh
                 $<TARGET_FILE:levsim-cli> ${CMAKE_CURRENT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/tests)

if(LEVSIM_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LEVSIM_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_C_COMPILER=clang")
  endif()
  set(LEVSIM_FUZZ_FLAGS -g -O1 -fno-omit-frame-pointer
      -fsanitize=address,undefined -fno-sanitize-recover=all)
  # the library again, with coverage instrumentation and the sanitizers
  add_library(levsim_fuzz STATIC ${LEVSIM_LIB_SOURCES} ${LEVSIM_CYCLE_SOURCES})
  target_include_directories(levsim_fuzz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         ${CMAKE_CURRENT_BINARY_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(levsim_fuzz PRIVATE ${LEVSIM_WARNINGS}
                         ${LEVSIM_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
  target_link_libraries(levsim_fuzz PUBLIC m Threads::Threads)
  foreach(t ${LEVSIM_FUZZ_TARGETS})
    add_executable(fuzz_${t} fuzz/fuzz_${t}.c)
    target_compile_options(fuzz_${t} PRIVATE ${LEVSIM_WARNINGS}
                           ${LEVSIM_FUZZ_FLAGS} -fsanitize=fuzzer)
    target_include_directories(fuzz_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_compile_definitions(fuzz_${t} PRIVATE LEVSIM_FUZZING=1
      LEVSIM_FUZZ_MAPS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/maps")
    target_link_libraries(fuzz_${t} PRIVATE levsim_fuzz)
    target_link_options(fuzz_${t} PRIVATE ${LEVSIM_FUZZ_FLAGS} -fsanitize=fuzzer)
  endforeach()
endif()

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

# ---- The sweep benchmark: the library's batch engine (levsim/batch.h),
# as levsim sweep runs it.
add_executable(levsim-bench-sweep bench/bench_sweep.c)
target_compile_options(levsim-bench-sweep PRIVATE ${LEVSIM_WARNINGS})
target_compile_definitions(levsim-bench-sweep PRIVATE
  LEVSIM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(levsim-bench-sweep PRIVATE levsim)

# ---- Install (issue 13): headers, both libraries, the command and its man
# page, levsim.pc and a CMake package (find_package(levsim) gives
# levsim::levsim, the shared library, and levsim::levsim_static).
install(DIRECTORY include/levsim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/levsim/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/levsim)
install(TARGETS levsim levsim_shared EXPORT levsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS levsim-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT levsimTargets NAMESPACE levsim::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levsim)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/levsimConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/levsimConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levsim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/levsimConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/levsimConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/levsimConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levsim)
# levsim.pc: its prefix is the one given at install time (cmake --install
# --prefix), written in when it is installed
configure_file(cmake/levsim.pc.in ${CMAKE_CURRENT_BINARY_DIR}/levsim.pc.in2 @ONLY)
install(CODE "
  file(READ \"${CMAKE_CURRENT_BINARY_DIR}/levsim.pc.in2\" _pc)
  string(REPLACE \"%PREFIX%\" \"\${CMAKE_INSTALL_PREFIX}\" _pc \"\${_pc}\")
  file(WRITE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig/levsim.pc\" \"\${_pc}\")
")
# the man page, from the command's own help texts
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/levsim.1
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/manpage.sh $<TARGET_FILE:levsim-cli>
            ${PROJECT_VERSION} > ${CMAKE_CURRENT_BINARY_DIR}/levsim.1
    DEPENDS levsim-cli ${CMAKE_CURRENT_SOURCE_DIR}/tools/manpage.sh
    COMMENT "levsim.1 from the help texts")
add_custom_target(levsim-man ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/levsim.1)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/levsim.1
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
