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
# Labels: 'full' for the long campaigns (test_full_*.py; tools/ldem test --full runs them,
# tools/ldem test leaves them out); 'short' for the whole-LAMMPS tests that the sanitizer
# build runs (tools/ldem test --sanitize: each is a few minutes at most under ASan).
set(LDEM_SHORT_PYTESTS test_atom_style test_rbsn test_fracture test_cleavage_split
    test_fictitious test_fix_point_load test_grain_timestep test_stability test_voronoi_cli
    test_consistency
    test_fuzz test_graded)
file(GLOB LDEM_PYTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
foreach(src ${LDEM_PYTESTS})
  get_filename_component(name ${src} NAME_WE)
  set(labels pytest)
  if(name MATCHES "^test_full_")
    list(APPEND labels full)
  elseif(name IN_LIST LDEM_SHORT_PYTESTS)
    list(APPEND labels short)
  endif()
  add_test(NAME pytest.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${src}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(pytest.${name} PROPERTIES ENVIRONMENT "${LDEM_TEST_ENV}"
    LABELS "${labels}" TIMEOUT 3600)
endforeach()
