cmake_minimum_required(VERSION 3.20)
project(fdof LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(FDOF_BUILD_VIEWER "Build the OpenGL viewer" ON)
# x86-64-v2 (SSE4.1/4.2, POPCNT) rounds, floors and blends in one instruction each: the analysis
# runs 5% faster, and renders are the same bit for bit as for the baseline x86-64. Every
# executable checks the processor first (core/processor_check.cpp). Empty: any x86-64.
set(FDOF_ARCH_FLAGS "-march=x86-64-v2" CACHE STRING "Instruction set flags for x86-64 builds (empty: the baseline x86-64)")
set(FDOF_SANITIZE "" CACHE STRING "Build with -fsanitize=<value>: address,undefined or thread (make sanitize)")

if(FDOF_SANITIZE)
  # Undefined behaviour aborts the test that shows it instead of printing and going on.
  add_compile_options(-fsanitize=${FDOF_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FDOF_SANITIZE})
endif()

include(${CMAKE_SOURCE_DIR}/cmake/packages.cmake)

# The processor check, linked into every executable (below), for the baseline x86-64 itself.
add_library(fdof_processor_check OBJECT ${CMAKE_SOURCE_DIR}/core/processor_check.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND FDOF_ARCH_FLAGS)
  separate_arguments(FDOF_ARCH_FLAG_LIST UNIX_COMMAND "${FDOF_ARCH_FLAGS}")
  add_compile_options(${FDOF_ARCH_FLAG_LIST})
  if(FDOF_ARCH_FLAGS MATCHES "x86-64-v2")
    target_compile_definitions(fdof_processor_check PRIVATE FDOF_NEEDS_X86_64_V2)
  endif()
  target_compile_options(fdof_processor_check PRIVATE -march=x86-64)
endif()

# core: the renderer library. No GL here.
file(GLOB FDOF_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/core/*.cpp)
list(FILTER FDOF_CORE_SOURCES EXCLUDE REGEX "(_test|processor_check)\\.cpp$")
add_library(fdof_core STATIC ${FDOF_CORE_SOURCES})
target_include_directories(fdof_core PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(fdof_core PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
target_compile_definitions(fdof_core PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(fdof_core PUBLIC ${FDOF_PACKAGE_TARGETS})

# fdof: the command line. Its parsing and commands are a library so tests and fuzzers reach them.
file(GLOB FDOF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/cli/*.cpp)
list(FILTER FDOF_CLI_SOURCES EXCLUDE REGEX "(_test|main)\\.cpp$")
add_library(fdof_cli STATIC ${FDOF_CLI_SOURCES})
target_link_libraries(fdof_cli PUBLIC fdof_core)
add_executable(fdof ${CMAKE_SOURCE_DIR}/app/cli/main.cpp)
target_link_libraries(fdof PRIVATE fdof_cli fdof_processor_check)

# The viewer's logic that needs no GL (render sessions, scripts): a library so tests reach it.
set(FDOF_VIEWER_LOGIC_NAMES render_session script settings reference false_colour)
list(TRANSFORM FDOF_VIEWER_LOGIC_NAMES PREPEND ${CMAKE_SOURCE_DIR}/app/viewer/ OUTPUT_VARIABLE FDOF_VIEWER_LOGIC_SOURCES)
list(TRANSFORM FDOF_VIEWER_LOGIC_SOURCES APPEND .cpp)
add_library(fdof_viewer_logic STATIC ${FDOF_VIEWER_LOGIC_SOURCES})
target_link_libraries(fdof_viewer_logic PUBLIC fdof_core)

# fdof-view: the interactive viewer.
if(FDOF_BUILD_VIEWER)
  find_package(glfw3 3.3 CONFIG REQUIRED)
  find_package(OpenGL REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  file(GLOB FDOF_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/viewer/*.cpp)
  list(FILTER FDOF_VIEWER_SOURCES EXCLUDE REGEX "_test\\.cpp$")
  list(REMOVE_ITEM FDOF_VIEWER_SOURCES ${FDOF_VIEWER_LOGIC_SOURCES})
  add_executable(fdof-view ${FDOF_VIEWER_SOURCES})
  target_link_libraries(fdof-view PRIVATE fdof_viewer_logic PkgConfig::IMGUI glfw OpenGL::GL fdof_processor_check)
  target_compile_definitions(fdof-view PRIVATE FDOF_SHADER_DIR="${CMAKE_SOURCE_DIR}/shaders")
endif()

# One gtest runner for every foo_test.cpp.
enable_testing()
find_package(GTest REQUIRED)
file(GLOB FDOF_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/core/*_test.cpp ${CMAKE_SOURCE_DIR}/app/cli/*_test.cpp ${CMAKE_SOURCE_DIR}/app/viewer/*_test.cpp
  ${CMAKE_SOURCE_DIR}/tests/*_test.cpp)
add_executable(fdof_tests ${FDOF_TEST_SOURCES})
target_link_libraries(fdof_tests PRIVATE fdof_cli fdof_viewer_logic GTest::gtest GTest::gtest_main fdof_processor_check)
target_compile_definitions(fdof_tests PRIVATE
  FDOF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  FDOF_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
  FDOF_CLI_PATH="$<TARGET_FILE:fdof>")
add_dependencies(fdof_tests fdof)
include(GoogleTest)
# The tests' scratch files (gtest's TempDir()) go in the build tree, not the machine's /tmp:
# what a failed or interrupted run leaves is then the build's to clear.
set(FDOF_TEST_TMPDIR ${CMAKE_BINARY_DIR}/test_tmp)
file(MAKE_DIRECTORY ${FDOF_TEST_TMPDIR})
add_custom_command(TARGET fdof_tests POST_BUILD COMMAND ${CMAKE_COMMAND} -E make_directory ${FDOF_TEST_TMPDIR})
gtest_discover_tests(fdof_tests WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "TEST_TMPDIR=${FDOF_TEST_TMPDIR}/")

# Benchmarks.
file(GLOB FDOF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
if(FDOF_BENCH_SOURCES)
  add_executable(fdof_bench ${FDOF_BENCH_SOURCES})
  target_link_libraries(fdof_bench PRIVATE fdof_core fdof_processor_check)
  target_compile_definitions(fdof_bench PRIVATE FDOF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                FDOF_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
                                                FDOF_CLI_PATH="$<TARGET_FILE:fdof>")
endif()

# The viewer under Xvfb, scripted (needs xvfb-run, installed by scripts/install-deps.sh).
if(FDOF_BUILD_VIEWER)
  add_test(NAME viewer_smoke COMMAND bash ${CMAKE_SOURCE_DIR}/tests/viewer_smoke.sh $<TARGET_FILE:fdof-view> ${CMAKE_SOURCE_DIR}
                                     $<TARGET_FILE:fdof_screenshot_check>)
  set_tests_properties(viewer_smoke PROPERTIES TIMEOUT 300)
  # Reads the viewer's screenshots back for the viewer tests.
  add_executable(fdof_screenshot_check ${CMAKE_SOURCE_DIR}/tests/screenshot_check.cpp)
  target_link_libraries(fdof_screenshot_check PRIVATE fdof_viewer_logic)
  add_dependencies(fdof-view fdof_screenshot_check)
  # Real mouse input (xdotool): it needs the X server to itself, so it runs alone.
  add_test(NAME viewer_input COMMAND bash ${CMAKE_SOURCE_DIR}/tests/viewer_input.sh $<TARGET_FILE:fdof-view> ${CMAKE_SOURCE_DIR}
                                     $<TARGET_FILE:fdof_screenshot_check>)
  set_tests_properties(viewer_input PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  add_test(NAME viewer_stress COMMAND bash ${CMAKE_SOURCE_DIR}/tests/viewer_stress.sh $<TARGET_FILE:fdof-view> ${CMAKE_SOURCE_DIR}
                                      $<TARGET_FILE:fdof_screenshot_check>)
  set_tests_properties(viewer_stress PROPERTIES TIMEOUT 600)
  if(FDOF_SANITIZE MATCHES "address")
    # Mesa's software GL driver is unloaded (dlclose) before LeakSanitizer looks, so the few
    # allocations it keeps have no module left to suppress them by. The viewer tests still run
    # under AddressSanitizer; the render worker's leaks are checked by the RenderSession tests.
    set_tests_properties(viewer_smoke viewer_input viewer_stress PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
endif()

# The built-in scenes are the generator's output, byte for byte.
find_program(PYTHON3 python3)
if(PYTHON3)
  add_test(NAME scenes_match_generator COMMAND ${PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/make_scenes.py --check)
  set_tests_properties(scenes_match_generator PROPERTIES TIMEOUT 300)
endif()
