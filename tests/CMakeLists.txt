# Tests mirror include/morphage: tests/<module>/*.test.cpp become one executable per module
# (few translation units, because Eigen-heavy files compile slowly). Cases tagged [slow] run
# only in the "slow" ctest label, which the default run excludes (ctest -LE slow).
find_package(Catch2 2 REQUIRED)
# numpy/scipy/h5py come from Debian packages, i.e. for the system interpreter; prefer it over
# any pyenv/venv python3 earlier on PATH.
find_program(MORPHAGE_PYTHON_EXECUTABLE python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MORPHAGE_PYTHON_EXECUTABLE)
  find_program(MORPHAGE_PYTHON_EXECUTABLE python3)
endif()

add_library(morphage_catch_main OBJECT support/catch_main.cpp)
target_link_libraries(morphage_catch_main PUBLIC Catch2::Catch2)

set(MORPHAGE_TEST_MODULES core traits adaptors linalg optim geometry image io model learn fitting
    registration capture wrinkle render aging synth conformance cli)
# Few, large translation units compile much faster than many small ones (Eigen-heavy headers are
# parsed and instantiated once per unit), so each module's test files are compiled as unity
# batches. Test files keep their helpers in anonymous namespaces with distinct names.
option(MORPHAGE_TEST_UNITY_BUILD "Compile each test executable as unity batches" ON)
set(MORPHAGE_TEST_UNITY_BATCH 4 CACHE STRING "Test files per unity translation unit")
foreach(module IN LISTS MORPHAGE_TEST_MODULES)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.test.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(test_${module} ${sources} $<TARGET_OBJECTS:morphage_catch_main>)
  target_link_libraries(test_${module} PRIVATE morphage::morphage Catch2::Catch2 morphage_project_warnings)
  foreach(opt hdf5 matio)
    if(TARGET morphage::${opt})
      target_link_libraries(test_${module} PRIVATE morphage::${opt})
    endif()
  endforeach()
  if(module STREQUAL "model" AND TARGET morphage::blas)
    target_link_libraries(test_${module} PRIVATE morphage::blas)  # both kernel sets are compared
  endif()
  target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(MORPHAGE_TEST_UNITY_BUILD)
    set_target_properties(test_${module} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${MORPHAGE_TEST_UNITY_BATCH})
    # A file that compiles stb itself (its own STB_IMAGE_IMPLEMENTATION) must stay alone.
    foreach(src IN LISTS sources)
      file(STRINGS ${src} own_stb REGEX "define STB_IMAGE(_WRITE)?_IMPLEMENTATION" LIMIT_COUNT 1)
      if(own_stb)
        set_source_files_properties(${src} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
      endif()
    endforeach()
  endif()
  target_compile_definitions(test_${module} PRIVATE
    MORPHAGE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    MORPHAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MORPHAGE_FETCHED_DATA_DIR="${PROJECT_SOURCE_DIR}/build/data"
    MORPHAGE_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    MORPHAGE_PYTHON="${MORPHAGE_PYTHON_EXECUTABLE}"
    MORPHAGE_CLI="${PROJECT_BINARY_DIR}/bin/morphage")
  if(module STREQUAL "cli" AND TARGET morphage_cli)
    add_dependencies(test_${module} morphage_cli)  # tests/cli drives the command as users do
  endif()
  add_test(NAME ${module} COMMAND test_${module} "~[slow]" --warn NoAssertions)
  add_test(NAME ${module}_slow COMMAND test_${module} "[slow]")
  set_tests_properties(${module}_slow PROPERTIES LABELS slow)
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Every public header compiles on its own (and warning-free) under the configured standard.
file(GLOB_RECURSE public_headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
     ${PROJECT_SOURCE_DIR}/include/morphage/*.hpp)
set(header_sources)
foreach(h IN LISTS public_headers)
  if((h MATCHES "hdf5" OR h MATCHES "^morphage/aging/") AND NOT TARGET morphage::hdf5)
    continue()
  endif()
  if(h MATCHES "matio|bfm2009" AND NOT TARGET morphage::matio)
    continue()
  endif()
  string(MAKE_C_IDENTIFIER ${h} id)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include <${h}>\n#include <${h}>  // include guard\nint ${id}_anchor() { return 0; }\n")
  list(APPEND header_sources ${src})
endforeach()
add_library(morphage_header_check OBJECT ${header_sources})
target_link_libraries(morphage_header_check PRIVATE morphage::morphage morphage_project_warnings)
foreach(opt hdf5 matio)
  if(TARGET morphage::${opt})
    target_link_libraries(morphage_header_check PRIVATE morphage::${opt})
  endif()
endforeach()
# Only parsing matters here: no optimisation or debug info, so the check stays cheap.
target_compile_options(morphage_header_check PRIVATE -Werror -O0 -g0)
# scripts/test.sh leaves it out of `all` (CI builds it explicitly, under C++20) to keep CI in time.
option(MORPHAGE_HEADER_CHECK_IN_ALL "Build the header self-containment check with the default target" ON)
if(NOT MORPHAGE_HEADER_CHECK_IN_ALL)
  set_target_properties(morphage_header_check PROPERTIES EXCLUDE_FROM_ALL ON)
endif()

# Compile-fail tests: an unadapted type must produce the documented diagnostic.
file(GLOB compile_fail_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/*.cpp)
get_target_property(eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(compile_fail_includes)
foreach(dir IN ITEMS ${eigen_inc} ${MORPHAGE_NANOFLANN_INCLUDE_DIR} ${MORPHAGE_STB_INCLUDE_DIR})
  if(NOT dir STREQUAL "/usr/include")  # -isystem /usr/include breaks #include_next in libstdc++
    list(APPEND compile_fail_includes -isystem ${dir})
  endif()
endforeach()
foreach(src IN LISTS compile_fail_sources)
  get_filename_component(name ${src} NAME_WE)
  file(STRINGS ${src} expect REGEX "^// expect: ")
  string(REPLACE "// expect: " "" expect "${expect}")
  add_test(NAME compile_fail_${name}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -I${PROJECT_SOURCE_DIR}/include
                   ${compile_fail_includes} ${src})
  set_tests_properties(compile_fail_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}")
endforeach()

# The progression page of `morphage age` in headless Chromium (tests/browser/README.md): a fixture
# page from examples/cli/progression_page.hpp, driven by tests/browser/check_progression_page.js
# through puppeteer-core. It FAILS (never skips) when node, Chromium or tests/browser/node_modules
# is missing, saying to run scripts/install-deps.sh.
add_executable(progression_page_fixture ${CMAKE_CURRENT_SOURCE_DIR}/browser/progression_page_fixture.cpp)
target_link_libraries(progression_page_fixture PRIVATE morphage::morphage morphage_project_warnings)
find_program(MORPHAGE_NODE_EXECUTABLE node)
if(NOT MORPHAGE_NODE_EXECUTABLE)
  set(MORPHAGE_NODE_EXECUTABLE node)  # looked up again when the test runs; the test says so if absent
endif()
add_test(NAME progression_page_browser
         COMMAND sh -c "\"$1\" \"$2\" || exit 1; command -v \"$3\" >/dev/null 2>&1 || { echo \"progression_page_browser: FAIL: node not found; run scripts/install-deps.sh\" >&2; exit 1; }; exec \"$3\" \"$4\" \"$2\" 25,47.5,70"
                 progression_page_browser $<TARGET_FILE:progression_page_fixture>
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp/progression_page.html ${MORPHAGE_NODE_EXECUTABLE}
                 ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_progression_page.js)
set_tests_properties(progression_page_browser PROPERTIES LABELS browser TIMEOUT 120)

add_subdirectory(fuzz)  # libFuzzer targets; only with clang, excluded from `all`

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/package/CMakeLists.txt)
  add_subdirectory(package)
endif()
