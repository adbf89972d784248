# bench_model: additionally build bench_model_blas, the same benchmarks with Eigen's products
# routed to the system BLAS (OpenBLAS on Debian) via EIGEN_USE_BLAS, defined for this target only.
find_package(BLAS QUIET)
if(BLAS_FOUND AND NOT TARGET bench_${name}_blas)
  add_executable(bench_${name}_blas ${src})
  set_target_properties(bench_${name}_blas PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_include_directories(bench_${name}_blas PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(bench_${name}_blas PRIVATE morphage::morphage benchmark::benchmark morphage_project_warnings ${BLAS_LIBRARIES})
  target_compile_definitions(bench_${name}_blas PRIVATE EIGEN_USE_BLAS)
endif()
