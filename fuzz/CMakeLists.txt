# libFuzzer targets for fdof's loaders and option parser, a project of its own:
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz -j2
# (scripts/fuzz.sh does this, makes the seed corpora and runs every target).
cmake_minimum_required(VERSION 3.20)
project(fdof_fuzz LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ (got ${CMAKE_CXX_COMPILER_ID})")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")

get_filename_component(FDOF_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

# Every undefined behaviour is fatal: a fuzzer that only prints it would let it pass.
set(FDOF_SANITIZERS address,undefined)
set(FDOF_SANITIZE_FLAGS -fsanitize=${FDOF_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)

include(${FDOF_ROOT}/cmake/packages.cmake)

# The sources the loaders and the option parser are made of (not the renderer, which the
# targets never reach), instrumented for coverage and the sanitizers.
set(FDOF_FUZZ_SOURCES core/error.cpp core/load_gltf.cpp core/load_obj.cpp core/scene.cpp core/texture.cpp
                      app/cli/options.cpp)
list(TRANSFORM FDOF_FUZZ_SOURCES PREPEND ${FDOF_ROOT}/)
add_library(fdof_fuzz_lib STATIC ${FDOF_FUZZ_SOURCES})
target_include_directories(fdof_fuzz_lib PUBLIC ${FDOF_ROOT})
target_compile_definitions(fdof_fuzz_lib PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_compile_options(fdof_fuzz_lib PUBLIC -fsanitize=fuzzer-no-link ${FDOF_SANITIZE_FLAGS})
target_link_libraries(fdof_fuzz_lib PUBLIC ${FDOF_PACKAGE_TARGETS})

foreach(target fuzz_gltf fuzz_obj fuzz_cli)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_link_libraries(${target} PRIVATE fdof_fuzz_lib)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer ${FDOF_SANITIZE_FLAGS})
endforeach()
