# The browser viewer (issue 9): three.js, esbuild and playwright-core from npm,
# pinned by package-lock.json, installed with `npm ci` into the build tree and
# bundled into ONE classic (IIFE) script, web/dist/skelcap-viewer.js, that
# `skelcap view` copies next to the page's data (file:// blocks ES modules).
# Re-run only when package.json, package-lock.json or web/src change.
find_program(SKELCAP_NODE node)
find_program(SKELCAP_NPM npm)
if(NOT SKELCAP_NODE OR NOT SKELCAP_NPM)
  message(FATAL_ERROR
    "skelcap: the browser viewer (web/) is built with node and npm, and "
    "node='${SKELCAP_NODE}' npm='${SKELCAP_NPM}' were not found: run "
    "`bash scripts/install-deps.sh` (installs nodejs and npm) or put them on PATH.")
endif()
execute_process(COMMAND ${SKELCAP_NODE} --version OUTPUT_VARIABLE node_version
                OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE node_rc)
string(REGEX REPLACE "^v([0-9]+).*" "\\1" node_major "${node_version}")
if(NOT node_rc EQUAL 0 OR node_major LESS 18)
  message(FATAL_ERROR "skelcap: the browser viewer needs node >= 18, ${SKELCAP_NODE} is '${node_version}'")
endif()

set(web_src ${CMAKE_CURRENT_SOURCE_DIR})
set(web_bin ${CMAKE_BINARY_DIR}/web)
set(SKELCAP_WEB_DIST_DIR ${web_bin}/dist PARENT_SCOPE)
file(MAKE_DIRECTORY ${web_bin})

add_custom_command(
  OUTPUT ${web_bin}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${web_src}/package.json ${web_src}/package-lock.json ${web_bin}
  COMMAND ${SKELCAP_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${web_bin}/npm-ci.stamp
  WORKING_DIRECTORY ${web_bin}
  DEPENDS ${web_src}/package.json ${web_src}/package-lock.json
  COMMENT "web: npm ci (three, esbuild, playwright-core as pinned in web/package-lock.json)"
  VERBATIM)

file(GLOB web_sources CONFIGURE_DEPENDS ${web_src}/src/*.js ${web_src}/src/*.html)
add_custom_command(
  OUTPUT ${web_bin}/dist/skelcap-viewer.js ${web_bin}/dist/index.html
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${web_bin}/node_modules
          ${web_bin}/node_modules/.bin/esbuild ${web_src}/src/main.js --bundle --format=iife
          --minify --target=es2020 --log-level=warning --outfile=${web_bin}/dist/skelcap-viewer.js
  COMMAND ${CMAKE_COMMAND} -E copy ${web_src}/src/index.html ${web_bin}/dist/index.html
  DEPENDS ${web_bin}/npm-ci.stamp ${web_sources}
  COMMENT "web: esbuild -> ${web_bin}/dist/skelcap-viewer.js"
  VERBATIM)
add_custom_target(skelcap_web ALL DEPENDS ${web_bin}/dist/skelcap-viewer.js ${web_bin}/dist/index.html)

# The headless Chromium test (Debian's chromium driven by playwright-core):
# copied into the build tree so that it resolves node_modules there.
# measure_load.mjs gives the load-time figures of docs/results/viewer.md.
configure_file(${web_src}/test/measure_load.mjs ${web_bin}/test/measure_load.mjs COPYONLY)
if(SKELCAP_BUILD_TESTS)
  configure_file(${web_src}/test/viewer_browser_test.mjs ${web_bin}/test/viewer_browser_test.mjs COPYONLY)
  add_test(NAME viewer/browser_test
           COMMAND ${SKELCAP_NODE} ${web_bin}/test/viewer_browser_test.mjs
                   --skelcap $<TARGET_FILE:skelcap>
                   --work ${CMAKE_BINARY_DIR}/test_tmp/viewer_browser_test)
  set_tests_properties(viewer/browser_test PROPERTIES TIMEOUT 300)
endif()
