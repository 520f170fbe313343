cmake_minimum_required(VERSION 3.25)
project(fbn VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FBN_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(FBN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FBN_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
                    -Wcast-align -Woverloaded-virtual)
# GCC 12's -Wrestrict misfires on std::string concatenation at -O2/-O3 (GCC bug 105651).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(FBN_WERROR)
  add_compile_options(-Werror)
endif()
if(FBN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # The sanitizers' instrumentation makes GCC's -Wmaybe-uninitialized misfire inside libstdc++
  # (std::regex, std::function); the Release build keeps the warning as an error.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/Dependencies.cmake)

# Modules (docs/architecture.md, the dependency rule):
#   fbn_nav -> Eigen, OpenCV                     (no other module of ours)
#   fbn_sim -> fbn_nav, Bullet, OSMesa, yaml-cpp (never robot/)
#   robot/  -> one target per folder; the navigator, the HAL and the B12 and video backends use
#              fbn_nav only, never fbn_sim (tests dependency_rule and link_rule)
add_subdirectory(nav)
add_subdirectory(sim)
add_subdirectory(robot)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
