# Built-in drive cycles: embeds data/cycles/<NAME>.csv into a generated C
# source so the library needs no data files at run time.
#
# Project mode (include(cmake/cycles.cmake) from the top CMakeLists.txt):
#   writes ${CMAKE_CURRENT_BINARY_DIR}/generated/levsim_cycles_data.c, sets
#   LEVSIM_CYCLE_SOURCES to it and registers every CSV (and this file) in
#   CMAKE_CONFIGURE_DEPENDS, so editing a CSV re-runs the configure step and
#   regenerates the source.  The file is only rewritten when its content
#   changes, so an unrelated re-configure recompiles nothing.
#
# Script mode (no project, e.g. to test src/cycle.c by hand):
#   cmake -DLEVSIM_CYCLES_OUT=/tmp/x/levsim_cycles_data.c -P cmake/cycles.cmake
#
# The generated file defines
#   const struct lev_builtin_cycle *lev_builtin_cycle_table(size_t *count);
#   const char *const *lev_builtin_cycle_name_list(void);
# with the struct declared identically in src/cycle.c.
#
# Each CSV becomes `static const unsigned char cycle_text_NAME[] = {0x74,...,0x00};`
# (bytes, NUL-terminated): an integer initializer has no length limit, unlike a string literal
# (C17 guarantees only 4095 characters; gcc -Wpedantic warns above that).
#
# To add a cycle: put NAME.csv in data/cycles/, add NAME to
# LEVSIM_CYCLE_NAMES, set LEVSIM_CYCLE_DESC_NAME and (optionally)
# LEVSIM_CYCLE_ALIASES_NAME below, add its row to check_figures.csv and its
# provenance to data/cycles/SOURCES.md.

get_filename_component(_lev_cyc_dir "${CMAKE_CURRENT_LIST_DIR}/../data/cycles"
                       ABSOLUTE)

# Order of the list = order of lev_cycle_builtin_names().
set(LEVSIM_CYCLE_NAMES
  ECE15 ECE15x4_UDC EUDC EUDC_LOWPOWER NEDC NEDC_LOWPOWER
  WMTC_PART1 WMTC_PART1_REDUCED WMTC_PART2 WMTC_PART3
  WLTC_CLASS1 WLTC_CLASS2 WLTC_CLASS3B
  UDDS FTP75 HWFET US06
  ARTEMIS_URBAN ARTEMIS_RURAL ARTEMIS_MOTORWAY130
  TWIZY_RSK_SYNTH)

# One line each; the figures are those of check_figures.csv (duration, the
# distance sum v*dt rounded to 1 m, top speed). tests/test_cycle.c checks the
# "<duration> s, <distance> km" part against the loaded data.
set(LEVSIM_CYCLE_DESC_TWIZY_RSK_SYNTH
  "Twizy cycle synthesised from 17 real L7e trips (RSK dataset, CC BY 4.0), 1775 s, 21.473 km, max 79.37 km/h")
set(LEVSIM_CYCLE_DESC_ECE15
  "ECE-15 elementary urban cycle (UNECE R83), 195 s, 1.015 km, max 50 km/h")
set(LEVSIM_CYCLE_DESC_ECE15x4_UDC
  "UDC urban driving cycle, 4 x ECE-15 (UNECE R83), 780 s, 4.058 km, max 50 km/h")
set(LEVSIM_CYCLE_DESC_EUDC
  "EUDC extra-urban driving cycle (UNECE R83), 400 s, 6.955 km, max 120 km/h")
set(LEVSIM_CYCLE_DESC_EUDC_LOWPOWER
  "EUDC for low-powered vehicles (UNECE R83), 400 s, 6.609 km, max 90 km/h")
set(LEVSIM_CYCLE_DESC_NEDC
  "NEDC, 4 x ECE-15 + EUDC (UNECE R83), 1180 s, 11.013 km, max 120 km/h")
set(LEVSIM_CYCLE_DESC_NEDC_LOWPOWER
  "NEDC with the low-power EUDC (UNECE R83), 1180 s, 10.667 km, max 90 km/h")
set(LEVSIM_CYCLE_DESC_WMTC_PART1
  "WMTC part 1, motorcycle urban (UN GTR 2), 600 s, 4.066 km, max 60 km/h")
set(LEVSIM_CYCLE_DESC_WMTC_PART1_REDUCED
  "WMTC part 1, reduced vehicle speed (UN GTR 2), 600 s, 3.944 km, max 50 km/h")
set(LEVSIM_CYCLE_DESC_WMTC_PART2
  "WMTC part 2, motorcycle rural (UN GTR 2), 600 s, 9.112 km, max 94.9 km/h")
set(LEVSIM_CYCLE_DESC_WMTC_PART3
  "WMTC part 3, motorcycle motorway (UN GTR 2), 600 s, 15.737 km, max 125.3 km/h")
set(LEVSIM_CYCLE_DESC_WLTC_CLASS1
  "WLTC class 1, low + medium + low (UN GTR 15), 1611 s, 11.428 km, max 64.4 km/h")
set(LEVSIM_CYCLE_DESC_WLTC_CLASS2
  "WLTC class 2 (UN GTR 15), 1800 s, 22.649 km, max 123.1 km/h")
set(LEVSIM_CYCLE_DESC_WLTC_CLASS3B
  "WLTC class 3b (UN GTR 15), 1800 s, 23.266 km, max 131.3 km/h")
set(LEVSIM_CYCLE_DESC_UDDS
  "US EPA urban dynamometer driving schedule (LA-4, FTP-72), 1369 s, 11.990 km, max 91.25 km/h")
set(LEVSIM_CYCLE_DESC_FTP75
  "US EPA FTP-75 without the hot soak (UDDS + its first 505 s), 1874 s, 17.769 km, max 91.25 km/h")
set(LEVSIM_CYCLE_DESC_HWFET
  "US EPA highway fuel economy test, 765 s, 16.507 km, max 96.4 km/h")
set(LEVSIM_CYCLE_DESC_US06
  "US EPA US06 supplemental FTP (aggressive driving), 600 s, 12.888 km, max 129.23 km/h")
set(LEVSIM_CYCLE_DESC_ARTEMIS_URBAN
  "Artemis urban (CADC), 993 s, 4.870 km, max 57.7 km/h")
set(LEVSIM_CYCLE_DESC_ARTEMIS_RURAL
  "Artemis rural road (CADC), 1082 s, 17.272 km, max 111.5 km/h")
set(LEVSIM_CYCLE_DESC_ARTEMIS_MOTORWAY130
  "Artemis motorway, 130 km/h version (CADC), 1068 s, 28.736 km, max 131.8 km/h")

# Friendly names besides the file stem.  Matching ignores case and treats
# '-', '_' and ' ' alike, so "artemis-urban" already matches ARTEMIS_URBAN
# and "wmtc-part1" matches WMTC_PART1 without being listed.
set(LEVSIM_CYCLE_ALIASES_ECE15 ece ece-15 r83-urban)
set(LEVSIM_CYCLE_ALIASES_ECE15x4_UDC udc 4xece15 ece15x4)
set(LEVSIM_CYCLE_ALIASES_EUDC eudc-120)
set(LEVSIM_CYCLE_ALIASES_EUDC_LOWPOWER eudc-low eudc-lp eudc-90)
set(LEVSIM_CYCLE_ALIASES_NEDC nedc-120)
set(LEVSIM_CYCLE_ALIASES_NEDC_LOWPOWER nedc-low nedc-lp nedc-90)
set(LEVSIM_CYCLE_ALIASES_WMTC_PART1 wmtc1 wmtc-1)
set(LEVSIM_CYCLE_ALIASES_TWIZY_RSK_SYNTH twizy-synth twizy-rsk l7e-real)
set(LEVSIM_CYCLE_ALIASES_WMTC_PART1_REDUCED wmtc1-reduced wmtc1r wmtc-1-reduced)
set(LEVSIM_CYCLE_ALIASES_WMTC_PART2 wmtc2 wmtc-2)
set(LEVSIM_CYCLE_ALIASES_WMTC_PART3 wmtc3 wmtc-3)
set(LEVSIM_CYCLE_ALIASES_WLTC_CLASS1 wltc1 wltc-1 wltc-class-1)
set(LEVSIM_CYCLE_ALIASES_WLTC_CLASS2 wltc2 wltc-2 wltc-class-2)
set(LEVSIM_CYCLE_ALIASES_WLTC_CLASS3B wltc3b wltc-3b wltc-class-3b)
set(LEVSIM_CYCLE_ALIASES_UDDS la4 la-4 ftp72 ftp-72)
set(LEVSIM_CYCLE_ALIASES_FTP75 ftp-75 ftp)
set(LEVSIM_CYCLE_ALIASES_HWFET hfet highway)
set(LEVSIM_CYCLE_ALIASES_US06 us-06)
set(LEVSIM_CYCLE_ALIASES_ARTEMIS_URBAN cadc-urban artemis-u)
set(LEVSIM_CYCLE_ALIASES_ARTEMIS_RURAL cadc-rural cadc-road artemis-road artemis-r)
set(LEVSIM_CYCLE_ALIASES_ARTEMIS_MOTORWAY130 artemis-motorway-130 artemis-mw130
    cadc-motorway130 cadc-motorway-130)

# Escapes a CMake string for a C string literal.
function(_lev_cyc_c_string out text)
  string(REPLACE "\\" "\\\\" text "${text}")
  string(REPLACE "\"" "\\\"" text "${text}")
  set(${out} "\"${text}\"" PARENT_SCOPE)
endfunction()

function(_lev_cyc_generate out_file)
  # 16 bytes per line of the byte array
  set(_byte "([0-9a-f][0-9a-f])")
  set(_line "")
  foreach(_i RANGE 1 16)
    string(APPEND _line "0x[0-9a-f][0-9a-f],")
  endforeach()

  set(_src "/* Generated by cmake/cycles.cmake from the CSV files in data/cycles.\n")
  string(APPEND _src " * Do not edit: edit the CSV files or cmake/cycles.cmake instead. */\n")
  string(APPEND _src "#include <stddef.h>\n\n")
  string(APPEND _src "/* Must match the declaration in src/cycle.c. */\n")
  string(APPEND _src "struct lev_builtin_cycle {\n")
  string(APPEND _src "    const char *name;\n")
  string(APPEND _src "    const char *description;\n")
  string(APPEND _src "    const char *const *aliases; /* NULL-terminated */\n")
  string(APPEND _src "    const char *text;           /* NUL-terminated CSV text */\n")
  string(APPEND _src "    size_t text_len;\n")
  string(APPEND _src "};\n\n")
  string(APPEND _src "const struct lev_builtin_cycle *lev_builtin_cycle_table(size_t *count);\n")
  string(APPEND _src "const char *const *lev_builtin_cycle_name_list(void);\n\n")

  set(_table "")
  set(_names "")
  foreach(_name IN LISTS LEVSIM_CYCLE_NAMES)
    set(_csv "${_lev_cyc_dir}/${_name}.csv")
    if(NOT EXISTS "${_csv}")
      message(FATAL_ERROR "cycles.cmake: missing ${_csv}")
    endif()
    if(NOT DEFINED LEVSIM_CYCLE_DESC_${_name})
      message(FATAL_ERROR "cycles.cmake: no LEVSIM_CYCLE_DESC_${_name}")
    endif()
    string(MAKE_C_IDENTIFIER "${_name}" _id)

    file(READ "${_csv}" _hex HEX)
    string(LENGTH "${_hex}" _hexlen)
    math(EXPR _len "${_hexlen} / 2")
    string(REGEX REPLACE "${_byte}" "0x\\1," _hex "${_hex}")
    string(REGEX REPLACE "(${_line})" "\\1\n    " _hex "${_hex}")
    string(APPEND _src "static const unsigned char cycle_text_${_id}[] = {\n    ${_hex}0x00\n};\n")

    set(_alias_init "")
    foreach(_a IN LISTS LEVSIM_CYCLE_ALIASES_${_name})
      _lev_cyc_c_string(_q "${_a}")
      string(APPEND _alias_init "${_q}, ")
    endforeach()
    string(APPEND _src "static const char *const cycle_aliases_${_id}[] = { ${_alias_init}NULL };\n\n")

    set(_desc "${LEVSIM_CYCLE_DESC_${_name}}")
    set(_alist "${LEVSIM_CYCLE_ALIASES_${_name}}")
    if(_alist)
      string(REPLACE ";" ", " _alist "${_alist}")
      string(APPEND _desc "; aliases: ${_alist}")
    endif()
    _lev_cyc_c_string(_qname "${_name}")
    _lev_cyc_c_string(_qdesc "${_desc}")
    string(APPEND _table "    { ${_qname},\n      ${_qdesc},\n")
    string(APPEND _table "      cycle_aliases_${_id}, (const char *)cycle_text_${_id}, ${_len} },\n")
    string(APPEND _names "    ${_qname},\n")
  endforeach()

  string(APPEND _src "static const struct lev_builtin_cycle cycle_table[] = {\n${_table}};\n\n")
  string(APPEND _src "static const char *const cycle_names[] = {\n${_names}    NULL\n};\n\n")
  string(APPEND _src "const struct lev_builtin_cycle *lev_builtin_cycle_table(size_t *count)\n{\n")
  string(APPEND _src "    *count = sizeof cycle_table / sizeof cycle_table[0];\n")
  string(APPEND _src "    return cycle_table;\n}\n\n")
  string(APPEND _src "const char *const *lev_builtin_cycle_name_list(void)\n{\n")
  string(APPEND _src "    return cycle_names;\n}\n")

  # Write through a temporary so the real file keeps its time stamp when
  # nothing changed (configure_file COPYONLY copies only on a difference).
  file(WRITE "${out_file}.tmp" "${_src}")
  configure_file("${out_file}.tmp" "${out_file}" COPYONLY)
  file(REMOVE "${out_file}.tmp")
endfunction()

if(CMAKE_SCRIPT_MODE_FILE AND NOT CMAKE_PROJECT_NAME)
  if(NOT LEVSIM_CYCLES_OUT)
    message(FATAL_ERROR
      "usage: cmake -DLEVSIM_CYCLES_OUT=<file.c> -P cmake/cycles.cmake")
  endif()
  _lev_cyc_generate("${LEVSIM_CYCLES_OUT}")
else()
  set(_lev_cyc_out "${CMAKE_CURRENT_BINARY_DIR}/generated/levsim_cycles_data.c")
  set(_lev_cyc_deps "")
  foreach(_name IN LISTS LEVSIM_CYCLE_NAMES)
    list(APPEND _lev_cyc_deps "${_lev_cyc_dir}/${_name}.csv")
  endforeach()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
               ${_lev_cyc_deps} "${CMAKE_CURRENT_LIST_FILE}")
  _lev_cyc_generate("${_lev_cyc_out}")
  set(LEVSIM_CYCLE_SOURCES "${_lev_cyc_out}")
endif()
