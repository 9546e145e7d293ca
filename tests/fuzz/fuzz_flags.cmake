# Included by the top-level CMakeLists before any library when ARTIQN_FUZZ is ON, so every
# library the fuzz targets link carries libFuzzer's coverage hooks and the sanitizers; the
# targets themselves add -fsanitize=fuzzer (libFuzzer's main) in tests/fuzz/CMakeLists.txt.
# Clang only: libFuzzer is part of clang's compiler-rt (Debian: libclang-rt-14-dev).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ARTIQN_FUZZ needs clang (CXX=clang++-14); scripts/fuzz configures it")
endif()
# -O1 keeps the inputs per second high while leaving the code close to its source for the
# reports; line tables are enough for symbolized stacks. Assertions stay on (no NDEBUG): an
# Eigen or standard-library assertion is a finding too.
add_compile_options(-O1 -gline-tables-only -fno-omit-frame-pointer
                    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
