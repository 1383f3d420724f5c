# SPDX-License-Identifier: MIT
# The HTML report (scripts/make_report.py) on synthetic compare and sweep folders, checked in
# headless Chromium; `ctest -L report` runs them. The scripts need Debian's python3 with
# python3-matplotlib and python3-numpy (not a pyenv/venv python3 earlier on PATH), and Chromium.
find_program(CUBERELIEF_REPORT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH
  DOC "Debian's python3, with python3-matplotlib and python3-numpy, for scripts/make_report.py")
find_program(CUBERELIEF_CHROMIUM NAMES chromium chromium-browser
  DOC "Chromium, for the headless check of the report page")

set(REPORT_SCRIPT ${PROJECT_SOURCE_DIR}/scripts/make_report.py)
set(FIXTURE ${CMAKE_CURRENT_BINARY_DIR}/fixture)
set(HERE ${CMAKE_CURRENT_SOURCE_DIR})

# A test whose tool is missing fails and says why, rather than passing or vanishing.
function(report_test_missing name)
  string(JOIN "" why ${ARGN})
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} "-DMESSAGE=${why}" -P ${HERE}/missing_tool.cmake)
  set_tests_properties(${name} PROPERTIES LABELS report)
endfunction()

set(PY_TESTS report_fixture report_make_single report_make_multi report_make_sweep
  report_make_broken report_make_old report_bad_malformed report_bad_missing_key
  report_bad_no_report report_text_single report_text_multi report_text_old)
set(CHROMIUM_TESTS report_chromium_single report_chromium_multi report_chromium_broken_image
  report_chromium_old)

if(NOT CUBERELIEF_REPORT_PYTHON)
  message(WARNING "/usr/bin/python3 not found: the report tests will fail "
    "(apt-get install python3 python3-matplotlib python3-numpy)")
  foreach(t IN LISTS PY_TESTS CHROMIUM_TESTS)
    report_test_missing(${t} "/usr/bin/python3 was not found when CMake configured: install "
      "python3 python3-matplotlib python3-numpy and configure again")
  endforeach()
  return()
endif()

execute_process(COMMAND ${CUBERELIEF_REPORT_PYTHON} -c "import matplotlib, numpy"
  RESULT_VARIABLE MATPLOTLIB_MISSING OUTPUT_QUIET ERROR_QUIET)
if(MATPLOTLIB_MISSING)
  # The tests still run and fail, with make_report.py naming the missing module.
  message(WARNING "${CUBERELIEF_REPORT_PYTHON} cannot import matplotlib and numpy: the report "
    "tests will fail (apt-get install python3-matplotlib python3-numpy)")
endif()
set(PY ${CUBERELIEF_REPORT_PYTHON})

# Fixture: every test below reads the folders make_fixture.py writes (see its docstring).
add_test(NAME report_fixture COMMAND ${PY} ${HERE}/make_fixture.py ${FIXTURE})
set_tests_properties(report_fixture PROPERTIES FIXTURES_SETUP report_fixture)

add_test(NAME report_make_single COMMAND ${PY} ${REPORT_SCRIPT} ${FIXTURE}/bunny)
set_tests_properties(report_make_single PROPERTIES FIXTURES_SETUP report_single_page)
add_test(NAME report_make_multi COMMAND ${PY} ${REPORT_SCRIPT}
  ${FIXTURE}/bunny ${FIXTURE}/armadillo ${FIXTURE}/sweep -o ${FIXTURE}/all
  --title "cuberelief accuracy (synthetic fixture)")
set_tests_properties(report_make_multi PROPERTIES FIXTURES_SETUP report_multi_page)
add_test(NAME report_make_sweep COMMAND ${PY} ${REPORT_SCRIPT} ${FIXTURE}/sweep)
# The broken fixture lacks one image: the page is still written, with a warning naming it.
add_test(NAME report_make_broken COMMAND ${PY} ${HERE}/expect_exit.py --rc 0
  --output "warning: [^\n]*view_06/relief/shaded.png: no such image" -- ${PY} ${REPORT_SCRIPT} ${FIXTURE}/broken)
set_tests_properties(report_make_broken PROPERTIES FIXTURES_SETUP report_broken_page)

# Files written before multi-layer maps (no max_layers, single_layer_bytes, by_cell_class) still
# make a page: read as K = 1.
add_test(NAME report_make_old COMMAND ${PY} ${REPORT_SCRIPT}
  ${FIXTURE}/old ${FIXTURE}/old_sweep -o ${FIXTURE}/old_page)
set_tests_properties(report_make_old PROPERTIES FIXTURES_SETUP report_old_page)

# What the pages say about max layers: K and its cost, where the errors are, K = 1 against K = 4.
set(TEXT ${PY} ${HERE}/check_page_text.py)
add_test(NAME report_text_single COMMAND ${TEXT} ${FIXTURE}/bunny/index.html
  --has "layers K = 4 crossings per texel line \\([0-9,]+ extra layers; [0-9.]+× the [0-9.]+ MiB"
  --has " MiB of single-layer maps\\); [0-9,]+ crossings beyond K \\(not stored\\)"
  --has "0 orientation breaks"
  --has "bytes [0-9.]+ MiB held by a backend \\(maps [0-9.]+ MiB, skip tables [0-9.]+ MiB\\), [0-9.]+ times the mesh's 1\\.29 MiB"
  --has "Where the errors are cell class primary reflected, same rays hits bad bad % hits bad bad %"
  --has "G, base case [0-9][ab]? [0-9,]+ [0-9,]+ [0-9.]+%"
  --has "all classes [0-9,]+ [0-9,]+ [0-9.]+%"
  --has "Reconstruction per level of detail level map size vertices faces cracks"
  --has "1 32 350,000 675,000 16,000 9\\.85 ")
set_tests_properties(report_text_single PROPERTIES FIXTURES_REQUIRED report_single_page)
add_test(NAME report_text_multi COMMAND ${TEXT} ${FIXTURE}/all/index.html
  --has "K = 1 crossing per texel line \\(single-layer maps, as in the paper\\); 48,213"
  --has "48,213 crossings beyond K \\(not stored\\), 1,379 orientation breaks"
  --has "runs 16: K = 1, 4 crossings per texel line × N = 4, 8 × T = 16, 32, 64, 128"
  --has "K = 1, N = 4: the primary p99 position error does not fall monotonically"
  --has "K = 4, N = 8: the primary p99 position error falls monotonically"
  --has "At N = 8, T = 64, K = 4 cuts primary p99 from [0-9.]+% to [0-9.]+% for 1\\.[0-9]+× the"
  --has "At N = 4, T = 16, K = 1 and K > 1 cannot be compared: the K = 1 run has no both"
  --has "K grid N T G cells domain faces extra layers storage bytes vs single layer"
  --has "model faces K N T storage bytes vs single layer")
set_tests_properties(report_text_multi PROPERTIES FIXTURES_REQUIRED report_multi_page)
add_test(NAME report_text_old COMMAND ${TEXT} ${FIXTURE}/old_page/index.html
  --has "K = 1 crossing per texel line \\(report.json records no layers; read as K = 1\\)"
  --has "runs 8: K = 1 crossing per texel line"
  --has "1 8 64 194 582 – [0-9.]+ MiB 1\\.00×"
  --lacks "Where the errors are" --lacks "Single-layer against multi-layer"
  --lacks "Reconstruction per level"
  --lacks "orientation breaks" --lacks "held by a backend")
set_tests_properties(report_text_old PROPERTIES FIXTURES_REQUIRED report_old_page)

# Bad input: exit status 3, a message naming the file and the key, and no index.html.
set(EXPECT ${PY} ${HERE}/expect_exit.py --rc 3)
add_test(NAME report_bad_malformed COMMAND ${EXPECT}
  --output "bad_malformed/report.json: not valid JSON" --absent ${FIXTURE}/bad_malformed/index.html
  -- ${PY} ${REPORT_SCRIPT} ${FIXTURE}/bad_malformed)
add_test(NAME report_bad_missing_key COMMAND ${EXPECT}
  --output "bad_missing_key/report.json: key 'views\\[1\\]\\.primary\\.position_error': missing key"
  --absent ${FIXTURE}/bad_missing_key/index.html
  -- ${PY} ${REPORT_SCRIPT} ${FIXTURE}/bad_missing_key)
add_test(NAME report_bad_no_report COMMAND ${EXPECT}
  --output "bad_no_report/report.json: no such file" --absent ${FIXTURE}/bad_no_report/index.html
  -- ${PY} ${REPORT_SCRIPT} ${FIXTURE}/bad_no_report)

foreach(t IN LISTS PY_TESTS)
  set_property(TEST ${t} APPEND PROPERTY LABELS report)
  set_property(TEST ${t} PROPERTY TIMEOUT 120)
  if(NOT t STREQUAL report_fixture)
    set_property(TEST ${t} APPEND PROPERTY FIXTURES_REQUIRED report_fixture)
  endif()
endforeach()

if(NOT CUBERELIEF_CHROMIUM)
  message(WARNING "chromium not found: the report_chromium tests will fail "
    "(apt-get install -y --no-install-recommends chromium, then configure again)")
  foreach(t IN LISTS CHROMIUM_TESTS)
    report_test_missing(${t} "chromium was not found when CMake configured: install it "
      "(apt-get install -y --no-install-recommends chromium) and configure again")
  endforeach()
  return()
endif()

set(CHECK ${PY} ${HERE}/check_report_chromium.py --chromium ${CUBERELIEF_CHROMIUM})
add_test(NAME report_chromium_single COMMAND ${CHECK}
  ${FIXTURE}/bunny/index.html ${FIXTURE}/screenshots/single.png)
set_tests_properties(report_chromium_single PROPERTIES FIXTURES_REQUIRED report_single_page)
add_test(NAME report_chromium_multi COMMAND ${CHECK}
  ${FIXTURE}/all/index.html ${FIXTURE}/screenshots/multi.png)
set_tests_properties(report_chromium_multi PROPERTIES FIXTURES_REQUIRED report_multi_page)
add_test(NAME report_chromium_old COMMAND ${CHECK}
  ${FIXTURE}/old_page/index.html ${FIXTURE}/screenshots/old.png)
set_tests_properties(report_chromium_old PROPERTIES FIXTURES_REQUIRED report_old_page)
# The check must be able to fail: on the page with a missing image it has to name that image.
add_test(NAME report_chromium_broken_image COMMAND ${PY} ${HERE}/expect_exit.py --rc 1
  --output "images did not load: [^\n]*view_06/relief/shaded.png"
  -- ${CHECK} ${FIXTURE}/broken/index.html ${FIXTURE}/screenshots/broken.png)
set_tests_properties(report_chromium_broken_image PROPERTIES
  FIXTURES_REQUIRED report_broken_page)

# The real pipeline: `cuberelief compare` on bunny00 (two views, small images) writes its
# index.html through make_report.py, and that page must load whole in Chromium too.
add_test(NAME report_compare_bunny00 COMMAND ${PY} ${HERE}/expect_exit.py --rc 0
  --output "report: [^\n]*index.html" -- $<TARGET_FILE:cuberelief> compare
  ${PROJECT_SOURCE_DIR}/data/meshes/bunny00.off -o ${CMAKE_CURRENT_BINARY_DIR}/compare_bunny00
  --views 0,6 --size 96x96)
set_tests_properties(report_compare_bunny00 PROPERTIES FIXTURES_SETUP report_compare_page
  LABELS "report;gl" TIMEOUT 300)
add_test(NAME report_chromium_compare COMMAND ${CHECK}
  ${CMAKE_CURRENT_BINARY_DIR}/compare_bunny00/index.html ${FIXTURE}/screenshots/compare.png)
set_tests_properties(report_chromium_compare PROPERTIES FIXTURES_REQUIRED report_compare_page)
list(APPEND CHROMIUM_TESTS report_chromium_compare)

# Chromium on two shared cores takes several seconds a page; one at a time keeps them in time.
set_tests_properties(${CHROMIUM_TESTS} PROPERTIES LABELS report TIMEOUT 300
  RESOURCE_LOCK chromium)
