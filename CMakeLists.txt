cmake_minimum_required(VERSION 3.25)
project(neurowalk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

# Dependencies: Debian packages only (see `make deps`).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Boost.Math: incomplete gamma and beta functions for the analyzer
find_package(pagmo REQUIRED)        # pagmo2: CMA-ES (optim/cmaes.hpp); brings Boost.Serialization
# Optional: MPI (Debian's libopenmpi-dev) for the campaigns' MPI farm (`campaign run --mpi`,
# engine/mpi_farm.cpp). Without it everything else builds and works; --mpi then says so.
option(NW_WITH_MPI "build the MPI farm backend if MPI is found" ON)
if(NW_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  set(NW_SOURCE_EXCLUDE "/engine/mpi_farm_none\\.cpp$")
  message(STATUS "MPI farm: on (${MPIEXEC_EXECUTABLE})")
else()
  set(NW_SOURCE_EXCLUDE "/engine/mpi_farm\\.cpp$")
  message(STATUS "MPI farm: off (NW_WITH_MPI=OFF or no MPI found; `--mpi` says so)")
endif()

# One static library per concern; sources are picked up per folder so that a new file needs no
# edit here. Arrows run one way: experiments -> engine -> {model, optim}.
function(nw_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "/cli/")
  list(FILTER srcs EXCLUDE REGEX "${NW_SOURCE_EXCLUDE}")
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR})
  endif()
endfunction()

nw_library(nw_model model)
nw_library(nw_optim optim)
nw_library(nw_engine engine)

get_target_property(_t nw_model TYPE)
if(_t STREQUAL "INTERFACE_LIBRARY")
  target_link_libraries(nw_model INTERFACE PkgConfig::ODE Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt Threads::Threads)
else()
  target_link_libraries(nw_model PUBLIC PkgConfig::ODE Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt Threads::Threads)
endif()
# SuiteSparse's CHOLMOD: one of the bilateral-block factorizations of the exact solver's LCP
# (model/exact_lcp.cpp; Debian's libsuitesparse-dev has no pkg-config file for it). dlsym finds
# libode's own LCP solver behind the interposed one.
find_path(NW_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(NW_CHOLMOD_LIBRARY cholmod REQUIRED)
target_include_directories(nw_model SYSTEM PUBLIC ${NW_CHOLMOD_INCLUDE_DIR})
target_link_libraries(nw_model PUBLIC ${NW_CHOLMOD_LIBRARY} ${CMAKE_DL_LIBS})
if(NOT ODE_VERSION VERSION_EQUAL "0.16.2")
  message(WARNING "ODE ${ODE_VERSION}: the exact solver's fast LCP is written for ODE 0.16.2 and will fall back to ODE's solver")
endif()
# glibc's vector math library (libc6): a 2-lane exp for the muscle batch (model/nms/muscle_batch.cpp).
find_library(NW_LIBMVEC mvec)
if(NW_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(nw_model PUBLIC NW_HAVE_LIBMVEC=1)
  target_link_libraries(nw_model PUBLIC ${NW_LIBMVEC})
endif()
get_target_property(_t nw_optim TYPE)
if(_t STREQUAL "INTERFACE_LIBRARY")
  target_link_libraries(nw_optim INTERFACE Boost::boost Eigen3::Eigen NLopt::nlopt Pagmo::pagmo tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json)
else()
  target_link_libraries(nw_optim PUBLIC Boost::boost Eigen3::Eigen NLopt::nlopt Pagmo::pagmo tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json)
endif()
get_target_property(_t nw_engine TYPE)
if(_t STREQUAL "INTERFACE_LIBRARY")
  target_link_libraries(nw_engine INTERFACE nw_model nw_optim nlohmann_json::nlohmann_json Threads::Threads)
else()
  target_link_libraries(nw_engine PUBLIC nw_model nw_optim nlohmann_json::nlohmann_json Threads::Threads)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(nw_engine PRIVATE MPI::MPI_CXX)
  target_compile_definitions(nw_engine PRIVATE NW_HAVE_MPI=1)
endif()

# The command-line front end (experiments/cli).
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/experiments/cli/*.cpp)
add_executable(neurowalk ${cli_srcs})
target_link_libraries(neurowalk PRIVATE nw_engine CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
set_target_properties(neurowalk PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Tests: one GoogleTest executable per module folder under tests/.
enable_testing()
include(GoogleTest)
set(nw_test_lib_model nw_model)
set(nw_test_lib_optim nw_optim)
set(nw_test_lib_engine nw_engine)
set(nw_test_lib_cli nw_engine)
foreach(mod model optim engine cli)
  file(GLOB tsrcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${mod}/*.cpp)
  if(tsrcs)
    add_executable(test_${mod} ${tsrcs})
    target_link_libraries(test_${mod} PRIVATE ${nw_test_lib_${mod}} GTest::gtest GTest::gtest_main
                                              nlohmann_json::nlohmann_json)
    target_compile_definitions(test_${mod} PRIVATE NW_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                   NW_BINARY="$<TARGET_FILE:neurowalk>"
                                                   NW_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    if(mod STREQUAL "cli")
      add_dependencies(test_${mod} neurowalk)
    endif()
    gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${mod})
  endif()
endforeach()

# Benchmarks (Google Benchmark): `make bench`.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
if(bench_srcs)
  add_executable(nw_bench ${bench_srcs})
  target_link_libraries(nw_bench PRIVATE nw_engine benchmark::benchmark)
  target_compile_definitions(nw_bench PRIVATE NW_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# Heavy scenario checks (`make check-long`, label "long"; not in `make test`).
add_test(NAME long.AssistedStraightWalk20s
         COMMAND neurowalk walk --controller ${CMAKE_SOURCE_DIR}/results/reference/straight_assisted.toml --start walking
                 --lateral-assist --v-ref 0.65 --duration 20 --seed 2 --json)
set_tests_properties(long.AssistedStraightWalk20s PROPERTIES LABELS long PASS_REGULAR_EXPRESSION "\"fell\": false")
add_test(NAME long.FarmBench COMMAND neurowalk bench --farm --json)
set_tests_properties(long.FarmBench PROPERTIES LABELS long WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     PASS_REGULAR_EXPRESSION "\"results_identical_1_vs_all_threads\": true")
# The exact solver's LCP against ODE's Dantzig on >= 2000 recorded LCPs (tests/engine/test_exact_lcp.cpp).
add_test(NAME long.ExactLcpCorpus COMMAND test_engine --gtest_filter=ExactLcpLong.*)
set_tests_properties(long.ExactLcpCorpus PROPERTIES LABELS long ENVIRONMENT NW_LONG_TESTS=1 FAIL_REGULAR_EXPRESSION "SKIPPED")
