# skelpipe_math: value types and free functions of KINEMATICS.md; depends on GLM (the fixed-size
# types) and Eigen (6x6 and dense matrices, converted in one place: math/eigen.h).
file(GLOB skelpipe_math_sources CONFIGURE_DEPENDS math/*.cc)
add_library(skelpipe_math STATIC ${skelpipe_math_sources})
target_include_directories(skelpipe_math PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(skelpipe_math PUBLIC glm::glm Eigen3::Eigen PRIVATE skelpipe_warnings)
target_compile_features(skelpipe_math PUBLIC cxx_std_20)
set_target_properties(skelpipe_math PROPERTIES POSITION_INDEPENDENT_CODE ON)

# skelpipe_core: scene model, glTF io, sampling, meshes. tinygltf, nlohmann_json, libzip and OpenMesh stay
# private: no public header may include them (io/ is the only layer that sees tinygltf, mesh/ the only one that
# sees OpenMesh).
file(GLOB skelpipe_core_sources CONFIGURE_DEPENDS util/*.cc model/*.cc io/*.cc sample/*.cc kin/*.cc mesh/*.cc
     stages/*.cc pipeline/*.cc)
add_library(skelpipe_core STATIC ${skelpipe_core_sources})
add_library(skelpipe::core ALIAS skelpipe_core)
target_include_directories(skelpipe_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                                         PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(skelpipe_core PUBLIC skelpipe_math
                                    PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json yaml-cpp PkgConfig::libzip PkgConfig::stb OpenMeshCore
                                            skelpipe_warnings)

# The command line. Each verb lives in its own cli/<verb>_verb.cc.
file(GLOB skelpipe_cli_sources CONFIGURE_DEPENDS cli/*.cc)
add_executable(skelpipe ${skelpipe_cli_sources})
target_include_directories(skelpipe PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(skelpipe PRIVATE skelpipe::core CLI11::CLI11 nlohmann_json::nlohmann_json
                                       Threads::Threads skelpipe_warnings)
target_compile_definitions(skelpipe PRIVATE SKELPIPE_VERSION="${PROJECT_VERSION}")
