# LDEM tests: GoogleTest for kernels and geometry (test_*.cpp), pytest for whole
# LAMMPS runs (python/test_*.py). `ctest` (and `tools/ldem test`) runs both.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

file(GLOB LDEM_GTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${LDEM_GTESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ldem_core GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tools/voronoi)
  if(TARGET ldem_voronoi_core)
    target_link_libraries(${name} PRIVATE ldem_voronoi_core)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gtest)
endforeach()

# whole-LAMMPS tests: one ctest entry per pytest file
set(LDEM_TEST_ENV
  "LDEM_LMP=$<TARGET_FILE:lmp>"
  "LDEM_VORONOI=$<TARGET_FILE:ldem-voronoi>"
  "LDEM_ROOT=${PROJECT_SOURCE_DIR}"
  "LDEM_BUILD=${CMAKE_BINARY_DIR}"
  "PYTHONPATH=${LAMMPS_SOURCE_DIR}/python"
  "LD_LIBRARY_PATH=${CMAKE_BINARY_DIR}"
  "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
  "OMPI_MCA_rmaps_base_oversubscribe=1")
file(GLOB LDEM_PYTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
foreach(src ${LDEM_PYTESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME pytest.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${src}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(pytest.${name} PROPERTIES ENVIRONMENT "${LDEM_TEST_ENV}" LABELS pytest
    TIMEOUT 1800)
endforeach()
