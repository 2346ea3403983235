# `import quadtrack`: the pybind11 module over the libraries (docs/python.md).
# Self-contained: the top CMakeLists adds this folder and nothing else.
#
# Python is found before pybind11 (FindPython, Debian's /usr/bin/python3 unless
# Python_EXECUTABLE says otherwise) so that pybind11 builds for that
# interpreter and not for whichever python3 comes first on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module NumPy)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
# On when pybind11 is found; off under the sanitizers and fuzzing (an
# instrumented extension needs the ASan runtime preloaded into python).
set(quadtrack_python_default OFF)
if(pybind11_FOUND AND NOT QUADTRACK_SANITIZE AND NOT QUADTRACK_BUILD_FUZZ)
  set(quadtrack_python_default ON)
endif()
option(QUADTRACK_WITH_PYTHON "Build the Python module quadtrack (pybind11)" ${quadtrack_python_default})
if(NOT QUADTRACK_WITH_PYTHON)
  return()
endif()
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.10 CONFIG REQUIRED)

# The package folder in the build tree: PYTHONPATH=<build>/python.
set(QUADTRACK_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
# Where `cmake --install` puts the package, relative to the prefix.
set(QUADTRACK_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Install folder of the quadtrack Python package, relative to the prefix")

set(sources src/module.cpp src/core.cpp)
set(libs quadtrack::core quadtrack::io quadtrack::app quadtrack::parallel)
set(defs)
foreach(component VISION TUNE VERIFY PHYSICS)
  if(QUADTRACK_WITH_${component})
    string(TOLOWER ${component} name)
    list(APPEND sources src/${name}.cpp)
    list(APPEND libs quadtrack::${name})
    list(APPEND defs QUADTRACK_WITH_${component}=1)
  endif()
endforeach()
# NO_EXTRAS: no LTO (it made the link take minutes on 2 busy cores, for no measured gain).
pybind11_add_module(_quadtrack MODULE NO_EXTRAS ${sources})
target_include_directories(_quadtrack PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(_quadtrack PRIVATE ${QUADTRACK_WARNINGS})
target_compile_definitions(_quadtrack PRIVATE ${defs})
target_link_libraries(_quadtrack PRIVATE ${libs})
set_target_properties(_quadtrack PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${QUADTRACK_PYTHON_BUILD_DIR}/quadtrack)

# The pure-Python part, copied beside the extension at build time.
set(py_files __init__.py __init__.pyi _results.py py.typed)
set(py_outputs)
foreach(f ${py_files})
  add_custom_command(OUTPUT ${QUADTRACK_PYTHON_BUILD_DIR}/quadtrack/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/quadtrack/${f}
            ${QUADTRACK_PYTHON_BUILD_DIR}/quadtrack/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/quadtrack/${f})
  list(APPEND py_outputs ${QUADTRACK_PYTHON_BUILD_DIR}/quadtrack/${f})
endforeach()
add_custom_target(quadtrack_python ALL DEPENDS ${py_outputs} _quadtrack)

install(TARGETS _quadtrack LIBRARY DESTINATION ${QUADTRACK_PYTHON_INSTALL_DIR}/quadtrack)
foreach(f ${py_files})
  install(FILES quadtrack/${f} DESTINATION ${QUADTRACK_PYTHON_INSTALL_DIR}/quadtrack)
endforeach()

# pytest under CTest: one test per file of tests/python/, run from the source
# tree (paths in them are repository paths) with the built module and CLI.
if(QUADTRACK_TOP_LEVEL AND BUILD_TESTING)
  file(GLOB test_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(f ${test_files})
    get_filename_component(stem ${f} NAME_WE)
    add_test(NAME python_${stem}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${f}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python_${stem} PROPERTIES TIMEOUT 120 ENVIRONMENT
      "PYTHONPATH=${QUADTRACK_PYTHON_BUILD_DIR};PYTHONDONTWRITEBYTECODE=1;QUADTRACK_BIN=$<TARGET_FILE:quadtrack>")
  endforeach()
  # The docs' python blocks (docs/python.md), run like the console blocks.
  add_test(NAME docs_python_examples_run
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_python_examples.py
                   --pythonpath ${QUADTRACK_PYTHON_BUILD_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME docs_python_checker_fails_on_stale_examples
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_python_examples.py
                   --pythonpath ${QUADTRACK_PYTHON_BUILD_DIR} --expect-failure
                   ${PROJECT_SOURCE_DIR}/tests/data/docs/stale_python.md
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_python_examples_run docs_python_checker_fails_on_stale_examples
    PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
