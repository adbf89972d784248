# libFuzzer targets for every reader (clang only). scripts/fuzz.sh builds and runs the same
# sources without CMake; here they are built when the compiler is clang, e.g. with
#   cmake -DCMAKE_CXX_COMPILER=clang++ ... && cmake --build . --target fuzz_obj
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  return()
endif()
foreach(fmt obj ply off npy image json inr libsvm landmarks cameras lights scene hdr curves model_dirs)
  add_executable(fuzz_${fmt} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${fmt}.cpp)
  target_link_libraries(fuzz_${fmt} PRIVATE morphage::morphage)
  target_compile_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${fmt} PROPERTIES EXCLUDE_FROM_ALL ON)
endforeach()
