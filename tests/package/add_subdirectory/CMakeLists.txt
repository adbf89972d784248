# Downstream project vendoring morphage's source tree: add_subdirectory + morphage::morphage.
cmake_minimum_required(VERSION 3.21)
project(morphage_add_subdirectory_consumer LANGUAGES CXX)

if(NOT MORPHAGE_SOURCE_DIR)
  message(FATAL_ERROR "pass -DMORPHAGE_SOURCE_DIR=<morphage source tree>")
endif()
add_subdirectory(${MORPHAGE_SOURCE_DIR} morphage)

# Not top level: morphage's own tests, examples and benchmarks must stay out of the consumer.
foreach(t test_core morphage_cli morphage_header_check)
  if(TARGET ${t})
    message(FATAL_ERROR "add_subdirectory(morphage) defined its own target ${t}; its options should default to PROJECT_IS_TOP_LEVEL")
  endif()
endforeach()

add_executable(consumer ${CMAKE_CURRENT_SOURCE_DIR}/../consumer/main.cpp)
target_link_libraries(consumer PRIVATE morphage::morphage)
