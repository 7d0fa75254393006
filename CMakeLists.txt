cmake_minimum_required(VERSION 3.22)
project(slosh VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLOSH_WERROR "Treat warnings as errors" OFF)
option(SLOSH_NATIVE "Optimise for the building machine (-march=native)" ON)
option(SLOSH_BENCH "Build the bench target (Google Benchmark)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(GSL REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(GTest CONFIG REQUIRED)

add_compile_options(-Wall -Wextra)
# sqrt without errno: a branch-free sqrt, so that the pair loops vectorise (slosh never reads errno)
add_compile_options(-fno-math-errno)
if(SLOSH_WERROR)
  add_compile_options(-Werror)
endif()
if(SLOSH_NATIVE)
  add_compile_options($<$<CONFIG:Release>:-march=native>)
endif()

# solver/: the compact SPH library. Knows nothing of harness/ or studies/.
file(GLOB SLOSH_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/solver/*.cpp)
add_library(slosh_solver STATIC ${SLOSH_SOLVER_SOURCES})
target_include_directories(slosh_solver PUBLIC ${CMAKE_SOURCE_DIR}/solver)
target_link_libraries(slosh_solver PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX GSL::gsl)
target_compile_definitions(slosh_solver PUBLIC SLOSH_VERSION="${PROJECT_VERSION}")

# harness/: cases, runs, ensembles, statistics, convergence, reports, MPI.
file(GLOB SLOSH_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/harness/*.cpp)
add_library(slosh_harness STATIC ${SLOSH_HARNESS_SOURCES})
target_include_directories(slosh_harness PUBLIC ${CMAKE_SOURCE_DIR}/harness)
target_link_libraries(slosh_harness PUBLIC slosh_solver nlohmann_json::nlohmann_json MPI::MPI_CXX)
# the source commit of this build (run.json "build"), refreshed at every build
add_custom_target(slosh_build_id
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}
          -DOUT=${CMAKE_BINARY_DIR}/generated/slosh_build_id.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/build_id.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/slosh_build_id.hpp
  COMMENT "slosh build id")
add_dependencies(slosh_harness slosh_build_id)
target_include_directories(slosh_harness PRIVATE ${CMAKE_BINARY_DIR}/generated)

# studies/: the slosh-study command. It finds reports/make_report.py through
# $SLOSH_REPORT_SCRIPT, beside its own tree, or at the paths recorded here (the source tree it
# was configured from, and the install location of the rules below).
include(GNUInstallDirs)
add_executable(slosh-study ${CMAKE_SOURCE_DIR}/studies/slosh_study.cpp)
target_link_libraries(slosh-study PRIVATE slosh_harness CLI11::CLI11)
target_include_directories(slosh-study PRIVATE ${CMAKE_BINARY_DIR}/generated)  # --version
target_compile_definitions(slosh-study PRIVATE
  SLOSH_SOURCE_REPORT_SCRIPT="${CMAKE_SOURCE_DIR}/reports/make_report.py"
  SLOSH_INSTALLED_REPORT_SCRIPT="${CMAKE_INSTALL_FULL_DATADIR}/slosh/reports/make_report.py")
install(TARGETS slosh-study RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_SOURCE_DIR}/reports/make_report.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/slosh/reports)

# bench/: Google Benchmark timings of the solver (issue 7). Built with everything (so CI
# builds it), never run by ctest. Without libbenchmark-dev configure with -DSLOSH_BENCH=OFF.
if(SLOSH_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench ${CMAKE_SOURCE_DIR}/bench/bench.cpp)
  target_link_libraries(bench PRIVATE slosh_harness benchmark::benchmark)
endif()

enable_testing()
include(GoogleTest)
file(GLOB SLOSH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(slosh_tests ${SLOSH_TEST_SOURCES})
target_link_libraries(slosh_tests PRIVATE slosh_harness GTest::gtest_main)
target_compile_definitions(slosh_tests PRIVATE
  SLOSH_STUDY_EXE="$<TARGET_FILE:slosh-study>" SLOSH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(slosh_tests slosh-study)
gtest_discover_tests(slosh_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# ---- reports/nightly and the report page in a browser (Python tests, /usr/bin/python3) ----
# tests/test_nightly.py: the night comparison, the balance flags, bad input and index.html on
# nights built from reports/fixtures (a stand-in slosh-study copies the fixtures: no
# simulation). tests/test_browser.py: report.html in headless Chromium, label "browser",
# skipped (exit 77) where /usr/bin/chromium is absent. Scratch files in build/test-tmp.
set(SLOSH_PY_TEST_ENV SLOSH_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp)
foreach(group Compare Balance BadInput Index)
  add_test(NAME nightly.${group}
           COMMAND /usr/bin/python3 -B ${CMAKE_SOURCE_DIR}/tests/test_nightly.py ${group})
  set_tests_properties(nightly.${group} PROPERTIES LABELS nightly TIMEOUT 120
                       ENVIRONMENT ${SLOSH_PY_TEST_ENV})
endforeach()
add_test(NAME report.browser COMMAND /usr/bin/python3 -B ${CMAKE_SOURCE_DIR}/tests/test_browser.py)
set_tests_properties(report.browser PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 300
                     ENVIRONMENT ${SLOSH_PY_TEST_ENV})
# ---- end of the Python tests ----------------------------------------------------------------

# ---- studies/validation/run (Python test, /usr/bin/python3) ---------------------------------
# tests/test_validation.py: EndToEnd runs the validation study script with a tiny size (forced
# N = 8, 10, coupled N = 10, 2 members, 0.1 periods; 12 runs, ~30 s on the shared 2-core
# machine) with the built slosh-study, checks the outputs, the summary, that a second
# invocation reruns no member (mtimes), the dry run, --status, --collect and tables.py;
# BadInput: bad options exit 2 with one line naming the option; Tables: tables.py on a made-up
# summary; Analysis: the coupled tank's per-period amplitudes and the Welch comparison on series
# with known answers. Scratch files in build/test-tmp.
foreach(group EndToEnd BadInput Tables Analysis)
  add_test(NAME validation.${group}
           COMMAND /usr/bin/python3 -B ${CMAKE_SOURCE_DIR}/tests/test_validation.py ${group})
  set_tests_properties(validation.${group} PROPERTIES LABELS validation TIMEOUT 300
                       ENVIRONMENT "${SLOSH_PY_TEST_ENV};SLOSH_STUDY_EXE=$<TARGET_FILE:slosh-study>")
endforeach()
# ---- end of the validation test -------------------------------------------------------------

# ---- reports/make_report.py input checks (Python test, /usr/bin/python3) -------------------
# tests/test_report_input.py: bad report JSON (schema, missing or mistyped keys, series or
# histories off their time grid, missing levels) exits 2 with one line naming the file and the
# key and leaves the folder as it was (a folder that cannot be written: one line too); valid
# input (reports/fixtures, the thinned members of reports/validation) still gives a page. Copies of committed reports, no simulation; ~15 s.
# Scratch files in build/test-tmp.
foreach(group Valid BadRun BadEnsemble BadConvergence Unwritable)
  add_test(NAME report_input.${group}
           COMMAND /usr/bin/python3 -B ${CMAKE_SOURCE_DIR}/tests/test_report_input.py ${group})
  set_tests_properties(report_input.${group} PROPERTIES LABELS report_input TIMEOUT 120
                       ENVIRONMENT ${SLOSH_PY_TEST_ENV})
endforeach()
# ---- end of the report input test -----------------------------------------------------------

# ---- README.md and docs/ (Python test, /usr/bin/python3) -----------------------------------
# tests/test_docs.py: Links (relative links, anchors and repository paths of README.md and
# docs/*.md exist), Rules (README length and first commands, every page opens with a
# paragraph, no commit hashes), Cases (docs/cases.md equals `slosh-study show --schema`),
# Output (every key a tiny run, a failed run and a tiny study write is in docs/output.md, and
# the other way round; ~10 s). Scratch files in build/test-tmp.
foreach(group Links Rules Cases Output)
  add_test(NAME docs.${group}
           COMMAND /usr/bin/python3 -B ${CMAKE_SOURCE_DIR}/tests/test_docs.py ${group})
  set_tests_properties(docs.${group} PROPERTIES LABELS docs TIMEOUT 300
                       ENVIRONMENT "${SLOSH_PY_TEST_ENV};SLOSH_STUDY_EXE=$<TARGET_FILE:slosh-study>")
endforeach()
# ---- end of the docs test --------------------------------------------------------------------

# Longer physics checks: label "long", excluded from CI (ctest -LE long).
file(GLOB SLOSH_LONG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/long/*.cpp)
if(SLOSH_LONG_TEST_SOURCES)
  add_executable(slosh_long_tests ${SLOSH_LONG_TEST_SOURCES})
  target_link_libraries(slosh_long_tests PRIVATE slosh_harness GTest::gtest_main)
  target_compile_definitions(slosh_long_tests PRIVATE
    SLOSH_STUDY_EXE="$<TARGET_FILE:slosh-study>" SLOSH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(slosh_long_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS long TIMEOUT 3600)
endif()
