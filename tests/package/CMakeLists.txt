# Consumer projects (included by tests/CMakeLists.txt): a downstream project must be able to use
# morphage (a) installed, through find_package and through pkg-config, and (b) vendored, through
# add_subdirectory. Each test configures, builds and runs tests/package/consumer/main.cpp;
# run_consumer.cmake holds the steps. Labels: package.
set(pkg_script ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set(pkg_work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(pkg_args
  "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}" "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
  "-DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix" "-DWORK=${pkg_work}"
  "-DGENERATOR=${CMAKE_GENERATOR}" "-DCXX=${CMAKE_CXX_COMPILER}" "-DVERSION=${PROJECT_VERSION}")
set(pkg_tests)

if(MORPHAGE_INSTALL)
  # `cmake --install` of this build tree into build/.../tests/package/prefix.
  add_test(NAME package_install COMMAND ${CMAKE_COMMAND} ${pkg_args} -DMODE=install -P ${pkg_script})
  set_tests_properties(package_install PROPERTIES FIXTURES_SETUP morphage_prefix)
  add_test(NAME package_find_package COMMAND ${CMAKE_COMMAND} ${pkg_args} -DMODE=find_package -P ${pkg_script})
  add_test(NAME package_version COMMAND ${CMAKE_COMMAND} ${pkg_args} -DMODE=version -P ${pkg_script})
  set_tests_properties(package_find_package package_version PROPERTIES FIXTURES_REQUIRED morphage_prefix)
  list(APPEND pkg_tests package_install package_find_package package_version)
  find_program(MORPHAGE_PKG_CONFIG_EXECUTABLE pkg-config)
  if(MORPHAGE_PKG_CONFIG_EXECUTABLE)
    add_test(NAME package_pkg_config COMMAND ${CMAKE_COMMAND} ${pkg_args} -DMODE=pkg_config
             "-DPKG_CONFIG=${MORPHAGE_PKG_CONFIG_EXECUTABLE}" -P ${pkg_script})
    set_tests_properties(package_pkg_config PROPERTIES FIXTURES_REQUIRED morphage_prefix)
    list(APPEND pkg_tests package_pkg_config)
  else()
    message(WARNING "pkg-config not found: the pkg-config consumer test is skipped (Debian: pkg-config)")
  endif()
endif()

add_test(NAME package_add_subdirectory COMMAND ${CMAKE_COMMAND} ${pkg_args} -DMODE=add_subdirectory -P ${pkg_script})
list(APPEND pkg_tests package_add_subdirectory)

set_tests_properties(${pkg_tests} PROPERTIES LABELS package TIMEOUT 900)
