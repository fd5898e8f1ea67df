# All dependencies come from Debian packages (scripts/install-deps.sh installs them).
find_package(TinyGLTF REQUIRED)            # TinyGLTF::TinyGLTF, io/ only
find_package(nlohmann_json 3 REQUIRED)     # nlohmann_json::nlohmann_json, io/ and JSON output
find_package(glm REQUIRED)                 # glm::glm
find_package(Eigen3 3.4 REQUIRED NO_MODULE) # Eigen3::Eigen: dense Jacobians, 6x6 adjoints (math/eigen.h)
# libzip (NumPy .npz archives, io/ only) through pkg-config: Debian 12's libzip-config.cmake refuses
# to load unless the zipcmp, zipmerge and ziptool packages are installed too (it checks their
# binaries), and the library needs none of them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(libzip REQUIRED IMPORTED_TARGET libzip>=1.7)  # PkgConfig::libzip
pkg_check_modules(stb REQUIRED IMPORTED_TARGET stb)  # PkgConfig::stb: stb_image_write (PNG), io/ only
find_package(yaml-cpp REQUIRED)            # yaml-cpp, pipeline/ only
find_package(CLI11 REQUIRED)               # CLI11::CLI11, cli/ only
find_package(OpenMesh REQUIRED)            # OpenMeshCore, mesh/ only
if(SKELPIPE_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(SKELPIPE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
find_package(Threads REQUIRED)
