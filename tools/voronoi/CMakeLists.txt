# ldem-voronoi: the Voronoi pre-processor (CGAL Delaunay + half-space clipping).
# ldem_voronoi_core holds everything but main(), so that the unit tests can call it;
# CGAL stays inside ldem_voronoi_tessellate.cpp (ldem_voronoi.h needs Eigen only).
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)

add_library(ldem_voronoi_core STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/ldem_voronoi_tessellate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ldem_voronoi_io.cpp)
target_include_directories(ldem_voronoi_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ldem_voronoi_core PUBLIC ldem_core Threads::Threads PRIVATE CGAL::CGAL)
target_compile_options(ldem_voronoi_core PRIVATE -Wall -Wextra
  $<$<NOT:$<CONFIG:Debug>>:-O2>)
# CGAL's own flags may switch on its debug checks in a non-Release build
target_compile_definitions(ldem_voronoi_core PRIVATE $<$<NOT:$<CONFIG:Debug>>:CGAL_NDEBUG NDEBUG>)

add_executable(ldem-voronoi ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(ldem-voronoi PRIVATE ldem_voronoi_core)
target_compile_options(ldem-voronoi PRIVATE -Wall -Wextra $<$<NOT:$<CONFIG:Debug>>:-O2>)
