# libFuzzer target (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DQUAVCTL_BUILD_FUZZ=ON
add_executable(fuzz_cascade fuzz_cascade.cpp)
target_link_libraries(fuzz_cascade PRIVATE quavctl::quavctl)
target_compile_definitions(fuzz_cascade PRIVATE QUAVCTL_PRINTED_FORMS)  # it fuzzes the printed forms too
target_compile_options(fuzz_cascade PRIVATE -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(fuzz_cascade PRIVATE -fsanitize=fuzzer,address,undefined)
