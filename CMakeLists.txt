cmake_minimum_required(VERSION 3.20)
project(xgdrl LANGUAGES CXX)

# Release by default: the simulator and the learner step are the product.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(XGDRL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(XGDRL_NATIVE "Compile for the build machine's CPU (-march=native)" ON)

set(XGDRL_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as -fsanitize takes them (address,undefined or thread); empty: none")

include(cmake/XgdrlHelpers.cmake)

option(XGDRL_FUZZ "Build the libFuzzer targets in fuzz/ (clang; orchestration/fuzz.sh)" OFF)
if(XGDRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "XGDRL_FUZZ needs clang (CXX=clang++-14)")
  endif()
  # Coverage for libFuzzer in every library; ASan and UBSan catch what a
  # decoder does wrong before it crashes.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

if(XGDRL_SANITIZE)
  # Every finding stops the process (no recovery), so a test cannot pass past
  # one; frame pointers keep the reports' stacks whole.
  add_compile_options(-fsanitize=${XGDRL_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${XGDRL_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(box2d REQUIRED)
find_package(Protobuf REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of files (common/atomic_file.h; libpng's own dependency)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

if(XGDRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Dependency order: common -> proto -> env, nn -> roles -> tools, tests.
foreach(dir common proto transport monitoring accounting env nn agent replay actor learner explainer eval orchestration bench fuzz)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(XGDRL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
