cmake_minimum_required(VERSION 3.25)
project(uampc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(UAMPC_BUILD_TESTS "Build the test suite (needs Catch2 and orocos-kdl)" ON)
option(UAMPC_BUILD_BENCH "Build the benchmarks (needs Google Benchmark and orocos-kdl)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(urdfdom REQUIRED)
find_package(mujoco REQUIRED)  # the mujoco plant (plants/mujoco.cpp); Debian's libmujoco-dev
# Debian's libmujoco-dev 2.2.2 lists /usr/include/libqhull_r/ among its include
# directories without depending on the package that holds it; its public headers do not
# need it. Keep only the directories that exist.
get_target_property(_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mujoco_inc_found)
foreach(dir ${_mujoco_inc})
  if(EXISTS ${dir})
    list(APPEND _mujoco_inc_found ${dir})
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_inc_found}")
# TinyXML reads the files an MJCF model includes and names (plants/mujoco_files.cpp), for the
# experiment's identity; Debian's liburdfdom-dev already depends on libtinyxml-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
# SHA-256 of the files a run reads and writes (its manifest) and of shard results
# (src/sha256.cpp); Debian's libssl-dev.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)

# The version and git revision go into every manifest. The header is rewritten at every
# build when the revision changed (cmake/version.cmake), not only at configure time.
set(UAMPC_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/uampc/version.hpp)
set(UAMPC_VERSION_ARGS -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${UAMPC_VERSION_HEADER}
    -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${UAMPC_VERSION_ARGS})
add_custom_target(uampc_version
  COMMAND ${CMAKE_COMMAND} ${UAMPC_VERSION_ARGS}
  BYPRODUCTS ${UAMPC_VERSION_HEADER}
  COMMENT "Checking the git revision")
# What the manifest says of the build (src/output/provenance.cpp): the build type and the
# versions of the libraries that only CMake knows (the others come from their headers).
# urdfdom's CMake package states no version; its pkg-config file does.
pkg_check_modules(URDFDOM_PC QUIET urdfdom urdfdom_headers)
set(UAMPC_URDFDOM_VERSION ${urdfdom_VERSION})
if(NOT UAMPC_URDFDOM_VERSION)
  set(UAMPC_URDFDOM_VERSION ${URDFDOM_PC_urdfdom_VERSION})
endif()
set(UAMPC_URDFDOM_HEADERS_VERSION ${URDFDOM_PC_urdfdom_headers_VERSION})
configure_file(${CMAKE_SOURCE_DIR}/src/build_info.hpp.in ${CMAKE_BINARY_DIR}/generated/uampc/build_info.hpp @ONLY)

set(UAMPC_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

file(GLOB_RECURSE UAMPC_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(uampc_core STATIC ${UAMPC_SOURCES})
target_include_directories(uampc_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
add_dependencies(uampc_core uampc_version)
# Eigen as a system header: its own headers warn under GCC 12.
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(uampc_core SYSTEM PUBLIC ${_eigen_inc} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(uampc_core PUBLIC yaml-cpp fmt::fmt ${urdfdom_LIBRARIES} mujoco::mujoco PkgConfig::TINYXML
                      OpenSSL::Crypto)
find_package(Threads REQUIRED)
target_link_libraries(uampc_core PUBLIC Threads::Threads)
target_compile_options(uampc_core PRIVATE ${UAMPC_WARNINGS})

# The data uampc reads at run time, staged into BUILD/share/uampc: executables find it
# there (or in PREFIX/share/uampc once installed, or in $UAMPC_DATA_DIR; see
# src/world/data_dir.hpp), so no source path is compiled in. Re-copied when any of it
# changes; the glob notices added or removed files.
set(UAMPC_SHARE_DIR ${CMAKE_BINARY_DIR}/share/uampc)
file(GLOB_RECURSE UAMPC_DATA_FILES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/data/fetch.urdf ${CMAKE_SOURCE_DIR}/data/fetch_mujoco.xml ${CMAKE_SOURCE_DIR}/data/trajectories/*
  ${CMAKE_SOURCE_DIR}/data/paper/* ${CMAKE_SOURCE_DIR}/data/presets/*.yaml
  ${CMAKE_SOURCE_DIR}/data/robots/*)
# configs/ with its subdirectories (configs/readings/), as the README says.
file(GLOB_RECURSE UAMPC_CONFIG_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/configs/*.yaml)
set(_staged)
set(_data_rel)
foreach(f ${UAMPC_DATA_FILES})
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/data ${f})
  list(APPEND _data_rel ${rel})
  list(APPEND _staged ${UAMPC_SHARE_DIR}/${rel})
endforeach()
set(_config_rel)
foreach(f ${UAMPC_CONFIG_FILES})
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/configs ${f})
  list(APPEND _config_rel ${rel})
  list(APPEND _staged ${UAMPC_SHARE_DIR}/configs/${rel})
endforeach()
string(JOIN "|" _data_arg ${_data_rel})
string(JOIN "|" _config_arg ${_config_rel})
add_custom_command(OUTPUT ${_staged}
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DSHARE_DIR=${UAMPC_SHARE_DIR}
          "-DFILES=${_data_arg}" "-DCONFIGS=${_config_arg}" -P ${CMAKE_SOURCE_DIR}/cmake/stage_data.cmake
  DEPENDS ${UAMPC_DATA_FILES} ${UAMPC_CONFIG_FILES} ${CMAKE_SOURCE_DIR}/cmake/stage_data.cmake
  COMMENT "Copying the run-time data into share/uampc"
  VERBATIM)
add_custom_target(uampc_data DEPENDS ${_staged})

file(GLOB UAMPC_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/*.cpp)
add_executable(uampc ${UAMPC_APP_SOURCES})
target_link_libraries(uampc PRIVATE uampc_core CLI11::CLI11)
add_dependencies(uampc uampc_version uampc_data)

install(TARGETS uampc RUNTIME DESTINATION bin)
# The staged tree as it is: fetch.urdf, trajectories/, paper/ and configs/. Fixed paths,
# since data_dir() looks for BIN/../share/uampc.
install(DIRECTORY ${UAMPC_SHARE_DIR}/ DESTINATION share/uampc)
target_compile_options(uampc PRIVATE ${UAMPC_WARNINGS})

if(UAMPC_BUILD_TESTS OR UAMPC_BUILD_BENCH)
  find_package(orocos_kdl REQUIRED)
  # A small test-only helper that builds a KDL chain from the urdfdom model.
  add_library(uampc_kdl STATIC tests/support/kdl_chain.cpp)
  target_link_libraries(uampc_kdl PUBLIC uampc_core ${orocos_kdl_LIBRARIES})
  target_include_directories(uampc_kdl SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS})
  target_include_directories(uampc_kdl PUBLIC ${CMAKE_SOURCE_DIR}/tests/support)
endif()

if(UAMPC_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_library(uampc_catch_main OBJECT tests/main.cpp)
  target_link_libraries(uampc_catch_main PUBLIC Catch2::Catch2)
  # One executable per tests/test_*.cpp, so the suite builds and runs in parallel.
  file(GLOB UAMPC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
  foreach(src ${UAMPC_TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    # CTest splits names at ';' (a CMake list), and the halves match no test case: such a
    # test would never run. Refuse the name here rather than lose the test.
    file(STRINGS ${src} bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
    if(bad_names)
      message(FATAL_ERROR "${src}: a TEST_CASE name contains ';', which CTest cannot run: ${bad_names}")
    endif()
    add_executable(${name} ${src} $<TARGET_OBJECTS:uampc_catch_main>)
    target_link_libraries(${name} PRIVATE uampc_kdl Catch2::Catch2)
    target_compile_options(${name} PRIVATE ${UAMPC_WARNINGS})
    target_compile_definitions(${name} PRIVATE
      UAMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      UAMPC_BINARY="$<TARGET_FILE:uampc>")
    add_dependencies(${name} uampc)
    # -w NoTests: a CTest entry whose name matches no test case fails instead of passing.
    catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS -w NoTests)
  endforeach()
  # End-to-end shell tests: tests/e2e/*.sh, each run with the uampc binary and the source dir.
  file(GLOB UAMPC_E2E CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/e2e/*.sh)
  foreach(script ${UAMPC_E2E})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME e2e.${name} COMMAND bash ${script} $<TARGET_FILE:uampc> ${CMAKE_SOURCE_DIR})
  endforeach()
  # The report in a real browser: skipped (exit 77) only when chromium is not installed.
  set_tests_properties(e2e.report_browser PROPERTIES SKIP_RETURN_CODE 77)
endif()

if(UAMPC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB UAMPC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/bench_*.cpp)
  foreach(src ${UAMPC_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE uampc_kdl benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE UAMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()

# The Python module (python/): built when pybind11 and a Python 3 with numpy are found.
option(UAMPC_BUILD_PYTHON "Build the Python module uampc (needs pybind11, Python 3 and numpy)" ON)
if(UAMPC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
