// Allocator tuning for a short process that allocates and frees tens of megabytes (the CLI, and
// the benchmarks that time what the CLI does). Called once, first thing in main().
#pragma once

namespace skelpipe {

void tune_memory_for_short_runs();

}  // namespace skelpipe
