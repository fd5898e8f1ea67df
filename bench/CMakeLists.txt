# Google Benchmark programs (off by default: -DSKELPIPE_BUILD_BENCH=ON). They read the shared
# corpus beside the repository; bench/README.md says how to run them.
set(SKELPIPE_CORPUS_DIR "${PROJECT_SOURCE_DIR}/../shared/corpus" CACHE PATH "Folder of the shared glTF corpus")
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE skelpipe::core benchmark::benchmark skelpipe_warnings)
  target_compile_definitions(${name} PRIVATE SKELPIPE_CORPUS_DIR="${SKELPIPE_CORPUS_DIR}"
                                           SKELPIPE_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/bench-data")
endforeach()
