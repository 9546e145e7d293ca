# The Python module `artiqn` (pybind11, Debian's pybind11-dev): the compiled core `_core` and the
# Gymnasium-facing package, assembled in build/python/artiqn/ so that
# PYTHONPATH=build/python python3 -c "import artiqn" works from the build tree, and installed by
# `cmake --install build --component python` into the prefix's dist-packages
# (ARTIQN_PYTHON_INSTALL_DIR overrides where).
# Debian's /usr/bin/python3 (with Debian's numpy), not a pyenv or virtualenv one earlier on PATH.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python_FOUND)
  message(STATUS "artiqn: pybind11 or Python 3 development files not found; the Python module "
                 "is not built (scripts/setup installs pybind11-dev python3-dev)")
  return()
endif()

set(ARTIQN_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/artiqn)
pybind11_add_module(artiqn_python_core
  module.cc env_spec.cc env_core.cc env_binding.cc pilot_binding.cc render.cc)
set_target_properties(artiqn_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${ARTIQN_PYTHON_DIR})
target_include_directories(artiqn_python_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_python_core PRIVATE engine artiqn_json artiqn_flags)
# The static engine libraries go into a shared object.
set_target_properties(engine_core engine_env engine_nn engine_rl PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)

file(GLOB artiqn_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/artiqn/*.py)
foreach(src ${artiqn_python_sources})
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${ARTIQN_PYTHON_DIR}/${name} COPYONLY)
endforeach()

# Relative to the install prefix, where Debian's python3 looks (/usr/local/lib/python3.11/
# dist-packages for the default prefix).
if(NOT ARTIQN_PYTHON_INSTALL_DIR)
  set(ARTIQN_PYTHON_INSTALL_DIR
      lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
install(DIRECTORY ${ARTIQN_PYTHON_DIR} DESTINATION ${ARTIQN_PYTHON_INSTALL_DIR} COMPONENT python
        PATTERN "__pycache__" EXCLUDE)
