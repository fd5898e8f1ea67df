# A program built against an installed skelpipe, as any other project would build one:
#   cmake -S tests/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/where/it/is/installed
# (tests/scripts/test_install.py does this against a fresh `cmake --install` and the .deb's tree).
cmake_minimum_required(VERSION 3.25)
project(skelpipe_consumer LANGUAGES CXX)
find_package(skelpipe 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE skelpipe::core)
