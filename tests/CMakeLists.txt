find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# hullcast_add_test(NAME <name> SOURCES <files...> LIBS <libs...> LABEL unit|integration|e2e
#                   [TIMEOUT s] [SERIAL])
# Every test runs with the project root as working directory, so it finds
# ../shared/data relative to it (the shared folder beside the checkout).
function(hullcast_add_test)
  cmake_parse_arguments(T "SERIAL" "NAME;LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
      HULLCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HULLCAST_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(props LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT})
  if(T_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${T_NAME}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60
      PROPERTIES ${props})
endfunction()

# hullcast_add_bench(NAME <name> SOURCES <files...> LIBS <libs...>): built, not run by CTest.
function(hullcast_add_bench)
  cmake_parse_arguments(B "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE ${B_LIBS} benchmark::benchmark)
  target_compile_definitions(${B_NAME} PRIVATE HULLCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# Layout: unit/<folder>/, integration/<name>/, bench/<name>/, e2e/, fuzz/.
# Each folder of tests owns its CMakeLists.txt; picked up when present.
file(GLOB test_dirs LIST_DIRECTORIES true
     ${CMAKE_CURRENT_SOURCE_DIR}/unit/* ${CMAKE_CURRENT_SOURCE_DIR}/integration/*
     ${CMAKE_CURRENT_SOURCE_DIR}/bench/* ${CMAKE_CURRENT_SOURCE_DIR}/e2e ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
foreach(d ${test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
