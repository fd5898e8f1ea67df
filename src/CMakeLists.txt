# skelpipe_math: value types and free functions of KINEMATICS.md; depends on GLM (the fixed-size
# types) and Eigen (6x6 and dense matrices, converted in one place: math/eigen.h). Compiled once,
# as objects of the library below.
file(GLOB skelpipe_math_sources CONFIGURE_DEPENDS math/*.cc)
add_library(skelpipe_math OBJECT ${skelpipe_math_sources})
target_include_directories(skelpipe_math PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(skelpipe_math PUBLIC glm::glm Eigen3::Eigen PRIVATE skelpipe_warnings)
target_compile_features(skelpipe_math PUBLIC cxx_std_20)
set_target_properties(skelpipe_math PROPERTIES POSITION_INDEPENDENT_CODE ON)

# skelpipe_core, installed as libskelpipe.so and exported as skelpipe::core: the math above, scene
# model, glTF io, sampling, kinematics, meshes, stages, pipelines. A shared library, so that
# tinygltf, nlohmann_json, yaml-cpp, libzip, stb and OpenMesh stay private to it: no public header
# includes them (tests/acceptance/test_public_headers.py), and a program linking skelpipe::core
# needs only GLM and Eigen, whose types the public headers use. io/ is the only layer that sees
# tinygltf, mesh/ the only one that sees OpenMesh.
file(GLOB skelpipe_core_sources CONFIGURE_DEPENDS util/*.cc model/*.cc io/*.cc sample/*.cc kin/*.cc mesh/*.cc
     stages/*.cc pipeline/*.cc)
add_library(skelpipe_core SHARED ${skelpipe_core_sources} $<TARGET_OBJECTS:skelpipe_math>)
add_library(skelpipe::core ALIAS skelpipe_core)
set_target_properties(skelpipe_core PROPERTIES OUTPUT_NAME skelpipe EXPORT_NAME core
                                               VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(skelpipe_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                         PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_features(skelpipe_core PUBLIC cxx_std_20)
# Calls inside the library bind inside it (and inline), as in a static one.
target_compile_options(skelpipe_core PRIVATE -fno-semantic-interposition)
target_link_libraries(skelpipe_core PUBLIC glm::glm Eigen3::Eigen
                                    PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json yaml-cpp PkgConfig::libzip PkgConfig::stb OpenMeshCore
                                            skelpipe_warnings)

# The command line. Each verb lives in its own cli/<verb>_verb.cc.
file(GLOB skelpipe_cli_sources CONFIGURE_DEPENDS cli/*.cc)
add_executable(skelpipe ${skelpipe_cli_sources})
target_include_directories(skelpipe PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(skelpipe PRIVATE skelpipe::core CLI11::CLI11 nlohmann_json::nlohmann_json
                                       Threads::Threads skelpipe_warnings)
target_compile_definitions(skelpipe PRIVATE SKELPIPE_VERSION="${PROJECT_VERSION}")
# The installed binary finds the library beside it in any prefix (a .deb's /usr, a --prefix).
set_target_properties(skelpipe PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
