# The dependency rule of DESIGN.md §3: proto → core; every stage → core, proto;
# no stage library includes or links another stage library.
# The link libraries of every project library are written at generate time, so the
# test checks what CMake really links, and it scans the sources for includes.
set(stage_libs core proto capture recon tracking simulator server)
set(lines "")
foreach(lib ${stage_libs})
  if(TARGET hullcast_${lib})
    string(APPEND lines "${lib}: $<JOIN:$<TARGET_PROPERTY:hullcast_${lib},LINK_LIBRARIES>,;>\n")
  endif()
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/link_libraries.txt CONTENT "${lines}")
hullcast_add_test(NAME deps_dependency_rule_test SOURCES dependency_rule_test.cc LIBS hullcast_core LABEL unit)
target_compile_definitions(deps_dependency_rule_test PRIVATE
    HULLCAST_LINK_LIBRARIES_FILE="${CMAKE_CURRENT_BINARY_DIR}/link_libraries.txt")
