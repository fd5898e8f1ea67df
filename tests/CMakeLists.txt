include(GoogleTest)

# One test binary per module (tests/<module>/*_test.cc), as the style guide asks.
function(skelpipe_module_tests module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(skelpipe_${module}_tests ${sources})
  target_include_directories(skelpipe_${module}_tests PRIVATE ${PROJECT_SOURCE_DIR}/src
                                                              ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(skelpipe_${module}_tests PRIVATE skelpipe::core GTest::gtest_main
                                                         skelpipe_warnings ${ARGN})
  target_compile_definitions(skelpipe_${module}_tests PRIVATE
      SKELPIPE_CORPUS_DIR="${SKELPIPE_CORPUS_DIR}"
      SKELPIPE_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/fixtures")
  gtest_discover_tests(skelpipe_${module}_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "SKELPIPE_CORPUS_DIR=${SKELPIPE_CORPUS_DIR}")
endfunction()

# The third-party corpus lives beside the repository (../shared/corpus), never inside it.
set(SKELPIPE_CORPUS_DIR "${PROJECT_SOURCE_DIR}/../shared/corpus" CACHE PATH
    "Folder of the shared glTF corpus")

skelpipe_module_tests(math)
skelpipe_module_tests(util)
skelpipe_module_tests(model)
skelpipe_module_tests(io nlohmann_json::nlohmann_json PkgConfig::libzip)  # libzip: hand-made .npz archives
skelpipe_module_tests(sample)
skelpipe_module_tests(kin nlohmann_json::nlohmann_json)
skelpipe_module_tests(mesh OpenMeshCore)  # OpenMesh: tests read the files back with its readers
skelpipe_module_tests(stages yaml-cpp)  # yaml-cpp: nested options read from YAML text
skelpipe_module_tests(pipeline nlohmann_json::nlohmann_json)

# Tests that run the skelpipe executable against independent references (Python: numpy, scipy;
# Node: the Khronos glTF-Validator). They find the binary and the corpus through the environment.
set(SKELPIPE_PYTHON /usr/bin/python3 CACHE FILEPATH "Debian's python3 (has numpy and scipy)")
file(GLOB skelpipe_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.py
                                              ${CMAKE_CURRENT_SOURCE_DIR}/acceptance/test_*.py
                                              ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_*.py)
foreach(script ${skelpipe_py_tests})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME py.${name} COMMAND ${SKELPIPE_PYTHON} ${script})
  set_tests_properties(py.${name} PROPERTIES
      ENVIRONMENT "SKELPIPE_BIN=$<TARGET_FILE:skelpipe>;SKELPIPE_CORPUS_DIR=${SKELPIPE_CORPUS_DIR};SKELPIPE_SOURCE_DIR=${PROJECT_SOURCE_DIR};SKELPIPE_TOOLS_DIR=${PROJECT_SOURCE_DIR}/tests/tools"
      TIMEOUT 900)
endforeach()
# tests/cluster start their own daemons (test_slurm.py: a one-node Slurm on free ports): alone.
file(GLOB skelpipe_cluster_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_*.py)
foreach(script ${skelpipe_cluster_tests})
  get_filename_component(name ${script} NAME_WE)
  set_tests_properties(py.${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
endforeach()

# A test-only driver of io/array_file.h (read / copy an .npz or .json) for test_npz_numpy.py: numpy on
# one side, skelpipe's reader and writer on the other. Never linked into the skelpipe binary.
add_executable(skelpipe_array_tool io/array_tool.cc)
target_link_libraries(skelpipe_array_tool PRIVATE skelpipe::core nlohmann_json::nlohmann_json skelpipe_warnings)
set_property(TEST py.test_npz_numpy APPEND PROPERTY ENVIRONMENT "SKELPIPE_ARRAY_TOOL=$<TARGET_FILE:skelpipe_array_tool>")

# Every block of docs/*.md runs or is checked (tests/docs/test_docs.py): the tutorials' commands and
# the output they show. It also starts headless Chromium (docs/make-images.sh), so it runs alone.
add_test(NAME py.test_docs COMMAND ${SKELPIPE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_docs.py)
set_tests_properties(py.test_docs PROPERTIES RUN_SERIAL TRUE TIMEOUT 600
    ENVIRONMENT "SKELPIPE_BIN=$<TARGET_FILE:skelpipe>;SKELPIPE_CORPUS_DIR=${SKELPIPE_CORPUS_DIR};SKELPIPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# skelpipe as a library (tests/scripts/test_install.py): cmake --install into a temporary prefix,
# tests/consumer/ built and run against it, the .deb from cpack checked, extracted and installed
# with dpkg. Installs the whole build, so it runs alone, after everything is built.
add_test(NAME py.test_install COMMAND ${SKELPIPE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_install.py)
set_tests_properties(py.test_install PROPERTIES RUN_SERIAL TRUE TIMEOUT 1800
    ENVIRONMENT "SKELPIPE_SOURCE_DIR=${PROJECT_SOURCE_DIR};SKELPIPE_BUILD_DIR=${PROJECT_BINARY_DIR};SKELPIPE_SANITIZE=${SKELPIPE_SANITIZE}")

# The README's two quick-start commands in sequence (tests/scripts/test_quickstart.py). It runs
# command 1 on this checkout's build/, so it exists only in that build (the optimised one both
# commands share) and runs alone.
if(CMAKE_BINARY_DIR STREQUAL "${PROJECT_SOURCE_DIR}/build")
  add_test(NAME py.test_quickstart COMMAND ${SKELPIPE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_quickstart.py)
  set_tests_properties(py.test_quickstart PROPERTIES RUN_SERIAL TRUE TIMEOUT 3000
      ENVIRONMENT "SKELPIPE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# Every public header compiles on its own: one translation unit per header, which includes it
# first and nothing else (issue 15). tests/scripts/test_public_headers.py checks what they expose.
file(GLOB_RECURSE skelpipe_public_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/skelpipe/*.h)
set(skelpipe_header_units)
foreach(header ${skelpipe_public_headers})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/include ${header})
  string(MAKE_C_IDENTIFIER ${rel} unit)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/header_units/${unit}.cc)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include \"${rel}\"  // first and alone: the header is self-contained\n")
  list(APPEND skelpipe_header_units ${source})
endforeach()
add_library(skelpipe_header_units OBJECT ${skelpipe_header_units})
target_include_directories(skelpipe_header_units PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(skelpipe_header_units PRIVATE glm::glm Eigen3::Eigen skelpipe_warnings)
