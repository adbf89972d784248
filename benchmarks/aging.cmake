# The aging benchmark builds its synthetic population from the committed canonical face.
target_compile_definitions(bench_${name} PRIVATE MORPHAGE_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                MORPHAGE_BENCH_TMP_DIR="${PROJECT_BINARY_DIR}")
