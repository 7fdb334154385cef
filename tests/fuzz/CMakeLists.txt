# Fuzz targets (libFuzzer + ASan + UBSan). A separate project, built with clang:
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ -DRP_MAIN_BUILD=build
# It compiles the estimator core and the process's node from source with the sanitizers and uses
# the generated message headers and liblcm of the main build.
cmake_minimum_required(VERSION 3.20)
project(roadprofile_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(RP_MAIN_BUILD "" CACHE PATH "the main CMake build folder (for generated LCM headers)")
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(lcm 1.5.3 REQUIRED CONFIG)
set(RP_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../../cpp)
file(GLOB_RECURSE RP_CORE_SOURCES ${RP_SRC}/core/*.cpp)
set(FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
add_library(rp_fuzz_core STATIC ${RP_CORE_SOURCES} ${RP_SRC}/estimator/message_codec.cpp ${RP_SRC}/estimator/estimator_node.cpp)
target_include_directories(rp_fuzz_core PUBLIC ${RP_SRC} ${RP_MAIN_BUILD}/lcmtypes)
target_link_libraries(rp_fuzz_core PUBLIC Eigen3::Eigen lcm)
target_compile_options(rp_fuzz_core PUBLIC -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g -O1)
foreach(t fuzz_estimator_messages fuzz_log_reader)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE rp_fuzz_core)
  target_compile_options(${t} PRIVATE ${FLAGS})
  target_link_options(${t} PRIVATE ${FLAGS})
endforeach()
