# Downstream project using an installed morphage: find_package + morphage::morphage.
cmake_minimum_required(VERSION 3.16)
project(morphage_find_package_consumer LANGUAGES CXX)

set(MORPHAGE_VERSION_REQUEST "" CACHE STRING "version to ask find_package for (empty: any)")
find_package(morphage ${MORPHAGE_VERSION_REQUEST} REQUIRED)
message(STATUS "found morphage ${morphage_VERSION} in ${morphage_DIR}")
if(NOT TARGET morphage::morphage)
  message(FATAL_ERROR "morphageConfig.cmake did not define morphage::morphage")
endif()

add_executable(consumer ${CMAKE_CURRENT_SOURCE_DIR}/../consumer/main.cpp)
target_link_libraries(consumer PRIVATE morphage::morphage)
