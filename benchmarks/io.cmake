# Peer for bench_io: tinyobjloader (Debian libtinyobjloader-dev), read in the same binary as
# morphage's OBJ reader so the ratio comes from one run.
find_package(tinyobjloader CONFIG QUIET)
if(TARGET tinyobjloader::tinyobjloader)
  target_link_libraries(bench_${name} PRIVATE tinyobjloader::tinyobjloader)
  target_compile_definitions(bench_${name} PRIVATE MORPHAGE_HAVE_TINYOBJLOADER=1)
else()
  message(STATUS "bench_io: tinyobjloader not found, its baseline is left out")
endif()
