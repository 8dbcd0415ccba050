# The Python module `comanip` (pybind11, Debian 12's pybind11-dev 2.10): built
# into BUILD/python/ (put it on PYTHONPATH) and installed to
# P/${COMANIP_PYTHON_INSTALL_DIR}; tests in tests/python/ (pytest).
# Debian's interpreter (with python3-numpy, python3-pytest) unless told otherwise,
# the one the plot scripts run on too, rather than whatever python3 is first on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module and its tests")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(FATAL_ERROR "the Python module needs Python 3 headers: install the Debian package 'python3-dev' "
                      "(or configure with -DCOMANIP_PYTHON=OFF)")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "the Python module needs pybind11: install the Debian packages 'pybind11-dev python3-pybind11' "
                      "(or configure with -DCOMANIP_PYTHON=OFF)")
endif()
set(COMANIP_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "where cmake --install puts the Python module, relative to the prefix (Debian's layout)")
pybind11_add_module(comanip_python MODULE NO_EXTRAS comanip_module.cpp)
set_target_properties(comanip_python PROPERTIES OUTPUT_NAME comanip
                                                LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(comanip_python PRIVATE comanip::comanip OpenMP::OpenMP_CXX comanip_warnings)
install(TARGETS comanip_python LIBRARY DESTINATION ${COMANIP_PYTHON_INSTALL_DIR})
# Where reproduce() finds the studies (python/comanip_module.cpp): installed, relative to the
# module's directory; else this source tree.
file(RELATIVE_PATH python_studies_rel ${CMAKE_INSTALL_PREFIX}/${COMANIP_PYTHON_INSTALL_DIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/comanip/studies)
target_compile_definitions(comanip_python PRIVATE COMANIP_PYTHON_STUDIES_REL="${python_studies_rel}"
                                                  COMANIP_STUDIES_SOURCE_DIR="${PROJECT_SOURCE_DIR}/studies")
