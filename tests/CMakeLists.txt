include(GoogleTest)

set(FBN_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "External data (Middlebury, Moving AI); tests skip with a message where it is absent")

# Each tests/<module>/*_test.cc is one GoogleTest binary linked against that module.
foreach(module nav sim robot)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE fbn_${module} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      FBN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      FBN_SHARED_DATA_DIR="${FBN_SHARED_DATA_DIR}"
      FBN_BINARY_PATH="$<TARGET_FILE:fbn>")
    gtest_discover_tests(${name} PROPERTIES LABELS "unit;${module}" DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()

# The dependency rule of docs/architecture.md, checked on the sources.
add_test(NAME dependency_rule
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule.cmake)
set_tests_properties(dependency_rule PROPERTIES LABELS "unit")

# Benchmarks: each tests/bench/*_bench.cc is a Google Benchmark binary; ctest smoke-runs it once.
if(FBN_BUILD_BENCHMARKS)
  file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${benches})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE fbn_robot fbn_sim fbn_nav benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE FBN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0)
    set_tests_properties(${name}_smoke PROPERTIES LABELS "bench")
  endforeach()
endif()
