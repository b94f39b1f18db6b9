cmake_minimum_required(VERSION 3.18)
project(swarmtrack LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SWARMTRACK_PYTHON "Build the Python module" ON)
option(SWARMTRACK_TESTS "Build the C++ unit tests" OFF)
option(SWARMTRACK_BENCH "Build the benchmark binary" ON)
option(SWARMTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Threads REQUIRED)

if(SWARMTRACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # GCC optimises UBSan's checks in the kinematics' always-inlined frame helpers for minutes at -O1
  # (kinematics.cpp: 113 s on a busy machine), seconds at -O0; the sanitizers check the same code either way.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/kinematics.cpp PROPERTIES COMPILE_OPTIONS -O0)
endif()

# The core: pure C++17 over Eigen, OpenCV and threads; linked by the module, the bench and the tests.
file(GLOB_RECURSE SWARMTRACK_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
add_library(swarmtrack_core STATIC ${SWARMTRACK_CORE_SOURCES})
target_include_directories(swarmtrack_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(swarmtrack_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads)
# No errno from the maths library: lets sqrt vectorise (nothing reads errno).
target_compile_options(swarmtrack_core PRIVATE -Wall -Wextra -fno-math-errno)
# x86-64-v2 (SSE4.2, every x86-64 CPU since about 2009) gives floor/ceil/round as single instructions;
# hot loops add AVX2/AVX-512 variants chosen at run time (swarmtrack/simd.hpp); -march=native is an
# option for a build that stays on its machine. Never FMA contraction, so results are the same on every
# x86-64 machine and match the NumPy reference.
option(SWARMTRACK_NATIVE "Compile with -march=native" OFF)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=x86-64-v2 SWARMTRACK_HAS_X86_64_V2)
target_compile_options(swarmtrack_core PUBLIC -ffp-contract=off)
if(SWARMTRACK_NATIVE)
  target_compile_options(swarmtrack_core PUBLIC -march=native)
elseif(SWARMTRACK_HAS_X86_64_V2)
  target_compile_options(swarmtrack_core PUBLIC -march=x86-64-v2)
endif()

# The vectorised kernels (cpp/kernels: the likelihood's outlines and sample sums, the kinematics' angles
# and 8-pose lanes, the joint-limit and self-intersection tests, the normals, the searches' velocities,
# the features' pixel loops and edge-map rows), compiled once per x86-64 level and chosen at run time
# through one table (kernel_dispatch.cpp), the only CPU dispatch;
# -fno-trapping-math lets the compiler turn their selects into vector blends and changes no result.
set(SWARMTRACK_KERNEL_FLAGS -O3 -ffp-contract=off -fno-math-errno -fno-trapping-math)
file(GLOB SWARMTRACK_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/kernels/*.cpp)
# One variant only (the portable one) when the levels are not compared: the ThreadSanitizer build, whose
# tests run threads, not levels, and compiles the kernels once instead of three times.
option(SWARMTRACK_KERNEL_LEVELS "Compile the kernels once per x86-64 level (else once, portable)" ON)
if(SWARMTRACK_KERNEL_LEVELS AND SWARMTRACK_HAS_X86_64_V2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  foreach(level v2 v3 v4)
    add_library(swarmtrack_kernels_${level} OBJECT ${SWARMTRACK_KERNEL_SOURCES})
    target_include_directories(swarmtrack_kernels_${level} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
    target_compile_options(swarmtrack_kernels_${level} PRIVATE ${SWARMTRACK_KERNEL_FLAGS} -march=x86-64-${level})
    target_compile_definitions(swarmtrack_kernels_${level} PRIVATE SWARMTRACK_ISA=isa_${level})
    target_sources(swarmtrack_core PRIVATE $<TARGET_OBJECTS:swarmtrack_kernels_${level}>)
  endforeach()
  target_compile_definitions(swarmtrack_core PUBLIC SWARMTRACK_KERNELS_PER_LEVEL)  # the tests compare levels
else()
  add_library(swarmtrack_kernels_portable OBJECT ${SWARMTRACK_KERNEL_SOURCES})
  target_include_directories(swarmtrack_kernels_portable PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
  target_compile_options(swarmtrack_kernels_portable PRIVATE ${SWARMTRACK_KERNEL_FLAGS})
  target_compile_definitions(swarmtrack_kernels_portable PRIVATE SWARMTRACK_ISA=isa_portable)
  target_sources(swarmtrack_core PRIVATE $<TARGET_OBJECTS:swarmtrack_kernels_portable>)
endif()

if(SWARMTRACK_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB SWARMTRACK_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/bindings/*.cpp)
  pybind11_add_module(_core ${SWARMTRACK_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE swarmtrack_core)
  install(TARGETS _core LIBRARY DESTINATION swarmtrack)
endif()

if(SWARMTRACK_BENCH)
  add_executable(swarmtrack_bench bench/bench_main.cpp)
  target_link_libraries(swarmtrack_bench PRIVATE swarmtrack_core)
  target_include_directories(swarmtrack_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  if(SWARMTRACK_PYTHON)
    # Shipped inside the package so `swarmtrack bench` can run it: <site-packages>/swarmtrack/bin/.
    install(TARGETS swarmtrack_bench RUNTIME DESTINATION swarmtrack/bin)
  endif()
endif()

if(SWARMTRACK_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # Extra compile options of the test files only (the sanitizer builds pass -Og, the Release test build
  # -O1: the Makefile says why).
  set(SWARMTRACK_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the C++ test files")
  file(GLOB SWARMTRACK_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/tests/*.cpp)
  add_executable(swarmtrack_tests ${SWARMTRACK_TEST_SOURCES})
  # The tests that run threads (the Makefile's TSAN_TESTS), for the ThreadSanitizer build: only the files
  # that hold them, so that build compiles less.
  set(SWARMTRACK_THREAD_TEST_SOURCES cpp/tests/test_thread_pool.cpp cpp/tests/test_fast_paths_exact.cpp
      cpp/tests/test_trackers.cpp cpp/tests/test_body_model.cpp cpp/tests/test_features_exact.cpp
      cpp/tests/test_frame_reader.cpp)
  add_executable(swarmtrack_thread_tests EXCLUDE_FROM_ALL ${SWARMTRACK_THREAD_TEST_SOURCES})
  foreach(t swarmtrack_tests swarmtrack_thread_tests)
    target_link_libraries(${t} PRIVATE swarmtrack_core GTest::gtest_main)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
    target_compile_options(${t} PRIVATE ${SWARMTRACK_TEST_COMPILE_OPTIONS})
  endforeach()
  include(GoogleTest)
  gtest_discover_tests(swarmtrack_tests DISCOVERY_TIMEOUT 60)
endif()
