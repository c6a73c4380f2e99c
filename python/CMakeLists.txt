# The Python module `vbnoise` (pybind11), for Python3_EXECUTABLE (the top level defaults it to
# Debian's /usr/bin/python3).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no LTO (a serial link step, and lto-wrapper warnings), no stripping.
pybind11_add_module(vbnoise_python MODULE NO_EXTRAS vbnoise_module.cpp)
set_target_properties(vbnoise_python PROPERTIES
  OUTPUT_NAME vbnoise
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(vbnoise_python PRIVATE vbnoise)

# Where `cmake --install` puts it: the prefix's dist-packages for a Debian interpreter (on
# Debian's sys.path for /usr/local), site-packages otherwise.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c "import sys; print('dist' if any(p.endswith('/dist-packages') for p in sys.path) else 'site')"
  OUTPUT_VARIABLE _vbnoise_packages OUTPUT_STRIP_TRAILING_WHITESPACE)
set(VBNOISE_PYTHON_INSTALL_DIR
  "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_vbnoise_packages}-packages"
  CACHE STRING "Where the Python module is installed, relative to the prefix")
install(TARGETS vbnoise_python LIBRARY DESTINATION ${VBNOISE_PYTHON_INSTALL_DIR})

if(VBNOISE_BUILD_TESTS)
  # pytest from ctest, on the module in the build tree.
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VBNOISE_CLI=$<TARGET_FILE:vbnoise_cli>;VBNOISE_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data;VBNOISE_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    TIMEOUT 600)
endif()
