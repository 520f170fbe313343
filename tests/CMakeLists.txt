include(GoogleTest)

set(FBN_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "External data (Middlebury, Moving AI); tests skip with a message where it is absent")

# Each tests/<module>/*_test.cc is one GoogleTest binary linked against that module's target
# (tests/robot/<folder>/ mirror robot/<folder>/), labelled "unit" or "scenario" and the module.
set(fbn_test_modules nav sim robot/output robot/hal robot/b12 robot/video robot/navigator
    robot/sim_backend robot/remote robot/session robot/eval robot/cli)
set(fbn_test_libraries_nav fbn_nav)
set(fbn_test_libraries_sim fbn_sim)
set(fbn_test_libraries_robot/output fbn_output)
set(fbn_test_libraries_robot/hal fbn_hal)
# The driver is tested against the emulator, and against the simulator's ground truth.
set(fbn_test_libraries_robot/b12 fbn_b12 fbn_b12_emulator fbn_sim_backend)
set(fbn_test_libraries_robot/video fbn_video)
set(fbn_test_libraries_robot/navigator fbn_navigator fbn_sim_backend)
set(fbn_test_libraries_robot/sim_backend fbn_sim_backend)
# The links are tested on loopback with the simulator served through them.
set(fbn_test_libraries_robot/remote fbn_remote fbn_sim_backend)
set(fbn_test_libraries_robot/session fbn_session fbn_sim_backend)
set(fbn_test_libraries_robot/eval fbn_eval)
set(fbn_test_libraries_robot/cli fbn_cli)
foreach(module ${fbn_test_modules})
  get_filename_component(label ${module} NAME)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${fbn_test_libraries_${module}} GTest::gtest
                          GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      FBN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      FBN_SHARED_DATA_DIR="${FBN_SHARED_DATA_DIR}"
      FBN_BINARY_PATH="$<TARGET_FILE:fbn>"
      $<$<BOOL:${FBN_SANITIZE}>:FBN_TEST_SANITIZED>)
    # *_scenario_test.cc run whole simulated scenes: Release only, not under the sanitizers.
    # They run alone (RUN_SERIAL): one of them times two parallel jobs against one.
    if(name MATCHES "_scenario_test$")
      gtest_discover_tests(${name} PROPERTIES LABELS "scenario;${label}" RUN_SERIAL TRUE
                           DISCOVERY_TIMEOUT 60)
    else()
      gtest_discover_tests(${name} PROPERTIES LABELS "unit;${label}" DISCOVERY_TIMEOUT 60)
    endif()
  endforeach()
endforeach()

# A smoke subset of the scenario suite (docs/suite.md) that fits CI: three scenes, two at a time.
add_test(NAME suite_smoke
         COMMAND fbn suite ${PROJECT_SOURCE_DIR}/scenes/empty_room.yaml
                 ${PROJECT_SOURCE_DIR}/scenes/paper_room.yaml
                 ${PROJECT_SOURCE_DIR}/scenes/cylinders.yaml
                 --jobs 2 --timeout 300 --out ${CMAKE_BINARY_DIR}/suite_smoke
                 --junit ${CMAKE_BINARY_DIR}/suite_smoke.xml)
set_tests_properties(suite_smoke PROPERTIES LABELS "scenario" RUN_SERIAL TRUE)

# The dependency rule of docs/architecture.md, checked on the sources.
add_test(NAME dependency_rule
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule.cmake)
set_tests_properties(dependency_rule PROPERTIES LABELS "unit")
add_test(NAME link_rule
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/link_rule
                 -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/link_rule.cmake)
set_tests_properties(link_rule PROPERTIES LABELS "unit")

# Benchmarks: each tests/bench/*_bench.cc is a Google Benchmark binary; ctest smoke-runs it once.
if(FBN_BUILD_BENCHMARKS)
  file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${benches})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE fbn_eval fbn_remote fbn_sim fbn_nav benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE FBN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0)
    set_tests_properties(${name}_smoke PROPERTIES LABELS "bench")
  endforeach()
endif()
