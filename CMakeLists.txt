cmake_minimum_required(VERSION 3.18)
project(compacta VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
# Debug builds check the collider against brute force at every rebuild.
add_compile_definitions($<$<CONFIG:Debug>:COMPACTA_CHECK_COLLIDER>)

# The module is built for Debian's interpreter: the pyenv python first on PATH has no numpy.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GTest REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)  # the threaded energy evaluation (pkg/relax/Threads.hpp)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)

# ---- core: the kernel, no physics ----
add_library(compacta_core STATIC
  core/ContactHistory.cpp
  core/Errors.cpp
  core/Scene.cpp
  core/Wall.cpp
)
target_include_directories(compacta_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(compacta_core PUBLIC Eigen3::Eigen)

# ---- pkg: physics, topology, solvers, loading, packing, recording ----
# Every source of pkg/contact, so that a new contact law (its .hpp/.cpp and one line of ContactLaws.hpp) needs
# no line here; CONFIGURE_DEPENDS makes the build notice a new file.
file(GLOB COMPACTA_CONTACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pkg/contact/*.cpp)
add_library(compacta_pkg STATIC
  ${COMPACTA_CONTACT_SOURCES}
  pkg/topology/NeighbourCollider.cpp
  pkg/topology/TriangulationNeighbours.cpp
  pkg/topology/SameCentres.cpp
  pkg/topology/GridNeighbours.cpp
  pkg/topology/PeriodicNeighbours.cpp
  pkg/topology/ConvexCell.cpp
  pkg/topology/PowerTriangulation.cpp
  pkg/topology/LaguerreCells.cpp
  pkg/relax/EnergyModel.cpp
  pkg/relax/ParticlePairIndex.cpp
  pkg/relax/Threads.cpp
  pkg/relax/VectorPow.cpp
  pkg/relax/LinearSolver.cpp
  pkg/relax/NewtonRelaxation.cpp
  pkg/relax/MatrixFreeSolve.cpp
  pkg/relax/FireRelaxation.cpp
  pkg/relax/LbfgsKernels.cpp
  pkg/relax/LbfgsRelaxation.cpp
  pkg/relax/GradientFlowRelaxation.cpp
  pkg/loading/DieMeasures.cpp
  pkg/loading/PunchController.cpp
  pkg/loading/PunchWithdrawal.cpp
  pkg/loading/IsotropicCompression.cpp
  pkg/loading/PeriodicMeasures.cpp
  pkg/packing/BallisticDeposition.cpp
  pkg/packing/DepositionGrid.cpp
  pkg/packing/RadiusDistribution.cpp
  pkg/packing/RollingPath.cpp
  pkg/packing/SupportCone.cpp
  pkg/record/Hdf5File.cpp
  pkg/record/Hdf5Series.cpp
  pkg/record/Hdf5Recorder.cpp
)
# The energy loop's square roots vectorize only when sqrt need not set errno (nothing reads it) and without
# the -frounding-math CGAL's interval arithmetic asks for (this file has no CGAL).
# No contraction to fused multiply-adds: the threaded evaluation forms each pair's gradient term before adding
# it, the serial one adds scale * d in place, and both must round alike (the same bits on any thread count).
set_source_files_properties(pkg/relax/EnergyModel.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-rounding-math;-ffp-contract=off")
# glibc's vector pow is declared only under -ffast-math; the file holds that one loop and nothing else.
set_source_files_properties(pkg/relax/VectorPow.cpp PROPERTIES COMPILE_OPTIONS "-ffast-math;-fno-rounding-math;-fopenmp-simd")
# Reassociated sums, so the L-BFGS sweeps vectorize (pkg/relax/LbfgsKernels.hpp); no other math relaxed.
set_source_files_properties(pkg/relax/LbfgsKernels.cpp PROPERTIES COMPILE_OPTIONS "-fassociative-math;-fno-signed-zeros;-fno-trapping-math")
target_link_libraries(compacta_pkg PUBLIC compacta_core OpenMP::OpenMP_CXX
  PRIVATE CGAL::CGAL ${HDF5_C_LIBRARIES} ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY} mvec)
target_include_directories(compacta_pkg SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${CHOLMOD_INCLUDE_DIR})

# ---- the Python module (top-level _compacta; the pure-Python package lives in py/compacta) ----
pybind11_add_module(_compacta NO_EXTRAS
  py/bindings/module.cpp
  py/bindings/bind_core.cpp
  py/bindings/bind_contact.cpp
  py/bindings/bind_topology.cpp
  py/bindings/bind_relax.cpp
  py/bindings/bind_loading.cpp
  py/bindings/bind_packing.cpp
  py/bindings/bind_record.cpp
)
target_link_libraries(_compacta PRIVATE compacta_pkg)
set_target_properties(_compacta PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)

# ---- build/bin/compacta: runs Debian's python with the built module and the source package ----
set(COMPACTA_PYTHONPATH "${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}/py")
configure_file(py/compacta-launcher.in ${CMAKE_BINARY_DIR}/bin/compacta
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE
  @ONLY)

# ---- tests ----
enable_testing()
# Every tests/cpp/test_*.cpp: a new reference test file (a contact law's) needs no line here.
file(GLOB COMPACTA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/test_*.cpp)
add_executable(compacta_tests ${COMPACTA_TEST_SOURCES})
target_link_libraries(compacta_tests PRIVATE compacta_pkg GTest::gtest_main ${HDF5_C_LIBRARIES})
# test_recorder reopens recordings with the HDF5 C API.
target_include_directories(compacta_tests SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
include(GoogleTest)
gtest_discover_tests(compacta_tests DISCOVERY_TIMEOUT 60)
# tests/python/pytest.ini deselects the tests marked `slow` (the campaign runs and the runs killed mid-way).
add_test(NAME pytest
  COMMAND ${Python3_EXECUTABLE} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
# They are the test pytest_slow, which runs only when COMPACTA_SLOW_TESTS is set (scripts/test.sh, the CI job,
# sets it) and is reported as skipped otherwise, so that a plain `ctest` stays fast. By hand:
# `COMPACTA_SLOW_TESTS=1 ctest -L slow`.
add_test(NAME pytest_slow
  COMMAND sh -c "test -n \"$COMPACTA_SLOW_TESTS\" || exit 77; exec \"$0\" -m pytest -q -m slow \"$1\""
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
set_tests_properties(pytest pytest_slow PROPERTIES
  ENVIRONMENT "PYTHONPATH=${COMPACTA_PYTHONPATH};COMPACTA_BUILD=${CMAKE_BINARY_DIR}" TIMEOUT 1200)
# Alone on the cores: the campaign tests start worker pools, and the kill tests time their kills by the run.
set_tests_properties(pytest_slow PROPERTIES LABELS slow SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
# The Python API reference (doc/api) builds with Sphinx; any warning fails the test.
add_test(NAME api_docs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/build_api_docs.sh)
set_tests_properties(api_docs PROPERTIES LABELS docs TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${COMPACTA_PYTHONPATH};COMPACTA_BUILD=${CMAKE_BINARY_DIR}")
