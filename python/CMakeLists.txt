# The Python module: the package cats (python/cats/*.py) with its C++ half cats._cats (pybind11),
# laid out in the build tree as build/python/cats/ (PYTHONPATH=build/python) and installed into
# CATS_PYTHON_INSTALL_DIR.
#
# Which Python: Debian's /usr/bin/python3, whose packages (python3-numpy, python3-pandas,
# python3-pytest from apt) the module and its tests use, even when another python3 comes first on
# PATH (a pyenv shim, a virtualenv): a module built for another interpreter's ABI would not import
# in Debian's. Python_EXECUTABLE (FindPython, which pybind11 uses with PYBIND11_FINDPYTHON) and
# PYTHON_EXECUTABLE (pybind11's older FindPythonLibsNew) are both set to it unless given, e.g.
# cmake -DPython_EXECUTABLE=/opt/python3.12/bin/python3 for another one.
set(CATS_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python the module is built for and tested with")
if(NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE ${CATS_PYTHON} CACHE FILEPATH "Python interpreter (the cats module's)")
endif()
if(NOT DEFINED PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE FILEPATH "Python interpreter (the cats module's)")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)  # Debian pybind11-dev
message(STATUS "cats Python module for ${Python_EXECUTABLE} (${Python_VERSION})")

set(CATS_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/cats)
pybind11_add_module(cats_python MODULE cats_module.cpp)
set_target_properties(cats_python PROPERTIES OUTPUT_NAME _cats LIBRARY_OUTPUT_DIRECTORY ${CATS_PYTHON_PACKAGE_DIR})
target_link_libraries(cats_python PRIVATE cats::cats)
cats_warnings(cats_python)
# The package's Python files beside the extension, copied whenever they change.
file(GLOB CATS_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cats/*.py)
set(CATS_PYTHON_COPIES)
foreach(f ${CATS_PYTHON_FILES})
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${CATS_PYTHON_PACKAGE_DIR}/${n}
                     COMMAND ${CMAKE_COMMAND} -E copy ${f} ${CATS_PYTHON_PACKAGE_DIR}/${n}
                     DEPENDS ${f} COMMENT "cats python: ${n}")
  list(APPEND CATS_PYTHON_COPIES ${CATS_PYTHON_PACKAGE_DIR}/${n})
endforeach()
add_custom_target(cats_python_files ALL DEPENDS ${CATS_PYTHON_COPIES})
add_dependencies(cats_python cats_python_files)

# lib/python3.X/dist-packages below the prefix (not CMAKE_INSTALL_LIBDIR, which is multiarch for
# /usr): on Debian, /usr/local/lib/python3.11/dist-packages is on /usr/bin/python3's path.
set(CATS_PYTHON_INSTALL_DIR
    lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages
    CACHE STRING "Where cmake --install puts the cats package (relative to the prefix, or absolute)")
install(TARGETS cats_python LIBRARY DESTINATION ${CATS_PYTHON_INSTALL_DIR}/cats)
install(FILES ${CATS_PYTHON_FILES} DESTINATION ${CATS_PYTHON_INSTALL_DIR}/cats)

if(CATS_BUILD_TESTS)
  add_test(NAME python_pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_pytest PROPERTIES
    TIMEOUT 600 LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CATS_BIN=$<TARGET_FILE:cats_cli>;CATS_SOURCE_DIR=${PROJECT_SOURCE_DIR};CATS_BUILD_DIR=${PROJECT_BINARY_DIR};CATS_PYTHON_INSTALL_DIR=${CATS_PYTHON_INSTALL_DIR};CMAKE_COMMAND=${CMAKE_COMMAND};PYTHONDONTWRITEBYTECODE=1")
endif()
