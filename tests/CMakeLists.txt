# Every tests/test_*.c is one test program; its name is the file's stem.
file(GLOB LEVSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${LEVSIM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${LEVSIM_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE levsim)
  target_compile_definitions(${name} PRIVATE
    LEVSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LEVSIM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# Command-line tests: each tests/cli/*.sh runs the levsim binary.
file(GLOB LEVSIM_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${LEVSIM_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli_${name}
           COMMAND sh ${script} $<TARGET_FILE:levsim-cli> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# GSL as an independent implementation for test_filter only (Savitzky-Golay
# weights from gsl_multifit_linear, Hampel from gsl_filter_impulse); the
# library itself keeps to libc and libm.  Without GSL those checks are
# skipped and the test says so.
find_package(GSL QUIET)
if(TARGET test_filter)
  if(GSL_FOUND)
    target_link_libraries(test_filter PRIVATE GSL::gsl)
    target_compile_definitions(test_filter PRIVATE LEVSIM_HAVE_GSL=1)
  else()
    message(STATUS "GSL not found: test_filter skips its comparisons with GSL")
  endif()
endif()

# The Python package's tests (tests/python.sh; skipped without Python 3
# with cffi, numpy and pytest, or under the sanitizers).
add_test(NAME python
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/python.sh $<TARGET_FILE:levsim-cli>
                 $<TARGET_FILE:levsim_shared> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
