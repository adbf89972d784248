# bench_capture: the numpy peer of the photometric-stereo benchmark runs in the system python
# (numpy comes from the Debian package python3-numpy).
find_program(MORPHAGE_BENCH_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MORPHAGE_BENCH_PYTHON)
  find_program(MORPHAGE_BENCH_PYTHON python3)
endif()
if(MORPHAGE_BENCH_PYTHON)
  target_compile_definitions(bench_${name} PRIVATE MORPHAGE_PYTHON="${MORPHAGE_BENCH_PYTHON}")
endif()
