# The Python module `uampc`: the package python/uampc/ and its extension _uampc, built on
# the library (run_experiment, load_experiment, the kinematics and the ua-DARE), never on
# the CLI's text. Laid out in BUILD/python/uampc so that PYTHONPATH=BUILD/python imports
# it from the build tree; installed into the interpreter's site directory under the prefix.

# The interpreter: Debian's /usr/bin/python3 (with python3-numpy) unless Python_EXECUTABLE
# is given, since the first python3 on PATH may be another one without numpy.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the uampc module is built for")
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python_FOUND OR NOT Python_NumPy_FOUND)
  message(STATUS "uampc Python module: not built (no Python 3 with development files and numpy at "
                 "'${Python_EXECUTABLE}'; set Python_EXECUTABLE)")
  return()
endif()
find_package(pybind11 2.10 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "uampc Python module: not built (pybind11 not found; scripts/setup.sh installs pybind11-dev)")
  return()
endif()

# Where `cmake --install` puts the package: the interpreter's own site directory, taken
# relative to its prefix (Debian: lib/python3.X/dist-packages, which /usr/bin/python3
# searches under /usr/local, the default prefix).
if(NOT DEFINED UAMPC_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python_EXECUTABLE} -c
      "import sysconfig, os; s = sysconfig.get_default_scheme(); v = {'base': '/P', 'platbase': '/P'}; p = sysconfig.get_path('platlib', s, vars=v); p = p.replace('/P/local/', '/P/', 1) if s == 'posix_local' else p; print(os.path.relpath(p, '/P'))"
    OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _site_rc)
  if(NOT _site_rc EQUAL 0 OR _site STREQUAL "")
    set(_site lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
  endif()
  set(UAMPC_PYTHON_INSTALL_DIR ${_site} CACHE STRING "Install directory of the uampc Python package, relative to the prefix")
endif()
message(STATUS "uampc Python module: built for ${Python_EXECUTABLE} (Python ${Python_VERSION}, numpy "
               "${Python_NumPy_VERSION}, pybind11 ${pybind11_VERSION}); installs into PREFIX/${UAMPC_PYTHON_INSTALL_DIR}")

if(CMAKE_POSITION_INDEPENDENT_CODE)
  # The whole build is position-independent (the asan preset, CMakePresets.json): the
  # library as built serves the extension too, compiled once.
  add_library(uampc_core_pic ALIAS uampc_core)
else()
  # The library once more as position-independent code for the extension (a shared object),
  # so that the executable and the tests keep the library exactly as it was built before.
  add_library(uampc_core_pic STATIC ${UAMPC_SOURCES})
  set_target_properties(uampc_core_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Calls within the library may be inlined as in the executable: nothing interposes them.
  target_compile_options(uampc_core_pic PRIVATE -fno-semantic-interposition)
  target_include_directories(uampc_core_pic PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
  target_include_directories(uampc_core_pic SYSTEM PUBLIC ${_eigen_inc} ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(uampc_core_pic PUBLIC yaml-cpp fmt::fmt ${urdfdom_LIBRARIES} mujoco::mujoco PkgConfig::TINYXML
                        OpenSSL::Crypto Threads::Threads)
  target_compile_options(uampc_core_pic PRIVATE ${UAMPC_WARNINGS})
  add_dependencies(uampc_core_pic uampc_version)
endif()

set(UAMPC_PYTHON_PACKAGE ${CMAKE_CURRENT_BINARY_DIR}/uampc)
pybind11_add_module(_uampc MODULE module.cpp controllers.cpp solver.cpp)
target_link_libraries(_uampc PRIVATE uampc_core_pic Python::NumPy)
target_compile_options(_uampc PRIVATE ${UAMPC_WARNINGS})
set_target_properties(_uampc PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${UAMPC_PYTHON_PACKAGE})
add_dependencies(_uampc uampc_data)

# The pure-Python part, its type stubs and the marker that it is typed (PEP 561), copied
# beside the extension at every build when they changed.
file(GLOB UAMPC_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/uampc/*.py ${CMAKE_CURRENT_SOURCE_DIR}/uampc/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/uampc/py.typed)
set(_copied)
foreach(f ${UAMPC_PYTHON_FILES})
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${UAMPC_PYTHON_PACKAGE}/${n} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${UAMPC_PYTHON_PACKAGE}/${n}
                     DEPENDS ${f} VERBATIM)
  list(APPEND _copied ${UAMPC_PYTHON_PACKAGE}/${n})
endforeach()
add_custom_target(uampc_python ALL DEPENDS ${_copied})
add_dependencies(_uampc uampc_python)

install(TARGETS _uampc LIBRARY DESTINATION ${UAMPC_PYTHON_INSTALL_DIR}/uampc)
install(FILES ${UAMPC_PYTHON_FILES} DESTINATION ${UAMPC_PYTHON_INSTALL_DIR}/uampc)

if(UAMPC_BUILD_TESTS)
  # The pytest suite, on the module of the build tree and the CLI beside it.
  add_test(NAME python.pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};UAMPC_BINARY=$<TARGET_FILE:uampc>;UAMPC_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
