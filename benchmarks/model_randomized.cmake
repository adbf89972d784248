# bench_model_randomized: also the BLAS-backed build (bench_model_randomized_blas), as bench_model.
include(${CMAKE_CURRENT_LIST_DIR}/model.cmake)
