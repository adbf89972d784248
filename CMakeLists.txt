cmake_minimum_required(VERSION 3.21)  # PROJECT_IS_TOP_LEVEL
project(morphage VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++17 algorithms for statistical 3D face modeling and aging simulation")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(MORPHAGE_BUILD_TESTS      "Build the Catch2 test suite"          ${PROJECT_IS_TOP_LEVEL})
option(MORPHAGE_BUILD_EXAMPLES   "Build the morphage CLI and examples"  ${PROJECT_IS_TOP_LEVEL})
option(MORPHAGE_BUILD_BENCHMARKS "Build the Google Benchmark programs"  ${PROJECT_IS_TOP_LEVEL})
option(MORPHAGE_INSTALL          "Generate install rules"               ${PROJECT_IS_TOP_LEVEL})
option(MORPHAGE_USE_OPENMP       "Link OpenMP for morphage::parallel_for" ON)
option(MORPHAGE_WITH_HDF5        "Build the optional morphage::hdf5 target (statismo files)" ON)
option(MORPHAGE_WITH_MATIO       "Build the optional morphage::matio target (BFM 2009 .mat)" ON)
option(MORPHAGE_WITH_BLAS        "Build the optional morphage::blas target (CBLAS + LAPACKE kernels)" ON)
option(MORPHAGE_WARNINGS_AS_ERRORS "Treat warnings as errors in project targets" OFF)

# ccache makes repeated builds of the same sources (CI after a session, a second preset) cheap.
option(MORPHAGE_USE_CCACHE "Compile the project's own targets through ccache when it is installed" ${PROJECT_IS_TOP_LEVEL})
if(MORPHAGE_USE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(MORPHAGE_CCACHE ccache)
  if(MORPHAGE_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${MORPHAGE_CCACHE})
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# nanoflann ships a CMake config on Debian; stb is a bare header directory.
find_package(nanoflann QUIET)
find_path(MORPHAGE_NANOFLANN_INCLUDE_DIR nanoflann.hpp)
find_path(MORPHAGE_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb)
if(NOT MORPHAGE_NANOFLANN_INCLUDE_DIR)
  message(FATAL_ERROR "morphage: nanoflann.hpp not found (Debian: libnanoflann-dev)")
endif()
if(NOT MORPHAGE_STB_INCLUDE_DIR)
  message(FATAL_ERROR "morphage: stb_image.h not found (Debian: libstb-dev)")
endif()

add_library(morphage INTERFACE)
add_library(morphage::morphage ALIAS morphage)
target_compile_features(morphage INTERFACE cxx_std_17)
target_include_directories(morphage INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(morphage SYSTEM INTERFACE
  $<BUILD_INTERFACE:${MORPHAGE_NANOFLANN_INCLUDE_DIR}>
  $<BUILD_INTERFACE:${MORPHAGE_STB_INCLUDE_DIR}>)
target_link_libraries(morphage INTERFACE Eigen3::Eigen)

if(MORPHAGE_USE_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    target_link_libraries(morphage INTERFACE OpenMP::OpenMP_CXX)
  endif()
endif()

# Optional HDF5 backend for statismo / Basel Face Model 2017 files.
if(MORPHAGE_WITH_HDF5)
  enable_language(C)  # FindHDF5 probes with a C program
  find_package(HDF5 COMPONENTS C QUIET)
  if(HDF5_FOUND)
    add_library(morphage_hdf5 INTERFACE)
    add_library(morphage::hdf5 ALIAS morphage_hdf5)
    target_link_libraries(morphage_hdf5 INTERFACE morphage ${HDF5_C_LIBRARIES})
    target_include_directories(morphage_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS})
    target_compile_definitions(morphage_hdf5 INTERFACE MORPHAGE_HAVE_HDF5=1)
  endif()
endif()
# Optional matio backend for Basel Face Model 2009 .mat files.
if(MORPHAGE_WITH_MATIO)
  find_library(MORPHAGE_MATIO_LIBRARY matio)
  find_path(MORPHAGE_MATIO_INCLUDE_DIR matio.h)
  if(MORPHAGE_MATIO_LIBRARY AND MORPHAGE_MATIO_INCLUDE_DIR)
    add_library(morphage_matio INTERFACE)
    add_library(morphage::matio ALIAS morphage_matio)
    target_link_libraries(morphage_matio INTERFACE morphage ${MORPHAGE_MATIO_LIBRARY})
    target_include_directories(morphage_matio SYSTEM INTERFACE ${MORPHAGE_MATIO_INCLUDE_DIR})
    target_compile_definitions(morphage_matio INTERFACE MORPHAGE_HAVE_MATIO=1)
  endif()
endif()

# Optional BLAS/LAPACK backend for the large dense kernels (PCA builds): CBLAS and LAPACKE,
# OpenBLAS preferred. Consumers opt in per target by linking morphage::blas.
if(MORPHAGE_WITH_BLAS)
  set(BLA_VENDOR OpenBLAS)
  find_package(BLAS QUIET)
  if(NOT BLAS_FOUND)
    unset(BLA_VENDOR)
    find_package(BLAS QUIET)
  endif()
  find_package(LAPACK QUIET)
  find_path(MORPHAGE_CBLAS_INCLUDE_DIR cblas.h PATH_SUFFIXES openblas)
  find_path(MORPHAGE_LAPACKE_INCLUDE_DIR lapacke.h PATH_SUFFIXES openblas)
  find_library(MORPHAGE_LAPACKE_LIBRARY lapacke)
  if(BLAS_FOUND AND LAPACK_FOUND AND MORPHAGE_CBLAS_INCLUDE_DIR AND MORPHAGE_LAPACKE_INCLUDE_DIR AND MORPHAGE_LAPACKE_LIBRARY)
    add_library(morphage_blas INTERFACE)
    add_library(morphage::blas ALIAS morphage_blas)
    target_link_libraries(morphage_blas INTERFACE morphage ${MORPHAGE_LAPACKE_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
    target_include_directories(morphage_blas SYSTEM INTERFACE ${MORPHAGE_CBLAS_INCLUDE_DIR} ${MORPHAGE_LAPACKE_INCLUDE_DIR})
    target_compile_definitions(morphage_blas INTERFACE MORPHAGE_USE_BLAS=1)
  endif()
endif()

# Warnings for the project's own targets (never forced on consumers).
add_library(morphage_project_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(morphage_project_warnings INTERFACE -Wall -Wextra -Wpedantic)
  if(MORPHAGE_WARNINGS_AS_ERRORS)
    target_compile_options(morphage_project_warnings INTERFACE -Werror)
  endif()
endif()

if(MORPHAGE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(MORPHAGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MORPHAGE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(MORPHAGE_INSTALL)
  install(DIRECTORY include/morphage DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS morphage EXPORT morphageTargets)
  install(EXPORT morphageTargets NAMESPACE morphage::
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/morphage)
  configure_package_config_file(cmake/morphageConfig.cmake.in
    ${PROJECT_BINARY_DIR}/morphageConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/morphage)
  # Header-only: the version file must not pin the architecture.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/morphageConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/morphageConfig.cmake ${PROJECT_BINARY_DIR}/morphageConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/morphage)
  configure_file(cmake/morphage.pc.in ${PROJECT_BINARY_DIR}/morphage.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/morphage.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
endif()
