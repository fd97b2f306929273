# dexpbd report: the front end (apps/report/src) is bundled at build time with libraries
# vendored from the npm registry (package-lock.json: three, uPlot, cytoscape; esbuild bundles)
# and embedded in the dexpbd binary, which writes self-contained HTML. Nothing is committed
# from node_modules; `npm ci` runs in the build tree. See docs/report.md.
find_program(DEXPBD_NODE node)
find_program(DEXPBD_NPM npm)
if(NOT DEXPBD_NODE OR NOT DEXPBD_NPM)
  message(FATAL_ERROR
    "dexpbd report needs Node.js and npm at build time to vendor its front-end libraries "
    "(three, uPlot, cytoscape) from the npm registry: node='${DEXPBD_NODE}' npm='${DEXPBD_NPM}'. "
    "Install them (bash scripts/install-deps.sh installs the Debian packages nodejs npm) or put "
    "node and npm on PATH, then configure again.")
endif()

set(DEXPBD_REPORT_SRC ${CMAKE_CURRENT_LIST_DIR})
set(DEXPBD_REPORT_NPM ${CMAKE_CURRENT_BINARY_DIR}/report_npm)
file(MAKE_DIRECTORY ${DEXPBD_REPORT_NPM})

# npm ci: exactly the locked versions, no install scripts (esbuild's JS API finds its binary
# in the @esbuild/<platform> package without its postinstall step).
add_custom_command(
  OUTPUT ${DEXPBD_REPORT_NPM}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${DEXPBD_REPORT_SRC}/package.json
          ${DEXPBD_REPORT_SRC}/package-lock.json ${DEXPBD_REPORT_NPM}
  COMMAND ${DEXPBD_NPM} ci --ignore-scripts --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${DEXPBD_REPORT_NPM}/npm-ci.stamp
  WORKING_DIRECTORY ${DEXPBD_REPORT_NPM}
  DEPENDS ${DEXPBD_REPORT_SRC}/package.json ${DEXPBD_REPORT_SRC}/package-lock.json
  COMMENT "npm ci: the report's front-end libraries (apps/report/package-lock.json)"
  VERBATIM)

add_custom_command(
  OUTPUT ${DEXPBD_REPORT_NPM}/bundle.js
  COMMAND ${DEXPBD_NODE} ${DEXPBD_REPORT_SRC}/build.mjs ${DEXPBD_REPORT_NPM}
          ${DEXPBD_REPORT_NPM}/bundle.js
  DEPENDS ${DEXPBD_REPORT_NPM}/npm-ci.stamp ${DEXPBD_REPORT_SRC}/build.mjs
          ${DEXPBD_REPORT_SRC}/src/main.js
  COMMENT "esbuild: bundling the report's front end"
  VERBATIM)

set(DEXPBD_REPORT_ASSETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp)
add_custom_command(
  OUTPUT ${DEXPBD_REPORT_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${DEXPBD_REPORT_ASSETS_CPP} -DNPM_DIR=${DEXPBD_REPORT_NPM}
          -DTEMPLATE=${DEXPBD_REPORT_SRC}/src/template.html
          -DBUNDLE=${DEXPBD_REPORT_NPM}/bundle.js
          -DREPORT_CSS=${DEXPBD_REPORT_SRC}/src/report.css
          -DUPLOT_CSS=${DEXPBD_REPORT_NPM}/node_modules/uplot/dist/uPlot.min.css
          -P ${DEXPBD_REPORT_SRC}/embed.cmake
  DEPENDS ${DEXPBD_REPORT_SRC}/embed.cmake ${DEXPBD_REPORT_NPM}/bundle.js
          ${DEXPBD_REPORT_SRC}/src/template.html ${DEXPBD_REPORT_SRC}/src/report.css
          ${DEXPBD_REPORT_NPM}/npm-ci.stamp
  COMMENT "Embedding the report's front end in the dexpbd binary"
  VERBATIM)

target_sources(dexpbd_app PRIVATE
  ${DEXPBD_REPORT_ASSETS_CPP}
  ${CMAKE_CURRENT_SOURCE_DIR}/src/report_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/report_html.cpp)
target_include_directories(dexpbd_app PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
