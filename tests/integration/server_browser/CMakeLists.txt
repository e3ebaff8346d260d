# Browser test (issue 6, acceptance 3): headless Debian chromium driven by
# playwright-core (npm, server/web) loads the viewer from an in-process
# gateway fed with 25 fps synthetic mesh frames.
hullcast_add_test(NAME e2e_server_browser SOURCES browser_test.cc
                  LIBS hullcast_server opencv_imgcodecs LABEL e2e TIMEOUT 180 SERIAL)
