# Browser test of `dexpbd report` (docs/report.md): only when Chromium is installed
# (scripts/install-deps.sh installs it). Three tests, two as fixtures of the third:
#   report_workdir  a small work folder made by the real pipeline (make_workdir.sh)
#   report_npm      playwright-core (tests/report/package-lock.json) into the build tree
#   report_browser  dexpbd report + headless Chromium checks; screenshots in
#                   ${CMAKE_BINARY_DIR}/report_screenshots/
find_program(DEXPBD_CHROMIUM NAMES chromium chromium-browser)
find_program(DEXPBD_NODE node)
find_program(DEXPBD_NPM npm)
if(NOT DEXPBD_CHROMIUM OR NOT DEXPBD_NODE OR NOT DEXPBD_NPM)
  message(STATUS "tests/report: chromium, node or npm not found: the browser test of dexpbd "
                 "report is not added (bash scripts/install-deps.sh installs them)")
  return()
endif()

set(DEXPBD_REPORT_TEST_DIR ${CMAKE_BINARY_DIR}/tests/report)
set(DEXPBD_REPORT_TEST_WORK ${DEXPBD_REPORT_TEST_DIR}/work)
set(DEXPBD_REPORT_TEST_NPM ${DEXPBD_REPORT_TEST_DIR}/npm)
file(MAKE_DIRECTORY ${DEXPBD_REPORT_TEST_NPM})

add_test(NAME report_workdir
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/make_workdir.sh $<TARGET_FILE:dexpbd>
          ${DEXPBD_REPORT_TEST_WORK} ${PROJECT_SOURCE_DIR}/datasets)
set_tests_properties(report_workdir PROPERTIES FIXTURES_SETUP report_workdir TIMEOUT 900
  LABELS report)

add_test(NAME report_npm
  COMMAND ${CMAKE_COMMAND} -E chdir ${DEXPBD_REPORT_TEST_NPM} sh -c
          "cp '${CMAKE_CURRENT_LIST_DIR}/package.json' '${CMAKE_CURRENT_LIST_DIR}/package-lock.json' . && '${DEXPBD_NPM}' ci --ignore-scripts --no-audit --no-fund --loglevel=error")
set_tests_properties(report_npm PROPERTIES FIXTURES_SETUP report_npm TIMEOUT 300 LABELS report)

add_test(NAME report_browser
  COMMAND ${DEXPBD_NODE} ${CMAKE_CURRENT_LIST_DIR}/browser_test.mjs
          --dexpbd $<TARGET_FILE:dexpbd> --workdir ${DEXPBD_REPORT_TEST_WORK}
          --datasets ${PROJECT_SOURCE_DIR}/datasets --modules ${DEXPBD_REPORT_TEST_NPM}
          --chromium ${DEXPBD_CHROMIUM} --screenshots ${CMAKE_BINARY_DIR}/report_screenshots)
set_tests_properties(report_browser PROPERTIES FIXTURES_REQUIRED "report_workdir;report_npm"
  TIMEOUT 300 LABELS report)
