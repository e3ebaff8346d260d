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

# `cmake --install build` (default prefix /usr/local): the executable, the
# viewer with its three.js from npm, and the deploy configs and systemd units
# (deploy/systemd/*.service expect these paths).
install(TARGETS hullcast RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/server/web/ DESTINATION share/hullcast/web
        PATTERN "package*.json" EXCLUDE PATTERN "playwright-core" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/configs/ DESTINATION share/hullcast/configs
        PATTERN "*.in" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/systemd/ DESTINATION lib/systemd/system)
