# bench_wrinkle: ITK's BSplineScatteredDataPointSetToImageFilter as the peer of
# BSplineScatteredApprox, when ITK is installed (Debian: libinsighttoolkit5-dev). Only the
# modules that filter needs are loaded, which keeps ITK's configuration quick.
find_package(ITK QUIET COMPONENTS ITKImageGrid ITKCommon)
if(ITK_FOUND)
  # target-scoped (ITK_USE_FILE would add include directories to every benchmark)
  target_include_directories(bench_${name} SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
  target_link_libraries(bench_${name} PRIVATE ${ITK_LIBRARIES})
  target_compile_definitions(bench_${name} PRIVATE MORPHAGE_BENCH_HAVE_ITK=1)
  message(STATUS "bench_wrinkle: ITK ${ITK_VERSION} found, comparing against BSplineScatteredDataPointSetToImageFilter")
else()
  message(STATUS "bench_wrinkle: ITK not found, B-spline peer comparison disabled")
endif()
