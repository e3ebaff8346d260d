# The hullcast executable links every library (DESIGN.md §3); each subcommand is
# its own cmd_*.cc file that registers itself.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(hullcast ${app_sources})
set(app_libs hullcast_core)
foreach(lib proto capture recon tracking simulator server)
  if(TARGET hullcast_${lib})
    list(APPEND app_libs hullcast_${lib})
  endif()
endforeach()
target_link_libraries(hullcast PRIVATE ${app_libs} CLI11::CLI11)
