# Driver for the consumer-project tests (cmake -P). Variables (all -D):
#   MODE        install | find_package | version | pkg_config | add_subdirectory
#   SOURCE_DIR  morphage source tree          BUILD_DIR  the current morphage build tree
#   PREFIX      temporary install prefix      WORK       scratch folder for consumer builds
#   GENERATOR   CMake generator               CXX        C++ compiler
#   VERSION     morphage's version (x.y.z)    PKG_CONFIG pkg-config executable (pkg_config mode)
cmake_minimum_required(VERSION 3.21)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "command failed (${rc}): ${cmd}\n--- stdout\n${out}\n--- stderr\n${err}")
  endif()
  set(run_out "${out}${err}" PARENT_SCOPE)
endfunction()

# Configures, builds and runs one consumer project; the program must report success.
function(consumer name src)
  set(bin ${WORK}/${name})
  file(REMOVE_RECURSE ${bin})
  run(${CMAKE_COMMAND} -S ${src} -B ${bin} -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX}
      -DCMAKE_BUILD_TYPE=Release ${ARGN})
  set(configure_out "${run_out}" PARENT_SCOPE)
  run(${CMAKE_COMMAND} --build ${bin})
  run(${bin}/consumer ${bin}/vertices.npy)
  if(NOT run_out MATCHES "morphage ${VERSION} consumer OK: 4 vertices, 2 faces")
    message(FATAL_ERROR "${name} consumer printed:\n${run_out}")
  endif()
  message(STATUS "${name}: ${run_out}")
endfunction()

if(MODE STREQUAL "install")
  file(REMOVE_RECURSE ${PREFIX})
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})
  foreach(f include/morphage/config.hpp include/morphage/traits/mesh_traits.hpp
            share/cmake/morphage/morphageConfig.cmake share/cmake/morphage/morphageConfigVersion.cmake
            share/cmake/morphage/morphageTargets.cmake share/pkgconfig/morphage.pc)
    if(NOT EXISTS ${PREFIX}/${f})
      message(FATAL_ERROR "install into ${PREFIX} did not produce ${f}")
    endif()
  endforeach()
  # The installed package must not point back into the source or build tree (a leaky config
  # works on the developer's machine and nowhere else).
  file(GLOB installed_cfg ${PREFIX}/share/cmake/morphage/*.cmake ${PREFIX}/share/pkgconfig/morphage.pc)
  foreach(f IN LISTS installed_cfg)
    file(READ ${f} text)
    foreach(tree ${SOURCE_DIR}/include ${BUILD_DIR})
      string(FIND "${text}" "${tree}" at)
      if(NOT at EQUAL -1)
        message(FATAL_ERROR "${f} refers to ${tree}")
      endif()
    endforeach()
  endforeach()
  message(STATUS "installed morphage ${VERSION} into ${PREFIX}")

elseif(MODE STREQUAL "find_package")
  consumer(find_package ${SOURCE_DIR}/tests/package/find_package -DCMAKE_PREFIX_PATH=${PREFIX}
           -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
  if(NOT configure_out MATCHES "found morphage ${VERSION} in ${PREFIX}/")
    message(FATAL_ERROR "find_package did not pick the installed package in ${PREFIX}:\n${configure_out}")
  endif()

elseif(MODE STREQUAL "version")
  # morphageConfigVersion.cmake: SameMinorVersion, so x.y is accepted and x.(y+1) is not.
  string(REGEX MATCH "^([0-9]+)\\.([0-9]+)" _ "${VERSION}")
  set(major ${CMAKE_MATCH_1})
  set(minor ${CMAKE_MATCH_2})
  math(EXPR next_minor "${minor} + 1")
  consumer(version_ok ${SOURCE_DIR}/tests/package/find_package -DCMAKE_PREFIX_PATH=${PREFIX}
           -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DMORPHAGE_VERSION_REQUEST=${major}.${minor})
  set(bin ${WORK}/version_too_new)
  file(REMOVE_RECURSE ${bin})
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/package/find_package -B ${bin} -G ${GENERATOR}
                          -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
                          -DMORPHAGE_VERSION_REQUEST=${major}.${next_minor}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "find_package(morphage ${major}.${next_minor}) accepted the installed ${VERSION}")
  endif()
  if(NOT "${out}${err}" MATCHES "version: ${VERSION}")
    message(FATAL_ERROR "find_package(morphage ${major}.${next_minor}) failed without naming the version:\n${out}${err}")
  endif()
  message(STATUS "version file: ${major}.${minor} accepted, ${major}.${next_minor} rejected")

elseif(MODE STREQUAL "pkg_config")
  set(ENV{PKG_CONFIG_PATH} ${PREFIX}/share/pkgconfig)
  run(${PKG_CONFIG} --modversion morphage)
  string(STRIP "${run_out}" modversion)
  if(NOT modversion STREQUAL VERSION)
    message(FATAL_ERROR "pkg-config --modversion morphage = '${modversion}', expected ${VERSION}")
  endif()
  run(${PKG_CONFIG} --cflags morphage)
  string(STRIP "${run_out}" cflags)
  # The -I that holds morphage/config.hpp must be the temporary prefix: the .pc file has to be
  # relocatable (prefix=${pcfiledir}/../..), not pinned to CMAKE_INSTALL_PREFIX at configure time.
  separate_arguments(cflag_list UNIX_COMMAND "${cflags}")
  file(REAL_PATH ${PREFIX}/include want)
  set(found "")
  foreach(flag IN LISTS cflag_list)
    if(flag MATCHES "^-I(.+)$")
      set(dir "${CMAKE_MATCH_1}")
      if(EXISTS "${dir}/morphage/config.hpp")
        file(REAL_PATH "${dir}" found)
        break()
      endif()
    endif()
  endforeach()
  if(NOT found STREQUAL want)
    message(FATAL_ERROR "pkg-config --cflags morphage = '${cflags}': the morphage headers it names ('${found}') "
                        "are not the installed ones in ${want}")
  endif()
  set(bin ${WORK}/pkg_config)
  file(REMOVE_RECURSE ${bin})
  file(MAKE_DIRECTORY ${bin})
  run(${CXX} -std=c++17 -O1 ${cflag_list} ${SOURCE_DIR}/tests/package/consumer/main.cpp -o ${bin}/consumer)
  run(${bin}/consumer ${bin}/vertices.npy)
  if(NOT run_out MATCHES "morphage ${VERSION} consumer OK")
    message(FATAL_ERROR "pkg-config consumer printed:\n${run_out}")
  endif()
  message(STATUS "pkg-config: ${cflags}")

elseif(MODE STREQUAL "add_subdirectory")
  consumer(add_subdirectory ${SOURCE_DIR}/tests/package/add_subdirectory -DMORPHAGE_SOURCE_DIR=${SOURCE_DIR})

else()
  message(FATAL_ERROR "run_consumer.cmake: unknown MODE '${MODE}'")
endif()
