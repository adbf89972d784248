# bench_model: additionally build bench_model_blas, the same benchmarks with the morphage::blas
# backend (CBLAS + LAPACKE, OpenBLAS on Debian), when it was found.
if(TARGET morphage::blas AND NOT TARGET bench_${name}_blas)
  add_executable(bench_${name}_blas ${src})
  set_target_properties(bench_${name}_blas PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_include_directories(bench_${name}_blas PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(bench_${name}_blas PRIVATE morphage::blas benchmark::benchmark morphage_project_warnings)
endif()
