# The CMake options of the README's two commands, every one given explicitly (a cache left by an
# earlier configure, or by the other command, can then never change what is built). Sourced by
# scripts/run-default.sh and scripts/test.sh.
skelpipe_common_options=(-DSKELPIPE_BUILD_TESTS=ON -DSKELPIPE_BUILD_BENCH=OFF -DSKELPIPE_WERROR=ON)
# Debug information is line tables only (-g1): enough for file:line in a sanitizer's or a
# debugger's backtrace and for perf, and a quarter less compile time than -g (whose objects are
# four times larger), which is most of the test command's time on two cores.
# build/: the optimised build, used by both commands.
skelpipe_optimised_options=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS=
                            "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" -DSKELPIPE_SANITIZE=OFF
                            "${skelpipe_common_options[@]}")
# build-asan/: AddressSanitizer + UndefinedBehaviorSanitizer, used by the test command.
skelpipe_sanitized_options=(-DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O1 -DCMAKE_CXX_FLAGS_DEBUG=-g1
                            -DSKELPIPE_SANITIZE=ON "${skelpipe_common_options[@]}")
